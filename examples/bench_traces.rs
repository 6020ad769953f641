//! Benchmark of the trace formats (run by `scripts/bench.sh traces`, not a test).
//!
//! Runs `rule` episodes at `uavs` drawn UAVs, as `skylane run --policy rule --uavs N`
//! does, with every row handed to a CSV sink and a Parquet sink side by side: the same
//! rows, in one process, each sink's calls timed on their own (the Parquet sink's episode
//! ends, where its parts are closed, fsynced and renamed, also apart). Then the files'
//! sizes. Prints one JSON line. Usage: bench_traces <uavs> <episodes> <out-dir>

use std::path::Path;
use std::time::Instant;

use bridge::{LibsumoSim, TrafficSim};
use skylane::session::{LlmOverrides, Resolved, ScenarioOverrides};
use skylane::sim::{EpisodeRow, EpisodeRunner, HapsRow, StepRow, TraceSink};
use skylane::trace::{CsvTraces, ParquetTraces, TRACES};

/// Hands every row to both sinks, timing each.
struct Tee {
    csv: CsvTraces,
    parquet: ParquetTraces,
    csv_s: f64,
    parquet_s: f64,
    parquet_episode_end_s: f64,
}

impl Tee {
    fn both(
        &mut self,
        mut call: impl FnMut(&mut dyn TraceSink) -> anyhow::Result<()>,
    ) -> anyhow::Result<f64> {
        let started = Instant::now();
        call(&mut self.csv)?;
        self.csv_s += started.elapsed().as_secs_f64();
        let started = Instant::now();
        call(&mut self.parquet)?;
        let parquet = started.elapsed().as_secs_f64();
        self.parquet_s += parquet;
        Ok(parquet)
    }
}

impl TraceSink for Tee {
    fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
        self.both(|sink| sink.step(row)).map(drop)
    }

    fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()> {
        self.both(|sink| sink.haps(row)).map(drop)
    }

    fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        self.both(|sink| sink.decision(episode, step, record))
            .map(drop)
    }

    fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
        self.parquet_episode_end_s += self.both(|sink| sink.episode(row))?;
        Ok(())
    }

    fn end_step(&mut self) -> anyhow::Result<()> {
        self.both(|sink| sink.end_step()).map(drop)
    }
}

/// Bytes under `path`: a file, or a directory's files.
fn size(path: &Path) -> u64 {
    match std::fs::read_dir(path) {
        Ok(entries) => entries.flatten().map(|e| size(&e.path())).sum(),
        Err(_) => std::fs::metadata(path).map_or(0, |m| m.len()),
    }
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let uavs: usize = args.next().unwrap_or_else(|| "40".into()).parse()?;
    let episodes: u64 = args.next().unwrap_or_else(|| "100".into()).parse()?;
    let out = std::path::PathBuf::from(args.next().unwrap_or_else(|| "runs/bench-traces".into()));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let overrides = ScenarioOverrides {
        uavs: Some(uavs),
        ..ScenarioOverrides::default()
    };
    let resolved = Resolved::from_file(
        &root.join("sumo-scenarios/aerial-highway"),
        &Default::default(),
        &overrides,
        &LlmOverrides::default(),
    )?;
    let scenario = &resolved.scenario;
    let (csv_dir, parquet_dir) = (out.join("csv"), out.join("parquet"));
    for dir in [&csv_dir, &parquet_dir] {
        skylane::trace::prepare_out_dir(dir)?;
    }
    let mut sim = LibsumoSim::new()?;
    sim.start(&scenario.sumo_args(scenario.episode.seed))?;
    let mut radio = resolved.radio_engine(scenario.episode.seed)?;
    let mut tee = Tee {
        csv: CsvTraces::create(&csv_dir)?,
        parquet: ParquetTraces::open(&parquet_dir, false)?,
        csv_s: 0.0,
        parquet_s: 0.0,
        parquet_episode_end_s: 0.0,
    };
    let mut policy = agents::RulePolicy::new(scenario.agents.rule.clone());
    let (mut step_rows, started) = (0u64, Instant::now());
    for episode in 0..episodes {
        let seed = scenario.episode.seed + episode;
        let mut runner =
            EpisodeRunner::new(scenario, &resolved.traffic, &mut sim, &mut radio, &mut tee);
        step_rows += u64::from(runner.run(&mut policy, episode, seed)?.uav_steps);
    }
    let run_s = started.elapsed().as_secs_f64();
    let sizes = |dir: &Path, ext: &str| -> Vec<u64> {
        TRACES
            .iter()
            .map(|name| size(&dir.join(format!("{name}.{ext}"))))
            .collect()
    };
    let (csv_bytes, parquet_bytes) = (sizes(&csv_dir, "csv"), sizes(&parquet_dir, "parquet"));
    let total = |bytes: &[u64]| bytes.iter().sum::<u64>();
    println!(
        "{}",
        serde_json::json!({
            "uavs": uavs,
            "episodes": episodes,
            "step_rows": step_rows,
            "run_s": run_s,
            "csv_write_s": tee.csv_s,
            "parquet_write_s": tee.parquet_s,
            "parquet_episode_end_s": tee.parquet_episode_end_s,
            "traces": TRACES,
            "csv_bytes": csv_bytes,
            "parquet_bytes": parquet_bytes,
            "csv_total_bytes": total(&csv_bytes),
            "parquet_total_bytes": total(&parquet_bytes),
        })
    );
    Ok(())
}
