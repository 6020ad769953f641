//! The normalised state vector of one UAV: the seed paper's state rows
//! (x, y, z, v, ψ, n_R, n_H) for the ego UAV and its M1 nearest neighbours, plus the ego's
//! radio and target speed. It is the `rl` state encoder (see [`crate::encoder`]), the RL
//! networks' default input; the LLM memories use their own encoders (`llm-grid`,
//! `haps-summary`) unless a scenario names this one.

use crate::Observation;

/// What the state vectors mean, recorded in every RL checkpoint: 2 since the ego's x is
/// its place across the network's x extent (0 before), neighbours are found and placed
/// along the ego's heading and by altitude (the lane separation had counted twice, as
/// SUMO's lateral offset and as altitude), and the leader's relative speed is a feature.
pub const STATE_LAYOUT: u32 = 2;
// Layout 2 also clamps every feature to [`state_bounds`].

/// Neighbours M1 in the state by default.
pub const DEFAULT_NEIGHBOURS: usize = 4;
/// Features per state row (x, y, z, v, ψ, n_R, n_H).
pub const ROW_FEATURES: usize = 7;
/// Ego-only features after the rows: WR / C, target speed / v_max, leader gap /
/// look-ahead, and the leader's speed minus the ego's over v_max.
pub const EGO_EXTRAS: usize = 4;

/// Normalisation scales, in the spirit of the paper's bounds [100, 100, 20, 20].
const DISTANCE_SCALE_M: f64 = 100.0;
const ALTITUDE_SCALE_M: f64 = 100.0;
const STATION_COUNT_SCALE: f64 = 10.0;
const LEADER_GAP_SCALE_M: f64 = 200.0;
/// A missing neighbour is encoded as a UAV this far ahead (in distance scales).
const ABSENT_DX: f32 = 2.0;

/// The range of each feature of the ego row (x, y, z, v, ψ, n_R, n_H), as
/// (low, high): x across the network's x extent; y the lane over the lane count; z per
/// 100 m, up to 1 km; v over v_max, up to twice it; ψ as (heading − 90°) / 180°; n_R per
/// 10 stations, up to 256 stations; n_H a HAPS channel or none.
const EGO_ROW_BOUNDS: [(f32, f32); ROW_FEATURES] = [
    (0.0, 1.0),
    (0.0, 1.0),
    (0.0, 10.0),
    (0.0, 2.0),
    (-0.5, 1.5),
    (0.0, 25.6),
    (0.0, 1.0),
];

/// A neighbour row's ranges: the offset ahead along the ego's heading per 100 m, within
/// 200 m (further is as far as "none"); the lane difference over the ego's lane count;
/// the altitude difference per 100 m; the speed difference over v_max; then as the ego's.
const NEIGHBOUR_ROW_BOUNDS: [(f32, f32); ROW_FEATURES] = [
    (-ABSENT_DX, ABSENT_DX),
    (-2.0, 2.0),
    (-10.0, 10.0),
    (-2.0, 2.0),
    (-0.5, 1.5),
    (0.0, 25.6),
    (0.0, 1.0),
];

/// The ego extras' ranges: WR over the HAPS capacity, up to 10 capacities; the target
/// speed over v_max, up to twice it; the leader gap over the 200 m look-ahead; the
/// leader's speed minus the ego's over v_max (0 without a leader).
const EXTRA_BOUNDS: [(f32, f32); EGO_EXTRAS] = [(0.0, 10.0), (0.0, 2.0), (0.0, 1.0), (-2.0, 2.0)];

/// Length of [`state_vector`] for `neighbours` neighbours.
pub fn state_len(neighbours: usize) -> usize {
    (1 + neighbours) * ROW_FEATURES + EGO_EXTRAS
}

/// Each feature's range (low, high) for `neighbours` neighbours: every value
/// [`state_vector`] returns lies within it, clamped there when the world goes further.
pub fn state_bounds(neighbours: usize) -> Vec<(f32, f32)> {
    let mut out = EGO_ROW_BOUNDS.to_vec();
    for _ in 0..neighbours {
        out.extend_from_slice(&NEIGHBOUR_ROW_BOUNDS);
    }
    out.extend_from_slice(&EXTRA_BOUNDS);
    out
}

/// The state of UAV `ego` (index into `observation.uavs`) as a flat `f32` vector.
///
/// The ego row is absolute (x across the network's x extent, lane as a fraction of the
/// lane count, altitude, speed); neighbour rows are relative to the ego, nearest first,
/// their offset measured along the ego's heading.
pub fn state_vector(observation: &Observation, ego: usize, neighbours: usize) -> Vec<f32> {
    let me = &observation.uavs[ego];
    let v_max = observation.speed_range.1.max(1.0);
    let lanes = f64::from((me.lane_count - 1).max(1));
    let heading = |deg: f64| ((deg - 90.0) / 180.0) as f32;
    let mut out = Vec::with_capacity(state_len(neighbours));
    out.extend_from_slice(&[
        observation.across_x(me.x) as f32,
        (f64::from(me.lane_index) / lanes) as f32,
        (me.z / ALTITUDE_SCALE_M) as f32,
        (me.speed / v_max) as f32,
        heading(me.heading_deg),
        (f64::from(me.radio.n_r) / STATION_COUNT_SCALE) as f32,
        me.radio.n_h as f32,
    ]);
    let nearest = observation.nearest(ego, neighbours);
    for slot in 0..neighbours {
        match nearest.get(slot).map(|&i| &observation.uavs[i]) {
            Some(other) => out.extend_from_slice(&[
                (observation.ahead_m(me, other) / DISTANCE_SCALE_M) as f32,
                (f64::from(other.lane_index - me.lane_index) / lanes) as f32,
                ((other.z - me.z) / ALTITUDE_SCALE_M) as f32,
                ((other.speed - me.speed) / v_max) as f32,
                heading(other.heading_deg),
                (f64::from(other.radio.n_r) / STATION_COUNT_SCALE) as f32,
                other.radio.n_h as f32,
            ]),
            None => out.extend_from_slice(&[ABSENT_DX, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        }
    }
    let capacity = observation.haps.capacity_mbps.max(1e-9);
    out.extend_from_slice(&[
        (me.radio.wr_mbps / capacity) as f32,
        (me.target_speed / v_max) as f32,
        (me.leader_gap_m.unwrap_or(LEADER_GAP_SCALE_M) / LEADER_GAP_SCALE_M) as f32,
        // Whether the gap closes: the leader need not be among the nearest neighbours
        // when UAVs fly beside the ego in other lanes.
        (me.leader_speed.map_or(0.0, |v| v - me.speed) / v_max) as f32,
    ]);
    for (value, (low, high)) in out.iter_mut().zip(state_bounds(neighbours)) {
        *value = value.clamp(low, high);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::UavObservation;

    fn uav(key: u32, x: f64, lane: i32) -> UavObservation {
        UavObservation {
            key: crate::UavKey(key),
            id: format!("uav{key}"),
            x,
            y: 0.0,
            z: 50.0 + 25.0 * f64::from(lane),
            speed: 10.0,
            vertical_speed_mps: 0.0,
            heading_deg: 90.0,
            lane_index: lane,
            lane_count: 5,
            leader_gap_m: None,
            leader_speed: None,
            target_speed: 10.0,
            radio: Default::default(),
            allowed: Default::default(),
        }
    }

    #[test]
    fn vector_has_fixed_length_and_pads_missing_neighbours() {
        let obs = Observation {
            speed_range: (5.0, 20.0),
            uavs: vec![uav(0, 0.0, 2), uav(1, 50.0, 3)],
            ..Default::default()
        };
        let v = state_vector(&obs, 0, DEFAULT_NEIGHBOURS);
        assert_eq!(v.len(), state_len(DEFAULT_NEIGHBOURS));
        // Ego: lane 2 of 0..=4 is 0.5; altitude 100 m is 1.0; speed 10/20.
        assert_eq!(&v[1..4], &[0.5, 1.0, 0.5]);
        // First neighbour 50 m ahead, one lane up.
        assert_eq!(v[ROW_FEATURES], 0.5);
        assert_eq!(v[ROW_FEATURES + 1], 0.25);
        // The remaining three neighbour rows are absent.
        assert_eq!(v[2 * ROW_FEATURES], ABSENT_DX);
    }

    #[test]
    fn every_feature_stays_within_its_bounds() {
        let mut far = uav(1, 5000.0, 4);
        far.speed = 90.0;
        far.radio.n_r = 400;
        let obs = Observation {
            speed_range: (5.0, 20.0),
            uavs: vec![uav(0, -50.0, 0), far],
            extent_m: [0.0, -40.0, 3000.0, 0.0],
            ..Default::default()
        };
        let v = state_vector(&obs, 0, DEFAULT_NEIGHBOURS);
        let bounds = state_bounds(DEFAULT_NEIGHBOURS);
        assert_eq!(bounds.len(), v.len());
        for (n, (value, (low, high))) in v.iter().zip(bounds).enumerate() {
            assert!(
                low <= *value && *value <= high,
                "feature {n}: {value} not in [{low}, {high}]"
            );
        }
        // 5 km ahead reads as far as an absent neighbour.
        assert_eq!(v[ROW_FEATURES], ABSENT_DX);
    }

    #[test]
    fn the_ego_x_is_its_place_along_the_network() {
        let along = |x: f64| {
            let obs = Observation {
                speed_range: (5.0, 20.0),
                uavs: vec![uav(0, x, 2)],
                extent_m: [0.0, -40.0, 3000.0, 0.0],
                ..Default::default()
            };
            state_vector(&obs, 0, DEFAULT_NEIGHBOURS)[0]
        };
        assert_eq!([along(0.0), along(1500.0), along(3000.0)], [0.0, 0.5, 1.0]);
    }

    #[test]
    fn neighbours_count_the_lane_separation_once() {
        // Two lanes up at the same x: 50 m up (and SUMO's 16 m to the side, which must not
        // count), against the same lane 51 m ahead.
        let mut up = uav(1, 0.0, 4);
        up.y = 16.0;
        let obs = Observation {
            uavs: vec![uav(0, 0.0, 2), uav(2, 51.0, 2), up],
            ..Default::default()
        };
        assert_eq!(
            obs.nearest(0, 2),
            [2, 1],
            "50 m up is nearer than 51 m ahead"
        );
    }
}
