//! The CSV traces of a run directory: `steps.csv`, `haps.csv`, `episodes.csv` and
//! `decisions.csv`, plus the optional `llm.jsonl`.

use std::fs::File;
use std::io::Write;
use std::path::Path;

use anyhow::Context;

use super::{DecisionAt, open_for_rows};
use crate::sim::TraceSink;
use crate::sim::rows::{EpisodeRow, HapsRow, StepRow};

/// The four CSV traces of a run directory and the optional raw LLM log.
pub struct CsvTraces {
    steps: csv::Writer<WholeRows>,
    haps: csv::Writer<WholeRows>,
    episodes: csv::Writer<WholeRows>,
    decisions: csv::Writer<WholeRows>,
}

impl CsvTraces {
    /// Opens `steps.csv`, `haps.csv`, `episodes.csv` and `decisions.csv` in `dir`,
    /// replacing old ones.
    pub fn create(dir: &Path) -> anyhow::Result<CsvTraces> {
        Self::open(dir, false)
    }

    /// Opens the four traces, appending to existing ones when `append` (resumed training).
    pub fn open(dir: &Path, append: bool) -> anyhow::Result<CsvTraces> {
        Ok(CsvTraces {
            steps: open(dir, "steps.csv", append)?,
            haps: open(dir, "haps.csv", append)?,
            episodes: open(dir, "episodes.csv", append)?,
            decisions: open(dir, "decisions.csv", append)?,
        })
    }
}

impl TraceSink for CsvTraces {
    fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
        self.steps.serialize(row).context("cannot write steps.csv")
    }

    fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()> {
        self.haps.serialize(row).context("cannot write haps.csv")
    }

    fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        self.decisions
            .serialize((DecisionAt { episode, step }, record))
            .context("cannot write decisions.csv")
    }

    fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
        self.episodes
            .serialize(row)
            .context("cannot write episodes.csv")?;
        self.episodes.flush().context("cannot write episodes.csv")
    }

    fn end_step(&mut self) -> anyhow::Result<()> {
        self.steps.flush().context("cannot write steps.csv")?;
        self.haps.flush().context("cannot write haps.csv")?;
        self.decisions.flush().context("cannot write decisions.csv")
    }
}

fn open(dir: &Path, name: &str, append: bool) -> anyhow::Result<csv::Writer<WholeRows>> {
    let path = dir.join(name);
    let (file, header) = open_for_rows(&path, append)?;
    Ok(csv::WriterBuilder::new()
        .has_headers(header)
        .from_writer(WholeRows::new(file)))
}

/// A trace file that receives its bytes only on `flush`, in one write. The csv writer
/// empties its own 8 KiB buffer whenever it fills, which at 40 UAVs is mid-step and
/// mid-row: a kill before the step's flush then left half a row on disk.
struct WholeRows {
    file: File,
    pending: Vec<u8>,
}

impl WholeRows {
    fn new(file: File) -> WholeRows {
        WholeRows {
            file,
            pending: Vec::new(),
        }
    }
}

impl Write for WholeRows {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.pending.extend_from_slice(bytes);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.write_all(&self.pending)?;
        self.pending.clear();
        self.file.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_larger_than_the_csv_buffer_reaches_the_file_only_whole() {
        let dir = tempfile::tempdir().unwrap();
        let mut writer = open(dir.path(), "rows.csv", false).unwrap();
        let row = ["x".repeat(300), "y".repeat(300)];
        for _ in 0..100 {
            writer.write_record(&row).unwrap(); // 60 kB, several csv buffers
        }
        let path = dir.path().join("rows.csv");
        assert_eq!(
            std::fs::metadata(&path).unwrap().len(),
            0,
            "rows before the flush"
        );
        writer.flush().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 100);
        assert!(text.ends_with('\n'));
    }
}
