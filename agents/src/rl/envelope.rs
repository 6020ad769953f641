//! The `envelope` baseline: Envelope multi-objective Q-learning (Yang, Sun & Narasimhan,
//! "A Generalized Algorithm for Multi-Objective Reinforcement Learning and Policy
//! Adaptation", NeurIPS 2019) over two objectives, transport and telecom reward.
//!
//! One preference-conditioned network Q(s, ω) → ℝ^{|A|×2} is shared by every UAV (they
//! are homogeneous; see the `ddqn` module). Training draws a preference per UAV per
//! episode and acts ε-greedily on ω·Q(s, a, ω); each update pairs every sampled transition
//! with N_ω fresh preferences and regresses on the envelope target, mixing the vector and
//! scalarised losses by the homotopy weight λ. Evaluation acts at one fixed preference.

use std::collections::BTreeMap;
use std::path::Path;

use candle_core::Tensor;
use rand::Rng;

use super::config::{EnvelopeConfig, normalise_preference};
use super::core::{Core, GradientLearner, allowed_actions};
use super::net::DEVICE;
use super::replay::{ALL_ACTIONS, Batch, OBJECTIVES};
use super::{RlError, TrainStats, Trainable};
use crate::{JointAction, Observation, Policy, StepFeedback, UavKey};

/// Envelope MOQ-learning policy over (transport, telecom) rewards.
pub struct EnvelopePolicy {
    config: EnvelopeConfig,
    core: Core,
    /// Preference acted on outside training.
    eval_preference: [f32; OBJECTIVES],
    /// Each UAV's preference for the current training episode.
    episode_preferences: BTreeMap<UavKey, [f32; OBJECTIVES]>,
}

impl EnvelopePolicy {
    /// Name on the command line and in checkpoints.
    pub const NAME: &'static str = "envelope";

    /// A fresh, untrained policy in training mode.
    pub fn new(config: EnvelopeConfig) -> Result<EnvelopePolicy, RlError> {
        let params = config.params()?;
        let eval_preference = normalise_preference(config.eval_preference)?;
        let core = Core::new(params, JointAction::COUNT, OBJECTIVES, OBJECTIVES)?;
        Ok(EnvelopePolicy {
            config,
            core,
            eval_preference,
            episode_preferences: BTreeMap::new(),
        })
    }

    /// The hyper-parameters this policy runs with.
    pub fn config(&self) -> &EnvelopeConfig {
        &self.config
    }

    /// Sets the (transport, telecom) preference used outside training; it is scaled onto
    /// the simplex.
    pub fn set_preference(&mut self, preference: [f64; 2]) -> Result<(), RlError> {
        self.eval_preference = normalise_preference(preference)?;
        Ok(())
    }

    /// Vector Q-values `[uav][action] = (transport, telecom)` at `preference`.
    pub fn q_values(
        &self,
        observation: &Observation,
        preference: [f64; 2],
    ) -> Result<Vec<Vec<[f32; OBJECTIVES]>>, RlError> {
        let w = normalise_preference(preference)?;
        let states = self.core.states(observation);
        let prefs = vec![w; states.len()];
        let q = forward_with(&self.core, &states, &prefs)?;
        Ok(q.chunks(JointAction::COUNT * OBJECTIVES)
            .map(|row| row.chunks(OBJECTIVES).map(|c| [c[0], c[1]]).collect())
            .collect())
    }

    fn preference_of(&mut self, key: UavKey) -> [f32; OBJECTIVES] {
        if !self.core.training {
            return self.eval_preference;
        }
        let rng = &mut self.core.rng;
        *self
            .episode_preferences
            .entry(key)
            .or_insert_with(|| sample_preference(rng))
    }

    /// One gradient step on a replay mini-batch; returns the homotopy loss.
    fn update(&mut self) -> Result<f64, RlError> {
        let lambda = self.config.lambda(self.core.counters.updates);
        let nw = self.config.preferences_per_update;
        let core = &mut self.core;
        let batch = core.replay.sample(&mut core.rng, core.p.batch_size);
        let prefs: Vec<[f32; OBJECTIVES]> =
            (0..nw).map(|_| sample_preference(&mut core.rng)).collect();
        let y = batch_targets(core, &batch, &prefs)?;
        let q = taken_q_values(core, &batch, &prefs)?;
        let loss = homotopy_loss(&y, q, &prefs, core.p.batch_size, lambda)?;
        let grads = loss.backward()?;
        core.adam.step(&core.online, &grads, core.p.max_grad_norm)?;
        Ok(f64::from(loss.to_scalar::<f32>()?))
    }
}

/// The network input pairing each of the first `transitions` states with every preference.
fn pair_with_preferences(
    states: &[f32],
    transitions: usize,
    state_len: usize,
    prefs: &[[f32; OBJECTIVES]],
) -> Vec<f32> {
    let s = state_len;
    let mut x = Vec::with_capacity(transitions * prefs.len() * (s + OBJECTIVES));
    // Row j·N_ω + k pairs transition j with preference k, for s' and for s alike.
    for j in 0..transitions {
        for w in prefs {
            x.extend_from_slice(&states[j * s..(j + 1) * s]);
            x.extend_from_slice(w);
        }
    }
    x
}

/// The envelope target of every (transition, preference) row, from the target network.
fn batch_targets(
    core: &Core,
    batch: &Batch,
    prefs: &[[f32; OBJECTIVES]],
) -> Result<Vec<[f32; OBJECTIVES]>, RlError> {
    let b = core.p.batch_size;
    let pairs = pair_with_preferences(&batch.next_states, b, core.state_len, prefs);
    let next = Core::matrix(pairs, b * prefs.len())?;
    let q_next = core.target.forward(&next)?.flatten_all()?.to_vec1()?;
    Ok(masked_envelope_targets(
        &q_next,
        prefs,
        &batch.rewards,
        &batch.dones,
        &batch.next_masks,
        core.n_actions,
        core.p.gamma,
    ))
}

/// The online net's vector Q-values of the action each row's transition took, `(rows, 2)`.
fn taken_q_values(
    core: &Core,
    batch: &Batch,
    prefs: &[[f32; OBJECTIVES]],
) -> Result<Tensor, RlError> {
    let (b, nw) = (core.p.batch_size, prefs.len());
    let rows = b * nw;
    let pairs = pair_with_preferences(&batch.states, b, core.state_len, prefs);
    let q_all = core.online.forward(&Core::matrix(pairs, rows)?)?;
    let index: Vec<u32> = batch
        .actions
        .iter()
        .flat_map(|&act| {
            let first = act * OBJECTIVES as u32;
            std::iter::repeat_n([first, first + 1], nw)
        })
        .flatten()
        .collect();
    let index = Tensor::from_vec(index, (rows, OBJECTIVES), &DEVICE)?;
    Ok(q_all.gather(&index, 1)?)
}

/// The homotopy loss (1 − λ)·L_A + λ·L_B of Q-values `q` against targets `y`.
fn homotopy_loss(
    y: &[[f32; OBJECTIVES]],
    q: Tensor,
    prefs: &[[f32; OBJECTIVES]],
    transitions: usize,
    lambda: f64,
) -> Result<Tensor, RlError> {
    let rows = transitions * prefs.len();
    let y = Tensor::from_vec(y.concat(), (rows, OBJECTIVES), &DEVICE)?;
    let w: Vec<f32> = (0..transitions).flat_map(|_| prefs.concat()).collect();
    let w = Tensor::from_vec(w, (rows, OBJECTIVES), &DEVICE)?;
    let diff = (y - q)?;
    // L_A: squared error of the vector; L_B: error of its ω-scalarisation.
    let loss_a = diff.sqr()?.sum(1)?.mean_all()?;
    let loss_b = (diff * w)?.sum(1)?.abs()?.mean_all()?;
    Ok(((loss_a * (1.0 - lambda))? + (loss_b * lambda)?)?)
}

/// A preference drawn uniformly from the 2-simplex.
fn sample_preference(rng: &mut rand_chacha::ChaCha8Rng) -> [f32; OBJECTIVES] {
    let u: f32 = rng.random();
    [u, 1.0 - u]
}

/// Online vector Q-values of `states`, each conditioned on its preference, row-major
/// `[row][action][objective]`.
fn forward_with(
    core: &Core,
    states: &[Vec<f32>],
    prefs: &[[f32; OBJECTIVES]],
) -> Result<Vec<f32>, RlError> {
    if states.is_empty() {
        return Ok(Vec::new());
    }
    let mut x = Vec::with_capacity(states.len() * (core.state_len + OBJECTIVES));
    for (s, w) in states.iter().zip(prefs) {
        x.extend_from_slice(s);
        x.extend_from_slice(w);
    }
    let x = Core::matrix(x, states.len())?;
    Ok(core.online.forward(&x)?.flatten_all()?.to_vec1()?)
}

/// Envelope targets of Yang et al. (2019), eq. (6) with their "envelope" max.
///
/// For transition j and preference ω_i the target is
/// `y_ji = r_j + γ·(1 − done_j)·Q(s'_j, a*, ω*)` with
/// `(a*, ω*) = argmax over actions a and preferences ω' in the sampled set of ω_i·Q(s'_j, a, ω')`.
///
/// * `q_next`: target-network vector Q-values, row-major `[j][ω' index][a][objective]`;
/// * `preferences`: the sampled set, used both as ω' (conditioning) and ω_i (scoring);
/// * returns `[j][i]` vector targets.
///
/// The first maximiser in (ω', a) order wins ties.
///
/// # Panics
/// If `q_next` does not hold `rewards.len() × preferences.len() × n_actions` pairs or
/// `dones` differs in length from `rewards`.
pub fn envelope_targets(
    q_next: &[f32],
    preferences: &[[f32; 2]],
    rewards: &[[f32; 2]],
    dones: &[bool],
    n_actions: usize,
    gamma: f32,
) -> Vec<[f32; 2]> {
    let all = vec![ALL_ACTIONS; dones.len()];
    masked_envelope_targets(q_next, preferences, rewards, dones, &all, n_actions, gamma)
}

/// [`envelope_targets`] with the envelope's max taken over the actions the shield
/// allowed in s' only (`next_masks`, one bit per action and transition).
pub(crate) fn masked_envelope_targets(
    q_next: &[f32],
    preferences: &[[f32; 2]],
    rewards: &[[f32; 2]],
    dones: &[bool],
    next_masks: &[u32],
    n_actions: usize,
    gamma: f32,
) -> Vec<[f32; 2]> {
    let per = preferences.len() * n_actions * OBJECTIVES;
    assert_eq!(
        q_next.len(),
        rewards.len() * per,
        "q_next has the wrong size"
    );
    assert_eq!(dones.len(), rewards.len(), "one done flag per transition");
    let mut out = Vec::with_capacity(rewards.len() * preferences.len());
    for (j, (r, &done)) in rewards.iter().zip(dones).enumerate() {
        let block = &q_next[j * per..(j + 1) * per];
        for w in preferences {
            let mut best = [0.0f32; OBJECTIVES];
            if !done {
                let mut best_score = f32::NEG_INFINITY;
                let allowed = allowed_actions(next_masks[j], n_actions);
                for (c, q) in block.chunks_exact(OBJECTIVES).enumerate() {
                    if !allowed.contains(&(c % n_actions)) {
                        continue;
                    }
                    let score = w[0] * q[0] + w[1] * q[1];
                    if score > best_score {
                        best_score = score;
                        best = [q[0], q[1]];
                    }
                }
            }
            out.push([r[0] + gamma * best[0], r[1] + gamma * best[1]]);
        }
    }
    out
}

impl GradientLearner for EnvelopePolicy {
    fn core_mut(&mut self) -> &mut Core {
        &mut self.core
    }

    fn gradient_step(&mut self) -> Result<f64, RlError> {
        self.update()
    }
}

impl Policy for EnvelopePolicy {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn begin_episode(&mut self, _episode: u64, _seed: u64) {
        self.core.begin_episode();
        self.episode_preferences.clear();
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        let states = self.core.states(observation);
        self.core.before_decide(observation, &states);
        let prefs: Vec<[f32; OBJECTIVES]> = observation
            .uavs
            .iter()
            .map(|u| self.preference_of(u.key))
            .collect();
        let masks = self.core.masks(observation);
        let actions = self.core.select(states.len(), &masks, |core| {
            let q = forward_with(core, &states, &prefs)?;
            // Scalarise each row's vector Q-values with that row's preference.
            Ok(q.chunks_exact(OBJECTIVES)
                .enumerate()
                .map(|(k, q)| {
                    let w = prefs[k / core.n_actions];
                    w[0] * q[0] + w[1] * q[1]
                })
                .collect())
        })?;
        let joint = actions
            .iter()
            .map(|&a| JointAction::from_index(a as usize))
            .collect();
        self.core.after_decide(observation, states, &actions);
        Ok(joint)
    }

    fn feedback(
        &mut self,
        _observation: &Observation,
        feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        self.core.absorb(feedback);
        Ok(self.learn()?)
    }
}

impl Trainable for EnvelopePolicy {
    fn set_training(&mut self, training: bool) {
        self.core.training = training;
        self.core.begin_episode();
        self.episode_preferences.clear();
    }

    fn is_training(&self) -> bool {
        self.core.training
    }

    fn episodes_done(&self) -> u64 {
        self.core.counters.episodes
    }

    fn stats(&self) -> TrainStats {
        self.core.stats()
    }

    fn save_checkpoint(&self, dir: &Path) -> Result<(), RlError> {
        self.core.save(dir, Self::NAME, &self.config)
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), RlError> {
        self.core.load(dir, Self::NAME, &self.config)
    }
}
