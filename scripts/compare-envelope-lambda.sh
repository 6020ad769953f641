#!/usr/bin/env bash
# Regenerates results/envelope-lambda/: Envelope at 40 UAVs with its homotopy weight λ
# annealed 0 -> 1 (the default), 0 -> 0.5, or held at 0, same seeds and budget (3 arms x 3
# seeds x 2000 episodes), resumable per run in runs/envelope-lambda.
#   scripts/compare-envelope-lambda.sh [--episodes N] [--uavs N] [--out DIR] [--jobs N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh > /dev/null
cargo build --release --quiet
exec .venv/bin/python -m skylane_research.experiments.envelope_lambda \
    --bin "${SKYLANE_BIN:-${CARGO_TARGET_DIR:-target}/release/skylane}" "$@"
