"""The llm stage: the LLM methods on --llm-base-url over the grid, or, without one, two
episodes per method on the bundled CPU model (not the paper's setting)."""

import json
import math
import os
import shutil
import sys
import time
from pathlib import Path

from ...checkout import ROOT
from ..console import hours, log
from ...traces import read_trace
from ..layout import eval_seed, llm_plan, llm_work, train_seed
from ..methods import LLM_META, LLM_METHODS, LLM_PER_UAV
from ..options import layout_flags, strip_option
from ..process import run, run_streamed
from ..scenario import demand_flags, scenario_value, steps_per_episode

# The driver itself, which the stage reruns under the bundled model's server.
DRIVER = "skylane_research.reproduce"


def llm_decisions_per_episode(args, method: str, uavs: int) -> tuple[int, int]:
    """(UAV decisions, HAPS decisions) in a full-length episode of `method`: each UAV
    every step, and the HAPS at step 0 and every agents.meta_every_steps steps after."""
    steps = steps_per_episode(args)
    meta_every = scenario_value(args, "agents", "meta_every_steps", 5)
    return (steps * uavs * LLM_PER_UAV[method], math.ceil(steps / meta_every) * LLM_META[method])


def llm_cost(args, s_per_decision: float) -> None:
    """Prints each LLM cell's decisions and time at `s_per_decision`, and their total."""
    uavs_grid, stations, episodes = llm_plan(args)
    total = 0.0
    for method in LLM_METHODS:
        for uavs in uavs_grid:
            per_uav, meta = llm_decisions_per_episode(args, method, uavs)
            decisions = episodes * (per_uav + meta) * len(stations)
            seconds = decisions * s_per_decision
            total += seconds
            log(f"  {method:13} u{uavs:<3} {decisions:7} decisions (episodes {episodes} x "
                f"({per_uav} UAV + {meta} HAPS per episode) x {len(stations)} station counts): "
                f"{hours(seconds)}")
    for uavs in uavs_grid:
        # llm-ddqn's telecom DDQN trains with its LLM UAV agents first.
        decisions = args.llm_train_episodes * llm_decisions_per_episode(args, "llm-ddqn", uavs)[0]
        total += decisions * s_per_decision
        log(f"  train llm-ddqn u{uavs:<3} {decisions:7} decisions (episodes "
            f"{args.llm_train_episodes} x steps {steps_per_episode(args)} x {uavs} per step): "
            f"{hours(decisions * s_per_decision)}")
    log(f"  LLM cells in total at most {hours(total)} at {s_per_decision:.2f} s/decision")


def llm_probe(args, url: str, model: str | None) -> float:
    """Seconds per LLM decision on the server, from one rule-llmmeta episode at 5 UAVs
    (one decision per step, the HAPS's: the cheapest probe that asks the real prompts)."""
    path = llm_work(args) / "probe.json"
    if path.is_file():
        return json.loads(path.read_text())["s_per_decision"]
    out = llm_work(args) / "probe"
    shutil.rmtree(out, ignore_errors=True)
    cmd = [args.bin, "run", "--policy", "rule-llmmeta", "--episodes", 1, "--scenario",
           args.scenario, *demand_flags(args, 5), "--stations", args.train_stations,
           "--llm-base-url", url,
           "--out", out, *(["--llm-model", model] if model else [])]
    start = time.monotonic()
    run(cmd)
    wall = time.monotonic() - start
    row = read_trace(out, "episodes")[0]
    decisions, fallbacks = int(row["llm_decisions"]), int(row["llm_fallbacks"])
    if fallbacks:
        log(f"warning: {fallbacks} of the probe's {decisions} LLM decisions fell back (the "
            "server was late or wrong); the estimate below counts their timeouts")
    s = float(row["llm_p50_ms"]) / 1000  # the median answer, not the episode's wall time
    path.write_text(json.dumps({"s_per_decision": s, "decisions": decisions,
                                "fallbacks": fallbacks, "wall_s": wall}))
    return s


def llm_cells(args, url: str, model: str | None) -> None:
    """llm-ddqn's training and every LLM method's eval cells, at each density of the plan."""
    uavs_grid, stations, episodes = llm_plan(args)
    model_flags = ["--llm-model", model] if model else []
    for uavs in uavs_grid:
        root = llm_work(args) / "checkpoints" / f"u{uavs}"
        train_llm_ddqn(args, url, model_flags, uavs, root / "llm-ddqn")
        run([args.bin, "eval", "--policies", ",".join(LLM_METHODS), "--uavs", uavs,
             "--stations", ",".join(map(str, stations)), "--episodes", episodes,
             "--seeds", 1, "--seed", eval_seed(0), "--checkpoint-root", root,
             "--llm-base-url", url, "--scenario", args.scenario, "--jobs", 1,
             "--out", llm_work(args) / "eval" / f"u{uavs}", *layout_flags(args),
             *model_flags])


def train_llm_ddqn(args, url: str, model_flags: list, uavs: int, ckpt: Path) -> None:
    """llm-ddqn's telecom DDQN at one density, unless its status.json says it is done."""
    train_out = llm_work(args) / "train" / f"u{uavs}"
    if (train_out / "status.json").is_file():
        return
    cmd = [args.bin, "train", "--policy", "llm-ddqn", "--episodes",
           args.llm_train_episodes, "--seed", train_seed(0), "--scenario",
           args.scenario, *demand_flags(args, uavs), "--stations", args.train_stations,
           "--llm-base-url", url, "--checkpoint", ckpt, "--out", train_out,
           *layout_flags(args), *model_flags]
    if ckpt.exists():
        cmd.append("--resume")
    run(cmd)
    (train_out / "status.json").write_text("{}")


def llm_stage(args) -> None:
    """On a given server: probe, print the cost per cell, run the cells. Without one:
    start the bundled model's server and do the same, at the smoke scale, under it."""
    if args.llm_base_url:
        s = llm_probe(args, args.llm_base_url, args.llm_model)
        log(f"LLM server {args.llm_base_url}: {s:.2f} s per decision (one rule-llmmeta episode "
            "at 5 UAVs; the estimates below follow from it)")
        llm_cost(args, s)
        llm_cells(args, args.llm_base_url, args.llm_model)
        return
    log("no --llm-base-url: the LLM methods run 2 episodes each at 5 UAVs and 10 stations "
        "on the bundled CPU model, to keep the path exercised. These numbers are NOT the "
        "paper's setting (a Llama-class model on a GPU server, over the whole grid).")
    rerun_under_bundled_server(args)


def rerun_under_bundled_server(args) -> None:
    """The driver's llm stage again, as a child of scripts/llm-server.sh, which serves the
    bundled model for as long as the child runs and hands it the URL."""
    script = (
        'set -euo pipefail; "$1" -m "$2" --stages llm --llm-base-url "$SKYLANE_LLM_URL" "${@:3}"'
    )
    forwarded = strip_option(args.raw_argv, "--stages")
    env = dict(os.environ, SKYLANE_LLM_PORT=os.environ.get("SKYLANE_LLM_PORT", "8089"))
    run_streamed([ROOT / "scripts/llm-server.sh", "with", "bash", "-c", script, "llm",
                  sys.executable, DRIVER, "--bundled-llm", *forwarded], env=env)
