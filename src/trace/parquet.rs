//! The Parquet traces of a run directory: `steps.parquet/`, `haps.parquet/`,
//! `episodes.parquet/` and `decisions.parquet/`, plus the optional `llm.jsonl`.
//!
//! A Parquet file is readable only once its footer is written, so a writer killed mid-file
//! leaves nothing a reader opens. Each trace is therefore a directory of parts, one per
//! episode (`part-000000.parquet`, ...), the layout pyarrow.dataset, pandas, polars and
//! DuckDB read as one table. An episode's rows go to a hidden `.part-NNNNNN.parquet.tmp`,
//! which at the episode's end is closed, fsynced and renamed into place: a killed run
//! leaves every finished episode whole and the episode in flight nowhere. A part is one
//! row group unless the episode is longer than [`ROW_GROUP_ROWS`].

use std::fs::File;
use std::path::{Path, PathBuf};

use anyhow::Context;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use serde::Serialize;

use super::DecisionAt;
use super::columns::Columns;
use crate::sim::TraceSink;
use crate::sim::rows::{EpisodeRow, HapsRow, StepRow};

/// Rows held as Arrow columns before they go to the Parquet encoder: bounds the memory a
/// long episode's rows take.
const BATCH_ROWS: usize = 8192;

/// Rows per row group: an episode of up to this many rows is one row group.
pub const ROW_GROUP_ROWS: usize = 65_536;

/// The four Parquet traces of a run directory and the optional raw LLM log.
pub struct ParquetTraces {
    steps: Dataset,
    haps: Dataset,
    episodes: Dataset,
    decisions: Dataset,
}

impl ParquetTraces {
    /// Opens the four trace directories in `dir`: emptied, or with `append` (resumed
    /// training) kept, new parts numbered after the last.
    pub fn open(dir: &Path, append: bool) -> anyhow::Result<ParquetTraces> {
        Ok(ParquetTraces {
            steps: Dataset::open(dir, "steps", append)?,
            haps: Dataset::open(dir, "haps", append)?,
            episodes: Dataset::open(dir, "episodes", append)?,
            decisions: Dataset::open(dir, "decisions", append)?,
        })
    }
}

impl TraceSink for ParquetTraces {
    fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
        self.steps.push(row)
    }

    fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()> {
        self.haps.push(row)
    }

    fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        self.decisions.push(&(DecisionAt { episode, step }, record))
    }

    /// Closes the episode's parts: the episode becomes visible whole, in every trace.
    fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
        self.episodes.push(row)?;
        for trace in [
            &mut self.steps,
            &mut self.haps,
            &mut self.decisions,
            &mut self.episodes,
        ] {
            trace.commit()?;
        }
        Ok(())
    }

    /// Rows stay in the episode's hidden part until it ends.
    fn end_step(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

/// One trace: a directory of parts, and the part of the episode in progress.
struct Dataset {
    dir: PathBuf,
    /// The number of the next part.
    next: u64,
    columns: Columns,
    /// The episode's hidden part, once it has rows.
    writer: Option<ArrowWriter<File>>,
}

impl Dataset {
    /// Opens `run/NAME.parquet/`, removing what an earlier run left there unless
    /// appending; a kill's unfinished part is removed either way.
    fn open(run: &Path, name: &str, append: bool) -> anyhow::Result<Dataset> {
        let dir = run.join(format!("{name}.parquet"));
        if !append {
            remove_trace(&dir)?;
        }
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create '{}'", dir.display()))?;
        let mut next = 0;
        for entry in std::fs::read_dir(&dir)? {
            let file = entry?.file_name();
            let file = file.to_string_lossy();
            if file.starts_with(".part-") {
                std::fs::remove_file(dir.join(file.as_ref()))?;
            } else if let Some(number) = part_number(&file) {
                next = next.max(number + 1);
            }
        }
        Ok(Dataset {
            dir,
            next,
            columns: Columns::new(),
            writer: None,
        })
    }

    fn push(&mut self, row: &impl Serialize) -> anyhow::Result<()> {
        self.columns
            .push(row)
            .with_context(|| format!("cannot write '{}'", self.dir.display()))?;
        if self.columns.rows() >= BATCH_ROWS {
            self.write_batch()?;
        }
        Ok(())
    }

    /// Encodes the rows held into the episode's hidden part, opening it first.
    fn write_batch(&mut self) -> anyhow::Result<()> {
        if self.columns.rows() == 0 {
            return Ok(());
        }
        let batch = self.columns.take_batch()?;
        if self.writer.is_none() {
            let path = self.temp_path();
            let file = File::create(&path)
                .with_context(|| format!("cannot create '{}'", path.display()))?;
            let properties = WriterProperties::builder()
                .set_compression(Compression::SNAPPY)
                .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
                .build();
            self.writer = Some(ArrowWriter::try_new(
                file,
                batch.schema(),
                Some(properties),
            )?);
        }
        let writer = self.writer.as_mut().expect("opened above");
        writer
            .write(&batch)
            .with_context(|| format!("cannot write '{}'", self.dir.display()))
    }

    /// Ends the episode's part: footer, fsync, rename into place. An episode with no row
    /// in this trace (no LLM decision, say) leaves no part.
    fn commit(&mut self) -> anyhow::Result<()> {
        self.write_batch()?;
        let Some(writer) = self.writer.take() else {
            return Ok(());
        };
        let context = || format!("cannot write '{}'", self.dir.display());
        let file = writer.into_inner().with_context(context)?;
        // A kill needs no fsync (the kernel keeps what was written); a power loss could
        // otherwise leave a renamed but empty part, which no reader opens. The directory
        // is not synced: a rename lost that way loses only the newest episode.
        file.sync_all().with_context(context)?;
        drop(file);
        let part = self.dir.join(part_name(self.next));
        std::fs::rename(self.temp_path(), &part).with_context(context)?;
        self.next += 1;
        Ok(())
    }

    fn temp_path(&self) -> PathBuf {
        self.dir.join(format!(".{}.tmp", part_name(self.next)))
    }
}

/// The file name of part `number`; six digits keep the names in episode order for readers
/// that sort them as text up to a million parts.
fn part_name(number: u64) -> String {
    format!("part-{number:06}.parquet")
}

/// The number of a finished part's file name.
fn part_number(file: &str) -> Option<u64> {
    file.strip_prefix("part-")?
        .strip_suffix(".parquet")?
        .parse()
        .ok()
}

/// Removes a trace an earlier run left at `path`: a part directory, or a single file.
pub(super) fn remove_trace(path: &Path) -> anyhow::Result<()> {
    let removed = match std::fs::symlink_metadata(path) {
        Ok(meta) if meta.is_dir() => std::fs::remove_dir_all(path),
        Ok(_) => std::fs::remove_file(path),
        Err(_) => return Ok(()),
    };
    removed.with_context(|| format!("cannot remove the old trace '{}'", path.display()))
}

#[cfg(test)]
mod tests;
