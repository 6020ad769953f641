//! Stations (TBS and the HAPS) and how they are laid out over the roads of the network.

use std::fmt;

use nalgebra::{Point3, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Serialize, Serializer, ser::SerializeStruct};

use crate::config::{ChannelConfig, TbsLayout};
use crate::error::ChannelError;

/// A straight corridor, start/end in metres (x, y): the simplest [`Roads`], for tests and tools.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corridor {
    /// Centre-line start (x, y) in metres.
    pub start: [f64; 2],
    /// Centre-line end (x, y) in metres.
    pub end: [f64; 2],
}

/// The roads UAVs fly along, as centre-line polylines in network coordinates, with the
/// network's extent: what generated station layouts follow.
#[derive(Debug, Clone, PartialEq)]
pub struct Roads {
    /// Straight pieces of every road, in order, with zero-length ones dropped.
    segments: Vec<Segment>,
    /// Total length of the segments (m).
    length: f64,
    /// Lower-left and upper-right corners of the network (m).
    bounds: ([f64; 2], [f64; 2]),
}

/// One straight piece of a road, with the share of the total length before and after it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    start: Vector2<f64>,
    end: Vector2<f64>,
    from_fraction: f64,
    to_fraction: f64,
}

impl Roads {
    /// Roads from centre-line polylines and the network's extent (lower-left, upper-right).
    pub fn new(lines: &[Vec<[f64; 2]>], bounds: ([f64; 2], [f64; 2])) -> Self {
        let pieces: Vec<(Vector2<f64>, Vector2<f64>)> = lines
            .iter()
            .flat_map(|line| line.windows(2))
            .map(|pair| (Vector2::from(pair[0]), Vector2::from(pair[1])))
            .filter(|(a, b)| (b - a).norm() > 0.0)
            .collect();
        let length: f64 = pieces.iter().map(|(a, b)| (b - a).norm()).sum();
        let mut walked = 0.0;
        let segments = pieces
            .into_iter()
            .map(|(start, end)| {
                let from_fraction = walked / length;
                walked += (end - start).norm();
                Segment {
                    start,
                    end,
                    from_fraction,
                    to_fraction: walked / length,
                }
            })
            .collect();
        Self {
            segments,
            length,
            bounds,
        }
    }

    /// Total road length (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Every straight piece of the roads, as (start, end) in metres, for drawing them.
    pub fn segments(&self) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + '_ {
        self.segments
            .iter()
            .map(|s| ([s.start.x, s.start.y], [s.end.x, s.end.y]))
    }

    /// Lower-left and upper-right corners of the network (m).
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        self.bounds
    }

    /// The middle of the network's extent, where the HAPS hovers unless placed.
    pub fn centre(&self) -> Vector2<f64> {
        let (lo, hi) = self.bounds;
        (Vector2::from(lo) + Vector2::from(hi)) * 0.5
    }

    /// The point at `fraction` of the total length, and the road's left normal there.
    fn locate(&self, fraction: f64) -> Option<(Vector2<f64>, Vector2<f64>)> {
        let segment = self
            .segments
            .iter()
            .find(|s| fraction <= s.to_fraction)
            .or(self.segments.last())?;
        let axis = segment.end - segment.start;
        let t = (fraction - segment.from_fraction) / (segment.to_fraction - segment.from_fraction);
        let dir = axis / axis.norm();
        Some((segment.start + axis * t, Vector2::new(-dir.y, dir.x)))
    }
}

impl From<&Corridor> for Roads {
    /// A straight corridor as one road; the network's extent is its two ends.
    fn from(corridor: &Corridor) -> Self {
        let [a, b] = [corridor.start, corridor.end];
        let lo = [a[0].min(b[0]), a[1].min(b[1])];
        let hi = [a[0].max(b[0]), a[1].max(b[1])];
        Roads::new(&[vec![a, b]], (lo, hi))
    }
}

impl From<&Roads> for Roads {
    fn from(roads: &Roads) -> Self {
        roads.clone()
    }
}

/// What kind of station a [`Station`] is; shown and serialised as "TBS" / "HAPS".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum StationKind {
    /// Terrestrial base station with three sectors.
    #[serde(rename = "TBS")]
    Tbs,
    /// The high-altitude platform station.
    #[serde(rename = "HAPS")]
    Haps,
}

impl fmt::Display for StationKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Tbs => "TBS",
            Self::Haps => "HAPS",
        })
    }
}

/// One station. For the HAPS, `tx_power_dbm` is the UAV's P_max (its link is the UAV uplink),
/// `n_elements` is 1 and the angles are 0: its gain is `haps_gain_dbi`.
#[derive(Debug, Clone, PartialEq)]
pub struct Station {
    /// Index in the station list; the HAPS is the last.
    pub id: usize,
    /// TBS or HAPS.
    pub kind: StationKind,
    /// Antenna position in metres; z is the antenna height / altitude.
    pub position: Point3<f64>,
    /// Azimuth α of sector 0 in degrees, counter-clockwise from +x.
    pub sector0_azimuth_deg: f64,
    /// Electrical down-tilt in degrees, positive down.
    pub downtilt_deg: f64,
    /// ULA elements per sector.
    pub n_elements: usize,
    /// Transmit power in dBm.
    pub tx_power_dbm: f64,
}

impl Serialize for Station {
    /// Flat record (id, kind, x, y, z, ...) as the probe's `stations` list wants it.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("Station", 9)?;
        st.serialize_field("id", &self.id)?;
        st.serialize_field("kind", &self.kind)?;
        st.serialize_field("x", &self.position.x)?;
        st.serialize_field("y", &self.position.y)?;
        st.serialize_field("z", &self.position.z)?;
        st.serialize_field("sector0_azimuth_deg", &self.sector0_azimuth_deg)?;
        st.serialize_field("downtilt_deg", &self.downtilt_deg)?;
        st.serialize_field("n_elements", &self.n_elements)?;
        st.serialize_field("tx_power_dbm", &self.tx_power_dbm)?;
        st.end()
    }
}

/// Full turn in degrees, the range sector-0 azimuths are drawn from.
const FULL_TURN_DEG: f64 = 360.0;

/// The TBS of `cfg`'s layout ([`TbsLayout`]) plus one HAPS (20 km up, above the network's
/// centre unless `haps_xy` places it). The HAPS is the last station.
///
/// Draws come from ChaCha8 seeded with `cfg.tbs_layout_seed`, or `seed` (the run's base
/// seed) when that is unset, so a layout depends only on (config, roads, that seed):
/// - `along_roads`: TBS k sits at fraction (k + ½)/N of the roads' total length, offset
///   along the road's left normal by U(−band, band); two draws per station (offset, then
///   azimuth). On one straight road this is the straight-corridor layout of old.
/// - `uniform`: TBS uniform over the network's extent; three draws (x, y, azimuth).
/// - `list` (and `pois`, once read into the list keys): `tbs_positions`, with
///   `tbs_azimuths_deg` or one azimuth draw each, and per-station heights and powers
///   where given.
///
/// Sector-0 azimuths are U[0°, 360°) unless listed.
pub fn layout_stations(
    cfg: &ChannelConfig,
    roads: impl Into<Roads>,
    seed: u64,
) -> Result<Vec<Station>, ChannelError> {
    cfg.validate()?;
    let roads = roads.into();
    let (lo, hi) = roads.bounds();
    if !lo.iter().chain(&hi).all(|v| v.is_finite()) {
        return Err(ChannelError::InvalidCorridor {
            reason: format!("span {lo:?} to {hi:?}, which must be finite"),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.tbs_layout_seed.unwrap_or(seed));
    let per_station = |list: &Option<Vec<f64>>, id: usize, default: f64| {
        list.as_ref().map_or(default, |values| values[id])
    };
    let tbs = |id: usize, xy: Vector2<f64>, azimuth: f64| Station {
        id,
        kind: StationKind::Tbs,
        position: Point3::new(
            xy.x,
            xy.y,
            per_station(&cfg.tbs_heights_m, id, cfg.tbs_height_m),
        ),
        sector0_azimuth_deg: azimuth,
        downtilt_deg: cfg.downtilt_deg,
        n_elements: cfg.n_elements,
        tx_power_dbm: per_station(&cfg.tbs_tx_powers_dbm, id, cfg.tbs_tx_power_dbm),
    };
    let sites = match cfg.layout() {
        TbsLayout::List | TbsLayout::Pois => listed_sites(cfg, &mut rng),
        TbsLayout::AlongRoads => sites_along_roads(cfg, &roads, &mut rng)?,
        TbsLayout::Uniform => uniform_sites(cfg, &roads, &mut rng),
    };
    let mut stations: Vec<Station> = sites
        .into_iter()
        .enumerate()
        .map(|(id, (xy, azimuth))| tbs(id, xy, azimuth))
        .collect();
    let haps_xy = cfg.haps_xy.map_or_else(|| roads.centre(), Vector2::from);
    stations.push(Station {
        id: stations.len(),
        kind: StationKind::Haps,
        position: Point3::new(haps_xy.x, haps_xy.y, cfg.haps_altitude_m),
        sector0_azimuth_deg: 0.0,
        downtilt_deg: 0.0,
        n_elements: 1,
        tx_power_dbm: cfg.uav_tx_power_dbm,
    });
    Ok(stations)
}

/// A TBS ground position and its sector-0 azimuth.
type Site = (Vector2<f64>, f64);

fn azimuth(rng: &mut ChaCha8Rng) -> f64 {
    rng.random_range(0.0..FULL_TURN_DEG)
}

fn listed_sites(cfg: &ChannelConfig, rng: &mut ChaCha8Rng) -> Vec<Site> {
    let list = cfg.tbs_positions.as_deref().unwrap_or_default();
    list.iter()
        .enumerate()
        .map(|(id, xy)| {
            let az = match &cfg.tbs_azimuths_deg {
                Some(az) => az[id],
                None => azimuth(rng),
            };
            (Vector2::from(*xy), az)
        })
        .collect()
}

fn sites_along_roads(
    cfg: &ChannelConfig,
    roads: &Roads,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Site>, ChannelError> {
    if roads.length().is_nan() || roads.length() <= 0.0 {
        return Err(ChannelError::InvalidCorridor {
            reason: "have no piece of positive length; cannot spread generated TBS along them"
                .into(),
        });
    }
    let n = cfg.n_tbs;
    let band = cfg.tbs_lateral_band_m;
    let mut sites = Vec::with_capacity(n);
    for id in 0..n {
        let along = (id as f64 + 0.5) / n as f64;
        let (point, normal) = roads.locate(along).expect("roads of positive length");
        let offset = if band > 0.0 {
            rng.random_range(-band..=band)
        } else {
            0.0
        };
        sites.push((point + normal * offset, azimuth(rng)));
    }
    Ok(sites)
}

fn uniform_sites(cfg: &ChannelConfig, roads: &Roads, rng: &mut ChaCha8Rng) -> Vec<Site> {
    let (lo, hi) = roads.bounds();
    let draw = |rng: &mut ChaCha8Rng, from: f64, to: f64| {
        if to > from {
            rng.random_range(from..=to)
        } else {
            from
        }
    };
    (0..cfg.n_tbs)
        .map(|_| {
            let x = draw(rng, lo[0], hi[0]);
            let y = draw(rng, lo[1], hi[1]);
            (Vector2::new(x, y), azimuth(rng))
        })
        .collect()
}

/// Checks a station list handed to the engine: ids in order, TBS first, exactly one HAPS, last.
pub(crate) fn validate_stations(stations: &[Station]) -> Result<(), ChannelError> {
    let bad = |id: usize, reason: String| Err(ChannelError::InvalidStation { id, reason });
    let Some(last) = stations.last() else {
        return bad(
            0,
            "the station list is empty; need at least one TBS and the HAPS".into(),
        );
    };
    if stations.len() < 2 {
        return bad(0, "need at least one TBS besides the HAPS".into());
    }
    if last.kind != StationKind::Haps {
        return bad(last.id, "the last station must be the HAPS".into());
    }
    for (i, s) in stations.iter().enumerate() {
        if s.id != i {
            return bad(
                i,
                format!(
                    "has id {} but sits at index {i}; ids must equal list positions",
                    s.id
                ),
            );
        }
        if i + 1 < stations.len() && s.kind != StationKind::Tbs {
            return bad(i, "only the last station may be the HAPS".into());
        }
        if !s.position.iter().all(|v| v.is_finite()) {
            return bad(
                i,
                format!("position {:?} must be finite", s.position.coords.as_slice()),
            );
        }
        for (name, v) in [
            ("sector0_azimuth_deg", s.sector0_azimuth_deg),
            ("downtilt_deg", s.downtilt_deg),
            ("tx_power_dbm", s.tx_power_dbm),
        ] {
            if !v.is_finite() {
                return bad(i, format!("{name} must be finite, got {v}"));
            }
        }
        if !(-90.0..=90.0).contains(&s.downtilt_deg) {
            return bad(
                i,
                format!("downtilt_deg must lie in [-90, 90], got {}", s.downtilt_deg),
            );
        }
        if s.n_elements == 0 {
            return bad(i, "n_elements must be at least 1, got 0".into());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corridor() -> Corridor {
        Corridor {
            start: [0.0, -20.0],
            end: [3000.0, -20.0],
        }
    }

    #[test]
    fn generated_layout_spreads_along_corridor_within_band() {
        let cfg = ChannelConfig::default();
        let st = layout_stations(&cfg, &corridor(), 7).unwrap();
        assert_eq!(st.len(), 11);
        for (k, s) in st[..10].iter().enumerate() {
            // Station k at (k + 0.5)/10 of 3000 m: 150, 450, ...
            assert!((s.position.x - (150.0 + 300.0 * k as f64)).abs() < 1e-9);
            assert!((s.position.y + 20.0).abs() <= 200.0);
            assert_eq!(s.position.z, 25.0);
            assert!((0.0..360.0).contains(&s.sector0_azimuth_deg));
            assert_eq!(s.id, k);
        }
        let haps = &st[10];
        assert_eq!(haps.kind, StationKind::Haps);
        assert_eq!(
            (haps.position.x, haps.position.y, haps.position.z),
            (1500.0, -20.0, 20_000.0)
        );
        assert_eq!(st, layout_stations(&cfg, &corridor(), 7).unwrap());
        assert_ne!(st, layout_stations(&cfg, &corridor(), 8).unwrap());
        validate_stations(&st).unwrap();
    }

    #[test]
    fn a_layout_seed_fixes_the_stations_whatever_the_run_seed() {
        let fixed = ChannelConfig {
            tbs_layout_seed: Some(7),
            ..ChannelConfig::default()
        };
        let by_run_seed = layout_stations(&ChannelConfig::default(), &corridor(), 7).unwrap();
        assert_eq!(
            layout_stations(&fixed, &corridor(), 8).unwrap(),
            by_run_seed
        );
        assert_eq!(
            layout_stations(&fixed, &corridor(), 100_000).unwrap(),
            by_run_seed
        );
    }

    #[test]
    fn along_roads_follows_a_bent_road_and_uniform_stays_inside() {
        // 1000 m east, then 1000 m north: half the stations on each leg.
        let roads = Roads::new(
            &[vec![[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0]]],
            ([0.0, -10.0], [1010.0, 1000.0]),
        );
        assert_eq!(roads.length(), 2000.0);
        assert_eq!(roads.centre(), Vector2::new(505.0, 495.0));
        let cfg = ChannelConfig {
            n_tbs: 4,
            tbs_lateral_band_m: 0.0,
            ..ChannelConfig::default()
        };
        let stations = layout_stations(&cfg, &roads, 1).unwrap();
        let xy: Vec<(f64, f64)> = stations[..4]
            .iter()
            .map(|s| (s.position.x, s.position.y))
            .collect();
        assert_eq!(
            xy,
            [(250.0, 0.0), (750.0, 0.0), (1000.0, 250.0), (1000.0, 750.0)]
        );
        assert_eq!(stations[4].position.x, 505.0, "the HAPS above the centre");
        let uniform = ChannelConfig {
            tbs_layout: Some(TbsLayout::Uniform),
            n_tbs: 50,
            ..ChannelConfig::default()
        };
        let a = layout_stations(&uniform, &roads, 7).unwrap();
        assert_eq!(a, layout_stations(&uniform, &roads, 7).unwrap(), "seeded");
        assert!(
            a[..50]
                .iter()
                .all(|s| (0.0..=1010.0).contains(&s.position.x)
                    && (-10.0..=1000.0).contains(&s.position.y))
        );
    }

    #[test]
    fn explicit_layout_is_used_verbatim() {
        let cfg = ChannelConfig {
            tbs_positions: Some(vec![[10.0, 20.0], [30.0, 40.0]]),
            tbs_azimuths_deg: Some(vec![5.0, 6.0]),
            haps_xy: Some([1.0, 2.0]),
            ..ChannelConfig::default()
        };
        let st = layout_stations(&cfg, &corridor(), 0).unwrap();
        assert_eq!(st.len(), 3);
        assert_eq!(st[1].position, Point3::new(30.0, 40.0, 25.0));
        assert_eq!(st[1].sector0_azimuth_deg, 6.0);
        assert_eq!(st[2].position, Point3::new(1.0, 2.0, 20_000.0));
    }

    #[test]
    fn degenerate_corridor_is_rejected() {
        let cfg = ChannelConfig::default();
        let c = Corridor {
            start: [1.0, 1.0],
            end: [1.0, 1.0],
        };
        assert!(matches!(
            layout_stations(&cfg, &c, 0),
            Err(ChannelError::InvalidCorridor { .. })
        ));
        let c = Corridor {
            start: [f64::NAN, 1.0],
            end: [1.0, 1.0],
        };
        assert!(matches!(
            layout_stations(&cfg, &c, 0),
            Err(ChannelError::InvalidCorridor { .. })
        ));
    }

    #[test]
    fn station_lists_are_checked() {
        let cfg = ChannelConfig::default();
        let mut st = layout_stations(&cfg, &corridor(), 1).unwrap();
        st[3].position.x = f64::INFINITY;
        assert!(
            validate_stations(&st)
                .unwrap_err()
                .to_string()
                .contains("station 3")
        );
        let st = layout_stations(&cfg, &corridor(), 1).unwrap();
        assert!(validate_stations(&st[..10]).is_err(), "no HAPS");
        assert!(validate_stations(&st[10..]).is_err(), "no TBS");
        assert!(validate_stations(&[]).is_err());
    }

    #[test]
    fn kind_display_and_serde_agree() {
        assert_eq!(StationKind::Tbs.to_string(), "TBS");
        assert_eq!(StationKind::Haps.to_string(), "HAPS");
    }
}
