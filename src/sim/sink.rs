//! The seam between the pipeline and its trace files: the pipeline hands every row to a
//! [`TraceSink`] and says when a step is complete; `crate::trace` implements it per
//! file format, and [`NullSink`] keeps nothing.

use super::rows::{EpisodeRow, HapsRow, StepRow};

/// Where the rows of a run go.
pub trait TraceSink {
    /// Queues one UAV's row of a step.
    fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()>;
    /// Queues the HAPS's row of a step.
    fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()>;
    /// Queues one LLM decision made during the step.
    fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()>;
    /// Writes an episode's row and makes it durable.
    fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()>;
    /// Makes the step's queued rows durable, so a killed run leaves only whole steps.
    fn end_step(&mut self) -> anyhow::Result<()>;
}

/// A sink that keeps nothing, for a driver that wants the rewards but no files (a Python
/// env without `trace_dir`).
#[derive(Clone, Copy, Debug, Default)]
pub struct NullSink;

impl TraceSink for NullSink {
    fn step(&mut self, _row: &StepRow<'_>) -> anyhow::Result<()> {
        Ok(())
    }

    fn haps(&mut self, _row: &HapsRow<'_>) -> anyhow::Result<()> {
        Ok(())
    }

    fn decision(
        &mut self,
        _episode: u64,
        _step: u32,
        _record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        Ok(())
    }

    fn episode(&mut self, _row: &EpisodeRow) -> anyhow::Result<()> {
        Ok(())
    }

    fn end_step(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}
