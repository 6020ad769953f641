//! `skylane`: co-simulation of UAV swarms on a 3D aerial highway, with SUMO for traffic
//! and a 3GPP radio model for terrestrial base stations and a HAPS.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, bail};
use bridge::{LibsumoSim, TraciSim, TrafficSim};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use skylane::scenario::{Scenario, count_uav_demand};
use skylane::sim::EpisodeRunner;
use skylane::trace::{EpisodeRow, Traces, prepare_out_dir};

/// Co-simulator for joint motion and radio control of UAV swarms on a 3D aerial highway.
///
/// SUMO moves the UAVs along a multi-lane aerial corridor (each lane is an altitude);
/// a policy picks each UAV's motion and base-station policy every decision step; a 3GPP
/// TR 36.777 radio model associates every UAV with a terrestrial base station or the HAPS.
#[derive(Parser, Debug)]
#[command(name = "skylane", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run episodes of a scenario with one policy and write CSV traces.
    ///
    /// Example: skylane run --scenario sumo-scenarios/aerial-highway --policy rule --episodes 3
    Run(RunArgs),
    /// Link-budget probe: every given UAV position against every station.
    ///
    /// Reads a CSV with columns uav,x,y,z and prints, per UAV x station, distance,
    /// elevation, antenna gain, LoS probability, path loss, received power, SINR and rate.
    /// HAPS rows use the whole HAPS bandwidth (b = 1) and full power (p = 1).
    ///
    /// Example: skylane channel --positions uavs.csv --no-fading --format csv
    Channel(ChannelArgs),
    /// Coverage map over the corridor at one altitude: best terrestrial SINR and HAPS SNR
    /// (PNG of the terrestrial layer, CSV of both and of the best station).
    ///
    /// Example: skylane coverage --altitude 100 --out runs/coverage
    Coverage(CoverageArgs),
    /// Run a grid of policies x UAV counts x station counts x seeds and summarise it.
    ///
    /// Every cell is a separate `skylane run` process; --jobs of them run in parallel.
    /// Cells already done are skipped, so an interrupted grid resumes. Writes eval.csv
    /// (one row per cell x episode) and summary.csv (means with 95% confidence intervals).
    ///
    /// Example: skylane eval --policies sumo,rule --uavs 5,20 --stations 5,10 --jobs 2
    Eval(EvalArgs),
    /// Train a learning policy (ddqn, envelope) and write its learning curve, train.csv.
    ///
    /// Checkpoints (weights, optimiser state, replay buffer, RNG state, episode counter)
    /// go to --checkpoint every --checkpoint-every episodes; --resume continues a killed or
    /// finished run from its last checkpoint up to --episodes in total, on the same curve.
    ///
    /// Example: skylane train --policy ddqn --episodes 200 --out runs/ddqn
    Train(TrainArgs),
    /// Draw the seed paper's figures as PNGs from a directory of results.
    ///
    /// Learning curves (total, transport, telecom reward, steps; moving average with a
    /// ±1 sd band) from DIR/train.csv and DIR/*/train.csv, one line per policy; and, from
    /// DIR/eval.csv, total reward, telecom reward, collision rate and steps against UAV
    /// density and against station count (mean with 95% CI).
    ///
    /// Example: skylane plot runs/eval
    Plot {
        /// Directory with train.csv files and/or eval.csv.
        dir: PathBuf,
    },
}

#[derive(clap::Args, Debug)]
struct TrainArgs {
    #[command(flatten)]
    llm: LlmArgs,
    /// Scenario directory or file.
    #[arg(long, default_value = "sumo-scenarios/aerial-highway")]
    scenario: PathBuf,
    /// Demand file replacing the scenario's.
    #[arg(long)]
    demand: Option<PathBuf>,
    /// Learning policy: ddqn, envelope, llm-ddqn, or llm-llm (which learns by growing its
    /// experience memory, kept in the checkpoint directory).
    #[arg(long)]
    policy: String,
    /// Episodes to train in total (a resumed run continues up to this count).
    #[arg(long, default_value_t = 100)]
    episodes: u64,
    /// Base seed; episode e runs with seed + e.
    #[arg(long)]
    seed: Option<u64>,
    /// Cycle through this many seeds (episode e runs with seed + e mod N), so later
    /// episodes replay earlier ones' traffic and show what learning changed; 0: never repeat.
    #[arg(long, default_value_t = 0)]
    seed_cycle: u64,
    /// Terrestrial base stations; overrides channel.n_tbs.
    #[arg(long)]
    stations: Option<usize>,
    /// Checkpoint directory (default: OUT/checkpoint).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Save a checkpoint every this many episodes (and always after the last).
    #[arg(long, default_value_t = 10)]
    checkpoint_every: u64,
    /// Continue from the checkpoint instead of refusing to overwrite it.
    #[arg(long)]
    resume: bool,
    /// Output directory: train.csv plus the usual traces.
    #[arg(long, default_value = "runs/train")]
    out: PathBuf,
}

/// Output format of the probe.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ProbeFormat {
    /// `{"stations": [...], "links": [...]}`.
    Json,
    /// The links as CSV.
    Csv,
}

#[derive(clap::Args, Debug)]
struct ChannelArgs {
    /// Scenario directory or file (its [channel] section and network are used).
    #[arg(long, default_value = "sumo-scenarios/aerial-highway")]
    scenario: PathBuf,
    /// CSV with columns uav,x,y,z (metres, network coordinates).
    #[arg(long)]
    positions: PathBuf,
    /// Use the mean HAPS fading |h|^2 = 1 instead of a Rician draw.
    #[arg(long)]
    no_fading: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = ProbeFormat::Json)]
    format: ProbeFormat,
    /// Seed of the station layout and fading; overrides the scenario's episode.seed.
    #[arg(long)]
    seed: Option<u64>,
}

#[derive(clap::Args, Debug)]
struct CoverageArgs {
    /// Scenario directory or file.
    #[arg(long, default_value = "sumo-scenarios/aerial-highway")]
    scenario: PathBuf,
    /// Altitude of the map (m).
    #[arg(long, default_value_t = 100.0)]
    altitude: f64,
    /// Grid cell size (m).
    #[arg(long, default_value_t = 20.0)]
    cell: f64,
    /// How far the map reaches to each side of the corridor (m).
    #[arg(long, default_value_t = 400.0)]
    half_width: f64,
    /// Seed of the station layout; overrides the scenario's episode.seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Output directory for coverage.png and coverage.csv.
    #[arg(long, default_value = "runs/coverage")]
    out: PathBuf,
}

/// LLM server and memory settings shared by run, train and eval; they override the
/// scenario's `[agents.llm]`, which falls back to OPENAI_BASE_URL / OPENAI_API_KEY.
#[derive(clap::Args, Debug, Clone, Default)]
struct LlmArgs {
    /// Base URL of an OpenAI-compatible server, up to /v1 (Ollama: http://localhost:11434/v1).
    #[arg(long)]
    llm_base_url: Option<String>,
    /// Model name the server serves.
    #[arg(long)]
    llm_model: Option<String>,
    /// Per-request timeout in seconds; a late reply falls back to IDLE+t1 / Idle.
    #[arg(long)]
    llm_timeout: Option<f64>,
    /// UAV experience memory (JSON Lines), loaded at start and appended to; the
    /// meta-controller's goes next to it as <stem>-meta.jsonl.
    #[arg(long)]
    memory: Option<PathBuf>,
    /// Experiences recalled per class into each prompt (the paper's 5 good and 5 bad);
    /// 0 sends no examples, the no-memory ablation.
    #[arg(long)]
    recall: Option<usize>,
    /// An experience is good when it did not collide and its reward (r_tran + r_tele of
    /// the step) is at least this; the scenario's default is 0.
    #[arg(long, allow_negative_numbers = true)]
    good_reward: Option<f64>,
    /// Write every raw LLM request and reply to OUT/llm.jsonl.
    #[arg(long)]
    llm_log: bool,
}

impl LlmArgs {
    fn apply(&self, scenario: &mut Scenario) -> anyhow::Result<()> {
        let llm = &mut scenario.agents.llm;
        if let Some(url) = &self.llm_base_url {
            llm.client.base_url = url.clone();
        }
        if let Some(model) = &self.llm_model {
            llm.client.model = model.clone();
        }
        if let Some(timeout) = self.llm_timeout {
            if !(timeout.is_finite() && timeout > 0.0) {
                bail!("--llm-timeout must be a positive number of seconds, got {timeout}");
            }
            llm.client.timeout_s = timeout;
        }
        if let Some(memory) = &self.memory {
            let stem = memory
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            llm.uav_memory = Some(memory.clone());
            llm.meta_memory = Some(memory.with_file_name(format!("{stem}-meta.jsonl")));
        }
        if let Some(k) = self.recall {
            llm.memory.k = k;
        }
        if let Some(threshold) = self.good_reward {
            if !threshold.is_finite() {
                bail!("--good-reward must be a finite number, got {threshold}");
            }
            llm.memory.good_min_reward = threshold;
        }
        Ok(())
    }

    fn as_args(&self) -> Vec<String> {
        let mut args = Vec::new();
        if let Some(url) = &self.llm_base_url {
            args.extend(["--llm-base-url".to_string(), url.clone()]);
        }
        if let Some(model) = &self.llm_model {
            args.extend(["--llm-model".to_string(), model.clone()]);
        }
        if let Some(timeout) = self.llm_timeout {
            args.extend(["--llm-timeout".to_string(), timeout.to_string()]);
        }
        if let Some(memory) = &self.memory {
            args.extend(["--memory".to_string(), memory.display().to_string()]);
        }
        if let Some(k) = self.recall {
            args.extend(["--recall".to_string(), k.to_string()]);
        }
        if let Some(threshold) = self.good_reward {
            args.extend(["--good-reward".to_string(), threshold.to_string()]);
        }
        if self.llm_log {
            args.push("--llm-log".into());
        }
        args
    }
}

#[derive(clap::Args, Debug)]
// A later flag overrides an earlier one, so scripts/run.sh's defaults can be overridden.
#[command(args_override_self = true)]
struct RunArgs {
    #[command(flatten)]
    llm: LlmArgs,
    /// Scenario directory (holding scenario.toml) or scenario file.
    #[arg(long, default_value = "sumo-scenarios/aerial-highway")]
    scenario: PathBuf,
    /// Demand file (.rou.xml) replacing the scenario's; its UAVs must use the scenario's
    /// uav vType id (`uav` by default).
    #[arg(long)]
    demand: Option<PathBuf>,
    /// Policy: sumo (SUMO's own models, no commands), random, rule, rule-meta, llm-llm
    /// (the seed paper's dual-LLM method), llm-rulemeta, rule-llmmeta, ddqn, envelope or
    /// llm-ddqn (the last three need --checkpoint).
    #[arg(long, default_value = "rule")]
    policy: String,
    /// Number of episodes; episode e uses seed + e.
    #[arg(long, default_value_t = 1)]
    episodes: u64,
    /// Base seed; overrides the scenario's episode.seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Output directory for steps.csv, haps.csv, episodes.csv and run.json.
    #[arg(long, default_value = "runs/latest")]
    out: PathBuf,
    /// Number of terrestrial base stations, laid out from the seed; overrides the
    /// scenario's channel.n_tbs.
    #[arg(long)]
    stations: Option<usize>,
    /// Checkpoint of a learning policy (ddqn, envelope), written by `skylane train`; the
    /// policy then acts greedily.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Watch the run in sumo-gui (TraCI over TCP instead of in-process libsumo).
    #[arg(long)]
    gui: bool,
}

/// A comma-separated list of counts; an empty list is left for the grid to reject.
#[derive(Clone, Debug)]
struct CountList(Vec<usize>);

fn count_list(text: &str) -> Result<CountList, String> {
    text.split(',')
        .map(str::trim)
        .filter(|part| !part.is_empty())
        .map(|part| {
            part.parse::<usize>()
                .map_err(|_| format!("'{part}' is not a whole number"))
        })
        .collect::<Result<_, _>>()
        .map(CountList)
}

#[derive(clap::Args, Debug)]
struct EvalArgs {
    #[command(flatten)]
    llm: LlmArgs,
    /// Scenario directory (must hold uavs-N.rou.xml for every --uavs value).
    #[arg(long, default_value = "sumo-scenarios/aerial-highway")]
    scenario: PathBuf,
    /// Policies to compare, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "sumo,rule,random")]
    policies: Vec<String>,
    /// UAV counts, comma-separated.
    #[arg(long, value_parser = count_list, default_value = "5,10,20,30,40")]
    uavs: CountList,
    /// Terrestrial base-station counts, comma-separated.
    #[arg(long, value_parser = count_list, default_value = "5,10,15,20")]
    stations: CountList,
    /// Episodes per cell.
    #[arg(long, default_value_t = 5)]
    episodes: u64,
    /// Seeds per policy x UAVs x stations; seed k runs from base seed + 1000 k.
    #[arg(long, default_value_t = 2)]
    seeds: u64,
    /// Base seed; overrides the scenario's episode.seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Cells run at once, each its own process with its own SUMO.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Output directory: eval.csv, summary.csv and cells/.
    #[arg(long, default_value = "runs/eval")]
    out: PathBuf,
    /// Directory holding one checkpoint per learning policy, as ROOT/ddqn, ROOT/envelope.
    #[arg(long = "checkpoint-root")]
    checkpoint: Option<PathBuf>,
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, which turns `skylane ... | head` into a panic on the next
    // print; the default action ends the process quietly, as for any Unix tool.
    // SAFETY: first statement of main, before any thread or I/O.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // candle parallelises small matmuls badly: one thread is 2-3x faster for these MLPs,
    // and candle reads the variable on every call. Set before any thread exists.
    let (variable, value) = agents::rl::single_thread_env();
    if std::env::var_os(variable).is_none() {
        // SAFETY: first statement of main, no other thread is running yet.
        unsafe { std::env::set_var(variable, value) };
    }
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run(args),
        Command::Channel(args) => probe(args),
        Command::Coverage(args) => coverage(args),
        Command::Eval(args) => eval(args),
        Command::Train(args) => train(args),
        Command::Plot { dir } => skylane::figures::plot_dir(&dir).map(|files| {
            for file in files {
                println!("wrote {}", file.display());
            }
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", one_line(&err));
            ExitCode::FAILURE
        }
    }
}

/// The whole error chain on one line.
fn one_line(err: &anyhow::Error) -> String {
    format!("{err:#}").replace('\n', " ")
}

fn run(args: RunArgs) -> anyhow::Result<()> {
    let mut scenario = scenario_with(
        &args.scenario,
        args.demand.clone(),
        args.seed,
        args.stations,
    )?;
    args.llm.apply(&mut scenario)?;
    skylane::policies::check_name(&args.policy)?;
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let mut policy = skylane::policies::for_run(
        &args.policy,
        &skylane::policies::BuildContext {
            scenario: &scenario,
            keep_raw_llm: args.llm.llm_log,
        },
        args.checkpoint.as_deref(),
    )?;
    prepare_out_dir(&args.out)?;

    let mut sim: Box<dyn TrafficSim> = if args.gui {
        Box::new(TraciSim::new(true)?)
    } else {
        Box::new(LibsumoSim::new()?)
    };
    let mut radio = radio_engine(&scenario, scenario.episode.seed)?;

    // Starting SUMO once up front rejects a bad config before any trace file exists and
    // tells run.json which SUMO ran.
    sim.start(&scenario.sumo_args(scenario.episode.seed))
        .map_err(|err| skylane::sim::sumo_context(err, &scenario))?;
    write_run_json(&args.out, &scenario, policy.name(), &*sim)?;
    let mut traces = Traces::create(&args.out)?;
    if args.llm.llm_log {
        traces = traces.with_llm_log(&args.out, false)?;
    }
    let bar = ProgressBar::new(args.episodes).with_style(
        ProgressStyle::with_template("{spinner} episode {pos}/{len} [{elapsed_precise}] {msg}")
            .expect("static template"),
    );
    let started = Instant::now();
    let mut rows = Vec::new();
    for episode in 0..args.episodes {
        let seed = scenario.episode.seed + episode;
        let mut runner = EpisodeRunner::new(&scenario, &mut *sim, &mut radio, &mut traces);
        let row = runner.run(&mut *policy, episode, seed)?;
        bar.set_message(format!("reward {:.2}", row.total_reward));
        bar.inc(1);
        rows.push(row);
    }
    bar.finish_and_clear();
    sim.close();
    print_summary(policy.name(), &rows, started.elapsed().as_secs_f64());
    println!("traces: {}", args.out.display());
    Ok(())
}

fn write_run_json(
    out: &std::path::Path,
    scenario: &Scenario,
    policy: &str,
    sim: &dyn TrafficSim,
) -> anyhow::Result<()> {
    let run = serde_json::json!({
        "skylane_version": env!("CARGO_PKG_VERSION"),
        "git_commit": env!("SKYLANE_GIT_COMMIT"),
        "backend": format!("{:?}", sim.backend()),
        "sumo_version": sim.version()?,
        "policy": policy,
        "seed": scenario.episode.seed,
        "scenario_file": scenario.path.display().to_string(),
        "scenario": scenario,
    });
    let path = out.join("run.json");
    std::fs::write(&path, serde_json::to_string_pretty(&run)?)
        .with_context(|| format!("cannot write '{}'", path.display()))
}

fn print_summary(policy: &str, rows: &[EpisodeRow], wall_s: f64) {
    let n = rows.len().max(1) as f64;
    let mean = |f: &dyn Fn(&EpisodeRow) -> f64| rows.iter().map(f).sum::<f64>() / n;
    let mut table: Vec<(&str, String)> = vec![
        ("total reward", format!("{:.3}", mean(&|r| r.total_reward))),
        (
            "mean speed (m/s)",
            format!("{:.3}", mean(&|r| r.mean_speed)),
        ),
        (
            "collisions",
            format!("{:.2}", mean(&|r| r.collisions as f64)),
        ),
        (
            "collision rate",
            format!("{:.3}", mean(&|r| r.collision_rate)),
        ),
        (
            "lane changes",
            format!("{:.2}", mean(&|r| f64::from(r.lane_changes))),
        ),
        ("steps", format!("{:.2}", mean(&|r| f64::from(r.steps)))),
        (
            "handovers",
            format!(
                "{:.2}",
                mean(&|r| f64::from(r.horizontal_handovers + r.vertical_handovers))
            ),
        ),
        ("reset (s)", format!("{:.3}", mean(&|r| r.reset_s))),
        ("wall time (s)", format!("{:.3}", mean(&|r| r.wall_s))),
    ];
    let decisions: usize = rows.iter().map(|r| r.llm_decisions).sum();
    if decisions > 0 {
        let fallbacks: usize = rows.iter().map(|r| r.llm_fallbacks).sum();
        let timed: Vec<&EpisodeRow> = rows.iter().filter(|r| r.llm_p50_ms.is_some()).collect();
        let latency = |f: fn(&EpisodeRow) -> Option<f64>| {
            timed.iter().filter_map(|r| f(r)).sum::<f64>() / timed.len().max(1) as f64
        };
        table.push((
            "LLM decisions/s",
            format!("{:.2}", decisions as f64 / wall_s.max(1e-9)),
        ));
        table.push((
            "LLM p50 latency (ms)",
            format!("{:.0}", latency(|r| r.llm_p50_ms)),
        ));
        table.push((
            "LLM p95 latency (ms)",
            format!("{:.0}", latency(|r| r.llm_p95_ms)),
        ));
        table.push((
            "LLM fallback rate",
            format!("{:.3}", fallbacks as f64 / decisions as f64),
        ));
    }
    println!(
        "policy {policy}: {} episode(s) in {wall_s:.2} s",
        rows.len()
    );
    println!("{:<22} {:>10}", "metric (mean/episode)", "value");
    for (label, value) in table {
        println!("{label:<22} {value:>10}");
    }
}

/// The scenario's stations and a radio engine over them.
fn radio_engine(scenario: &Scenario, seed: u64) -> anyhow::Result<channel::RadioEngine> {
    let corridor = scenario.corridor()?;
    let in_file =
        |err: channel::ChannelError| anyhow::anyhow!("{}: {err}", scenario.path.display());
    let stations = channel::layout_stations(&scenario.channel, &corridor, seed).map_err(in_file)?;
    channel::RadioEngine::new(scenario.channel.clone(), stations, seed).map_err(in_file)
}

#[derive(serde::Deserialize)]
struct PositionRow {
    uav: String,
    x: f64,
    y: f64,
    z: f64,
}

fn read_positions(path: &std::path::Path) -> anyhow::Result<Vec<(String, nalgebra::Point3<f64>)>> {
    let mut reader = csv::Reader::from_path(path)
        .with_context(|| format!("cannot read positions '{}'", path.display()))?;
    let mut positions = Vec::new();
    for (index, row) in reader.deserialize::<PositionRow>().enumerate() {
        let line = index + 2;
        let row = row.map_err(|err| {
            anyhow::anyhow!(
                "{}:{line}: {err} (expected columns uav,x,y,z)",
                path.display()
            )
        })?;
        if ![row.x, row.y, row.z].iter().all(|v| v.is_finite()) {
            bail!(
                "{}:{line}: position of '{}' is not finite",
                path.display(),
                row.uav
            );
        }
        positions.push((row.uav, nalgebra::Point3::new(row.x, row.y, row.z)));
    }
    if positions.is_empty() {
        bail!("{}: no positions", path.display());
    }
    Ok(positions)
}

fn probe(args: ChannelArgs) -> anyhow::Result<()> {
    let scenario = Scenario::load(&args.scenario)?;
    let positions = read_positions(&args.positions)?;
    let seed = args.seed.unwrap_or(scenario.episode.seed);
    let mut engine = radio_engine(&scenario, seed)?;
    engine.set_fading(!args.no_fading);
    let links = engine.probe(&positions);
    let stdout = std::io::stdout();
    match args.format {
        ProbeFormat::Json => {
            let stations: Vec<serde_json::Value> = engine
                .stations()
                .iter()
                .map(|s| {
                    serde_json::json!({
                        "id": s.id,
                        "kind": s.kind.to_string(),
                        "x": s.position.x,
                        "y": s.position.y,
                        "z": s.position.z,
                        "sector0_azimuth_deg": s.sector0_azimuth_deg,
                        "downtilt_deg": s.downtilt_deg,
                        "n_elements": s.n_elements,
                        "tx_power_dbm": s.tx_power_dbm,
                    })
                })
                .collect();
            serde_json::to_writer_pretty(
                stdout.lock(),
                &serde_json::json!({ "stations": stations, "links": links }),
            )?;
            println!();
        }
        ProbeFormat::Csv => {
            let mut writer = csv::Writer::from_writer(stdout.lock());
            for link in &links {
                writer.serialize(link)?;
            }
            writer.flush()?;
        }
    }
    Ok(())
}

fn coverage(args: CoverageArgs) -> anyhow::Result<()> {
    if !(args.altitude.is_finite() && args.altitude >= 0.0) {
        bail!("--altitude must be a non-negative number of metres");
    }
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(args.cell) && positive(args.half_width)) {
        bail!("--cell and --half-width must be positive");
    }
    let scenario = Scenario::load(&args.scenario)?;
    prepare_out_dir(&args.out)?;
    let seed = args.seed.unwrap_or(scenario.episode.seed);
    let engine = radio_engine(&scenario, seed)?;
    let corridor = scenario.corridor()?;
    let axis = |from: f64, to: f64| -> Vec<f64> {
        let n = ((to - from) / args.cell).floor() as usize + 1;
        (0..n).map(|i| from + args.cell * i as f64).collect()
    };
    let y_mid = corridor.start[1];
    let xs = axis(corridor.start[0], corridor.end[0]);
    let ys = axis(y_mid - args.half_width, y_mid + args.half_width);
    let csv_path = args.out.join("coverage.csv");
    let mut writer = csv::Writer::from_path(&csv_path)
        .with_context(|| format!("cannot create '{}'", csv_path.display()))?;
    writer.write_record([
        "x",
        "y",
        "z",
        "best_tbs_sinr_db",
        "haps_snr_db",
        "best_sinr_db",
    ])?;
    let mut values = vec![vec![0.0; xs.len()]; ys.len()];
    let mut haps_range = (f64::INFINITY, f64::NEG_INFINITY);
    for (iy, &y) in ys.iter().enumerate() {
        for (ix, &x) in xs.iter().enumerate() {
            let (tbs, haps) = engine.coverage_at(nalgebra::Point3::new(x, y, args.altitude));
            values[iy][ix] = tbs;
            haps_range = (haps_range.0.min(haps), haps_range.1.max(haps));
            writer.write_record(
                [x, y, args.altitude, tbs, haps, tbs.max(haps)].map(|v| v.to_string()),
            )?;
        }
    }
    writer.flush()?;
    let marks: Vec<(f64, f64)> = engine
        .stations()
        .iter()
        .filter(|s| s.kind == channel::StationKind::Tbs)
        .map(|s| (s.position.x, s.position.y))
        .collect();
    let png = args.out.join("coverage.png");
    skylane::plot::heat_map(
        &png,
        // The HAPS SNR barely varies over a few km, so the map shows the terrestrial layer
        // and the title the HAPS one.
        &format!(
            "Best terrestrial SINR at {} m (red: stations); HAPS SNR {:.1} to {:.1} dB",
            args.altitude, haps_range.0, haps_range.1
        ),
        "best TBS SINR (dB)",
        &skylane::plot::Grid { xs, ys, values },
        &marks,
    )?;
    println!("wrote {} and {}", png.display(), csv_path.display());
    Ok(())
}

fn eval(args: EvalArgs) -> anyhow::Result<()> {
    let scenario = Scenario::load(&args.scenario)?;
    for name in &args.policies {
        if skylane::policies::lookup(name)?.needs_checkpoint() && args.checkpoint.is_none() {
            bail!(
                "policy '{name}' needs --checkpoint-root DIR holding DIR/{name}/ from `skylane train`"
            );
        }
    }
    if args.jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    let grid = skylane::eval::Grid {
        scenario: args.scenario.clone(),
        policies: args.policies.clone(),
        uavs: args.uavs.0.clone(),
        stations: args.stations.0.clone(),
        episodes: args.episodes,
        seeds: args.seeds,
        seed_base: args.seed.unwrap_or(scenario.episode.seed),
        checkpoint_root: args.checkpoint.clone(),
        extra_args: args.llm.as_args(),
    };
    let cells = grid.cells()?;
    prepare_out_dir(&args.out)?;
    let bar = ProgressBar::new(cells.len() as u64).with_style(
        ProgressStyle::with_template(
            "{spinner} cell {pos}/{len} [{elapsed_precise}] eta {eta} {msg}",
        )
        .expect("static template"),
    );
    let started = Instant::now();
    let ran = skylane::eval::run_grid(&grid, &args.out, args.jobs, |cell, skipped| {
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
    let rows = skylane::eval::aggregate(&grid, &args.out)?;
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

/// Applies the overrides shared by run and train.
fn scenario_with(
    path: &std::path::Path,
    demand: Option<PathBuf>,
    seed: Option<u64>,
    stations: Option<usize>,
) -> anyhow::Result<Scenario> {
    let mut scenario = Scenario::load(path)?;
    if let Some(demand) = demand {
        if !demand.is_file() {
            bail!("--demand '{}' does not exist", demand.display());
        }
        scenario.set_demand(demand);
    }
    if let Some(seed) = seed {
        scenario.episode.seed = seed;
    }
    if let Some(stations) = stations {
        scenario.channel.n_tbs = stations;
        scenario.channel.tbs_positions = None;
        scenario.channel.tbs_azimuths_deg = None;
        scenario
            .channel
            .validate()
            .map_err(|err| anyhow::anyhow!("--stations {stations}: {err}"))?;
    }
    let demand = scenario.demand_files()?;
    if count_uav_demand(&demand, &scenario.sumo.uav_type)? == 0 {
        let names: Vec<String> = demand.iter().map(|p| p.display().to_string()).collect();
        bail!(
            "demand '{}' has no vehicles of type '{}' for skylane to control",
            names.join(","),
            scenario.sumo.uav_type
        );
    }
    Ok(scenario)
}

/// Keeps the rows of train.csv whose episode is below `episodes`, so a resumed run
/// continues the curve exactly where its checkpoint left it.
fn truncate_curve(path: &std::path::Path, episodes: u64) -> anyhow::Result<()> {
    if !path.is_file() {
        return Ok(());
    }
    let mut reader = csv::Reader::from_path(path)
        .with_context(|| format!("cannot read '{}'", path.display()))?;
    let header = reader.headers()?.clone();
    let column = header
        .iter()
        .position(|h| h == "episode")
        .with_context(|| format!("'{}' has no episode column", path.display()))?;
    let mut kept = Vec::new();
    for record in reader.records() {
        // A row cut by a kill is dropped with everything after it.
        let Ok(record) = record else { break };
        match record[column].parse::<u64>() {
            Ok(episode) if episode < episodes => kept.push(record),
            _ => break,
        }
    }
    let mut writer = csv::Writer::from_path(path)?;
    writer.write_record(&header)?;
    for record in &kept {
        writer.write_record(record)?;
    }
    writer.flush()?;
    Ok(())
}

fn train(args: TrainArgs) -> anyhow::Result<()> {
    let scenario = scenario_with(&args.scenario, args.demand, args.seed, args.stations)?;
    if args.checkpoint_every == 0 {
        bail!("--checkpoint-every must be at least 1");
    }
    let checkpoint = args
        .checkpoint
        .clone()
        .unwrap_or_else(|| args.out.join("checkpoint"));
    if skylane::policies::lookup(&args.policy)?.learns_by_memory() && args.llm.memory.is_some() {
        bail!(
            "--memory: train keeps llm-llm's memory in the checkpoint directory ({}); use --checkpoint instead",
            checkpoint.display()
        );
    }
    let mut scenario = scenario;
    args.llm.apply(&mut scenario)?;
    let mut policy = skylane::policies::for_training(
        &args.policy,
        &skylane::policies::BuildContext {
            scenario: &scenario,
            keep_raw_llm: args.llm.llm_log,
        },
        &checkpoint,
        args.resume,
    )?;
    let first = policy.episodes_done();
    if first >= args.episodes {
        println!(
            "{} has already trained {first} episodes (--episodes {})",
            checkpoint.display(),
            args.episodes
        );
        return Ok(());
    }
    prepare_out_dir(&args.out)?;
    let resumed = first > 0;
    let curve_path = args.out.join("train.csv");
    if resumed {
        truncate_curve(&curve_path, first)?;
    }
    let mut curve = skylane::trace::open_csv(&curve_path, resumed)?;
    let mut sim = LibsumoSim::new()?;
    sim.start(&scenario.sumo_args(scenario.episode.seed))
        .map_err(|err| skylane::sim::sumo_context(err, &scenario))?;
    write_run_json(&args.out, &scenario, policy.name(), &sim)?;
    let mut radio = radio_engine(&scenario, scenario.episode.seed)?;
    let mut traces = Traces::open(&args.out, resumed)?;
    if args.llm.llm_log {
        traces = traces.with_llm_log(&args.out, resumed)?;
    }
    let bar = ProgressBar::new(args.episodes).with_style(
        ProgressStyle::with_template(
            "{spinner} {prefix} episode {pos}/{len} [{elapsed_precise}] eta {eta} {msg}",
        )
        .expect("static template"),
    );
    bar.set_prefix(policy.name().to_string());
    bar.set_position(first);
    let mut recent: std::collections::VecDeque<f64> = std::collections::VecDeque::new();
    for episode in first..args.episodes {
        let offset = match args.seed_cycle {
            0 => episode,
            cycle => episode % cycle,
        };
        let seed = scenario.episode.seed + offset;
        let row = EpisodeRunner::new(&scenario, &mut sim, &mut radio, &mut traces).run(
            &mut *policy,
            episode,
            seed,
        )?;
        let stats = policy.stats();
        curve.serialize(skylane::trace::TrainRow {
            policy: policy.name().to_string(),
            episode,
            seed,
            total_reward: row.total_reward,
            transport_reward: row.transport_reward,
            telecom_reward: row.telecom_reward,
            meta_reward: row.meta_return,
            steps: row.steps,
            collisions: row.collisions,
            collision_rate: row.collision_rate,
            epsilon: stats.epsilon,
            updates: stats.updates,
            transitions: stats.transitions,
            wall_s: row.wall_s,
        })?;
        curve.flush()?;
        if (episode + 1) % args.checkpoint_every == 0 || episode + 1 == args.episodes {
            policy
                .save_checkpoint(&checkpoint)
                .with_context(|| format!("cannot save checkpoint '{}'", checkpoint.display()))?;
        }
        recent.push_back(row.total_reward);
        if recent.len() > 20 {
            recent.pop_front();
        }
        let mean = recent.iter().sum::<f64>() / recent.len() as f64;
        bar.set_message(format!(
            "mean reward (last {}) {mean:.2}, eps {:.2}",
            recent.len(),
            stats.epsilon
        ));
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!(
        "trained {} episodes of {} ({} in total); curve {}, checkpoint {}",
        args.episodes - first,
        policy.name(),
        args.episodes,
        curve_path.display(),
        checkpoint.display()
    );
    Ok(())
}
