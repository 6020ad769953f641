#!/bin/bash
# skylane evaluation grid as a Slurm job array: 8 of its 8 cells still to run,
# one task each, at most 2 at once. Written by `skylane eval --executor slurm`; rerun
# that command to submit only the cells that have no DONE marker yet.
#SBATCH --job-name=skylane-eval
#SBATCH --array=0-7%2
#SBATCH --output=/shared/skylane/llm-grid/slurm/%A_%a.log
#SBATCH --chdir=/work/main
#SBATCH --export=ALL
#SBATCH --partition=gpu
#SBATCH --time=2-00:00:00
#SBATCH --cpus-per-task=8
#SBATCH --mem=16G
#SBATCH --gpus-per-task=1
#SBATCH --account=uav-lab
set -euo pipefail

skylane=/root/.cache/skylane/target/release/skylane
out=/shared/skylane/llm-grid
common=(run --scenario /shared/skylane/llm-grid/scenario.toml --episodes 200)

# The cell of this task: its directory under $out/cells and its own run arguments.
case "$SLURM_ARRAY_TASK_ID" in
    0) cell=llm-llm-u5-s10-seed0; args=(--policy llm-llm --uavs 5 --stations 10 --seed 42) ;;
    1) cell=llm-llm-u5-s20-seed0; args=(--policy llm-llm --uavs 5 --stations 20 --seed 42) ;;
    2) cell=llm-llm-u40-s10-seed0; args=(--policy llm-llm --uavs 40 --stations 10 --seed 42) ;;
    3) cell=llm-llm-u40-s20-seed0; args=(--policy llm-llm --uavs 40 --stations 20 --seed 42) ;;
    4) cell=llm-rulemeta-u5-s10-seed0; args=(--policy llm-rulemeta --uavs 5 --stations 10 --seed 42) ;;
    5) cell=llm-rulemeta-u5-s20-seed0; args=(--policy llm-rulemeta --uavs 5 --stations 20 --seed 42) ;;
    6) cell=llm-rulemeta-u40-s10-seed0; args=(--policy llm-rulemeta --uavs 40 --stations 10 --seed 42) ;;
    7) cell=llm-rulemeta-u40-s20-seed0; args=(--policy llm-rulemeta --uavs 40 --stations 20 --seed 42) ;;
    *) echo "task $SLURM_ARRAY_TASK_ID is not a cell of this grid" >&2; exit 2 ;;
esac

dir="$out/cells/$cell"
log="$out/slurm/${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}.log"
mkdir -p "$dir"
rm -f "$dir/DONE" "$dir/FAILED"

# skylane eval knows what finished from these markers alone (no accounting database): DONE
# after a good run, FAILED with the exit code and this log otherwise. scancel and the time
# limit send SIGTERM first, so the trap runs for them too.
finish() {
    local code=$?
    if [[ -n "${llm_started:-}" ]]; then "$llm_server" stop || true; fi
    if ((code == 0)); then
        touch "$dir/DONE"
    else
        printf 'exit %d, log %s\n' "$code" "$log" > "$dir/FAILED"
    fi
}
trap finish EXIT
trap 'exit 143' TERM
trap 'exit 130' INT

# This task's own LLM server, on a free port of its node; finish() stops it whatever
# ends the task. The model is read from a filesystem every node shares.
llm_server=/work/main/scripts/llm-server.sh
export SKYLANE_LLM_MODEL_PATH=/shared/models/SmolLM2-135M-Instruct.Q4_1.gguf
export SKYLANE_LLM_RUN_DIR="$out/slurm/llm-${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
export SKYLANE_LLM_THREADS="${SLURM_CPUS_PER_TASK:-${SKYLANE_LLM_THREADS:-2}}"
for attempt in 1 2 3 4 5; do
    # A port another process took first makes llm-server.sh refuse; try another.
    export SKYLANE_LLM_PORT=$((20000 + RANDOM % 30000))
    llm_started=1 # from here on finish() stops it, also if the task ends during start-up
    "$llm_server" start && break
    ((attempt < 5)) || exit 1
done
args+=(--llm-base-url "http://127.0.0.1:$SKYLANE_LLM_PORT/v1")

echo "cell $cell on $(hostname -s), task ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
"$skylane" "${common[@]}" "${args[@]}" --out "$dir" 2>&1 | tee "$dir/run.log"
