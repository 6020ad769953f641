//! End-to-end runs on the real SUMO scenario.

mod common;

use common::*;

#[test]
fn rule_run_writes_complete_consistent_traces() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let stdout = ok(&skylane(&[
        "run",
        "--policy",
        "rule",
        "--episodes",
        "2",
        "--seed",
        "7",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(
        stdout.contains("mean speed"),
        "summary table missing: {stdout}"
    );

    let (header, episodes) = read_csv(&out.join("episodes.csv"));
    assert_eq!(episodes.len(), 2);
    let seeds: Vec<&str> = episodes
        .iter()
        .map(|r| &r[column(&header, "seed")])
        .collect();
    assert_eq!(seeds, ["7", "8"]);
    let steps_col = column(&header, "steps");
    let total_steps: usize = episodes
        .iter()
        .map(|r| r[steps_col].parse::<usize>().unwrap())
        .sum();
    for row in &episodes {
        assert_eq!(&row[column(&header, "uavs")], "5");
        let steps: u32 = row[steps_col].parse().unwrap();
        assert!((1..=30).contains(&steps));
    }

    let (step_header, steps) = read_csv(&out.join("steps.csv"));
    for name in [
        "episode",
        "step",
        "sim_time",
        "uav",
        "x",
        "y",
        "z",
        "lane",
        "speed",
        "action",
        "invalid",
        "collided",
        "serving",
        "serving_kind",
        "sinr_db",
        "rate_mbps",
        "wr_mbps",
        "telecom",
        "handover",
        "r_tran",
        "r_tele",
    ] {
        column(&step_header, name);
    }
    assert!(steps.len() >= total_steps, "at least one row per step");
    // Complete: a row for every UAV of every step, as many as the episode's uav_steps, and
    // every one of its decision steps there.
    let (episode_col, step_col) = (
        column(&step_header, "episode"),
        column(&step_header, "step"),
    );
    for row in &episodes {
        let n = &row[column(&header, "episode")];
        let rows: Vec<_> = steps.iter().filter(|r| &r[episode_col] == n).collect();
        let uav_steps: usize = row[column(&header, "uav_steps")].parse().unwrap();
        assert_eq!(rows.len(), uav_steps, "episode {n}: rows against uav_steps");
        let steps: std::collections::BTreeSet<usize> =
            rows.iter().map(|r| r[step_col].parse().unwrap()).collect();
        let count: usize = row[steps_col].parse().unwrap();
        assert!(
            steps.into_iter().eq(0..count),
            "episode {n}: a step without rows"
        );
    }
    // Altitude follows the lane table of scenario.toml.
    let altitudes = [50.0, 75.0, 100.0, 125.0, 150.0];
    for row in &steps {
        let lane: usize = row[column(&step_header, "lane")].parse().unwrap();
        let z: f64 = row[column(&step_header, "z")].parse().unwrap();
        assert_eq!(z, altitudes[lane]);
    }
    let (_, haps) = read_csv(&out.join("haps.csv"));
    assert_eq!(haps.len(), total_steps, "one HAPS row per step");

    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["seed"], 7);
    assert_eq!(run["policy"], "rule");
    assert!(run["git_commit"].is_string());
    assert_eq!(run["scenario"]["episode"]["steps"], 30);
}

#[test]
fn sumo_reference_does_not_collide_and_random_does() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(
        dir.path(),
        &[
            ("uavs = 5 ", "uavs = 40 "),
            ("end_on_collision = \"any\"", "end_on_collision = \"never\""),
        ],
    );
    let scenario = scenario.to_str().unwrap();
    let collisions_of = |policy: &str| -> (usize, usize) {
        let out = dir.path().join(policy);
        ok(&skylane(&[
            "run",
            "--scenario",
            scenario,
            "--policy",
            policy,
            "--episodes",
            "1",
            "--out",
            out.to_str().unwrap(),
        ]));
        let (header, rows) = read_csv(&out.join("episodes.csv"));
        let (step_header, steps) = read_csv(&out.join("steps.csv"));
        let collided_col = column(&step_header, "collided");
        let collided = steps.iter().filter(|r| &r[collided_col] == "true").count();
        (
            rows[0][column(&header, "collided_uavs")].parse().unwrap(),
            collided,
        )
    };
    assert_eq!(
        collisions_of("sumo"),
        (0, 0),
        "SUMO's own models keep their distance"
    );
    let (collided, rows_flagged) = collisions_of("random");
    assert!(
        collided > 0,
        "random driving without safety checks collides at 40 UAVs"
    );
    assert_eq!(
        collided, rows_flagged,
        "each collided UAV is flagged in exactly one row"
    );
}

#[test]
fn collisions_match_sumo_collision_output_exactly_once() {
    let dir = tempfile::tempdir().unwrap();
    let xml = dir.path().join("collisions.xml");
    for action in ["remove", "warn"] {
        let extra = format!(
            "[sumo]\nextra_args = [\"--collision-output\", \"{}\"]",
            xml.display()
        );
        let scenario = scenario_copy(
            dir.path(),
            &[
                ("uavs = 5 ", "uavs = 40 "),
                ("end_on_collision = \"any\"", "end_on_collision = \"never\""),
                (
                    "collision_action = \"remove\"",
                    &format!("collision_action = \"{action}\""),
                ),
                ("[sumo]", &extra),
            ],
        );
        let out = dir.path().join(format!("out-{action}"));
        ok(&skylane(&[
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--policy",
            "random",
            "--episodes",
            "1",
            "--out",
            out.to_str().unwrap(),
        ]));
        let (header, rows) = read_csv(&out.join("episodes.csv"));
        let counted: usize = rows[0][column(&header, "collisions")].parse().unwrap();
        let text = std::fs::read_to_string(&xml).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let pairs: std::collections::HashSet<(String, String)> = doc
            .descendants()
            .filter(|n| n.has_tag_name("collision"))
            .map(|n| {
                (
                    n.attribute("collider").unwrap().into(),
                    n.attribute("victim").unwrap().into(),
                )
            })
            .collect();
        assert!(counted > 0, "{action}: the scenario produces collisions");
        assert_eq!(
            counted,
            pairs.len(),
            "{action}: one count per distinct SUMO collision"
        );
    }
}

#[test]
fn demand_flag_and_copied_scenario_directory_work() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(dir.path(), &[]);
    let demand = parade_demand(10);
    let out = dir.path().join("out");
    ok(&skylane(&[
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--demand",
        demand.to_str().unwrap(),
        "--policy",
        "sumo",
        "--out",
        out.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&out.join("episodes.csv"));
    assert_eq!(&rows[0][column(&header, "uavs")], "10");
    assert_eq!(&rows[0][column(&header, "steps")], "30");
}

#[test]
fn a_killed_run_leaves_only_complete_rows() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let scenario = scenario_copy(dir.path(), &[("uavs = 5 ", "uavs = 40 ")]);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_skylane"))
        .args([
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--policy",
            "rule",
            "--episodes",
            "100000",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until some steps are written, then kill without warning. Under a loaded
    // machine SUMO may take seconds to start 40 UAVs: wait for rows, not a fixed time.
    let steps = out.join("steps.csv");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while std::fs::metadata(&steps).map_or(0, |m| m.len()) <= 20_000 {
        assert!(
            std::time::Instant::now() < deadline,
            "no 20 kB of steps.csv within 120 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(25));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let text = std::fs::read_to_string(&steps).unwrap();
    assert!(text.ends_with('\n'), "last row is complete");
    let (header, rows) = read_csv(&steps);
    assert!(!rows.is_empty());
    assert!(rows.iter().all(|r| r.len() == header.len()));
}

#[test]
fn keep_lane_reads_its_own_section_and_never_changes_lane() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(
        dir.path(),
        &[(
            "[agents.rule]",
            "[agents.keep-lane]\ntelecom = \"t3\"\n\n[agents.rule]",
        )],
    );
    let out = dir.path().join("out");
    ok(&skylane(&[
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--policy",
        "keep-lane",
        "--out",
        out.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&out.join("steps.csv"));
    assert!(!rows.is_empty());
    let (action, telecom) = (column(&header, "action"), column(&header, "telecom"));
    assert!(rows.iter().all(|r| !r[action].starts_with("LANE_")));
    assert!(
        rows.iter().all(|r| &r[telecom] == "t3"),
        "the section's telecom policy"
    );
    assert!(
        rows.iter().any(|r| &r[action] != "IDLE"),
        "it does act on speed"
    );
    // run.json shows the section with its defaults filled in.
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["scenario"]["agents"]["keep-lane"]["time_gap_s"], 2.0);
}

/// `skylane run` of 2 steps of the rule policy into `out`, with `env` set and the
/// LLM variables of the test's own environment removed.
fn run_with_env(
    scenario: &std::path::Path,
    out: &std::path::Path,
    extra: &[&str],
    env: &[(&str, &str)],
) -> std::process::Output {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_skylane"));
    command
        .args(["run", "--scenario", scenario.to_str().unwrap()])
        .args(["--policy", "rule", "--out", out.to_str().unwrap()])
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"));
    for name in ["OPENAI_BASE_URL", "OPENAI_API_KEY", "SKYLANE_PROMPTS_DIR"] {
        command.env_remove(name);
    }
    command.envs(env.iter().copied());
    command.output().unwrap()
}

fn run_json(out: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap()
}

#[test]
fn run_json_records_the_environment_fallbacks_and_never_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(dir.path(), &[("steps = 30", "steps = 2")]);
    let out = dir.path().join("out");
    let env = [
        ("OPENAI_BASE_URL", "http://from-env.invalid:1234/v1"),
        ("OPENAI_API_KEY", "sk-env-secret-do-not-leak"),
        ("SKYLANE_PROMPTS_DIR", "/from/env/prompts"),
    ];
    let output = run_with_env(&scenario, &out, &[], &env);
    ok(&output);
    let run = run_json(&out);
    let llm = &run["scenario"]["agents"]["llm"];
    assert_eq!(llm["client"]["base_url"], "http://from-env.invalid:1234/v1");
    assert_eq!(llm["prompts"]["dir"], "/from/env/prompts");
    assert!(llm["client"].get("api_key").is_none(), "{llm}");
    for entry in std::fs::read_dir(&out).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            !text.contains("sk-env-secret"),
            "{} leaks the key",
            path.display()
        );
    }
    assert!(!String::from_utf8_lossy(&output.stderr).contains("sk-env-secret"));

    // The command line beats the environment; without either, the built-in default.
    ok(&run_with_env(
        &scenario,
        &out,
        &["--llm-base-url", "http://from-flag.invalid:1/v1"],
        &env,
    ));
    let run = run_json(&out);
    assert_eq!(
        run["scenario"]["agents"]["llm"]["client"]["base_url"],
        "http://from-flag.invalid:1/v1"
    );
    ok(&run_with_env(&scenario, &out, &[], &[]));
    let run = run_json(&out);
    assert_eq!(
        run["scenario"]["agents"]["llm"]["client"]["base_url"],
        "http://127.0.0.1:8089/v1"
    );
}

#[test]
fn the_scenario_file_beats_the_environment() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(dir.path(), &[("steps = 30", "steps = 2")]);
    let toml = scenario.join("scenario.toml");
    let mut text = std::fs::read_to_string(&toml).unwrap();
    text.push_str("\n[agents.llm.client]\nbase_url = \"http://from-file.invalid:2/v1\"\n");
    std::fs::write(&toml, text).unwrap();
    let out = dir.path().join("out");
    let env = [("OPENAI_BASE_URL", "http://from-env.invalid:1234/v1")];
    ok(&run_with_env(&scenario, &out, &[], &env));
    assert_eq!(
        run_json(&out)["scenario"]["agents"]["llm"]["client"]["base_url"],
        "http://from-file.invalid:2/v1"
    );
}

#[test]
fn the_shield_keeps_random_collision_free_and_records_every_override() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    ok(&skylane(&[
        "run",
        "--policy",
        "random",
        "--shield",
        "ttc",
        "--uavs",
        "40",
        "--episodes",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]));
    let (eh, episodes) = read_csv(&out.join("episodes.csv"));
    assert_eq!(episodes.len(), 2, "one row per episode");
    for e in &episodes {
        assert_eq!(&e[column(&eh, "shield")], "ttc");
        assert_eq!(
            &e[column(&eh, "collisions")],
            "0",
            "random collides under the shield"
        );
        assert_eq!(&e[column(&eh, "steps")], "30");
        assert!(e[column(&eh, "shield_overrides")].parse::<u32>().unwrap() > 0);
    }
    let (sh, steps) = read_csv(&out.join("steps.csv"));
    let [action, chosen, mask, how] =
        ["action", "shield_chosen", "shield_mask", "shield_override"].map(|c| column(&sh, c));
    for r in &steps {
        let executed: agents::TransportAction = r[action].parse().unwrap();
        assert!(
            r[mask].contains(executed.letter()),
            "{executed} outside {}",
            &r[mask]
        );
        // Unchanged, replaced, or SLOWER deepened into the emergency brake.
        match &r[how] {
            "none" => assert_eq!(r[action], r[chosen], "{r:?}"),
            "substituted" => assert_ne!(r[action], r[chosen], "{r:?}"),
            "brake" => assert_eq!(&r[action], "SLOWER", "{r:?}"),
            other => panic!("unknown shield_override {other}"),
        }
    }
    // Every override in steps.csv is counted in its episode's row, and no other.
    for e in &episodes {
        let episode = &e[column(&eh, "episode")];
        let in_steps = steps
            .iter()
            .filter(|r| &r[column(&sh, "episode")] == episode && &r[how] != "none")
            .count();
        assert_eq!(
            e[column(&eh, "shield_overrides")].parse::<usize>().unwrap(),
            in_steps,
            "episode {episode}: shield_overrides against the overridden rows of steps.csv"
        );
    }
}
