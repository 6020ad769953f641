//! Training, resuming and evaluating on the real SUMO scenario, with fixed seeds.

mod common;

use common::*;

fn column_f64(path: &std::path::Path, name: &str) -> Vec<f64> {
    let (header, rows) = read_csv(path);
    let i = column(&header, name);
    rows.iter().map(|r| r[i].parse().unwrap()).collect()
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

#[test]
fn trained_ddqn_beats_random_on_the_same_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let train = dir.path().join("train");
    ok(&skylane(&[
        "train",
        "--policy",
        "ddqn",
        "--episodes",
        "150",
        "--seed",
        "1",
        "--checkpoint-every",
        "50",
        "--out",
        train.to_str().unwrap(),
    ]));
    let curve = column_f64(&train.join("train.csv"), "total_reward");
    assert_eq!(curve.len(), 150);

    let eval = |policy: &str, extra: &[&str]| -> Vec<f64> {
        let out = dir.path().join(policy);
        let mut args = vec![
            "run",
            "--policy",
            policy,
            "--episodes",
            "20",
            "--seed",
            "5000",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        ok(&skylane(&args));
        column_f64(&out.join("episodes.csv"), "total_reward")
    };
    let checkpoint = train.join("checkpoint");
    let ddqn = eval("ddqn", &["--checkpoint", checkpoint.to_str().unwrap()]);
    let random = eval("random", &[]);
    // The learning curve's last 20-episode moving average, still exploring, and the
    // greedy policy both beat uniform random actions.
    let moving = mean(&curve[curve.len() - 20..]);
    assert!(
        moving > mean(&random),
        "moving average {moving:.2} vs random {:.2}",
        mean(&random)
    );
    assert!(
        mean(&ddqn) > mean(&random),
        "greedy ddqn {:.2} vs random {:.2}",
        mean(&ddqn),
        mean(&random)
    );
}

#[test]
fn a_resumed_run_continues_the_same_curve() {
    let dir = tempfile::tempdir().unwrap();
    for policy in ["ddqn", "envelope"] {
        let whole = dir.path().join(format!("{policy}-whole"));
        ok(&skylane(&[
            "train",
            "--policy",
            policy,
            "--episodes",
            "16",
            "--checkpoint-every",
            "4",
            "--out",
            whole.to_str().unwrap(),
        ]));
        let split = dir.path().join(format!("{policy}-split"));
        ok(&skylane(&[
            "train",
            "--policy",
            policy,
            "--episodes",
            "8",
            "--checkpoint-every",
            "4",
            "--out",
            split.to_str().unwrap(),
        ]));
        // A kill after episode 9's row but before its checkpoint: the extra row is dropped.
        let curve = split.join("train.csv");
        let mut text = std::fs::read_to_string(&curve).unwrap();
        let last = text.lines().last().unwrap().to_string();
        text.push_str(&last.replacen(",7,", ",8,", 1));
        text.push('\n');
        std::fs::write(&curve, text).unwrap();
        let refused = skylane(&[
            "train",
            "--policy",
            policy,
            "--episodes",
            "16",
            "--out",
            split.to_str().unwrap(),
        ]);
        assert!(user_error(&refused).contains("--resume"));
        ok(&skylane(&[
            "train",
            "--policy",
            policy,
            "--episodes",
            "16",
            "--checkpoint-every",
            "4",
            "--resume",
            "--out",
            split.to_str().unwrap(),
        ]));

        let (header, a) = read_csv(&whole.join("train.csv"));
        let (_, b) = read_csv(&split.join("train.csv"));
        assert_eq!(a.len(), 16);
        assert_eq!(b.len(), 16, "{policy}: the episode counter continues at 8");
        let skip = column(&header, "wall_s");
        for (ra, rb) in a.iter().zip(&b) {
            let strip = |r: &csv::StringRecord| {
                r.iter()
                    .enumerate()
                    .filter(|(i, _)| *i != skip)
                    .map(|(_, v)| v.to_string())
                    .collect::<Vec<_>>()
            };
            assert_eq!(
                strip(ra),
                strip(rb),
                "{policy}: same rewards, steps and updates"
            );
        }
    }
}

/// Bytes of a checkpoint's files (its manifest and state file).
fn dir_bytes(dir: &std::path::Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum()
}

#[test]
fn an_exported_policy_plays_as_its_checkpoint_does_and_cannot_be_resumed() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    for policy in ["ddqn", "envelope"] {
        let train = path(&format!("{policy}-train"));
        ok(&skylane(&[
            "train",
            "--policy",
            policy,
            "--episodes",
            "6",
            "--out",
            &train,
        ]));
        let full = format!("{train}/checkpoint");
        let exported = path(&format!("{policy}-exported"));
        let said = ok(&skylane(&["export-policy", &full, &exported]));
        assert!(said.contains("after 6 episodes"), "{said}");
        let (full_bytes, exported_bytes) = (dir_bytes(full.as_ref()), dir_bytes(exported.as_ref()));
        assert!(
            exported_bytes < full_bytes,
            "{policy}: the copy is {exported_bytes} bytes, the checkpoint {full_bytes}"
        );
        let manifest = std::fs::read_to_string(format!("{exported}/rl-manifest.json")).unwrap();
        assert!(manifest.contains("\"replay_dropped\": true"), "{manifest}");
        assert!(
            manifest.contains("\"len\": 0"),
            "{policy}: an empty replay ring: {manifest}"
        );

        // The same greedy decisions on the same seeds: identical step traces.
        let play = |checkpoint: &str, name: &str| -> String {
            let out = path(name);
            ok(&skylane(&[
                "run",
                "--policy",
                policy,
                "--episodes",
                "2",
                "--seed",
                "900",
                "--checkpoint",
                checkpoint,
                "--out",
                &out,
            ]));
            std::fs::read_to_string(format!("{out}/steps.csv")).unwrap()
        };
        let from_full = play(&full, &format!("{policy}-from-full"));
        assert!(from_full.lines().count() > 2, "{from_full}");
        assert_eq!(
            play(&exported, &format!("{policy}-from-copy")),
            from_full,
            "{policy}"
        );

        let refused = skylane(&[
            "train",
            "--policy",
            policy,
            "--episodes",
            "8",
            "--resume",
            "--checkpoint",
            &exported,
            "--out",
            &path(&format!("{policy}-resumed")),
        ]);
        let message = user_error(&refused);
        assert!(
            message.contains("without its replay buffer") && message.contains(&exported),
            "{message}"
        );
    }
    let missing = user_error(&skylane(&["export-policy", &path("none"), &path("copy")]));
    assert!(missing.contains("no checkpoint in"), "{missing}");
    // Over the checkpoint itself, the copy would drop the replay that resuming needs.
    let full = path("ddqn-train/checkpoint");
    let over = user_error(&skylane(&["export-policy", &full, &full]));
    assert!(over.contains("holds a full checkpoint"), "{over}");
    let refreshed = ok(&skylane(&["export-policy", &full, &path("ddqn-exported")]));
    assert!(
        refreshed.contains("after 6 episodes"),
        "an earlier copy is replaced: {refreshed}"
    );
    let manifest = std::fs::read_to_string(format!("{full}/rl-manifest.json")).unwrap();
    assert!(!manifest.contains("replay_dropped"), "{manifest}");
}

#[test]
fn bad_checkpoints_and_grids_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let train = dir.path().join("t");
    ok(&skylane(&[
        "train",
        "--policy",
        "ddqn",
        "--episodes",
        "2",
        "--out",
        train.to_str().unwrap(),
    ]));
    let checkpoint = train.join("checkpoint");

    // Another observation size: a scenario whose DDQN sees more neighbours.
    let wider = scenario_copy(
        dir.path(),
        &[(
            "[agents.rule]",
            "[agents.ddqn]\nneighbours = 6\n\n[agents.rule]",
        )],
    );
    let line = user_error(&skylane(&[
        "run",
        "--scenario",
        wider.to_str().unwrap(),
        "--policy",
        "ddqn",
        "--checkpoint",
        checkpoint.to_str().unwrap(),
        "--out",
        dir.path().join("x").to_str().unwrap(),
    ]));
    assert!(
        line.contains("state_len") || line.contains("neighbours"),
        "{line}"
    );

    // Another policy's checkpoint.
    let line = user_error(&skylane(&[
        "run",
        "--policy",
        "envelope",
        "--checkpoint",
        checkpoint.to_str().unwrap(),
    ]));
    assert!(
        line.contains("holds a 'ddqn' policy, not 'envelope'"),
        "{line}"
    );

    // A corrupt checkpoint.
    let manifest = std::fs::read_dir(&checkpoint)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "safetensors"))
        .unwrap();
    let bytes = std::fs::read(&manifest).unwrap();
    std::fs::write(&manifest, &bytes[..bytes.len() / 2]).unwrap();
    let line = user_error(&skylane(&[
        "run",
        "--policy",
        "ddqn",
        "--checkpoint",
        checkpoint.to_str().unwrap(),
    ]));
    assert!(line.contains(checkpoint.to_str().unwrap()), "{line}");

    assert!(user_error(&skylane(&["run", "--policy", "ddqn"])).contains("--checkpoint"));
    assert!(user_error(&skylane(&["train", "--policy", "rule"])).contains("does not learn"));
    assert!(user_error(&skylane(&["train", "--policy", "nope"])).contains("unknown policy"));
    let out = dir.path().join("e");
    let out = out.to_str().unwrap();
    assert!(user_error(&skylane(&["eval", "--uavs", "", "--out", out])).contains("empty"));
    assert!(user_error(&skylane(&["eval", "--jobs", "0", "--out", out])).contains("--jobs"));
    assert!(
        user_error(&skylane(&["eval", "--policies", "sumo,nope", "--out", out])).contains("nope")
    );
    assert!(
        !std::path::Path::new(out).join("eval.csv").exists(),
        "no partial output"
    );
}

#[test]
fn eval_grid_rows_and_summary_agree() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid");
    let args = [
        "eval",
        "--policies",
        "sumo,rule",
        "--uavs",
        "5,10",
        "--stations",
        "5,10",
        "--episodes",
        "2",
        "--seeds",
        "2",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    let stdout = ok(&skylane(&args));
    assert!(stdout.contains("16 cells (16 run now"), "{stdout}");
    let (header, rows) = read_csv(&out.join("eval.csv"));
    assert_eq!(
        rows.len(),
        2 * 2 * 2 * 2 * 2,
        "policy x uavs x stations x seed x episode"
    );
    let (sheader, summary) = read_csv(&out.join("summary.csv"));
    assert_eq!(summary.len(), 2 * 2 * 2);
    for group in &summary {
        let key = |r: &csv::StringRecord, h: &[String]| {
            (
                r[column(h, "policy")].to_string(),
                r[column(h, "uavs_grid")].to_string(),
                r[column(h, "stations")].to_string(),
            )
        };
        let wanted = (
            group[0].to_string(),
            group[1].to_string(),
            group[2].to_string(),
        );
        let values: Vec<f64> = rows
            .iter()
            .filter(|r| key(r, &header) == wanted)
            .map(|r| r[column(&header, "total_reward")].parse().unwrap())
            .collect();
        assert_eq!(values.len(), 4);
        let reported: f64 = group[column(&sheader, "total_reward_mean")]
            .parse()
            .unwrap();
        assert!((reported - mean(&values)).abs() < 1e-9);
    }
    // Resumable: a second call runs nothing and rebuilds the same tables.
    let again = ok(&skylane(&args));
    assert!(again.contains("0 run now, 16 done before"), "{again}");
}

#[test]
fn eval_cells_get_the_llm_flags_through_the_resolved_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid");
    let stdout = ok(&skylane(&[
        "eval",
        "--policies",
        "rule",
        "--uavs",
        "5",
        "--stations",
        "5",
        "--episodes",
        "1",
        "--seeds",
        "1",
        "--llm-base-url",
        "http://from-flag.invalid:1/v1",
        "--llm-timeout",
        "2.5",
        "--recall",
        "3",
        "--llm-log",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(stdout.contains("1 cells (1 run now"), "{stdout}");
    assert!(out.join("scenario.toml").is_file());
    let cell = out.join("cells/rule-u5-s5-seed0");
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cell.join("run.json")).unwrap()).unwrap();
    let llm = &run["scenario"]["agents"]["llm"];
    assert_eq!(llm["client"]["base_url"], "http://from-flag.invalid:1/v1");
    assert_eq!(llm["client"]["timeout_s"], 2.5);
    assert_eq!(llm["memory"]["k"], 3);
    assert_eq!(run["scenario"]["channel"]["n_tbs"], 5);
    assert!(
        cell.join("llm.jsonl").is_file(),
        "--llm-log reaches the cell"
    );

    let refused = user_error(&skylane(&[
        "eval",
        "--llm-timeout",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(refused.contains("--llm-timeout"), "{refused}");
}

#[test]
fn a_grid_resumed_under_other_settings_is_refused_and_one_that_grows_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid");
    let grid = |extra: &[&str]| {
        let mut args = vec!["eval", "--uavs", "5", "--stations", "5", "--seeds", "1"];
        args.extend(["--out", out.to_str().unwrap()]);
        args.extend(extra);
        skylane(&args)
    };
    ok(&grid(&["--policies", "rule", "--episodes", "1"]));
    let shielded = user_error(&grid(&[
        "--policies",
        "rule",
        "--episodes",
        "1",
        "--shield",
        "ttc",
    ]));
    assert!(
        shielded.contains("other settings (scenario.shield.mode was \"none\", now \"ttc\")"),
        "{shielded}"
    );
    let longer = user_error(&grid(&["--policies", "rule", "--episodes", "2"]));
    assert!(longer.contains("episodes was 1, now 2"), "{longer}");
    // More policies over the same settings extend the grid; the finished cell stays.
    let grown = ok(&grid(&["--policies", "rule,sumo", "--episodes", "1"]));
    assert!(
        grown.contains("2 cells (1 run now, 1 done before)"),
        "{grown}"
    );
}

/// The committed policies of results/paper-horizon were trained on the state of before
/// the ego's x and the single lane separation: `run` refuses them in one line.
#[test]
fn a_policy_trained_on_the_old_state_layout_is_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let old = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("results/paper-horizon/curves/u5/ddqn-seed0/policy");
    let line = user_error(&skylane(&[
        "run",
        "--policy",
        "ddqn",
        "--checkpoint",
        old.to_str().unwrap(),
        "--out",
        dir.path().join("out").to_str().unwrap(),
    ]));
    assert!(
        line.contains("state layout 1") && line.contains("retrain"),
        "{line}"
    );
}

/// `train.csv` without its wall times, and the checkpoint's state file.
fn curve_and_weights(out: &std::path::Path) -> (String, Vec<u8>) {
    let text = std::fs::read_to_string(out.join("train.csv")).unwrap();
    let curve: Vec<String> = text
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect();
    let state = std::fs::read_dir(out.join("checkpoint"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "safetensors"))
        .unwrap();
    (curve.join("\n"), std::fs::read(state).unwrap())
}

#[test]
fn greedy_evaluations_leave_the_training_unchanged_and_resume_with_it() {
    let dir = tempfile::tempdir().unwrap();
    let train = |name: &str, episodes: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "train",
            "--policy",
            "ddqn",
            "--episodes",
            episodes,
            "--seed",
            "1",
            "--checkpoint-every",
            "4",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        ok(&skylane(&args));
        out
    };
    let greedy = ["--greedy-every", "4", "--greedy-episodes", "2"];
    let plain = train("plain", "12", &[]);
    let with = train("greedy", "12", &greedy);
    assert_eq!(
        curve_and_weights(&plain),
        curve_and_weights(&with),
        "same training"
    );
    let (header, rows) = read_csv(&with.join("greedy.csv"));
    let after: Vec<&str> = rows
        .iter()
        .map(|r| &r[column(&header, "after_episodes")])
        .collect();
    assert_eq!(after, ["4", "4", "8", "8", "12", "12"]);
    let seeds: Vec<&str> = rows.iter().map(|r| &r[column(&header, "seed")]).collect();
    assert_eq!(
        &seeds[..2],
        ["1000001", "1000002"],
        "held-out seeds, the same each time"
    );

    let resumed = train("resumed", "8", &greedy);
    let mut args: Vec<&str> = greedy.to_vec();
    args.push("--resume");
    let out = resumed.to_str().unwrap().to_string();
    ok(&skylane(
        &[
            &[
                "train",
                "--policy",
                "ddqn",
                "--episodes",
                "12",
                "--seed",
                "1",
            ][..],
            &["--checkpoint-every", "4", "--out", &out],
            &args,
        ]
        .concat(),
    ));
    let greedy_of = |d: &std::path::Path| std::fs::read_to_string(d.join("greedy.csv")).unwrap();
    assert_eq!(
        greedy_of(&resumed),
        greedy_of(&with),
        "the resumed greedy curve"
    );
}

/// Mean greedy total reward per evaluation of a `greedy.csv`, by `after_episodes`.
fn greedy_means(path: &std::path::Path) -> Vec<(u64, f64)> {
    let (header, rows) = read_csv(path);
    let (after, reward) = (
        column(&header, "after_episodes"),
        column(&header, "total_reward"),
    );
    let mut means: Vec<(u64, f64, u32)> = Vec::new();
    for r in &rows {
        let (a, x) = (r[after].parse().unwrap(), r[reward].parse::<f64>().unwrap());
        match means.last_mut() {
            Some(last) if last.0 == a => (last.1, last.2) = (last.1 + x, last.2 + 1),
            _ => means.push((a, x, 1)),
        }
    }
    means
        .into_iter()
        .map(|(a, x, n)| (a, x / f64::from(n)))
        .collect()
}

#[test]
fn keep_best_keeps_the_policy_of_the_best_greedy_evaluation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("train");
    let out_arg = out.to_str().unwrap();
    let mut args = vec![
        "train",
        "--policy",
        "ddqn",
        "--episodes",
        "16",
        "--seed",
        "1",
    ];
    args.extend_from_slice(&["--checkpoint-every", "4", "--out", out_arg, "--keep-best"]);
    let refused = user_error(&skylane(&args));
    assert!(refused.contains("--greedy-every"), "{refused}");
    args.extend_from_slice(&["--greedy-every", "4", "--greedy-episodes", "2"]);
    ok(&skylane(&args));
    let means = greedy_means(&out.join("greedy.csv"));
    let (best_after, best_reward) =
        means.iter().fold(
            (0, f64::NEG_INFINITY),
            |b, &(a, x)| if x > b.1 { (a, x) } else { b },
        );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("best/best.json")).unwrap())
            .unwrap();
    assert_eq!(record["after_episodes"], best_after, "{means:?}");
    assert!((record["mean_greedy_reward"].as_f64().unwrap() - best_reward).abs() < 1e-9);
    // The kept policy is the learner of that evaluation: flown greedily on the
    // evaluation's seeds over the training's stations (laid out by its base seed), it
    // scores what the evaluation did.
    let flown = dir.path().join("flown");
    ok(&skylane(&[
        "run",
        "--policy",
        "ddqn",
        "--checkpoint",
        out.join("best").to_str().unwrap(),
        "--seed",
        "1000001",
        "--layout-seed",
        "1",
        "--episodes",
        "2",
        "--out",
        flown.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&flown.join("episodes.csv"));
    let total: f64 = rows
        .iter()
        .map(|r| r[column(&header, "total_reward")].parse::<f64>().unwrap())
        .sum();
    assert!(
        (total / 2.0 - best_reward).abs() < 1e-9,
        "{total} against {best_reward}"
    );
}

/// The PNG's width and height, from its IHDR chunk.
fn png_size(path: &std::path::Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG", "{} is not a PNG", path.display());
    let word = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    (word(16), word(20))
}

#[test]
fn plot_writes_the_figures_of_a_small_grid_and_its_learning_curve() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid");
    ok(&skylane(&[
        "eval",
        "--policies",
        "rule,random",
        "--uavs",
        "5,10",
        "--stations",
        "5,10",
        "--episodes",
        "1",
        "--seeds",
        "1",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]));
    // A training run beside the grid's cells: plot draws its learning curve too.
    let train = out.join("ddqn");
    ok(&skylane(&[
        "train",
        "--policy",
        "ddqn",
        "--episodes",
        "2",
        "--out",
        train.to_str().unwrap(),
    ]));
    let stdout = ok(&skylane(&["plot", out.to_str().unwrap()]));
    let mut expected: Vec<String> = ["total", "transport", "telecom", "steps"]
        .iter()
        .map(|panel| format!("learning_{panel}.png"))
        .collect();
    for axis in ["uavs", "stations"] {
        for metric in [
            "total_reward",
            "telecom_reward",
            "collision_rate",
            "collision_episode",
            "steps",
            "uav_steps",
        ] {
            expected.push(format!("{axis}_{metric}.png"));
        }
    }
    for name in &expected {
        let path = out.join(name);
        assert!(
            stdout.contains(&path.display().to_string()),
            "{name} not reported: {stdout}"
        );
        let (width, height) = png_size(&path);
        // The legend and subtitle add height below and above the 560 px plot area.
        assert!(width == 1000 && height > 600, "{name}: {width} x {height}");
    }
    assert_eq!(stdout.lines().count(), expected.len(), "{stdout}");
}

#[test]
fn count_axes_are_labelled_with_whole_numbers() {
    use skylane::plot::{Scale, Ticks};
    assert_eq!(
        Ticks::at(&[5.0, 10.0, 20.0, 30.0, 40.0], Scale::Count).labels(),
        ["5", "10", "20", "30", "40"]
    );
    let episodes = Ticks::over(0.0, 299.0, Scale::Count);
    assert_eq!(episodes.labels(), ["0", "50", "100", "150", "200", "250"]);
    assert!(
        Ticks::over(1.0, 4.0, Scale::Count)
            .labels()
            .iter()
            .all(|l| !l.contains('.'))
    );
}
