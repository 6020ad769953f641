//! The HAPS meta-controller level: a [`MetaController`] decides Offload/Recall/Idle on
//! the slower timescale, and [`Hierarchical`] pairs one with a UAV-level policy, so the
//! two levels can be mixed for ablations (LLM UAVs with the rule meta-controller, rule
//! UAVs with the LLM one, ...).

use serde::{Deserialize, Serialize};

use crate::{HapsCommand, JointAction, Observation, Policy, StepFeedback};
use channel::StationKind;

/// Decides the HAPS command from the swarm's observation.
pub trait MetaController {
    /// Name used in policy names and traces.
    fn name(&self) -> &str;
    /// Called before each episode.
    fn begin_episode(&mut self, _episode: u64, _seed: u64) {}
    /// The command for this step.
    fn decide(&mut self, observation: &Observation) -> anyhow::Result<HapsCommand>;
    /// Outcome of the step (meta reward in `feedback.meta_reward`).
    fn feedback(&mut self, _observation: &Observation, _feedback: &StepFeedback) {}

    /// LLM decisions made since the last call, for the traces.
    fn take_decisions(&mut self) -> Vec<crate::DecisionRecord> {
        Vec::new()
    }
}

/// Parameters of [`RuleMeta`] (scenario section `[agents.rule_meta]`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct RuleMetaConfig {
    /// Recall only while the load plus the recalled UAV's expected rate stays below
    /// this fraction of the capacity, so a recall does not immediately saturate.
    pub recall_headroom: f64,
}

impl Default for RuleMetaConfig {
    fn default() -> Self {
        Self {
            recall_headroom: 0.9,
        }
    }
}

/// The seed paper's Algorithm 1 as a deterministic rule: when the HAPS load B_t exceeds
/// its capacity C, offload the attached UAV with the lowest rate; otherwise recall the
/// offloaded UAV with the lowest rate if its expected HAPS rate fits under the capacity.
#[derive(Debug, Default)]
pub struct RuleMeta {
    config: RuleMetaConfig,
}

impl RuleMeta {
    /// Name in policy names.
    pub const NAME: &'static str = "rule-meta";

    /// A rule meta-controller with these parameters.
    pub fn new(config: RuleMetaConfig) -> Self {
        Self { config }
    }
}

impl MetaController for RuleMeta {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<HapsCommand> {
        let haps = &observation.haps;
        let on_haps = |kind: Option<StationKind>| kind == Some(StationKind::Haps);
        let lowest = |mut candidates: Vec<(f64, u32)>| {
            candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            candidates.first().map(|&(_, key)| key)
        };
        if haps.load_mbps > haps.capacity_mbps {
            let attached: Vec<(f64, u32)> = observation
                .uavs
                .iter()
                .filter(|u| on_haps(u.radio.serving_kind))
                .map(|u| (u.radio.rate_mbps, u.key))
                .collect();
            return Ok(
                lowest(attached).map_or(HapsCommand::Idle, |key| HapsCommand::Offload(vec![key]))
            );
        }
        let attached: Vec<f64> = observation
            .uavs
            .iter()
            .filter(|u| on_haps(u.radio.serving_kind))
            .map(|u| u.radio.rate_mbps)
            .collect();
        // The expected rate of one more HAPS user: what the attached ones get now, or an
        // equal share of the capacity when nobody is attached.
        let expected = if attached.is_empty() {
            haps.capacity_mbps / 2.0
        } else {
            attached.iter().sum::<f64>() / attached.len() as f64
        };
        if haps.load_mbps + expected > self.config.recall_headroom * haps.capacity_mbps {
            return Ok(HapsCommand::Idle);
        }
        let offloaded: Vec<(f64, u32)> = observation
            .uavs
            .iter()
            .filter(|u| u.radio.offloaded)
            .map(|u| (u.radio.rate_mbps, u.key))
            .collect();
        Ok(lowest(offloaded).map_or(HapsCommand::Idle, |key| HapsCommand::Recall(vec![key])))
    }
}

/// A UAV-level policy and a meta-controller acting together as one policy.
pub struct Hierarchical {
    name: String,
    uavs: Box<dyn Policy>,
    meta: Box<dyn MetaController>,
}

impl Hierarchical {
    /// Pairs `uavs` with `meta` under the policy name `name`.
    pub fn new(
        name: impl Into<String>,
        uavs: Box<dyn Policy>,
        meta: Box<dyn MetaController>,
    ) -> Self {
        Self {
            name: name.into(),
            uavs,
            meta,
        }
    }
}

impl Policy for Hierarchical {
    fn name(&self) -> &str {
        &self.name
    }

    fn controls_motion(&self) -> bool {
        self.uavs.controls_motion()
    }

    fn begin_episode(&mut self, episode: u64, seed: u64) {
        self.uavs.begin_episode(episode, seed);
        self.meta.begin_episode(episode, seed);
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        self.uavs.decide(observation)
    }

    fn meta_decide(&mut self, observation: &Observation) -> anyhow::Result<HapsCommand> {
        self.meta.decide(observation)
    }

    fn feedback(&mut self, observation: &Observation, feedback: &StepFeedback) {
        self.uavs.feedback(observation, feedback);
        self.meta.feedback(observation, feedback);
    }

    fn take_decisions(&mut self) -> Vec<crate::DecisionRecord> {
        let mut records = self.meta.take_decisions();
        records.extend(self.uavs.take_decisions());
        records
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{HapsObservation, RadioObservation, UavObservation};

    fn uav(key: u32, kind: StationKind, rate: f64, offloaded: bool) -> UavObservation {
        UavObservation {
            key,
            id: format!("uav{key}"),
            x: 0.0,
            y: 0.0,
            z: 100.0,
            speed: 10.0,
            heading_deg: 90.0,
            lane_index: 2,
            lane_count: 5,
            leader_gap_m: None,
            leader_speed: None,
            target_speed: 10.0,
            radio: RadioObservation {
                serving_kind: Some(kind),
                rate_mbps: rate,
                offloaded,
                ..Default::default()
            },
        }
    }

    fn observation(load: f64, uavs: Vec<UavObservation>) -> Observation {
        Observation {
            uavs,
            haps: HapsObservation {
                load_mbps: load,
                capacity_mbps: 100.0,
                saturated: load > 100.0,
                attached: vec![],
            },
            ..Default::default()
        }
    }

    #[test]
    fn algorithm_one_offloads_the_slowest_when_saturated_and_recalls_when_room() {
        let mut rule = RuleMeta::default();
        // The paper's table plus a 5 Mbps UAV: B_t = 105 > C = 100, so the slowest attached
        // UAV (6) goes; UAV 5 at 18 Mbps is on a TBS and not a candidate.
        let saturated = observation(
            105.0,
            vec![
                uav(1, StationKind::Haps, 28.0, false),
                uav(2, StationKind::Haps, 26.0, false),
                uav(3, StationKind::Haps, 24.0, false),
                uav(4, StationKind::Haps, 22.0, false),
                uav(6, StationKind::Haps, 5.0, false),
                uav(5, StationKind::Tbs, 18.0, false),
            ],
        );
        assert_eq!(
            rule.decide(&saturated).unwrap(),
            HapsCommand::Offload(vec![6])
        );

        // 2 attached at 20 Mbps: 40 + 20 = 60 <= 90, so the slowest offloaded UAV returns.
        let room = observation(
            40.0,
            vec![
                uav(1, StationKind::Haps, 20.0, false),
                uav(2, StationKind::Haps, 20.0, false),
                uav(3, StationKind::Tbs, 12.0, true),
                uav(4, StationKind::Tbs, 9.0, true),
            ],
        );
        assert_eq!(rule.decide(&room).unwrap(), HapsCommand::Recall(vec![4]));

        // 80 + 40 > 90: no room, no recall.
        let full = observation(
            80.0,
            vec![
                uav(1, StationKind::Haps, 40.0, false),
                uav(2, StationKind::Haps, 40.0, false),
                uav(3, StationKind::Tbs, 12.0, true),
            ],
        );
        assert_eq!(rule.decide(&full).unwrap(), HapsCommand::Idle);
    }
}
