//! UAV → HAPS uplink (seed paper eqs. 10-11): free-space LoS with Rician small-scale fading and an
//! equal bandwidth split among attached UAVs.

use std::f64::consts::PI;

use nalgebra::Point3;
use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::config::ChannelConfig;
use crate::fastmath::max;
use crate::link::SPEED_OF_LIGHT;
use crate::units;

/// Per-episode constants of the HAPS link.
#[derive(Debug, Clone)]
pub(crate) struct HapsLink {
    pub(crate) position: Point3<f64>,
    gain_lin: f64,
    /// 4π f_H / c, so the free-space amplitude factor is 1 / (this · d).
    wave_number_4pi: f64,
    min_distance_m: f64,
    pub(crate) gain_dbi: f64,
    /// P_max / (B · N0): SNR at b = 1, p = 1 is this times the channel gain (eq. 11).
    snr_per_gain: f64,
    /// The configured power share p.
    pub(crate) power_share: f64,
    bandwidth_mhz: f64,
    tx_dbm: f64,
    /// Rician LoS amplitude √(K/(K+1)); the scattered part is CN(0, 1/(K+1)).
    los_amplitude: f64,
    scatter: Normal<f64>,
}

impl HapsLink {
    pub(crate) fn new(cfg: &ChannelConfig, position: Point3<f64>) -> Self {
        let k = units::db_to_lin(cfg.haps_rician_k_db);
        let n0_mw_per_hz = units::dbm_to_mw(cfg.noise_psd_dbm_per_hz + cfg.haps_noise_figure_db);
        let p_max_mw = units::dbm_to_mw(cfg.uav_tx_power_dbm);
        Self {
            position,
            gain_lin: units::db_to_lin(cfg.haps_gain_dbi),
            wave_number_4pi: 4.0 * PI * cfg.haps_freq_hz / SPEED_OF_LIGHT,
            min_distance_m: cfg.min_distance_m,
            gain_dbi: cfg.haps_gain_dbi,
            snr_per_gain: p_max_mw / (cfg.haps_bandwidth_hz * n0_mw_per_hz),
            power_share: cfg.haps_power_share,
            bandwidth_mhz: cfg.haps_bandwidth_hz / units::HZ_PER_MHZ,
            tx_dbm: cfg.uav_tx_power_dbm,
            los_amplitude: (k / (k + 1.0)).sqrt(),
            // Each quadrature of CN(0, 1/(K+1)) has variance 1/(2(K+1)); the std dev is finite and positive.
            scatter: Normal::new(0.0, (0.5 / (k + 1.0)).sqrt()).expect("finite positive std dev"),
        }
    }

    /// 3D UAV-HAPS distance, clamped like the TBS links.
    pub(crate) fn distance(&self, q: Point3<f64>) -> f64 {
        max((q - self.position).norm(), self.min_distance_m)
    }

    /// Free-space path loss 20·log10(4π d f_H / c) in dB (eq. 10).
    pub(crate) fn path_loss_db(&self, d: f64) -> f64 {
        units::lin_to_db(self.wave_number_4pi * d) * 2.0
    }

    /// Unit-mean Rician |h|² with K from the config (eq. 10).
    pub(crate) fn draw_fading<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let re = self.los_amplitude + self.scatter.sample(rng);
        let im = self.scatter.sample(rng);
        re * re + im * im
    }

    /// SNR at full bandwidth (b = 1): p·P_max·g / (B·N0) with g = G_H (c / 4π d f_H)² |h|² (eqs. 10-11).
    pub(crate) fn snr_full_band(&self, d: f64, fading: f64, power_share: f64) -> f64 {
        let a = self.wave_number_4pi * d;
        power_share * self.snr_per_gain * self.gain_lin * fading / (a * a)
    }

    /// Rate in Mbps with bandwidth share b: b·B·log2(1 + SNR₁/b) (eq. 11).
    pub(crate) fn rate_mbps(&self, snr_full_band: f64, share: f64) -> f64 {
        units::shannon_mbps(share * self.bandwidth_mhz, snr_full_band / share)
    }

    /// Received power at the HAPS in dBm with p = 1: P_max + G_H − FSPL + 10·log10|h|².
    pub(crate) fn rx_power_dbm(&self, d: f64, fading: f64) -> f64 {
        self.tx_dbm + self.gain_dbi - self.path_loss_db(d) + units::lin_to_db(fading)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn link() -> HapsLink {
        HapsLink::new(&ChannelConfig::default(), Point3::new(0.0, 0.0, 20_000.0))
    }

    #[test]
    fn haps_rate_by_hand() {
        // d = 20 km: FSPL = 20·log10(4π·20000·2e9/c) = 20·log10(1.676676e6) = 124.4890 dB.
        // Rx = 23 + 17 − 124.4890 = −84.4890 dBm; noise (b = 1) = −174 + 5 + 73.0103 = −95.9897 dBm;
        // SNR = 11.5007 dB = 14.1277; R = 20·log2(15.1277) = 78.3824 Mbps.
        let h = link();
        let d = h.distance(Point3::new(0.0, 0.0, 0.0));
        assert_eq!(d, 20_000.0);
        assert!((h.path_loss_db(d) - 124.488_983_048_442_62).abs() < 1e-9);
        let snr = h.snr_full_band(d, 1.0, 1.0);
        assert!((snr - 14.127_707_656_028_5).abs() < 1e-9);
        assert!((h.rate_mbps(snr, 1.0) - 78.382_429_667_560_49).abs() < 1e-9);
        // b = 1/2: noise halves, SNR = 28.2554 → 0.5·20·log2(29.2554) = 48.7063 Mbps.
        assert!((h.rate_mbps(snr, 0.5) - 48.706_317_937_962_844).abs() < 1e-9);
        // b = 1/10: SNR = 141.277 → 2·log2(142.277) = 14.3051 Mbps.
        assert!((h.rate_mbps(snr, 0.1) - 14.305_118_851_600_54).abs() < 1e-9);
        assert!((h.rx_power_dbm(d, 1.0) + 84.488_983_048_442_62).abs() < 1e-9);
    }

    #[test]
    fn rician_fading_has_unit_mean_and_k_factor() {
        // K = 10 dB = 10: E|h|² = K/(K+1) + 1/(K+1) = 1; Var|h|² = (1 + 2K)/(K+1)² = 21/121 = 0.1736.
        let h = link();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| h.draw_fading(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!((mean - 1.0).abs() < 0.005, "mean {mean}");
        assert!((var - 21.0 / 121.0).abs() < 0.005, "var {var}");
    }
}
