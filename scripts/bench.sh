#!/usr/bin/env bash
# Benchmarks, each against its named comparison in the same run; prints ratios.
#   loop:    skylane's control loop (rule policy) vs bare SUMO stepping (the floor), vs
#            SUMO replaying the loop's own commands with no reads (the same traffic: the
#            floor the controller stands on), vs the loop writing its traces on its own
#            thread (inline), all taking turns per episode in one process, once per
#            backend (libsumo, libsumo-cpp), and vs a plain Python libsumo loop doing the
#            same reads and commands.
#   loop-vs REV: this tree's control loop vs the one of git revision REV (e.g. HEAD~1),
#            both built here and run in alternating rounds on the same episodes
#            (BENCH_ROUNDS, default 3; BENCH_LOOP_EPISODES="N5 N40", default "60 20").
#   llm:     LLM decisions per second, concurrent client vs the naive sequential loop
#            (BENCH_ROUNDS rounds per UAV count, default 1).
#   train:   `skylane train --policy ddqn` at 5 UAVs (episodes/s, decision steps/s) vs
#            `skylane run --policy rule` on the same seeds: the cost of learning per step.
#   eval:    grid throughput with --jobs 1 vs 2 (separate processes).
#   slurm:   the same grid with --executor slurm on the local cluster (scripts/slurm-local.sh,
#            root) vs --executor local, both --jobs 2, in alternating rounds (BENCH_ROUNDS,
#            default 2; BENCH_SLURM_EPISODES episodes per cell, default 400). Not in `all`.
#   channel: per-step link evaluation (all UAV x station pairs) vs a numpy-vectorised
#            implementation of the same formulas, with an agreement check.
#   python:  skylane.parallel_env step throughput vs the Rust CLI loop and vs a plain-Python
#            libsumo env (sumo-rl style), replaying the CLI's rule actions at 5 and 40 UAVs.
#   shield:  the control loop at 40 UAVs (rule policy) with --shield ttc vs --shield none,
#            alternating rounds in one process (BENCH_ROUNDS, default 5, of
#            BENCH_SHIELD_EPISODES, default 5, episodes each): the shield's cost per step.
#   scale:   the control loop at 200, 500 and 1000 UAVs x 50 and 200 stations on a 20 km
#            5-lane corridor, rule and random policies, libsumo through its Python module
#            and through its C++ library: decision steps/s, peak RSS and
#            ms per decision step by part (SUMO's stepping, the bridge's reads and
#            commands, radio, policy, traces, the rest, resets); BENCH_ROUNDS rounds
#            (default 1), the median round's row, beside bare SUMO stepping the same
#            episodes (the floor). Then libsumo's batched state read vs the per-getter
#            read, alternated on one state. Not in `all`.
# Usage: scripts/bench.sh [loop|loop-vs REV|channel|llm|train|eval|slurm|shield|python|scale|traces|all]   (default all)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
what="${1:-all}"
scripts/setup.sh >/dev/null
scripts/setup-python.sh >/dev/null
py="$root/.venv/bin/python"
# The Python halves of the benchmarks: modules of the skylane_research package (research/),
# which scripts/setup.sh above links into .venv.
bench="skylane_research.bench"
target="${CARGO_TARGET_DIR:-target}"
cargo build --release --quiet --examples
ratio() { "$py" -c "import sys; print(f'{float(sys.argv[1]) / float(sys.argv[2]):.2f}')" "$1" "$2"; }
field() { "$py" -c "import json, sys; print(json.loads(sys.argv[1])[sys.argv[2]])" "$1" "$2"; }

if [[ "$what" == loop || "$what" == all ]]; then
    echo "== control loop: decision steps/s (30 decisions x 10 SUMO steps per episode, rule policy)"
    echo "   every side on one backend: libsumo's Python module (libsumo) or its C++ library (libsumo-cpp, which the default auto picks where setup built it)"
    printf '%-6s %-12s %9s %9s %10s %11s %10s %12s %12s %11s %10s %9s\n' uavs backend bare replay \
        rust-loop python-loop loop/bare loop/replay inline/bare sumo-share rust/python reset-ms
    for uavs in 5 40; do
        episodes=$(( uavs == 5 ? 60 : 30 ))
        python="$("$py" -m "$bench.bench_loop_python" "$uavs" "$episodes")"
        ploop=$(field "$python" python_decision_steps_per_s)
        for backend in libsumo libsumo-cpp; do
            rust="$("$target/release/examples/bench_loop" "$uavs" "$episodes" "$backend")"
            rloop=$(field "$rust" loop_decision_steps_per_s)
            printf '%-6s %-12s %9.0f %9.0f %10.0f %11.0f %10.2f %12.2f %12.2f %11.2f %10s %9.2f\n' \
                "$uavs" "$backend" "$(field "$rust" bare_decision_steps_per_s)" \
                "$(field "$rust" replay_decision_steps_per_s)" "$rloop" "$ploop" \
                "$(field "$rust" loop_over_bare_cost)" "$(field "$rust" loop_over_replay_cost)" \
                "$(field "$rust" inline_traces_over_bare_cost)" \
                "$(field "$rust" loop_sumo_stepping_share)" "$(ratio "$rloop" "$ploop")" "$(field "$rust" reset_ms)"
        done
    done
fi

if [[ "$what" == loop-vs ]]; then
    rev="${2:?usage: scripts/bench.sh loop-vs REV}"
    work="$(mktemp -d)"
    trap 'git -C "$root" worktree remove --force "$work/tree" 2>/dev/null; rm -rf "$work"' EXIT
    cp "$target/release/examples/bench_loop" "$work/current"
    # REV builds in a throwaway worktree with a copy of the release directory, its own
    # crates cleaned first: cargo's hashes do not depend on the checkout's path, so in a
    # shared directory it would take this tree's artifacts for REV's and build nothing.
    git -C "$root" worktree add --quiet --detach "$work/tree" "$rev"
    ln -s "$root/.venv" "$work/tree/.venv"
    mkdir -p "$work/target" && cp -a "$target/release" "$work/target/"
    (cd "$work/tree" && export CARGO_TARGET_DIR="$work/target" &&
        cargo clean --release --quiet -p skylane -p agents -p channel -p bridge &&
        cargo build --release --quiet --example bench_loop)
    cp "$work/target/release/examples/bench_loop" "$work/baseline"
    rm -rf "$work/target"
    rounds="${BENCH_ROUNDS:-3}"
    echo "== control loop: this tree vs $rev ($(git -C "$root" rev-parse --short "$rev")), rule policy, $rounds alternating rounds"
    printf '%-6s %-6s %14s %14s %10s\n' uavs round "$rev" this-tree this/rev
    # Episodes per measurement at 5 and 40 UAVs; more make each round steadier.
    read -r episodes5 episodes40 <<< "${BENCH_LOOP_EPISODES:-60 20}"
    for uavs in 5 40; do
        episodes=$(( uavs == 5 ? episodes5 : episodes40 ))
        bases=() mines=()
        for round in $(seq "$rounds"); do
            # Odd rounds run REV first, even rounds this tree first, so a machine that
            # gets busier or quieter during a round favours neither.
            if (( round % 2 )); then
                base="$(field "$("$work/baseline" "$uavs" "$episodes")" loop_decision_steps_per_s)"
                mine="$(field "$("$work/current" "$uavs" "$episodes")" loop_decision_steps_per_s)"
            else
                mine="$(field "$("$work/current" "$uavs" "$episodes")" loop_decision_steps_per_s)"
                base="$(field "$("$work/baseline" "$uavs" "$episodes")" loop_decision_steps_per_s)"
            fi
            bases+=("$base") mines+=("$mine")
            printf '%-6s %-6s %14.0f %14.0f %10s\n' "$uavs" "$round" "$base" "$mine" "$(ratio "$mine" "$base")"
        done
        "$py" - "$uavs" "${bases[*]}" "${mines[*]}" <<'PY'
import statistics, sys
base = statistics.median(map(float, sys.argv[2].split()))
mine = statistics.median(map(float, sys.argv[3].split()))
print(f"{sys.argv[1]:<6} {'median':<6} {base:>14.0f} {mine:>14.0f} {mine / base:>10.2f}")
PY
    done
fi

if [[ "$what" == python || "$what" == all ]]; then
    echo "== Python env: decision steps/s over whole episodes, the same episodes and actions (the CLI's rule run, replayed), traces written"
    work="$(mktemp -d)"
    trap 'rm -rf "$work"' EXIT
    cargo build --release --quiet --bin skylane
    cargo build --release --quiet -p channel --example bench_links
    "$target/release/examples/bench_links" --dump "$work/dump.json" > /dev/null 2>&1
    printf '%-6s %8s %12s %12s %14s %10s %14s\n' uavs steps rust-cli python-env plain-python env/cli env/plain-py
    # BENCH_ROUNDS rounds (default 3) of all three, each round on the same episodes; the
    # medians of the per-round ratios are the result, as a busy machine moves single rounds.
    rounds="${BENCH_ROUNDS:-3}"
    for uavs in 5 40; do
        episodes=$(( uavs == 5 ? 40 : 10 ))
        cli_ratios=() plain_ratios=()
        for round in $(seq "$rounds"); do
            "$target/release/skylane" run --policy rule --episodes "$episodes" \
                --demand tests/fixtures/parade/uavs-$uavs.rou.xml --out "$work/cli-$uavs" > /dev/null
            json="$(OMP_NUM_THREADS=1 "$py" -m "$bench.bench_env" "$uavs" "$work/cli-$uavs" "$work/dump.json")"
            cli=$(field "$json" cli_steps_per_s) env=$(field "$json" env_steps_per_s)
            plain=$(field "$json" plain_python_steps_per_s)
            cli_ratios+=("$(ratio "$env" "$cli")") plain_ratios+=("$(ratio "$env" "$plain")")
            printf '%-6s %8s %12.0f %12.0f %14.0f %10s %14s\n' "$uavs" "$(field "$json" decision_steps)" \
                "$cli" "$env" "$plain" "${cli_ratios[-1]}" "${plain_ratios[-1]}"
        done
        "$py" -c 'import statistics, sys; a, b = sys.argv[1].split(), sys.argv[2].split()
print(f"{sys.argv[3]:<6} median of {len(a)} rounds: env/cli {statistics.median(map(float, a)):.2f}, env/plain-python {statistics.median(map(float, b)):.2f}")' \
            "${cli_ratios[*]}" "${plain_ratios[*]}" "$uavs"
    done
fi

if [[ "$what" == channel || "$what" == all ]]; then
    echo "== channel: all UAV x TBS link budgets per step, one core (Rust engine vs numpy-vectorised reference)"
    work="$(mktemp -d)"
    trap 'rm -rf "$work"' EXIT
    cargo build --release --quiet -p channel --example bench_links
    "$target/release/examples/bench_links" --dump "$work/dump.json" > "$work/rust.jsonl"
    # The reference re-evaluates the same inputs and exits non-zero if any value differs by >1e-6 dB.
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "$py" -m "$bench.channel_numpy_ref" --dump "$work/dump.json" > "$work/numpy.jsonl"
    "$py" - "$work" <<'PY'
import json, sys
d = sys.argv[1]
rust = {(j["uavs"], j["stations"]): j for j in map(json.loads, open(f"{d}/rust.jsonl"))}
print(f"{'uavs x stations':>16} {'rust links/s':>14} {'numpy links/s':>14} {'rust/numpy':>11}")
for j in map(json.loads, open(f"{d}/numpy.jsonl")):
    if "check" in j:
        print("agreement:", j["check"], "max |rust - numpy| (dB):", j["max_abs_err_db"])
        continue
    r = rust[(j["uavs"], j["stations"])]
    print(f"{j['uavs']:>7} x {j['stations']:<6} {r['links_per_second']:>14.3g} {j['links_per_second']:>14.3g} "
          f"{j['seconds_per_eval'] / r['seconds_per_eval']:>10.1f}x")
PY
fi

if [[ "$what" == llm || "$what" == all ]]; then
    echo "== LLM decisions for one step of 5 and 40 UAVs: concurrent, prefix-cached, schema-constrained"
    echo "   client vs the naive sequential free-form loop, same local server and model"
    cargo build --release --quiet -p agents --example llm_bench
    port="${SKYLANE_LLM_PORT:-8091}"
    SKYLANE_LLM_PORT="$port" scripts/llm-server.sh with \
        "$target/release/examples/llm_bench" step --url "http://127.0.0.1:$port/v1" --uavs 5,40 \
        --rounds "${BENCH_ROUNDS:-1}"
    echo "== experience memory: nearest good/bad recall at 100k stored experiences"
    "$target/release/examples/llm_bench" memory --n 100000 --queries 2000
fi

if [[ "$what" == train || "$what" == all ]]; then
    echo "== ddqn training at 5 UAVs: skylane train vs skylane run --policy rule, same seeds, one process each"
    cargo build --release --quiet
    work="$(mktemp -d)"
    episodes=100
    for mode in train rule; do
        start=$(date +%s.%N)
        if [[ "$mode" == train ]]; then
            "$target/release/skylane" train --policy ddqn --episodes "$episodes" --seed 1 \
                --out "$work/train" > /dev/null
        else
            "$target/release/skylane" run --policy rule --episodes "$episodes" --seed 1 \
                --out "$work/rule" > /dev/null
        fi
        end=$(date +%s.%N)
        eval "t_$mode=$("$py" -c "print($end - $start)")"
    done
    "$py" - "$work" "$t_train" "$t_rule" "$episodes" <<'PY'
import csv, sys
work, t_train, t_rule, episodes = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
steps_train = sum(int(r["steps"]) for r in csv.DictReader(open(f"{work}/train/train.csv")))
steps_rule = sum(int(r["steps"]) for r in csv.DictReader(open(f"{work}/rule/episodes.csv")))
print(f"{'':<26} {'episodes':>9} {'wall_s':>8} {'episodes/s':>11} {'steps':>7} {'steps/s':>9}")
for name, t, steps in (("ddqn train", t_train, steps_train), ("rule run (no learning)", t_rule, steps_rule)):
    print(f"{name:<26} {episodes:>9} {t:>8.1f} {episodes / t:>11.1f} {steps:>7} {steps / t:>9.0f}")
cost = (t_train / steps_train) / (t_rule / steps_rule)
print(f"time per decision step, ddqn train / rule run: {cost:.2f}x")
PY
    rm -rf "$work"
fi

if [[ "$what" == eval || "$what" == all ]]; then
    echo "== eval grid throughput: the same 16-cell grid with --jobs 1 and --jobs 2 (one SUMO process per cell)"
    cargo build --release --quiet
    work="$(mktemp -d)"
    grid=(--policies rule,random --uavs 10,40 --stations 5,10 --seeds 2 --episodes 5)
    for jobs in 1 2; do
        start=$(date +%s.%N)
        "$target/release/skylane" eval "${grid[@]}" --jobs "$jobs" --out "$work/jobs$jobs" > /dev/null
        end=$(date +%s.%N)
        eval "t$jobs=$("$py" -c "print($end - $start)")"
    done
    rm -rf "$work"
    printf 'jobs 1: %.1f s   jobs 2: %.1f s   speed-up: %sx (ideal 2.00x on 2 cores)\n' "$t1" "$t2" "$(ratio "$t1" "$t2")"
fi

if [[ "$what" == slurm ]]; then
    episodes="${BENCH_SLURM_EPISODES:-400}"
    rounds="${BENCH_ROUNDS:-2}"
    echo "== eval grid on the local Slurm cluster vs the local executor: 8 cells x $episodes episodes, --jobs 2 both, $rounds rounds"
    cargo build --release --quiet
    scripts/slurm-local.sh start > /dev/null
    # Not under /tmp: the Slurm executor refuses node-local directories.
    work="$(realpath -m "$target")/bench-slurm"
    grid=(--policies rule,random --uavs 10,40 --stations 5,10 --seeds 1 --episodes "$episodes" --jobs 2)
    # The tasks run at slurmd's niceness, whatever this shell's is: the local cells get the
    # same, or a niced bench would hand Slurm the advantage. Each task also runs in its own
    # session, so with the kernel's autogroup scheduling it gets its own CPU share against
    # the machine's other processes: compare on a quiet machine (the load is printed).
    nice_slurm="$(ps -o ni= -p "$(cat /run/skylane-slurm/slurmd.pid)" | tr -d ' ')"
    as_slurmd=(nice -n "$((nice_slurm - $(nice)))")
    echo "   both executors at nice $nice_slurm (slurmd's); load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
    printf '%-6s %10s %10s %14s\n' round local-s slurm-s slurm/local
    total_local=0 total_slurm=0
    for round in $(seq "$rounds"); do
        # Odd rounds run local first, even rounds Slurm first, so a machine that gets
        # busier or quieter during a round favours neither.
        order=(local slurm)
        (( round % 2 )) || order=(slurm local)
        for executor in "${order[@]}"; do
            rm -rf "$work/$executor"
            start=$(date +%s.%N)
            "${as_slurmd[@]}" "$target/release/skylane" eval "${grid[@]}" --executor "$executor" \
                --out "$work/$executor" > /dev/null
            end=$(date +%s.%N)
            eval "t_$executor=$("$py" -c "print($end - $start)")"
        done
        printf '%-6s %10.1f %10.1f %14s   (load average after: %s)\n' "$round" "$t_local" "$t_slurm" \
            "$(ratio "$t_local" "$t_slurm")" "$(cut -d' ' -f1 /proc/loadavg)"
        total_local=$("$py" -c "print($total_local + $t_local)")
        total_slurm=$("$py" -c "print($total_slurm + $t_slurm)")
    done
    "$py" - "$work" <<'PY'
import csv, sys
rows = lambda e: [{k: v for k, v in r.items() if k not in ("reset_s", "wall_s")}
                  for r in csv.DictReader(open(f"{sys.argv[1]}/{e}/eval.csv"))]
print("eval.csv, wall times aside:", "identical" if rows("local") == rows("slurm") else "DIFFERENT")
PY
    printf 'all rounds: local %.1f s, slurm %.1f s; Slurm throughput / local: %sx (goal 0.90x)\n' \
        "$total_local" "$total_slurm" "$(ratio "$total_local" "$total_slurm")"
    # The scheduler's own cost, free of CPU contention: tasks that only sleep.
    mkdir -p "$work/sleep"
    start=$(date +%s.%N)
    # Polled like eval polls (sbatch --wait backs off to many seconds between checks).
    job="$(sbatch --parsable --array=0-7%2 --output="$work/sleep/%a.log" --wrap 'sleep 3')"
    while [[ -n "$(squeue --noheader --jobs "$job" 2> /dev/null)" ]]; do sleep 0.5; done
    end=$(date +%s.%N)
    t_sleep=$("$py" -c "print($end - $start)")
    printf 'scheduler overhead: 8 tasks of sleep 3 s, 2 at a time, took %.1f s against 12.0 s: %.2f s per wave of 2 tasks\n' \
        "$t_sleep" "$("$py" -c "print(($t_sleep - 12) / 4)")"
    rm -rf "$work"
fi

if [[ "$what" == shield || "$what" == all ]]; then
    echo "== safety shield: decision steps/s at 40 UAVs, rule policy, --shield ttc vs none in one process"
    json="$("$target/release/examples/bench_shield" 40 "${BENCH_SHIELD_EPISODES:-5}" "${BENCH_ROUNDS:-5}")"
    printf '%-6s %14s %14s %22s\n' uavs none ttc ttc/none-time-per-step
    printf '%-6s %14.0f %14.0f %22.3f\n' 40 "$(field "$json" none_decision_steps_per_s)" \
        "$(field "$json" ttc_decision_steps_per_s)" "$(field "$json" ttc_over_none_time_per_step)"
fi

if [[ "$what" == scale ]]; then
    echo "== control loop at scale: 30 decisions x 10 SUMO steps per episode, end_on_collision never, traces written"
    echo "   load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
    work="$(mktemp -d)"
    trap 'rm -rf "$work"' EXIT
    # One straight 20 km edge with 5 lanes (the bundled corridor's lanes and speed, made
    # long enough for 1000 UAVs and their 30 s of flight), built with the venv's netconvert.
    cat > "$work/corridor.nod.xml" <<'XML'
<nodes>
    <node id="west" x="0.0" y="0.0" type="priority"/>
    <node id="east" x="20000.0" y="0.0" type="priority"/>
</nodes>
XML
    cat > "$work/corridor.edg.xml" <<'XML'
<edges>
    <edge id="corridor" from="west" to="east" numLanes="5" speed="20.0" width="8.0" priority="1"/>
</edges>
XML
    "$root/.venv/bin/netconvert" --node-files "$work/corridor.nod.xml" \
        --edge-files "$work/corridor.edg.xml" -o "$work/corridor.net.xml" --no-warnings > /dev/null
    cat > "$work/corridor.sumocfg" <<'XML'
<configuration>
    <input><net-file value="corridor.net.xml"/></input>
    <processing><time-to-teleport value="-1"/></processing>
    <report><no-step-log value="true"/></report>
</configuration>
XML
    rounds="${BENCH_ROUNDS:-1}"
    for round in $(seq "$rounds"); do
        for uavs in 200 500 1000; do
            # About 3000 UAV-episodes per measurement.
            episodes=$(( 3000 / uavs ))
            for stations in 50 200; do
                dir="$work/uavs$uavs-tbs$stations"
                mkdir -p "$dir"
                # The start zone grows with the count: 15 m of corridor per UAV, the
                # bundled scenario's density at 40 UAVs (600 m), 75 m apart per lane.
                cat > "$dir/scenario.toml" <<TOML
[sumo]
config = "../corridor.sumocfg"
[episode]
steps = 30
end_on_collision = "never"
[demand]
uavs = $uavs
start_zone_m = $(( 15 * uavs )).0
min_gap_m = 10.0
[motion]
lane_altitudes_m = [50.0, 75.0, 100.0, 125.0, 150.0]
[channel]
n_tbs = $stations
TOML
                # libsumo through its Python module (batched read) and its C++ library.
                for reads in batched cpp; do
                    for policy in rule random; do
                        "$target/release/examples/bench_scale" "$dir" "$policy" "$episodes" "$reads" >> "$work/scale.jsonl"
                    done
                done
            done
            # SUMO alone on the same episodes (the stations do not matter to it): the floor.
            "$target/release/examples/bench_scale" "$work/uavs$uavs-tbs50" bare "$episodes" >> "$work/bare.jsonl"
        done
    done
    "$py" - "$work/scale.jsonl" "$work/bare.jsonl" <<'PY'
import json, statistics, sys
runs, bare = {}, {}
for line in open(sys.argv[1]):
    j = json.loads(line)
    backend = "libsumo-cpp" if j["reads"] == "cpp" else "libsumo"
    runs.setdefault((j["uavs"], j["stations"], j["policy"], backend), []).append(j)
for line in open(sys.argv[2]):
    j = json.loads(line)
    bare.setdefault(j["uavs"], []).append(j["bare_decision_steps_per_s"])
parts = ["total", "sumo_step", "bridge_read", "bridge_command", "radio", "policy", "traces", "other", "reset"]
names = ["total", "sumo", "read", "command", "radio", "policy", "traces", "other", "reset"]
print(f"{'':<76} ms per decision step")
print(f"{'uavs':>5} {'tbs':>4} {'policy':<7} {'backend':<12} {'steps/s':>8} {'on-cpu':>7} {'bare':>7} {'loop/bare':>9} {'rss-MiB':>8} "
      + " ".join(f"{n:>7}" for n in names))
for key, js in runs.items():
    j = sorted(js, key=lambda j: j["decision_steps_per_s"])[len(js) // 2]
    rss = max(j["peak_rss_mib"] for j in js)
    floor = statistics.median(bare[key[0]])
    print(f"{key[0]:>5} {key[1]:>4} {key[2]:<7} {key[3]:<12} {j['decision_steps_per_s']:>8.1f} {j['on_cpu_decision_steps_per_s']:>7.1f} "
          f"{floor:>7.1f} {floor / j['decision_steps_per_s']:>9.2f} {rss:>8.0f} "
          + " ".join(f"{j['ms_per_step'][p]:>7.2f}" for p in parts))
PY
    echo "   load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "== libsumo state reads at 1000 UAVs: batched (one Python call) vs per-getter (six calls per UAV), alternated on one state"
    json="$("$target/release/examples/bench_scale" "$work/uavs1000-tbs200" reads 200)"
    printf 'vehicles %s: batched %.3f ms, per-getter %.3f ms, per-getter/batched %.2f\n' "$(field "$json" vehicles)" \
        "$(field "$json" batched_ms)" "$(field "$json" getters_ms)" "$(field "$json" getters_over_batched)"
fi

# traces: the CSV and Parquet trace formats at BENCH_TRACES_UAVS (default 40) UAVs x
# BENCH_TRACES_EPISODES (default 100) episodes, rule policy, seed 42. Not in `all`.
#   1. `skylane run` end to end, the same command with --trace-format csv and parquet, in
#      alternating rounds (BENCH_ROUNDS, default 3): wall time (median) and the files' sizes;
#   2. examples/bench_traces: both sinks fed the same rows in one process, each timed alone
#      (the write time without SUMO's noise), on the work directory's disk and again on
#      tmpfs (/dev/shm), where the Parquet parts' fsyncs cost nothing;
#   3. reading the steps back with pyarrow: the CSV parsed, the Parquet whole and 3 columns.
if [[ "$what" == traces ]]; then
    uavs="${BENCH_TRACES_UAVS:-40}"
    episodes="${BENCH_TRACES_EPISODES:-100}"
    rounds="${BENCH_ROUNDS:-3}"
    cargo build --release --quiet --bin skylane --example bench_traces
    work="$(mktemp -d)"
    echo "== traces at $uavs UAVs x $episodes episodes: skylane run --policy rule --uavs $uavs --episodes $episodes --seed 42 --trace-format csv|parquet"
    for round in $(seq "$rounds"); do
        for format in csv parquet; do
            start=$(date +%s.%N)
            # Its progress lines go to a log, shown if the run fails.
            "$target/release/skylane" run --policy rule --uavs "$uavs" --episodes "$episodes" \
                --seed 42 --trace-format "$format" --out "$work/$format" > /dev/null \
                2> "$work/run.log" || { cat "$work/run.log" >&2; exit 1; }
            end=$(date +%s.%N)
            echo "$format $("$py" -c "print($end - $start)")" >> "$work/times"
        done
    done
    tee_json="$("$target/release/examples/bench_traces" "$uavs" "$episodes" "$work/tee")"
    shm="$(mktemp -d -p /dev/shm)"
    shm_json="$("$target/release/examples/bench_traces" "$uavs" "$episodes" "$shm/tee")"
    rm -rf "$shm"
    "$py" - "$work" "$tee_json" "$shm_json" <<'PY'
import json, statistics, sys, time
from pathlib import Path
import pyarrow.csv, pyarrow.dataset as ds
work, tee, shm = Path(sys.argv[1]), json.loads(sys.argv[2]), json.loads(sys.argv[3])
times = {}
for line in open(work / "times"):
    fmt, t = line.split()
    times.setdefault(fmt, []).append(float(t))
def size(p):
    return sum(f.stat().st_size for f in p.rglob("*") if f.is_file()) if p.is_dir() else p.stat().st_size
print(f"{'trace':<10} {'csv MB':>9} {'parquet MB':>11} {'parquet/csv':>12} {'parts':>6}")
total = {"csv": 0, "parquet": 0}
for name in ["steps", "haps", "episodes", "decisions"]:
    c, p = size(work / "csv" / f"{name}.csv"), size(work / "parquet" / f"{name}.parquet")
    total["csv"] += c; total["parquet"] += p
    parts = len(list((work / "parquet" / f"{name}.parquet").glob("part-*.parquet")))
    print(f"{name:<10} {c / 1e6:>9.3f} {p / 1e6:>11.3f} {p / c if c else float('nan'):>12.3f} {parts:>6}")
print(f"{'all':<10} {total['csv'] / 1e6:>9.3f} {total['parquet'] / 1e6:>11.3f} {total['parquet'] / total['csv']:>12.3f}")
rows = ds.dataset(work / "parquet" / "steps.parquet").count_rows()
med = {f: statistics.median(ts) for f, ts in times.items()}
print(f"skylane run wall time, median of {len(times['csv'])} alternating rounds: csv {med['csv']:.1f} s, "
      f"parquet {med['parquet']:.1f} s, parquet/csv {med['parquet'] / med['csv']:.3f} ({rows} step rows)")
print(f"write time alone, both sinks on the same {tee['step_rows']} step rows (bench_traces): csv "
      f"{tee['csv_write_s']:.2f} s, parquet {tee['parquet_write_s']:.2f} s (of which episode ends, "
      f"with the fsyncs: {tee['parquet_episode_end_s']:.2f} s), parquet/csv "
      f"{tee['parquet_write_s'] / tee['csv_write_s']:.2f}; the run itself {tee['run_s']:.1f} s")
print(f"the same on tmpfs (no fsync cost): csv {shm['csv_write_s']:.2f} s, parquet "
      f"{shm['parquet_write_s']:.2f} s (episode ends {shm['parquet_episode_end_s']:.2f} s), "
      f"parquet/csv {shm['parquet_write_s'] / shm['csv_write_s']:.2f}")
def timed(read):
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter(); table = read(); best = min(best, time.perf_counter() - start)
    return best, table.num_rows
csv_s, n = timed(lambda: pyarrow.csv.read_csv(work / "csv" / "steps.csv"))
pq_s, _ = timed(lambda: ds.dataset(work / "parquet" / "steps.parquet").to_table())
cols_s, _ = timed(lambda: ds.dataset(work / "parquet" / "steps.parquet").to_table(columns=["episode", "uav", "sinr_db"]))
print(f"reading steps ({n} rows) with pyarrow, best of 3: csv {csv_s * 1e3:.0f} ms, parquet {pq_s * 1e3:.0f} ms, "
      f"parquet 3 columns {cols_s * 1e3:.0f} ms")
PY
    rm -rf "$work"
fi
