//! `--policy python:module:Class`: a user's Python class run by the CLI in the embedded
//! interpreter, through `run` and `eval`, and its exceptions as one-line errors.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::*;

/// A policy that always flies FASTER with t1 (action 9), and counts its feedback calls.
const STEADY: &str = r#"
class Steady:
    encoder = "rl"

    def __init__(self):
        self.feedbacks = 0

    def act(self, observation):
        for vector in observation.values():
            assert vector.dtype.name == "float32" and vector.ndim == 1
        return {uav: 9 for uav in observation}

    def feedback(self, rewards, collided, done):
        self.feedbacks += 1
"#;

/// A policy whose third decision divides by zero.
const FAULTY: &str = r#"
class Faulty:
    def __init__(self):
        self.calls = 0

    def act(self, observation):
        self.calls += 1
        if self.calls == 3:
            return {uav: 1 // 0 for uav in observation}
        return {uav: 4 for uav in observation}
"#;

/// `skylane` run from `dir`, where the policy modules are.
fn skylane_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skylane"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("skylane binary runs")
}

#[test]
fn a_python_policy_runs_through_eval_like_a_builtin() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("steady_policy.py"), STEADY).unwrap();
    let scenario = scenario_dir();
    let out = dir.path().join("grid");
    let args = [
        "eval",
        "--scenario",
        scenario.to_str().unwrap(),
        "--policies",
        "python:steady_policy:Steady,rule",
        "--uavs",
        "5",
        "--stations",
        "10",
        "--episodes",
        "2",
        "--seeds",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    ok(&skylane_in(dir.path(), &args));
    let (header, rows) = read_csv(&out.join("eval.csv"));
    let policy = column(&header, "policy");
    let python: Vec<_> = rows
        .iter()
        .filter(|row| &row[policy] == "python:steady_policy:Steady")
        .collect();
    assert_eq!(python.len(), 2, "one eval.csv row per episode");
    let (steps_header, steps) = read_csv(
        &out.join("cells/python_steady_policy_Steady-u5-s10-seed0")
            .join("steps.csv"),
    );
    let (action, telecom) = (
        column(&steps_header, "action"),
        column(&steps_header, "telecom"),
    );
    assert!(!steps.is_empty());
    assert!(
        steps
            .iter()
            .all(|row| (&row[action], &row[telecom]) == ("FASTER", "t1")),
        "every decision is the class's action 9 = FASTER/t1"
    );
    let (_, summary) = read_csv(&out.join("summary.csv"));
    assert_eq!(summary.len(), 2, "one summary row per policy");
}

#[test]
fn an_exception_in_the_policy_is_one_line_and_the_traces_stay_whole() {
    let dir = tempfile::tempdir().unwrap();
    let module = dir.path().join("faulty_policy.py");
    std::fs::write(&module, FAULTY).unwrap();
    let out = dir.path().join("out");
    let scenario = scenario_dir();
    let line = user_error(&skylane_in(
        dir.path(),
        &[
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--policy",
            "python:faulty_policy:Faulty",
            "--out",
            out.to_str().unwrap(),
        ],
    ));
    assert!(line.contains("ZeroDivisionError"), "{line}");
    assert!(line.contains("by zero"), "{line}");
    let at = format!("{}:9", module.display());
    assert!(line.contains(&at), "the user's file:line ({at}) in: {line}");
    // Two whole steps of 5 UAVs were written before the third decision raised.
    let (_, steps) = read_csv(&out.join("steps.csv"));
    assert_eq!(steps.len(), 2 * 5, "whole steps only");
}

#[test]
fn bad_python_policy_names_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_dir();
    let run = |policy: &str| {
        user_error(&skylane_in(
            dir.path(),
            &[
                "run",
                "--scenario",
                scenario.to_str().unwrap(),
                "--policy",
                policy,
                "--out",
                dir.path().join("out").to_str().unwrap(),
            ],
        ))
    };
    assert!(run("python:no_such_module:Agent").contains("ModuleNotFoundError"));
    assert!(run("python:only-a-module").contains("python:package.module:Class"));
}
