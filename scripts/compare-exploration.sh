#!/usr/bin/env bash
# Regenerates results/exploration/: DDQN at 40 UAVs under swarm exploration and under
# epsilon per UAV, same seeds and budget (3 seeds x 1500 episodes each; about an hour on
# 2 cores), resumable per run in runs/exploration.
#   scripts/compare-exploration.sh [--episodes N] [--uavs N] [--out DIR] [--jobs N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh > /dev/null
cargo build --release --quiet
exec .venv/bin/python -m skylane_research.experiments.exploration \
    --bin "${SKYLANE_BIN:-${CARGO_TARGET_DIR:-target}/release/skylane}" "$@"
