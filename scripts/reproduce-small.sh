#!/usr/bin/env bash
# Regenerates the small committed results in results/small/ (README "Results"):
# trains the RL baselines, evaluates every method on the same grid and seeds, runs the
# dual-LLM method for one episode on the local model, and draws the figures.
# Takes a few minutes on 2 cores. Usage: scripts/reproduce-small.sh [OUT]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
out="${1:-results/small}"
scripts/setup.sh
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/skylane"
rm -rf "$out"
for policy in ddqn envelope; do
    "$bin" train --policy "$policy" --episodes 300 --seed 1 --checkpoint-every 50 \
        --checkpoint "$out/checkpoints/$policy" --out "$out/train-$policy"
done
"$bin" eval --policies sumo,random,rule,rule-meta,ddqn,envelope --checkpoint-root "$out/checkpoints" \
    --uavs 5,10,20,30,40 --stations 5,10 --episodes 3 --seeds 2 --jobs 2 --out "$out/eval"
port="${SKYLANE_LLM_PORT:-8089}"
SKYLANE_LLM_PORT="$port" scripts/llm-server.sh with \
    "$bin" eval --policies llm-llm --uavs 5 --stations 10 --episodes 1 --seeds 1 \
    --llm-base-url "http://127.0.0.1:$port/v1" --out "$out/eval-llm"
mkdir -p "$out/curves"
for policy in ddqn envelope; do
    mkdir -p "$out/curves/$policy"
    cp "$out/train-$policy/train.csv" "$out/curves/$policy/train.csv"
done
"$bin" plot "$out/curves"
"$bin" plot "$out/eval"
# Keep the committed copy small: tables and figures, not the per-step traces.
rm -rf "$out/eval/cells" "$out/eval-llm/cells/"*/steps.csv "$out/checkpoints" \
    "$out/train-ddqn" "$out/train-envelope"
