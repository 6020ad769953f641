//! The TraCI backend (subscriptions over TCP) reads exactly what libsumo (its batched read
//! of the getters) reads for the same scenario and commands.

use std::time::{Duration, Instant};

use bridge::{LibsumoSim, SimError, SpeedMode, StepEvents, TraciSim, TrafficSim, VehicleState};

mod common;

fn args() -> Vec<String> {
    common::parade_args(10, &["--seed", "5"])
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

/// The pid of this process's SUMO child whose command line holds `marker`.
fn sumo_child_with(marker: &str) -> u32 {
    let mut pids = Vec::new();
    for task in std::fs::read_dir("/proc/self/task").unwrap() {
        let children = std::fs::read_to_string(task.unwrap().path().join("children"));
        pids.extend(
            children
                .unwrap_or_default()
                .split_whitespace()
                .filter_map(|pid| pid.parse::<u32>().ok()),
        );
    }
    pids.into_iter()
        .find(|pid| {
            std::fs::read(format!("/proc/{pid}/cmdline"))
                .map(|cmdline| String::from_utf8_lossy(&cmdline).contains(marker))
                .unwrap_or(false)
        })
        .expect("the SUMO child process")
}

#[test]
fn hung_sumo_times_out_and_is_killed_on_close() {
    // A seed no other test uses marks this test's SUMO among the process's children.
    let marker = "424242";
    let mut args = args();
    let seed = args.iter().position(|arg| arg == "--seed").unwrap() + 1;
    args[seed] = marker.to_string();
    let mut sim = TraciSim::new(false)
        .unwrap()
        .with_timeout(Duration::from_secs(2));
    sim.start(&args).unwrap();
    let mut events = StepEvents::default();
    sim.step(&mut events).unwrap();
    // A stopped process keeps its socket open but never answers: a hung SUMO.
    let pid = sumo_child_with(marker);
    let stopped = std::process::Command::new("sh")
        .args(["-c", &format!("kill -STOP {pid}")])
        .status()
        .unwrap();
    assert!(stopped.success());
    let asked = Instant::now();
    let err = sim.step(&mut events).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::NoAnswer {
                program: "sumo",
                ..
            }
        ),
        "{err}"
    );
    assert!(
        asked.elapsed() < Duration::from_secs(10),
        "{:?}",
        asked.elapsed()
    );
    let message = err.to_string();
    assert!(
        !message.contains('\n') && message.contains("did not answer within 2 s"),
        "{message}"
    );
    let closing = Instant::now();
    sim.close();
    assert!(closing.elapsed() < Duration::from_secs(5), "close waited");
    // Killed and reaped by close(), so its /proc entry is gone.
    assert!(
        !std::path::Path::new(&format!("/proc/{pid}")).exists(),
        "SUMO {pid} still exists after close"
    );
}
