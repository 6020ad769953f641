//! The LLM policies end to end: against dead and deliberately misbehaving local servers
//! (fault injection) and against the real local llama-server, which `SKYLANE_LLM_URL`
//! must name (scripts/test.sh starts it and sets the variable).
//! Every decision must be a parsed LLM decision or a counted fallback, and the run must
//! complete with complete traces.

mod common;

use std::io::{Read, Write};
use std::net::TcpListener;

use common::*;

/// What the fake server does with every request.
#[derive(Clone, Copy)]
enum Misbehaviour {
    Garbage,
    Status500,
    Hang,
    /// A well-formed chat reply naming a UAV id that does not exist.
    GhostUav,
}

/// Serves `behaviour` on 127.0.0.1 from a background thread; returns the base URL.
fn serve(behaviour: Misbehaviour) -> String {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    std::thread::spawn(move || {
        for stream in listener.incoming() {
            let Ok(mut stream) = stream else { continue };
            std::thread::spawn(move || {
                let mut buf = [0u8; 65536];
                let _ = stream.read(&mut buf);
                let (status, body) = match behaviour {
                    Misbehaviour::Garbage => {
                        ("200 OK", "\u{1f}\u{8b}this is not json at all".to_string())
                    }
                    Misbehaviour::Status500 => (
                        "500 Internal Server Error",
                        "{\"error\":\"boom\"}".to_string(),
                    ),
                    Misbehaviour::Hang => {
                        std::thread::sleep(std::time::Duration::from_secs(30));
                        return;
                    }
                    Misbehaviour::GhostUav => {
                        let content = r#"{\"action\": \"OFFLOAD\", \"ids\": [999]}"#;
                        (
                            "200 OK",
                            format!(
                                "{{\"choices\":[{{\"message\":{{\"role\":\"assistant\",\"content\":\"{content}\"}}}}]}}"
                            ),
                        )
                    }
                };
                let _ = write!(
                    stream,
                    "HTTP/1.1 {status}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
                    body.len()
                );
            });
        }
    });
    format!("http://127.0.0.1:{port}/v1")
}

/// Runs an llm-llm episode of `steps` steps against `url`, each request given `timeout`
/// seconds; returns decisions.csv and episodes.csv.
fn run_against(
    url: &str,
    dir: &std::path::Path,
    steps: u32,
    timeout: &str,
) -> (
    Vec<String>,
    Vec<csv::StringRecord>,
    Vec<String>,
    Vec<csv::StringRecord>,
) {
    // The batch deadline follows the timeout, so a busy server's replies are waited for.
    let lenient = format!("time_gap_s = 2.0\n\n[agents.llm.client]\nbatch_deadline_s = {timeout}");
    let scenario = scenario_copy(
        dir,
        &[
            ("steps = 30", &format!("steps = {steps}")),
            ("time_gap_s = 2.0", &lenient),
        ],
    );
    let out = dir.join("out");
    ok(&skylane(&[
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--policy",
        "llm-llm",
        "--llm-base-url",
        url,
        "--llm-timeout",
        timeout,
        "--out",
        out.to_str().unwrap(),
    ]));
    let (dh, decisions) = read_csv(&out.join("decisions.csv"));
    let (eh, episodes) = read_csv(&out.join("episodes.csv"));
    (dh, decisions, eh, episodes)
}

#[test]
fn every_fault_completes_the_run_and_counts_every_fallback() {
    let dead = {
        // A port that was just free: nothing listens, so connections are refused.
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = listener.local_addr().unwrap().port();
        drop(listener);
        format!("http://127.0.0.1:{port}/v1")
    };
    let cases = [
        ("refused", dead),
        ("garbage", serve(Misbehaviour::Garbage)),
        ("500", serve(Misbehaviour::Status500)),
        ("hang", serve(Misbehaviour::Hang)),
        ("ghost uav", serve(Misbehaviour::GhostUav)),
    ];
    for (name, url) in cases {
        let dir = tempfile::tempdir().unwrap();
        let (dh, decisions, eh, episodes) = run_against(&url, dir.path(), 3, "1");
        // 5 UAVs x 3 steps, plus the meta-controller at step 0 (every 5 steps).
        assert_eq!(decisions.len(), 16, "{name}: one row per decision");
        let fell_back = column(&dh, "fell_back");
        assert!(
            decisions.iter().all(|r| &r[fell_back] == "true"),
            "{name}: all fall back"
        );
        let action = column(&dh, "action");
        for r in &decisions {
            let expected = if &r[column(&dh, "level")] == "meta" {
                "Idle"
            } else {
                "IDLE t1"
            };
            assert_eq!(&r[action], expected, "{name}: the safe default is taken");
        }
        assert_eq!(&episodes[0][column(&eh, "llm_fallbacks")], "16", "{name}");
        assert_eq!(
            &episodes[0][column(&eh, "steps")],
            "3",
            "{name}: the run completes"
        );
    }
}

/// The server's base URL ending in `/v1` exactly once: scripts/llm-server.sh sets
/// SKYLANE_LLM_URL with `/v1` already, and a second one answers 404 to every request.
fn base_url(url: &str) -> String {
    let url = url.trim_end_matches('/');
    let url = url.strip_suffix("/v1").unwrap_or(url);
    format!("{url}/v1")
}

/// Of the 11 decisions of the real-server run, at least this many must be parsed: the
/// bundled server answers every one within 120 s on this machine; one is allowed to time
/// out on a loaded one.
const MIN_PARSED: usize = 10;

#[test]
fn real_local_server_decisions_are_parsed() {
    let url = std::env::var("SKYLANE_LLM_URL").expect(
        "SKYLANE_LLM_URL is not set: this test needs the real local llama-server; run it through \
         scripts/test.sh, or `scripts/llm-server.sh with cargo test --test llm`",
    );
    let dir = tempfile::tempdir().unwrap();
    let (dh, decisions, eh, episodes) = run_against(&base_url(&url), dir.path(), 2, "120");
    assert_eq!(decisions.len(), 11, "5 UAVs x 2 steps + 1 meta decision");
    let fell_back = column(&dh, "fell_back");
    let fallbacks = decisions.iter().filter(|r| &r[fell_back] == "true").count();
    assert!(
        decisions.len() - fallbacks >= MIN_PARSED,
        "only {} of 11 decisions parsed (at least {MIN_PARSED} must be)",
        decisions.len() - fallbacks
    );
    assert_eq!(
        episodes[0][column(&eh, "llm_fallbacks")]
            .parse::<usize>()
            .unwrap(),
        fallbacks
    );
    for r in decisions.iter().filter(|r| &r[fell_back] == "false") {
        let prompt_tokens: u32 = r[column(&dh, "prompt_tokens")].parse().unwrap();
        assert!(prompt_tokens > 0, "the server reported usage");
        // llama.cpp's own count of the tokens it processed anew, below the prompt's size
        // wherever its prefix cache held the constant system part.
        let uncached: u32 = r[column(&dh, "uncached_tokens")].parse().unwrap();
        assert!(uncached <= prompt_tokens, "{uncached} > {prompt_tokens}");
        let action = &r[column(&dh, "action")];
        let words: Vec<&str> = action.split(' ').collect();
        let uav_action = matches!(
            words.as_slice(),
            [transport, telecom]
                if ["FASTER", "SLOWER", "LANE_LEFT", "LANE_RIGHT", "IDLE"].contains(transport)
                    && ["t1", "t2", "t3"].contains(telecom)
        );
        let valid = uav_action
            || action == "Idle"
            || action.starts_with("Offload")
            || action.starts_with("Recall");
        assert!(valid, "parsed action: {action}");
    }
    eprintln!(
        "real server: {} decisions, {fallbacks} fallbacks",
        decisions.len()
    );
}

#[test]
fn the_api_key_never_reaches_run_json_or_traces() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(dir.path(), &[("steps = 30", "steps = 2")]);
    let out = dir.path().join("out");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_skylane"))
        .args([
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--policy",
            "llm-llm",
            "--llm-base-url",
            "http://127.0.0.1:9/v1",
            "--llm-timeout",
            "0.5",
            "--llm-log",
            "--out",
            out.to_str().unwrap(),
        ])
        .env("OPENAI_API_KEY", "sk-secret-do-not-leak")
        .output()
        .unwrap();
    ok(&output);
    assert!(!String::from_utf8_lossy(&output.stderr).contains("sk-secret"));
    for entry in std::fs::read_dir(&out).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            !text.contains("sk-secret"),
            "{} leaks the key",
            path.display()
        );
    }
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(
        run["scenario"]["agents"]["llm"]["client"]["base_url"],
        "http://127.0.0.1:9/v1"
    );
}

/// `skylane train` for an LLM policy on a 2-step scenario against `url`.
fn train_llm(
    scenario: &std::path::Path,
    policy: &str,
    url: &str,
    out: &std::path::Path,
    episodes: u32,
    extra: &[&str],
) -> std::process::Output {
    let episodes = episodes.to_string();
    let mut args = vec![
        "train",
        "--scenario",
        scenario.to_str().unwrap(),
        "--policy",
        policy,
        "--episodes",
        &episodes,
        "--checkpoint-every",
        "1",
        "--llm-base-url",
        url,
        "--llm-timeout",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    skylane(&args)
}

fn lines(path: &std::path::Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().count()
}

#[test]
fn llm_llm_training_grows_its_memory_and_a_resumed_run_continues_its_counter() {
    // A garbage server makes every decision a fast fallback; the mechanics are the same.
    let url = serve(Misbehaviour::Garbage);
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(dir.path(), &[("steps = 30", "steps = 2")]);
    let out = dir.path().join("train");
    ok(&train_llm(&scenario, "llm-llm", &url, &out, 1, &[]));
    let memory = out.join("checkpoint/memory.jsonl");
    assert_eq!(lines(&memory), 10, "5 UAVs x 2 steps of experience");
    assert_eq!(lines(&out.join("checkpoint/memory-meta.jsonl")), 1);

    let refused = user_error(&train_llm(&scenario, "llm-llm", &url, &out, 2, &[]));
    assert!(refused.contains("--resume"), "{refused}");
    let refused = user_error(&train_llm(
        &scenario,
        "llm-llm",
        &url,
        &out,
        2,
        &["--resume", "--memory", "elsewhere.jsonl"],
    ));
    assert!(refused.contains("--memory"), "{refused}");

    ok(&train_llm(
        &scenario,
        "llm-llm",
        &url,
        &out,
        2,
        &["--resume"],
    ));
    assert_eq!(lines(&memory), 20, "the memory persisted and grew");
    let (h, curve) = read_csv(&out.join("train.csv"));
    let episodes: Vec<&str> = curve.iter().map(|r| &r[column(&h, "episode")]).collect();
    assert_eq!(episodes, ["0", "1"]);
    let transitions: Vec<&str> = curve
        .iter()
        .map(|r| &r[column(&h, "transitions")])
        .collect();
    assert_eq!(transitions, ["10", "20"]);
    let done = ok(&train_llm(
        &scenario,
        "llm-llm",
        &url,
        &out,
        2,
        &["--resume"],
    ));
    assert!(done.contains("already trained 2 episodes"), "{done}");
}

#[test]
fn llm_ddqn_executes_its_ddqn_telecom_choice_and_refuses_a_ddqn_checkpoint() {
    let url = serve(Misbehaviour::Garbage);
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(dir.path(), &[("steps = 30", "steps = 2")]);
    let out = dir.path().join("train");
    ok(&train_llm(&scenario, "llm-ddqn", &url, &out, 1, &[]));
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("checkpoint/rl-manifest.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(manifest["policy"], "llm-ddqn");
    assert_eq!(
        manifest["action_count"], 3,
        "the DDQN head chooses telecom only"
    );

    // Every UAV decision is the LLM's transport (IDLE, its fallback here) with the
    // telecom action the DDQN chose, and that is what the step trace executed.
    let (dh, decisions) = read_csv(&out.join("decisions.csv"));
    let (sh, steps) = read_csv(&out.join("steps.csv"));
    assert_eq!(decisions.len(), 10);
    assert_eq!(steps.len(), decisions.len(), "a step row per UAV decision");
    for step in &steps {
        let decision = decisions
            .iter()
            .find(|d| {
                d[column(&dh, "step")] == step[column(&sh, "step")]
                    && d[column(&dh, "uav")] == step[column(&sh, "uav")]
            })
            .expect("a decision per UAV step");
        assert_eq!(
            &decision[column(&dh, "action")],
            &format!("IDLE {}", &step[column(&sh, "telecom")])
        );
        assert_eq!(&step[column(&sh, "action")], "IDLE");
    }

    let run = |checkpoint: &std::path::Path, out: &str| {
        skylane(&[
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--policy",
            "llm-ddqn",
            "--checkpoint",
            checkpoint.to_str().unwrap(),
            "--llm-base-url",
            &url,
            "--llm-timeout",
            "1",
            "--out",
            dir.path().join(out).to_str().unwrap(),
        ])
    };
    ok(&run(&out.join("checkpoint"), "run"));
    let ddqn = dir.path().join("ddqn");
    ok(&skylane(&[
        "train",
        "--scenario",
        scenario.to_str().unwrap(),
        "--policy",
        "ddqn",
        "--episodes",
        "1",
        "--out",
        ddqn.to_str().unwrap(),
    ]));
    let refused = user_error(&run(&ddqn.join("checkpoint"), "refused"));
    assert!(
        refused.contains("'ddqn' policy, not 'llm-ddqn'"),
        "{refused}"
    );
}

/// Five UAVs packed so that the shield masks something at once: uav0 at 20 m/s closes on
/// a slow uav1 in its lane, with uav2 and uav3 level with it in the lanes on either side.
const PACKED_DEMAND: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<routes>
    <vType id="uav" vClass="passenger" carFollowModel="IDM" laneChangeModel="LC2013"
           length="2.0" width="2.0" minGap="5.0" accel="2.5" decel="4.5" emergencyDecel="9.0"
           maxSpeed="20.0" desiredMaxSpeed="20.0" speedFactor="1.0" speedDev="0.0" tau="1.0" delta="4"/>
    <route id="along" edges="corridor"/>
    <vehicle id="uav0" type="uav" route="along" depart="0.00" departLane="1" departPos="100" departSpeed="20"/>
    <vehicle id="uav1" type="uav" route="along" depart="0.00" departLane="1" departPos="140" departSpeed="5"/>
    <vehicle id="uav2" type="uav" route="along" depart="0.00" departLane="2" departPos="101" departSpeed="20"/>
    <vehicle id="uav3" type="uav" route="along" depart="0.00" departLane="0" departPos="99" departSpeed="20"/>
    <vehicle id="uav4" type="uav" route="along" depart="0.00" departLane="3" departPos="300" departSpeed="15"/>
</routes>
"#;

#[test]
fn real_local_server_decides_within_the_shield_mask() {
    let url = std::env::var("SKYLANE_LLM_URL").expect(
        "SKYLANE_LLM_URL is not set: this test needs the real local llama-server; run it through \
         scripts/test.sh, or `scripts/llm-server.sh with cargo test --test llm`",
    );
    let dir = tempfile::tempdir().unwrap();
    // A busy shared machine can take minutes for a step's replies: the deadline is
    // lifted so that the test sees the server's answers, not its own timeouts.
    let lenient = "time_gap_s = 2.0\n\n[agents.llm.client]\nbatch_deadline_s = 600.0";
    let scenario = scenario_copy(
        dir.path(),
        &[("steps = 30", "steps = 2"), ("time_gap_s = 2.0", lenient)],
    );
    let demand = dir.path().join("packed.rou.xml");
    std::fs::write(&demand, PACKED_DEMAND).unwrap();
    let out = dir.path().join("out");
    ok(&skylane(&[
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--demand",
        demand.to_str().unwrap(),
        "--policy",
        "llm-llm",
        "--shield",
        "ttc",
        "--llm-base-url",
        &base_url(&url),
        "--llm-timeout",
        "300",
        "--memory",
        dir.path().join("memory.jsonl").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let (sh, steps) = read_csv(&out.join("steps.csv"));
    let (dh, decisions) = read_csv(&out.join("decisions.csv"));
    let (mask, chosen) = (column(&sh, "shield_mask"), column(&sh, "shield_chosen"));
    let masked = steps.iter().filter(|r| &r[mask] != "LIRFS").count();
    assert!(masked > 0, "the packed start masks some action");
    // Every UAV decision, as the LLM made it, lies in the mask its UAV decided under.
    let uav_decisions: Vec<_> = decisions
        .iter()
        .filter(|r| &r[column(&dh, "level")] == "uav")
        .collect();
    assert_eq!(
        uav_decisions.len(),
        steps.len(),
        "one decision per UAV-step"
    );
    let mut answered_masked = 0;
    for (decision, step) in uav_decisions.iter().zip(&steps) {
        assert_eq!(decision[column(&dh, "uav")], step[column(&sh, "uav")]);
        let transport: agents::TransportAction = decision[column(&dh, "action")]
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(transport.as_str(), &step[chosen]);
        assert!(
            step[mask].contains(transport.letter()),
            "{} chose {transport} outside its mask {}",
            &step[column(&sh, "uav")],
            &step[mask]
        );
        // A reply the masked schema had broken would be a rejected or garbled fallback;
        // a busy server's timeouts are not the mask's doing (and fall back within it).
        let reason = &decision[column(&dh, "reason")];
        assert!(
            !reason.starts_with("rejected") && !reason.starts_with("garbled"),
            "{} fell back because of its reply: {reason}",
            &step[column(&sh, "uav")]
        );
        if &decision[column(&dh, "fell_back")] == "false" && &step[mask] != "LIRFS" {
            answered_masked += 1;
        }
    }
    assert!(
        answered_masked > 0,
        "the server answered no UAV under a mask (all timed out?)"
    );
    // The memory records the mask of every masked step.
    let memory = std::fs::read_to_string(dir.path().join("memory.jsonl")).unwrap();
    assert_eq!(memory.matches("\"allowed\"").count(), masked);
    eprintln!(
        "shielded llm-llm: {} UAV decisions, {masked} under a mask ({answered_masked} of them \
         answered by the server), all within it",
        uav_decisions.len()
    );
}
