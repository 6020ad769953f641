#!/usr/bin/env bash
# Sets up the project, then runs every check CI runs: format, clippy with warnings as
# errors, and the whole test suite (unit tests and end-to-end tests with real libsumo).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh
echo "test: cargo fmt --check"
cargo fmt --all -- --check
echo "test: cargo clippy"
cargo clippy --workspace --all-targets --quiet -- -D warnings
echo "test: cargo test (with the local LLM server on 127.0.0.1:${SKYLANE_LLM_PORT:-8090})"
# The server is started for the tests that need it and stopped afterwards, whatever happens.
# Its own port keeps it clear of a server a developer may already run on the default one.
SKYLANE_LLM_PORT="${SKYLANE_LLM_PORT:-8090}" scripts/llm-server.sh with \
    cargo test --workspace --quiet "$@"
