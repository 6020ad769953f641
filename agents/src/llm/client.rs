//! Async client for OpenAI-compatible `/v1/chat/completions` servers (llama.cpp's
//! `llama-server`, Ollama, vLLM, LM Studio).
//!
//! Every failure mode ends in a [`FallbackReason`] rather than an error the caller must
//! handle: the simulation always gets a decision (parsed or safe default) for every UAV by
//! the batch deadline.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;
use std::time::Duration;

use reqwest::header::{AUTHORIZATION, CONTENT_TYPE, HeaderMap, HeaderValue};
use serde_json::{Value, json};
use tokio::sync::Semaphore;
use tokio::task::JoinSet;
use tokio::time::Instant;

use super::actions::{MetaAction, UavDecision};
use super::config::LlmConfig;
use super::parse::{
    MetaEligibility, ParseError, meta_response_format, parse_meta_reply, parse_uav_reply,
};
use super::prompt::Prompt;
use super::reply_cache::ReplyCache;
use crate::ActionMask;
use crate::stats::percentile;

/// Room for the response envelope (ids, usage, llama.cpp timings, JSON escaping) on top of
/// the reply itself; a body beyond `max_reply_bytes` plus this is cut off unread.
const ENVELOPE_ALLOWANCE_BYTES: usize = 16 * 1024;

/// Error building a client; request-time failures are [`FallbackReason`]s instead.
#[derive(Debug, thiserror::Error)]
pub enum LlmError {
    /// The base URL does not parse.
    #[error("invalid LLM base URL {url:?}: {reason}")]
    BaseUrl {
        /// The configured URL.
        url: String,
        /// Why it does not parse.
        reason: String,
    },
    /// The API key cannot be sent as an HTTP header (the key itself is not shown).
    #[error("the API key contains characters not allowed in an HTTP header")]
    ApiKey,
    /// The HTTP client could not be built.
    #[error("cannot build the HTTP client: {0}")]
    Http(#[from] reqwest::Error),
}

/// Why a decision fell back to the safe default.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FallbackReason {
    /// No complete reply within the per-request timeout, on every attempt.
    Timeout,
    /// The server could not be reached.
    Connect,
    /// The server answered with a non-success status.
    HttpStatus(u16),
    /// The response was not a chat-completions envelope with a message.
    Garbled(String),
    /// The reply was read but the parser rejected it.
    Rejected(ParseError),
    /// The batch deadline passed before this decision was made.
    Deadline,
    /// Any other transport failure (reset connection, broken body, ...).
    Transport(String),
}

impl FallbackReason {
    /// A short stable label for counters and traces.
    pub const fn kind(&self) -> &'static str {
        match self {
            Self::Timeout => "timeout",
            Self::Connect => "connect",
            Self::HttpStatus(_) => "http_status",
            Self::Garbled(_) => "garbled",
            Self::Rejected(_) => "rejected",
            Self::Deadline => "deadline",
            Self::Transport(_) => "transport",
        }
    }

    /// Worth another attempt: the server may recover; a rejected reply would just repeat.
    const fn retryable(&self) -> bool {
        match self {
            Self::Timeout | Self::Connect | Self::Transport(_) => true,
            Self::HttpStatus(code) => *code == 429 || *code >= 500,
            Self::Garbled(_) | Self::Rejected(_) | Self::Deadline => false,
        }
    }
}

impl fmt::Display for FallbackReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Timeout => f.write_str("timed out"),
            Self::Connect => f.write_str("cannot connect"),
            Self::HttpStatus(code) => write!(f, "HTTP status {code}"),
            Self::Garbled(why) => write!(f, "garbled response: {why}"),
            Self::Rejected(why) => write!(f, "rejected reply: {why}"),
            Self::Deadline => f.write_str("batch deadline passed"),
            Self::Transport(why) => write!(f, "transport error: {why}"),
        }
    }
}

/// One chat-completions request.
#[derive(Debug, Clone, PartialEq)]
pub struct ChatRequest {
    /// The prompt, sent as a system and a user message.
    pub prompt: Prompt,
    /// `response_format` to send, if any.
    pub response_format: Option<Value>,
    /// Reply token cap below the configured `max_tokens`, for formats whose longest valid
    /// reply is known.
    pub max_tokens: Option<u32>,
}

/// The useful part of a chat-completions response.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChatReply {
    /// The assistant message text.
    pub content: String,
    /// Prompt tokens from `usage`.
    pub prompt_tokens: Option<u32>,
    /// Completion tokens from `usage`.
    pub completion_tokens: Option<u32>,
    /// Prompt tokens the server reused from its cache, where it reports them.
    pub cached_tokens: Option<u32>,
    /// Server-side prompt-processing time in ms (llama.cpp `timings.prompt_ms`).
    pub server_prompt_ms: Option<f64>,
    /// Prompt tokens the server processed anew, not from its cache (llama.cpp
    /// `timings.prompt_n`).
    pub uncached_tokens: Option<u32>,
    /// Served by the client's own reply cache, without a request.
    pub from_cache: bool,
}

/// A decision (or the reason it fell back) with what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Decided<T> {
    /// The parsed decision, or why the caller must fall back.
    pub outcome: Result<T, FallbackReason>,
    /// Time from the first attempt to the outcome, retries and backoff included.
    pub latency: Duration,
    /// Time spent waiting for a free in-flight slot before the first attempt.
    pub queued: Duration,
    /// HTTP attempts made (0 when the deadline passed while queued).
    pub attempts: u32,
    /// Token counts and server timings of the last reply, when one arrived.
    pub reply: Option<ChatReply>,
}

impl<T: Clone> Decided<T> {
    /// The decision, or `fallback` when there is none.
    pub fn decision_or(&self, fallback: T) -> T {
        self.outcome.as_ref().map_or(fallback, T::clone)
    }
}

impl<T> Decided<T> {
    /// Whether the caller has to use its safe default.
    pub fn fell_back(&self) -> bool {
        self.outcome.is_err()
    }

    fn without_reply(
        reason: FallbackReason,
        latency: Duration,
        queued: Duration,
        attempts: u32,
    ) -> Self {
        Self {
            outcome: Err(reason),
            latency,
            queued,
            attempts,
            reply: None,
        }
    }
}

/// Aggregate figures of a batch, for traces and benchmarks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BatchSummary {
    /// Decisions asked for.
    pub decisions: usize,
    /// Decisions that fell back.
    pub fallbacks: usize,
    /// Fallbacks by [`FallbackReason::kind`].
    pub fallback_kinds: BTreeMap<&'static str, usize>,
    /// Wall-clock time of the batch.
    pub wall: Duration,
    /// Decisions per second of wall-clock time.
    pub decisions_per_s: f64,
    /// Median per-decision latency.
    pub p50: Duration,
    /// 95th-percentile per-decision latency.
    pub p95: Duration,
    /// Mean prompt tokens over decisions that report them.
    pub mean_prompt_tokens: f64,
    /// Mean completion tokens over decisions that report them.
    pub mean_completion_tokens: f64,
    /// Mean prompt tokens served from the server's cache, where reported.
    pub mean_cached_tokens: f64,
    /// Mean prompt tokens the server processed (its own count), where reported.
    pub mean_uncached_tokens: f64,
    /// Decisions served by the client's reply cache, without a request.
    pub from_reply_cache: usize,
}

impl BatchSummary {
    /// Summarises `results`, which took `wall` in total.
    pub fn of<T>(results: &[Decided<T>], wall: Duration) -> Self {
        let mut fallback_kinds = BTreeMap::new();
        for r in results {
            if let Err(reason) = &r.outcome {
                *fallback_kinds.entry(reason.kind()).or_insert(0) += 1;
            }
        }
        let mut lat: Vec<Duration> = results.iter().map(|r| r.latency).collect();
        lat.sort_unstable();
        let mean = |f: fn(&ChatReply) -> Option<u32>| {
            let v: Vec<f64> = results
                .iter()
                .filter_map(|r| r.reply.as_ref().and_then(f))
                .map(f64::from)
                .collect();
            if v.is_empty() {
                0.0
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let wall_s = wall.as_secs_f64();
        Self {
            decisions: results.len(),
            fallbacks: fallback_kinds.values().sum(),
            fallback_kinds,
            wall,
            decisions_per_s: if wall_s > 0.0 {
                results.len() as f64 / wall_s
            } else {
                0.0
            },
            p50: percentile(&lat, 0.50).unwrap_or_default(),
            p95: percentile(&lat, 0.95).unwrap_or_default(),
            mean_prompt_tokens: mean(|r| r.prompt_tokens),
            mean_completion_tokens: mean(|r| r.completion_tokens),
            mean_cached_tokens: mean(|r| r.cached_tokens),
            mean_uncached_tokens: mean(|r| r.uncached_tokens),
            from_reply_cache: results
                .iter()
                .filter(|r| r.reply.as_ref().is_some_and(|r| r.from_cache))
                .count(),
        }
    }
}

/// A cheap-to-clone handle on the HTTP connection pool and the configuration.
#[derive(Debug, Clone)]
pub struct LlmClient {
    http: reqwest::Client,
    cfg: Arc<LlmConfig>,
    url: reqwest::Url,
    /// Replies by request body, under greedy decoding only.
    cache: Option<ReplyCache>,
}

impl LlmClient {
    /// Builds a client; fails only on an unusable base URL or API key.
    pub fn new(cfg: LlmConfig) -> Result<Self, LlmError> {
        let url = reqwest::Url::parse(&cfg.chat_url()).map_err(|e| LlmError::BaseUrl {
            url: cfg.base_url.clone(),
            reason: e.to_string(),
        })?;
        let mut headers = HeaderMap::new();
        headers.insert(CONTENT_TYPE, HeaderValue::from_static("application/json"));
        if let Some(key) = &cfg.api_key {
            let mut value =
                HeaderValue::from_str(&format!("Bearer {key}")).map_err(|_| LlmError::ApiKey)?;
            value.set_sensitive(true);
            headers.insert(AUTHORIZATION, value);
        }
        let mut builder = reqwest::Client::builder()
            .default_headers(headers)
            .connect_timeout(cfg.timeout())
            .pool_max_idle_per_host(cfg.max_in_flight.max(1));
        // A proxy from the environment must not intercept the local server.
        if is_loopback(&url) {
            builder = builder.no_proxy();
        }
        // Sampling gives another reply to the same request: only greedy replies repeat.
        let cache = (cfg.temperature == 0.0 && cfg.reply_cache_entries > 0)
            .then(|| ReplyCache::new(cfg.reply_cache_entries));
        Ok(Self {
            http: builder.build()?,
            cfg: Arc::new(cfg),
            url,
            cache,
        })
    }

    /// Replies held by the client's reply cache (0 without one).
    pub fn cached_replies(&self) -> usize {
        self.cache.as_ref().map_or(0, ReplyCache::len)
    }

    /// The configuration this client runs with.
    pub fn config(&self) -> &LlmConfig {
        &self.cfg
    }

    /// A request for `prompt`, with the schema of the configured UAV reply format listing
    /// only the transport actions `allowed` admits.
    pub fn uav_request(&self, prompt: Prompt, allowed: ActionMask) -> ChatRequest {
        let format = self.cfg.uav_reply_format();
        ChatRequest {
            prompt,
            response_format: format.masked_response_format(allowed),
            max_tokens: format.max_reply_tokens(),
        }
    }

    /// A request for `prompt`, with the meta-action schema if structured output is on.
    pub fn meta_request(&self, prompt: Prompt, eligible: &MetaEligibility) -> ChatRequest {
        ChatRequest {
            prompt,
            response_format: self
                .cfg
                .structured_output
                .then(|| meta_response_format(eligible)),
            max_tokens: None,
        }
    }

    /// Decides for every UAV prompt of a step, concurrently and by the batch deadline; the
    /// results are in the order of `prompts`. Each reply's schema admits only the actions
    /// of its UAV's mask in `allowed` (same order; all actions for a missing entry).
    pub async fn decide_uavs(
        &self,
        prompts: Vec<Prompt>,
        allowed: &[ActionMask],
    ) -> Vec<Decided<UavDecision>> {
        let max = self.cfg.max_reply_bytes;
        let requests = prompts
            .into_iter()
            .enumerate()
            .map(|(i, p)| self.uav_request(p, allowed.get(i).copied().unwrap_or_default()))
            .collect();
        self.decide_batch(requests, move |text| parse_uav_reply(text, max))
            .await
    }

    /// Asks the HAPS meta-controller for its command, under the same deadline rules.
    pub async fn decide_meta(
        &self,
        prompt: Prompt,
        eligible: &MetaEligibility,
    ) -> Decided<MetaAction> {
        let max = self.cfg.max_reply_bytes;
        let request = self.meta_request(prompt, eligible);
        let eligible = eligible.clone();
        let mut out = self
            .decide_batch(vec![request], move |text| {
                parse_meta_reply(text, &eligible, max)
            })
            .await;
        out.pop().expect("a batch of one yields one result")
    }

    /// Runs `requests` concurrently, at most `max_in_flight` at a time, and parses each reply
    /// with `parse`. Returns by the batch deadline whatever happens; unfinished requests are
    /// cancelled and reported as [`FallbackReason::Deadline`].
    pub async fn decide_batch<T, F>(&self, requests: Vec<ChatRequest>, parse: F) -> Vec<Decided<T>>
    where
        T: Send + 'static,
        F: Fn(&str) -> Result<T, ParseError> + Send + Sync + 'static,
    {
        let start = Instant::now();
        let deadline = start + self.cfg.batch_deadline();
        let slots = Arc::new(Semaphore::new(self.cfg.max_in_flight.max(1)));
        let parse = Arc::new(parse);
        let n = requests.len();
        let mut tasks = JoinSet::new();
        let mut index_of = BTreeMap::new();
        for (i, request) in requests.into_iter().enumerate() {
            let client = self.clone();
            let slots = Arc::clone(&slots);
            let parse = Arc::clone(&parse);
            let handle = tasks.spawn(async move {
                let Ok(_permit) = slots.acquire_owned().await else {
                    unreachable!("the semaphore is never closed")
                };
                let queued = start.elapsed();
                (i, client.decide_one(&request, &*parse, queued).await)
            });
            index_of.insert(handle.id(), i);
        }

        let mut out: Vec<Option<Decided<T>>> = (0..n).map(|_| None).collect();
        loop {
            match tokio::time::timeout_at(deadline, tasks.join_next_with_id()).await {
                Ok(Some(Ok((_, (i, decided))))) => out[i] = Some(decided),
                Ok(Some(Err(join))) => {
                    // Only a panicking parser gets here; its decision falls back like any other.
                    if let Some(&i) = index_of.get(&join.id()) {
                        out[i] = Some(Decided::without_reply(
                            FallbackReason::Garbled(format!("decision task failed: {join}")),
                            start.elapsed(),
                            Duration::ZERO,
                            0,
                        ));
                    }
                }
                Ok(None) => break,
                Err(_) => {
                    tasks.abort_all();
                    break;
                }
            }
        }
        let late = start.elapsed();
        out.into_iter()
            .map(|d| {
                d.unwrap_or_else(|| {
                    Decided::without_reply(FallbackReason::Deadline, late, Duration::ZERO, 0)
                })
            })
            .collect()
    }

    async fn decide_one<T>(
        &self,
        request: &ChatRequest,
        parse: &(dyn Fn(&str) -> Result<T, ParseError> + Send + Sync),
        queued: Duration,
    ) -> Decided<T> {
        let t0 = Instant::now();
        let (result, attempts) = self.chat(request).await;
        let (outcome, reply) = match result {
            Ok(reply) => (
                parse(&reply.content).map_err(FallbackReason::Rejected),
                Some(reply),
            ),
            Err(reason) => (Err(reason), None),
        };
        Decided {
            outcome,
            latency: t0.elapsed(),
            queued,
            attempts,
            reply,
        }
    }

    /// Sends one request with the per-attempt timeout and bounded, doubling backoff.
    /// Returns the reply or the last failure, and the number of attempts made.
    pub async fn chat(&self, request: &ChatRequest) -> (Result<ChatReply, FallbackReason>, u32) {
        let body = self.body(request);
        if let Some(hit) = self.cache.as_ref().and_then(|c| c.get(&body)) {
            return (Ok(hit), 0);
        }
        let (result, attempts) = self.send(&body).await;
        if let (Some(cache), Ok(reply)) = (&self.cache, &result) {
            cache.put(&body, reply);
        }
        (result, attempts)
    }

    /// Sends `body` with the per-attempt timeout and bounded, doubling backoff.
    async fn send(&self, body: &[u8]) -> (Result<ChatReply, FallbackReason>, u32) {
        let mut backoff = Duration::from_millis(self.cfg.backoff_ms);
        let mut attempt = 0;
        loop {
            attempt += 1;
            let result = match tokio::time::timeout(self.cfg.timeout(), self.attempt(body)).await {
                Ok(result) => result,
                Err(_) => Err(FallbackReason::Timeout),
            };
            match result {
                Err(reason) if reason.retryable() && attempt <= self.cfg.retries => {
                    tokio::time::sleep(backoff).await;
                    backoff = backoff.saturating_mul(2);
                }
                other => return (other, attempt),
            }
        }
    }

    fn body(&self, request: &ChatRequest) -> Vec<u8> {
        let mut messages = Vec::with_capacity(2);
        if !request.prompt.system.is_empty() {
            messages.push(json!({"role": "system", "content": request.prompt.system}));
        }
        messages.push(json!({"role": "user", "content": request.prompt.user}));
        let mut body = json!({
            "model": self.cfg.model,
            "messages": messages,
            "temperature": self.cfg.temperature,
            "max_tokens": request
                .max_tokens
                .map_or(self.cfg.max_tokens, |cap| cap.min(self.cfg.max_tokens)),
            "stream": false,
        });
        if let Some(seed) = self.cfg.seed {
            body["seed"] = json!(seed);
        }
        if let Some(format) = &request.response_format {
            body["response_format"] = format.clone();
        }
        if let Some(cache) = self.cfg.cache_prompt {
            body["cache_prompt"] = json!(cache);
        }
        serde_json::to_vec(&body).expect("a JSON value always serialises")
    }

    /// The parallel slots the server reports (llama.cpp's `/props`, `total_slots`); `None`
    /// when it has no such endpoint, refuses, or does not answer within `within`. Advisory:
    /// it only lets a caller say that `max_in_flight` and the server disagree.
    pub async fn server_slots(&self, within: Duration) -> Option<usize> {
        const MAX_PROPS_BYTES: usize = 1 << 20;
        let base = self.cfg.base_url.trim_end_matches('/');
        let root = base.strip_suffix("/v1").unwrap_or(base);
        let url = reqwest::Url::parse(&format!("{root}/props")).ok()?;
        let read = async {
            let mut response = self.http.get(url).send().await.ok()?;
            if !response.status().is_success() {
                return None;
            }
            let mut bytes = Vec::new();
            while let Some(chunk) = response.chunk().await.ok()? {
                bytes.extend_from_slice(&chunk);
                if bytes.len() > MAX_PROPS_BYTES {
                    return None;
                }
            }
            let props: Value = serde_json::from_slice(&bytes).ok()?;
            usize::try_from(props.get("total_slots")?.as_u64()?).ok()
        };
        tokio::time::timeout(within, read).await.ok().flatten()
    }

    /// One line when `server_slots` and this client's `max_in_flight` disagree: more in
    /// flight queue at the server (their wait counts against the timeout), fewer leave
    /// slots idle.
    pub fn slots_mismatch(&self, server_slots: Option<usize>) -> Option<String> {
        let slots = server_slots?;
        let in_flight = self.cfg.max_in_flight;
        (slots != in_flight).then(|| {
            format!(
                "the LLM server at {} has {slots} parallel slots but llm.max_in_flight is {in_flight}; \
                 set max_in_flight to {slots} (or start the server with SKYLANE_LLM_SLOTS={in_flight})",
                self.cfg.base_url
            )
        })
    }

    async fn attempt(&self, body: &[u8]) -> Result<ChatReply, FallbackReason> {
        let mut response = self
            .http
            .post(self.url.clone())
            .body(body.to_vec())
            .send()
            .await
            .map_err(transport_reason)?;
        let status = response.status();
        if !status.is_success() {
            return Err(FallbackReason::HttpStatus(status.as_u16()));
        }
        let cap = self.cfg.max_reply_bytes + ENVELOPE_ALLOWANCE_BYTES;
        let mut bytes = Vec::new();
        while let Some(chunk) = response.chunk().await.map_err(transport_reason)? {
            if bytes.len() + chunk.len() > cap {
                return Err(FallbackReason::Rejected(ParseError::Oversized {
                    len: bytes.len() + chunk.len(),
                    max: cap,
                }));
            }
            bytes.extend_from_slice(&chunk);
        }
        parse_envelope(&bytes)
    }
}

fn transport_reason(e: reqwest::Error) -> FallbackReason {
    if e.is_timeout() {
        FallbackReason::Timeout
    } else if e.is_connect() {
        FallbackReason::Connect
    } else {
        // Without the URL: it is configuration, not news, and keeps messages short.
        FallbackReason::Transport(e.without_url().to_string())
    }
}

fn is_loopback(url: &reqwest::Url) -> bool {
    let Some(host) = url.host_str() else {
        return false;
    };
    let bare = host.trim_start_matches('[').trim_end_matches(']');
    host.eq_ignore_ascii_case("localhost")
        || bare
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// Reads `choices[0].message.content` and the token counts out of a response body.
fn parse_envelope(bytes: &[u8]) -> Result<ChatReply, FallbackReason> {
    let value: Value = serde_json::from_slice(bytes)
        .map_err(|e| FallbackReason::Garbled(format!("body is not JSON: {e}")))?;
    let content = value
        .pointer("/choices/0/message/content")
        .and_then(Value::as_str)
        .ok_or_else(|| FallbackReason::Garbled("no choices[0].message.content".into()))?;
    let count = |path: &str| {
        value
            .pointer(path)
            .and_then(Value::as_u64)
            .and_then(|n| u32::try_from(n).ok())
    };
    Ok(ChatReply {
        content: content.to_owned(),
        prompt_tokens: count("/usage/prompt_tokens"),
        completion_tokens: count("/usage/completion_tokens"),
        cached_tokens: count("/usage/prompt_tokens_details/cached_tokens")
            .or_else(|| count("/timings/cache_n")),
        server_prompt_ms: value.pointer("/timings/prompt_ms").and_then(Value::as_f64),
        uncached_tokens: count("/timings/prompt_n"),
        from_cache: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_yields_content_and_usage() {
        let body = br#"{"choices":[{"message":{"role":"assistant","content":"hi"}}],
            "usage":{"prompt_tokens":12,"completion_tokens":3},
            "timings":{"cache_n":10,"prompt_ms":1.5}}"#;
        let reply = parse_envelope(body).unwrap();
        assert_eq!(reply.content, "hi");
        assert_eq!(reply.prompt_tokens, Some(12));
        assert_eq!(reply.completion_tokens, Some(3));
        assert_eq!(reply.cached_tokens, Some(10));
        assert_eq!(reply.server_prompt_ms, Some(1.5));
    }

    #[test]
    fn envelope_without_message_is_garbled() {
        for body in [&b"<html>"[..], br#"{"choices":[]}"#, br#"{"error":"x"}"#] {
            assert_eq!(parse_envelope(body).unwrap_err().kind(), "garbled");
        }
    }
}
