//! Golden traces: fixed commands whose traces must not change by a single byte (wall-time
//! columns aside) when the code is reshaped; a difference here is a change of behaviour,
//! not of style. The `parade-*` files were recorded before the step-pipeline refactor, on
//! the fixed departures every seed flew before demand was drawn per episode; the others
//! pin the drawn demand.
//!
//! To record them again after a deliberate change of behaviour, run
//! `SKYLANE_BLESS_GOLDEN=1 cargo test --test golden` and say why in the commit message.
//! The radio engine picks AVX-512, AVX2 or portable kernels at run time, so the files hold
//! for the kind of machine they were recorded on (CI runs on that kind).

mod common;

use std::path::{Path, PathBuf};

use common::*;

/// Columns that measure the machine, not the simulation.
const WALL_TIME_COLUMNS: [&str; 2] = ["reset_s", "wall_s"];

/// What LLM runs also measure of the machine: latencies (episodes.csv, decisions.csv).
const LLM_TIME_COLUMNS: [&str; 4] = ["llm_p50_ms", "llm_p95_ms", "latency_ms", "queued_ms"];

/// The traces compared for every case.
const TRACES: [&str; 3] = ["steps.csv", "episodes.csv", "haps.csv"];

/// Seeds and episode counts: two episodes at 5 UAVs (so a reset is covered), one at 40.
const SIZES: [(usize, &str, &str); 2] = [(5, "11", "2"), (40, "23", "1")];

fn golden_dir(case: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(case)
}

/// A CSV file as text with the wall-time columns and `ignored` removed; every other field
/// is kept exactly as written, so the comparison stays byte-for-byte.
fn without_wall_time(path: &Path, ignored: &[&str]) -> String {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .unwrap_or_else(|err| panic!("cannot read {}: {err}", path.display()));
    let mut records = reader.records().map(|r| r.expect("complete CSV row"));
    let header = records.next().expect("a header row");
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !WALL_TIME_COLUMNS.contains(&&header[i]) && !ignored.contains(&&header[i]))
        .collect();
    let mut writer = csv::Writer::from_writer(Vec::new());
    for record in std::iter::once(header).chain(records) {
        writer
            .write_record(keep.iter().map(|&i| &record[i]))
            .unwrap();
    }
    String::from_utf8(writer.into_inner().unwrap()).unwrap()
}

/// Compares (or, when blessing, records) the named traces of `out` against `case`.
fn check_against_golden(case: &str, out: &Path, traces: &[&str]) {
    check_against_golden_without(case, out, traces, &[]);
}

/// [`check_against_golden`], leaving the `ignored` columns out as well.
fn check_against_golden_without(case: &str, out: &Path, traces: &[&str], ignored: &[&str]) {
    let dir = golden_dir(case);
    let bless = std::env::var_os("SKYLANE_BLESS_GOLDEN").is_some();
    for name in traces {
        let actual = without_wall_time(&out.join(name), ignored);
        let golden = dir.join(name);
        if bless {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&golden, &actual).unwrap();
            continue;
        }
        let expected = std::fs::read_to_string(&golden).unwrap_or_else(|err| {
            panic!(
                "missing golden trace {} ({err}); record it with SKYLANE_BLESS_GOLDEN=1",
                golden.display()
            )
        });
        if let Some((line, (want, got))) = expected
            .lines()
            .zip(actual.lines())
            .enumerate()
            .find(|(_, (want, got))| want != got)
        {
            panic!(
                "{case}/{name} differs from the golden trace at line {}:\n  golden: {want}\n  now:    {got}",
                line + 1
            );
        }
        assert_eq!(
            expected.lines().count(),
            actual.lines().count(),
            "{case}/{name}: row count differs from the golden trace"
        );
        assert_eq!(
            expected, actual,
            "{case}/{name} differs from the golden trace"
        );
    }
}

/// The fixed-departure demand file every seed flew before demand was drawn per episode.
fn parade(uavs: usize) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("tests/fixtures/parade/uavs-{uavs}.rou.xml"))
        .display()
        .to_string()
}

/// Runs `policy` at both sizes and checks its traces.
fn run_case(policy: &str, extra: &[&str]) {
    run_case_named(policy, policy, &SIZES, extra);
}

/// Runs `policy` at `sizes` on drawn demand and checks its traces against the golden
/// case `name`-u<N>.
fn run_case_named(name: &str, policy: &str, sizes: &[(usize, &str, &str)], extra: &[&str]) {
    run_sized(name, policy, sizes, extra, &[], |uavs| {
        vec!["--uavs".to_string(), uavs.to_string()]
    });
}

/// Runs `policy` at `sizes` on the demand `demand(uavs)` gives, against `name`-u<N>.
fn run_sized(
    name: &str,
    policy: &str,
    sizes: &[(usize, &str, &str)],
    extra: &[&str],
    ignored: &[&str],
    demand: impl Fn(usize) -> Vec<String>,
) {
    let dir = tempfile::tempdir().unwrap();
    for &(uavs, seed, episodes) in sizes {
        let out = dir.path().join(format!("u{uavs}"));
        let demand = demand(uavs);
        let mut args = vec![
            "run",
            "--policy",
            policy,
            "--seed",
            seed,
            "--episodes",
            episodes,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(demand.iter().map(String::as_str));
        args.extend_from_slice(extra);
        ok(&skylane(&args));
        check_against_golden_without(&format!("{name}-u{uavs}"), &out, &TRACES, ignored);
    }
}

/// The columns episodes.csv gained after the `parade-*` files were recorded.
const LATER_COLUMNS: [&str; 2] = ["collision_episode", "uav_steps"];

/// A demand file of a user's flies exactly as it always did: these traces were recorded
/// before demand was drawn per episode, on the fixed departures every seed flew then,
/// and under eq. 14 as printed, which `transport_map = "raw"` still gives.
#[test]
fn a_demand_file_flies_as_before_drawn_demand() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_copy(
        dir.path(),
        &[
            (
                "transport_map = \"unit_interval\"",
                "transport_map = \"raw\"",
            ),
            ("clamp_speed_term = true", "clamp_speed_term = false"),
        ],
    );
    let scenario = scenario.display().to_string();
    for policy in ["sumo", "random", "rule", "rule-meta"] {
        let name = format!("parade-{policy}");
        run_sized(&name, policy, &SIZES, &[], &LATER_COLUMNS, |uavs| {
            let demand = ["--demand".to_string(), parade(uavs)];
            [demand, ["--scenario".to_string(), scenario.clone()]].concat()
        });
    }
}

#[test]
fn sumo_traces_match_golden() {
    run_case("sumo", &[]);
}

#[test]
fn random_traces_match_golden() {
    run_case("random", &[]);
}

#[test]
fn rule_traces_match_golden() {
    run_case("rule", &[]);
}

#[test]
fn rule_meta_traces_match_golden() {
    run_case("rule-meta", &[]);
}

/// A short training run of `policy` (its learning curve is golden too), then the trained
/// policy, against the golden cases `name`-train and `name`-u<N>; `scenario` holds extra
/// arguments of both commands.
fn trained_traces_match(policy: &str, name: &str, scenario: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let train = dir.path().join("train");
    let mut args = vec![
        "train",
        "--policy",
        policy,
        "--episodes",
        "20",
        "--seed",
        "1",
        "--checkpoint-every",
        "10",
        "--out",
        train.to_str().unwrap(),
    ];
    args.extend_from_slice(scenario);
    ok(&skylane(&args));
    check_against_golden(
        &format!("{name}-train"),
        &train,
        &["train.csv", "steps.csv", "episodes.csv", "haps.csv"],
    );
    let checkpoint = train.join("checkpoint");
    let mut extra = vec!["--checkpoint", checkpoint.to_str().unwrap()];
    extra.extend_from_slice(scenario);
    run_case_named(name, policy, &SIZES, &extra);
}

/// The bundled scenario with both RL baselines on the `rl-rows` encoder, in `dir`, and
/// Envelope on the λ schedule of layout 2's time (`lambda_end = 1`, the default until
/// results/envelope-lambda), so that its traces are still the ones recorded then.
fn rows_scenario(dir: &Path) -> PathBuf {
    scenario_copy(
        dir,
        &[(
            "[agents.rule]",
            "[agents.ddqn]\nencoder = \"rl-rows\"\n\n[agents.envelope]\nencoder = \"rl-rows\"\nlambda_end = 1.0\n\n[agents.rule]",
        )],
    )
}

#[test]
fn trained_ddqn_traces_match_golden() {
    trained_traces_match("ddqn", "ddqn", &[]);
}

/// The `rl-rows` encoder is the state layout 2 vector: its traces are the ones recorded
/// under layout 2, before the room features (the `ddqn-rows-*` files are those files).
#[test]
fn trained_ddqn_on_the_paper_rows_matches_layout_2() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = rows_scenario(dir.path());
    trained_traces_match(
        "ddqn",
        "ddqn-rows",
        &["--scenario", scenario.to_str().unwrap()],
    );
}

#[test]
fn keep_lane_traces_match_golden() {
    run_case("keep-lane", &[]);
}

/// The shield at 40 UAVs, where it has neighbours to predict: random (many overrides)
/// and rule (few).
#[test]
fn shielded_traces_match_golden() {
    let dense = [SIZES[1]];
    run_case_named("shield-random", "random", &dense, &["--shield", "ttc"]);
    run_case_named("shield-rule", "rule", &dense, &["--shield", "ttc"]);
}

#[test]
fn trained_envelope_traces_match_golden() {
    trained_traces_match("envelope", "envelope", &[]);
}

/// As [`trained_ddqn_on_the_paper_rows_matches_layout_2`], for Envelope.
#[test]
fn trained_envelope_on_the_paper_rows_matches_layout_2() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = rows_scenario(dir.path());
    trained_traces_match(
        "envelope",
        "envelope-rows",
        &["--scenario", scenario.to_str().unwrap()],
    );
}

/// The example Python policy, run by the CLI in the embedded interpreter.
#[test]
fn python_policy_traces_match_golden() {
    run_case_named(
        "python-gap-keeper",
        "python:examples.python.gap_keeper:GapKeeper",
        &SIZES,
        &[],
    );
}

/// llm-llm against a scripted peer whose replies depend on the request alone, so the
/// prompts, the parsing, the memory and the HAPS meta-controller are all pinned.
#[test]
fn llm_llm_traces_against_a_deterministic_peer_match_golden() {
    let peer = scripted_llm::ScriptedLlm::start();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("u5");
    let run = skylane(&[
        "run",
        "--policy",
        "llm-llm",
        "--llm-base-url",
        &peer.url,
        "--uavs",
        "5",
        "--seed",
        "11",
        "--episodes",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    ok(&run);
    // stderr is not a terminal here, so the per-step progress goes to the log, one line per
    // episode at least, with the LLM decisions counted.
    let log = String::from_utf8_lossy(&run.stderr);
    for episode in ["1/2", "2/2"] {
        let line = format!("progress: episode {episode} done after ");
        assert!(log.contains(&line), "no {line:?} in stderr:\n{log}");
    }
    assert!(log.contains(" LLM decisions, "), "{log}");
    let (header, decisions) = read_csv(&out.join("decisions.csv"));
    let fell_back = column(&header, "fell_back");
    assert!(
        decisions.iter().all(|row| &row[fell_back] == "false"),
        "no decision fell back"
    );
    let from_cache = column(&header, "from_cache");
    let cached = decisions
        .iter()
        .filter(|row| &row[from_cache] == "true")
        .count();
    assert_eq!(
        peer.requests(),
        decisions.len() - cached,
        "every decision not served by the reply cache asked the peer once"
    );
    let traces = ["steps.csv", "episodes.csv", "haps.csv", "decisions.csv"];
    check_against_golden_without("llm-llm-u5", &out, &traces, &LLM_TIME_COLUMNS);
}

/// A copy of the bundled scenario in `dir` with `[sumo] backend = backend`.
fn backend_scenario(dir: &Path, backend: &str) -> PathBuf {
    let key = format!("backend = \"{backend}\"\n\n[episode]");
    scenario_copy(dir, &[("[episode]", key.as_str())])
}

/// Under `[sumo] backend = backend` (its run.json names `recorded`), SUMO's own models,
/// the rule and random policies, and the shield (which reads speeds and vType limits
/// beside the per-step state) fly the golden traces.
fn golden_through(backend: &str, recorded: &str) {
    let dir = tempfile::tempdir().unwrap();
    let scenario = backend_scenario(dir.path(), backend);
    let scenario = ["--scenario", scenario.to_str().unwrap()];
    let out = dir.path().join("which-backend");
    let out_arg = out.to_str().unwrap();
    ok(&skylane(
        &[&["run", "--episodes", "1", "--out", out_arg], &scenario[..]].concat(),
    ));
    let run_json = std::fs::read_to_string(out.join("run.json")).unwrap();
    assert!(
        run_json.contains(&format!("\"backend\": \"{recorded}\"")),
        "{run_json}"
    );
    for policy in ["sumo", "rule", "random"] {
        run_case(policy, &scenario);
    }
    let shielded = [&scenario[..], &["--shield", "ttc"]].concat();
    run_case_named("shield-random", "random", &[SIZES[1]], &shielded);
}

/// libsumo's C++ library, which the default (`auto`) picks where setup built its C
/// interface, flies the golden traces recorded through the Python module.
#[test]
fn traces_through_libsumo_cpp_match_golden() {
    golden_through("libsumo-cpp", "LibsumoCpp");
}

/// The Python module, which `auto` falls back to without the C interface, still flies
/// them too.
#[test]
fn traces_through_the_libsumo_python_module_match_golden() {
    golden_through("libsumo", "Libsumo");
}
