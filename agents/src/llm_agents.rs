//! The seed paper's method as policies: an LLM agent per UAV choosing a joint action, and
//! an LLM meta-controller on the HAPS, both learning in context from an experience memory
//! of the most similar good and bad steps. Built from the pieces in [`crate::llm`].

use std::collections::HashMap;
use std::path::PathBuf;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use crate::llm::memory::{Experience, ExperienceMemory, MemoryConfig, Verdict};
use crate::llm::prompt::{
    Link, MetaPromptBuilder, MetaUavRow, MetaView, ObservationConfig, PromptConfig,
    UavPromptBuilder, UavView,
};
use crate::llm::{Decided, LlmClient, LlmConfig, MetaAction, UavDecision};
use crate::meta::MetaController;
use crate::{HapsCommand, JointAction, Observation, Policy, StepFeedback, TelecomAction};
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
            // The middle of the paper's 1 (mission-critical) to 5 (delay-tolerant) scale.
            priority: 3,
        }
    }
}

/// One LLM decision, for the traces.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DecisionRecord {
    /// `uav` or `meta`.
    pub level: &'static str,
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

fn record<T>(
    level: &'static str,
    uav: String,
    action: String,
    decided: &Decided<T>,
    raw: Option<RawExchange>,
) -> DecisionRecord {
    let reply = decided.reply.as_ref();
    DecisionRecord {
        level,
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

/// One LLM agent per UAV (seed paper §UAV Motion and Telecommunication Action Phase).
pub struct LlmUavPolicy {
    connection: Connection,
    prompts: UavPromptBuilder,
    memory: ExperienceMemory<UavDecision>,
    /// What each UAV decided last step, completed into an experience by `feedback`.
    pending: HashMap<u32, (Vec<f32>, UavDecision)>,
    last_verdict: HashMap<u32, Verdict>,
    last_z: HashMap<u32, f64>,
    records: Vec<DecisionRecord>,
    /// Weights of (transport, telecom) reward in an experience's reward: (1, 1) when the
    /// LLM chooses both actions, (1, 0) when a hybrid takes the telecom action from elsewhere.
    memory_weights: [f64; 2],
}

impl LlmUavPolicy {
    /// Name in policy names.
    pub const NAME: &'static str = "llm";

    /// Connects to the configured server, loads templates and the memory.
    pub fn new(config: &LlmAgentsConfig, keep_raw: bool) -> anyhow::Result<Self> {
        let connection = Connection::new(&config.client, keep_raw)?;
        let prompts = UavPromptBuilder::load(
            &config.prompts,
            config.observation.clone(),
            config.client.uav_reply_format(),
        )
        .context("agents.llm.prompts")?;
        Ok(Self {
            connection,
            prompts,
            memory: open_memory(&config.uav_memory, &config.memory)?,
            pending: HashMap::new(),
            last_verdict: HashMap::new(),
            last_z: HashMap::new(),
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
        // `decide` just pushed one record per UAV, in observation order.
        let first = self.records.len().saturating_sub(observation.uavs.len());
        let records = &mut self.records[first..];
        for ((uav, &action), record) in observation.uavs.iter().zip(telecom).zip(records) {
            if let Some((_, decision)) = self.pending.get_mut(&uav.key) {
                decision.telecom = action;
                record.action = decision.to_string();
            }
        }
    }

    /// The ego UAV and its nearest neighbours as the paper's (x, y, vx, vy) rows: x the
    /// longitudinal offset, y the vertical offset (lanes are altitudes), vx the speed, vy
    /// the vertical speed over the last step; the ego's y is its height above lane 0.
    fn view(&self, observation: &Observation, ego: usize, neighbours: usize) -> UavView {
        let me = &observation.uavs[ego];
        let lowest = observation
            .uavs
            .iter()
            .map(|u| u.z)
            .fold(f64::INFINITY, f64::min);
        let lowest = if lowest.is_finite() {
            lowest.min(me.z)
        } else {
            me.z
        };
        let dt = observation.decision_interval_s.max(1e-9);
        let vy = |key: u32, z: f64| self.last_z.get(&key).map_or(0.0, |prev| (z - prev) / dt);
        let mut rows = vec![[0.0, me.z - lowest, me.speed, vy(me.key, me.z)]];
        for other in observation.nearest(ego, neighbours) {
            let u = &observation.uavs[other];
            rows.push([u.x - me.x, u.z - me.z, u.speed, vy(u.key, u.z)]);
        }
        UavView {
            rows,
            gbs_cnt: me.radio.n_r,
            haps_cnt: me.radio.n_h,
        }
    }
}

impl Policy for LlmUavPolicy {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn begin_episode(&mut self, _episode: u64, _seed: u64) {
        self.pending.clear();
        self.last_verdict.clear();
        self.last_z.clear();
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        let neighbours = self.prompts.observation_config().neighbours;
        let mut prompts = Vec::with_capacity(observation.uavs.len());
        let mut states = Vec::with_capacity(observation.uavs.len());
        for (ego, uav) in observation.uavs.iter().enumerate() {
            let view = self.view(observation, ego, neighbours);
            let verdict = self.last_verdict.get(&uav.key).copied();
            prompts.push(
                self.prompts
                    .build_with_memory(&view, &self.memory, verdict)?,
            );
            states.push(self.prompts.state_vector(&view));
        }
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
            .block_on(connection.client.decide_uavs(prompts));
        let mut actions = Vec::with_capacity(results.len());
        for (((uav, decided), state), mut raw) in
            observation.uavs.iter().zip(&results).zip(states).zip(raw)
        {
            let decision = decided.decision_or(UavDecision::FALLBACK);
            if let Some(raw) = raw.as_mut() {
                raw.reply = decided.reply.as_ref().map(|r| r.content.clone());
            }
            self.records.push(record(
                "uav",
                uav.id.clone(),
                decision.to_string(),
                decided,
                raw,
            ));
            self.pending.insert(uav.key, (state, decision));
            actions.push(JointAction {
                transport: decision.transport,
                telecom: decision.telecom,
            });
        }
        self.last_z = observation.uavs.iter().map(|u| (u.key, u.z)).collect();
        Ok(actions)
    }

    fn feedback(&mut self, observation: &Observation, feedback: &StepFeedback) {
        for (n, uav) in observation.uavs.iter().enumerate() {
            let Some((state, action)) = self.pending.remove(&uav.key) else {
                continue;
            };
            let [w_transport, w_telecom] = self.memory_weights;
            let reward = w_transport * feedback.transport_rewards.get(n).copied().unwrap_or(0.0)
                + w_telecom * feedback.telecom_rewards.get(n).copied().unwrap_or(0.0);
            let collided = feedback.collided.get(n).copied().unwrap_or(false);
            match self.memory.push(Experience {
                state,
                action,
                reward,
                collided,
            }) {
                Ok(verdict) => {
                    self.last_verdict.insert(uav.key, verdict);
                }
                Err(err) => tracing::warn!("cannot store a UAV experience: {err}"),
            }
        }
    }

    fn take_decisions(&mut self) -> Vec<DecisionRecord> {
        std::mem::take(&mut self.records)
    }
}

/// The LLM meta-controller on the HAPS (seed paper §HAPS Meta Decision Making Phase).
pub struct LlmMeta {
    connection: Connection,
    prompts: MetaPromptBuilder,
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
                    id: u.key,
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
        let prompt = self
            .prompts
            .build_with_memory(&view, &self.memory, self.last_verdict)?;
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
        self.records.push(record(
            "meta",
            String::new(),
            action.to_string(),
            &decided,
            raw,
        ));
        self.pending = Some((view.state_vector(), action.clone()));
        Ok(match action {
            MetaAction::Idle => HapsCommand::Idle,
            MetaAction::Offload(ids) => HapsCommand::Offload(ids.into_iter().collect()),
            MetaAction::Recall(ids) => HapsCommand::Recall(ids.into_iter().collect()),
        })
    }

    fn feedback(&mut self, _observation: &Observation, feedback: &StepFeedback) {
        // Only steps where the meta-controller decided carry a meta experience.
        if let Some((state, action)) = self.pending.take() {
            match self.memory.push(Experience {
                state,
                action,
                reward: feedback.meta_reward,
                collided: false,
            }) {
                Ok(verdict) => self.last_verdict = Some(verdict),
                Err(err) => tracing::warn!("cannot store a meta experience: {err}"),
            }
        }
    }

    fn take_decisions(&mut self) -> Vec<DecisionRecord> {
        std::mem::take(&mut self.records)
    }
}
