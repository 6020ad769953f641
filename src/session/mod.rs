//! What a driver sets up before its first episode, as a library: the scenario resolved
//! with its overrides ([`resolve`]), then a [`Session`]: the output directory, SUMO
//! started once (so a bad config is rejected before any trace file exists), run.json,
//! the radio engine and the open traces. [`train`] is the training loop over a session.
//! The CLI is one driver of it, the Python envs another.

use std::path::Path;
use std::time::Duration;

use anyhow::Context;
use bridge::{TraciSim, TrafficSim};

use crate::scenario::Scenario;
use crate::sim::{EpisodeRunner, TraceSink};
use crate::trace::{open_traces, prepare_out_dir};

pub mod resolve;
pub mod train;

pub use resolve::{
    API_KEY_VAR, BASE_URL_VAR, LlmOverrides, OverrideError, PROMPTS_DIR_VAR, Resolved,
    ScenarioOverrides, apply_shield_and_layout, load_scenario, radio_engine, read_scenario,
    scenario_roads,
};

/// How a session runs SUMO and what it writes.
#[derive(Clone, Copy, Debug)]
pub struct SessionOptions<'a> {
    /// Output directory.
    pub out: &'a Path,
    /// Watch the run in sumo-gui (TraCI) instead of in-process libsumo.
    pub gui: bool,
    /// Append to existing traces (a resumed training run) instead of replacing them.
    pub append: bool,
    /// Also write every raw LLM request and reply to `llm.jsonl`.
    pub llm_log: bool,
}

/// Everything an episode loop needs besides the scenario and the policy.
pub struct Session {
    /// The started traffic simulation.
    pub sim: Box<dyn TrafficSim>,
    /// The radio engine over the scenario's stations.
    pub radio: channel::RadioEngine,
    /// The open traces, in the scenario's `[trace] format`.
    pub traces: Box<dyn TraceSink>,
}

impl Session {
    /// Prepares the output directory, starts SUMO with the scenario's seed, opens the
    /// traces and writes run.json for `policy`.
    pub fn open(
        resolved: &Resolved,
        policy: &str,
        options: SessionOptions<'_>,
    ) -> anyhow::Result<Session> {
        let scenario = &resolved.scenario;
        let out = options.out;
        prepare_out_dir(out)?;
        let mut sim: Box<dyn TrafficSim> = if options.gui {
            Box::new(
                TraciSim::new(true)?
                    .with_timeout(Duration::from_secs_f64(scenario.sumo.traci_timeout_s)),
            )
        } else {
            scenario.sumo.backend.open()?
        };
        let radio = resolved.radio_engine(scenario.episode.seed)?;
        sim.start(&scenario.sumo_args(scenario.episode.seed))
            .map_err(|err| crate::sim::sumo_context(err, scenario))?;
        // Traces first: a resume refused for its format leaves run.json as it was.
        let traces = open_traces(out, scenario.trace.format, options.append, options.llm_log)?;
        write_run_json(out, scenario, policy, &*sim)?;
        Ok(Session { sim, radio, traces })
    }

    /// The runner for the next episode of the resolved scenario.
    pub fn runner<'a>(&'a mut self, resolved: &'a Resolved) -> EpisodeRunner<'a> {
        EpisodeRunner::new(
            &resolved.scenario,
            &resolved.traffic,
            &mut *self.sim,
            &mut self.radio,
            &mut *self.traces,
        )
    }
}

/// Writes OUT/run.json: versions, policy, seed and the resolved scenario (never the API
/// key, which the scenario does not serialise).
pub fn write_run_json(
    out: &Path,
    scenario: &Scenario,
    policy: &str,
    sim: &dyn TrafficSim,
) -> anyhow::Result<()> {
    let run = serde_json::json!({
        "skylane_version": env!("CARGO_PKG_VERSION"),
        "git_commit": env!("SKYLANE_GIT_COMMIT"),
        "backend": format!("{:?}", sim.backend()),
        "sumo_version": sim.version()?,
        "policy": policy,
        "seed": scenario.episode.seed,
        "scenario_file": scenario.path.display().to_string(),
        "scenario": scenario,
    });
    let path = out.join("run.json");
    std::fs::write(&path, serde_json::to_string_pretty(&run)?)
        .with_context(|| format!("cannot write '{}'", path.display()))
}
