//! The co-simulation loop: SUMO stepped the TraCI way, a policy deciding every
//! decision interval, the radio engine associating every UAV, rewards and traces.

use std::collections::{HashMap, HashSet};
use std::time::Instant;

use agents::{
    HapsCommand, HapsObservation, JointAction, Observation, Policy, RadioObservation, StepFeedback,
    TransportAction, UavKey, UavObservation, UavOutcome, percentile,
};
use anyhow::{Context, bail};
use bridge::{LaneChangeMode, SimError, SpeedMode, StepEvents, TrafficSim, VehicleState};
use channel::{RadioEngine, RadioStep, UavRadio, UavRadioInput};
use nalgebra::Point3;

use crate::scenario::{CollisionAction, EndOnCollision, Scenario};
use crate::trace::{EpisodeRow, HapsRow, StepRow, Traces};

/// Per-UAV bookkeeping for one episode.
struct Tracked {
    key: UavKey,
    id: String,
    level: usize,
    lane_changes: u32,
    steps: u32,
    in_network: bool,
    last: Option<VehicleState>,
    radio: Option<UavRadio>,
    /// Altitude in the previous decision step's observation, if the UAV was in it.
    observed_z: Option<f64>,
}

/// The UAVs of one episode and the collisions seen so far.
#[derive(Default)]
struct Swarm {
    /// Every UAV that entered, in order of entry (its index is its key).
    tracked: Vec<Tracked>,
    /// Index into `tracked` by SUMO id.
    slot_of: HashMap<String, usize>,
    /// Collider-victim pairs already counted (SUMO repeats events under `warn`).
    seen_collisions: HashSet<(String, String)>,
    /// UAVs that collided during the current step.
    collided_now: HashSet<String>,
    /// Collision events in the episode.
    collisions: usize,
}

/// Runs one episode and writes its rows; returns the episode summary.
pub struct EpisodeRunner<'a> {
    scenario: &'a Scenario,
    sim: &'a mut dyn TrafficSim,
    radio: &'a mut RadioEngine,
    traces: &'a mut Traces,
}

fn nearest_level(levels: &[f64], speed: f64) -> usize {
    levels
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - speed).abs().total_cmp(&(b.1 - speed).abs()))
        .map_or(0, |(i, _)| i)
}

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

impl<'a> EpisodeRunner<'a> {
    /// Borrows everything one episode needs.
    pub fn new(
        scenario: &'a Scenario,
        sim: &'a mut dyn TrafficSim,
        radio: &'a mut RadioEngine,
        traces: &'a mut Traces,
    ) -> Self {
        Self {
            scenario,
            sim,
            radio,
            traces,
        }
    }

    /// Plays episode `episode` with seed `seed`.
    pub fn run(
        &mut self,
        policy: &mut dyn Policy,
        episode: u64,
        seed: u64,
    ) -> anyhow::Result<EpisodeRow> {
        let started = Instant::now();
        let scenario = self.scenario;
        let controls = policy.controls_motion();
        let levels = &scenario.motion.target_speeds_mps;
        let [v_min, v_max] = scenario.motion.speed_range_mps;
        let lookahead = scenario.sumo.leader_lookahead_m;
        let interval = scenario.sumo.decision_interval_s;
        let rewards = scenario.channel.rewards.clone();

        self.sim
            .start(&scenario.sumo_args(seed))
            .map_err(|err| sumo_context(err, scenario))?;
        let reset_s = started.elapsed().as_secs_f64();
        self.radio.reset(seed);
        policy.begin_episode(episode, seed);

        let mut swarm = Swarm::default();
        let mut events = StepEvents::default();
        let mut collided_total = 0usize;
        let mut states: Vec<VehicleState> = Vec::new();
        let mut ids: Vec<String> = Vec::new();

        // One SUMO step inserts the vehicles departing at t=0.
        self.advance(1, &mut events)?;
        self.handle_events(&events, controls, levels, lookahead, &mut swarm)?;
        if swarm.tracked.is_empty() {
            bail!(
                "no vehicle of type '{}' entered the network at the start of the episode",
                scenario.sumo.uav_type
            );
        }

        let mut row = EpisodeRow {
            episode,
            seed,
            policy: policy.name().to_string(),
            uavs: 0,
            steps: 0,
            end_reason: "step_limit",
            total_reward: 0.0,
            transport_reward: 0.0,
            telecom_reward: 0.0,
            meta_return: 0.0,
            mean_speed: 0.0,
            collisions: 0,
            collided_uavs: 0,
            collision_rate: 0.0,
            lane_changes: 0,
            invalid_actions: 0,
            horizontal_handovers: 0,
            vertical_handovers: 0,
            llm_decisions: 0,
            llm_fallbacks: 0,
            llm_p50_ms: None,
            llm_p95_ms: None,
            reset_s,
            wall_s: 0.0,
        };
        let mut speed_sum = 0.0;
        let mut speed_count = 0usize;
        let mut llm_latencies: Vec<f64> = Vec::new();

        let mut sim_time = self.sim.time()?;
        // Initial association so the first observation carries radio state.
        self.read(&swarm.tracked, lookahead, &mut ids, &mut states)?;
        self.attach_states(&mut swarm.tracked, &swarm.slot_of, &states);
        let initial = self.associate(&swarm.tracked, &[], &HapsCommand::Idle);
        let mut haps = initial.haps.clone();
        store_radio(&mut swarm.tracked, initial);

        for step in 0..scenario.episode.steps {
            let alive: Vec<usize> = (0..swarm.tracked.len())
                .filter(|&i| swarm.tracked[i].last.is_some())
                .collect();
            if alive.is_empty() {
                row.end_reason = "no_uavs";
                break;
            }
            let observation = self.observe(
                episode,
                step,
                sim_time,
                &swarm.tracked,
                &alive,
                &swarm.slot_of,
                &haps,
            )?;
            let command = if step % scenario.agents.meta_every_steps == 0 {
                policy.meta_decide(&observation)?
            } else {
                HapsCommand::Idle
            };
            remember_altitudes(&mut swarm.tracked, &alive, &observation);
            let actions = policy.decide(&observation)?;
            let records = policy
                .decision_log()
                .map(|log| log.take_decisions())
                .unwrap_or_default();
            for record in records {
                self.traces.decision(episode, step, &record)?;
                llm_latencies.push(record.latency_ms);
                row.llm_decisions += 1;
                row.llm_fallbacks += usize::from(record.fell_back);
            }
            if actions.len() != alive.len() {
                bail!(
                    "policy '{}' returned {} actions for {} UAVs",
                    policy.name(),
                    actions.len(),
                    alive.len()
                );
            }
            let mut invalid = vec![false; alive.len()];
            if controls {
                for (n, (&slot, action)) in alive.iter().zip(&actions).enumerate() {
                    invalid[n] = self.apply(&mut swarm.tracked[slot], action, levels, interval)?;
                }
            }

            swarm.collided_now.clear();
            self.advance(scenario.substeps(), &mut events)?;
            self.handle_events(&events, controls, levels, lookahead, &mut swarm)?;
            sim_time = self.sim.time()?;

            // Post-step state of the UAVs still flying.
            self.read(&swarm.tracked, lookahead, &mut ids, &mut states)?;
            let before: Vec<Option<VehicleState>> = alive
                .iter()
                .map(|&slot| swarm.tracked[slot].last.clone())
                .collect();
            self.attach_states(&mut swarm.tracked, &swarm.slot_of, &states);
            let telecom: Vec<(UavKey, channel::TelecomAction)> = alive
                .iter()
                .zip(&actions)
                .map(|(&slot, action)| (swarm.tracked[slot].key, action.telecom))
                .collect();
            let radio = self.associate(&swarm.tracked, &telecom, &command);
            haps = radio.haps.clone();
            store_radio(&mut swarm.tracked, radio);

            let mut feedback = StepFeedback::default();
            let (mut tran_sum, mut tele_sum) = (0.0, 0.0);
            for (n, &slot) in alive.iter().enumerate() {
                let uav = &mut swarm.tracked[slot];
                uav.steps += 1;
                let collided = swarm.collided_now.contains(&uav.id);
                // Every UAV that decided had a state, so feedback stays aligned with the
                // observation; a collided UAV keeps its last state.
                let state = uav
                    .last
                    .as_ref()
                    .or(before[n].as_ref())
                    .cloned()
                    .context("a UAV that decided has no state")?;
                let flying = uav.last.is_some();
                let radio = if flying { uav.radio.clone() } else { None };
                let lane_change_ratio = f64::from(uav.lane_changes) / f64::from(uav.steps);
                let r_tran = channel::transport_reward(
                    &rewards,
                    state.speed,
                    v_min,
                    v_max,
                    collided,
                    lane_change_ratio,
                );
                let r_tele = radio.as_ref().map_or(0.0, |r| {
                    channel::telecom_reward(&rewards, r.wr_mbps, haps.capacity_mbps, r.xi)
                });
                tran_sum += r_tran;
                tele_sum += r_tele;
                speed_sum += state.speed;
                speed_count += 1;
                row.invalid_actions += u32::from(invalid[n]);
                if let Some(r) = &radio {
                    match r.handover {
                        channel::HandoverKind::Horizontal => row.horizontal_handovers += 1,
                        channel::HandoverKind::Vertical => row.vertical_handovers += 1,
                        channel::HandoverKind::None => {}
                    }
                }
                let kind = radio
                    .as_ref()
                    .and_then(|r| r.serving_kind)
                    .map(|k| k.to_string())
                    .unwrap_or_default();
                let handover = radio
                    .as_ref()
                    .map_or("none".to_string(), |r| r.handover.to_string());
                let telecom_name = actions[n].telecom.to_string();
                self.traces.step(&StepRow {
                    episode,
                    step,
                    sim_time,
                    uav: &uav.id,
                    x: state.x,
                    y: state.y,
                    z: scenario.altitude(state.lane_index),
                    lane: state.lane_index,
                    speed: state.speed,
                    target_speed: levels[uav.level],
                    action: actions[n].transport.as_str(),
                    telecom: &telecom_name,
                    invalid: invalid[n],
                    collided,
                    serving: radio.as_ref().and_then(|r| r.serving),
                    serving_kind: &kind,
                    sinr_db: radio.as_ref().map_or(f64::NAN, |r| r.sinr_db),
                    rate_mbps: radio.as_ref().map_or(0.0, |r| r.rate_mbps),
                    wr_mbps: radio.as_ref().map_or(0.0, |r| r.wr_mbps),
                    handover: &handover,
                    r_tran,
                    r_tele,
                })?;
                feedback.uavs.push(UavOutcome {
                    key: uav.key,
                    transport_reward: r_tran,
                    telecom_reward: r_tele,
                    collided,
                });
            }
            let count = alive.len() as f64;
            row.transport_reward += tran_sum / count;
            row.telecom_reward += tele_sum / count;
            let r_meta = channel::meta_reward(
                &rewards,
                haps.sum_wr_mbps,
                haps.capacity_mbps,
                haps.saturated,
                haps.enforced_handovers,
            );
            row.meta_return += r_meta;
            let command_name = haps.command.to_string();
            self.traces.haps(&HapsRow {
                episode,
                step,
                sim_time,
                load_mbps: haps.load_mbps,
                capacity_mbps: haps.capacity_mbps,
                saturated: haps.saturated,
                attached: haps.attached.len(),
                meta_action: &command_name,
                enforced_handovers: haps.enforced_handovers,
                r_meta,
            })?;
            self.traces.end_step()?;
            row.steps = step + 1;
            collided_total += swarm.collided_now.len();

            let flying = swarm
                .tracked
                .iter()
                .filter(|uav| uav.last.is_some())
                .count();
            let end_reason = match scenario.episode.end_on_collision {
                EndOnCollision::Any if !swarm.collided_now.is_empty() => Some("collision"),
                EndOnCollision::All if flying == 0 && collided_total > 0 => Some("all_collided"),
                _ if flying == 0 => Some("no_uavs"),
                _ => None,
            };
            feedback.meta_reward = r_meta;
            feedback.done = end_reason.is_some() || step + 1 == scenario.episode.steps;
            policy.feedback(&observation, &feedback)?;
            if let Some(reason) = end_reason {
                row.end_reason = reason;
                break;
            }
        }

        row.uavs = swarm.tracked.len();
        row.total_reward = row.transport_reward + row.telecom_reward;
        row.mean_speed = if speed_count > 0 {
            speed_sum / speed_count as f64
        } else {
            0.0
        };
        row.collisions = swarm.collisions;
        row.collided_uavs = collided_total;
        row.collision_rate = collided_total as f64 / swarm.tracked.len().max(1) as f64;
        row.lane_changes = swarm.tracked.iter().map(|uav| uav.lane_changes).sum();
        llm_latencies.sort_by(f64::total_cmp);
        row.llm_p50_ms = percentile(&llm_latencies, 0.50);
        row.llm_p95_ms = percentile(&llm_latencies, 0.95);
        row.wall_s = started.elapsed().as_secs_f64();
        self.traces.episode(&row)?;
        Ok(row)
    }

    fn advance(&mut self, substeps: u32, events: &mut StepEvents) -> anyhow::Result<()> {
        events.clear();
        for _ in 0..substeps {
            self.sim
                .step(events)
                .map_err(|err| sumo_context(err, self.scenario))?;
        }
        self.sim.refresh_vehicles(events)?;
        Ok(())
    }

    fn handle_events(
        &mut self,
        events: &StepEvents,
        controls: bool,
        levels: &[f64],
        lookahead: f64,
        swarm: &mut Swarm,
    ) -> anyhow::Result<()> {
        let Swarm {
            tracked,
            slot_of,
            seen_collisions: seen,
            collided_now,
            collisions,
        } = swarm;
        for id in &events.departed {
            if self.sim.vehicle_type(id)? != self.scenario.sumo.uav_type {
                continue;
            }
            self.sim.track(id, lookahead)?;
            let slot = tracked.len();
            let mut level = levels.len() - 1;
            if controls {
                // Safety checks off, physics on: commanded speeds respect accel/decel,
                // but nothing stops a UAV from running into another.
                self.sim.set_speed_mode(id, SpeedMode::PHYSICS_ONLY)?;
                self.sim
                    .set_lane_change_mode(id, LaneChangeMode::CONTROLLER_ONLY)?;
                let mut probe = Vec::with_capacity(1);
                self.sim
                    .read_states(std::slice::from_ref(id), lookahead, &mut probe)?;
                level = nearest_level(levels, probe[0].speed);
                self.sim.set_speed(id, levels[level])?;
            }
            tracked.push(Tracked {
                key: UavKey(slot as u32),
                id: id.clone(),
                level,
                lane_changes: 0,
                steps: 0,
                in_network: true,
                last: None,
                radio: None,
                observed_z: None,
            });
            slot_of.insert(id.clone(), slot);
        }
        for id in &events.arrived {
            if let Some(&slot) = slot_of.get(id) {
                tracked[slot].in_network = false;
            }
        }
        for collision in &events.collisions {
            // Under `warn` SUMO repeats an event every step; count each pair once.
            if !seen.insert((collision.collider.clone(), collision.victim.clone())) {
                continue;
            }
            *collisions += 1;
            for id in [&collision.collider, &collision.victim] {
                let Some(&slot) = slot_of.get(id) else {
                    continue;
                };
                if !collided_now.insert(id.clone()) {
                    continue;
                }
                if tracked[slot].in_network
                    && self.scenario.sumo.collision_action == CollisionAction::Warn
                {
                    self.sim.remove(id)?;
                }
                tracked[slot].in_network = false;
            }
        }
        Ok(())
    }

    fn read(
        &mut self,
        tracked: &[Tracked],
        lookahead: f64,
        ids: &mut Vec<String>,
        states: &mut Vec<VehicleState>,
    ) -> anyhow::Result<()> {
        ids.clear();
        ids.extend(
            tracked
                .iter()
                .filter(|uav| uav.in_network)
                .map(|uav| uav.id.clone()),
        );
        self.sim.read_states(ids, lookahead, states)?;
        Ok(())
    }

    fn attach_states(
        &self,
        tracked: &mut [Tracked],
        slot_of: &HashMap<String, usize>,
        states: &[VehicleState],
    ) {
        for uav in tracked.iter_mut() {
            uav.last = None;
        }
        for state in states {
            if let Some(&slot) = slot_of.get(&state.id) {
                tracked[slot].last = Some(state.clone());
            }
        }
    }

    fn associate(
        &mut self,
        tracked: &[Tracked],
        telecom: &[(UavKey, channel::TelecomAction)],
        command: &HapsCommand,
    ) -> RadioStep {
        let actions: HashMap<UavKey, channel::TelecomAction> = telecom.iter().copied().collect();
        let inputs: Vec<UavRadioInput> = tracked
            .iter()
            .filter_map(|uav| {
                let state = uav.last.as_ref()?;
                Some(UavRadioInput {
                    key: uav.key,
                    position: Point3::new(
                        state.x,
                        state.y,
                        self.scenario.altitude(state.lane_index),
                    ),
                    telecom: actions.get(&uav.key).copied().unwrap_or_default(),
                })
            })
            .collect();
        self.radio.step(&inputs, command)
    }

    #[allow(clippy::too_many_arguments)]
    fn observe(
        &self,
        episode: u64,
        step: u32,
        sim_time: f64,
        tracked: &[Tracked],
        alive: &[usize],
        slot_of: &HashMap<String, usize>,
        haps: &channel::HapsState,
    ) -> anyhow::Result<Observation> {
        let scenario = self.scenario;
        let levels = &scenario.motion.target_speeds_mps;
        let mut uavs = Vec::with_capacity(alive.len());
        for &slot in alive {
            let uav = &tracked[slot];
            let state = uav.last.as_ref().context("alive UAV without state")?;
            let leader_speed = state
                .leader
                .as_ref()
                .and_then(|leader| slot_of.get(&leader.id))
                .and_then(|&other| tracked[other].last.as_ref())
                .map(|other| other.speed);
            let radio = uav
                .radio
                .as_ref()
                .map_or_else(RadioObservation::default, |r| RadioObservation {
                    serving: r.serving,
                    serving_kind: r.serving_kind,
                    wr_mbps: r.wr_mbps,
                    rate_mbps: r.rate_mbps,
                    n_r: r.n_r,
                    n_h: r.n_h,
                    offloaded: r.offloaded,
                    xi: r.xi,
                });
            let z = scenario.altitude(state.lane_index);
            let dt = scenario.sumo.decision_interval_s.max(1e-9);
            uavs.push(UavObservation {
                key: uav.key,
                id: uav.id.clone(),
                x: state.x,
                y: state.y,
                z,
                speed: state.speed,
                vertical_speed_mps: uav.observed_z.map_or(0.0, |prev| (z - prev) / dt),
                heading_deg: state.angle_deg,
                lane_index: state.lane_index,
                lane_count: scenario.motion.lane_altitudes_m.len() as i32,
                leader_gap_m: state.leader.as_ref().map(|leader| leader.gap_m),
                leader_speed,
                target_speed: levels[uav.level],
                radio,
            });
        }
        Ok(Observation {
            episode,
            step,
            sim_time,
            decision_interval_s: scenario.sumo.decision_interval_s,
            speed_levels: levels.clone(),
            speed_range: (
                scenario.motion.speed_range_mps[0],
                scenario.motion.speed_range_mps[1],
            ),
            uavs,
            haps: HapsObservation {
                load_mbps: haps.load_mbps,
                capacity_mbps: haps.capacity_mbps,
                saturated: haps.saturated,
                attached: haps.attached.clone(),
            },
        })
    }

    /// Applies one transport action; returns whether it was invalid (could not act).
    fn apply(
        &mut self,
        uav: &mut Tracked,
        action: &JointAction,
        levels: &[f64],
        interval: f64,
    ) -> anyhow::Result<bool> {
        let state = uav.last.as_ref().context("acting UAV without state")?;
        let lane_count = self.sim.lane_count(&state.lane_id)?;
        let invalid = match action.transport {
            TransportAction::Idle => false,
            TransportAction::Faster | TransportAction::Slower => {
                let next = if action.transport == TransportAction::Faster {
                    (uav.level + 1).min(levels.len() - 1)
                } else {
                    uav.level.saturating_sub(1)
                };
                let moved = next != uav.level;
                uav.level = next;
                self.sim.set_speed(&uav.id, levels[next])?;
                !moved
            }
            TransportAction::LaneLeft | TransportAction::LaneRight => {
                // SUMO numbers lanes from the right: left is the next index up.
                let target = state.lane_index
                    + if action.transport == TransportAction::LaneLeft {
                        1
                    } else {
                        -1
                    };
                if (0..lane_count).contains(&target) {
                    self.sim.change_lane(&uav.id, target, interval)?;
                    uav.lane_changes += 1;
                    false
                } else {
                    true
                }
            }
        };
        Ok(invalid)
    }
}

/// Keeps each UAV's altitude in `observation` for the next step's vertical speed.
fn remember_altitudes(tracked: &mut [Tracked], alive: &[usize], observation: &Observation) {
    for uav in tracked.iter_mut() {
        uav.observed_z = None;
    }
    for (&slot, seen) in alive.iter().zip(&observation.uavs) {
        tracked[slot].observed_z = Some(seen.z);
    }
}

fn store_radio(tracked: &mut [Tracked], step: RadioStep) {
    let by_key: HashMap<UavKey, UavRadio> = step.uavs.into_iter().map(|r| (r.key, r)).collect();
    for uav in tracked.iter_mut() {
        uav.radio = by_key.get(&uav.key).cloned();
    }
}
