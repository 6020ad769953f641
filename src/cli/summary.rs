//! The table `skylane run` prints: per-episode means of the episodes it ran.

use crate::scenario::ShieldMode;
use crate::sim::EpisodeRow;

/// Prints the summary table of `rows`, run by `policy` in `wall_s` seconds.
pub fn print(policy: &str, rows: &[EpisodeRow], wall_s: f64) {
    let mut table = motion_and_radio(rows);
    table.extend(llm(rows, wall_s));
    table.extend(shield(rows));
    println!(
        "policy {policy}: {} episode(s) in {wall_s:.2} s",
        rows.len()
    );
    println!("{:<22} {:>10}", "metric (mean/episode)", "value");
    for (label, value) in table {
        println!("{label:<22} {value:>10}");
    }
}

/// Rewards, motion, collisions, handovers and timing.
fn motion_and_radio(rows: &[EpisodeRow]) -> Vec<(&'static str, String)> {
    let n = rows.len().max(1) as f64;
    let mean = |f: &dyn Fn(&EpisodeRow) -> f64| rows.iter().map(f).sum::<f64>() / n;
    vec![
        ("total reward", format!("{:.3}", mean(&|r| r.total_reward))),
        (
            "mean speed (m/s)",
            format!("{:.3}", mean(&|r| r.mean_speed)),
        ),
        (
            "collisions",
            format!("{:.2}", mean(&|r| r.collisions as f64)),
        ),
        (
            "collision rate",
            format!("{:.3}", mean(&|r| r.collision_rate)),
        ),
        (
            "lane changes",
            format!("{:.2}", mean(&|r| f64::from(r.lane_changes))),
        ),
        ("steps", format!("{:.2}", mean(&|r| f64::from(r.steps)))),
        (
            "handovers",
            format!(
                "{:.2}",
                mean(&|r| f64::from(r.horizontal_handovers + r.vertical_handovers))
            ),
        ),
        ("reset (s)", format!("{:.3}", mean(&|r| r.reset_s))),
        ("wall time (s)", format!("{:.3}", mean(&|r| r.wall_s))),
    ]
}

/// The safety shield's overrides; nothing when it was off.
fn shield(rows: &[EpisodeRow]) -> Vec<(&'static str, String)> {
    if rows.iter().all(|r| r.shield == ShieldMode::None) {
        return Vec::new();
    }
    let n = rows.len().max(1) as f64;
    let mean = |f: &dyn Fn(&EpisodeRow) -> f64| rows.iter().map(f).sum::<f64>() / n;
    vec![
        (
            "shield override rate",
            format!("{:.4}", mean(&|r| r.shield_override_rate)),
        ),
        (
            "shield unavoidable",
            format!("{:.2}", mean(&|r| f64::from(r.shield_unavoidable))),
        ),
    ]
}

/// LLM throughput, latency and fallbacks; nothing when no LLM decided.
fn llm(rows: &[EpisodeRow], wall_s: f64) -> Vec<(&'static str, String)> {
    let decisions: usize = rows.iter().map(|r| r.llm_decisions).sum();
    if decisions == 0 {
        return Vec::new();
    }
    let fallbacks: usize = rows.iter().map(|r| r.llm_fallbacks).sum();
    let timed: Vec<&EpisodeRow> = rows.iter().filter(|r| r.llm_p50_ms.is_some()).collect();
    let latency = |f: fn(&EpisodeRow) -> Option<f64>| {
        timed.iter().filter_map(|r| f(r)).sum::<f64>() / timed.len().max(1) as f64
    };
    vec![
        (
            "LLM decisions/s",
            format!("{:.2}", decisions as f64 / wall_s.max(1e-9)),
        ),
        (
            "LLM p50 latency (ms)",
            format!("{:.0}", latency(|r| r.llm_p50_ms)),
        ),
        (
            "LLM p95 latency (ms)",
            format!("{:.0}", latency(|r| r.llm_p95_ms)),
        ),
        (
            "LLM fallback rate",
            format!("{:.3}", fallbacks as f64 / decisions as f64),
        ),
    ]
}
