//! State encoders: the one place where an [`Observation`] becomes a learner's state vector.
//!
//! Each learner names its encoder in the scenario config (`encoder = "rl"` for the RL
//! baselines, `uav_memory_encoder` / `meta_memory_encoder` for the LLM experience memories)
//! and gets it from [`build_encoder`]. Adding a state encoder is one `impl StateEncoder` and
//! one line in this module's `ENCODERS` table; nothing else needs to know about it.
//!
//! * `rl` ([`RlEncoder`]): the normalised rows of [`crate::features`] and the room to
//!   manoeuvre, for the RL networks; `rl-rows` the same without the room features.
//! * `llm-grid` ([`GridEncoder`]): the paper's discretised (x, y, vx, vy) matrix plus
//!   gbs_cnt and haps_cnt, for the LLM UAV memory; the UAV prompt shows the same matrix.
//! * `haps-summary` ([`HapsSummaryEncoder`]): a fixed-length HAPS load summary, for the
//!   LLM meta-controller's memory.

use channel::StationKind;

use crate::Observation;
use crate::features;

/// Turns one observation into a fixed-length state vector.
pub trait StateEncoder: Send {
    /// The name the scenario config uses for this encoder.
    fn name(&self) -> &'static str;
    /// Length of every vector [`StateEncoder::encode`] returns.
    fn dim(&self) -> usize;
    /// The state of UAV `ego` (index into `observation.uavs`). Swarm-level encoders
    /// (`haps-summary`) describe the whole swarm and ignore `ego`.
    fn encode(&self, observation: &Observation, ego: usize) -> Vec<f32>;
    /// Each feature's range (low, high), finite: every vector `encode` returns lies
    /// within it (what a Gymnasium `Box` space states).
    fn bounds(&self) -> Vec<(f32, f32)>;
}

/// Counts an encoder reports (stations in range, UAVs served) are capped here, so their
/// range is finite.
pub const COUNT_CAP: f32 = 256.0;

/// Parameters an encoder may read; each encoder's docs say which ones it uses.
#[derive(Clone, Debug, PartialEq)]
pub struct EncoderParams {
    /// Nearest neighbours M1 described besides the ego UAV.
    pub neighbours: usize,
    /// Normalisation bounds for x, y, vx, vy.
    pub bounds: [f64; 4],
    /// Normalised values in [-1, 1] map to integers in [-levels, levels].
    pub levels: u32,
}

impl Default for EncoderParams {
    fn default() -> Self {
        Self {
            neighbours: features::DEFAULT_NEIGHBOURS,
            bounds: [100.0, 100.0, 20.0, 20.0],
            levels: 5,
        }
    }
}

/// An encoder name [`build_encoder`] does not know.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown state encoder '{name}'; known: {known}")]
pub struct EncoderError {
    /// The name asked for.
    pub name: String,
    /// Comma-separated known names.
    pub known: String,
}

/// Builds one encoder from its parameters.
type Build = fn(&EncoderParams) -> Box<dyn StateEncoder>;

/// Every known encoder, by name.
const ENCODERS: &[(&str, Build)] = &[
    (RlEncoder::NAME, RlEncoder::build),
    (RlEncoder::ROWS_NAME, RlEncoder::build_rows),
    (GridEncoder::NAME, GridEncoder::build),
    (HapsSummaryEncoder::NAME, HapsSummaryEncoder::build),
];

/// The encoder called `name`, built from `params`.
pub fn build_encoder(
    name: &str,
    params: &EncoderParams,
) -> Result<Box<dyn StateEncoder>, EncoderError> {
    ENCODERS
        .iter()
        .find(|(known, _)| *known == name)
        .map(|(_, build)| build(params))
        .ok_or_else(|| EncoderError {
            name: name.to_string(),
            known: ENCODERS
                .iter()
                .map(|(known, _)| *known)
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// `rl` and `rl-rows`: [`features::state_vector`] with `params.neighbours` neighbours,
/// with the room features or without them.
#[derive(Clone, Debug)]
pub struct RlEncoder {
    neighbours: usize,
    room: features::Room,
}

impl RlEncoder {
    /// Name in scenario configs: the paper's rows and the room features.
    pub const NAME: &'static str = "rl";
    /// Name in scenario configs: the paper's rows alone (the layout-2 vector).
    pub const ROWS_NAME: &'static str = "rl-rows";

    fn build(params: &EncoderParams) -> Box<dyn StateEncoder> {
        Box::new(RlEncoder {
            neighbours: params.neighbours,
            room: features::Room::Included,
        })
    }

    fn build_rows(params: &EncoderParams) -> Box<dyn StateEncoder> {
        Box::new(RlEncoder {
            neighbours: params.neighbours,
            room: features::Room::Omitted,
        })
    }
}

impl StateEncoder for RlEncoder {
    fn name(&self) -> &'static str {
        match self.room {
            features::Room::Included => Self::NAME,
            features::Room::Omitted => Self::ROWS_NAME,
        }
    }

    fn dim(&self) -> usize {
        features::state_len(self.neighbours, self.room)
    }

    fn encode(&self, observation: &Observation, ego: usize) -> Vec<f32> {
        features::state_vector(observation, ego, self.neighbours, self.room)
    }

    fn bounds(&self) -> Vec<(f32, f32)> {
        features::state_bounds(self.neighbours, self.room)
    }
}

/// A UAV agent's raw view: itself and its nearest neighbours, and its telecom counters.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UavView {
    /// Rows of (x, y, vx, vy): the ego UAV first, then neighbours nearest first.
    pub rows: Vec<[f64; 4]>,
    /// Terrestrial base stations in range.
    pub gbs_cnt: u32,
    /// HAPS links available.
    pub haps_cnt: u32,
}

/// The discretised view: what the UAV prompt shows and `llm-grid` flattens.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Grid {
    /// (1 + neighbours) rows of integers in [-levels, levels], padded with zero rows.
    pub rows: Vec<[i32; 4]>,
    /// Terrestrial base stations in range.
    pub gbs_cnt: u32,
    /// HAPS links available.
    pub haps_cnt: u32,
}

impl Grid {
    /// The flattened matrix, then gbs_cnt and haps_cnt (capped at [`COUNT_CAP`]).
    pub fn to_vector(&self) -> Vec<f32> {
        let mut v: Vec<f32> = self.rows.iter().flatten().map(|&x| x as f32).collect();
        v.push((self.gbs_cnt as f32).min(COUNT_CAP));
        v.push((self.haps_cnt as f32).min(COUNT_CAP));
        v
    }
}

/// `llm-grid`: the seed paper's UAV observation matrix, which normalises x, y, vx, vy by
/// `params.bounds` and shows small integers (`params.levels`), for `params.neighbours`
/// neighbours.
#[derive(Clone, Debug)]
pub struct GridEncoder {
    params: EncoderParams,
}

impl GridEncoder {
    /// Name in scenario configs.
    pub const NAME: &'static str = "llm-grid";

    /// The encoder for these bounds, levels and neighbours.
    pub fn new(params: EncoderParams) -> Self {
        Self { params }
    }

    fn build(params: &EncoderParams) -> Box<dyn StateEncoder> {
        Box::new(GridEncoder::new(params.clone()))
    }

    /// The ego UAV and its nearest neighbours as (x, y, vx, vy) rows: x the longitudinal
    /// offset, y the vertical offset (lanes are altitudes), vx the speed, vy the vertical
    /// speed; the ego's y is its height above the lowest UAV.
    pub fn view(&self, observation: &Observation, ego: usize) -> UavView {
        let me = &observation.uavs[ego];
        let lowest = observation
            .uavs
            .iter()
            .map(|u| u.z)
            .fold(f64::INFINITY, f64::min);
        let lowest = if lowest.is_finite() {
            lowest.min(me.z)
        } else {
            me.z
        };
        let mut rows = vec![[0.0, me.z - lowest, me.speed, me.vertical_speed_mps]];
        for other in observation.nearest(ego, self.params.neighbours) {
            let u = &observation.uavs[other];
            rows.push([u.x - me.x, u.z - me.z, u.speed, u.vertical_speed_mps]);
        }
        UavView {
            rows,
            gbs_cnt: me.radio.n_r,
            haps_cnt: me.radio.n_h,
        }
    }

    /// The discretised matrix of `view`, (1 + neighbours) rows, padded with zero rows.
    pub fn grid(&self, view: &UavView) -> Grid {
        let levels = f64::from(self.params.levels);
        let bounds = self.params.bounds;
        let rows = (0..=self.params.neighbours)
            .map(|r| {
                let row = view.rows.get(r).copied().unwrap_or([0.0; 4]);
                std::array::from_fn(|c| {
                    let norm = (row[c] / bounds[c]).clamp(-1.0, 1.0);
                    // NaN clamps to NaN and casts to 0: a missing reading reads as "no offset".
                    (norm * levels).round() as i32
                })
            })
            .collect();
        Grid {
            rows,
            gbs_cnt: view.gbs_cnt,
            haps_cnt: view.haps_cnt,
        }
    }
}

impl StateEncoder for GridEncoder {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn dim(&self) -> usize {
        (1 + self.params.neighbours) * 4 + 2
    }

    fn encode(&self, observation: &Observation, ego: usize) -> Vec<f32> {
        self.grid(&self.view(observation, ego)).to_vector()
    }

    /// Grid entries in [-levels, levels]; the two counts in [0, [`COUNT_CAP`]].
    fn bounds(&self) -> Vec<(f32, f32)> {
        let level = self.params.levels as f32;
        let mut out = vec![(-level, level); (1 + self.params.neighbours) * 4];
        out.extend([(0.0, COUNT_CAP); 2]);
        out
    }
}

/// `haps-summary`: the HAPS load whatever the number of UAVs, for the meta-controller.
/// Reads no parameters and ignores `ego`.
///
/// (B_t/C, HAPS-served count, offloaded count, lowest HAPS-served rate / C, highest
/// offloaded rate / C), with C taken as 1 when the capacity is not positive and the
/// extremes 0 when there is no such UAV.
#[derive(Clone, Copy, Debug, Default)]
pub struct HapsSummaryEncoder;

impl HapsSummaryEncoder {
    /// Name in scenario configs.
    pub const NAME: &'static str = "haps-summary";

    fn build(_params: &EncoderParams) -> Box<dyn StateEncoder> {
        Box::new(HapsSummaryEncoder)
    }
}

impl StateEncoder for HapsSummaryEncoder {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn dim(&self) -> usize {
        5
    }

    fn encode(&self, observation: &Observation, _ego: usize) -> Vec<f32> {
        let haps = &observation.haps;
        let c = if haps.capacity_mbps > 0.0 {
            haps.capacity_mbps
        } else {
            1.0
        };
        let radios = observation.uavs.iter().map(|u| &u.radio);
        let attached = radios
            .clone()
            .filter(|r| r.serving_kind == Some(StationKind::Haps));
        let offloaded = radios.filter(|r| r.offloaded);
        let min_attached = attached
            .clone()
            .map(|r| r.rate_mbps)
            .fold(f64::NAN, f64::min);
        let max_offloaded = offloaded
            .clone()
            .map(|r| r.rate_mbps)
            .fold(f64::NAN, f64::max);
        let ratio = |rate: f64| if rate.is_nan() { 0.0 } else { rate / c };
        let values = [
            haps.load_mbps / c,
            attached.count() as f64,
            offloaded.count() as f64,
            ratio(min_attached),
            ratio(max_offloaded),
        ];
        values
            .iter()
            .zip(self.bounds())
            .map(|(&x, (low, high))| (x as f32).clamp(low, high))
            .collect()
    }

    /// Load and rates per capacity C in [0, 100]; the two counts in [0, [`COUNT_CAP`]].
    fn bounds(&self) -> Vec<(f32, f32)> {
        vec![
            (0.0, 100.0),
            (0.0, COUNT_CAP),
            (0.0, COUNT_CAP),
            (0.0, 100.0),
            (0.0, 100.0),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{RadioObservation, UavKey, UavObservation};

    fn uav(key: u32, x: f64, z: f64) -> UavObservation {
        UavObservation {
            key: UavKey(key),
            id: format!("uav{key}"),
            x,
            y: 0.0,
            z,
            speed: 10.0,
            vertical_speed_mps: 0.0,
            heading_deg: 90.0,
            lane_index: 0,
            lane_count: 5,
            leader_gap_m: None,
            leader_speed: None,
            target_speed: 10.0,
            radio: RadioObservation::default(),
            allowed: Default::default(),
        }
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let err = build_encoder("grid", &EncoderParams::default())
            .err()
            .expect("unknown");
        let msg = err.to_string();
        assert!(msg.contains("'grid'"), "{msg}");
        assert!(msg.contains("rl, rl-rows, llm-grid, haps-summary"), "{msg}");
    }

    #[test]
    fn every_encoder_keeps_its_dimension() {
        let obs = Observation {
            speed_range: (5.0, 20.0),
            uavs: vec![uav(0, 0.0, 50.0), uav(1, 30.0, 75.0)],
            ..Default::default()
        };
        for (name, _) in ENCODERS {
            let e = build_encoder(name, &EncoderParams::default()).unwrap();
            assert_eq!(e.name(), *name);
            assert_eq!(e.encode(&obs, 0).len(), e.dim(), "{name}");
        }
    }

    #[test]
    fn rl_rows_is_rl_without_the_room_features() {
        let obs = Observation {
            speed_range: (5.0, 20.0),
            uavs: vec![uav(0, 0.0, 50.0), uav(1, 30.0, 75.0), uav(2, 2.0, 100.0)],
            ..Default::default()
        };
        let params = EncoderParams::default();
        let rows = build_encoder(RlEncoder::ROWS_NAME, &params).unwrap();
        let rl = build_encoder(RlEncoder::NAME, &params).unwrap();
        let (short, long) = (rows.encode(&obs, 0), rl.encode(&obs, 0));
        assert_eq!(long.len(), short.len() + features::ROOM_FEATURES);
        assert_eq!(&long[..short.len()], short.as_slice());
        assert_eq!(&long[short.len()..], &features::room_features(&obs, 0));
    }

    #[test]
    fn discretisation_clamps_and_pads() {
        let grid = GridEncoder::new(EncoderParams::default()).grid(&UavView {
            rows: vec![[50.0, -300.0, 20.0, 0.0]],
            gbs_cnt: 2,
            haps_cnt: 1,
        });
        assert_eq!(grid.rows.len(), 5);
        assert_eq!(grid.rows[0], [3, -5, 5, 0]);
        assert_eq!(grid.rows[1], [0; 4]);
        assert_eq!(&grid.to_vector()[20..], &[2.0, 1.0]);
    }

    #[test]
    fn grid_rows_read_offsets_and_vertical_speed() {
        let mut obs = Observation {
            uavs: vec![uav(0, 0.0, 75.0), uav(1, 40.0, 50.0)],
            ..Default::default()
        };
        obs.uavs[1].vertical_speed_mps = -12.5;
        let view = GridEncoder::new(EncoderParams::default()).view(&obs, 0);
        assert_eq!(
            view.rows,
            vec![[0.0, 25.0, 10.0, 0.0], [40.0, -25.0, 10.0, -12.5]]
        );
    }

    #[test]
    fn haps_summary_by_hand() {
        let mut obs = Observation::default();
        obs.haps.load_mbps = 50.0;
        obs.haps.capacity_mbps = 100.0;
        let mut on_haps = uav(0, 0.0, 50.0);
        on_haps.radio.serving_kind = Some(StationKind::Haps);
        on_haps.radio.rate_mbps = 20.0;
        let mut off = uav(1, 0.0, 50.0);
        off.radio.offloaded = true;
        off.radio.rate_mbps = 30.0;
        obs.uavs = vec![on_haps, off];
        assert_eq!(
            HapsSummaryEncoder.encode(&obs, 0),
            vec![0.5, 1.0, 1.0, 0.2, 0.3]
        );
        assert_eq!(
            HapsSummaryEncoder.encode(&Observation::default(), 0),
            vec![0.0; 5]
        );
    }
}
