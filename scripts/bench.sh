#!/usr/bin/env bash
# Benchmarks, each against its named comparison in the same run; prints ratios.
#   loop:    skylane's control loop (rule policy) vs bare SUMO stepping (the floor) and vs
#            a plain Python libsumo loop doing the same reads and commands.
#   channel: per-step link evaluation (all UAV x station pairs) vs a numpy-vectorised
#            implementation of the same formulas, with an agreement check.
# Usage: scripts/bench.sh [loop|channel|all]   (default all)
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
