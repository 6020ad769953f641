//! A user's own SUMO network, built the way a third party would: `netconvert` for the
//! road and SUMO's `randomTrips.py` for the demand, both from the project's venv. Here a
//! bent road that drops from 4 lanes to 3, with `uav` vehicles to control and `other`
//! vehicles that skylane must leave to SUMO.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;

fn venv() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv")
}

/// Runs a venv tool, failing the test with its output when it fails.
fn tool(program: &Path, args: &[&str], dir: &Path) {
    let output = Command::new(program)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|err| panic!("cannot run {}: {err}", program.display()));
    assert!(
        output.status.success(),
        "{} failed: {}{}",
        program.display(),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Writes a bent-road scenario into `dir`: 1.5 km north with `lanes.0` lanes, then 1.8 km
/// north-east with `lanes.1`, random `uav` and `other` trips, and a scenario.toml with
/// `altitudes` (the bundled table when `None`). Returns the scenario file.
fn bent_road(dir: &Path, lanes: (u32, u32), altitudes: Option<&str>) -> PathBuf {
    std::fs::write(
        dir.join("bent.nod.xml"),
        r#"<nodes><node id="s" x="0" y="0"/><node id="m" x="0" y="1500"/><node id="e" x="1273" y="2773"/></nodes>"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("bent.edg.xml"),
        format!(
            r#"<edges><edge id="north" from="s" to="m" numLanes="{}" speed="20"/><edge id="northeast" from="m" to="e" numLanes="{}" speed="20"/></edges>"#,
            lanes.0, lanes.1
        ),
    )
    .unwrap();
    let bin = venv().join("bin");
    tool(
        &bin.join("netconvert"),
        &[
            "-n",
            "bent.nod.xml",
            "-e",
            "bent.edg.xml",
            "-o",
            "bent.net.xml",
        ],
        dir,
    );
    let random_trips = venv().join("lib/python3.11/site-packages/sumo/tools/randomTrips.py");
    let python = bin.join("python");
    for (kind, period) in [("uav", "2"), ("other", "5")] {
        let out = format!("{kind}.trips.xml");
        let attributes = format!("type=\"{kind}\" departLane=\"random\" departSpeed=\"10\"");
        let args = [
            random_trips.to_str().unwrap(),
            "-n",
            "bent.net.xml",
            "-o",
            &out,
            "-e",
            "20",
            "-p",
            period,
            "--seed",
            "7",
            "--prefix",
            kind,
            "-t",
            &attributes,
        ];
        tool(&python, &args, dir);
    }
    std::fs::write(
        dir.join("types.add.xml"),
        r#"<additional><vType id="uav" vClass="passenger" length="2" minGap="5" maxSpeed="20"/><vType id="other" vClass="passenger" length="2" minGap="5" maxSpeed="15"/></additional>"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("bent.sumocfg"),
        r#"<configuration><input><net-file value="bent.net.xml"/><route-files value="uav.trips.xml,other.trips.xml"/><additional-files value="types.add.xml"/></input></configuration>"#,
    )
    .unwrap();
    let motion = altitudes.map_or(String::new(), |table| {
        format!("[motion]\nlane_altitudes_m = {table}\n")
    });
    let scenario = dir.join("scenario.toml");
    std::fs::write(
        &scenario,
        format!("[sumo]\nconfig = \"bent.sumocfg\"\n\n[episode]\nsteps = 15\n\n{motion}"),
    )
    .unwrap();
    scenario
}

#[test]
fn bent_road_with_a_lane_drop_runs_rule_and_random() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = bent_road(dir.path(), (4, 3), None);
    let altitudes = [50.0, 75.0, 100.0, 125.0, 150.0];
    for policy in ["rule", "random"] {
        let out = dir.path().join(policy);
        ok(&skylane(&[
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--policy",
            policy,
            "--out",
            out.to_str().unwrap(),
        ]));
        let (header, rows) = read_csv(&out.join("steps.csv"));
        assert!(!rows.is_empty(), "{policy}: no UAV rows");
        let (uav, lane, z) = (
            column(&header, "uav"),
            column(&header, "lane"),
            column(&header, "z"),
        );
        for row in &rows {
            assert!(
                row[uav].starts_with("uav"),
                "{policy}: {} is not a UAV",
                &row[uav]
            );
            let lane: usize = row[lane].parse().unwrap();
            assert!(lane < 4, "{policy}: lane {lane} beyond the widest edge");
            assert_eq!(row[z].parse::<f64>().unwrap(), altitudes[lane]);
        }
        let (_, episodes) = read_csv(&out.join("episodes.csv"));
        assert_eq!(episodes.len(), 1);
    }
}

#[test]
fn a_lane_table_narrower_than_the_road_names_the_edge() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = bent_road(dir.path(), (6, 3), Some("[50.0, 75.0, 100.0]"));
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(
        line.contains("'north'") && line.contains("6 lanes") && line.contains("3 altitudes"),
        "{line}"
    );
}

#[test]
fn an_unreadable_network_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = bent_road(dir.path(), (2, 2), None);
    std::fs::write(dir.path().join("bent.net.xml"), "<net><edge id=").unwrap();
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(line.contains("bent.net.xml"), "{line}");
}
