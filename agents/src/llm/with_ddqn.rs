//! The seed paper's `LLM+DDQN` baseline (after Yan et al. 2025): an LLM agent per UAV
//! chooses the transport action, a DDQN chooses the telecom action.
//!
//! The LLM side is [`LlmUavPolicy`] unchanged (same client, prompts and memory as
//! `llm-llm`); its telecom answer is discarded, and its memory stores the executed joint
//! action judged by the transport reward alone. The DDQN side is a [`DdqnPolicy`] over the
//! three telecom actions learning from the telecom reward alone, so each learner is scored
//! on what it controls. There is no HAPS meta-controller, as in the `ddqn` baseline.

use std::path::Path;

use crate::llm::agents::{LlmAgentsConfig, LlmUavPolicy};
use crate::rl::{ActionSpace, DdqnConfig, DdqnPolicy, RlError, TrainStats, Trainable};
use crate::{DecisionLog, JointAction, Observation, Policy, StepFeedback};

/// LLM transport decisions with a DDQN telecom head; see the module docs.
pub struct LlmDdqnPolicy {
    llm: LlmUavPolicy,
    telecom: DdqnPolicy,
}

impl LlmDdqnPolicy {
    /// Name on the command line and in checkpoints.
    pub const NAME: &'static str = "llm-ddqn";

    /// Connects the LLM agents and builds the telecom DDQN from `ddqn` with its action
    /// space set to telecom and its reward to telecom only, whatever `ddqn` says.
    pub fn new(
        llm: &LlmAgentsConfig,
        mut ddqn: DdqnConfig,
        keep_raw: bool,
    ) -> anyhow::Result<LlmDdqnPolicy> {
        ddqn.action_space = ActionSpace::Telecom;
        ddqn.reward_weights = [0.0, 1.0];
        Ok(LlmDdqnPolicy {
            llm: LlmUavPolicy::new(llm, keep_raw)?.judged_on_transport(),
            telecom: DdqnPolicy::new(ddqn)?.renamed(Self::NAME),
        })
    }
}

impl Policy for LlmDdqnPolicy {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn begin_episode(&mut self, episode: u64, seed: u64) {
        self.llm.begin_episode(episode, seed);
        self.telecom.begin_episode(episode, seed);
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        let transport = self.llm.decide(observation)?;
        let telecom = self.telecom.decide(observation)?;
        let telecom: Vec<_> = telecom.iter().map(|a| a.telecom).collect();
        self.llm.executed_telecom(observation, &telecom);
        Ok(transport
            .iter()
            .zip(telecom)
            .map(|(llm, telecom)| JointAction {
                transport: llm.transport,
                telecom,
            })
            .collect())
    }

    fn feedback(
        &mut self,
        observation: &Observation,
        feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        self.llm.feedback(observation, feedback)?;
        self.telecom.feedback(observation, feedback)
    }

    fn decision_log(&mut self) -> Option<&mut dyn DecisionLog> {
        self.llm.decision_log()
    }
}

/// Training trains the telecom DDQN; the LLM side learns through its memory either way.
impl Trainable for LlmDdqnPolicy {
    fn set_training(&mut self, training: bool) {
        self.telecom.set_training(training);
    }

    fn is_training(&self) -> bool {
        self.telecom.is_training()
    }

    fn episodes_done(&self) -> u64 {
        self.telecom.episodes_done()
    }

    fn stats(&self) -> TrainStats {
        self.telecom.stats()
    }

    fn save_checkpoint(&self, dir: &Path) -> Result<(), RlError> {
        self.telecom.save_checkpoint(dir)
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), RlError> {
        self.telecom.load_checkpoint(dir)
    }
}
