//! Scenario files: `scenario.toml` with SUMO inputs, episode settings, motion geometry
//! and the channel and agent sections. Relative paths resolve against the scenario
//! file's directory, so a copied scenario directory just works.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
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
/// prediction; the note of issue 12 justifies the defaults).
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
/// checks (see [`crate::policies`]).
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

/// Checks every key of `[agents]` that is not a component section as the section of a
/// registered policy; returns them with their defaults filled in.
fn policy_sections(
    file: &Path,
    text: &str,
    table: &toml::Table,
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
        let Some(section) = crate::policies::lookup(key)
            .ok()
            .and_then(|entry| entry.section)
        else {
            let policies: Vec<&str> = crate::policies::REGISTRY
                .iter()
                .filter(|entry| entry.section.is_some())
                .map(|entry| entry.name)
                .collect();
            bail!(
                "{}: unknown key 'agents.{key}' (settings: {}; policy sections: {})",
                file.display(),
                components.join(", "),
                policies.join(", ")
            );
        };
        let header = format!("[agents.{key}]");
        let line = text
            .lines()
            .position(|l| l.trim() == header)
            .map_or(String::new(), |n| format!("{}:", n + 1));
        let checked = (section.check)(value)
            .map_err(|err| anyhow::anyhow!("{}:{line} {header}: {err}", file.display()))?;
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
    /// Where the file was read from (not part of the file).
    #[serde(skip)]
    pub path: PathBuf,
}

impl Scenario {
    /// Loads `path` (a `scenario.toml` or a directory holding one), resolves relative
    /// paths and validates every section.
    pub fn load(path: &Path) -> anyhow::Result<Scenario> {
        let scenario = Scenario::read(path)?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads `path` like [`Scenario::load`] but validates nothing, so that overrides can
    /// be applied before the one validation.
    pub fn read(path: &Path) -> anyhow::Result<Scenario> {
        Scenario::read_with(path, &Fallbacks::default())
    }

    /// [`Scenario::read`], taking the keys the file leaves out from `fallbacks` where
    /// they are set (the CLI fills them from the environment).
    pub fn read_with(path: &Path, fallbacks: &Fallbacks) -> anyhow::Result<Scenario> {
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
        scenario.agents.policies = policy_sections(&file, &text, &table)?;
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
        let pois = crate::network::read_station_pois(file)?;
        let all = |value: fn(&crate::network::StationPoi) -> Option<f64>, default: f64| {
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

    /// Replaces the demand with a user's `.rou.xml` (`--demand`).
    pub fn set_demand(&mut self, demand: PathBuf) {
        self.sumo.demand = Some(demand);
    }

    /// Checks values that would otherwise fail mid-run.
    pub fn validate(&self) -> anyhow::Result<()> {
        self.validate_all_but_channel()?;
        self.channel
            .validate()
            .map_err(|err| anyhow::anyhow!("{}: {err}", self.path.display()))
    }

    /// [`Scenario::validate`] without the `[channel]` section, for callers that override
    /// the channel first and validate it themselves.
    pub fn validate_all_but_channel(&self) -> anyhow::Result<()> {
        let where_ = self.path.display();
        let sumo = &self.sumo;
        if !sumo.config.is_file() {
            bail!(
                "{where_}: sumo.config '{}' does not exist",
                sumo.config.display()
            );
        }
        if let Some(demand) = &sumo.demand
            && !demand.is_file()
        {
            bail!(
                "{where_}: demand file '{}' does not exist",
                demand.display()
            );
        }
        if !(sumo.step_length_s > 0.0 && sumo.step_length_s.is_finite()) {
            bail!(
                "{where_}: sumo.step_length_s must be positive, got {}",
                sumo.step_length_s
            );
        }
        let ratio = sumo.decision_interval_s / sumo.step_length_s;
        if !(ratio >= 1.0 && (ratio - ratio.round()).abs() < 1e-6) {
            bail!(
                "{where_}: sumo.decision_interval_s ({}) must be a positive whole multiple of sumo.step_length_s ({})",
                sumo.decision_interval_s,
                sumo.step_length_s
            );
        }
        if sumo.leader_lookahead_m.is_nan() || sumo.leader_lookahead_m <= 0.0 {
            bail!("{where_}: sumo.leader_lookahead_m must be positive");
        }
        // Duration::from_secs_f64 panics on values that are not finite and positive.
        if !(sumo.traci_timeout_s > 0.0 && sumo.traci_timeout_s.is_finite()) {
            bail!(
                "{where_}: sumo.traci_timeout_s must be a positive number of seconds, got {}",
                sumo.traci_timeout_s
            );
        }
        if self.agents.meta_every_steps == 0 {
            bail!("{where_}: agents.meta_every_steps must be at least 1");
        }
        if self.episode.steps == 0 {
            bail!("{where_}: episode.steps must be at least 1");
        }
        self.validate_shield()?;
        self.validate_motion()
    }

    /// Checks `[shield]`.
    fn validate_shield(&self) -> anyhow::Result<()> {
        let where_ = self.path.display();
        let shield = &self.shield;
        if !(shield.ttc_s > 0.0 && shield.ttc_s.is_finite()) {
            bail!(
                "{where_}: shield.ttc_s must be a positive number of seconds, got {}",
                shield.ttc_s
            );
        }
        if !(shield.min_gap_m >= 0.0 && shield.min_gap_m.is_finite()) {
            bail!(
                "{where_}: shield.min_gap_m must be a number of metres >= 0, got {}",
                shield.min_gap_m
            );
        }
        Ok(())
    }

    /// Checks `[motion]`.
    fn validate_motion(&self) -> anyhow::Result<()> {
        let where_ = self.path.display();
        let motion = &self.motion;
        let [v_min, v_max] = motion.speed_range_mps;
        if !(v_min >= 0.0 && v_max > v_min) {
            bail!(
                "{where_}: motion.speed_range_mps must be [v_min, v_max] with 0 <= v_min < v_max, got [{v_min}, {v_max}]"
            );
        }
        let levels = &motion.target_speeds_mps;
        if levels.is_empty()
            || levels.windows(2).any(|pair| pair[0] >= pair[1])
            || levels.iter().any(|&level| level < v_min || level > v_max)
        {
            bail!(
                "{where_}: motion.target_speeds_mps must be ascending, non-empty and inside speed_range_mps, got {levels:?}"
            );
        }
        if motion.lane_altitudes_m.is_empty()
            || motion
                .lane_altitudes_m
                .iter()
                .any(|z| !z.is_finite() || *z < 0.0)
        {
            bail!("{where_}: motion.lane_altitudes_m must list a non-negative altitude per lane");
        }
        Ok(())
    }

    /// Checks that `[motion] lane_altitudes_m` gives an altitude to every lane of the
    /// widest road UAVs of class `vclass` may use, so no UAV flies at an altitude the
    /// table does not know.
    pub fn check_lane_altitudes(
        &self,
        network: &crate::network::Network,
        vclass: &str,
    ) -> anyhow::Result<()> {
        let table = self.motion.lane_altitudes_m.len();
        match network.widest_edge_for(vclass) {
            None => bail!(
                "network '{}' has no road that vehicles of class '{vclass}' (vType '{}') may use",
                network.path.display(),
                self.sumo.uav_type
            ),
            Some(edge) if edge.lanes.len() > table => bail!(
                "{}: motion.lane_altitudes_m gives {table} altitudes, but edge '{}' of '{}' has {} lanes that UAVs (vClass '{vclass}') may use; give one altitude per lane index 0..{}",
                self.path.display(),
                edge.id,
                network.path.display(),
                edge.lanes.len(),
                edge.lanes.len() - 1
            ),
            Some(_) => Ok(()),
        }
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
        let config = &self.sumo.config;
        let text = std::fs::read_to_string(config)
            .with_context(|| format!("cannot read SUMO config '{}'", config.display()))?;
        let doc = roxmltree::Document::parse(&text).map_err(|err| {
            anyhow::anyhow!("SUMO config '{}' is not valid XML: {err}", config.display())
        })?;
        let base = config.parent().unwrap_or(Path::new("."));
        let net = doc
            .descendants()
            .find(|node| node.has_tag_name("net-file"))
            .and_then(|node| node.attribute("value"))
            .with_context(|| format!("SUMO config '{}' names no net-file", config.display()))?;
        let routes = doc
            .descendants()
            .filter(|node| node.has_tag_name("route-files"))
            .filter_map(|node| node.attribute("value"))
            .flat_map(|value| value.split(',').map(|part| base.join(part.trim())))
            .collect();
        Ok(SumoFiles {
            net: base.join(net),
            routes,
        })
    }

    /// The demand files the run uses: `--demand`, else the scenario's, else the route
    /// files named in the SUMO config.
    pub fn demand_files(&self, files: &SumoFiles) -> Vec<PathBuf> {
        match &self.sumo.demand {
            Some(demand) => vec![demand.clone()],
            None => files.routes.clone(),
        }
    }

    /// SUMO arguments for an episode with this seed.
    pub fn sumo_args(&self, seed: u64) -> Vec<String> {
        let sumo = &self.sumo;
        let mut args = vec![
            "-c".to_string(),
            sumo.config.display().to_string(),
            "--step-length".into(),
            sumo.step_length_s.to_string(),
            "--seed".into(),
            seed.to_string(),
            "--collision.action".into(),
            sumo.collision_action.as_sumo().into(),
            "--collision.mingap-factor".into(),
            sumo.collision_mingap_factor.to_string(),
            "--no-step-log".into(),
            "true".into(),
        ];
        if !sumo.show_warnings {
            args.push("--no-warnings".into());
            args.push("true".into());
        }
        if let Some(demand) = &sumo.demand {
            args.push("--route-files".into());
            args.push(demand.display().to_string());
        }
        args.extend(sumo.extra_args.iter().cloned());
        args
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

/// The files a SUMO config names, read by [`Scenario::sumo_files`].
#[derive(Clone, Debug)]
pub struct SumoFiles {
    /// The network (`net-file`).
    pub net: PathBuf,
    /// The route files (`route-files`), possibly none.
    pub routes: Vec<PathBuf>,
}

impl SumoFiles {
    /// Reads the network.
    pub fn network(&self) -> anyhow::Result<crate::network::Network> {
        crate::network::Network::read(&self.net)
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

/// A demand file's text, with a one-line error naming it.
pub(crate) fn read_demand(file: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(file)
        .with_context(|| format!("cannot read demand file '{}'", file.display()))
}

/// A demand file's XML, with a one-line error naming it.
pub(crate) fn parse_demand<'a>(
    file: &Path,
    text: &'a str,
) -> anyhow::Result<roxmltree::Document<'a>> {
    roxmltree::Document::parse(text)
        .map_err(|err| anyhow::anyhow!("demand file '{}' is not valid XML: {err}", file.display()))
}

/// Counts the vehicles, flows and trips of vType `uav_type` in the demand files, so a
/// demand without UAVs fails before SUMO starts.
pub fn count_uav_demand(files: &[PathBuf], uav_type: &str) -> anyhow::Result<usize> {
    let mut count = 0;
    for file in files {
        let text = read_demand(file)?;
        let doc = parse_demand(file, &text)?;
        count += doc
            .descendants()
            .filter(|node| matches!(node.tag_name().name(), "vehicle" | "flow" | "trip"))
            .filter(|node| node.attribute("type") == Some(uav_type))
            .count();
    }
    Ok(count)
}

/// The ids of the UAVs (vType `uav_type`) the demand files can bring, in file order: each
/// vehicle and trip, and each vehicle of a flow with a `number` (SUMO names them
/// `<flow>.<i>`). A flow without a `number` has no fixed set of ids and is refused.
pub fn uav_ids_in_demand(files: &[PathBuf], uav_type: &str) -> anyhow::Result<Vec<String>> {
    let mut ids = Vec::new();
    for file in files {
        let text = read_demand(file)?;
        let doc = parse_demand(file, &text)?;
        let uavs = doc
            .descendants()
            .filter(|node| node.attribute("type") == Some(uav_type));
        for node in uavs {
            let id = node.attribute("id").unwrap_or_default();
            match node.tag_name().name() {
                "vehicle" | "trip" => ids.push(id.to_string()),
                "flow" => ids.extend(flow_ids(node, id, file)?),
                _ => {}
            }
        }
    }
    Ok(ids)
}

fn flow_ids(node: roxmltree::Node, id: &str, file: &Path) -> anyhow::Result<Vec<String>> {
    let number: usize = node
        .attribute("number")
        .and_then(|n| n.parse().ok())
        .with_context(|| {
            format!(
                "flow '{id}' in '{}' has no 'number', so its UAVs have no fixed ids; give it one",
                file.display()
            )
        })?;
    Ok((0..number).map(|i| format!("{id}.{i}")).collect())
}
