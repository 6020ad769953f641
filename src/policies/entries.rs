//! The registry entries of the policies that ship with skylane: SUMO's own models, the
//! random and rule baselines, the seed paper's LLM hierarchy and its ablations, and the
//! RL baselines. Their settings are the shared component sections of `[agents]`
//! (`rule`, `rule_meta`, `llm`, `ddqn`, `envelope`).

use agents::rl::{DdqnPolicy, EnvelopePolicy, Trainable};
use agents::{Hierarchical, MetaController, Policy};
use anyhow::Context;

use super::{Build, BuildContext, PolicyEntry};

/// SUMO's own models, no commands.
pub const SUMO: PolicyEntry = PolicyEntry {
    name: "sumo",
    summary: "SUMO's own car-following and lane changing, no commands (the reference)",
    section: None,
    build: Build::Fixed(sumo),
};

/// Uniform over the joint actions.
pub const RANDOM: PolicyEntry = PolicyEntry {
    name: "random",
    summary: "uniform over the 15 joint actions, seeded per episode",
    section: None,
    build: Build::Fixed(random),
};

/// The time-gap rule with overtaking.
pub const RULE: PolicyEntry = PolicyEntry {
    name: "rule",
    summary: "keeps a time gap, overtakes slower leaders when the next lane is clear, t1",
    section: None,
    build: Build::Fixed(rule),
};

/// Rule UAVs under the seed paper's Algorithm 1.
pub const RULE_META: PolicyEntry = PolicyEntry {
    name: agents::RuleMeta::NAME,
    summary: "rule UAVs; the seed paper's Algorithm 1 on the HAPS",
    section: None,
    build: Build::Fixed(rule_meta),
};

/// The seed paper's method.
pub const LLM_LLM: PolicyEntry = PolicyEntry {
    name: "llm-llm",
    summary: "the seed paper's method: LLM UAV agents and an LLM HAPS meta-controller",
    section: None,
    build: Build::Memory(llm_llm),
};

/// LLM UAV agents under Algorithm 1.
pub const LLM_RULEMETA: PolicyEntry = PolicyEntry {
    name: "llm-rulemeta",
    summary: "LLM UAV agents; Algorithm 1 on the HAPS",
    section: None,
    build: Build::Fixed(llm_rulemeta),
};

/// Rule UAVs under the LLM meta-controller.
pub const RULE_LLMMETA: PolicyEntry = PolicyEntry {
    name: "rule-llmmeta",
    summary: "rule UAVs; the LLM meta-controller on the HAPS",
    section: None,
    build: Build::Fixed(rule_llmmeta),
};

/// Double DQN over the joint action.
pub const DDQN: PolicyEntry = PolicyEntry {
    name: DdqnPolicy::NAME,
    summary: "Double DQN over the joint action (needs a checkpoint)",
    section: None,
    build: Build::Weights(ddqn),
};

/// Envelope multi-objective Q-learning.
pub const ENVELOPE: PolicyEntry = PolicyEntry {
    name: EnvelopePolicy::NAME,
    summary: "Envelope multi-objective Q-learning (needs a checkpoint)",
    section: None,
    build: Build::Weights(envelope),
};

/// LLM transport with a DDQN telecom head.
pub const LLM_DDQN: PolicyEntry = PolicyEntry {
    name: agents::LlmDdqnPolicy::NAME,
    summary: "LLM UAV agents for motion, a DDQN for t1/t2/t3 (needs a checkpoint)",
    section: None,
    build: Build::Weights(llm_ddqn),
};

fn sumo(_: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    Ok(Box::new(agents::SumoPolicy))
}

fn random(_: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    // Reseeded from every episode's seed.
    Ok(Box::new(agents::RandomPolicy::new(0)))
}

fn rule_uavs(ctx: &BuildContext) -> Box<dyn Policy> {
    Box::new(agents::RulePolicy::new(ctx.scenario.agents.rule.clone()))
}

fn rule(ctx: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    Ok(rule_uavs(ctx))
}

fn llm_uavs(ctx: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    Ok(Box::new(agents::LlmUavPolicy::new(
        &ctx.scenario.agents.llm,
        ctx.keep_raw_llm,
    )?))
}

fn rule_meta_controller(ctx: &BuildContext) -> Box<dyn MetaController> {
    Box::new(agents::RuleMeta::new(ctx.scenario.agents.rule_meta.clone()))
}

fn llm_meta_controller(ctx: &BuildContext) -> anyhow::Result<Box<dyn MetaController>> {
    Ok(Box::new(agents::LlmMeta::new(
        &ctx.scenario.agents.llm,
        ctx.keep_raw_llm,
    )?))
}

fn rule_meta(ctx: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    let meta = rule_meta_controller(ctx);
    Ok(Box::new(Hierarchical::new(
        RULE_META.name,
        rule_uavs(ctx),
        meta,
    )))
}

fn llm_llm(ctx: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    let (uavs, meta) = (llm_uavs(ctx)?, llm_meta_controller(ctx)?);
    Ok(Box::new(Hierarchical::new(LLM_LLM.name, uavs, meta)))
}

fn llm_rulemeta(ctx: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    let (uavs, meta) = (llm_uavs(ctx)?, rule_meta_controller(ctx));
    Ok(Box::new(Hierarchical::new(LLM_RULEMETA.name, uavs, meta)))
}

fn rule_llmmeta(ctx: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    let meta = llm_meta_controller(ctx)?;
    Ok(Box::new(Hierarchical::new(
        RULE_LLMMETA.name,
        rule_uavs(ctx),
        meta,
    )))
}

/// A learner's seed mixes its own with the scenario's, so seeds of a grid differ.
fn seeded(ctx: &BuildContext, seed: u64) -> u64 {
    seed ^ ctx.scenario.episode.seed
}

fn ddqn(ctx: &BuildContext) -> anyhow::Result<Box<dyn Trainable>> {
    let mut config = ctx.scenario.agents.ddqn.clone();
    config.seed = seeded(ctx, config.seed);
    Ok(Box::new(DdqnPolicy::new(config).context("agents.ddqn")?))
}

fn envelope(ctx: &BuildContext) -> anyhow::Result<Box<dyn Trainable>> {
    let mut config = ctx.scenario.agents.envelope.clone();
    config.seed = seeded(ctx, config.seed);
    Ok(Box::new(
        EnvelopePolicy::new(config).context("agents.envelope")?,
    ))
}

fn llm_ddqn(ctx: &BuildContext) -> anyhow::Result<Box<dyn Trainable>> {
    let mut config = ctx.scenario.agents.ddqn.clone();
    config.seed = seeded(ctx, config.seed);
    let policy = agents::LlmDdqnPolicy::new(&ctx.scenario.agents.llm, config, ctx.keep_raw_llm)
        .context("llm-ddqn")?;
    Ok(Box::new(policy))
}
