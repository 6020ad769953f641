//! Benchmark of the control loop (run by scripts/bench.sh, not a test).
//!
//! For one demand file it measures, in this process and on the same scenario:
//! - `bare`: SUMO stepping the same episodes with no controller (the floor);
//! - `loop`: the full skylane loop with the `rule` policy (reads, decisions, commands,
//!   radio engine, rewards and CSV traces).
//!
//! Prints one JSON line. Usage: bench_loop <uavs> <episodes>

use std::time::Instant;

use bridge::{LibsumoSim, StepEvents, TrafficSim};
use skylane::scenario::EndOnCollision;
use skylane::session::load_scenario;
use skylane::sim::EpisodeRunner;
use skylane::trace::CsvTraces;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let uavs: usize = args.next().unwrap_or_else(|| "5".into()).parse()?;
    let episodes: u64 = args.next().unwrap_or_else(|| "20".into()).parse()?;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut scenario = load_scenario(
        &root.join("sumo-scenarios/aerial-highway"),
        &Default::default(),
    )?;
    scenario.set_demand(root.join(format!("sumo-scenarios/aerial-highway/uavs-{uavs}.rou.xml")));
    // Every episode runs its full length, so both sides step the same simulated time.
    scenario.episode.end_on_collision = EndOnCollision::Never;
    let substeps = u64::from(scenario.substeps());
    let decisions = u64::from(scenario.episode.steps);

    let mut sim = LibsumoSim::new()?;
    let mut events = StepEvents::default();
    let bare_started = Instant::now();
    let mut reset_s = 0.0;
    for episode in 0..episodes {
        let reset = Instant::now();
        sim.start(&scenario.sumo_args(scenario.episode.seed + episode))?;
        reset_s += reset.elapsed().as_secs_f64();
        for _ in 0..1 + decisions * substeps {
            events.clear();
            sim.step(&mut events)?;
        }
    }
    let bare_s = bare_started.elapsed().as_secs_f64();

    let [x0, y0, x1, y1] = sim.net_boundary()?;
    let corridor = channel::Corridor {
        start: [x0, 0.5 * (y0 + y1)],
        end: [x1, 0.5 * (y0 + y1)],
    };
    let stations = channel::layout_stations(&scenario.channel, &corridor, 1)?;
    let mut radio = channel::RadioEngine::new(scenario.channel.clone(), stations, 1)?;
    let out = tempfile::tempdir()?;
    let mut traces = CsvTraces::create(out.path())?;
    let mut policy = agents::RulePolicy::new(scenario.agents.rule.clone());
    let loop_started = Instant::now();
    let mut steps_run = 0u64;
    for episode in 0..episodes {
        let row = EpisodeRunner::new(&scenario, &mut sim, &mut radio, &mut traces).run(
            &mut policy,
            episode,
            scenario.episode.seed + episode,
        )?;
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
