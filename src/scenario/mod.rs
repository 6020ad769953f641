//! Scenario files: the `scenario.toml` schema (SUMO inputs, episode settings, motion
//! geometry, the channel, agent and shield sections) with the seed paper's defaults.
//! Relative paths resolve against the scenario file's directory, so a copied scenario
//! directory just works. The checks live in `validate.rs`, SUMO's command line for an
//! episode in `command_line.rs`; the SUMO files a scenario names are read by
//! [`crate::inputs`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

use crate::inputs::SumoFiles;

mod command_line;
mod demand;
mod trace;
mod validate;

pub use demand::{BACKGROUND_TYPE, DemandSection, VTypeSection};
pub use trace::{TraceFormat, TraceSection};

/// Name of the scenario file looked up when `--scenario` names a directory.
pub const SCENARIO_FILE: &str = "scenario.toml";

/// What SUMO does when two vehicles collide (`--collision.action`). Only the actions that
/// keep every collision visible exactly once are offered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CollisionAction {
    /// SUMO removes both vehicles on the step of the collision.
    Remove,
    /// SUMO only warns (and keeps reporting the same event); skylane removes the pair.
    Warn,
}

impl CollisionAction {
    /// The value SUMO expects.
    pub fn as_sumo(self) -> &'static str {
        match self {
            CollisionAction::Remove => "remove",
            CollisionAction::Warn => "warn",
        }
    }
}

/// Which in-process door to libsumo a headless run uses (`--gui` always uses TraCI). Both
/// run the same SUMO build and fly bit-identical traffic; they differ in cost per step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SumoBackend {
    /// libsumo-cpp where its C interface is in the venv (scripts/setup.sh builds it), else
    /// libsumo: a venv without it (a wheel installed elsewhere) still runs.
    #[default]
    Auto,
    /// libsumo's Python module through embedded CPython.
    Libsumo,
    /// libsumo's C++ library through the C interface that scripts/setup-sumo-cpp.sh builds
    /// into the venv: no Python call per getter (docs/performance.md).
    LibsumoCpp,
}

impl SumoBackend {
    /// This process's libsumo through this door.
    pub fn open(self) -> Result<Box<dyn bridge::TrafficSim>, bridge::SimError> {
        Ok(match self {
            SumoBackend::Libsumo => Box::new(bridge::LibsumoSim::new()?),
            SumoBackend::LibsumoCpp => Box::new(bridge::LibsumoCppSim::new()?),
            SumoBackend::Auto => match bridge::LibsumoCppSim::new() {
                Ok(sim) => Box::new(sim),
                Err(bridge::SimError::Environment(why)) => {
                    tracing::debug!("libsumo through its Python module: {why}");
                    Box::new(bridge::LibsumoSim::new()?)
                }
                Err(other) => return Err(other),
            },
        })
    }
}

/// When a collision ends the episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EndOnCollision {
    /// The first collision ends the episode.
    Any,
    /// The episode ends once every UAV has collided.
    All,
    /// Collisions never end the episode.
    Never,
}

/// `[sumo]`: inputs and SUMO options.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SumoSection {
    /// The `.sumocfg` (network and default demand).
    pub config: PathBuf,
    /// Demand `.rou.xml`; replaces the config's route files when set.
    pub demand: Option<PathBuf>,
    /// SUMO's step length (s).
    pub step_length_s: f64,
    /// Time between two decisions (s); SUMO runs `decision_interval_s / step_length_s`
    /// sub-steps per decision.
    pub decision_interval_s: f64,
    /// vType id of the vehicles skylane controls.
    pub uav_type: String,
    /// SUMO's `--collision.action`, always passed explicitly.
    pub collision_action: CollisionAction,
    /// SUMO's `--collision.mingap-factor`; 0 counts only physical overlap as a collision.
    pub collision_mingap_factor: f64,
    /// How far ahead the leader gap is looked for (m).
    pub leader_lookahead_m: f64,
    /// Show SUMO's warnings (collision removals, etc.) on stderr; skylane records the
    /// collisions itself, so they are off by default.
    pub show_warnings: bool,
    /// Further SUMO command-line options, appended as given.
    pub extra_args: Vec<String>,
    /// With `--gui` (TraCI): how long sumo-gui may take to answer one command (s) before
    /// skylane gives up on it as hung instead of waiting forever.
    pub traci_timeout_s: f64,
    /// Without `--gui`: libsumo through its C++ library where setup built its C interface
    /// (`auto`, the default), or always through its Python module or its C++ library.
    /// Read, never written: both fly the same traffic, so it is no part of a run's
    /// settings (an eval's cells, a resumed run), and run.json says which one ran.
    #[serde(skip_serializing)]
    pub backend: SumoBackend,
}

impl Default for SumoSection {
    fn default() -> Self {
        Self {
            config: PathBuf::from("aerial-highway.sumocfg"),
            demand: None,
            step_length_s: 0.1,
            decision_interval_s: 1.0,
            uav_type: "uav".into(),
            collision_action: CollisionAction::Remove,
            collision_mingap_factor: 0.0,
            leader_lookahead_m: 200.0,
            show_warnings: false,
            extra_args: Vec::new(),
            traci_timeout_s: bridge::DEFAULT_TRACI_TIMEOUT.as_secs_f64(),
            backend: SumoBackend::default(),
        }
    }
}

/// `[episode]`: length, seed and termination.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EpisodeSection {
    /// Decision steps per episode (30 in the seed paper).
    pub steps: u32,
    /// Base seed; episode `e` runs SUMO and the policy with `seed + e`.
    pub seed: u64,
    /// When a collision ends the episode.
    pub end_on_collision: EndOnCollision,
}

impl Default for EpisodeSection {
    fn default() -> Self {
        Self {
            steps: 30,
            seed: 42,
            end_on_collision: EndOnCollision::Any,
        }
    }
}

/// `[motion]`: speeds and the 3D geometry of the lanes.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionSection {
    /// Speed range [v_min, v_max] (m/s) that normalises the transport reward.
    pub speed_range_mps: [f64; 2],
    /// Target speeds that FASTER/SLOWER step between (m/s), ascending.
    pub target_speeds_mps: Vec<f64>,
    /// Altitude of each lane index (m); index 0 is SUMO's rightmost lane.
    pub lane_altitudes_m: Vec<f64>,
}

impl Default for MotionSection {
    fn default() -> Self {
        Self {
            speed_range_mps: [5.0, 20.0],
            target_speeds_mps: vec![5.0, 10.0, 15.0, 20.0],
            lane_altitudes_m: vec![50.0, 75.0, 100.0, 125.0, 150.0],
        }
    }
}

/// Which safety shield runs between a policy's decision and SUMO (`--shield`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShieldMode {
    /// No shield: every action goes to SUMO as chosen (the seed paper's setting).
    #[default]
    None,
    /// Mask the transport actions that a time-to-collision and gap prediction finds
    /// unsafe over the next decision interval (`src/sim/shield.rs`).
    Ttc,
}

impl std::fmt::Display for ShieldMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ShieldMode::None => "none",
            ShieldMode::Ttc => "ttc",
        })
    }
}

/// `[shield]`: the safety shield and its thresholds (`src/sim/shield.rs` documents the
/// prediction; `results/shield/README.md` justifies the defaults: τ = 2 s leaves two
/// decisions to brake in, g = 2 m exceeds what the largest closing speed covers in one
/// SUMO step).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShieldSection {
    /// Which shield runs; `--shield` overrides it.
    pub mode: ShieldMode,
    /// τ: an action is unsafe if it brings the time-to-collision with a neighbour under
    /// this at any SUMO sub-step of the decision interval (s).
    pub ttc_s: f64,
    /// g: an action is unsafe if it brings a bumper-to-bumper gap under this (m).
    pub min_gap_m: f64,
}

impl Default for ShieldSection {
    fn default() -> Self {
        Self {
            mode: ShieldMode::None,
            ttc_s: 2.0,
            min_gap_m: 2.0,
        }
    }
}

/// `[agents]`: parameters of the policies. The component sections below are shared by
/// several policies (`rule` drives `rule`, `rule-meta` and `rule-llmmeta`, ...); a policy
/// with settings of its own has an `[agents.<name>]` section that its registry entry
/// checks through [`PolicySections`].
#[derive(Clone, Debug, Serialize, Deserialize)]
// Unknown keys are refused by `Scenario::load`, which tells them from policy sections.
#[serde(default)]
pub struct AgentsSection {
    /// The HAPS meta-controller decides every this many decision steps (its slower
    /// timescale); its command applies before the UAVs decide.
    pub meta_every_steps: u32,
    /// The time-gap rule.
    pub rule: agents::RuleConfig,
    /// The seed paper's Algorithm 1 meta-controller.
    pub rule_meta: agents::RuleMetaConfig,
    /// LLM agents: server, prompts, observation encoding, memory.
    pub llm: agents::LlmAgentsConfig,
    /// Double DQN baseline.
    pub ddqn: agents::rl::DdqnConfig,
    /// Envelope multi-objective Q-learning baseline.
    pub envelope: agents::rl::EnvelopeConfig,
    /// Sections of registered policies, by policy name, with their defaults filled in.
    #[serde(flatten, skip_deserializing)]
    pub policies: BTreeMap<String, toml::Value>,
}

impl Default for AgentsSection {
    fn default() -> Self {
        Self {
            meta_every_steps: 5,
            rule: agents::RuleConfig::default(),
            rule_meta: agents::RuleMetaConfig::default(),
            llm: agents::LlmAgentsConfig::default(),
            ddqn: agents::rl::DdqnConfig::default(),
            envelope: agents::rl::EnvelopeConfig::default(),
            policies: BTreeMap::new(),
        }
    }
}

impl AgentsSection {
    /// The `[agents.<name>]` section of a registered policy, if the scenario has one.
    pub fn policy_section(&self, name: &str) -> Option<&toml::Value> {
        self.policies.get(name)
    }

    /// The keys of the component sections and settings above.
    fn component_keys() -> Vec<String> {
        match toml::Value::try_from(AgentsSection::default()) {
            Ok(toml::Value::Table(table)) => table.keys().cloned().collect(),
            _ => Vec::new(),
        }
    }
}

/// The policies that have a section of their own in a scenario (`[agents.<name>]`). The
/// policy registry implements it, so the schema checks those sections without knowing
/// the policies.
pub trait PolicySections {
    /// Parses `name`'s section and returns it with its defaults filled in; `None` when no
    /// policy called `name` has a section.
    fn check(&self, name: &str, section: &toml::Value) -> Option<anyhow::Result<toml::Value>>;

    /// The names of the policies with a section, for the error that lists them.
    fn names(&self) -> Vec<&'static str>;
}

/// Checks every key of `[agents]` that is not a component section as the section of a
/// policy in `known`; returns them with their defaults filled in.
fn policy_sections(
    file: &Path,
    text: &str,
    table: &toml::Table,
    known: &dyn PolicySections,
) -> anyhow::Result<BTreeMap<String, toml::Value>> {
    let Some(agents) = table.get("agents").and_then(toml::Value::as_table) else {
        return Ok(BTreeMap::new());
    };
    let components = AgentsSection::component_keys();
    let mut sections = BTreeMap::new();
    for (key, value) in agents {
        if components.contains(key) {
            continue;
        }
        let Some(checked) = known.check(key, value) else {
            bail!(
                "{}: unknown key 'agents.{key}' (settings: {}; policy sections: {})",
                file.display(),
                components.join(", "),
                known.names().join(", ")
            );
        };
        let header = format!("[agents.{key}]");
        let line = text
            .lines()
            .position(|l| l.trim() == header)
            .map_or(String::new(), |n| format!("{}:", n + 1));
        let checked =
            checked.map_err(|err| anyhow::anyhow!("{}:{line} {header}: {err}", file.display()))?;
        sections.insert(key.clone(), checked);
    }
    Ok(sections)
}

/// A whole scenario file.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// SUMO inputs.
    pub sumo: SumoSection,
    /// Episode settings.
    pub episode: EpisodeSection,
    /// Motion settings.
    pub motion: MotionSection,
    /// Radio model (seed paper §System Model).
    pub channel: channel::ChannelConfig,
    /// Policy parameters.
    pub agents: AgentsSection,
    /// The safety shield between decide and actuate.
    pub shield: ShieldSection,
    /// Traffic drawn per episode (ours; unset `uavs` flies the SUMO config's demand).
    pub demand: DemandSection,
    /// The trace files' format.
    #[serde(skip_serializing_if = "TraceSection::is_default")]
    pub trace: TraceSection,
    /// Where the file was read from (not part of the file).
    #[serde(skip)]
    pub path: PathBuf,
}

impl Scenario {
    /// Reads `path` (a `scenario.toml` or a directory holding one) and resolves its
    /// relative paths, taking the keys the file leaves out from `fallbacks` where they are
    /// set (the CLI fills them from the environment) and checking the policies' own
    /// sections against `known`. It validates nothing else, so that overrides can be
    /// applied before the one validation ([`Scenario::validate`]).
    pub fn read_with(
        path: &Path,
        fallbacks: &Fallbacks,
        known: &dyn PolicySections,
    ) -> anyhow::Result<Scenario> {
        let file = if path.is_dir() {
            path.join(SCENARIO_FILE)
        } else {
            path.to_path_buf()
        };
        let text = std::fs::read_to_string(&file)
            .with_context(|| format!("cannot read scenario file '{}'", file.display()))?;
        let in_file =
            |err: toml::de::Error| anyhow::anyhow!("{}", toml_error_line(&file, &text, &err));
        let mut scenario: Scenario = toml::from_str(&text).map_err(in_file)?;
        // The same file as a plain table: the one way to tell a key the file leaves out
        // from one set to its default, and to find the policies' own sections.
        let table: toml::Table = toml::from_str(&text).map_err(in_file)?;
        scenario.agents.policies = policy_sections(&file, &text, &table, known)?;
        let base = file.parent().unwrap_or(Path::new(".")).to_path_buf();
        scenario.sumo.config = base.join(&scenario.sumo.config);
        scenario.sumo.demand = scenario.sumo.demand.map(|demand| base.join(demand));
        if let Some(pois) = &scenario.channel.tbs_poi_file {
            scenario.channel.tbs_poi_file = Some(base.join(pois));
        }
        scenario.path = file;
        fallbacks.fill(&mut scenario, &table);
        scenario.place_poi_stations()?;
        Ok(scenario)
    }

    /// Under `tbs_layout = "pois"`, reads the stations of `tbs_poi_file` into the channel's
    /// station list (positions, and heights, powers and azimuths where the POIs give them).
    fn place_poi_stations(&mut self) -> anyhow::Result<()> {
        let channel = &mut self.channel;
        let (Some(channel::TbsLayout::Pois), Some(file)) =
            (channel.tbs_layout, &channel.tbs_poi_file)
        else {
            return Ok(());
        };
        let pois = crate::inputs::read_station_pois(file)?;
        let all = |value: fn(&crate::inputs::StationPoi) -> Option<f64>, default: f64| {
            pois.iter()
                .map(|poi| value(poi).unwrap_or(default))
                .collect()
        };
        channel.tbs_positions = Some(pois.iter().map(|poi| poi.xy).collect());
        channel.tbs_heights_m = Some(all(|poi| poi.height_m, channel.tbs_height_m));
        channel.tbs_tx_powers_dbm = Some(all(|poi| poi.tx_power_dbm, channel.tbs_tx_power_dbm));
        // Azimuths come from the file only when every POI gives one; else all are drawn.
        channel.tbs_azimuths_deg = pois.iter().map(|poi| poi.azimuth_deg).collect();
        Ok(())
    }

    /// Replaces the demand with a user's `.rou.xml` (`--demand`), generated or not.
    pub fn set_demand(&mut self, demand: PathBuf) {
        self.sumo.demand = Some(demand);
        self.demand.uavs = None;
    }

    /// Number of SUMO sub-steps per decision.
    pub fn substeps(&self) -> u32 {
        (self.sumo.decision_interval_s / self.sumo.step_length_s).round() as u32
    }

    /// Altitude of a lane; lanes beyond the table keep the last altitude.
    pub fn altitude(&self, lane_index: i32) -> f64 {
        let table = &self.motion.lane_altitudes_m;
        table[(lane_index.max(0) as usize).min(table.len() - 1)]
    }

    /// Reads the SUMO config, once: the network and route files it names.
    pub fn sumo_files(&self) -> anyhow::Result<SumoFiles> {
        SumoFiles::read(&self.sumo.config)
    }

    /// The demand files the run uses: `--demand`, else the scenario's, else the route
    /// files named in the SUMO config; none when the demand is generated.
    pub fn demand_files(&self, files: &SumoFiles) -> Vec<PathBuf> {
        match &self.sumo.demand {
            _ if self.demand.generated() => Vec::new(),
            Some(demand) => vec![demand.clone()],
            None => files.routes.clone(),
        }
    }

    /// Flies `uavs` generated UAVs in place of any demand file (`--uavs`).
    pub fn set_generated_uavs(&mut self, uavs: usize) {
        self.demand.uavs = Some(uavs);
        self.sumo.demand = None;
    }
}

/// Values for scenario keys that a file leaves out, supplied from outside the file (the
/// CLI reads them from environment variables); `None` keeps the built-in default.
#[derive(Clone, Debug, Default)]
pub struct Fallbacks {
    /// `agents.llm.client.base_url`.
    pub llm_base_url: Option<String>,
    /// `agents.llm.client.api_key`.
    pub llm_api_key: Option<String>,
    /// `agents.llm.prompts.dir`.
    pub prompts_dir: Option<PathBuf>,
}

impl Fallbacks {
    /// Sets each key that `table`, the scenario file `scenario` was parsed from, leaves out.
    fn fill(&self, scenario: &mut Scenario, table: &toml::Table) {
        let has = |path: &[&str]| {
            let mut node = table;
            for (depth, key) in path.iter().enumerate() {
                match node.get(*key) {
                    Some(toml::Value::Table(next)) if depth + 1 < path.len() => node = next,
                    Some(_) => return depth + 1 == path.len(),
                    None => return false,
                }
            }
            false
        };
        let llm = &mut scenario.agents.llm;
        if let Some(url) = &self.llm_base_url
            && !has(&["agents", "llm", "client", "base_url"])
        {
            llm.client.base_url = url.clone();
        }
        if llm.client.api_key.is_none() {
            llm.client.api_key = self.llm_api_key.clone();
        }
        if let Some(dir) = &self.prompts_dir
            && !has(&["agents", "llm", "prompts", "dir"])
        {
            llm.prompts.dir = dir.clone();
        }
    }
}

/// One line naming file, line and column for a TOML parse or type error.
fn toml_error_line(file: &Path, text: &str, err: &toml::de::Error) -> String {
    let message = err.message().trim().replace('\n', " ");
    match err.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("{}:{line}:{column}: {message}", file.display())
        }
        None => format!("{}: {message}", file.display()),
    }
}
