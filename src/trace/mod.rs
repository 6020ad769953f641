//! Trace files: where a run's rows ([`crate::sim::rows`]) go. Each format is one
//! [`crate::sim::TraceSink`] in its own file (`csv.rs` today); the helpers below prepare
//! the directory and open files for rows, so a killed run leaves only whole steps.

mod csv;
mod llm_log;

use std::fs::File;
use std::path::Path;

use anyhow::Context;

pub use self::csv::CsvTraces;
pub use llm_log::LlmLog;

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
