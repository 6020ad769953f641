//! A scenario made ready to run, in one order whatever the driver: the file, then the
//! [`Fallbacks`] for the keys it leaves out, then the driver's overrides (the CLI's
//! flags, the Python env's keyword arguments) as plain structs, then one validation, and
//! the network's roads read once. Nothing here reads the environment; a driver that
//! wants environment fallbacks fills [`Fallbacks`] from the variables named below.

use std::path::{Path, PathBuf};

use anyhow::bail;

use crate::inputs::{SumoFiles, count_uav_demand, uav_ids_in_demand, vehicle_class, vtype_class};
use crate::policies::SECTIONS;
use crate::scenario::{Fallbacks, Scenario, ShieldMode, TraceFormat};
use crate::traffic::Traffic;

/// The variable that stands in for `agents.llm.client.base_url` when a file names none.
pub const BASE_URL_VAR: &str = "OPENAI_BASE_URL";
/// The variable that stands in for `agents.llm.client.api_key`; the evaluation grid also
/// hands the key to its cells through it, never on a command line.
pub const API_KEY_VAR: &str = "OPENAI_API_KEY";
/// The variable that stands in for `agents.llm.prompts.dir` when a file names none.
pub const PROMPTS_DIR_VAR: &str = "SKYLANE_PROMPTS_DIR";

/// Reads a scenario file with `fallbacks`, checking the policies' own sections against
/// the registry; validates nothing else.
pub fn read_scenario(path: &Path, fallbacks: &Fallbacks) -> anyhow::Result<Scenario> {
    Scenario::read_with(path, fallbacks, &SECTIONS)
}

/// Reads and validates a scenario with `fallbacks` and no overrides.
pub fn load_scenario(path: &Path, fallbacks: &Fallbacks) -> anyhow::Result<Scenario> {
    let scenario = read_scenario(path, fallbacks)?;
    scenario.validate()?;
    Ok(scenario)
}

/// What a driver changes in a scenario for one run; `None` keeps the file's value.
#[derive(Clone, Debug, Default)]
pub struct ScenarioOverrides {
    /// A demand file (`.rou.xml`) replacing the scenario's.
    pub demand: Option<PathBuf>,
    /// Generated demand with this many UAVs (`demand.uavs`), replacing any demand file.
    pub uavs: Option<usize>,
    /// The base seed (`episode.seed`).
    pub seed: Option<u64>,
    /// The station layout's own seed (`channel.tbs_layout_seed`).
    pub layout_seed: Option<u64>,
    /// The number of terrestrial stations (`channel.n_tbs`), laid out by the default
    /// generated layout in place of hand-placed ones.
    pub stations: Option<usize>,
    /// The safety shield (`shield.mode`).
    pub shield: Option<ShieldMode>,
    /// The trace files' format (`trace.format`).
    pub trace_format: Option<TraceFormat>,
}

/// Why an override could not be applied; each driver names the override its own way.
#[derive(Debug, thiserror::Error)]
pub enum OverrideError {
    /// A demand file and generated demand were both asked for.
    #[error("a demand file ({}) and {uavs} generated UAVs were both asked for; give one", .demand.display())]
    DemandAndUavs {
        /// The demand file.
        demand: PathBuf,
        /// The UAV count.
        uavs: usize,
    },
    /// Generated demand with no UAV.
    #[error("0 UAVs: generated demand needs at least 1")]
    NoUavs,
    /// The demand file does not exist.
    #[error("demand file '{}' does not exist", .0.display())]
    MissingDemand(PathBuf),
    /// The station count makes the channel invalid.
    #[error("{count} stations: {source}")]
    Stations {
        /// The count asked for.
        count: usize,
        /// What the channel's validation said.
        source: channel::ChannelError,
    },
    /// The scenario's own channel section is invalid.
    #[error("{}: {source}", .file.display())]
    Channel {
        /// The scenario file.
        file: PathBuf,
        /// What the channel's validation said.
        source: channel::ChannelError,
    },
}

impl ScenarioOverrides {
    /// Applies the overrides, then validates the channel they change.
    pub fn apply(&self, scenario: &mut Scenario) -> Result<(), OverrideError> {
        match (&self.demand, self.uavs) {
            (Some(demand), Some(uavs)) => {
                return Err(OverrideError::DemandAndUavs {
                    demand: demand.clone(),
                    uavs,
                });
            }
            (None, Some(0)) => return Err(OverrideError::NoUavs),
            (None, Some(uavs)) => scenario.set_generated_uavs(uavs),
            _ => {}
        }
        if let Some(demand) = &self.demand {
            if !demand.is_file() {
                return Err(OverrideError::MissingDemand(demand.clone()));
            }
            scenario.set_demand(demand.clone());
        }
        if let Some(seed) = self.seed {
            scenario.episode.seed = seed;
        }
        if let Some(format) = self.trace_format {
            scenario.trace.format = format;
        }
        apply_shield_and_layout(scenario, self.shield, self.layout_seed);
        if let Some(stations) = self.stations {
            replace_station_count(&mut scenario.channel, stations);
        }
        scenario
            .channel
            .validate()
            .map_err(|source| match self.stations {
                Some(count) => OverrideError::Stations { count, source },
                None => OverrideError::Channel {
                    file: scenario.path.clone(),
                    source,
                },
            })
    }
}

/// A station count replaces hand-placed stations with the default generated layout.
fn replace_station_count(channel: &mut channel::ChannelConfig, stations: usize) {
    channel.n_tbs = stations;
    if matches!(
        channel.layout(),
        channel::TbsLayout::List | channel::TbsLayout::Pois
    ) {
        channel.tbs_layout = None;
        channel.tbs_poi_file = None;
    }
    channel.tbs_positions = None;
    channel.tbs_azimuths_deg = None;
    channel.tbs_heights_m = None;
    channel.tbs_tx_powers_dbm = None;
}

/// Applies the shield and layout-seed overrides that every driver shares (the grid too).
pub fn apply_shield_and_layout(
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

/// What a driver changes in `[agents.llm]`; the values are taken as given (the driver
/// checks them against its own naming first).
#[derive(Clone, Debug, Default)]
pub struct LlmOverrides {
    /// Base URL of an OpenAI-compatible server, up to `/v1`.
    pub base_url: Option<String>,
    /// Model name the server serves.
    pub model: Option<String>,
    /// Per-request timeout (s).
    pub timeout_s: Option<f64>,
    /// The UAV experience memory; the meta-controller's goes next to it as
    /// `<stem>-meta.jsonl`.
    pub memory: Option<PathBuf>,
    /// Experiences recalled per class into each prompt.
    pub recall: Option<usize>,
    /// The reward from which an experience counts as good.
    pub good_reward: Option<f64>,
}

impl LlmOverrides {
    /// Writes the overrides into the scenario's `[agents.llm]`.
    pub fn apply(&self, scenario: &mut Scenario) {
        let llm = &mut scenario.agents.llm;
        if let Some(url) = &self.base_url {
            llm.client.base_url = url.clone();
        }
        if let Some(model) = &self.model {
            llm.client.model = model.clone();
        }
        if let Some(timeout) = self.timeout_s {
            llm.client.timeout_s = timeout;
        }
        if let Some(memory) = &self.memory {
            let stem = memory
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            llm.uav_memory = Some(memory.clone());
            llm.meta_memory = Some(memory.with_file_name(format!("{stem}-meta.jsonl")));
        }
        if let Some(k) = self.recall {
            llm.memory.k = k;
        }
        if let Some(threshold) = self.good_reward {
            llm.memory.good_min_reward = threshold;
        }
    }
}

/// A scenario ready to run: every override applied, validated once, its demand checked
/// for UAVs and its network's roads read.
pub struct Resolved {
    /// The resolved scenario (what run.json records).
    pub scenario: Scenario,
    /// The roads the stations are laid out along.
    pub roads: channel::Roads,
    /// Where each episode's demand comes from.
    pub traffic: Traffic,
}

impl Resolved {
    /// Reads `path` with `fallbacks`, applies the overrides (the LLM ones last) and
    /// resolves the result.
    pub fn from_file(
        path: &Path,
        fallbacks: &Fallbacks,
        overrides: &ScenarioOverrides,
        llm: &LlmOverrides,
    ) -> anyhow::Result<Resolved> {
        let mut scenario = read_scenario(path, fallbacks)?;
        scenario.validate_all_but_channel()?;
        overrides.apply(&mut scenario)?;
        llm.apply(&mut scenario);
        Resolved::new(scenario)
    }

    /// Reads the SUMO config and the network once: rejects a demand file without UAVs
    /// and a lane-altitude table narrower than the UAVs' widest road, reads the roads and
    /// prepares the demand.
    pub fn new(scenario: Scenario) -> anyhow::Result<Resolved> {
        let files = scenario.sumo_files()?;
        if !scenario.demand.generated() {
            check_demand_has_uavs(&scenario, &files)?;
        }
        let network = files.network()?;
        let vclass = uav_vehicle_class(&scenario, &files)?;
        scenario.check_lane_altitudes(&network, &vclass)?;
        let roads = network.roads_for(&vclass)?;
        let traffic = Traffic::new(&scenario, &files, &network, &vclass)?;
        Ok(Resolved {
            scenario,
            roads,
            traffic,
        })
    }

    /// Every UAV an episode can bring, in demand order.
    pub fn uav_ids(&self) -> anyhow::Result<Vec<String>> {
        if let Some(ids) = self.traffic.uav_ids() {
            return Ok(ids);
        }
        let scenario = &self.scenario;
        let files = scenario.sumo_files()?;
        uav_ids_in_demand(&scenario.demand_files(&files), &scenario.sumo.uav_type)
    }

    /// The scenario's stations, laid out from `seed`, and a radio engine over them.
    pub fn radio_engine(&self, seed: u64) -> anyhow::Result<channel::RadioEngine> {
        radio_engine(&self.scenario, &self.roads, seed)
    }
}

/// A demand file must bring vehicles of the UAV type, or there is nothing to control.
fn check_demand_has_uavs(scenario: &Scenario, files: &SumoFiles) -> anyhow::Result<()> {
    let demand = scenario.demand_files(files);
    if count_uav_demand(&demand, &scenario.sumo.uav_type)? == 0 {
        let names: Vec<String> = demand.iter().map(|p| p.display().to_string()).collect();
        bail!(
            "demand '{}' has no vehicles of type '{}' for skylane to control",
            names.join(","),
            scenario.sumo.uav_type
        );
    }
    Ok(())
}

/// The UAVs' vehicle class: generated UAVs take it from the SUMO config's own vType if it
/// defines one, else from `[demand.uav_vtype]`; a demand file's from its vType.
fn uav_vehicle_class(scenario: &Scenario, files: &SumoFiles) -> anyhow::Result<String> {
    let uav_type = &scenario.sumo.uav_type;
    if scenario.demand.generated() {
        return Ok(vtype_class(&files.additionals, uav_type)?
            .unwrap_or_else(|| scenario.demand.uav_vtype.vclass.clone()));
    }
    vehicle_class(&scenario.demand_files(files), uav_type)
}

/// The roads of a scenario's network that its UAVs may use (for tools that need no
/// resolved demand, such as the probe).
pub fn scenario_roads(scenario: &Scenario) -> anyhow::Result<channel::Roads> {
    let files = scenario.sumo_files()?;
    let vclass = uav_vehicle_class(scenario, &files)?;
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
