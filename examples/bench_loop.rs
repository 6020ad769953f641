//! Benchmark of the control loop (run by scripts/bench.sh, not a test).
//!
//! For one UAV count (5, 10 or 40: the fixed-departure demand of `tests/fixtures/parade`)
//! it measures, in this process and on the same episodes:
//! - `bare`: SUMO stepping the same episodes with no controller (the floor);
//! - `loop`: the full skylane loop with the `rule` policy (reads, decisions, commands,
//!   radio engine, rewards and CSV traces, written as a run writes them: on their own
//!   thread), with the time SUMO's own stepping takes in it;
//! - `replay`: SUMO making the loop's own state-changing calls again (its starts, steps,
//!   speeds, modes, lane changes and removals) and reading nothing. The rule policy's
//!   commands change the traffic, and SUMO's stepping costs differ with it, so `bare` is
//!   not the same work as the loop's SUMO part; `replay` is, and `loop / replay` is what
//!   the controller itself adds.
//!
//! - `inline`: the loop again, with its CSV traces formatted and written on the loop's own
//!   thread (as before the writer thread), for what the writer thread saves.
//!
//! The sides take turns episode by episode. Prints one JSON line.
//! Usage: bench_loop <uavs> <episodes> [libsumo|libsumo-cpp] (every side on that backend)

use std::time::{Duration, Instant};

use bridge::{
    Backend, LaneChangeMode, SimError, SpeedMode, StepEvents, TrafficSim, TypeLimits, VehicleState,
};
use skylane::scenario::TraceFormat;
use skylane::scenario::{EndOnCollision, SumoBackend};
use skylane::session::{LlmOverrides, Resolved, ScenarioOverrides};
use skylane::sim::EpisodeRunner;
use skylane::trace::{CsvTraces, open_traces};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let uavs: usize = args.next().unwrap_or_else(|| "5".into()).parse()?;
    let episodes: u64 = args.next().unwrap_or_else(|| "20".into()).parse()?;
    let backend = match args.next().as_deref() {
        None | Some("libsumo") => SumoBackend::Libsumo,
        Some("libsumo-cpp") => SumoBackend::LibsumoCpp,
        Some(other) => anyhow::bail!("unknown backend '{other}' (libsumo or libsumo-cpp)"),
    };
    let resolved = parade_scenario(uavs)?;
    let mut sim = backend.open()?;
    let sim = &mut *sim;
    let out = tempfile::tempdir()?;
    // The traces a run opens (CSV, on their writer thread), and the same CSV written on
    // the loop's own thread, as before the writer thread.
    let threaded = prepared(out.path().join("threaded"))?;
    let threaded = open_traces(&threaded, TraceFormat::Csv, false, false)?;
    let mut looped = LoopSide::new(&resolved, threaded)?;
    let inline = Box::new(CsvTraces::create(&prepared(out.path().join("inline"))?)?);
    let mut inline = LoopSide::new(&resolved, inline)?;
    let mut totals = Totals::default();
    // The sides take turns episode by episode, so that a burst of load on this shared
    // machine falls on all of them alike rather than on whichever side ran then.
    for episode in 0..episodes {
        let bare_first = episode % 2 == 0;
        if bare_first {
            totals.add_bare(bare_episode(&resolved, sim, episode)?);
        }
        let played = looped.episode(&resolved, sim, episode)?;
        let (replay_s, replay_collisions) = replay(sim, &played.calls)?;
        anyhow::ensure!(
            replay_collisions == played.collisions,
            "the replay is not the loop's traffic: {replay_collisions} collisions against {}",
            played.collisions
        );
        totals.add_loop(&played, replay_s);
        if !bare_first {
            totals.add_bare(bare_episode(&resolved, sim, episode)?);
        }
        totals.inline_s += inline.episode(&resolved, sim, episode)?.seconds;
    }
    let bare_steps = episodes * u64::from(resolved.scenario.episode.steps);
    println!("{}", totals.json(uavs, episodes, bare_steps));
    Ok(())
}

/// The three sides' sums over the episodes.
#[derive(Default)]
struct Totals {
    bare_s: f64,
    bare_reset_s: f64,
    loop_s: f64,
    loop_steps: u64,
    stepping_s: f64,
    replay_s: f64,
    /// The loop with its traces written inline.
    inline_s: f64,
    collisions: usize,
}

impl Totals {
    fn add_bare(&mut self, bare: Bare) {
        self.bare_s += bare.seconds;
        self.bare_reset_s += bare.reset_s;
    }

    fn add_loop(&mut self, played: &Looped, replay_s: f64) {
        self.loop_s += played.seconds;
        self.loop_steps += played.steps;
        self.stepping_s += played.stepping_s;
        self.collisions += played.collisions;
        self.replay_s += replay_s;
    }

    /// The one JSON line scripts/bench.sh reads.
    fn json(&self, uavs: usize, episodes: u64, bare_steps: u64) -> serde_json::Value {
        let per_step = |seconds: f64, steps: u64| seconds / steps as f64;
        serde_json::json!({
            "uavs": uavs,
            "episodes": episodes,
            "bare_decision_steps_per_s": bare_steps as f64 / self.bare_s,
            "loop_decision_steps_per_s": self.loop_steps as f64 / self.loop_s,
            "replay_decision_steps_per_s": self.loop_steps as f64 / self.replay_s,
            "loop_over_bare_cost": per_step(self.loop_s, self.loop_steps) / per_step(self.bare_s, bare_steps),
            "loop_over_replay_cost": self.loop_s / self.replay_s,
            "inline_traces_over_bare_cost": per_step(self.inline_s, self.loop_steps) / per_step(self.bare_s, bare_steps),
            "loop_sumo_stepping_share": self.stepping_s / self.loop_s,
            "collisions": self.collisions,
            "reset_ms": 1e3 * self.bare_reset_s / episodes as f64,
        })
    }
}

/// The bundled scenario flying the fixed-departure demand of `uavs` UAVs, every episode
/// its full length.
fn parade_scenario(uavs: usize) -> anyhow::Result<Resolved> {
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
    Ok(resolved)
}

/// One bare episode's wall time and the part of it spent starting SUMO.
struct Bare {
    seconds: f64,
    reset_s: f64,
}

/// SUMO stepping episode `episode` with no controller.
fn bare_episode(
    resolved: &Resolved,
    sim: &mut dyn TrafficSim,
    episode: u64,
) -> anyhow::Result<Bare> {
    let scenario = &resolved.scenario;
    let sumo_steps = 1 + u64::from(scenario.episode.steps) * u64::from(scenario.substeps());
    let mut events = StepEvents::default();
    let started = Instant::now();
    let (args, _) = resolved
        .traffic
        .episode_args(scenario, scenario.episode.seed + episode)?;
    sim.start(&args)?;
    let reset_s = started.elapsed().as_secs_f64();
    for _ in 0..sumo_steps {
        events.clear();
        sim.step(&mut events)?;
    }
    Ok(Bare {
        seconds: started.elapsed().as_secs_f64(),
        reset_s,
    })
}

/// What one episode of the loop measured and recorded.
struct Looped {
    seconds: f64,
    steps: u64,
    stepping_s: f64,
    calls: Vec<Call>,
    collisions: usize,
}

/// `dir`, created.
fn prepared(dir: std::path::PathBuf) -> anyhow::Result<std::path::PathBuf> {
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

/// What the loop keeps from one episode to the next: its radio, traces and policy.
struct LoopSide {
    radio: channel::RadioEngine,
    traces: Box<dyn skylane::sim::TraceSink>,
    policy: agents::RulePolicy,
}

impl LoopSide {
    fn new(
        resolved: &Resolved,
        traces: Box<dyn skylane::sim::TraceSink>,
    ) -> anyhow::Result<LoopSide> {
        Ok(LoopSide {
            radio: resolved.radio_engine(1)?,
            traces,
            policy: agents::RulePolicy::new(resolved.scenario.agents.rule.clone()),
        })
    }

    /// The whole skylane loop with the rule policy over episode `episode`, recorded.
    fn episode(
        &mut self,
        resolved: &Resolved,
        sim: &mut dyn TrafficSim,
        episode: u64,
    ) -> anyhow::Result<Looped> {
        let scenario = &resolved.scenario;
        let mut recording = Recording {
            inner: sim,
            calls: Vec::new(),
            stepping: Duration::ZERO,
            collisions: 0,
        };
        let started = Instant::now();
        let row = EpisodeRunner::new(
            scenario,
            &resolved.traffic,
            &mut recording,
            &mut self.radio,
            &mut self.traces,
        )
        .run(&mut self.policy, episode, scenario.episode.seed + episode)?;
        Ok(Looped {
            seconds: started.elapsed().as_secs_f64(),
            steps: u64::from(row.steps),
            stepping_s: recording.stepping.as_secs_f64(),
            calls: recording.calls,
            collisions: recording.collisions,
        })
    }
}

/// A call of the loop that changes SUMO's state: the replay floor makes exactly these.
enum Call {
    Start(Vec<String>),
    Step,
    SetSpeed(String, f64),
    SetMaxSpeed(String, f64),
    SpeedMode(String, SpeedMode),
    LaneChangeMode(String, LaneChangeMode),
    ChangeLane(String, i32, f64),
    Remove(String),
}

/// Passes every call to SUMO through and records those that change its state, and the
/// time spent in SUMO's own stepping (`step`), for the replay floor and the split.
struct Recording<'s> {
    inner: &'s mut dyn TrafficSim,
    calls: Vec<Call>,
    stepping: Duration,
    /// SUMO's collision reports, which the replay must repeat to be the same traffic.
    collisions: usize,
}

impl TrafficSim for Recording<'_> {
    fn backend(&self) -> Backend {
        self.inner.backend()
    }
    fn start(&mut self, args: &[String]) -> Result<(), SimError> {
        self.calls.push(Call::Start(args.to_vec()));
        self.inner.start(args)
    }
    fn step(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
        self.calls.push(Call::Step);
        let (before, started) = (events.collisions.len(), Instant::now());
        let stepped = self.inner.step(events);
        self.stepping += started.elapsed();
        self.collisions += events.collisions.len() - before;
        stepped
    }
    fn refresh_vehicles(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
        self.inner.refresh_vehicles(events)
    }
    fn time(&self) -> Result<f64, SimError> {
        self.inner.time()
    }
    fn track(&mut self, id: &str, lookahead: f64) -> Result<(), SimError> {
        self.inner.track(id, lookahead)
    }
    fn read_states(
        &mut self,
        ids: &[String],
        lookahead: f64,
        out: &mut Vec<VehicleState>,
    ) -> Result<(), SimError> {
        self.inner.read_states(ids, lookahead, out)
    }
    fn vehicle_type(&self, id: &str) -> Result<String, SimError> {
        self.inner.vehicle_type(id)
    }
    fn type_limits(&mut self, type_id: &str) -> Result<TypeLimits, SimError> {
        self.inner.type_limits(type_id)
    }
    fn speed(&self, id: &str) -> Result<f64, SimError> {
        self.inner.speed(id)
    }
    fn lane_count(&mut self, lane_id: &str) -> Result<i32, SimError> {
        self.inner.lane_count(lane_id)
    }
    fn set_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError> {
        self.calls.push(Call::SetSpeed(id.into(), speed));
        self.inner.set_speed(id, speed)
    }
    fn set_max_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError> {
        self.calls.push(Call::SetMaxSpeed(id.into(), speed));
        self.inner.set_max_speed(id, speed)
    }
    fn set_speed_mode(&mut self, id: &str, mode: SpeedMode) -> Result<(), SimError> {
        self.calls.push(Call::SpeedMode(id.into(), mode));
        self.inner.set_speed_mode(id, mode)
    }
    fn set_lane_change_mode(&mut self, id: &str, mode: LaneChangeMode) -> Result<(), SimError> {
        self.calls.push(Call::LaneChangeMode(id.into(), mode));
        self.inner.set_lane_change_mode(id, mode)
    }
    fn change_lane(&mut self, id: &str, lane: i32, duration_s: f64) -> Result<(), SimError> {
        self.calls
            .push(Call::ChangeLane(id.into(), lane, duration_s));
        self.inner.change_lane(id, lane, duration_s)
    }
    fn remove(&mut self, id: &str) -> Result<(), SimError> {
        self.calls.push(Call::Remove(id.into()));
        self.inner.remove(id)
    }
    fn version(&self) -> Result<String, SimError> {
        self.inner.version()
    }
    fn net_boundary(&self) -> Result<[f64; 4], SimError> {
        self.inner.net_boundary()
    }
    fn close(&mut self) {
        self.inner.close();
    }
}

/// Makes the recorded calls again, reading nothing: SUMO stepping the loop's own traffic
/// under the loop's own commands. Returns the seconds it took and SUMO's collision
/// reports.
fn replay(sim: &mut dyn TrafficSim, calls: &[Call]) -> anyhow::Result<(f64, usize)> {
    let (mut events, mut collisions) = (StepEvents::default(), 0);
    let started = Instant::now();
    for call in calls {
        match call {
            Call::Start(args) => sim.start(args)?,
            Call::Step => {
                events.clear();
                sim.step(&mut events)?;
                collisions += events.collisions.len();
            }
            Call::SetSpeed(id, speed) => sim.set_speed(id, *speed)?,
            Call::SetMaxSpeed(id, speed) => sim.set_max_speed(id, *speed)?,
            Call::SpeedMode(id, mode) => sim.set_speed_mode(id, *mode)?,
            Call::LaneChangeMode(id, mode) => sim.set_lane_change_mode(id, *mode)?,
            Call::ChangeLane(id, lane, duration_s) => sim.change_lane(id, *lane, *duration_s)?,
            Call::Remove(id) => sim.remove(id)?,
        }
    }
    Ok((started.elapsed().as_secs_f64(), collisions))
}
