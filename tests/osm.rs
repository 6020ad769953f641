//! The bundled OpenStreetMap scenario (`sumo-scenarios/osm-a10-motorway/`: the A10
//! motorway at an interchange, cut from SUMO's own OSM network) on real SUMO: `run`,
//! `coverage` and `eval` work on it, and the median distance from a UAV to its nearest
//! station is measured and printed (`cargo test --test osm -- --nocapture`), the number
//! the scenario's README quotes.

mod common;

use std::path::{Path, PathBuf};

use common::*;

/// The scenario's folder.
fn scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo-scenarios/osm-a10-motorway")
}

/// The scenario's lane altitudes (`[motion] lane_altitudes_m`), lane 0 first.
const ALTITUDES: [f64; 4] = [50.0, 75.0, 100.0, 125.0];

/// The ground positions of the scenario's terrestrial stations, from `skylane channel`.
fn stations(dir: &Path) -> Vec<(f64, f64)> {
    let positions = dir.join("one-uav.csv");
    std::fs::write(&positions, "uav,x,y,z\nu,1500,2500,100\n").unwrap();
    let probe: serde_json::Value = serde_json::from_str(&ok(&skylane(&[
        "channel",
        "--scenario",
        scenario().to_str().unwrap(),
        "--positions",
        positions.to_str().unwrap(),
        "--no-fading",
    ])))
    .unwrap();
    probe["stations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["kind"] == "TBS")
        .map(|s| (s["x"].as_f64().unwrap(), s["y"].as_f64().unwrap()))
        .collect()
}

/// The median ground distance from every UAV row of `steps` to its nearest station.
fn median_nearest_station_m(steps: &Path, stations: &[(f64, f64)]) -> f64 {
    let (header, rows) = read_csv(steps);
    let (x, y) = (column(&header, "x"), column(&header, "y"));
    let mut distances: Vec<f64> = rows
        .iter()
        .map(|row| {
            let (ux, uy): (f64, f64) = (row[x].parse().unwrap(), row[y].parse().unwrap());
            stations
                .iter()
                .map(|(sx, sy)| (sx - ux).hypot(sy - uy))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    distances.sort_by(f64::total_cmp);
    distances[distances.len() / 2]
}

#[test]
fn rule_flies_the_motorway_through_the_interchange() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rule");
    ok(&skylane(&[
        "run",
        "--scenario",
        scenario().to_str().unwrap(),
        "--policy",
        "rule",
        "--episodes",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]));
    let (header, episodes) = read_csv(&out.join("episodes.csv"));
    assert_eq!(episodes.len(), 3, "one row per episode");
    for episode in &episodes {
        assert_eq!(&episode[column(&header, "steps")], "90", "{episode:?}");
        assert_eq!(&episode[column(&header, "collisions")], "0", "{episode:?}");
    }
    let (header, rows) = read_csv(&out.join("steps.csv"));
    let (lane, z) = (column(&header, "lane"), column(&header, "z"));
    for row in &rows {
        let lane: usize = row[lane].parse().unwrap();
        assert_eq!(row[z].parse::<f64>().unwrap(), ALTITUDES[lane], "{row:?}");
    }
    // Lane 3 exists only on the 4-lane stretches at the ramps: UAVs got there.
    assert!(
        rows.iter().any(|r| r[z].parse::<f64>().unwrap() == 125.0),
        "no UAV reached the interchange's 4-lane stretches"
    );
    let stations = stations(dir.path());
    assert_eq!(stations.len(), 10);
    let median = median_nearest_station_m(&out.join("steps.csv"), &stations);
    eprintln!(
        "osm-a10-motorway, rule, 3 episodes of 90 steps, {} UAV-steps: median UAV-to-nearest-TBS \
         ground distance {median:.0} m",
        rows.len()
    );
    // 10 stations along 6.7 km of carriageways and ramps: 669 m apart along the roads.
    assert!(
        median <= 1.5 * 669.0,
        "median distance to the nearest TBS {median:.0} m"
    );
}

#[test]
fn coverage_maps_the_motorway() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("coverage");
    let stdout = ok(&skylane(&[
        "coverage",
        "--scenario",
        scenario().to_str().unwrap(),
        "--cell",
        "50",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(stdout.contains("coverage.png"), "{stdout}");
    assert!(std::fs::metadata(out.join("coverage.png")).unwrap().len() > 10_000);
    let (header, cells) = read_csv(&out.join("coverage.csv"));
    let best = column(&header, "best_tbs_sinr_db");
    assert!(
        cells.iter().any(|c| c[best].parse::<f64>().unwrap() > 0.0),
        "no cell with a positive best TBS SINR"
    );
}

#[test]
fn eval_draws_5_and_10_uavs_on_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eval");
    ok(&skylane(&[
        "eval",
        "--scenario",
        scenario().to_str().unwrap(),
        "--policies",
        "rule",
        "--uavs",
        "5,10",
        "--stations",
        "10",
        "--episodes",
        "1",
        "--seeds",
        "1",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&out.join("eval.csv"));
    let uavs: Vec<&str> = rows.iter().map(|r| &r[column(&header, "uavs")]).collect();
    assert_eq!(uavs, ["5", "10"], "one episode per density");
    for row in &rows {
        assert_eq!(&row[column(&header, "steps")], "90", "{row:?}");
    }
}
