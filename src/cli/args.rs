//! Argument groups shared by several commands, and help texts built from the policy
//! registry so they cannot fall out of date.

use std::path::PathBuf;

use anyhow::bail;

use crate::policies::{REGISTRY, help_table, trainable_names};
use crate::scenario::{Scenario, ShieldMode};
use crate::session::LlmOverrides;

/// The scenario and its per-run overrides, shared by `run` and `train`.
#[derive(clap::Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario directory (holding scenario.toml) or scenario file.
    #[arg(long, default_value = "sumo-scenarios/aerial-highway")]
    pub scenario: PathBuf,
    /// Demand file (.rou.xml) replacing the scenario's; its UAVs must use the scenario's
    /// uav vType id (`uav` by default).
    #[arg(long)]
    pub demand: Option<PathBuf>,
    /// Fly this many UAVs, the demand drawn per episode from its seed (the scenario's
    /// [demand] settings, on its routes or the network's longest one); overrides
    /// demand.uavs.
    #[arg(long)]
    pub uavs: Option<usize>,
    /// Base seed; overrides the scenario's episode.seed. Episode e runs with seed + e (train:
    /// see --seed-cycle).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Seed of the station layout, so runs with different --seed share one deployment;
    /// overrides the scenario's channel.tbs_layout_seed (unset: the base seed lays it out).
    #[arg(long)]
    pub layout_seed: Option<u64>,
    /// Number of terrestrial base stations, laid out from the layout seed (else the base
    /// seed); overrides the scenario's channel.n_tbs.
    #[arg(long)]
    pub stations: Option<usize>,
    /// Safety shield between the policy and SUMO; overrides the scenario's shield.mode
    /// (default none, the seed paper's setting).
    #[arg(long, value_enum)]
    pub shield: Option<ShieldFlag>,
    /// Trace files as `csv` (NAME.csv, the default) or `parquet` (NAME.parquet/, one part
    /// per episode); overrides the scenario's trace.format.
    #[arg(long, value_name = "csv|parquet")]
    pub trace_format: Option<String>,
}

/// LLM server and memory settings shared by run, train and eval; they override the
/// scenario's `[agents.llm]`, which falls back to OPENAI_BASE_URL / OPENAI_API_KEY /
/// SKYLANE_PROMPTS_DIR for the keys it leaves out.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct LlmArgs {
    /// Base URL of an OpenAI-compatible server, up to /v1 (Ollama: http://localhost:11434/v1).
    #[arg(long)]
    pub llm_base_url: Option<String>,
    /// Model name the server serves.
    #[arg(long)]
    pub llm_model: Option<String>,
    /// Per-request timeout in seconds; a late reply falls back to IDLE+t1 / Idle.
    #[arg(long)]
    pub llm_timeout: Option<f64>,
    /// UAV experience memory (JSON Lines), loaded at start and appended to; the
    /// meta-controller's goes next to it as <stem>-meta.jsonl.
    #[arg(long)]
    pub memory: Option<PathBuf>,
    /// Experiences recalled per class into each prompt (the paper's 5 good and 5 bad);
    /// 0 sends no examples, the no-memory ablation.
    #[arg(long)]
    pub recall: Option<usize>,
    /// An experience is good when it did not collide and its reward (r_tran + r_tele of
    /// the step) is at least this; the scenario's default is 0.
    #[arg(long, allow_negative_numbers = true)]
    pub good_reward: Option<f64>,
    /// Write every raw LLM request and reply to OUT/llm.jsonl.
    #[arg(long)]
    pub llm_log: bool,
}

impl LlmArgs {
    /// The overrides these flags make, each checked under its flag's name (`--llm-log` is
    /// a run option, not configuration, and is left out).
    pub fn overrides(&self) -> anyhow::Result<LlmOverrides> {
        if let Some(timeout) = self.llm_timeout
            && !(timeout.is_finite() && timeout > 0.0)
        {
            bail!("--llm-timeout must be a positive number of seconds, got {timeout}");
        }
        if let Some(threshold) = self.good_reward
            && !threshold.is_finite()
        {
            bail!("--good-reward must be a finite number, got {threshold}");
        }
        Ok(LlmOverrides {
            base_url: self.llm_base_url.clone(),
            model: self.llm_model.clone(),
            timeout_s: self.llm_timeout,
            memory: self.memory.clone(),
            recall: self.recall,
            good_reward: self.good_reward,
        })
    }

    /// Writes the given flags into the scenario's `[agents.llm]`.
    pub fn apply(&self, scenario: &mut Scenario) -> anyhow::Result<()> {
        self.overrides()?.apply(scenario);
        Ok(())
    }
}

/// `--shield`: the safety shield between the policy and SUMO.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ShieldFlag {
    /// No shield: every action goes to SUMO as chosen (the seed paper's setting).
    None,
    /// Mask the transport actions that a time-to-collision and gap prediction finds
    /// unsafe over the next decision interval (`src/sim/shield.rs`).
    Ttc,
}

impl From<ShieldFlag> for ShieldMode {
    fn from(flag: ShieldFlag) -> ShieldMode {
        match flag {
            ShieldFlag::None => ShieldMode::None,
            ShieldFlag::Ttc => ShieldMode::Ttc,
        }
    }
}

/// The policies that need a checkpoint to run.
fn weighted_names() -> Vec<&'static str> {
    REGISTRY
        .iter()
        .filter(|entry| entry.needs_checkpoint())
        .map(|entry| entry.name)
        .collect()
}

/// Help of `run --policy`: one line per registered policy.
pub fn run_policy_help() -> String {
    format!("Policy, one of:\n{}", help_table())
}

/// Help of `train --policy`: the policies that learn.
pub fn train_policy_help() -> String {
    format!(
        "Learning policy: {} (llm-llm learns by growing its experience memory, kept in the checkpoint directory)",
        trainable_names().join(", ")
    )
}

/// Help of `run --checkpoint`.
pub fn checkpoint_help() -> String {
    format!(
        "Checkpoint of a learning policy ({}), written by `skylane train`; the policy then acts greedily",
        weighted_names().join(", ")
    )
}

/// Help of `eval --checkpoint-root`.
pub fn checkpoint_root_help() -> String {
    let dirs: Vec<String> = weighted_names()
        .iter()
        .map(|name| format!("ROOT/{name}"))
        .collect();
    format!(
        "Directory holding one checkpoint per learning policy, as {}",
        dirs.join(", ")
    )
}

/// A comma-separated list of counts; an empty list is left for the grid to reject.
#[derive(Clone, Debug)]
pub struct CountList(pub Vec<usize>);

/// Parses a [`CountList`].
pub fn count_list(text: &str) -> Result<CountList, String> {
    text.split(',')
        .map(str::trim)
        .filter(|part| !part.is_empty())
        .map(|part| {
            part.parse::<usize>()
                .map_err(|_| format!("'{part}' is not a whole number"))
        })
        .collect::<Result<_, _>>()
        .map(CountList)
}
