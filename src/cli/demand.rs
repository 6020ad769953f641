//! `skylane demand`: the demand an episode draws, as a SUMO route file.

use std::path::PathBuf;

use anyhow::{Context, bail};

use super::config::env_fallbacks;
use crate::session::{LlmOverrides, Resolved, ScenarioOverrides};

/// Arguments of `skylane demand`.
#[derive(clap::Args, Debug)]
pub struct DemandArgs {
    /// Scenario directory (holding scenario.toml) or scenario file.
    #[arg(long, default_value = "sumo-scenarios/aerial-highway")]
    pub scenario: PathBuf,
    /// UAVs to draw; overrides the scenario's demand.uavs.
    #[arg(long)]
    pub uavs: Option<usize>,
    /// The episode's seed (default: the scenario's episode.seed, which episode 0 runs).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The route file to write.
    #[arg(long, default_value = "demand.rou.xml")]
    pub out: PathBuf,
}

/// Runs `skylane demand`.
pub fn demand(args: DemandArgs) -> anyhow::Result<()> {
    let overrides = ScenarioOverrides {
        uavs: args.uavs,
        ..ScenarioOverrides::default()
    };
    let resolved = Resolved::from_file(
        &args.scenario,
        &env_fallbacks(),
        &overrides,
        &LlmOverrides::default(),
    )?;
    let seed = args.seed.unwrap_or(resolved.scenario.episode.seed);
    let Some(episode) = resolved.traffic.episode(seed)? else {
        bail!(
            "'{}' flies the demand files of its SUMO config, drawn by nobody; give --uavs N to draw one",
            args.scenario.display()
        );
    };
    std::fs::copy(&episode.route_file, &args.out)
        .with_context(|| format!("cannot write '{}'", args.out.display()))?;
    let background = resolved.scenario.demand.background;
    println!(
        "wrote {}: {} UAVs and {background} background vehicles drawn from seed {seed}",
        args.out.display(),
        episode.desired_mps.len()
    );
    Ok(())
}
