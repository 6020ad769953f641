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
pub mod encoder;
pub mod features;
pub mod llm;
mod meta;
mod observation;
pub mod rl;
mod rules;
mod stats;

pub use action::{ActionMask, JointAction, TransportAction};
pub use channel::{HapsCommand, TelecomAction, UavKey};
pub use encoder::{EncoderError, StateEncoder, build_encoder};
pub use llm::agents::{
    DecisionLevel, DecisionRecord, LlmAgentsConfig, LlmMeta, LlmUavPolicy, RawExchange,
};
pub use llm::with_ddqn::LlmDdqnPolicy;
pub use meta::{Hierarchical, MetaController, RuleMeta, RuleMetaConfig};
pub use observation::{HapsObservation, Observation, RadioObservation, UavObservation};
pub use rules::{RandomPolicy, RuleConfig, RulePolicy, SumoPolicy};
pub use stats::percentile;

/// What one UAV got out of the step just taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UavOutcome {
    /// The UAV, as in the observation the step was decided on.
    pub key: UavKey,
    /// Transport reward (seed paper eq. 14).
    pub transport_reward: f64,
    /// Telecom reward (seed paper eq. 15).
    pub telecom_reward: f64,
    /// Whether the UAV collided during the step.
    pub collided: bool,
}

/// What a policy learns from after each step.
#[derive(Clone, Debug, Default)]
pub struct StepFeedback {
    /// One outcome per UAV of the observation, in observation order.
    pub uavs: Vec<UavOutcome>,
    /// HAPS meta reward of the step (seed paper eq. 13).
    pub meta_reward: f64,
    /// Whether the episode ended with this step.
    pub done: bool,
    /// When `done`: every UAV still flying after the last step, observed once more, so a
    /// learner can bootstrap the transitions the step limit (or another UAV's collision)
    /// cut short instead of calling them terminal.
    pub final_observation: Option<Observation>,
}

impl StepFeedback {
    /// The outcome of UAV `key`, if it was part of the step.
    pub fn outcome(&self, key: UavKey) -> Option<&UavOutcome> {
        self.uavs.iter().find(|o| o.key == key)
    }
}

/// A source of LLM decision records for the traces.
pub trait DecisionLog {
    /// Decisions made since the last call, oldest first.
    fn take_decisions(&mut self) -> Vec<DecisionRecord>;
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

    /// Whether skylane commands this UAV (SUMO id `id`); a UAV it does not command is left
    /// to SUMO's own models. Every UAV or none, unless a policy mixes the two (the Python
    /// ego env flying its ego among SUMO-driven UAVs).
    fn controls_uav(&self, _id: &str) -> bool {
        self.controls_motion()
    }

    /// Called before each episode with the episode's seed.
    fn begin_episode(&mut self, _episode: u64, _seed: u64) {}

    /// One joint action per UAV, in the order of `observation.uavs`.
    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>>;

    /// The HAPS meta-controller's command, asked every K decision steps before `decide`.
    fn meta_decide(&mut self, _observation: &Observation) -> anyhow::Result<HapsCommand> {
        Ok(HapsCommand::Idle)
    }

    /// Rewards and outcomes of the step just taken; an error (e.g. an experience memory
    /// that cannot be written) stops the run.
    fn feedback(
        &mut self,
        _observation: &Observation,
        _feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        Ok(())
    }

    /// Where the policy's decision records come from, for policies that keep them.
    fn decision_log(&mut self) -> Option<&mut dyn DecisionLog> {
        None
    }
}
