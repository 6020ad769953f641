//! `skylane train`: a learning policy's episodes, its learning curve (train.csv) and
//! checkpoints, resumable.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use agents::rl::Trainable;
use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};

use super::args::{LlmArgs, ScenarioArgs, train_policy_help};
use super::config::Resolved;
use super::session::{Session, SessionOptions};
use crate::policies::{self, BuildContext};
use crate::trace::{EpisodeRow, TrainRow};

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

    /// The seed of `episode`, cycling through --seed-cycle seeds when set.
    fn seed(&self, base: u64, episode: u64) -> u64 {
        base + match self.seed_cycle {
            0 => episode,
            cycle => episode % cycle,
        }
    }
}

/// Runs `skylane train`.
pub fn train(args: TrainArgs) -> anyhow::Result<()> {
    if args.checkpoint_every == 0 {
        bail!("--checkpoint-every must be at least 1");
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
    train_from(&args, &resolved, &mut *policy, first)?;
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

/// Trains episodes `first..args.episodes`, appending to the traces and the curve of a
/// resumed run.
fn train_from(
    args: &TrainArgs,
    resolved: &Resolved,
    policy: &mut dyn Trainable,
    first: u64,
) -> anyhow::Result<()> {
    let scenario = &resolved.scenario;
    let resumed = first > 0;
    let options = SessionOptions {
        out: &args.out,
        gui: false,
        append: resumed,
        llm_log: args.llm.llm_log,
    };
    let mut session = Session::open(resolved, policy.name(), options)?;
    let curve_path = args.out.join("train.csv");
    if resumed {
        truncate_curve(&curve_path, first)?;
    }
    let mut curve = crate::trace::open_csv(&curve_path, resumed)?;
    let checkpoint = args.checkpoint_dir();
    let mut progress = Progress::new(policy.name(), first, args.episodes);
    for episode in first..args.episodes {
        let seed = args.seed(scenario.episode.seed, episode);
        let row = session.runner(scenario).run(&mut *policy, episode, seed)?;
        let point = curve_row(policy, episode, seed, &row);
        let epsilon = point.epsilon;
        curve.serialize(point)?;
        curve.flush()?;
        if (episode + 1) % args.checkpoint_every == 0 || episode + 1 == args.episodes {
            policy
                .save_checkpoint(&checkpoint)
                .with_context(|| format!("cannot save checkpoint '{}'", checkpoint.display()))?;
        }
        progress.episode(row.total_reward, epsilon);
    }
    progress.bar.finish_and_clear();
    Ok(())
}

/// The learning-curve row of one episode.
fn curve_row(policy: &dyn Trainable, episode: u64, seed: u64, row: &EpisodeRow) -> TrainRow {
    let stats = policy.stats();
    TrainRow {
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
    }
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

    fn episode(&mut self, reward: f64, epsilon: f64) {
        self.recent.push_back(reward);
        if self.recent.len() > 20 {
            self.recent.pop_front();
        }
        let mean = self.recent.iter().sum::<f64>() / self.recent.len() as f64;
        self.bar.set_message(format!(
            "mean reward (last {}) {mean:.2}, eps {epsilon:.2}",
            self.recent.len(),
        ));
        self.bar.inc(1);
    }
}

/// Keeps the rows of train.csv whose episode is below `episodes`, so a resumed run
/// continues the curve exactly where its checkpoint left it.
fn truncate_curve(path: &Path, episodes: u64) -> anyhow::Result<()> {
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
