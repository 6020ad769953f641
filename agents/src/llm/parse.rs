//! Parsers for LLM replies, which are untrusted input.
//!
//! A reply is read either as the JSON object that the schema in `response_format` asks for,
//! or, when the whole reply is not JSON, from the paper's `<tran_action>`, `<tele_action>` and
//! `<meta_action>` tags. Anything unexpected is rejected with a [`ParseError`]; the caller
//! then falls back to IDLE+t1 or Idle and counts it. Leniency is limited to ASCII case and
//! surrounding whitespace, which carry no ambiguity.

use std::collections::BTreeSet;

use serde_json::{Map, Value, json};

use super::actions::{
    MetaAction, TelecomAction, TransportAction, UavDecision, UavId, UnknownAction,
};
use crate::ActionMask;

/// Tag around the transport action in free-form replies.
pub const TRAN_TAG: &str = "tran_action";
/// Tag around the telecom action in free-form replies.
pub const TELE_TAG: &str = "tele_action";
/// Tag around the meta-action in free-form replies.
pub const META_TAG: &str = "meta_action";
/// Key of the meta-action in JSON replies. It must sort before `ids`: serde_json writes
/// schema properties in key order and llama.cpp's grammar follows that order, so the model
/// commits to the action before it lists ids.
pub const META_KEY: &str = "action";

/// Why a reply was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParseError {
    /// The reply had no content.
    #[error("reply is empty")]
    Empty,
    /// The reply exceeds the byte cap; it is not inspected further.
    #[error("reply has {len} bytes, more than the cap of {max}")]
    Oversized {
        /// Size of the reply in bytes.
        len: usize,
        /// The configured cap.
        max: usize,
    },
    /// The reply holds control characters other than tab and newlines.
    #[error("reply contains control characters")]
    ControlChars,
    /// The reply is JSON, but not the object the schema asks for.
    #[error("JSON reply has the wrong shape: {0}")]
    JsonShape(String),
    /// The reply is neither valid JSON nor carries the expected tags.
    #[error("reply is neither JSON nor tagged: {0}")]
    Garbled(String),
    /// A tag appears more than once, so the reply is ambiguous.
    #[error("tag <{tag}> appears {count} times")]
    RepeatedTag {
        /// The tag name.
        tag: &'static str,
        /// How often it opens.
        count: usize,
    },
    /// An action outside the allowed set.
    #[error(transparent)]
    UnknownAction(#[from] UnknownAction),
    /// A UAV id that is not eligible for the chosen meta-action.
    #[error("UAV {id} is not {expected}")]
    UnknownId {
        /// The id the reply named.
        id: u64,
        /// What the id should have been ("attached to the HAPS", ...).
        expected: &'static str,
    },
    /// The id list is malformed, empty where ids are required, or present where none belong.
    #[error("bad id list: {0}")]
    BadIds(String),
}

/// The UAVs a meta-action may name: Offload only HAPS-attached ones, Recall only offloaded ones.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MetaEligibility {
    /// UAVs currently served by the HAPS.
    pub attached: BTreeSet<UavId>,
    /// UAVs currently offloaded to terrestrial base stations.
    pub offloaded: BTreeSet<UavId>,
}

/// How a UAV agent is asked to write its decision.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UavReplyFormat {
    /// One JSON string naming the decision's code (`"F1"` = FASTER t1, see
    /// [`UavDecision::code`]) under a schema of the 15 codes: 5 reply tokens with SmolLM2,
    /// whose schema-constrained decoding goes about one character per token.
    #[default]
    Code,
    /// One JSON string `"TRANSPORT tN"` under a schema of the 15 joint actions: 13-15
    /// reply tokens with SmolLM2, against 34 for the object, which llama.cpp pretty-prints.
    Compact,
    /// A JSON object `{"tran_action": ..., "tele_action": ...}` under its schema.
    Object,
    /// Free text with the paper's `<tran_action>` and `<tele_action>` tags, no schema.
    Tags,
}

impl UavReplyFormat {
    /// The `response_format` a server is sent for this format (none for tags).
    pub fn response_format(self) -> Option<Value> {
        self.masked_response_format(ActionMask::ALL)
    }

    /// The `response_format` listing only the transport actions `allowed` admits, so a
    /// server that decodes under the schema cannot name a masked one (none for tags: a
    /// free-text reply is held to the mask by the shield's substitution instead).
    pub fn masked_response_format(self, allowed: ActionMask) -> Option<Value> {
        match self {
            UavReplyFormat::Code => Some(masked_code_response_format(allowed)),
            UavReplyFormat::Compact => Some(masked_compact_response_format(allowed)),
            UavReplyFormat::Object => Some(masked_object_response_format(allowed)),
            UavReplyFormat::Tags => None,
        }
    }

    /// Reply tokens that always suffice for this format, if it has a bound. A grammar lets
    /// the model pad a complete compact reply with whitespace until `max_tokens` (seen
    /// with SmolLM2: 30 tokens for `"SLOWER t1"`); the longest pair, `"LANE_RIGHT t3"`,
    /// is 15 characters, so 20 tokens hold it even at one token per character; a quoted
    /// code such as `"F1"` is 4 characters, so 8 tokens hold it.
    pub fn max_reply_tokens(self) -> Option<u32> {
        match self {
            UavReplyFormat::Code => Some(8),
            UavReplyFormat::Compact => Some(20),
            UavReplyFormat::Object | UavReplyFormat::Tags => None,
        }
    }
}

/// Parses a UAV agent's reply into its joint decision.
pub fn parse_uav_reply(reply: &str, max_bytes: usize) -> Result<UavDecision, ParseError> {
    let text = screen(reply, max_bytes)?;
    match as_json(text) {
        Some(value) => uav_from_json(&value),
        None => {
            let tran = single_tag(text, TRAN_TAG)?;
            let tele = single_tag(text, TELE_TAG)?;
            match (tran, tele) {
                (Some(tran), Some(tele)) => Ok(UavDecision {
                    transport: transport_action(tran)?,
                    telecom: telecom_action(tele)?,
                }),
                _ => Err(ParseError::Garbled(format!(
                    "no valid JSON and no <{TRAN_TAG}>/<{TELE_TAG}> pair"
                ))),
            }
        }
    }
}

/// Parses the HAPS meta-controller's reply; every id must be eligible for the action.
pub fn parse_meta_reply(
    reply: &str,
    eligible: &MetaEligibility,
    max_bytes: usize,
) -> Result<MetaAction, ParseError> {
    let text = screen(reply, max_bytes)?;
    let (kind, ids) = match as_json(text) {
        Some(value) => meta_from_json(&value)?,
        None => match single_tag(text, META_TAG)? {
            Some(inner) => meta_from_tag(inner.trim())?,
            None => {
                return Err(ParseError::Garbled(format!(
                    "no valid JSON and no <{META_TAG}> tag"
                )));
            }
        },
    };
    build_meta(kind, ids, eligible)
}

/// The `response_format` that makes a server emit the UAV decision as JSON.
pub fn uav_response_format() -> Value {
    masked_object_response_format(ActionMask::ALL)
}

/// [`uav_response_format`] with only the allowed transport actions in its enum.
fn masked_object_response_format(allowed: ActionMask) -> Value {
    let tran: Vec<&str> = allowed.transports().map(|a| a.as_str()).collect();
    let tele: Vec<&str> = TelecomAction::ALL.iter().map(|a| a.as_str()).collect();
    response_format(
        "uav_decision",
        json!({
            "type": "object",
            "properties": {
                TRAN_TAG: {"type": "string", "enum": tran},
                TELE_TAG: {"type": "string", "enum": tele},
            },
            "required": [TRAN_TAG, TELE_TAG],
            "additionalProperties": false,
        }),
    )
}

/// [`UavReplyFormat::Code`]'s `response_format`: one JSON string, the code of one of the
/// allowed joint actions.
fn masked_code_response_format(allowed: ActionMask) -> Value {
    let codes: Vec<String> = allowed
        .transports()
        .flat_map(|transport| {
            TelecomAction::ALL
                .iter()
                .map(move |&telecom| UavDecision { transport, telecom }.code())
        })
        .collect();
    response_format("uav_decision", json!({"type": "string", "enum": codes}))
}

/// The `response_format` that makes a server emit the UAV decision as one JSON string
/// naming the transport and telecom action, from the 15 allowed pairs.
pub fn uav_compact_response_format() -> Value {
    masked_compact_response_format(ActionMask::ALL)
}

/// [`uav_compact_response_format`] with only the allowed joint actions in its enum.
fn masked_compact_response_format(allowed: ActionMask) -> Value {
    let pairs: Vec<String> = allowed
        .transports()
        .flat_map(|transport| {
            TelecomAction::ALL
                .iter()
                .map(move |&telecom| UavDecision { transport, telecom }.to_string())
        })
        .collect();
    response_format("uav_decision", json!({"type": "string", "enum": pairs}))
}

/// The `response_format` for the meta-action; the schema admits only eligible ids, so a
/// constrained server cannot name a UAV that is not attached or offloaded.
pub fn meta_response_format(eligible: &MetaEligibility) -> Value {
    let branch = |action: &str, ids: &BTreeSet<UavId>| {
        json!({
            "type": "object",
            "properties": {
                META_KEY: {"const": action},
                "ids": {
                    "type": "array",
                    "items": {"type": "integer", "enum": ids.iter().collect::<Vec<_>>()},
                    "minItems": 1,
                    "maxItems": ids.len(),
                },
            },
            "required": [META_KEY, "ids"],
            "additionalProperties": false,
        })
    };
    let mut branches = Vec::new();
    if !eligible.attached.is_empty() {
        branches.push(branch("OFFLOAD", &eligible.attached));
    }
    if !eligible.offloaded.is_empty() {
        branches.push(branch("RECALL", &eligible.offloaded));
    }
    // No `ids` at all: llama.cpp does not enforce `maxItems: 0`, and an untyped empty
    // array let the model wander into arbitrary JSON.
    branches.push(json!({
        "type": "object",
        "properties": {META_KEY: {"const": "IDLE"}},
        "required": [META_KEY],
        "additionalProperties": false,
    }));
    response_format("meta_action", json!({ "oneOf": branches }))
}

fn response_format(name: &str, schema: Value) -> Value {
    json!({
        "type": "json_schema",
        "json_schema": {"name": name, "strict": true, "schema": schema},
    })
}

/// Checks that apply before any interpretation: size first, so a huge reply costs nothing.
fn screen(reply: &str, max_bytes: usize) -> Result<&str, ParseError> {
    if reply.len() > max_bytes {
        return Err(ParseError::Oversized {
            len: reply.len(),
            max: max_bytes,
        });
    }
    if reply
        .chars()
        .any(|c| c.is_control() && !matches!(c, '\n' | '\r' | '\t'))
    {
        return Err(ParseError::ControlChars);
    }
    let text = reply.trim();
    if text.is_empty() {
        return Err(ParseError::Empty);
    }
    Ok(text)
}

/// The reply as JSON when the whole of it is JSON (optionally inside one Markdown code fence,
/// which chat models add unasked). A reply that merely contains JSON is not JSON: accepting
/// embedded fragments would let surrounding text smuggle in a second answer.
fn as_json(text: &str) -> Option<Value> {
    let inner = text
        .strip_prefix("```json")
        .or_else(|| text.strip_prefix("```"))
        .and_then(|t| t.strip_suffix("```"))
        .map_or(text, str::trim);
    if !(inner.starts_with('{') || inner.starts_with('[') || inner.starts_with('"')) {
        return None;
    }
    serde_json::from_str(inner).ok()
}

/// The content of the one `<tag>...</tag>` in `text`; `None` if the tag is absent.
fn single_tag<'a>(text: &'a str, tag: &'static str) -> Result<Option<&'a str>, ParseError> {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    let count = text.matches(&open).count();
    if count > 1 {
        return Err(ParseError::RepeatedTag { tag, count });
    }
    let Some(start) = text.find(&open).map(|i| i + open.len()) else {
        return Ok(None);
    };
    match text[start..].find(&close) {
        Some(len) => Ok(Some(&text[start..start + len])),
        None => Err(ParseError::Garbled(format!("<{tag}> is never closed"))),
    }
}

/// Object with exactly the given keys, else the shape error.
fn exact_object<'a>(value: &'a Value, keys: &[&str]) -> Result<&'a Map<String, Value>, ParseError> {
    let obj = value
        .as_object()
        .ok_or_else(|| ParseError::JsonShape("not an object".into()))?;
    if let Some(extra) = obj.keys().find(|k| !keys.contains(&k.as_str())) {
        return Err(ParseError::JsonShape(format!(
            "unexpected key {:?}",
            truncate(extra)
        )));
    }
    Ok(obj)
}

fn string_field<'a>(obj: &'a Map<String, Value>, key: &str) -> Result<&'a str, ParseError> {
    match obj.get(key) {
        Some(Value::String(s)) => Ok(s),
        Some(_) => Err(ParseError::JsonShape(format!("{key:?} is not a string"))),
        None => Err(ParseError::JsonShape(format!("{key:?} is missing"))),
    }
}

fn uav_from_json(value: &Value) -> Result<UavDecision, ParseError> {
    if let Value::String(pair) = value {
        if let Some(decision) = UavDecision::from_code(pair) {
            return Ok(decision);
        }
        let mut words = pair.split_whitespace();
        return match (words.next(), words.next(), words.next()) {
            (Some(transport), Some(telecom), None) => Ok(UavDecision {
                transport: transport_action(transport)?,
                telecom: telecom_action(telecom)?,
            }),
            _ => Err(ParseError::JsonShape(format!(
                "string {:?} is neither a decision code nor \"TRANSPORT TELECOM\"",
                truncate(pair)
            ))),
        };
    }
    let obj = exact_object(value, &[TRAN_TAG, TELE_TAG])?;
    Ok(UavDecision {
        transport: transport_action(string_field(obj, TRAN_TAG)?)?,
        telecom: telecom_action(string_field(obj, TELE_TAG)?)?,
    })
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MetaKind {
    Offload,
    Recall,
    Idle,
}

fn meta_kind(s: &str) -> Result<MetaKind, ParseError> {
    let s = s.trim();
    [
        ("offload", MetaKind::Offload),
        ("recall", MetaKind::Recall),
        ("idle", MetaKind::Idle),
    ]
    .into_iter()
    .find(|(name, _)| name.eq_ignore_ascii_case(s))
    .map(|(_, kind)| kind)
    .ok_or_else(|| {
        ParseError::UnknownAction(UnknownAction {
            kind: "meta action",
            value: truncate(s),
        })
    })
}

fn meta_from_json(value: &Value) -> Result<(MetaKind, Vec<u64>), ParseError> {
    let obj = exact_object(value, &[META_KEY, "ids"])?;
    let kind = meta_kind(string_field(obj, META_KEY)?)?;
    let ids = match obj.get("ids") {
        None | Some(Value::Null) => Vec::new(),
        Some(Value::Array(items)) => items
            .iter()
            .map(|v| {
                v.as_u64().ok_or_else(|| {
                    ParseError::BadIds(format!("{} is not a UAV id", truncate(&v.to_string())))
                })
            })
            .collect::<Result<_, _>>()?,
        Some(_) => return Err(ParseError::JsonShape("\"ids\" is not an array".into())),
    };
    Ok((kind, ids))
}

/// Reads `Offload{1,2}`, `Recall{5}` or `Idle` (the paper's notation).
fn meta_from_tag(inner: &str) -> Result<(MetaKind, Vec<u64>), ParseError> {
    let (name, rest) = match inner.find('{') {
        Some(i) => (&inner[..i], Some(&inner[i..])),
        None => (inner, None),
    };
    let kind = meta_kind(name)?;
    let ids = match rest {
        None => Vec::new(),
        Some(rest) => {
            let list = rest
                .strip_prefix('{')
                .and_then(|r| r.strip_suffix('}'))
                .ok_or_else(|| {
                    ParseError::BadIds(format!("{:?} is not {{id,...}}", truncate(rest)))
                })?;
            if list.trim().is_empty() {
                Vec::new()
            } else {
                list.split(',')
                    .map(|s| {
                        let s = s.trim();
                        // u64 parse alone would accept "+4"; ids are plain digits.
                        if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
                            return Err(ParseError::BadIds(format!(
                                "{:?} is not a UAV id",
                                truncate(s)
                            )));
                        }
                        s.parse::<u64>().map_err(|_| {
                            ParseError::BadIds(format!("{:?} is out of range", truncate(s)))
                        })
                    })
                    .collect::<Result<_, _>>()?
            }
        }
    };
    Ok((kind, ids))
}

fn build_meta(
    kind: MetaKind,
    ids: Vec<u64>,
    eligible: &MetaEligibility,
) -> Result<MetaAction, ParseError> {
    let (pool, expected) = match kind {
        MetaKind::Idle if ids.is_empty() => return Ok(MetaAction::Idle),
        MetaKind::Idle => return Err(ParseError::BadIds("Idle takes no ids".into())),
        MetaKind::Offload => (&eligible.attached, "attached to the HAPS"),
        MetaKind::Recall => (&eligible.offloaded, "offloaded"),
    };
    if ids.is_empty() {
        return Err(ParseError::BadIds("no ids given".into()));
    }
    let mut set = BTreeSet::new();
    for id in ids {
        match UavId::try_from(id) {
            Ok(uav) if pool.contains(&uav) => {
                set.insert(uav);
            }
            _ => return Err(ParseError::UnknownId { id, expected }),
        }
    }
    Ok(match kind {
        MetaKind::Offload => MetaAction::Offload(set),
        _ => MetaAction::Recall(set),
    })
}

/// A transport action by its wire name in any ASCII case, surrounding whitespace ignored.
fn transport_action(text: &str) -> Result<TransportAction, ParseError> {
    text.parse()
        .map_err(|_| UnknownAction::new("transport action", text.trim()).into())
}

/// A telecom action by its wire name in any ASCII case, surrounding whitespace ignored.
fn telecom_action(text: &str) -> Result<TelecomAction, ParseError> {
    text.parse()
        .map_err(|_| UnknownAction::new("telecom action", text.trim()).into())
}

/// Bounds the echo of untrusted text inside error messages and logs.
fn truncate(s: &str) -> String {
    const SHOWN: usize = 40;
    s.chars().take(SHOWN).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn code_fenced_json_is_json() {
        let d = parse_uav_reply(
            "```json\n{\"tran_action\":\"SLOWER\",\"tele_action\":\"t2\"}\n```",
            1024,
        )
        .unwrap();
        assert_eq!(d.transport, TransportAction::Slower);
        assert_eq!(d.telecom, TelecomAction::T2);
    }

    #[test]
    fn compact_schema_lists_every_joint_action_once_and_parses_back() {
        let format = uav_compact_response_format();
        let pairs = format["json_schema"]["schema"]["enum"].as_array().unwrap();
        assert_eq!(pairs.len(), 15);
        let cap = UavReplyFormat::Compact.max_reply_tokens().unwrap() as usize;
        for pair in pairs {
            let text = pair.to_string();
            assert!(
                text.chars().count() < cap,
                "{text} fits even one token per character"
            );
            let decision = parse_uav_reply(&text, 1024).unwrap();
            assert_eq!(format!("\"{decision}\""), text);
        }
    }

    #[test]
    fn code_schema_lists_every_joint_action_once_and_parses_back() {
        let format = UavReplyFormat::Code.response_format().unwrap();
        let codes = format["json_schema"]["schema"]["enum"].as_array().unwrap();
        assert_eq!(codes.len(), 15);
        let cap = UavReplyFormat::Code.max_reply_tokens().unwrap() as usize;
        let mut seen = std::collections::HashSet::new();
        for code in codes {
            let text = code.to_string();
            assert!(
                text.chars().count() < cap,
                "{text} fits one token per character"
            );
            let decision = parse_uav_reply(&text, 1024).unwrap();
            assert_eq!(format!("\"{}\"", decision.code()), text);
            assert!(
                seen.insert((decision.transport, decision.telecom)),
                "{text} twice"
            );
        }
        assert_eq!(
            UavDecision::from_code(" l3 "),
            Some(UavDecision {
                transport: TransportAction::LaneLeft,
                telecom: TelecomAction::T3
            })
        );
        for bad in ["", "F", "F4", "X1", "F12", "FASTER t1"] {
            assert_eq!(UavDecision::from_code(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn a_masked_code_schema_lists_only_allowed_codes() {
        let allowed = ActionMask::NONE.with(TransportAction::Idle);
        let format = UavReplyFormat::Code
            .masked_response_format(allowed)
            .unwrap();
        let codes = &format["json_schema"]["schema"]["enum"];
        assert_eq!(codes, &json!(["I1", "I2", "I3"]));
    }

    #[test]
    fn a_masked_schema_lists_only_allowed_pairs() {
        let allowed = ActionMask::NONE
            .with(TransportAction::Idle)
            .with(TransportAction::Slower);
        let format = UavReplyFormat::Compact
            .masked_response_format(allowed)
            .unwrap();
        let pairs = format["json_schema"]["schema"]["enum"].as_array().unwrap();
        assert_eq!(pairs.len(), 6);
        for pair in pairs {
            let reply = serde_json::to_string(pair).unwrap();
            let decision = parse_uav_reply(&reply, 1024).unwrap();
            assert!(allowed.allows(decision.transport), "{reply}");
        }
        let format = UavReplyFormat::Object
            .masked_response_format(allowed)
            .unwrap();
        let tran = &format["json_schema"]["schema"]["properties"][TRAN_TAG]["enum"];
        assert_eq!(tran, &json!(["IDLE", "SLOWER"]));
        assert_eq!(
            UavReplyFormat::Compact.masked_response_format(ActionMask::ALL),
            UavReplyFormat::Compact.response_format()
        );
    }

    #[test]
    fn meta_schema_lists_only_eligible_ids() {
        let eligible = MetaEligibility {
            attached: [1, 2].into(),
            offloaded: BTreeSet::new(),
        };
        let text = meta_response_format(&eligible).to_string();
        assert!(text.contains("OFFLOAD"));
        assert!(!text.contains("RECALL"));
        assert!(text.contains("[1,2]"));
    }
}
