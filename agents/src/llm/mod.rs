//! LLM agents: the OpenAI-compatible client, reply parsing, prompts and experience memory.
//!
//! The pieces are independent so the control loop can combine them per policy:
//! [`prompt`] renders an encoded observation (see [`crate::encoder`]) plus recalled
//! [`memory`] into a [`Prompt`], [`client`] sends a step's prompts concurrently and returns,
//! by a deadline, a [`Decided`] per prompt whose outcome is a decision that [`parse`]
//! accepted or a counted [`FallbackReason`].
//!
//! Any OpenAI-compatible server works: the default is the local llama.cpp server of
//! `scripts/llm-server.sh` (`http://127.0.0.1:8089/v1`); for Ollama set `base_url` (or
//! `OPENAI_BASE_URL`) to `http://localhost:11434/v1` and `model` to a pulled model name, for
//! vLLM to `http://localhost:8000/v1` and the served model name. Leave `cache_prompt` unset
//! for servers other than llama.cpp.

pub mod actions;
pub mod agents;
pub mod client;
pub mod compact_prompt;
pub mod config;
pub mod memory;
pub mod parse;
pub mod prompt;
pub mod reply_cache;
pub mod with_ddqn;

pub use actions::{MetaAction, TelecomAction, TransportAction, UavDecision, UavId};
pub use client::{
    BatchSummary, ChatReply, ChatRequest, Decided, FallbackReason, LlmClient, LlmError,
};
pub use config::LlmConfig;
pub use memory::{Experience, ExperienceMemory, MemoryConfig, Verdict};
pub use parse::{MetaEligibility, ParseError, parse_meta_reply, parse_uav_reply};
pub use prompt::{
    ExampleStyle, MetaPromptBuilder, MetaView, ObservationConfig, Prompt, PromptConfig,
    PromptStyle, UavPromptBuilder,
};
