//! Hyper-parameters of the RL baselines, as they appear in a scenario or CLI config file.
//!
//! Defaults are sized for the seed paper's setting: 30-step episodes with 5-40 UAVs, i.e.
//! 150-1200 transitions per episode once every UAV's experience lands in the shared buffer.
//! With `learn_every = 4` that is 40-300 updates per episode; exploration decays over the
//! first ~200 episodes of a 20-UAV run.

use serde::{Deserialize, Serialize};

use super::RlError;
use crate::encoder::RlEncoder;
use crate::features::DEFAULT_NEIGHBOURS;

/// Which actions a DDQN head chooses among.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActionSpace {
    /// All 15 joint actions (5 transport × 3 telecom), as the plain DDQN baseline.
    #[default]
    Joint,
    /// Only the 3 telecom actions; transport is left IDLE for a caller to override
    /// (the LLM+DDQN baseline's telecom head).
    Telecom,
}

impl ActionSpace {
    /// Number of discrete actions.
    pub fn count(self) -> usize {
        match self {
            ActionSpace::Joint => crate::JointAction::COUNT,
            ActionSpace::Telecom => channel::TelecomAction::ALL.len(),
        }
    }
}

/// What a transition cut short by the end of an episode (the step limit, or another
/// UAV's collision under `end_on_collision = "any"`) stores as its successor. A UAV's own
/// collision (or arrival) is terminal either way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Truncation {
    /// Nothing: the transition is terminal (no bootstrap), as the results made on the
    /// old traffic were trained. The state holds no time feature, so this teaches the net
    /// that the world can end at any step.
    Terminal,
    /// The UAV's state after the last step: the target bootstraps from it, as for any
    /// other step (the time-limit correction of Pardo et al., 2018; what SB3 does).
    #[default]
    Bootstrap,
}

/// How the ε-greedy draw is shared among the UAVs of one decision step (they share one
/// network, so a step is one batch of rows).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Exploration {
    /// ε is the chance that a step holds a random action at all: each of the N UAVs of
    /// the step explores on its own draw with 1 − (1 − ε)^(1/N). With ε per UAV (`per_uav`),
    /// 40 UAVs at ε = 0.05 put a random action into 87% of the steps and the first
    /// collision ends the episode, so dense training measures exploration crashes; here a
    /// step explores as often at 40 UAVs as at 1, about one random action at a time.
    #[default]
    Swarm,
    /// Each UAV explores on its own draw with ε, as the results made on the old traffic
    /// were trained.
    PerUav,
    /// One draw per step: with probability ε every UAV acts at random, otherwise every
    /// UAV acts greedily. Late in training whole episodes are then played greedily, so
    /// the replay holds the joint states the greedy policy reaches. This is what SB3's
    /// DQN does over a vectorised env, whose slots the cross-check makes the UAVs.
    PerStep,
}

/// Which network picks the successor's action a' in the TD target r + γ·Q_target(s', a').
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NextActionBy {
    /// The online net (Double DQN, van Hasselt et al. 2016): the baseline as named.
    #[default]
    Online,
    /// The target net itself, a' = argmax Q_target(s', ·) (DQN, Mnih et al. 2015), as
    /// Stable-Baselines3's DQN does; kept for the cross-check against SB3's DQN.
    Target,
}

/// Double DQN baseline (`ddqn`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DdqnConfig {
    /// State encoder of the network input (see [`crate::encoder`]); `neighbours` is its M1.
    pub encoder: String,
    /// Nearest neighbours M1 in the state vector (fixes the network's input size).
    pub neighbours: usize,
    /// Hidden layer widths of the MLP.
    pub hidden: Vec<usize>,
    /// Adam learning rate.
    pub lr: f64,
    /// Adam first-moment decay.
    pub adam_beta1: f64,
    /// Adam second-moment decay.
    pub adam_beta2: f64,
    /// Adam denominator floor.
    pub adam_eps: f64,
    /// Discount factor; 0.95 gives a ~20-step horizon, close to the 30-step episodes.
    pub gamma: f64,
    /// Transitions per gradient update.
    pub batch_size: usize,
    /// Replay buffer size in transitions (~80 episodes of 20 UAVs).
    pub replay_capacity: usize,
    /// Transitions collected before the first update.
    pub warmup: usize,
    /// Transitions collected per gradient update (UAV-count independent replay ratio).
    pub learn_every: usize,
    /// Updates taken together each time `learn_every` transitions are in, as SB3's
    /// `gradient_steps`: `learn_every = 20` with 5 keeps the rate of 4 but in SB3's bursts.
    pub gradient_steps: usize,
    /// Gradient updates between copies of the online net into the target net.
    pub target_sync_every: u64,
    /// Exploration rate at the first training decision.
    pub epsilon_start: f64,
    /// Exploration rate after the decay.
    pub epsilon_end: f64,
    /// Training decision steps (calls to `decide`) over which ε decays linearly.
    pub epsilon_decay_steps: u64,
    /// Whether the UAVs of a step explore on one ε draw or each on its own.
    pub exploration: Exploration,
    /// Huber loss transition point between quadratic and linear.
    pub huber_delta: f64,
    /// Global gradient L2-norm cap; 0 disables clipping.
    pub max_grad_norm: f64,
    /// Successor of a transition the episode's end cut short (see [`Truncation`]).
    pub truncation: Truncation,
    /// Which net picks a' in the TD target (see [`NextActionBy`]).
    pub next_action_by: NextActionBy,
    /// Weights of (transport, telecom) reward in the scalar reward; (1, 1) is r_tran + r_tele.
    pub reward_weights: [f64; 2],
    /// Joint actions, or telecom only for the LLM+DDQN hybrid.
    pub action_space: ActionSpace,
    /// Seed of initial weights, exploration and replay sampling.
    pub seed: u64,
}

impl Default for DdqnConfig {
    fn default() -> Self {
        DdqnConfig {
            encoder: RlEncoder::NAME.to_string(),
            neighbours: DEFAULT_NEIGHBOURS,
            hidden: vec![64, 64],
            lr: 5e-4,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            gamma: 0.95,
            batch_size: 64,
            replay_capacity: 50_000,
            warmup: 1_000,
            learn_every: 4,
            gradient_steps: 1,
            target_sync_every: 250,
            epsilon_start: 1.0,
            epsilon_end: 0.05,
            epsilon_decay_steps: 6_000,
            exploration: Exploration::Swarm,
            huber_delta: 1.0,
            max_grad_norm: 10.0,
            truncation: Truncation::Bootstrap,
            next_action_by: NextActionBy::Online,
            reward_weights: [1.0, 1.0],
            action_space: ActionSpace::Joint,
            seed: 0,
        }
    }
}

/// Envelope multi-objective Q-learning baseline (`envelope`), objectives (transport, telecom).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvelopeConfig {
    /// State encoder of the network input (see [`crate::encoder`]); `neighbours` is its M1.
    pub encoder: String,
    /// Nearest neighbours M1 in the state vector (fixes the network's input size).
    pub neighbours: usize,
    /// Hidden layer widths of the MLP.
    pub hidden: Vec<usize>,
    /// Adam learning rate.
    pub lr: f64,
    /// Adam first-moment decay.
    pub adam_beta1: f64,
    /// Adam second-moment decay.
    pub adam_beta2: f64,
    /// Adam denominator floor.
    pub adam_eps: f64,
    /// Discount factor.
    pub gamma: f64,
    /// Transitions per gradient update (each paired with every sampled preference).
    pub batch_size: usize,
    /// Replay buffer size in transitions.
    pub replay_capacity: usize,
    /// Transitions collected before the first update.
    pub warmup: usize,
    /// Transitions collected per gradient update.
    pub learn_every: usize,
    /// Updates taken together each time `learn_every` transitions are in (SB3's
    /// `gradient_steps`).
    pub gradient_steps: usize,
    /// Gradient updates between copies of the online net into the target net.
    pub target_sync_every: u64,
    /// Exploration rate at the first training decision.
    pub epsilon_start: f64,
    /// Exploration rate after the decay.
    pub epsilon_end: f64,
    /// Training decision steps over which ε decays linearly.
    pub epsilon_decay_steps: u64,
    /// Whether the UAVs of a step explore on one ε draw or each on its own.
    pub exploration: Exploration,
    /// Global gradient L2-norm cap; 0 disables clipping.
    pub max_grad_norm: f64,
    /// Successor of a transition the episode's end cut short (see [`Truncation`]).
    pub truncation: Truncation,
    /// Preference vectors N_ω sampled per update; the envelope maximises over them.
    pub preferences_per_update: usize,
    /// Homotopy weight λ of the scalarised loss at the first update.
    pub lambda_start: f64,
    /// λ after annealing, towards the scalarised loss. 0.5 is ours: Yang et al. (2019)
    /// anneal to 1, and at 40 UAVs λ = 1 unlearned every seed's policy once it was reached
    /// (results/envelope-lambda: last greedy evaluations 0.21 of the best on the way,
    /// against 0.5's and 0's 0.83 and more).
    pub lambda_end: f64,
    /// Updates over which λ anneals linearly (matches the ε decay at 20 UAVs).
    pub lambda_anneal_updates: u64,
    /// Preference (transport, telecom) used when not training; normalised onto the simplex.
    pub eval_preference: [f64; 2],
    /// Seed of initial weights, exploration, preferences and replay sampling.
    pub seed: u64,
}

impl Default for EnvelopeConfig {
    fn default() -> Self {
        let base = DdqnConfig::default();
        EnvelopeConfig {
            encoder: base.encoder,
            neighbours: base.neighbours,
            hidden: base.hidden,
            lr: base.lr,
            adam_beta1: base.adam_beta1,
            adam_beta2: base.adam_beta2,
            adam_eps: base.adam_eps,
            gamma: base.gamma,
            batch_size: base.batch_size,
            replay_capacity: base.replay_capacity,
            warmup: base.warmup,
            learn_every: base.learn_every,
            gradient_steps: base.gradient_steps,
            target_sync_every: base.target_sync_every,
            epsilon_start: base.epsilon_start,
            epsilon_end: base.epsilon_end,
            epsilon_decay_steps: base.epsilon_decay_steps,
            exploration: base.exploration,
            max_grad_norm: base.max_grad_norm,
            truncation: base.truncation,
            preferences_per_update: 8,
            lambda_start: 0.0,
            lambda_end: 0.5,
            lambda_anneal_updates: 30_000,
            eval_preference: [0.5, 0.5],
            seed: base.seed,
        }
    }
}

/// The hyper-parameters both learners share, checked once.
#[derive(Clone, Debug)]
pub(crate) struct LearnerParams {
    pub encoder: String,
    pub neighbours: usize,
    pub hidden: Vec<usize>,
    pub adam: AdamParams,
    pub gamma: f32,
    pub batch_size: usize,
    pub replay_capacity: usize,
    pub warmup: usize,
    pub learn_every: usize,
    pub gradient_steps: usize,
    pub target_sync_every: u64,
    pub epsilon_start: f64,
    pub epsilon_end: f64,
    pub epsilon_decay_steps: u64,
    pub exploration: Exploration,
    pub max_grad_norm: f64,
    pub truncation: Truncation,
    pub seed: u64,
}

/// Adam's hyper-parameters.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AdamParams {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
}

impl LearnerParams {
    /// ε after `decisions` training decisions.
    pub fn epsilon(&self, decisions: u64) -> f64 {
        if self.epsilon_decay_steps == 0 {
            return self.epsilon_end;
        }
        let frac = (decisions as f64 / self.epsilon_decay_steps as f64).min(1.0);
        self.epsilon_start + frac * (self.epsilon_end - self.epsilon_start)
    }

    fn validate(&self) -> Result<(), RlError> {
        let bad = |msg: String| Err(RlError::InvalidConfig(msg));
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return bad(format!(
                "hidden must be non-empty positive widths, got {:?}",
                self.hidden
            ));
        }
        let a = self.adam;
        if !(a.lr.is_finite() && a.lr > 0.0) {
            return bad(format!("lr must be positive, got {}", a.lr));
        }
        if !(0.0..1.0).contains(&a.beta1) || !(0.0..1.0).contains(&a.beta2) {
            return bad(format!(
                "adam betas must be in [0, 1), got {} and {}",
                a.beta1, a.beta2
            ));
        }
        if !(a.eps.is_finite() && a.eps > 0.0) {
            return bad(format!("adam_eps must be positive, got {}", a.eps));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad(format!("gamma must be in [0, 1], got {}", self.gamma));
        }
        if self.batch_size == 0
            || self.learn_every == 0
            || self.gradient_steps == 0
            || self.target_sync_every == 0
        {
            return bad(
                "batch_size, learn_every, gradient_steps and target_sync_every must be at least 1"
                    .into(),
            );
        }
        if self.replay_capacity < self.batch_size {
            return bad(format!(
                "replay_capacity {} is smaller than batch_size {}",
                self.replay_capacity, self.batch_size
            ));
        }
        for (name, eps) in [
            ("epsilon_start", self.epsilon_start),
            ("epsilon_end", self.epsilon_end),
        ] {
            if !(0.0..=1.0).contains(&eps) {
                return bad(format!("{name} must be in [0, 1], got {eps}"));
            }
        }
        if !(self.max_grad_norm.is_finite() && self.max_grad_norm >= 0.0) {
            return bad(format!(
                "max_grad_norm must be >= 0, got {}",
                self.max_grad_norm
            ));
        }
        Ok(())
    }
}

impl DdqnConfig {
    /// Checks ranges and returns the shared learner parameters.
    pub(crate) fn params(&self) -> Result<LearnerParams, RlError> {
        let p = LearnerParams {
            encoder: self.encoder.clone(),
            neighbours: self.neighbours,
            hidden: self.hidden.clone(),
            adam: AdamParams {
                lr: self.lr,
                beta1: self.adam_beta1,
                beta2: self.adam_beta2,
                eps: self.adam_eps,
            },
            gamma: self.gamma as f32,
            batch_size: self.batch_size,
            replay_capacity: self.replay_capacity,
            warmup: self.warmup,
            learn_every: self.learn_every,
            gradient_steps: self.gradient_steps,
            target_sync_every: self.target_sync_every,
            epsilon_start: self.epsilon_start,
            epsilon_end: self.epsilon_end,
            epsilon_decay_steps: self.epsilon_decay_steps,
            exploration: self.exploration,
            max_grad_norm: self.max_grad_norm,
            truncation: self.truncation,
            seed: self.seed,
        };
        p.validate()?;
        if !(self.huber_delta.is_finite() && self.huber_delta > 0.0) {
            return Err(RlError::InvalidConfig(format!(
                "huber_delta must be positive, got {}",
                self.huber_delta
            )));
        }
        if !self.reward_weights.iter().all(|w| w.is_finite()) {
            return Err(RlError::InvalidConfig(
                "reward_weights must be finite".into(),
            ));
        }
        Ok(p)
    }
}

impl EnvelopeConfig {
    /// Checks ranges and returns the shared learner parameters.
    pub(crate) fn params(&self) -> Result<LearnerParams, RlError> {
        let p = LearnerParams {
            encoder: self.encoder.clone(),
            neighbours: self.neighbours,
            hidden: self.hidden.clone(),
            adam: AdamParams {
                lr: self.lr,
                beta1: self.adam_beta1,
                beta2: self.adam_beta2,
                eps: self.adam_eps,
            },
            gamma: self.gamma as f32,
            batch_size: self.batch_size,
            replay_capacity: self.replay_capacity,
            warmup: self.warmup,
            learn_every: self.learn_every,
            gradient_steps: self.gradient_steps,
            target_sync_every: self.target_sync_every,
            epsilon_start: self.epsilon_start,
            epsilon_end: self.epsilon_end,
            epsilon_decay_steps: self.epsilon_decay_steps,
            exploration: self.exploration,
            max_grad_norm: self.max_grad_norm,
            truncation: self.truncation,
            seed: self.seed,
        };
        p.validate()?;
        let bad = |msg: String| Err(RlError::InvalidConfig(msg));
        if self.preferences_per_update == 0 {
            return bad("preferences_per_update must be at least 1".into());
        }
        for (name, l) in [
            ("lambda_start", self.lambda_start),
            ("lambda_end", self.lambda_end),
        ] {
            if !(0.0..=1.0).contains(&l) {
                return bad(format!("{name} must be in [0, 1], got {l}"));
            }
        }
        normalise_preference(self.eval_preference)?;
        Ok(p)
    }

    /// Homotopy weight λ after `updates` gradient updates.
    pub(crate) fn lambda(&self, updates: u64) -> f64 {
        if self.lambda_anneal_updates == 0 {
            return self.lambda_end;
        }
        let frac = (updates as f64 / self.lambda_anneal_updates as f64).min(1.0);
        self.lambda_start + frac * (self.lambda_end - self.lambda_start)
    }
}

/// A non-negative preference scaled onto the simplex.
pub(crate) fn normalise_preference(w: [f64; 2]) -> Result<[f32; 2], RlError> {
    let sum = w[0] + w[1];
    if !(w.iter().all(|x| x.is_finite() && *x >= 0.0) && sum > 0.0) {
        return Err(RlError::InvalidConfig(format!(
            "a preference needs non-negative weights with a positive sum, got {w:?}"
        )));
    }
    Ok([(w[0] / sum) as f32, (w[1] / sum) as f32])
}
