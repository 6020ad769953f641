//! Per-step rewards: transport (eq. 14), telecom (eq. 15) and the HAPS meta reward (eq. 13).

use crate::config::{RewardConfig, TransportMap};

/// Transport reward r_tran = w1·(v − v_min)/(v_max − v_min) − w2·δ_c − w3·χ (eq. 14), on
/// the scale of `transport_map`: by default mapped onto [0, 1] (see [`TransportMap`]).
///
/// The speed term is clamped to [0, 1] unless `clamp_speed_term` is off; a degenerate
/// range (v_max ≤ v_min) gives it 0 rather than dividing by zero.
pub fn transport_reward(
    cfg: &RewardConfig,
    speed: f64,
    v_min: f64,
    v_max: f64,
    collided: bool,
    lane_change_ratio: f64,
) -> f64 {
    let span = v_max - v_min;
    let mut speed_term = if span > 0.0 {
        (speed - v_min) / span
    } else {
        0.0
    };
    if cfg.clamp_speed_term {
        speed_term = speed_term.clamp(0.0, 1.0);
    }
    let raw =
        cfg.w1 * speed_term - cfg.w2 * f64::from(u8::from(collided)) - cfg.w3 * lane_change_ratio;
    match cfg.transport_map {
        TransportMap::Raw => raw,
        TransportMap::UnitInterval => unit_interval(cfg, raw),
    }
}

/// Eq. 14 mapped linearly from its least value (speed term 0, a collision, a lane change
/// every step: χ = 1) to its greatest (speed term 1, none of either) onto [0, 1], and
/// clipped there (an unclamped speed term can leave the range).
fn unit_interval(cfg: &RewardConfig, raw: f64) -> f64 {
    let terms = [cfg.w1, -cfg.w2, -cfg.w3];
    let high: f64 = terms.iter().map(|t| t.max(0.0)).sum();
    let low: f64 = terms.iter().map(|t| t.min(0.0)).sum();
    if high <= low {
        return 0.0;
    }
    ((raw - low) / (high - low)).clamp(0.0, 1.0)
}

/// Telecom reward r_tele = w4·(WR/C)·(1 − min(1, ξ)) (eq. 15, WR normalised by the HAPS capacity C).
///
/// A non-positive capacity yields 0 (config validation already rejects it).
pub fn telecom_reward(cfg: &RewardConfig, wr_mbps: f64, capacity_mbps: f64, xi: f64) -> f64 {
    if capacity_mbps <= 0.0 {
        return 0.0;
    }
    cfg.w4 * (wr_mbps / capacity_mbps) * (1.0 - xi.clamp(0.0, 1.0))
}

/// HAPS reward r_meta = η1·ΣWR/C − η2·Sat − η3·(enforced handovers this step) (eq. 13).
///
/// A non-positive capacity drops the throughput term (config validation already rejects it).
pub fn meta_reward(
    cfg: &RewardConfig,
    sum_wr_mbps: f64,
    capacity_mbps: f64,
    saturated: bool,
    enforced_handovers: u32,
) -> f64 {
    let throughput = if capacity_mbps > 0.0 {
        sum_wr_mbps / capacity_mbps
    } else {
        0.0
    };
    cfg.eta1 * throughput
        - cfg.eta2 * f64::from(u8::from(saturated))
        - cfg.eta3 * f64::from(enforced_handovers)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transport_on_the_unit_interval_by_hand() {
        let w = RewardConfig::default();
        // Eq. 14 spans [-1.1, 0.4] with w = (0.4, 1, 0.1): r' = (r + 1.1) / 1.5.
        // v = 15 in [10, 20], χ = 0.1: r = 0.19, r' = 1.29 / 1.5 = 0.86.
        assert!((transport_reward(&w, 15.0, 10.0, 20.0, false, 0.1) - 0.86).abs() < 1e-12);
        // A collision at full speed: r = -0.6, r' = 0.5 / 1.5, still no negative step.
        let collided = transport_reward(&w, 20.0, 10.0, 20.0, true, 0.0);
        assert!((collided - 1.0 / 3.0).abs() < 1e-12);
        // Full speed, no lane change: the top, 1. Standing still below v_min: clamped to
        // speed term 0, r = 0, r' = 1.1 / 1.5.
        assert!((transport_reward(&w, 20.0, 10.0, 20.0, false, 0.0) - 1.0).abs() < 1e-12);
        let stopped = transport_reward(&w, 0.0, 10.0, 20.0, false, 0.0);
        assert!((stopped - 1.1 / 1.5).abs() < 1e-12);
        // The least value maps to 0.
        assert!(transport_reward(&w, 10.0, 10.0, 20.0, true, 1.0).abs() < 1e-12);
    }

    #[test]
    fn transport_raw_is_eq_14_as_printed() {
        let w = RewardConfig {
            transport_map: TransportMap::Raw,
            clamp_speed_term: false,
            ..RewardConfig::default()
        };
        // v = 15 in [10, 20]: 0.4·0.5 = 0.2; no collision; χ = 0.1 → −0.1·0.1 = −0.01. Total 0.19.
        assert!((transport_reward(&w, 15.0, 10.0, 20.0, false, 0.1) - 0.19).abs() < 1e-12);
        // Collision costs w2 = 1: 0.4·1 − 1 − 0 = −0.6.
        assert!((transport_reward(&w, 20.0, 10.0, 20.0, true, 0.0) + 0.6).abs() < 1e-12);
        // Degenerate speed range: speed term 0.
        assert_eq!(transport_reward(&w, 5.0, 10.0, 10.0, false, 0.0), 0.0);
        // Unclamped, a UAV at 5 m/s in [10, 20] scores below zero speed reward.
        assert!((transport_reward(&w, 5.0, 10.0, 20.0, false, 0.0) + 0.2).abs() < 1e-12);
    }

    #[test]
    fn telecom_by_hand() {
        let w = RewardConfig::default();
        // WR = 25, C = 100, ξ = 0.2: 1·0.25·0.8 = 0.2.
        assert!((telecom_reward(&w, 25.0, 100.0, 0.2) - 0.2).abs() < 1e-12);
        // ξ ≥ 1 wipes it out.
        assert_eq!(telecom_reward(&w, 25.0, 100.0, 1.5), 0.0);
    }

    #[test]
    fn meta_by_hand() {
        let w = RewardConfig::default();
        // ΣWR = 150, C = 100: 1·1.5; saturated −1; 3 enforced handovers −0.1·3. Total 0.2.
        assert!((meta_reward(&w, 150.0, 100.0, true, 3) - 0.2).abs() < 1e-12);
        assert!((meta_reward(&w, 50.0, 100.0, false, 0) - 0.5).abs() < 1e-12);
    }
}
