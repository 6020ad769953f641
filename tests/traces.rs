//! Parquet traces against real SUMO, read with pyarrow in the project venv
//! (`tests/traces/check.py`): a run's CSV and Parquet traces hold the same rows and
//! values, a SIGKILL mid-run leaves Parquet holding only whole episodes, `eval`, `plot`
//! and `summary` read a Parquet run as they read a CSV one, and training resumes in
//! Parquet.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{ok, read_csv, scripted_llm::ScriptedLlm, skylane, user_error, venv_python};

/// Runs `tests/traces/check.py` with pyarrow; fails, saying why, when pyarrow is missing.
fn check(args: &[&Path]) -> String {
    let python = venv_python();
    let import = Command::new(&python)
        .args(["-c", "import pyarrow.dataset"])
        .output()
        .expect("the venv's python runs");
    assert!(
        import.status.success(),
        "pyarrow is not installed in .venv (scripts/requirements.txt pins it; run scripts/setup.sh): {}",
        String::from_utf8_lossy(&import.stderr)
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/traces/check.py");
    let output = Command::new(&python)
        .arg(script)
        .args(args)
        .output()
        .expect("check.py runs");
    let report = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(output.status.success(), "check.py failed:\n{report}");
    report
}

#[test]
fn csv_and_parquet_traces_of_one_run_hold_the_same_rows_and_values() {
    // llm-llm against the scripted peer, so decisions.* has rows (with empty token counts
    // and reasons) besides the steps, the HAPS and the episodes.
    let peer = ScriptedLlm::start();
    let dir = tempfile::tempdir().unwrap();
    let csv_out = dir.path().join("csv");
    let parquet_out = dir.path().join("parquet");
    for (format, out) in [("csv", &csv_out), ("parquet", &parquet_out)] {
        ok(&skylane(&[
            "run",
            "--policy",
            "llm-llm",
            "--llm-base-url",
            &peer.url,
            "--uavs",
            "5",
            "--seed",
            "11",
            "--episodes",
            "2",
            "--trace-format",
            format,
            "--out",
            out.to_str().unwrap(),
        ]));
    }
    assert!(!parquet_out.join("steps.csv").exists());
    let report = check(&[Path::new("same"), &csv_out, &parquet_out]);
    for name in ["steps", "haps", "episodes", "decisions"] {
        let rows = equal_rows(&report, name);
        assert!(rows > 0, "{name}: no rows compared equal in\n{report}");
    }
    assert!(report.contains("episodes: 2 rows"), "{report}");
    assert!(report.contains("read_trace: the same rows"), "{report}");
    println!("{report}");
}

/// The row count of check.py's `NAME: N rows x M columns equal` line, 0 without one.
fn equal_rows(report: &str, name: &str) -> usize {
    report
        .lines()
        .filter_map(|line| line.strip_prefix(&format!("{name}: ")))
        .filter(|rest| rest.contains(" columns equal"))
        .find_map(|rest| rest.split(' ').next()?.parse().ok())
        .unwrap_or(0)
}

#[test]
fn a_killed_parquet_run_leaves_only_whole_episodes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_skylane"))
        .args([
            "run",
            "--policy",
            "rule",
            "--uavs",
            "10",
            "--episodes",
            "500",
        ])
        .args(["--trace-format", "parquet", "--out", out.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("skylane starts");
    // Finished parts only, not the hidden one of an episode in flight.
    let parts = |name: &str| {
        std::fs::read_dir(out.join(format!("{name}.parquet")))
            .map(|d| {
                d.flatten()
                    .filter(|e| e.file_name().to_string_lossy().starts_with("part-"))
                    .count()
            })
            .unwrap_or(0)
    };
    let started = Instant::now();
    while parts("episodes") < 2 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        assert!(
            started.elapsed() < Duration::from_secs(600),
            "no two episodes in 600 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let done = parts("episodes");
    assert!((2..500).contains(&done), "{done} episodes");
    let report = check(&[Path::new("whole"), &out]);
    assert!(
        report.contains(&format!("whole: {done} episodes")),
        "{report}"
    );
    println!("{report}");
    // The Rust reader skips the hidden part as pyarrow does.
    let summary = dir.path().join("summary.csv");
    let episodes = out.join("episodes.parquet");
    ok(&skylane(&[
        "summary",
        episodes.to_str().unwrap(),
        "--by",
        "policy",
        "--out",
        summary.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&summary);
    assert_eq!(
        rows[0][header.iter().position(|h| h == "n").unwrap()],
        *done.to_string()
    );
}

#[test]
fn eval_aggregates_parquet_cells_as_it_does_csv_ones() {
    let dir = tempfile::tempdir().unwrap();
    let mut tables = Vec::new();
    for format in ["csv", "parquet"] {
        let out = dir.path().join(format);
        ok(&skylane(&[
            "eval",
            "--policies",
            "rule",
            "--uavs",
            "5",
            "--stations",
            "5",
            "--episodes",
            "2",
            "--seeds",
            "1",
            "--trace-format",
            format,
            "--out",
            out.to_str().unwrap(),
        ]));
        let cell = out.join("cells/rule-u5-s5-seed0");
        assert!(cell.join(format!("episodes.{format}")).exists());
        let (header, rows) = read_csv(&out.join("eval.csv"));
        let kept: Vec<usize> = (0..header.len())
            .filter(|&i| !["reset_s", "wall_s"].contains(&header[i].as_str()))
            .collect();
        let rows: Vec<Vec<String>> = rows
            .iter()
            .map(|r| kept.iter().map(|&i| r[i].to_string()).collect())
            .collect();
        tables.push((header, rows));
    }
    assert_eq!(
        tables[0], tables[1],
        "eval.csv from CSV and from Parquet cells"
    );
    assert_eq!(tables[0].1.len(), 2);
    // plot reads eval.csv, which a Parquet grid writes as a CSV one does.
    let stdout = ok(&skylane(&[
        "plot",
        dir.path().join("parquet").to_str().unwrap(),
    ]));
    assert!(stdout.contains("uavs_total_reward.png"), "{stdout}");
}

#[test]
fn a_parquet_training_run_resumes_in_parquet_and_refuses_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("train");
    let train = |episodes: &str, resume: bool, format: Option<&str>| {
        let mut args = vec!["train", "--policy", "ddqn", "--episodes", episodes];
        args.extend(["--checkpoint-every", "1", "--out", out.to_str().unwrap()]);
        if resume {
            args.push("--resume");
        }
        if let Some(format) = format {
            args.extend(["--trace-format", format]);
        }
        skylane(&args)
    };
    ok(&train("2", false, Some("parquet")));
    let run_json = std::fs::read_to_string(out.join("run.json")).unwrap();
    // Resuming in the scenario's default format would split the run over two formats.
    let line = user_error(&train("3", true, None));
    assert!(
        line.contains("resume with --trace-format parquet"),
        "{line}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("run.json")).unwrap(),
        run_json
    );
    assert!(!out.join("episodes.csv").exists());
    ok(&train("3", true, Some("parquet")));
    let summary = dir.path().join("summary.csv");
    ok(&skylane(&[
        "summary",
        out.join("episodes.parquet").to_str().unwrap(),
        "--by",
        "policy",
        "--out",
        summary.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&summary);
    assert_eq!(rows[0][header.iter().position(|h| h == "n").unwrap()], *"3");
    let (_, curve) = read_csv(&out.join("train.csv"));
    assert_eq!(curve.len(), 3);
    let parts = std::fs::read_dir(out.join("episodes.parquet"))
        .unwrap()
        .count();
    assert_eq!(
        parts, 3,
        "one part per episode, the resumed one numbered on"
    );
}

#[test]
fn a_bad_trace_format_is_refused_in_one_line_naming_the_formats() {
    for command in ["run", "train", "eval"] {
        let mut args = vec![command, "--trace-format", "xml"];
        if command == "train" {
            args.extend(["--policy", "ddqn"]);
        }
        let line = user_error(&skylane(&args));
        assert!(
            line.contains("'xml' is not a trace format (one of: csv, parquet)"),
            "{command}: {line}"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let scenario = common::scenario_copy(
        dir.path(),
        &[("[episode]", "[trace]\nformat = \"xml\"\n\n[episode]")],
    );
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(
        line.contains("`csv`") && line.contains("`parquet`"),
        "{line}"
    );
}
