//! `keep-lane`: never changes lane; keeps a time gap to its leader by stepping its target
//! speed, with one fixed base-station policy. A baseline that isolates what lane changes
//! add, and the worked example of a registered policy with its own scenario section:
//!
//! ```toml
//! [agents.keep-lane]
//! time_gap_s = 2.5
//! telecom = "t2"
//! ```

use agents::{JointAction, Observation, Policy, TelecomAction, TransportAction, UavObservation};
use serde::{Deserialize, Serialize};

use super::{Build, BuildContext, PolicyEntry, Section, check_section, parse_section};

/// The registry entry.
pub const ENTRY: PolicyEntry = PolicyEntry {
    name: "keep-lane",
    summary: "stays in its lane, keeps a time gap by changing speed, one telecom policy",
    section: Some(Section {
        check: check_section::<KeepLaneConfig>,
    }),
    build: Build::Fixed(build),
};

/// Settings of `keep-lane` (scenario section `[agents.keep-lane]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KeepLaneConfig {
    /// Time gap to keep to the leader (s).
    pub time_gap_s: f64,
    /// Gap kept even at standstill (m).
    pub standstill_gap_m: f64,
    /// Base-station policy of every UAV.
    pub telecom: TelecomAction,
}

impl Default for KeepLaneConfig {
    fn default() -> Self {
        // The rule policy's gap settings, so the two differ only in lane changes.
        let rule = agents::RuleConfig::default();
        Self {
            time_gap_s: rule.time_gap_s,
            standstill_gap_m: rule.standstill_gap_m,
            telecom: TelecomAction::T1,
        }
    }
}

fn build(ctx: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    let config = match ctx.scenario.agents.policy_section(ENTRY.name) {
        Some(section) => parse_section(section)?,
        None => KeepLaneConfig::default(),
    };
    Ok(Box::new(KeepLane { config }))
}

/// See the module docs.
#[derive(Debug)]
struct KeepLane {
    config: KeepLaneConfig,
}

impl KeepLane {
    fn gap_for(&self, speed: f64) -> f64 {
        self.config.standstill_gap_m + self.config.time_gap_s * speed
    }

    fn choose(&self, observation: &Observation, ego: &UavObservation) -> TransportAction {
        let levels = &observation.speed_levels;
        let faster = levels
            .iter()
            .copied()
            .find(|&level| level > ego.target_speed);
        let slower = levels
            .iter()
            .copied()
            .rev()
            .find(|&level| level < ego.target_speed);
        match ego.leader_gap_m {
            Some(gap) if gap < self.gap_for(ego.speed) && slower.is_some() => {
                TransportAction::Slower
            }
            gap => match faster {
                Some(next) if gap.is_none_or(|gap| gap > self.gap_for(next)) => {
                    TransportAction::Faster
                }
                _ => TransportAction::Idle,
            },
        }
    }
}

impl Policy for KeepLane {
    fn name(&self) -> &str {
        ENTRY.name
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        Ok(observation
            .uavs
            .iter()
            .map(|ego| JointAction {
                transport: self.choose(observation, ego),
                telecom: self.config.telecom,
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ego(gap: Option<f64>, target_speed: f64) -> UavObservation {
        UavObservation {
            key: agents::UavKey(0),
            id: "uav0".into(),
            x: 0.0,
            y: 0.0,
            z: 50.0,
            speed: target_speed,
            vertical_speed_mps: 0.0,
            heading_deg: 90.0,
            lane_index: 0,
            lane_count: 5,
            leader_gap_m: gap,
            leader_speed: None,
            target_speed,
            radio: Default::default(),
            allowed: Default::default(),
        }
    }

    #[test]
    fn slows_when_close_speeds_up_when_free_never_changes_lane() {
        let policy = KeepLane {
            config: KeepLaneConfig::default(),
        };
        let obs = Observation {
            speed_levels: vec![5.0, 10.0, 15.0, 20.0],
            ..Default::default()
        };
        // 10 m/s needs 10 + 2 * 10 = 30 m.
        assert_eq!(
            policy.choose(&obs, &ego(Some(20.0), 10.0)),
            TransportAction::Slower
        );
        assert_eq!(
            policy.choose(&obs, &ego(None, 10.0)),
            TransportAction::Faster
        );
        // 15 m/s would need 40 m: hold.
        assert_eq!(
            policy.choose(&obs, &ego(Some(35.0), 10.0)),
            TransportAction::Idle
        );
        assert_eq!(policy.choose(&obs, &ego(None, 20.0)), TransportAction::Idle);
        assert_eq!(
            policy.choose(&obs, &ego(Some(1.0), 5.0)),
            TransportAction::Idle
        );
    }

    #[test]
    fn section_defaults_fill_in_and_typos_are_refused() {
        let value: toml::Value = toml::from_str("telecom = \"t2\"").unwrap();
        let filled = check_section::<KeepLaneConfig>(&value).unwrap();
        assert_eq!(
            filled.get("time_gap_s").and_then(toml::Value::as_float),
            Some(2.0)
        );
        let typo: toml::Value = toml::from_str("time_gap = 1.0").unwrap();
        let err = check_section::<KeepLaneConfig>(&typo)
            .unwrap_err()
            .to_string();
        assert!(err.contains("time_gap"), "{err}");
    }
}
