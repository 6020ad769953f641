//! Benchmark of the control loop (run by scripts/bench.sh, not a test).
//!
//! For one UAV count (5, 10 or 40: the fixed-departure demand of `tests/fixtures/parade`)
//! it measures, in this process and on the same episodes:
//! - `bare`: SUMO stepping the same episodes with no controller (the floor);
//! - `loop`: the full skylane loop with the `rule` policy (reads, decisions, commands,
//!   radio engine, rewards and CSV traces).
//!
//! Prints one JSON line. Usage: bench_loop <uavs> <episodes>

use std::time::Instant;

use bridge::{LibsumoSim, StepEvents, TrafficSim};
use skylane::scenario::EndOnCollision;
use skylane::session::{LlmOverrides, Resolved, ScenarioOverrides};
use skylane::sim::EpisodeRunner;
use skylane::trace::CsvTraces;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let uavs: usize = args.next().unwrap_or_else(|| "5".into()).parse()?;
    let episodes: u64 = args.next().unwrap_or_else(|| "20".into()).parse()?;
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
    // Every episode runs its full length, so both sides step the same simulated time.
    resolved.scenario.episode.end_on_collision = EndOnCollision::Never;
    let scenario = &resolved.scenario;
    let substeps = u64::from(scenario.substeps());
    let decisions = u64::from(scenario.episode.steps);

    let mut sim = LibsumoSim::new()?;
    let mut events = StepEvents::default();
    let bare_started = Instant::now();
    let mut reset_s = 0.0;
    for episode in 0..episodes {
        let reset = Instant::now();
        let (args, _) = resolved
            .traffic
            .episode_args(scenario, scenario.episode.seed + episode)?;
        sim.start(&args)?;
        reset_s += reset.elapsed().as_secs_f64();
        for _ in 0..1 + decisions * substeps {
            events.clear();
            sim.step(&mut events)?;
        }
    }
    let bare_s = bare_started.elapsed().as_secs_f64();

    let mut radio = resolved.radio_engine(1)?;
    let out = tempfile::tempdir()?;
    let mut traces = CsvTraces::create(out.path())?;
    let mut policy = agents::RulePolicy::new(scenario.agents.rule.clone());
    let loop_started = Instant::now();
    let mut steps_run = 0u64;
    for episode in 0..episodes {
        let row = EpisodeRunner::new(
            scenario,
            &resolved.traffic,
            &mut sim,
            &mut radio,
            &mut traces,
        )
        .run(&mut policy, episode, scenario.episode.seed + episode)?;
        steps_run += u64::from(row.steps);
    }
    let loop_s = loop_started.elapsed().as_secs_f64();
    let bare_steps = episodes * decisions;
    println!(
        "{}",
        serde_json::json!({
            "uavs": uavs,
            "episodes": episodes,
            "bare_decision_steps_per_s": bare_steps as f64 / bare_s,
            "loop_decision_steps_per_s": steps_run as f64 / loop_s,
            "loop_over_bare_cost": (loop_s / steps_run as f64) / (bare_s / bare_steps as f64),
            "reset_ms": 1e3 * reset_s / episodes as f64,
        })
    );
    Ok(())
}
