#!/usr/bin/env bash
# Regenerates results/state-room/: DDQN at 40 UAVs on the paper's state rows against the
# rows plus the room features, and the latter trained past collisions, same seeds and
# budget (3 arms x 3 seeds x 1500 episodes), resumable per run in runs/state-room.
#   scripts/compare-state.sh [--episodes N] [--uavs N] [--out DIR] [--jobs N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh > /dev/null
cargo build --release --quiet
exec .venv/bin/python -m skylane_research.experiments.state_room \
    --bin "${SKYLANE_BIN:-${CARGO_TARGET_DIR:-target}/release/skylane}" "$@"
