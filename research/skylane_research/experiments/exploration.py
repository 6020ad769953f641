"""Swarm exploration against ε per UAV at 40 UAVs (results/exploration/): DDQN trained on
the same seeds, budget and settings under each scheme, then the fraction of training
episodes that end in a collision and the greedy reward each reaches.

    python -m skylane_research.experiments.exploration --bin target/release/skylane

Each arm is `skylane train --policy ddqn --uavs 40 --greedy-every E` on a copy of the
bundled scenario whose `[agents.ddqn] exploration` names the scheme; nothing else differs.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from .arms import (SEEDS, comparison_lines, parser, run_summary, scenario_copy, train,
                   write_summary)

SCHEMES = ("swarm", "per_uav")


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The experiment's options."""
    return parser("python -m skylane_research.experiments.exploration", __doc__,
                  "exploration").parse_args(argv)


def scenario_for(args, scheme: str) -> Path:
    """A copy of the bundled scenario whose DDQN explores by `scheme`."""
    return scenario_copy(args.work / f"scenario-{scheme}",
                         lambda text: text + f'\n[agents.ddqn]\nexploration = "{scheme}"\n')


MEASURES = (("crash_fraction", "training episodes ending in a collision"),
            ("late_crash_fraction", "... of the last 500"),
            ("training_steps", "steps per training episode"),
            ("greedy_final", "greedy total reward at the end"),
            ("greedy_best", "best greedy total reward on the way"),
            ("greedy_final_collisions", "greedy episodes with a collision at the end"))


def readme(args, table: dict) -> str:
    """README.md: the command, the table over seeds, and per-seed rows."""
    lines = [
        f"# Exploration at {args.uavs} UAVs: swarm ε against ε per UAV",
        "",
        f"Made by `scripts/compare-exploration.sh` (`python -m skylane_research.experiments.exploration`): "
        f"DDQN trained for {args.episodes} episodes on each of the seeds {', '.join(map(str, SEEDS))} "
        f"at {args.uavs} UAVs on 10 stations (layout seed 42), once with `[agents.ddqn] exploration = "
        "\"swarm\"` (the default: each of N UAVs explores with 1 − (1 − ε)^(1/N), so a step holds a "
        "random action with probability ε) and once with `\"per_uav\"` (ε per UAV, the scheme the "
        f"results on the old traffic trained with). Greedy evaluations every {args.greedy_every} "
        f"episodes on {args.greedy_episodes} held-out seeds (`--greedy-every`). Everything else is "
        "the same: budget, seeds, ε schedule, network, traffic.",
        "",
    ]
    arms = [(s, f"{s} (mean ± 95% CI over seeds)") for s in SCHEMES]
    lines += comparison_lines(arms, "scheme", table, MEASURES)
    lines += ["", "Findings from further runs, written by hand: [NOTES.md](NOTES.md)."]
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    """Trains every arm and seed (resumable per run), then writes README.md and summary.csv."""
    args = parse_args(argv)
    args.work.mkdir(parents=True, exist_ok=True)
    for scheme in SCHEMES:
        scenario_for(args, scheme)
    units = [(scheme, seed) for seed in SEEDS for scheme in SCHEMES]
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        outs = list(pool.map(lambda unit: train(args, *unit, scenario_for(args, unit[0])), units))
    table = {scheme: [] for scheme in SCHEMES}
    for (scheme, _), out in zip(units, outs):
        table[scheme].append(run_summary(out))
    args.out.mkdir(parents=True, exist_ok=True)
    write_summary(args.out / "summary.csv", "scheme", list(SCHEMES), table, MEASURES)
    (args.out / "README.md").write_text(readme(args, table))
    for scheme in SCHEMES:
        shutil.copy(args.work / f"{scheme}-seed{SEEDS[0]}" / "greedy.csv",
                    args.out / f"greedy-{scheme}-seed{SEEDS[0]}.csv")
    print(f"wrote {args.out}/README.md and summary.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
