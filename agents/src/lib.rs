//! Policies that drive skylane's UAVs, and the seam they plug into.
//!
//! A [`Policy`] sees one [`Observation`] of every controlled UAV per decision step and
//! returns one [`JointAction`] per UAV: a transport action (highway-env's meta-actions)
//! and a telecom action (the seed paper's base-station policies t1/t2/t3). The HAPS
//! meta-controller decides on its own, slower timescale through [`Policy::meta_decide`].
//!
//! The trait is synchronous on purpose: the control loop must have every decision before
//! it advances SUMO. Policies that wait on the network (LLM agents) fan their requests
//! out concurrently inside `decide` and return when all have answered or timed out.

mod action;
mod builtin;
pub mod features;
pub mod llm;
mod llm_agents;
mod llm_ddqn;
mod meta;
mod observation;
pub mod rl;
mod stats;

pub use action::{JointAction, TransportAction};
pub use builtin::{BUILTIN_POLICIES, RandomPolicy, RuleConfig, RulePolicy, SumoPolicy, builtin};
pub use channel::{HapsCommand, TelecomAction};
pub use llm_agents::{DecisionRecord, LlmAgentsConfig, LlmMeta, LlmUavPolicy, RawExchange};
pub use llm_ddqn::LlmDdqnPolicy;
pub use meta::{Hierarchical, MetaController, RuleMeta, RuleMetaConfig};
pub use observation::{HapsObservation, Observation, RadioObservation, UavObservation};
pub use stats::percentile;

/// What a policy learns from after each step, one entry per UAV in observation order.
#[derive(Clone, Debug, Default)]
pub struct StepFeedback {
    /// Transport reward of each UAV (seed paper eq. 14).
    pub transport_rewards: Vec<f64>,
    /// Telecom reward of each UAV (seed paper eq. 15).
    pub telecom_rewards: Vec<f64>,
    /// Whether each UAV collided during the step.
    pub collided: Vec<bool>,
    /// HAPS meta reward of the step (seed paper eq. 13).
    pub meta_reward: f64,
    /// Whether the episode ended with this step.
    pub done: bool,
}

/// A controller of the UAV swarm.
pub trait Policy {
    /// Name used on the command line and in traces.
    fn name(&self) -> &str;

    /// False for the SUMO reference: skylane then sends no commands at all and leaves
    /// SUMO's own car-following and lane-change models in charge.
    fn controls_motion(&self) -> bool {
        true
    }

    /// Called before each episode with the episode's seed.
    fn begin_episode(&mut self, _episode: u64, _seed: u64) {}

    /// One joint action per UAV, in the order of `observation.uavs`.
    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>>;

    /// The HAPS meta-controller's command, asked every K decision steps before `decide`.
    fn meta_decide(&mut self, _observation: &Observation) -> anyhow::Result<HapsCommand> {
        Ok(HapsCommand::Idle)
    }

    /// Rewards and outcomes of the step just taken.
    fn feedback(&mut self, _observation: &Observation, _feedback: &StepFeedback) {}

    /// LLM decisions made since the last call, for the traces (empty for other policies).
    fn take_decisions(&mut self) -> Vec<DecisionRecord> {
        Vec::new()
    }
}
