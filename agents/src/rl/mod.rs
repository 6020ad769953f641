//! Reinforcement-learning baselines of the seed paper: DDQN, Envelope MOQ-learning and LLM+DDQN.
//!
//! * [`DdqnPolicy`] (`ddqn`): Double DQN over the 15 joint actions.
//! * [`EnvelopePolicy`] (`envelope`): Envelope multi-objective Q-learning over
//!   (transport, telecom) reward.
//! * The LLM+DDQN hybrid ([`crate::LlmDdqnPolicy`], `llm-ddqn`) reuses [`DdqnPolicy`] with
//!   [`ActionSpace::Telecom`] and `reward_weights = [0, 1]` as its telecom head.
//!
//! Both read the state encoder named by their config's `encoder` (default `rl`, i.e.
//! [`crate::features::state_vector`]; see [`crate::encoder`]) and share one network across
//! all UAVs (the UAVs are homogeneous agents).
//! Networks are small candle MLPs on the CPU; a 38→64→64→15 update takes well under a
//! millisecond, so training time is dominated by SUMO, not by learning.
//!
//! Checkpoints ([`Trainable::save_checkpoint`]) hold everything a resumed run needs to
//! continue the same learning curve: both networks, Adam moments and step, the replay
//! buffer, the RNG position and the counters. Save between episodes: transitions of an
//! unfinished step are not part of a checkpoint.
//!
//! Threading: candle's CPU matmuls split across `RAYON_NUM_THREADS` threads (default: all
//! cores), which for these tiny matrices is ~3× slower than one thread on a busy 2-core
//! machine. The harness should set `RAYON_NUM_THREADS=1` (see [`single_thread_env`]).

mod checkpoint;
mod config;
mod core;
mod ddqn;
mod envelope;
mod error;
mod net;
mod replay;

use std::path::Path;

pub use config::{ActionSpace, DdqnConfig, EnvelopeConfig, Exploration, NextActionBy, Truncation};
pub use ddqn::DdqnPolicy;
pub use envelope::{EnvelopePolicy, envelope_targets};
pub use error::RlError;

use crate::Policy;

/// A policy that learns: training/evaluation switch, progress and checkpoints.
pub trait Trainable: Policy {
    /// Training explores ε-greedily and learns from feedback; evaluation is greedy and
    /// changes nothing.
    fn set_training(&mut self, training: bool);

    /// Whether the policy is in training mode (the initial mode).
    fn is_training(&self) -> bool;

    /// Training episodes finished, including those before a resumed checkpoint.
    fn episodes_done(&self) -> u64;

    /// Counters and the latest loss, for progress bars and logs.
    fn stats(&self) -> TrainStats;

    /// Writes the full learner state to `dir`, replacing an earlier checkpoint atomically.
    fn save_checkpoint(&self, dir: &Path) -> Result<(), RlError>;

    /// Restores the state saved in `dir`; on error the policy is unchanged. The current
    /// config stays in force (a warning names settings that differ from the checkpoint's).
    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), RlError>;
}

/// Learning progress of a [`Trainable`] policy.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrainStats {
    /// Training episodes finished.
    pub episodes: u64,
    /// Training decision steps taken.
    pub decisions: u64,
    /// Transitions collected (all UAVs).
    pub transitions: u64,
    /// Gradient updates taken.
    pub updates: u64,
    /// Transitions currently in the replay buffer.
    pub replay_len: usize,
    /// Exploration rate at the current training step.
    pub epsilon: f64,
    /// Loss of the latest update in this process, if any.
    pub last_loss: Option<f64>,
}

/// What a checkpoint directory holds, read from its manifest alone.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CheckpointInfo {
    /// Policy that wrote it (`ddqn`, `envelope`).
    pub policy: String,
    /// Training episodes finished when it was saved.
    pub episodes_done: u64,
    /// Gradient updates taken when it was saved.
    pub updates: u64,
    /// Network input state length.
    pub state_len: usize,
    /// Number of discrete actions.
    pub action_count: usize,
    /// Whether this is a copy without the replay buffer ([`export_for_evaluation`]),
    /// which evaluation loads but training must not resume.
    pub replay_dropped: bool,
}

/// Whether `dir` holds a checkpoint manifest, for deciding whether `--resume` can resume.
pub fn has_checkpoint(dir: &Path) -> bool {
    checkpoint::exists(dir)
}

/// Reads a checkpoint's manifest without loading its arrays.
pub fn checkpoint_info(dir: &Path) -> Result<CheckpointInfo, RlError> {
    let m = checkpoint::read_manifest(dir)?;
    Ok(CheckpointInfo {
        policy: m.policy,
        episodes_done: m.counters.episodes,
        updates: m.counters.updates,
        state_len: m.state_len,
        action_count: m.action_count,
        replay_dropped: m.replay_dropped,
    })
}

/// Copies the checkpoint in `from` to `to` without its replay buffer: what `run` and
/// `eval` load (the weights, with the optimiser state and counters), in a few hundred KB
/// instead of the tens of MB that a full buffer takes. Training cannot resume the copy.
pub fn export_for_evaluation(from: &Path, to: &Path) -> Result<CheckpointInfo, RlError> {
    checkpoint::copy_without_replay(from, to)?;
    checkpoint_info(to)
}

/// The environment setting that makes candle's CPU kernels single-threaded, for the
/// harness to apply before it starts any thread (or to pass to child processes).
pub fn single_thread_env() -> (&'static str, &'static str) {
    ("RAYON_NUM_THREADS", "1")
}
