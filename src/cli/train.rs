//! `skylane train`: a learning policy's episodes, its learning curve (train.csv) and
//! checkpoints, resumable.

use std::collections::VecDeque;
use std::path::PathBuf;

use anyhow::bail;
use indicatif::{ProgressBar, ProgressStyle};

use super::args::{LlmArgs, ScenarioArgs, train_policy_help};
use crate::policies::{self, BuildContext};
use crate::session::train::{EpisodeDone, TrainPlan, train_from};

/// How far the default greedy seeds lie from the training seeds.
const GREEDY_SEED_OFFSET: u64 = 1_000_000;

/// Arguments of `skylane train`.
#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// The scenario and its overrides.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// LLM server and memory settings.
    #[command(flatten)]
    pub llm: LlmArgs,
    /// The learning policy (help generated from the registry).
    #[arg(long, help = train_policy_help())]
    pub policy: String,
    /// Episodes to train in total (a resumed run continues up to this count).
    #[arg(long, default_value_t = 100)]
    pub episodes: u64,
    /// Cycle through this many seeds (episode e runs with seed + e mod N), so later
    /// episodes replay earlier ones' traffic and show what learning changed; 0: never repeat.
    #[arg(long, default_value_t = 0)]
    pub seed_cycle: u64,
    /// Checkpoint directory (default: OUT/checkpoint).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Save a checkpoint every this many episodes (and always after the last).
    #[arg(long, default_value_t = 10)]
    pub checkpoint_every: u64,
    /// Continue from the checkpoint instead of refusing to overwrite it.
    #[arg(long)]
    pub resume: bool,
    /// Play the greedy policy every this many episodes (0: never) and write its returns
    /// to OUT/greedy.csv: the learning curve without exploration, on the same held-out
    /// episodes each time.
    #[arg(long, default_value_t = 0)]
    pub greedy_every: u64,
    /// Greedy episodes per evaluation.
    #[arg(long, default_value_t = 10)]
    pub greedy_episodes: u64,
    /// Seed of the first greedy episode (default: the base seed + 1000000, far from the
    /// training seeds).
    #[arg(long)]
    pub greedy_seed: Option<u64>,
    /// Keep the learner of the best greedy evaluation so far (highest mean total reward)
    /// as a checkpoint in OUT/best, with OUT/best/best.json saying when; needs
    /// --greedy-every. `run --checkpoint OUT/best` flies it.
    #[arg(long)]
    pub keep_best: bool,
    /// Output directory: train.csv plus the usual traces.
    #[arg(long, default_value = "runs/train")]
    pub out: PathBuf,
}

impl TrainArgs {
    /// The checkpoint directory: --checkpoint, else OUT/checkpoint.
    fn checkpoint_dir(&self) -> PathBuf {
        self.checkpoint
            .clone()
            .unwrap_or_else(|| self.out.join("checkpoint"))
    }

    /// The training run these flags describe, from base seed `base`.
    fn plan(&self, base: u64) -> TrainPlan {
        TrainPlan {
            greedy_every: self.greedy_every,
            greedy_episodes: self.greedy_episodes,
            greedy_seed: self.greedy_seed.unwrap_or(base + GREEDY_SEED_OFFSET),
            episodes: self.episodes,
            seed_cycle: self.seed_cycle,
            checkpoint: self.checkpoint_dir(),
            checkpoint_every: self.checkpoint_every,
            out: self.out.clone(),
            llm_log: self.llm.llm_log,
            keep_best: self.keep_best.then(|| self.out.join("best")),
        }
    }
}

/// Runs `skylane train`.
pub fn train(args: TrainArgs) -> anyhow::Result<()> {
    if args.checkpoint_every == 0 {
        bail!("--checkpoint-every must be at least 1");
    }
    if args.keep_best && args.greedy_every == 0 {
        bail!("--keep-best keeps the best greedy evaluation's policy; give --greedy-every N too");
    }
    let checkpoint = args.checkpoint_dir();
    if policies::lookup(&args.policy)?.learns_by_memory() && args.llm.memory.is_some() {
        bail!(
            "--memory: train keeps {}'s memory in the checkpoint directory ({}); use --checkpoint instead",
            args.policy,
            checkpoint.display()
        );
    }
    let resolved = args.scenario.resolve(&args.llm)?;
    let context = BuildContext {
        scenario: &resolved.scenario,
        keep_raw_llm: args.llm.llm_log,
    };
    let mut policy = policies::for_training(&args.policy, &context, &checkpoint, args.resume)?;
    let first = policy.episodes_done();
    if first >= args.episodes {
        println!(
            "{} has already trained {first} episodes (--episodes {})",
            checkpoint.display(),
            args.episodes
        );
        return Ok(());
    }
    let mut progress = Progress::new(policy.name(), first, args.episodes);
    let plan = args.plan(resolved.scenario.episode.seed);
    train_from(&plan, &resolved, &mut *policy, first, &mut |done| {
        progress.episode(done)
    })?;
    progress.bar.finish_and_clear();
    println!(
        "trained {} episodes of {} ({} in total); curve {}, checkpoint {}",
        args.episodes - first,
        policy.name(),
        args.episodes,
        args.out.join("train.csv").display(),
        checkpoint.display()
    );
    Ok(())
}

/// The progress bar, with the mean reward of the last 20 episodes.
struct Progress {
    bar: ProgressBar,
    recent: VecDeque<f64>,
}

impl Progress {
    fn new(policy: &str, first: u64, episodes: u64) -> Progress {
        let bar = ProgressBar::new(episodes).with_style(
            ProgressStyle::with_template(
                "{spinner} {prefix} episode {pos}/{len} [{elapsed_precise}] eta {eta} {msg}",
            )
            .expect("static template"),
        );
        bar.set_prefix(policy.to_string());
        bar.set_position(first);
        Progress {
            bar,
            recent: VecDeque::new(),
        }
    }

    fn episode(&mut self, done: EpisodeDone) {
        self.recent.push_back(done.total_reward);
        if self.recent.len() > 20 {
            self.recent.pop_front();
        }
        let mean = self.recent.iter().sum::<f64>() / self.recent.len() as f64;
        self.bar.set_message(format!(
            "mean reward (last {}) {mean:.2}, eps {:.2}",
            self.recent.len(),
            done.epsilon,
        ));
        self.bar.inc(1);
    }
}
