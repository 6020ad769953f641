//! The seed paper's method as policies: an LLM agent per UAV choosing a joint action, and
//! an LLM meta-controller on the HAPS, both learning in context from an experience memory
//! of the most similar good and bad steps. Built from the pieces in [`crate::llm`].

use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use crate::encoder::{GridEncoder, HapsSummaryEncoder, StateEncoder, build_encoder};
use crate::llm::memory::{Experience, ExperienceMemory, MemoryConfig, Verdict};
use crate::llm::prompt::{
    Link, MetaPromptBuilder, MetaUavRow, MetaView, ObservationConfig, PromptConfig,
    UavPromptBuilder,
};
use crate::llm::{Decided, LlmClient, LlmConfig, MetaAction, UavDecision};
use crate::meta::MetaController;
use crate::{
    ActionMask, DecisionLog, HapsCommand, JointAction, Observation, Policy, StepFeedback,
    TelecomAction, UavKey,
};
use channel::StationKind;

/// Scenario section `[agents.llm]`: server, prompts, observation encoding and memory.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LlmAgentsConfig {
    /// The OpenAI-compatible server and request settings.
    pub client: LlmConfig,
    /// Where the prompt templates are and how examples are written.
    pub prompts: PromptConfig,
    /// How the UAV observation matrix is normalised and discretised.
    pub observation: ObservationConfig,
    /// Retrieval and good/bad classification of experiences.
    pub memory: MemoryConfig,
    /// UAV experience memory (JSON Lines); in RAM only when unset.
    pub uav_memory: Option<PathBuf>,
    /// Meta-controller experience memory (JSON Lines); in RAM only when unset.
    pub meta_memory: Option<PathBuf>,
    /// State encoder of the UAV memory (see [`crate::encoder`]), with `observation`'s
    /// bounds, levels and neighbours.
    pub uav_memory_encoder: String,
    /// State encoder of the meta-controller memory.
    pub meta_memory_encoder: String,
    /// Task priority shown for every UAV in the meta table (skylane has no task model).
    pub priority: u8,
}

impl Default for LlmAgentsConfig {
    fn default() -> Self {
        Self {
            client: LlmConfig::default(),
            prompts: PromptConfig::default(),
            observation: ObservationConfig::default(),
            memory: MemoryConfig::default(),
            uav_memory: None,
            meta_memory: None,
            uav_memory_encoder: GridEncoder::NAME.to_string(),
            meta_memory_encoder: HapsSummaryEncoder::NAME.to_string(),
            // The middle of the paper's 1 (mission-critical) to 5 (delay-tolerant) scale.
            priority: 3,
        }
    }
}

/// Which level of the hierarchy made a decision.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DecisionLevel {
    /// A UAV agent (written `uav`).
    Uav,
    /// The HAPS meta-controller (written `meta`).
    Meta,
}

/// One LLM decision, for the traces.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DecisionRecord {
    /// Who decided.
    pub level: DecisionLevel,
    /// The deciding UAV's key (none for the meta-controller); not part of the traces.
    #[serde(skip)]
    pub key: Option<UavKey>,
    /// The UAV's SUMO id (empty for the meta-controller).
    pub uav: String,
    /// The action taken (the fallback when the reply was unusable).
    pub action: String,
    /// Whether the reply was unusable and the safe default was used.
    pub fell_back: bool,
    /// Why it fell back (empty otherwise).
    pub reason: String,
    /// Time from the first attempt to the outcome (ms).
    pub latency_ms: f64,
    /// Time waiting for a free request slot (ms).
    pub queued_ms: f64,
    /// HTTP attempts.
    pub attempts: u32,
    /// Prompt tokens reported by the server.
    pub prompt_tokens: Option<u32>,
    /// Completion tokens reported by the server.
    pub completion_tokens: Option<u32>,
    /// Prompt tokens served from the server's cache.
    pub cached_tokens: Option<u32>,
    /// Prompt tokens the server processed anew (llama.cpp's own timing).
    pub uncached_tokens: Option<u32>,
    /// The reply came from the client's reply cache, without a request.
    pub from_cache: bool,
    /// The raw exchange, kept only with `--llm-log`: system and user prompt, reply.
    #[serde(skip)]
    pub raw: Option<RawExchange>,
}

/// A request and its reply as sent and received (never the API key).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RawExchange {
    /// Constant part of the prompt.
    pub system: String,
    /// Variable part of the prompt.
    pub user: String,
    /// The assistant's reply text, when one arrived.
    pub reply: Option<String>,
}

/// Who made a decision: the meta-controller or one UAV.
enum Decider<'a> {
    Meta,
    Uav { key: UavKey, id: &'a str },
}

fn record<T>(
    decider: Decider<'_>,
    action: String,
    decided: &Decided<T>,
    raw: Option<RawExchange>,
) -> DecisionRecord {
    let reply = decided.reply.as_ref();
    let (level, key, uav) = match decider {
        Decider::Meta => (DecisionLevel::Meta, None, String::new()),
        Decider::Uav { key, id } => (DecisionLevel::Uav, Some(key), id.to_string()),
    };
    DecisionRecord {
        level,
        key,
        uav,
        action,
        fell_back: decided.fell_back(),
        reason: decided
            .outcome
            .as_ref()
            .err()
            .map(|r| r.to_string())
            .unwrap_or_default(),
        latency_ms: decided.latency.as_secs_f64() * 1e3,
        queued_ms: decided.queued.as_secs_f64() * 1e3,
        attempts: decided.attempts,
        prompt_tokens: reply.and_then(|r| r.prompt_tokens),
        completion_tokens: reply.and_then(|r| r.completion_tokens),
        cached_tokens: reply.and_then(|r| r.cached_tokens),
        uncached_tokens: reply.and_then(|r| r.uncached_tokens),
        from_cache: reply.is_some_and(|r| r.from_cache),
        raw,
    }
}

/// A client with the runtime that drives it: the control loop is synchronous, the client
/// fans a step's requests out concurrently.
struct Connection {
    client: LlmClient,
    runtime: tokio::runtime::Runtime,
    keep_raw: bool,
}

impl Connection {
    fn new(config: &LlmConfig, keep_raw: bool) -> anyhow::Result<Self> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .context("cannot start the LLM client's runtime")?;
        let client = LlmClient::new(config.clone()).context("agents.llm.client")?;
        Ok(Self {
            client,
            runtime,
            keep_raw,
        })
    }

    /// Says once, as a warning, when the server's slots and `max_in_flight` differ: the UAV
    /// agents send a step's prompts together, so the two should match.
    fn warn_on_slot_mismatch(&self) {
        const PROBE: Duration = Duration::from_secs(2);
        let slots = self.runtime.block_on(self.client.server_slots(PROBE));
        if let Some(message) = self.client.slots_mismatch(slots) {
            tracing::warn!("{message}");
        }
    }
}

fn open_memory<A>(
    path: &Option<PathBuf>,
    config: &MemoryConfig,
) -> anyhow::Result<ExperienceMemory<A>>
where
    A: Serialize + serde::de::DeserializeOwned + Clone,
{
    let Some(path) = path else {
        return Ok(ExperienceMemory::in_memory(config.clone()));
    };
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create '{}'", parent.display()))?;
    }
    let (memory, report) = ExperienceMemory::open(path, config.clone())
        .with_context(|| format!("cannot open experience memory '{}'", path.display()))?;
    for rejected in &report.rejected {
        tracing::warn!(
            "{}:{}: skipped corrupt experience: {}",
            path.display(),
            rejected.line,
            rejected.reason
        );
    }
    Ok(memory)
}

/// Stores `experience`; a failed write names the memory file.
fn store<A>(
    memory: &mut ExperienceMemory<A>,
    experience: Experience<A>,
    what: &str,
) -> anyhow::Result<Verdict>
where
    A: Serialize + serde::de::DeserializeOwned + Clone,
{
    let place = memory.path().map_or_else(
        || "the in-RAM memory".to_string(),
        |p| format!("'{}'", p.display()),
    );
    memory
        .push(experience)
        .with_context(|| format!("cannot store a {what} experience in {place}"))
}

/// The memory encoder called `name`, checked to be one the registry knows.
fn memory_encoder(
    name: &str,
    observation: &ObservationConfig,
    field: &str,
) -> anyhow::Result<Box<dyn StateEncoder>> {
    build_encoder(name, &observation.encoder_params())
        .with_context(|| format!("agents.llm.{field}"))
}

/// What a UAV does without a usable reply: IDLE+t1, or SLOWER+t1 when the shield masks
/// IDLE (SLOWER, its brake, is always allowed), so a fallback never breaks the mask.
fn fallback(allowed: ActionMask) -> UavDecision {
    if allowed.allows(crate::TransportAction::Idle) {
        UavDecision::FALLBACK
    } else {
        UavDecision {
            transport: crate::TransportAction::Slower,
            ..UavDecision::FALLBACK
        }
    }
}

/// One LLM agent per UAV (seed paper §UAV Motion and Telecommunication Action Phase).
pub struct LlmUavPolicy {
    connection: Connection,
    prompts: UavPromptBuilder,
    /// The matrix the prompt shows.
    grid: GridEncoder,
    /// The state the memory stores and recalls by.
    encoder: Box<dyn StateEncoder>,
    memory: ExperienceMemory<UavDecision>,
    /// What each UAV decided last step and under which mask, completed into an
    /// experience by `feedback`.
    pending: HashMap<UavKey, (Vec<f32>, UavDecision, ActionMask)>,
    last_verdict: HashMap<UavKey, Verdict>,
    records: Vec<DecisionRecord>,
    /// Weights of (transport, telecom) reward in an experience's reward: (1, 1) when the
    /// LLM chooses both actions, (1, 0) when a hybrid takes the telecom action from elsewhere.
    memory_weights: [f64; 2],
}

impl LlmUavPolicy {
    /// Connects to the configured server, loads templates and the memory.
    pub fn new(config: &LlmAgentsConfig, keep_raw: bool) -> anyhow::Result<Self> {
        let connection = Connection::new(&config.client, keep_raw)?;
        connection.warn_on_slot_mismatch();
        let prompts = UavPromptBuilder::load(
            &config.prompts,
            config.observation.clone(),
            config.client.uav_reply_format(),
        )
        .context("agents.llm.prompts")?;
        Ok(Self {
            connection,
            prompts,
            grid: GridEncoder::new(config.observation.encoder_params()),
            encoder: memory_encoder(
                &config.uav_memory_encoder,
                &config.observation,
                "uav_memory_encoder",
            )?,
            memory: open_memory(&config.uav_memory, &config.memory)?,
            pending: HashMap::new(),
            last_verdict: HashMap::new(),
            records: Vec::new(),
            memory_weights: [1.0, 1.0],
        })
    }

    /// For a hybrid whose telecom action comes from another learner: experiences are then
    /// judged by the transport reward alone, the part of the outcome this LLM chose.
    pub fn judged_on_transport(mut self) -> Self {
        self.memory_weights = [1.0, 0.0];
        self
    }

    /// Records the telecom actions actually executed (one per UAV, in observation order)
    /// in the pending experiences and the step's decision records, so the memory recalls what
    /// was done, not what was asked. Call it right after `decide` on the same observation.
    pub fn executed_telecom(&mut self, observation: &Observation, telecom: &[TelecomAction]) {
        for (uav, &action) in observation.uavs.iter().zip(telecom) {
            let Some((_, decision, _)) = self.pending.get_mut(&uav.key) else {
                continue;
            };
            decision.telecom = action;
            // The latest record of this UAV is the one `decide` just wrote.
            if let Some(record) = self
                .records
                .iter_mut()
                .rev()
                .find(|r| r.key == Some(uav.key))
            {
                record.action = decision.to_string();
            }
        }
    }
}

impl Policy for LlmUavPolicy {
    fn name(&self) -> &str {
        // Only ever a part of a named policy (`llm-llm`, `llm-ddqn`, ...), never one itself.
        "llm-uav-agents"
    }

    fn begin_episode(&mut self, _episode: u64, _seed: u64) {
        self.pending.clear();
        self.last_verdict.clear();
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        let mut prompts = Vec::with_capacity(observation.uavs.len());
        let mut states = Vec::with_capacity(observation.uavs.len());
        for (ego, uav) in observation.uavs.iter().enumerate() {
            let grid = self.grid.grid(&self.grid.view(observation, ego));
            let state = self.encoder.encode(observation, ego);
            let verdict = self.last_verdict.get(&uav.key).copied();
            let mut prompt =
                self.prompts
                    .build_with_memory(&grid, &state, &self.memory, verdict)?;
            if let Some(text) = self.prompts.shield_text(uav.allowed) {
                prompt.user.push('\n');
                prompt.user.push_str(&text);
            }
            prompts.push(prompt);
            states.push(state);
        }
        let masks: Vec<ActionMask> = observation.uavs.iter().map(|u| u.allowed).collect();
        let raw: Vec<Option<RawExchange>> = prompts
            .iter()
            .map(|p| {
                self.connection.keep_raw.then(|| RawExchange {
                    system: p.system.clone(),
                    user: p.user.clone(),
                    reply: None,
                })
            })
            .collect();
        let connection = &self.connection;
        let results = connection
            .runtime
            .block_on(connection.client.decide_uavs(prompts, &masks));
        let mut actions = Vec::with_capacity(results.len());
        for (((uav, decided), state), mut raw) in
            observation.uavs.iter().zip(&results).zip(states).zip(raw)
        {
            let decision = decided.decision_or(fallback(uav.allowed));
            if let Some(raw) = raw.as_mut() {
                raw.reply = decided.reply.as_ref().map(|r| r.content.clone());
            }
            self.records.push(record(
                Decider::Uav {
                    key: uav.key,
                    id: &uav.id,
                },
                decision.to_string(),
                decided,
                raw,
            ));
            self.pending.insert(uav.key, (state, decision, uav.allowed));
            actions.push(JointAction {
                transport: decision.transport,
                telecom: decision.telecom,
            });
        }
        Ok(actions)
    }

    fn feedback(
        &mut self,
        observation: &Observation,
        feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        for uav in &observation.uavs {
            let Some((state, action, allowed)) = self.pending.remove(&uav.key) else {
                continue;
            };
            let [w_transport, w_telecom] = self.memory_weights;
            let outcome = feedback.outcome(uav.key);
            let reward = w_transport * outcome.map_or(0.0, |o| o.transport_reward)
                + w_telecom * outcome.map_or(0.0, |o| o.telecom_reward);
            let collided = outcome.is_some_and(|o| o.collided);
            let experience = Experience {
                state,
                action,
                reward,
                collided,
                allowed: (!allowed.is_all()).then_some(allowed),
            };
            let verdict = store(&mut self.memory, experience, "UAV")?;
            self.last_verdict.insert(uav.key, verdict);
        }
        Ok(())
    }

    fn decision_log(&mut self) -> Option<&mut dyn DecisionLog> {
        Some(self)
    }
}

impl DecisionLog for LlmUavPolicy {
    fn take_decisions(&mut self) -> Vec<DecisionRecord> {
        std::mem::take(&mut self.records)
    }
}

/// The LLM meta-controller on the HAPS (seed paper §HAPS Meta Decision Making Phase).
pub struct LlmMeta {
    connection: Connection,
    prompts: MetaPromptBuilder,
    /// The state the memory stores and recalls by.
    encoder: Box<dyn StateEncoder>,
    memory: ExperienceMemory<MetaAction>,
    priority: u8,
    pending: Option<(Vec<f32>, MetaAction)>,
    last_verdict: Option<Verdict>,
    records: Vec<DecisionRecord>,
}

impl LlmMeta {
    /// Name in policy names.
    pub const NAME: &'static str = "llm-meta";

    /// Connects to the configured server, loads the template and the memory.
    pub fn new(config: &LlmAgentsConfig, keep_raw: bool) -> anyhow::Result<Self> {
        Ok(Self {
            connection: Connection::new(&config.client, keep_raw)?,
            prompts: MetaPromptBuilder::load(&config.prompts, config.client.structured_output)
                .context("agents.llm.prompts")?,
            encoder: memory_encoder(
                &config.meta_memory_encoder,
                &config.observation,
                "meta_memory_encoder",
            )?,
            memory: open_memory(&config.meta_memory, &config.memory)?,
            priority: config.priority,
            pending: None,
            last_verdict: None,
            records: Vec::new(),
        })
    }

    fn view(&self, observation: &Observation) -> MetaView {
        MetaView {
            rows: observation
                .uavs
                .iter()
                .filter(|u| u.radio.serving_kind.is_some() || u.radio.offloaded)
                .map(|u| MetaUavRow {
                    id: u.key.0,
                    link: if u.radio.serving_kind == Some(StationKind::Haps) {
                        Link::Haps
                    } else {
                        Link::Tbs
                    },
                    rate_mbps: u.radio.rate_mbps,
                    priority: self.priority,
                    offloaded: u.radio.offloaded,
                })
                .collect(),
            load_mbps: observation.haps.load_mbps,
            capacity_mbps: observation.haps.capacity_mbps,
        }
    }
}

impl MetaController for LlmMeta {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn begin_episode(&mut self, _episode: u64, _seed: u64) {
        self.pending = None;
        self.last_verdict = None;
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<HapsCommand> {
        let view = self.view(observation);
        // Swarm-level encoders ignore the ego index.
        let state = self.encoder.encode(observation, 0);
        let prompt =
            self.prompts
                .build_with_memory(&view, &state, &self.memory, self.last_verdict)?;
        let raw = self.connection.keep_raw.then(|| RawExchange {
            system: prompt.system.clone(),
            user: prompt.user.clone(),
            reply: None,
        });
        let eligible = view.eligibility();
        let connection = &self.connection;
        let decided = connection
            .runtime
            .block_on(connection.client.decide_meta(prompt, &eligible));
        let action = decided.decision_or(MetaAction::Idle);
        let raw = raw.map(|mut raw| {
            raw.reply = decided.reply.as_ref().map(|r| r.content.clone());
            raw
        });
        self.records
            .push(record(Decider::Meta, action.to_string(), &decided, raw));
        self.pending = Some((state, action.clone()));
        // The parse layer names UAVs by the number the model wrote; the engine by key.
        let keys = |ids: std::collections::BTreeSet<u32>| -> Vec<UavKey> {
            ids.into_iter().map(UavKey).collect()
        };
        Ok(match action {
            MetaAction::Idle => HapsCommand::Idle,
            MetaAction::Offload(ids) => HapsCommand::Offload(keys(ids)),
            MetaAction::Recall(ids) => HapsCommand::Recall(keys(ids)),
        })
    }

    fn feedback(
        &mut self,
        _observation: &Observation,
        feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        // Only steps where the meta-controller decided carry a meta experience.
        if let Some((state, action)) = self.pending.take() {
            let experience = Experience {
                state,
                action,
                reward: feedback.meta_reward,
                collided: false,
                allowed: None,
            };
            self.last_verdict = Some(store(&mut self.memory, experience, "meta")?);
        }
        Ok(())
    }

    fn decision_log(&mut self) -> Option<&mut dyn DecisionLog> {
        Some(self)
    }
}

impl DecisionLog for LlmMeta {
    fn take_decisions(&mut self) -> Vec<DecisionRecord> {
        std::mem::take(&mut self.records)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_serialise_as_the_traces_write_them() {
        let text = |level| serde_json::to_string(&level).unwrap();
        assert_eq!(text(DecisionLevel::Uav), "\"uav\"");
        assert_eq!(text(DecisionLevel::Meta), "\"meta\"");
    }

    #[test]
    fn default_memory_encoders_are_known() {
        let config = LlmAgentsConfig::default();
        for name in [&config.uav_memory_encoder, &config.meta_memory_encoder] {
            memory_encoder(name, &config.observation, "test").unwrap();
        }
        let err = memory_encoder("nope", &config.observation, "uav_memory_encoder")
            .err()
            .expect("unknown");
        assert!(
            format!("{err:#}").contains("agents.llm.uav_memory_encoder"),
            "{err:#}"
        );
    }
}
