//! The TraCI backend (subscriptions over TCP) reads exactly what libsumo (direct getters)
//! reads for the same scenario and commands.

use bridge::{LibsumoSim, SpeedMode, StepEvents, TraciSim, TrafficSim, VehicleState};

fn args() -> Vec<String> {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sumo-scenarios/aerial-highway"
    );
    [
        "-c",
        &format!("{dir}/aerial-highway.sumocfg"),
        "--route-files",
        &format!("{dir}/uavs-10.rou.xml"),
        "--step-length",
        "0.1",
        "--no-step-log",
        "true",
        "--seed",
        "5",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn drive(sim: &mut dyn TrafficSim) -> Vec<VehicleState> {
    sim.start(&args()).unwrap();
    let mut events = StepEvents::default();
    sim.step(&mut events).unwrap();
    sim.refresh_vehicles(&mut events).unwrap();
    let ids = events.departed.clone();
    for id in &ids {
        sim.track(id, 150.0).unwrap();
        sim.set_speed_mode(id, SpeedMode::PHYSICS_ONLY).unwrap();
        sim.set_speed(id, 18.0).unwrap();
    }
    for _ in 0..30 {
        sim.step(&mut events).unwrap();
    }
    let mut states = Vec::new();
    sim.read_states(&ids, 150.0, &mut states).unwrap();
    sim.close();
    states
}

#[test]
fn traci_subscriptions_match_libsumo_getters() {
    let via_traci = drive(&mut TraciSim::new(false).unwrap());
    let via_libsumo = drive(&mut LibsumoSim::new().unwrap());
    assert_eq!(via_traci.len(), 10);
    assert_eq!(via_traci, via_libsumo);
    assert!(
        via_traci.iter().any(|s| s.leader.is_some()),
        "some UAV has a leader"
    );
}
