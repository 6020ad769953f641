//! Against a real OpenAI-compatible server, which `SKYLANE_LLM_URL` must name
//! (scripts/test.sh starts the local one; by hand:
//! `scripts/llm-server.sh with cargo test -p agents --test llm_live`).

use std::time::Instant;

use agents::encoder::{EncoderParams, Grid, GridEncoder, UavView};
use agents::llm::parse::UavReplyFormat;
use agents::llm::prompt::{Link, MetaUavRow};
use agents::llm::{
    BatchSummary, Experience, ExperienceMemory, LlmClient, LlmConfig, MemoryConfig,
    MetaPromptBuilder, MetaView, ObservationConfig, PromptConfig, TelecomAction, TransportAction,
    UavDecision, UavPromptBuilder, Verdict,
};

/// The live server's settings; fails the test, saying why, when no server is named.
fn live_config() -> LlmConfig {
    let url = std::env::var("SKYLANE_LLM_URL")
        .ok()
        .filter(|u| !u.is_empty())
        .expect(
            "SKYLANE_LLM_URL is not set: this test needs a running OpenAI-compatible server \
             (scripts/test.sh starts the local one; e.g. http://127.0.0.1:8089/v1)",
        );
    // A tiny model on 2 shared cores takes seconds per reply; be patient, not flaky.
    LlmConfig {
        base_url: url,
        timeout_s: 120.0,
        batch_deadline_s: 300.0,
        ..LlmConfig::default()
    }
}

/// The discretised view of synthetic UAV `i`.
fn grid(i: usize) -> Grid {
    let f = i as f64;
    let view = UavView {
        rows: vec![
            [0.0, 4.0 * (i % 4) as f64, 12.0 + f, 0.0],
            [30.0 - 7.0 * f, 0.0, -2.0, 0.0],
            [-25.0, 4.0, 1.5, 0.0],
        ],
        gbs_cnt: (i % 3) as u32,
        haps_cnt: 1,
    };
    GridEncoder::new(EncoderParams::default()).grid(&view)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_uav_decision_from_the_real_server_is_parsed() {
    let cfg = live_config();
    let builder = UavPromptBuilder::load(
        &PromptConfig::default(),
        ObservationConfig::default(),
        cfg.uav_reply_format(),
    )
    .unwrap();
    let mut memory = ExperienceMemory::in_memory(MemoryConfig::default());
    for i in 0..20 {
        memory
            .push(Experience {
                state: grid(i).to_vector(),
                action: UavDecision {
                    transport: TransportAction::ALL[i % 5],
                    telecom: TelecomAction::ALL[i % 3],
                },
                reward: if i % 2 == 0 { 1.0 } else { -1.0 },
                collided: i % 7 == 0,
                allowed: None,
            })
            .unwrap();
    }
    let prompts = (0..5)
        .map(|i| {
            builder
                .build_with_memory(&grid(i), &grid(i).to_vector(), &memory, Some(Verdict::Good))
                .unwrap()
        })
        .collect();
    let client = LlmClient::new(cfg).unwrap();
    let t0 = Instant::now();
    let results = client.decide_uavs(prompts, &[]).await;
    let summary = BatchSummary::of(&results, t0.elapsed());
    eprintln!("{summary:?}");
    assert_eq!(results.len(), 5);
    for r in &results {
        eprintln!("{:?} in {:?}", r.outcome, r.latency);
    }
    // Schema-constrained output must never be rejected, and with minutes to answer the
    // bundled server answers all five: every decision is a parsed one.
    let parsed = results.iter().filter(|r| r.outcome.is_ok()).count();
    assert_eq!(parsed, 5, "{summary:?}");
    assert!(summary.mean_prompt_tokens > 100.0, "{summary:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn meta_decision_from_the_real_server_names_only_eligible_uavs() {
    let cfg = live_config();
    let builder = MetaPromptBuilder::load(&PromptConfig::default(), true).unwrap();
    let view = MetaView {
        rows: vec![
            MetaUavRow {
                id: 1,
                link: Link::Haps,
                rate_mbps: 28.0,
                priority: 2,
                offloaded: false,
            },
            MetaUavRow {
                id: 2,
                link: Link::Haps,
                rate_mbps: 26.0,
                priority: 3,
                offloaded: false,
            },
            MetaUavRow {
                id: 3,
                link: Link::Haps,
                rate_mbps: 24.0,
                priority: 1,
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
        load_mbps: 112.0,
        capacity_mbps: 100.0,
    };
    let memory = ExperienceMemory::in_memory(MemoryConfig::default());
    // The haps-summary state of this view: B_t/C, 4 on the HAPS, 1 offloaded, 22/C, 18/C.
    let state = [1.12, 4.0, 1.0, 0.22, 0.18];
    let prompt = builder
        .build_with_memory(&view, &state, &memory, None)
        .unwrap();
    let client = LlmClient::new(cfg).unwrap();
    let d = client.decide_meta(prompt, &view.eligibility()).await;
    eprintln!("{:?} in {:?}", d.outcome, d.latency);
    let action = d
        .outcome
        .as_ref()
        .unwrap_or_else(|why| panic!("the server's reply was not parsed: {why:?} / {:?}", d.reply));
    // UAVs 1-4 are on the HAPS, UAV 5 is offloaded: only those may be named.
    match action {
        agents::llm::MetaAction::Offload(ids) => {
            assert!(
                !ids.is_empty() && ids.iter().all(|id| (1..=4).contains(id)),
                "{ids:?}"
            )
        }
        agents::llm::MetaAction::Recall(ids) => assert_eq!(ids.iter().collect::<Vec<_>>(), [&5]),
        agents::llm::MetaAction::Idle => {}
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_free_form_reply_arrives_and_is_parsed_or_rejected_as_unparsable() {
    let cfg = live_config();
    let cfg = LlmConfig {
        structured_output: false,
        ..cfg
    };
    let builder = UavPromptBuilder::load(
        &PromptConfig::default(),
        ObservationConfig::default(),
        UavReplyFormat::Tags,
    )
    .unwrap();
    let memory = ExperienceMemory::in_memory(MemoryConfig::default());
    let prompt = builder
        .build_with_memory(&grid(0), &grid(0).to_vector(), &memory, None)
        .unwrap();
    let client = LlmClient::new(cfg).unwrap();
    let results = client.decide_uavs(vec![prompt], &[]).await;
    assert_eq!(results.len(), 1);
    // A 135M model rarely follows the tag format: the reply must arrive, and it is either
    // parsed or rejected by the parser, never lost to transport trouble.
    let reply = results[0].reply.as_ref().map(|r| &r.content);
    eprintln!("{:?} / {reply:?}", results[0].outcome);
    assert!(reply.is_some(), "no reply: {:?}", results[0].outcome);
    assert!(
        matches!(
            &results[0].outcome,
            Ok(_) | Err(agents::llm::FallbackReason::Rejected(_))
        ),
        "{:?}",
        results[0].outcome
    );
}

#[test]
fn the_local_server_has_as_many_slots_as_the_client_sends_requests_at_once() {
    let cfg = live_config();
    let client = LlmClient::new(cfg.clone()).unwrap();
    let rt = tokio::runtime::Runtime::new().unwrap();
    let slots = rt.block_on(client.server_slots(std::time::Duration::from_secs(30)));
    // scripts/llm-server.sh starts SKYLANE_LLM_SLOTS=4, the default max_in_flight.
    assert_eq!(
        slots,
        Some(cfg.max_in_flight),
        "llama-server's /props total_slots"
    );
    assert_eq!(client.slots_mismatch(slots), None);
}
