//! The decisions an LLM may return: the UAV's joint decision over the crate's transport and
//! the `channel` crate's telecom actions, and the HAPS meta-action.

use std::collections::BTreeSet;
use std::fmt;

use serde::{Deserialize, Serialize};

pub use crate::action::TransportAction;
pub use channel::TelecomAction;

/// Identifier of a UAV as the prompts and the meta-controller name it.
pub type UavId = u32;

/// Error for a string that names no known action.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {kind} {value:?}")]
pub struct UnknownAction {
    /// Which action set was searched ("transport action", ...).
    pub kind: &'static str,
    /// The offending text, truncated so an attacker cannot flood logs.
    pub value: String,
}

impl UnknownAction {
    pub(crate) fn new(kind: &'static str, value: &str) -> Self {
        const SHOWN: usize = 40;
        let value = value.chars().take(SHOWN).collect();
        Self { kind, value }
    }
}

/// The joint decision of one UAV agent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct UavDecision {
    /// Motion on the highway.
    pub transport: TransportAction,
    /// Base-station policy.
    pub telecom: TelecomAction,
}

impl UavDecision {
    /// IDLE + t1, what a UAV does when its LLM reply is missing or rejected.
    pub const FALLBACK: Self = Self {
        transport: TransportAction::Idle,
        telecom: TelecomAction::T1,
    };
}

impl UavDecision {
    /// `F1` for FASTER t1: the transport's letter (F, S, L, R, I for FASTER, SLOWER,
    /// LANE_LEFT, LANE_RIGHT, IDLE) and the telecom policy's number, as the compact prompts
    /// write decisions and a `code` reply names one.
    pub fn code(&self) -> String {
        let telecom = self.telecom.as_str().trim_start_matches('t');
        format!("{}{telecom}", transport_letter(self.transport))
    }

    /// The decision a code names (`F1`, in any ASCII case, surrounding whitespace ignored).
    pub fn from_code(code: &str) -> Option<Self> {
        let mut chars = code.trim().chars();
        let (letter, digit) = (chars.next()?, chars.next()?);
        if chars.next().is_some() {
            return None;
        }
        let transport = TransportAction::ALL
            .into_iter()
            .find(|&t| transport_letter(t).eq_ignore_ascii_case(&letter))?;
        let telecom = TelecomAction::ALL
            .into_iter()
            .find(|t| t.as_str().ends_with(digit))?;
        Some(Self { transport, telecom })
    }
}

/// One letter per transport action, for decision codes.
pub fn transport_letter(action: TransportAction) -> char {
    match action {
        TransportAction::Faster => 'F',
        TransportAction::Slower => 'S',
        TransportAction::LaneLeft => 'L',
        TransportAction::LaneRight => 'R',
        TransportAction::Idle => 'I',
    }
}

impl fmt::Display for UavDecision {
    /// `SLOWER t2`: the compact reply's content, and the form prompts and traces show.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.transport, self.telecom)
    }
}

/// The HAPS meta-controller's command for one meta step.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum MetaAction {
    /// Detach these HAPS-attached UAVs to terrestrial base stations.
    Offload(BTreeSet<UavId>),
    /// Move these offloaded UAVs back to the HAPS.
    Recall(BTreeSet<UavId>),
    /// Keep every association; also the safe fallback.
    #[default]
    Idle,
}

impl fmt::Display for MetaAction {
    /// Writes the paper's notation, `Offload{4,5}`, `Recall{5}` or `Idle`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (name, ids) = match self {
            Self::Offload(ids) => ("Offload", ids),
            Self::Recall(ids) => ("Recall", ids),
            Self::Idle => return f.write_str("Idle"),
        };
        write!(f, "{name}{{")?;
        for (i, id) in ids.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            write!(f, "{id}")?;
        }
        f.write_str("}")
    }
}
