//! The libsumo-cpp backend (libsumo's C++ library through bridge/cpp/skylane_sumo.cpp)
//! against the Python module's: the same scenario and commands give the same states,
//! events and errors, to the bit. Each backend holds one simulation per process, so they
//! run one after the other in one test function.

use std::path::Path;

use bridge::{
    LaneChangeMode, LibsumoCppSim, LibsumoSim, SimError, SpeedMode, StepEvents, TrafficSim,
    VehicleState,
};

mod common;

fn args(uavs: usize) -> Vec<String> {
    let extra = [
        "--collision.action",
        "remove",
        "--no-warnings",
        "true",
        "--seed",
        "5",
    ];
    common::parade_args(uavs, &extra)
}

/// Everything a backend reported while flying 40 UAVs for 60 decisions of 10 steps, the
/// UAVs told to change lanes and speeds so that some of them collide.
#[derive(Debug, PartialEq)]
struct Flight {
    states: Vec<Vec<VehicleState>>,
    departed: Vec<String>,
    arrived: Vec<String>,
    collisions: Vec<String>,
    facts: Vec<String>,
    errors: Vec<String>,
}

fn fly(sim: &mut dyn TrafficSim) -> Flight {
    sim.start(&args(40)).unwrap();
    // A reload, as every episode after the first makes one.
    sim.start(&args(40)).unwrap();
    let mut events = StepEvents::default();
    sim.step(&mut events).unwrap();
    sim.refresh_vehicles(&mut events).unwrap();
    let ids = events.departed.clone();
    let mut flight = Flight {
        states: Vec::new(),
        departed: ids.clone(),
        arrived: Vec::new(),
        collisions: Vec::new(),
        facts: facts(sim, &ids[0]),
        errors: errors(sim),
    };
    for id in &ids {
        sim.track(id, 150.0).unwrap();
        sim.set_speed_mode(id, SpeedMode::PHYSICS_ONLY).unwrap();
        sim.set_lane_change_mode(id, LaneChangeMode::CONTROLLER_ONLY)
            .unwrap();
    }
    for decision in 0..60 {
        command(sim, &flight.states, decision);
        for _ in 0..10 {
            sim.step(&mut events).unwrap();
        }
        events.departed.clear();
        sim.refresh_vehicles(&mut events).unwrap();
        let alive: Vec<String> = ids
            .iter()
            .filter(|id| !events.arrived.contains(id))
            .cloned()
            .collect();
        let mut states = Vec::new();
        sim.read_states(&alive, 150.0, &mut states).unwrap();
        flight.states.push(states);
    }
    flight.arrived = events.arrived.clone();
    flight.arrived.sort();
    flight.collisions = events.collisions.iter().map(|c| format!("{c:?}")).collect();
    sim.close();
    flight
}

/// Speeds and lane changes that depend on the last states read, as a policy's would.
fn command(sim: &mut dyn TrafficSim, history: &[Vec<VehicleState>], decision: usize) {
    let Some(states) = history.last() else {
        return;
    };
    for (k, state) in states.iter().enumerate() {
        let speed = 5.0 + ((k + decision) % 4) as f64 * 5.0;
        sim.set_speed(&state.id, speed).unwrap();
        if (k + decision).is_multiple_of(7) {
            let lane = (state.lane_index + 1) % 5;
            sim.change_lane(&state.id, lane, 1.0).unwrap();
        }
    }
    if decision == 30 {
        let last = &states[states.len() - 1].id;
        sim.set_max_speed(last, 12.0).unwrap();
        sim.remove(&states[0].id).unwrap();
    }
}

/// What a run reads once: SUMO's version, the network, a vType, a lane's edge.
fn facts(sim: &mut dyn TrafficSim, id: &str) -> Vec<String> {
    let vtype = sim.vehicle_type(id).unwrap();
    let lane = {
        let mut states = Vec::new();
        sim.read_states(&[id.to_string()], 150.0, &mut states)
            .unwrap();
        states[0].lane_id.clone()
    };
    vec![
        sim.version().unwrap(),
        format!("{:?}", sim.net_boundary().unwrap()),
        format!("{:?}", sim.type_limits(&vtype).unwrap()),
        format!("{}", sim.lane_count(&lane).unwrap()),
        format!("{}", sim.speed(id).unwrap()),
        format!("{}", sim.time().unwrap()),
        vtype,
    ]
}

/// SUMO's errors for a vehicle and a vType that do not exist.
fn errors(sim: &mut dyn TrafficSim) -> Vec<String> {
    vec![
        sim.speed("no-such-uav").unwrap_err().to_string(),
        sim.set_speed("no-such-uav", 3.0).unwrap_err().to_string(),
        sim.type_limits("no-such-type").unwrap_err().to_string(),
    ]
}

/// A start on a missing configuration fails with SUMO's message, and a later start works.
fn broken_start(sim: &mut dyn TrafficSim) -> String {
    let err = sim.start(&["-c".to_string(), "/nonexistent/x.sumocfg".to_string()]);
    let message = err.unwrap_err().to_string();
    assert!(
        matches!(sim.time(), Err(SimError::NotStarted)),
        "closed after a failed start"
    );
    sim.start(&args(5)).unwrap();
    sim.close();
    message
}

#[test]
fn the_cpp_library_flies_what_the_python_module_flies() {
    let (python, python_broken) = {
        let mut sim = LibsumoSim::new().expect("libsumo from the project venv");
        let broken = broken_start(&mut sim);
        (fly(&mut sim), broken)
    };
    let mut sim = LibsumoCppSim::new().expect("the C interface that scripts/setup.sh builds");
    assert!(
        matches!(LibsumoCppSim::new(), Err(SimError::AlreadyOpen)),
        "one per process"
    );
    let cpp_broken = broken_start(&mut sim);
    let cpp = fly(&mut sim);
    assert_eq!(cpp_broken, python_broken);
    assert!(cpp_broken.contains("x.sumocfg"), "{cpp_broken}");
    assert_eq!(cpp.facts, python.facts);
    assert_eq!(cpp.errors, python.errors);
    assert!(
        cpp.errors
            .iter()
            .all(|e| e.starts_with("SUMO: ") && !e.contains('\n')),
        "{:?}",
        cpp.errors
    );
    assert_eq!(cpp.departed, python.departed);
    assert!(
        !cpp.collisions.is_empty(),
        "the commands make some UAVs collide"
    );
    assert_eq!(cpp.collisions, python.collisions);
    assert_eq!(cpp.arrived, python.arrived);
    assert_eq!(cpp.states.len(), 60);
    for (decision, (c, p)) in cpp.states.iter().zip(&python.states).enumerate() {
        assert_eq!(c, p, "decision {decision}");
    }
    assert!(
        cpp.states.iter().flatten().any(|s| s.leader.is_some()),
        "some UAV has a leader"
    );
}

#[test]
fn a_missing_c_interface_is_one_line_naming_its_path_and_setup() {
    let path = Path::new("/nonexistent/libskylane_sumo.so");
    let err = LibsumoCppSim::from_library(path)
        .err()
        .expect("no library there");
    let message = err.to_string();
    assert!(matches!(err, SimError::Environment(_)), "{message}");
    assert!(
        message.contains("/nonexistent/libskylane_sumo.so"),
        "{message}"
    );
    assert!(message.contains("scripts/setup.sh"), "{message}");
    assert!(!message.contains('\n'), "{message}");
}
