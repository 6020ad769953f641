"""Swarm exploration against ε per UAV at 40 UAVs (results/exploration/): DDQN trained on
the same seeds, budget and settings under each scheme, then the fraction of training
episodes that end in a collision and the greedy reward each reaches.

    python -m skylane_research.experiments.exploration --bin target/release/skylane

Each arm is `skylane train --policy ddqn --uavs 40 --greedy-every E` on a copy of the
bundled scenario whose `[agents.ddqn] exploration` names the scheme; nothing else differs.
"""

from __future__ import annotations

import argparse
import csv
import shutil
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from ..checkout import ROOT
from ..ci import mean_ci

SCHEMES = ("swarm", "per_uav")
# The reproduction's training seeds (layout.train_seed), so these runs are its runs.
SEEDS = (100_000, 200_000, 300_000)


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The experiment's options."""
    parser = argparse.ArgumentParser(prog="python -m skylane_research.experiments.exploration",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", type=Path, required=True, help="the skylane binary")
    parser.add_argument("--out", type=Path, default=ROOT / "results/exploration")
    parser.add_argument("--work", type=Path, default=ROOT / "runs/exploration")
    parser.add_argument("--uavs", type=int, default=40)
    parser.add_argument("--episodes", type=int, default=1500, help="training budget per run")
    parser.add_argument("--greedy-every", type=int, default=100)
    parser.add_argument("--greedy-episodes", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=2)
    return parser.parse_args(argv)


def scenario_copy(target: Path, edit) -> Path:
    """A copy of the bundled scenario at `target` (made once), its scenario.toml text
    passed through `edit`."""
    if not target.is_dir():
        shutil.copytree(ROOT / "sumo-scenarios/aerial-highway", target)
        toml = target / "scenario.toml"
        toml.write_text(edit(toml.read_text()))
    return target


def scenario_for(args, scheme: str) -> Path:
    """A copy of the bundled scenario whose DDQN explores by `scheme`."""
    return scenario_copy(args.work / f"scenario-{scheme}",
                         lambda text: text + f'\n[agents.ddqn]\nexploration = "{scheme}"\n')


def train(args, scheme: str, seed: int, scenario: Path | None = None) -> Path:
    """One arm's run on one seed (on `scenario`, by default the scheme's); skipped when
    its curve is complete."""
    out = args.work / f"{scheme}-seed{seed}"
    done = out / "train.csv"
    if done.is_file() and sum(1 for _ in open(done)) == args.episodes + 1:
        return out
    shutil.rmtree(out, ignore_errors=True)
    scenario = scenario or scenario_for(args, scheme)
    command = [args.bin, "train", "--policy", "ddqn", "--scenario", scenario,
               "--uavs", args.uavs, "--episodes", args.episodes, "--seed", seed,
               "--stations", 10, "--layout-seed", 42, "--checkpoint-every", args.episodes,
               "--greedy-every", args.greedy_every, "--greedy-episodes", args.greedy_episodes,
               "--out", out]
    subprocess.run([str(part) for part in command], check=True, stdout=subprocess.DEVNULL)
    return out


def read_csv(path: Path) -> list[dict]:
    """A CSV file as dicts."""
    with open(path, newline="") as file:
        return list(csv.DictReader(file))


def run_summary(out: Path) -> dict:
    """One run's crash fraction over its training episodes and its last greedy mean."""
    rows = read_csv(out / "train.csv")
    greedy = read_csv(out / "greedy.csv")
    last = max(int(r["after_episodes"]) for r in greedy)
    final = [float(r["total_reward"]) for r in greedy if int(r["after_episodes"]) == last]
    best = max(statistics.fmean(float(r["total_reward"]) for r in greedy
                                if int(r["after_episodes"]) == a)
               for a in {int(r["after_episodes"]) for r in greedy})
    return {
        "crash_fraction": sum(r["collision_episode"] == "true" for r in rows) / len(rows),
        "late_crash_fraction": sum(r["collision_episode"] == "true" for r in rows[-500:])
        / len(rows[-500:]),
        "training_steps": statistics.fmean(int(r["steps"]) for r in rows),
        "greedy_final": statistics.fmean(final),
        "greedy_best": best,
        "greedy_final_collisions": sum(r["collision_episode"] == "true" for r in greedy
                                       if int(r["after_episodes"]) == last) / len(final),
    }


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
        "| measure | " + " | ".join(f"{s} (mean ± 95% CI over seeds)" for s in SCHEMES) + " |",
        "|---|" + "---|" * len(SCHEMES),
    ]
    for key, label in MEASURES:
        cells = []
        for scheme in SCHEMES:
            mean, half = mean_ci([row[key] for row in table[scheme]])
            cells.append(f"{mean:.3f} ± {half:.3f}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "Per seed (`summary.csv`):", "", "| scheme | seed | " +
              " | ".join(label for _, label in MEASURES) + " |",
              "|---|---|" + "---|" * len(MEASURES)]
    for scheme in SCHEMES:
        for seed, row in zip(SEEDS, table[scheme]):
            lines.append(f"| {scheme} | {seed} | " +
                         " | ".join(f"{row[key]:.3f}" for key, _ in MEASURES) + " |")
    lines += ["", "Findings from further runs, written by hand: [NOTES.md](NOTES.md)."]
    return "\n".join(lines) + "\n"


def write_summary(path: Path, table: dict) -> None:
    """summary.csv: one row per scheme and seed."""
    with open(path, "w", newline="") as file:
        writer = csv.writer(file, lineterminator="\n")
        writer.writerow(["scheme", "seed", *(key for key, _ in MEASURES)])
        for scheme in SCHEMES:
            for seed, row in zip(SEEDS, table[scheme]):
                writer.writerow([scheme, seed, *(f"{row[key]:.6f}" for key, _ in MEASURES)])


def main(argv: list[str]) -> int:
    """Trains every arm and seed (resumable per run), then writes README.md and summary.csv."""
    args = parse_args(argv)
    args.work.mkdir(parents=True, exist_ok=True)
    for scheme in SCHEMES:
        scenario_for(args, scheme)
    units = [(scheme, seed) for seed in SEEDS for scheme in SCHEMES]
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        outs = list(pool.map(lambda unit: train(args, *unit), units))
    table = {scheme: [] for scheme in SCHEMES}
    for (scheme, _), out in zip(units, outs):
        table[scheme].append(run_summary(out))
    args.out.mkdir(parents=True, exist_ok=True)
    write_summary(args.out / "summary.csv", table)
    (args.out / "README.md").write_text(readme(args, table))
    for scheme in SCHEMES:
        shutil.copy(args.work / f"{scheme}-seed{SEEDS[0]}" / "greedy.csv",
                    args.out / f"greedy-{scheme}-seed{SEEDS[0]}.csv")
    print(f"wrote {args.out}/README.md and summary.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
