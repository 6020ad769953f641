//! Association vocabulary (telecom actions, HAPS commands, handover kinds) and the t1/t2/t3 pick.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::ChannelError;
use crate::ids::UavKey;

/// A UAV's station-selection strategy (seed paper §Two-Dimensional Action Space).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TelecomAction {
    /// Largest weighted rate WR with the handover coefficient μ (eq. 12).
    #[default]
    T1,
    /// Rank by WR with μ = 0 and take the first station that is not saturated.
    T2,
    /// Largest instantaneous rate R.
    T3,
}

impl TelecomAction {
    /// All actions in index order, for action spaces.
    pub const ALL: [TelecomAction; 3] = [Self::T1, Self::T2, Self::T3];

    /// The name used in prompts, replies and traces.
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
    type Err = ChannelError;
    /// Accepts t1/t2/t3 in any case, surrounding whitespace ignored.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "t1" => Ok(Self::T1),
            "t2" => Ok(Self::T2),
            "t3" => Ok(Self::T3),
            _ => Err(ChannelError::UnknownTelecomAction(s.to_owned())),
        }
    }
}

/// The HAPS meta-controller's action for one step; ids are UAV keys.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum HapsCommand {
    /// Change nothing.
    #[default]
    Idle,
    /// Move these UAVs off the HAPS and bar them from it until recalled.
    Offload(Vec<UavKey>),
    /// Lift the bar on these UAVs and move them onto the HAPS (room permitting).
    Recall(Vec<UavKey>),
}

impl fmt::Display for HapsCommand {
    /// "Idle", "Offload{3,4}", "Recall{1}".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (name, ids) = match self {
            Self::Idle => return f.write_str("Idle"),
            Self::Offload(ids) => ("Offload", ids),
            Self::Recall(ids) => ("Recall", ids),
        };
        write!(f, "{name}{{")?;
        for (n, id) in ids.iter().enumerate() {
            if n > 0 {
                f.write_str(",")?;
            }
            write!(f, "{id}")?;
        }
        f.write_str("}")
    }
}

/// What kind of handover a UAV made this step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HandoverKind {
    /// Same station as last step (or no link on either side).
    #[default]
    None,
    /// TBS → another TBS.
    Horizontal,
    /// TBS ↔ HAPS.
    Vertical,
}

impl fmt::Display for HandoverKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::None => "none",
            Self::Horizontal => "horizontal",
            Self::Vertical => "vertical",
        })
    }
}

/// One station a UAV may join this step, with the metrics each action ranks by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Candidate {
    pub(crate) station: usize,
    /// Instantaneous rate R if the UAV joins (for the HAPS, with its share b = 1/n_H).
    pub(crate) rate: f64,
    /// WR = R / min(Q, n) · (1 − μ) (eq. 12).
    pub(crate) wr: f64,
    /// WR with μ = 0, t2's ranking.
    pub(crate) wr_no_mu: f64,
    /// Joining would push the station's load past its capacity (only the HAPS has one).
    pub(crate) saturated: bool,
}

/// Weighted rate WR = R / min(Q, n) · (1 − μ), with n counting the UAVs on the station including this one (eq. 12).
pub(crate) fn weighted_rate(rate_mbps: f64, quota: u32, n: u32, mu: f64) -> f64 {
    rate_mbps / f64::from(quota.min(n).max(1)) * (1.0 - mu)
}

/// First candidate maximising `key` among those passing `keep`; ties go to the earlier (lower id).
fn argmax(
    cands: &[Candidate],
    keep: impl Fn(&Candidate) -> bool,
    key: impl Fn(&Candidate) -> f64,
) -> Option<usize> {
    let mut best: Option<&Candidate> = None;
    for c in cands.iter().filter(|c| keep(c)) {
        if best.is_none_or(|b| key(c) > key(b)) {
            best = Some(c);
        }
    }
    best.map(|c| c.station)
}

/// The station `action` picks among `cands`, or `None` when there is no candidate (outage).
pub(crate) fn choose(action: TelecomAction, cands: &[Candidate]) -> Option<usize> {
    match action {
        TelecomAction::T1 => argmax(cands, |_| true, |c| c.wr),
        // Walking the μ = 0 ranking and skipping saturated stations is the argmax over the
        // unsaturated ones; if every candidate is saturated, keep the top one rather than drop the link.
        TelecomAction::T2 => argmax(cands, |c| !c.saturated, |c| c.wr_no_mu)
            .or_else(|| argmax(cands, |_| true, |c| c.wr_no_mu)),
        TelecomAction::T3 => argmax(cands, |_| true, |c| c.rate),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_and_parse() {
        assert_eq!(TelecomAction::T2.to_string(), "t2");
        assert_eq!(" T3 ".parse::<TelecomAction>().unwrap(), TelecomAction::T3);
        assert_eq!("t1".parse::<TelecomAction>().unwrap(), TelecomAction::T1);
        let e = "t4".parse::<TelecomAction>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown telecom action \"t4\", expected t1, t2 or t3"
        );
        assert_eq!(
            TelecomAction::ALL.map(|a| a.to_string()),
            ["t1", "t2", "t3"]
        );
        assert_eq!(
            HapsCommand::Offload(vec![UavKey(3), UavKey(4)]).to_string(),
            "Offload{3,4}"
        );
        assert_eq!(
            HapsCommand::Recall(vec![UavKey(1)]).to_string(),
            "Recall{1}"
        );
        assert_eq!(HapsCommand::default().to_string(), "Idle");
        assert_eq!(HapsCommand::Offload(vec![]).to_string(), "Offload{}");
        assert_eq!(HandoverKind::Vertical.to_string(), "vertical");
        assert_eq!(HandoverKind::default().to_string(), "none");
    }

    #[test]
    fn t1_t2_t3_pick_differently() {
        // UAV currently on TBS A (μ = 0); TBS B is a horizontal switch (μ = 0.2); the HAPS a
        // vertical one (μ = 0.5) and joining would saturate it. All three alone on their station (n = 1).
        //   A: R = 40 → WR = 40/1·1.0 = 40, WR₀ = 40
        //   B: R = 45 → WR = 45/1·0.8 = 36, WR₀ = 45
        //   H: R = 70 → WR = 70/1·0.5 = 35, WR₀ = 70, saturated
        // t1 = argmax WR = A; t2 ranks H(70) > B(45) > A(40), H is saturated → B; t3 = argmax R = H.
        let c = |station, rate: f64, mu: f64, saturated| Candidate {
            station,
            rate,
            wr: rate * (1.0 - mu),
            wr_no_mu: rate,
            saturated,
        };
        let cands = [
            c(0, 40.0, 0.0, false),
            c(1, 45.0, 0.2, false),
            c(2, 70.0, 0.5, true),
        ];
        assert_eq!(choose(TelecomAction::T1, &cands), Some(0));
        assert_eq!(choose(TelecomAction::T2, &cands), Some(1));
        assert_eq!(choose(TelecomAction::T3, &cands), Some(2));
        // Only a saturated HAPS left: t2 keeps it rather than dropping the link.
        assert_eq!(choose(TelecomAction::T2, &cands[2..]), Some(2));
        // No candidate at all: outage for every action.
        for a in TelecomAction::ALL {
            assert_eq!(choose(a, &[]), None);
        }
    }

    #[test]
    fn weighted_rate_by_hand() {
        // R = 30 Mbps on a TBS (Q = 3) that would serve 2 UAVs including j, switching TBS→TBS
        // (μ = 0.2): WR = 30 / min(3, 2) · (1 − 0.2) = 15 · 0.8 = 12 Mbps.
        assert!((weighted_rate(30.0, 3, 2, 0.2) - 12.0).abs() < 1e-12);
        // n above the quota is capped by min(Q, n): 30 / min(3, 5) = 10.
        assert!((weighted_rate(30.0, 3, 5, 0.0) - 10.0).abs() < 1e-12);
        // Staying (μ = 0) alone: WR = R.
        assert_eq!(weighted_rate(30.0, 3, 1, 0.0), 30.0);
    }

    #[test]
    fn ties_go_to_the_lower_station_id() {
        let c = |station| Candidate {
            station,
            rate: 10.0,
            wr: 10.0,
            wr_no_mu: 10.0,
            saturated: false,
        };
        assert_eq!(choose(TelecomAction::T1, &[c(2), c(5)]), Some(2));
    }
}
