//! Helpers shared by the end-to-end tests: each test runs the real `skylane` binary
//! (so every SUMO lives in its own process) on the bundled scenario.

#![allow(dead_code)]

pub mod scripted_llm;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The bundled scenario directory.
pub fn scenario_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo-scenarios/aerial-highway")
}

/// A demand file at fixed departures (`tests/fixtures/parade/uavs-N.rou.xml`, N = 5, 10,
/// 40): what every seed flew before demand was drawn per episode.
pub fn parade_demand(uavs: usize) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/fixtures/parade/uavs-{uavs}.rou.xml"))
}

/// `skylane` with the given arguments, run from the repository root.
pub fn skylane(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skylane"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("skylane binary runs")
}

/// The project venv's Python; fails, saying how to make it, when there is none.
pub fn venv_python() -> PathBuf {
    let python = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    assert!(
        python.is_file(),
        "no project venv at {}; run scripts/setup.sh",
        python.display()
    );
    python
}

/// Asserts success and returns stdout.
pub fn ok(output: &Output) -> String {
    assert!(
        output.status.success(),
        "skylane failed: {}\n{}",
        String::from_utf8_lossy(&output.stderr),
        String::from_utf8_lossy(&output.stdout)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// Asserts a clean user error: non-zero exit, one `error:` line on stderr, no panic.
pub fn user_error(output: &Output) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(
        !output.status.success(),
        "expected failure, got success: {stderr}"
    );
    assert!(
        !stderr.contains("panicked"),
        "panic instead of an error: {stderr}"
    );
    assert!(
        !stderr.to_lowercase().contains("backtrace"),
        "backtrace shown: {stderr}"
    );
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected exactly one line, got: {stderr}");
    assert!(
        lines[0].starts_with("error: "),
        "not an error line: {stderr}"
    );
    lines[0].to_string()
}

/// Copies the bundled scenario into `dir` and rewrites keys in its scenario.toml.
pub fn scenario_copy(dir: &Path, replacements: &[(&str, &str)]) -> PathBuf {
    let target = dir.join("scenario");
    std::fs::create_dir_all(&target).unwrap();
    for entry in std::fs::read_dir(scenario_dir()).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), target.join(entry.file_name())).unwrap();
    }
    let toml_path = target.join("scenario.toml");
    let mut text = std::fs::read_to_string(&toml_path).unwrap();
    for (from, to) in replacements {
        assert!(text.contains(from), "scenario.toml has no '{from}'");
        text = text.replace(from, to);
    }
    std::fs::write(&toml_path, text).unwrap();
    target
}

/// Reads a CSV file into its header and records; panics on a ragged or partial row.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<csv::StringRecord>) {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let header = reader.headers().unwrap().iter().map(String::from).collect();
    let rows = reader
        .records()
        .map(|r| r.expect("complete CSV row"))
        .collect();
    (header, rows)
}

/// Column index by name.
pub fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column '{name}' in {header:?}"))
}
