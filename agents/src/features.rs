//! The normalised state vector of one UAV: the seed paper's state rows
//! (x, y, z, v, ψ, n_R, n_H) for the ego UAV and its M1 nearest neighbours, plus the ego's
//! radio, target speed and leader, and (unless left out) the room to manoeuvre around it.
//! It is the `rl` state encoder (`rl-rows` without the room; see [`crate::encoder`]), the
//! RL networks' default input; the LLM memories use their own encoders (`llm-grid`,
//! `haps-summary`) unless a scenario names one of these.

use crate::{Observation, UavObservation};

/// What the state vectors mean, recorded in every RL checkpoint: 2 since the ego's x is
/// its place across the network's x extent (0 before), neighbours are found and placed
/// along the ego's heading and by altitude (the lane separation had counted twice, as
/// SUMO's lateral offset and as altitude), and the leader's relative speed is a feature;
/// 3 since the room features ([`room_features`]) follow unless left out.
pub const STATE_LAYOUT: u32 = 3;
// Layout 2 also clamps every feature to [`state_bounds`].

/// What layout `found` lacks of [`STATE_LAYOUT`], for the error refusing its checkpoints.
pub fn what_changed_since(found: u32) -> &'static str {
    match found {
        0 | 1 => {
            "before the ego's x entered the state, the lane separation was counted once and the room features followed the rows"
        }
        2 => {
            "before the room features (side gaps, contest gaps, leader closing time) followed the rows"
        }
        _ => "a layout this build does not know",
    }
}

/// Neighbours M1 in the state by default.
pub const DEFAULT_NEIGHBOURS: usize = 4;
/// Features per state row (x, y, z, v, ψ, n_R, n_H).
pub const ROW_FEATURES: usize = 7;
/// Ego-only features after the rows: WR / C, target speed / v_max, leader gap /
/// look-ahead, and the leader's speed minus the ego's over v_max.
pub const EGO_EXTRAS: usize = 4;
/// The room features: the four side gaps, the two contest gaps, the leader closing time.
pub const ROOM_FEATURES: usize = 7;

/// Whether a state vector ends with the room features.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Room {
    /// The paper's rows and the ego extras only (the layout-2 vector).
    Omitted,
    /// Followed by [`room_features`]: OUR addition, the `rl` encoder's default.
    Included,
}

/// Normalisation scales, in the spirit of the paper's bounds [100, 100, 20, 20].
const DISTANCE_SCALE_M: f64 = 100.0;
const ALTITUDE_SCALE_M: f64 = 100.0;
const STATION_COUNT_SCALE: f64 = 10.0;
const LEADER_GAP_SCALE_M: f64 = 200.0;
/// The side gaps' scale and reach: a UAV in the next lane this far ahead or behind, or
/// further, leaves that side open. OUR choice: a 2 m UAV changing lanes is hit by one
/// closing at the speed range's span (15 m/s) within about 2 s.
const SIDE_GAP_SCALE_M: f64 = 25.0;
/// The horizon of [`leader_closing_time`]: a leader reached later than this, or never,
/// reads as 1. OUR choice, five decision intervals of the bundled scenario.
const CLOSING_HORIZON_S: f64 = 5.0;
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

/// Every room feature is a fraction of its scale, capped at 1.
const ROOM_BOUNDS: [(f32, f32); ROOM_FEATURES] = [(0.0, 1.0); ROOM_FEATURES];

/// Length of [`state_vector`] for `neighbours` neighbours.
pub fn state_len(neighbours: usize, room: Room) -> usize {
    let room_len = if room == Room::Included {
        ROOM_FEATURES
    } else {
        0
    };
    (1 + neighbours) * ROW_FEATURES + EGO_EXTRAS + room_len
}

/// Each feature's range (low, high) for `neighbours` neighbours: every value
/// [`state_vector`] returns lies within it, clamped there when the world goes further.
pub fn state_bounds(neighbours: usize, room: Room) -> Vec<(f32, f32)> {
    let mut out = EGO_ROW_BOUNDS.to_vec();
    for _ in 0..neighbours {
        out.extend_from_slice(&NEIGHBOUR_ROW_BOUNDS);
    }
    out.extend_from_slice(&EXTRA_BOUNDS);
    if room == Room::Included {
        out.extend_from_slice(&ROOM_BOUNDS);
    }
    out
}

/// The state of UAV `ego` (index into `observation.uavs`) as a flat `f32` vector.
///
/// The ego row is absolute (x across the network's x extent, lane as a fraction of the
/// lane count, altitude, speed); neighbour rows are relative to the ego, nearest first,
/// their offset measured along the ego's heading.
pub fn state_vector(
    observation: &Observation,
    ego: usize,
    neighbours: usize,
    room: Room,
) -> Vec<f32> {
    let mut out = Vec::with_capacity(state_len(neighbours, room));
    out.extend_from_slice(&ego_row(observation, ego));
    let nearest = observation.nearest(ego, neighbours);
    for slot in 0..neighbours {
        match nearest.get(slot) {
            Some(&other) => out.extend_from_slice(&neighbour_row(observation, ego, other)),
            None => out.extend_from_slice(&[ABSENT_DX, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        }
    }
    out.extend_from_slice(&ego_extras(observation, ego));
    if room == Room::Included {
        out.extend_from_slice(&room_features(observation, ego));
    }
    for (value, (low, high)) in out.iter_mut().zip(state_bounds(neighbours, room)) {
        *value = value.clamp(low, high);
    }
    out
}

/// The lane over the lane count's span: 0 for the lowest lane, 1 for the highest.
fn lane_scale(me: &UavObservation) -> f64 {
    f64::from((me.lane_count - 1).max(1))
}

/// ψ as (heading − 90°) / 180°: 0 along +x.
fn heading_feature(deg: f64) -> f32 {
    ((deg - 90.0) / 180.0) as f32
}

/// The ego row (x, y, z, v, ψ, n_R, n_H), absolute.
fn ego_row(observation: &Observation, ego: usize) -> [f32; ROW_FEATURES] {
    let me = &observation.uavs[ego];
    let v_max = observation.speed_range.1.max(1.0);
    [
        observation.across_x(me.x) as f32,
        (f64::from(me.lane_index) / lane_scale(me)) as f32,
        (me.z / ALTITUDE_SCALE_M) as f32,
        (me.speed / v_max) as f32,
        heading_feature(me.heading_deg),
        (f64::from(me.radio.n_r) / STATION_COUNT_SCALE) as f32,
        me.radio.n_h as f32,
    ]
}

/// UAV `other`'s row relative to UAV `ego`: its offset along the ego's heading, lane and
/// altitude differences, speed difference, then its own heading and radio counts.
fn neighbour_row(observation: &Observation, ego: usize, other: usize) -> [f32; ROW_FEATURES] {
    let (me, other) = (&observation.uavs[ego], &observation.uavs[other]);
    let v_max = observation.speed_range.1.max(1.0);
    [
        (observation.ahead_m(me, other) / DISTANCE_SCALE_M) as f32,
        (f64::from(other.lane_index - me.lane_index) / lane_scale(me)) as f32,
        ((other.z - me.z) / ALTITUDE_SCALE_M) as f32,
        ((other.speed - me.speed) / v_max) as f32,
        heading_feature(other.heading_deg),
        (f64::from(other.radio.n_r) / STATION_COUNT_SCALE) as f32,
        other.radio.n_h as f32,
    ]
}

/// The ego extras: WR / C, target speed / v_max, leader gap / look-ahead, and the
/// leader's speed minus the ego's over v_max.
fn ego_extras(observation: &Observation, ego: usize) -> [f32; EGO_EXTRAS] {
    let me = &observation.uavs[ego];
    let v_max = observation.speed_range.1.max(1.0);
    let capacity = observation.haps.capacity_mbps.max(1e-9);
    [
        (me.radio.wr_mbps / capacity) as f32,
        (me.target_speed / v_max) as f32,
        (me.leader_gap_m.unwrap_or(LEADER_GAP_SCALE_M) / LEADER_GAP_SCALE_M) as f32,
        // Whether the gap closes: the leader need not be among the nearest neighbours
        // when UAVs fly beside the ego in other lanes.
        (me.leader_speed.map_or(0.0, |v| v - me.speed) / v_max) as f32,
    ]
}

/// The room to manoeuvre around UAV `ego`: [`side_gaps`], [`contest_gaps`] and
/// [`leader_closing_time`], OUR addition to the paper's state. The neighbour rows hold
/// the same UAVs, but at their 100 m scale a fatal lane change (a 2 m UAV alongside) and a
/// safe one (8 m away) differ by 0.06 in one input, and learners trained on them changed
/// lanes into occupied slots (results/exploration/NOTES.md, results/state-room/README.md).
pub fn room_features(observation: &Observation, ego: usize) -> [f32; ROOM_FEATURES] {
    let nearby = NearbyLanes::around(observation, ego);
    let [la, lb, ra, rb] = nearby.side_gaps();
    let [up, down] = nearby.contest_gaps();
    let closing = leader_closing_time(&observation.uavs[ego]);
    [la, lb, ra, rb, up, down, closing]
}

/// The nearest UAV ahead and behind (m along the ego's heading, capped at
/// [`SIDE_GAP_SCALE_M`]) in each lane up to two away from the ego's, found in one pass
/// over the swarm; `None` for a lane beside it that the edge does not have (two away,
/// whoever flies at that lane index counts, as a UAV that may move in).
struct NearbyLanes {
    /// Indexed by lane offset + 2, so [0] is two lanes down and [4] two lanes up.
    gaps: [Option<[f64; 2]>; 5],
}

impl NearbyLanes {
    fn around(observation: &Observation, ego: usize) -> NearbyLanes {
        let me = &observation.uavs[ego];
        let mut gaps = [None; 5];
        for (slot, offset) in gaps.iter_mut().zip(-2..=2) {
            let lane = me.lane_index + offset;
            if offset.abs() == 2 || (offset != 0 && (0..me.lane_count).contains(&lane)) {
                *slot = Some([SIDE_GAP_SCALE_M; 2]);
            }
        }
        for (i, other) in observation.uavs.iter().enumerate() {
            let offset = other.lane_index - me.lane_index;
            let Some(Some([ahead, behind])) = usize::try_from(offset + 2)
                .ok()
                .and_then(|at| gaps.get_mut(at))
            else {
                continue;
            };
            if i == ego {
                continue;
            }
            let dx = observation.ahead_m(me, other);
            if dx >= 0.0 {
                *ahead = ahead.min(dx);
            } else {
                *behind = behind.min(-dx);
            }
        }
        NearbyLanes { gaps }
    }

    fn lane(&self, offset: i32) -> Option<[f64; 2]> {
        self.gaps[(offset + 2) as usize]
    }

    fn side_gaps(&self) -> [f32; 4] {
        let side = |offset| {
            self.lane(offset)
                .map_or([0.0; 2], |gaps| gaps.map(|g| (g / SIDE_GAP_SCALE_M) as f32))
        };
        let [left_ahead, left_behind] = side(1);
        let [right_ahead, right_behind] = side(-1);
        [left_ahead, left_behind, right_ahead, right_behind]
    }

    fn contest_gaps(&self) -> [f32; 2] {
        let nearest = |offset| {
            let [ahead, behind] = self.lane(offset).unwrap_or([SIDE_GAP_SCALE_M; 2]);
            (ahead.min(behind) / SIDE_GAP_SCALE_M) as f32
        };
        [nearest(2), nearest(-2)]
    }
}

/// The room beside UAV `ego`: the distance along its heading to the nearest UAV ahead and
/// behind in the lane to its left (one up), then the same to its right, each over
/// [`SIDE_GAP_SCALE_M`] and capped at 1 (open). A side without a lane reads 0 (no room).
pub fn side_gaps(observation: &Observation, ego: usize) -> [f32; 4] {
    NearbyLanes::around(observation, ego).side_gaps()
}

/// Who could move into the lanes beside UAV `ego` as it does: the distance along its
/// heading to the nearest UAV two lanes up, then two lanes down, over
/// [`SIDE_GAP_SCALE_M`] and capped at 1; 1 where there is no such lane. Every UAV decides
/// at once, so two UAVs two lanes apart changing into the lane between them collide
/// although each saw that lane empty.
pub fn contest_gaps(observation: &Observation, ego: usize) -> [f32; 2] {
    NearbyLanes::around(observation, ego).contest_gaps()
}

/// The time until UAV `me` reaches its leader at today's speeds (gap over closing speed)
/// over [`CLOSING_HORIZON_S`], capped at 1; 1 without a leader or while the gap opens.
///
/// The leader's gap (per 200 m) and relative speed (per v_max) are features too, but a
/// rear-end within one decision interval is their ratio at a few metres, which the
/// learners missed. A time-to-collision feature in the manner of highway-env's
/// `TimeToCollision` observation.
pub fn leader_closing_time(me: &UavObservation) -> f32 {
    let (Some(gap), Some(leader_speed)) = (me.leader_gap_m, me.leader_speed) else {
        return 1.0;
    };
    let closing = me.speed - leader_speed;
    if closing <= 0.0 {
        return 1.0;
    }
    ((gap.max(0.0) / closing) / CLOSING_HORIZON_S).min(1.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let v = state_vector(&obs, 0, DEFAULT_NEIGHBOURS, Room::Included);
        assert_eq!(v.len(), state_len(DEFAULT_NEIGHBOURS, Room::Included));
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
        let v = state_vector(&obs, 0, DEFAULT_NEIGHBOURS, Room::Included);
        let bounds = state_bounds(DEFAULT_NEIGHBOURS, Room::Included);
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
            state_vector(&obs, 0, DEFAULT_NEIGHBOURS, Room::Included)[0]
        };
        assert_eq!([along(0.0), along(1500.0), along(3000.0)], [0.0, 0.5, 1.0]);
    }

    #[test]
    fn side_gaps_read_the_room_in_the_lanes_beside() {
        // Ego in lane 2 at x = 100; lane 3 has a UAV 5 m ahead and one 40 m behind (out
        // of reach); lane 1 has one 10 m behind; lane 2's own leader does not count.
        let obs = Observation {
            uavs: vec![
                uav(0, 100.0, 2),
                uav(1, 105.0, 3),
                uav(2, 60.0, 3),
                uav(3, 90.0, 1),
                uav(4, 101.0, 2),
            ],
            ..Default::default()
        };
        assert_eq!(side_gaps(&obs, 0), [0.2, 1.0, 1.0, 0.4]);
        // The top lane has no lane to its left: no room there.
        let top = Observation {
            uavs: vec![uav(0, 100.0, 4)],
            ..Default::default()
        };
        assert_eq!(side_gaps(&top, 0), [0.0, 0.0, 1.0, 1.0]);
        let v = state_vector(&obs, 0, DEFAULT_NEIGHBOURS, Room::Included);
        assert_eq!(&v[v.len() - 7..v.len() - 3], &[0.2, 1.0, 1.0, 0.4]);
    }

    #[test]
    fn contest_gaps_read_the_lanes_two_over() {
        // Ego in lane 2; lane 4 has a UAV 5 m behind; lane 0 only one 30 m ahead (out of
        // reach); lane 3 (beside) does not count.
        let obs = Observation {
            uavs: vec![
                uav(0, 100.0, 2),
                uav(1, 95.0, 4),
                uav(2, 130.0, 0),
                uav(3, 100.0, 3),
            ],
            ..Default::default()
        };
        assert_eq!(contest_gaps(&obs, 0), [0.2, 1.0]);
        let v = state_vector(&obs, 0, DEFAULT_NEIGHBOURS, Room::Included);
        assert_eq!(&v[v.len() - 3..v.len() - 1], &[0.2, 1.0]);
    }

    #[test]
    fn leader_closing_time_is_gap_over_closing_speed_within_the_horizon() {
        let mut me = uav(0, 0.0, 2);
        assert_eq!(leader_closing_time(&me), 1.0, "no leader");
        // 10 m behind a leader 5 m/s slower: 2 s of the 5 s horizon.
        me.leader_gap_m = Some(10.0);
        me.leader_speed = Some(5.0);
        assert_eq!(leader_closing_time(&me), 0.4);
        // A faster leader: the gap opens.
        me.leader_speed = Some(15.0);
        assert_eq!(leader_closing_time(&me), 1.0);
        // 100 m at 5 m/s is 20 s, beyond the horizon.
        me.leader_gap_m = Some(100.0);
        me.leader_speed = Some(5.0);
        assert_eq!(leader_closing_time(&me), 1.0);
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
