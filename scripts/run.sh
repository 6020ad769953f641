#!/usr/bin/env bash
# Sets up, builds in release mode and runs the main job on the bundled default scenario:
# the seed paper's dual-LLM method (llm-llm) with the local SmolLM2-135M model served by
# llama-server on 127.0.0.1, which is started here and stopped when the run ends.
# Extra arguments go to `skylane run` (e.g. --policy rule --episodes 10).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh
cargo build --release --quiet
port="${SKYLANE_LLM_PORT:-8089}"
SKYLANE_LLM_PORT="$port" exec scripts/llm-server.sh with \
    "${CARGO_TARGET_DIR:-target}/release/skylane" run \
    --scenario sumo-scenarios/aerial-highway --policy llm-llm --episodes 1 \
    --llm-base-url "http://127.0.0.1:$port/v1" --memory runs/default-memory.jsonl \
    --out runs/default "$@"
