#!/usr/bin/env bash
# Sets up, builds in release mode and runs the main job on the bundled default scenario.
# Extra arguments go to `skylane run` (e.g. --policy random --episodes 10).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh
cargo build --release --quiet
exec "${CARGO_TARGET_DIR:-target}/release/skylane" run \
    --scenario sumo-scenarios/aerial-highway --episodes 3 --out runs/default "$@"
