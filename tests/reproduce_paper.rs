//! The paper-reproduction driver (`python -m skylane_research.reproduce`, behind
//! `scripts/reproduce-paper.sh`) at a tiny scale:
//! killed in the middle of its training stage and rerun, it ends with the same files,
//! byte for byte, as a run that was never interrupted.

mod common;

use std::collections::BTreeMap;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use common::venv_python;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The venv's python with this checkout's `research/` first on its path, so that it
/// imports this checkout's `skylane_research` even where a shared .venv links another's.
fn research_python() -> Command {
    let mut command = Command::new(venv_python());
    command.env("PYTHONPATH", root().join("research"));
    command
}

/// The driver, `python -m skylane_research.reproduce`, run from the checkout.
fn driver_command() -> Command {
    let mut command = research_python();
    command
        .args(["-m", "skylane_research.reproduce"])
        .current_dir(root());
    command
}

/// The driver at a scale that runs in seconds: one density, one seed, rule and ddqn,
/// evaluated at the trained station count (10, where Fig. 3 and the claims are judged)
/// and at one it never trained on.
fn driver(out: &Path, work: &Path) -> Command {
    let mut command = driver_command();
    command
        .args(["--uavs", "5", "--stations", "5,10", "--seeds", "1"])
        .args(["--methods", "rule,ddqn", "--shields", "none,ttc"])
        .args([
            "--max-episodes",
            "30",
            "--min-episodes",
            "20",
            "--check-every",
            "10",
        ])
        .args(["--eval-episodes", "2", "--calibration-episodes", "3"])
        .args(["--stages", "calibrate,train,eval,report"])
        .arg("--out")
        .arg(out)
        .arg("--work")
        .arg(work)
        .env("SKYLANE_BIN", env!("CARGO_BIN_EXE_skylane"));
    command
}

fn finish(command: &mut Command) {
    let output = command.output().expect("the driver runs");
    assert!(
        output.status.success(),
        "the driver failed:\n{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Every file under `dir`, by path relative to it.
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut found = BTreeMap::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(next) = pending.pop() {
        for entry in std::fs::read_dir(&next).expect("readable") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                pending.push(path);
            } else {
                // Wall times (timings.json) and the calibration's measured costs may differ:
                // those two are compared by presence only.
                let measured = ["timings.json", "calibration.json"]
                    .iter()
                    .any(|name| path.file_name() == Some(name.as_ref()));
                let bytes = if measured {
                    Vec::new()
                } else {
                    std::fs::read(&path).expect("readable")
                };
                found.insert(path.strip_prefix(dir).expect("inside").to_path_buf(), bytes);
            }
        }
    }
    found
}

/// Kills the driver and its children once the training stage has saved a checkpoint.
fn kill_mid_training(mut child: Child, work: &Path) {
    let manifest = work.join("train/u5/seed0/ddqn/checkpoint/rl-manifest.json");
    let deadline = Instant::now() + Duration::from_secs(300);
    while !manifest.is_file() {
        assert!(
            child.try_wait().expect("waitable").is_none(),
            "the driver ended before its first checkpoint"
        );
        assert!(Instant::now() < deadline, "no checkpoint within 300 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    // The whole process group: the driver and the `skylane train` it is waiting on.
    let group = child.id() as i32;
    Command::new("kill")
        .args(["-KILL", "--", &format!("-{group}")])
        .status()
        .expect("kill runs");
    child.wait().expect("waitable");
}

#[test]
fn reproduce_paper_resumes_to_the_same_files_after_a_kill() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (out_a, work_a) = (tmp.path().join("a/out"), tmp.path().join("a/work"));
    let (out_b, work_b) = (tmp.path().join("b/out"), tmp.path().join("b/work"));
    finish(&mut driver(&out_a, &work_a));

    let child = driver(&out_b, &work_b)
        .process_group(0)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("the driver starts");
    kill_mid_training(child, &work_b);
    assert!(
        !out_b.join("README.md").exists(),
        "the kill came after the report"
    );
    finish(&mut driver(&out_b, &work_b));
    // The train stage records its time after every chunk, not once at its end, so a kill
    // loses at most one chunk's time: the rerun alone laps once per chunk and once more.
    let laps = std::fs::read_to_string(work_b.join("timings.jsonl")).expect("timings.jsonl");
    let train_laps = laps
        .lines()
        .filter(|l| l.contains(r#""stage": "train""#))
        .count();
    assert!(
        train_laps >= 2,
        "train's time is recorded only at its end:\n{laps}"
    );

    let (a, b) = (files(&out_a), files(&out_b));
    assert!(a.contains_key(Path::new("README.md")) && a.contains_key(Path::new("eval.csv")));
    assert!(a.keys().any(|p| p.ends_with("learning_total.png")));
    assert_report_files(&out_a);
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the resumed run wrote other files"
    );
    for (path, bytes) in &a {
        assert!(
            &b[path] == bytes,
            "{} differs after the kill and rerun",
            path.display()
        );
    }
}

/// What the report writes beside the curves: both summaries as `skylane summary` writes
/// them, Fig. 3 at the trained station count from the evaluation and from the last
/// training episodes, every station count, and a README whose claims carry verdicts.
fn assert_report_files(out: &Path) {
    for (name, by) in [
        ("summary.csv", "policy,trained_shield,shield,uavs,n,"),
        (
            "summary-stations.csv",
            "policy,trained_shield,shield,uavs,stations,n,",
        ),
    ] {
        let (header, rows) = common::read_csv(&out.join(name));
        assert!(header.join(",").starts_with(by), "{name}: {header:?}");
        for metric in ["total_reward", "collision_episode", "uav_steps"] {
            for suffix in ["_mean", "_ci95"] {
                let column = format!("{metric}{suffix}");
                assert!(header.contains(&column), "{name} has no {column}");
            }
        }
        assert!(!rows.is_empty(), "{name} is empty");
    }
    for figure in [
        "fig3/uavs_collision_episode.png",
        "fig3-shield/uavs_total_reward.png",
        "fig3-training/uavs_total_reward.png",
        "fig3-stations/stations_total_reward.png",
    ] {
        assert!(out.join(figure).is_file(), "no {figure}");
    }
    let readme = std::fs::read_to_string(out.join("README.md")).expect("README");
    assert!(
        readme.contains("| claim | paper | ours (95% CI) | verdict |"),
        "{readme}"
    );
    assert!(
        readme.contains("| 10 stations (trained) |"),
        "no transfer table: {readme}"
    );
}

/// `skylane summary` and the Python side's `mean_ci` give one data set one interval: the
/// same mean and exact Student-t half-width, from 2 values (t at 1 degree of freedom) to
/// 201 (where the old Python table used the normal 1.96).
#[test]
fn skylane_summary_and_the_python_mean_ci_agree() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let input = tmp.path().join("in.csv");
    let mut text = String::from("n,value\n");
    for n in [2_usize, 3, 31, 61, 201] {
        for i in 0..n {
            // Spread without a pattern the two sides could both get wrong alike.
            text.push_str(&format!("{n},{}\n", ((i * 7919) % 113) as f64 / 7.0));
        }
    }
    std::fs::write(&input, &text).expect("writable");
    let output = tmp.path().join("out.csv");
    let summary = Command::new(env!("CARGO_BIN_EXE_skylane"))
        .arg("summary")
        .arg(&input)
        .args(["--by", "n", "--metrics", "value", "--out"])
        .arg(&output)
        .output()
        .expect("skylane runs");
    assert!(summary.status.success(), "{summary:?}");
    let script = "import csv, sys; from skylane_research.ci import mean_ci\n\
                  rows = list(csv.DictReader(open(sys.argv[1])))\n\
                  for n in sorted({int(r['n']) for r in rows}):\n    \
                  print(n, *mean_ci([float(r['value']) for r in rows if int(r['n']) == n]))";
    let python = research_python()
        .args(["-c", script])
        .arg(&input)
        .output()
        .expect("python runs");
    assert!(python.status.success(), "{python:?}");
    let theirs = String::from_utf8(python.stdout).expect("utf-8");
    let (header, rows) = common::read_csv(&output);
    let (mean, half) = (
        common::column(&header, "value_mean"),
        common::column(&header, "value_ci95"),
    );
    let lines: Vec<&str> = theirs.lines().collect();
    assert_eq!(lines.len(), rows.len(), "{theirs}");
    for (row, line) in rows.iter().zip(lines) {
        let python: Vec<f64> = line
            .split(' ')
            .map(|x| x.parse().expect("a number"))
            .collect();
        assert_eq!(
            row[0].parse::<f64>().unwrap(),
            python[0],
            "groups in another order"
        );
        for (rust, py) in [(&row[mean], python[1]), (&row[half], python[2])] {
            let rust: f64 = rust.parse().expect("a number");
            assert!(
                (rust - py).abs() <= 1e-9 * py.abs().max(1.0),
                "n {}: skylane summary {rust}, python {py}",
                python[0]
            );
        }
    }
}

/// Ctrl-C at a terminal signals the whole foreground group: the driver and its
/// `skylane train`. With one job and two runs, the second is still queued then.
#[test]
fn a_ctrl_c_mid_training_ends_the_stage_without_starting_the_queued_run() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (out, work) = (tmp.path().join("out"), tmp.path().join("work"));
    let (child, runs) = driver_in_training(
        &out,
        &work,
        &["--jobs", "1"],
        "its first checkpoint",
        first_checkpoint_saved,
    );
    Command::new("kill")
        .args(["-INT", "--", &format!("-{}", child.id())])
        .status()
        .expect("kill runs");
    let output = child.wait_with_output().expect("waitable");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(
        stderr.contains("interrupted; rerun the same command to resume"),
        "{stderr}"
    );
    let started = std::fs::read_dir(&runs).expect("readable").count();
    assert_eq!(
        started, 1,
        "the queued run started after the Ctrl-C:\n{stderr}"
    );
}

/// A SIGINT to the driver alone (`kill -INT PID`, not the group a terminal signals)
/// reaches only Python: the driver must stop its running `skylane train` itself, not wait
/// out the chunk, here the run's whole 5,000 episodes.
#[test]
fn a_ctrl_c_to_the_driver_alone_stops_the_running_chunk_at_once() {
    signal_to_the_driver_alone_stops_the_running_chunk_at_once("-INT");
}

/// SIGTERM, what `kill` and job managers send, ends the driver as Ctrl-C does; by
/// default it would end Python alone and leave its `skylane train` running.
#[test]
fn a_sigterm_to_the_driver_stops_the_running_chunk_at_once() {
    signal_to_the_driver_alone_stops_the_running_chunk_at_once("-TERM");
}

fn signal_to_the_driver_alone_stops_the_running_chunk_at_once(signal: &str) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (out, work) = (tmp.path().join("out"), tmp.path().join("work"));
    let flags = [
        "--jobs",
        "1",
        "--stages",
        "train",
        "--check-every",
        "5000",
        "--min-episodes",
        "5000",
        "--max-episodes",
        "5000",
    ];
    let (mut child, runs) =
        driver_in_training(&out, &work, &flags, "its first training episodes", |runs| {
            training_rows(runs) >= 5
        });
    Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .expect("kill runs");
    let group = format!("-{}", child.id());
    let deadline = Instant::now() + Duration::from_secs(60);
    while child.try_wait().expect("waitable").is_none() {
        if Instant::now() > deadline {
            Command::new("kill")
                .args(["-KILL", "--", &group])
                .status()
                .ok();
            panic!("the driver was still waiting for its chunk to end 60 s after {signal}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let output = child.wait_with_output().expect("waitable");
    // Whatever of its group outlived the driver is killed before any assertion.
    std::thread::sleep(Duration::from_secs(1));
    let outlived = Command::new("kill")
        .args(["-KILL", "--", &group])
        .output()
        .expect("kill runs")
        .status
        .success();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    let rows = training_rows(&runs);
    assert!(rows < 5000, "the chunk ran to its end ({rows} episodes)");
    assert!(
        !outlived,
        "a process of the driver's group outlived it after {signal}"
    );
}

/// The most training episodes any run under `runs` has written to its train.csv.
fn training_rows(runs: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(runs) else {
        return 0;
    };
    entries
        .flatten()
        .filter_map(|run| std::fs::read_to_string(run.path().join("train.csv")).ok())
        .map(|text| text.lines().count().saturating_sub(1))
        .max()
        .unwrap_or(0)
}

/// Spawns the driver with `flags` in its own process group (so a test can signal the
/// group), and waits until its 5-UAV seed-0 runs reach `ready`, named `what` in a failure.
fn driver_in_training(
    out: &Path,
    work: &Path,
    flags: &[&str],
    what: &str,
    ready: impl Fn(&Path) -> bool,
) -> (std::process::Child, std::path::PathBuf) {
    let mut command = driver(out, work);
    // A terminal's foreground job has SIGINT at its default. A test run from a background
    // shell (`.ci/run &`) inherits it ignored, and an ignored SIGINT stays ignored across
    // exec: Python would then never raise KeyboardInterrupt, nor skylane train stop.
    // SAFETY: signal(2) is async-signal-safe, and nothing else runs between fork and exec.
    unsafe {
        command.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            Ok(())
        });
    }
    let mut child = command
        .args(flags)
        .process_group(0)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the driver starts");
    let runs = work.join("train/u5/seed0");
    let deadline = Instant::now() + Duration::from_secs(300);
    while !ready(&runs) {
        assert!(
            child.try_wait().expect("waitable").is_none(),
            "the driver ended before {what}"
        );
        assert!(Instant::now() < deadline, "no {what} within 300 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    (child, runs)
}

/// Whether any run under `runs` has saved a checkpoint.
fn first_checkpoint_saved(runs: &Path) -> bool {
    std::fs::read_dir(runs).is_ok_and(|entries| {
        entries
            .flatten()
            .any(|run| run.path().join("checkpoint/rl-manifest.json").is_file())
    })
}

#[test]
fn the_slurm_executor_refuses_a_node_local_work_dir_before_any_stage() {
    let tmp = tempfile::tempdir_in("/tmp").expect("a directory under /tmp");
    let started = Instant::now();
    let output = driver(&tmp.path().join("out"), &tmp.path().join("work"))
        .args(["--executor", "slurm"])
        .output()
        .expect("the driver runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "a /tmp work dir was accepted");
    assert!(
        stderr.contains("is under /tmp, which is local to each node"),
        "{stderr}"
    );
    assert!(!stderr.contains("Traceback"), "{stderr}");
    assert!(
        !tmp.path().join("work").exists(),
        "a stage ran before the refusal"
    );
    assert!(started.elapsed() < Duration::from_secs(30));
}

#[test]
fn a_rerun_under_other_settings_is_refused_not_mixed_in() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (out, work) = (tmp.path().join("out"), tmp.path().join("work"));
    finish(driver(&out, &work).args(["--stages", "calibrate,train"]));
    let stderr = refused(
        driver(&out, &work).args(["--stages", "train", "--tolerance", "0.5"]),
        "a looser test reused the runs",
    );
    assert!(stderr.contains("'tolerance': 0.02"), "{stderr}");
    assert!(stderr.contains("stopped under other settings"), "{stderr}");
}

/// Runs the driver to success and returns what it logged (to stdout).
fn logged(command: &mut Command) -> String {
    let output = command.output().expect("the driver runs");
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "the driver failed:\n{stdout}{stderr}"
    );
    stdout
}

/// A copy of `from` at `to`, recursively.
fn copy_tree(from: &Path, to: &Path) {
    for (path, _) in files(from) {
        std::fs::create_dir_all(to.join(&path).parent().unwrap()).unwrap();
        std::fs::copy(from.join(&path), to.join(&path)).unwrap();
    }
}

/// The stage's seconds in OUT/timings.json.
fn timing(out: &Path, stage: &str) -> f64 {
    let text = std::fs::read_to_string(out.join("timings.json")).expect("timings.json");
    serde_json::from_str::<serde_json::Value>(&text).expect("json")[stage]
        .as_f64()
        .expect("a number")
}

#[test]
fn reuse_out_rebuilds_a_lost_work_dir_from_out_and_computes_only_what_out_lacks() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let at = |name: &str| tmp.path().join(name);
    finish(&mut driver(&at("out"), &at("work")));
    for run in ["ddqn-seed0", "ddqn-trained-ttc-seed0"] {
        let manifest = at("out/curves/u5")
            .join(run)
            .join("policy/rl-manifest.json");
        assert!(manifest.is_file(), "OUT keeps no policy of {run}");
    }

    // The work dir is lost: the same command with a new one trains and evaluates nothing
    // and ends with the same files.
    copy_tree(&at("out"), &at("same"));
    let log = logged(driver(&at("same"), &at("fresh")).arg("--reuse-out"));
    assert!(
        log.contains("restored 2 training run(s) (2 with their policy) and 3 eval cell(s)"),
        "{log}"
    );
    assert!(
        !log.contains("trained ddqn") && !log.contains("evaluated "),
        "{log}"
    );
    let (before, after) = (files(&at("out")), files(&at("same")));
    assert_eq!(
        before.keys().collect::<Vec<_>>(),
        after.keys().collect::<Vec<_>>()
    );
    for (path, bytes) in &before {
        assert!(&after[path] == bytes, "{} differs", path.display());
    }
    // The restored results keep the time they took.
    assert!(timing(&at("same"), "train") >= timing(&at("out"), "train"));

    // A new density: only it is trained and evaluated, and OUT's rows of the old stay.
    copy_tree(&at("out"), &at("grown"));
    let log = logged(
        driver(&at("grown"), &at("fresh-grown"))
            .args(["--uavs", "5,10"])
            .arg("--reuse-out"),
    );
    assert!(
        log.contains("trained ddqn u10 seed 0") && !log.contains("u5 seed 0"),
        "{log}"
    );
    let rows_at = |out: &str, uavs: &str| -> Vec<BTreeMap<String, String>> {
        csv_rows(&at(out).join("eval.csv"))
            .into_iter()
            .filter(|r| r["uavs_grid"] == uavs)
            .collect()
    };
    assert_eq!(rows_at("grown", "5"), rows_at("out", "5"));
    assert!(!rows_at("grown", "10").is_empty());
    let curve = "curves/u5/ddqn-seed0/train.csv";
    assert_eq!(
        before[Path::new(curve)],
        files(&at("grown"))[Path::new(curve)]
    );

    // Each refused in one line, not mixed in:
    // - OUT's runs were stopped by another convergence test;
    // - going on past OUT's horizon needs the replay buffer, which OUT does not keep;
    // - skylane eval cannot add episodes to cells it did not write.
    for (work, option, value, says) in [
        (
            "fresh-other",
            "--tolerance",
            "0.5",
            "trained under other settings",
        ),
        (
            "fresh-longer",
            "--max-episodes",
            "40",
            "without converging, short of --max-episodes 40",
        ),
        (
            "fresh-more",
            "--eval-episodes",
            "4",
            "other methods, station counts or episodes",
        ),
    ] {
        let stderr = refused(
            driver(&at("out"), &at(work))
                .args([option, value])
                .arg("--reuse-out"),
            &format!("{option} {value} reused OUT's results"),
        );
        assert!(stderr.contains(says), "{option} {value}: {stderr}");
    }
}

/// Runs the driver, asserts it failed (`why` otherwise) with one line on stderr, and
/// returns that line.
fn refused(command: &mut Command, why: &str) -> String {
    let output = command.output().expect("the driver runs");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!output.status.success(), "{why}");
    assert_eq!(stderr.trim().lines().count(), 1, "not one line: {stderr}");
    stderr
}

#[test]
fn a_killed_run_resumed_under_other_settings_is_refused() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (out, work) = (tmp.path().join("out"), tmp.path().join("work"));
    let child = driver(&out, &work)
        .args(["--stages", "calibrate,train"])
        .process_group(0)
        .spawn()
        .expect("the driver starts");
    kill_mid_training(child, &work);
    let stderr = refused(
        driver(&out, &work).args(["--stages", "train", "--check-every", "5"]),
        "a killed run went on under another test",
    );
    assert!(stderr.contains("started under other settings"), "{stderr}");
    assert!(stderr.contains("'check_every': 10"), "{stderr}");
}

#[test]
fn calibration_measures_only_the_densities_it_has_not_timed() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (out, work) = (tmp.path().join("out"), tmp.path().join("work"));
    finish(driver(&out, &work).args(["--stages", "calibrate"]));
    let first = std::fs::read_to_string(work.join("calibration.json")).expect("calibrated");
    finish(driver(&out, &work).args(["--stages", "calibrate", "--uavs", "5,10"]));
    let both: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.join("calibration.json")).unwrap())
            .expect("json");
    let first: serde_json::Value = serde_json::from_str(&first).expect("json");
    for table in ["train_s_per_step", "eval_s_per_episode"] {
        let (kept, grown) = (&first[table], &both[table]);
        let at = |v: &serde_json::Value, uavs: &str| match table {
            "train_s_per_step" => v["ddqn"][uavs].clone(),
            _ => v[uavs].clone(),
        };
        assert!(
            at(kept, "5").is_f64(),
            "{table} has no time at 5 UAVs: {kept}"
        );
        assert_eq!(
            at(grown, "5"),
            at(kept, "5"),
            "{table} at 5 UAVs was measured again"
        );
        assert!(
            at(grown, "10").is_f64(),
            "{table} has no time at 10 UAVs: {grown}"
        );
    }
}

/// The rows of a CSV file as maps from column to value.
fn csv_rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let (header, rows) = common::read_csv(path);
    rows.iter()
        .map(|r| {
            header
                .iter()
                .cloned()
                .zip(r.iter().map(String::from))
                .collect()
        })
        .collect()
}

/// The LLM stage on the real local llama-server (`SKYLANE_LLM_URL`, set by
/// scripts/test.sh): it prices every cell from a probe of that server, then runs every
/// LLM method, all on the scenario it was given (here one with 2-step episodes).
#[test]
fn the_llm_stage_prices_each_cell_then_runs_every_llm_method_on_the_given_scenario() {
    let url = std::env::var("SKYLANE_LLM_URL").expect(
        "SKYLANE_LLM_URL is not set: this test needs the real local llama-server; run it through \
         scripts/test.sh, or `scripts/llm-server.sh with cargo test --test reproduce_paper`",
    );
    let tmp = tempfile::tempdir().expect("tempdir");
    let scenario = common::scenario_copy(tmp.path(), &[("steps = 30", "steps = 2")]);
    let work = tmp.path().join("work");
    let output = driver(&tmp.path().join("out"), &work)
        .args(["--stages", "llm", "--llm-base-url", &url, "--stations", "5"])
        .args(["--llm-episodes", "1", "--llm-train-episodes", "1"])
        .arg("--scenario")
        .arg(&scenario)
        .output()
        .expect("the driver runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "the LLM stage failed:\n{stdout}{}",
        String::from_utf8_lossy(&output.stderr)
    );

    // One work dir per server and model, so no other server's probe or cell is resumed.
    let dirs: Vec<PathBuf> = std::fs::read_dir(work.join("llm"))
        .expect("the LLM work dir")
        .map(|e| e.expect("entry").path())
        .collect();
    let port = url
        .rsplit(':')
        .next()
        .expect("a port")
        .trim_end_matches("/v1");
    assert!(
        matches!(dirs.as_slice(), [dir] if dir.to_string_lossy().contains(port)),
        "not one work dir named after the server: {dirs:?}"
    );
    let llm = &dirs[0];
    let probe = csv_rows(&llm.join("probe/episodes.csv"));
    assert_eq!(probe[0]["steps"], "2", "the probe ran on another scenario");
    // 1 episode x 2 steps x 5 UAVs, plus the HAPS at step 0, on 1 station count.
    let expected = [
        ("llm-llm", 11),
        ("llm-ddqn", 10),
        ("llm-rulemeta", 10),
        ("rule-llmmeta", 1),
    ];
    for (method, decisions) in expected {
        let cell = format!("  {method:<13} u5 ");
        let count = format!(" {decisions} decisions");
        assert!(
            stdout
                .lines()
                .any(|l| l.contains(&cell) && l.contains(&count)),
            "no cost line of {decisions} decisions for {method}:\n{stdout}"
        );
    }
    assert!(stdout.contains("LLM cells in total at most"), "{stdout}");

    let cells = csv_rows(&llm.join("eval/u5/eval.csv"));
    assert_eq!(cells.len(), expected.len(), "one episode per LLM method");
    for (method, decisions) in expected {
        let cell = cells
            .iter()
            .find(|r| r["policy"] == method)
            .unwrap_or_else(|| panic!("no {method} episode in eval.csv"));
        assert_eq!(cell["steps"], "2", "{method} ran on another scenario");
        assert_eq!(
            cell["llm_decisions"],
            decisions.to_string(),
            "{method}: the estimate counts other decisions than the run asks"
        );
    }
}

/// The driver's arguments in a reproduction README's "Made by `...`" line (split by
/// Python's shlex, as the report joined them with it), without the script's name.
fn made_by(readme: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(readme).expect("readable README");
    let line = text
        .lines()
        .find(|l| l.starts_with("Made by `scripts/reproduce-paper.sh"))
        .unwrap_or_else(|| panic!("{} says no command that made it", readme.display()));
    let command = line.split('`').nth(1).expect("a quoted command");
    // NUL-separated, as an argument may be empty (`--train-shielded ''`).
    let split = "import shlex, sys; sys.stdout.write('\\0'.join(shlex.split(sys.argv[1])[1:]))";
    let output = Command::new(venv_python())
        .args(["-c", split, command])
        .output()
        .expect("python runs");
    assert!(output.status.success(), "shlex could not split {command}");
    String::from_utf8(output.stdout)
        .expect("utf-8")
        .split('\0')
        .map(str::to_owned)
        .collect()
}

/// `--stages readme` (with `extra`) on the arguments that made a README, with its
/// `--out` replaced by `out` where given.
fn readme_stage(args: &[String], out: Option<&Path>, extra: &[&str]) -> std::process::Output {
    let mut command = driver_command();
    command
        .args(args)
        .args(["--stages", "readme"])
        .args(extra)
        .env_remove("SKYLANE_BIN");
    if let Some(out) = out {
        command.arg("--out").arg(out);
    }
    command.output().expect("the driver runs")
}

/// The committed results made by the driver: every `results/*/README.md` it titled.
fn committed_reproductions() -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(root().join("results"))
        .expect("results/")
        .flatten()
        .map(|entry| entry.path().join("README.md"))
        .filter(|readme| {
            std::fs::read_to_string(readme)
                .is_ok_and(|t| t.starts_with("# Reproduction of the seed paper's Figs. 2-3"))
        })
        .collect();
    found.sort();
    found
}

/// What a committed reproduction's NOTES.md says when an older report made it, on the
/// traffic before drawn demand: its summary.csv predates `skylane summary`, so this
/// report cannot rebuild its README. Its rerun drops the note and is then checked in full.
const OLDER_REPORT: &str = "**Made on the old traffic.**";

/// Whether the results beside `readme` are marked as an older report's (see [`OLDER_REPORT`]).
fn made_by_an_older_report(readme: &Path) -> bool {
    std::fs::read_to_string(readme.with_file_name("NOTES.md"))
        .is_ok_and(|notes| notes.contains(OLDER_REPORT))
}

/// Each committed reproduction either is what its files say (`--stages readme --check`
/// passes), or is marked in its NOTES.md as an older report's: then this checks nothing of
/// it but that the check refuses it in one line, as made by an older report, instead of
/// passing or failing on a line of its README.
#[test]
fn every_committed_paper_readme_is_what_its_files_say_or_is_refused_as_an_older_reports() {
    let readmes = committed_reproductions();
    for name in ["paper", "paper-fig2", "paper-horizon"] {
        let expected = root().join("results").join(name).join("README.md");
        assert!(
            readmes.contains(&expected),
            "{} is not checked",
            expected.display()
        );
    }
    for readme in readmes {
        let output = readme_stage(&made_by(&readme), None, &["--check"]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        if made_by_an_older_report(&readme) {
            assert!(!output.status.success(), "{}: {stderr}", readme.display());
            assert_eq!(stderr.trim().lines().count(), 1, "not one line: {stderr}");
            assert!(
                stderr.contains("summary.csv was written by an older report"),
                "{}: {stderr}",
                readme.display()
            );
        } else {
            assert!(output.status.success(), "{}: {stderr}", readme.display());
        }
    }
}

#[test]
fn a_readme_edited_by_hand_is_named_at_its_first_differing_line_and_rebuilt() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("out");
    finish(driver(&out, &tmp.path().join("work")).args(["--stages", "train,eval,report"]));
    let args = made_by(&out.join("README.md"));
    let rebuilt = readme_stage(&args, Some(&out), &[]);
    assert!(rebuilt.status.success(), "{rebuilt:?}");
    let text = std::fs::read_to_string(out.join("README.md")).expect("README");
    let (number, line) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.starts_with("| ddqn | 5 | 0 |"))
        .expect("the training table's first DDQN row");
    // Its episodes, the fourth cell, made 10000.
    let mut cells: Vec<&str> = line.split(" | ").collect();
    cells[3] = "10000";
    let edited = text.replacen(line, &cells.join(" | "), 1);
    std::fs::write(out.join("README.md"), &edited).expect("writable");

    let checked = readme_stage(&args, Some(&out), &["--check"]);
    let stderr = String::from_utf8_lossy(&checked.stderr);
    assert!(!checked.status.success(), "the edit passed the check");
    assert_eq!(stderr.trim().lines().count(), 1, "not one line: {stderr}");
    assert!(
        stderr.contains(&format!("README.md:{}:", number + 1)) && stderr.contains("10000"),
        "{stderr}"
    );
    assert!(stderr.contains("rerun with --stages readme"), "{stderr}");
    assert!(readme_stage(&args, Some(&out), &[]).status.success());
    assert_eq!(
        std::fs::read_to_string(out.join("README.md")).expect("README"),
        text
    );
}

#[test]
fn timings_leave_out_the_laps_of_a_run_with_a_density_the_report_does_not_cover() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (out, work) = (tmp.path().join("out"), tmp.path().join("work"));
    finish(&mut driver(&out, &work));
    // What a driver growing the grid to 40 UAVs over the same --work would have laid down.
    let laps = work.join("timings.jsonl");
    let mut text = std::fs::read_to_string(&laps).expect("timings.jsonl");
    text.push_str("{\"stage\": \"train\", \"wall_s\": 100000.0, \"uavs\": [5, 40]}\n");
    std::fs::write(&laps, text).expect("writable");
    finish(driver(&out, &work).args(["--stages", "report"]));
    let timings: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("timings.json")).expect("timings.json"),
    )
    .expect("json");
    let train = timings["train"].as_f64().expect("a train entry");
    assert!(
        train > 0.0 && train < 100000.0,
        "the 40-UAV run's training counts in a 5-UAV report: {train}"
    );
}

#[test]
fn a_bad_method_shield_scenario_or_count_is_refused_before_any_stage() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (out, work) = (tmp.path().join("out"), tmp.path().join("work"));
    let refusals: [(&[&str], &str); 6] = [
        (&["--methods", "rule,foo"], "--methods: unknown foo"),
        (
            &["--methods", "llm-llm"],
            "the LLM methods run in the llm stage",
        ),
        (&["--shields", "bar"], "--shields: unknown bar"),
        (
            &["--train-shielded", "rule"],
            "--train-shielded: unknown rule",
        ),
        (
            &["--scenario", "/nonexistent"],
            "is not a scenario directory",
        ),
        (&["--seeds", "0"], "argument --seeds: '0' is below 1"),
    ];
    for (flags, why) in refusals {
        let output = driver(&out, &work)
            .args(flags)
            .output()
            .expect("the driver runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{flags:?} was accepted");
        // argparse's own errors come after its usage lines; the driver's are one line.
        let last = stderr.trim().lines().last().unwrap_or_default();
        assert!(last.contains(why), "{flags:?}: {stderr}");
        assert!(!stderr.contains("Traceback"), "{flags:?}: {stderr}");
        assert!(!work.exists(), "{flags:?}: a stage ran before the refusal");
    }
    let stderr = refused(
        driver(&out, &work).args(["--stages", "report"]),
        "a report with nothing evaluated",
    );
    assert!(stderr.contains("the eval stage writes it"), "{stderr}");
}

#[test]
fn the_drivers_methods_are_the_policies_skylane_eval_knows() {
    let output = Command::new(env!("CARGO_BIN_EXE_skylane"))
        .args(["eval", "--policies", "no-such-policy", "--uavs", "5"])
        .output()
        .expect("skylane runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    let listed = stderr
        .split("(available: ")
        .nth(1)
        .and_then(|rest| rest.split(')').next())
        .unwrap_or_else(|| panic!("no list of policies in: {stderr}"));
    let mut skylanes: Vec<&str> = listed.split(", ").collect();
    skylanes.sort_unstable();
    let script = "from skylane_research.reproduce.methods import EVAL_METHODS, LLM_METHODS; \
                  print(','.join(sorted([*EVAL_METHODS, *LLM_METHODS])))";
    let drivers = research_python()
        .args(["-c", script])
        .current_dir(root())
        .output()
        .expect("python runs");
    assert!(drivers.status.success(), "{drivers:?}");
    let drivers = String::from_utf8(drivers.stdout).expect("utf-8");
    assert_eq!(drivers.trim(), skylanes.join(","));
}
