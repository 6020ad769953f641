"""The calibrate stage: times a few training and eval episodes per density, once each,
and prints what every later stage will cost on this machine."""

import json
import shutil
import statistics
import time
from pathlib import Path

from ..console import hours, log
from ...traces import read_trace
from ..csvfiles import read_csv
from ..layout import episodes_per_seed, eval_cells, learners, training_runs
from ..process import run
from ..scenario import demand_flags, steps_per_episode


def calibrate(args) -> dict:
    """Seconds per training step and per eval episode at each density, each measured once:
    a later run over the same --work with more densities or learners measures only those."""
    path = args.work / "calibration.json"
    empty = {"train_s_per_step": {}, "eval_s_per_episode": {}, "eval_s_per_cell": {}}
    cal = json.loads(path.read_text()) if path.is_file() else empty
    tmp = args.work / "calibration"
    measured = False
    for uavs in args.uavs:
        for learner in learners(args):
            if str(uavs) not in cal["train_s_per_step"].get(learner, {}):
                per_step = time_training(args, tmp / f"{learner}-u{uavs}", learner, uavs)
                cal["train_s_per_step"].setdefault(learner, {})[str(uavs)] = per_step
                measured = True
        if str(uavs) not in cal["eval_s_per_episode"]:
            per_episode, per_cell = time_eval(args, tmp / f"rule-u{uavs}", uavs)
            cal["eval_s_per_episode"][str(uavs)] = per_episode
            cal["eval_s_per_cell"][str(uavs)] = per_cell
            measured = True
    shutil.rmtree(tmp, ignore_errors=True)
    if measured:
        args.work.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(cal, indent=1, sort_keys=True))
    return cal


def time_training(args, out: Path, learner: str, uavs: int) -> float:
    """Seconds per step of a short training run, over the episodes that learn."""
    shutil.rmtree(out, ignore_errors=True)
    run([args.bin, "train", "--policy", learner, "--episodes", args.calibration_episodes,
         "--seed", 7, "--scenario", args.scenario, *demand_flags(args, uavs),
         "--stations", args.train_stations,
         "--checkpoint-every", args.calibration_episodes, "--out", out])
    rows = read_csv(out / "train.csv")
    # Time the episodes that learn (past the replay warm-up), as most of a run does.
    learning = [r for r in rows if int(r["updates"]) > 0] or rows
    steps = sum(int(r["steps"]) for r in learning)
    wall = sum(float(r["wall_s"]) for r in learning)
    return wall / max(steps, 1)


def time_eval(args, out: Path, uavs: int) -> tuple[float, float]:
    """Seconds per rule episode, and a cell's fixed cost (start-up) beyond its episodes."""
    shutil.rmtree(out, ignore_errors=True)
    start = time.monotonic()
    run([args.bin, "run", "--policy", "rule", "--episodes", 3, "--scenario", args.scenario,
         *demand_flags(args, uavs), "--stations", args.train_stations, "--out", out])
    cell = time.monotonic() - start
    per_episode = statistics.fmean(float(r["wall_s"]) for r in read_trace(out, "episodes"))
    return per_episode, max(cell - 3 * per_episode, 0.0)


def print_costs(args, cal: dict) -> None:
    """What each stage costs here, from the calibration (upper bounds for training)."""
    log("cost on this machine, from the calibration (wall time at --jobs parallel):")
    print_training_costs(args, cal)
    print_eval_costs(args, cal)


def print_training_costs(args, cal: dict) -> None:
    """Each training run's cost, between convergence at --min-episodes and --max-episodes."""
    jobs = max(args.jobs, 1)
    bounds = [0.0, 0.0]
    for learner, trained in training_runs(args):
        name = learner if trained == "none" else f"{learner}+{trained}"
        for uavs in args.uavs:
            s_step = cal["train_s_per_step"][learner][str(uavs)]  # the shield's cost unmeasured
            most = args.max_episodes * steps_per_episode(args) * s_step * args.seeds / jobs
            least = args.min_episodes * steps_per_episode(args) * s_step * args.seeds / jobs
            bounds[0] += least
            bounds[1] += most
            log(f"  train {name:9} u{uavs:<3} {s_step * 1000:6.2f} ms/step: "
                f"{hours(least)} (converged at --min-episodes) to {hours(most)} "
                f"(--max-episodes, every episode full length), {args.seeds} seeds")
    log(f"  train total {hours(bounds[0])} to {hours(bounds[1])}; early episodes end at the "
        "first collision, so the real cost sits well under the upper bound")


def print_eval_costs(args, cal: dict) -> None:
    """Each density's eval cost, at the rule policy's speed."""
    jobs = max(args.jobs, 1)
    total = 0.0
    for uavs in args.uavs:
        methods = sum(len(m) for _, _, m in eval_cells(args))
        cells = methods * len(args.stations) * args.seeds
        per_cell = cal["eval_s_per_cell"][str(uavs)]
        per_episode = cal["eval_s_per_episode"][str(uavs)]
        seconds = cells * (per_cell + episodes_per_seed(args) * per_episode) / jobs
        total += seconds
        log(f"  eval  u{uavs:<3} {cells} cells x {episodes_per_seed(args)} episodes: "
            f"{hours(seconds)}")
    log(f"  eval  total {hours(total)} (rule's speed; a learner's network adds to it)")
