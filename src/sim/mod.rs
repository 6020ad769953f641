//! The co-simulation loop, as the seed paper's Fig. 1 draws it. An episode is a reset,
//! then, every decision step:
//!
//! observe → decide → actuate → advance → associate → score → record → terminate
//!
//! Each stage is one method below over the episode's state ([`Episode`]); the UAV
//! bookkeeping lives in [`swarm`], the running sums in [`stats`]. [`EpisodeRunner::run`]
//! drives a whole episode for the CLI; [`EpisodeRunner::begin`],
//! [`EpisodeRunner::next_observation`], [`EpisodeRunner::decide`],
//! [`EpisodeRunner::play`] and [`EpisodeRunner::finish`] are the same loop one step at a
//! time, for drivers that get their actions from outside (the Python envs, [`crate::env`]).

pub mod rows;
pub mod shield;
mod sink;
pub mod stats;
pub mod swarm;
#[cfg(test)]
mod tests;

use std::borrow::Cow;
use std::collections::HashMap;
use std::time::{Duration, Instant};

use agents::{
    HapsCommand, HapsObservation, JointAction, Observation, Policy, RadioObservation, StepFeedback,
    TransportAction, UavObservation, UavOutcome,
};
use anyhow::{Context, bail};
use bridge::{LaneChangeMode, SimError, SpeedMode, StepEvents, TrafficSim, VehicleState};
use channel::{HapsState, RadioEngine, UavRadio, UavRadioInput};
use nalgebra::Point3;

use crate::scenario::{CollisionAction, EndOnCollision, Scenario};
use crate::traffic::Traffic;
pub use rows::{EpisodeRow, HapsRow, StepRow};
pub use sink::{NullSink, TraceSink};
use stats::EpisodeStats;
pub use stats::{EndReason, UavTally};
use swarm::{Swarm, UavKey};

/// SUMO's own message, prefixed with the config it rejected.
pub fn sumo_context(err: SimError, scenario: &Scenario) -> anyhow::Error {
    match err {
        SimError::Sumo(message) => anyhow::anyhow!(
            "SUMO rejected '{}': {message}",
            scenario.sumo.config.display()
        ),
        other => other.into(),
    }
}

/// The state of one episode in progress: the step context every stage works on. Its
/// driver keeps it between steps; only the stages below change it.
pub struct Episode {
    /// Episode index.
    index: u64,
    /// The next decision step.
    step: u32,
    /// Set once a step ended the episode.
    ended: bool,
    /// When the episode began (for its wall time).
    started: Instant,
    /// The UAVs.
    swarm: Swarm,
    /// Departures, arrivals and collisions of the latest advance.
    events: StepEvents,
    /// The HAPS after the latest association.
    haps: HapsState,
    /// SUMO time after the latest advance (s).
    sim_time: f64,
    /// Running sums for `episodes.csv`.
    stats: EpisodeStats,
    /// The safety shield's state and this step's verdicts.
    shield: shield::Shield,
    /// The network's extent `[x_min, y_min, x_max, y_max]` (m), for the observations.
    extent_m: [f64; 4],
}

impl Episode {
    /// Episode index.
    pub fn index(&self) -> u64 {
        self.index
    }

    /// The UAVs of the episode.
    pub fn swarm(&self) -> &Swarm {
        &self.swarm
    }

    /// The HAPS after the latest association.
    pub fn haps(&self) -> &HapsState {
        &self.haps
    }
}

/// What the policy decided for one step.
#[derive(Clone, Debug)]
pub struct Decision {
    /// The HAPS command (Idle off the meta-controller's cadence).
    pub command: HapsCommand,
    /// One joint action per deciding UAV, in observation order.
    pub actions: Vec<JointAction>,
}

/// One UAV's outcome of a step, as scored and recorded.
#[derive(Clone, Debug)]
pub struct ScoredUav {
    /// The UAV.
    pub key: UavKey,
    /// State after the step (a collided or arrived UAV keeps its last state).
    pub state: VehicleState,
    /// Radio after the step; `None` once it left.
    pub radio: Option<UavRadio>,
    /// It collided during the step.
    pub collided: bool,
    /// It left the network during the step without colliding (reached its destination).
    pub arrived: bool,
    /// Its rewards and the rest of its share of the step's totals.
    pub tally: UavTally,
    /// What the safety shield did to its choice.
    pub verdict: shield::Verdict,
}

/// What a step produced: per-UAV outcomes in observation order, and the HAPS reward.
#[derive(Clone, Debug)]
pub struct ScoredStep {
    /// One outcome per UAV that decided, in observation order.
    pub uavs: Vec<ScoredUav>,
    /// HAPS reward, eq. 13.
    pub r_meta: f64,
}

/// One played step, as its driver sees it.
#[derive(Clone, Debug)]
pub struct StepReport {
    /// Per-UAV outcomes and the HAPS reward.
    pub scored: ScoredStep,
    /// Why the step ended the episode, if it did.
    pub end: Option<EndReason>,
    /// The episode is over: it ended, or this was its last step.
    pub done: bool,
    /// When `done`: the UAVs still flying, observed after the last step (with masks).
    pub final_observation: Option<Observation>,
}

impl StepReport {
    /// The step's rewards and collisions in observation order, for the policy to learn from.
    pub fn feedback(&self) -> StepFeedback {
        StepFeedback {
            final_observation: self.final_observation.clone(),
            ..feedback(&self.scored, self.done)
        }
    }
}

/// Wall time spent in each stage of the pipeline, summed over every call of a runner
/// given it by [`EpisodeRunner::with_stage_times`] (for benchmarks). A runner without
/// one reads no clock.
#[derive(Clone, Debug, Default)]
pub struct StageTimes {
    /// `begin`: SUMO (re)started on the episode's demand, the t = 0 departures, their
    /// first association.
    pub begin: Duration,
    /// `next_observation` and the final observation: observe and the shield's masks.
    pub observe: Duration,
    /// `decide`: the meta-controller, the policy and its decision records.
    pub decide: Duration,
    /// The shield's substitutions.
    pub shield: Duration,
    /// The transport actions sent to SUMO.
    pub actuate: Duration,
    /// The SUMO steps of a decision interval, its events and the UAVs' states.
    pub advance: Duration,
    /// The radio engine: association, SINR, rates, handovers, the HAPS.
    pub associate: Duration,
    /// The rewards.
    pub score: Duration,
    /// The step's rows to the trace sink, made durable.
    pub record: Duration,
    /// Termination and `finish` (the episode's row).
    pub terminate: Duration,
}

/// A stage's field of [`StageTimes`].
type StageField = fn(&mut StageTimes) -> &mut Duration;

/// Runs one episode and writes its rows; returns the episode summary.
pub struct EpisodeRunner<'a> {
    scenario: &'a Scenario,
    traffic: &'a Traffic,
    sim: &'a mut dyn TrafficSim,
    radio: &'a mut RadioEngine,
    traces: &'a mut dyn TraceSink,
    times: Option<&'a mut StageTimes>,
}

impl<'a> EpisodeRunner<'a> {
    /// Borrows everything one episode needs.
    pub fn new(
        scenario: &'a Scenario,
        traffic: &'a Traffic,
        sim: &'a mut dyn TrafficSim,
        radio: &'a mut RadioEngine,
        traces: &'a mut dyn TraceSink,
    ) -> Self {
        Self {
            scenario,
            traffic,
            sim,
            radio,
            traces,
            times: None,
        }
    }

    /// Adds the wall time of each stage this runner plays to `times`.
    pub fn with_stage_times(mut self, times: &'a mut StageTimes) -> Self {
        self.times = Some(times);
        self
    }

    /// Now, when stages are timed.
    fn lap_start(&self) -> Option<Instant> {
        self.times.as_ref().map(|_| Instant::now())
    }

    /// Adds the time since `lap` to `stage` and starts the next lap there (when timed).
    fn lap(&mut self, lap: &mut Option<Instant>, stage: StageField) {
        if let (Some(times), Some(since)) = (self.times.as_deref_mut(), lap.as_mut()) {
            let now = Instant::now();
            *stage(times) += now - *since;
            *since = now;
        }
    }

    /// Plays episode `episode` with seed `seed`.
    pub fn run(
        &mut self,
        policy: &mut dyn Policy,
        episode: u64,
        seed: u64,
    ) -> anyhow::Result<EpisodeRow> {
        let mut ep = self.begin(policy, episode, seed)?;
        while let Some(observation) = self.next_observation(&mut ep)? {
            let decision = self.decide(policy, &observation, &mut ep)?;
            let report = self.play(&*policy, &observation, decision, &mut ep)?;
            policy.feedback(&observation, &report.feedback())?;
        }
        self.finish(ep)
    }

    /// Starts SUMO (on the episode's demand) and the radio for the episode, lets the
    /// t = 0 departures in and associates them, so the first observation carries radio
    /// state.
    pub fn begin(
        &mut self,
        policy: &mut dyn Policy,
        index: u64,
        seed: u64,
    ) -> anyhow::Result<Episode> {
        let mut lap = self.lap_start();
        let started = Instant::now();
        let scenario = self.scenario;
        let (args, desired_mps) = self.traffic.episode_args(scenario, seed)?;
        self.sim
            .start(&args)
            .map_err(|err| sumo_context(err, scenario))?;
        let reset_s = started.elapsed().as_secs_f64();
        self.radio.reset(seed);
        policy.begin_episode(index, seed);
        let mut swarm = Swarm::with_desired_speeds(desired_mps);
        let mut events = StepEvents::default();
        // One SUMO step inserts the vehicles departing at t = 0.
        let sim_time = self.advance_traffic(&mut swarm, &mut events, &*policy, 1)?;
        if swarm.is_empty() {
            bail!(
                "no vehicle of type '{}' entered the network at the start of the episode",
                scenario.sumo.uav_type
            );
        }
        let initial = self.radio.step(
            &radio_inputs(scenario, &swarm, &HashMap::new()),
            &HapsCommand::Idle,
        );
        swarm.attach_radio(initial.uavs);
        let ep = Episode {
            index,
            step: 0,
            ended: false,
            started,
            swarm,
            events,
            haps: initial.haps,
            sim_time,
            stats: EpisodeStats::new(index, seed, policy.name(), scenario.shield.mode, reset_s),
            shield: shield::Shield::default(),
            extent_m: self.sim.net_boundary()?,
        };
        self.lap(&mut lap, |t| &mut t.begin);
        Ok(ep)
    }

    /// The observation the next step decides on; `None` once the episode is over (it
    /// ended, ran its `episode.steps`, or no UAV is left flying).
    pub fn next_observation(&mut self, ep: &mut Episode) -> anyhow::Result<Option<Observation>> {
        if ep.ended || ep.step >= self.scenario.episode.steps {
            return Ok(None);
        }
        let mut lap = self.lap_start();
        let mut observation = self.observe(ep, ep.step)?;
        match observation.as_mut() {
            // The shield's masks, for the policy to decide within.
            Some(observation) => self.shield_masks(ep, observation)?,
            None => {
                ep.stats.end(EndReason::NoUavs);
                ep.ended = true;
            }
        }
        self.lap(&mut lap, |t| &mut t.observe);
        Ok(observation)
    }

    /// Plays the decided step: shield → actuate → advance → associate → score → record
    /// → terminate. `policy` says which UAVs that enter during the step skylane commands.
    pub fn play(
        &mut self,
        policy: &dyn Policy,
        observation: &Observation,
        mut decision: Decision,
        ep: &mut Episode,
    ) -> anyhow::Result<StepReport> {
        let mut lap = self.lap_start();
        self.shield(ep, observation, &mut decision)?;
        self.lap(&mut lap, |t| &mut t.shield);
        let invalid = self.actuate(observation, &decision, ep)?;
        self.lap(&mut lap, |t| &mut t.actuate);
        self.advance(ep, policy, self.scenario.substeps())?;
        self.lap(&mut lap, |t| &mut t.advance);
        self.associate(ep, observation, &decision)?;
        self.lap(&mut lap, |t| &mut t.associate);
        let scored = self.score(observation, &invalid, ep)?;
        self.lap(&mut lap, |t| &mut t.score);
        self.record(observation, &decision, &scored, ep)?;
        self.lap(&mut lap, |t| &mut t.record);
        let end = self.terminate(ep);
        ep.step += 1;
        let done = end.is_some() || ep.step == self.scenario.episode.steps;
        if let Some(reason) = end {
            ep.stats.end(reason);
            ep.ended = true;
        }
        self.lap(&mut lap, |t| &mut t.terminate);
        let final_observation = if done {
            self.final_observation(ep)?
        } else {
            None
        };
        self.lap(&mut lap, |t| &mut t.observe);
        Ok(StepReport {
            scored,
            end,
            done,
            final_observation,
        })
    }

    /// Writes the episode's row to `episodes.csv` and returns it.
    pub fn finish(&mut self, ep: Episode) -> anyhow::Result<EpisodeRow> {
        let mut lap = self.lap_start();
        let row = ep
            .stats
            .finish(&ep.swarm, ep.started.elapsed().as_secs_f64());
        self.traces.episode(&row)?;
        self.lap(&mut lap, |t| &mut t.terminate);
        Ok(row)
    }

    /// The state the episode ends in, as the policy would have seen it next. Reading it
    /// changes nothing in SUMO, the radio or the traces.
    fn final_observation(&mut self, ep: &mut Episode) -> anyhow::Result<Option<Observation>> {
        let mut observation = self.observe(ep, ep.step)?;
        if let Some(observation) = observation.as_mut() {
            self.shield_masks(ep, observation)?;
        }
        Ok(observation)
    }

    /// What every flying UAV and the HAPS look like now; `None` when no UAV flies.
    fn observe(&mut self, ep: &mut Episode, step: u32) -> anyhow::Result<Option<Observation>> {
        let flying = ep.swarm.flying();
        if flying.is_empty() {
            return Ok(None);
        }
        let mut uavs = Vec::with_capacity(flying.len());
        for key in flying {
            uavs.push(self.observe_uav(&ep.swarm, key)?);
        }
        ep.swarm.remember_altitudes(&uavs);
        let scenario = self.scenario;
        let [v_min, v_max] = scenario.motion.speed_range_mps;
        Ok(Some(Observation {
            episode: ep.index,
            step,
            sim_time: ep.sim_time,
            decision_interval_s: scenario.sumo.decision_interval_s,
            speed_levels: scenario.motion.target_speeds_mps.clone(),
            speed_range: (v_min, v_max),
            uavs,
            haps: HapsObservation {
                load_mbps: ep.haps.load_mbps,
                capacity_mbps: ep.haps.capacity_mbps,
                saturated: ep.haps.saturated,
                attached: ep.haps.attached.clone(),
            },
            extent_m: ep.extent_m,
        }))
    }

    /// One UAV as its policy sees it; its lane count is that of its current edge in SUMO.
    fn observe_uav(&mut self, swarm: &Swarm, key: UavKey) -> anyhow::Result<UavObservation> {
        let uav = swarm.get(key);
        let state = uav.state.as_ref().context("a flying UAV without state")?;
        let leader_speed = state
            .leader
            .as_ref()
            .and_then(|leader| swarm.key_of(&leader.id))
            .and_then(|leader| swarm.get(leader).state.as_ref())
            .map(|leader| leader.speed);
        let z = self.scenario.altitude(state.lane_index);
        let dt = self.scenario.sumo.decision_interval_s.max(1e-9);
        Ok(UavObservation {
            key,
            id: uav.id.clone(),
            x: state.x,
            y: state.y,
            z,
            speed: state.speed,
            vertical_speed_mps: uav.observed_z.map_or(0.0, |prev| (z - prev) / dt),
            heading_deg: state.angle_deg,
            lane_index: state.lane_index,
            lane_count: self.sim.lane_count(&state.lane_id)?,
            leader_gap_m: state.leader.as_ref().map(|leader| leader.gap_m),
            leader_speed,
            target_speed: self.scenario.motion.target_speeds_mps[uav.level],
            radio: uav
                .radio
                .as_ref()
                .map_or_else(RadioObservation::default, radio_observation),
            // Everything until the shield's mask stage says otherwise.
            allowed: Default::default(),
        })
    }

    /// The meta-controller on its slower cadence, then one joint action per UAV; LLM
    /// decision records go to `decisions.csv` as they come.
    pub fn decide(
        &mut self,
        policy: &mut dyn Policy,
        observation: &Observation,
        ep: &mut Episode,
    ) -> anyhow::Result<Decision> {
        let mut lap = self.lap_start();
        let command = if observation
            .step
            .is_multiple_of(self.scenario.agents.meta_every_steps)
        {
            policy.meta_decide(observation)?
        } else {
            HapsCommand::Idle
        };
        let actions = policy.decide(observation)?;
        let records = policy
            .decision_log()
            .map(|log| log.take_decisions())
            .unwrap_or_default();
        for record in records {
            self.traces.decision(ep.index, observation.step, &record)?;
            ep.stats
                .add_llm_decision(record.latency_ms, record.fell_back);
        }
        if actions.len() != observation.uavs.len() {
            bail!(
                "policy '{}' returned {} actions for {} UAVs",
                policy.name(),
                actions.len(),
                observation.uavs.len()
            );
        }
        self.lap(&mut lap, |t| &mut t.decide);
        Ok(Decision { command, actions })
    }

    /// Sends each commanded UAV's transport action to SUMO; returns, per UAV, whether the
    /// action could not take effect. UAVs left to SUMO (all of them for the SUMO
    /// reference) get nothing.
    fn actuate(
        &mut self,
        observation: &Observation,
        decision: &Decision,
        ep: &mut Episode,
    ) -> anyhow::Result<Vec<bool>> {
        observation
            .uavs
            .iter()
            .zip(&decision.actions)
            .map(|(seen, action)| self.apply(seen, action.transport, &mut ep.swarm))
            .collect()
    }

    /// Applies one transport action; returns whether it was invalid (could not act).
    fn apply(
        &mut self,
        seen: &UavObservation,
        action: TransportAction,
        swarm: &mut Swarm,
    ) -> anyhow::Result<bool> {
        let levels = &self.scenario.motion.target_speeds_mps;
        let uav = swarm.get_mut(seen.key);
        if !uav.controlled {
            return Ok(false);
        }
        match action {
            TransportAction::Idle => Ok(false),
            TransportAction::Faster | TransportAction::Slower => {
                let next = if action == TransportAction::Faster {
                    (uav.level + 1).min(levels.len() - 1)
                } else if std::mem::take(&mut uav.brake) {
                    0
                } else {
                    uav.level.saturating_sub(1)
                };
                let moved = next != uav.level;
                uav.level = next;
                self.sim.set_speed(&uav.id, levels[next])?;
                Ok(!moved)
            }
            TransportAction::LaneLeft | TransportAction::LaneRight => {
                // SUMO numbers lanes from the right: left is the next index up.
                let up = if action == TransportAction::LaneLeft {
                    1
                } else {
                    -1
                };
                let target = seen.lane_index + up;
                if !(0..seen.lane_count).contains(&target) {
                    return Ok(true);
                }
                let interval = self.scenario.sumo.decision_interval_s;
                self.sim.change_lane(&uav.id, target, interval)?;
                uav.lane_change_requests += 1;
                Ok(false)
            }
        }
    }

    /// Advances the episode's traffic by one decision interval.
    fn advance(
        &mut self,
        ep: &mut Episode,
        policy: &dyn Policy,
        substeps: u32,
    ) -> anyhow::Result<()> {
        ep.sim_time = self.advance_traffic(&mut ep.swarm, &mut ep.events, policy, substeps)?;
        Ok(())
    }

    /// Runs `substeps` SUMO steps, takes in the departures, arrivals and collisions they
    /// brought, and reads the state of every UAV still in the network; returns SUMO's time.
    fn advance_traffic(
        &mut self,
        swarm: &mut Swarm,
        events: &mut StepEvents,
        policy: &dyn Policy,
        substeps: u32,
    ) -> anyhow::Result<f64> {
        swarm.begin_step();
        events.clear();
        for _ in 0..substeps {
            self.sim
                .step(events)
                .map_err(|err| sumo_context(err, self.scenario))?;
        }
        self.sim.refresh_vehicles(events)?;
        for id in &events.departed {
            self.admit(id, swarm, policy)?;
        }
        for id in &events.arrived {
            swarm.arrived(id);
        }
        for collision in &events.collisions {
            for (id, in_network) in swarm.collided(collision) {
                if in_network && self.scenario.sumo.collision_action == CollisionAction::Warn {
                    self.sim.remove(&id)?;
                }
            }
        }
        let sim_time = self.sim.time()?;
        let ids: Vec<String> = swarm.ids_in_network().map(str::to_string).collect();
        let mut states = Vec::with_capacity(ids.len());
        self.sim
            .read_states(&ids, self.scenario.sumo.leader_lookahead_m, &mut states)?;
        swarm.attach_states(states);
        Ok(sim_time)
    }

    /// Takes a departed vehicle under control if it is a UAV the policy commands: safety
    /// checks off, physics on, so commanded speeds respect accel/decel but nothing stops
    /// a UAV from running into another; its target speed starts at the level nearest its
    /// speed.
    fn admit(&mut self, id: &str, swarm: &mut Swarm, policy: &dyn Policy) -> anyhow::Result<()> {
        let scenario = self.scenario;
        if self.sim.vehicle_type(id)? != scenario.sumo.uav_type {
            return Ok(());
        }
        let controls = policy.controls_uav(id);
        let lookahead = scenario.sumo.leader_lookahead_m;
        self.sim.track(id, lookahead)?;
        let levels = &scenario.motion.target_speeds_mps;
        let mut level = levels.len() - 1;
        if controls {
            if let Some(desired) = swarm.desired_speed(id) {
                self.sim.set_max_speed(id, desired)?;
            }
            self.sim.set_speed_mode(id, SpeedMode::PHYSICS_ONLY)?;
            self.sim
                .set_lane_change_mode(id, LaneChangeMode::CONTROLLER_ONLY)?;
            let mut probe = Vec::with_capacity(1);
            self.sim
                .read_states(&[id.to_string()], lookahead, &mut probe)?;
            level = nearest_level(levels, probe[0].speed);
            self.sim.set_speed(id, levels[level])?;
        }
        swarm.admit(id, level, controls);
        Ok(())
    }

    /// Associates every flying UAV under its telecom action and the HAPS command.
    fn associate(
        &mut self,
        ep: &mut Episode,
        observation: &Observation,
        decision: &Decision,
    ) -> anyhow::Result<()> {
        let telecom: HashMap<UavKey, channel::TelecomAction> = observation
            .uavs
            .iter()
            .zip(&decision.actions)
            .map(|(uav, action)| (uav.key, action.telecom))
            .collect();
        let inputs = radio_inputs(self.scenario, &ep.swarm, &telecom);
        let radio = self.radio.step(&inputs, &decision.command);
        ep.haps = radio.haps;
        ep.swarm.attach_radio(radio.uavs);
        Ok(())
    }

    /// The seed paper's rewards for every UAV that decided (eqs. 14-15) and for the HAPS
    /// (eq. 13).
    fn score(
        &self,
        observation: &Observation,
        invalid: &[bool],
        ep: &mut Episode,
    ) -> anyhow::Result<ScoredStep> {
        let mut uavs = Vec::with_capacity(observation.uavs.len());
        for (n, seen) in observation.uavs.iter().enumerate() {
            let verdict = ep.shield.verdict(n).copied().context("no shield verdict")?;
            uavs.push(self.score_uav(seen, invalid[n], verdict, ep)?);
        }
        let haps = &ep.haps;
        let r_meta = channel::meta_reward(
            &self.scenario.channel.rewards,
            haps.sum_wr_mbps,
            haps.capacity_mbps,
            haps.saturated,
            haps.enforced_handovers,
        );
        Ok(ScoredStep { uavs, r_meta })
    }

    /// One UAV's rewards. A UAV that collided keeps its state from before the step, so
    /// every UAV that decided gets an outcome, in observation order.
    fn score_uav(
        &self,
        seen: &UavObservation,
        invalid: bool,
        verdict: shield::Verdict,
        ep: &mut Episode,
    ) -> anyhow::Result<ScoredUav> {
        let rewards = &self.scenario.channel.rewards;
        let [v_min, v_max] = self.scenario.motion.speed_range_mps;
        let key = seen.key;
        let collided = ep.swarm.collided_this_step(&seen.id);
        let capacity = ep.haps.capacity_mbps;
        let uav = ep.swarm.get_mut(key);
        uav.steps += 1;
        let flying = uav.state.is_some();
        let state = uav
            .state
            .as_ref()
            .or(uav.previous_state.as_ref())
            .cloned()
            .context("a UAV that decided has no state")?;
        let radio = if flying { uav.radio.clone() } else { None };
        let lane_change_ratio = f64::from(uav.lane_change_requests) / f64::from(uav.steps);
        let r_tran = channel::transport_reward(
            rewards,
            state.speed,
            v_min,
            v_max,
            collided,
            lane_change_ratio,
        );
        let r_tele = radio.as_ref().map_or(0.0, |r| {
            channel::telecom_reward(rewards, r.wr_mbps, capacity, r.xi)
        });
        let handover = radio
            .as_ref()
            .map_or(channel::HandoverKind::None, |r| r.handover);
        Ok(ScoredUav {
            key,
            radio,
            collided,
            arrived: !flying && !collided,
            tally: UavTally {
                speed: state.speed,
                r_tran,
                r_tele,
                invalid,
                handover,
                shield_override: verdict.action.changed(),
                shield_unavoidable: verdict.unavoidable,
            },
            state,
            verdict,
        })
    }

    /// Writes the step's rows (one per UAV that decided, one for the HAPS) and flushes
    /// them, so a killed run leaves only whole steps.
    fn record(
        &mut self,
        observation: &Observation,
        decision: &Decision,
        outcome: &ScoredStep,
        ep: &mut Episode,
    ) -> anyhow::Result<()> {
        let step = observation.step;
        for (uav, action) in outcome.uavs.iter().zip(&decision.actions) {
            self.traces.step(&self.step_row(ep, step, uav, action))?;
        }
        let haps = &ep.haps;
        self.traces.haps(&HapsRow {
            episode: ep.index,
            step,
            sim_time: ep.sim_time,
            load_mbps: haps.load_mbps,
            capacity_mbps: haps.capacity_mbps,
            saturated: haps.saturated,
            attached: haps.attached.len(),
            meta_action: Cow::Borrowed(&haps.command),
            enforced_handovers: haps.enforced_handovers,
            r_meta: outcome.r_meta,
        })?;
        self.traces.end_step()?;
        let tallies: Vec<UavTally> = outcome.uavs.iter().map(|uav| uav.tally).collect();
        ep.stats.add_step(step, &tallies, outcome.r_meta);
        Ok(())
    }

    fn step_row<'r>(
        &self,
        ep: &'r Episode,
        step: u32,
        uav: &'r ScoredUav,
        action: &'r JointAction,
    ) -> StepRow<'r> {
        let state = &uav.state;
        let radio = uav.radio.as_ref();
        StepRow {
            episode: ep.index,
            step,
            sim_time: ep.sim_time,
            uav: Cow::Borrowed(&ep.swarm.get(uav.key).id),
            x: state.x,
            y: state.y,
            z: self.scenario.altitude(state.lane_index),
            lane: state.lane_index,
            speed: state.speed,
            target_speed: self.scenario.motion.target_speeds_mps[ep.swarm.get(uav.key).level],
            action: action.transport,
            telecom: action.telecom,
            invalid: uav.tally.invalid,
            collided: uav.collided,
            serving: radio.and_then(|r| r.serving),
            serving_kind: radio.and_then(|r| r.serving_kind),
            sinr_db: radio.map_or(f64::NAN, |r| r.sinr_db),
            rate_mbps: radio.map_or(0.0, |r| r.rate_mbps),
            wr_mbps: radio.map_or(0.0, |r| r.wr_mbps),
            handover: uav.tally.handover,
            r_tran: uav.tally.r_tran,
            r_tele: uav.tally.r_tele,
            shield_mask: uav.verdict.mask,
            shield_chosen: uav.verdict.chosen,
            shield_override: uav.verdict.action,
            shield_unavoidable: uav.verdict.unavoidable,
        }
    }

    /// Whether the step ended the episode, under the scenario's `end_on_collision`.
    fn terminate(&self, ep: &mut Episode) -> Option<EndReason> {
        ep.swarm.count_step_collisions();
        let flying = ep
            .swarm
            .all()
            .iter()
            .filter(|uav| uav.state.is_some())
            .count();
        match self.scenario.episode.end_on_collision {
            EndOnCollision::Any if ep.swarm.any_collided_this_step() => Some(EndReason::Collision),
            EndOnCollision::All if flying == 0 && ep.swarm.collided_total() > 0 => {
                Some(EndReason::AllCollided)
            }
            _ if flying == 0 => Some(EndReason::NoUavs),
            _ => None,
        }
    }
}

/// The step's rewards and collisions in observation order, for the policy to learn from.
fn feedback(outcome: &ScoredStep, done: bool) -> StepFeedback {
    StepFeedback {
        uavs: outcome
            .uavs
            .iter()
            .map(|uav| UavOutcome {
                key: uav.key,
                transport_reward: uav.tally.r_tran,
                telecom_reward: uav.tally.r_tele,
                collided: uav.collided,
            })
            .collect(),
        meta_reward: outcome.r_meta,
        done,
        final_observation: None,
    }
}

/// The radio engine's input: every UAV with a state, at its lane's altitude, with the
/// telecom action it chose (the default for a UAV that did not decide).
fn radio_inputs(
    scenario: &Scenario,
    swarm: &Swarm,
    telecom: &HashMap<UavKey, channel::TelecomAction>,
) -> Vec<UavRadioInput> {
    swarm
        .all()
        .iter()
        .filter_map(|uav| {
            let state = uav.state.as_ref()?;
            Some(UavRadioInput {
                key: uav.key,
                position: Point3::new(state.x, state.y, scenario.altitude(state.lane_index)),
                telecom: telecom.get(&uav.key).copied().unwrap_or_default(),
            })
        })
        .collect()
}

fn radio_observation(r: &UavRadio) -> RadioObservation {
    RadioObservation {
        serving: r.serving,
        serving_kind: r.serving_kind,
        wr_mbps: r.wr_mbps,
        rate_mbps: r.rate_mbps,
        n_r: r.n_r,
        n_h: r.n_h,
        offloaded: r.offloaded,
        xi: r.xi,
    }
}

fn nearest_level(levels: &[f64], speed: f64) -> usize {
    levels
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - speed).abs().total_cmp(&(b.1 - speed).abs()))
        .map_or(0, |(i, _)| i)
}
