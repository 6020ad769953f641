//! The safety shield (`--shield ttc`): between a policy's decision and SUMO, it keeps every
//! UAV to the transport actions that a short prediction finds safe.
//!
//! # The prediction (pure, [`assess`])
//! For one UAV and each transport action, the predictor plays the next decision interval
//! in SUMO's own sub-steps (Euler, `s += v·dt`, speeds moving toward the commanded
//! target within the vType's `accel`/`decel`, as `SpeedMode::PHYSICS_ONLY` lets SUMO do)
//! against the neighbours that matter in the lane the action leaves the UAV in:
//! - its **leader** there, assumed to brake at its `decel` down to its floor speed (the
//!   lowest target speed for a UAV, 0 for another vehicle): the worst a leader can do;
//! - after a lane change, its new **follower** there, assumed to accelerate at its
//!   `accel` up to its top speed: the worst a follower can do while it has not yet seen
//!   the UAV cut in.
//!
//! The follower in the UAV's own lane is not its concern: that follower's own shield
//! sees the UAV as its leader, and braking is always allowed to it.
//!
//! An action is **unsafe** if at any sub-step (its start included: SUMO changes lanes at
//! once) a bumper-to-bumper gap falls under g (`[shield] min_gap_m`) or the
//! time-to-collision gap / closing speed falls under τ (`[shield] ttc_s`), or if at the
//! end of the interval the pair could not both brake to their floors without the gap
//! falling under g (the braking-distance condition of RSS, Shalev-Shwartz et al. 2017,
//! with one decision interval of response time): the last check makes the safe set
//! invariant, so a UAV never enters a state that braking cannot get it out of.
//!
//! # Mask, substitution, brake
//! SLOWER is the emergency brake and is always allowed. A masked choice is replaced by
//! the closest allowed action in [`SUBSTITUTION_ORDER`]: IDLE (keep lane and speed)
//! first, then SLOWER. When the UAV ends up on SLOWER but one level down is itself
//! unsafe (say it was still accelerating), the shield brakes it to the lowest target
//! speed instead ([`Override::Brake`]); when even that is predicted to collide, the step
//! is recorded as unavoidable (`shield_unavoidable`), never hidden.
//!
//! # Two UAVs, one gap
//! Masks are computed from the observed state, before the policies decide, so two UAVs
//! may both be allowed into the same gap from opposite sides. [`EpisodeRunner::shield`]
//! therefore re-checks the choices one UAV after another in observation order: each
//! accepted lane change puts the UAV into its target lane for the UAVs checked after it.

use agents::{ActionMask, JointAction, Observation, TransportAction};
use anyhow::Context;
use bridge::{TypeLimits, VehicleState};

use super::swarm::{Swarm, UavKey};
use super::{Decision, Episode, EpisodeRunner};
use crate::scenario::ShieldMode;

/// Where a masked choice goes: the first allowed of these (SLOWER always is).
pub const SUBSTITUTION_ORDER: [TransportAction; 2] =
    [TransportAction::Idle, TransportAction::Slower];

/// Thresholds and timing of the prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// τ (s).
    pub ttc_s: f64,
    /// g (m).
    pub min_gap_m: f64,
    /// The decision interval predicted (s).
    pub horizon_s: f64,
    /// SUMO's step length (s).
    pub step_s: f64,
}

/// How a vehicle can move along its lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Largest acceleration (m/s²).
    pub accel: f64,
    /// Largest deceleration, positive (m/s²).
    pub decel: f64,
    /// Length (m).
    pub length_m: f64,
    /// Lowest speed it is assumed to brake to (m/s).
    pub floor_mps: f64,
    /// Highest speed it is assumed to reach (m/s).
    pub top_mps: f64,
}

/// A neighbour of the UAV, in the UAV's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    /// Its front bumper ahead of the UAV's front bumper along the UAV's heading (m);
    /// negative behind.
    pub offset_m: f64,
    /// Its speed (m/s).
    pub speed: f64,
    /// How it can move.
    pub motion: Motion,
}

/// The nearest vehicles ahead and behind in one lane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lane {
    /// The nearest vehicle whose front bumper is level with or ahead of the UAV's.
    pub leader: Option<Neighbour>,
    /// The nearest vehicle behind.
    pub follower: Option<Neighbour>,
}

/// Target speeds the transport actions command (m/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Targets {
    /// IDLE and the lane changes keep the current target.
    pub keep: f64,
    /// FASTER: one level up (the same at the top).
    pub faster: f64,
    /// SLOWER: one level down (the same at the bottom).
    pub slower: f64,
    /// The emergency brake: the lowest level.
    pub brake: f64,
}

/// Everything the predictor knows about one UAV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Situation {
    /// Its speed (m/s).
    pub speed: f64,
    /// How it can move.
    pub motion: Motion,
    /// What each action commands.
    pub targets: Targets,
    /// The lane to its right (SUMO index − 1), `None` where the road has none.
    pub right: Option<Lane>,
    /// Its own lane.
    pub current: Lane,
    /// The lane to its left (index + 1), `None` where the road has none.
    pub left: Option<Lane>,
}

/// The predictor's verdict on one UAV.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Assessment {
    /// The actions predicted safe (SLOWER only when it is).
    pub safe: ActionMask,
    /// Even the emergency brake is predicted to end in a collision (gap < 0).
    pub brake_collides: bool,
}

impl Assessment {
    /// What the policy may choose: the safe actions plus the always-allowed brake.
    pub fn mask(self) -> ActionMask {
        self.safe.with(TransportAction::Slower)
    }
}

/// How one pair of vehicles fares over the interval.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct PairCheck {
    unsafe_: bool,
    collides: bool,
}

impl PairCheck {
    fn or(self, other: PairCheck) -> PairCheck {
        PairCheck {
            unsafe_: self.unsafe_ || other.unsafe_,
            collides: self.collides || other.collides,
        }
    }
}

/// One vehicle's predicted longitudinal state.
#[derive(Clone, Copy, Debug)]
struct Track {
    /// Front-bumper position (m).
    s: f64,
    v: f64,
    target: f64,
    motion: Motion,
}

impl Track {
    /// A neighbour heading for `target`: its worst case, braking or accelerating.
    fn of(neighbour: &Neighbour, target: f64) -> Track {
        Track {
            s: neighbour.offset_m,
            v: neighbour.speed,
            target,
            motion: neighbour.motion,
        }
    }

    /// One SUMO step: speed toward the target within the limits, then Euler position.
    fn step(&mut self, dt: f64) {
        let dv = (self.target - self.v).clamp(-self.motion.decel * dt, self.motion.accel * dt);
        self.v = (self.v + dv).max(0.0);
        self.s += self.v * dt;
    }

    /// Distance to brake from now to the floor speed (m).
    fn braking_distance(&self) -> f64 {
        let floor = self.motion.floor_mps.min(self.v);
        (self.v * self.v - floor * floor) / (2.0 * self.motion.decel.max(1e-9))
    }
}

/// Checks `rear` behind `front` over the interval; see the module docs for the rules.
fn check_pair(mut rear: Track, mut front: Track, params: &Params) -> PairCheck {
    let mut check = PairCheck::default();
    if front.s - front.motion.length_m - rear.s > reach_m(&rear, params) {
        return check;
    }
    let steps = (params.horizon_s / params.step_s).round().max(1.0) as u32;
    for k in 0..=steps {
        if k > 0 {
            rear.step(params.step_s);
            front.step(params.step_s);
        }
        let gap = front.s - front.motion.length_m - rear.s;
        let closing = rear.v - front.v;
        check.collides |= gap < 0.0;
        check.unsafe_ |= gap < params.min_gap_m || (closing > 0.0 && gap < params.ttc_s * closing);
    }
    let end_gap = front.s - front.motion.length_m - rear.s + front.braking_distance()
        - rear.braking_distance();
    check.collides |= end_gap < 0.0;
    check.unsafe_ |= end_gap < params.min_gap_m;
    check
}

/// A gap beyond which no rule can fire within the interval (m): `rear` at its top speed
/// behind a stopped front closes at most that speed over the interval and τ, then needs
/// its braking distance, and g on top. Skipping such pairs keeps the shield cheap.
fn reach_m(rear: &Track, params: &Params) -> f64 {
    let top = rear.motion.top_mps.max(rear.v);
    top * top / (2.0 * rear.motion.decel.max(1e-9))
        + top * (params.horizon_s + params.ttc_s)
        + params.min_gap_m
}

/// The UAV under `target` in a lane: against that lane's leader, and after a lane
/// change against its follower too.
fn check_lane(
    situation: &Situation,
    lane: &Lane,
    changes: bool,
    target: f64,
    params: &Params,
) -> PairCheck {
    let ego = Track {
        s: 0.0,
        v: situation.speed,
        target,
        motion: situation.motion,
    };
    let mut check = PairCheck::default();
    if let Some(leader) = &lane.leader {
        let front = Track::of(leader, leader.motion.floor_mps);
        check = check.or(check_pair(ego, front, params));
    }
    if changes && let Some(follower) = &lane.follower {
        let rear = Track::of(follower, follower.motion.top_mps);
        check = check.or(check_pair(rear, ego, params));
    }
    check
}

/// The lane an action leaves the UAV in, whether it is a change, and the target speed.
/// A lane change toward a lane the road lacks does nothing, so it is judged as IDLE.
fn action_lane(situation: &Situation, action: TransportAction) -> (&Lane, bool, f64) {
    let t = &situation.targets;
    let same = &situation.current;
    match action {
        TransportAction::LaneLeft => situation
            .left
            .as_ref()
            .map_or((same, false, t.keep), |l| (l, true, t.keep)),
        TransportAction::LaneRight => situation
            .right
            .as_ref()
            .map_or((same, false, t.keep), |l| (l, true, t.keep)),
        TransportAction::Idle => (same, false, t.keep),
        TransportAction::Faster => (same, false, t.faster),
        TransportAction::Slower => (same, false, t.slower),
    }
}

/// Which transport actions are safe for the UAV in `situation` (module docs).
pub fn assess(situation: &Situation, params: &Params) -> Assessment {
    let mut safe = ActionMask::NONE;
    for action in TransportAction::ALL {
        let (lane, changes, target) = action_lane(situation, action);
        if !check_lane(situation, lane, changes, target, params).unsafe_ {
            safe = safe.with(action);
        }
    }
    let brake = check_lane(
        situation,
        &situation.current,
        false,
        situation.targets.brake,
        params,
    );
    Assessment {
        safe,
        brake_collides: brake.collides,
    }
}

/// What the shield did to one UAV's choice.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Override {
    /// The choice went to SUMO unchanged.
    #[default]
    None,
    /// A masked choice was replaced (see [`SUBSTITUTION_ORDER`]).
    Substituted,
    /// The UAV brakes to the lowest target speed: one level down was not safe.
    Brake,
}

impl Override {
    /// Whether the shield changed what SUMO was told.
    pub fn changed(self) -> bool {
        self != Override::None
    }
}

impl std::fmt::Display for Override {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Override::None => "none",
            Override::Substituted => "substituted",
            Override::Brake => "brake",
        })
    }
}

/// The shield's record of one UAV-step, for the traces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Verdict {
    /// The mask the policy decided under.
    pub mask: ActionMask,
    /// The transport action the policy chose.
    pub chosen: TransportAction,
    /// What the shield did to it.
    pub action: Override,
    /// Even the brake was predicted to collide.
    pub unavoidable: bool,
}

impl Verdict {
    /// A step without a shield: everything allowed, nothing changed.
    fn unshielded(chosen: TransportAction) -> Verdict {
        Verdict {
            mask: ActionMask::ALL,
            chosen,
            action: Override::None,
            unavoidable: false,
        }
    }
}

/// The final transport action for `chosen` under `assessment`, and what that took.
pub fn substitute(chosen: TransportAction, assessment: &Assessment) -> (TransportAction, Override) {
    let mask = assessment.mask();
    let (action, mut how) = if mask.allows(chosen) {
        (chosen, Override::None)
    } else {
        let first = SUBSTITUTION_ORDER
            .into_iter()
            .find(|&a| mask.allows(a))
            .unwrap_or(TransportAction::Slower);
        (first, Override::Substituted)
    };
    if action == TransportAction::Slower && !assessment.safe.allows(TransportAction::Slower) {
        how = Override::Brake;
    }
    (action, how)
}

/// The shield's state over one episode.
#[derive(Debug, Default)]
pub struct Shield {
    /// The UAV vType's limits, read from SUMO once per episode.
    limits: Option<TypeLimits>,
    /// This step's assessments, in observation order.
    assessments: Vec<Assessment>,
    /// This step's verdicts, in observation order.
    verdicts: Vec<Verdict>,
}

impl Shield {
    /// The verdict on the `n`-th UAV of this step's observation.
    pub fn verdict(&self, n: usize) -> Option<&Verdict> {
        self.verdicts.get(n)
    }
}

/// One UAV as the neighbour search sees it: position, heading and lane on its edge.
#[derive(Clone)]
struct Body<'a> {
    key: Option<UavKey>,
    edge: &'a str,
    lane: i32,
    x: f64,
    y: f64,
    speed: f64,
}

/// The edge of a SUMO lane id (`corridor_2` → `corridor`).
fn edge_of(lane_id: &str) -> &str {
    lane_id.rsplit_once('_').map_or(lane_id, |(edge, _)| edge)
}

impl<'a> Body<'a> {
    /// Whether this body is within `reach_m` of `seen` and at most one lane from it.
    fn near(&self, seen: &agents::UavObservation, reach_m: f64) -> bool {
        (self.lane - seen.lane_index).abs() <= 1
            && (self.x - seen.x).hypot(self.y - seen.y) <= reach_m
    }

    fn of(key: UavKey, state: &'a VehicleState) -> Body<'a> {
        Body {
            key: Some(key),
            edge: edge_of(&state.lane_id),
            lane: state.lane_index,
            x: state.x,
            y: state.y,
            speed: state.speed,
        }
    }
}

/// The nearest leader and follower of `ego` (heading `angle_deg`) among `bodies` in
/// lane `lane` of its edge.
fn lane_around(
    ego: &Body<'_>,
    angle_deg: f64,
    lane: i32,
    bodies: &[Body<'_>],
    motion: Motion,
) -> Lane {
    let (sin, cos) = angle_deg.to_radians().sin_cos();
    let mut out = Lane::default();
    for other in bodies {
        if other.key == ego.key || other.lane != lane || other.edge != ego.edge {
            continue;
        }
        // SUMO's angle is clockwise from north: the heading is (sin, cos).
        let offset_m = (other.x - ego.x) * sin + (other.y - ego.y) * cos;
        let neighbour = Neighbour {
            offset_m,
            speed: other.speed,
            motion,
        };
        let slot = if offset_m >= 0.0 {
            &mut out.leader
        } else {
            &mut out.follower
        };
        if slot.is_none_or(|n| n.offset_m.abs() > offset_m.abs()) {
            *slot = Some(neighbour);
        }
    }
    out
}

/// What one step's shield pass carries from one UAV to the next.
struct ShieldPass<'a> {
    /// The UAV vType's limits.
    limits: TypeLimits,
    /// How far a moved UAV can be and still change an assessment (m).
    reach_m: f64,
    /// Every flying UAV, plus the UAVs moved so far in their target lanes.
    bodies: Vec<Body<'a>>,
    /// The UAVs moved so far, in their target lanes.
    moved: Vec<Body<'a>>,
    /// The UAVs to brake to the lowest level.
    brakes: Vec<UavKey>,
}

impl EpisodeRunner<'_> {
    /// Before the policy decides: fills every UAV's `allowed` mask from the observed
    /// state (all allowed without a shield).
    pub(super) fn shield_masks(
        &mut self,
        ep: &mut Episode,
        observation: &mut Observation,
    ) -> anyhow::Result<()> {
        ep.shield.assessments.clear();
        if self.scenario.shield.mode == ShieldMode::None {
            return Ok(());
        }
        let limits = match ep.shield.limits {
            Some(limits) => limits,
            None => *ep
                .shield
                .limits
                .insert(self.sim.type_limits(&self.scenario.sumo.uav_type)?),
        };
        let bodies = bodies(&ep.swarm, &[])?;
        for n in 0..observation.uavs.len() {
            let assessment = self.assess_uav(ep, observation, n, &bodies, &limits)?;
            observation.uavs[n].allowed = assessment.mask();
            ep.shield.assessments.push(assessment);
        }
        Ok(())
    }

    /// Between decide and actuate: replaces masked choices and records the verdicts; a
    /// UAV that brakes is marked so that `apply` takes it to the lowest level.
    pub(super) fn shield(
        &mut self,
        ep: &mut Episode,
        observation: &Observation,
        decision: &mut Decision,
    ) -> anyhow::Result<()> {
        ep.shield.verdicts.clear();
        let commands_any = ep.swarm.all().iter().any(|uav| uav.controlled);
        if self.scenario.shield.mode == ShieldMode::None || !commands_any {
            let unshielded = decision
                .actions
                .iter()
                .map(|a| Verdict::unshielded(a.transport));
            ep.shield.verdicts.extend(unshielded);
            return Ok(());
        }
        let limits = ep.shield.limits.context("shield masks were not computed")?;
        let (verdicts, brakes) = self.shield_in_order(ep, observation, decision, limits)?;
        for key in brakes {
            ep.swarm.get_mut(key).brake = true;
        }
        ep.shield.verdicts = verdicts;
        Ok(())
    }

    /// Checks the choices one UAV after another; returns the verdicts and the UAVs to brake.
    fn shield_in_order(
        &self,
        ep: &Episode,
        observation: &Observation,
        decision: &mut Decision,
        limits: TypeLimits,
    ) -> anyhow::Result<(Vec<Verdict>, Vec<UavKey>)> {
        let mut pass = ShieldPass {
            limits,
            reach_m: self.reach_m(&limits),
            bodies: bodies(&ep.swarm, &[])?,
            moved: Vec::new(),
            brakes: Vec::new(),
        };
        let mut verdicts = Vec::with_capacity(observation.uavs.len());
        for n in 0..observation.uavs.len() {
            verdicts.push(self.shield_uav(ep, observation, decision, n, &mut pass)?);
        }
        Ok((verdicts, pass.brakes))
    }

    /// The verdict on the `n`-th UAV's choice, replaced in `decision` when its mask forbids it.
    fn shield_uav<'a>(
        &self,
        ep: &'a Episode,
        observation: &Observation,
        decision: &mut Decision,
        n: usize,
        pass: &mut ShieldPass<'a>,
    ) -> anyhow::Result<Verdict> {
        let seen = &observation.uavs[n];
        // A UAV SUMO drives (the ego env's others) gets no command to shield.
        if !ep.swarm.get(seen.key).controlled {
            return Ok(Verdict::unshielded(decision.actions[n].transport));
        }
        let mut assessment = ep.shield.assessments[n];
        // Only a lane change taken before, near enough to matter, can change it.
        if pass.moved.iter().any(|m| m.near(seen, pass.reach_m)) {
            assessment = self.assess_uav(ep, observation, n, &pass.bodies, &pass.limits)?;
        }
        let chosen = decision.actions[n].transport;
        let (action, how) = substitute(chosen, &assessment);
        decision.actions[n] = JointAction {
            transport: action,
            ..decision.actions[n]
        };
        let target = seen.lane_index + lane_step(action);
        if target != seen.lane_index && (0..seen.lane_count).contains(&target) {
            let copy = moved_copy(&ep.swarm, seen.key, target)?;
            pass.moved.push(copy.clone());
            pass.bodies.push(copy);
        }
        if how == Override::Brake {
            pass.brakes.push(seen.key);
        }
        Ok(Verdict {
            mask: ep.shield.assessments[n].mask(),
            chosen,
            action: how,
            unavoidable: action == TransportAction::Slower && assessment.brake_collides,
        })
    }

    /// How far a neighbour can be and still matter within one interval (m): the UAV's
    /// braking distance from its top speed, plus what the largest closing covers over
    /// the interval and τ, plus g.
    fn reach_m(&self, limits: &TypeLimits) -> f64 {
        let levels = &self.scenario.motion.target_speeds_mps;
        let top = levels[levels.len() - 1];
        let shield = &self.scenario.shield;
        let interval = self.scenario.sumo.decision_interval_s;
        top * top / (2.0 * limits.decel.max(1e-9))
            + top * (interval + shield.ttc_s)
            + shield.min_gap_m
            + 2.0 * limits.length_m
    }

    /// The assessment of the `n`-th observed UAV among `bodies`.
    fn assess_uav(
        &self,
        ep: &Episode,
        observation: &Observation,
        n: usize,
        bodies: &[Body<'_>],
        limits: &TypeLimits,
    ) -> anyhow::Result<Assessment> {
        let seen = &observation.uavs[n];
        let uav = ep.swarm.get(seen.key);
        let state = uav.state.as_ref().context("a flying UAV without state")?;
        let levels = &self.scenario.motion.target_speeds_mps;
        let motion = Motion {
            accel: limits.accel,
            decel: limits.decel,
            length_m: limits.length_m,
            floor_mps: levels[0],
            top_mps: levels[levels.len() - 1],
        };
        let ego = Body::of(seen.key, state);
        let lane = |index: i32| {
            (0..seen.lane_count)
                .contains(&index)
                .then(|| lane_around(&ego, state.angle_deg, index, bodies, motion))
        };
        let mut current = lane_around(&ego, state.angle_deg, state.lane_index, bodies, motion);
        if let Some(leader) = self.sumo_leader(&ep.swarm, state, limits, motion)?
            && current.leader.is_none_or(|l| {
                l.offset_m - l.motion.length_m > leader.offset_m - leader.motion.length_m
            })
        {
            current.leader = Some(leader);
        }
        let situation = Situation {
            speed: state.speed,
            motion,
            targets: Targets {
                keep: levels[uav.level],
                faster: levels[(uav.level + 1).min(levels.len() - 1)],
                slower: levels[uav.level.saturating_sub(1)],
                brake: levels[0],
            },
            right: lane(state.lane_index - 1),
            current,
            left: lane(state.lane_index + 1),
        };
        Ok(assess(&situation, &self.params()))
    }

    /// SUMO's leader of the UAV as a neighbour: it may be on the next edge or not be a
    /// UAV, which the search among UAVs misses. Its gap excludes the UAV's minGap.
    fn sumo_leader(
        &self,
        swarm: &Swarm,
        state: &VehicleState,
        limits: &TypeLimits,
        uav_motion: Motion,
    ) -> anyhow::Result<Option<Neighbour>> {
        let Some(leader) = &state.leader else {
            return Ok(None);
        };
        let gap = leader.gap_m + limits.min_gap_m;
        let uav = swarm
            .key_of(&leader.id)
            .and_then(|key| swarm.get(key).state.as_ref());
        let (speed, motion) = match uav {
            Some(uav) => (uav.speed, uav_motion),
            // Another vehicle: its speed is read, and it may brake to a stop.
            None => (
                self.sim.speed(&leader.id)?,
                Motion {
                    length_m: 0.0,
                    floor_mps: 0.0,
                    ..uav_motion
                },
            ),
        };
        Ok(Some(Neighbour {
            offset_m: gap + motion.length_m,
            speed,
            motion,
        }))
    }

    fn params(&self) -> Params {
        let shield = &self.scenario.shield;
        Params {
            ttc_s: shield.ttc_s,
            min_gap_m: shield.min_gap_m,
            horizon_s: self.scenario.sumo.decision_interval_s,
            step_s: self.scenario.sumo.step_length_s,
        }
    }
}

/// +1 for LANE_LEFT, −1 for LANE_RIGHT, 0 otherwise.
fn lane_step(action: TransportAction) -> i32 {
    match action {
        TransportAction::LaneLeft => 1,
        TransportAction::LaneRight => -1,
        _ => 0,
    }
}

/// Every flying UAV as a body, plus a copy of each UAV in `moved` in its target lane.
fn bodies<'a>(swarm: &'a Swarm, moved: &[(UavKey, i32)]) -> anyhow::Result<Vec<Body<'a>>> {
    let mut out: Vec<Body<'a>> = swarm
        .all()
        .iter()
        .filter_map(|uav| uav.state.as_ref().map(|state| Body::of(uav.key, state)))
        .collect();
    for &(key, lane) in moved {
        out.push(moved_copy(swarm, key, lane)?);
    }
    Ok(out)
}

/// UAV `key` as a body in lane `lane`, where a lane change accepted this step puts it.
fn moved_copy(swarm: &Swarm, key: UavKey, lane: i32) -> anyhow::Result<Body<'_>> {
    let state = swarm
        .get(key)
        .state
        .as_ref()
        .context("a moved UAV without state")?;
    // Not the UAV itself any more: a copy it must keep clear of never exists.
    Ok(Body {
        key: None,
        lane,
        ..Body::of(key, state)
    })
}

#[cfg(test)]
mod tests;
