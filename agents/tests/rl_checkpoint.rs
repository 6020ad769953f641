//! Checkpoints: exact round trips that continue training identically, and clear errors
//! for checkpoints that don't fit or are damaged.

mod common;

use common::outcomes;

use std::fs;
use std::path::Path;

use agents::rl::{
    ActionSpace, DdqnConfig, DdqnPolicy, EnvelopeConfig, EnvelopePolicy, RlError, TrainStats,
    Trainable, checkpoint_info, export_for_evaluation, has_checkpoint,
};
use agents::{
    JointAction, Observation, Policy, StepFeedback, TelecomAction, UavKey, UavObservation,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn uav(key: u32, lane: i32) -> UavObservation {
    UavObservation {
        key: UavKey(key),
        id: format!("uav{key}"),
        x: 40.0 * f64::from(key),
        y: 0.0,
        z: 50.0 + 25.0 * f64::from(lane),
        speed: 12.0 + f64::from(key),
        vertical_speed_mps: 0.0,
        heading_deg: 90.0,
        lane_index: lane,
        lane_count: 5,
        leader_gap_m: Some(40.0),
        leader_speed: None,
        target_speed: 15.0,
        radio: Default::default(),
        allowed: Default::default(),
    }
}

fn observation(step: u32, lanes: &[i32]) -> Observation {
    Observation {
        step,
        speed_range: (10.0, 20.0),
        uavs: lanes
            .iter()
            .enumerate()
            .map(|(k, &l)| uav(k as u32, l))
            .collect(),
        ..Default::default()
    }
}

/// Three-step episodes of four UAVs whose lanes depend only on the episode index, so a
/// resumed run sees exactly the observations an uninterrupted one would. Returns every
/// action taken.
fn train(p: &mut dyn Trainable, episodes: std::ops::Range<u64>) -> Vec<JointAction> {
    let mut taken = Vec::new();
    for episode in episodes {
        let mut env = ChaCha8Rng::seed_from_u64(episode);
        p.begin_episode(episode, episode);
        for step in 0..3 {
            let lanes: Vec<i32> = (0..4).map(|_| env.random_range(0..5)).collect();
            let o = observation(step, &lanes);
            let actions = p.decide(&o).unwrap();
            let transport: Vec<f64> = actions
                .iter()
                .map(|a| {
                    if a.transport.as_str() == "FASTER" {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect();
            let telecom: Vec<f64> = actions
                .iter()
                .map(|a| {
                    if a.telecom == TelecomAction::T2 {
                        0.5
                    } else {
                        0.1
                    }
                })
                .collect();
            let fb = StepFeedback {
                uavs: outcomes(&o, &transport, &telecom, &[false; 4]),
                meta_reward: 0.0,
                done: step == 2,
                final_observation: None,
            };
            p.feedback(&o, &fb).unwrap();
            taken.extend(actions);
        }
    }
    taken
}

fn probe() -> Observation {
    observation(0, &[0, 1, 3, 4])
}

fn small_ddqn() -> DdqnConfig {
    DdqnConfig {
        hidden: vec![16, 16],
        batch_size: 16,
        warmup: 32,
        learn_every: 2,
        target_sync_every: 10,
        epsilon_decay_steps: 200,
        replay_capacity: 1_000,
        seed: 11,
        ..Default::default()
    }
}

fn small_envelope() -> EnvelopeConfig {
    EnvelopeConfig {
        hidden: vec![16, 16],
        batch_size: 16,
        warmup: 32,
        learn_every: 2,
        target_sync_every: 10,
        epsilon_decay_steps: 200,
        preferences_per_update: 3,
        lambda_anneal_updates: 100,
        replay_capacity: 1_000,
        seed: 5,
        ..Default::default()
    }
}

/// Everything but the in-process loss, which a fresh process has not computed yet.
fn progress(s: TrainStats) -> TrainStats {
    TrainStats {
        last_loss: None,
        ..s
    }
}

#[test]
fn ddqn_round_trip_continues_identically() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = DdqnPolicy::new(small_ddqn()).unwrap();
    train(&mut a, 0..30);
    assert!(
        a.stats().updates > 0 && a.stats().epsilon > 0.05,
        "{:?}",
        a.stats()
    );
    assert!(!has_checkpoint(dir.path()));
    a.save_checkpoint(dir.path()).unwrap();
    assert!(has_checkpoint(dir.path()));
    let info = checkpoint_info(dir.path()).unwrap();
    assert_eq!((info.policy.as_str(), info.episodes_done), ("ddqn", 30));
    assert_eq!(info.action_count, JointAction::COUNT);

    let mut b = DdqnPolicy::new(small_ddqn()).unwrap();
    b.load_checkpoint(dir.path()).unwrap();
    assert_eq!(b.config(), a.config());
    assert_eq!(b.q_values(&probe()).unwrap(), a.q_values(&probe()).unwrap());
    assert_eq!(progress(b.stats()), progress(a.stats()));
    assert_eq!(b.episodes_done(), 30);

    // Same replay, Adam moments and step, RNG position and counters: the next ten
    // episodes explore, sample and update exactly alike, bit for bit.
    let after_a = train(&mut a, 30..40);
    let after_b = train(&mut b, 30..40);
    assert_eq!(after_a, after_b);
    assert_eq!(b.q_values(&probe()).unwrap(), a.q_values(&probe()).unwrap());
    assert_eq!(b.stats(), a.stats());

    // Sanity: a policy that only shares the weights (fresh optimiser, replay and RNG)
    // does not follow the same curve, so the equalities above are not vacuous.
    let mut c = DdqnPolicy::new(small_ddqn()).unwrap();
    train(&mut c, 0..30);
    let mut d = DdqnPolicy::new(DdqnConfig {
        seed: 12,
        ..small_ddqn()
    })
    .unwrap();
    train(&mut d, 0..30);
    assert_ne!(train(&mut c, 30..40), train(&mut d, 30..40));
}

#[test]
fn envelope_round_trip_continues_identically() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = EnvelopePolicy::new(small_envelope()).unwrap();
    train(&mut a, 0..25);
    a.save_checkpoint(dir.path()).unwrap();
    let mut b = EnvelopePolicy::new(small_envelope()).unwrap();
    b.load_checkpoint(dir.path()).unwrap();
    for w in [[0.5, 0.5], [0.9, 0.1]] {
        assert_eq!(
            b.q_values(&probe(), w).unwrap(),
            a.q_values(&probe(), w).unwrap()
        );
    }
    assert_eq!(train(&mut a, 25..35), train(&mut b, 25..35));
    assert_eq!(
        b.q_values(&probe(), [0.5, 0.5]).unwrap(),
        a.q_values(&probe(), [0.5, 0.5]).unwrap()
    );
    assert_eq!(b.stats(), a.stats());
}

#[test]
fn an_export_keeps_the_weights_and_counters_and_drops_only_the_replay() {
    let dir = tempfile::tempdir().unwrap();
    let (full, copy) = (dir.path().join("full"), dir.path().join("copy"));
    let mut a = DdqnPolicy::new(small_ddqn()).unwrap();
    train(&mut a, 0..30);
    a.save_checkpoint(&full).unwrap();
    let info = export_for_evaluation(&full, &copy).unwrap();
    assert!(info.replay_dropped && !checkpoint_info(&full).unwrap().replay_dropped);
    assert_eq!((info.episodes_done, info.updates), (30, a.stats().updates));
    // A full checkpoint's manifest is as it was before exports existed.
    let manifest = fs::read_to_string(full.join("rl-manifest.json")).unwrap();
    assert!(!manifest.contains("replay_dropped"), "{manifest}");

    let mut b = DdqnPolicy::new(small_ddqn()).unwrap();
    b.load_checkpoint(&copy).unwrap();
    b.set_training(false);
    a.set_training(false);
    assert_eq!(b.q_values(&probe()).unwrap(), a.q_values(&probe()).unwrap());
    assert_eq!(b.decide(&probe()).unwrap(), a.decide(&probe()).unwrap());
    assert_eq!(
        (b.stats().replay_len, a.stats().replay_len > 0),
        (0, true),
        "only the replay is gone"
    );
    assert_eq!(b.stats().updates, a.stats().updates);
}

#[test]
fn resaving_keeps_one_state_file_and_survives_a_killed_save() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = DdqnPolicy::new(small_ddqn()).unwrap();
    train(&mut p, 0..5);
    p.save_checkpoint(dir.path()).unwrap();
    train(&mut p, 5..10);
    p.save_checkpoint(dir.path()).unwrap();
    let names = || -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        names(),
        vec!["rl-manifest.json", "rl-state-000001.safetensors"]
    );

    // Debris of a save killed after writing its state file but before the manifest
    // switched: a temporary and an orphan newer state file.
    fs::write(dir.path().join("rl-state-000002.tmp-999"), b"partial").unwrap();
    fs::write(
        dir.path().join("rl-state-000002.safetensors"),
        b"half written",
    )
    .unwrap();
    let q = p.q_values(&probe()).unwrap();
    let mut restored = DdqnPolicy::new(small_ddqn()).unwrap();
    restored.load_checkpoint(dir.path()).unwrap();
    assert_eq!(restored.q_values(&probe()).unwrap(), q);
    assert_eq!(restored.episodes_done(), 10);
    // The next save clears the debris and moves past the orphan's number.
    p.save_checkpoint(dir.path()).unwrap();
    assert_eq!(
        names(),
        vec!["rl-manifest.json", "rl-state-000003.safetensors"]
    );
}

fn mismatch_of(result: Result<(), RlError>) -> &'static str {
    match result {
        Err(RlError::Mismatch { what, .. }) => what,
        other => panic!("expected a mismatch, got {other:?}"),
    }
}

#[test]
fn checkpoints_of_another_shape_are_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let mut saved = DdqnPolicy::new(small_ddqn()).unwrap();
    train(&mut saved, 0..3);
    saved.save_checkpoint(dir.path()).unwrap();

    let mut other_obs = DdqnPolicy::new(DdqnConfig {
        neighbours: 2,
        ..small_ddqn()
    })
    .unwrap();
    let before = other_obs.q_values(&probe()).unwrap();
    let err = other_obs.load_checkpoint(dir.path());
    let text = err.as_ref().unwrap_err().to_string();
    assert!(text.contains("state_len is 46 there, 32 here"), "{text}");
    assert_eq!(mismatch_of(err), "state_len");
    assert_eq!(
        other_obs.q_values(&probe()).unwrap(),
        before,
        "a failed load changed the policy"
    );

    let mut other_encoder = DdqnPolicy::new(DdqnConfig {
        encoder: "llm-grid".into(),
        ..small_ddqn()
    })
    .unwrap();
    assert_eq!(
        mismatch_of(other_encoder.load_checkpoint(dir.path())),
        "state encoder"
    );
    let unknown = DdqnPolicy::new(DdqnConfig {
        encoder: "nope".into(),
        ..small_ddqn()
    });
    let text = unknown.err().expect("unknown encoder").to_string();
    assert!(
        text.contains("unknown state encoder 'nope'; known: rl"),
        "{text}"
    );

    let mut telecom = DdqnPolicy::new(DdqnConfig {
        action_space: ActionSpace::Telecom,
        ..small_ddqn()
    })
    .unwrap();
    assert_eq!(
        mismatch_of(telecom.load_checkpoint(dir.path())),
        "action_count"
    );

    let mut wider = DdqnPolicy::new(DdqnConfig {
        hidden: vec![32],
        ..small_ddqn()
    })
    .unwrap();
    assert_eq!(
        mismatch_of(wider.load_checkpoint(dir.path())),
        "network layers"
    );

    let mut envelope = EnvelopePolicy::new(small_envelope()).unwrap();
    assert_eq!(mismatch_of(envelope.load_checkpoint(dir.path())), "policy");
    assert!(matches!(
        envelope.load_checkpoint(dir.path()),
        Err(RlError::Mismatch { what: "policy", .. })
    ));
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for entry in fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
}

#[test]
fn damaged_checkpoints_are_errors_not_panics() {
    let root = tempfile::tempdir().unwrap();
    let good = root.path().join("good");
    let mut saved = DdqnPolicy::new(small_ddqn()).unwrap();
    train(&mut saved, 0..20);
    saved.save_checkpoint(&good).unwrap();
    let state = "rl-state-000000.safetensors";

    let mut p = DdqnPolicy::new(small_ddqn()).unwrap();
    let before = p.q_values(&probe()).unwrap();
    let mut damaged = |name: &str, damage: &dyn Fn(&Path)| -> String {
        let dir = root.path().join(name);
        copy_dir(&good, &dir);
        damage(&dir);
        let err = p.load_checkpoint(&dir).expect_err(name);
        assert!(
            matches!(err, RlError::Corrupt { .. } | RlError::NoCheckpoint(_)),
            "{name}: {err:?}"
        );
        assert_eq!(
            p.q_values(&probe()).unwrap(),
            before,
            "{name} changed the policy"
        );
        err.to_string()
    };

    let e = damaged("no manifest", &|d| {
        fs::remove_file(d.join("rl-manifest.json")).unwrap()
    });
    assert!(e.contains("no checkpoint"), "{e}");
    let e = damaged("garbage manifest", &|d| {
        fs::write(d.join("rl-manifest.json"), "{ not json").unwrap()
    });
    assert!(e.contains("not a valid manifest"), "{e}");
    let e = damaged("flipped bit", &|d| {
        let mut bytes = fs::read(d.join(state)).unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x10;
        fs::write(d.join(state), bytes).unwrap();
    });
    assert!(e.contains("checksum"), "{e}");
    let e = damaged("truncated", &|d| {
        let bytes = fs::read(d.join(state)).unwrap();
        fs::write(d.join(state), &bytes[..bytes.len() - 100]).unwrap();
    });
    assert!(e.contains("bytes"), "{e}");
    let e = damaged("missing state", &|d| {
        fs::remove_file(d.join(state)).unwrap()
    });
    assert!(e.contains("cannot read state file"), "{e}");
    // An intact state file whose manifest lies about the replay size.
    let e = damaged("inconsistent manifest", &|d| {
        let text = fs::read_to_string(d.join("rl-manifest.json")).unwrap();
        let mut m: serde_json::Value = serde_json::from_str(&text).unwrap();
        m["replay"]["len"] = serde_json::json!(m["replay"]["len"].as_u64().unwrap() + 1);
        fs::write(d.join("rl-manifest.json"), m.to_string()).unwrap();
    });
    assert!(e.contains("replay.states"), "{e}");
    let e = damaged("wrong format version", &|d| {
        let text = fs::read_to_string(d.join("rl-manifest.json")).unwrap();
        fs::write(
            d.join("rl-manifest.json"),
            text.replace("\"version\": 1", "\"version\": 99"),
        )
        .unwrap();
    });
    assert!(e.contains("unsupported format"), "{e}");

    // The undamaged original still loads.
    p.load_checkpoint(&good).unwrap();
    assert_eq!(
        p.q_values(&probe()).unwrap(),
        saved.q_values(&probe()).unwrap()
    );
}

#[test]
fn loading_into_a_different_replay_capacity_keeps_the_newest() {
    let dir = tempfile::tempdir().unwrap();
    let mut saved = DdqnPolicy::new(small_ddqn()).unwrap();
    train(&mut saved, 0..20);
    saved.save_checkpoint(dir.path()).unwrap();
    let mut smaller = DdqnPolicy::new(DdqnConfig {
        replay_capacity: 100,
        ..small_ddqn()
    })
    .unwrap();
    smaller.load_checkpoint(dir.path()).unwrap();
    assert_eq!(smaller.stats().replay_len, 100);
    assert_eq!(
        smaller.q_values(&probe()).unwrap(),
        saved.q_values(&probe()).unwrap()
    );
}

#[test]
fn evaluation_between_training_leaves_the_curve_alone() {
    // A harness may run greedy evaluation episodes during training; they must not shift
    // the exploration RNG or the counters, or a resumed run could not match.
    let mut with_eval = DdqnPolicy::new(small_ddqn()).unwrap();
    let mut without = DdqnPolicy::new(small_ddqn()).unwrap();
    train(&mut with_eval, 0..10);
    train(&mut without, 0..10);
    with_eval.set_training(false);
    train(&mut with_eval, 100..103);
    with_eval.set_training(true);
    assert_eq!(train(&mut with_eval, 10..20), train(&mut without, 10..20));
    assert_eq!(with_eval.stats(), without.stats());
}

#[test]
fn no_uavs_is_not_an_error() {
    let mut p = DdqnPolicy::new(small_ddqn()).unwrap();
    let empty = observation(0, &[]);
    assert!(p.q_values(&empty).unwrap().is_empty());
    assert!(agents::Policy::decide(&mut p, &empty).unwrap().is_empty());
    let mut e = EnvelopePolicy::new(small_envelope()).unwrap();
    assert!(agents::Policy::decide(&mut e, &empty).unwrap().is_empty());
}

#[test]
fn a_checkpoint_of_the_old_state_layout_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let mut saved = DdqnPolicy::new(small_ddqn()).unwrap();
    train(&mut saved, 0..2);
    saved.save_checkpoint(dir.path()).unwrap();
    // A checkpoint written before the layout was recorded has no `state_layout` key.
    let path = dir.path().join("rl-manifest.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(manifest["state_layout"], agents::features::STATE_LAYOUT);
    manifest.as_object_mut().unwrap().remove("state_layout");
    std::fs::write(&path, manifest.to_string()).unwrap();
    let mut fresh = DdqnPolicy::new(small_ddqn()).unwrap();
    let err = fresh.load_checkpoint(dir.path()).unwrap_err();
    assert!(
        matches!(err, RlError::OldStateLayout { found: 1, .. }),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.contains("state layout 1") && text.contains("retrain"),
        "{text}"
    );
    // A layout-2 checkpoint is refused for what layout 3 added.
    manifest["state_layout"] = 2.into();
    std::fs::write(&path, manifest.to_string()).unwrap();
    let text = fresh.load_checkpoint(dir.path()).unwrap_err().to_string();
    assert!(
        text.contains("state layout 2, before the room features"),
        "{text}"
    );
}
