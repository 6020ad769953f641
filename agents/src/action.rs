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

    /// Position in [`TransportAction::ALL`], the transport part of a joint index.
    pub const fn index(self) -> usize {
        match self {
            TransportAction::LaneLeft => 0,
            TransportAction::Idle => 1,
            TransportAction::LaneRight => 2,
            TransportAction::Faster => 3,
            TransportAction::Slower => 4,
        }
    }

    /// One letter per action (L, I, R, F, S), for compact masks in traces.
    pub const fn letter(self) -> char {
        match self {
            TransportAction::LaneLeft => 'L',
            TransportAction::Idle => 'I',
            TransportAction::LaneRight => 'R',
            TransportAction::Faster => 'F',
            TransportAction::Slower => 'S',
        }
    }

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

/// The transport actions one UAV may take this step, as a safety shield leaves them; the
/// telecom part of a joint action is never masked. Without a shield every action is
/// allowed ([`ActionMask::ALL`], the default).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ActionMask(u8);

impl Default for ActionMask {
    fn default() -> Self {
        ActionMask::ALL
    }
}

impl ActionMask {
    /// Every transport action allowed.
    pub const ALL: ActionMask = ActionMask(0b1_1111);
    /// No transport action allowed (a start for building a mask up).
    pub const NONE: ActionMask = ActionMask(0);

    /// Whether `action` is allowed.
    pub const fn allows(self, action: TransportAction) -> bool {
        self.0 & (1 << action.index()) != 0
    }

    /// Whether the joint action with index `index` (transport-major, see
    /// [`JointAction::from_index`]) is allowed.
    pub const fn allows_joint(self, index: usize) -> bool {
        index < JointAction::COUNT && self.0 & (1 << (index / 3)) != 0
    }

    /// This mask with `action` allowed too.
    pub const fn with(self, action: TransportAction) -> ActionMask {
        ActionMask(self.0 | (1 << action.index()))
    }

    /// Whether every action is allowed.
    pub const fn is_all(self) -> bool {
        self.0 == ActionMask::ALL.0
    }

    /// The allowed transport actions, in the paper's order.
    pub fn transports(self) -> impl Iterator<Item = TransportAction> {
        TransportAction::ALL
            .into_iter()
            .filter(move |&action| self.allows(action))
    }

    /// The allowed joint actions, ascending by index.
    pub fn joint_actions(self) -> impl Iterator<Item = JointAction> {
        (0..JointAction::COUNT)
            .filter(move |&i| self.allows_joint(i))
            .map(JointAction::from_index)
    }

    /// The mask over the 15 joint actions, bit i for joint index i (PettingZoo's
    /// `action_mask` is this as a 0/1 vector).
    pub fn joint_bits(self) -> u16 {
        (0..JointAction::COUNT)
            .filter(|&i| self.allows_joint(i))
            .fold(0, |bits, i| bits | (1 << i))
    }
}

impl Serialize for ActionMask {
    /// The allowed actions' names, as a JSON list in memories and run files.
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.transports())
    }
}

impl<'de> Deserialize<'de> for ActionMask {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let actions = Vec::<TransportAction>::deserialize(d)?;
        Ok(actions.into_iter().fold(ActionMask::NONE, ActionMask::with))
    }
}

impl fmt::Display for ActionMask {
    /// `LI-FS`: one letter per allowed action in the paper's order, `-` where masked.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for action in TransportAction::ALL {
            let c = if self.allows(action) {
                action.letter()
            } else {
                '-'
            };
            write!(f, "{c}")?;
        }
        Ok(())
    }
}

impl JointAction {
    /// Index in `0..COUNT`, the inverse of [`JointAction::from_index`].
    pub fn index(self) -> usize {
        let telecom = TelecomAction::ALL
            .iter()
            .position(|&t| t == self.telecom)
            .unwrap_or(0);
        self.transport.index() * 3 + telecom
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
        for i in 0..JointAction::COUNT {
            assert_eq!(JointAction::from_index(i).index(), i);
        }
    }

    #[test]
    fn masks_cover_whole_transport_rows() {
        let mask = ActionMask::NONE
            .with(TransportAction::Idle)
            .with(TransportAction::Slower);
        assert_eq!(mask.to_string(), "-I--S");
        assert_eq!(ActionMask::ALL.to_string(), "LIRFS");
        // IDLE is joint 3..6, SLOWER 12..15.
        assert_eq!(mask.joint_bits(), 0b111_000_000_111_000);
        assert_eq!(mask.joint_actions().count(), 6);
        assert!(mask.joint_actions().all(|a| mask.allows(a.transport)));
        assert_eq!(ActionMask::ALL.joint_bits(), (1 << 15) - 1);
    }
}
