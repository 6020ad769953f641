#!/usr/bin/env bash
# Builds skylane's Python package (python/) as a release wheel with maturin and installs it
# into .venv, after scripts/setup.sh made .venv. The main job (scripts/run.sh) does not
# need it; scripts/test.sh, scripts/bench.sh and the Python examples do. The wheel stays
# in $SKYLANE_CACHE/wheels, where python/tests/test_wheel.py installs it into a fresh venv
# outside the checkout. Rebuilt only when a source it is made of changes.
#
# The wheel builds in the CLI's target directory (CARGO_TARGET_DIR, else target/), so it
# reuses the release build of every dependency that `cargo build --release` made; only
# pyo3 and the crates above it build again, since maturin builds pyo3 for an extension
# module. maturin's and cargo's output go to a log, printed only when the build fails.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cache="${SKYLANE_CACHE:-$HOME/.cache/skylane}"
venv="$root/.venv"
target="${CARGO_TARGET_DIR:-$root/target}"
wheels="$cache/wheels"
[[ -x "$venv/bin/maturin" ]] || { echo "setup-python: no maturin in $venv; run scripts/setup.sh first" >&2; exit 1; }

stamp="$venv/.skylane-python-stamp"
want="$(cd "$root" && find Cargo.toml Cargo.lock build.rs src agents channel bridge python \
    sumo-scenarios/aerial-highway -type f \
    \( -name '*.rs' -o -name '*.toml' -o -name '*.py' -o -name '*.lock' -o -name '*.txt' -o -name '*.xml' -o -name '*.sumocfg' \) \
    -not -path 'python/tests/*' -print0 | sort -z | xargs -0 sha256sum | sha256sum | cut -d' ' -f1)"
# The stamp holds the sources' hash and the hash of the wheel built from them: the wheel
# directory is shared by every checkout using this cache, and another checkout's build
# there must not pass for this one's (python/tests/test_wheel.py installs that wheel).
wheel_hash() { sha256sum "$wheels"/skylane-*.whl 2> /dev/null | cut -d' ' -f1; }
if [[ -f "$stamp" && "$(cat "$stamp")" == "$want $(wheel_hash)" ]] \
    && "$venv/bin/python" -c 'import skylane' 2> /dev/null; then
    echo "setup-python: the skylane Python package is up to date"
    exit 0
fi

echo "setup-python: building the skylane wheel (maturin, release; minutes on a fresh machine)"
mkdir -p "$wheels" "$cache/logs"
log="$cache/logs/setup-python.log"
rm -f "$wheels"/skylane-*.whl
start=$SECONDS
if ! CARGO_TARGET_DIR="$target" "$venv/bin/maturin" build --release --quiet \
    --manifest-path "$root/python/Cargo.toml" --interpreter "$venv/bin/python" --out "$wheels" \
    > "$log" 2>&1; then
    tail -n 40 "$log" >&2
    echo "setup-python: maturin failed; the whole log is $log" >&2
    exit 1
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check --no-deps --force-reinstall \
    "$wheels"/skylane-*.whl
echo "$want $(wheel_hash)" > "$stamp"
echo "setup-python: built and installed $(basename "$wheels"/skylane-*.whl) in $((SECONDS - start)) s"
