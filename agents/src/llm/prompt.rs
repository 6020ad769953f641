//! Prompts for the UAV agents and the HAPS meta-controller, built from editable template
//! files (by default `agents/prompts/`).
//!
//! A template file has sections introduced by a line `[name]`; text before the first section
//! is a comment. `[system]` holds the constant blocks (task description, goal, environment
//! features, reply rules) and goes first so the server's prefix cache reuses it across UAVs
//! and steps; `[user]` holds the variable blocks (observations, experience memory).
//! `[reply_json]` and `[reply_tags]` are the two variants of the reply rules, substituted for
//! `{reply_rules}` depending on whether structured output is on.
//!
//! Placeholders are `{name}`; `{{` and `}}` are literal braces. Every placeholder must be one
//! the builder knows, and the required ones must appear, or loading fails naming the file.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::actions::{MetaAction, UavDecision, UavId};
use super::compact_prompt;
use super::memory::{ExperienceMemory, Neighbour, Verdict};
use super::parse::{MetaEligibility, UavReplyFormat};
use crate::encoder::{EncoderParams, Grid};
use crate::{ActionMask, TransportAction};

/// File name of the UAV agent's template in the paper's style inside the prompts directory.
pub const UAV_TEMPLATE: &str = "uav.txt";
/// File name of the UAV agent's template in the compact style.
pub const UAV_COMPACT_TEMPLATE: &str = "uav-compact.txt";
/// File name of the HAPS meta-controller's template inside the prompts directory.
pub const META_TEMPLATE: &str = "meta.txt";

/// A rendered prompt: the constant system message and the variable user message.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Prompt {
    /// Constant part: identical for every request of one agent kind.
    pub system: String,
    /// Variable part: this request's observation and recalled experiences.
    pub user: String,
}

/// Failure to load or render a template.
#[derive(Debug, thiserror::Error)]
pub enum PromptError {
    /// The template file cannot be read.
    #[error("cannot read prompt template {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The template uses a placeholder the builder does not provide.
    #[error("{template}:{line}: unknown placeholder {{{name}}}; known: {known}")]
    UnknownPlaceholder {
        /// Template file.
        template: String,
        /// 1-based line.
        line: usize,
        /// The placeholder.
        name: String,
        /// Comma-separated known placeholders.
        known: String,
    },
    /// A placeholder the prompt needs (e.g. the observation) is missing from the template.
    #[error("{template}: required placeholder {{{name}}} does not appear")]
    MissingPlaceholder {
        /// Template file.
        template: String,
        /// The placeholder.
        name: String,
    },
    /// A section the builder needs is absent.
    #[error("{template}: section [{name}] is missing")]
    MissingSection {
        /// Template file.
        template: String,
        /// The section.
        name: String,
    },
    /// Malformed braces or section headers.
    #[error("{template}:{line}: {message}")]
    Syntax {
        /// Template file.
        template: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Settings that cannot be combined.
    #[error("{0}")]
    Settings(String),
    /// A builder forgot a value; a bug, not a user error.
    #[error("{template}: no value for placeholder {{{name}}}")]
    Unbound {
        /// Template file.
        template: String,
        /// The placeholder.
        name: String,
    },
}

/// How recalled experiences are written into a prompt.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExampleStyle {
    /// Action and reward only (`- SLOWER t1 +0.80`), nearest first. The state vector costs
    /// 30-100 prompt tokens per example, which the server must process anew for every UAV
    /// and step (the variable part is never in the prefix cache); on 2 CPU cores that is
    /// about 1 s per decision.
    #[default]
    Brief,
    /// The paper's form: state vector, action, reward.
    State,
}

/// How a UAV agent's prompt is written. Both carry the same blocks (task, goal, features,
/// observation, counters, last step, good and bad examples, reply rules).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PromptStyle {
    /// `uav-compact.txt`: decisions as codes, examples grouped in one fixed order, the
    /// observation as bare integers, rewards to 0.1 (see [`super::compact_prompt`]). About a
    /// third of the paper style's tokens in the part the server cannot take from its cache.
    #[default]
    Compact,
    /// `uav.txt`, after the paper's appendix: labelled matrix rows, one line per example in
    /// recall order, written as `examples` says (`state` is the appendix's own form).
    Paper,
}

impl PromptStyle {
    /// The UAV template file of this style.
    pub fn uav_template(self) -> &'static str {
        match self {
            Self::Compact => UAV_COMPACT_TEMPLATE,
            Self::Paper => UAV_TEMPLATE,
        }
    }
}

/// Where templates come from and how the variable blocks are written.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PromptConfig {
    /// Directory holding the templates (`uav-compact.txt`, `uav.txt`, `meta.txt`); the
    /// crate's `prompts/` directory by default (the `skylane` CLI uses `SKYLANE_PROMPTS_DIR`
    /// when the scenario names none).
    pub dir: PathBuf,
    /// How the UAV agents' prompts are written; the meta-controller's has one style.
    pub style: PromptStyle,
    /// How experiences are shown in the paper style and in the meta-controller's prompt.
    pub examples: ExampleStyle,
}

/// Built-in values only: no environment variable is read here.
impl Default for PromptConfig {
    fn default() -> Self {
        Self {
            dir: default_prompts_dir(),
            style: PromptStyle::default(),
            examples: ExampleStyle::default(),
        }
    }
}

/// The crate's own `prompts/` directory (where a source checkout keeps the templates).
pub fn default_prompts_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/prompts"))
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Piece {
    Text(String),
    Var(String),
}

/// A parsed template: named sections of literal text and placeholders.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Template {
    name: String,
    sections: BTreeMap<String, Vec<Piece>>,
}

impl Template {
    /// Reads and checks a template file against the builder's placeholders.
    pub fn load(path: &Path, known: &[&str], required: &[&str]) -> Result<Self, PromptError> {
        let text = std::fs::read_to_string(path).map_err(|source| PromptError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&path.display().to_string(), &text, known, required)
    }

    /// Parses template text; `name` labels errors (normally the file path).
    pub fn parse(
        name: &str,
        text: &str,
        known: &[&str],
        required: &[&str],
    ) -> Result<Self, PromptError> {
        let mut sections: BTreeMap<String, (usize, String)> = BTreeMap::new();
        let mut current: Option<String> = None;
        for (i, line) in text.lines().enumerate() {
            let trimmed = line.trim();
            if let Some(section) = trimmed
                .strip_prefix('[')
                .and_then(|s| s.strip_suffix(']'))
                .filter(|s| {
                    !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                })
            {
                if sections.contains_key(section) {
                    return Err(PromptError::Syntax {
                        template: name.into(),
                        line: i + 1,
                        message: format!("section [{section}] appears twice"),
                    });
                }
                sections.insert(section.to_owned(), (i + 2, String::new()));
                current = Some(section.to_owned());
                continue;
            }
            if let Some(section) = &current {
                let body = &mut sections.get_mut(section).expect("inserted above").1;
                body.push_str(line);
                body.push('\n');
            }
        }
        let mut parsed = BTreeMap::new();
        let mut seen = Vec::new();
        for (section, (first_line, body)) in sections {
            let pieces = parse_pieces(name, first_line, body.trim_matches('\n'), known, &mut seen)?;
            parsed.insert(section, pieces);
        }
        if let Some(missing) = required.iter().find(|r| !seen.iter().any(|s| s == *r)) {
            return Err(PromptError::MissingPlaceholder {
                template: name.into(),
                name: (*missing).into(),
            });
        }
        Ok(Self {
            name: name.into(),
            sections: parsed,
        })
    }

    /// Whether the template has this section.
    pub fn has_section(&self, section: &str) -> bool {
        self.sections.contains_key(section)
    }

    /// Renders one section with `vars`.
    pub fn render(
        &self,
        section: &str,
        vars: &BTreeMap<&str, String>,
    ) -> Result<String, PromptError> {
        let pieces = self
            .sections
            .get(section)
            .ok_or_else(|| PromptError::MissingSection {
                template: self.name.clone(),
                name: section.into(),
            })?;
        let mut out = String::new();
        for piece in pieces {
            match piece {
                Piece::Text(t) => out.push_str(t),
                Piece::Var(v) => {
                    out.push_str(vars.get(v.as_str()).ok_or_else(|| PromptError::Unbound {
                        template: self.name.clone(),
                        name: v.clone(),
                    })?)
                }
            }
        }
        Ok(out)
    }

    fn require_sections(&self, names: &[&str]) -> Result<(), PromptError> {
        match names.iter().find(|n| !self.has_section(n)) {
            Some(n) => Err(PromptError::MissingSection {
                template: self.name.clone(),
                name: (*n).into(),
            }),
            None => Ok(()),
        }
    }
}

/// Splits one section's `body` (starting at `first_line` of the template) into text and
/// placeholders, adding each placeholder's name to `seen`.
fn parse_pieces(
    template: &str,
    first_line: usize,
    body: &str,
    known: &[&str],
    seen: &mut Vec<String>,
) -> Result<Vec<Piece>, PromptError> {
    let mut pieces = Vec::new();
    let mut text = String::new();
    let mut line = first_line;
    let mut chars = body.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '{' if chars.peek() == Some(&'{') => {
                chars.next();
                text.push('{');
            }
            '}' if chars.peek() == Some(&'}') => {
                chars.next();
                text.push('}');
            }
            '{' => {
                let name = read_placeholder(&mut chars, template, line, known)?;
                if !text.is_empty() {
                    pieces.push(Piece::Text(std::mem::take(&mut text)));
                }
                seen.push(name.clone());
                pieces.push(Piece::Var(name));
            }
            '}' => {
                return Err(syntax_error(
                    template,
                    line,
                    "stray }; write }} for a literal brace".into(),
                ));
            }
            c => {
                if c == '\n' {
                    line += 1;
                }
                text.push(c);
            }
        }
    }
    if !text.is_empty() {
        pieces.push(Piece::Text(text));
    }
    Ok(pieces)
}

/// Reads a placeholder's name up to its closing brace and checks that the builder knows it.
fn read_placeholder(
    chars: &mut impl Iterator<Item = char>,
    template: &str,
    line: usize,
    known: &[&str],
) -> Result<String, PromptError> {
    let mut name = String::new();
    loop {
        match chars.next() {
            Some('}') => break,
            Some(c) if c.is_ascii_alphanumeric() || c == '_' => name.push(c),
            _ => {
                return Err(syntax_error(
                    template,
                    line,
                    "unclosed or malformed placeholder; write {{ for a literal brace".into(),
                ));
            }
        }
    }
    if !known.contains(&name.as_str()) {
        return Err(PromptError::UnknownPlaceholder {
            template: template.into(),
            line,
            name,
            known: known.join(", "),
        });
    }
    Ok(name)
}

/// A syntax error at `line` of `template`.
fn syntax_error(template: &str, line: usize, message: String) -> PromptError {
    PromptError::Syntax {
        template: template.into(),
        line,
        message,
    }
}

/// Normalisation and discretisation of the UAV observation matrix (the paper normalises
/// x, y, vx, vy by [100, 100, 20, 20] and shows small integers); the `llm-grid` encoder
/// computes the matrix, the prompt shows these settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObservationConfig {
    /// Normalisation bounds for x, y, vx, vy.
    pub bounds: [f64; 4],
    /// Normalised values in [-1, 1] are mapped to integers in [-levels, levels].
    pub levels: u32,
    /// Neighbours shown besides the ego UAV (M1); missing ones are zero rows, so the
    /// matrix keeps one size.
    pub neighbours: usize,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        Self {
            bounds: [100.0, 100.0, 20.0, 20.0],
            levels: 5,
            neighbours: 4,
        }
    }
}

impl ObservationConfig {
    /// The parameters of the state encoders: these bounds, levels and neighbours.
    pub fn encoder_params(&self) -> EncoderParams {
        EncoderParams {
            neighbours: self.neighbours,
            bounds: self.bounds,
            levels: self.levels,
        }
    }
}

/// Placeholders of the UAV template.
pub const UAV_PLACEHOLDERS: &[&str] = &[
    "reply_rules",
    "bound_x",
    "bound_y",
    "bound_vx",
    "bound_vy",
    "levels",
    "neighbours",
    "rows",
    "observation",
    "gbs_cnt",
    "haps_cnt",
    "last_step",
    "k",
    "good_examples",
    "bad_examples",
];
const UAV_REQUIRED: &[&str] = &[
    "reply_rules",
    "observation",
    "gbs_cnt",
    "haps_cnt",
    "good_examples",
    "bad_examples",
];

/// Placeholders of the meta-controller template.
pub const META_PLACEHOLDERS: &[&str] = &[
    "reply_rules",
    "capacity",
    "load",
    "table",
    "attached_ids",
    "offloaded_ids",
    "last_step",
    "k",
    "good_examples",
    "bad_examples",
];
const META_REQUIRED: &[&str] = &[
    "reply_rules",
    "capacity",
    "load",
    "table",
    "good_examples",
    "bad_examples",
];

const SECTIONS: &[&str] = &["system", "user", "reply_json", "reply_tags"];
const UAV_SECTIONS: &[&str] = &[
    "system",
    "user",
    "reply_compact",
    "reply_json",
    "reply_tags",
];

/// Renders `[system]` with constants only; a variable there would defeat the prefix cache.
fn render_constant(
    template: &Template,
    vars: &BTreeMap<&str, String>,
) -> Result<String, PromptError> {
    template.render("system", vars).map_err(|e| match e {
        PromptError::Unbound { template, name } => PromptError::Syntax {
            template,
            line: 0,
            message: format!("[system] must stay constant; move {{{name}}} to [user]"),
        },
        e => e,
    })
}

fn uav_reply_rules(t: &Template, format: UavReplyFormat) -> Result<String, PromptError> {
    let section = match format {
        UavReplyFormat::Code => "reply_code",
        UavReplyFormat::Compact => "reply_compact",
        UavReplyFormat::Object => "reply_json",
        UavReplyFormat::Tags => "reply_tags",
    };
    t.render(section, &BTreeMap::new())
}

fn reply_rules(t: &Template, structured: bool) -> Result<String, PromptError> {
    let section = if structured {
        "reply_json"
    } else {
        "reply_tags"
    };
    t.render(section, &BTreeMap::new())
}

/// Builds UAV agent prompts.
#[derive(Debug, Clone)]
pub struct UavPromptBuilder {
    template: Template,
    obs: ObservationConfig,
    prompt_style: PromptStyle,
    style: ExampleStyle,
    /// Values of the constant placeholders, usable in both sections.
    constants: BTreeMap<&'static str, String>,
    /// The rendered constant part, shared by every request.
    system: String,
}

impl UavPromptBuilder {
    /// Loads the style's UAV template from the prompts directory; `reply` picks the reply
    /// rules.
    pub fn load(
        cfg: &PromptConfig,
        obs: ObservationConfig,
        reply: UavReplyFormat,
    ) -> Result<Self, PromptError> {
        if cfg.style == PromptStyle::Compact && cfg.examples == ExampleStyle::State {
            return Err(PromptError::Settings(
                "prompts.examples = \"state\" is a form of the paper style; set prompts.style = \"paper\" with it".into(),
            ));
        }
        let path = cfg.dir.join(cfg.style.uav_template());
        let template = Template::load(&path, UAV_PLACEHOLDERS, UAV_REQUIRED)?;
        Self::from_template(template, obs, cfg.examples, reply)
            .map(|builder| builder.in_style(cfg.style))
    }

    /// This builder writing its variable blocks in `style` (a template of that style is the
    /// caller's business: [`UavPromptBuilder::load`] picks it).
    pub fn in_style(self, style: PromptStyle) -> Self {
        Self {
            prompt_style: style,
            ..self
        }
    }

    /// Builds from an already parsed template, writing the paper style's blocks.
    pub fn from_template(
        template: Template,
        obs: ObservationConfig,
        style: ExampleStyle,
        reply: UavReplyFormat,
    ) -> Result<Self, PromptError> {
        template.require_sections(UAV_SECTIONS)?;
        let mut vars = BTreeMap::new();
        vars.insert("reply_rules", uav_reply_rules(&template, reply)?);
        for (name, bound) in ["bound_x", "bound_y", "bound_vx", "bound_vy"]
            .into_iter()
            .zip(obs.bounds)
        {
            vars.insert(name, format!("{bound}"));
        }
        vars.insert("levels", obs.levels.to_string());
        vars.insert("neighbours", obs.neighbours.to_string());
        vars.insert("rows", (obs.neighbours + 1).to_string());
        // The constant part may use only constants; a variable there would defeat the cache.
        let system = render_constant(&template, &vars)?;
        Ok(Self {
            template,
            obs,
            prompt_style: PromptStyle::Paper,
            style,
            constants: vars,
            system,
        })
    }

    /// The observation settings.
    pub fn observation_config(&self) -> &ObservationConfig {
        &self.obs
    }

    /// The prompt for the discretised view `obs`, showing the given good and bad
    /// precedents (nearest first).
    pub fn build(
        &self,
        obs: &Grid,
        good: &[Neighbour<'_, UavDecision>],
        bad: &[Neighbour<'_, UavDecision>],
        last_step: Option<Verdict>,
    ) -> Result<Prompt, PromptError> {
        let mut vars = self.constants.clone();
        vars.insert("gbs_cnt", obs.gbs_cnt.to_string());
        vars.insert("haps_cnt", obs.haps_cnt.to_string());
        vars.insert("k", good.len().max(bad.len()).to_string());
        match self.prompt_style {
            PromptStyle::Compact => {
                vars.insert("observation", compact_prompt::observation(obs));
                vars.insert("last_step", compact_last_step(last_step).into());
                vars.insert("good_examples", compact_prompt::examples(good));
                vars.insert("bad_examples", compact_prompt::examples(bad));
            }
            PromptStyle::Paper => {
                vars.insert("observation", paper_observation(obs));
                vars.insert("last_step", last_step_text(last_step).into());
                let state = |s: &[f32]| format!("[{}]", numbers(s.iter().copied()));
                vars.insert("good_examples", examples(good, self.style, state));
                vars.insert("bad_examples", examples(bad, self.style, state));
            }
        }
        Ok(Prompt {
            system: self.system.clone(),
            user: self.template.render("user", &vars)?,
        })
    }

    /// The line telling the agent which transport actions the safety shield allows, in this
    /// builder's style; `None` when it allows all, so prompts without a shield are unchanged.
    pub fn shield_text(&self, allowed: ActionMask) -> Option<String> {
        match self.prompt_style {
            PromptStyle::Compact => compact_prompt::shield_line(allowed),
            PromptStyle::Paper => allowed_actions_text(allowed),
        }
    }

    /// Recalls the precedents nearest to `state` (the memory encoder's vector of the same
    /// UAV) from `memory` and builds the prompt for `obs`.
    pub fn build_with_memory(
        &self,
        obs: &Grid,
        state: &[f32],
        memory: &ExperienceMemory<UavDecision>,
        last_step: Option<Verdict>,
    ) -> Result<Prompt, PromptError> {
        let recalled = memory.recall(state);
        self.build(obs, &recalled.good, &recalled.bad, last_step)
    }
}

/// The sentence that tells a UAV agent which transport actions the safety shield allows;
/// `None` when it allows all, so prompts without a shield are the paper's.
pub fn allowed_actions_text(allowed: ActionMask) -> Option<String> {
    if allowed.is_all() {
        return None;
    }
    let names: Vec<&str> = allowed.transports().map(TransportAction::as_str).collect();
    Some(format!(
        "Safety shield: the transport actions that cannot lead to a collision this step are {}; choose tran_action from these only.",
        names.join(", ")
    ))
}

/// Where a UAV's link is served from, as the meta table shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Link {
    /// The high-altitude platform.
    #[serde(rename = "HAPS")]
    Haps,
    /// A terrestrial base station.
    #[serde(rename = "TBS")]
    Tbs,
}

/// One row of the meta-controller's table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetaUavRow {
    /// The UAV.
    pub id: UavId,
    /// Its serving station.
    pub link: Link,
    /// Its instantaneous data rate in Mbit/s.
    pub rate_mbps: f64,
    /// Task priority, 1 = mission-critical to 5 = delay-tolerant.
    pub priority: u8,
    /// Whether the meta-controller has offloaded it from the HAPS.
    pub offloaded: bool,
}

/// What the HAPS meta-controller sees.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MetaView {
    /// One row per UAV.
    pub rows: Vec<MetaUavRow>,
    /// Aggregate HAPS load B_t in Mbit/s.
    pub load_mbps: f64,
    /// HAPS capacity C in Mbit/s.
    pub capacity_mbps: f64,
}

impl MetaView {
    /// Which ids Offload and Recall may name: HAPS-served and offloaded UAVs.
    pub fn eligibility(&self) -> MetaEligibility {
        MetaEligibility {
            attached: self
                .rows
                .iter()
                .filter(|r| r.link == Link::Haps)
                .map(|r| r.id)
                .collect(),
            offloaded: self
                .rows
                .iter()
                .filter(|r| r.offloaded)
                .map(|r| r.id)
                .collect(),
        }
    }
}

/// Builds HAPS meta-controller prompts.
#[derive(Debug, Clone)]
pub struct MetaPromptBuilder {
    template: Template,
    style: ExampleStyle,
    system_template_vars: BTreeMap<&'static str, String>,
    structured: bool,
}

impl MetaPromptBuilder {
    /// Loads `meta.txt` from the prompts directory; `structured` picks the reply rules.
    pub fn load(cfg: &PromptConfig, structured: bool) -> Result<Self, PromptError> {
        let template = Template::load(
            &cfg.dir.join(META_TEMPLATE),
            META_PLACEHOLDERS,
            META_REQUIRED,
        )?;
        Self::from_template(template, cfg.examples, structured)
    }

    /// Builds from an already parsed template.
    pub fn from_template(
        template: Template,
        style: ExampleStyle,
        structured: bool,
    ) -> Result<Self, PromptError> {
        template.require_sections(SECTIONS)?;
        let mut vars = BTreeMap::new();
        vars.insert("reply_rules", reply_rules(&template, structured)?);
        // Capacity is configuration, so [system] may show it; check with a stand-in value.
        let mut probe = vars.clone();
        probe.insert("capacity", String::new());
        render_constant(&template, &probe)?;
        Ok(Self {
            template,
            style,
            system_template_vars: vars,
            structured,
        })
    }

    /// Whether the reply rules ask for JSON.
    pub fn structured(&self) -> bool {
        self.structured
    }

    /// The prompt for `obs` with the given precedents (nearest first).
    pub fn build(
        &self,
        obs: &MetaView,
        good: &[Neighbour<'_, MetaAction>],
        bad: &[Neighbour<'_, MetaAction>],
        last_step: Option<Verdict>,
    ) -> Result<Prompt, PromptError> {
        let mut table = String::from("UAV ID | Link | Rate (Mbps) | Priority | Offloaded\n");
        for r in &obs.rows {
            let link = match r.link {
                Link::Haps => "HAPS",
                Link::Tbs => "TBS",
            };
            let off = if r.offloaded { "yes" } else { "no" };
            let _ = writeln!(
                table,
                "{} | {link} | {:.1} | {} | {off}",
                r.id, r.rate_mbps, r.priority
            );
        }
        let eligible = obs.eligibility();
        let ids = |set: &std::collections::BTreeSet<UavId>| {
            if set.is_empty() {
                "none".to_string()
            } else {
                join(set.iter())
            }
        };
        let mut vars = self.system_template_vars.clone();
        vars.insert("capacity", format!("{:.1}", obs.capacity_mbps));
        vars.insert("load", format!("{:.1}", obs.load_mbps));
        vars.insert("table", table.trim_end().to_string());
        vars.insert("attached_ids", ids(&eligible.attached));
        vars.insert("offloaded_ids", ids(&eligible.offloaded));
        vars.insert("last_step", last_step_text(last_step).into());
        vars.insert("k", good.len().max(bad.len()).to_string());
        let meta_state = |s: &[f32]| match s {
            [load, att, off, min_att, max_off] => format!(
                "[B_t/C={load:.2}, on HAPS={att}, offloaded={off}, min HAPS rate/C={min_att:.2}, max offloaded rate/C={max_off:.2}]"
            ),
            other => format!("[{}]", numbers(other.iter().copied())),
        };
        vars.insert("good_examples", examples(good, self.style, meta_state));
        vars.insert("bad_examples", examples(bad, self.style, meta_state));
        Ok(Prompt {
            system: self.template.render("system", &vars)?,
            user: self.template.render("user", &vars)?,
        })
    }

    /// Recalls the precedents nearest to `state` (the memory encoder's vector of the same
    /// step) from `memory` and builds the prompt for `obs`.
    pub fn build_with_memory(
        &self,
        obs: &MetaView,
        state: &[f32],
        memory: &ExperienceMemory<MetaAction>,
        last_step: Option<Verdict>,
    ) -> Result<Prompt, PromptError> {
        let recalled = memory.recall(state);
        self.build(obs, &recalled.good, &recalled.bad, last_step)
    }
}

/// The matrix as the paper's template shows it: one labelled line per row, ego first.
fn paper_observation(obs: &Grid) -> String {
    let mut observation = String::new();
    for (i, row) in obs.rows.iter().enumerate() {
        let label = if i == 0 {
            "ego".to_string()
        } else {
            format!("n{i}")
        };
        let _ = writeln!(
            observation,
            "{label}: {}",
            numbers(row.iter().map(|&x| x as f32))
        );
    }
    observation.trim_end().to_string()
}

fn compact_last_step(v: Option<Verdict>) -> &'static str {
    match v {
        Some(Verdict::Good) => "good",
        Some(Verdict::Bad) => "bad",
        None => "none",
    }
}

fn last_step_text(v: Option<Verdict>) -> &'static str {
    match v {
        Some(Verdict::Good) => "good",
        Some(Verdict::Bad) => "bad",
        None => "none yet",
    }
}

fn join<T: std::fmt::Display>(items: impl IntoIterator<Item = T>) -> String {
    let mut out = String::new();
    for (i, x) in items.into_iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        let _ = write!(out, "{x}");
    }
    out
}

/// Numbers separated by single spaces: `0 -3 1.25`. A comma after each number doubles the
/// token count with BPE tokenizers; integers lose their `.0`.
fn numbers(values: impl IntoIterator<Item = f32>) -> String {
    let mut out = String::new();
    for (i, v) in values.into_iter().enumerate() {
        if i > 0 {
            out.push(' ');
        }
        let v = if v == 0.0 { 0.0 } else { v }; // no "-0"
        if v.fract() == 0.0 && v.abs() < 1e7 {
            let _ = write!(out, "{v:.0}");
        } else {
            let text = format!("{v:.2}");
            out.push_str(text.trim_end_matches('0').trim_end_matches('.'));
        }
    }
    out
}

fn examples<A: std::fmt::Display>(
    list: &[Neighbour<'_, A>],
    style: ExampleStyle,
    state: impl Fn(&[f32]) -> String,
) -> String {
    if list.is_empty() {
        return "- (none yet)".into();
    }
    let mut out = String::new();
    for n in list {
        let crash = if n.collided { " (collision)" } else { "" };
        let _ = match style {
            ExampleStyle::State => writeln!(
                out,
                "- State: {}, Action: {}, Reward: {:+.2}{crash}",
                state(n.state),
                n.action,
                n.reward
            ),
            ExampleStyle::Brief => writeln!(out, "- {} {:+.2}{crash}", n.action, n.reward),
        };
    }
    out.trim_end().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn braces_escape_and_placeholders_substitute() {
        let t = Template::parse(
            "t",
            "[user]\nOffload{{1}} for {load}\n",
            &["load"],
            &["load"],
        )
        .unwrap();
        let vars = BTreeMap::from([("load", "98".to_string())]);
        assert_eq!(t.render("user", &vars).unwrap(), "Offload{1} for 98");
    }

    #[test]
    fn unknown_placeholder_names_file_and_line() {
        let err = Template::parse(
            "uav.txt",
            "[user]\nok\nsee {obsrvation}\n",
            &["observation"],
            &[],
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("uav.txt:3"), "{msg}");
        assert!(msg.contains("{obsrvation}"), "{msg}");
        assert!(msg.contains("observation"), "{msg}");
    }

    #[test]
    fn missing_required_placeholder_is_an_error() {
        let err = Template::parse("m.txt", "[user]\nhello\n", &["table"], &["table"]).unwrap_err();
        assert!(
            matches!(err, PromptError::MissingPlaceholder { .. }),
            "{err}"
        );
    }

    #[test]
    fn stray_and_unclosed_braces_are_syntax_errors() {
        for text in ["[user]\na } b", "[user]\na {b", "[user]\n{a b}"] {
            let err = Template::parse("t", text, &["a", "b"], &[]).unwrap_err();
            assert!(matches!(err, PromptError::Syntax { .. }), "{text}: {err}");
        }
    }

    #[test]
    fn variable_in_constant_part_is_refused() {
        let text = "[system]\n{observation}\n[user]\n{reply_rules}{gbs_cnt}{haps_cnt}{good_examples}{bad_examples}\n[reply_compact]\nc\n[reply_json]\nj\n[reply_tags]\nt\n";
        let t = Template::parse("u", text, UAV_PLACEHOLDERS, UAV_REQUIRED).unwrap();
        let err = UavPromptBuilder::from_template(
            t,
            ObservationConfig::default(),
            ExampleStyle::Brief,
            UavReplyFormat::Compact,
        )
        .unwrap_err();
        assert!(err.to_string().contains("must stay constant"), "{err}");
    }

    #[test]
    fn shipped_templates_load() {
        let styles = [
            (PromptStyle::Compact, ExampleStyle::Brief),
            (PromptStyle::Paper, ExampleStyle::Brief),
            (PromptStyle::Paper, ExampleStyle::State),
        ];
        for (style, examples) in styles {
            let cfg = PromptConfig {
                dir: default_prompts_dir(),
                style,
                examples,
            };
            for reply in [
                UavReplyFormat::Code,
                UavReplyFormat::Compact,
                UavReplyFormat::Object,
                UavReplyFormat::Tags,
            ] {
                UavPromptBuilder::load(&cfg, ObservationConfig::default(), reply).unwrap();
            }
            for structured in [true, false] {
                MetaPromptBuilder::load(&cfg, structured).unwrap();
            }
        }
    }

    #[test]
    fn the_compact_style_refuses_the_state_examples_of_the_paper_style() {
        let cfg = PromptConfig {
            examples: ExampleStyle::State,
            ..PromptConfig::default()
        };
        let err =
            UavPromptBuilder::load(&cfg, ObservationConfig::default(), UavReplyFormat::Compact)
                .unwrap_err();
        assert!(
            err.to_string().contains("prompts.style = \"paper\""),
            "{err}"
        );
    }

    #[test]
    fn numbers_are_compact() {
        assert_eq!(
            numbers([0.0, -0.0, -3.0, 1.25, 0.5, 2.0 / 3.0]),
            "0 0 -3 1.25 0.5 0.67"
        );
    }
}
