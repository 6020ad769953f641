//! Unit tests of the pipeline's stages on a scripted simulation: termination, collision
//! handling, admission and the shield stage, each on constructed events with a real
//! radio engine. The end-to-end tests (`tests/`) run the same pipeline on real SUMO.

mod scripted;

use agents::{JointAction, Policy, TelecomAction, TransportAction};
use bridge::{LaneChangeMode, SpeedMode};
use channel::{RadioEngine, Roads};

use super::shield::Override;
use super::{EndReason, EpisodeRow, EpisodeRunner, HapsRow, StageTimes, StepRow, TraceSink};
use crate::scenario::{CollisionAction, EndOnCollision, Scenario, ShieldMode};
use crate::traffic::Traffic;
use scripted::{Command, ScriptedSim};

/// One UAV's row of a step, as far as these tests look.
#[derive(Clone, Debug, PartialEq)]
struct Row {
    step: u32,
    uav: String,
    action: TransportAction,
    chosen: TransportAction,
    shield: Override,
    collided: bool,
}

/// A sink that keeps what it is given.
#[derive(Default)]
struct Recorded {
    rows: Vec<Row>,
    haps_rows: usize,
    episodes: Vec<EpisodeRow>,
    steps_ended: u32,
}

impl Recorded {
    /// The UAVs with a row at `step`, in row order.
    fn uavs_at(&self, step: u32) -> Vec<&str> {
        self.rows
            .iter()
            .filter(|row| row.step == step)
            .map(|row| row.uav.as_str())
            .collect()
    }

    /// `uav`'s row at `step`.
    fn row(&self, step: u32, uav: &str) -> &Row {
        self.rows
            .iter()
            .find(|row| row.step == step && row.uav == uav)
            .unwrap_or_else(|| panic!("no row for {uav} at step {step}"))
    }
}

impl TraceSink for Recorded {
    fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
        self.rows.push(Row {
            step: row.step,
            uav: row.uav.to_string(),
            action: row.action,
            chosen: row.shield_chosen,
            shield: row.shield_override,
            collided: row.collided,
        });
        Ok(())
    }

    fn haps(&mut self, _row: &HapsRow<'_>) -> anyhow::Result<()> {
        self.haps_rows += 1;
        Ok(())
    }

    fn decision(&mut self, _: u64, _: u32, _: &agents::DecisionRecord) -> anyhow::Result<()> {
        Ok(())
    }

    fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
        self.episodes.push(row.clone());
        Ok(())
    }

    fn end_step(&mut self) -> anyhow::Result<()> {
        self.steps_ended += 1;
        Ok(())
    }
}

/// Every UAV takes the same joint action every step.
struct Always(TransportAction);

impl Policy for Always {
    fn name(&self) -> &str {
        "always"
    }

    fn decide(&mut self, observation: &agents::Observation) -> anyhow::Result<Vec<JointAction>> {
        let action = JointAction {
            transport: self.0,
            telecom: TelecomAction::T1,
        };
        Ok(vec![action; observation.uavs.len()])
    }
}

/// The default scenario, `steps` decision steps long (1 s each, ten 0.1 s SUMO steps).
fn scenario(steps: u32) -> Scenario {
    let mut scenario = Scenario::default();
    scenario.episode.steps = steps;
    scenario
}

/// A real radio engine over stations along a straight 3 km road.
fn radio(scenario: &Scenario) -> RadioEngine {
    let roads = Roads::new(
        &[vec![[0.0, 0.0], [3000.0, 0.0]]],
        ([0.0, -20.0], [3000.0, 20.0]),
    );
    let stations = channel::layout_stations(&scenario.channel, &roads, 1).unwrap();
    RadioEngine::new(scenario.channel.clone(), stations, 1).unwrap()
}

/// Plays one episode of `policy` on `sim`; returns its row and what was recorded.
fn play(scenario: &Scenario, sim: &mut ScriptedSim, policy: &mut dyn Policy) -> Recorded {
    let mut radio = radio(scenario);
    let mut sink = Recorded::default();
    let row = EpisodeRunner::new(scenario, &Traffic::Files, sim, &mut radio, &mut sink)
        .run(policy, 0, 7)
        .unwrap();
    assert_eq!(sink.episodes.len(), 1);
    assert_eq!(sink.episodes[0].steps, row.steps);
    sink
}

/// Two UAVs side by side and one ahead, all at 15 m/s, entering at t = 0.
fn three_uavs() -> ScriptedSim {
    ScriptedSim::new(0.1, 5)
        .depart(1, "uav0", "uav", 100.0, 0, 15.0)
        .depart(1, "uav1", "uav", 100.0, 1, 15.0)
        .depart(1, "uav2", "uav", 300.0, 2, 15.0)
}

// SUMO step 1 lets the t = 0 vehicles in; decision step k then runs SUMO steps
// 2 + 10k ..= 11 + 10k, so an event on SUMO step 25 happens during decision step 2.

#[test]
fn the_step_limit_ends_an_episode_whose_uavs_fly_on() {
    let scenario = scenario(4);
    let recorded = play(
        &scenario,
        &mut three_uavs(),
        &mut Always(TransportAction::Idle),
    );
    let episode = &recorded.episodes[0];
    assert_eq!(episode.end_reason, EndReason::StepLimit);
    assert_eq!((episode.steps, episode.uavs, episode.collisions), (4, 3, 0));
    assert_eq!(recorded.rows.len(), 12, "3 UAVs x 4 steps");
    assert_eq!(recorded.steps_ended, 4, "every step's rows made durable");
    assert_eq!(recorded.haps_rows, 4);
}

#[test]
fn the_first_collision_ends_the_episode_by_default() {
    let scenario = scenario(30);
    let mut sim = three_uavs().collide(25, "uav0", "uav1");
    let recorded = play(&scenario, &mut sim, &mut Always(TransportAction::Idle));
    let episode = &recorded.episodes[0];
    assert_eq!(episode.end_reason, EndReason::Collision);
    assert_eq!(episode.steps, 3);
    assert_eq!((episode.collisions, episode.collided_uavs), (1, 2));
    assert!((episode.collision_rate - 2.0 / 3.0).abs() < 1e-12);
    assert!(recorded.row(2, "uav0").collided && recorded.row(2, "uav1").collided);
    assert!(!recorded.row(2, "uav2").collided);
    assert!(
        !recorded.row(1, "uav0").collided,
        "only the step it happened in"
    );
}

#[test]
fn under_never_the_others_fly_on_and_under_all_the_last_collision_ends_it() {
    let mut scenario = scenario(5);
    scenario.episode.end_on_collision = EndOnCollision::Never;
    let mut sim = three_uavs().collide(25, "uav0", "uav1");
    let recorded = play(&scenario, &mut sim, &mut Always(TransportAction::Idle));
    let episode = &recorded.episodes[0];
    assert_eq!(
        (episode.end_reason, episode.steps),
        (EndReason::StepLimit, 5)
    );
    assert_eq!(episode.collided_uavs, 2);
    assert_eq!(recorded.uavs_at(3), ["uav2"], "the collided pair left");

    scenario.episode.end_on_collision = EndOnCollision::All;
    let mut sim = ScriptedSim::new(0.1, 5)
        .depart(1, "uav0", "uav", 100.0, 0, 15.0)
        .depart(1, "uav1", "uav", 100.0, 1, 15.0)
        .collide(25, "uav0", "uav1");
    let recorded = play(&scenario, &mut sim, &mut Always(TransportAction::Idle));
    let episode = &recorded.episodes[0];
    assert_eq!(
        (episode.end_reason, episode.steps),
        (EndReason::AllCollided, 3)
    );
}

#[test]
fn a_collision_repeated_under_warn_counts_once_and_skylane_removes_the_pair() {
    let mut scenario = scenario(6);
    scenario.sumo.collision_action = CollisionAction::Warn;
    scenario.episode.end_on_collision = EndOnCollision::Never;
    let mut sim = three_uavs()
        .repeating_collisions()
        .collide(25, "uav0", "uav1");
    let recorded = play(&scenario, &mut sim, &mut Always(TransportAction::Idle));
    let episode = &recorded.episodes[0];
    assert_eq!((episode.collisions, episode.collided_uavs), (1, 2));
    assert_eq!(sim.removed(), ["uav0", "uav1"], "each removed once");
    assert_eq!(recorded.uavs_at(4), ["uav2"]);
}

#[test]
fn only_the_uav_type_is_admitted_and_each_uav_is_commanded_as_it_enters() {
    let scenario = scenario(4);
    let mut sim = ScriptedSim::new(0.1, 5)
        .depart(1, "uav0", "uav", 100.0, 0, 13.0)
        .depart(1, "car0", "car", 150.0, 0, 8.0)
        .depart(15, "uav1", "uav", 50.0, 1, 6.0);
    let recorded = play(&scenario, &mut sim, &mut Always(TransportAction::Idle));
    assert_eq!(recorded.uavs_at(0), ["uav0"]);
    assert_eq!(recorded.uavs_at(1), ["uav0"], "uav1 entered during step 1");
    assert_eq!(recorded.uavs_at(2), ["uav0", "uav1"]);
    let entry = |id: &str, level: f64| {
        vec![
            Command::SpeedMode(id.into(), SpeedMode::PHYSICS_ONLY),
            Command::LaneChangeMode(id.into(), LaneChangeMode::CONTROLLER_ONLY),
            Command::Speed(id.into(), level),
        ]
    };
    // Each enters at the target speed nearest its own: 13 -> 15, 6 -> 5.
    let mut expected = entry("uav0", 15.0);
    expected.extend(entry("uav1", 5.0));
    assert_eq!(
        sim.commands, expected,
        "IDLE sends nothing, and the car is SUMO's"
    );
}

#[test]
fn the_sumo_reference_commands_nothing() {
    let scenario = scenario(3);
    let mut sim = three_uavs();
    let recorded = play(&scenario, &mut sim, &mut agents::SumoPolicy);
    assert_eq!(recorded.rows.len(), 9);
    assert!(sim.commands.is_empty(), "{:?}", sim.commands);
}

#[test]
fn a_uav_that_arrives_leaves_and_the_last_one_leaving_ends_the_episode() {
    let scenario = scenario(10);
    let mut sim = ScriptedSim::new(0.1, 5)
        .depart(1, "uav0", "uav", 100.0, 0, 15.0)
        .depart(1, "uav1", "uav", 100.0, 1, 15.0)
        .arrive(15, "uav0")
        .arrive(35, "uav1");
    let recorded = play(&scenario, &mut sim, &mut Always(TransportAction::Faster));
    let episode = &recorded.episodes[0];
    assert_eq!((episode.end_reason, episode.steps), (EndReason::NoUavs, 4));
    assert_eq!(episode.collisions, 0, "arriving is not colliding");
    assert_eq!(recorded.uavs_at(2), ["uav1"]);
}

#[test]
fn the_shield_keeps_a_uav_from_speeding_into_a_slow_leader() {
    let follower_and_slow_leader = || {
        ScriptedSim::new(0.1, 1)
            .depart(1, "uav0", "uav", 100.0, 0, 15.0)
            .depart(1, "uav1", "uav", 125.0, 0, 5.0)
    };
    let mut scenario = scenario(1);
    let unshielded = play(
        &scenario,
        &mut follower_and_slow_leader(),
        &mut Always(TransportAction::Faster),
    );
    let row = unshielded.row(0, "uav0");
    assert_eq!(
        (row.action, row.shield),
        (TransportAction::Faster, Override::None)
    );

    scenario.shield.mode = ShieldMode::Ttc;
    let mut sim = follower_and_slow_leader();
    let shielded = play(&scenario, &mut sim, &mut Always(TransportAction::Faster));
    let row = shielded.row(0, "uav0");
    assert_eq!(row.chosen, TransportAction::Faster);
    assert_eq!(
        row.action,
        TransportAction::Slower,
        "23 m behind, 10 m/s faster"
    );
    assert!(row.shield.changed());
    let leader = shielded.row(0, "uav1");
    assert_eq!(
        (leader.action, leader.shield),
        (TransportAction::Faster, Override::None)
    );
    assert_eq!(shielded.episodes[0].shield_overrides, 1);
    let braked = sim
        .commands
        .iter()
        .any(|command| matches!(command, Command::Speed(id, v) if id == "uav0" && *v < 15.0));
    assert!(
        braked,
        "SUMO was told to slow uav0 down: {:?}",
        sim.commands
    );
}

#[test]
fn a_timed_runner_plays_the_same_episode_and_its_stages_sum_within_the_run() {
    let scenario = scenario(4);
    let untimed = play(
        &scenario,
        &mut three_uavs(),
        &mut Always(TransportAction::Faster),
    );
    let mut radio = radio(&scenario);
    let mut timed = Recorded::default();
    let mut times = StageTimes::default();
    let started = std::time::Instant::now();
    let mut sim = three_uavs();
    EpisodeRunner::new(&scenario, &Traffic::Files, &mut sim, &mut radio, &mut timed)
        .with_stage_times(&mut times)
        .run(&mut Always(TransportAction::Faster), 0, 7)
        .unwrap();
    let wall = started.elapsed();
    assert_eq!(timed.rows, untimed.rows);
    assert_eq!(timed.episodes[0].steps, untimed.episodes[0].steps);
    let working = [
        times.begin,
        times.observe,
        times.decide,
        times.advance,
        times.associate,
        times.record,
    ];
    assert!(working.iter().all(|t| !t.is_zero()), "{times:?}");
    let stages = [
        times.begin,
        times.observe,
        times.decide,
        times.shield,
        times.actuate,
        times.advance,
        times.associate,
        times.score,
        times.record,
        times.terminate,
    ];
    assert!(stages.iter().sum::<std::time::Duration>() <= wall);
}
