"""The numbers the driver computes from skylane's CSV files: the convergence test on a
learning curve, OUT/eval.csv merged from the grids, and OUT/summary.csv's means and 95%
CIs (by `skylane summary`)."""

import statistics
from collections.abc import Iterator
from pathlib import Path

from .console import Failure
from .csvfiles import TIMING_COLUMNS, read_csv, read_csv_header, write_csv
from .layout import eval_cells, eval_dir
from .process import run

# The columns `merge_eval` adds to skylane eval's, which a restored cell leaves out again.
MERGED_COLUMNS = ("train_seed", "trained_shield", "total_reward_per_uav_step")
# summary.csv's measures, each with its mean and CI half-width.
SUMMARY_METRICS = ("total_reward", "transport_reward", "telecom_reward", "collision_rate",
                   "collision_episode", "steps", "uav_steps", "total_reward_per_uav_step")
# The summaries' files and their grouping (column=header renames eval.csv's density).
SUMMARY, SUMMARY_STATIONS = "summary.csv", "summary-stations.csv"
SUMMARY_BY = ["policy", "trained_shield", "shield", "uavs_grid=uavs"]


def converged(rows: list[dict], greedy: list[dict], args) -> bool:
    """The stated convergence test (--help) on a learning curve `rows` (train.csv) and its
    greedy evaluations `greedy` (greedy.csv), both cut to the episodes trained: the mean
    greedy return of the last --check-every episodes' evaluations against the window
    before, once exploration stopped decaying. Greedy returns, as exploration crashes
    would otherwise decide it in dense traffic."""
    w = args.check_every
    done = len(rows)
    if done < max(args.min_episodes, 2 * w):
        return False
    if rows[-1]["epsilon"] != rows[-w]["epsilon"]:
        return False  # exploration still decaying
    def window(low: int, high: int) -> list[float]:
        return [float(r["total_reward"]) for r in greedy
                if low < int(r["after_episodes"]) <= high]
    last, before = window(done - w, done), window(done - 2 * w, done - w)
    if not (last and before):
        return False
    last, before = statistics.fmean(last), statistics.fmean(before)
    return abs(last - before) <= args.tolerance * abs(before)


def merge_eval(args) -> list[dict]:
    """OUT/eval.csv: every grid's rows, with the training seed and the shield the
    learner trained under (`none` for the methods that do not learn)."""
    rows, columns = [], None
    for path, trained, seed_index in evaluated_cells(args):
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


def evaluated_cells(args) -> Iterator[tuple[Path, str, int]]:
    """(eval.csv, shield trained under, training seed) of every cell, in OUT/eval.csv's
    order; a failure at the first cell not evaluated."""
    for trained, shield, _ in eval_cells(args):
        for uavs in args.uavs:
            for seed_index in range(args.seeds):
                path = eval_dir(args, trained, shield, uavs, seed_index) / "eval.csv"
                if not path.is_file():
                    raise Failure(f"no evaluation at {path}; the eval stage writes it "
                                  "(--stages eval,report)")
                yield path, trained, seed_index


def summarise(args) -> None:
    """OUT/summary.csv (per method, shield and density, over stations, seeds and episodes)
    and OUT/summary-stations.csv (per station count too) from OUT/eval.csv, by `skylane
    summary`: one implementation of the means and 95% CIs for the grid and the report."""
    for name, by in ((SUMMARY, SUMMARY_BY), (SUMMARY_STATIONS, [*SUMMARY_BY, "stations"])):
        run([args.bin, "summary", args.out / "eval.csv", "--by", ",".join(by),
             "--metrics", ",".join(SUMMARY_METRICS), "--out", args.out / name])
