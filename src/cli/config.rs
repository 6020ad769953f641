//! Configuration resolved in one place: the scenario file, then the environment for the
//! keys the file leaves out, then the command line's overrides, then one validation.
//! Environment variables are read here and nowhere else.

use std::path::{Path, PathBuf};

use anyhow::bail;

use super::args::{LlmArgs, ScenarioArgs};
use crate::network::vehicle_class;
use crate::scenario::{Fallbacks, Scenario, ShieldMode, count_uav_demand};

/// `agents.llm.client.base_url` when the scenario file names none.
pub const BASE_URL_VAR: &str = "OPENAI_BASE_URL";
/// `agents.llm.client.api_key` when the scenario file names none.
pub const API_KEY_VAR: &str = "OPENAI_API_KEY";
/// `agents.llm.prompts.dir` when the scenario file names none.
pub const PROMPTS_DIR_VAR: &str = "SKYLANE_PROMPTS_DIR";

/// The environment's stand-ins for scenario keys a file leaves out; empty variables
/// count as unset.
pub fn env_fallbacks() -> Fallbacks {
    fallbacks_from(|name| std::env::var(name).ok())
}

/// [`env_fallbacks`] over any variable lookup (for tests).
pub fn fallbacks_from(var: impl Fn(&str) -> Option<String>) -> Fallbacks {
    let nonempty = |name: &str| var(name).filter(|value| !value.trim().is_empty());
    Fallbacks {
        llm_base_url: nonempty(BASE_URL_VAR),
        llm_api_key: nonempty(API_KEY_VAR),
        prompts_dir: var(PROMPTS_DIR_VAR)
            .filter(|value| !value.is_empty())
            .map(PathBuf::from),
    }
}

/// Loads and validates a scenario with the environment's fallbacks and no overrides.
pub fn load(path: &Path) -> anyhow::Result<Scenario> {
    let scenario = Scenario::read_with(path, &env_fallbacks())?;
    scenario.validate()?;
    Ok(scenario)
}

/// A scenario ready to run: every override applied, validated once, its demand checked
/// for UAVs and its network's roads read.
pub struct Resolved {
    /// The resolved scenario (what run.json records).
    pub scenario: Scenario,
    /// The roads the stations are laid out along.
    pub roads: channel::Roads,
}

impl Resolved {
    /// Reads the SUMO config and the network once: rejects a demand without UAVs and a
    /// lane-altitude table narrower than the UAVs' widest road, and reads the roads.
    pub fn new(scenario: Scenario) -> anyhow::Result<Resolved> {
        let files = scenario.sumo_files()?;
        let demand = scenario.demand_files(&files);
        if count_uav_demand(&demand, &scenario.sumo.uav_type)? == 0 {
            let names: Vec<String> = demand.iter().map(|p| p.display().to_string()).collect();
            bail!(
                "demand '{}' has no vehicles of type '{}' for skylane to control",
                names.join(","),
                scenario.sumo.uav_type
            );
        }
        let network = files.network()?;
        let vclass = vehicle_class(&demand, &scenario.sumo.uav_type)?;
        scenario.check_lane_altitudes(&network, &vclass)?;
        let roads = network.roads_for(&vclass)?;
        Ok(Resolved { scenario, roads })
    }

    /// The scenario's stations, laid out from `seed`, and a radio engine over them.
    pub fn radio_engine(&self, seed: u64) -> anyhow::Result<channel::RadioEngine> {
        radio_engine(&self.scenario, &self.roads, seed)
    }
}

/// The roads of a scenario's network that its UAVs may use (for tools that need no
/// resolved demand, such as the probe).
pub fn scenario_roads(scenario: &Scenario) -> anyhow::Result<channel::Roads> {
    let files = scenario.sumo_files()?;
    let vclass = vehicle_class(&scenario.demand_files(&files), &scenario.sumo.uav_type)?;
    files.network()?.roads_for(&vclass)
}

/// The scenario's stations laid out over `roads` and a radio engine over them.
pub fn radio_engine(
    scenario: &Scenario,
    roads: &channel::Roads,
    seed: u64,
) -> anyhow::Result<channel::RadioEngine> {
    let in_file =
        |err: channel::ChannelError| anyhow::anyhow!("{}: {err}", scenario.path.display());
    let stations = channel::layout_stations(&scenario.channel, roads, seed).map_err(in_file)?;
    channel::RadioEngine::new(scenario.channel.clone(), stations, seed).map_err(in_file)
}

/// Applies the --shield and --layout-seed overrides that `run`, `train` and `eval` share.
pub(super) fn apply_shield_and_layout(
    scenario: &mut Scenario,
    shield: Option<ShieldMode>,
    layout_seed: Option<u64>,
) {
    if let Some(shield) = shield {
        scenario.shield.mode = shield;
    }
    if let Some(seed) = layout_seed {
        scenario.channel.tbs_layout_seed = Some(seed);
    }
}

impl ScenarioArgs {
    /// The scenario as `run` and `train` use it: file, environment, these overrides and
    /// the LLM flags, in that order of increasing precedence.
    pub fn resolve(&self, llm: &LlmArgs) -> anyhow::Result<Resolved> {
        let mut scenario = Scenario::read_with(&self.scenario, &env_fallbacks())?;
        scenario.validate_all_but_channel()?;
        self.apply(&mut scenario)?;
        llm.apply(&mut scenario)?;
        Resolved::new(scenario)
    }

    /// Applies --demand, --seed, --layout-seed and --stations, then validates the channel they change.
    fn apply(&self, scenario: &mut Scenario) -> anyhow::Result<()> {
        if let Some(demand) = &self.demand {
            if !demand.is_file() {
                bail!("--demand '{}' does not exist", demand.display());
            }
            scenario.set_demand(demand.clone());
        }
        if let Some(seed) = self.seed {
            scenario.episode.seed = seed;
        }
        apply_shield_and_layout(scenario, self.shield, self.layout_seed);
        if let Some(stations) = self.stations {
            let channel = &mut scenario.channel;
            channel.n_tbs = stations;
            if matches!(
                channel.layout(),
                channel::TbsLayout::List | channel::TbsLayout::Pois
            ) {
                // A count replaces hand-placed stations with the default generated layout.
                channel.tbs_layout = None;
                channel.tbs_poi_file = None;
            }
            channel.tbs_positions = None;
            channel.tbs_azimuths_deg = None;
            channel.tbs_heights_m = None;
            channel.tbs_tx_powers_dbm = None;
        }
        scenario
            .channel
            .validate()
            .map_err(|err| match self.stations {
                Some(stations) => anyhow::anyhow!("--stations {stations}: {err}"),
                None => anyhow::anyhow!("{}: {err}", scenario.path.display()),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let pairs: Vec<(String, String)> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |name| {
            pairs
                .iter()
                .find(|(k, _)| k == name)
                .map(|(_, v)| v.clone())
        }
    }

    fn scenario_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo-scenarios/aerial-highway")
    }

    #[test]
    fn empty_variables_count_as_unset() {
        let fallbacks = fallbacks_from(env(&[(BASE_URL_VAR, " "), (PROMPTS_DIR_VAR, "")]));
        assert!(fallbacks.llm_base_url.is_none());
        assert!(fallbacks.llm_api_key.is_none());
        assert!(fallbacks.prompts_dir.is_none());
    }

    #[test]
    fn flag_beats_file_beats_environment_beats_default() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("scenario.toml");
        let original = std::fs::read_to_string(scenario_dir().join("scenario.toml")).unwrap();
        let config = scenario_dir().join("aerial-highway.sumocfg");
        let text = original.replace(
            "config = \"aerial-highway.sumocfg\"",
            &format!("config = {:?}", config.display().to_string()),
        );
        let fallbacks = fallbacks_from(env(&[
            (BASE_URL_VAR, "http://env:1/v1"),
            (API_KEY_VAR, "sk-env"),
            (PROMPTS_DIR_VAR, "/env/prompts"),
        ]));
        std::fs::write(&file, &text).unwrap();
        let from_env = Scenario::read_with(&file, &fallbacks).unwrap();
        let client = &from_env.agents.llm.client;
        assert_eq!(client.base_url, "http://env:1/v1");
        assert_eq!(client.api_key.as_deref(), Some("sk-env"));
        assert_eq!(
            from_env.agents.llm.prompts.dir,
            PathBuf::from("/env/prompts")
        );

        let pure = Scenario::read_with(&file, &Fallbacks::default()).unwrap();
        assert_eq!(
            pure.agents.llm.client.base_url,
            agents::llm::config::DEFAULT_BASE_URL
        );
        assert_eq!(
            pure.agents.llm.prompts.dir,
            agents::llm::prompt::default_prompts_dir()
        );

        let in_file = format!(
            "{text}\n[agents.llm.client]\nbase_url = \"http://file:2/v1\"\napi_key = \"sk-file\"\n\n[agents.llm.prompts]\ndir = \"/file/prompts\"\n"
        );
        std::fs::write(&file, in_file).unwrap();
        let mut from_file = Scenario::read_with(&file, &fallbacks).unwrap();
        let client = &from_file.agents.llm.client;
        assert_eq!(client.base_url, "http://file:2/v1");
        assert_eq!(client.api_key.as_deref(), Some("sk-file"));
        assert_eq!(
            from_file.agents.llm.prompts.dir,
            PathBuf::from("/file/prompts")
        );

        let flags = LlmArgs {
            llm_base_url: Some("http://flag:3/v1".into()),
            ..LlmArgs::default()
        };
        flags.apply(&mut from_file).unwrap();
        assert_eq!(from_file.agents.llm.client.base_url, "http://flag:3/v1");
    }
}
