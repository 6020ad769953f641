"""--reuse-out: a --work lost between sessions refilled from what OUT already holds."""

import enum
import json
import shutil
from collections import Counter
from pathlib import Path

from .console import Failure, log
from .csvfiles import read_csv, read_csv_header, write_csv
from .layout import (POLICY_DIR, RESTORED, episodes_per_seed, eval_cells, eval_dir,
                     published_dir, train_dir, training_runs)
from .settings import run_settings
from .statistics import MERGED_COLUMNS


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
    check_reusable(args, src, json.loads((src / "status.json").read_text()))
    shutil.rmtree(dst, ignore_errors=True)  # an unfinished start of it; OUT's is finished
    dst.mkdir(parents=True)
    shutil.copy(src / "train.csv", dst / "train.csv")
    if (src / "greedy.csv").is_file():
        shutil.copy(src / "greedy.csv", dst / "greedy.csv")
    shutil.copy(src / "status.json", dst / "status.json")
    (dst / "settings.json").write_text(json.dumps(run_settings(args), sort_keys=True))
    if not (src / POLICY_DIR / "rl-manifest.json").is_file():
        return Restored.CURVE
    shutil.copytree(src / POLICY_DIR, dst / "checkpoint")
    return Restored.POLICY


def check_reusable(args, src: Path, status: dict) -> None:
    """Refuses OUT's run at `src` (its status.json, `status`) when these options would
    not have stopped it where it stopped: other settings, or a larger horizon that an
    unconverged run would go on to."""
    if status.get("settings") != run_settings(args):
        raise Failure(f"{src} was trained under other settings ({status.get('settings')}); "
                      "rerun with those options, or without --reuse-out")
    if not status["converged"] and status["episodes"] < args.max_episodes:
        raise Failure(f"{src} stopped at {status['episodes']} episodes without converging, "
                      f"short of --max-episodes {args.max_episodes}; going on needs its full "
                      "checkpoint, which OUT does not keep: rerun with --max-episodes "
                      f"{status['episodes']}, or without --reuse-out")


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
