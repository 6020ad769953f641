#!/usr/bin/env python3
"""Reproduces the seed paper's Figs. 2-3 (issue 14); run through scripts/reproduce-paper.sh.

Stages, each resumable (a rerun skips what is done and ends with the same files):
  calibrate  times a few training episodes and eval episodes per density, then prints
             what every later stage will cost on this machine;
  train      trains each learner at each density and seed with `skylane train --resume`,
             in chunks of --check-every episodes, until the convergence test passes or
             --max-episodes is reached;
  eval       runs every method, with and without the shield, over the density x station
             grid with `skylane eval` (its own cells resume) on each seed's checkpoints;
  llm        the LLM methods: on --llm-base-url over the grid, or, without one, two
             episodes per method on the bundled CPU model (not the paper's setting);
  sb3        Stable-Baselines3's DQN on each seed's DDQN budget at the lowest density
             (installs PyTorch and SB3 into .venv; scripts/sb3_crosscheck.py);
  report     merges the grids, draws Figs. 2-3 (95% CIs) with `skylane plot`, and writes
             results/paper/README.md with one row per claim of the paper.
Outside the default stages, `--stages readme` rebuilds OUT/README.md from the files in OUT
alone (no --work, no binary), and with --check compares instead of writing, so a
committed README can be proved to be what its files say.

Each finished training run is copied into OUT at once (curve, status and its policy, the
checkpoint without the replay buffer). With --reuse-out, a --work lost between sessions is
first refilled from OUT, and the stages compute only what OUT lacks.

The convergence test: at a check point e (a multiple of --check-every, at least
--min-episodes), with exploration at its floor (epsilon unchanged over the last
--check-every episodes), the mean total reward of the last
--check-every episodes differs from that of the --check-every before by at most
--tolerance (relative).
"""

from __future__ import annotations

import argparse
import csv
import enum
import importlib.util
import json
import math
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import threading
import time
import tomllib
from collections import Counter
from pathlib import Path

from ci import mean_ci

ROOT = Path(__file__).resolve().parent.parent
LEARNERS = ("ddqn", "envelope")
LLM_METHODS = ("llm-llm", "llm-ddqn", "llm-rulemeta", "rule-llmmeta")
# Which methods ask the LLM for every UAV every step, and which for the HAPS (once
# every agents.meta_every_steps steps).
LLM_PER_UAV = {"llm-llm": True, "llm-ddqn": True, "llm-rulemeta": True, "rule-llmmeta": False}
LLM_META = {"llm-llm": True, "llm-ddqn": False, "llm-rulemeta": False, "rule-llmmeta": True}
TIMING_COLUMNS = {"wall_s", "reset_s", "llm_p50_ms", "llm_p95_ms"}
STAGES = ("calibrate", "train", "eval", "llm", "sb3", "report")
# Run only when named: the report's last step on its own, from OUT's files alone.
README_STAGE = "readme"


class Failure(Exception):
    """A step that failed; main prints it as one line."""


def log(message: str) -> None:
    print(f"[reproduce-paper] {message}", flush=True)


def integer_list(text: str) -> list[int]:
    """A comma-separated list of counts (UAVs, stations), each at least 1."""
    try:
        values = [int(x) for x in text.split(",") if x]
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a comma-separated list of integers")
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"'{text}' is not a list of counts of 1 or more")
    return values


def at_least(low: int):
    """An argparse type: an integer of `low` or more."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"'{text}' is below {low}")
        return value
    return parse


def non_negative_float(text: str) -> float:
    """An argparse type: a number of 0 or more (NaN is not)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"'{text}' is not 0 or more")
    return value


def name_list(text: str) -> list[str]:
    return [x for x in text.split(",") if x]


class HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """The module docs as written, and every option's default where its help does not
    already say what the default means."""

    def _get_help_string(self, action):
        if "(default:" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


def parse_args(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="scripts/reproduce-paper.sh",
        description=__doc__,
        formatter_class=HelpFormatter,
    )
    ints, names = integer_list, name_list
    p.add_argument("--out", type=Path, default=ROOT / "results/paper", help="committed results")
    p.add_argument("--work", type=Path, default=ROOT / "runs/paper", help="checkpoints and traces")
    p.add_argument("--bin", type=Path, help="the skylane binary (default: the release build)")
    p.add_argument("--scenario", type=Path, default=ROOT / "sumo-scenarios/aerial-highway")
    p.add_argument("--uavs", type=ints, default=[5, 10, 20, 30, 40])
    p.add_argument("--stations", type=ints, default=[5, 10, 15, 20])
    p.add_argument("--train-stations", type=at_least(1), default=10)
    p.add_argument("--layout-seed", type=layout_seed, default=None,
                   help="seed of the one station deployment every training and evaluation "
                   "run flies over (default: the scenario's channel.tbs_layout_seed, else its "
                   "episode.seed); 'run' lets each run's --seed lay out its own, so learners "
                   "are tested on unseen stations")
    p.add_argument("--seeds", type=at_least(1), default=3, help="training seeds per density")
    p.add_argument("--methods", type=names, default=["sumo", "rule", "rule-meta", *LEARNERS])
    p.add_argument("--shields", type=names, default=["none", "ttc"], help="eval modes")
    p.add_argument("--train-shielded", type=names, default=["ddqn"],
                   help="learners also trained with --shield ttc (evaluated with it)")
    p.add_argument("--max-episodes", type=at_least(1), default=10_000, help="the paper's horizon")
    p.add_argument("--min-episodes", type=at_least(0), default=1_000, help="no convergence before")
    p.add_argument("--check-every", type=at_least(1), default=500,
                   help="training chunk, convergence window and checkpoint interval")
    p.add_argument("--tolerance", type=non_negative_float, default=0.02,
                   help="relative change between windows that counts as converged")
    p.add_argument("--calibration-episodes", type=at_least(1), default=40,
                   help="training episodes timed per learner and density (past the replay warm-up)")
    p.add_argument("--eval-episodes", type=at_least(1), default=200, help="per cell, over the seeds")
    p.add_argument("--jobs", type=at_least(1), default=2, help="training runs and eval cells at once")
    p.add_argument("--executor", choices=["local", "slurm"], default="local",
                   help="slurm: training through srun, eval as Slurm job arrays")
    p.add_argument("--sb3-seeds", type=at_least(0), default=0,
                   help="training seeds the SB3 cross-check repeats (default: all)")
    p.add_argument("--llm-base-url", help="OpenAI-compatible server for the LLM cells "
                   "(Ollama, vLLM, llama.cpp); without it the bundled CPU model runs a smoke test")
    p.add_argument("--llm-model", help="the model name that server serves")
    p.add_argument("--llm-episodes", type=at_least(1), default=2, help="per LLM cell")
    p.add_argument("--llm-train-episodes", type=at_least(0), default=2, help="llm-ddqn's training")
    p.add_argument("--bundled-llm", action="store_true", help=argparse.SUPPRESS)
    p.add_argument(
        "--stages",
        type=names,
        default=list(STAGES),
        help="comma-separated subset of " + ",".join(STAGES) + f", or {README_STAGE} "
        "(rebuilds OUT/README.md from OUT's files alone)",
    )
    p.add_argument("--reuse-out", action="store_true",
                   help="take the finished training runs (curve, status and exported policy) "
                   "and the evaluated cells (their rows of eval.csv) that OUT already holds "
                   "and --work lacks, instead of computing them again: a --work lost between "
                   "sessions is rebuilt from the committed results")
    p.add_argument("--check", action="store_true",
                   help=f"with --stages {README_STAGE}: fail at the first line where "
                   "OUT/README.md differs from what OUT's files say, instead of writing it")
    return p.parse_args(argv)


# The policies `skylane eval` runs without an LLM server (its "unknown policy" error lists
# them all; tests/reproduce_paper.rs checks this against it). The LLM ones have a stage.
EVAL_METHODS = ("sumo", "random", "rule", "keep-lane", "rule-meta", *LEARNERS)
SHIELDS = ("none", "ttc")


def check_choices(args) -> None:
    """Refuses, before any stage, a method, shield or scenario that a later stage (hours
    in) would fail on."""
    for option, given, known in (("--methods", args.methods, EVAL_METHODS),
                                 ("--shields", args.shields, SHIELDS),
                                 ("--train-shielded", args.train_shielded, LEARNERS)):
        unknown = [name for name in given if name not in known]
        if unknown:
            hint = " (the LLM methods run in the llm stage)" if set(unknown) & set(LLM_METHODS) else ""
            raise Failure(f"{option}: unknown {', '.join(unknown)}; known: {', '.join(known)}{hint}")
    if not (args.scenario / "scenario.toml").is_file():
        raise Failure(f"--scenario '{args.scenario}' is not a scenario directory (no scenario.toml)")


def layout_seed(text: str) -> int | str:
    if text == "run":
        return text
    try:
        seed = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is neither a seed nor 'run'") from None
    if seed < 0:
        raise argparse.ArgumentTypeError(f"'{text}' is negative")
    return seed


def layout_flags(args) -> list:
    """`--layout-seed S` for every training and evaluation run, unless each run's own
    --seed lays its stations out."""
    return [] if args.layout_seed == "run" else ["--layout-seed", args.layout_seed]


class Children:
    """The commands `run` has going, so that a stage ending early (a Ctrl-C to the driver
    alone, or another run's failure) stops them at once instead of after their chunk."""

    def __init__(self):
        self.procs: set[subprocess.Popen] = set()
        self.lock = threading.Lock()

    def add(self, proc: subprocess.Popen, stopping: threading.Event | None) -> None:
        with self.lock:
            self.procs.add(proc)
        # A stop that came between the caller's check and this add found no proc to stop.
        if stopping is not None and stopping.is_set():
            proc.terminate()

    def discard(self, proc: subprocess.Popen) -> None:
        with self.lock:
            self.procs.discard(proc)

    def terminate(self) -> int:
        """Sends SIGTERM to every running command; how many there were."""
        with self.lock:
            procs = list(self.procs)
        for proc in procs:
            try:
                proc.terminate()
            except ProcessLookupError:
                pass  # it ended on its own meanwhile
        return len(procs)


CHILDREN = Children()


def run(cmd: list, stopping: threading.Event | None = None, **kw) -> subprocess.CompletedProcess:
    """Runs a command; a failure is one line naming it and its last error line. With
    `stopping`, a stage that has begun to stop terminates it (see `Children`)."""
    cmd = [str(c) for c in cmd]
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          **kw) as proc:
        CHILDREN.add(proc, stopping)
        try:
            stdout, stderr = proc.communicate()
        except BaseException:
            proc.kill()  # as subprocess.run does, so a Ctrl-C leaves no orphan
            raise
        finally:
            CHILDREN.discard(proc)
    done = subprocess.CompletedProcess(cmd, proc.returncode, stdout, stderr)
    if done.returncode in (-signal.SIGINT, -signal.SIGTERM):
        # A Ctrl-C at a terminal (or a job manager's SIGTERM to the group) reaches the
        # command and the driver together; whichever the driver sees first, it is an
        # interruption (exit 130), not a failure.
        raise KeyboardInterrupt
    if done.returncode != 0:
        lines = (done.stderr or done.stdout).strip().splitlines() or ["(no output)"]
        raise Failure(f"`{' '.join(cmd[:3])} ...` failed ({done.returncode}): {lines[-1]}")
    return done


def run_streamed(cmd: list, **kw) -> None:
    """Runs a long command with its output shown; a failure is one line."""
    cmd = [str(c) for c in cmd]
    code = subprocess.run(cmd, **kw).returncode
    if code != 0:
        raise Failure(f"`{' '.join(cmd[:3])} ...` failed ({code}); its output is above")


def read_csv(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def write_csv(path: Path, rows: list[dict], columns: list[str]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


def scenario_value(args, section: str, key: str, default: int) -> int:
    """A value of the scenario's scenario.toml, or skylane's default when it is not set."""
    path = args.scenario / "scenario.toml"
    table = tomllib.loads(path.read_text()) if path.is_file() else {}
    return int(table.get(section, {}).get(key, default))


def steps_per_episode(args) -> int:
    return scenario_value(args, "episode", "steps", 30)


def demand(args, uavs: int) -> Path:
    path = args.scenario / f"uavs-{uavs}.rou.xml"
    if not path.is_file():
        raise Failure(f"the scenario has no demand for {uavs} UAVs: {path} is missing")
    return path


def train_seed(seed_index: int) -> int:
    """Training seed k's base seed: far apart, so no two runs share an episode's traffic."""
    return 100_000 * (seed_index + 1)


def eval_seed(seed_index: int) -> int:
    """Evaluation seeds, disjoint from every training seed."""
    return 42 + 10_000 * seed_index


def episodes_per_seed(args) -> int:
    return math.ceil(args.eval_episodes / args.seeds)


# --- calibration -------------------------------------------------------------------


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
         "--seed", 7, "--scenario", args.scenario, "--demand", demand(args, uavs),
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
         "--demand", demand(args, uavs), "--stations", args.train_stations, "--out", out])
    cell = time.monotonic() - start
    per_episode = statistics.fmean(float(r["wall_s"]) for r in read_csv(out / "episodes.csv"))
    return per_episode, max(cell - 3 * per_episode, 0.0)


def hours(seconds: float) -> str:
    return f"{seconds / 3600:.2f} h" if seconds >= 3600 else f"{seconds / 60:.1f} min"


def print_costs(args, cal: dict) -> None:
    """What each stage costs here, from the calibration (upper bounds for training)."""
    log("cost on this machine, from the calibration (wall time at --jobs parallel):")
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


# --- training ----------------------------------------------------------------------


def run_name(learner: str, trained: str = "none") -> str:
    """A training run's name (its directory and curve); `trained` is its shield."""
    return learner if trained == "none" else f"{learner}-trained-{trained}"


def train_dir(args, uavs: int, seed_index: int, learner: str, trained: str = "none") -> Path:
    """A run's directory; `trained` is the shield it trained under."""
    return args.work / "train" / f"u{uavs}" / f"seed{seed_index}" / run_name(learner, trained)


def learners(args) -> list[str]:
    return [m for m in args.methods if m in LEARNERS]


def training_runs(args) -> list[tuple[str, str]]:
    """(learner, shield trained under): every learner without the shield, and those of
    --train-shielded with it too (issue 12: "training with the shield on is a flag")."""
    runs = [(l, "none") for l in learners(args)]
    return runs + [(l, "ttc") for l in args.train_shielded if l in learners(args)]


def converged(rows: list[dict], args) -> bool:
    """The stated convergence test (module docs) on a learning curve."""
    w = args.check_every
    if len(rows) < max(args.min_episodes, 2 * w):
        return False
    if rows[-1]["epsilon"] != rows[-w]["epsilon"]:
        return False  # exploration still decaying
    before = statistics.fmean(float(r["total_reward"]) for r in rows[-2 * w : -w])
    last = statistics.fmean(float(r["total_reward"]) for r in rows[-w:])
    return abs(last - before) <= args.tolerance * abs(before)


def run_settings(args) -> dict:
    """The options that decide where a run stops and what it trains on (not
    --max-episodes, which may grow), recorded when a run starts and when it stops."""
    return {"min_episodes": args.min_episodes, "check_every": args.check_every,
            "tolerance": args.tolerance, "layout_seed": args.layout_seed,
            "train_stations": args.train_stations}


def check_settings(args, out: Path) -> None:
    """Refuses to resume or reuse a run begun under other settings: its episodes so far
    were stopped, or checked, by another test. Runs from before settings were recorded
    (neither file holds them) are accepted."""
    for name, verb in (("status.json", "stopped"), ("settings.json", "started")):
        path = out / name
        recorded = json.loads(path.read_text()) if path.is_file() else {}
        if name == "status.json":
            recorded = recorded.get("settings", {})
        if recorded and recorded != run_settings(args):
            raise Failure(f"{out} {verb} under other settings ({recorded}); rerun with "
                          "those options, or give these another --work")


def checkpointed_episodes(checkpoint: Path) -> int:
    manifest = checkpoint / "rl-manifest.json"
    if not manifest.is_file():
        return 0
    return int(json.loads(manifest.read_text())["counters"]["episodes"])


def train_one(args, uavs: int, seed_index: int, learner: str, trained: str) -> dict | None:
    """Trains one run to convergence or the horizon; its status.json marks it done.
    None when the stage stopped first (a Ctrl-C, or another run's failure)."""
    out = train_dir(args, uavs, seed_index, learner, trained)
    status = out / "status.json"
    check_settings(args, out)
    if status.is_file():
        result = json.loads(status.read_text())
        if result["converged"] or result["episodes"] >= args.max_episodes:
            return result  # a larger --max-episodes continues an unconverged run
    curve = out / "train.csv"
    while True:
        if args.stopping.is_set():
            return None  # the stage is ending; the checkpoint resumes this run next time
        # The checkpoint, not train.csv, says how far the run got: rows written after the
        # last checkpoint are replayed (and the file truncated) by `train --resume`.
        done = checkpointed_episodes(out / "checkpoint")
        rows = read_csv(curve)[:done] if done else []
        if done >= args.max_episodes or (done % args.check_every == 0 and converged(rows, args)):
            break
        target = min(args.max_episodes, (done // args.check_every + 1) * args.check_every)
        cmd = [args.bin, "train", "--policy", learner, "--episodes", target,
               "--seed", train_seed(seed_index), "--scenario", args.scenario,
               "--demand", demand(args, uavs),
               "--stations", args.train_stations, "--checkpoint-every", args.check_every,
               "--checkpoint", out / "checkpoint", "--out", out, *layout_flags(args)]
        if trained != "none":
            cmd += ["--shield", trained]
        if done:
            cmd.append("--resume")
        else:
            shutil.rmtree(out, ignore_errors=True)  # killed before its first checkpoint
            out.mkdir(parents=True)
            (out / "settings.json").write_text(json.dumps(run_settings(args), sort_keys=True))
        if args.executor == "slurm":
            cmd = ["srun", "--ntasks=1", "--cpus-per-task=1", f"--job-name=train-{learner}"] + cmd
        run(cmd, stopping=args.stopping)
        args.clock.lap()
    rows = read_csv(curve)
    result = {"episodes": len(rows), "converged": converged(rows, args),
              "settings": run_settings(args)}
    status.write_text(json.dumps(result, indent=1, sort_keys=True))
    publish_run(args, uavs, seed_index, learner, trained)
    log(f"trained {out.name} u{uavs} seed {seed_index}: {result['episodes']} episodes, "
        f"{'converged' if result['converged'] else 'horizon reached, not converged'}")
    return result


def train_or_stop(args, *unit) -> dict | None:
    """`train_one`, setting `args.stopping` the moment it fails: its pool thread takes the
    next queued run at once, before the main thread has seen the failure."""
    try:
        return train_one(args, *unit)
    except BaseException:
        args.stopping.set()
        raise


def train_all(args) -> None:
    from concurrent.futures import ThreadPoolExecutor, as_completed

    args.stopping = threading.Event()
    units = [(u, s, l, t) for u in args.uavs for s in range(args.seeds)
             for l, t in training_runs(args)]
    # The dearest runs first (by the calibration), so the pool does not end on one long
    # run while its other workers sit idle; each run's result is the same in any order.
    path = args.work / "calibration.json"
    per_step = json.loads(path.read_text())["train_s_per_step"] if path.is_file() else {}
    units.sort(key=lambda unit: per_step.get(unit[2], {}).get(str(unit[0]), 0.0), reverse=True)
    pool = ThreadPoolExecutor(max_workers=max(args.jobs, 1))
    futures = [pool.submit(train_or_stop, args, *unit) for unit in units]
    try:
        for future in as_completed(futures):
            future.result()  # the first failure (or a Ctrl-C while waiting) ends the stage
    finally:
        # A `with` block would wait for every queued run, so after a Ctrl-C or a failed
        # run new runs would go on starting: drop the queue, and stop the running ones
        # now rather than at their chunk's end (up to minutes at high density). Each
        # resumes from its last checkpoint; the chunk it was in is trained again.
        args.stopping.set()
        if stopped := CHILDREN.terminate():
            log(f"stopping {stopped} running training run(s); their last checkpoints resume them")
        pool.shutdown(wait=True, cancel_futures=True)


# --- evaluation --------------------------------------------------------------------


def checkpoint_root(args, uavs: int, seed_index: int, trained: str = "none") -> Path:
    """ROOT/<learner> for `skylane eval`, pointing at this density's and seed's runs."""
    suffix = "" if trained == "none" else f"-trained-{trained}"
    root = args.work / "checkpoints" / f"u{uavs}-seed{seed_index}{suffix}"
    root.mkdir(parents=True, exist_ok=True)
    for learner, t in training_runs(args):
        link = root / learner
        if t == trained and not link.exists():
            link.symlink_to(train_dir(args, uavs, seed_index, learner, t).resolve() / "checkpoint")
    return root


def eval_cells(args) -> list[tuple[str, str, list[str]]]:
    """(shield trained under, shield evaluated under, methods): the grid of every method
    under each --shields mode, plus the shield-trained learners under the shield."""
    cells = [("none", shield, args.methods) for shield in args.shields]
    shielded = [l for l, t in training_runs(args) if t == "ttc"]
    return cells + ([("ttc", "ttc", shielded)] if shielded else [])


def eval_dir(args, trained: str, shield: str, uavs: int, seed_index: int) -> Path:
    name = shield if trained == "none" else f"trained-{trained}-{shield}"
    return args.work / "eval" / name / f"u{uavs}-seed{seed_index}"


def check_policies(args, trained: str, methods: list[str], uavs: int, seed_index: int) -> None:
    """Refuses an eval cell whose learner has no checkpoint to load: not trained yet, or
    restored from OUT (--reuse-out) without its policy and without this cell's rows."""
    for learner, t in training_runs(args):
        checkpoint = train_dir(args, uavs, seed_index, learner, t) / "checkpoint"
        if t == trained and learner in methods and not (checkpoint / "rl-manifest.json").is_file():
            raise Failure(f"no checkpoint at {checkpoint} to evaluate: the train stage writes "
                          "it, and a run that --reuse-out took from OUT without its policy can "
                          "be evaluated only from OUT's rows of eval.csv")


def executor_flags(args) -> list:
    return ["--executor", args.executor] if args.executor != "local" else []


def eval_all(args) -> None:
    for trained, shield, methods in eval_cells(args):
        kept = 0
        for uavs in args.uavs:
            for seed_index in range(args.seeds):
                out = eval_dir(args, trained, shield, uavs, seed_index)
                if (out / RESTORED).is_file():
                    kept += 1  # its rows came from OUT (--reuse-out)
                    continue
                check_policies(args, trained, methods, uavs, seed_index)
                run([args.bin, "eval", "--policies", ",".join(methods), "--uavs", uavs,
                     "--stations", ",".join(map(str, args.stations)),
                     "--episodes", episodes_per_seed(args), "--seeds", 1,
                     "--seed", eval_seed(seed_index), "--shield", shield,
                     "--checkpoint-root", checkpoint_root(args, uavs, seed_index, trained),
                     "--scenario", args.scenario, "--jobs", args.jobs,
                     "--out", out, *layout_flags(args), *executor_flags(args)])
        what = f"{','.join(methods)} (trained with shield {trained}) with --shield {shield}"
        if kept == len(args.uavs) * args.seeds:
            log(f"kept the cells of {what} from OUT (--reuse-out)")
        else:
            log(f"evaluated {what}" + (f"; kept {kept} cell(s) from OUT" if kept else ""))


# --- LLM methods -------------------------------------------------------------------


def llm_work(args) -> Path:
    """The LLM stage's work dir, one per server and model: a probe, a trained llm-ddqn or
    an eval cell of one server is never resumed as another's (the smoke run on the bundled
    model and a later run on a GPU server share --work)."""
    if args.bundled_llm or not args.llm_base_url:
        return args.work / "llm" / "bundled"
    server = f"{args.llm_base_url} {args.llm_model or 'default-model'}"
    return args.work / "llm" / re.sub(r"[^A-Za-z0-9.]+", "-", server).strip("-")


def llm_plan(args) -> tuple[list[int], list[int], int]:
    if args.llm_base_url and not args.bundled_llm:
        return args.uavs, args.stations, args.llm_episodes
    return [5], [10], 2


def llm_decisions_per_episode(args, method: str, uavs: int) -> tuple[int, int]:
    """(UAV decisions, HAPS decisions) in a full-length episode of `method`: each UAV
    every step, and the HAPS at step 0 and every agents.meta_every_steps steps after."""
    steps = steps_per_episode(args)
    meta_every = scenario_value(args, "agents", "meta_every_steps", 5)
    return (steps * uavs * LLM_PER_UAV[method], math.ceil(steps / meta_every) * LLM_META[method])


def llm_cost(args, s_per_decision: float) -> None:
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
           args.scenario, "--demand", demand(args, 5), "--stations", args.train_stations,
           "--llm-base-url", url,
           "--out", out, *(["--llm-model", model] if model else [])]
    start = time.monotonic()
    run(cmd)
    wall = time.monotonic() - start
    row = read_csv(out / "episodes.csv")[0]
    decisions, fallbacks = int(row["llm_decisions"]), int(row["llm_fallbacks"])
    if fallbacks:
        log(f"warning: {fallbacks} of the probe's {decisions} LLM decisions fell back (the "
            "server was late or wrong); the estimate below counts their timeouts")
    s = float(row["llm_p50_ms"]) / 1000  # the median answer, not the episode's wall time
    path.write_text(json.dumps({"s_per_decision": s, "decisions": decisions,
                                "fallbacks": fallbacks, "wall_s": wall}))
    return s


def llm_cells(args, url: str, model: str | None) -> None:
    uavs_grid, stations, episodes = llm_plan(args)
    model_flags = ["--llm-model", model] if model else []
    for uavs in uavs_grid:
        root = llm_work(args) / "checkpoints" / f"u{uavs}"
        ckpt = root / "llm-ddqn"
        train_out = llm_work(args) / "train" / f"u{uavs}"
        if not (train_out / "status.json").is_file():
            cmd = [args.bin, "train", "--policy", "llm-ddqn", "--episodes",
                   args.llm_train_episodes, "--seed", train_seed(0), "--scenario",
                   args.scenario, "--demand", demand(args, uavs), "--stations", args.train_stations,
                   "--llm-base-url", url, "--checkpoint", ckpt, "--out", train_out,
                   *layout_flags(args), *model_flags]
            if ckpt.exists():
                cmd.append("--resume")
            run(cmd)
            (train_out / "status.json").write_text("{}")
        run([args.bin, "eval", "--policies", ",".join(LLM_METHODS), "--uavs", uavs,
             "--stations", ",".join(map(str, stations)), "--episodes", episodes,
             "--seeds", 1, "--seed", eval_seed(0), "--checkpoint-root", root,
             "--llm-base-url", url, "--scenario", args.scenario, "--jobs", 1,
             "--out", llm_work(args) / "eval" / f"u{uavs}", *layout_flags(args),
             *model_flags])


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
    script = (
        'set -euo pipefail; "$1" "$2" --stages llm --llm-base-url "$SKYLANE_LLM_URL" "${@:3}"'
    )
    forwarded = strip_option(args.raw_argv, "--stages")
    env = dict(os.environ, SKYLANE_LLM_PORT=os.environ.get("SKYLANE_LLM_PORT", "8089"))
    run_streamed([ROOT / "scripts/llm-server.sh", "with", "bash", "-c", script, "llm",
                  sys.executable, __file__, "--bundled-llm", *forwarded], env=env)


def strip_option(argv: list[str], name: str) -> list[str]:
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
            continue
        if a == name:
            skip = True
            continue
        if a.startswith(name + "="):
            continue
        out.append(a)
    return out


# --- SB3 cross-check --------------------------------------------------------------


def sb3_stage(args) -> None:
    """SB3's DQN on each seed's DDQN budget at the lowest density (scripts/sb3_crosscheck.py),
    then both sets of curves in one figure (OUT/sb3/curves/learning_total.png)."""
    uavs = sorted(args.uavs)[0]
    seeds = range(min(args.sb3_seeds, args.seeds) if args.sb3_seeds else args.seeds)
    todo = [k for k in seeds if not (sb3_dir(args, k) / "summary.json").is_file()]
    if todo:
        ensure_sb3()
    for k in todo:
        run_streamed([sys.executable, ROOT / "scripts/sb3_crosscheck.py",
                      "--ours", train_dir(args, uavs, k, "ddqn"), "--bin", args.bin,
                      "--out", sb3_dir(args, k), "--uavs", uavs,
                      "--stations", args.train_stations, "--train-seed", train_seed(k),
                      "--scenario", args.scenario])
    draw_sb3_curves(args.bin, args.out / "sb3" / "curves", [sb3_dir(args, k) for k in seeds])


def ensure_sb3() -> None:
    """Installs the pinned PyTorch and SB3 (scripts/requirements-sb3.txt) into .venv; pip
    leaves them be when they are there."""
    if importlib.util.find_spec("stable_baselines3") is None:
        log("installing PyTorch and Stable-Baselines3 into .venv (several GB the first time)")
    run_streamed([sys.executable, "-m", "pip", "install", "-q", "-r",
                  ROOT / "scripts/requirements-sb3.txt"])


def draw_sb3_curves(skylane: Path, curves: Path, seed_dirs: list[Path]) -> None:
    """Both learners' curves of each sb3_crosscheck.py output in seed_dirs (seed k = index
    k), drawn by `skylane plot` as means over the seeds with 95% CIs."""
    for k, d in enumerate(seed_dirs):
        for name, src in (("sb3-dqn", d / "train.csv"), ("ddqn", d / "ddqn" / "train.csv")):
            header = [c for c in read_csv_header(src) if c not in TIMING_COLUMNS]
            write_csv(curves / f"{name}-seed{k}" / "train.csv", read_csv(src), header)
    run([skylane, "plot", curves])


def sb3_dir(args, seed_index: int) -> Path:
    return args.out / "sb3" / f"seed{seed_index}"


# --- report ------------------------------------------------------------------------


def merge_eval(args) -> list[dict]:
    """OUT/eval.csv: every grid's rows, with the training seed and the shield the
    learner trained under (`none` for the methods that do not learn)."""
    rows, columns = [], None
    for trained, shield, _ in eval_cells(args):
        for uavs in args.uavs:
            for seed_index in range(args.seeds):
                path = eval_dir(args, trained, shield, uavs, seed_index) / "eval.csv"
                if not path.is_file():
                    raise Failure(f"no evaluation at {path}; the eval stage writes it "
                                  "(--stages eval,report)")
                for row in read_csv(path):
                    row["train_seed"] = str(seed_index)
                    row["trained_shield"] = trained
                    rows.append(row)
                columns = columns or [*read_csv_header(path), "train_seed", "trained_shield"]
    deterministic = [c for c in columns if c not in TIMING_COLUMNS]
    for row in rows:
        steps = max(int(row["steps"]), 1)
        row["total_reward_per_uav_step"] = f"{float(row['total_reward']) / steps:.6f}"
    write_csv(args.out / "eval.csv", rows, [*deterministic, "total_reward_per_uav_step"])
    return rows


def read_csv_header(path: Path) -> list[str]:
    with path.open(newline="") as f:
        return next(csv.reader(f))


def summarise(args, rows: list[dict]) -> list[dict]:
    """Mean and 95% CI per method, shield and density, over stations, seeds and episodes."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        key = (row["policy"], row["trained_shield"], row["shield"], int(row["uavs_grid"]))
        groups.setdefault(key, []).append(row)
    out = []
    metrics = ["total_reward", "transport_reward", "telecom_reward", "collision_rate",
               "steps", "total_reward_per_uav_step"]
    for (policy, trained, shield, uavs), group in sorted(groups.items()):
        line = {"policy": policy, "trained_shield": trained, "shield": shield, "uavs": uavs,
                "episodes": len(group)}
        for m in metrics:
            mean, half = mean_ci([float(r[m]) for r in group])
            line[m] = f"{mean:.4f}"
            line[f"{m}_ci95"] = f"{half:.4f}"
        out.append(line)
    columns = ["policy", "trained_shield", "shield", "uavs", "episodes"]
    for m in metrics:
        columns += [m, f"{m}_ci95"]
    write_csv(args.out / "summary.csv", out, columns)
    return out


def copy_curves(args) -> None:
    """Training curves per density: OUT/curves/u<M>/<learner>-seed<k>/train.csv (see
    `publish_run`), drawn per density."""
    for uavs in args.uavs:
        for seed_index in range(args.seeds):
            for learner, trained in training_runs(args):
                src = train_dir(args, uavs, seed_index, learner, trained)
                if not (src / "status.json").is_file():
                    raise Failure(f"no finished training run at {src}; the train stage "
                                  "finishes it (--stages train,eval,report)")
                publish_run(args, uavs, seed_index, learner, trained)
        run([args.bin, "plot", args.out / "curves" / f"u{uavs}"])


def published_dir(args, uavs: int, seed_index: int, learner: str, trained: str) -> Path:
    """Where OUT keeps a finished run: OUT/curves/u<M>/<run>-seed<k>/."""
    return args.out / "curves" / f"u{uavs}" / f"{run_name(learner, trained)}-seed{seed_index}"


def publish_run(args, uavs: int, seed_index: int, learner: str, trained: str) -> None:
    """Copies a finished run into OUT as soon as it finishes, so that a --work lost later
    loses none of it (--reuse-out): its curve without the wall times, its status.json, and
    its policy, the checkpoint without the replay buffer (`skylane export-policy`; about
    125 KB where the full checkpoint takes 16 MB at 40 UAVs)."""
    src = train_dir(args, uavs, seed_index, learner, trained)
    dst = published_dir(args, uavs, seed_index, learner, trained)
    dst.mkdir(parents=True, exist_ok=True)
    rows = read_csv(src / "train.csv")
    if trained != "none":  # its own curve in the figure
        for row in rows:
            row["policy"] = src.name
    header = [c for c in read_csv_header(src / "train.csv") if c not in TIMING_COLUMNS]
    write_csv(dst / "train.csv", rows, header)
    shutil.copy(src / "status.json", dst / "status.json")
    if (src / "checkpoint" / "rl-manifest.json").is_file():
        shutil.rmtree(dst / POLICY_DIR, ignore_errors=True)  # its state file stays -000000
        run([args.bin, "export-policy", src / "checkpoint", dst / POLICY_DIR])


# --- reusing OUT (--reuse-out) -----------------------------------------------------


# A published run's policy, under its curve's directory.
POLICY_DIR = "policy"
# Marks an eval cell whose rows came from OUT/eval.csv: the eval stage leaves it alone.
RESTORED = "restored-from-out.json"
# The columns `merge_eval` adds to skylane eval's, which a restored cell leaves out again.
MERGED_COLUMNS = ("train_seed", "trained_shield", "total_reward_per_uav_step")


class Restored(enum.Enum):
    """What `restore_run` took from OUT for one run."""
    CURVE = "curve only"
    POLICY = "with its policy"


def restore_from_out(args) -> None:
    """--reuse-out: fills --work, before any stage, with what OUT already holds and --work
    lacks (finished runs, evaluated cells and, once, OUT's wall times), so the stages
    compute only the rest and the report ends with OUT's files as they were plus the new.
    Not the calibration: it prices the stages on the machine that runs them, and a --work
    lost between sessions may well come back on another."""
    runs = [restore_run(args, u, s, l, t) for u in args.uavs for s in range(args.seeds)
            for l, t in training_runs(args)]
    # Read once, before the report rewrites it.
    out_rows = read_csv(args.out / "eval.csv") if (args.out / "eval.csv").is_file() else []
    cells = [restore_cell(args, out_rows, t, shield, methods, u, s)
             for t, shield, methods in eval_cells(args)
             for u in args.uavs for s in range(args.seeds)]
    with_policy = runs.count(Restored.POLICY)
    restored_runs = with_policy + runs.count(Restored.CURVE)
    if restored_runs or any(cells):
        restore_timings(args, out_rows)
    log(f"--reuse-out: restored {restored_runs} training run(s) ({with_policy} with their "
        f"policy) and {sum(cells)} eval cell(s) from {args.out}")


def restore_run(args, uavs: int, seed_index: int, learner: str,
                trained: str) -> Restored | None:
    """One finished run of OUT into --work, unless --work has it; with its policy when OUT
    kept one (the eval stage can use it). None when there was nothing to restore."""
    src = published_dir(args, uavs, seed_index, learner, trained)
    dst = train_dir(args, uavs, seed_index, learner, trained)
    if (dst / "status.json").is_file() or not (src / "status.json").is_file():
        return None
    status = json.loads((src / "status.json").read_text())
    if status.get("settings") != run_settings(args):
        raise Failure(f"{src} was trained under other settings ({status.get('settings')}); "
                      "rerun with those options, or without --reuse-out")
    if not status["converged"] and status["episodes"] < args.max_episodes:
        raise Failure(f"{src} stopped at {status['episodes']} episodes without converging, "
                      f"short of --max-episodes {args.max_episodes}; going on needs its full "
                      "checkpoint, which OUT does not keep: rerun with --max-episodes "
                      f"{status['episodes']}, or without --reuse-out")
    shutil.rmtree(dst, ignore_errors=True)  # an unfinished start of it; OUT's is finished
    dst.mkdir(parents=True)
    shutil.copy(src / "train.csv", dst / "train.csv")
    shutil.copy(src / "status.json", dst / "status.json")
    (dst / "settings.json").write_text(json.dumps(run_settings(args), sort_keys=True))
    if not (src / POLICY_DIR / "rl-manifest.json").is_file():
        return Restored.CURVE
    shutil.copytree(src / POLICY_DIR, dst / "checkpoint")
    return Restored.POLICY


def restore_cell(args, out_rows: list[dict], trained: str, shield: str, methods: list[str],
                 uavs: int, seed_index: int) -> bool:
    """One eval cell's rows of OUT/eval.csv (`out_rows`) into --work, unless --work has the
    cell or OUT lacks it. OUT must hold the cell whole (every method x station count, each
    with its episodes), or it is refused: `skylane eval` cannot add to rows it did not
    write."""
    dst = eval_dir(args, trained, shield, uavs, seed_index)
    rows = [r for r in out_rows if (r["trained_shield"], r["shield"], r["uavs_grid"],
            r["train_seed"]) == (trained, shield, str(uavs), str(seed_index))]
    if (dst / "eval.csv").is_file() or not rows:
        return False
    expected = {(m, str(n)): episodes_per_seed(args) for m in methods for n in args.stations}
    if Counter((r["policy"], r["stations"]) for r in rows) != expected:
        raise Failure(f"{args.out / 'eval.csv'} holds the cell trained {trained}, shield "
                      f"{shield}, u{uavs} seed {seed_index} with other methods, station "
                      "counts or episodes than these options give; rerun with its options, "
                      "or without --reuse-out")
    columns = [c for c in read_csv_header(args.out / "eval.csv") if c not in MERGED_COLUMNS]
    write_csv(dst / "eval.csv", rows, columns)
    (dst / RESTORED).write_text(json.dumps({"from": str(args.out / "eval.csv")}) + "\n")
    return True


def restore_timings(args, out_rows: list[dict]) -> None:
    """OUT's wall times join --work's once, as laps of OUT's densities (those of its
    eval.csv rows, `out_rows`), so the report's timings.json still counts the time the
    restored results took."""
    path = args.out / "timings.json"
    laps = args.work / "timings.jsonl"
    done = laps.is_file() and any(json.loads(line).get("restored")
                                  for line in laps.read_text().splitlines())
    if not path.is_file() or done:
        return
    densities = sorted({int(r["uavs_grid"]) for r in out_rows})
    laps.parent.mkdir(parents=True, exist_ok=True)
    with laps.open("a") as f:
        for stage, seconds in json.loads(path.read_text()).items():
            if stage != "total":
                f.write(json.dumps({"stage": stage, "wall_s": seconds, "uavs": densities,
                                    "restored": True}) + "\n")


def draw_eval(args, rows: list[dict]) -> None:
    """Fig. 3 as the paper draws it (no shield) and with the shielded variants beside."""
    columns = read_csv_header(args.out / "eval.csv")
    for name, keep in [("fig3", lambda r: r["shield"] == "none"), ("fig3-shield", lambda r: True)]:
        kept = []
        for row in filter(keep, rows):
            row = dict(row)
            if row["trained_shield"] != "none":  # its own series in the figure
                row["policy"] = f"{row['policy']}-trained-{row['trained_shield']}"
            kept.append(row)
        write_csv(args.out / name / "eval.csv", kept, columns)
        run([args.bin, "plot", args.out / name])
        (args.out / name / "eval.csv").unlink()  # a subset of OUT/eval.csv; keep one copy


def report(args) -> None:
    calibration = args.work / "calibration.json"
    if calibration.is_file():  # the measured costs the calibrate stage printed
        args.out.mkdir(parents=True, exist_ok=True)
        shutil.copy(calibration, args.out / "calibration.json")
    rows = merge_eval(args)
    summarise(args, rows)
    copy_curves(args)
    draw_eval(args, rows)
    copy_llm(args)
    readme(args)
    log(f"wrote {args.out}")


def copy_llm(args) -> None:
    """OUT/llm/eval.csv, the LLM cells' rows, and OUT/llm/fallbacks.csv, how many of each
    cell's decisions fell back and why (counted from its decisions.csv under --work)."""
    rows, fallbacks = [], []
    for uavs in llm_plan(args)[0]:
        grid = llm_work(args) / "eval" / f"u{uavs}"
        if not (grid / "eval.csv").is_file():
            continue
        cells = read_csv(grid / "eval.csv")
        rows += cells
        header = read_csv_header(grid / "eval.csv")
        for policy in sorted({r["policy"] for r in cells}):
            fallbacks += fallback_counts(grid, policy, uavs)
    if rows:
        write_csv(args.out / "llm" / "eval.csv", rows, header)
        write_csv(args.out / "llm" / "fallbacks.csv", fallbacks,
                  ["policy", "uavs", "reason", "decisions"])


def fallback_counts(grid: Path, policy: str, uavs: int) -> list[dict]:
    """One LLM cell's fell-back decisions per reason, from its decisions.csv files."""
    counts = Counter(row["reason"]
                     for path in sorted((grid / "cells").glob(f"{policy}-u{uavs}-*/decisions.csv"))
                     for row in read_csv(path) if row["fell_back"] == "true")
    return [{"policy": policy, "uavs": uavs, "reason": reason, "decisions": n}
            for reason, n in sorted(counts.items())]


def readme(args) -> None:
    """OUT/README.md from OUT's summary.csv, eval.csv, curves/, sb3/ and llm/ alone, or,
    with --check, a one-line failure at its first line that differs from them."""
    for name in ("summary.csv", "eval.csv"):
        if not (args.out / name).is_file():
            raise Failure(f"{args.out} has no {name}; the report stage writes it")
    llm_path = args.out / "llm" / "eval.csv"
    import paper_claims

    try:
        text = paper_claims.render(args, read_csv(args.out / "summary.csv"),
                                   read_csv(args.out / "eval.csv"),
                                   read_csv(llm_path) if llm_path.is_file() else [])
    except FileNotFoundError as e:
        raise Failure(f"{args.out} has no {Path(e.filename).relative_to(args.out)}, which "
                      "these options need; give the options that made it (its README's "
                      "'Made by' line)") from None
    path = args.out / "README.md"
    if args.check:
        check_readme(path, text)
        log(f"{path} is what the files beside it say")
    else:
        path.write_text(text)


def excerpt(line: str, at: int, before: int = 20, after: int = 60) -> str:
    """The part of `line` around column `at`, marked with '…' where it is cut."""
    start, end = max(at - before, 0), at + after
    return ("…" if start else "") + line[start:end] + ("…" if end < len(line) else "")


def check_readme(path: Path, text: str) -> None:
    """Fails, naming the first differing line, unless `path` holds exactly `text`."""
    if not path.is_file():
        raise Failure(f"no {path} to check")
    have, want = path.read_text().splitlines(), text.splitlines()
    for number, (line, wanted) in enumerate(zip(have, want), start=1):
        if line != wanted:
            at = next((i for i, (a, b) in enumerate(zip(line, wanted)) if a != b),
                      min(len(line), len(wanted)))
            raise Failure(f"{path}:{number}:{at + 1} has {excerpt(line, at)!r}, its files say "
                          f"{excerpt(wanted, at)!r}; rerun with --stages {README_STAGE} "
                          "(without --check) to rebuild it")
    if len(have) != len(want):
        raise Failure(f"{path} has {len(have)} lines, its files say {len(want)}; rerun with "
                      f"--stages {README_STAGE} (without --check) to rebuild it")


# Node-local temporary directories, as `skylane eval --executor slurm` refuses them.
NODE_LOCAL = (Path("/tmp"), Path("/var/tmp"), Path("/dev/shm"))


def check_shared(work: Path) -> None:
    """Refuses --work under a node-local directory before any stage spends time: the
    Slurm tasks on other nodes would write where this machine never sees them."""
    for local in NODE_LOCAL:
        if work.is_relative_to(local.resolve()):
            raise Failure(f"--work '{work}' is under {local}, which is local to each node; "
                          "the Slurm executor needs a directory on a filesystem every node shares")


def shown_argv(argv: list[str], args) -> list[str]:
    """The command as the README shows it: machine-specific paths left out, and --stages
    and --reuse-out (a run split into stages, or over work dirs, is one run, and its
    README says the same)."""
    shown = argv
    for option in ("--bin", "--work", "--out", "--stages"):
        shown = strip_option(shown, option)
    shown = [a for a in shown if a not in ("--check", "--reuse-out")]
    # Other --out and --work dirs in the checkout are part of the command: without them a
    # rerun would write over results/paper, or resume another run's training.
    defaults = parse_args([])
    for option, path, default in (("--out", args.out, defaults.out),
                                  ("--work", args.work, defaults.work)):
        if path != default.resolve() and path.is_relative_to(ROOT):
            shown = [*shown, option, str(path.relative_to(ROOT))]
    return shown


def main(argv: list[str]) -> int:
    args = parse_args(argv)
    args.raw_argv = list(argv)
    args.work = args.work.resolve()
    args.out = args.out.resolve()
    args.argv = shown_argv(argv, args)
    args.bin = (args.bin or Path(os.environ.get("SKYLANE_BIN", ""))).resolve()
    check_choices(args)
    if args.layout_seed is None:
        args.layout_seed = scenario_value(
            args, "channel", "tbs_layout_seed", scenario_value(args, "episode", "seed", 42))
    unknown = set(args.stages) - {*STAGES, README_STAGE}
    if unknown:
        raise Failure(f"unknown stage(s) {sorted(unknown)}; stages: {','.join(STAGES)}, "
                      f"or {README_STAGE}")
    if args.stages == [README_STAGE]:  # from OUT's files alone: no binary, no --work
        readme(args)
        return 0
    if README_STAGE in args.stages:
        raise Failure(f"--stages {README_STAGE} runs alone (the report stage ends with it)")
    if args.check:
        raise Failure(f"--check goes with --stages {README_STAGE} alone")
    if not args.bin.is_file():
        raise Failure(f"no skylane binary at '{args.bin}' (pass --bin or SKYLANE_BIN)")
    if args.executor == "slurm":
        check_shared(args.work)
    if args.bundled_llm:
        llm_stage(args)
        return 0
    if args.reuse_out:
        restore_from_out(args)
    started = time.monotonic()
    stages = {
        "calibrate": lambda: print_costs(args, calibrate(args)),
        "train": lambda: train_all(args),
        "eval": lambda: eval_all(args),
        "llm": lambda: llm_stage(args),
        "sb3": lambda: sb3_stage(args),
        "report": lambda: report(args),
    }
    for name, stage in stages.items():
        if name in args.stages:
            timed(args, name, stage)
    log(f"done in {hours(time.monotonic() - started)}")
    return 0


class StageClock:
    """A stage's wall time, appended to work/timings.jsonl in parts: each `lap` adds the
    seconds since the last one. The train stage laps after every chunk, so a run killed
    mid-stage (at a session's end, say) loses at most one chunk's time, not the stage's.
    Each lap names the densities of its invocation (see `write_timings`)."""

    def __init__(self, work: Path, stage: str, uavs: list[int]):
        self.path, self.stage, self.uavs = work / "timings.jsonl", stage, sorted(uavs)
        self.last = time.monotonic()
        self.lock = threading.Lock()

    def lap(self) -> None:
        with self.lock:
            now = time.monotonic()
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with self.path.open("a") as f:
                f.write(json.dumps({"stage": self.stage, "wall_s": round(now - self.last, 1),
                                    "uavs": self.uavs}) + "\n")
            self.last = now


def timed(args, name: str, stage) -> None:
    """Runs a stage and adds its wall time to work/timings.jsonl (every invocation,
    resumed ones included, and an interrupted one up to its last lap); the report sums
    them into OUT/timings.json."""
    args.clock = StageClock(args.work, name, args.uavs)
    try:
        stage()
    finally:
        args.clock.lap()
    if name == "report":
        write_timings(args)


def write_timings(args) -> None:
    """OUT/timings.json: wall seconds per stage on this machine, the only file of OUT
    that depends on the machine's speed. Laps of an invocation with a density this report
    leaves out are not counted: a --work shared with a run that grows the grid (--uavs
    5,...,40 going while 5,...,30 are reported) holds time spent on results not in OUT.
    Laps from before they named their densities count."""
    totals: dict[str, float] = {}
    for line in (args.work / "timings.jsonl").read_text().splitlines():
        entry = json.loads(line)
        if not set(entry.get("uavs", args.uavs)) <= set(args.uavs):
            continue
        totals[entry["stage"]] = round(totals.get(entry["stage"], 0.0) + entry["wall_s"], 1)
    totals["total"] = round(sum(totals.values()), 1)
    (args.out / "timings.json").write_text(json.dumps(totals, indent=1, sort_keys=True) + "\n")


def interrupt(signum, frame) -> None:
    """SIGTERM (`kill`, a job manager's stop) ends the driver as Ctrl-C does: it stops its
    running commands, and a rerun resumes. Without this, the default action would end
    Python at once and leave its `skylane train` running."""
    raise KeyboardInterrupt


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    signal.signal(signal.SIGTERM, interrupt)
    try:
        sys.exit(main(sys.argv[1:]))
    except Failure as e:
        print(f"reproduce-paper: {e}", file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt:
        print("reproduce-paper: interrupted; rerun the same command to resume", file=sys.stderr)
        sys.exit(130)
