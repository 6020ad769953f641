//! Envelope MOQ-learning: the target computation by hand, and preference-dependent
//! behaviour learned on a two-objective bandit.

mod common;

use common::outcomes;

use agents::rl::{EnvelopeConfig, EnvelopePolicy, Trainable, envelope_targets};
use agents::{JointAction, Observation, Policy, StepFeedback, UavKey, UavObservation};

#[test]
fn envelope_target_matches_hand_example() {
    // Two actions, sampled preferences ω1 = (1, 0), ω2 = (0, 1), ω3 = (0.6, 0.4), γ = 0.5.
    // Transition 0: r = (1, 2), not terminal. Target-net Q(s', a, ω'_k):
    //   k=1 (conditioned on ω1): a0 (3, 0)   a1 (1, 1)
    //   k=2 (conditioned on ω2): a0 (0, 4)   a1 (2, 2)
    //   k=3 (conditioned on ω3): a0 (0, 0)   a1 (0.5, 0.5)
    // ω1 scores the six pairs 3, 1, 0, 2, 0, 0.5     → best (k1, a0) = (3, 0)
    //    y = (1 + 0.5·3, 2 + 0.5·0) = (2.5, 2)
    // ω2 scores 0, 1, 4, 2, 0, 0.5                   → best (k2, a0) = (0, 4)
    //    y = (1 + 0, 2 + 0.5·4) = (1, 4)
    // ω3 scores 1.8, 1.0, 1.6, 2.0, 0, 0.5           → best (k2, a1) = (2, 2)
    //    y = (1 + 1, 2 + 1) = (2, 3)
    //    (a non-envelope target would stay on its own k3 block: (1.25, 2.25)).
    // Transition 1: r = (−1, 0.5), terminal → y = r for every ω.
    let prefs = [[1.0, 0.0], [0.0, 1.0], [0.6, 0.4]];
    let block = [3.0, 0.0, 1.0, 1.0, 0.0, 4.0, 2.0, 2.0, 0.0, 0.0, 0.5, 0.5];
    let q_next: Vec<f32> = block.iter().chain(block.iter()).copied().collect();
    let y = envelope_targets(
        &q_next,
        &prefs,
        &[[1.0, 2.0], [-1.0, 0.5]],
        &[false, true],
        2,
        0.5,
    );
    let want = [
        [2.5, 2.0],
        [1.0, 4.0],
        [2.0, 3.0],
        [-1.0, 0.5],
        [-1.0, 0.5],
        [-1.0, 0.5],
    ];
    assert_eq!(y.len(), want.len());
    for (got, want) in y.iter().zip(want) {
        assert!(
            (got[0] - want[0]).abs() < 1e-6 && (got[1] - want[1]).abs() < 1e-6,
            "{y:?}"
        );
    }
}

fn uav(key: u32) -> UavObservation {
    UavObservation {
        key: UavKey(key),
        id: format!("uav{key}"),
        x: 300.0 * f64::from(key),
        y: 0.0,
        z: 100.0,
        speed: 15.0,
        vertical_speed_mps: 0.0,
        heading_deg: 90.0,
        lane_index: 2,
        lane_count: 5,
        leader_gap_m: None,
        leader_speed: None,
        target_speed: 15.0,
        radio: Default::default(),
        allowed: Default::default(),
    }
}

/// Joint action paying transport reward, and the one paying telecom reward.
const TRANSPORT_BEST: usize = 9;
const TELECOM_BEST: usize = 5;

fn index_of(action: JointAction) -> usize {
    (0..JointAction::COUNT)
        .find(|&i| JointAction::from_index(i) == action)
        .unwrap()
}

#[test]
fn acts_on_the_preference_it_is_given() {
    // One-step episodes: action 9 pays (1, 0), action 5 pays (0, 1), a compromise
    // action 0 pays (0.3, 0.3) and the rest nothing. At ω = (1, 0) the best is 9, at
    // (0, 1) it is 5; at (0.5, 0.5) 9 and 5 score 0.5 each and beat the compromise's 0.3.
    let mut p = EnvelopePolicy::new(EnvelopeConfig {
        hidden: vec![32, 32],
        lr: 3e-3,
        batch_size: 32,
        warmup: 64,
        learn_every: 2,
        target_sync_every: 50,
        epsilon_decay_steps: 150,
        preferences_per_update: 4,
        lambda_anneal_updates: 400,
        replay_capacity: 5_000,
        seed: 3,
        ..Default::default()
    })
    .unwrap();
    for episode in 0..200 {
        p.begin_episode(episode, episode);
        let o = Observation {
            speed_range: (10.0, 20.0),
            uavs: (0..6).map(uav).collect(),
            ..Default::default()
        };
        let actions = p.decide(&o).unwrap();
        let (mut tran, mut tele) = (vec![], vec![]);
        for a in actions.into_iter().map(index_of) {
            let r = match a {
                TRANSPORT_BEST => (1.0, 0.0),
                TELECOM_BEST => (0.0, 1.0),
                0 => (0.3, 0.3),
                _ => (0.0, 0.0),
            };
            tran.push(r.0);
            tele.push(r.1);
        }
        p.feedback(
            &o,
            &StepFeedback {
                uavs: outcomes(&o, &tran, &tele, &[false; 6]),
                meta_reward: 0.0,
                done: true,
                final_observation: None,
            },
        )
        .unwrap();
    }
    let updates = p.stats().updates;
    p.set_training(false);
    // Probe UAV 0 in the training layout: its neighbour rows are part of the state.
    let o = Observation {
        speed_range: (10.0, 20.0),
        uavs: (0..6).map(uav).collect(),
        ..Default::default()
    };
    for (w, best) in [([1.0, 0.0], TRANSPORT_BEST), ([0.0, 1.0], TELECOM_BEST)] {
        p.set_preference(w).unwrap();
        let got = index_of(p.decide(&o).unwrap()[0]);
        let q = p.q_values(&o, w).unwrap();
        assert_eq!(
            got, best,
            "ω = {w:?} after {updates} updates, Q = {:?}",
            q[0]
        );
    }
    // The vector Q-values approach each action's payoff vector.
    let q = p.q_values(&o, [0.5, 0.5]).unwrap().remove(0);
    for (a, want) in [
        (TRANSPORT_BEST, [1.0, 0.0]),
        (TELECOM_BEST, [0.0, 1.0]),
        (0, [0.3, 0.3]),
    ] {
        let err = (q[a][0] - want[0]).abs().max((q[a][1] - want[1]).abs());
        assert!(err < 0.15, "Q(·, {a}) = {:?}, want {want:?}", q[a]);
    }
    assert!(p.set_preference([-1.0, 2.0]).is_err());
}
