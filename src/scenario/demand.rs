//! `[demand]`: traffic drawn per episode from the episode's seed. Every value here is our
//! choice, not the seed paper's: the paper gives the UAV count (5 to 40), the five lanes
//! and the 5-20 m/s speed range, and says the UAVs "must accelerate, decelerate, and
//! change lanes to avoid collisions and maintain overall traffic flow"; it says nothing
//! of where they start, how fast each wants to fly, or what else flies with them.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The vType id of the background vehicles the generator writes.
pub const BACKGROUND_TYPE: &str = "background";

/// `[demand]`: how many vehicles, where they start and how fast each wants to fly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DemandSection {
    /// Controlled UAVs, N_UAV. Set: the demand is drawn per episode from its seed and
    /// replaces the SUMO config's route files. Unset: the config's route files (or
    /// `[sumo] demand`) are flown as written.
    pub uavs: Option<usize>,
    /// Uncontrolled vehicles (vType `background`) drawn among the UAVs and flown by
    /// SUMO's IDM and LC2013, as highway-env surrounds its controlled vehicles; 0 by
    /// default, where all N vehicles are controlled UAVs.
    pub background: usize,
    /// The stretch at the start of the route the vehicles depart spread over (m). One
    /// stretch for every count, so more UAVs are closer together.
    pub start_zone_m: f64,
    /// Smallest bumper-to-bumper gap between two vehicles departing in one lane (m).
    pub min_gap_m: f64,
    /// Each vehicle's desired speed, uniform in [low, high] (m/s). SUMO drives the
    /// vehicles it controls toward it (as their `speedFactor`), and it caps a controlled
    /// UAV's speed (its `maxSpeed`), so faster UAVs must slow down or overtake.
    pub desired_speed_mps: [f64; 2],
    /// The routes, each a list of edge ids, drawn uniformly per vehicle. Empty: the
    /// longest route through the network that the UAVs' vehicle class may use.
    pub routes: Vec<Vec<String>>,
    /// The controlled UAVs' vType, written into the demand unless an additional file
    /// of the SUMO config already defines one with the `[sumo] uav_type` id.
    pub uav_vtype: VTypeSection,
    /// The background vehicles' vType (id `background`), under the same rule.
    pub background_vtype: VTypeSection,
}

impl Default for DemandSection {
    fn default() -> Self {
        Self {
            uavs: None,
            background: 0,
            start_zone_m: 600.0,
            min_gap_m: 10.0,
            desired_speed_mps: [10.0, 20.0],
            routes: Vec::new(),
            uav_vtype: VTypeSection::default(),
            background_vtype: VTypeSection {
                color: "160,160,160".into(),
                ..VTypeSection::default()
            },
        }
    }
}

impl DemandSection {
    /// Whether the demand is generated (the UAV count is set).
    pub fn generated(&self) -> bool {
        self.uavs.is_some()
    }
}

/// A SUMO vType, with the bundled UAV's values by default (IDM car-following as in the
/// seed paper, after Treiber and Kesting 2013).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VTypeSection {
    /// SUMO's vehicle class, which decides the lanes it may use.
    pub vclass: String,
    /// SUMO's car-following model.
    pub car_follow_model: String,
    /// SUMO's lane-change model.
    pub lane_change_model: String,
    /// Length (m).
    pub length_m: f64,
    /// Width (m).
    pub width_m: f64,
    /// Gap kept to the leader when stopped (m).
    pub min_gap_m: f64,
    /// Largest acceleration (m/s²).
    pub accel: f64,
    /// Comfortable deceleration (m/s²).
    pub decel: f64,
    /// Largest deceleration (m/s²).
    pub emergency_decel: f64,
    /// Top speed (m/s).
    pub max_speed_mps: f64,
    /// Desired time headway (s).
    pub tau_s: f64,
    /// Colour in sumo-gui, "r,g,b".
    pub color: String,
    /// Any other SUMO vType attribute, as written in a SUMO file (`delta = "4"`).
    pub attributes: BTreeMap<String, String>,
}

impl Default for VTypeSection {
    fn default() -> Self {
        Self {
            vclass: "passenger".into(),
            car_follow_model: "IDM".into(),
            lane_change_model: "LC2013".into(),
            length_m: 2.0,
            width_m: 2.0,
            min_gap_m: 5.0,
            accel: 2.5,
            decel: 4.5,
            emergency_decel: 9.0,
            max_speed_mps: 20.0,
            tau_s: 1.0,
            color: "0,160,255".into(),
            attributes: BTreeMap::from([("delta".to_string(), "4".to_string())]),
        }
    }
}

impl VTypeSection {
    /// The vType as SUMO attributes, in a fixed order.
    pub fn sumo_attributes(&self) -> Vec<(String, String)> {
        let mut out = vec![
            ("vClass".to_string(), self.vclass.clone()),
            ("carFollowModel".into(), self.car_follow_model.clone()),
            ("laneChangeModel".into(), self.lane_change_model.clone()),
            ("length".into(), self.length_m.to_string()),
            ("width".into(), self.width_m.to_string()),
            ("minGap".into(), self.min_gap_m.to_string()),
            ("accel".into(), self.accel.to_string()),
            ("decel".into(), self.decel.to_string()),
            ("emergencyDecel".into(), self.emergency_decel.to_string()),
            ("maxSpeed".into(), self.max_speed_mps.to_string()),
            ("tau".into(), self.tau_s.to_string()),
            ("color".into(), self.color.clone()),
        ];
        out.extend(self.attributes.clone());
        out
    }
}
