"""What the 40-UAV learner experiments share (`exploration`, `state_room`,
`envelope_lambda`): their options,
scenario copies, one training run per arm and seed, its summary, and the tables of their
README.md and summary.csv."""

from __future__ import annotations

import argparse
import csv
import shutil
import statistics
import subprocess
from pathlib import Path

from ..checkout import ROOT
from ..ci import mean_ci

# The reproduction's training seeds (layout.train_seed), so these runs are its runs.
SEEDS = (100_000, 200_000, 300_000)


def parser(prog: str, doc: str, name: str) -> argparse.ArgumentParser:
    """The options every such experiment takes; results/NAME and runs/NAME by default."""
    p = argparse.ArgumentParser(prog=prog, description=doc,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", type=Path, required=True, help="the skylane binary")
    p.add_argument("--out", type=Path, default=ROOT / "results" / name)
    p.add_argument("--work", type=Path, default=ROOT / "runs" / name)
    p.add_argument("--uavs", type=int, default=40)
    p.add_argument("--episodes", type=int, default=1500, help="training budget per run")
    p.add_argument("--greedy-every", type=int, default=100)
    p.add_argument("--greedy-episodes", type=int, default=10)
    p.add_argument("--jobs", type=int, default=2)
    return p


def scenario_copy(target: Path, edit) -> Path:
    """A copy of the bundled scenario at `target` (made once), its scenario.toml text
    passed through `edit`."""
    if not target.is_dir():
        shutil.copytree(ROOT / "sumo-scenarios/aerial-highway", target)
        toml = target / "scenario.toml"
        toml.write_text(edit(toml.read_text()))
    return target


def train(args, arm: str, seed: int, scenario: Path, policy: str = "ddqn") -> Path:
    """One arm's run of `policy` on one seed on `scenario`; skipped when its curve is
    complete."""
    out = args.work / f"{arm}-seed{seed}"
    done = out / "train.csv"
    if done.is_file() and sum(1 for _ in open(done)) == args.episodes + 1:
        return out
    shutil.rmtree(out, ignore_errors=True)
    command = [args.bin, "train", "--policy", policy, "--scenario", scenario,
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


def comparison_lines(arms: list[tuple[str, str]], first_column: str, table: dict,
                     measures: tuple) -> list[str]:
    """The README tables: per measure each arm's mean ± 95% CI over seeds (`arms` as
    (name, column header)), then every arm and seed's row."""
    lines = ["| measure | " + " | ".join(header for _, header in arms) + " |",
             "|---|" + "---|" * len(arms)]
    for key, label in measures:
        cells = [f"{m:.3f} ± {h:.3f}" for m, h in
                 (mean_ci([row[key] for row in table[name]]) for name, _ in arms)]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "Per seed (`summary.csv`):", "", f"| {first_column} | seed | " +
              " | ".join(label for _, label in measures) + " |",
              "|---|---|" + "---|" * len(measures)]
    for name, _ in arms:
        for seed, row in zip(SEEDS, table[name]):
            lines.append(f"| {name} | {seed} | " +
                         " | ".join(f"{row[key]:.3f}" for key, _ in measures) + " |")
    return lines


def write_summary(path: Path, first_column: str, names: list[str], table: dict,
                  measures: tuple) -> None:
    """summary.csv: one row per arm and seed."""
    with open(path, "w", newline="") as file:
        writer = csv.writer(file, lineterminator="\n")
        writer.writerow([first_column, "seed", *(key for key, _ in measures)])
        for name in names:
            for seed, row in zip(SEEDS, table[name]):
                writer.writerow([name, seed, *(f"{row[key]:.6f}" for key, _ in measures)])
