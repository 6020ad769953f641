//! Bad input gets one clear line naming the file or flag, a non-zero exit, no panic.

mod common;

use common::*;

#[test]
fn missing_scenario_file() {
    let line = user_error(&skylane(&["run", "--scenario", "no/such/scenario.toml"]));
    assert!(line.contains("no/such/scenario.toml"), "{line}");
}

#[test]
fn malformed_scenario_names_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(dir.path(), &[("steps = 30", "steps = \"thirty\"")]);
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(line.contains("scenario.toml:"), "{line}");
    assert!(line.contains("invalid type"), "{line}");

    let unknown = scenario_copy(dir.path(), &[("steps = 30", "stepz = 30")]);
    let line = user_error(&skylane(&["run", "--scenario", unknown.to_str().unwrap()]));
    assert!(line.contains("stepz"), "{line}");
}

#[test]
fn invalid_scenario_values_are_rejected_at_load() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(
        dir.path(),
        &[("decision_interval_s = 1.0", "decision_interval_s = 0.15")],
    );
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(line.contains("decision_interval_s"), "{line}");
}

#[test]
fn non_positive_traci_timeout_is_rejected_at_load() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(
        dir.path(),
        &[("[episode]", "traci_timeout_s = 0.0\n\n[episode]")],
    );
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(line.contains("sumo.traci_timeout_s"), "{line}");
}

#[test]
fn sumo_config_that_sumo_rejects_passes_sumos_message_through() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(dir.path(), &[]);
    let cfg = scenario.join("aerial-highway.sumocfg");
    // skylane reads the config itself only for file names; an option value is SUMO's
    // to judge.
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("value=\"-1\"", "value=\"soon\"");
    std::fs::write(&cfg, text).unwrap();
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(line.contains("SUMO rejected"), "{line}");
    assert!(line.contains("aerial-highway.sumocfg"), "{line}");
    assert!(
        line.contains("Invalid Number Format") && line.contains("soon"),
        "SUMO's own words: {line}"
    );
}

#[test]
fn demand_without_uav_vehicles() {
    let dir = tempfile::tempdir().unwrap();
    let demand = dir.path().join("cars.rou.xml");
    std::fs::write(
        &demand,
        r#"<routes><vType id="car"/><route id="r" edges="corridor"/>
        <vehicle id="c0" type="car" route="r" depart="0"/></routes>"#,
    )
    .unwrap();
    let line = user_error(&skylane(&["run", "--demand", demand.to_str().unwrap()]));
    assert!(
        line.contains("cars.rou.xml") && line.contains("'uav'"),
        "{line}"
    );
}

#[test]
fn unknown_policy_lists_the_known_ones() {
    let line = user_error(&skylane(&["run", "--policy", "teleport"]));
    assert!(line.contains("teleport") && line.contains("rule"), "{line}");
}

#[test]
fn unwritable_output_directory() {
    let line = user_error(&skylane(&["run", "--out", "/proc/skylane-cannot-write"]));
    assert!(line.contains("/proc/skylane-cannot-write"), "{line}");
}

#[test]
fn gui_without_display() {
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_skylane"))
        .args(["run", "--gui"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let line = user_error(&output);
    assert!(line.contains("--gui") && line.contains("DISPLAY"), "{line}");
}

#[test]
fn bad_flag_is_reported_by_the_parser() {
    let output = skylane(&["run", "--episodes", "many"]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("--episodes"), "{stderr}");
    assert!(!stderr.contains("panicked"));
}

#[test]
fn non_finite_llm_settings_are_refused_before_anything_runs() {
    for (flag, value) in [("--llm-timeout", "0"), ("--good-reward", "nan")] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let line = user_error(&skylane(&[
            "run",
            "--policy",
            "llm-llm",
            flag,
            value,
            "--out",
            out.to_str().unwrap(),
        ]));
        assert!(line.contains(flag), "{line}");
        assert!(
            !out.exists(),
            "{flag}: nothing is written for a refused run"
        );
    }
}

#[test]
fn policy_sections_are_checked_when_the_scenario_loads() {
    let dir = tempfile::tempdir().unwrap();
    let typo = scenario_copy(
        dir.path(),
        &[(
            "[agents.rule]",
            "[agents.keep-lane]\ntime_gap = 1.0\n\n[agents.rule]",
        )],
    );
    let line = user_error(&skylane(&["run", "--scenario", typo.to_str().unwrap()]));
    assert!(
        line.contains("[agents.keep-lane]") && line.contains("time_gap"),
        "{line}"
    );

    let unknown = scenario_copy(
        dir.path(),
        &[("[agents.rule]", "[agents.teleport]\nx = 1\n\n[agents.rule]")],
    );
    let line = user_error(&skylane(&["run", "--scenario", unknown.to_str().unwrap()]));
    assert!(
        line.contains("agents.teleport") && line.contains("keep-lane"),
        "{line}"
    );
}

#[test]
fn checkpoint_for_a_policy_without_weights_is_refused() {
    let line = user_error(&skylane(&[
        "run",
        "--policy",
        "rule",
        "--checkpoint",
        "runs/x",
    ]));
    assert!(line.contains("no weights"), "{line}");
}

#[test]
fn slurm_grids_refuse_node_local_output_and_stray_flags() {
    let line = user_error(&skylane(&[
        "eval",
        "--executor",
        "slurm",
        "--out",
        "/tmp/skylane-grid",
    ]));
    assert!(
        line.contains("/tmp") && line.contains("every node shares"),
        "{line}"
    );
    assert!(
        !std::path::Path::new("/tmp/skylane-grid/scenario.toml").exists(),
        "refused before writing anything"
    );

    let line = user_error(&skylane(&[
        "eval",
        "--slurm-partition",
        "gpu",
        "--out",
        "runs/x",
    ]));
    assert!(
        line.contains("--slurm-partition needs --executor slurm"),
        "{line}"
    );

    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad-slurm");
    let line = user_error(&skylane(&[
        "eval",
        "--executor",
        "slurm",
        "--llm-server",
        "per-task",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(line.contains("--llm-model-path"), "{line}");
}

#[test]
fn bad_shield_settings_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(
        dir.path(),
        &[("[episode]", "[shield]\nttc_s = -1.0\n\n[episode]")],
    );
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(line.contains("shield.ttc_s"), "{line}");
    // An unknown mode is clap's to report, with the modes there are.
    let output = skylane(&["run", "--shield", "magic"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert!(stderr.contains("[possible values: none, ttc]"), "{stderr}");
}
