//! Every policy the CLI knows, built from a scenario's `[agents]` section.

use std::path::Path;

use agents::Policy;
use agents::rl::{DdqnPolicy, EnvelopePolicy, Trainable};
use anyhow::{Context, bail};

use crate::memory_learner::MemoryLearner;
use crate::scenario::Scenario;

/// Policies with network weights, run from a checkpoint written by `skylane train`.
pub const TRAINABLE: [&str; 3] = [
    DdqnPolicy::NAME,
    EnvelopePolicy::NAME,
    agents::LlmDdqnPolicy::NAME,
];

/// The seed paper's method, which `skylane train` trains by growing its memory.
pub const LLM_LLM: &str = "llm-llm";

/// Rule UAVs under the seed paper's Algorithm 1 meta-controller.
pub const RULE_META: &str = agents::RuleMeta::NAME;

/// The seed paper's method and its ablations: (name, LLM UAV agents?, LLM meta-controller?).
pub const LLM_POLICIES: [(&str, bool, bool); 3] = [
    (LLM_LLM, true, true),
    ("llm-rulemeta", true, false),
    ("rule-llmmeta", false, true),
];

/// Every policy name, for help texts and errors.
pub fn all_names() -> Vec<&'static str> {
    let mut names: Vec<&'static str> = agents::BUILTIN_POLICIES.to_vec();
    names.push(RULE_META);
    names.extend(LLM_POLICIES.iter().map(|(name, _, _)| *name));
    names.extend(TRAINABLE);
    names
}

/// Options for LLM policies that come from the command line, not the scenario.
#[derive(Clone, Copy, Debug, Default)]
pub struct LlmRunOptions {
    /// Keep every raw request and reply for `llm.jsonl`.
    pub keep_raw: bool,
}

fn unknown(name: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "unknown policy '{name}' (available: {})",
        all_names().join(", ")
    )
}

/// Checks a name without building anything (cheap, for validating a grid).
pub fn check_name(name: &str) -> anyhow::Result<()> {
    if all_names().contains(&name) {
        Ok(())
    } else {
        Err(unknown(name))
    }
}

/// A policy to run or evaluate. Learning policies come greedy from `checkpoint`.
pub fn for_run(
    name: &str,
    scenario: &Scenario,
    checkpoint: Option<&Path>,
    llm: LlmRunOptions,
) -> anyhow::Result<Box<dyn Policy>> {
    if let Some(policy) = agents::builtin(name, &scenario.agents.rule) {
        return Ok(policy);
    }
    if LLM_POLICIES.iter().any(|(n, _, _)| *n == name) {
        return llm_hierarchy(name, scenario, llm);
    }
    if name == RULE_META {
        return Ok(Box::new(agents::Hierarchical::new(
            RULE_META,
            Box::new(agents::RulePolicy::new(scenario.agents.rule.clone())),
            Box::new(agents::RuleMeta::new(scenario.agents.rule_meta.clone())),
        )));
    }
    if !TRAINABLE.contains(&name) {
        return Err(unknown(name));
    }
    let Some(dir) = checkpoint else {
        bail!("policy '{name}' needs --checkpoint DIR written by `skylane train --policy {name}`");
    };
    let mut policy = fresh(name, scenario, llm)?;
    load_into(&mut *policy, dir)?;
    policy.set_training(false);
    Ok(policy)
}

/// `llm-llm` or one of its ablations, by which levels are LLMs.
fn llm_hierarchy(
    name: &str,
    scenario: &Scenario,
    llm: LlmRunOptions,
) -> anyhow::Result<Box<dyn Policy>> {
    let Some(&(name, llm_uavs, llm_meta)) = LLM_POLICIES.iter().find(|(n, _, _)| *n == name) else {
        return Err(unknown(name));
    };
    let config = &scenario.agents.llm;
    let uavs: Box<dyn Policy> = if llm_uavs {
        Box::new(agents::LlmUavPolicy::new(config, llm.keep_raw)?)
    } else {
        Box::new(agents::RulePolicy::new(scenario.agents.rule.clone()))
    };
    let meta: Box<dyn agents::MetaController> = if llm_meta {
        Box::new(agents::LlmMeta::new(config, llm.keep_raw)?)
    } else {
        Box::new(agents::RuleMeta::new(scenario.agents.rule_meta.clone()))
    };
    Ok(Box::new(agents::Hierarchical::new(name, uavs, meta)))
}

/// Loads a checkpoint into a policy built from the scenario, so a checkpoint made for
/// another observation size or action set is refused rather than silently obeyed.
fn load_into(policy: &mut dyn Trainable, dir: &Path) -> anyhow::Result<()> {
    let info = agents::rl::checkpoint_info(dir)?;
    if info.policy != policy.name() {
        bail!(
            "checkpoint '{}' holds a '{}' policy, not '{}'",
            dir.display(),
            info.policy,
            policy.name()
        );
    }
    policy.load_checkpoint(dir)?;
    Ok(())
}

fn fresh(
    name: &str,
    scenario: &Scenario,
    llm: LlmRunOptions,
) -> anyhow::Result<Box<dyn Trainable>> {
    let seeded = |seed: u64| seed ^ scenario.episode.seed;
    Ok(match name {
        DdqnPolicy::NAME => {
            let mut config = scenario.agents.ddqn.clone();
            config.seed = seeded(config.seed);
            Box::new(DdqnPolicy::new(config).context("agents.ddqn")?)
        }
        EnvelopePolicy::NAME => {
            let mut config = scenario.agents.envelope.clone();
            config.seed = seeded(config.seed);
            Box::new(EnvelopePolicy::new(config).context("agents.envelope")?)
        }
        agents::LlmDdqnPolicy::NAME => {
            let mut config = scenario.agents.ddqn.clone();
            config.seed = seeded(config.seed);
            Box::new(
                agents::LlmDdqnPolicy::new(&scenario.agents.llm, config, llm.keep_raw)
                    .context("llm-ddqn")?,
            )
        }
        _ => return Err(unknown(name)),
    })
}

/// A policy to train: fresh from the scenario's config, or resumed from `checkpoint`.
///
/// `llm-llm` learns in context: its checkpoint directory holds its two memories
/// (`memory.jsonl`, `memory-meta.jsonl`) and an episode counter.
pub fn for_training(
    name: &str,
    scenario: &Scenario,
    checkpoint: &Path,
    resume: bool,
    llm: LlmRunOptions,
) -> anyhow::Result<Box<dyn Trainable>> {
    if name == LLM_LLM {
        let exists = MemoryLearner::exists(checkpoint);
        refuse_overwrite(checkpoint, exists, resume)?;
        let mut scenario = scenario.clone();
        let (uav_memory, meta_memory) = MemoryLearner::memory_paths(checkpoint);
        scenario.agents.llm.uav_memory = Some(uav_memory);
        scenario.agents.llm.meta_memory = Some(meta_memory);
        let policy = llm_hierarchy(name, &scenario, llm)?;
        return Ok(Box::new(MemoryLearner::open(policy, checkpoint)?));
    }
    if !TRAINABLE.contains(&name) {
        check_name(name)?;
        bail!(
            "policy '{name}' does not learn; trainable policies: {}, {LLM_LLM}",
            TRAINABLE.join(", ")
        );
    }
    let exists = agents::rl::has_checkpoint(checkpoint);
    refuse_overwrite(checkpoint, exists, resume)?;
    let mut policy = fresh(name, scenario, llm)?;
    if exists {
        load_into(&mut *policy, checkpoint)?;
    }
    policy.set_training(true);
    Ok(policy)
}

fn refuse_overwrite(checkpoint: &Path, exists: bool, resume: bool) -> anyhow::Result<()> {
    if exists && !resume {
        bail!(
            "checkpoint '{}' already exists; pass --resume to continue it or choose another --checkpoint",
            checkpoint.display()
        );
    }
    Ok(())
}
