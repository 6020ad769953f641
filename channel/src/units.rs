//! Every dB ↔ linear conversion and the Shannon rate live here, so the kernel, the HAPS link and
//! the probe cannot drift apart in how they round. All go through [`crate::fastmath`], which is
//! vectorisable and bit-identical across instruction sets.

use std::f64::consts::{LN_10, LOG2_E, LOG10_E};

use crate::fastmath;

/// 10·log10(x) for a positive, normal power ratio.
#[inline(always)]
pub(crate) fn lin_to_db(x: f64) -> f64 {
    ln_to_db(fastmath::ln(x))
}

/// 10·log10(x) from ln x.
#[inline(always)]
pub(crate) fn ln_to_db(ln_x: f64) -> f64 {
    (10.0 * LOG10_E) * ln_x
}

/// log2(x) from ln x.
#[inline(always)]
pub(crate) fn ln_to_log2(ln_x: f64) -> f64 {
    LOG2_E * ln_x
}

/// 10^(db/10).
#[inline(always)]
pub(crate) fn db_to_lin(db: f64) -> f64 {
    fastmath::exp(db * (LN_10 / 10.0))
}

/// dBm → mW.
#[inline(always)]
pub(crate) fn dbm_to_mw(dbm: f64) -> f64 {
    db_to_lin(dbm)
}

/// log10(x) for positive, normal x (the LoS height terms of eq. 6).
#[inline(always)]
pub(crate) fn log10(x: f64) -> f64 {
    LOG10_E * fastmath::ln(x)
}

/// Shannon rate W·log2(1 + SINR) in Mbps for a bandwidth in MHz (the seed paper's rate, eq. 11 with b = 1).
#[inline(always)]
pub(crate) fn shannon_mbps(bandwidth_mhz: f64, sinr_lin: f64) -> f64 {
    bandwidth_mhz * fastmath::log2(1.0 + sinr_lin)
}

/// Hz → MHz, so rates come out in Mbps.
pub(crate) const HZ_PER_MHZ: f64 = 1e6;

/// Thermal noise power in mW over `bandwidth_hz`: density (dBm/Hz) + 10·log10(W) + noise figure.
pub(crate) fn noise_mw(psd_dbm_per_hz: f64, bandwidth_hz: f64, figure_db: f64) -> f64 {
    dbm_to_mw(psd_dbm_per_hz + lin_to_db(bandwidth_hz) + figure_db)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_power_for_20_mhz() {
        // -174 dBm/Hz + 10·log10(20e6) + 7 dB = -174 + 73.0103 + 7 = -93.9897 dBm.
        let dbm = lin_to_db(noise_mw(-174.0, 20e6, 7.0));
        assert!((dbm - (-93.989_700_043_360_19)).abs() < 1e-9, "{dbm}");
    }

    #[test]
    fn db_round_trip() {
        // 40 dBm = 10^4 mW = 10 W; 3.0103 dB ≈ ×2.
        assert!((dbm_to_mw(40.0) - 1e4).abs() < 1e-9);
        assert!((db_to_lin(10.0 * 2f64.log10()) - 2.0).abs() < 1e-14);
        for db in [-250.0, -93.99, 0.0, 17.0, 40.0] {
            assert!((lin_to_db(db_to_lin(db)) - db).abs() < 1e-12);
        }
    }

    #[test]
    fn shannon_rate_by_hand() {
        // SINR 3 (4.77 dB) over 20 MHz: 20·log2(4) = 40 Mbps.
        assert!((shannon_mbps(20.0, 3.0) - 40.0).abs() < 1e-12);
        assert_eq!(shannon_mbps(20.0, 0.0), 0.0);
    }
}
