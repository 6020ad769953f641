//! Trace files: where a run's rows ([`crate::sim::rows`]) go. Each format is one
//! [`crate::sim::TraceSink`] in its own file (`csv.rs`, `parquet.rs`, chosen by
//! [`open_traces`]); the helpers below prepare the directory and open files for rows, so
//! a killed run leaves only whole steps (CSV) or whole episodes (Parquet). `table.rs`
//! reads a trace back in either format.

mod columns;
mod csv;
mod llm_log;
mod parquet;
mod table;
mod writer;

use std::fs::File;
use std::path::Path;

use anyhow::{Context, bail};
use serde::Serialize;

pub use self::csv::CsvTraces;
pub use self::parquet::{ParquetTraces, ROW_GROUP_ROWS};
pub use llm_log::{LlmLog, WithLlmLog};
pub use table::{Table, read_table, trace_file};
pub use writer::{BackgroundWriter, QUEUED_STEPS};

use crate::scenario::TraceFormat;
use crate::sim::TraceSink;

/// The traces every run writes, by name; each is `NAME.csv` or `NAME.parquet`.
pub const TRACES: [&str; 4] = ["steps", "haps", "episodes", "decisions"];

/// Where an LLM decision was made; a `decisions` row is this followed by the
/// [`agents::DecisionRecord`] fields.
#[derive(Debug, Serialize)]
struct DecisionAt {
    /// Episode index.
    episode: u64,
    /// Decision step.
    step: u32,
}

/// Opens the traces of `dir` in `format` (with `llm.jsonl` when `llm_log`), written on a
/// thread of their own ([`BackgroundWriter`]). A fresh run removes the other format's
/// traces, so a directory never holds two runs' rows; a resumed one (`append`) must
/// continue in the format it began in.
pub fn open_traces(
    dir: &Path,
    format: TraceFormat,
    append: bool,
    llm_log: bool,
) -> anyhow::Result<Box<dyn TraceSink>> {
    let other = match format {
        TraceFormat::Csv => TraceFormat::Parquet,
        TraceFormat::Parquet => TraceFormat::Csv,
    };
    for name in TRACES {
        let stale = dir.join(format!("{name}.{other}"));
        if append && name == "episodes" && has_rows(&stale) {
            bail!(
                "'{}' holds {other} traces; resume with --trace-format {other}",
                dir.display()
            );
        }
        if !append {
            parquet::remove_trace(&stale)?;
        }
    }
    let rows: Box<dyn TraceSink + Send> = match format {
        TraceFormat::Csv => Box::new(CsvTraces::open(dir, append)?),
        TraceFormat::Parquet => Box::new(ParquetTraces::open(dir, append)?),
    };
    let rows = match llm_log {
        true => Box::new(WithLlmLog::new(rows, LlmLog::open(dir, append)?)),
        false => rows,
    };
    Ok(Box::new(BackgroundWriter::spawn(rows)?))
}

/// Whether a trace file or part directory holds anything.
fn has_rows(path: &Path) -> bool {
    match std::fs::metadata(path) {
        Ok(meta) if meta.is_dir() => std::fs::read_dir(path).is_ok_and(|mut d| d.next().is_some()),
        Ok(meta) => meta.len() > 0,
        Err(_) => false,
    }
}

/// Creates `dir` if needed and checks that it can be written, with a one-line error.
pub fn prepare_out_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory '{}'", dir.display()))?;
    let probe = dir.join(".skylane-write-test");
    std::fs::write(&probe, b"")
        .with_context(|| format!("output directory '{}' is not writable", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// Opens a CSV file for rows; with `append`, rows go after the existing ones and the
/// header is written only if the file is new or empty.
pub fn open_csv(path: &Path, append: bool) -> anyhow::Result<::csv::Writer<File>> {
    let (file, header) = open_for_rows(path, append)?;
    Ok(::csv::WriterBuilder::new()
        .has_headers(header)
        .from_writer(file))
}

/// Opens a trace file; returns it and whether it needs a header (it has no rows yet).
fn open_for_rows(path: &Path, append: bool) -> anyhow::Result<(File, bool)> {
    let has_rows = append
        && std::fs::metadata(path)
            .map(|m| m.len() > 0)
            .unwrap_or(false);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .append(append)
        .truncate(!append)
        .open(path)
        .with_context(|| format!("cannot create '{}'", path.display()))?;
    Ok((file, !has_rows))
}
