//! The training loop: a learning policy's episodes over one session, its learning curve
//! (`train.csv`) and its checkpoints, resumable after a kill.

use std::path::{Path, PathBuf};

use agents::rl::Trainable;
use anyhow::Context;
use serde::Serialize;

use super::{Resolved, Session, SessionOptions};
use crate::sim::EpisodeRow;

/// One training episode (`train.csv`): the learning curve.
#[derive(Clone, Debug, Serialize)]
pub struct TrainRow {
    /// Policy name.
    pub policy: String,
    /// Episode index, counting from the first episode the policy ever trained.
    pub episode: u64,
    /// Seed of the episode.
    pub seed: u64,
    /// Sum over steps of the mean over UAVs of r_tran + r_tele.
    pub total_reward: f64,
    /// Transport part of the total.
    pub transport_reward: f64,
    /// Telecom part of the total.
    pub telecom_reward: f64,
    /// Sum of r_meta over steps.
    pub meta_reward: f64,
    /// Decision steps run.
    pub steps: u32,
    /// Collision events.
    pub collisions: usize,
    /// collided UAVs / UAVs.
    pub collision_rate: f64,
    /// Exploration rate after the episode.
    pub epsilon: f64,
    /// Gradient updates so far.
    pub updates: u64,
    /// Experiences collected so far: replay transitions, or memory entries for `llm-llm`.
    pub transitions: u64,
    /// Wall time of the episode, learning included (s).
    pub wall_s: f64,
}

/// How a training run goes: how far, on which seeds, where its curve and checkpoints go.
#[derive(Clone, Debug)]
pub struct TrainPlan {
    /// Episodes to train in total (a resumed run continues up to this count).
    pub episodes: u64,
    /// Cycle through this many seeds (episode e runs with seed + e mod N); 0 never repeats.
    pub seed_cycle: u64,
    /// The checkpoint directory.
    pub checkpoint: PathBuf,
    /// Save a checkpoint every this many episodes (and always after the last).
    pub checkpoint_every: u64,
    /// Output directory: train.csv plus the usual traces.
    pub out: PathBuf,
    /// Also write every raw LLM request and reply to OUT/llm.jsonl.
    pub llm_log: bool,
}

impl TrainPlan {
    /// The seed of `episode`, cycling through `seed_cycle` seeds when set.
    pub fn seed(&self, base: u64, episode: u64) -> u64 {
        base + match self.seed_cycle {
            0 => episode,
            cycle => episode % cycle,
        }
    }
}

/// One trained episode, as a progress display shows it.
#[derive(Clone, Copy, Debug)]
pub struct EpisodeDone {
    /// Episode index.
    pub episode: u64,
    /// Its total reward.
    pub total_reward: f64,
    /// The exploration rate after it.
    pub epsilon: f64,
}

/// Trains episodes `first..plan.episodes`, appending to the traces and the curve of a
/// resumed run; `on_episode` hears of each episode once its row and checkpoint are
/// written.
pub fn train_from(
    plan: &TrainPlan,
    resolved: &Resolved,
    policy: &mut dyn Trainable,
    first: u64,
    on_episode: &mut dyn FnMut(EpisodeDone),
) -> anyhow::Result<()> {
    let scenario = &resolved.scenario;
    let resumed = first > 0;
    let options = SessionOptions {
        out: &plan.out,
        gui: false,
        append: resumed,
        llm_log: plan.llm_log,
    };
    let mut session = Session::open(resolved, policy.name(), options)?;
    let curve_path = plan.out.join("train.csv");
    if resumed {
        truncate_curve(&curve_path, first)?;
    }
    let mut curve = crate::trace::open_csv(&curve_path, resumed)?;
    for episode in first..plan.episodes {
        let seed = plan.seed(scenario.episode.seed, episode);
        let row = session.runner(resolved).run(&mut *policy, episode, seed)?;
        let point = curve_row(policy, episode, seed, &row);
        let epsilon = point.epsilon;
        curve.serialize(point)?;
        curve.flush()?;
        if (episode + 1) % plan.checkpoint_every == 0 || episode + 1 == plan.episodes {
            policy.save_checkpoint(&plan.checkpoint).with_context(|| {
                format!("cannot save checkpoint '{}'", plan.checkpoint.display())
            })?;
        }
        on_episode(EpisodeDone {
            episode,
            total_reward: row.total_reward,
            epsilon,
        });
    }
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
