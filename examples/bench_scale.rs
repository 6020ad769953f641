//! Benchmark of the control loop at scale (run by `scripts/bench.sh scale`, not a test).
//!
//! Plays whole episodes of one scenario (`scripts/bench.sh scale` writes one per UAV and
//! station count: a long straight corridor, `[demand] uavs`, `[channel] n_tbs`, and
//! `end_on_collision = "never"`, so every episode runs all its steps) with one policy,
//! and prints one JSON line: decision steps per second, the process's peak resident set
//! (`VmHWM`), and where each decision step's time goes:
//! - `sumo_step`: SUMO's own stepping (`TrafficSim::step`);
//! - `bridge_read`: reading SUMO through pyo3 (states, departures and arrivals, time,
//!   lane counts, types);
//! - `bridge_command`: commands through pyo3 (speeds, lane changes, modes, removals);
//! - `radio`: the radio engine (the pipeline's associate stage);
//! - `policy`: the policy's `decide`, `meta_decide` and `feedback`;
//! - `traces`: the CSV trace sink;
//! - `other`: the rest of the pipeline (observations, masks, rewards, rows, bookkeeping);
//! - `reset`: SUMO's reload and the demand drawn for each episode, per decision step.
//!
//! The SUMO calls are timed by a `TrafficSim` wrapper, the policy and the sink by
//! wrappers of theirs, the radio by the pipeline's stage clock (`StageTimes`).
//! `reads` picks libsumo's state read: `batched` (the default: one Python call per step),
//! `getters` (one call from Rust per vehicle and variable, the read before it), or `cpp`
//! (libsumo's C++ library, the `libsumo-cpp` backend: no Python at all).
//! `bench_scale <scenario-dir> reads <repeats>` instead times the two reads alone, in
//! alternation on one SUMO state (episode 0 after one decision interval, every vehicle
//! read), checks that they agree, and prints their medians.
//! `bench_scale <scenario-dir> bare <episodes>` instead steps SUMO alone through the same
//! episodes (the same demand, no controller, no reads): the floor the loop stands on.
//! Usage: bench_scale <scenario-dir> <policy> <episodes> [batched|getters|cpp]
//!        bench_scale <scenario-dir> reads <repeats>
//!        bench_scale <scenario-dir> bare <episodes>

use std::cell::Cell;
use std::time::{Duration, Instant};

use agents::{HapsCommand, JointAction, Observation, Policy, StepFeedback};
use bridge::{
    Backend, LaneChangeMode, LibsumoCppSim, LibsumoSim, SimError, SpeedMode, StepEvents,
    TrafficSim, TypeLimits, VehicleState,
};
use skylane::policies::BuildContext;
use skylane::session::{LlmOverrides, Resolved, ScenarioOverrides};
use skylane::sim::{EpisodeRow, EpisodeRunner, HapsRow, StageTimes, StepRow, TraceSink};
use skylane::trace::{BackgroundWriter, CsvTraces};

/// The wrappers' clocks: time spent in each kind of call, summed. Cells, so the
/// `&self` calls of [`TrafficSim`] are timed too and the clocks can be read while the
/// runner holds the wrappers.
#[derive(Default)]
struct Clocks {
    start: Cell<Duration>,
    step: Cell<Duration>,
    read: Cell<Duration>,
    /// The part of `read` spent in `read_states`.
    states: Cell<Duration>,
    command: Cell<Duration>,
    policy: Cell<Duration>,
    traces: Cell<Duration>,
}

impl Clocks {
    fn time<T>(clock: &Cell<Duration>, f: impl FnOnce() -> T) -> T {
        let started = Instant::now();
        let out = f();
        clock.set(clock.get() + started.elapsed());
        out
    }

    /// The SUMO calls but the starts: steps, reads, commands, and the states read.
    fn sumo(&self) -> [Duration; 4] {
        [
            self.step.get(),
            self.read.get(),
            self.command.get(),
            self.states.get(),
        ]
    }
}

/// A [`TrafficSim`] that times every call of the one it wraps, by kind.
struct TimedSim<'c> {
    inner: Box<dyn TrafficSim>,
    clocks: &'c Clocks,
}

impl TrafficSim for TimedSim<'_> {
    fn backend(&self) -> Backend {
        self.inner.backend()
    }
    fn start(&mut self, args: &[String]) -> Result<(), SimError> {
        Clocks::time(&self.clocks.start, || self.inner.start(args))
    }
    fn step(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
        Clocks::time(&self.clocks.step, || self.inner.step(events))
    }
    fn refresh_vehicles(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
        Clocks::time(&self.clocks.read, || self.inner.refresh_vehicles(events))
    }
    fn time(&self) -> Result<f64, SimError> {
        Clocks::time(&self.clocks.read, || self.inner.time())
    }
    fn track(&mut self, id: &str, lookahead: f64) -> Result<(), SimError> {
        Clocks::time(&self.clocks.command, || self.inner.track(id, lookahead))
    }
    fn read_states(
        &mut self,
        ids: &[String],
        lookahead: f64,
        out: &mut Vec<VehicleState>,
    ) -> Result<(), SimError> {
        Clocks::time(&self.clocks.read, || {
            Clocks::time(&self.clocks.states, || {
                self.inner.read_states(ids, lookahead, out)
            })
        })
    }
    fn vehicle_type(&self, id: &str) -> Result<String, SimError> {
        Clocks::time(&self.clocks.read, || self.inner.vehicle_type(id))
    }
    fn type_limits(&mut self, type_id: &str) -> Result<TypeLimits, SimError> {
        Clocks::time(&self.clocks.read, || self.inner.type_limits(type_id))
    }
    fn speed(&self, id: &str) -> Result<f64, SimError> {
        Clocks::time(&self.clocks.read, || self.inner.speed(id))
    }
    fn lane_count(&mut self, lane_id: &str) -> Result<i32, SimError> {
        Clocks::time(&self.clocks.read, || self.inner.lane_count(lane_id))
    }
    fn set_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError> {
        Clocks::time(&self.clocks.command, || self.inner.set_speed(id, speed))
    }
    fn set_max_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError> {
        Clocks::time(&self.clocks.command, || self.inner.set_max_speed(id, speed))
    }
    fn set_speed_mode(&mut self, id: &str, mode: SpeedMode) -> Result<(), SimError> {
        Clocks::time(&self.clocks.command, || self.inner.set_speed_mode(id, mode))
    }
    fn set_lane_change_mode(&mut self, id: &str, mode: LaneChangeMode) -> Result<(), SimError> {
        Clocks::time(&self.clocks.command, || {
            self.inner.set_lane_change_mode(id, mode)
        })
    }
    fn change_lane(&mut self, id: &str, lane: i32, duration_s: f64) -> Result<(), SimError> {
        Clocks::time(&self.clocks.command, || {
            self.inner.change_lane(id, lane, duration_s)
        })
    }
    fn remove(&mut self, id: &str) -> Result<(), SimError> {
        Clocks::time(&self.clocks.command, || self.inner.remove(id))
    }
    fn version(&self) -> Result<String, SimError> {
        Clocks::time(&self.clocks.read, || self.inner.version())
    }
    fn net_boundary(&self) -> Result<[f64; 4], SimError> {
        Clocks::time(&self.clocks.read, || self.inner.net_boundary())
    }
    fn close(&mut self) {
        self.inner.close();
    }
}

/// A [`Policy`] that times the one it wraps, every method passed through.
struct TimedPolicy<'c> {
    inner: Box<dyn Policy>,
    clocks: &'c Clocks,
}

impl Policy for TimedPolicy<'_> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn controls_motion(&self) -> bool {
        self.inner.controls_motion()
    }
    fn controls_uav(&self, id: &str) -> bool {
        self.inner.controls_uav(id)
    }
    fn begin_episode(&mut self, episode: u64, seed: u64) {
        self.inner.begin_episode(episode, seed);
    }
    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        Clocks::time(&self.clocks.policy, || self.inner.decide(observation))
    }
    fn meta_decide(&mut self, observation: &Observation) -> anyhow::Result<HapsCommand> {
        Clocks::time(&self.clocks.policy, || self.inner.meta_decide(observation))
    }
    fn feedback(
        &mut self,
        observation: &Observation,
        feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        Clocks::time(&self.clocks.policy, || {
            self.inner.feedback(observation, feedback)
        })
    }
    fn decision_log(&mut self) -> Option<&mut dyn agents::DecisionLog> {
        self.inner.decision_log()
    }
}

/// A [`TraceSink`] that times the one it wraps.
struct TimedSink<'c, T> {
    inner: T,
    clocks: &'c Clocks,
}

impl<T: TraceSink> TraceSink for TimedSink<'_, T> {
    fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
        Clocks::time(&self.clocks.traces, || self.inner.step(row))
    }
    fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()> {
        Clocks::time(&self.clocks.traces, || self.inner.haps(row))
    }
    fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        Clocks::time(&self.clocks.traces, || {
            self.inner.decision(episode, step, record)
        })
    }
    fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
        Clocks::time(&self.clocks.traces, || self.inner.episode(row))
    }
    fn end_step(&mut self) -> anyhow::Result<()> {
        Clocks::time(&self.clocks.traces, || self.inner.end_step())
    }
}

/// The process's peak resident set (MiB), from /proc (Linux).
fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|line| line.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// This thread's time on a CPU and waiting for one (s), from /proc (Linux): how much of
/// the wall time a loaded machine took away.
fn sched_s() -> Option<(f64, f64)> {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let mut fields = stat.split_whitespace().map(|f| f.parse::<f64>().ok());
    Some((fields.next()?? * 1e-9, fields.next()?? * 1e-9))
}

/// What the episodes took, beyond the wrappers' clocks.
#[derive(Default)]
struct Played {
    steps: u64,
    uav_steps: u64,
    /// The SUMO steps, reads and commands made while each episode began (its reset),
    /// not counted per step.
    sumo_in_begin: [Duration; 4],
    stages: StageTimes,
}

/// Plays `episodes` episodes as `EpisodeRunner::run` does, with the begin of each kept
/// apart so that the per-step shares leave the resets out.
fn play(
    resolved: &Resolved,
    sim: &mut dyn TrafficSim,
    policy: &mut dyn Policy,
    clocks: &Clocks,
    episodes: u64,
) -> anyhow::Result<Played> {
    let scenario = &resolved.scenario;
    let mut radio = resolved.radio_engine(1)?;
    let out = tempfile::tempdir()?;
    let mut traces = TimedSink {
        // As a run writes them, on their own thread: the clock sees what the loop waits.
        inner: BackgroundWriter::spawn(CsvTraces::create(out.path())?)?,
        clocks,
    };
    let mut played = Played::default();
    for episode in 0..episodes {
        let seed = scenario.episode.seed + episode;
        let mut runner =
            EpisodeRunner::new(scenario, &resolved.traffic, sim, &mut radio, &mut traces)
                .with_stage_times(&mut played.stages);
        let before = clocks.sumo();
        let mut ep = runner.begin(policy, episode, seed)?;
        for (sum, (now, then)) in played
            .sumo_in_begin
            .iter_mut()
            .zip(clocks.sumo().into_iter().zip(before))
        {
            *sum += now - then;
        }
        while let Some(observation) = runner.next_observation(&mut ep)? {
            let decision = runner.decide(policy, &observation, &mut ep)?;
            let report = runner.play(&*policy, &observation, decision, &mut ep)?;
            policy.feedback(&observation, &report.feedback())?;
        }
        let row = runner.finish(ep)?;
        played.steps += u64::from(row.steps);
        played.uav_steps += u64::from(row.uav_steps);
    }
    Ok(played)
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// The batched and the per-getter read of every vehicle, alternated `repeats` times on
/// one SUMO state; prints the median time of each (ms per read of all vehicles).
fn compare_reads(resolved: &Resolved, repeats: u64) -> anyhow::Result<()> {
    let scenario = &resolved.scenario;
    let (args, _) = resolved
        .traffic
        .episode_args(scenario, scenario.episode.seed)?;
    let mut sim = LibsumoSim::new()?;
    sim.start(&args)?;
    let mut events = StepEvents::default();
    for _ in 0..1 + scenario.substeps() {
        sim.step(&mut events)?;
    }
    sim.refresh_vehicles(&mut events)?;
    let ids = events.departed.clone();
    let lookahead = scenario.sumo.leader_lookahead_m;
    let (mut batched, mut getters) = (Vec::new(), Vec::new());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for round in 0..2 * repeats {
        let per_getter = round % 2 == 1;
        sim.set_per_getter_reads(per_getter);
        let started = Instant::now();
        sim.read_states(&ids, lookahead, if per_getter { &mut b } else { &mut a })?;
        let ms = 1e3 * started.elapsed().as_secs_f64();
        if per_getter {
            &mut getters
        } else {
            &mut batched
        }
        .push(ms);
    }
    anyhow::ensure!(a == b, "the batched and the per-getter read differ");
    let (batched, getters) = (median(&mut batched), median(&mut getters));
    println!(
        "{}",
        serde_json::json!({
            "vehicles": ids.len(),
            "repeats": repeats,
            "batched_ms": batched,
            "getters_ms": getters,
            "getters_over_batched": getters / batched,
        })
    );
    Ok(())
}

/// SUMO alone stepping `episodes` episodes of the scenario's demand (each reset apart),
/// as many SUMO steps as the loop's episodes make; prints decision steps/s.
fn bare(resolved: &Resolved, episodes: u64) -> anyhow::Result<()> {
    let scenario = &resolved.scenario;
    let steps = u64::from(scenario.episode.steps);
    let mut sim = LibsumoSim::new()?;
    let mut events = StepEvents::default();
    let (mut stepping, mut reset) = (Duration::ZERO, Duration::ZERO);
    for episode in 0..episodes {
        let started = Instant::now();
        let seed = scenario.episode.seed + episode;
        let (args, _) = resolved.traffic.episode_args(scenario, seed)?;
        sim.start(&args)?;
        // The t = 0 departures, as the loop's begin steps them.
        sim.step(&mut events)?;
        let stepped = Instant::now();
        reset += stepped - started;
        for _ in 0..steps * u64::from(scenario.substeps()) {
            events.clear();
            sim.step(&mut events)?;
        }
        stepping += stepped.elapsed();
    }
    let decision_steps = episodes * steps;
    println!(
        "{}",
        serde_json::json!({
            "uavs": scenario.demand.uavs,
            "episodes": episodes,
            "bare_decision_steps_per_s": decision_steps as f64 / (stepping + reset).as_secs_f64(),
            "bare_ms_per_step": 1e3 * stepping.as_secs_f64() / decision_steps as f64,
            "bare_reset_ms_per_step": 1e3 * reset.as_secs_f64() / decision_steps as f64,
            "peak_rss_mib": peak_rss_mib(),
        })
    );
    Ok(())
}

/// libsumo read the way `reads` names: `batched` or `getters` through the Python module,
/// `cpp` through the C++ library (the `libsumo-cpp` backend).
fn reading_sim(reads: &str) -> anyhow::Result<Box<dyn TrafficSim>> {
    Ok(match reads {
        "batched" => Box::new(LibsumoSim::new()?),
        "getters" => {
            let mut sim = LibsumoSim::new()?;
            sim.set_per_getter_reads(true);
            Box::new(sim)
        }
        "cpp" => Box::new(LibsumoCppSim::new()?),
        other => anyhow::bail!("reads must be batched, getters or cpp, not '{other}'"),
    })
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().unwrap_or_else(|| ".".into()));
    let policy_name = args.next().unwrap_or_else(|| "rule".into());
    let episodes: u64 = args.next().unwrap_or_else(|| "3".into()).parse()?;
    let reads = args.next().unwrap_or_else(|| "batched".into());
    let resolved = Resolved::from_file(
        &dir,
        &Default::default(),
        &ScenarioOverrides::default(),
        &LlmOverrides::default(),
    )?;
    match policy_name.as_str() {
        "reads" => return compare_reads(&resolved, episodes),
        "bare" => return bare(&resolved, episodes),
        _ => {}
    }
    let scenario = &resolved.scenario;
    let clocks = Clocks::default();
    let ctx = BuildContext {
        scenario,
        keep_raw_llm: false,
    };
    let mut policy = TimedPolicy {
        inner: skylane::policies::for_run(&policy_name, &ctx, None)?,
        clocks: &clocks,
    };
    let mut sim = TimedSim {
        inner: reading_sim(&reads)?,
        clocks: &clocks,
    };
    let sched_before = sched_s();
    let started = Instant::now();
    let played = play(&resolved, &mut sim, &mut policy, &clocks, episodes)?;
    let total = started.elapsed();
    // The share of the run spent waiting for a CPU, and the rate on the CPU time alone.
    let (on_cpu_s, waited_s) = match (sched_before, sched_s()) {
        (Some((run0, wait0)), Some((run1, wait1))) => (Some(run1 - run0), Some(wait1 - wait0)),
        _ => (None, None),
    };
    let stages = &played.stages;
    let steps = played.steps;
    // The resets (SUMO's reload, the demand drawn, the t = 0 departures and their first
    // association) apart; every other share is of the decision steps alone.
    let reset = stages.begin;
    let [step, read, command, states] = clocks.sumo();
    let [step0, read0, command0, states0] = played.sumo_in_begin;
    let shares = [
        ("sumo_step", step - step0),
        ("bridge_read", read - read0),
        ("bridge_command", command - command0),
        ("radio", stages.associate),
        ("policy", clocks.policy.get()),
        ("traces", clocks.traces.get()),
    ];
    let accounted = shares.iter().map(|(_, d)| *d).sum::<Duration>() + reset;
    let per_step = |d: Duration| 1e3 * d.as_secs_f64() / steps as f64;
    let mut breakdown = serde_json::Map::new();
    breakdown.insert("total".into(), per_step(total).into());
    for (name, d) in shares {
        breakdown.insert(name.into(), per_step(d).into());
    }
    let other = total.saturating_sub(accounted);
    breakdown.insert("other".into(), per_step(other).into());
    breakdown.insert("reset".into(), per_step(reset).into());
    // Of bridge_read: the vehicles' states (the rest is departures, arrivals, time).
    breakdown.insert(
        "bridge_read_states".into(),
        per_step(states - states0).into(),
    );
    println!(
        "{}",
        serde_json::json!({
            "uavs": scenario.demand.uavs,
            "stations": scenario.channel.n_tbs,
            "policy": policy_name,
            "reads": reads,
            "episodes": episodes,
            "decision_steps": steps,
            "uav_steps": played.uav_steps,
            "decision_steps_per_s": steps as f64 / total.as_secs_f64(),
            "peak_rss_mib": peak_rss_mib(),
            "on_cpu_decision_steps_per_s": on_cpu_s.map(|s| steps as f64 / s),
            "cpu_wait_share": waited_s.map(|w| w / total.as_secs_f64()),
            "ms_per_step": breakdown,
            "stages_ms_per_step": {
                "begin": per_step(stages.begin),
                "observe": per_step(stages.observe),
                "decide": per_step(stages.decide),
                "shield": per_step(stages.shield),
                "actuate": per_step(stages.actuate),
                "advance": per_step(stages.advance),
                "associate": per_step(stages.associate),
                "score": per_step(stages.score),
                "record": per_step(stages.record),
                "terminate": per_step(stages.terminate),
            },
        })
    );
    Ok(())
}
