//! The libsumo backend against the real bundled scenario. libsumo holds one simulation
//! per process, so everything runs in one test function, in order.

use bridge::{LaneChangeMode, LibsumoSim, SimError, SpeedMode, StepEvents, TrafficSim};

mod common;

fn scenario_args(extra: &[&str]) -> Vec<String> {
    common::parade_args(10, &[&["--collision.action", "remove"], extra].concat())
}

#[test]
fn libsumo_backend_end_to_end() {
    let mut sim = LibsumoSim::new().expect("libsumo from the project venv");
    assert!(
        matches!(LibsumoSim::new(), Err(SimError::AlreadyOpen)),
        "one per process"
    );

    sim.start(&scenario_args(&[])).unwrap();
    let mut events = StepEvents::default();
    sim.step(&mut events).unwrap();
    sim.refresh_vehicles(&mut events).unwrap();
    assert_eq!(events.departed.len(), 10, "all ten UAVs depart at t=0");
    let all = events.departed.clone();
    assert_eq!(sim.vehicle_type(&events.departed[0]).unwrap(), "uav");
    assert_eq!(sim.lane_count("corridor_0").unwrap(), 5);
    let [x0, _, x1, _] = sim.net_boundary().unwrap();
    assert!((x1 - x0 - 3000.0).abs() < 1.0);

    // A commanded speed is reached within the vType's acceleration (2.5 m/s^2).
    let id = events.departed[0].clone();
    let mut states = Vec::new();
    sim.read_states(std::slice::from_ref(&id), 200.0, &mut states)
        .unwrap();
    let v0 = states[0].speed;
    sim.set_speed_mode(&id, SpeedMode::PHYSICS_ONLY).unwrap();
    sim.set_lane_change_mode(&id, LaneChangeMode::CONTROLLER_ONLY)
        .unwrap();
    sim.set_speed(&id, 20.0).unwrap();
    let lane_before = states[0].lane_index;
    let target_lane = if lane_before < 4 {
        lane_before + 1
    } else {
        lane_before - 1
    };
    sim.change_lane(&id, target_lane, 1.0).unwrap();
    events.clear();
    for _ in 0..10 {
        sim.step(&mut events).unwrap();
    }
    sim.read_states(std::slice::from_ref(&id), 200.0, &mut states)
        .unwrap();
    let gained = states[0].speed - v0;
    assert!(
        gained > 0.5 && gained <= 2.5 * 1.0 + 1e-3,
        "accel-limited: gained {gained}"
    );
    assert_eq!(states[0].lane_index, target_lane);
    assert!(
        (sim.time().unwrap() - 1.1).abs() < 1e-9,
        "11 steps of 0.1 s"
    );

    // The batched read (the default) and the per-getter read give the same states,
    // leaders present and absent alike.
    let (mut batched, mut per_getter) = (Vec::new(), Vec::new());
    sim.read_states(&all, 200.0, &mut batched).unwrap();
    sim.set_per_getter_reads(true);
    sim.read_states(&all, 200.0, &mut per_getter).unwrap();
    sim.set_per_getter_reads(false);
    assert_eq!(batched.len(), 10);
    assert_eq!(batched, per_getter);
    assert!(
        batched.iter().any(|s| s.leader.is_some()),
        "some UAV leads another"
    );
    assert!(
        batched.iter().any(|s| s.leader.is_none()),
        "the front UAV has no leader"
    );

    // Reloading for a new episode starts from t=0 again.
    sim.start(&scenario_args(&["--seed", "3"])).unwrap();
    assert_eq!(sim.time().unwrap(), 0.0);

    // SUMO's own message comes through, and the backend is usable afterwards.
    let err = sim
        .start(&["-c".into(), "/nonexistent.sumocfg".into()])
        .unwrap_err();
    assert!(err.to_string().contains("nonexistent.sumocfg"), "{err}");
    sim.start(&scenario_args(&[])).unwrap();
    sim.step(&mut events).unwrap();

    drop(sim);
    LibsumoSim::new().expect("released on drop");
}
