//! `skylane channel` (link-budget probe) and `skylane coverage` on the bundled scenario.

mod common;

use common::*;

fn positions(dir: &std::path::Path, body: &str) -> std::path::PathBuf {
    let path = dir.join("positions.csv");
    std::fs::write(&path, format!("uav,x,y,z\n{body}")).unwrap();
    path
}

#[test]
fn probe_json_lists_stations_and_consistent_links() {
    let dir = tempfile::tempdir().unwrap();
    let p = positions(dir.path(), "a,500,-20,120\nb,1500,-20,50\n");
    let stdout = ok(&skylane(&[
        "channel",
        "--positions",
        p.to_str().unwrap(),
        "--no-fading",
    ]));
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let stations = json["stations"].as_array().unwrap();
    assert_eq!(
        stations.len(),
        11,
        "10 TBS from scenario.toml plus the HAPS"
    );
    assert_eq!(stations.iter().filter(|s| s["kind"] == "HAPS").count(), 1);
    for s in stations {
        for key in [
            "id",
            "x",
            "y",
            "z",
            "sector0_azimuth_deg",
            "downtilt_deg",
            "n_elements",
            "tx_power_dbm",
        ] {
            assert!(!s[key].is_null(), "station field {key}");
        }
    }
    let links = json["links"].as_array().unwrap();
    assert_eq!(links.len(), 2 * 11, "one row per uav x station");
    for link in links {
        let f = |k: &str| link[k].as_f64().unwrap_or_else(|| panic!("{k} in {link}"));
        let p_los = f("p_los");
        assert!((0.0..=1.0).contains(&p_los));
        if link["kind"] == "TBS" {
            // P = P_T + gain - L (eq. 8) with P_T = 40 dBm.
            let expected = 40.0 + f("gain_dbi") - f("path_loss_db");
            assert!((f("rx_power_dbm") - expected).abs() < 1e-9, "{link}");
            if link["uav"] == "a" {
                assert_eq!(p_los, 1.0, "above 100 m the link is always LoS");
            }
        } else {
            assert!(f("distance_m") > 19_000.0, "HAPS is 20 km up");
            assert!(f("rate_mbps") > 0.0);
        }
    }
    // --no-fading makes the probe deterministic.
    let again = ok(&skylane(&[
        "channel",
        "--positions",
        p.to_str().unwrap(),
        "--no-fading",
    ]));
    assert_eq!(stdout, again);
}

#[test]
fn probe_csv_and_bad_positions() {
    let dir = tempfile::tempdir().unwrap();
    let p = positions(dir.path(), "a,500,-20,100\n");
    let stdout = ok(&skylane(&[
        "channel",
        "--positions",
        p.to_str().unwrap(),
        "--format",
        "csv",
    ]));
    let mut lines = stdout.lines();
    assert_eq!(
        lines.next().unwrap(),
        "uav,station,kind,distance_m,elevation_deg,gain_dbi,p_los,path_loss_db,rx_power_dbm,sinr_db,rate_mbps"
    );
    assert_eq!(lines.count(), 11);

    let bad = positions(dir.path(), "a,500,-20,100\nb,nan,0,100\n");
    let line = user_error(&skylane(&["channel", "--positions", bad.to_str().unwrap()]));
    assert!(
        line.contains("positions.csv:3") && line.contains("not finite"),
        "{line}"
    );
    let garbled = positions(dir.path(), "a,500,-20\n");
    let line = user_error(&skylane(&[
        "channel",
        "--positions",
        garbled.to_str().unwrap(),
    ]));
    assert!(line.contains("positions.csv:2"), "{line}");
}

#[test]
fn radio_configuration_errors_surface_at_load() {
    let dir = tempfile::tempdir().unwrap();
    for (from, to, field) in [
        ("n_tbs = 10", "n_tbs = 0", "n_tbs"),
        ("quota_tbs = 3", "quota_tbs = 0", "quota_tbs"),
        (
            "tbs_tx_power_dbm = 40.0",
            "tbs_tx_power_dbm = -5.0",
            "tbs_tx_power_dbm",
        ),
        (
            "haps_capacity_mbps = 100.0",
            "haps_capacity_mbps = nan",
            "haps_capacity_mbps",
        ),
    ] {
        let scenario = scenario_copy(dir.path(), &[(from, to)]);
        let out = dir.path().join("never");
        let line = user_error(&skylane(&[
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]));
        assert!(line.contains(field), "{line}");
        assert!(
            !out.exists(),
            "nothing is written for a scenario rejected at load"
        );
    }
    let line = user_error(&skylane(&["run", "--stations", "0"]));
    assert!(line.contains("--stations"), "{line}");
}

#[test]
fn coverage_writes_png_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cov");
    ok(&skylane(&[
        "coverage",
        "--altitude",
        "100",
        "--cell",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]));
    let png = std::fs::read(out.join("coverage.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let (header, rows) = read_csv(&out.join("coverage.csv"));
    assert_eq!(
        header,
        [
            "x",
            "y",
            "z",
            "best_tbs_sinr_db",
            "haps_snr_db",
            "best_sinr_db"
        ]
    );
    // The network's extent (x 0..3000 m, y -36..-4 m) plus the 400 m margin on every side:
    // 3800 m / 100 m + 1 columns by 832 m / 100 m + 1 rows.
    assert_eq!(rows.len(), 39 * 9);
    for row in &rows {
        let v: Vec<f64> = (3..6).map(|i| row[i].parse().unwrap()).collect();
        assert!(v.iter().all(|x| x.is_finite()));
        assert_eq!(v[2], v[0].max(v[1]), "best station is the better layer");
    }
}

#[test]
fn a_layout_seed_keeps_the_stations_across_run_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let p = positions(dir.path(), "a,500,-20,120\n");
    let stations = |scenario: &str, seed: &str| {
        let stdout = ok(&skylane(&[
            "channel",
            "--scenario",
            scenario,
            "--positions",
            p.to_str().unwrap(),
            "--no-fading",
            "--seed",
            seed,
        ]));
        let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        json["stations"].clone()
    };
    let bundled = scenario_dir();
    let bundled = bundled.to_str().unwrap();
    let fixed = scenario_copy(
        dir.path(),
        &[(
            "tbs_lateral_band_m = 200.0",
            "tbs_layout_seed = 7\ntbs_lateral_band_m = 200.0",
        )],
    );
    let fixed = fixed.to_str().unwrap();
    assert_ne!(stations(bundled, "7"), stations(bundled, "8"));
    assert_eq!(stations(fixed, "8"), stations(bundled, "7"));

    // --layout-seed sets the same key for a run, and run.json records it.
    let out = dir.path().join("run");
    ok(&skylane(&[
        "run",
        "--policy",
        "rule",
        "--episodes",
        "1",
        "--seed",
        "9",
        "--layout-seed",
        "7",
        "--out",
        out.to_str().unwrap(),
    ]));
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["seed"], 9);
    assert_eq!(run["scenario"]["channel"]["tbs_layout_seed"], 7);
}
