//! Every policy the CLI knows, in one registry: its name, what it learns, its own
//! `[agents.<name>]` section and its constructor. `--help`, name checks, `run`, `train`
//! and `eval` all read [`REGISTRY`].
//!
//! Adding a policy is one file in this folder that exports a [`PolicyEntry`] (see
//! `keep_lane.rs`), plus its `mod` line and one line in [`REGISTRY`].

mod entries;
mod keep_lane;
pub mod memory_learner;
pub mod python;

use std::path::Path;

use agents::Policy;
use agents::rl::Trainable;
use anyhow::bail;

use crate::scenario::{PolicySections, Scenario};
use memory_learner::MemoryLearner;

/// Every policy, in the order `--help` lists them.
pub const REGISTRY: &[PolicyEntry] = &[
    entries::SUMO,
    entries::RANDOM,
    entries::RULE,
    keep_lane::ENTRY,
    entries::RULE_META,
    entries::LLM_LLM,
    entries::LLM_RULEMETA,
    entries::RULE_LLMMETA,
    entries::DDQN,
    entries::ENVELOPE,
    entries::LLM_DDQN,
];

/// The registry's view of the policies' own scenario sections, for
/// [`Scenario::read_with`].
pub const SECTIONS: RegistrySections = RegistrySections;

/// The policy sections the registry knows (see [`SECTIONS`]).
#[derive(Clone, Copy, Debug)]
pub struct RegistrySections;

impl PolicySections for RegistrySections {
    fn check(&self, name: &str, section: &toml::Value) -> Option<anyhow::Result<toml::Value>> {
        let entry = lookup(name).ok()?.section?;
        Some((entry.check)(section))
    }

    fn names(&self) -> Vec<&'static str> {
        REGISTRY
            .iter()
            .filter(|entry| entry.section.is_some())
            .map(|entry| entry.name)
            .collect()
    }
}

/// What a constructor may read: the scenario and the run's command-line options.
#[derive(Clone, Copy, Debug)]
pub struct BuildContext<'a> {
    /// The resolved scenario.
    pub scenario: &'a Scenario,
    /// Keep every raw LLM request and reply for `llm.jsonl`.
    pub keep_raw_llm: bool,
}

/// How a policy is built, which also says what it learns.
#[derive(Clone, Copy, Debug)]
pub enum Build {
    /// Nothing to learn: built from the scenario alone.
    Fixed(fn(&BuildContext) -> anyhow::Result<Box<dyn Policy>>),
    /// Network weights: `train` writes a checkpoint, `run` and `eval` need one.
    Weights(fn(&BuildContext) -> anyhow::Result<Box<dyn Trainable>>),
    /// An experience memory: runs as it is; `train` grows the memory inside the
    /// checkpoint directory.
    Memory(fn(&BuildContext) -> anyhow::Result<Box<dyn Policy>>),
}

/// A policy's own scenario section, `[agents.<name>]`, checked when the scenario loads.
#[derive(Clone, Copy, Debug)]
pub struct Section {
    /// Parses the section and returns it with every default filled in (for `run.json`).
    pub check: fn(&toml::Value) -> anyhow::Result<toml::Value>,
}

/// One registered policy.
#[derive(Clone, Copy, Debug)]
pub struct PolicyEntry {
    /// Name on the command line and in traces.
    pub name: &'static str,
    /// One line for `--help`.
    pub summary: &'static str,
    /// Its own `[agents.<name>]` section, if it has settings of its own.
    pub section: Option<Section>,
    /// Its constructor.
    pub build: Build,
}

impl PolicyEntry {
    /// Whether `train` can train it.
    pub fn trains(&self) -> bool {
        !matches!(self.build, Build::Fixed(_))
    }

    /// Whether `run` and `eval` need a checkpoint for it.
    pub fn needs_checkpoint(&self) -> bool {
        matches!(self.build, Build::Weights(_))
    }

    /// Whether it learns through an experience memory kept in the checkpoint directory.
    pub fn learns_by_memory(&self) -> bool {
        matches!(self.build, Build::Memory(_))
    }
}

/// Parses a policy's own section with its serde defaults, for [`Section::check`].
pub fn parse_section<T>(value: &toml::Value) -> anyhow::Result<T>
where
    T: serde::de::DeserializeOwned,
{
    Ok(value.clone().try_into()?)
}

/// [`Section::check`] for any serde config type.
pub fn check_section<T>(value: &toml::Value) -> anyhow::Result<toml::Value>
where
    T: serde::de::DeserializeOwned + serde::Serialize,
{
    let parsed: T = parse_section(value)?;
    Ok(toml::Value::try_from(parsed)?)
}

/// Every policy name, for help texts and errors.
pub fn all_names() -> Vec<&'static str> {
    REGISTRY.iter().map(|entry| entry.name).collect()
}

/// The names of the policies `train` can train.
pub fn trainable_names() -> Vec<&'static str> {
    REGISTRY
        .iter()
        .filter(|entry| entry.trains())
        .map(|entry| entry.name)
        .collect()
}

/// One line per policy: name and summary, for `--help`.
pub fn help_table() -> String {
    REGISTRY
        .iter()
        .chain([&python::ENTRY])
        .map(|entry| format!("  {:<13} {}", entry.name, entry.summary))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The encoder parameters the scenario's own users of `encoder` give it, so a Python env's
/// or policy's vectors equal theirs: the DDQN's for `rl`, the LLM memories' otherwise.
pub fn encoder_params(scenario: &Scenario, encoder: &str) -> agents::encoder::EncoderParams {
    let config = &scenario.agents;
    if encoder == agents::encoder::RlEncoder::NAME {
        agents::encoder::EncoderParams {
            neighbours: config.ddqn.neighbours,
            ..agents::encoder::EncoderParams::default()
        }
    } else {
        config.llm.observation.encoder_params()
    }
}

/// The entry of a policy, or a one-line error listing the known names. Every
/// `python:package.module:Class` shares [`python::ENTRY`].
pub fn lookup(name: &str) -> anyhow::Result<&'static PolicyEntry> {
    if let Some(spec) = python::PythonSpec::parse(name) {
        return spec.map(|_| &python::ENTRY);
    }
    REGISTRY
        .iter()
        .find(|entry| entry.name == name)
        .ok_or_else(|| {
            anyhow::anyhow!(
                "unknown policy '{name}' (available: {})",
                all_names().join(", ")
            )
        })
}

/// Checks a name without building anything (cheap, for validating a grid).
pub fn check_name(name: &str) -> anyhow::Result<()> {
    lookup(name).map(drop)
}

/// A policy to run or evaluate. Learning policies come greedy from `checkpoint`.
pub fn for_run(
    name: &str,
    ctx: &BuildContext,
    checkpoint: Option<&Path>,
) -> anyhow::Result<Box<dyn Policy>> {
    let entry = lookup(name)?;
    if let (Some(Ok(spec)), None) = (python::PythonSpec::parse(name), checkpoint) {
        return python::build(&spec, ctx);
    }
    match (entry.build, checkpoint) {
        (Build::Fixed(build) | Build::Memory(build), None) => build(ctx),
        (Build::Fixed(_) | Build::Memory(_), Some(dir)) => bail!(
            "--checkpoint '{}': policy '{name}' has no weights to load",
            dir.display()
        ),
        (Build::Weights(_), None) => bail!(
            "policy '{name}' needs --checkpoint DIR written by `skylane train --policy {name}`"
        ),
        (Build::Weights(fresh), Some(dir)) => {
            let mut policy = fresh(ctx)?;
            load_into(&mut *policy, dir)?;
            policy.set_training(false);
            Ok(policy)
        }
    }
}

/// A policy to train: fresh from the scenario's config, or resumed from `checkpoint`.
///
/// A memory learner (`llm-llm`) keeps its two memories (`memory.jsonl`,
/// `memory-meta.jsonl`) and an episode counter in its checkpoint directory.
pub fn for_training(
    name: &str,
    ctx: &BuildContext,
    checkpoint: &Path,
    resume: bool,
) -> anyhow::Result<Box<dyn Trainable>> {
    let entry = lookup(name)?;
    match entry.build {
        Build::Fixed(_) => bail!(
            "policy '{name}' does not learn; trainable policies: {}",
            trainable_names().join(", ")
        ),
        Build::Memory(build) => {
            refuse_overwrite(checkpoint, MemoryLearner::exists(checkpoint), resume)?;
            let mut scenario = ctx.scenario.clone();
            let (uav_memory, meta_memory) = MemoryLearner::memory_paths(checkpoint);
            scenario.agents.llm.uav_memory = Some(uav_memory);
            scenario.agents.llm.meta_memory = Some(meta_memory);
            let policy = build(&BuildContext {
                scenario: &scenario,
                ..*ctx
            })?;
            Ok(Box::new(MemoryLearner::open(policy, checkpoint)?))
        }
        Build::Weights(fresh) => {
            let exists = agents::rl::has_checkpoint(checkpoint);
            refuse_overwrite(checkpoint, exists, resume)?;
            let mut policy = fresh(ctx)?;
            if exists {
                refuse_evaluation_copy(checkpoint)?;
                load_into(&mut *policy, checkpoint)?;
            }
            policy.set_training(true);
            Ok(policy)
        }
    }
}

/// Loads a checkpoint into a policy built from the scenario, so a checkpoint made for
/// another policy, observation size or action set is refused rather than silently obeyed.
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

/// A copy made by `skylane export-policy` has no replay buffer: resuming it would go on
/// from an empty one, a different learning curve from the run it came from.
fn refuse_evaluation_copy(checkpoint: &Path) -> anyhow::Result<()> {
    if agents::rl::checkpoint_info(checkpoint)?.replay_dropped {
        bail!(
            "checkpoint '{}' was exported without its replay buffer (skylane export-policy), \
             so training cannot resume from it; `run` and `eval` load it, and --resume needs \
             the run's full checkpoint",
            checkpoint.display()
        );
    }
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_lookups_find_them() {
        let mut names = all_names();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), REGISTRY.len(), "a policy is registered twice");
        for entry in REGISTRY {
            assert_eq!(lookup(entry.name).unwrap().name, entry.name);
        }
        let err = lookup("teleport").unwrap_err().to_string();
        assert!(err.contains("unknown policy 'teleport'") && err.contains("keep-lane"));
    }

    #[test]
    fn learning_kinds_follow_the_constructor() {
        assert!(lookup("ddqn").unwrap().needs_checkpoint());
        assert!(lookup("llm-llm").unwrap().learns_by_memory());
        assert!(!lookup("llm-llm").unwrap().needs_checkpoint());
        assert!(!lookup("rule").unwrap().trains());
        assert_eq!(
            trainable_names(),
            ["llm-llm", "ddqn", "envelope", "llm-ddqn"]
        );
    }
}
