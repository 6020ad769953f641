//! Configuration of the LLM client.

use std::fmt;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use super::parse::UavReplyFormat;

/// Default base URL: the server that `scripts/llm-server.sh` starts. (The `skylane` CLI
/// falls back to `OPENAI_BASE_URL` first when the scenario names none.)
pub const DEFAULT_BASE_URL: &str = "http://127.0.0.1:8089/v1";
/// Model name sent when none is configured; the alias `scripts/llm-server.sh` gives SmolLM2.
pub const DEFAULT_MODEL: &str = "smollm2-135m-instruct";

/// How to reach an OpenAI-compatible chat-completions server and how patient to be with it.
#[derive(Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LlmConfig {
    /// Base URL up to and including `/v1`.
    pub base_url: String,
    /// Model name the server should use.
    pub model: String,
    /// Bearer token, if the server needs one (the `skylane` CLI reads `OPENAI_API_KEY` when
    /// the scenario has none). Never serialised, never printed.
    #[serde(skip_serializing)]
    pub api_key: Option<String>,
    /// Sampling temperature; low, because decisions should be repeatable on fixed seeds.
    pub temperature: f32,
    /// Sampling seed sent to servers that honour it, for repeatable runs.
    pub seed: Option<u64>,
    /// Upper bound on reply tokens; a schema reply needs about 20.
    pub max_tokens: u32,
    /// Per-attempt timeout, connect to last byte, in seconds.
    pub timeout_s: f64,
    /// Extra attempts after a timeout, connection failure, 429 or 5xx.
    pub retries: u32,
    /// Backoff before the first retry in milliseconds; doubled for each further retry.
    pub backoff_ms: u64,
    /// Requests in flight at once; match the server's parallel slots.
    pub max_in_flight: usize,
    /// Deadline for a whole batch (one decision step) in seconds; later replies fall back.
    pub batch_deadline_s: f64,
    /// Ask for a JSON-schema reply (`response_format`); otherwise parse tags from free text.
    pub structured_output: bool,
    /// The UAV agents' reply under structured output: `code` (one string such as `"F1"`,
    /// the fewest tokens), `compact` (`"FASTER t1"`), `object` or `tags`.
    pub uav_reply: UavReplyFormat,
    /// Replies (and response bodies, with a margin) above this many bytes are rejected.
    pub max_reply_bytes: usize,
    /// llama.cpp's `cache_prompt` request field; `None` leaves the server's default (on) and
    /// keeps requests portable to servers that reject unknown fields.
    pub cache_prompt: Option<bool>,
    /// Replies the client keeps for requests it sends again (the same body gives the same
    /// reply at temperature 0); 0 turns the cache off, and any other temperature does.
    pub reply_cache_entries: usize,
}

/// Built-in values only: no environment variable is read here (callers such as the
/// `skylane` CLI apply `OPENAI_BASE_URL` / `OPENAI_API_KEY` themselves).
impl Default for LlmConfig {
    fn default() -> Self {
        Self {
            base_url: DEFAULT_BASE_URL.into(),
            model: DEFAULT_MODEL.into(),
            api_key: None,
            temperature: 0.0,
            seed: Some(0),
            max_tokens: 64,
            timeout_s: 10.0,
            retries: 1,
            backoff_ms: 200,
            max_in_flight: 4,
            batch_deadline_s: 30.0,
            structured_output: true,
            uav_reply: UavReplyFormat::Code,
            max_reply_bytes: 4096,
            cache_prompt: None,
            reply_cache_entries: 4096,
        }
    }
}

impl LlmConfig {
    /// The reply format UAV agents are asked for: tags whenever structured output is off.
    pub fn uav_reply_format(&self) -> UavReplyFormat {
        if self.structured_output {
            self.uav_reply
        } else {
            UavReplyFormat::Tags
        }
    }

    /// Per-attempt timeout as a `Duration` (negative or NaN values count as zero).
    pub fn timeout(&self) -> Duration {
        secs(self.timeout_s)
    }

    /// Whole-batch deadline as a `Duration`.
    pub fn batch_deadline(&self) -> Duration {
        secs(self.batch_deadline_s)
    }

    /// The chat-completions endpoint under `base_url`.
    pub fn chat_url(&self) -> String {
        format!("{}/chat/completions", self.base_url.trim_end_matches('/'))
    }
}

impl fmt::Debug for LlmConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LlmConfig")
            .field("base_url", &self.base_url)
            .field("model", &self.model)
            .field("api_key", &self.api_key.as_ref().map(|_| "<redacted>"))
            .field("temperature", &self.temperature)
            .field("seed", &self.seed)
            .field("max_tokens", &self.max_tokens)
            .field("timeout_s", &self.timeout_s)
            .field("retries", &self.retries)
            .field("backoff_ms", &self.backoff_ms)
            .field("max_in_flight", &self.max_in_flight)
            .field("batch_deadline_s", &self.batch_deadline_s)
            .field("structured_output", &self.structured_output)
            .field("uav_reply", &self.uav_reply)
            .field("max_reply_bytes", &self.max_reply_bytes)
            .field("cache_prompt", &self.cache_prompt)
            .field("reply_cache_entries", &self.reply_cache_entries)
            .finish()
    }
}

fn secs(s: f64) -> Duration {
    Duration::try_from_secs_f64(s.max(0.0)).unwrap_or(Duration::ZERO)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn api_key_is_neither_serialised_nor_printed() {
        let cfg = LlmConfig {
            api_key: Some("sk-secret-123".into()),
            ..LlmConfig::default()
        };
        let json = serde_json::to_string(&cfg).unwrap();
        assert!(!json.contains("sk-secret"), "{json}");
        assert!(!json.contains("api_key"), "{json}");
        let dbg = format!("{cfg:?}");
        assert!(!dbg.contains("sk-secret"), "{dbg}");
        assert!(dbg.contains("<redacted>"));
    }

    #[test]
    fn unknown_fields_are_rejected_and_defaults_fill_in() {
        let err = serde_json::from_str::<LlmConfig>(r#"{"modle": "x"}"#).unwrap_err();
        assert!(err.to_string().contains("modle"), "{err}");
        let cfg: LlmConfig = serde_json::from_str(r#"{"model": "qwen", "api_key": "k"}"#).unwrap();
        assert_eq!(cfg.model, "qwen");
        assert_eq!(cfg.api_key.as_deref(), Some("k"));
        assert_eq!(cfg.max_in_flight, LlmConfig::default().max_in_flight);
    }

    #[test]
    fn chat_url_tolerates_a_trailing_slash() {
        let cfg = LlmConfig {
            base_url: "http://h:1/v1/".into(),
            ..LlmConfig::default()
        };
        assert_eq!(cfg.chat_url(), "http://h:1/v1/chat/completions");
    }
}
