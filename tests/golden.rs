//! Golden traces: fixed commands whose traces must not change by a single byte (wall-time
//! columns aside) when the code is reshaped. The files under `tests/golden/` were recorded
//! with the code before the step-pipeline refactor; a difference here is a change of
//! behaviour, not of style.
//!
//! To record them again after a deliberate change of behaviour, run
//! `SKYLANE_BLESS_GOLDEN=1 cargo test --test golden` and say why in the commit message.
//! The radio engine picks AVX-512, AVX2 or portable kernels at run time, so the files hold
//! for the kind of machine they were recorded on (CI runs on that kind).

mod common;

use std::path::{Path, PathBuf};

use common::*;

/// Columns that measure the machine, not the simulation.
const WALL_TIME_COLUMNS: [&str; 2] = ["reset_s", "wall_s"];

/// The traces compared for every case.
const TRACES: [&str; 3] = ["steps.csv", "episodes.csv", "haps.csv"];

/// Seeds and episode counts: two episodes at 5 UAVs (so a reset is covered), one at 40.
const SIZES: [(usize, &str, &str); 2] = [(5, "11", "2"), (40, "23", "1")];

fn golden_dir(case: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(case)
}

/// A CSV file as text with the wall-time columns removed; every other field is kept
/// exactly as written, so the comparison stays byte-for-byte.
fn without_wall_time(path: &Path) -> String {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .unwrap_or_else(|err| panic!("cannot read {}: {err}", path.display()));
    let mut records = reader.records().map(|r| r.expect("complete CSV row"));
    let header = records.next().expect("a header row");
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !WALL_TIME_COLUMNS.contains(&&header[i]))
        .collect();
    let mut writer = csv::Writer::from_writer(Vec::new());
    for record in std::iter::once(header).chain(records) {
        writer
            .write_record(keep.iter().map(|&i| &record[i]))
            .unwrap();
    }
    String::from_utf8(writer.into_inner().unwrap()).unwrap()
}

/// Compares (or, when blessing, records) the named traces of `out` against `case`.
fn check_against_golden(case: &str, out: &Path, traces: &[&str]) {
    let dir = golden_dir(case);
    let bless = std::env::var_os("SKYLANE_BLESS_GOLDEN").is_some();
    for name in traces {
        let actual = without_wall_time(&out.join(name));
        let golden = dir.join(name);
        if bless {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&golden, &actual).unwrap();
            continue;
        }
        let expected = std::fs::read_to_string(&golden).unwrap_or_else(|err| {
            panic!(
                "missing golden trace {} ({err}); record it with SKYLANE_BLESS_GOLDEN=1",
                golden.display()
            )
        });
        if let Some((line, (want, got))) = expected
            .lines()
            .zip(actual.lines())
            .enumerate()
            .find(|(_, (want, got))| want != got)
        {
            panic!(
                "{case}/{name} differs from the golden trace at line {}:\n  golden: {want}\n  now:    {got}",
                line + 1
            );
        }
        assert_eq!(
            expected.lines().count(),
            actual.lines().count(),
            "{case}/{name}: row count differs from the golden trace"
        );
        assert_eq!(
            expected, actual,
            "{case}/{name} differs from the golden trace"
        );
    }
}

fn demand(uavs: usize) -> String {
    scenario_dir()
        .join(format!("uavs-{uavs}.rou.xml"))
        .display()
        .to_string()
}

/// Runs `policy` at both sizes and checks its traces.
fn run_case(policy: &str, extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    for (uavs, seed, episodes) in SIZES {
        let out = dir.path().join(format!("u{uavs}"));
        let demand = demand(uavs);
        let mut args = vec![
            "run",
            "--policy",
            policy,
            "--demand",
            &demand,
            "--seed",
            seed,
            "--episodes",
            episodes,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        ok(&skylane(&args));
        check_against_golden(&format!("{policy}-u{uavs}"), &out, &TRACES);
    }
}

#[test]
fn sumo_traces_match_golden() {
    run_case("sumo", &[]);
}

#[test]
fn random_traces_match_golden() {
    run_case("random", &[]);
}

#[test]
fn rule_traces_match_golden() {
    run_case("rule", &[]);
}

#[test]
fn rule_meta_traces_match_golden() {
    run_case("rule-meta", &[]);
}

/// A short DDQN training run (its learning curve is golden too), then the trained policy.
#[test]
fn trained_ddqn_traces_match_golden() {
    let dir = tempfile::tempdir().unwrap();
    let train = dir.path().join("train");
    ok(&skylane(&[
        "train",
        "--policy",
        "ddqn",
        "--episodes",
        "20",
        "--seed",
        "1",
        "--checkpoint-every",
        "10",
        "--out",
        train.to_str().unwrap(),
    ]));
    check_against_golden(
        "ddqn-train",
        &train,
        &["train.csv", "steps.csv", "episodes.csv", "haps.csv"],
    );
    let checkpoint = train.join("checkpoint");
    run_case("ddqn", &["--checkpoint", checkpoint.to_str().unwrap()]);
}
