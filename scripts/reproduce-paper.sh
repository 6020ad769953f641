#!/usr/bin/env bash
# Reproduces the seed paper's Figs. 2-3 into results/paper/: trains DDQN and
# Envelope at each density and seed, evaluates every method with and without the shield
# over the density x station grid, runs the LLM methods, draws the figures and writes the
# README table of the paper's claims. Staged and resumable: rerun the same command after
# an interruption. Prints each stage's cost on this machine before it starts.
#
#   scripts/reproduce-paper.sh                         the paper's scale (hours on 2 cores)
#   scripts/reproduce-paper.sh --llm-base-url URL --llm-model NAME   LLM cells on a server
#   scripts/reproduce-paper.sh --executor slurm        training via srun, eval as job arrays
#   scripts/reproduce-paper.sh --help                  every option and the convergence test
#   scripts/reproduce-paper.sh ARGS --stages readme --check   a committed README against its files
#
#   SKYLANE_SKIP_SETUP=1   do not run scripts/setup.sh (a .venv shared with another checkout)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# The driver is the skylane_research package (research/). This checkout's, even where .venv
# is shared with another checkout (SKYLANE_SKIP_SETUP=1) and so links that one's.
export PYTHONPATH="$root/research${PYTHONPATH:+:$PYTHONPATH}"
driver=(-m skylane_research.reproduce)
# --help, --stages readme and --check (the README from the results dir alone, or a
# one-line refusal) need neither setup nor a build once the venv exists.
previous=""
for arg in "$@"; do
    if [[ "$arg" == -h || "$arg" == --help ]] && [[ -x .venv/bin/python ]]; then
        exec .venv/bin/python "${driver[@]}" --help
    fi
    if [[ "$previous" == --stages && "$arg" == *readme* || "$arg" == --stages=*readme* \
        || "$arg" == --check ]] && [[ -x .venv/bin/python ]]; then
        exec .venv/bin/python "${driver[@]}" "$@"
    fi
    previous="$arg"
done
[[ "${SKYLANE_SKIP_SETUP:-0}" == 1 ]] || scripts/setup.sh >&2
cargo build --release --quiet
export SKYLANE_BIN="${SKYLANE_BIN:-${CARGO_TARGET_DIR:-$root/target}/release/skylane}"
exec "$root/.venv/bin/python" "${driver[@]}" "$@"
