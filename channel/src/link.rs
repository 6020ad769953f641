//! Ground-to-air TBS links (seed paper eqs. 1-9, TR 36.777 / TR 36.873), evaluated for every
//! UAV × TBS pair each step.
//!
//! Layout: per-station constants are precomputed once; per-UAV LoS terms once per step; outputs
//! are station-major (`[tbs * n_uavs + uav]`) so the inner loop runs over UAVs with every station
//! constant loop-invariant. The loops are split into stages with plain arithmetic bodies so LLVM
//! vectorises them; [`LinkBudget::evaluate`] picks AVX-512 / AVX2 / baseline code at run time.
//! Without FMA contraction every path rounds identically, so results do not depend on the CPU.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::Point3;

use crate::config::{ChannelConfig, LosConfig};
use crate::error::ChannelError;
use crate::fastmath::{self, max, min, select};
use crate::station::{Station, StationKind, validate_stations};
use crate::units;

/// Speed of light in m/s.
pub(crate) const SPEED_OF_LIGHT: f64 = 299_792_458.0;
/// Degrees per radian.
const DEG_PER_RAD: f64 = 180.0 / PI;
/// The element-pattern coefficient "12" of TR 36.873 Table 7.1-1 (eqs. 1-2).
const PATTERN_COEFF: f64 = 12.0;

/// Constants shared by all TBS links, derived from the config once.
#[derive(Debug, Clone)]
pub(crate) struct G2a {
    gmax_dbi: f64,
    inv_beamwidth: f64,
    max_att_db: f64,
    sla_db: f64,
    array_floor: f64,
    eta_los_db: f64,
    eta_nlos_db: f64,
    /// 20·log10(4π f_c / c): FSPL = this + 10·log10(d3²).
    fspl_const_db: f64,
    min_d_sq: f64,
    noise_mw: f64,
    bandwidth_mhz: f64,
    los: LosConfig,
}

impl G2a {
    pub(crate) fn new(cfg: &ChannelConfig) -> Self {
        Self {
            gmax_dbi: cfg.element_max_gain_dbi,
            inv_beamwidth: 1.0 / cfg.element_beamwidth_deg,
            max_att_db: cfg.element_max_attenuation_db,
            sla_db: cfg.element_sla_db,
            array_floor: cfg.array_gain_floor,
            eta_los_db: cfg.eta_los_db,
            eta_nlos_db: cfg.eta_nlos_db,
            fspl_const_db: 2.0 * units::lin_to_db(4.0 * PI * cfg.carrier_freq_hz / SPEED_OF_LIGHT),
            min_d_sq: cfg.min_distance_m * cfg.min_distance_m,
            noise_mw: units::noise_mw(
                cfg.noise_psd_dbm_per_hz,
                cfg.bandwidth_hz,
                cfg.noise_figure_db,
            ),
            bandwidth_mhz: cfg.bandwidth_hz / units::HZ_PER_MHZ,
            los: cfg.los.clone(),
        }
    }

    /// Per-UAV LoS terms (eq. 6): (d1, 1/p1), with d1 = ∞ above the full-LoS height so P_LoS = 1.
    #[inline(always)]
    pub(crate) fn los_params(&self, z: f64) -> (f64, f64) {
        let l = &self.los;
        let h = max(z, l.min_height_m); // TR 36.777 UMa-AV lower bound 22.5 m
        if h > l.full_los_height_m {
            return (f64::INFINITY, 0.0);
        }
        let lh = units::log10(h);
        let d1 = max(l.d1_slope * lh - l.d1_offset, l.d1_min_m);
        let p1 = l.p1_slope * lh - l.p1_offset;
        (d1, 1.0 / p1)
    }

    /// Element gain A_E in dBi at azimuth offset φ and elevation ζ, degrees (eqs. 1-3, TR 36.873 Table 7.1-1).
    #[inline(always)]
    pub(crate) fn element_gain_dbi(&self, phi_deg: f64, zeta_deg: f64) -> f64 {
        let ph = phi_deg * self.inv_beamwidth;
        let ze = zeta_deg * self.inv_beamwidth;
        let a_h = -min(PATTERN_COEFF * ph * ph, self.max_att_db); // eq. (1)
        let a_v = -min(PATTERN_COEFF * ze * ze, self.sla_db); // eq. (2)
        self.gmax_dbi - min(-(a_h + a_v), self.max_att_db) // eq. (3)
    }

    /// Array gain 10·log10(max(F², floor)) in dB from U_{N−1}(cos ψ), since F = U_{N−1}(cos ψ)/√N (eq. 4).
    #[inline(always)]
    pub(crate) fn array_gain_db(&self, u: f64, inv_n: f64) -> f64 {
        units::lin_to_db(max(u * u * inv_n, self.array_floor))
    }

    /// Free-space path loss 20·log10(4π d3 f_c / c) from d3² (TR 36.777 / eq. 7).
    #[inline(always)]
    fn fspl_db(&self, d3_sq: f64) -> f64 {
        self.fspl_const_db + units::lin_to_db(d3_sq)
    }

    /// Probabilistic mean path loss P·(FSPL + η_LoS) + (1 − P)·(FSPL + η_NLoS) (eq. 7).
    #[inline(always)]
    fn mean_path_loss_db(&self, fspl_db: f64, p_los: f64) -> f64 {
        fspl_db + p_los * self.eta_los_db + (1.0 - p_los) * self.eta_nlos_db
    }
}

/// LoS probability (eq. 6, TR 36.777 UMa-AV): 1 within d1, else d1/d2 + e^(−d2/p1)(1 − d1/d2).
#[inline(always)]
pub(crate) fn los_probability(d2: f64, d1: f64, inv_p1: f64) -> f64 {
    let ratio = d1 / d2;
    let far = ratio + fastmath::exp(-d2 * inv_p1) * (1.0 - ratio);
    select(d2 <= d1, 1.0, far)
}

/// U_{n−1}(c) by the Chebyshev recurrence, given 2c; equals sin(nψ)/sin ψ for c = cos ψ and is
/// n at ψ = 0, so eq. 4's removable singularity needs no special case.
#[inline(always)]
pub(crate) fn chebyshev_u(two_c: f64, n: usize) -> f64 {
    if n <= 1 {
        return 1.0;
    }
    let (mut prev, mut cur) = (1.0, two_c);
    for _ in 2..n {
        let next = two_c * cur - prev;
        prev = cur;
        cur = next;
    }
    cur
}

/// One TBS's loop-invariant constants.
#[derive(Debug, Clone)]
pub(crate) struct Tbs {
    x: f64,
    y: f64,
    z: f64,
    tx_dbm: f64,
    /// sin ζ_d with ζ_d = −downtilt (eq. 4).
    sin_tilt: f64,
    n: usize,
    inv_n: f64,
    /// Sector boresight unit vectors (cos, sin) of α + offset_s.
    sec_cos: [f64; 3],
    sec_sin: [f64; 3],
}

impl Tbs {
    fn new(st: &Station, offsets_deg: &[f64; 3]) -> Self {
        let az = offsets_deg.map(|o| (st.sector0_azimuth_deg + o).to_radians());
        Self {
            x: st.position.x,
            y: st.position.y,
            z: st.position.z,
            tx_dbm: st.tx_power_dbm,
            sin_tilt: (-st.downtilt_deg).to_radians().sin(),
            n: st.n_elements,
            inv_n: 1.0 / st.n_elements as f64,
            sec_cos: az.map(f64::cos),
            sec_sin: az.map(f64::sin),
        }
    }
}

/// Geometry and everything of one pair that does not need the array-factor recurrence.
#[derive(Debug, Clone, Copy)]
struct PairA {
    d3: f64,
    zeta_deg: f64,
    elem_dbi: f64,
    two_cos_psi: f64,
    p_los: f64,
    path_loss_db: f64,
}

/// Pair geometry, best-sector element gain, LoS probability and path loss for one UAV.
#[inline(always)]
fn pair_a(k: &G2a, st: &Tbs, ux: f64, uy: f64, uz: f64, d1: f64, inv_p1: f64) -> PairA {
    let dx = ux - st.x;
    let dy = uy - st.y;
    let dz = uz - st.z;
    let d2_sq = dx * dx + dy * dy;
    let d2 = d2_sq.sqrt();
    let d3_sq = max(d2_sq + dz * dz, k.min_d_sq);
    let d3 = d3_sq.sqrt();
    // Best sector: every sector shares ζ and the array factor, and A_E falls with |φ|, so the best
    // sector is the one whose boresight has the largest dot product with the UAV's direction.
    let mut dot = dx * st.sec_cos[0] + dy * st.sec_sin[0];
    let mut cross = dy * st.sec_cos[0] - dx * st.sec_sin[0];
    for s in 1..3 {
        let d = dx * st.sec_cos[s] + dy * st.sec_sin[s];
        let c = dy * st.sec_cos[s] - dx * st.sec_sin[s];
        let better = d > dot;
        dot = select(better, d, dot);
        cross = select(better, c, cross);
    }
    // |φ| = |wrap(β − α_s)| in [0°, 180°]; only φ² enters eq. (1).
    let phi_deg = fastmath::atan2(cross.abs(), dot) * DEG_PER_RAD;
    let zeta_deg = fastmath::atan2(dz, d2) * DEG_PER_RAD; // ζ = atan2(z − h, d2), positive upward
    let elem_dbi = k.element_gain_dbi(phi_deg, zeta_deg);
    let psi = FRAC_PI_2 * (dz / d3 - st.sin_tilt); // ψ = (π/2)(sin ζ − sin ζ_d), eq. (4)
    let cos_psi = fastmath::cos_small(psi);
    let p_los = los_probability(d2, d1, inv_p1); // eq. (6)
    let path_loss_db = k.mean_path_loss_db(k.fspl_db(d3_sq), p_los); // eq. (7)
    PairA {
        d3,
        zeta_deg,
        elem_dbi,
        two_cos_psi: cos_psi + cos_psi,
        p_los,
        path_loss_db,
    }
}

/// One UAV × TBS link budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TbsLink {
    /// 3D distance in metres (clamped below at `min_distance_m`).
    pub distance_m: f64,
    /// Elevation ζ of the UAV seen from the antenna, degrees, positive upward.
    pub elevation_deg: f64,
    /// Best-sector gain A_E + array gain in dBi (eq. 5).
    pub gain_dbi: f64,
    /// LoS probability (eq. 6).
    pub p_los: f64,
    /// Mean path loss in dB (eq. 7).
    pub path_loss_db: f64,
    /// Received power in dBm (eq. 8).
    pub rx_power_dbm: f64,
    /// SINR against every other TBS plus noise, dB (eq. 9).
    pub sinr_db: f64,
    /// Full-bandwidth Shannon rate W·log2(1 + SINR) in Mbps.
    pub rate_mbps: f64,
}

/// Which code path [`LinkBudget::evaluate`] runs; tests force the baseline to compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Isa {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// Every path this CPU can run, baseline first.
    #[cfg(test)]
    fn supported() -> Vec<Self> {
        let mut all = vec![Self::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                all.push(Self::Avx2);
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                all.push(Self::Avx512);
            }
        }
        all
    }

    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Self::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Self::Avx2;
            }
        }
        Self::Baseline
    }
}

/// All-pairs TBS link evaluator with preallocated buffers; the engine's hot path and the benchmark's subject.
#[derive(Debug, Clone)]
pub struct LinkBudget {
    k: G2a,
    tbs: Vec<Tbs>,
    isa: Isa,
    n_uavs: usize,
    // Per-UAV inputs and scratch.
    ux: Vec<f64>,
    uy: Vec<f64>,
    uz: Vec<f64>,
    d1: Vec<f64>,
    inv_p1: Vec<f64>,
    elem: Vec<f64>,
    two_c: Vec<f64>,
    u_prev: Vec<f64>,
    u_cur: Vec<f64>,
    total_mw: Vec<f64>,
    // Station-major outputs.
    distance: Vec<f64>,
    elevation: Vec<f64>,
    gain: Vec<f64>,
    p_los: Vec<f64>,
    path_loss: Vec<f64>,
    pub(crate) rx_dbm: Vec<f64>,
    rx_mw: Vec<f64>,
    pub(crate) sinr_db: Vec<f64>,
    pub(crate) rate: Vec<f64>,
}

impl LinkBudget {
    /// Precomputes per-station constants for the TBS in `stations` (the HAPS entry is skipped).
    pub fn new(cfg: &ChannelConfig, stations: &[Station]) -> Result<Self, ChannelError> {
        cfg.validate()?;
        validate_stations(stations)?;
        let tbs = stations
            .iter()
            .filter(|s| s.kind == StationKind::Tbs)
            .map(|s| Tbs::new(s, &cfg.sector_offsets_deg))
            .collect();
        Ok(Self {
            k: G2a::new(cfg),
            tbs,
            isa: Isa::detect(),
            n_uavs: 0,
            ux: Vec::new(),
            uy: Vec::new(),
            uz: Vec::new(),
            d1: Vec::new(),
            inv_p1: Vec::new(),
            elem: Vec::new(),
            two_c: Vec::new(),
            u_prev: Vec::new(),
            u_cur: Vec::new(),
            total_mw: Vec::new(),
            distance: Vec::new(),
            elevation: Vec::new(),
            gain: Vec::new(),
            p_los: Vec::new(),
            path_loss: Vec::new(),
            rx_dbm: Vec::new(),
            rx_mw: Vec::new(),
            sinr_db: Vec::new(),
            rate: Vec::new(),
        })
    }

    /// Which vector code path `evaluate` runs on this CPU ("avx512", "avx2" or "baseline"), for bench reports.
    pub fn code_path(&self) -> &'static str {
        match self.isa {
            Isa::Baseline => "baseline",
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => "avx2",
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => "avx512",
        }
    }

    /// Number of TBS.
    pub fn n_tbs(&self) -> usize {
        self.tbs.len()
    }

    /// Number of UAVs in the last [`evaluate`](Self::evaluate).
    pub fn n_uavs(&self) -> usize {
        self.n_uavs
    }

    /// Evaluates every UAV × TBS link (eqs. 1-9 and the rate); allocates only when the UAV count grows.
    pub fn evaluate(&mut self, uavs: &[Point3<f64>]) {
        self.evaluate_on(uavs, self.isa);
    }

    fn evaluate_on(&mut self, uavs: &[Point3<f64>], isa: Isa) {
        let n = uavs.len();
        self.n_uavs = n;
        let pairs = n * self.tbs.len();
        for v in [
            &mut self.ux,
            &mut self.uy,
            &mut self.uz,
            &mut self.d1,
            &mut self.inv_p1,
        ] {
            v.resize(n, 0.0);
        }
        for v in [
            &mut self.elem,
            &mut self.two_c,
            &mut self.u_prev,
            &mut self.u_cur,
            &mut self.total_mw,
        ] {
            v.resize(n, 0.0);
        }
        for v in [
            &mut self.distance,
            &mut self.elevation,
            &mut self.gain,
            &mut self.p_los,
            &mut self.path_loss,
            &mut self.rx_dbm,
            &mut self.rx_mw,
            &mut self.sinr_db,
            &mut self.rate,
        ] {
            v.resize(pairs, 0.0);
        }
        for (j, q) in uavs.iter().enumerate() {
            self.ux[j] = q.x;
            self.uy[j] = q.y;
            self.uz[j] = q.z;
            (self.d1[j], self.inv_p1[j]) = self.k.los_params(q.z);
        }
        match isa {
            Isa::Baseline => self.kernel(),
            // SAFETY: this variant is only constructed after the CPU reported AVX2 (`Isa::detect`, `Isa::supported`).
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { self.kernel_avx2() },
            // SAFETY: this variant is only constructed after the CPU reported AVX-512F.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { self.kernel_avx512() },
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn kernel_avx2(&mut self) {
        self.kernel();
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn kernel_avx512(&mut self) {
        self.kernel();
    }

    /// The staged all-pairs loops; inlined into each ISA wrapper so each gets its own vector code.
    #[inline(always)]
    fn kernel(&mut self) {
        self.total_mw[..self.n_uavs].fill(0.0);
        for i in 0..self.tbs.len() {
            self.geometry_and_path_loss(i);
            self.array_polynomial(i);
            self.received_power(i);
        }
        self.sinr_and_rate();
    }

    /// Stage A for TBS `i`: geometry, element gain, LoS, path loss (eqs. 1-3, 6, 7).
    #[inline(always)]
    fn geometry_and_path_loss(&mut self, i: usize) {
        let n = self.n_uavs;
        let (k, st) = (&self.k, &self.tbs[i]);
        let (ux, uy, uz) = (&self.ux[..n], &self.uy[..n], &self.uz[..n]);
        let (d1, inv_p1) = (&self.d1[..n], &self.inv_p1[..n]);
        let elem = &mut self.elem[..n];
        let two_c = &mut self.two_c[..n];
        let row = i * n..(i + 1) * n;
        let dist = &mut self.distance[row.clone()];
        let elev = &mut self.elevation[row.clone()];
        let plos = &mut self.p_los[row.clone()];
        let pl = &mut self.path_loss[row];
        for j in 0..n {
            let a = pair_a(k, st, ux[j], uy[j], uz[j], d1[j], inv_p1[j]);
            dist[j] = a.d3;
            elev[j] = a.zeta_deg;
            plos[j] = a.p_los;
            pl[j] = a.path_loss_db;
            elem[j] = a.elem_dbi;
            two_c[j] = a.two_cos_psi;
        }
    }

    /// Stage B for TBS `i`: U_{N−1}(cos ψ) into `u_cur` (eq. 4).
    #[inline(always)]
    fn array_polynomial(&mut self, i: usize) {
        let n = self.n_uavs;
        let elements = self.tbs[i].n;
        let two_c = &self.two_c[..n];
        let u_prev = &mut self.u_prev[..n];
        let u_cur = &mut self.u_cur[..n];
        // One recurrence step per pass, so each pass vectorises.
        if elements > 1 {
            u_prev.fill(1.0);
            u_cur.copy_from_slice(two_c);
            for _ in 2..elements {
                for j in 0..n {
                    let next = two_c[j] * u_cur[j] - u_prev[j];
                    u_prev[j] = u_cur[j];
                    u_cur[j] = next;
                }
            }
        } else {
            u_cur.fill(1.0);
        }
    }

    /// Stage C for TBS `i`: station gain (eq. 5) and received power (eq. 8), into the totals.
    #[inline(always)]
    fn received_power(&mut self, i: usize) {
        let n = self.n_uavs;
        let (k, st) = (&self.k, &self.tbs[i]);
        let (elem, u_cur) = (&self.elem[..n], &self.u_cur[..n]);
        let total = &mut self.total_mw[..n];
        let row = i * n..(i + 1) * n;
        let pl = &self.path_loss[row.clone()];
        let gain = &mut self.gain[row.clone()];
        let rx_dbm = &mut self.rx_dbm[row.clone()];
        let rx_mw = &mut self.rx_mw[row];
        for j in 0..n {
            let g = elem[j] + k.array_gain_db(u_cur[j], st.inv_n);
            let p = st.tx_dbm + g - pl[j];
            let mw = units::dbm_to_mw(p);
            gain[j] = g;
            rx_dbm[j] = p;
            rx_mw[j] = mw;
            total[j] += mw;
        }
    }

    /// Stage D: SINR against all other TBS (eq. 9) and the rate, for every pair.
    #[inline(always)]
    fn sinr_and_rate(&mut self) {
        let n = self.n_uavs;
        let k = &self.k;
        let total = &self.total_mw[..n];
        // With I = interference + noise, SINR_dB = P_dBm − 10·log10 I and 1 + SINR =
        // (total + noise)/I, so the rate is W·(log2(total + noise) − log2 I): one log per
        // pair and no division.
        let log2_all = &mut self.u_prev[..n];
        for j in 0..n {
            log2_all[j] = fastmath::log2(total[j] + k.noise_mw);
        }
        for i in 0..self.tbs.len() {
            let row = i * n..(i + 1) * n;
            let rx_mw = &self.rx_mw[row.clone()];
            let rx_dbm = &self.rx_dbm[row.clone()];
            let sinr_db = &mut self.sinr_db[row.clone()];
            let rate = &mut self.rate[row];
            for j in 0..n {
                let interference = max(total[j] - rx_mw[j], 0.0) + k.noise_mw;
                let ln_i = fastmath::ln(interference);
                sinr_db[j] = rx_dbm[j] - units::ln_to_db(ln_i);
                rate[j] = k.bandwidth_mhz * max(log2_all[j] - units::ln_to_log2(ln_i), 0.0);
            }
        }
    }

    /// The link of `tbs` (index among the TBS) to `uav` (index in the last evaluate).
    pub fn link(&self, tbs: usize, uav: usize) -> TbsLink {
        assert!(
            tbs < self.tbs.len() && uav < self.n_uavs,
            "link({tbs}, {uav}) out of range"
        );
        let at = tbs * self.n_uavs + uav;
        TbsLink {
            distance_m: self.distance[at],
            elevation_deg: self.elevation[at],
            gain_dbi: self.gain[at],
            p_los: self.p_los[at],
            path_loss_db: self.path_loss[at],
            rx_power_dbm: self.rx_dbm[at],
            sinr_db: self.sinr_db[at],
            rate_mbps: self.rate[at],
        }
    }

    /// Received power (mW) from every TBS at one point, same arithmetic as the kernel, no buffers.
    pub(crate) fn rx_mw_at(&self, q: Point3<f64>) -> impl Iterator<Item = f64> + '_ {
        let (d1, inv_p1) = self.k.los_params(q.z);
        self.tbs.iter().map(move |st| {
            let a = pair_a(&self.k, st, q.x, q.y, q.z, d1, inv_p1);
            let u = chebyshev_u(a.two_cos_psi, st.n);
            let g = a.elem_dbi + self.k.array_gain_db(u, st.inv_n);
            units::dbm_to_mw(st.tx_dbm + g - a.path_loss_db)
        })
    }

    /// Best TBS SINR in dB at one point: SINR_i grows with P_i, so it is the strongest station's.
    pub(crate) fn best_sinr_db_at(&self, q: Point3<f64>) -> f64 {
        let (total, best) = self
            .rx_mw_at(q)
            .fold((0.0, 0.0_f64), |(t, b), mw| (t + mw, b.max(mw)));
        units::lin_to_db(best) - units::lin_to_db(max(total - best, 0.0) + self.k.noise_mw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::station::{Corridor, layout_stations};
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};

    fn g2a() -> G2a {
        G2a::new(&ChannelConfig::default())
    }

    /// One TBS at the origin (sector 0 along +x), the HAPS elsewhere, default config.
    fn one_tbs(azimuth: f64) -> (ChannelConfig, Vec<Station>) {
        let cfg = ChannelConfig {
            tbs_positions: Some(vec![[0.0, 0.0]]),
            tbs_azimuths_deg: Some(vec![azimuth]),
            ..ChannelConfig::default()
        };
        let st = layout_stations(
            &cfg,
            &Corridor {
                start: [0.0, 0.0],
                end: [1.0, 0.0],
            },
            0,
        )
        .unwrap();
        (cfg, st)
    }

    fn budget_at(cfg: &ChannelConfig, st: &[Station], q: Point3<f64>) -> TbsLink {
        let mut lb = LinkBudget::new(cfg, st).unwrap();
        lb.evaluate(&[q]);
        lb.link(0, 0)
    }

    #[test]
    fn fspl_at_one_km() {
        // 4π·f_c/c = 4π·2.1e9/299792458 = 88.0255 m⁻¹; ×1000 m = 88025.5; 20·log10 = 98.8922 dB.
        let k = g2a();
        assert!((k.fspl_db(1000.0 * 1000.0) - 98.892_169_116_561_76).abs() < 1e-9);
    }

    #[test]
    fn los_probability_by_hand() {
        // h = 50 m: log10 50 = 1.69897; d1 = max(460·1.69897 − 700, 18) = 81.526 m;
        // p1 = 4300·1.69897 − 3800 = 3505.571 m. At d2 = 500 m:
        // P = 81.526/500 + e^(−500/3505.571)·(1 − 81.526/500) = 0.163052 + 0.867075·0.836948 = 0.888749.
        let k = g2a();
        let (d1, ip1) = k.los_params(50.0);
        assert!((d1 - 81.526_201_994_568_56).abs() < 1e-9);
        assert!((1.0 / ip1 - 3_505.571_018_644_880_5).abs() < 1e-8);
        assert!((los_probability(500.0, d1, ip1) - 0.888_748_512_240_812_3).abs() < 1e-12);
        // Inside d1 the link is LoS: P = 1.
        assert_eq!(los_probability(80.0, d1, ip1), 1.0);
        // Below 22.5 m the height is clamped: log10 22.5 = 1.3522, d1 = max(622.0 − 700, 18) = 18 m.
        assert_eq!(k.los_params(5.0), k.los_params(22.5));
        assert!((k.los_params(5.0).0 - 18.0).abs() < 1e-12);
        // Above 100 m: P = 1 at any distance.
        let (d1, ip1) = k.los_params(150.0);
        assert_eq!(los_probability(1e5, d1, ip1), 1.0);
    }

    #[test]
    fn element_gain_by_hand() {
        let k = g2a();
        // Boresight: A_H = A_V = 0, A_E = 8 − min(0, 30) = 8 dBi.
        assert_eq!(k.element_gain_dbi(0.0, 0.0), 8.0);
        // φ = 65° (one 3 dB beamwidth): A_H = −12·1² = −12, A_E = 8 − 12 = −4 dBi.
        assert!((k.element_gain_dbi(65.0, 0.0) + 4.0).abs() < 1e-12);
        // φ = 30°, ζ = 20°: A_H = −12(30/65)² = −2.55621, A_V = −12(20/65)² = −1.13609,
        // A_E = 8 − 3.69231 = 4.30769 dBi.
        assert!((k.element_gain_dbi(30.0, 20.0) - 4.307_692_307_692_307).abs() < 1e-12);
        // φ = 110°, ζ = 40°: 12(110/65)² = 34.37 → A_H = −30; A_V = −12(40/65)² = −4.544;
        // −(A_H + A_V) = 34.54 capped at 30, A_E = 8 − 30 = −22 dBi.
        assert!((k.element_gain_dbi(110.0, 40.0) + 22.0).abs() < 1e-12);
    }

    #[test]
    fn array_factor_by_hand() {
        let k = g2a();
        // ψ → 0 (UAV on the tilted boresight ζ = ζ_d): U_7(1) = 8, F² = 8²/8 = 8, 10·log10 8 = 9.0309 dB.
        let u = chebyshev_u(2.0, 8);
        assert_eq!(u, 8.0);
        assert!((k.array_gain_db(u, 1.0 / 8.0) - 9.030_899_869_919_435).abs() < 1e-12);
        // ζ = 0 (horizon), tilt 10°: ψ = (π/2)(0 − sin(−10°)) = (π/2)(0.173648) = 0.272766 rad;
        // F = sin(8ψ)/(√8 sin ψ) = 0.818885/(2.828427·0.269396) = 1.074698, F² = 1.154976 → 0.62573 dB.
        let psi: f64 = FRAC_PI_2 * 10f64.to_radians().sin();
        let u = chebyshev_u(2.0 * psi.cos(), 8);
        assert!((k.array_gain_db(u, 1.0 / 8.0) - 0.625_729_283_486_447_1).abs() < 1e-12);
        // A null is floored at F² = 1e-3, i.e. −30 dB: ψ = π/8 gives sin(8ψ) = 0.
        let u = chebyshev_u(2.0 * (PI / 8.0).cos(), 8);
        assert!((k.array_gain_db(u, 1.0 / 8.0) + 30.0).abs() < 1e-9);
        assert_eq!(chebyshev_u(0.3, 1), 1.0);
    }

    #[test]
    fn whole_budget_on_boresight_by_hand() {
        // TBS at (0,0,25), sector 0 along +x. UAV at (1000, 0, 25 + 1000·tan(−10°)) sits on the
        // tilted boresight: φ = 0, ζ = −10°, ψ = 0.
        // A_V = −12(10/65)² = −0.284024, A_E = 7.715976; array gain 9.030900 → gain 16.746876 dBi.
        // d2 = 1000, z = 25 − 176.327 < 22.5 → h = 22.5, d1 = 18, p1 = 2014.29:
        // P = 0.018 + e^(−1000/2014.29)(0.982) = 0.018 + 0.608690·0.982 = 0.615734.
        let (cfg, st) = one_tbs(0.0);
        let z = 25.0 + 1000.0 * (-10f64).to_radians().tan();
        let l = budget_at(&cfg, &st, Point3::new(1000.0, 0.0, z));
        let d3 = (1000.0f64.powi(2) + (z - 25.0).powi(2)).sqrt();
        assert!((l.distance_m - d3).abs() < 1e-9);
        assert!((l.elevation_deg + 10.0).abs() < 1e-9);
        assert!((l.gain_dbi - 16.746_876).abs() < 1e-6, "{}", l.gain_dbi);
        let lh = 22.5f64.log10();
        let p1 = 4300.0 * lh - 3800.0;
        let p = 0.018 + (-1000.0 / p1).exp() * 0.982;
        assert!((l.p_los - p).abs() < 1e-12);
        let fspl = 20.0 * (4.0 * PI * d3 * 2.1e9 / SPEED_OF_LIGHT).log10();
        let pl = fspl + p * 1.0 + (1.0 - p) * 20.0;
        assert!((l.path_loss_db - pl).abs() < 1e-9);
        // P = P_T + gain − L; one TBS, so SINR = P − noise(−93.9897 dBm).
        assert!((l.rx_power_dbm - (40.0 + l.gain_dbi - pl)).abs() < 1e-9);
        assert!((l.sinr_db - (l.rx_power_dbm + 93.989_700_043_360_19)).abs() < 1e-9);
        let sinr = 10f64.powf(l.sinr_db / 10.0);
        assert!((l.rate_mbps - 20.0 * (1.0 + sinr).log2()).abs() < 1e-9);
    }

    #[test]
    fn best_sector_is_chosen() {
        // UAV due north (β = 90°) of a station with α = 0: sectors at 0/120/240 give |φ| = 90/30/150,
        // so the 120° sector serves with φ = 30°; same as a station rotated so φ = −30°.
        let q = Point3::new(0.0, 500.0, 100.0);
        let (cfg, st) = one_tbs(0.0);
        let a = budget_at(&cfg, &st, q);
        let (cfg2, st2) = one_tbs(120.0);
        let b = budget_at(&cfg2, &st2, q); // sectors at 120/240/360: |φ| = 30/150/90
        assert!((a.gain_dbi - b.gain_dbi).abs() < 1e-12);
        let k = g2a();
        let zeta = (75.0f64).atan2(500.0).to_degrees();
        let expect_elem = k.element_gain_dbi(30.0, zeta);
        let lb = LinkBudget::new(&cfg, &st).unwrap();
        let pa = pair_a(&k, &lb.tbs[0], q.x, q.y, q.z, f64::INFINITY, 0.0);
        assert!((pa.elem_dbi - expect_elem).abs() < 1e-12);
    }

    fn random_case(n_uav: usize, n_tbs: usize, seed: u64) -> (LinkBudget, Vec<Point3<f64>>) {
        let cfg = ChannelConfig {
            n_tbs,
            ..ChannelConfig::default()
        };
        let st = layout_stations(
            &cfg,
            &Corridor {
                start: [0.0, -20.0],
                end: [3000.0, -20.0],
            },
            seed,
        )
        .unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let q = (0..n_uav)
            .map(|_| {
                Point3::new(
                    rng.random_range(-200.0..3200.0),
                    rng.random_range(-300.0..260.0),
                    rng.random_range(0.0..300.0),
                )
            })
            .collect();
        (LinkBudget::new(&cfg, &st).unwrap(), q)
    }

    #[test]
    fn every_isa_path_is_bit_identical_to_baseline() {
        let (mut lb, q) = random_case(37, 13, 3);
        lb.evaluate_on(&q, Isa::Baseline);
        let base = lb.clone();
        for isa in Isa::supported() {
            lb.evaluate_on(&q, isa);
            for (a, b) in [
                (&base.rx_dbm, &lb.rx_dbm),
                (&base.sinr_db, &lb.sinr_db),
                (&base.rate, &lb.rate),
                (&base.gain, &lb.gain),
                (&base.path_loss, &lb.path_loss),
                (&base.p_los, &lb.p_los),
            ] {
                assert!(
                    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
                    "{isa:?} differs from baseline"
                );
            }
        }
        // The point evaluator (probe / heat map) matches the kernel bit for bit too.
        for (j, &qj) in q.iter().enumerate() {
            for (i, mw) in lb.rx_mw_at(qj).enumerate() {
                assert_eq!(mw.to_bits(), lb.rx_mw[i * q.len() + j].to_bits());
            }
        }
    }

    /// `a` in degrees wrapped onto (−180, 180], the paper's azimuth difference.
    fn wrap_deg(a: f64) -> f64 {
        let w = (a + 180.0).rem_euclid(360.0) - 180.0;
        if w == -180.0 { 180.0 } else { w }
    }

    /// Best-sector element plus array gain (eqs. 1-5) toward (dx, dy, dz) from `s`, by libm.
    fn libm_gain_dbi(cfg: &ChannelConfig, s: &Station, dx: f64, dy: f64, dz: f64) -> f64 {
        let d2 = dx.hypot(dy);
        let zeta = dz.atan2(d2).to_degrees();
        let beta = dy.atan2(dx).to_degrees();
        let best = cfg
            .sector_offsets_deg
            .iter()
            .map(|o| {
                let phi = wrap_deg(beta - (s.sector0_azimuth_deg + o));
                let ah = -(12.0 * (phi / 65.0).powi(2)).min(30.0);
                let av = -(12.0 * (zeta / 65.0).powi(2)).min(30.0);
                8.0 - (-(ah + av)).min(30.0)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        let psi = FRAC_PI_2 * (zeta.to_radians().sin() - (-10f64).to_radians().sin());
        let f = if psi.sin().abs() < 1e-12 {
            8f64.sqrt()
        } else {
            (8.0 * psi).sin() / (8f64.sqrt() * psi.sin())
        };
        best + 10.0 * (f * f).max(1e-3).log10()
    }

    /// Mean path loss (eqs. 6-7) by libm at altitude `z`, ground and 3D distances `d2`, `d3`.
    fn libm_path_loss_db(z: f64, d2: f64, d3: f64) -> f64 {
        let h = z.max(22.5);
        let plos = if h > 100.0 {
            1.0
        } else {
            let d1 = (460.0 * h.log10() - 700.0).max(18.0);
            let p1 = 4300.0 * h.log10() - 3800.0;
            if d2 <= d1 {
                1.0
            } else {
                d1 / d2 + (-d2 / p1).exp() * (1.0 - d1 / d2)
            }
        };
        let fspl = 20.0 * (4.0 * PI * d3 * 2.1e9 / SPEED_OF_LIGHT).log10();
        plos * (fspl + 1.0) + (1.0 - plos) * (fspl + 20.0)
    }

    /// Checks every link's SINR (eq. 9) against the received powers `rx[tbs][uav]` in dBm.
    fn assert_sinr_matches_libm(lb: &LinkBudget, rx: &[Vec<f64>], n_uav: usize) {
        let noise = 10f64.powf((-174.0 + 10.0 * 20e6f64.log10() + 7.0) / 10.0);
        for j in 0..n_uav {
            let tot: f64 = (0..7).map(|i| 10f64.powf(rx[i][j] / 10.0)).sum();
            for (i, row) in rx.iter().enumerate() {
                let s = 10f64.powf(row[j] / 10.0);
                let sinr = s / (tot - s + noise);
                assert!((lb.link(i, j).sinr_db - 10.0 * sinr.log10()).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn kernel_matches_libm_formulas() {
        // Independent scalar evaluation of eqs. 1-9 with libm and the paper's literal angle recipe.
        let (mut lb, q) = random_case(25, 7, 11);
        lb.evaluate(&q);
        let cfg = ChannelConfig::default();
        let st = layout_stations(
            &ChannelConfig {
                n_tbs: 7,
                ..cfg.clone()
            },
            &Corridor {
                start: [0.0, -20.0],
                end: [3000.0, -20.0],
            },
            11,
        )
        .unwrap();
        let mut rx = vec![vec![0.0; q.len()]; 7];
        for (i, s) in st[..7].iter().enumerate() {
            for (j, p) in q.iter().enumerate() {
                let (dx, dy, dz) = (p.x - s.position.x, p.y - s.position.y, p.z - s.position.z);
                let d2 = dx.hypot(dy);
                let d3 = (d2 * d2 + dz * dz).sqrt().max(1.0);
                let gain = libm_gain_dbi(&cfg, s, dx, dy, dz);
                let pl = libm_path_loss_db(p.z, d2, d3);
                rx[i][j] = 40.0 + gain - pl;
                let l = lb.link(i, j);
                assert!(
                    (l.gain_dbi - gain).abs() < 1e-9,
                    "gain {i},{j}: {} vs {gain}",
                    l.gain_dbi
                );
                assert!((l.path_loss_db - pl).abs() < 1e-9);
                assert!((l.rx_power_dbm - rx[i][j]).abs() < 1e-9);
            }
        }
        assert_sinr_matches_libm(&lb, &rx, q.len());
    }

    #[test]
    fn co_located_and_overhead_uavs_stay_finite() {
        // Straight above the mast d2 = 0: no azimuth (φ = 0), ζ = 90°, P_LoS = 1. At the antenna
        // itself the distance is clamped to min_distance_m = 1 m.
        let (cfg, st) = one_tbs(0.0);
        let above = budget_at(&cfg, &st, Point3::new(0.0, 0.0, 125.0));
        assert_eq!(
            (above.elevation_deg, above.p_los, above.distance_m),
            (90.0, 1.0, 100.0)
        );
        let at = budget_at(&cfg, &st, Point3::new(0.0, 0.0, 25.0));
        assert_eq!(at.distance_m, 1.0);
        for l in [above, at] {
            assert!(
                [
                    l.gain_dbi,
                    l.path_loss_db,
                    l.rx_power_dbm,
                    l.sinr_db,
                    l.rate_mbps
                ]
                .iter()
                .all(|v| v.is_finite()),
                "{l:?}"
            );
        }
    }

    #[test]
    fn evaluate_handles_zero_uavs_and_resizing() {
        let (mut lb, q) = random_case(10, 4, 1);
        lb.evaluate(&[]);
        assert_eq!(lb.n_uavs(), 0);
        lb.evaluate(&q);
        let first = lb.link(3, 9);
        lb.evaluate(&q[..5]);
        lb.evaluate(&q);
        assert_eq!(lb.link(3, 9), first);
    }

    proptest! {
        #[test]
        fn p_los_in_unit_interval_and_nondecreasing_in_height(d2 in 0.0f64..20_000.0, h in 0.0f64..400.0, dh in 0.0f64..100.0) {
            let k = g2a();
            let (d1a, ipa) = k.los_params(h);
            let (d1b, ipb) = k.los_params(h + dh);
            let pa = los_probability(d2, d1a, ipa);
            let pb = los_probability(d2, d1b, ipb);
            prop_assert!((0.0..=1.0).contains(&pa));
            prop_assert!((0.0..=1.0).contains(&pb));
            prop_assert!(pb >= pa - 1e-12, "P_LoS fell from {pa} to {pb} going {h} -> {}", h + dh);
        }

        #[test]
        fn station_gain_has_120_degree_period(az in 0.0f64..360.0, r in 20.0f64..3000.0, z in 0.0f64..300.0, beta in 0.0f64..360.0) {
            let (cfg, st) = one_tbs(az);
            let at = |b: f64| {
                let b = b.to_radians();
                budget_at(&cfg, &st, Point3::new(r * b.cos(), r * b.sin(), z)).gain_dbi
            };
            let g = at(beta);
            prop_assert!((g - at(beta + 120.0)).abs() < 1e-9);
            prop_assert!((g - at(beta - 120.0)).abs() < 1e-9);
        }

        #[test]
        fn adding_an_interferer_never_raises_sinr(
            seed in 0u64..1000, x in -500.0f64..3500.0, y in -400.0f64..400.0, z in 0.0f64..300.0,
            ix in -500.0f64..3500.0, iy in -400.0f64..400.0, iaz in 0.0f64..360.0,
        ) {
            let base = ChannelConfig { n_tbs: 3, ..ChannelConfig::default() };
            let corridor = Corridor { start: [0.0, -20.0], end: [3000.0, -20.0] };
            let st = layout_stations(&base, &corridor, seed).unwrap();
            let q = [Point3::new(x, y, z)];
            let mut lb = LinkBudget::new(&base, &st).unwrap();
            lb.evaluate(&q);
            let before: Vec<f64> = (0..3).map(|i| lb.link(i, 0).sinr_db).collect();
            let mut more = st[..3].to_vec();
            more.push(Station { id: 3, position: Point3::new(ix, iy, 25.0), sector0_azimuth_deg: iaz, ..st[0].clone() });
            more.push(Station { id: 4, ..st[3].clone() });
            let mut lb = LinkBudget::new(&base, &more).unwrap();
            lb.evaluate(&q);
            for (i, b) in before.iter().enumerate() {
                prop_assert!(lb.link(i, 0).sinr_db <= b + 1e-12);
            }
        }

        #[test]
        fn rate_is_monotone_in_sinr(seed in 0u64..10_000) {
            // Every link of a random case: sorted by SINR, the kernel's rates never decrease and
            // equal W·log2(1 + SINR).
            let (mut lb, q) = random_case(12, 9, seed);
            lb.evaluate(&q);
            let mut pts: Vec<(f64, f64)> = (0..9).flat_map(|i| (0..12).map(move |j| (i, j))).map(|(i, j)| {
                let l = lb.link(i, j);
                (l.sinr_db, l.rate_mbps)
            }).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            for w in pts.windows(2) {
                prop_assert!(w[1].1 >= w[0].1 - 1e-9, "rate fell from {:?} to {:?}", w[0], w[1]);
            }
            for (sinr_db, rate) in pts {
                let expect = 20.0 * (1.0 + 10f64.powf(sinr_db / 10.0)).log2();
                prop_assert!((rate - expect).abs() <= 1e-9 * expect.max(1.0));
            }
        }

        #[test]
        fn shannon_rate_is_monotone(a in -30.0f64..60.0, d in 0.0f64..30.0) {
            let ra = units::shannon_mbps(20.0, units::db_to_lin(a));
            let rb = units::shannon_mbps(20.0, units::db_to_lin(a + d));
            prop_assert!(rb >= ra);
        }
    }
}
