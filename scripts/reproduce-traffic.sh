#!/usr/bin/env bash
# Regenerates results/traffic/: sumo, rule and random at 5-40 UAVs over 30 seeds on the
# bundled corridor's drawn demand (one `skylane eval` grid into runs/traffic, resumable),
# then the README table, summary.csv and traffic.png. About 2 minutes on 2 cores.
#   scripts/reproduce-traffic.sh [--episodes N] [--out DIR] [--work DIR] [--jobs N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh > /dev/null
cargo build --release --quiet
exec .venv/bin/python -m skylane_research.traffic \
    --bin "${CARGO_TARGET_DIR:-target}/release/skylane" "$@"
