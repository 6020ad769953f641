//! `llm.jsonl`: every raw LLM request and reply (`--llm-log`), whatever format the rows
//! are written in.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::Context;

use crate::sim::TraceSink;
use crate::sim::rows::{EpisodeRow, HapsRow, StepRow};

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

/// A trace sink that also keeps the raw LLM exchanges in `llm.jsonl`, whatever format the
/// sink it wraps writes the rows in; the log is flushed with each step's rows.
pub struct WithLlmLog<S> {
    rows: S,
    log: LlmLog,
}

impl<S: TraceSink> WithLlmLog<S> {
    /// `rows` with `log` beside them.
    pub fn new(rows: S, log: LlmLog) -> Self {
        WithLlmLog { rows, log }
    }
}

impl<S: TraceSink> TraceSink for WithLlmLog<S> {
    fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
        self.rows.step(row)
    }

    fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()> {
        self.rows.haps(row)
    }

    fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        self.rows.decision(episode, step, record)?;
        self.log.decision(episode, step, record)
    }

    fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
        self.rows.episode(row)
    }

    fn end_step(&mut self) -> anyhow::Result<()> {
        self.rows.end_step()?;
        self.log.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::CsvTraces;

    fn record(raw: Option<agents::RawExchange>) -> agents::DecisionRecord {
        agents::DecisionRecord {
            level: agents::DecisionLevel::Uav,
            key: None,
            uav: "uav0".into(),
            action: "FASTER t1".into(),
            fell_back: false,
            reason: String::new(),
            latency_ms: 1.0,
            queued_ms: 0.0,
            attempts: 1,
            prompt_tokens: None,
            completion_tokens: None,
            cached_tokens: None,
            uncached_tokens: None,
            from_cache: false,
            raw,
        }
    }

    #[test]
    fn the_log_keeps_each_raw_exchange_beside_the_rows_it_wraps() {
        let dir = tempfile::tempdir().unwrap();
        let rows = CsvTraces::open(dir.path(), false).unwrap();
        let mut sink = WithLlmLog::new(rows, LlmLog::open(dir.path(), false).unwrap());
        let raw = agents::RawExchange {
            system: "sys".into(),
            user: "obs 0 4 0".into(),
            reply: Some("\"F1\"".into()),
        };
        sink.decision(0, 3, &record(Some(raw))).unwrap();
        sink.decision(0, 3, &record(None)).unwrap();
        sink.end_step().unwrap();
        let log = std::fs::read_to_string(dir.path().join("llm.jsonl")).unwrap();
        assert_eq!(
            log.lines().count(),
            1,
            "only the decision that kept its exchange"
        );
        assert!(log.contains("\"user\":\"obs 0 4 0\""), "{log}");
        let decisions = std::fs::read_to_string(dir.path().join("decisions.csv")).unwrap();
        assert_eq!(
            decisions.lines().count(),
            3,
            "header and both rows: {decisions}"
        );
    }
}
