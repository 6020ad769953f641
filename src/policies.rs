//! Every policy the CLI knows, built from a scenario's `[agents]` section.

use std::path::Path;

use agents::Policy;
use agents::rl::{DdqnPolicy, EnvelopePolicy, Trainable};
use anyhow::{Context, bail};

use crate::scenario::Scenario;

/// Policies that learn and are trained with `skylane train`.
pub const TRAINABLE: [&str; 2] = [DdqnPolicy::NAME, EnvelopePolicy::NAME];

/// Rule UAVs under the seed paper's Algorithm 1 meta-controller.
pub const RULE_META: &str = agents::RuleMeta::NAME;

/// The seed paper's method and its ablations: (name, LLM UAV agents?, LLM meta-controller?).
pub const LLM_POLICIES: [(&str, bool, bool); 3] = [
    ("llm-llm", true, true),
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

/// Whether a policy talks to an LLM server.
pub fn uses_llm(name: &str) -> bool {
    LLM_POLICIES.iter().any(|(n, _, _)| *n == name)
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
    if let Some(&(_, llm_uavs, llm_meta)) = LLM_POLICIES.iter().find(|(n, _, _)| *n == name) {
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
        return Ok(Box::new(agents::Hierarchical::new(name, uavs, meta)));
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
    let mut policy = fresh(name, scenario)?;
    load_into(&mut *policy, dir)?;
    policy.set_training(false);
    Ok(policy)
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

fn fresh(name: &str, scenario: &Scenario) -> anyhow::Result<Box<dyn Trainable>> {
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
        _ => return Err(unknown(name)),
    })
}

/// A policy to train: fresh from the scenario's config, or resumed from `checkpoint`.
pub fn for_training(
    name: &str,
    scenario: &Scenario,
    checkpoint: &Path,
    resume: bool,
) -> anyhow::Result<Box<dyn Trainable>> {
    if !TRAINABLE.contains(&name) {
        check_name(name)?;
        bail!(
            "policy '{name}' does not learn; trainable policies: {}",
            TRAINABLE.join(", ")
        );
    }
    let exists = agents::rl::has_checkpoint(checkpoint);
    if exists && !resume {
        bail!(
            "checkpoint '{}' already exists; pass --resume to continue it or choose another --checkpoint",
            checkpoint.display()
        );
    }
    let mut policy = fresh(name, scenario)?;
    if exists {
        load_into(&mut *policy, checkpoint)?;
    }
    policy.set_training(true);
    Ok(policy)
}
