//! `llm.jsonl`: every raw LLM request and reply (`--llm-log`), whatever format the rows
//! are written in.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::Context;

/// The raw LLM exchanges of a run, one JSON object per line.
pub struct LlmLog {
    file: BufWriter<File>,
}

impl LlmLog {
    /// Opens `dir/llm.jsonl`, after its earlier lines when `append` (resumed training).
    pub fn open(dir: &Path, append: bool) -> anyhow::Result<LlmLog> {
        let path = dir.join("llm.jsonl");
        let file = std::fs::OpenOptions::new()
            .create(true)
            .write(true)
            .append(append)
            .truncate(!append)
            .open(&path)
            .with_context(|| format!("cannot create '{}'", path.display()))?;
        Ok(LlmLog {
            file: BufWriter::new(file),
        })
    }

    /// Queues the raw exchange of one decision, if the decision kept it.
    pub fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        let Some(raw) = record.raw.as_ref() else {
            return Ok(());
        };
        let line = serde_json::json!({
            "episode": episode,
            "step": step,
            "level": record.level,
            "uav": record.uav,
            "request": {"system": raw.system, "user": raw.user},
            "reply": raw.reply,
            "action": record.action,
            "fell_back": record.fell_back,
            "reason": record.reason,
        });
        writeln!(self.file, "{line}").context("cannot write llm.jsonl")
    }

    /// Writes the queued lines.
    pub fn flush(&mut self) -> anyhow::Result<()> {
        self.file.flush().context("cannot write llm.jsonl")
    }
}
