//! The decisions an LLM may return: the UAV's transport and telecom actions and the HAPS
//! meta-action.
//!
//! These enums are local to `llm` for now. The integrator unifies `TransportAction` with the
//! crate's policy types and replaces `TelecomAction` with the `channel` crate's one.

use std::collections::BTreeSet;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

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
    fn new(kind: &'static str, value: &str) -> Self {
        const SHOWN: usize = 40;
        let value = value.chars().take(SHOWN).collect();
        Self { kind, value }
    }
}

/// Longitudinal or lateral manoeuvre of a UAV on the aerial highway.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum TransportAction {
    /// Accelerate.
    Faster,
    /// Decelerate.
    Slower,
    /// Change to the left lane.
    LaneLeft,
    /// Change to the right lane.
    LaneRight,
    /// Keep speed and lane; also the safe fallback.
    #[default]
    Idle,
}

impl TransportAction {
    /// Every transport action, in the order the prompts list them.
    pub const ALL: [Self; 5] = [
        Self::Faster,
        Self::Slower,
        Self::LaneLeft,
        Self::LaneRight,
        Self::Idle,
    ];

    /// The wire name used in prompts, tags and JSON schemas.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Faster => "FASTER",
            Self::Slower => "SLOWER",
            Self::LaneLeft => "LANE_LEFT",
            Self::LaneRight => "LANE_RIGHT",
            Self::Idle => "IDLE",
        }
    }
}

impl fmt::Display for TransportAction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for TransportAction {
    type Err = UnknownAction;

    /// Accepts the wire name in any ASCII case: small models often lower-case it, and case
    /// carries no ambiguity here. Anything else, even with extra words, is rejected.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|a| a.as_str().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownAction::new("transport action", s))
    }
}

/// Base-station association policy of a UAV (the paper's t1/t2/t3).
///
/// Placeholder until the `channel` crate's telecom action is available.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
pub enum TelecomAction {
    /// Policy t1; also the safe fallback.
    #[default]
    #[serde(rename = "t1")]
    T1,
    /// Policy t2.
    #[serde(rename = "t2")]
    T2,
    /// Policy t3.
    #[serde(rename = "t3")]
    T3,
}

impl TelecomAction {
    /// Every telecom action, in the order the prompts list them.
    pub const ALL: [Self; 3] = [Self::T1, Self::T2, Self::T3];

    /// The wire name used in prompts, tags and JSON schemas.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::T1 => "t1",
            Self::T2 => "t2",
            Self::T3 => "t3",
        }
    }
}

impl fmt::Display for TelecomAction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for TelecomAction {
    type Err = UnknownAction;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|a| a.as_str().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownAction::new("telecom action", s))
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

impl fmt::Display for UavDecision {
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
