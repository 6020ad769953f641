#!/usr/bin/env bash
# Benchmarks, each against its named comparison in the same run; prints ratios.
#   loop:    skylane's control loop (rule policy) vs bare SUMO stepping (the floor) and vs
#            a plain Python libsumo loop doing the same reads and commands.
#   loop-vs REV: this tree's control loop vs the one of git revision REV (e.g. HEAD~1),
#            both built here and run in alternating rounds on the same episodes
#            (BENCH_ROUNDS, default 3; BENCH_LOOP_EPISODES="N5 N40", default "60 20").
#   llm:     LLM decisions per second, concurrent client vs the naive sequential loop.
#   train:   `skylane train --policy ddqn` at 5 UAVs (episodes/s, decision steps/s) vs
#            `skylane run --policy rule` on the same seeds: the cost of learning per step.
#   eval:    grid throughput with --jobs 1 vs 2 (separate processes).
#   channel: per-step link evaluation (all UAV x station pairs) vs a numpy-vectorised
#            implementation of the same formulas, with an agreement check.
#   shield:  the control loop at 40 UAVs (rule policy) with --shield ttc vs --shield none,
#            alternating rounds in one process (BENCH_ROUNDS, default 5, of
#            BENCH_SHIELD_EPISODES, default 5, episodes each): the shield's cost per step.
# Usage: scripts/bench.sh [loop|loop-vs REV|channel|llm|train|eval|shield|all]   (default all)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
what="${1:-all}"
scripts/setup.sh >/dev/null
py="$root/.venv/bin/python"
target="${CARGO_TARGET_DIR:-target}"
cargo build --release --quiet --examples
ratio() { "$py" -c "import sys; print(f'{float(sys.argv[1]) / float(sys.argv[2]):.2f}')" "$1" "$2"; }
field() { "$py" -c "import json, sys; print(json.loads(sys.argv[1])[sys.argv[2]])" "$1" "$2"; }

if [[ "$what" == loop || "$what" == all ]]; then
    echo "== control loop: decision steps/s (30 decisions x 10 SUMO steps per episode, rule policy)"
    printf '%-6s %12s %12s %12s %16s %14s %10s\n' uavs bare rust-loop python-loop loop/bare-cost rust/python reset-ms
    for uavs in 5 40; do
        episodes=$(( uavs == 5 ? 60 : 20 ))
        rust="$("$target/release/examples/bench_loop" "$uavs" "$episodes")"
        python="$("$py" scripts/bench_loop_python.py "$uavs" "$episodes")"
        bare=$(field "$rust" bare_decision_steps_per_s)
        rloop=$(field "$rust" loop_decision_steps_per_s)
        ploop=$(field "$python" python_decision_steps_per_s)
        printf '%-6s %12.0f %12.0f %12.0f %16.2f %14s %10.2f\n' "$uavs" "$bare" "$rloop" "$ploop" \
            "$(field "$rust" loop_over_bare_cost)" "$(ratio "$rloop" "$ploop")" "$(field "$rust" reset_ms)"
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

if [[ "$what" == channel || "$what" == all ]]; then
    echo "== channel: all UAV x TBS link budgets per step, one core (Rust engine vs numpy-vectorised reference)"
    work="$(mktemp -d)"
    trap 'rm -rf "$work"' EXIT
    cargo build --release --quiet -p channel --example bench_links
    "$target/release/examples/bench_links" --dump "$work/dump.json" > "$work/rust.jsonl"
    # The reference re-evaluates the same inputs and exits non-zero if any value differs by >1e-6 dB.
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "$py" scripts/channel_numpy_ref.py --dump "$work/dump.json" > "$work/numpy.jsonl"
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
        "$target/release/examples/llm_bench" step --url "http://127.0.0.1:$port/v1" --uavs 5,40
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

if [[ "$what" == shield || "$what" == all ]]; then
    echo "== safety shield: decision steps/s at 40 UAVs, rule policy, --shield ttc vs none in one process"
    json="$("$target/release/examples/bench_shield" 40 "${BENCH_SHIELD_EPISODES:-5}" "${BENCH_ROUNDS:-5}")"
    printf '%-6s %14s %14s %22s\n' uavs none ttc ttc/none-time-per-step
    printf '%-6s %14.0f %14.0f %22.3f\n' 40 "$(field "$json" none_decision_steps_per_s)" \
        "$(field "$json" ttc_decision_steps_per_s)" "$(field "$json" ttc_over_none_time_per_step)"
fi
