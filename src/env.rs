//! The co-simulation loop one step at a time, driven from outside: what the Python
//! package's PettingZoo and Gymnasium envs wrap (`python/`). It runs the very stages of
//! [`crate::sim::EpisodeRunner`] that `skylane run` runs, so an env and the CLI on the
//! same seed and actions produce the same traces; only the actions come from the caller.
//!
//! Two modes: [`EnvMode::Parallel`] takes one action per flying UAV (PettingZoo's
//! `ParallelEnv`), [`EnvMode::Ego`] one action for one ego UAV while the others fly a
//! built-in policy (highway-env's style, a Gymnasium `Env`).

pub mod render;

use std::collections::HashMap;
use std::path::PathBuf;
use std::str::FromStr;

use agents::{HapsCommand, JointAction, Observation, Policy, StateEncoder, StepFeedback, UavKey};
use anyhow::{Context, bail};
use bridge::{SimError, TrafficSim, VehicleState};
use channel::{RadioEngine, UavRadio};

use crate::policies::{self, BuildContext};
use crate::scenario::{Fallbacks, SumoBackend};
use crate::session::{LlmOverrides, OverrideError, Resolved, ScenarioOverrides, write_run_json};
use crate::sim::{Episode, EpisodeRow, EpisodeRunner, NullSink, ScoredUav, StepReport, TraceSink};
use crate::trace::{open_traces, prepare_out_dir};

/// The HAPS meta-controller that runs inside an env.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MetaKind {
    /// No meta-controller: the HAPS only associates (the `rule` policy's Idle).
    None,
    /// The rule meta-controller (`rule-meta`).
    Rule,
    /// The LLM meta-controller (`rule-llmmeta`), on the scenario's `[agents.llm]` server.
    Llm,
}

impl MetaKind {
    /// The registry policy whose meta-controller this is (its UAV part is never asked).
    fn policy(self) -> &'static str {
        match self {
            MetaKind::None => "rule",
            MetaKind::Rule => "rule-meta",
            MetaKind::Llm => "rule-llmmeta",
        }
    }
}

impl FromStr for MetaKind {
    type Err = anyhow::Error;

    fn from_str(s: &str) -> anyhow::Result<Self> {
        match s {
            "none" => Ok(MetaKind::None),
            "rule" => Ok(MetaKind::Rule),
            "llm" => Ok(MetaKind::Llm),
            other => bail!("meta='{other}' is not a meta-controller (none, rule, llm)"),
        }
    }
}

/// Who the caller's actions are for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EnvMode {
    /// One action per flying UAV, with a meta-controller inside.
    Parallel {
        /// The HAPS meta-controller.
        meta: MetaKind,
    },
    /// One action for the ego UAV; the others fly the registry policy `others`.
    Ego {
        /// SUMO id of the ego UAV; `None` picks the demand's first UAV.
        ego: Option<String>,
        /// A registry policy without weights (rule, sumo, random, ...).
        others: String,
    },
}

/// How to build an env: the scenario and its overrides, as `skylane run` takes them.
#[derive(Clone, Debug)]
pub struct EnvConfig {
    /// Scenario directory or file.
    pub scenario: PathBuf,
    /// Demand file replacing the scenario's.
    pub demand: Option<PathBuf>,
    /// Generated demand with this many UAVs, replacing the scenario's demand.
    pub uavs: Option<usize>,
    /// Terrestrial base stations, replacing the scenario's `n_tbs`.
    pub stations: Option<usize>,
    /// Base seed (station layout; episode e runs with seed + e unless reset names one).
    pub seed: Option<u64>,
    /// Seed of the station layout alone, replacing the scenario's `tbs_layout_seed`.
    pub layout_seed: Option<u64>,
    /// State encoder from the encoder registry (`rl`, `llm-grid`, ...).
    pub encoder: String,
    /// Decision steps per episode, replacing the scenario's `episode.steps`.
    pub max_steps: Option<u32>,
    /// The safety shield, replacing the scenario's `shield.mode`: with `ttc` the env
    /// substitutes masked actions itself, as `skylane run --shield ttc` does.
    pub shield: Option<crate::scenario::ShieldMode>,
    /// Write `steps.csv`, the other traces and `run.json` here; `None` writes none.
    pub trace_dir: Option<PathBuf>,
    /// The traces' format, replacing the scenario's `trace.format`.
    pub trace_format: Option<crate::scenario::TraceFormat>,
    /// Parallel or ego.
    pub mode: EnvMode,
    /// Stand-ins for the LLM keys the scenario file leaves out (the Python package fills
    /// them from the environment, as the CLI does).
    pub fallbacks: Fallbacks,
}

/// What the caller learns about one UAV after a reset or a step.
#[derive(Clone, Debug, Default)]
pub struct AgentInfo {
    /// Transport reward of the step, eq. 14 (0 at reset and on arrival in the network).
    pub r_tran: f64,
    /// Telecom reward of the step, eq. 15.
    pub r_tele: f64,
    /// Serving station id; `None` in outage.
    pub serving: Option<usize>,
    /// `TBS` or `HAPS`; `None` in outage.
    pub serving_kind: Option<String>,
    /// SINR on the serving link (dB); `None` in outage.
    pub sinr_db: Option<f64>,
    /// Rate (Mbps).
    pub rate_mbps: f64,
    /// Weighted rate, eq. 12 (Mbps).
    pub wr_mbps: f64,
    /// Handover of the step: none, horizontal or vertical.
    pub handover: String,
    /// Position (m), altitude from the lane.
    pub position: [f64; 3],
    /// Speed (m/s).
    pub speed: f64,
    /// Lane index.
    pub lane: i32,
    /// The transport action could not take effect.
    pub invalid: bool,
    /// It collided during the step.
    pub collided: bool,
    /// HAPS reward of the step, eq. 13.
    pub r_meta: f64,
    /// The joint actions the shield allows for the next decision, bit i for action i
    /// (all 15 without a shield, and once the UAV left).
    pub action_mask: u16,
    /// The shield replaced the action of the step.
    pub shield_override: bool,
}

/// One UAV in a reset's or a step's answer.
#[derive(Clone, Debug)]
pub struct AgentStep {
    /// SUMO id.
    pub id: String,
    /// State vector from the env's encoder (the last one seen, once it left).
    pub observation: Vec<f32>,
    /// r_tran + r_tele of the step (eqs. 14-15), with the scenario's weights.
    pub reward: f64,
    /// It collided or reached its destination.
    pub terminated: bool,
    /// The episode ended around it (step limit, or another UAV's collision).
    pub truncated: bool,
    /// Reward terms, radio and motion.
    pub info: AgentInfo,
}

/// The answer to a reset or a step: every UAV that decided or just entered.
#[derive(Clone, Debug, Default)]
pub struct EnvStep {
    /// The UAVs, in observation order, then those that entered during the step.
    pub agents: Vec<AgentStep>,
    /// The episode is over; the next call must be a reset.
    pub done: bool,
    /// The episode's `episodes.csv` row, once it is over.
    pub episode: Option<EpisodeRow>,
}

/// An env: SUMO in this process (libsumo), the radio engine, the traces and the episode in
/// progress.
pub struct Env {
    resolved: Resolved,
    /// SUMO, claimed at the first reset.
    sim: SimSlot,
    radio: RadioEngine,
    traces: Box<dyn TraceSink>,
    /// Where `run.json` goes once SUMO is started (it records SUMO's version).
    run_json: Option<PathBuf>,
    driver: Driver,
    encoder: Box<dyn StateEncoder>,
    possible_agents: Vec<String>,
    episode: Option<Episode>,
    /// The observation the next step decides on.
    observation: Option<Observation>,
    next_index: u64,
}

impl Env {
    /// Resolves the scenario exactly as `skylane run` does and builds the policy that runs
    /// inside the env; the first reset claims this process's libsumo.
    pub fn new(config: &EnvConfig) -> anyhow::Result<Env> {
        let resolved = resolve(config)?;
        let encoder = agents::build_encoder(
            &config.encoder,
            &policies::encoder_params(&resolved.scenario, &config.encoder),
        )?;
        let scenario = &resolved.scenario;
        let possible_agents = resolved.uav_ids()?;
        let driver = Driver::new(&config.mode, &resolved, &possible_agents)?;
        let radio = resolved.radio_engine(scenario.episode.seed)?;
        let traces: Box<dyn TraceSink> = match &config.trace_dir {
            Some(dir) => {
                prepare_out_dir(dir)?;
                open_traces(dir, scenario.trace.format, false, false)?
            }
            None => Box::new(NullSink),
        };
        Ok(Env {
            resolved,
            sim: SimSlot::Unopened,
            radio,
            traces,
            run_json: config.trace_dir.clone(),
            driver,
            encoder,
            possible_agents,
            episode: None,
            observation: None,
            next_index: 0,
        })
    }

    /// Every UAV the demand can bring, in demand order.
    pub fn possible_agents(&self) -> &[String] {
        &self.possible_agents
    }

    /// The ego UAV's id (ego mode only).
    pub fn ego(&self) -> Option<&str> {
        self.driver.ego.as_deref()
    }

    /// Length of every observation vector.
    pub fn observation_size(&self) -> usize {
        self.encoder.dim()
    }

    /// Each observation feature's range (low, high), from the encoder.
    pub fn observation_bounds(&self) -> Vec<(f32, f32)> {
        self.encoder.bounds()
    }

    /// The resolved scenario.
    pub fn scenario(&self) -> &crate::scenario::Scenario {
        &self.resolved.scenario
    }

    /// Starts a new episode (SUMO reloads in place); `seed` defaults to the base seed plus
    /// the episode index, as `skylane run` numbers them.
    pub fn reset(&mut self, seed: Option<u64>) -> anyhow::Result<EnvStep> {
        self.abandon_episode()?;
        let index = self.next_index;
        self.next_index += 1;
        let seed = seed.unwrap_or(self.resolved.scenario.episode.seed + index);
        let sim = self.sim.open(self.resolved.scenario.sumo.backend)?;
        let mut stepper = runner(&self.resolved, sim, &mut self.radio, &mut *self.traces);
        let mut episode = stepper.begin(&mut self.driver, index, seed)?;
        let observation = stepper.next_observation(&mut episode)?;
        self.write_run_json_once()?;
        let Some(observation) = observation else {
            bail!("no UAV is flying after the reset; check the demand's departure times");
        };
        if let Some(ego) = &self.driver.ego
            && !observation.uavs.iter().any(|uav| &uav.id == ego)
        {
            bail!(
                "the ego UAV '{ego}' is not in the network after the reset (it must depart at t = 0)"
            );
        }
        let agents = (0..observation.uavs.len())
            .map(|n| self.entered(&observation, n, &episode))
            .collect();
        self.episode = Some(episode);
        self.observation = Some(observation);
        Ok(EnvStep {
            agents,
            done: false,
            episode: None,
        })
    }

    /// Plays one decision step with `actions` (joint-action index per SUMO id).
    pub fn step(&mut self, actions: &HashMap<String, usize>) -> anyhow::Result<EnvStep> {
        let (Some(mut episode), Some(observation)) = (self.episode.take(), self.observation.take())
        else {
            bail!("the episode is over (or never began); call reset() first");
        };
        if let Err(err) = self.driver.take_actions(&observation, actions) {
            // Bad actions leave the episode as it was, for the caller to try again.
            self.episode = Some(episode);
            self.observation = Some(observation);
            return Err(err);
        }
        let sim = self.sim.get()?;
        let mut stepper = runner(&self.resolved, sim, &mut self.radio, &mut *self.traces);
        let decision = stepper.decide(&mut self.driver, &observation, &mut episode)?;
        let report = stepper.play(&self.driver, &observation, decision, &mut episode)?;
        self.driver.feedback(&observation, &report.feedback())?;
        let next = if report.done {
            None
        } else {
            stepper.next_observation(&mut episode)?
        };
        let done = next.is_none();
        // The episode's last answer carries the state after its last step, as Gymnasium's
        // final observation must (SB3 bootstraps a truncated transition from it).
        let after = next.as_ref().or(report.final_observation.as_ref());
        let mut agents = self.stepped(&observation, &report, after, done);
        if let Some(next) = &next {
            agents.extend(self.newcomers(&observation, next, &episode));
        }
        let row = if done {
            let sim = self.sim.get()?;
            Some(runner(&self.resolved, sim, &mut self.radio, &mut *self.traces).finish(episode)?)
        } else {
            self.episode = Some(episode);
            self.observation = next;
            None
        };
        Ok(EnvStep {
            agents,
            done,
            episode: row,
        })
    }

    /// Writes `run.json` into the trace directory once SUMO runs (it records SUMO's version).
    fn write_run_json_once(&mut self) -> anyhow::Result<()> {
        let Some(dir) = self.run_json.take() else {
            return Ok(());
        };
        let policy = self.driver.describe();
        write_run_json(&dir, &self.resolved.scenario, &policy, self.sim.get()?)
    }

    /// Draws the current state as an RGB frame (`height x width x 3` bytes).
    pub fn render(&self, width: u32, height: u32) -> anyhow::Result<Vec<u8>> {
        let uavs: Vec<render::UavMark> =
            self.episode.as_ref().map(render::marks).unwrap_or_default();
        render::frame(
            &self.resolved.roads,
            self.radio.stations(),
            &uavs,
            width,
            height,
        )
    }

    /// Ends the episode in progress, if any, writing its `episodes.csv` row, and releases
    /// SUMO; the env cannot be used afterwards.
    pub fn close(&mut self) -> anyhow::Result<()> {
        let finished = self.abandon_episode();
        // Dropping the simulation closes SUMO and frees libsumo for another env.
        self.sim = SimSlot::Closed;
        finished
    }

    /// Writes the row of an episode left unfinished by a reset or a close.
    fn abandon_episode(&mut self) -> anyhow::Result<()> {
        self.observation = None;
        if let (Some(episode), Ok(sim)) = (self.episode.take(), self.sim.get()) {
            runner(&self.resolved, sim, &mut self.radio, &mut *self.traces).finish(episode)?;
        }
        Ok(())
    }

    /// The answer for every UAV that decided: its reward, its observation after the step
    /// (its last one once it left) and whether it is done.
    fn stepped(
        &self,
        before: &Observation,
        report: &StepReport,
        after: Option<&Observation>,
        done: bool,
    ) -> Vec<AgentStep> {
        let r_meta = report.scored.r_meta;
        report
            .scored
            .uavs
            .iter()
            .enumerate()
            .map(|(n, scored)| {
                let terminated = scored.collided || scored.arrived;
                let still = after.and_then(|after| index_of(after, scored.key));
                let (observation, action_mask) = match (still, after) {
                    (Some(m), Some(after)) => (
                        self.encoder.encode(after, m),
                        after.uavs[m].allowed.joint_bits(),
                    ),
                    _ => (self.encoder.encode(before, n), ALL_ACTIONS),
                };
                let mut info = scored_info(&self.resolved.scenario, scored, r_meta);
                info.action_mask = action_mask;
                AgentStep {
                    id: before.uavs[n].id.clone(),
                    observation,
                    reward: scored.tally.r_tran + scored.tally.r_tele,
                    terminated,
                    truncated: done && !terminated,
                    info,
                }
            })
            .collect()
    }

    /// UAVs that entered during the step: no reward yet, their first observation.
    fn newcomers(
        &self,
        before: &Observation,
        next: &Observation,
        episode: &Episode,
    ) -> Vec<AgentStep> {
        (0..next.uavs.len())
            .filter(|&m| index_of(before, next.uavs[m].key).is_none())
            .map(|m| self.entered(next, m, episode))
            .collect()
    }

    /// A UAV as it enters the episode's agents.
    fn entered(&self, observation: &Observation, n: usize, episode: &Episode) -> AgentStep {
        let seen = &observation.uavs[n];
        let uav = episode.swarm().get(seen.key);
        let mut info = match &uav.state {
            Some(state) => state_info(&self.resolved.scenario, state, uav.radio.as_ref()),
            None => AgentInfo::default(),
        };
        info.action_mask = seen.allowed.joint_bits();
        AgentStep {
            id: seen.id.clone(),
            observation: self.encoder.encode(observation, n),
            reward: 0.0,
            terminated: false,
            truncated: false,
            info,
        }
    }
}

impl Drop for Env {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// Every joint action allowed.
const ALL_ACTIONS: u16 = (1 << JointAction::COUNT) - 1;

/// An env's SUMO. libsumo is claimed at the first reset, not when the env is built, so an
/// env can be built (and copied, as vector-env wrappers do) in a process that never steps
/// it, and each worker process claims its own.
enum SimSlot {
    /// Not claimed yet.
    Unopened,
    /// Claimed and started.
    Open(Box<dyn TrafficSim>),
    /// Closed for good.
    Closed,
}

impl SimSlot {
    /// The simulation, claiming this process's libsumo through `backend` the first time.
    fn open(&mut self, backend: SumoBackend) -> anyhow::Result<&mut dyn TrafficSim> {
        if matches!(self, SimSlot::Unopened) {
            *self = SimSlot::Open(backend.open().map_err(one_env_per_process)?);
        }
        self.get()
    }

    /// The simulation once claimed.
    fn get(&mut self) -> anyhow::Result<&mut dyn TrafficSim> {
        match self {
            SimSlot::Open(sim) => Ok(&mut **sim),
            SimSlot::Unopened => bail!("the env has not been reset yet; call reset() first"),
            SimSlot::Closed => bail!("the env is closed"),
        }
    }
}

fn runner<'a>(
    resolved: &'a Resolved,
    sim: &'a mut dyn TrafficSim,
    radio: &'a mut RadioEngine,
    traces: &'a mut dyn TraceSink,
) -> EpisodeRunner<'a> {
    EpisodeRunner::new(&resolved.scenario, &resolved.traffic, sim, radio, traces)
}

/// The env's scenario, resolved as `skylane run` resolves it.
fn resolve(config: &EnvConfig) -> anyhow::Result<Resolved> {
    let overrides = ScenarioOverrides {
        demand: config.demand.clone(),
        uavs: config.uavs,
        seed: config.seed,
        layout_seed: config.layout_seed,
        stations: config.stations,
        shield: config.shield,
        trace_format: config.trace_format,
    };
    let mut resolved = Resolved::from_file(
        &config.scenario,
        &config.fallbacks,
        &overrides,
        &LlmOverrides::default(),
    )
    .map_err(name_the_argument)?;
    if let Some(steps) = config.max_steps {
        if steps == 0 {
            bail!("max_steps must be at least 1");
        }
        resolved.scenario.episode.steps = steps;
    }
    Ok(resolved)
}

/// An override's error as the keyword argument that made it.
fn name_the_argument(err: anyhow::Error) -> anyhow::Error {
    match err.downcast::<OverrideError>() {
        Ok(OverrideError::MissingDemand(demand)) => {
            anyhow::anyhow!("demand='{}' does not exist", demand.display())
        }
        Ok(OverrideError::Stations { count, source }) => {
            anyhow::anyhow!("stations={count}: {source}")
        }
        Ok(OverrideError::DemandAndUavs { .. }) => {
            anyhow::anyhow!(
                "demand= names a demand file and uavs= asks for generated demand; give one"
            )
        }
        Ok(OverrideError::NoUavs) => {
            anyhow::anyhow!("uavs=0: generated demand needs at least 1 UAV")
        }
        Ok(other) => other.into(),
        Err(err) => err,
    }
}

/// The one-simulation-per-process rule, with the fix a Python user needs.
fn one_env_per_process(err: SimError) -> anyhow::Error {
    match err {
        SimError::AlreadyOpen => anyhow::anyhow!(
            "a skylane env is already open in this process, and libsumo holds one simulation per process; close() it, or run one env per process (gymnasium.vector.AsyncVectorEnv, or a subprocess per env)"
        ),
        other => other.into(),
    }
}

fn index_of(observation: &Observation, key: UavKey) -> Option<usize> {
    observation.uavs.iter().position(|uav| uav.key == key)
}

fn scored_info(scenario: &crate::scenario::Scenario, scored: &ScoredUav, r_meta: f64) -> AgentInfo {
    let mut info = state_info(scenario, &scored.state, scored.radio.as_ref());
    info.invalid = scored.tally.invalid;
    info.r_tran = scored.tally.r_tran;
    info.r_tele = scored.tally.r_tele;
    info.collided = scored.collided;
    info.r_meta = r_meta;
    info.handover = scored.tally.handover.to_string();
    info.shield_override = scored.tally.shield_override;
    info
}

fn state_info(
    scenario: &crate::scenario::Scenario,
    state: &VehicleState,
    radio: Option<&UavRadio>,
) -> AgentInfo {
    AgentInfo {
        serving: radio.and_then(|r| r.serving),
        serving_kind: radio
            .and_then(|r| r.serving_kind)
            .map(|kind| kind.to_string()),
        sinr_db: radio.and_then(|r| r.serving.map(|_| r.sinr_db)),
        rate_mbps: radio.map_or(0.0, |r| r.rate_mbps),
        wr_mbps: radio.map_or(0.0, |r| r.wr_mbps),
        handover: radio.map_or_else(|| "none".into(), |r| r.handover.to_string()),
        position: [state.x, state.y, scenario.altitude(state.lane_index)],
        speed: state.speed,
        lane: state.lane_index,
        action_mask: ALL_ACTIONS,
        ..AgentInfo::default()
    }
}

/// The joint-action index `value` for agent `id`: one of the 15 joint actions, else an
/// error naming both. Callers that hold a wider or untyped value (the Python envs) check
/// it here, so every boundary refuses actions in the same words.
pub fn action_index(id: &str, value: i128) -> anyhow::Result<usize> {
    match usize::try_from(value) {
        Ok(index) if index < JointAction::COUNT => Ok(index),
        _ => Err(bad_action(id, &value.to_string(), "is out of range")),
    }
}

/// The error for an action `shown` (as the caller wrote it) for agent `id` that is not a
/// joint action, and `why`.
pub fn bad_action(id: &str, shown: &str, why: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "action {shown} for agent '{id}' {why}: an action is an integer from 0 to {}",
        JointAction::COUNT - 1
    )
}

/// The policy of the UAVs beside the ego: the registry policy `others` names, else the
/// checkpoint directory `others` (one `skylane train` wrote), flown greedily as the policy
/// its manifest names.
fn others_policy(others: &str, context: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    let dir = std::path::Path::new(others);
    if policies::lookup(others).is_ok() || !dir.is_dir() {
        return policies::for_run(others, context, None)
            .context("give a policy name or a checkpoint directory written by `skylane train`");
    }
    let info = agents::rl::checkpoint_info(dir)
        .context("a directory, but no checkpoint written by `skylane train`")?;
    policies::for_run(&info.policy, context, Some(dir))
}

/// The policy the env's loop runs: the caller's actions for the UAVs it drives, a built-in
/// policy for the rest and for the HAPS.
struct Driver {
    /// The meta-controller's policy (parallel) or the other UAVs' (ego).
    inner: Box<dyn Policy>,
    /// The ego UAV (ego mode).
    ego: Option<String>,
    /// The caller's actions for the step about to be decided, by UAV.
    external: HashMap<UavKey, JointAction>,
}

impl Driver {
    fn new(mode: &EnvMode, resolved: &Resolved, possible: &[String]) -> anyhow::Result<Driver> {
        let context = BuildContext {
            scenario: &resolved.scenario,
            keep_raw_llm: false,
        };
        let (inner, ego) = match mode {
            EnvMode::Parallel { meta } => (policies::for_run(meta.policy(), &context, None)?, None),
            EnvMode::Ego { ego, others } => {
                let inner = others_policy(others, &context)
                    .with_context(|| format!("others='{others}'"))?;
                let ego = match ego {
                    Some(id) if possible.contains(id) => id.clone(),
                    Some(id) => bail!("ego='{id}' is not a UAV of the demand"),
                    None => possible
                        .first()
                        .cloned()
                        .context("the demand has no UAV to be the ego")?,
                };
                (inner, Some(ego))
            }
        };
        Ok(Driver {
            inner,
            ego,
            external: HashMap::new(),
        })
    }

    /// What run.json records as the policy: the caller's actions, and who else decides.
    fn describe(&self) -> String {
        match &self.ego {
            Some(ego) => format!("env (ego {ego}, others {})", self.inner.name()),
            None => format!("env (parallel, meta {})", self.inner.name()),
        }
    }

    /// Checks and keeps the caller's actions: one per UAV it drives, each in range.
    fn take_actions(
        &mut self,
        observation: &Observation,
        actions: &HashMap<String, usize>,
    ) -> anyhow::Result<()> {
        self.external.clear();
        for (id, &index) in actions {
            let index = action_index(id, i128::try_from(index).unwrap_or(i128::MAX))?;
            let Some(seen) = observation.uavs.iter().find(|uav| &uav.id == id) else {
                bail!("'{id}' is not a flying agent this step");
            };
            if self.ego.as_ref().is_some_and(|ego| ego != id) {
                bail!("'{id}' is not the ego UAV");
            }
            self.external
                .insert(seen.key, JointAction::from_index(index));
        }
        let driven = observation
            .uavs
            .iter()
            .filter(|uav| self.ego.as_ref().is_none_or(|ego| ego == &uav.id));
        for uav in driven {
            if !self.external.contains_key(&uav.key) {
                bail!("no action for agent '{}'", uav.id);
            }
        }
        Ok(())
    }
}

impl Policy for Driver {
    fn name(&self) -> &str {
        "env"
    }

    fn controls_uav(&self, id: &str) -> bool {
        match &self.ego {
            Some(ego) => ego == id || self.inner.controls_uav(id),
            None => true,
        }
    }

    fn begin_episode(&mut self, episode: u64, seed: u64) {
        self.inner.begin_episode(episode, seed);
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        let mut actions = if self.ego.is_some() {
            self.inner.decide(observation)?
        } else {
            vec![JointAction::default(); observation.uavs.len()]
        };
        for (action, uav) in actions.iter_mut().zip(&observation.uavs) {
            if let Some(external) = self.external.get(&uav.key) {
                *action = *external;
            }
        }
        Ok(actions)
    }

    fn meta_decide(&mut self, observation: &Observation) -> anyhow::Result<HapsCommand> {
        self.inner.meta_decide(observation)
    }

    fn feedback(
        &mut self,
        observation: &Observation,
        feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        self.inner.feedback(observation, feedback)
    }

    fn decision_log(&mut self) -> Option<&mut dyn agents::DecisionLog> {
        self.inner.decision_log()
    }
}
