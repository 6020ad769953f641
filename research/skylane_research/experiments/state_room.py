"""The room features of the `rl` state at 40 UAVs (results/state-room/): DDQN trained on
the paper's state rows alone (`encoder = "rl-rows"`, the state layout 2 vector) against the
rows plus the room features (`encoder = "rl"`, the default), same seeds, budget and
settings; and the `rl` learner once more with training episodes that run on past
collisions (`end_on_collision = "never"`: a collided UAV's transition is terminal, the
others go on). Every final checkpoint is then flown greedily on the same held-out seeds
twice: to the first collision (the scenario's default) and past collisions, where the
lane-change room table (`skylane_research.tools.lane_change_room`) shows whether the
policy changes lanes into occupied slots.

    python -m skylane_research.experiments.state_room --bin target/release/skylane
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from ..tools.lane_change_room import room
from ..traces import read_table
from .arms import (SEEDS, comparison_lines, parser, read_csv, run_summary, scenario_copy,
                   train, write_summary)

# (arm, encoder, the training episodes' end rule)
ARMS = (("rows-any", "rl-rows", "any"), ("room-any", "rl", "any"), ("room-never", "rl", "never"))
ARM_LABELS = {"rows-any": "paper rows, to the first collision",
              "room-any": "rows + room, to the first collision",
              "room-never": "rows + room, past collisions"}
# Held-out evaluation seeds, far from the training seeds and their greedy seeds.
EVAL_SEED = 7000
END_RULES = ("any", "never")


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The experiment's options."""
    p = parser("python -m skylane_research.experiments.state_room", __doc__, "state-room")
    p.add_argument("--eval-episodes", type=int, default=20,
                   help="greedy episodes per checkpoint to the first collision (half as "
                        "many past collisions)")
    return p.parse_args(argv)


def scenario(args, encoder: str, end: str) -> Path:
    """A copy of the bundled scenario with DDQN on `encoder` and episodes ending by `end`."""
    def edit(text: str) -> str:
        text = text.replace('end_on_collision = "any"', f'end_on_collision = "{end}"')
        return text + f'\n[agents.ddqn]\nencoder = "{encoder}"\n'
    return scenario_copy(args.work / f"scenario-{encoder}-{end}", edit)


def evaluate(args, out: Path, encoder: str, end: str) -> Path:
    """The final checkpoint of `out` flown greedily with episodes ending by `end`."""
    target = out / f"eval-{end}"
    episodes = args.eval_episodes if end == "any" else max(1, args.eval_episodes // 2)
    if (target / "episodes.csv").is_file():
        return target
    command = [args.bin, "run", "--policy", "ddqn", "--checkpoint", out / "checkpoint",
               "--scenario", scenario(args, encoder, end), "--uavs", args.uavs,
               "--stations", 10, "--layout-seed", 42, "--episodes", episodes,
               "--seed", EVAL_SEED, "--out", target]
    done = subprocess.run([str(part) for part in command], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"evaluating {out}: {done.stderr.strip().splitlines()[-1:]}")
    return target


def last_greedy(out: Path, evaluations: int = 5) -> dict:
    """The greedy evaluations of the last `evaluations` check points of a training run,
    pooled: one checkpoint's evaluation swings widely at 40 UAVs."""
    greedy = read_csv(out / "greedy.csv")
    marks = sorted({int(r["after_episodes"]) for r in greedy})[-evaluations:]
    rows = [r for r in greedy if int(r["after_episodes"]) in marks]
    return {"greedy_last5": statistics.fmean(float(r["total_reward"]) for r in rows),
            "greedy_last5_collisions": statistics.fmean(r["collision_episode"] == "true"
                                                        for r in rows)}


def eval_summary(first: Path, past: Path) -> dict:
    """What the two greedy evaluations of one checkpoint show."""
    to_first = read_csv(first / "episodes.csv")
    on_past = read_csv(past / "episodes.csv")
    found = room(read_table(str(past / "steps.csv")), lanes=5)
    share = {label: found.taken[label] / found.offered[label] if found.offered[label] else 0.0
             for label in ("<3 m", ">25 m")}
    return {
        "eval_collision_episodes": statistics.fmean(r["collision_episode"] == "true"
                                                    for r in to_first),
        "eval_steps": statistics.fmean(int(r["steps"]) for r in to_first),
        "eval_reward": statistics.fmean(float(r["total_reward"]) for r in to_first),
        "past_collisions": statistics.fmean(int(r["collisions"]) for r in on_past),
        "past_lane_changes": statistics.fmean(int(r["lane_changes"]) for r in on_past),
        "into_alongside": share["<3 m"],
        "into_open": share[">25 m"],
    }


MEASURES = (
    ("crash_fraction", "training episodes ending in a collision"),
    ("greedy_last5", "greedy reward, last 5 evaluations of training (50 episodes)"),
    ("greedy_last5_collisions", "... of them with a collision"),
    ("eval_collision_episodes", "final policy to the first collision: episodes with a collision"),
    ("eval_steps", "... mean steps"),
    ("eval_reward", "... mean total reward"),
    ("past_collisions", "final policy past collisions: collisions per 30-step episode"),
    ("past_lane_changes", "... lane changes per episode"),
    ("into_alongside", "... share of sides with a UAV within 3 m changed into"),
    ("into_open", "... share of sides with none within 25 m changed into"),
)


def readme(args, table: dict) -> str:
    """README.md: what was run, the table over seeds, and per-seed rows."""
    lines = [
        f"# The room features of the `rl` state at {args.uavs} UAVs",
        "",
        "Made by `scripts/compare-state.sh` (`python -m skylane_research.experiments.state_room`): "
        f"DDQN trained for {args.episodes} episodes on each of the seeds "
        f"{', '.join(map(str, SEEDS))} at {args.uavs} UAVs on 10 stations (layout seed 42), on "
        "the paper's state rows alone (`encoder = \"rl-rows\"`) and on the rows plus the room "
        "features (`encoder = \"rl\"`: side gaps, contest gaps, leader closing time; "
        "docs/training-and-evaluation.md), both with training episodes ending at the first "
        "collision; and on the rows plus room with training episodes that run past collisions. "
        f"Greedy evaluations every {args.greedy_every} episodes during training "
        f"({args.greedy_episodes} held-out seeds each; the curve's own end rule). Each final "
        f"checkpoint then flies {args.eval_episodes} greedy episodes from seed {EVAL_SEED} to "
        f"the first collision, and {max(1, args.eval_episodes // 2)} past collisions, where "
        "`python -m skylane_research.tools.lane_change_room` counts the lane changes into "
        "occupied and open lanes. Everything else is the same: budget, seeds, ε schedule, "
        "swarm exploration, network, traffic.",
        "",
    ]
    arms = [(a, f"{ARM_LABELS[a]} (mean ± 95% CI)") for a, _, _ in ARMS]
    lines += comparison_lines(arms, "arm", table, MEASURES)
    return "\n".join(lines) + "\n"


def run_unit(args, unit: tuple) -> dict:
    """Trains one arm on one seed (resumable), evaluates it both ways, and summarises it."""
    (arm, encoder, end), seed = unit
    out = train(args, arm, seed, scenario(args, encoder, end))
    summary = run_summary(out) | last_greedy(out)
    evals = [evaluate(args, out, encoder, rule) for rule in END_RULES]
    return summary | eval_summary(*evals)


def main(argv: list[str]) -> int:
    """Trains and evaluates every arm and seed, then writes README.md and summary.csv."""
    args = parse_args(argv)
    args.work.mkdir(parents=True, exist_ok=True)
    for _, encoder, end in ARMS:
        for rule in {end, *END_RULES}:
            scenario(args, encoder, rule)
    units = [(arm, seed) for seed in SEEDS for arm in ARMS]
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(lambda unit: run_unit(args, unit), units))
    table = {arm: [] for arm, _, _ in ARMS}
    for ((arm, _, _), _), row in zip(units, rows):
        table[arm].append(row)
    args.out.mkdir(parents=True, exist_ok=True)
    write_summary(args.out / "summary.csv", "arm", [a for a, _, _ in ARMS], table, MEASURES)
    (args.out / "README.md").write_text(readme(args, table))
    print(f"wrote {args.out}/README.md and summary.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
