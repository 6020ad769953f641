//! The joint action space of the seed paper (§Two-Dimensional Action Space).

use std::fmt;
use std::str::FromStr;

use channel::TelecomAction;
use serde::{Deserialize, Serialize};

/// highway-env's meta-actions, as the seed paper uses them for motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum TransportAction {
    /// Move to the lane on the left (SUMO lane index + 1), which is also one level up.
    LaneLeft,
    /// Keep lane and target speed.
    #[default]
    Idle,
    /// Move to the lane on the right (SUMO lane index - 1).
    LaneRight,
    /// Raise the target speed by one level.
    Faster,
    /// Lower the target speed by one level.
    Slower,
}

impl TransportAction {
    /// All five, in the paper's order.
    pub const ALL: [TransportAction; 5] = [
        TransportAction::LaneLeft,
        TransportAction::Idle,
        TransportAction::LaneRight,
        TransportAction::Faster,
        TransportAction::Slower,
    ];

    /// The name used in prompts, replies, JSON schemas and traces.
    pub const fn as_str(self) -> &'static str {
        match self {
            TransportAction::LaneLeft => "LANE_LEFT",
            TransportAction::Idle => "IDLE",
            TransportAction::LaneRight => "LANE_RIGHT",
            TransportAction::Faster => "FASTER",
            TransportAction::Slower => "SLOWER",
        }
    }
}

impl fmt::Display for TransportAction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for TransportAction {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let wanted = s.trim();
        TransportAction::ALL
            .into_iter()
            .find(|action| action.as_str().eq_ignore_ascii_case(wanted))
            .ok_or_else(|| format!("unknown transport action '{wanted}'"))
    }
}

/// One UAV's decision for one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct JointAction {
    /// Motion.
    pub transport: TransportAction,
    /// Base-station selection policy.
    pub telecom: TelecomAction,
}

impl JointAction {
    /// Size of the joint action space: 5 transport x 3 telecom.
    pub const COUNT: usize = 15;

    /// The joint action with this index in `0..COUNT` (transport-major).
    pub fn from_index(index: usize) -> JointAction {
        JointAction {
            transport: TransportAction::ALL[(index / 3) % 5],
            telecom: TelecomAction::ALL[index % 3],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for action in TransportAction::ALL {
            assert_eq!(action.as_str().parse::<TransportAction>(), Ok(action));
        }
        assert!("JUMP".parse::<TransportAction>().is_err());
    }

    #[test]
    fn joint_index_covers_every_pair_once() {
        let all: std::collections::HashSet<_> = (0..JointAction::COUNT)
            .map(JointAction::from_index)
            .collect();
        assert_eq!(all.len(), JointAction::COUNT);
    }
}
