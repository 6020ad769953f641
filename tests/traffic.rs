//! Drawn demand against real SUMO: traffic that varies from seed to seed, UAVs that must
//! interact, the UAV count as a parameter of any network, and the refusals of a start
//! zone or a route that cannot work.

mod common;

use std::path::Path;

use common::*;

/// Seeds per density in the spread and interaction checks.
const SEEDS: &str = "30";

/// Runs `policy` for `episodes` episodes (seeds 42, 43, ...) at `uavs`; returns the run
/// directory's episodes.csv and steps.csv.
fn run(dir: &Path, policy: &str, uavs: usize, episodes: &str) -> (Table, Table) {
    let out = dir.join(format!("{policy}-{uavs}"));
    ok(&skylane(&[
        "run",
        "--policy",
        policy,
        "--uavs",
        &uavs.to_string(),
        "--episodes",
        episodes,
        "--out",
        out.to_str().unwrap(),
    ]));
    (
        Table::read(&out.join("episodes.csv")),
        Table::read(&out.join("steps.csv")),
    )
}

/// A CSV file by column name.
struct Table {
    header: Vec<String>,
    rows: Vec<csv::StringRecord>,
}

impl Table {
    fn read(path: &Path) -> Table {
        let (header, rows) = read_csv(path);
        Table { header, rows }
    }

    fn numbers(&self, name: &str) -> Vec<f64> {
        let at = column(&self.header, name);
        self.rows.iter().map(|r| r[at].parse().unwrap()).collect()
    }

    fn texts(&self, name: &str) -> Vec<String> {
        let at = column(&self.header, name);
        self.rows.iter().map(|r| r[at].to_string()).collect()
    }
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

fn std_dev(values: &[f64]) -> f64 {
    let m = mean(values);
    (values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / values.len() as f64).sqrt()
}

/// Lane changes seen in steps.csv: a UAV's lane differing from its lane a step before.
fn observed_lane_changes(steps: &Table) -> usize {
    let (episode, uav, lane) = (
        steps.texts("episode"),
        steps.texts("uav"),
        steps.texts("lane"),
    );
    let mut last = std::collections::HashMap::new();
    let mut changes = 0;
    for n in 0..steps.rows.len() {
        let key = (&episode[n], &uav[n]);
        if last
            .insert(key, &lane[n])
            .is_some_and(|before| before != &lane[n])
        {
            changes += 1;
        }
    }
    changes
}

#[test]
fn one_seed_gives_byte_identical_traces_and_two_seeds_differ_from_the_first_step() {
    let dir = tempfile::tempdir().unwrap();
    let traces = |name: &str, seed: &str| -> String {
        let out = dir.path().join(name);
        ok(&skylane(&[
            "run",
            "--policy",
            "rule",
            "--uavs",
            "40",
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
        ]));
        std::fs::read_to_string(out.join("steps.csv")).unwrap()
    };
    let (first, again, other) = (traces("a", "7"), traces("b", "7"), traces("c", "8"));
    assert_eq!(first, again, "one seed, one traffic");
    // Each UAV's place, lane and speed at step 0: the traffic alone, not the radio columns,
    // which the seed's fading and station layout change whatever the traffic does.
    let start = |text: &str| -> std::collections::BTreeMap<String, [String; 4]> {
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
        let at = |name| column(&header, name);
        reader
            .records()
            .map(|r| r.unwrap())
            .filter(|r| &r[at("episode")] == "0" && &r[at("step")] == "0")
            .map(|r| {
                let traffic = ["x", "y", "lane", "speed"].map(|c| r[at(c)].to_string());
                (r[at("uav")].to_string(), traffic)
            })
            .collect()
    };
    let (first, other) = (start(&first), start(&other));
    assert_eq!(first.len(), 40, "all 40 UAVs depart at t = 0");
    assert_eq!(
        first.keys().collect::<Vec<_>>(),
        other.keys().collect::<Vec<_>>()
    );
    let same: Vec<&String> = first
        .keys()
        .filter(|uav| first[*uav] == other[*uav])
        .collect();
    assert!(
        same.is_empty(),
        "another seed starts these UAVs where the first did: {same:?}"
    );
}

#[test]
fn the_transport_reward_varies_over_seeds_at_every_density() {
    let dir = tempfile::tempdir().unwrap();
    for policy in ["sumo", "rule"] {
        for uavs in [5, 10, 20, 30, 40] {
            let (episodes, _) = run(dir.path(), policy, uavs, SEEDS);
            let spread = std_dev(&episodes.numbers("transport_reward"));
            eprintln!(
                "{policy} at {uavs} UAVs: transport reward sd {spread:.3} over {SEEDS} seeds"
            );
            assert!(
                spread > 0.0,
                "{policy} at {uavs} UAVs: one traffic for every seed"
            );
        }
    }
}

#[test]
fn density_makes_uavs_interact() {
    let dir = tempfile::tempdir().unwrap();
    for uavs in [20, 30, 40] {
        let (_, steps) = run(dir.path(), "rule", uavs, SEEDS);
        let changes = observed_lane_changes(&steps);
        eprintln!("rule at {uavs} UAVs: {changes} lane changes over {SEEDS} episodes");
        assert!(changes > 0, "rule overtakes slower UAVs at {uavs} UAVs");
    }
    let speed = |uavs| mean(&run(dir.path(), "sumo", uavs, SEEDS).0.numbers("mean_speed"));
    let (sparse, dense) = (speed(5), speed(40));
    eprintln!("sumo mean speed: {sparse:.2} m/s at 5 UAVs, {dense:.2} at 40");
    assert!(dense < sparse, "congestion slows SUMO's own models down");
    let collided = |uavs| {
        let (episodes, _) = run(dir.path(), "random", uavs, SEEDS);
        let hit = episodes
            .numbers("collisions")
            .iter()
            .filter(|&&c| c > 0.0)
            .count();
        hit as f64 / episodes.rows.len() as f64
    };
    let (sparse, dense) = (collided(5), collided(40));
    eprintln!("random: episodes with a collision {sparse:.2} at 5 UAVs, {dense:.2} at 40");
    assert!(
        dense > sparse,
        "random collides more often in dense traffic"
    );
}

/// A road of three edges made with netconvert from a few nodes, and a scenario that says
/// nothing of its demand.
fn netconvert_scenario(dir: &Path) -> std::path::PathBuf {
    std::fs::write(
        dir.join("road.nod.xml"),
        r#"<nodes><node id="a" x="0" y="0"/><node id="b" x="900" y="0"/>
           <node id="c" x="1600" y="500"/><node id="d" x="2400" y="500"/></nodes>"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("road.edg.xml"),
        r#"<edges><edge id="ab" from="a" to="b" numLanes="3" speed="20"/>
           <edge id="bc" from="b" to="c" numLanes="3" speed="20"/>
           <edge id="cd" from="c" to="d" numLanes="2" speed="20"/></edges>"#,
    )
    .unwrap();
    let netconvert = venv_python().with_file_name("netconvert");
    let made = std::process::Command::new(netconvert)
        .current_dir(dir)
        .args([
            "-n",
            "road.nod.xml",
            "-e",
            "road.edg.xml",
            "-o",
            "road.net.xml",
        ])
        .args(["--no-warnings"])
        .output()
        .expect("the venv's netconvert runs");
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    std::fs::write(
        dir.join("road.sumocfg"),
        r#"<configuration><input><net-file value="road.net.xml"/></input></configuration>"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("scenario.toml"),
        "[sumo]\nconfig = \"road.sumocfg\"\n",
    )
    .unwrap();
    dir.to_path_buf()
}

#[test]
fn eval_sweeps_density_on_a_netconvert_network_without_demand_files() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = netconvert_scenario(dir.path());
    let out = dir.path().join("eval");
    ok(&skylane(&[
        "eval",
        "--scenario",
        scenario.to_str().unwrap(),
        "--uavs",
        "5,10",
        "--policies",
        "rule",
        "--stations",
        "5",
        "--episodes",
        "2",
        "--seeds",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]));
    let eval = Table::read(&out.join("eval.csv"));
    let mut counts: Vec<f64> = eval.numbers("uavs");
    counts.dedup();
    assert_eq!(counts, [5.0, 10.0], "the UAV counts asked for");
    // The longest route runs over all three edges.
    let demand = dir.path().join("demand.rou.xml");
    ok(&skylane(&[
        "demand",
        "--scenario",
        scenario.to_str().unwrap(),
        "--uavs",
        "3",
        "--out",
        demand.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&demand).unwrap();
    assert!(text.contains("edges=\"ab bc cd\""), "{text}");
}

#[test]
fn background_vehicles_fly_among_the_uavs_and_only_the_uavs_are_controlled() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(dir.path(), &[("background = 0 ", "background = 15 ")]);
    let out = dir.path().join("out");
    ok(&skylane(&[
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--policy",
        "rule",
        "--uavs",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]));
    let steps = Table::read(&out.join("steps.csv"));
    let mut uavs = steps.texts("uav");
    uavs.sort();
    uavs.dedup();
    assert_eq!(uavs, ["uav0", "uav1", "uav2", "uav3", "uav4"]);
    let demand = dir.path().join("demand.rou.xml");
    ok(&skylane(&[
        "demand",
        "--scenario",
        scenario.to_str().unwrap(),
        "--uavs",
        "5",
        "--out",
        demand.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&demand).unwrap();
    assert_eq!(text.matches("type=\"background\"").count(), 15, "{text}");
}

#[test]
fn a_start_zone_too_short_and_a_route_that_does_not_exist_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let packed = scenario_copy(
        dir.path(),
        &[("start_zone_m = 600.0", "start_zone_m = 30.0")],
    );
    let line = user_error(&skylane(&[
        "run",
        "--scenario",
        packed.to_str().unwrap(),
        "--uavs",
        "40",
    ]));
    assert!(line.contains("demand.start_zone_m"), "{line}");
    let lost = scenario_copy(
        &dir.path().join("lost"),
        &[(
            "# routes = [[\"corridor\"]]",
            "routes = [[\"corridor\", \"nowhere\"]]",
        )],
    );
    let line = user_error(&skylane(&["run", "--scenario", lost.to_str().unwrap()]));
    assert!(
        line.contains("demand.routes[0]") && line.contains("'nowhere'"),
        "{line}"
    );
    let both = user_error(&skylane(&[
        "run",
        "--uavs",
        "5",
        "--demand",
        parade_demand(5).to_str().unwrap(),
    ]));
    assert!(both.contains("--uavs"), "{both}");
}
