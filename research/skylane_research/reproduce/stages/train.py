"""The train stage: each learner at each density and seed with `skylane train --resume`,
in chunks of --check-every episodes, until the convergence test passes or --max-episodes
is reached."""

import json
import shutil
import threading
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from ..console import log
from ..csvfiles import read_csv
from ..layout import train_dir, train_seed, training_runs
from ..options import layout_flags
from ..process import CHILDREN, run
from ..publish import publish_run
from ..scenario import demand_flags
from ..settings import check_settings, greedy_every, run_settings
from ..statistics import converged


def checkpointed_episodes(checkpoint: Path) -> int:
    """How many episodes a run's checkpoint holds (0 before its first)."""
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
    if not train_chunks(args, out, uavs, seed_index, learner, trained):
        return None
    return finish_run(args, out, uavs, seed_index, learner, trained)


def train_chunks(args, out: Path, uavs: int, seed_index: int, learner: str,
                 trained: str) -> bool:
    """Trains the run in `out` a chunk at a time until it converges or reaches the
    horizon; False when the stage began to stop first."""
    while True:
        if args.stopping.is_set():
            return False  # the stage is ending; the checkpoint resumes this run next time
        # The checkpoint, not train.csv, says how far the run got: rows written after the
        # last checkpoint are replayed (and the file truncated) by `train --resume`.
        done = checkpointed_episodes(out / "checkpoint")
        rows, greedy = curves_to(out, done)
        if done >= args.max_episodes or (done % args.check_every == 0
                                         and converged(rows, greedy, args)):
            return True
        cmd = chunk_command(args, out, done, uavs, seed_index, learner, trained)
        if not done:
            start_run(args, out)
        run(cmd, stopping=args.stopping)
        args.clock.lap()


def curves_to(out: Path, done: int) -> tuple[list[dict], list[dict]]:
    """train.csv's and greedy.csv's rows up to `done` checkpointed episodes."""
    if not done:
        return [], []
    greedy_path = out / "greedy.csv"
    greedy = read_csv(greedy_path) if greedy_path.is_file() else []
    return (read_csv(out / "train.csv")[:done],
            [r for r in greedy if int(r["after_episodes"]) <= done])


def chunk_command(args, out: Path, done: int, uavs: int, seed_index: int, learner: str,
                  trained: str) -> list:
    """`skylane train` from `done` checkpointed episodes to the next check point, through
    srun under the Slurm executor."""
    target = min(args.max_episodes, (done // args.check_every + 1) * args.check_every)
    cmd = [args.bin, "train", "--policy", learner, "--episodes", target,
           "--seed", train_seed(seed_index), "--scenario", args.scenario,
           *demand_flags(args, uavs),
           "--stations", args.train_stations, "--checkpoint-every", args.check_every,
           "--greedy-every", greedy_every(args), "--greedy-episodes", args.greedy_episodes,
           # OUT/best: the learner of the best greedy evaluation, for the eval stage to
           # choose over the last checkpoint (a dip of the greedy curve at 40 UAVs).
           "--keep-best",
           "--checkpoint", out / "checkpoint", "--out", out, *layout_flags(args)]
    if trained != "none":
        cmd += ["--shield", trained]
    if done:
        cmd.append("--resume")
    if args.executor == "slurm":
        cmd = ["srun", "--ntasks=1", "--cpus-per-task=1", f"--job-name=train-{learner}"] + cmd
    return cmd


def start_run(args, out: Path) -> None:
    """An empty run directory holding the settings the run starts under."""
    shutil.rmtree(out, ignore_errors=True)  # killed before its first checkpoint
    out.mkdir(parents=True)
    (out / "settings.json").write_text(json.dumps(run_settings(args), sort_keys=True))


def finish_run(args, out: Path, uavs: int, seed_index: int, learner: str,
               trained: str) -> dict:
    """Marks a run done with its status.json and copies it into OUT."""
    rows, greedy = curves_to(out, checkpointed_episodes(out / "checkpoint"))
    result = {"episodes": len(rows), "converged": converged(rows, greedy, args),
              "settings": run_settings(args)}
    (out / "status.json").write_text(json.dumps(result, indent=1, sort_keys=True))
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


def ordered_units(args) -> list[tuple[int, int, str, str]]:
    """Every (density, seed, learner, shield trained under) run, the dearest first (by the
    calibration), so the pool does not end on one long run while its other workers sit
    idle; each run's result is the same in any order."""
    units = [(u, s, l, t) for u in args.uavs for s in range(args.seeds)
             for l, t in training_runs(args)]
    path = args.work / "calibration.json"
    per_step = json.loads(path.read_text())["train_s_per_step"] if path.is_file() else {}
    units.sort(key=lambda unit: per_step.get(unit[2], {}).get(str(unit[0]), 0.0), reverse=True)
    return units


def train_all(args) -> None:
    """Every training run, --jobs at a time; the first failure (or a Ctrl-C) ends them all."""
    args.stopping = threading.Event()
    units = ordered_units(args)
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
