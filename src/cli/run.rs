//! `skylane run`: episodes of one policy, with CSV traces and a summary table.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;

use super::args::{LlmArgs, ScenarioArgs, checkpoint_help, run_policy_help};
use super::progress::RunProgress;
use crate::policies::{self, BuildContext};
use crate::session::{Session, SessionOptions};
use crate::sim::EpisodeRunner;

/// Arguments of `skylane run`.
#[derive(clap::Args, Debug)]
// A later flag overrides an earlier one, so scripts/run.sh's defaults can be overridden.
#[command(args_override_self = true)]
pub struct RunArgs {
    /// The scenario and its overrides.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// LLM server and memory settings.
    #[command(flatten)]
    pub llm: LlmArgs,
    /// The policy (help generated from the registry).
    #[arg(long, default_value = "rule", help = "Policy (the list: skylane run --help)", long_help = run_policy_help())]
    pub policy: String,
    /// Number of episodes; episode e uses seed + e.
    #[arg(long, default_value_t = 1)]
    pub episodes: u64,
    /// Output directory for steps.csv, haps.csv, episodes.csv, decisions.csv and run.json.
    #[arg(long, default_value = "runs/latest")]
    pub out: PathBuf,
    /// Checkpoint of a learning policy (help generated from the registry).
    #[arg(long, help = checkpoint_help())]
    pub checkpoint: Option<PathBuf>,
    /// Watch the run in sumo-gui (TraCI over TCP instead of in-process libsumo).
    #[arg(long)]
    pub gui: bool,
}

/// Runs `skylane run`.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let resolved = args.scenario.resolve(&args.llm)?;
    let scenario = &resolved.scenario;
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let context = BuildContext {
        scenario,
        keep_raw_llm: args.llm.llm_log,
    };
    let mut policy = policies::for_run(&args.policy, &context, args.checkpoint.as_deref())?;
    let options = SessionOptions {
        out: &args.out,
        gui: args.gui,
        append: false,
        llm_log: args.llm.llm_log,
    };
    let mut session = Session::open(&resolved, policy.name(), options)?;
    let mut progress = RunProgress::new(args.episodes, scenario.episode.steps);
    let started = Instant::now();
    let mut rows = Vec::new();
    for episode in 0..args.episodes {
        let seed = scenario.episode.seed + episode;
        let mut traces = progress.around(&mut session.traces);
        let mut runner = EpisodeRunner::new(
            scenario,
            &resolved.traffic,
            &mut *session.sim,
            &mut session.radio,
            &mut traces,
        );
        let row = runner.run(&mut *policy, episode, seed)?;
        progress.episode_done(row.total_reward);
        rows.push(row);
    }
    progress.finish();
    session.sim.close();
    super::summary::print(policy.name(), &rows, started.elapsed().as_secs_f64());
    println!("traces: {}", args.out.display());
    Ok(())
}
