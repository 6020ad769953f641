//! Benchmark of the safety shield (run by `scripts/bench.sh shield`, not a test).
//!
//! Plays the same episodes of one UAV count (a fixed-departure demand of
//! `tests/fixtures/parade`) with the `rule` policy, shield off and
//! shield on (`ttc`), in alternating rounds in this one process (so both share the SUMO,
//! the radio engine and the machine's load), and prints one JSON line with the median
//! decision steps per second of each and the time per step of `ttc` over `none`.
//! Usage: bench_shield <uavs> <episodes per round> <rounds>

use std::time::Instant;

use bridge::LibsumoSim;
use skylane::scenario::{EndOnCollision, ShieldMode};
use skylane::session::{LlmOverrides, Resolved, ScenarioOverrides};
use skylane::sim::EpisodeRunner;
use skylane::trace::CsvTraces;

/// Decision steps per second of `episodes` episodes under `mode`.
fn steps_per_s(
    resolved: &mut Resolved,
    mode: ShieldMode,
    sim: &mut LibsumoSim,
    radio: &mut channel::RadioEngine,
    episodes: u64,
) -> anyhow::Result<f64> {
    resolved.scenario.shield.mode = mode;
    let scenario = &resolved.scenario;
    let out = tempfile::tempdir()?;
    let mut traces = CsvTraces::create(out.path())?;
    let mut policy = agents::RulePolicy::new(scenario.agents.rule.clone());
    let started = Instant::now();
    let mut steps = 0u64;
    for episode in 0..episodes {
        let seed = scenario.episode.seed + episode;
        let row = EpisodeRunner::new(scenario, &resolved.traffic, sim, radio, &mut traces).run(
            &mut policy,
            episode,
            seed,
        )?;
        steps += u64::from(row.steps);
    }
    Ok(steps as f64 / started.elapsed().as_secs_f64())
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let uavs: usize = args.next().unwrap_or_else(|| "40".into()).parse()?;
    let episodes: u64 = args.next().unwrap_or_else(|| "5".into()).parse()?;
    let rounds: usize = args.next().unwrap_or_else(|| "5".into()).parse()?;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    // The fixed-departure demand files: every side, and every revision compared, flies
    // the same traffic.
    let overrides = ScenarioOverrides {
        demand: Some(root.join(format!("tests/fixtures/parade/uavs-{uavs}.rou.xml"))),
        ..ScenarioOverrides::default()
    };
    let mut resolved = Resolved::from_file(
        &root.join("sumo-scenarios/aerial-highway"),
        &Default::default(),
        &overrides,
        &LlmOverrides::default(),
    )?;
    // Every episode runs its full length under both modes, so both step the same time.
    resolved.scenario.episode.end_on_collision = EndOnCollision::Never;
    let mut sim = LibsumoSim::new()?;
    let mut radio = resolved.radio_engine(1)?;
    let (mut none, mut ttc) = (Vec::new(), Vec::new());
    for round in 0..rounds {
        // Alternate which goes first, so a machine getting busier favours neither.
        let order = if round % 2 == 0 {
            [ShieldMode::None, ShieldMode::Ttc]
        } else {
            [ShieldMode::Ttc, ShieldMode::None]
        };
        for mode in order {
            let rate = steps_per_s(&mut resolved, mode, &mut sim, &mut radio, episodes)?;
            match mode {
                ShieldMode::None => none.push(rate),
                ShieldMode::Ttc => ttc.push(rate),
            }
        }
    }
    let (none, ttc) = (median(&mut none), median(&mut ttc));
    println!(
        "{}",
        serde_json::json!({
            "uavs": uavs,
            "episodes_per_round": episodes,
            "rounds": rounds,
            "none_decision_steps_per_s": none,
            "ttc_decision_steps_per_s": ttc,
            "ttc_over_none_time_per_step": none / ttc,
        })
    );
    Ok(())
}
