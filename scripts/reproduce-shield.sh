#!/usr/bin/env bash
# Regenerates results/shield/: the evaluation grid with and without the
# safety shield (--shield none|ttc) for random, rule, ddqn and envelope at 5-40 UAVs,
# with ddqn and envelope trained as scripts/reproduce-small.sh trains them, plus llm-llm
# at 5 UAVs on the local model; then the figures and the table (skylane_research's shield_table).
# Usage: scripts/reproduce-shield.sh [OUT]
#   SHIELD_EPISODES   episodes per cell at 5-30 UAVs (default 30)
#   SHIELD_EPISODES_40 episodes per cell at 40 UAVs (default 100, the issue's minimum)
#   SHIELD_LLM_EPISODES llm-llm episodes per shield mode (default 1)
#   SHIELD_LLM_STEPS  decision steps of those episodes (default 30, the paper's; a busy
#                     2-core machine answers a 5-UAV step in about a minute)
#   SHIELD_LLM_TIMEOUT seconds an LLM request may take before its fallback (default 120:
#                     a CPU server under load misses the scenario's 30 s)
#   SHIELD_LLM_DEADLINE seconds a whole step's LLM batch may take (default 300; the
#                     scenario's 30 s made a loaded CPU server fall back on 13-17% of them)
#   SKIP_LLM=1        leave the llm-llm cells out
#   SKYLANE_PROFILE=debug  use the debug build (the traces are the same; only time differs)
#   SKYLANE_SKIP_SETUP=1   do not run scripts/setup.sh (a .venv shared with another checkout)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
out="${1:-results/shield}"
episodes="${SHIELD_EPISODES:-30}"
episodes40="${SHIELD_EPISODES_40:-100}"
llm_episodes="${SHIELD_LLM_EPISODES:-1}"
llm_steps="${SHIELD_LLM_STEPS:-30}"
llm_timeout="${SHIELD_LLM_TIMEOUT:-120}"
llm_deadline="${SHIELD_LLM_DEADLINE:-300}"
[[ "${SKYLANE_SKIP_SETUP:-0}" == 1 ]] || scripts/setup.sh
profile="${SKYLANE_PROFILE:-release}"
if [[ "$profile" == release ]]; then cargo build --release --quiet; else cargo build --quiet; fi
bin="${CARGO_TARGET_DIR:-target}/$profile/skylane"
py="$root/.venv/bin/python"
# The table is the skylane_research package's (research/): this checkout's, even where .venv
# is shared with another checkout (SKYLANE_SKIP_SETUP=1) and so links that one's.
export PYTHONPATH="$root/research${PYTHONPATH:+:$PYTHONPATH}"
rm -rf "$out"
# The checkpoints of results/small: 300 episodes at 5 UAVs from seed 1, no shield.
for policy in ddqn envelope; do
    "$bin" train --policy "$policy" --episodes 300 --seed 1 --checkpoint-every 50 \
        --checkpoint "$out/checkpoints/$policy" --out "$out/train-$policy" > /dev/null
done
# ddqn trained as above but with the shield on, evaluated with it: the shielded ddqn
# that learned on the shield's mask.
"$bin" train --policy ddqn --episodes 300 --seed 1 --checkpoint-every 50 --shield ttc \
    --checkpoint "$out/checkpoints-trained-ttc/ddqn" --out "$out/train-ddqn-trained-ttc" > /dev/null
policies=random,rule,ddqn,envelope
for shield in none ttc; do
    "$bin" eval --policies "$policies" --checkpoint-root "$out/checkpoints" --shield "$shield" \
        --uavs 5,10,20,30 --stations 10 --episodes "$episodes" --seeds 1 --jobs 2 \
        --out "$out/$shield/dense"
    "$bin" eval --policies "$policies" --checkpoint-root "$out/checkpoints" --shield "$shield" \
        --uavs 40 --stations 10 --episodes "$episodes40" --seeds 1 --jobs 2 \
        --out "$out/$shield/u40"
done
"$bin" eval --policies ddqn --checkpoint-root "$out/checkpoints-trained-ttc" --shield ttc \
    --uavs 5,10,20,30 --stations 10 --episodes "$episodes" --seeds 1 --jobs 2 \
    --out "$out/ttc-trained/dense"
"$bin" eval --policies ddqn --checkpoint-root "$out/checkpoints-trained-ttc" --shield ttc \
    --uavs 40 --stations 10 --episodes "$episodes40" --seeds 1 --jobs 2 \
    --out "$out/ttc-trained/u40"
if [[ "${SKIP_LLM:-0}" != 1 ]]; then
    # The bundled scenario with the LLM episodes' length.
    llm_scenario="$out/llm-scenario"
    cp -r sumo-scenarios/aerial-highway "$llm_scenario"
    sed -i "s/^steps = 30 /steps = $llm_steps /" "$llm_scenario/scenario.toml"
    printf '\n[agents.llm]\nbatch_deadline_s = %s\n' "$llm_deadline" >> "$llm_scenario/scenario.toml"
    port="${SKYLANE_LLM_PORT:-8089}"
    SKYLANE_LLM_PORT="$port" scripts/llm-server.sh with bash -c '
        set -euo pipefail
        bin="$1"; out="$2"; url="$3"; episodes="$4"; scenario="$5"; timeout="$6"
        for shield in none ttc; do
            "$bin" eval --policies llm-llm --shield "$shield" --uavs 5 --stations 10 \
                --scenario "$scenario" --episodes "$episodes" --seeds 1 --llm-base-url "$url" \
                --llm-timeout "$timeout" \
                --out "$out/$shield/llm"
        done
    ' reproduce "$bin" "$out" "http://127.0.0.1:$port/v1" "$llm_episodes" "$llm_scenario" \
        "$llm_timeout"
    rm -rf "$llm_scenario"
fi
# One eval.csv with both modes (its `shield` column tells them apart) for the figures.
"$py" -m skylane_research.tools.shield_table "$out" --merge "$out/eval.csv" > "$out/table.md"
"$bin" plot "$out"
# One station count: the figures against station count would hold one point each.
rm -f "$out"/stations_*.png
# Keep the committed copy small: tables and figures, not the per-step traces.
rm -rf "$out"/{none,ttc}/*/cells/*/{steps,haps}.csv "$out/checkpoints" "$out/train-ddqn" "$out/train-envelope" \
    "$out/checkpoints-trained-ttc" "$out/train-ddqn-trained-ttc" "$out"/ttc-trained/*/cells/*/{steps,haps}.csv
