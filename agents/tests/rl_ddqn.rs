//! DDQN behaviour on synthetic observations: transition assembly, a contextual bandit and
//! a two-step MDP that only bootstrapping can solve.

mod common;

use common::outcomes;

use agents::rl::{ActionSpace, DdqnConfig, DdqnPolicy, Exploration, Trainable, Truncation};
use agents::{
    JointAction, Observation, Policy, StepFeedback, TelecomAction, TransportAction, UavKey,
    UavObservation,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn uav(key: u32, lane: i32) -> UavObservation {
    UavObservation {
        key: UavKey(key),
        id: format!("uav{key}"),
        x: 300.0 * f64::from(key),
        y: 0.0,
        z: 50.0 + 25.0 * f64::from(lane),
        speed: 15.0,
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
}

fn observation(step: u32, uavs: Vec<UavObservation>) -> Observation {
    Observation {
        step,
        speed_range: (10.0, 20.0),
        uavs,
        ..Default::default()
    }
}

/// Feedback for every UAV of `o`: these transport rewards and collisions, no telecom reward.
fn feedback(o: &Observation, transport: Vec<f64>, collided: Vec<bool>, done: bool) -> StepFeedback {
    let telecom = vec![0.0; transport.len()];
    StepFeedback {
        uavs: outcomes(o, &transport, &telecom, &collided),
        meta_reward: 0.0,
        done,
        final_observation: None,
    }
}

fn index_of(action: JointAction) -> usize {
    (0..JointAction::COUNT)
        .find(|&i| JointAction::from_index(i) == action)
        .unwrap()
}

fn fast_config() -> DdqnConfig {
    DdqnConfig {
        hidden: vec![32, 32],
        lr: 2e-3,
        batch_size: 32,
        warmup: 64,
        learn_every: 1,
        target_sync_every: 50,
        epsilon_decay_steps: 150,
        replay_capacity: 5_000,
        seed: 7,
        ..Default::default()
    }
}

#[test]
fn transitions_follow_keys_across_steps() {
    let mut p = DdqnPolicy::new(fast_config()).unwrap();
    p.begin_episode(0, 0);
    let o0 = observation(0, vec![uav(0, 1), uav(1, 2), uav(2, 3)]);
    p.decide(&o0).unwrap();
    // UAV 1 collides: its transition is terminal at once; the others wait for s'.
    p.feedback(
        &o0,
        &feedback(&o0, vec![0.1; 3], vec![false, true, false], false),
    )
    .unwrap();
    assert_eq!(p.stats().transitions, 1);
    // UAV 2 has left: the next decision closes UAV 0 with its new state, UAV 2 as terminal.
    let o1 = observation(1, vec![uav(0, 2)]);
    p.decide(&o1).unwrap();
    assert_eq!(p.stats().transitions, 3);
    p.feedback(&o1, &feedback(&o1, vec![0.2], vec![false], true))
        .unwrap();
    let s = p.stats();
    assert_eq!((s.transitions, s.episodes, s.decisions), (4, 1, 2));
    assert_eq!(p.episodes_done(), 1);
}

#[test]
fn evaluation_neither_explores_nor_learns() {
    let mut p = DdqnPolicy::new(fast_config()).unwrap();
    p.set_training(false);
    let o = observation(0, vec![uav(0, 1), uav(1, 3)]);
    let first = p.decide(&o).unwrap();
    p.feedback(&o, &feedback(&o, vec![1.0; 2], vec![false; 2], true))
        .unwrap();
    for _ in 0..20 {
        assert_eq!(
            p.decide(&o).unwrap(),
            first,
            "greedy actions must be deterministic"
        );
    }
    assert_eq!(p.stats().transitions, 0);
    assert_eq!(p.episodes_done(), 0);
}

/// The rewarded joint action for a UAV in `lane`.
fn bandit_answer(lane: i32) -> usize {
    [0, 4, 8, 10, 14][lane as usize]
}

#[test]
fn learns_a_contextual_bandit() {
    // One-step episodes: reward 1 for the lane's answer, 0 otherwise; the lane is the
    // only informative feature (neighbour rows are noise).
    let mut p = DdqnPolicy::new(DdqnConfig {
        lr: 5e-3,
        batch_size: 64,
        learn_every: 2,
        epsilon_decay_steps: 200,
        ..fast_config()
    })
    .unwrap();
    let mut env = ChaCha8Rng::seed_from_u64(1);
    for episode in 0..250 {
        p.begin_episode(episode, episode);
        let uavs = (0..6).map(|k| uav(k, env.random_range(0..5))).collect();
        let o = observation(0, uavs);
        let actions = p.decide(&o).unwrap();
        let rewards = o
            .uavs
            .iter()
            .zip(&actions)
            .map(|(u, &a)| f64::from(u8::from(index_of(a) == bandit_answer(u.lane_index))))
            .collect();
        p.feedback(&o, &feedback(&o, rewards, vec![false; 6], true))
            .unwrap();
    }
    let updates = p.stats().updates;
    assert!(updates <= 750, "took {updates} updates");
    p.set_training(false);
    let o = observation(0, (0..5).map(|lane| uav(lane as u32, lane)).collect());
    let greedy: Vec<usize> = p.decide(&o).unwrap().into_iter().map(index_of).collect();
    let wanted: Vec<usize> = (0..5).map(bandit_answer).collect();
    assert_eq!(greedy, wanted, "after {updates} updates");
}

#[test]
fn bootstraps_through_a_two_step_mdp() {
    // Step 0 from lane 1 pays nothing; FASTER (any telecom) moves the UAV to lane 4, any
    // other action to lane 0. Step 1 pays 1 in lane 4 and ends the episode. Only the
    // bootstrapped value γ·max Q(s', ·) can make FASTER look better at step 0.
    let mut p = DdqnPolicy::new(DdqnConfig {
        gamma: 0.9,
        ..fast_config()
    })
    .unwrap();
    for episode in 0..200 {
        p.begin_episode(episode, episode);
        let o0 = observation(0, vec![uav(0, 1), uav(1, 1)]);
        let a0 = p.decide(&o0).unwrap();
        p.feedback(&o0, &feedback(&o0, vec![0.0; 2], vec![false; 2], false))
            .unwrap();
        let lanes: Vec<i32> = a0
            .iter()
            .map(|a| {
                if a.transport == TransportAction::Faster {
                    4
                } else {
                    0
                }
            })
            .collect();
        let o1 = observation(1, vec![uav(0, lanes[0]), uav(1, lanes[1])]);
        p.decide(&o1).unwrap();
        let r1 = lanes
            .iter()
            .map(|&l| if l == 4 { 1.0 } else { 0.0 })
            .collect();
        p.feedback(&o1, &feedback(&o1, r1, vec![false; 2], true))
            .unwrap();
    }
    p.set_training(false);
    // Probe UAV 0 in the training layout: its neighbour row is part of the state.
    let q = p
        .q_values(&observation(0, vec![uav(0, 1), uav(1, 1)]))
        .unwrap()
        .remove(0);
    let faster = index_of(JointAction {
        transport: TransportAction::Faster,
        telecom: TelecomAction::T1,
    });
    let best = (0..q.len()).max_by(|&a, &b| q[a].total_cmp(&q[b])).unwrap();
    assert_eq!(
        JointAction::from_index(best).transport,
        TransportAction::Faster,
        "Q(s0) = {q:?}"
    );
    // Q(s0, FASTER) should approach γ·1 = 0.9.
    assert!(
        (q[faster] - 0.9).abs() < 0.25,
        "Q(s0, FASTER/t1) = {}",
        q[faster]
    );
}

#[test]
fn telecom_head_picks_only_telecom() {
    let mut p = DdqnPolicy::new(DdqnConfig {
        action_space: ActionSpace::Telecom,
        reward_weights: [0.0, 1.0],
        ..fast_config()
    })
    .unwrap();
    let o = observation(0, (0..6).map(|k| uav(k, 2)).collect());
    for action in p.decide(&o).unwrap() {
        assert_eq!(action.transport, TransportAction::Idle);
    }
    assert_eq!(p.q_values(&o).unwrap()[0].len(), 3);
}

#[test]
fn configs_reject_unknown_keys_and_bad_values() {
    let partial: DdqnConfig = serde_json::from_str(r#"{"gamma": 0.99, "hidden": [16]}"#).unwrap();
    assert_eq!(partial.gamma, 0.99);
    assert_eq!(partial.batch_size, DdqnConfig::default().batch_size);
    assert!(serde_json::from_str::<DdqnConfig>(r#"{"gama": 0.9}"#).is_err());
    let bad = DdqnPolicy::new(DdqnConfig {
        batch_size: 128,
        replay_capacity: 64,
        ..Default::default()
    });
    assert!(matches!(bad, Err(agents::rl::RlError::InvalidConfig(_))));
}

#[test]
fn acting_keeps_to_the_shield_mask_while_exploring_and_greedy() {
    // Only IDLE and SLOWER allowed: every pick, random (ε = 1 at the start of training)
    // or greedy (evaluation), must be one of their six joint actions.
    let allowed = agents::ActionMask::NONE
        .with(TransportAction::Idle)
        .with(TransportAction::Slower);
    let masked = |key| UavObservation {
        allowed,
        ..uav(key, 2)
    };
    let o = observation(0, (0..8).map(masked).collect());
    for training in [true, false] {
        let mut p = DdqnPolicy::new(fast_config()).unwrap();
        p.set_training(training);
        p.begin_episode(0, 0);
        for _ in 0..20 {
            for action in p.decide(&o).unwrap() {
                assert!(
                    allowed.allows(action.transport),
                    "{action:?} outside the mask"
                );
            }
        }
    }
}

/// Mean Q over all actions of UAV 0 after one-step episodes that the step limit cuts short
/// (reward 0.5, never a collision, the final state like the first), under `truncation`.
fn q_after_truncated_episodes(truncation: Truncation) -> f32 {
    let mut p = DdqnPolicy::new(DdqnConfig {
        gamma: 0.5,
        truncation,
        ..fast_config()
    })
    .unwrap();
    let layout = || observation(0, vec![uav(0, 1), uav(1, 1)]);
    for episode in 0..300 {
        p.begin_episode(episode, episode);
        let o0 = layout();
        p.decide(&o0).unwrap();
        let mut fb = feedback(&o0, vec![0.5; 2], vec![false; 2], true);
        fb.final_observation = Some(observation(1, vec![uav(0, 1), uav(1, 1)]));
        p.feedback(&o0, &fb).unwrap();
    }
    p.set_training(false);
    let q = p.q_values(&layout()).unwrap().remove(0);
    q.iter().sum::<f32>() / q.len() as f32
}

#[test]
fn time_limit_transitions_bootstrap_by_default_and_are_terminal_on_request() {
    // Terminal: Q = r = 0.5. Bootstrap: Q = r / (1 − γ) = 1.0.
    let terminal = q_after_truncated_episodes(Truncation::Terminal);
    let bootstrap = q_after_truncated_episodes(Truncation::Bootstrap);
    assert!(
        (terminal - 0.5).abs() < 0.15,
        "terminal: mean Q = {terminal}"
    );
    assert!(
        (bootstrap - 1.0).abs() < 0.2,
        "bootstrap: mean Q = {bootstrap}"
    );
    assert_eq!(DdqnConfig::default().truncation, Truncation::Bootstrap);
}

/// Mean Q of each of three UAVs after one-step episodes that UAV 1's collision ends
/// (reward 0.5 each). The final state shows all three where they started, UAV 1 too, so
/// only its collision flag can keep its transition from bootstrapping.
fn q_when_another_uav_collides() -> [f32; 3] {
    let mut p = DdqnPolicy::new(DdqnConfig {
        gamma: 0.5,
        ..fast_config()
    })
    .unwrap();
    let layout = || observation(0, vec![uav(0, 1), uav(1, 1), uav(2, 3)]);
    for episode in 0..400 {
        p.begin_episode(episode, episode);
        let o0 = layout();
        p.decide(&o0).unwrap();
        let mut fb = feedback(&o0, vec![0.5; 3], vec![false, true, false], true);
        fb.final_observation = Some(layout());
        p.feedback(&o0, &fb).unwrap();
    }
    p.set_training(false);
    let q = p.q_values(&layout()).unwrap();
    std::array::from_fn(|n| q[n].iter().sum::<f32>() / q[n].len() as f32)
}

#[test]
fn another_uavs_collision_bootstraps_and_its_own_collision_is_terminal() {
    // Bootstrapped: Q = r / (1 − γ) = 1.0; terminal: Q = r = 0.5.
    let [first, collided, third] = q_when_another_uav_collides();
    assert!(
        (first - 1.0).abs() < 0.2,
        "a bystander bootstraps: mean Q = {first}"
    );
    assert!(
        (third - 1.0).abs() < 0.2,
        "a bystander bootstraps: mean Q = {third}"
    );
    assert!(
        (collided - 0.5).abs() < 0.15,
        "its own collision is terminal: mean Q = {collided}"
    );
}

/// Steps (of 200, ε = 0.5, no learning) where every one of 8 UAVs acted greedily.
fn all_greedy_steps(exploration: Exploration) -> usize {
    let config = DdqnConfig {
        epsilon_start: 0.5,
        epsilon_end: 0.5,
        warmup: 1_000_000,
        exploration,
        ..fast_config()
    };
    let mut p = DdqnPolicy::new(config).unwrap();
    let o = observation(0, (0..8).map(|k| uav(k, 1 + (k % 3) as i32)).collect());
    p.set_training(false);
    let greedy = p.decide(&o).unwrap();
    p.set_training(true);
    (0..200)
        .filter(|&episode| {
            p.begin_episode(episode, episode);
            let acted = p.decide(&o).unwrap();
            p.feedback(&o, &feedback(&o, vec![0.0; 8], vec![false; 8], true))
                .unwrap();
            let matches = acted.iter().zip(&greedy).filter(|(a, g)| a == g).count();
            if exploration == Exploration::PerStep {
                // A random row matches the greedy one with p = 1/15: an all-random step
                // has few matches, never most of them.
                assert!(
                    matches == 8 || matches <= 4,
                    "episode {episode}: {matches} of 8"
                );
            }
            matches == 8
        })
        .count()
}

#[test]
fn swarm_and_per_step_exploration_keep_whole_steps_greedy_at_the_rate_of_one_uav() {
    let per_step = all_greedy_steps(Exploration::PerStep);
    assert!(
        (70..=130).contains(&per_step),
        "per step: {per_step} of 200"
    );
    // Swarm: each of 8 UAVs explores with 1 − 0.5^(1/8), so a step is all greedy with
    // p = 0.5, as one UAV's would be.
    let swarm = all_greedy_steps(Exploration::Swarm);
    assert!((70..=130).contains(&swarm), "swarm: {swarm} of 200");
    // Each UAV on its own: all 8 greedy at once has p ≈ 0.5^8.
    let per_uav = all_greedy_steps(Exploration::PerUav);
    assert!(per_uav <= 5, "per UAV: {per_uav} of 200");
    assert_eq!(DdqnConfig::default().exploration, Exploration::Swarm);
}

/// The updates taken after each of `steps` one-UAV steps with this cadence.
fn updates_after_each_step(learn_every: usize, gradient_steps: usize, steps: u32) -> Vec<u64> {
    let mut p = DdqnPolicy::new(DdqnConfig {
        learn_every,
        gradient_steps,
        ..fast_config()
    })
    .unwrap();
    p.begin_episode(0, 0);
    (0..steps)
        .map(|step| {
            let o = observation(step, vec![uav(0, 1)]);
            p.decide(&o).unwrap();
            // Every transition terminal, so each step's lands in the replay at once.
            p.feedback(&o, &feedback(&o, vec![0.1], vec![true], false))
                .unwrap();
            p.stats().updates
        })
        .collect()
}

#[test]
fn gradient_steps_take_the_same_updates_in_bursts() {
    let warmup = fast_config().warmup as u32;
    let steady = updates_after_each_step(4, 1, warmup + 40);
    let bursts = updates_after_each_step(20, 5, warmup + 40);
    // Both reach 10 updates over the 40 transitions past the warm-up ...
    assert_eq!((steady.last(), bursts.last()), (Some(&10), Some(&10)));
    // ... one per 4 transitions, or five at once every 20.
    let past_warmup = |u: &[u64]| u[warmup as usize - 1..].to_vec();
    assert!(past_warmup(&steady).windows(2).all(|w| w[1] - w[0] <= 1));
    let jumps: Vec<u64> = past_warmup(&bursts)
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|&d| d > 0)
        .collect();
    assert_eq!(jumps, vec![5, 5]);
    let zero = DdqnPolicy::new(DdqnConfig {
        gradient_steps: 0,
        ..Default::default()
    });
    assert!(matches!(zero, Err(agents::rl::RlError::InvalidConfig(_))));
}
