//! The HAPS meta-controller level: a [`MetaController`] decides Offload/Recall/Idle on
//! the slower timescale, and [`Hierarchical`] pairs one with a UAV-level policy, so the
//! two levels can be mixed for ablations (LLM UAVs with the rule meta-controller, rule
//! UAVs with the LLM one, ...).

use serde::{Deserialize, Serialize};

use crate::{
    DecisionLog, DecisionRecord, HapsCommand, JointAction, Observation, Policy, StepFeedback,
    UavKey,
};
use channel::StationKind;

/// Decides the HAPS command from the swarm's observation.
pub trait MetaController {
    /// Name used in policy names and traces.
    fn name(&self) -> &str;
    /// Called before each episode.
    fn begin_episode(&mut self, _episode: u64, _seed: u64) {}
    /// The command for this step.
    fn decide(&mut self, observation: &Observation) -> anyhow::Result<HapsCommand>;
    /// Outcome of the step (meta reward in `feedback.meta_reward`); an error stops the run.
    fn feedback(
        &mut self,
        _observation: &Observation,
        _feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        Ok(())
    }

    /// Where the controller's decision records come from, for controllers that keep them.
    fn decision_log(&mut self) -> Option<&mut dyn DecisionLog> {
        None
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
        let lowest = |mut candidates: Vec<(f64, UavKey)>| {
            candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            candidates.first().map(|&(_, key)| key)
        };
        if haps.load_mbps > haps.capacity_mbps {
            let attached: Vec<(f64, UavKey)> = observation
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
        let offloaded: Vec<(f64, UavKey)> = observation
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

    fn feedback(
        &mut self,
        observation: &Observation,
        feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        self.uavs.feedback(observation, feedback)?;
        self.meta.feedback(observation, feedback)
    }

    fn decision_log(&mut self) -> Option<&mut dyn DecisionLog> {
        let keeps = self.meta.decision_log().is_some() || self.uavs.decision_log().is_some();
        keeps.then_some(self as &mut dyn DecisionLog)
    }
}

/// Meta-controller records first, then the UAVs', as the meta decision comes first.
impl DecisionLog for Hierarchical {
    fn take_decisions(&mut self) -> Vec<DecisionRecord> {
        let mut records = take(self.meta.decision_log());
        records.extend(take(self.uavs.decision_log()));
        records
    }
}

fn take(log: Option<&mut dyn DecisionLog>) -> Vec<DecisionRecord> {
    log.map(|log| log.take_decisions()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{HapsObservation, RadioObservation, UavObservation};

    fn uav(key: u32, kind: StationKind, rate: f64, offloaded: bool) -> UavObservation {
        UavObservation {
            key: UavKey(key),
            id: format!("uav{key}"),
            x: 0.0,
            y: 0.0,
            z: 100.0,
            speed: 10.0,
            vertical_speed_mps: 0.0,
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
            allowed: Default::default(),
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

    /// A policy and meta-controller that keeps one record and hands it out once.
    struct Logged(Vec<DecisionRecord>);

    impl Logged {
        fn with(action: &str) -> Self {
            Self(vec![DecisionRecord {
                level: crate::DecisionLevel::Uav,
                key: None,
                uav: String::new(),
                action: action.into(),
                fell_back: false,
                reason: String::new(),
                latency_ms: 0.0,
                queued_ms: 0.0,
                attempts: 1,
                prompt_tokens: None,
                completion_tokens: None,
                cached_tokens: None,
                uncached_tokens: None,
                from_cache: false,
                raw: None,
            }])
        }
    }

    impl DecisionLog for Logged {
        fn take_decisions(&mut self) -> Vec<DecisionRecord> {
            std::mem::take(&mut self.0)
        }
    }

    impl Policy for Logged {
        fn name(&self) -> &str {
            "logged"
        }
        fn decide(&mut self, o: &Observation) -> anyhow::Result<Vec<JointAction>> {
            Ok(vec![JointAction::default(); o.uavs.len()])
        }
        fn decision_log(&mut self) -> Option<&mut dyn DecisionLog> {
            Some(self)
        }
    }

    impl MetaController for Logged {
        fn name(&self) -> &str {
            "logged"
        }
        fn decide(&mut self, _o: &Observation) -> anyhow::Result<HapsCommand> {
            Ok(HapsCommand::Idle)
        }
        fn decision_log(&mut self) -> Option<&mut dyn DecisionLog> {
            Some(self)
        }
    }

    #[test]
    fn hierarchical_logs_meta_records_first() {
        let mut both = Hierarchical::new(
            "h",
            Box::new(Logged::with("uav")),
            Box::new(Logged::with("meta")),
        );
        let log = both.decision_log().expect("both levels keep records");
        let actions: Vec<String> = log.take_decisions().into_iter().map(|r| r.action).collect();
        assert_eq!(actions, ["meta", "uav"]);
        let mut rules = Hierarchical::new(
            "r",
            Box::new(crate::RulePolicy::new(Default::default())),
            Box::new(RuleMeta::default()),
        );
        assert!(rules.decision_log().is_none());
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
            HapsCommand::Offload(vec![UavKey(6)])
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
        assert_eq!(
            rule.decide(&room).unwrap(),
            HapsCommand::Recall(vec![UavKey(4)])
        );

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
