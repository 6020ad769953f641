//! A scripted OpenAI-compatible peer that answers deterministically: every reply is a
//! function of the request body alone, so an LLM policy run against it gives the same
//! traces on every machine and at any speed. It is a test peer, never a stand-in for the
//! real server in the end-to-end LLM tests.
//!
//! A UAV request's schema is a string enum of the allowed decisions (codes such as "F1",
//! or "ACTION tele" pairs); the peer picks one by a hash of the prompt. A meta request's schema is a `oneOf` of
//! OFFLOAD / RECALL / IDLE branches; the peer picks a branch the same way and names the
//! first eligible UAV.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde_json::{Value, json};

/// A running peer: its base URL and how many requests it answered.
pub struct ScriptedLlm {
    /// `http://127.0.0.1:PORT/v1`.
    pub url: String,
    requests: Arc<AtomicUsize>,
}

impl ScriptedLlm {
    /// Starts the peer on a free loopback port, serving from background threads.
    pub fn start() -> ScriptedLlm {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = listener.local_addr().unwrap().port();
        let requests = Arc::new(AtomicUsize::new(0));
        let counter = Arc::clone(&requests);
        std::thread::spawn(move || {
            for stream in listener.incoming().flatten() {
                let counter = Arc::clone(&counter);
                std::thread::spawn(move || serve_connection(stream, &counter));
            }
        });
        ScriptedLlm {
            url: format!("http://127.0.0.1:{port}/v1"),
            requests,
        }
    }

    /// Requests answered so far.
    pub fn requests(&self) -> usize {
        self.requests.load(Ordering::SeqCst)
    }
}

/// Answers every request of one (keep-alive) connection until the client closes it.
fn serve_connection(stream: TcpStream, counter: &AtomicUsize) {
    let mut writer = stream.try_clone().unwrap();
    let mut reader = BufReader::new(stream);
    while let Some(body) = read_request(&mut reader) {
        counter.fetch_add(1, Ordering::SeqCst);
        let reply = envelope(&answer(&body)).to_string();
        let head = format!(
            "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
            reply.len()
        );
        if writer.write_all(head.as_bytes()).is_err() || writer.write_all(reply.as_bytes()).is_err()
        {
            return;
        }
    }
}

/// One request's JSON body; `None` once the connection closes.
fn read_request(reader: &mut BufReader<TcpStream>) -> Option<Value> {
    let mut length = 0usize;
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line).ok()? == 0 {
            return None;
        }
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some((name, value)) = line.split_once(':')
            && name.eq_ignore_ascii_case("content-length")
        {
            length = value.trim().parse().ok()?;
        }
    }
    let mut body = vec![0u8; length];
    reader.read_exact(&mut body).ok()?;
    serde_json::from_slice(&body).ok()
}

/// The assistant message for a request: a UAV decision or a meta-action.
fn answer(request: &Value) -> String {
    let prompt: String = request["messages"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|message| message["content"].as_str())
        .collect();
    let hash = fnv1a(prompt.as_bytes());
    let format = &request["response_format"]["json_schema"];
    match format["name"].as_str() {
        Some("meta_action") => meta_answer(&format["schema"], hash),
        _ => uav_answer(&format["schema"], hash),
    }
}

fn uav_answer(schema: &Value, hash: u64) -> String {
    let pairs = schema["enum"].as_array().expect("a string-enum UAV schema");
    json!(pairs[(hash % pairs.len() as u64) as usize]).to_string()
}

fn meta_answer(schema: &Value, hash: u64) -> String {
    let branches = schema["oneOf"].as_array().expect("a meta schema");
    let branch = &branches[(hash % branches.len() as u64) as usize]["properties"];
    let action = branch["action"]["const"].as_str().unwrap();
    match branch["ids"]["items"]["enum"].as_array() {
        Some(ids) => json!({"action": action, "ids": [ids[0]]}).to_string(),
        None => json!({ "action": action }).to_string(),
    }
}

fn envelope(content: &str) -> Value {
    json!({
        "choices": [{"index": 0, "message": {"role": "assistant", "content": content}}],
        "usage": {"prompt_tokens": 100, "completion_tokens": 5},
    })
}

/// FNV-1a, 64 bit: a hash with no seed, so replies are the same in every process.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, &byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3)
    })
}
