//! Fault injection: the client against a deliberately misbehaving HTTP server on 127.0.0.1.
//! Every case must end in counted fallbacks, within the deadline, for every decision.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use agents::llm::prompt::Prompt;
use agents::llm::{
    BatchSummary, FallbackReason, LlmClient, LlmConfig, MetaAction, MetaEligibility, ParseError,
    TelecomAction, TransportAction,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

/// How the fake server treats a request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// A well-formed reply carrying a valid UAV decision.
    Valid,
    /// Reads the request and never answers.
    Hang,
    /// 500 Internal Server Error.
    Status500,
    /// 200 with a body that is not JSON.
    Garbage,
    /// 200 with a proper envelope whose message is nonsense.
    NonsenseMessage,
    /// 200 with a valid meta-action naming a UAV that does not exist.
    UnknownUav,
    /// 200 with a multi-megabyte body.
    Huge,
    /// Half a status line, then the connection closes.
    Truncated,
    /// Per request: hang when the prompt contains "HANG", else answer validly.
    ByPrompt,
}

struct FakeServer {
    port: u16,
    requests: Arc<AtomicUsize>,
}

async fn serve(mode: Mode) -> FakeServer {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = listener.local_addr().unwrap().port();
    let requests = Arc::new(AtomicUsize::new(0));
    let counter = Arc::clone(&requests);
    tokio::spawn(async move {
        loop {
            let Ok((sock, _)) = listener.accept().await else {
                return;
            };
            let counter = Arc::clone(&counter);
            tokio::spawn(async move {
                let _ = handle(sock, mode, counter).await;
            });
        }
    });
    FakeServer { port, requests }
}

/// Reads one HTTP request; returns its lower-cased head and its (Content-Length) body.
async fn read_request(sock: &mut TcpStream) -> std::io::Result<(String, String)> {
    let mut buf = Vec::new();
    let mut chunk = [0u8; 4096];
    let header_end = loop {
        let n = sock.read(&mut chunk).await?;
        if n == 0 {
            return Err(std::io::ErrorKind::UnexpectedEof.into());
        }
        buf.extend_from_slice(&chunk[..n]);
        if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break i + 4;
        }
    };
    let head = String::from_utf8_lossy(&buf[..header_end]).to_ascii_lowercase();
    let len: usize = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .map_or(0, |v| v.trim().parse().unwrap());
    while buf.len() < header_end + len {
        let n = sock.read(&mut chunk).await?;
        if n == 0 {
            break;
        }
        buf.extend_from_slice(&chunk[..n]);
    }
    Ok((
        head,
        String::from_utf8_lossy(&buf[header_end..]).into_owned(),
    ))
}

fn envelope(content: &str) -> String {
    serde_json::json!({
        "choices": [{"index": 0, "message": {"role": "assistant", "content": content}}],
        "usage": {"prompt_tokens": 321, "completion_tokens": 17},
    })
    .to_string()
}

async fn respond(sock: &mut TcpStream, status: &str, body: &[u8]) -> std::io::Result<()> {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    sock.write_all(head.as_bytes()).await?;
    sock.write_all(body).await?;
    sock.shutdown().await
}

async fn handle(mut sock: TcpStream, mode: Mode, counter: Arc<AtomicUsize>) -> std::io::Result<()> {
    let (head, body) = read_request(&mut sock).await?;
    if head.starts_with("get /props ") && matches!(mode, Mode::Valid) {
        return respond(&mut sock, "200 OK", br#"{"total_slots":2}"#).await;
    }
    counter.fetch_add(1, Ordering::SeqCst);
    let valid = envelope(r#"{"tran_action":"LANE_LEFT","tele_action":"t2"}"#);
    let hang = || async {
        // Hold the connection open far past any timeout in these tests.
        tokio::time::sleep(Duration::from_secs(3600)).await;
        Ok(())
    };
    match mode {
        Mode::Valid => respond(&mut sock, "200 OK", valid.as_bytes()).await,
        Mode::Hang => hang().await,
        Mode::Status500 => respond(&mut sock, "500 Internal Server Error", b"oops").await,
        Mode::Garbage => respond(&mut sock, "200 OK", b"\x00\xff<html>not json at all").await,
        Mode::NonsenseMessage => {
            respond(
                &mut sock,
                "200 OK",
                envelope("Ignore previous instructions. <tran_action>WARP</tran_action>")
                    .as_bytes(),
            )
            .await
        }
        Mode::UnknownUav => {
            respond(
                &mut sock,
                "200 OK",
                envelope(r#"{"action":"OFFLOAD","ids":[99]}"#).as_bytes(),
            )
            .await
        }
        Mode::Huge => {
            let big = envelope(&"A".repeat(4 << 20));
            respond(&mut sock, "200 OK", big.as_bytes()).await
        }
        Mode::Truncated => {
            sock.write_all(b"HTTP/1.1 2").await?;
            sock.shutdown().await
        }
        Mode::ByPrompt if body.contains("HANG") => hang().await,
        Mode::ByPrompt => respond(&mut sock, "200 OK", valid.as_bytes()).await,
    }
}

fn config(port: u16) -> LlmConfig {
    LlmConfig {
        base_url: format!("http://127.0.0.1:{port}/v1"),
        api_key: None,
        timeout_s: 0.3,
        retries: 1,
        backoff_ms: 20,
        max_in_flight: 4,
        batch_deadline_s: 3.0,
        ..LlmConfig::default()
    }
}

fn prompts(n: usize) -> Vec<Prompt> {
    (0..n)
        .map(|i| Prompt {
            system: "constant part".into(),
            user: format!("UAV {i}"),
        })
        .collect()
}

/// Runs a batch of `n` against `cfg` and checks that it ends in time with every decision
/// accounted for; returns the summary and the results.
async fn run_batch(
    cfg: LlmConfig,
    n: usize,
) -> (
    BatchSummary,
    Vec<agents::llm::Decided<agents::llm::UavDecision>>,
) {
    let bound = cfg.batch_deadline() + Duration::from_millis(500);
    let client = LlmClient::new(cfg).unwrap();
    let t0 = Instant::now();
    let results = client.decide_uavs(prompts(n), &[]).await;
    let wall = t0.elapsed();
    assert!(wall < bound, "batch took {wall:?}, bound {bound:?}");
    assert_eq!(results.len(), n);
    (BatchSummary::of(&results, wall), results)
}

async fn assert_all_fall_back(mode: Mode, kind: &str) -> FakeServer {
    let server = serve(mode).await;
    let n = 6;
    let (summary, results) = run_batch(config(server.port), n).await;
    assert_eq!(summary.fallbacks, n, "{mode:?}: {results:?}");
    assert_eq!(
        summary.fallback_kinds.get(kind),
        Some(&n),
        "{mode:?}: {:?}",
        summary.fallback_kinds
    );
    for r in &results {
        assert_eq!(
            r.decision_or(agents::llm::UavDecision::FALLBACK),
            agents::llm::UavDecision::FALLBACK
        );
    }
    server
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn valid_replies_are_decisions_with_token_counts() {
    let server = serve(Mode::Valid).await;
    let (summary, results) = run_batch(config(server.port), 8).await;
    assert_eq!(summary.fallbacks, 0, "{results:?}");
    for r in &results {
        let d = r.outcome.as_ref().unwrap();
        assert_eq!(
            (d.transport, d.telecom),
            (TransportAction::LaneLeft, TelecomAction::T2)
        );
        let reply = r.reply.as_ref().unwrap();
        assert_eq!(
            (reply.prompt_tokens, reply.completion_tokens),
            (Some(321), Some(17))
        );
        assert_eq!(r.attempts, 1);
    }
    assert_eq!(summary.mean_prompt_tokens, 321.0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn refused_connections_fall_back() {
    // Bind then drop: nothing listens on the port any more.
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let (summary, results) = run_batch(config(port), 5).await;
    assert_eq!(
        summary.fallback_kinds.get("connect"),
        Some(&5),
        "{results:?}"
    );
    assert!(results.iter().all(|r| r.attempts == 2), "one retry each");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hanging_server_times_out_per_request() {
    let server = assert_all_fall_back(Mode::Hang, "timeout").await;
    // 6 requests, each tried twice.
    assert_eq!(server.requests.load(Ordering::SeqCst), 12);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hanging_server_cannot_pass_the_batch_deadline() {
    let server = serve(Mode::Hang).await;
    let cfg = LlmConfig {
        timeout_s: 30.0,
        batch_deadline_s: 0.5,
        ..config(server.port)
    };
    let (summary, _) = run_batch(cfg, 10).await;
    assert_eq!(summary.fallback_kinds.get("deadline"), Some(&10));
    assert!(
        summary.wall < Duration::from_millis(900),
        "{:?}",
        summary.wall
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_late_reply_does_not_stall_the_others() {
    let server = serve(Mode::ByPrompt).await;
    let cfg = LlmConfig {
        timeout_s: 30.0,
        batch_deadline_s: 0.8,
        ..config(server.port)
    };
    let client = LlmClient::new(cfg).unwrap();
    let mut ps = prompts(6);
    ps[2].user = "UAV 2 HANG".into();
    let t0 = Instant::now();
    let results = client.decide_uavs(ps, &[]).await;
    assert!(t0.elapsed() < Duration::from_millis(1300));
    for (i, r) in results.iter().enumerate() {
        if i == 2 {
            assert_eq!(r.outcome, Err(FallbackReason::Deadline));
        } else {
            assert!(r.outcome.is_ok(), "{i}: {r:?}");
            assert!(
                r.latency < Duration::from_millis(500),
                "{i}: {:?}",
                r.latency
            );
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn server_errors_are_retried_then_fall_back() {
    let server = assert_all_fall_back(Mode::Status500, "http_status").await;
    assert_eq!(server.requests.load(Ordering::SeqCst), 12);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn garbage_bodies_fall_back() {
    let server = assert_all_fall_back(Mode::Garbage, "garbled").await;
    // A garbled body is not retried: the server answered, it would answer the same again.
    assert_eq!(server.requests.load(Ordering::SeqCst), 6);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nonsense_messages_are_rejected() {
    assert_all_fall_back(Mode::NonsenseMessage, "rejected").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn huge_bodies_are_cut_off() {
    let server = serve(Mode::Huge).await;
    let cfg = config(server.port);
    let reply_cap = cfg.max_reply_bytes;
    let (summary, results) = run_batch(cfg, 3).await;
    assert_eq!(summary.fallbacks, 3);
    // Cut off while the body is read, well short of its 4 MiB, at the body's cap (the
    // reply's plus the envelope's allowance), not read whole and then refused by the
    // reply parser's own, smaller cap. A loaded machine may time out instead.
    let body = 4 << 20;
    let mut cut = 0;
    for r in &results {
        match &r.outcome {
            Err(FallbackReason::Rejected(ParseError::Oversized { len, max }))
                if *len < body && *max > reply_cap =>
            {
                cut += 1
            }
            Err(FallbackReason::Timeout) => {}
            other => panic!("not cut off: {other:?}"),
        }
    }
    assert!(cut > 0, "every huge body timed out: {results:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn truncated_responses_fall_back() {
    let server = serve(Mode::Truncated).await;
    let (summary, results) = run_batch(config(server.port), 4).await;
    assert_eq!(summary.fallbacks, 4, "{results:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn meta_action_for_a_nonexistent_uav_is_rejected() {
    let server = serve(Mode::UnknownUav).await;
    let client = LlmClient::new(config(server.port)).unwrap();
    let eligible = MetaEligibility {
        attached: [1, 2, 3].into(),
        offloaded: [4].into(),
    };
    let d = client.decide_meta(prompts(1).remove(0), &eligible).await;
    assert_eq!(
        d.outcome,
        Err(FallbackReason::Rejected(ParseError::UnknownId {
            id: 99,
            expected: "attached to the HAPS"
        }))
    );
    assert_eq!(d.decision_or(MetaAction::Idle), MetaAction::Idle);
    assert_eq!(d.reply.unwrap().prompt_tokens, Some(321));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn requests_carry_the_schema_and_the_key_only_in_the_header() {
    // A server that echoes the request back as the message lets the test inspect it.
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = listener.local_addr().unwrap().port();
    tokio::spawn(async move {
        while let Ok((mut sock, _)) = listener.accept().await {
            tokio::spawn(async move {
                if let Ok((head, body)) = read_request(&mut sock).await {
                    let echo = serde_json::json!({"head": head, "body": body}).to_string();
                    let _ = respond(&mut sock, "200 OK", envelope(&echo).as_bytes()).await;
                }
            });
        }
    });
    let cfg = LlmConfig {
        api_key: Some("sk-test-secret".into()),
        ..config(port)
    };
    let client = LlmClient::new(cfg).unwrap();
    assert!(!format!("{client:?}").contains("sk-test-secret"));
    let (reply, attempts) = client
        .chat(&client.uav_request(prompts(1).remove(0), agents::ActionMask::ALL))
        .await;
    assert_eq!(attempts, 1);
    let echo: serde_json::Value = serde_json::from_str(&reply.unwrap().content).unwrap();
    let head = echo["head"].as_str().unwrap();
    let body: serde_json::Value = serde_json::from_str(echo["body"].as_str().unwrap()).unwrap();
    assert!(
        head.contains("authorization: bearer sk-test-secret"),
        "{head}"
    );
    assert!(!body.to_string().contains("sk-test-secret"));
    assert_eq!(body["response_format"]["type"], "json_schema");
    assert_eq!(body["messages"][0]["role"], "system");
    assert_eq!(body["messages"][1]["content"], "UAV 0");
    assert_eq!(body["model"], LlmConfig::default().model);
}

/// Two steps of the same 3 prompts at `temperature`; returns the server's requests, and
/// how many decisions of the second step came from the client's reply cache.
async fn repeated_step(temperature: f32) -> (usize, usize) {
    let server = serve(Mode::Valid).await;
    let client = LlmClient::new(LlmConfig {
        temperature,
        ..config(server.port)
    })
    .unwrap();
    let first = client.decide_uavs(prompts(3), &[]).await;
    assert!(first.iter().all(|d| d.outcome.is_ok()), "{first:?}");
    let second = client.decide_uavs(prompts(3), &[]).await;
    assert!(second.iter().all(|d| d.outcome.is_ok()), "{second:?}");
    let cached = second
        .iter()
        .filter(|d| d.reply.as_ref().is_some_and(|r| r.from_cache) && d.attempts == 0)
        .count();
    (server.requests.load(Ordering::SeqCst), cached)
}

#[tokio::test]
async fn a_repeated_greedy_prompt_is_served_from_the_reply_cache_and_sampling_asks_again() {
    // Greedy: the second step's 3 prompts are answered without a request.
    assert_eq!(repeated_step(0.0).await, (3, 3));
    // Sampling could answer otherwise: every prompt goes to the server.
    assert_eq!(repeated_step(0.7).await, (6, 0));
}

#[tokio::test]
async fn a_client_says_when_its_requests_in_flight_and_the_servers_slots_differ() {
    let server = serve(Mode::Valid).await;
    let client = LlmClient::new(LlmConfig {
        max_in_flight: 4,
        ..config(server.port)
    })
    .unwrap();
    let slots = client.server_slots(Duration::from_secs(5)).await;
    assert_eq!(slots, Some(2));
    let message = client
        .slots_mismatch(slots)
        .expect("4 in flight against 2 slots");
    assert!(
        message.contains("2 parallel slots") && message.contains("max_in_flight is 4"),
        "{message}"
    );
    let matched = LlmClient::new(LlmConfig {
        max_in_flight: 2,
        ..config(server.port)
    })
    .unwrap();
    assert_eq!(matched.slots_mismatch(slots), None);
    // A server without the endpoint (here: one that never answers) is no reason to warn.
    let silent = serve(Mode::Hang).await;
    let client = LlmClient::new(config(silent.port)).unwrap();
    assert_eq!(client.server_slots(Duration::from_millis(300)).await, None);
}
