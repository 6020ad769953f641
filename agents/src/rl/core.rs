//! What DDQN and Envelope share: networks, optimiser, replay, RNG, counters, turning the
//! step-by-step `decide`/`feedback` calls into transitions, and checkpoints.
//!
//! # Transitions from the control loop
//! The loop calls `decide(o_t)` then `feedback(o_t, rewards_t)`; the successor state of
//! step t only appears with `decide(o_{t+1})`. So `feedback` parks each UAV's
//! (s_t, a_t, r_t) under its key, and the next `decide` completes it with the same key's
//! state in o_{t+1}. A UAV that collided, or whose key is missing from o_{t+1} (it left
//! the highway or was removed), ends its transition as terminal. A transition the
//! episode's end cut short (the step limit, or another UAV's collision) is completed by
//! default (`truncation = "bootstrap"`) from `StepFeedback::final_observation`, the state
//! after the last step; with `"terminal"` it is stored as terminal.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use candle_core::Tensor;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::checkpoint::{self, Array, Arrays, Counters, Manifest, ReplayMeta, RngState, StateFile};
use super::config::{Exploration, LearnerParams, Truncation};
use super::net::{Adam, DEVICE, Mlp};
use super::replay::{ALL_ACTIONS, OBJECTIVES, Replay};
use super::{RlError, TrainStats};
use crate::encoder::{EncoderParams, RlEncoder, StateEncoder, build_encoder};
use crate::{ActionMask, JointAction, Observation, StepFeedback, UavKey};

/// A decision waiting for its reward.
struct Decided {
    key: UavKey,
    state: Vec<f32>,
    action: u32,
}

/// A rewarded transition waiting for its successor state.
struct Pending {
    state: Vec<f32>,
    action: u32,
    reward: [f32; OBJECTIVES],
}

/// Shared learner state; the policies add their inputs, targets and losses.
pub(crate) struct Core {
    pub p: LearnerParams,
    /// Turns each UAV's observation into the network input.
    encoder: Box<dyn StateEncoder>,
    pub state_len: usize,
    pub n_actions: usize,
    /// Q-values per action: 1 (scalar) or 2 (one per objective).
    pub heads: usize,
    pub online: Mlp,
    pub target: Mlp,
    pub adam: Adam,
    pub replay: Replay,
    pub rng: ChaCha8Rng,
    pub counters: Counters,
    pub training: bool,
    pub last_loss: Option<f64>,
    decided: Vec<Decided>,
    pending: BTreeMap<UavKey, Pending>,
}

impl Core {
    /// Fresh networks (target = online), zero optimiser state, empty replay.
    pub fn new(
        p: LearnerParams,
        n_actions: usize,
        heads: usize,
        extra_inputs: usize,
    ) -> Result<Core, RlError> {
        let params = EncoderParams {
            neighbours: p.neighbours,
            ..EncoderParams::default()
        };
        let encoder = build_encoder(&p.encoder, &params)
            .map_err(|e| RlError::InvalidConfig(e.to_string()))?;
        let state_len = encoder.dim();
        let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
        let input = state_len + extra_inputs;
        let online = Mlp::new(input, &p.hidden, n_actions * heads, &mut rng)?;
        let target = Mlp::new(input, &p.hidden, n_actions * heads, &mut rng)?;
        target.copy_from(&online)?;
        let adam = Adam::new(p.adam, &online);
        let replay = Replay::new(p.replay_capacity, state_len);
        Ok(Core {
            p,
            encoder,
            state_len,
            n_actions,
            heads,
            online,
            target,
            adam,
            replay,
            rng,
            counters: Counters::default(),
            training: true,
            last_loss: None,
            decided: Vec::new(),
            pending: BTreeMap::new(),
        })
    }

    /// The state vector of every UAV in observation order.
    pub fn states(&self, observation: &Observation) -> Vec<Vec<f32>> {
        (0..observation.uavs.len())
            .map(|i| self.encoder.encode(observation, i))
            .collect()
    }

    /// Current exploration rate (0 when evaluating).
    pub fn epsilon(&self) -> f64 {
        if self.training {
            self.p.epsilon(self.counters.decisions)
        } else {
            0.0
        }
    }

    /// A tensor of `rows` rows from a row-major vector.
    pub fn matrix(data: Vec<f32>, rows: usize) -> Result<Tensor, RlError> {
        let cols = data.len().checked_div(rows).unwrap_or(0);
        Ok(Tensor::from_vec(data, (rows, cols), &DEVICE)?)
    }

    /// The actions `mask` allows, as bits over this network's outputs: the shield masks
    /// transport actions, so a head over telecom actions alone is never masked.
    pub fn mask_bits(&self, mask: ActionMask) -> u32 {
        if self.n_actions == JointAction::COUNT {
            u32::from(mask.joint_bits())
        } else {
            ALL_ACTIONS
        }
    }

    /// Each UAV's mask of `observation`, as [`Core::mask_bits`].
    pub fn masks(&self, observation: &Observation) -> Vec<u32> {
        observation
            .uavs
            .iter()
            .map(|u| self.mask_bits(u.allowed))
            .collect()
    }

    /// Picks one action per row among those its mask allows: uniformly at random with
    /// probability ε, otherwise the masked argmax of `score(rows)` (called only when some
    /// row acts greedily). While training, one uniform draw per row whatever the outcome
    /// keeps the RNG stream predictable; with every action allowed the draws and picks
    /// are exactly those of an unmasked learner.
    pub fn select(
        &mut self,
        rows: usize,
        masks: &[u32],
        score: impl FnOnce(&Core) -> Result<Vec<f32>, RlError>,
    ) -> Result<Vec<u32>, RlError> {
        let eps = self.epsilon();
        // Evaluation draws nothing, so interleaved evaluation episodes leave the training
        // RNG stream (and hence a resumed run's curve) untouched.
        let explore: Vec<bool> = match (eps > 0.0, self.p.exploration) {
            (false, _) => vec![false; rows],
            (true, Exploration::PerUav) => {
                (0..rows).map(|_| self.rng.random::<f64>() < eps).collect()
            }
            (true, Exploration::Swarm) => {
                let each = 1.0 - (1.0 - eps).powf(1.0 / rows.max(1) as f64);
                (0..rows).map(|_| self.rng.random::<f64>() < each).collect()
            }
            (true, Exploration::PerStep) => vec![self.rng.random::<f64>() < eps; rows],
        };
        let a = self.n_actions;
        let mut actions: Vec<u32> = Vec::with_capacity(rows);
        for (row, &e) in explore.iter().enumerate() {
            let allowed = allowed_actions(masks[row], a);
            actions.push(if e {
                allowed[self.rng.random_range(0..allowed.len())] as u32
            } else {
                0
            });
        }
        if explore.iter().any(|e| !e) {
            let scores = score(self)?;
            for (row, action) in actions.iter_mut().enumerate() {
                if !explore[row] {
                    *action = masked_argmax(&scores[row * a..(row + 1) * a], masks[row]) as u32;
                }
            }
        }
        Ok(actions)
    }

    /// At `decide`: completes the transitions parked by the last `feedback` with this
    /// observation's states.
    pub fn before_decide(&mut self, observation: &Observation, states: &[Vec<f32>]) {
        if !self.training {
            self.pending.clear();
            return;
        }
        let index: HashMap<UavKey, usize> = observation
            .uavs
            .iter()
            .enumerate()
            .map(|(i, u)| (u.key, i))
            .collect();
        for (key, p) in std::mem::take(&mut self.pending) {
            let next = index.get(&key).map(|&i| {
                (
                    states[i].as_slice(),
                    self.mask_bits(observation.uavs[i].allowed),
                )
            });
            self.push(&p.state, p.action, p.reward, next);
        }
    }

    /// At the end of `decide`: remembers what each UAV did, for `feedback`.
    pub fn after_decide(
        &mut self,
        observation: &Observation,
        states: Vec<Vec<f32>>,
        actions: &[u32],
    ) {
        if !self.training {
            return;
        }
        self.counters.decisions += 1;
        self.decided = observation
            .uavs
            .iter()
            .zip(states)
            .zip(actions)
            .map(|((u, state), &action)| Decided {
                key: u.key,
                state,
                action,
            })
            .collect();
    }

    /// At `feedback`: attaches each UAV's outcome, matched by key, to its remembered
    /// decision, in decision order. Terminal ones go to the replay now, the rest wait for
    /// the next `decide`. A decision without an outcome is dropped with a warning.
    pub fn absorb(&mut self, feedback: &StepFeedback) {
        if !self.training {
            return;
        }
        // Truncation::Bootstrap completes the cut-short transitions from the final state.
        let bootstrap_from = match self.p.truncation {
            Truncation::Bootstrap if feedback.done => feedback.final_observation.as_ref(),
            _ => None,
        };
        for d in std::mem::take(&mut self.decided) {
            let Some(outcome) = feedback.outcome(d.key) else {
                tracing::warn!(key = %d.key, "no feedback for a UAV that decided; dropping its transition");
                continue;
            };
            let reward = [
                outcome.transport_reward as f32,
                outcome.telecom_reward as f32,
            ];
            if outcome.collided || (feedback.done && bootstrap_from.is_none()) {
                self.push(&d.state, d.action, reward, None);
            } else {
                self.pending.insert(
                    d.key,
                    Pending {
                        state: d.state,
                        action: d.action,
                        reward,
                    },
                );
            }
        }
        if feedback.done {
            if let Some(last) = bootstrap_from {
                let states = self.states(last);
                self.before_decide(last, &states);
            }
            self.pending.clear();
            self.counters.episodes += 1;
        }
    }

    fn push(
        &mut self,
        state: &[f32],
        action: u32,
        reward: [f32; OBJECTIVES],
        next: Option<(&[f32], u32)>,
    ) {
        self.replay.push(state, action, reward, next);
        self.counters.transitions += 1;
        // Count toward the cadence only once learning can start, so reaching the warmup
        // does not release a burst of catch-up updates.
        if self.replay.len() >= self.learn_start() {
            self.counters.since_learn += 1;
        }
    }

    fn learn_start(&self) -> usize {
        self.p.warmup.max(self.p.batch_size)
    }

    /// Whether a round of gradient updates is due now.
    pub fn update_due(&self) -> bool {
        self.training
            && self.counters.since_learn >= self.p.learn_every as u64
            && self.replay.len() >= self.learn_start()
    }

    /// Books a round of `gradient_steps` updates: `learn_every` transitions are spent.
    pub fn after_learn_round(&mut self) {
        self.counters.since_learn -= self.p.learn_every as u64;
    }

    /// Counts an update, cadence or not, and syncs the target net on schedule.
    pub fn count_update(&mut self, loss: f64) -> Result<(), RlError> {
        self.counters.updates += 1;
        self.last_loss = Some(loss);
        if self
            .counters
            .updates
            .is_multiple_of(self.p.target_sync_every)
        {
            self.target.copy_from(&self.online)?;
        }
        Ok(())
    }

    /// Forgets half-finished transitions of an episode that ended without `done`.
    pub fn begin_episode(&mut self) {
        self.decided.clear();
        self.pending.clear();
    }

    /// Progress counters for logs and the harness.
    pub fn stats(&self) -> TrainStats {
        TrainStats {
            episodes: self.counters.episodes,
            decisions: self.counters.decisions,
            transitions: self.counters.transitions,
            updates: self.counters.updates,
            replay_len: self.replay.len(),
            epsilon: self.p.epsilon(self.counters.decisions),
            last_loss: self.last_loss,
        }
    }

    /// Writes the whole learner state and the policy's `config` to `dir` (see [`checkpoint`]
    /// for atomicity).
    pub fn save(
        &self,
        dir: &Path,
        policy: &str,
        config: &impl serde::Serialize,
    ) -> Result<(), RlError> {
        let config = serde_json::to_value(config)
            .map_err(|e| RlError::InvalidConfig(format!("config does not serialise: {e}")))?;
        let online = self.online.export()?;
        let target = self.target.export()?;
        let mut arrays = self.param_arrays(&online, &target);
        arrays.extend(self.replay_arrays());
        checkpoint::write(dir, self.manifest(policy, config), arrays)
    }

    /// The networks' weights and the Adam moments, named `<prefix>.<parameter>`.
    fn param_arrays<'a>(&'a self, online: &'a [Vec<f32>], target: &'a [Vec<f32>]) -> Arrays<'a> {
        let names = self.online.param_names();
        let shapes = self.online.param_shapes();
        let mut arrays: Arrays<'a> = Vec::new();
        for (prefix, values) in [
            ("online", online),
            ("target", target),
            ("adam_m", self.adam.m.as_slice()),
            ("adam_v", self.adam.v.as_slice()),
        ] {
            for ((name, shape), v) in names.iter().zip(&shapes).zip(values.iter()) {
                arrays.push((format!("{prefix}.{name}"), shape.clone(), Array::F32(v)));
            }
        }
        arrays
    }

    /// The replay buffer's columns, cut to the rows it holds.
    fn replay_arrays(&self) -> Arrays<'_> {
        let r = &self.replay;
        let n = r.len();
        vec![
            (
                "replay.states".into(),
                vec![n, r.state_len],
                Array::F32(&r.states),
            ),
            (
                "replay.next_states".into(),
                vec![n, r.state_len],
                Array::F32(&r.next_states),
            ),
            ("replay.actions".into(), vec![n], Array::U32(&r.actions)),
            (
                "replay.rewards".into(),
                vec![n, OBJECTIVES],
                Array::F32(&r.rewards),
            ),
            ("replay.dones".into(), vec![n], Array::U8(&r.dones)),
            (
                "replay.next_masks".into(),
                vec![n],
                Array::U32(&r.next_masks),
            ),
        ]
    }

    /// The manifest describing this learner's shape, progress and replay ring.
    fn manifest(&self, policy: &str, config: serde_json::Value) -> Manifest {
        Manifest::new(
            policy,
            self.state_len,
            self.n_actions,
            self.heads,
            self.online.sizes().to_vec(),
            config,
            self.counters,
            self.adam.step,
            RngState::capture(&self.rng),
            ReplayMeta {
                capacity: self.replay.capacity,
                len: self.replay.len(),
                head: self.replay.head,
            },
        )
    }

    /// Replaces the learner state with the checkpoint in `dir`. Everything is read and
    /// checked before anything changes, so a failed load leaves the policy as it was.
    /// Settings in which `config` differs from the checkpoint's are named in a warning.
    pub fn load(
        &mut self,
        dir: &Path,
        policy: &str,
        config: &impl serde::Serialize,
    ) -> Result<(), RlError> {
        let config = serde_json::to_value(config).unwrap_or_default();
        let mut m = checkpoint::read_manifest(dir)?;
        fill_legacy_defaults(&mut m.config);
        self.check_identity(dir, policy, &m)?;
        self.check_shape(dir, &m)?;
        let loaded = self.read_state(dir, &m)?;
        warn_config_differences(&m.config, &config);
        self.install(loaded, &m)
    }

    /// Fails unless the checkpoint was written by `policy` with this learner's encoder.
    fn check_identity(&self, dir: &Path, policy: &str, m: &Manifest) -> Result<(), RlError> {
        if m.policy != policy {
            return Err(mismatch(dir, "policy", policy.into(), m.policy.clone()));
        }
        // A layout-1 checkpoint written before the field existed reads as 0.
        let found = m.state_layout.max(1);
        if found != crate::features::STATE_LAYOUT {
            return Err(RlError::OldStateLayout {
                path: dir.to_path_buf(),
                found,
                expected: crate::features::STATE_LAYOUT,
            });
        }
        let encoder = m
            .config
            .get("encoder")
            .and_then(|v| v.as_str())
            .unwrap_or(RlEncoder::NAME);
        if encoder != self.encoder.name() {
            return Err(mismatch(
                dir,
                "state encoder",
                self.encoder.name().into(),
                encoder.into(),
            ));
        }
        Ok(())
    }

    /// Fails unless the checkpoint's state, action, objective and layer sizes are this one's.
    fn check_shape(&self, dir: &Path, m: &Manifest) -> Result<(), RlError> {
        let counts = [
            ("state_len", self.state_len, m.state_len),
            ("action_count", self.n_actions, m.action_count),
            ("objectives", self.heads, m.objectives),
        ];
        for (what, expected, found) in counts {
            if found != expected {
                return Err(mismatch(dir, what, expected.to_string(), found.to_string()));
            }
        }
        if m.layers != self.online.sizes() {
            return Err(mismatch(
                dir,
                "network layers",
                format!("{:?}", self.online.sizes()),
                format!("{:?}", m.layers),
            ));
        }
        Ok(())
    }

    /// Reads and checks the state file and RNG that manifest `m` names; changes nothing.
    fn read_state(&self, dir: &Path, m: &Manifest) -> Result<LoadedState, RlError> {
        let rm = m.replay;
        if rm.capacity == 0 || rm.len > rm.capacity || rm.head >= rm.capacity {
            return Err(corrupt(dir, format!("impossible replay ring {rm:?}")));
        }
        let rng = m
            .rng
            .restore()
            .ok_or_else(|| corrupt(dir, "unreadable RNG state".into()))?;
        let file = StateFile::open(dir, m)?;
        let (online, target, adam_m, adam_v) = (
            self.read_params(&file, "online")?,
            self.read_params(&file, "target")?,
            self.read_params(&file, "adam_m")?,
            self.read_params(&file, "adam_v")?,
        );
        let replay = self.read_replay(dir, &file, rm)?;
        Ok(LoadedState {
            online,
            target,
            adam_m,
            adam_v,
            replay,
            rng,
        })
    }

    /// One flattened vector per network parameter, stored as `<prefix>.<parameter>`.
    fn read_params(&self, file: &StateFile, prefix: &str) -> Result<Vec<Vec<f32>>, RlError> {
        let names = self.online.param_names();
        let shapes = self.online.param_shapes();
        names
            .iter()
            .zip(&shapes)
            .map(|(name, shape)| file.f32(&format!("{prefix}.{name}"), shape))
            .collect()
    }

    /// The stored replay ring, checked for out-of-range actions and resized to our capacity.
    fn read_replay(&self, dir: &Path, file: &StateFile, rm: ReplayMeta) -> Result<Replay, RlError> {
        let s = self.state_len;
        let n = rm.len;
        let replay = Replay {
            capacity: rm.capacity,
            state_len: s,
            states: file.f32("replay.states", &[n, s])?,
            next_states: file.f32("replay.next_states", &[n, s])?,
            actions: file.u32("replay.actions", &[n])?,
            rewards: file.f32("replay.rewards", &[n, OBJECTIVES])?,
            dones: file.u8("replay.dones", &[n])?,
            // Checkpoints from before the shield hold no masks: they allowed everything.
            next_masks: if file.has("replay.next_masks") {
                file.u32("replay.next_masks", &[n])?
            } else {
                vec![ALL_ACTIONS; n]
            },
            head: rm.head,
        };
        if replay.actions.iter().any(|&a| a as usize >= self.n_actions) {
            return Err(corrupt(dir, "replay holds an out-of-range action".into()));
        }
        Ok(if rm.capacity == self.p.replay_capacity {
            replay
        } else {
            replay.resized(self.p.replay_capacity)
        })
    }

    /// Makes the checked checkpoint state this learner's, dropping half-finished transitions.
    fn install(&mut self, loaded: LoadedState, m: &Manifest) -> Result<(), RlError> {
        self.online.import(&loaded.online)?;
        self.target.import(&loaded.target)?;
        self.adam.m = loaded.adam_m;
        self.adam.v = loaded.adam_v;
        self.adam.step = m.adam_step;
        self.replay = loaded.replay;
        self.rng = loaded.rng;
        self.counters = m.counters;
        self.last_loss = None;
        self.decided.clear();
        self.pending.clear();
        Ok(())
    }
}

/// A checkpoint's arrays and RNG, read and checked but not yet installed.
struct LoadedState {
    online: Vec<Vec<f32>>,
    target: Vec<Vec<f32>>,
    adam_m: Vec<Vec<f32>>,
    adam_v: Vec<Vec<f32>>,
    replay: Replay,
    rng: ChaCha8Rng,
}

/// Adds the settings older checkpoints predate, with the values those versions used.
fn fill_legacy_defaults(config: &mut serde_json::Value) {
    // Checkpoints from before encoders had names all used `rl`; saying so keeps the
    // settings-differ warning quiet about them.
    if let Some(stored) = config.as_object_mut() {
        stored
            .entry("encoder")
            .or_insert_with(|| RlEncoder::NAME.into());
        // Likewise for checkpoints from before gradient_steps, which took one each time.
        stored.entry("gradient_steps").or_insert_with(|| 1.into());
    }
}

/// Names the settings in which the current `config` differs from the checkpoint's.
fn warn_config_differences(stored: &serde_json::Value, config: &serde_json::Value) {
    let changed = checkpoint::config_differences(stored, config);
    if !changed.is_empty() {
        tracing::warn!(
            ?changed,
            "resuming with settings that differ from the checkpoint's; using the current ones"
        );
    }
}

/// The checkpoint in `dir` was made for a different learner: `what` differs.
fn mismatch(dir: &Path, what: &'static str, expected: String, found: String) -> RlError {
    RlError::Mismatch {
        path: dir.to_path_buf(),
        what,
        expected,
        found,
    }
}

/// The checkpoint in `dir` cannot be what a save wrote.
fn corrupt(dir: &Path, reason: String) -> RlError {
    RlError::Corrupt {
        path: dir.to_path_buf(),
        reason,
    }
}

/// A learner built on [`Core`]: it supplies one gradient update, and takes from here the
/// cadence shared by DDQN and Envelope (a round of `gradient_steps` updates per
/// `learn_every` transitions, SB3's `train_freq` and `gradient_steps`).
pub(crate) trait GradientLearner {
    /// The learner's shared state.
    fn core_mut(&mut self) -> &mut Core;

    /// One gradient update on a freshly drawn mini-batch; returns its loss.
    fn gradient_step(&mut self) -> Result<f64, RlError>;

    /// Takes every gradient update now due.
    fn learn(&mut self) -> Result<(), RlError> {
        while self.core_mut().update_due() {
            for _ in 0..self.core_mut().p.gradient_steps {
                let loss = self.gradient_step()?;
                self.core_mut().count_update(loss)?;
            }
            self.core_mut().after_learn_round();
        }
        Ok(())
    }
}

/// The action indices below `n` that `mask` allows; all of them when it allows none, so a
/// learner always has something to pick.
pub(crate) fn allowed_actions(mask: u32, n: usize) -> Vec<usize> {
    let allowed: Vec<usize> = (0..n).filter(|&a| allows(mask, a)).collect();
    if allowed.is_empty() {
        (0..n).collect()
    } else {
        allowed
    }
}

/// Whether bit `action` of `mask` is set.
pub(crate) fn allows(mask: u32, action: usize) -> bool {
    action >= 32 || mask & (1 << action) != 0
}

/// [`argmax`] over the values whose action `mask` allows (over all when it allows none).
pub(crate) fn masked_argmax(values: &[f32], mask: u32) -> usize {
    if mask == ALL_ACTIONS {
        return argmax(values);
    }
    let allowed = allowed_actions(mask, values.len());
    let mut best = allowed[0];
    for &i in &allowed {
        if values[i] > values[best] || values[best].is_nan() {
            best = i;
        }
    }
    best
}

/// Index of the largest value; the first one on ties, NaN never wins.
pub(crate) fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v > values[best] || values[best].is_nan() {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masked_argmax_skips_masked_actions_and_matches_argmax_unmasked() {
        let q = [0.5, 3.0, 1.0, 2.0];
        assert_eq!(masked_argmax(&q, ALL_ACTIONS), argmax(&q));
        assert_eq!(masked_argmax(&q, 0b1111), 1);
        assert_eq!(masked_argmax(&q, 0b1101), 3);
        // A mask that allows nothing falls back to every action.
        assert_eq!(masked_argmax(&q, 0), 1);
        assert_eq!(allowed_actions(0b1010, 4), vec![1, 3]);
    }
}
