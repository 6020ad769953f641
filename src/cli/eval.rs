//! `skylane eval`: the evaluation grid. The scenario is resolved here once (environment
//! and LLM flags applied) and written to OUT/scenario.toml, which every cell loads.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};

use super::args::{CountList, LlmArgs, ShieldFlag, checkpoint_root_help, count_list};
use super::config::{env_fallbacks, trace_format};
use super::slurm::{Executor, SlurmArgs};
use crate::eval::{CellApiKey, Grid, check_cell_settings, record_cell_settings};
use crate::policies::lookup;
use crate::scenario::Scenario;
use crate::session::{apply_shield_and_layout, read_scenario};
use crate::trace::prepare_out_dir;

/// File name of the resolved scenario in eval's output directory.
pub const RESOLVED_SCENARIO: &str = "scenario.toml";

/// Arguments of `skylane eval`.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// LLM server and memory settings, for every cell.
    #[command(flatten)]
    pub llm: LlmArgs,
    /// Scenario directory or file. Each --uavs count is drawn per episode from the
    /// scenario's [demand] settings, unless the directory holds its own uavs-N.rou.xml.
    #[arg(long, default_value = "sumo-scenarios/aerial-highway")]
    pub scenario: PathBuf,
    /// Policies to compare, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "sumo,rule,random")]
    pub policies: Vec<String>,
    /// UAV counts, comma-separated.
    #[arg(long, value_parser = count_list, default_value = "5,10,20,30,40")]
    pub uavs: CountList,
    /// Terrestrial base-station counts, comma-separated.
    #[arg(long, value_parser = count_list, default_value = "5,10,15,20")]
    pub stations: CountList,
    /// Episodes per cell.
    #[arg(long, default_value_t = 5)]
    pub episodes: u64,
    /// Seeds per policy x UAVs x stations; seed k runs from base seed + 1000 k.
    #[arg(long, default_value_t = 2)]
    pub seeds: u64,
    /// Base seed; overrides the scenario's episode.seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Seed of the station layout every cell shares (e.g. the one a checkpoint trained on);
    /// overrides the scenario's channel.tbs_layout_seed (unset: each cell's seed lays it out).
    #[arg(long)]
    pub layout_seed: Option<u64>,
    /// Cells run at once, each its own process with its own SUMO (with Slurm: the array's
    /// %P, tasks running at once).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Output directory: eval.csv, summary.csv, scenario.toml and cells/ (with Slurm also
    /// slurm/: the script, the job id and the task logs). With --executor slurm it must be
    /// on a filesystem every node shares; /tmp is refused.
    #[arg(long, default_value = "runs/eval")]
    pub out: PathBuf,
    /// Checkpoint root (help generated from the registry).
    #[arg(long = "checkpoint-root", help = checkpoint_root_help())]
    pub checkpoint: Option<PathBuf>,
    /// Safety shield for every cell; overrides the scenario's shield.mode (default none).
    #[arg(long, value_enum)]
    pub shield: Option<ShieldFlag>,
    /// Every cell's trace files as `csv` or `parquet`; overrides the scenario's
    /// trace.format. eval.csv and summary.csv stay CSV.
    #[arg(long, value_name = "csv|parquet")]
    pub trace_format: Option<String>,
    /// Where the cells run: local processes, or one Slurm job array.
    #[arg(long, value_enum, default_value_t = Executor::Local)]
    pub executor: Executor,
    /// Slurm executor settings (last: the help heading applies to what follows).
    #[command(flatten, next_help_heading = "Slurm executor")]
    pub slurm: SlurmArgs,
}

impl EvalArgs {
    /// The scenario with the environment's fallbacks and the LLM flags, validated.
    fn resolve(&self) -> anyhow::Result<Scenario> {
        let mut scenario = read_scenario(&self.scenario, &env_fallbacks())?;
        self.llm.apply(&mut scenario)?;
        let shield = self.shield.map(Into::into);
        apply_shield_and_layout(&mut scenario, shield, self.layout_seed);
        if let Some(format) = trace_format(self.trace_format.as_deref())? {
            scenario.trace.format = format;
        }
        scenario.validate()?;
        Ok(scenario)
    }

    /// Refuses unknown policies, learning policies without checkpoints and --jobs 0.
    fn check(&self) -> anyhow::Result<()> {
        for name in &self.policies {
            if lookup(name)?.needs_checkpoint() && self.checkpoint.is_none() {
                bail!(
                    "policy '{name}' needs --checkpoint-root DIR holding DIR/{name}/ from `skylane train`"
                );
            }
        }
        if self.jobs == 0 {
            bail!("--jobs must be at least 1");
        }
        self.slurm.check(self.executor, &self.out)
    }

    /// The grid the cells run, loading the resolved scenario.
    fn grid(&self, scenario: &Scenario) -> Grid {
        // Absolute, so a Slurm task finds them from wherever it starts.
        Grid {
            scenario: absolute(&self.out.join(RESOLVED_SCENARIO)),
            demand_dir: absolute(&Grid::demand_dir_of(&self.scenario)),
            policies: self.policies.clone(),
            uavs: self.uavs.0.clone(),
            stations: self.stations.0.clone(),
            episodes: self.episodes,
            seeds: self.seeds,
            seed_base: self.seed.unwrap_or(scenario.episode.seed),
            checkpoint_root: self.checkpoint.as_deref().map(absolute),
            // A run option, not a scenario setting: the one flag forwarded by name.
            extra_args: if self.llm.llm_log {
                vec!["--llm-log".into()]
            } else {
                Vec::new()
            },
            api_key: CellApiKey(scenario.agents.llm.client.api_key.clone()),
        }
    }
}

/// Writes `scenario` as a scenario file at `path` that loads back to the same scenario:
/// its SUMO paths are made absolute, as they no longer sit next to the file.
pub fn write_resolved(scenario: &Scenario, path: &Path) -> anyhow::Result<()> {
    let text =
        toml::to_string(&for_cells(scenario)).context("cannot write the resolved scenario")?;
    std::fs::write(path, text).with_context(|| format!("cannot write '{}'", path.display()))
}

/// The scenario as the cells load it: its SUMO paths absolute, as the file no longer sits
/// next to them.
fn for_cells(scenario: &Scenario) -> Scenario {
    let mut scenario = scenario.clone();
    scenario.sumo.config = absolute(&scenario.sumo.config);
    scenario.sumo.demand = scenario.sumo.demand.as_deref().map(absolute);
    scenario
}

/// What decides a cell's rows besides its own policy, UAVs, stations and seed (the
/// resumable part of a grid: more policies, counts or seeds may join it later).
#[derive(serde::Serialize)]
#[serde(rename_all = "kebab-case")] // as the flags are spelt, so a refusal names the flag
struct CellSettings<'a> {
    /// Episodes per cell.
    episodes: u64,
    /// Base seed of seed index 0.
    seed: u64,
    /// Checkpoints of the learning policies.
    checkpoint_root: Option<&'a Path>,
    /// Run options forwarded to every cell.
    run_args: &'a [String],
    /// The resolved scenario (last: TOML puts tables after plain values).
    scenario: Scenario,
}

/// The record of [`CellSettings`] for `grid` run on `scenario`.
fn cell_settings(grid: &Grid, scenario: &Scenario) -> anyhow::Result<toml::Table> {
    let settings = CellSettings {
        episodes: grid.episodes,
        seed: grid.seed_base,
        checkpoint_root: grid.checkpoint_root.as_deref(),
        run_args: &grid.extra_args,
        scenario: for_cells(scenario),
    };
    toml::Table::try_from(settings).context("cannot record the cell settings")
}

/// `path` made absolute against the working directory (unchanged if that fails).
fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// Runs `skylane eval`.
pub fn eval(args: EvalArgs) -> anyhow::Result<()> {
    let scenario = args.resolve()?;
    args.check()?;
    let grid = args.grid(&scenario);
    let cells = grid.cells()?;
    prepare_out_dir(&args.out)?;
    let settings = cell_settings(&grid, &scenario)?;
    check_cell_settings(&args.out, &settings)?;
    if !(args.executor == Executor::Slurm && args.slurm.slurm_dry_run) {
        record_cell_settings(&args.out, &settings)?;
    }
    write_resolved(&scenario, &grid.scenario)?;
    let started = Instant::now();
    let ran = match args.executor {
        Executor::Local => run_local(&grid, &args, cells.len())?,
        // Absolute, as the script names it to tasks that start elsewhere.
        Executor::Slurm if args.slurm.slurm_dry_run => {
            let job = args.slurm.job(args.jobs)?;
            return super::slurm::dry_run(&grid, &absolute(&args.out), &job);
        }
        Executor::Slurm => {
            let job = args.slurm.job(args.jobs)?;
            super::slurm::run(&grid, &absolute(&args.out), &job)?
        }
    };
    let rows = crate::eval::aggregate(&grid, &args.out)?;
    println!(
        "{} cells ({ran} run now, {} done before) in {:.1} s with {} job(s); {rows} episode rows",
        cells.len(),
        cells.len() - ran,
        started.elapsed().as_secs_f64(),
        args.jobs
    );
    println!(
        "wrote {} and {}",
        args.out.join("eval.csv").display(),
        args.out.join("summary.csv").display()
    );
    Ok(())
}

/// Runs the missing cells as local processes with a progress bar; returns how many ran.
fn run_local(grid: &Grid, args: &EvalArgs, total: usize) -> anyhow::Result<usize> {
    let bar = ProgressBar::new(total as u64).with_style(
        ProgressStyle::with_template(
            "{spinner} cell {pos}/{len} [{elapsed_precise}] eta {eta} {msg}",
        )
        .expect("static template"),
    );
    let ran = crate::eval::run_grid(grid, &args.out, args.jobs, |cell, skipped| {
        bar.set_message(format!(
            "{} {} uavs {} stations seed {}{}",
            cell.policy,
            cell.uavs,
            cell.stations,
            cell.seed,
            if skipped { " (done before)" } else { "" }
        ));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    Ok(ran)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::load_scenario;

    #[test]
    fn the_resolved_scenario_loads_back_unchanged() {
        let dir = tempfile::tempdir().unwrap();
        let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo-scenarios/aerial-highway");
        let mut scenario = load_scenario(&source, &Default::default()).unwrap();
        let flags = LlmArgs {
            llm_base_url: Some("http://flag:1/v1".into()),
            llm_timeout: Some(2.5),
            recall: Some(3),
            memory: Some(PathBuf::from("runs/m.jsonl")),
            good_reward: Some(-0.25),
            ..LlmArgs::default()
        };
        flags.apply(&mut scenario).unwrap();
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        scenario.set_demand(root.join("tests/fixtures/parade/uavs-5.rou.xml"));
        let file = dir.path().join(RESOLVED_SCENARIO);
        write_resolved(&scenario, &file).unwrap();
        let loaded = load_scenario(&file, &Default::default()).unwrap();
        let json = |s: &Scenario| serde_json::to_value(s).unwrap();
        assert_eq!(json(&loaded), json(&scenario));
        assert_eq!(loaded.agents.llm.client.base_url, "http://flag:1/v1");
    }
}
