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
echo "test: cargo test"
cargo test --workspace --quiet "$@"
