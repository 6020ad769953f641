//! Stations (TBS and the HAPS) and how they are laid along the corridor.

use std::fmt;

use nalgebra::{Point3, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Serialize, Serializer, ser::SerializeStruct};

use crate::config::ChannelConfig;
use crate::error::ChannelError;

/// Straight corridor the stations are laid along (from the SUMO network): start/end in metres (x, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corridor {
    /// Centre-line start (x, y) in metres.
    pub start: [f64; 2],
    /// Centre-line end (x, y) in metres.
    pub end: [f64; 2],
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

/// TBS either listed in config or generated from the seed (N stations spread along the corridor,
/// laterally offset within a band, random sector azimuth), plus one HAPS (20 km up, above the
/// corridor middle by default). The HAPS is the last station.
///
/// Generated TBS k sits at fraction (k + ½)/N along the corridor, offset along its left normal by
/// U(−band, band); sector-0 azimuths are U[0°, 360°). Draws come from ChaCha8 seeded with `seed`,
/// two per station (offset, then azimuth), so a layout depends only on (config, corridor, seed).
pub fn layout_stations(
    cfg: &ChannelConfig,
    corridor: &Corridor,
    seed: u64,
) -> Result<Vec<Station>, ChannelError> {
    cfg.validate()?;
    let a = Vector2::from(corridor.start);
    let b = Vector2::from(corridor.end);
    if !(a.iter().chain(b.iter()).all(|v| v.is_finite())) {
        return Err(ChannelError::InvalidCorridor {
            reason: format!(
                "start {:?} / end {:?} must be finite",
                corridor.start, corridor.end
            ),
        });
    }
    let axis = b - a;
    let length = axis.norm();
    let needs_axis = cfg.tbs_positions.is_none();
    if needs_axis && length <= 0.0 {
        return Err(ChannelError::InvalidCorridor {
            reason: "has zero length; cannot spread generated TBS along it".into(),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let tbs = |id: usize, xy: Vector2<f64>, azimuth: f64| Station {
        id,
        kind: StationKind::Tbs,
        position: Point3::new(xy.x, xy.y, cfg.tbs_height_m),
        sector0_azimuth_deg: azimuth,
        downtilt_deg: cfg.downtilt_deg,
        n_elements: cfg.n_elements,
        tx_power_dbm: cfg.tbs_tx_power_dbm,
    };
    let mut stations = Vec::with_capacity(cfg.tbs_count() + 1);
    match &cfg.tbs_positions {
        Some(list) => {
            for (id, xy) in list.iter().enumerate() {
                let azimuth = match &cfg.tbs_azimuths_deg {
                    Some(az) => az[id],
                    None => rng.random_range(0.0..FULL_TURN_DEG),
                };
                stations.push(tbs(id, Vector2::from(*xy), azimuth));
            }
        }
        None => {
            let dir = axis / length;
            let normal = Vector2::new(-dir.y, dir.x);
            let n = cfg.n_tbs;
            for id in 0..n {
                let along = (id as f64 + 0.5) / n as f64;
                let band = cfg.tbs_lateral_band_m;
                let offset = if band > 0.0 {
                    rng.random_range(-band..=band)
                } else {
                    0.0
                };
                let azimuth = rng.random_range(0.0..FULL_TURN_DEG);
                stations.push(tbs(id, a + axis * along + normal * offset, azimuth));
            }
        }
    }
    let haps_xy = cfg.haps_xy.map_or_else(|| (a + b) * 0.5, Vector2::from);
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
