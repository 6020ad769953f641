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
    let nodes = r#"<node id="s" x="0" y="0"/><node id="m" x="0" y="1500"/><node id="e" x="1273" y="2773"/>"#;
    let edges = format!(
        r#"<edge id="north" from="s" to="m" numLanes="{}" speed="20"/><edge id="northeast" from="m" to="e" numLanes="{}" speed="20"/>"#,
        lanes.0, lanes.1
    );
    user_scenario(dir, nodes, &edges, altitudes)
}

/// [`bent_road`] for any plain-XML nodes and edges.
fn user_scenario(dir: &Path, nodes: &str, edges: &str, altitudes: Option<&str>) -> PathBuf {
    std::fs::write(dir.join("bent.nod.xml"), format!("<nodes>{nodes}</nodes>")).unwrap();
    std::fs::write(dir.join("bent.edg.xml"), format!("<edges>{edges}</edges>")).unwrap();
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
        let attributes = format!(
            "type=\"{kind}\" departLane=\"random\" departPos=\"random\" departSpeed=\"10\""
        );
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

/// `skylane run` of `policy` on `scenario` into `out`, which must succeed.
fn run_policy(scenario: &Path, policy: &str, out: &Path) {
    ok(&skylane(&[
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--policy",
        policy,
        "--out",
        out.to_str().unwrap(),
    ]));
}

/// Lane ids by (UAV, SUMO time in tenths of a second) from SUMO's own FCD output. FCD
/// labels a state with the time of the step that produced it, one step length before the
/// time skylane reads afterwards (its `sim_time`), so the key is shifted by that step.
fn fcd_lanes(path: &Path) -> std::collections::HashMap<(String, i64), String> {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let mut lanes = std::collections::HashMap::new();
    for step in doc.descendants().filter(|n| n.has_tag_name("timestep")) {
        let time: f64 = step.attribute("time").unwrap().parse().unwrap();
        for vehicle in step.children().filter(|n| n.has_tag_name("vehicle")) {
            let (Some(id), Some(lane)) = (vehicle.attribute("id"), vehicle.attribute("lane"))
            else {
                continue;
            };
            let read_at = (time * 10.0).round() as i64 + 1;
            lanes.insert((id.to_string(), read_at), lane.to_string());
        }
    }
    lanes
}

#[test]
fn bent_road_with_a_lane_drop_keeps_every_uav_inside_its_edge() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = bent_road(dir.path(), (4, 3), None);
    let fcd = dir.path().join("fcd.xml");
    let mut text = std::fs::read_to_string(&scenario).unwrap();
    // Long enough for UAVs to fly through the lane drop onto the 3-lane edge.
    text = text.replace("steps = 15", "steps = 90").replace(
        "[sumo]\n",
        &format!(
            "[sumo]\nextra_args = [\"--fcd-output\", \"{}\"]\n",
            fcd.display()
        ),
    );
    std::fs::write(&scenario, text).unwrap();
    let net = skylane::inputs::Network::read(&dir.path().join("bent.net.xml")).unwrap();
    let lane_count = |edge: &str| {
        net.edges
            .iter()
            .find(|e| e.id == edge)
            .map(|e| e.lanes.len())
    };
    for policy in ["rule", "random"] {
        let out = dir.path().join(format!("{policy}-fcd"));
        run_policy(&scenario, policy, &out);
        let sumo_lanes = fcd_lanes(&fcd);
        let (header, rows) = read_csv(&out.join("steps.csv"));
        let (uav, time, lane) = (
            column(&header, "uav"),
            column(&header, "sim_time"),
            column(&header, "lane"),
        );
        let (mut checked, mut on_the_narrow_edge) = (0, 0);
        for row in rows
            .iter()
            .filter(|r| &r[column(&header, "collided")] == "false")
        {
            let t: f64 = row[time].parse().unwrap();
            let key = (row[uav].to_string(), (t * 10.0).round() as i64);
            let Some(lane_id) = sumo_lanes.get(&key) else {
                continue; // arrived at the end of its route during the step
            };
            let (edge, index) = lane_id.rsplit_once('_').unwrap();
            assert_eq!(
                &row[lane], index,
                "{policy}: steps.csv and SUMO disagree on {key:?}"
            );
            if let Some(count) = lane_count(edge) {
                let index: usize = index.parse().unwrap();
                assert!(
                    index < count,
                    "{policy}: {key:?} on lane {index} of {edge} ({count} lanes)"
                );
                checked += 1;
                on_the_narrow_edge += usize::from(edge == "northeast");
            }
        }
        assert!(
            checked * 2 > rows.len(),
            "{policy}: only {checked} of {} rows matched SUMO's",
            rows.len()
        );
        assert!(
            on_the_narrow_edge > 0,
            "{policy}: no UAV reached the 3-lane edge"
        );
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

/// The `stations` list of `skylane channel` on `scenario` (no fading; positions matter
/// only for the links, which these tests do not read).
fn probe_stations(scenario: &Path, positions: &Path) -> Vec<serde_json::Value> {
    let probe: serde_json::Value = serde_json::from_str(&ok(&skylane(&[
        "channel",
        "--scenario",
        scenario.to_str().unwrap(),
        "--positions",
        positions.to_str().unwrap(),
        "--no-fading",
    ])))
    .unwrap();
    probe["stations"].as_array().unwrap().clone()
}

/// Ground distance from every UAV row of `steps.csv` to its nearest TBS of the probe.
fn nearest_station_distances(scenario: &Path, steps: &Path, dir: &Path) -> Vec<f64> {
    let (header, rows) = read_csv(steps);
    let (x, y) = (column(&header, "x"), column(&header, "y"));
    let positions = dir.join("positions.csv");
    let mut text = String::from("uav,x,y,z\n");
    for (n, row) in rows.iter().enumerate() {
        text.push_str(&format!("p{n},{},{},100\n", &row[x], &row[y]));
    }
    std::fs::write(&positions, text).unwrap();
    let stations: Vec<(f64, f64)> = probe_stations(scenario, &positions)
        .iter()
        .filter(|s| s["kind"] == "TBS")
        .map(|s| (s["x"].as_f64().unwrap(), s["y"].as_f64().unwrap()))
        .collect();
    rows.iter()
        .map(|row| {
            let (ux, uy): (f64, f64) = (row[x].parse().unwrap(), row[y].parse().unwrap());
            stations
                .iter()
                .map(|(sx, sy)| (sx - ux).hypot(sy - uy))
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// Runs `rule` and `random` on a user's scenario and checks what every user network must
/// give: complete traces of UAVs only, altitudes from the table, and stations that follow
/// the roads (median distance to the nearest TBS at most 1.5x the spacing along them).
fn check_user_network(dir: &Path, scenario: &Path, road_length_m: f64) {
    let altitudes = [50.0, 75.0, 100.0, 125.0, 150.0];
    for policy in ["rule", "random"] {
        let out = dir.join(policy);
        run_policy(scenario, policy, &out);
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
            assert_eq!(row[z].parse::<f64>().unwrap(), altitudes[lane]);
        }
        let mut distances = nearest_station_distances(scenario, &out.join("steps.csv"), dir);
        distances.sort_by(f64::total_cmp);
        let median = distances[distances.len() / 2];
        // 10 stations, the default.
        let spacing = road_length_m / 10.0;
        eprintln!(
            "{policy}: median UAV-to-nearest-TBS distance {median:.0} m, spacing {spacing:.0} m"
        );
        assert!(
            median <= 1.5 * spacing,
            "median distance to the nearest TBS {median:.0} m > 1.5 x {spacing:.0} m"
        );
    }
}

#[test]
fn stations_follow_a_bent_road() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = bent_road(dir.path(), (4, 3), None);
    check_user_network(dir.path(), &scenario, 3300.0);
}

#[test]
fn a_merge_of_two_roads_works() {
    let dir = tempfile::tempdir().unwrap();
    let nodes = r#"<node id="w" x="0" y="0"/><node id="s" x="800" y="-600"/><node id="j" x="1000" y="0"/><node id="e" x="2500" y="0"/>"#;
    let edges = r#"<edge id="west" from="w" to="j" numLanes="3" speed="20"/><edge id="south" from="s" to="j" numLanes="2" speed="20"/><edge id="east" from="j" to="e" numLanes="4" speed="20"/>"#;
    let scenario = user_scenario(dir.path(), nodes, edges, None);
    check_user_network(dir.path(), &scenario, 1000.0 + 632.5 + 1500.0);
}

#[test]
fn a_road_running_south_to_north_works() {
    let dir = tempfile::tempdir().unwrap();
    let nodes = r#"<node id="s" x="500" y="-1000"/><node id="m" x="500" y="500"/><node id="n" x="500" y="2000"/>"#;
    let edges = r#"<edge id="up" from="s" to="m" numLanes="5" speed="20"/><edge id="on" from="m" to="n" numLanes="5" speed="20"/>"#;
    let scenario = user_scenario(dir.path(), nodes, edges, None);
    check_user_network(dir.path(), &scenario, 3000.0);
}

#[test]
fn a_list_layout_needs_positions_and_positions_need_a_list() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = bent_road(dir.path(), (2, 2), None);
    let mut text = std::fs::read_to_string(&scenario).unwrap();
    text.push_str("\n[channel]\ntbs_layout = \"list\"\n");
    std::fs::write(&scenario, &text).unwrap();
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(line.contains("tbs_positions"), "{line}");
    let text = text.replace(
        "tbs_layout = \"list\"",
        "tbs_layout = \"uniform\"\ntbs_positions = [[0.0, 0.0]]",
    );
    std::fs::write(&scenario, text).unwrap();
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(
        line.contains("tbs_positions") && line.contains("uniform"),
        "{line}"
    );
}

#[test]
fn stations_from_pois_sit_where_the_file_puts_them() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = bent_road(dir.path(), (2, 2), None);
    std::fs::write(
        dir.path().join("stations.add.xml"),
        r#"<additional>
          <poi id="a" type="tbs" x="10.5" y="200.25"><param key="height" value="30"/><param key="azimuth" value="45"/><param key="power" value="43"/></poi>
          <poi id="tree" type="tree" x="1" y="1"/>
          <poi id="b" type="tbs" x="600" y="1900"/>
        </additional>"#,
    )
    .unwrap();
    let mut text = std::fs::read_to_string(&scenario).unwrap();
    text.push_str("\n[channel]\ntbs_layout = \"pois\"\ntbs_poi_file = \"stations.add.xml\"\n");
    std::fs::write(&scenario, &text).unwrap();
    let positions = dir.path().join("positions.csv");
    std::fs::write(&positions, "uav,x,y,z\nu,0,0,100\n").unwrap();
    let stations = probe_stations(&scenario, &positions);
    let tbs: Vec<&serde_json::Value> = stations.iter().filter(|s| s["kind"] == "TBS").collect();
    assert_eq!(tbs.len(), 2, "the tree is not a station: {stations:?}");
    assert_eq!(
        (tbs[0]["x"].as_f64(), tbs[0]["y"].as_f64()),
        (Some(10.5), Some(200.25))
    );
    assert_eq!(tbs[0]["z"], 30.0);
    assert_eq!(tbs[0]["tx_power_dbm"], 43.0);
    assert_eq!(
        (tbs[1]["x"].as_f64(), tbs[1]["y"].as_f64()),
        (Some(600.0), Some(1900.0))
    );
    assert_eq!(tbs[1]["z"], 25.0, "tbs_height_m where the POI gives none");

    std::fs::write(
        dir.path().join("stations.add.xml"),
        r#"<additional><poi id="tree" type="tree" x="1" y="1"/></additional>"#,
    )
    .unwrap();
    let line = user_error(&skylane(&["run", "--scenario", scenario.to_str().unwrap()]));
    assert!(
        line.contains("stations.add.xml") && line.contains("type=\"tbs\""),
        "{line}"
    );
}
