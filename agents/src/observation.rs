//! What a policy sees each decision step.

use channel::{StationKind, UavKey};

use crate::ActionMask;

/// Radio state of one UAV from the previous step's association.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RadioObservation {
    /// Serving station id, if the UAV is connected.
    pub serving: Option<usize>,
    /// Kind of the serving station.
    pub serving_kind: Option<StationKind>,
    /// Current weighted rate WR (Mbps), seed paper eq. 12.
    pub wr_mbps: f64,
    /// Current rate (Mbps).
    pub rate_mbps: f64,
    /// Candidate terrestrial stations meeting the target rate (n_R).
    pub n_r: u32,
    /// 1 while the HAPS is available and meets the target rate (n_H).
    pub n_h: u32,
    /// Whether the meta-controller has offloaded this UAV from the HAPS.
    pub offloaded: bool,
    /// Empirical handover probability so far (xi).
    pub xi: f64,
}

/// One controlled UAV.
#[derive(Clone, Debug, PartialEq)]
pub struct UavObservation {
    /// Stable index of the UAV within the episode.
    pub key: UavKey,
    /// SUMO vehicle id.
    pub id: String,
    /// Longitudinal position (m).
    pub x: f64,
    /// Lateral position (m).
    pub y: f64,
    /// Altitude (m), from the lane's altitude.
    pub z: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// (z − z at the previous decision step) / decision interval (m/s); 0 when the UAV
    /// was not observed at the previous step.
    pub vertical_speed_mps: f64,
    /// Heading (degrees clockwise from north, SUMO's convention).
    pub heading_deg: f64,
    /// Lane index; 0 is the rightmost (lowest) lane.
    pub lane_index: i32,
    /// Lanes on the UAV's current edge.
    pub lane_count: i32,
    /// Gap to the vehicle ahead in the same lane (m), if one is within look-ahead.
    pub leader_gap_m: Option<f64>,
    /// Speed of that vehicle (m/s), when it is a controlled UAV.
    pub leader_speed: Option<f64>,
    /// Current target speed (m/s) that FASTER/SLOWER move between levels.
    pub target_speed: f64,
    /// Radio state.
    pub radio: RadioObservation,
    /// The transport actions the safety shield allows this step (all without one); a
    /// policy that respects it never has its choice overridden.
    pub allowed: ActionMask,
}

/// HAPS state visible to the meta-controller.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HapsObservation {
    /// Sum of the rates of attached UAVs B_t (Mbps).
    pub load_mbps: f64,
    /// Capacity C (Mbps).
    pub capacity_mbps: f64,
    /// B_t > C.
    pub saturated: bool,
    /// Keys of UAVs attached to the HAPS.
    pub attached: Vec<UavKey>,
}

/// Everything a policy sees at one decision step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Observation {
    /// Episode index.
    pub episode: u64,
    /// Decision step within the episode.
    pub step: u32,
    /// SUMO time (s).
    pub sim_time: f64,
    /// Length of a decision step (s).
    pub decision_interval_s: f64,
    /// Target speed levels (m/s), ascending.
    pub speed_levels: Vec<f64>,
    /// Allowed speed range (m/s).
    pub speed_range: (f64, f64),
    /// Every controlled UAV, ordered by key.
    pub uavs: Vec<UavObservation>,
    /// HAPS state.
    pub haps: HapsObservation,
    /// The network's extent `[x_min, y_min, x_max, y_max]` (m).
    pub extent_m: [f64; 4],
}

impl Observation {
    /// The indices of the `m` UAVs nearest to UAV `ego`, nearest first: by the distance
    /// along the ego's heading and in altitude. Lanes are altitudes here, so SUMO's
    /// lateral offset between lanes is not counted on top of their altitude difference.
    pub fn nearest(&self, ego: usize, m: usize) -> Vec<usize> {
        let me = &self.uavs[ego];
        let mut others: Vec<(f64, usize)> = self
            .uavs
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != ego)
            .map(|(i, u)| (self.ahead_m(me, u).powi(2) + (u.z - me.z).powi(2), i))
            .collect();
        others.sort_by(|a, b| a.0.total_cmp(&b.0));
        others.into_iter().take(m).map(|(_, i)| i).collect()
    }

    /// How far `other` is ahead of `me` along `me`'s heading (m; negative behind).
    pub fn ahead_m(&self, me: &UavObservation, other: &UavObservation) -> f64 {
        // SUMO's heading: degrees clockwise from north, so the direction is (sin, cos).
        let (sin, cos) = me.heading_deg.to_radians().sin_cos();
        (other.x - me.x) * sin + (other.y - me.y) * cos
    }

    /// Where `x` lies across the network's x extent, in [0, 1] (0 for an unknown extent).
    pub fn across_x(&self, x: f64) -> f64 {
        let [x_min, _, x_max, _] = self.extent_m;
        if x_max > x_min {
            ((x - x_min) / (x_max - x_min)).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}
