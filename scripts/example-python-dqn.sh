#!/usr/bin/env bash
# Trains the CleanRL-style JAX DQN of examples/python/train_dqn.py on the Python ego env,
# compares it with a random agent on the same held-out seeds, and draws its learning
# curve with `skylane plot`. Writes results/python-dqn/ (train.csv, heldout.csv,
# learning_*.png). Takes train_dqn.py's flags, e.g. --total-steps 3000.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh >/dev/null
scripts/setup-python.sh >/dev/null
cargo build --release --quiet --bin skylane
out="results/python-dqn"
# One thread for XLA keeps the timing comparable on a shared 2-core machine.
XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \
    .venv/bin/python examples/python/train_dqn.py --out "$out" "$@"
"${CARGO_TARGET_DIR:-target}/release/skylane" plot "$out"
