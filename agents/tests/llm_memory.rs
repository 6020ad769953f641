//! Experience memory: exact k-nearest recall, its appearance in prompts, persistence.

use std::io::Write;

use agents::encoder::{GridEncoder, StateEncoder, UavView};
use agents::llm::memory::{Experience, ExperienceMemory, MemoryConfig, Verdict};
use agents::llm::parse::UavReplyFormat;
use agents::llm::prompt::{
    ExampleStyle, Link, MetaPromptBuilder, MetaUavRow, MetaView, ObservationConfig, PromptConfig,
    PromptStyle, UavPromptBuilder, default_prompts_dir,
};
use agents::llm::{MetaAction, TelecomAction, TransportAction, UavDecision};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn decision(i: usize) -> UavDecision {
    UavDecision {
        transport: TransportAction::ALL[i % 5],
        telecom: TelecomAction::ALL[i % 3],
    }
}

/// Experiences with random states; rewards spread around the good/bad threshold.
fn random_experiences(
    n: usize,
    dim: usize,
    integer: bool,
    seed: u64,
) -> Vec<Experience<UavDecision>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| Experience {
            state: (0..dim)
                .map(|_| {
                    if integer {
                        rng.random_range(-2..=2) as f32
                    } else {
                        rng.random_range(-5.0..5.0)
                    }
                })
                .collect(),
            action: decision(i),
            reward: rng.random_range(-1.0..1.0),
            collided: rng.random_bool(0.1),
            allowed: None,
        })
        .collect()
}

/// Brute force in f64: (distance, index) of the k nearest of one class, ties newest first.
fn brute_force(
    all: &[Experience<UavDecision>],
    cfg: &MemoryConfig,
    class: Verdict,
    query: &[f32],
    k: usize,
) -> Vec<(f64, usize)> {
    let mut v: Vec<(f64, usize)> = all
        .iter()
        .enumerate()
        .filter(|(_, e)| cfg.verdict(e.reward, e.collided) == class)
        .map(|(i, e)| {
            let d2: f64 = e
                .state
                .iter()
                .zip(query)
                .map(|(a, b)| (f64::from(*a) - f64::from(*b)).powi(2))
                .sum();
            (d2.sqrt(), i)
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
    v.truncate(k);
    v
}

#[test]
fn recall_is_exactly_the_brute_force_nearest() {
    let cfg = MemoryConfig::default();
    for (integer, seed) in [(false, 1), (true, 2)] {
        let all = random_experiences(3000, 22, integer, seed);
        let mut mem = ExperienceMemory::in_memory(cfg.clone());
        for e in &all {
            mem.push(e.clone()).unwrap();
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
        for _ in 0..50 {
            let query: Vec<f32> = (0..22)
                .map(|_| rng.random_range(-5.0f32..5.0).round())
                .collect();
            let got = mem.recall(&query);
            for (class, list) in [(Verdict::Good, &got.good), (Verdict::Bad, &got.bad)] {
                let want = brute_force(&all, &cfg, class, &query, cfg.k);
                assert_eq!(list.len(), want.len());
                for (n, (d, i)) in list.iter().zip(&want) {
                    assert!(
                        (f64::from(n.distance) - d).abs() < 1e-3,
                        "distance {} vs {d}",
                        n.distance
                    );
                    if integer {
                        // Exact arithmetic: the very same experiences, ties broken newest first.
                        assert_eq!(n.state, all[*i].state.as_slice());
                        assert_eq!(*n.action, all[*i].action);
                        assert_eq!(n.reward, all[*i].reward);
                    }
                }
            }
        }
    }
}

#[test]
fn ties_prefer_the_newest_experience() {
    let mut mem = ExperienceMemory::in_memory(MemoryConfig {
        k: 2,
        ..MemoryConfig::default()
    });
    for r in [0.1, 0.2, 0.3, 0.4] {
        mem.push(Experience {
            state: vec![1.0, 1.0],
            action: decision(0),
            reward: r,
            collided: false,
            allowed: None,
        })
        .unwrap();
    }
    let rewards: Vec<f64> = mem
        .recall(&[1.0, 1.0])
        .good
        .iter()
        .map(|n| n.reward)
        .collect();
    assert_eq!(rewards, [0.4, 0.3]);
}

#[test]
fn recalled_experiences_appear_in_the_uav_prompt() {
    let obs_cfg = ObservationConfig::default();
    let encoder = GridEncoder::new(obs_cfg.encoder_params());
    let dim = encoder.dim();
    let cfg = |examples| PromptConfig {
        dir: default_prompts_dir(),
        style: PromptStyle::Paper,
        examples,
    };
    let builder = UavPromptBuilder::load(
        &cfg(ExampleStyle::State),
        obs_cfg.clone(),
        UavReplyFormat::Compact,
    )
    .unwrap();
    let brief = UavPromptBuilder::load(&cfg(ExampleStyle::Brief), obs_cfg, UavReplyFormat::Compact)
        .unwrap();
    // Distinct rewards make each experience identifiable in the prompt text.
    let mut mem = ExperienceMemory::in_memory(MemoryConfig::default());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for i in 0..400 {
        let good = i % 2 == 0;
        mem.push(Experience {
            state: (0..dim).map(|_| rng.random_range(-5..=5) as f32).collect(),
            action: decision(i),
            reward: if good {
                0.001 * i as f64 + 0.0005
            } else {
                -0.001 * i as f64 - 0.0005
            },
            collided: false,
            allowed: None,
        })
        .unwrap();
    }
    let obs = encoder.grid(&UavView {
        rows: vec![
            [20.0, 4.0, 12.0, 0.0],
            [35.0, 0.0, 10.0, 0.0],
            [-15.0, 4.0, 14.0, 2.0],
        ],
        gbs_cnt: 2,
        haps_cnt: 1,
    });
    let state = obs.to_vector();
    let prompt = builder
        .build_with_memory(&obs, &state, &mem, Some(Verdict::Good))
        .unwrap();
    let recalled = mem.recall(&state);
    assert_eq!(recalled.good.len(), 5);
    assert_eq!(recalled.bad.len(), 5);
    for n in recalled.good.iter().chain(&recalled.bad) {
        let state = n
            .state
            .iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(" ");
        let line = format!(
            "- State: [{state}], Action: {}, Reward: {:+.2}",
            n.action, n.reward
        );
        assert!(
            prompt.user.contains(&line),
            "missing {line:?} in\n{}",
            prompt.user
        );
    }
    // Good ones under the good heading, bad under the bad one, nearest first.
    let good_at = prompt.user.find("Good examples").unwrap();
    let bad_at = prompt.user.find("Bad examples").unwrap();
    let first_good = prompt
        .user
        .find(&format!("Reward: {:+.2}", recalled.good[0].reward))
        .unwrap();
    let first_bad = prompt
        .user
        .find(&format!("Reward: {:+.2}", recalled.bad[0].reward))
        .unwrap();
    assert!(good_at < first_good && first_good < bad_at && bad_at < first_bad);
    assert!(prompt.user.contains("ego: 1 0 3 0"), "{}", prompt.user);
    assert!(prompt.user.contains("gbs_cnt=2 haps_cnt=1"));
    // The constant part carries no observation, so it is identical for every UAV.
    assert!(!prompt.system.contains("ego:"));
    assert!(prompt.system.contains("JSON string"));
    // The brief style shows the same experiences, without their states, nearest first.
    let short = brief
        .build_with_memory(&obs, &state, &mem, Some(Verdict::Good))
        .unwrap();
    assert_eq!(short.system, prompt.system);
    let mut last = 0;
    for n in &recalled.good {
        let line = format!("- {} {:+.2}", n.action, n.reward);
        let at = short
            .user
            .find(&line)
            .unwrap_or_else(|| panic!("missing {line:?} in\n{}", short.user));
        assert!(at >= last);
        last = at;
    }
    assert!(short.user.len() < prompt.user.len());
}

#[test]
fn the_compact_prompt_carries_every_recalled_experience_in_one_canonical_order() {
    let obs_cfg = ObservationConfig::default();
    let encoder = GridEncoder::new(obs_cfg.encoder_params());
    let builder = UavPromptBuilder::load(
        &PromptConfig::default(),
        obs_cfg.clone(),
        UavReplyFormat::Compact,
    )
    .unwrap();
    let mut mem = ExperienceMemory::in_memory(MemoryConfig::default());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for i in 0..400 {
        mem.push(Experience {
            state: (0..encoder.dim())
                .map(|_| rng.random_range(-5..=5) as f32)
                .collect(),
            action: decision(i),
            reward: if i % 2 == 0 { 0.5 } else { -0.5 },
            collided: i % 4 == 1,
            allowed: None,
        })
        .unwrap();
    }
    let obs = encoder.grid(&UavView {
        rows: vec![[0.0, 4.0, 12.0, 0.0], [35.0, 0.0, 10.0, 0.0]],
        gbs_cnt: 2,
        haps_cnt: 1,
    });
    let state = obs.to_vector();
    let prompt = builder
        .build_with_memory(&obs, &state, &mem, Some(Verdict::Bad))
        .unwrap();
    let lines: Vec<&str> = prompt.user.lines().collect();
    assert_eq!(lines[0], "bs2 h1 last bad", "{}", prompt.user);
    // The ego without its x (always 0), the one neighbour, no padding rows.
    assert_eq!(lines[3], "obs 0 3 0|2 0 3 0", "{}", prompt.user);
    let recalled = mem.recall(&state);
    for (line, list, reward) in [
        (lines[1], &recalled.good, " 5"),
        (lines[2], &recalled.bad, " -5"),
    ] {
        let codes: Vec<String> = list
            .iter()
            .map(|n| {
                let t = n.action.telecom.as_str().trim_start_matches('t');
                let letter = match n.action.transport {
                    TransportAction::Faster => 'F',
                    TransportAction::Slower => 'S',
                    TransportAction::LaneLeft => 'L',
                    TransportAction::LaneRight => 'R',
                    TransportAction::Idle => 'I',
                };
                format!("{letter}{t}")
            })
            .collect();
        for code in &codes {
            assert!(line.contains(code.as_str()), "{code} missing in {line:?}");
        }
        assert_eq!(line.matches(reward).count(), list.len(), "{line:?}");
        let collided = list.iter().filter(|n| n.collided).count();
        assert_eq!(line.matches('!').count(), collided, "{line:?}");
    }
    // The same recollection found in another order renders the same text.
    let mut good = recalled.good.clone();
    good.reverse();
    let again = builder
        .build(&obs, &good, &recalled.bad, Some(Verdict::Bad))
        .unwrap();
    assert_eq!(again, prompt);
    assert!(prompt.system.contains("F1 means FASTER t1"));
}

#[test]
fn recalled_meta_experiences_appear_in_the_meta_prompt() {
    let builder = MetaPromptBuilder::load(
        &PromptConfig {
            dir: default_prompts_dir(),
            style: PromptStyle::Paper,
            examples: ExampleStyle::Brief,
        },
        false,
    )
    .unwrap();
    let obs = MetaView {
        rows: vec![
            MetaUavRow {
                id: 1,
                link: Link::Haps,
                rate_mbps: 28.0,
                priority: 2,
                offloaded: false,
            },
            MetaUavRow {
                id: 4,
                link: Link::Haps,
                rate_mbps: 22.0,
                priority: 4,
                offloaded: false,
            },
            MetaUavRow {
                id: 5,
                link: Link::Tbs,
                rate_mbps: 18.0,
                priority: 3,
                offloaded: true,
            },
        ],
        load_mbps: 100.0,
        capacity_mbps: 100.0,
    };
    // The haps-summary state of this view: B_t/C, 2 on the HAPS, 1 offloaded, 22/C, 18/C.
    let state = vec![1.0, 2.0, 1.0, 0.22, 0.18];
    let mut mem = ExperienceMemory::in_memory(MemoryConfig::default());
    mem.push(Experience {
        state: state.clone(),
        action: MetaAction::Offload([4].into()),
        reward: 1.2,
        collided: false,
        allowed: None,
    })
    .unwrap();
    mem.push(Experience {
        state: state.clone(),
        action: MetaAction::Idle,
        reward: -1.5,
        collided: false,
        allowed: None,
    })
    .unwrap();
    let prompt = builder.build_with_memory(&obs, &state, &mem, None).unwrap();
    assert!(
        prompt.user.contains("- Offload{4} +1.20"),
        "{}",
        prompt.user
    );
    assert!(prompt.user.contains("- Idle -1.50"), "{}", prompt.user);
    assert!(
        prompt.user.contains("4 | HAPS | 22.0 | 4 | no"),
        "{}",
        prompt.user
    );
    assert!(prompt.user.contains("B_t = 100.0 Mbps"));
    assert!(
        prompt
            .user
            .contains("HAPS-served UAVs: 1, 4. Offloaded UAVs: 5."),
        "{}",
        prompt.user
    );
    assert!(prompt.system.contains("C = 100.0 Mbps"));
    assert!(prompt.system.contains("<meta_action>"));
}

#[test]
fn persistence_round_trips_and_appends() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("memory.jsonl");
    let all = random_experiences(50, 6, false, 3);
    {
        let (mut mem, report) =
            ExperienceMemory::<UavDecision>::open(&path, MemoryConfig::default()).unwrap();
        assert_eq!(report.loaded, 0);
        for e in &all[..30] {
            mem.push(e.clone()).unwrap();
        }
    }
    {
        let (mut mem, report) =
            ExperienceMemory::<UavDecision>::open(&path, MemoryConfig::default()).unwrap();
        assert_eq!(report.loaded, 30);
        assert!(report.rejected.is_empty());
        for e in &all[30..] {
            mem.push(e.clone()).unwrap();
        }
    }
    let (mem, report) =
        ExperienceMemory::<UavDecision>::open(&path, MemoryConfig::default()).unwrap();
    assert_eq!(report.loaded, 50);
    let mut fresh = ExperienceMemory::in_memory(MemoryConfig::default());
    for e in &all {
        fresh.push(e.clone()).unwrap();
    }
    assert_eq!(
        (mem.good_len(), mem.bad_len()),
        (fresh.good_len(), fresh.bad_len())
    );
    let q = &all[17].state;
    assert_eq!(mem.recall(q), fresh.recall(q));
}

#[test]
fn corrupt_lines_are_rejected_by_line_number_and_the_rest_kept() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("memory.jsonl");
    let good = |r: f64| {
        serde_json::to_string(&Experience {
            state: vec![1.0, 2.0, 3.0],
            action: decision(1),
            reward: r,
            collided: false,
            allowed: None,
        })
        .unwrap()
    };
    let mut f = std::fs::File::create(&path).unwrap();
    let lines = [
        good(0.5),               // 1 ok
        "{not json".to_string(), // 2
        String::new(),           // 3 blank, skipped silently
        r#"{"state":[1,2],"action":{"transport":"FASTER","telecom":"t1"},"reward":1}"#.into(), // 4 wrong dim
        r#"{"state":[1,2,3],"action":{"transport":"JUMP","telecom":"t1"},"reward":1}"#.into(), // 5 bad action
        r#"{"state":[1,2,3],"action":{"transport":"IDLE","telecom":"t1"},"reward":null}"#.into(), // 6 NaN reward
        r#"{"state":[1,2,3],"action":{"transport":"IDLE","telecom":"t1"},"reward":1,"x":1}"#.into(), // 7 extra key
        good(-0.5),                                         // 8 ok
        format!("{{\"state\":[{}]}}", "1,".repeat(40_000)), // 9 overlong
        good(0.7),                                          // 10 ok
    ];
    for l in &lines {
        writeln!(f, "{l}").unwrap();
    }
    f.write_all(&[0xff, 0xfe, b'\n']).unwrap(); // 11 not UTF-8
    f.write_all(br#"{"state":[1,2,3],"act"#).unwrap(); // 12 partial line from a crash
    drop(f);

    let (mut mem, report) =
        ExperienceMemory::<UavDecision>::open(&path, MemoryConfig::default()).unwrap();
    assert_eq!(report.loaded, 3);
    let bad_lines: Vec<usize> = report.rejected.iter().map(|r| r.line).collect();
    assert_eq!(
        bad_lines,
        [2, 4, 5, 6, 7, 9, 11, 12],
        "{:?}",
        report.rejected
    );
    assert!(
        report.rejected[1].reason.contains("dimensions"),
        "{:?}",
        report.rejected[1]
    );
    assert!(
        report.rejected[5].reason.contains("longer than"),
        "{:?}",
        report.rejected[5]
    );
    assert_eq!(report.path, path);
    assert_eq!((mem.good_len(), mem.bad_len()), (2, 1));

    // Appending after the partial line must not glue the new record to it.
    mem.push(Experience {
        state: vec![0.0, 0.0, 0.0],
        action: decision(2),
        reward: 1.0,
        collided: false,
        allowed: None,
    })
    .unwrap();
    drop(mem);
    let (mem, report) =
        ExperienceMemory::<UavDecision>::open(&path, MemoryConfig::default()).unwrap();
    assert_eq!(report.loaded, 4);
    assert_eq!(mem.len(), 4);
}

#[test]
fn invalid_experiences_are_refused() {
    let mut mem = ExperienceMemory::in_memory(MemoryConfig::default());
    let e = |state: Vec<f32>, reward| Experience {
        state,
        action: decision(0),
        reward,
        collided: false,
        allowed: None,
    };
    assert!(mem.push(e(vec![], 1.0)).is_err());
    mem.push(e(vec![1.0, 2.0], 1.0)).unwrap();
    assert!(mem.push(e(vec![1.0], 1.0)).is_err());
    assert!(mem.push(e(vec![f32::NAN, 1.0], 1.0)).is_err());
    assert!(mem.push(e(vec![1.0, 1.0], f64::INFINITY)).is_err());
    assert_eq!(mem.len(), 1);
    // A query of the wrong dimension recalls nothing rather than panicking.
    assert!(mem.recall(&[1.0]).good.is_empty());
}
