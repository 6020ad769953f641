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
    /// Ends the step: its queued rows become durable (behind `trace::BackgroundWriter`, once
    /// its thread reaches them), so a killed run leaves only whole steps, or, in a format
    /// that can keep only whole episodes (Parquet), they wait for the episode's end.
    fn end_step(&mut self) -> anyhow::Result<()>;
}

/// A boxed sink is a sink, so a driver holding its format behind a box (the session)
/// hands it on as it would the sink itself.
impl<T: TraceSink + ?Sized> TraceSink for Box<T> {
    fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
        (**self).step(row)
    }

    fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()> {
        (**self).haps(row)
    }

    fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        (**self).decision(episode, step, record)
    }

    fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
        (**self).episode(row)
    }

    fn end_step(&mut self) -> anyhow::Result<()> {
        (**self).end_step()
    }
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
