#!/usr/bin/env bash
# Regenerates the small committed results in results/small/ (README "Results"):
# trains the RL baselines, evaluates every method on the same grid and seeds, runs the
# two LLM methods (llm-llm, llm-ddqn) for one episode on the local model, and draws the figures.
# Takes about 20 minutes on 2 cores, most of it the LLM episodes. Usage: scripts/reproduce-small.sh [OUT]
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
# The LLM methods cost about 3 min per 5-UAV episode here: llm-ddqn's telecom DDQN gets
# LLM_DDQN_EPISODES training episodes (far fewer than the DDQN's 300), then both LLM
# methods run one episode on the cell the README compares them on.
port="${SKYLANE_LLM_PORT:-8089}"
llm_ddqn_episodes="${LLM_DDQN_EPISODES:-4}"
SKYLANE_LLM_PORT="$port" scripts/llm-server.sh with bash -c '
    set -euo pipefail
    bin="$1"; out="$2"; url="$3"; episodes="$4"
    "$bin" train --policy llm-ddqn --episodes "$episodes" --seed 1 --llm-base-url "$url" \
        --uavs 5 \
        --checkpoint "$out/checkpoints/llm-ddqn" --out "$out/train-llm-ddqn"
    "$bin" eval --policies llm-llm,llm-ddqn --checkpoint-root "$out/checkpoints" --uavs 5 \
        --stations 10 --episodes 1 --seeds 1 --llm-base-url "$url" --out "$out/eval-llm"
' reproduce "$bin" "$out" "http://127.0.0.1:$port/v1" "$llm_ddqn_episodes"
mkdir -p "$out/curves"
for policy in ddqn envelope llm-ddqn; do
    mkdir -p "$out/curves/$policy"
    cp "$out/train-$policy/train.csv" "$out/curves/$policy/train.csv"
done
"$bin" plot "$out/curves"
"$bin" plot "$out/eval"
# Keep the committed copy small: tables and figures, not the per-step traces.
rm -rf "$out/eval/cells" "$out/eval-llm/cells/"*/steps.csv "$out/checkpoints" \
    "$out/train-ddqn" "$out/train-envelope" "$out/train-llm-ddqn"
