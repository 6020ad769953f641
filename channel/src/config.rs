//! The scenario's `[channel]` section: every radio, association and reward constant, with the
//! seed paper's values (3GPP TR 36.777 Table B-1 for the LoS probability) as defaults.

use serde::{Deserialize, Serialize};

use crate::error::ChannelError;

/// Scenario's `[channel]` section; `Default` holds the seed paper's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChannelConfig {
    // ---- terrestrial base stations (TBS), ground-to-air downlink ----
    /// TBS carrier frequency f_c in Hz (FSPL of eq. 7).
    pub carrier_freq_hz: f64,
    /// TBS channel bandwidth W in Hz (noise and rate).
    pub bandwidth_hz: f64,
    /// Thermal noise density in dBm/Hz, shared by the TBS and HAPS noise terms.
    pub noise_psd_dbm_per_hz: f64,
    /// UAV receiver noise figure NF in dB on the TBS downlink.
    pub noise_figure_db: f64,
    /// TBS transmit power P_T per sector in dBm (eq. 8).
    pub tbs_tx_power_dbm: f64,
    /// TBS antenna height h in metres.
    pub tbs_height_m: f64,
    /// Elements N of each sector's vertical ULA (eq. 4).
    pub n_elements: usize,
    /// Electrical down-tilt in degrees, positive down; ζ_d = −downtilt (eq. 4).
    pub downtilt_deg: f64,
    /// Sector boresights relative to the station's sector-0 azimuth α, degrees.
    pub sector_offsets_deg: [f64; 3],
    /// Peak element gain B_max in dBi (eq. 3, TR 36.873 Table 7.1-1).
    pub element_max_gain_dbi: f64,
    /// 3 dB beamwidth φ_3dB = ζ_3dB in degrees (eqs. 1-2).
    pub element_beamwidth_deg: f64,
    /// Front-to-back ratio A_m / B_m in dB: horizontal and total attenuation cap (eqs. 1, 3).
    pub element_max_attenuation_db: f64,
    /// Vertical side-lobe level SLA_V in dB (eq. 2).
    pub element_sla_db: f64,
    /// Floor on the linear array power gain F², so a null never gives −∞ dB.
    pub array_gain_floor: f64,
    /// Excess loss η_LoS over free space in dB for LoS links (eq. 7).
    pub eta_los_db: f64,
    /// Excess loss η_NLoS over free space in dB for NLoS links (eq. 7).
    pub eta_nlos_db: f64,
    /// Shortest 3D distance used in any link budget, so co-located nodes stay finite.
    pub min_distance_m: f64,
    /// A TBS is a candidate while its received power is at least this, in dBm: the
    /// paper's P_min. Its P_max (-80 dBm, "the received signal power is constrained
    /// within [P_min, P_max]") is not applied: under the paper's own link budget 93% of
    /// the links and every UAV's best one lie above it (median best -49.6 dBm;
    /// `python -m skylane_research.tools.received_power`), so a clamp would make every
    /// station in range equal and the SINR the same for all.
    pub candidate_threshold_dbm: f64,
    /// TR 36.777 UMa-AV LoS probability coefficients (eq. 6).
    pub los: LosConfig,

    // ---- HAPS, UAV uplink ----
    /// HAPS altitude in metres.
    pub haps_altitude_m: f64,
    /// HAPS ground position (x, y) in metres; `None` puts it above the network's centre.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub haps_xy: Option<[f64; 2]>,
    /// UAV-HAPS carrier f_H in Hz (eq. 10).
    pub haps_freq_hz: f64,
    /// HAPS directional antenna gain G_H in dBi (eq. 10).
    pub haps_gain_dbi: f64,
    /// Rician K-factor of |h|² in dB (eq. 10).
    pub haps_rician_k_db: f64,
    /// Total HAPS bandwidth B in Hz, split among attached UAVs (eq. 11).
    pub haps_bandwidth_hz: f64,
    /// Extra noise over the thermal density on the HAPS link, dB: N0 = noise_psd + this (eq. 11).
    pub haps_noise_figure_db: f64,
    /// UAV maximum transmit power P_max in dBm (eq. 11).
    pub uav_tx_power_dbm: f64,
    /// Power share p of P_max a UAV spends on its HAPS link, in (0, 1] (eq. 11).
    pub haps_power_share: f64,
    /// HAPS backhaul capacity C in Mbps; saturated when the load exceeds it.
    pub haps_capacity_mbps: f64,

    // ---- association (eq. 12, t1/t2/t3) ----
    /// TBS quota Q_R: a TBS at quota takes no new UAV.
    pub quota_tbs: u32,
    /// HAPS quota Q_H.
    pub quota_haps: u32,
    /// Handover coefficient μ for keeping the current station (eq. 12).
    pub mu_stay: f64,
    /// μ for a TBS→TBS (horizontal) switch (eq. 12).
    pub mu_tbs_to_tbs: f64,
    /// μ for a switch between a TBS and the HAPS, either way (eq. 12).
    pub mu_tbs_haps: f64,
    /// Rate in Mbps a link must reach to count in n_R / n_H; 0 makes n_R the plain candidate count.
    pub target_rate_mbps: f64,

    // ---- station layout ----
    /// How the TBS are laid out; unset, `list` when `tbs_positions` is given and
    /// `along_roads` otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tbs_layout: Option<TbsLayout>,
    /// Number of generated TBS (`along_roads`, `uniform`; the paper uses 5, 10, 15 or 20).
    pub n_tbs: usize,
    /// `along_roads` TBS are offset from the road's centre line by up to ± this many metres.
    pub tbs_lateral_band_m: f64,
    /// Seed of the station layout's draws (positions, azimuths); unset, the run's base seed,
    /// so every `--seed` is also a new deployment. Set it to train and test on one deployment.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tbs_layout_seed: Option<u64>,
    /// Explicit TBS ground positions (x, y) in metres; overrides `n_tbs`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tbs_positions: Option<Vec<[f64; 2]>>,
    /// Explicit sector-0 azimuths in degrees, one per `tbs_positions` entry; drawn from the seed if absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tbs_azimuths_deg: Option<Vec<f64>>,
    /// Antenna heights in metres, one per `tbs_positions` entry; `tbs_height_m` if absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tbs_heights_m: Option<Vec<f64>>,
    /// Transmit powers in dBm, one per `tbs_positions` entry; `tbs_tx_power_dbm` if absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tbs_tx_powers_dbm: Option<Vec<f64>>,
    /// SUMO additional file whose `<poi type="tbs">` elements place the TBS
    /// (`tbs_layout = "pois"`); relative to the scenario file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tbs_poi_file: Option<std::path::PathBuf>,

    /// Reward weights w and η (eqs. 13-15).
    pub rewards: RewardConfig,
}

/// TR 36.777 Table B-1 UMa-AV LoS probability: d1 = max(a·log10 h − b, d1_min), p1 = c·log10 h − d.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LosConfig {
    /// Slope of d1 in metres per decade of height (460).
    pub d1_slope: f64,
    /// Offset of d1 in metres (700).
    pub d1_offset: f64,
    /// Lower bound on d1 in metres (18).
    pub d1_min_m: f64,
    /// Slope of p1 in metres per decade of height (4300).
    pub p1_slope: f64,
    /// Offset of p1 in metres (3800).
    pub p1_offset: f64,
    /// UAV heights are clamped up to this before use (22.5 m, the UMa-AV lower bound).
    pub min_height_m: f64,
    /// Above this height the link is LoS with probability 1 (100 m).
    pub full_los_height_m: f64,
}

/// How r_tran (eq. 14) is put on a scale.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TransportMap {
    /// Onto [0, 1], from eq. 14's least to its greatest value (our reading of the
    /// paper's "negative returns are avoided to discourage premature termination": a
    /// step never costs reward, so ending early only loses what later steps would give,
    /// as highway-env's `normalize_reward` maps its reward).
    #[default]
    UnitInterval,
    /// Eq. 14 as printed: a collision step is negative.
    Raw,
}

/// Reward weights: w = (0.4, 1.0, 0.1, 1.0), η = (1, 1, 0.1) by default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// Weight of the normalised speed in r_tran (eq. 14).
    pub w1: f64,
    /// Weight of the collision indicator δ_c in r_tran (eq. 14).
    pub w2: f64,
    /// Weight of the lane-change ratio χ in r_tran (eq. 14).
    pub w3: f64,
    /// Weight of the normalised WR in r_tele (eq. 15).
    pub w4: f64,
    /// Weight of ΣWR / C in r_meta (eq. 13).
    pub eta1: f64,
    /// Weight of the saturation indicator in r_meta (eq. 13).
    pub eta2: f64,
    /// Cost per enforced handover in r_meta (eq. 13).
    pub eta3: f64,
    /// The scale of r_tran: onto [0, 1] (default) or eq. 14 as printed (`raw`).
    pub transport_map: TransportMap,
    /// Clamp eq. 14's speed term (v − v_min)/(v_max − v_min) to [0, 1], so a UAV slower
    /// than v_min (braking in a queue) is not scored below zero speed reward; the paper
    /// defines the term over [v_min, v_max] only.
    pub clamp_speed_term: bool,
}

impl Default for ChannelConfig {
    fn default() -> Self {
        Self {
            carrier_freq_hz: 2.1e9,
            bandwidth_hz: 20e6,
            noise_psd_dbm_per_hz: -174.0,
            noise_figure_db: 7.0,
            tbs_tx_power_dbm: 40.0,
            tbs_height_m: 25.0,
            n_elements: 8,
            downtilt_deg: 10.0,
            sector_offsets_deg: [0.0, 120.0, 240.0],
            element_max_gain_dbi: 8.0,
            element_beamwidth_deg: 65.0,
            element_max_attenuation_db: 30.0,
            element_sla_db: 30.0,
            array_gain_floor: 1e-3,
            eta_los_db: 1.0,
            eta_nlos_db: 20.0,
            min_distance_m: 1.0,
            candidate_threshold_dbm: -100.0,
            los: LosConfig::default(),
            haps_altitude_m: 20_000.0,
            haps_xy: None,
            haps_freq_hz: 2e9,
            haps_gain_dbi: 17.0,
            haps_rician_k_db: 10.0,
            haps_bandwidth_hz: 20e6,
            haps_noise_figure_db: 5.0,
            uav_tx_power_dbm: 23.0,
            haps_power_share: 1.0,
            haps_capacity_mbps: 100.0,
            quota_tbs: 3,
            quota_haps: 10,
            mu_stay: 0.0,
            mu_tbs_to_tbs: 0.2,
            mu_tbs_haps: 0.5,
            target_rate_mbps: 0.0,
            n_tbs: 10,
            tbs_layout: None,
            tbs_lateral_band_m: 200.0,
            tbs_layout_seed: None,
            tbs_positions: None,
            tbs_azimuths_deg: None,
            tbs_heights_m: None,
            tbs_tx_powers_dbm: None,
            tbs_poi_file: None,
            rewards: RewardConfig::default(),
        }
    }
}

impl Default for LosConfig {
    fn default() -> Self {
        Self {
            d1_slope: 460.0,
            d1_offset: 700.0,
            d1_min_m: 18.0,
            p1_slope: 4300.0,
            p1_offset: 3800.0,
            min_height_m: 22.5,
            full_los_height_m: 100.0,
        }
    }
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            w1: 0.4,
            w2: 1.0,
            w3: 0.1,
            w4: 1.0,
            eta1: 1.0,
            eta2: 1.0,
            eta3: 0.1,
            transport_map: TransportMap::UnitInterval,
            clamp_speed_term: true,
        }
    }
}

/// Field checks, each naming the field the way the scenario spells it.
struct Check;

impl Check {
    fn finite(field: &str, v: f64) -> Result<f64, ChannelError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(ChannelError::config(field, "must be a finite number", v))
        }
    }
    fn positive(field: &str, v: f64) -> Result<(), ChannelError> {
        if Self::finite(field, v)? > 0.0 {
            Ok(())
        } else {
            Err(ChannelError::config(field, "must be positive", v))
        }
    }
    fn non_negative(field: &str, v: f64) -> Result<(), ChannelError> {
        if Self::finite(field, v)? >= 0.0 {
            Ok(())
        } else {
            Err(ChannelError::config(field, "must not be negative", v))
        }
    }
    fn within(
        field: &str,
        v: f64,
        lo: f64,
        hi: f64,
        requirement: &str,
    ) -> Result<(), ChannelError> {
        let v = Self::finite(field, v)?;
        if (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(ChannelError::config(field, requirement, v))
        }
    }
    fn at_least_one(field: &str, v: u64) -> Result<(), ChannelError> {
        if v >= 1 {
            Ok(())
        } else {
            Err(ChannelError::config(field, "must be at least 1", v))
        }
    }
    /// Transmit powers: a dBm value below 0 (under 1 mW) is treated as a sign or unit mistake.
    fn power_dbm(field: &str, v: f64) -> Result<(), ChannelError> {
        if Self::finite(field, v)? >= 0.0 {
            Ok(())
        } else {
            Err(ChannelError::config(
                field,
                "must not be negative (dBm below 0 is under 1 mW, likely a unit mistake)",
                v,
            ))
        }
    }
}

impl ChannelConfig {
    /// Rejects anything that would make a link budget NaN/∞ or an association impossible; run at load time.
    pub fn validate(&self) -> Result<(), ChannelError> {
        self.validate_tbs_radio()?;
        self.validate_haps()?;
        self.validate_association()?;
        self.validate_tbs_sites()?;
        self.rewards.validate()
    }

    /// The terrestrial link budget's parameters: carrier, noise, antennas, path loss, LoS.
    fn validate_tbs_radio(&self) -> Result<(), ChannelError> {
        Check::positive("carrier_freq_hz", self.carrier_freq_hz)?;
        Check::positive("bandwidth_hz", self.bandwidth_hz)?;
        Check::finite("noise_psd_dbm_per_hz", self.noise_psd_dbm_per_hz)?;
        Check::non_negative("noise_figure_db", self.noise_figure_db)?;
        Check::power_dbm("tbs_tx_power_dbm", self.tbs_tx_power_dbm)?;
        Check::positive("tbs_height_m", self.tbs_height_m)?;
        Check::at_least_one("n_elements", self.n_elements as u64)?;
        Check::within(
            "downtilt_deg",
            self.downtilt_deg,
            -90.0,
            90.0,
            "must lie in [-90, 90]",
        )?;
        for (s, &off) in self.sector_offsets_deg.iter().enumerate() {
            Check::finite(&format!("sector_offsets_deg[{s}]"), off)?;
        }
        Check::finite("element_max_gain_dbi", self.element_max_gain_dbi)?;
        Check::positive("element_beamwidth_deg", self.element_beamwidth_deg)?;
        Check::non_negative(
            "element_max_attenuation_db",
            self.element_max_attenuation_db,
        )?;
        Check::non_negative("element_sla_db", self.element_sla_db)?;
        Check::positive("array_gain_floor", self.array_gain_floor)?;
        Check::finite("eta_los_db", self.eta_los_db)?;
        Check::finite("eta_nlos_db", self.eta_nlos_db)?;
        Check::positive("min_distance_m", self.min_distance_m)?;
        Check::finite("candidate_threshold_dbm", self.candidate_threshold_dbm)?;
        self.los.validate()
    }

    /// The HAPS link's parameters.
    fn validate_haps(&self) -> Result<(), ChannelError> {
        Check::positive("haps_altitude_m", self.haps_altitude_m)?;
        if let Some([x, y]) = self.haps_xy {
            Check::finite("haps_xy[0]", x)?;
            Check::finite("haps_xy[1]", y)?;
        }
        Check::positive("haps_freq_hz", self.haps_freq_hz)?;
        Check::finite("haps_gain_dbi", self.haps_gain_dbi)?;
        Check::finite("haps_rician_k_db", self.haps_rician_k_db)?;
        Check::positive("haps_bandwidth_hz", self.haps_bandwidth_hz)?;
        Check::non_negative("haps_noise_figure_db", self.haps_noise_figure_db)?;
        Check::power_dbm("uav_tx_power_dbm", self.uav_tx_power_dbm)?;
        Check::within(
            "haps_power_share",
            self.haps_power_share,
            f64::MIN_POSITIVE,
            1.0,
            "must lie in (0, 1]",
        )?;
        Check::positive("haps_capacity_mbps", self.haps_capacity_mbps)?;
        Ok(())
    }

    /// Quotas, handover costs μ and the target rate of association.
    fn validate_association(&self) -> Result<(), ChannelError> {
        Check::at_least_one("quota_tbs", u64::from(self.quota_tbs))?;
        Check::at_least_one("quota_haps", u64::from(self.quota_haps))?;
        Check::within("mu_stay", self.mu_stay, 0.0, 1.0, "must lie in [0, 1]")?;
        Check::within(
            "mu_tbs_to_tbs",
            self.mu_tbs_to_tbs,
            0.0,
            1.0,
            "must lie in [0, 1]",
        )?;
        Check::within(
            "mu_tbs_haps",
            self.mu_tbs_haps,
            0.0,
            1.0,
            "must lie in [0, 1]",
        )?;
        Check::non_negative("target_rate_mbps", self.target_rate_mbps)?;
        Ok(())
    }

    /// Where the TBS stand: the layout, an explicit position list and its per-station lists.
    fn validate_tbs_sites(&self) -> Result<(), ChannelError> {
        Check::non_negative("tbs_lateral_band_m", self.tbs_lateral_band_m)?;
        self.validate_layout()?;
        match &self.tbs_positions {
            None => Check::at_least_one("n_tbs", self.n_tbs as u64)?,
            Some(list) => {
                if list.is_empty() {
                    return Err(ChannelError::config(
                        "tbs_positions",
                        "must list at least one station",
                        "[]",
                    ));
                }
                for (i, [x, y]) in list.iter().enumerate() {
                    Check::finite(&format!("tbs_positions[{i}][0]"), *x)?;
                    Check::finite(&format!("tbs_positions[{i}][1]"), *y)?;
                }
            }
        }
        for (name, list) in [
            ("tbs_azimuths_deg", &self.tbs_azimuths_deg),
            ("tbs_heights_m", &self.tbs_heights_m),
            ("tbs_tx_powers_dbm", &self.tbs_tx_powers_dbm),
        ] {
            self.validate_per_station(name, list.as_deref())?;
        }
        Ok(())
    }

    /// A per-station list must have one finite entry per `tbs_positions` entry.
    fn validate_per_station(&self, name: &str, list: Option<&[f64]>) -> Result<(), ChannelError> {
        let Some(list) = list else { return Ok(()) };
        let n = self.tbs_positions.as_ref().map(Vec::len);
        if n != Some(list.len()) {
            let want = n.map_or("requires tbs_positions".to_owned(), |n| {
                format!("must have {n} entries, one per tbs_positions entry")
            });
            return Err(ChannelError::config(
                name,
                &want,
                format!("{} entries", list.len()),
            ));
        }
        for (i, &v) in list.iter().enumerate() {
            Check::finite(&format!("{name}[{i}]"), v)?;
        }
        Ok(())
    }

    /// Number of TBS the layout will produce.
    pub fn tbs_count(&self) -> usize {
        match self.layout() {
            TbsLayout::List | TbsLayout::Pois => self.tbs_positions.as_ref().map_or(0, Vec::len),
            TbsLayout::AlongRoads | TbsLayout::Uniform => self.n_tbs,
        }
    }

    /// The layout in force: `tbs_layout`, or `list` when `tbs_positions` is given and
    /// `along_roads` otherwise.
    pub fn layout(&self) -> TbsLayout {
        self.tbs_layout.unwrap_or(if self.tbs_positions.is_some() {
            TbsLayout::List
        } else {
            TbsLayout::AlongRoads
        })
    }

    fn validate_layout(&self) -> Result<(), ChannelError> {
        match (self.layout(), &self.tbs_positions) {
            (TbsLayout::Pois, _) if self.tbs_poi_file.is_none() => Err(ChannelError::config(
                "tbs_layout",
                "\"pois\" needs tbs_poi_file",
                "no tbs_poi_file",
            )),
            (TbsLayout::Pois, None) => Err(ChannelError::config(
                "tbs_poi_file",
                "must be read into tbs_positions before the layout",
                "unread",
            )),
            (TbsLayout::List, None) => Err(ChannelError::config(
                "tbs_layout",
                "\"list\" needs tbs_positions",
                "no tbs_positions",
            )),
            (TbsLayout::AlongRoads | TbsLayout::Uniform, Some(_)) => Err(ChannelError::config(
                "tbs_positions",
                "is only read with tbs_layout = \"list\"",
                format!("tbs_layout = \"{}\"", self.layout()),
            )),
            _ => Ok(()),
        }
    }
}

/// How the terrestrial stations are laid out (`[channel] tbs_layout`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TbsLayout {
    /// `n_tbs` stations spread by arc length along the roads UAVs may use, each offset
    /// sideways within `tbs_lateral_band_m`.
    AlongRoads,
    /// `n_tbs` stations uniform over the network's extent.
    Uniform,
    /// The stations of `tbs_positions` (with `tbs_azimuths_deg`, `tbs_heights_m`,
    /// `tbs_tx_powers_dbm` where given).
    List,
    /// The `<poi type="tbs">` elements of `tbs_poi_file`, a SUMO additional file (so
    /// stations can be placed in netedit); skylane reads them into the `list` keys.
    Pois,
}

impl std::fmt::Display for TbsLayout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::AlongRoads => "along_roads",
            Self::Uniform => "uniform",
            Self::List => "list",
            Self::Pois => "pois",
        })
    }
}

impl LosConfig {
    fn validate(&self) -> Result<(), ChannelError> {
        Check::finite("los.d1_slope", self.d1_slope)?;
        Check::finite("los.d1_offset", self.d1_offset)?;
        Check::positive("los.d1_min_m", self.d1_min_m)?;
        Check::finite("los.p1_slope", self.p1_slope)?;
        Check::finite("los.p1_offset", self.p1_offset)?;
        Check::positive("los.min_height_m", self.min_height_m)?;
        Check::finite("los.full_los_height_m", self.full_los_height_m)?;
        if self.full_los_height_m < self.min_height_m {
            return Err(ChannelError::config(
                "los.full_los_height_m",
                &format!("must be at least los.min_height_m ({})", self.min_height_m),
                self.full_los_height_m,
            ));
        }
        // p1 is a decay length: it must stay positive over the whole clamped height range.
        let lowest_p1 = self.p1_slope.min(0.0) * self.full_los_height_m.log10()
            + self.p1_slope.max(0.0) * self.min_height_m.log10()
            - self.p1_offset;
        if lowest_p1 <= 0.0 {
            return Err(ChannelError::config(
                "los.p1_offset",
                "must keep p1 = p1_slope·log10(h) - p1_offset positive for heights in [min_height_m, full_los_height_m]",
                self.p1_offset,
            ));
        }
        Ok(())
    }
}

impl RewardConfig {
    fn validate(&self) -> Result<(), ChannelError> {
        for (name, v) in [
            ("rewards.w1", self.w1),
            ("rewards.w2", self.w2),
            ("rewards.w3", self.w3),
            ("rewards.w4", self.w4),
            ("rewards.eta1", self.eta1),
            ("rewards.eta2", self.eta2),
            ("rewards.eta3", self.eta3),
        ] {
            Check::finite(name, v)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(cfg: ChannelConfig) -> String {
        cfg.validate()
            .expect_err("config should be rejected")
            .to_string()
    }

    #[test]
    fn defaults_are_the_paper_values_and_valid() {
        let c = ChannelConfig::default();
        c.validate().unwrap();
        assert_eq!(
            (
                c.carrier_freq_hz,
                c.bandwidth_hz,
                c.noise_figure_db,
                c.tbs_tx_power_dbm
            ),
            (2.1e9, 20e6, 7.0, 40.0)
        );
        assert_eq!(
            (c.n_elements, c.downtilt_deg, c.tbs_height_m),
            (8, 10.0, 25.0)
        );
        assert_eq!(
            (c.quota_tbs, c.quota_haps, c.haps_capacity_mbps),
            (3, 10, 100.0)
        );
        assert_eq!((c.mu_stay, c.mu_tbs_to_tbs, c.mu_tbs_haps), (0.0, 0.2, 0.5));
        assert_eq!(
            c.rewards,
            RewardConfig {
                w1: 0.4,
                w2: 1.0,
                w3: 0.1,
                w4: 1.0,
                eta1: 1.0,
                eta2: 1.0,
                eta3: 0.1,
                transport_map: TransportMap::UnitInterval,
                clamp_speed_term: true,
            }
        );
    }

    #[test]
    fn parses_a_partial_toml_section() {
        let c: ChannelConfig = toml::from_str(
            "quota_tbs = 4\nhaps_xy = [10.0, 20.0]\ntbs_positions = [[0.0, 0.0], [500.0, 30.0]]\n[los]\nd1_min_m = 20.0\n[rewards]\nw4 = 2.0\n",
        )
        .unwrap();
        c.validate().unwrap();
        assert_eq!(c.quota_tbs, 4);
        assert_eq!(c.haps_xy, Some([10.0, 20.0]));
        assert_eq!(c.tbs_count(), 2);
        assert_eq!(c.los.d1_min_m, 20.0);
        assert_eq!(c.los.d1_slope, 460.0);
        assert_eq!(c.rewards.w4, 2.0);
        assert_eq!(c.rewards.w1, 0.4);
        assert!(
            toml::from_str::<ChannelConfig>("quota_tbz = 4").is_err(),
            "unknown fields are rejected"
        );
        let round: ChannelConfig = toml::from_str(&toml::to_string(&c).unwrap()).unwrap();
        assert_eq!(round, c);
    }

    #[test]
    fn rejects_zero_quotas_with_the_field_name() {
        assert_eq!(
            err(ChannelConfig {
                quota_tbs: 0,
                ..Default::default()
            }),
            "channel.quota_tbs must be at least 1, got 0"
        );
        assert_eq!(
            err(ChannelConfig {
                quota_haps: 0,
                ..Default::default()
            }),
            "channel.quota_haps must be at least 1, got 0"
        );
    }

    #[test]
    fn rejects_non_finite_positions() {
        let e = err(ChannelConfig {
            tbs_positions: Some(vec![[0.0, 0.0], [f64::NAN, 1.0]]),
            ..Default::default()
        });
        assert_eq!(
            e,
            "channel.tbs_positions[1][0] must be a finite number, got NaN"
        );
        let e = err(ChannelConfig {
            haps_xy: Some([0.0, f64::INFINITY]),
            ..Default::default()
        });
        assert_eq!(e, "channel.haps_xy[1] must be a finite number, got inf");
        let e = err(ChannelConfig {
            haps_altitude_m: f64::NAN,
            ..Default::default()
        });
        assert!(
            e.starts_with("channel.haps_altitude_m must be a finite number"),
            "{e}"
        );
        let e = err(ChannelConfig {
            tbs_height_m: f64::NEG_INFINITY,
            ..Default::default()
        });
        assert!(e.starts_with("channel.tbs_height_m"), "{e}");
    }

    #[test]
    fn rejects_zero_stations() {
        assert_eq!(
            err(ChannelConfig {
                n_tbs: 0,
                ..Default::default()
            }),
            "channel.n_tbs must be at least 1, got 0"
        );
        assert_eq!(
            err(ChannelConfig {
                tbs_positions: Some(vec![]),
                ..Default::default()
            }),
            "channel.tbs_positions must list at least one station, got []"
        );
        // An explicit list overrides n_tbs, so n_tbs = 0 is then fine.
        ChannelConfig {
            n_tbs: 0,
            tbs_positions: Some(vec![[0.0, 0.0]]),
            ..Default::default()
        }
        .validate()
        .unwrap();
    }

    #[test]
    fn rejects_bad_bandwidths() {
        assert_eq!(
            err(ChannelConfig {
                bandwidth_hz: -20e6,
                ..Default::default()
            }),
            "channel.bandwidth_hz must be positive, got -20000000"
        );
        assert_eq!(
            err(ChannelConfig {
                bandwidth_hz: 0.0,
                ..Default::default()
            }),
            "channel.bandwidth_hz must be positive, got 0"
        );
        assert!(
            err(ChannelConfig {
                haps_bandwidth_hz: 0.0,
                ..Default::default()
            })
            .starts_with("channel.haps_bandwidth_hz must be positive")
        );
        assert!(
            err(ChannelConfig {
                carrier_freq_hz: -1.0,
                ..Default::default()
            })
            .starts_with("channel.carrier_freq_hz")
        );
    }

    #[test]
    fn rejects_bad_powers_and_capacity() {
        assert!(
            err(ChannelConfig {
                tbs_tx_power_dbm: -3.0,
                ..Default::default()
            })
            .starts_with("channel.tbs_tx_power_dbm must not be negative")
        );
        assert!(
            err(ChannelConfig {
                uav_tx_power_dbm: f64::NAN,
                ..Default::default()
            })
            .starts_with("channel.uav_tx_power_dbm must be a finite")
        );
        assert_eq!(
            err(ChannelConfig {
                haps_power_share: 0.0,
                ..Default::default()
            }),
            "channel.haps_power_share must lie in (0, 1], got 0"
        );
        assert_eq!(
            err(ChannelConfig {
                haps_power_share: -0.5,
                ..Default::default()
            }),
            "channel.haps_power_share must lie in (0, 1], got -0.5"
        );
        assert_eq!(
            err(ChannelConfig {
                haps_capacity_mbps: 0.0,
                ..Default::default()
            }),
            "channel.haps_capacity_mbps must be positive, got 0"
        );
    }

    /// Configs with one field out of range, each with how its error must start.
    fn out_of_range_prefixes() -> Vec<(ChannelConfig, &'static str)> {
        let mut nan_w2 = ChannelConfig::default();
        nan_w2.rewards.w2 = f64::NAN;
        let mut far_p1 = ChannelConfig::default();
        far_p1.los.p1_offset = 9000.0;
        vec![
            (
                ChannelConfig {
                    mu_tbs_haps: 1.5,
                    ..Default::default()
                },
                "channel.mu_tbs_haps must lie in [0, 1]",
            ),
            (
                ChannelConfig {
                    downtilt_deg: 95.0,
                    ..Default::default()
                },
                "channel.downtilt_deg",
            ),
            (
                ChannelConfig {
                    min_distance_m: 0.0,
                    ..Default::default()
                },
                "channel.min_distance_m",
            ),
            (
                ChannelConfig {
                    target_rate_mbps: -1.0,
                    ..Default::default()
                },
                "channel.target_rate_mbps",
            ),
            (
                ChannelConfig {
                    array_gain_floor: 0.0,
                    ..Default::default()
                },
                "channel.array_gain_floor",
            ),
            (nan_w2, "channel.rewards.w2 must be a finite number"),
            (far_p1, "channel.los.p1_offset"),
        ]
    }

    /// Configs with a field out of range, each with its whole error.
    fn out_of_range_errors() -> Vec<(ChannelConfig, &'static str)> {
        vec![
            (
                ChannelConfig {
                    n_elements: 0,
                    ..Default::default()
                },
                "channel.n_elements must be at least 1, got 0",
            ),
            (
                ChannelConfig {
                    tbs_positions: Some(vec![[0.0, 0.0]]),
                    tbs_azimuths_deg: Some(vec![1.0, 2.0]),
                    ..Default::default()
                },
                "channel.tbs_azimuths_deg must have 1 entries, one per tbs_positions entry, got 2 entries",
            ),
            (
                ChannelConfig {
                    tbs_azimuths_deg: Some(vec![1.0]),
                    ..Default::default()
                },
                "channel.tbs_azimuths_deg requires tbs_positions, got 1 entries",
            ),
        ]
    }

    #[test]
    fn rejects_other_out_of_range_fields() {
        for (config, prefix) in out_of_range_prefixes() {
            let e = err(config);
            assert!(e.starts_with(prefix), "{e}");
        }
        for (config, expected) in out_of_range_errors() {
            assert_eq!(err(config), expected);
        }
    }
}
