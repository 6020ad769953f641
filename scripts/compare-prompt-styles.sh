#!/usr/bin/env bash
# Regenerates results/prompt-styles/: llm-llm with the compact UAV prompts (the default),
# with the paper-style ones, and with the compact ones and spelled-out replies, same seeds,
# server and model (5 UAVs x 3 episodes each by default; with the bundled model on a busy
# 2-core machine one 5-UAV episode took about 13 minutes), resumable per arm in
# runs/prompt-styles.
#   scripts/compare-prompt-styles.sh [--uavs N] [--episodes N] [--seed S] [--out DIR]
# Against another server: SKYLANE_LLM_URL=http://host:port/v1 scripts/compare-prompt-styles.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh > /dev/null
cargo build --release --quiet
bin="${SKYLANE_BIN:-${CARGO_TARGET_DIR:-target}/release/skylane}"
# The server's URL comes from SKYLANE_LLM_URL, which `llm-server.sh with` sets.
compare='exec .venv/bin/python -m skylane_research.experiments.prompt_styles --bin "$0" --url "$SKYLANE_LLM_URL" "$@"'
if [[ -n "${SKYLANE_LLM_URL:-}" ]]; then
    bash -c "$compare" "$bin" "$@"
else
    scripts/setup-llm.sh > /dev/null
    scripts/llm-server.sh with bash -c "$compare" "$bin" "$@"
fi
