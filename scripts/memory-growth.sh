#!/usr/bin/env bash
# Does llm-llm get better as its experience memory grows? Replays the same seeds in rounds
# on the local model and compares each round with a no-memory control on those seeds.
#
#   with-memory/  `train --policy llm-llm --seed-cycle SEEDS`: ROUNDS x SEEDS episodes, the
#                 memory (in with-memory/checkpoint) growing from empty across them;
#   no-memory/    the same SEEDS episodes with --recall 0 (no examples in any prompt);
#   strict-memory/ like with-memory, but a step is a good example only if it earned at
#                 least GOOD_REWARD (default 0.25; the paper's threshold is 0, which makes
#                 nearly every step good). A rule-driven UAV step earns about 0.48, one
#                 flying at minimum speed about 0.19.
#
# Decoding is greedy (temperature 0), so a round differs from the control only through the
# recalled experiences (and through replies that timed out, which are counted).
# Writes OUT/rounds.csv. About 2-3 min per episode at 5 UAVs on 2 cores (35-40 min in all).
# Usage: scripts/memory-growth.sh [OUT] [ROUNDS] [SEEDS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
out="${1:-results/memory-growth}"
rounds="${2:-3}"
seeds="${3:-2}"
scripts/setup.sh
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/skylane"
port="${SKYLANE_LLM_PORT:-8089}"
rm -rf "$out"
common=(--policy llm-llm --seed 1 --seed-cycle "$seeds" --uavs 5
    --llm-base-url "http://127.0.0.1:$port/v1" --llm-timeout 30)
SKYLANE_LLM_PORT="$port" scripts/llm-server.sh with bash -c '
    set -euo pipefail
    bin="$1"; out="$2"; episodes="$3"; seeds="$4"; good="$5"; shift 5
    "$bin" train "$@" --episodes "$seeds" --recall 0 --out "$out/no-memory"
    "$bin" train "$@" --episodes "$episodes" --out "$out/with-memory"
    "$bin" train "$@" --episodes "$episodes" --good-reward "$good" --out "$out/strict-memory"
' memory-growth "$bin" "$out" "$((rounds * seeds))" "$seeds" "${GOOD_REWARD:-0.25}" "${common[@]}"
.venv/bin/python -m skylane_research.bench.memory_rounds "$out" "$seeds" | tee "$out/rounds.txt"
# Keep the committed copy small: curves, decisions and the summary, not per-step traces.
rm -f "$out"/*/steps.csv "$out"/*/haps.csv
