//! Errors raised while loading a scenario or building the engine, never mid-run.

/// Why a `[channel]` configuration, a station list or a corridor was rejected.
#[derive(thiserror::Error, Debug, Clone, PartialEq)]
pub enum ChannelError {
    /// A `[channel]` field is out of range; the message names the field as it is spelled in the scenario.
    #[error("channel.{field} {requirement}, got {got}")]
    InvalidConfig {
        /// Dotted field path below `channel.`, e.g. `quota_tbs` or `tbs_positions[2]`.
        field: String,
        /// What the field must satisfy, e.g. "must be at least 1".
        requirement: String,
        /// The offending value as written.
        got: String,
    },
    /// A station handed to the engine is unusable (bad id order, non-finite position, ...).
    #[error("station {id}: {reason}")]
    InvalidStation {
        /// Index of the station in the list.
        id: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The roads the stations are laid along are degenerate or not finite.
    #[error("the roads {reason}")]
    InvalidCorridor {
        /// What is wrong with it.
        reason: String,
    },
    /// A telecom action string other than t1, t2 or t3.
    #[error("unknown telecom action {0:?}, expected t1, t2 or t3")]
    UnknownTelecomAction(String),
}

impl ChannelError {
    /// Shorthand for [`ChannelError::InvalidConfig`].
    pub(crate) fn config(field: impl Into<String>, requirement: &str, got: impl ToString) -> Self {
        Self::InvalidConfig {
            field: field.into(),
            requirement: requirement.to_owned(),
            got: got.to_string(),
        }
    }
}
