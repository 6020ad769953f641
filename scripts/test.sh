#!/usr/bin/env bash
# Sets up the project (scripts/setup.sh, then the Python wheel with scripts/setup-python.sh
# and the GUI test's tools), then runs every check CI runs: format, clippy with warnings as
# errors, and the whole test suite (unit tests and end-to-end tests with real libsumo; the
# wheel installed into a fresh venv outside the checkout, python/tests/test_wheel.py).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# tests/slurm.rs and tests/bad_input.rs put Slurm grids under the target directory, which
# the Slurm executor refuses when it is node-local (the directories of check_shared in
# src/eval/slurm.rs); say so now, not after the build.
target="$(realpath -m "${CARGO_TARGET_DIR:-$root/target}")"
for local in /tmp /var/tmp /dev/shm; do
    if [[ "$target" == "$local" || "$target" == "$local"/* ]]; then
        echo "test: CARGO_TARGET_DIR ($target) is under $local, where the Slurm executor refuses to write; the Slurm tests need it elsewhere (the default is ~/.cache/skylane/target)" >&2
        exit 1
    fi
done
scripts/setup.sh
scripts/setup-python.sh
# Xvfb and ImageMagick for tests/gui.rs, which runs sumo-gui on a private X server and
# screenshots it. apt-get (and its index update) only runs when a tool is missing.
if ! command -v Xvfb >/dev/null || ! command -v import >/dev/null \
    || ! command -v identify >/dev/null || ! command -v convert >/dev/null; then
    apt=(apt-get)
    [[ $(id -u) -eq 0 ]] || apt=(sudo -n apt-get)
    echo "test: installing xvfb and imagemagick for the GUI test"
    if ! { DEBIAN_FRONTEND=noninteractive "${apt[@]}" update -qq \
        && DEBIAN_FRONTEND=noninteractive "${apt[@]}" install -y -qq xvfb imagemagick >/dev/null; }; then
        echo "test: could not install xvfb and imagemagick; run 'apt-get install xvfb imagemagick' as root (tests/gui.rs fails without them)" >&2
        exit 1
    fi
else
    echo "test: Xvfb and ImageMagick are installed"
fi

echo "test: cargo fmt --check"
cargo fmt --all -- --check
echo "test: cargo clippy"
cargo clippy --workspace --all-targets --quiet -- -D warnings
echo "test: cargo test (with the local LLM server on 127.0.0.1:${SKYLANE_LLM_PORT:-8090})"
# The server is started for the tests that need it and stopped afterwards, whatever happens.
# Its own port keeps it clear of a server a developer may already run on the default one.
SKYLANE_LLM_PORT="${SKYLANE_LLM_PORT:-8090}" scripts/llm-server.sh with \
    cargo test --workspace --quiet "$@"
