//! Errors of the RL baselines: bad configs, tensor failures and checkpoints that don't fit.

use std::path::PathBuf;

/// Everything that can go wrong building, training, saving or loading an RL policy.
#[derive(Debug, thiserror::Error)]
pub enum RlError {
    /// A hyper-parameter is out of range.
    #[error("invalid RL config: {0}")]
    InvalidConfig(String),
    /// A caller named a replay row the buffer does not hold.
    #[error("replay row {row} out of range: the buffer holds {stored} transitions")]
    ReplayRow {
        /// The row asked for.
        row: usize,
        /// Transitions in the buffer.
        stored: usize,
    },
    /// candle failed on a tensor operation.
    #[error("tensor operation failed: {0}")]
    Tensor(#[from] candle_core::Error),
    /// Reading or writing a checkpoint file failed.
    #[error("checkpoint I/O on {path}: {source}")]
    Io {
        /// The file or directory involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The directory holds no checkpoint manifest.
    #[error("no checkpoint in {0} (missing {manifest})", manifest = super::checkpoint::MANIFEST)]
    NoCheckpoint(PathBuf),
    /// The checkpoint is unreadable, truncated or fails its checksum.
    #[error("corrupt checkpoint in {path}: {reason}")]
    Corrupt {
        /// The checkpoint directory.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The checkpoint's network was trained on state vectors that meant something else.
    #[error(
        "checkpoint in {path} was trained on state layout {found}, {}; this skylane feeds layout {expected}: retrain the policy",
        crate::features::what_changed_since(*found)
    )]
    OldStateLayout {
        /// The checkpoint directory.
        path: PathBuf,
        /// The layout it was trained on.
        found: u32,
        /// The layout this build feeds.
        expected: u32,
    },
    /// The checkpoint is intact but was written for another policy or network shape.
    #[error(
        "checkpoint in {path} does not fit this policy: {what} is {found} there, {expected} here"
    )]
    Mismatch {
        /// The checkpoint directory.
        path: PathBuf,
        /// Which property differs (policy, state_len, action_count, ...).
        what: &'static str,
        /// The value this policy needs.
        expected: String,
        /// The value in the checkpoint.
        found: String,
    },
}
