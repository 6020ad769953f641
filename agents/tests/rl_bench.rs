//! Timing of RL updates and decisions; the timing itself is ignored by default. Run it in
//! release, once per thread setting, e.g.
//! `RAYON_NUM_THREADS=1 cargo test --release -p agents --test rl_bench -- --ignored --nocapture`.
//! A short run of the same benched loop always runs and checks that it learns.

use std::time::Instant;

use agents::rl::{DdqnConfig, DdqnPolicy, EnvelopeConfig, EnvelopePolicy, Trainable};
use agents::{JointAction, Observation, StepFeedback, UavKey, UavObservation, UavOutcome};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn observation(step: u32, uavs: u32, env: &mut ChaCha8Rng) -> Observation {
    Observation {
        step,
        speed_range: (10.0, 20.0),
        uavs: (0..uavs)
            .map(|key| {
                let lane = env.random_range(0..5);
                UavObservation {
                    key: UavKey(key),
                    id: format!("uav{key}"),
                    x: env.random_range(0.0..2000.0),
                    y: 0.0,
                    z: 50.0 + 25.0 * f64::from(lane),
                    speed: env.random_range(10.0..20.0),
                    vertical_speed_mps: 0.0,
                    heading_deg: 90.0,
                    lane_index: lane,
                    lane_count: 5,
                    leader_gap_m: None,
                    leader_speed: None,
                    target_speed: 15.0,
                    radio: Default::default(),
                    allowed: Default::default(),
                }
            })
            .collect(),
        ..Default::default()
    }
}

/// How a step's transport reward comes about: noise, or a function of the action taken.
type Reward = dyn Fn(JointAction, &mut ChaCha8Rng) -> f64;

/// Noise, the same whatever a UAV does: what the timing runs learn from.
fn noise(_: JointAction, env: &mut ChaCha8Rng) -> f64 {
    env.random_range(-0.5..0.5)
}

/// Seconds spent in `steps` decide+feedback steps of 30-step episodes.
fn run(p: &mut dyn Trainable, uavs: u32, steps: u32) -> f64 {
    run_rewarded(p, uavs, steps, &noise).0
}

/// [`run`] with the transport reward `reward` gives; also returns the mean of those
/// rewards over every UAV-step.
fn run_rewarded(p: &mut dyn Trainable, uavs: u32, steps: u32, reward: &Reward) -> (f64, f64) {
    let mut env = ChaCha8Rng::seed_from_u64(1);
    let start = Instant::now();
    let (mut sum, mut count) = (0.0, 0usize);
    for t in 0..steps {
        if t % 30 == 0 {
            p.begin_episode(u64::from(t / 30), 0);
        }
        let o = observation(t % 30, uavs, &mut env);
        let actions = p.decide(&o).unwrap();
        let n = actions.len();
        assert_eq!(n, o.uavs.len(), "one action per UAV");
        let transport: Vec<f64> = actions.iter().map(|&a| reward(a, &mut env)).collect();
        sum += transport.iter().sum::<f64>();
        count += n;
        let telecom: Vec<f64> = (0..n).map(|_| env.random_range(0.0..0.5)).collect();
        let fb = StepFeedback {
            uavs: o
                .uavs
                .iter()
                .zip(transport.into_iter().zip(telecom))
                .map(|(u, (transport_reward, telecom_reward))| UavOutcome {
                    key: u.key,
                    transport_reward,
                    telecom_reward,
                    collided: false,
                })
                .collect(),
            meta_reward: 0.0,
            done: t % 30 == 29,
            final_observation: None,
        };
        p.feedback(&o, &fb).unwrap();
    }
    (start.elapsed().as_secs_f64(), sum / count.max(1) as f64)
}

/// Per-update time: learning run minus an identical run whose warmup is never reached.
fn per_update(
    make: &dyn Fn(usize) -> Box<dyn Trainable>,
    uavs: u32,
    steps: u32,
) -> (f64, f64, f64, u64) {
    let mut learning = make(64);
    let mut acting = make(usize::MAX / 2);
    let _ = run(acting.as_mut(), uavs, 60);
    let t_act = run(acting.as_mut(), uavs, steps);
    let t_learn = run(learning.as_mut(), uavs, steps);
    let updates = learning.stats().updates;
    assert!(updates > 0, "the learning run never updated");
    assert_eq!(acting.stats().updates, 0, "the acting run must not learn");
    for t in [t_act, t_learn] {
        assert!(t.is_finite() && t > 0.0, "{t}");
    }
    // Greedy decisions run the network for every UAV, unlike early ε-greedy steps.
    learning.set_training(false);
    let t_eval = run(learning.as_mut(), uavs, 300);
    let per_update_ms = (t_learn - t_act) / updates as f64 * 1e3;
    let per_step_ms = t_act / f64::from(steps) * 1e3;
    assert!(t_eval.is_finite() && t_eval > 0.0, "{t_eval}");
    (per_update_ms, per_step_ms, t_eval / 300.0 * 1e3, updates)
}

/// The action the learning check rewards: FASTER with t1, index 9 of 15.
const REWARDED: usize = 9;

/// 1 for [`REWARDED`], 0 for the 14 others.
fn one_action_pays(action: JointAction, _: &mut ChaCha8Rng) -> f64 {
    f64::from(u8::from(action == JointAction::from_index(REWARDED)))
}

#[test]
fn benched_loop_learns_the_rewarded_action_and_keeps_shapes() {
    let mut p = DdqnPolicy::new(DdqnConfig {
        warmup: 64,
        batch_size: 32,
        hidden: vec![16],
        epsilon_decay_steps: 200,
        ..Default::default()
    })
    .unwrap();
    let (seconds, _) = run_rewarded(&mut p, 5, 390, &one_action_pays);
    assert!(seconds.is_finite() && seconds > 0.0, "{seconds}");
    let stats = p.stats();
    assert_eq!(
        stats.transitions,
        5 * 390,
        "every UAV step of the 13 whole episodes is a transition"
    );
    assert!(
        stats.updates > 0 && stats.last_loss.is_some_and(f64::is_finite),
        "{stats:?}"
    );
    // Greedy on fresh states of a fixed seed, after the updates: the learned policy earns
    // well above random's 1/15 = 0.067 (measured: 1.00 here).
    p.set_training(false);
    let (_, greedy) = run_rewarded(&mut p, 5, 60, &one_action_pays);
    eprintln!(
        "greedy reward {greedy:.3} after {} updates (random: 0.067)",
        stats.updates
    );
    assert!(
        greedy > 0.5,
        "greedy reward {greedy:.3} after {} updates",
        stats.updates
    );
    let o = observation(0, 5, &mut ChaCha8Rng::seed_from_u64(2));
    let q = p.q_values(&o).unwrap();
    assert_eq!(q.len(), 5);
    assert!(q.iter().all(|row| row.len() == JointAction::COUNT));
}

#[test]
#[ignore = "timing; run explicitly in release"]
fn update_and_decision_times() {
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "default".into());
    for uavs in [5, 20, 40] {
        let ddqn = |warmup: usize| -> Box<dyn Trainable> {
            Box::new(
                DdqnPolicy::new(DdqnConfig {
                    warmup,
                    ..Default::default()
                })
                .unwrap(),
            )
        };
        let (u, s, e, n) = per_update(&ddqn, uavs, 900);
        println!(
            "threads={threads} ddqn     uavs={uavs:2}: {u:.3} ms/update ({n} updates); \
             per step: {s:.3} ms exploring, {e:.3} ms greedy"
        );
        let envelope = |warmup: usize| -> Box<dyn Trainable> {
            Box::new(
                EnvelopePolicy::new(EnvelopeConfig {
                    warmup,
                    ..Default::default()
                })
                .unwrap(),
            )
        };
        let (u, s, e, n) = per_update(&envelope, uavs, 300);
        println!(
            "threads={threads} envelope uavs={uavs:2}: {u:.3} ms/update ({n} updates); \
             per step: {s:.3} ms exploring, {e:.3} ms greedy"
        );
    }
}
