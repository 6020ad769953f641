#!/usr/bin/env bash
# Sets up, builds in release mode and runs the main job on the bundled default scenario:
# the seed paper's dual-LLM method (llm-llm) with the local SmolLM2-135M model served by
# llama-server on 127.0.0.1, which is started here and stopped when the run ends.
# Extra arguments go to `skylane run` (e.g. --policy rule --episodes 10). It builds only
# what it runs: .venv with SUMO, the LLM server and the CLI; not the Python wheel
# (scripts/setup-python.sh) nor the tests' tools.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh
echo "run: building the skylane CLI (cargo, release; minutes on a fresh machine)"
start=$SECONDS
cargo build --release --quiet
echo "run: CLI built in $((SECONDS - start)) s; starting the LLM server and the run"
port="${SKYLANE_LLM_PORT:-8089}"
SKYLANE_LLM_PORT="$port" exec scripts/llm-server.sh with \
    "${CARGO_TARGET_DIR:-target}/release/skylane" run \
    --scenario sumo-scenarios/aerial-highway --policy llm-llm --episodes 1 \
    --llm-base-url "http://127.0.0.1:$port/v1" --memory runs/default-memory.jsonl \
    --out runs/default "$@"
