//! Benchmarks for the LLM agents (not a timed test).
//!
//! ```text
//! cargo run --release -p agents --example llm_bench -- step [--url URL] [--uavs 5,40] [--no-naive]
//!     [--styles compact,paper] [--examples brief|state] [--neighbours M1] [--in-flight N]
//!     [--rounds R] [--reply code|compact|object]
//! cargo run --release -p agents --example llm_bench -- memory [--n 100000] [--queries 2000]
//! cargo run --release -p agents --example llm_bench -- prompt
//! ```
//!
//! `step` times one decision step for each UAV count against a running server:
//! (a) the concurrent, prefix-cached, schema-constrained client with its default compact
//! prompts (and, as a second row, with the paper-style prompts, so the two gains separate),
//! against (b) the naive loop of the seed paper's setup: its prompt template, one request at
//! a time, the whole prompt processed every time (`cache_prompt: false`, llama.cpp-specific),
//! free-form reply parsed from tags. The `uncached` column is the server's own count of the
//! prompt tokens it processed (llama.cpp `timings.prompt_n`), per decision.
//! `memory` times nearest-neighbour recall at 100k stored experiences for several layouts.
//! `prompt` prints a UAV prompt and the request body, e.g. for trying it with curl.

use std::time::{Duration, Instant};

use agents::encoder::{Grid, GridEncoder, UavView};
use agents::llm::memory::{Experience, ExperienceMemory, MemoryConfig};
use agents::llm::parse::UavReplyFormat;
use agents::llm::prompt::{
    ExampleStyle, ObservationConfig, PromptConfig, PromptStyle, UavPromptBuilder,
};
use agents::llm::{
    BatchSummary, Decided, LlmClient, LlmConfig, Prompt, TelecomAction, TransportAction,
    UavDecision,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Experiences in the bench's memory: enough for the recalled examples to differ per UAV.
const BENCH_MEMORY: usize = 2000;
/// Fixed seed, so runs and modes see identical prompts.
const SEED: u64 = 2024;

fn arg<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("memory") => memory_bench(&args),
        Some("prompt") => print_prompt(),
        Some("step") | None => step_bench(&args),
        Some(other) => Err(format!("unknown mode {other:?}; use step, memory or prompt").into()),
    }
}

/// A random UAV view, discretised as `builder`'s prompts show it.
fn random_observation(rng: &mut ChaCha8Rng, builder: &UavPromptBuilder) -> Grid {
    let params = builder.observation_config().encoder_params();
    let neighbours = params.neighbours;
    let mut rows = vec![[
        0.0,
        rng.random_range(0.0..16.0),
        rng.random_range(8.0..20.0),
        0.0,
    ]];
    for _ in 0..neighbours {
        rows.push([
            rng.random_range(-100.0..100.0),
            rng.random_range(-16.0..16.0),
            rng.random_range(-6.0..6.0),
            rng.random_range(-2.0..2.0),
        ]);
    }
    GridEncoder::new(params).grid(&UavView {
        rows,
        gbs_cnt: rng.random_range(0..4),
        haps_cnt: rng.random_range(0..2),
    })
}

fn bench_memory(builder: &UavPromptBuilder, rng: &mut ChaCha8Rng) -> ExperienceMemory<UavDecision> {
    let mut mem = ExperienceMemory::in_memory(MemoryConfig::default());
    for i in 0..BENCH_MEMORY {
        let obs = random_observation(rng, builder);
        mem.push(Experience {
            state: obs.to_vector(),
            action: UavDecision {
                transport: TransportAction::ALL[i % 5],
                telecom: TelecomAction::ALL[i % 3],
            },
            reward: rng.random_range(-1.5..1.5),
            collided: rng.random_bool(0.05),
            allowed: None,
        })
        .expect("bench experiences are valid");
    }
    mem
}

fn step_prompts(
    builder: &UavPromptBuilder,
    mem: &ExperienceMemory<UavDecision>,
    n: usize,
    seed: u64,
) -> Vec<Prompt> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let obs = random_observation(&mut rng, builder);
            builder
                .build_with_memory(
                    &obs,
                    &obs.to_vector(),
                    mem,
                    Some(agents::llm::Verdict::Good),
                )
                .expect("shipped templates render")
        })
        .collect()
}

fn print_prompt() -> Result<(), Box<dyn std::error::Error>> {
    let mut prompt = Prompt::default();
    for style in [PromptStyle::Paper, PromptStyle::Compact] {
        let cfg = PromptConfig {
            style,
            ..PromptConfig::default()
        };
        let builder = UavPromptBuilder::load(
            &cfg,
            ObservationConfig::default(),
            UavReplyFormat::default(),
        )?;
        let mut rng = ChaCha8Rng::seed_from_u64(SEED);
        let mem = bench_memory(&builder, &mut rng);
        prompt = step_prompts(&builder, &mem, 1, SEED + 1).remove(0);
        println!(
            "=== {style:?} ===\n--- system ---\n{}\n--- user ---\n{}\n",
            prompt.system, prompt.user
        );
    }
    let client = LlmClient::new(LlmConfig::default())?;
    let req = client.uav_request(prompt, agents::ActionMask::ALL);
    let body = serde_json::json!({
        "model": client.config().model,
        "messages": [
            {"role": "system", "content": req.prompt.system},
            {"role": "user", "content": req.prompt.user},
        ],
        "temperature": client.config().temperature,
        "max_tokens": client.config().max_tokens,
        "response_format": req.response_format,
    });
    println!("--- body ---\n{body}");
    Ok(())
}

/// Prints one result row. `pp_rate` is the server's single-stream cold prompt-processing
/// rate; the `pp_share` column is the share of it this mode reaches in aggregate.
fn report(
    label: &str,
    n: usize,
    results: &[Decided<UavDecision>],
    wall: Duration,
    pp_rate: f64,
) -> BatchSummary {
    let s = BatchSummary::of(results, wall);
    let processed = s.mean_uncached_tokens * (s.decisions - s.fallbacks) as f64;
    let aggregate = processed / s.wall.as_secs_f64().max(1e-9);
    println!(
        "{label:<28} {n:>3} {:>8.1} {:>8.3} {:>8.0} {:>8.0} {:>7.0} {:>8.1} {:>6.1} {:>8.0} {:>7.0}% {:>5}",
        s.wall.as_secs_f64(),
        s.decisions_per_s,
        s.p50.as_secs_f64() * 1e3,
        s.p95.as_secs_f64() * 1e3,
        s.mean_prompt_tokens,
        s.mean_uncached_tokens,
        s.mean_completion_tokens,
        aggregate,
        if pp_rate > 0.0 {
            100.0 * aggregate / pp_rate
        } else {
            0.0
        },
        s.fallbacks,
    );
    if !s.fallback_kinds.is_empty() {
        println!("{:<28}     fallbacks: {:?}", "", s.fallback_kinds);
    }
    s
}

/// The server's prompt-processing rate on one cold prompt, in tokens/s (llama.cpp timings).
fn calibrate(
    rt: &tokio::runtime::Runtime,
    base: &LlmConfig,
    prompt: Prompt,
) -> Result<f64, Box<dyn std::error::Error>> {
    let client = LlmClient::new(LlmConfig {
        max_tokens: 1,
        cache_prompt: Some(false),
        structured_output: false,
        reply_cache_entries: 0,
        timeout_s: 300.0,
        ..base.clone()
    })?;
    let (reply, _) = rt.block_on(client.chat(&client.uav_request(prompt, agents::ActionMask::ALL)));
    let reply = reply.map_err(|e| format!("calibration request failed: {e}"))?;
    match (reply.prompt_tokens, reply.server_prompt_ms) {
        (Some(n), Some(ms)) if ms > 0.0 => Ok(f64::from(n) / ms * 1000.0),
        _ => Ok(0.0),
    }
}

/// What the `step` mode compares, from its flags.
struct StepSetup {
    base: LlmConfig,
    sizes: Vec<usize>,
    naive_too: bool,
    rounds: usize,
    /// The client's prompt styles, one row each.
    styles: Vec<PromptStyle>,
    examples: ExampleStyle,
    obs: ObservationConfig,
}

fn step_setup(args: &[String]) -> Result<StepSetup, Box<dyn std::error::Error>> {
    let mut base = LlmConfig::default();
    if let Some(url) = arg(args, "--url")
        .map(str::to_owned)
        .or_else(|| std::env::var("SKYLANE_LLM_URL").ok())
    {
        base.base_url = url;
    }
    if let Some(k) = arg(args, "--in-flight") {
        base.max_in_flight = k.parse()?;
    }
    base.uav_reply = match arg(args, "--reply") {
        Some("object") => UavReplyFormat::Object,
        Some("compact") => UavReplyFormat::Compact,
        Some("code") | None => UavReplyFormat::Code,
        Some(other) => return Err(format!("unknown --reply {other:?}").into()),
    };
    let styles = arg(args, "--styles")
        .unwrap_or("compact,paper")
        .split(',')
        .map(|s| match s {
            "compact" => Ok(PromptStyle::Compact),
            "paper" => Ok(PromptStyle::Paper),
            other => Err(format!("unknown style {other:?} in --styles")),
        })
        .collect::<Result<_, _>>()?;
    let examples = match arg(args, "--examples") {
        Some("state") => ExampleStyle::State,
        Some("brief") | None => ExampleStyle::Brief,
        Some(other) => return Err(format!("unknown --examples {other:?}").into()),
    };
    let mut obs = ObservationConfig::default();
    if let Some(m1) = arg(args, "--neighbours") {
        obs.neighbours = m1.parse()?;
    }
    Ok(StepSetup {
        base,
        sizes: arg(args, "--uavs")
            .unwrap_or("5,40")
            .split(',')
            .map(str::parse)
            .collect::<Result<_, _>>()?,
        naive_too: !args.iter().any(|a| a == "--no-naive"),
        rounds: arg(args, "--rounds").unwrap_or("1").parse()?,
        styles,
        examples,
        obs,
    })
}

fn builder(
    setup: &StepSetup,
    style: PromptStyle,
    reply: UavReplyFormat,
) -> Result<UavPromptBuilder, Box<dyn std::error::Error>> {
    let examples = match style {
        PromptStyle::Compact => ExampleStyle::Brief,
        PromptStyle::Paper => setup.examples,
    };
    let cfg = PromptConfig {
        style,
        examples,
        ..PromptConfig::default()
    };
    Ok(UavPromptBuilder::load(&cfg, setup.obs.clone(), reply)?)
}

fn step_bench(args: &[String]) -> Result<(), Box<dyn std::error::Error>> {
    let setup = step_setup(args)?;
    let base = &setup.base;
    let clients: Vec<(PromptStyle, UavPromptBuilder)> = setup
        .styles
        .iter()
        .map(|&style| Ok((style, builder(&setup, style, base.uav_reply)?)))
        .collect::<Result<_, Box<dyn std::error::Error>>>()?;
    // The naive loop is the paper's setup, so it writes the paper's prompts.
    let free = builder(&setup, PromptStyle::Paper, UavReplyFormat::Tags)?;
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mem = bench_memory(&free, &mut rng);
    println!(
        "client prompt styles {:?}; naive loop: paper style; {:?} examples in the paper style, {} neighbours, {:?} replies",
        setup.styles, setup.examples, setup.obs.neighbours, base.uav_reply
    );
    // The reply cache is off on both sides: every prompt here is new, and the bench
    // measures the server's work.
    let concurrent = LlmClient::new(LlmConfig {
        batch_deadline_s: 600.0,
        timeout_s: 120.0,
        reply_cache_entries: 0,
        ..base.clone()
    })?;
    let naive = LlmClient::new(LlmConfig {
        structured_output: false,
        max_in_flight: 1,
        cache_prompt: Some(false),
        reply_cache_entries: 0,
        batch_deadline_s: 3600.0,
        timeout_s: 120.0,
        ..base.clone()
    })?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    println!(
        "server {}  model {}  max_in_flight {}  max_tokens {}",
        base.base_url, base.model, base.max_in_flight, base.max_tokens
    );
    let pp_rate = calibrate(&rt, base, step_prompts(&free, &mem, 1, 2).remove(0))?;
    println!("server prompt processing, one cold prompt: {pp_rate:.0} tokens/s");
    print_header();
    // On a shared machine the load changes by the minute: alternate the modes round by
    // round so each set sees similar conditions, and compare within a round.
    for &n in &setup.sizes {
        for round in 0..setup.rounds {
            let seed = SEED + n as u64 + 1000 * round as u64;
            let mut rates = Vec::new();
            for (i, (style, b)) in clients.iter().enumerate() {
                // Each slot holds one cached prefix, so the other style's round evicted
                // this one's: warm every slot again, as a simulation running one style
                // would have it (the naive loop asks the server not to use the cache).
                // Fresh observations, so the client's reply cache cannot answer them.
                let warm_seed = seed + 1_000_000 * (i as u64 + 1);
                warm_slots(
                    &rt,
                    &concurrent,
                    step_prompts(b, &mem, base.max_in_flight, warm_seed),
                );
                let t0 = Instant::now();
                let res = rt.block_on(concurrent.decide_uavs(step_prompts(b, &mem, n, seed), &[]));
                let label = format!("client {style:?}").to_lowercase();
                let s = report(&label, n, &res, t0.elapsed(), pp_rate);
                rates.push((label, s.decisions_per_s));
            }
            if setup.naive_too {
                let prompts = step_prompts(&free, &mem, n, seed);
                let t0 = Instant::now();
                let res = rt.block_on(naive.decide_uavs(prompts, &[]));
                let b = report("naive paper sequential", n, &res, t0.elapsed(), pp_rate);
                print_speedups(n, &rates, b.decisions_per_s);
            }
        }
    }
    Ok(())
}

/// Sends one untimed request per slot so that every slot caches the style's constant part.
fn warm_slots(rt: &tokio::runtime::Runtime, client: &LlmClient, prompts: Vec<Prompt>) {
    let warm = rt.block_on(client.decide_uavs(prompts, &[]));
    for d in warm.iter().filter_map(|d| d.outcome.as_ref().err()) {
        println!("warm-up fell back: {d}");
    }
}

fn print_header() {
    println!(
        "{:<28} {:>3} {:>8} {:>8} {:>8} {:>8} {:>7} {:>8} {:>6} {:>8} {:>8} {:>5}",
        "mode",
        "n",
        "wall_s",
        "decis/s",
        "p50_ms",
        "p95_ms",
        "prompt",
        "uncached",
        "compl",
        "pp_tok/s",
        "pp_share",
        "fallb"
    );
}

fn print_speedups(n: usize, rates: &[(String, f64)], naive: f64) {
    if naive <= 0.0 {
        return;
    }
    for (label, rate) in rates {
        println!(
            "{:<28} {n:>3} speed-up {label} / naive: {:.1}x  (load average {})",
            "",
            rate / naive,
            load_average()
        );
    }
}

/// The 1-minute load average, to judge how noisy a row is (Linux only).
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "?".into())
}

/// Recall time per query at `n` stored experiences for several scan strategies.
fn memory_bench(args: &[String]) -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = arg(args, "--n").unwrap_or("100000").parse()?;
    let queries: usize = arg(args, "--queries").unwrap_or("2000").parse()?;
    let k = MemoryConfig::default().k;
    println!(
        "{n} experiences, {queries} queries, k = {k} good + {k} bad; time per query (both classes)"
    );
    println!(
        "{:<44} {:>4} {:>10} {:>10}",
        "strategy", "dim", "floats", "integers"
    );
    for dim in [16usize, 22, 38] {
        let mut cells: Vec<(String, Vec<f64>)> = Vec::new();
        for integer in [false, true] {
            let mut rng = ChaCha8Rng::seed_from_u64(SEED + dim as u64);
            let value = |rng: &mut ChaCha8Rng| {
                if integer {
                    rng.random_range(-5..=5) as f32
                } else {
                    rng.random_range(-1.0f32..1.0)
                }
            };
            let mut mem = ExperienceMemory::in_memory(MemoryConfig::default());
            let mut flat_good = Vec::new();
            let mut flat_bad = Vec::new();
            let mut rows_good: Vec<Vec<f32>> = Vec::new();
            let mut rows_bad: Vec<Vec<f32>> = Vec::new();
            for i in 0..n {
                let state: Vec<f32> = (0..dim).map(|_| value(&mut rng)).collect();
                let reward = if i % 2 == 0 { 1.0 } else { -1.0 };
                let (flat, rows) = if reward > 0.0 {
                    (&mut flat_good, &mut rows_good)
                } else {
                    (&mut flat_bad, &mut rows_bad)
                };
                flat.extend_from_slice(&state);
                rows.push(state.clone());
                mem.push(Experience {
                    state,
                    action: 0u8,
                    reward,
                    collided: false,
                    allowed: None,
                })?;
            }
            let blocks_good = Blocks::new(&flat_good, dim);
            let blocks_bad = Blocks::new(&flat_bad, dim);
            let qs: Vec<Vec<f32>> = (0..queries)
                .map(|_| (0..dim).map(|_| value(&mut rng)).collect())
                .collect();
            let time = |f: &dyn Fn(&[f32]) -> usize| {
                let mut sink = 0;
                let t0 = Instant::now();
                for q in &qs {
                    sink += f(q);
                }
                assert!(sink > 0);
                t0.elapsed().as_secs_f64() * 1e6 / queries as f64
            };
            let results = vec![
                (
                    "library: bf16 blocks filter + exact f32 rank",
                    time(&|q| {
                        let r = mem.recall(q);
                        r.good.len() + r.bad.len()
                    }),
                ),
                (
                    "f32 blocks of 8 rows, dim-major, top-k",
                    time(&|q| blocks_good.nearest(q, k).len() + blocks_bad.nearest(q, k).len()),
                ),
                (
                    "row-major Vec<f32>, 8 lanes, top-k",
                    time(&|q| {
                        top_k_flat(&flat_good, dim, q, k).len()
                            + top_k_flat(&flat_bad, dim, q, k).len()
                    }),
                ),
                (
                    "row-major Vec<f32>, plain iterator sum, top-k",
                    time(&|q| {
                        top_k_plain(&flat_good, dim, q, k).len()
                            + top_k_plain(&flat_bad, dim, q, k).len()
                    }),
                ),
                (
                    "row-major, all distances + select_nth",
                    time(&|q| {
                        select_nth(&flat_good, dim, q, k).len()
                            + select_nth(&flat_bad, dim, q, k).len()
                    }),
                ),
                (
                    "Vec<Vec<f32>> rows, 8 lanes, top-k insert",
                    time(&|q| {
                        top_k_rows(&rows_good, q, k).len() + top_k_rows(&rows_bad, q, k).len()
                    }),
                ),
                (
                    "row-major, all distances + full sort",
                    time(&|q| {
                        full_sort(&flat_good, dim, q, k).len()
                            + full_sort(&flat_bad, dim, q, k).len()
                    }),
                ),
            ];
            // Sanity: the library finds the same nearest distances as a full sort.
            let q = &qs[0];
            let lib: Vec<f32> = mem
                .recall(q)
                .good
                .iter()
                .map(|n| n.distance * n.distance)
                .collect();
            let sorted: Vec<f32> = full_sort(&flat_good, dim, q, k)
                .iter()
                .map(|p| p.0)
                .collect();
            for (a, b) in lib.iter().zip(&sorted) {
                assert!((a - b).abs() <= 1e-3 * b.max(1.0), "{lib:?} vs {sorted:?}");
            }
            for (i, (name, us)) in results.into_iter().enumerate() {
                if cells.len() <= i {
                    cells.push((name.to_string(), Vec::new()));
                }
                cells[i].1.push(us);
            }
        }
        for (name, us) in &cells {
            println!("{name:<44} {dim:>4} {:>8.0}us {:>8.0}us", us[0], us[1]);
        }
    }
    Ok(())
}

/// f32 states in dimension-major blocks of 8 rows, without the bfloat16 filter.
struct Blocks {
    dim: usize,
    n: usize,
    data: Vec<f32>,
}

impl Blocks {
    const B: usize = 8;

    fn new(flat: &[f32], dim: usize) -> Self {
        let n = flat.len() / dim;
        let mut data = vec![0.0; n.div_ceil(Self::B) * dim * Self::B];
        for i in 0..n {
            for d in 0..dim {
                data[(i / Self::B) * dim * Self::B + d * Self::B + i % Self::B] = flat[i * dim + d];
            }
        }
        Self { dim, n, data }
    }

    fn nearest(&self, q: &[f32], k: usize) -> Vec<(f32, usize)> {
        let mut best: Vec<(f32, usize)> = Vec::with_capacity(k + 1);
        for (b, block) in self.data.chunks_exact(self.dim * Self::B).enumerate() {
            let mut acc = [0.0f32; Self::B];
            for (column, &qd) in block.chunks_exact(Self::B).zip(q) {
                for l in 0..Self::B {
                    let d = column[l] - qd;
                    acc[l] += d * d;
                }
            }
            for (l, &d2) in acc.iter().enumerate().take(self.n - b * Self::B) {
                if best.len() == k {
                    if d2 > best[k - 1].0 {
                        continue;
                    }
                    best.pop();
                }
                let at = best.partition_point(|&(d, _)| d < d2);
                best.insert(at, (d2, b * Self::B + l));
            }
        }
        best
    }
}

/// Squared distance with 8 independent accumulators (a plain sum is sequential in f32).
fn squared_distance(a: &[f32], b: &[f32]) -> f32 {
    const LANES: usize = 8;
    let mut acc = [0.0f32; LANES];
    let split = a.len() - a.len() % LANES;
    for (x, y) in a[..split]
        .chunks_exact(LANES)
        .zip(b[..split].chunks_exact(LANES))
    {
        for l in 0..LANES {
            let d = x[l] - y[l];
            acc[l] += d * d;
        }
    }
    let tail: f32 = a[split..]
        .iter()
        .zip(&b[split..])
        .map(|(x, y)| (x - y) * (x - y))
        .sum();
    acc.iter().sum::<f32>() + tail
}

fn top_k_flat(states: &[f32], dim: usize, q: &[f32], k: usize) -> Vec<(f32, usize)> {
    let mut best: Vec<(f32, usize)> = Vec::with_capacity(k + 1);
    for (i, row) in states.chunks_exact(dim).enumerate() {
        let d2 = squared_distance(row, q);
        if best.len() == k {
            if d2 > best[k - 1].0 {
                continue;
            }
            best.pop();
        }
        let at = best.partition_point(|&(d, _)| d < d2);
        best.insert(at, (d2, i));
    }
    best
}

fn top_k_plain(states: &[f32], dim: usize, q: &[f32], k: usize) -> Vec<(f32, usize)> {
    let mut best: Vec<(f32, usize)> = Vec::with_capacity(k + 1);
    for (i, row) in states.chunks_exact(dim).enumerate() {
        let d2: f32 = row.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum();
        if best.len() == k {
            if d2 > best[k - 1].0 {
                continue;
            }
            best.pop();
        }
        let at = best.partition_point(|&(d, _)| d < d2);
        best.insert(at, (d2, i));
    }
    best
}

fn top_k_rows(rows: &[Vec<f32>], q: &[f32], k: usize) -> Vec<(f32, usize)> {
    let mut best: Vec<(f32, usize)> = Vec::with_capacity(k + 1);
    for (i, row) in rows.iter().enumerate() {
        let d2 = squared_distance(row, q);
        if best.len() == k {
            if d2 > best[k - 1].0 {
                continue;
            }
            best.pop();
        }
        let at = best.partition_point(|&(d, _)| d < d2);
        best.insert(at, (d2, i));
    }
    best
}

fn all_distances(states: &[f32], dim: usize, q: &[f32]) -> Vec<(f32, usize)> {
    states
        .chunks_exact(dim)
        .enumerate()
        .map(|(i, row)| (squared_distance(row, q), i))
        .collect()
}

fn select_nth(states: &[f32], dim: usize, q: &[f32], k: usize) -> Vec<(f32, usize)> {
    let mut d = all_distances(states, dim, q);
    let k = k.min(d.len());
    if k > 0 && k < d.len() {
        d.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
    }
    d.truncate(k);
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    d
}

fn full_sort(states: &[f32], dim: usize, q: &[f32], k: usize) -> Vec<(f32, usize)> {
    let mut d = all_distances(states, dim, q);
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    d.truncate(k);
    d
}
