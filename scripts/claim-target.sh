#!/usr/bin/env bash
# Claims the cargo target directory (CARGO_TARGET_DIR, default ./target) for this checkout.
# Cargo's artifact hashes do not depend on the checkout's path, so a target directory last
# used by another checkout (a CI clone, a worktree) would hand this one that checkout's
# builds, agents' baked-in prompts path included. When the checkout using the directory
# changes, this rebuilds the workspace's own crates (dependencies stay cached). Run it
# before any build that may start while scripts/setup.sh runs (scripts/run.sh does).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
stamp="$target/.skylane-checkout"
if [[ -d "$target" && "$(cat "$stamp" 2>/dev/null)" != "$root" ]]; then
    echo "setup: $target was last built from another checkout; rebuilding the workspace crates"
    (cd "$root" && CARGO_TARGET_DIR="$target" cargo clean --quiet \
        -p skylane -p agents -p channel -p bridge -p skylane-python)
fi
mkdir -p "$target"
echo "$root" > "$stamp"
