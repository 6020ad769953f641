"""What the README reads from OUT: summary-stations.csv's rows at one station count, the
published training runs (train.csv, greedy.csv, status.json), and how it prints them."""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

from ..ci import mean_ci
from .csvfiles import read_csv

# Fig. 3 is "averaged over the final 200 episodes" per density.
FINAL_EPISODES = 200
# The paper's dual LLM agent's collision line (Fig. 3c), which the shield table uses too.
PAPER_COLLISION_LINE = 0.08
# The methods whose rows the claims judge: unshielded, trained (if at all) without it.
UNSHIELDED = ("none", "none")


def fmt(mean: float, half: float | None = None, digits: int = 2) -> str:
    """A mean, and its CI half-width when given, as the tables print them."""
    if half is None:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {half:.{digits}f}"


def at_stations(by_stations: list[dict], stations: int) -> list[dict]:
    """summary-stations.csv's rows at one station count."""
    return [r for r in by_stations if int(r["stations"]) == stations]


def cell(summary: list[dict], policy: str, shield: str, uavs: int, trained: str) -> dict | None:
    """A summary's row of one method, shield, density and training shield, if any."""
    for row in summary:
        if (row["policy"], row["shield"], int(row["uavs"]), row["trained_shield"]) == (
                policy, shield, uavs, trained):
            return row
    return None


def metric(summary, policy, shield, uavs, name, trained="none") -> tuple[float, float]:
    """A summary's `<name>_mean` and `<name>_ci95` (NaN where the grid has no such cell);
    `trained` is the shield the learner trained under."""
    row = cell(summary, policy, shield, uavs, trained)
    if row is None:
        return math.nan, math.nan
    return float(row[f"{name}_mean"]), float(row[f"{name}_ci95"])


def unshielded(summary, policy, uavs, name) -> tuple[float, float]:
    """`metric` of a method without the shield, trained (if at all) without it."""
    return metric(summary, policy, UNSHIELDED[1], uavs, name, UNSHIELDED[0])


def run_dir(args, run: str, uavs: int, seed_index: int) -> Path:
    """A published run's directory, OUT/curves/u<M>/<run>-seed<k>/."""
    return args.out / "curves" / f"u{uavs}" / f"{run}-seed{seed_index}"


def curves(args, run: str, uavs: int) -> list[tuple[dict, list[dict]]]:
    """(status.json, train.csv rows) of each seed's published run."""
    out = []
    for seed_index in range(args.seeds):
        d = run_dir(args, run, uavs, seed_index)
        out.append((json.loads((d / "status.json").read_text()), read_csv(d / "train.csv")))
    return out


def greedy_curves(args, run: str, uavs: int) -> list[tuple[int, list[dict]]]:
    """(episodes trained, greedy.csv rows) of each seed's published run."""
    return [(len(rows), read_csv(run_dir(args, run, uavs, k) / "greedy.csv"))
            for k, (_, rows) in enumerate(curves(args, run, uavs))]


def last_window(args, rows: list[dict], column: str) -> float:
    """A training curve's mean over its last --check-every episodes."""
    return statistics.fmean(float(r[column]) for r in rows[-args.check_every:])


def greedy_window(args, done: int, greedy: list[dict]) -> float:
    """The mean greedy return of the evaluations within a run's last --check-every
    episodes, as the convergence test reads it; NaN when there is none."""
    values = [float(r["total_reward"]) for r in greedy
              if done - args.check_every < int(r["after_episodes"]) <= done]
    return statistics.fmean(values) if values else math.nan


def plateau(args, run: str, uavs: int) -> tuple[float, float]:
    """The ε-greedy training plateau: last --check-every episodes, mean and CI over seeds."""
    return mean_ci([last_window(args, rows, "total_reward") for _, rows in curves(args, run, uavs)])


def greedy_plateau(args, run: str, uavs: int) -> tuple[float, float]:
    """The greedy plateau (`greedy_window`), mean and CI over seeds."""
    return mean_ci([greedy_window(args, done, g) for done, g in greedy_curves(args, run, uavs)])


def series(summary, policy: str, name: str, grid: list[int]) -> str:
    """One measure of one method without the shield at each density, `density: mean ± CI`."""
    digits = 3 if name.startswith("collision") else 1 if "steps" in name else 2
    return ", ".join(f"{u}: {fmt(*unshielded(summary, policy, u, name), digits=digits)}"
                     for u in grid)
