#!/usr/bin/env bash
# Sets up, builds in release mode (beside the setup) and runs the main job on the bundled
# default scenario: the seed paper's dual-LLM method (llm-llm) with the local SmolLM2-135M
# model served by llama-server on 127.0.0.1, which is started here and stopped when the
# run ends.
# Extra arguments go to `skylane run` (e.g. --policy rule --episodes 10). It builds only
# what it runs: .venv with SUMO, the LLM server and the CLI; not the Python wheel
# (scripts/setup-python.sh) nor the tests' tools.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# The release build needs none of setup's Python parts, so it runs beside them: on a fresh
# machine the downloads of setup then hide behind the compiler.
scripts/claim-target.sh
cache="${SKYLANE_CACHE:-$HOME/.cache/skylane}"
mkdir -p "$cache/logs"
build_log="$cache/logs/run-cargo-build.log"
echo "run: building the skylane CLI in the background (cargo, release; minutes on a fresh machine; log: $build_log)"
start=$SECONDS
cargo build --release --quiet > "$build_log" 2>&1 &
build=$!
trap 'kill "$build" 2> /dev/null || true' EXIT
scripts/setup.sh
echo "run: setup done in $((SECONDS - start)) s; waiting for the CLI's build"
if ! wait "$build"; then
    echo "run: the skylane CLI did not build; the end of $build_log:" >&2
    tail -n 30 "$build_log" >&2
    exit 1
fi
trap - EXIT
echo "run: CLI built in $((SECONDS - start)) s; starting the LLM server and the run"
port="${SKYLANE_LLM_PORT:-8089}"
SKYLANE_LLM_PORT="$port" exec scripts/llm-server.sh with \
    "${CARGO_TARGET_DIR:-target}/release/skylane" run \
    --scenario sumo-scenarios/aerial-highway --policy llm-llm --episodes 1 \
    --llm-base-url "http://127.0.0.1:$port/v1" --memory runs/default-memory.jsonl \
    --out runs/default "$@"
