//! Policies that need no model: the SUMO reference, a seeded random policy and a
//! time-gap rule.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::{JointAction, Observation, Policy, TelecomAction, TransportAction, UavObservation};

/// Sends no commands: SUMO's IDM and LC2013 drive. The reference for every method.
#[derive(Debug, Default)]
pub struct SumoPolicy;

impl Policy for SumoPolicy {
    fn name(&self) -> &str {
        "sumo"
    }

    fn controls_motion(&self) -> bool {
        false
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        Ok(vec![JointAction::default(); observation.uavs.len()])
    }
}

/// Uniform over the 15 joint actions, reseeded from each episode's seed.
#[derive(Debug)]
pub struct RandomPolicy {
    rng: ChaCha8Rng,
}

impl RandomPolicy {
    /// A random policy with an initial seed (replaced at each episode start).
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl Policy for RandomPolicy {
    fn name(&self) -> &str {
        "random"
    }

    fn begin_episode(&mut self, _episode: u64, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        Ok(observation
            .uavs
            .iter()
            .map(|_| JointAction::from_index(self.rng.random_range(0..JointAction::COUNT)))
            .collect())
    }
}

/// Parameters of [`RulePolicy`] (scenario section `[agents.rule]`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct RuleConfig {
    /// Time gap to keep to the leader (s); closer than this, the UAV overtakes or slows.
    pub time_gap_s: f64,
    /// Gap kept even at standstill (m).
    pub standstill_gap_m: f64,
    /// Free space needed ahead in the target lane to change into it (m).
    pub lane_clear_ahead_m: f64,
    /// Free space needed behind in the target lane to change into it (m).
    pub lane_clear_behind_m: f64,
}

impl Default for RuleConfig {
    fn default() -> Self {
        Self {
            time_gap_s: 2.0,
            standstill_gap_m: 10.0,
            lane_clear_ahead_m: 40.0,
            lane_clear_behind_m: 25.0,
        }
    }
}

/// Keeps a time gap and overtakes slower leaders when the neighbouring lane is clear.
#[derive(Debug)]
pub struct RulePolicy {
    config: RuleConfig,
}

impl RulePolicy {
    /// A rule policy with these parameters.
    pub fn new(config: RuleConfig) -> Self {
        Self { config }
    }

    fn lane_is_clear(&self, observation: &Observation, ego: &UavObservation, lane: i32) -> bool {
        observation.uavs.iter().all(|other| {
            other.key == ego.key
                || other.lane_index != lane
                || other.x > ego.x + self.config.lane_clear_ahead_m
                || other.x < ego.x - self.config.lane_clear_behind_m
        })
    }

    fn choose(&self, observation: &Observation, ego: &UavObservation) -> TransportAction {
        let levels = &observation.speed_levels;
        let safe_gap = self.config.standstill_gap_m + self.config.time_gap_s * ego.speed;
        let too_close = ego.leader_gap_m.is_some_and(|gap| gap < safe_gap);
        if too_close {
            let leader_slower = ego
                .leader_speed
                .is_none_or(|leader| leader < ego.target_speed);
            if leader_slower {
                for lane in [ego.lane_index + 1, ego.lane_index - 1] {
                    if (0..ego.lane_count).contains(&lane)
                        && self.lane_is_clear(observation, ego, lane)
                    {
                        return if lane > ego.lane_index {
                            TransportAction::LaneLeft
                        } else {
                            TransportAction::LaneRight
                        };
                    }
                }
            }
            let lowest = levels.first().copied().unwrap_or(0.0);
            return if ego.target_speed > lowest {
                TransportAction::Slower
            } else {
                TransportAction::Idle
            };
        }
        // Speed up only with room for the faster speed's gap too.
        let highest = levels.last().copied().unwrap_or(ego.target_speed);
        let next_speed = levels
            .iter()
            .copied()
            .find(|&level| level > ego.target_speed)
            .unwrap_or(highest);
        let room = ego.leader_gap_m.is_none_or(|gap| {
            gap > self.config.standstill_gap_m + self.config.time_gap_s * next_speed
        });
        if ego.target_speed < highest && room {
            TransportAction::Faster
        } else {
            TransportAction::Idle
        }
    }
}

impl Policy for RulePolicy {
    fn name(&self) -> &str {
        "rule"
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        Ok(observation
            .uavs
            .iter()
            .map(|ego| JointAction {
                transport: self.choose(observation, ego),
                telecom: TelecomAction::T1,
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uav(key: u32, x: f64, lane: i32, speed: f64) -> UavObservation {
        UavObservation {
            key: crate::UavKey(key),
            id: format!("uav{key}"),
            x,
            y: 0.0,
            z: 0.0,
            speed,
            vertical_speed_mps: 0.0,
            heading_deg: 90.0,
            lane_index: lane,
            lane_count: 5,
            leader_gap_m: None,
            leader_speed: None,
            target_speed: speed,
            radio: Default::default(),
            allowed: Default::default(),
        }
    }

    fn observation(uavs: Vec<UavObservation>) -> Observation {
        Observation {
            speed_levels: vec![5.0, 10.0, 15.0, 20.0],
            speed_range: (5.0, 20.0),
            uavs,
            ..Default::default()
        }
    }

    #[test]
    fn rule_speeds_up_on_an_empty_road_and_holds_at_the_top() {
        let obs = observation(vec![uav(0, 0.0, 2, 10.0), uav(1, 500.0, 0, 20.0)]);
        let actions = RulePolicy::new(RuleConfig::default()).decide(&obs).unwrap();
        assert_eq!(actions[0].transport, TransportAction::Faster);
        assert_eq!(actions[1].transport, TransportAction::Idle);
    }

    #[test]
    fn rule_overtakes_a_slow_leader_on_the_left_when_clear_else_slows() {
        let mut ego = uav(0, 100.0, 2, 15.0);
        ego.leader_gap_m = Some(20.0);
        ego.leader_speed = Some(5.0);
        let leader = uav(1, 122.0, 2, 5.0);
        let obs = observation(vec![ego.clone(), leader.clone()]);
        let mut rule = RulePolicy::new(RuleConfig::default());
        assert_eq!(
            rule.decide(&obs).unwrap()[0].transport,
            TransportAction::LaneLeft
        );

        // Both neighbouring lanes blocked right beside the ego: it must brake.
        let blocked = observation(vec![
            ego,
            leader,
            uav(2, 100.0, 3, 15.0),
            uav(3, 95.0, 1, 15.0),
        ]);
        assert_eq!(
            rule.decide(&blocked).unwrap()[0].transport,
            TransportAction::Slower
        );
    }

    #[test]
    fn random_is_reproducible_per_seed() {
        let obs = observation((0..8).map(|k| uav(k, k as f64 * 50.0, 0, 10.0)).collect());
        let mut a = RandomPolicy::new(0);
        let mut b = RandomPolicy::new(0);
        a.begin_episode(0, 7);
        b.begin_episode(0, 7);
        assert_eq!(a.decide(&obs).unwrap(), b.decide(&obs).unwrap());
        b.begin_episode(0, 8);
        assert_ne!(a.decide(&obs).unwrap(), b.decide(&obs).unwrap());
    }
}
