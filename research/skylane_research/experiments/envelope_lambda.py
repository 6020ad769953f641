"""Envelope's homotopy weight λ at 40 UAVs (results/envelope-lambda/): is the learned-then-
unlearned curve of the 40-UAV Envelope runs our schedule's doing?

The loss is (1 − λ)·L_A + λ·L_B (Yang et al., 2019): L_A the squared error of the vector
Q-value, L_B the absolute error of its ω-scalarisation. Our default annealed λ from 0 to 1
over the first 30 000 gradient updates (`[agents.envelope] lambda_anneal_updates`), and
the 40-UAV runs peaked and then fell at about that many updates whatever their ε. The arms
train Envelope on the same seeds, budget and settings, and differ only in λ's schedule:

- `anneal-1`: 0 → 1 over 30 000 updates, then L_B alone (Yang et al.; our default until
  this experiment);
- `fixed-0`: λ = 0 throughout, L_A alone;
- `anneal-0.5`: 0 → 0.5 over 30 000 updates, then half of each (the default since).

    python -m skylane_research.experiments.envelope_lambda --bin target/release/skylane
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from .arms import (SEEDS, comparison_lines, parser, read_csv, run_summary, scenario_copy,
                   train, write_summary)

# (arm, λ at the start, λ after the anneal)
ARMS = (("anneal-1", 0.0, 1.0), ("fixed-0", 0.0, 0.0), ("anneal-0.5", 0.0, 0.5))
ARM_LABELS = {"anneal-1": "λ 0 → 1 (Yang et al.; our default until 24 Dec 2026)",
              "fixed-0": "λ = 0 (L_A alone)",
              "anneal-0.5": "λ 0 → 0.5 (the default since)"}


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The experiment's options."""
    p = parser("python -m skylane_research.experiments.envelope_lambda", __doc__,
               "envelope-lambda")
    p.add_argument("--arms", type=lambda text: text.split(","),
                   default=[arm for arm, _, _ in ARMS],
                   help=f"comma-separated, of {', '.join(a for a, _, _ in ARMS)} (default all)")
    # The default λ reaches 1 after 30 000 updates, about episode 600 at 40 UAVs.
    p.set_defaults(episodes=1200)
    args = p.parse_args(argv)
    unknown = set(args.arms) - {arm for arm, _, _ in ARMS}
    if unknown:
        p.error(f"unknown arm(s) {', '.join(sorted(unknown))}")
    args.arms = [arm for arm in ARMS if arm[0] in args.arms]
    return args


def scenario(args, arm: str, start: float, end: float) -> Path:
    """A copy of the bundled scenario whose Envelope anneals λ from `start` to `end`."""
    section = f"\n[agents.envelope]\nlambda_start = {start}\nlambda_end = {end}\n"
    return scenario_copy(args.work / f"scenario-{arm}", lambda text: text + section)


def greedy_curve(out: Path) -> dict[int, float]:
    """Mean greedy total reward at each check point of a run."""
    rows = read_csv(out / "greedy.csv")
    marks = sorted({int(r["after_episodes"]) for r in rows})
    return {m: statistics.fmean(float(r["total_reward"]) for r in rows
                                if int(r["after_episodes"]) == m) for m in marks}


def curve_summary(out: Path) -> dict:
    """Where the greedy curve peaked, and how it ended against its peak."""
    curve = greedy_curve(out)
    peak_at = max(curve, key=curve.get)
    tail = list(curve.values())[-5:]
    return {"greedy_peak_episode": float(peak_at),
            "greedy_last5": statistics.fmean(tail),
            "greedy_last5_over_best": statistics.fmean(tail) / curve[peak_at]}


MEASURES = (("crash_fraction", "training episodes ending in a collision"),
            ("training_steps", "steps per training episode"),
            ("greedy_best", "best greedy total reward on the way"),
            ("greedy_peak_episode", "... reached after episode"),
            ("greedy_last5", "greedy total reward, last 5 evaluations"),
            ("greedy_last5_over_best", "... over the best"),
            ("greedy_final", "greedy total reward at the end"),
            ("greedy_final_collisions", "greedy episodes with a collision at the end"))


def curve_lines(args, curves: dict) -> list[str]:
    """The greedy curve of each arm, mean over the seeds: every check point up to 20 of
    them, else every 5th."""
    marks = sorted(next(iter(curves.values()))[0])
    every = 1 if len(marks) <= 20 else 5
    shown = marks[every - 1::every]
    lines = ["", "Greedy total reward during training, mean over the seeds (every "
             f"{every * args.greedy_every} episodes):", "",
             "| after episodes | " + " | ".join(ARM_LABELS[a] for a in curves) + " |",
             "|---|" + "---|" * len(curves)]
    for mark in shown:
        cells = [f"{statistics.fmean(c[mark] for c in curves[a]):.2f}" for a in curves]
        lines.append(f"| {mark} | " + " | ".join(cells) + " |")
    return lines


def readme(args, table: dict, curves: dict) -> str:
    """README.md: what was run, the table over seeds, per-seed rows and the curves."""
    lines = [
        f"# Envelope's homotopy weight λ at {args.uavs} UAVs",
        "",
        "Made by `scripts/compare-envelope-lambda.sh` "
        "(`python -m skylane_research.experiments.envelope_lambda`): Envelope trained for "
        f"{args.episodes} episodes on each of the seeds {', '.join(map(str, SEEDS))} at "
        f"{args.uavs} UAVs on 10 stations (layout seed 42), with the loss (1 − λ)·L_A + λ·L_B "
        "and λ annealed linearly over the first 30 000 gradient updates from `lambda_start` "
        "to `lambda_end` (`[agents.envelope]`): "
        + "; ".join(f"`{a}` {ARM_LABELS[a]}" for a, _, _ in args.arms)
        + f". Greedy evaluations every {args.greedy_every} episodes on "
        f"{args.greedy_episodes} held-out seeds (`--greedy-every`, at the evaluation "
        "preference (0.5, 0.5)). Everything else is the same: budget, seeds, ε schedule, "
        "swarm exploration, network, traffic.",
        "",
    ]
    arms = [(a, f"{ARM_LABELS[a]} (mean ± 95% CI)") for a, _, _ in args.arms]
    lines += comparison_lines(arms, "arm", table, MEASURES)
    lines += curve_lines(args, curves)
    lines += ["", "What this shows, and what it changed, written by hand: [NOTES.md](NOTES.md)."]
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    """Trains every arm and seed (resumable per run), then writes README.md and summary.csv."""
    args = parse_args(argv)
    args.work.mkdir(parents=True, exist_ok=True)
    scenarios = {arm: scenario(args, arm, start, end) for arm, start, end in args.arms}
    units = [(arm, seed) for seed in SEEDS for arm, _, _ in args.arms]
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        outs = list(pool.map(
            lambda unit: train(args, *unit, scenarios[unit[0]], policy="envelope"), units))
    table = {arm: [] for arm, _, _ in args.arms}
    curves = {arm: [] for arm, _, _ in args.arms}
    for (arm, _), out in zip(units, outs):
        table[arm].append(run_summary(out) | curve_summary(out))
        curves[arm].append(greedy_curve(out))
    args.out.mkdir(parents=True, exist_ok=True)
    write_summary(args.out / "summary.csv", "arm", [a for a, _, _ in args.arms], table,
                  MEASURES)
    (args.out / "README.md").write_text(readme(args, table, curves))
    for (arm, seed), out in zip(units, outs):  # the curves' own rows
        shutil.copy(out / "greedy.csv", args.out / f"greedy-{arm}-seed{seed}.csv")
    print(f"wrote {args.out}/README.md and summary.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
