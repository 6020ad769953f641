//! The `ddqn` baseline: Double DQN (van Hasselt, Guez & Silver, 2016) over the joint
//! action space, with one network shared by every UAV.
//!
//! The UAVs are homogeneous agents (same dynamics, same reward, same action set), so one
//! set of parameters serves them all: each UAV feeds its own state vector through the
//! shared network, and every UAV's experience lands in the one replay buffer. This is
//! parameter sharing, not a centralised controller: no UAV sees another's action.

use std::path::Path;

use candle_core::{DType, Tensor};

use super::config::{ActionSpace, DdqnConfig, NextActionBy};
use super::core::{Core, GradientLearner, masked_argmax};
use super::net::DEVICE;
use super::replay::{Batch, OBJECTIVES};
use super::{RlError, TrainStats, Trainable};
use crate::{JointAction, Observation, Policy, StepFeedback, TelecomAction, TransportAction};

/// Double DQN policy; see the module docs for parameter sharing across UAVs.
pub struct DdqnPolicy {
    config: DdqnConfig,
    core: Core,
    /// Name in traces and checkpoints: `ddqn`, or the hybrid that embeds this network.
    name: &'static str,
}

impl DdqnPolicy {
    /// Name on the command line and in checkpoints.
    pub const NAME: &'static str = "ddqn";

    /// A fresh, untrained policy in training mode.
    pub fn new(config: DdqnConfig) -> Result<DdqnPolicy, RlError> {
        let params = config.params()?;
        let core = Core::new(params, config.action_space.count(), 1, 0)?;
        Ok(DdqnPolicy {
            config,
            core,
            name: Self::NAME,
        })
    }

    /// The same learner under another name, for a hybrid that embeds it (`llm-ddqn`):
    /// its checkpoints then carry that name, so neither kind loads into the other.
    pub fn renamed(mut self, name: &'static str) -> DdqnPolicy {
        self.name = name;
        self
    }

    /// The hyper-parameters this policy runs with.
    pub fn config(&self) -> &DdqnConfig {
        &self.config
    }

    /// Online-network Q-values of every UAV in `observation` (one row per UAV).
    pub fn q_values(&self, observation: &Observation) -> Result<Vec<Vec<f32>>, RlError> {
        let states = self.core.states(observation);
        let n = states.len();
        let q = forward_with(&self.core, &states)?;
        Ok(q.chunks(self.core.n_actions)
            .take(n)
            .map(<[f32]>::to_vec)
            .collect())
    }

    fn to_joint(&self, action: u32) -> JointAction {
        match self.config.action_space {
            ActionSpace::Joint => JointAction::from_index(action as usize),
            ActionSpace::Telecom => JointAction {
                transport: TransportAction::Idle,
                telecom: TelecomAction::ALL[action as usize % TelecomAction::ALL.len()],
            },
        }
    }

    /// One gradient step on a uniformly drawn replay mini-batch; returns the Huber loss.
    fn update(&mut self) -> Result<f64, RlError> {
        let core = &mut self.core;
        let batch = core.replay.sample(&mut core.rng, core.p.batch_size);
        self.update_on(batch)
    }

    /// One gradient step on `batch`; returns the Huber loss.
    fn update_on(&mut self, batch: Batch) -> Result<f64, RlError> {
        let core = &mut self.core;
        let b = batch.actions.len();
        let a = core.n_actions;
        let next = Core::matrix(batch.next_states, b)?;
        let q_next_target: Vec<f32> = core.target.forward(&next)?.flatten_all()?.to_vec1()?;
        let q_next_online: Vec<f32>;
        let q_next_chooser = match self.config.next_action_by {
            NextActionBy::Online => {
                q_next_online = core.online.forward(&next)?.flatten_all()?.to_vec1()?;
                &q_next_online
            }
            NextActionBy::Target => &q_next_target,
        };
        let w = self.config.reward_weights.map(|x| x as f32);
        let rewards: Vec<f32> = batch
            .rewards
            .iter()
            .map(|r: &[f32; OBJECTIVES]| w[0] * r[0] + w[1] * r[1])
            .collect();
        let y = td_targets(
            q_next_chooser,
            &q_next_target,
            &rewards,
            &batch.dones,
            &batch.next_masks,
            a,
            core.p.gamma,
        );
        let y = Tensor::from_vec(y, b, &DEVICE)?;
        let actions = Tensor::from_vec(batch.actions, (b, 1), &DEVICE)?;
        let q = core
            .online
            .forward(&Core::matrix(batch.states, b)?)?
            .gather(&actions, 1)?
            .squeeze(1)?;
        let loss = huber(&(q - y)?, self.config.huber_delta)?;
        let grads = loss.backward()?;
        core.adam.step(&core.online, &grads, core.p.max_grad_norm)?;
        Ok(f64::from(loss.to_dtype(DType::F32)?.to_scalar::<f32>()?))
    }

    /// One gradient step on the replay rows `rows`, in storage order as a checkpoint's
    /// `replay.*` arrays hold them, then the target sync when due; returns the Huber loss.
    /// This is how `scripts/sb3_update_check.py` feeds our learner and SB3's DQN the same
    /// mini-batches; training draws its own batches at each `feedback`.
    pub fn update_on_rows(&mut self, rows: &[usize]) -> Result<f64, RlError> {
        let stored = self.core.replay.len();
        if let Some(&row) = rows.iter().find(|&&row| row >= stored) {
            return Err(RlError::ReplayRow { row, stored });
        }
        let loss = self.update_on(self.core.replay.gather(rows))?;
        self.core.count_update(loss)?;
        Ok(loss)
    }
}

/// Mean Huber loss of residuals `d`: ½d² inside ±δ, δ(|d| − ½δ) outside, written as
/// ½q² + δ(|d| − q) with q = min(|d|, δ) so it stays one differentiable expression.
fn huber(d: &Tensor, delta: f64) -> Result<Tensor, RlError> {
    let abs = d.abs()?;
    let quad = abs.minimum(delta)?;
    let linear = (&abs - &quad)?;
    Ok(((quad.sqr()? * 0.5)? + (linear * delta)?)?.mean_all()?)
}

/// TD targets y = r + γ(1 − done)·Q_target(s', argmax_a Q_chooser(s', a)), the argmax
/// taken over the actions the shield allowed in s' (`next_masks`, bit per action). With
/// the online net as chooser this is Double DQN; with the target net, plain DQN.
/// Q arrays are row-major `[batch][action]`; the first action wins ties.
pub(crate) fn td_targets(
    q_next_chooser: &[f32],
    q_next_target: &[f32],
    rewards: &[f32],
    dones: &[bool],
    next_masks: &[u32],
    n_actions: usize,
    gamma: f32,
) -> Vec<f32> {
    rewards
        .iter()
        .zip(dones)
        .enumerate()
        .map(|(j, (&r, &done))| {
            if done {
                return r;
            }
            let row = j * n_actions..(j + 1) * n_actions;
            let best = masked_argmax(&q_next_chooser[row.clone()], next_masks[j]);
            r + gamma * q_next_target[row][best]
        })
        .collect()
}

impl GradientLearner for DdqnPolicy {
    fn core_mut(&mut self) -> &mut Core {
        &mut self.core
    }

    fn gradient_step(&mut self) -> Result<f64, RlError> {
        self.update()
    }
}

impl Policy for DdqnPolicy {
    fn name(&self) -> &str {
        self.name
    }

    fn begin_episode(&mut self, _episode: u64, _seed: u64) {
        self.core.begin_episode();
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        let states = self.core.states(observation);
        self.core.before_decide(observation, &states);
        let n = states.len();
        let masks = self.core.masks(observation);
        let actions = self
            .core
            .select(n, &masks, |core| forward_with(core, &states))?;
        let joint = actions.iter().map(|&a| self.to_joint(a)).collect();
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

/// Online Q-values of `states` through `core`'s network, row-major.
fn forward_with(core: &Core, states: &[Vec<f32>]) -> Result<Vec<f32>, RlError> {
    if states.is_empty() {
        return Ok(Vec::new());
    }
    let x = Core::matrix(states.concat(), states.len())?;
    Ok(core.online.forward(&x)?.flatten_all()?.to_vec1()?)
}

impl Trainable for DdqnPolicy {
    fn set_training(&mut self, training: bool) {
        self.core.training = training;
        self.core.begin_episode();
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
        self.core.save(dir, self.name, &self.config)
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), RlError> {
        self.core.load(dir, self.name, &self.config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn td_targets_by_hand_double_and_plain() {
        // Two transitions, three actions, γ = 0.5.
        // Row 0: the online net prefers action 2 (0.9); the target net values it at 4,
        //   so y = 1 + 0.5·4 = 3 (not 1 + 0.5·10 from the target's own max).
        // Row 1: terminal, y = r = −1.
        let online = [0.1, 0.2, 0.9, 5.0, 0.0, 0.0];
        let target = [10.0, 0.0, 4.0, 7.0, 7.0, 7.0];
        let all = [u32::MAX; 2];
        let y = td_targets(&online, &target, &[1.0, -1.0], &[false, true], &all, 3, 0.5);
        assert_eq!(y, vec![3.0, -1.0]);
        // Action 2 masked in s': the online net's best allowed is 1, valued 0 by the
        // target, so y = 1 + 0.5·0 = 1.
        let masked = [0b011, u32::MAX];
        let y = td_targets(
            &online,
            &target,
            &[1.0, -1.0],
            &[false, true],
            &masked,
            3,
            0.5,
        );
        assert_eq!(y, vec![1.0, -1.0]);
        // Plain DQN passes the target net as its own chooser: y = 1 + 0.5·10 = 6.
        let y = td_targets(&target, &target, &[1.0, -1.0], &[false, true], &all, 3, 0.5);
        assert_eq!(y, vec![6.0, -1.0]);
    }

    #[test]
    fn huber_matches_both_branches() {
        // δ = 1: d = 0.5 → 0.125; d = −3 → 1·(3 − 0.5) = 2.5; mean 1.3125.
        let d = Tensor::new(&[0.5f32, -3.0], &DEVICE).unwrap();
        let l = huber(&d, 1.0).unwrap().to_scalar::<f32>().unwrap();
        assert!((l - 1.3125).abs() < 1e-6, "{l}");
    }

    #[test]
    fn huber_gradient_is_the_residual_inside_and_its_sign_outside() {
        // PyTorch's smooth_l1 (β = 1) with mean reduction: ∂L/∂d = d/n inside ±1,
        // sign(d)/n outside.
        let d = candle_core::Var::new(&[0.5f32, -3.0, 0.25, 2.0], &DEVICE).unwrap();
        let grads = huber(d.as_tensor(), 1.0).unwrap().backward().unwrap();
        let g = grads.get(d.as_tensor()).unwrap().to_vec1::<f32>().unwrap();
        assert_eq!(g, vec![0.125, -0.25, 0.0625, 0.25]);
    }

    #[test]
    fn update_on_rows_checks_rows_counts_updates_and_syncs_the_target() {
        let config = DdqnConfig {
            target_sync_every: 2,
            ..DdqnConfig::default()
        };
        let mut p = DdqnPolicy::new(config).unwrap();
        let state = vec![0.5; p.core.state_len];
        for action in 0..3 {
            p.core
                .replay
                .push(&state, action, [1.0, 0.0], Some((&state, u32::MAX)));
        }
        let e = p.update_on_rows(&[0, 3]).unwrap_err();
        assert!(matches!(e, RlError::ReplayRow { row: 3, stored: 3 }), "{e}");
        let before = p.core.target.export().unwrap();
        p.update_on_rows(&[0, 1, 2]).unwrap();
        assert_eq!(p.core.counters.updates, 1);
        assert_eq!(p.core.target.export().unwrap(), before, "synced too early");
        p.update_on_rows(&[2, 2]).unwrap();
        assert_eq!(p.core.counters.updates, 2);
        assert_eq!(
            p.core.target.export().unwrap(),
            p.core.online.export().unwrap()
        );
        assert_ne!(p.core.online.export().unwrap(), before, "no step was taken");
    }
}
