"""Where the driver's runs and cells live under --work and OUT, what they are named, and
the seeds and grid they are made of."""

import math
import re
from pathlib import Path

from .methods import LEARNERS

# A published run's policy, under its curve's directory.
POLICY_DIR = "policy"
# Marks an eval cell whose rows came from OUT/eval.csv: the eval stage leaves it alone.
RESTORED = "restored-from-out.json"


def train_seed(seed_index: int) -> int:
    """Training seed k's base seed: far apart, so no two runs share an episode's traffic."""
    return 100_000 * (seed_index + 1)


def eval_seed(seed_index: int) -> int:
    """Evaluation seeds, disjoint from every training seed."""
    return 42 + 10_000 * seed_index


def episodes_per_seed(args) -> int:
    """Evaluation episodes per cell and training seed: --eval-episodes over the seeds."""
    return math.ceil(args.eval_episodes / args.seeds)


def learners(args) -> list[str]:
    """The methods of --methods that train."""
    return [m for m in args.methods if m in LEARNERS]


def training_runs(args) -> list[tuple[str, str]]:
    """(learner, shield trained under): every learner without the shield, and those of
    --train-shielded with it too (training with the shield on is a flag of `skylane
    train`, not a learner of its own)."""
    runs = [(l, "none") for l in learners(args)]
    return runs + [(l, "ttc") for l in args.train_shielded if l in learners(args)]


def eval_cells(args) -> list[tuple[str, str, list[str]]]:
    """(shield trained under, shield evaluated under, methods): the grid of every method
    under each --shields mode, plus the shield-trained learners under the shield."""
    cells = [("none", shield, args.methods) for shield in args.shields]
    shielded = [l for l, t in training_runs(args) if t == "ttc"]
    return cells + ([("ttc", "ttc", shielded)] if shielded else [])


def run_name(learner: str, trained: str = "none") -> str:
    """A training run's name (its directory and curve); `trained` is its shield."""
    return learner if trained == "none" else f"{learner}-trained-{trained}"


def train_dir(args, uavs: int, seed_index: int, learner: str, trained: str = "none") -> Path:
    """A run's directory; `trained` is the shield it trained under."""
    return args.work / "train" / f"u{uavs}" / f"seed{seed_index}" / run_name(learner, trained)


def evaluated_policy(run_dir: Path) -> Path:
    """The checkpoint a training run is evaluated and published by: the learner of its
    best greedy evaluation (`train --keep-best`, RUN/best) when it kept one, else its last
    checkpoint (a run trained before --keep-best, or one restored from OUT, whose
    checkpoint is the published policy)."""
    best = run_dir / "best"
    return best if (best / "rl-manifest.json").is_file() else run_dir / "checkpoint"


def published_dir(args, uavs: int, seed_index: int, learner: str, trained: str) -> Path:
    """Where OUT keeps a finished run: OUT/curves/u<M>/<run>-seed<k>/."""
    return args.out / "curves" / f"u{uavs}" / f"{run_name(learner, trained)}-seed{seed_index}"


def eval_dir(args, trained: str, shield: str, uavs: int, seed_index: int) -> Path:
    """An eval cell's directory: one density and training seed, every method."""
    name = shield if trained == "none" else f"trained-{trained}-{shield}"
    return args.work / "eval" / name / f"u{uavs}-seed{seed_index}"


def sb3_dir(args, seed_index: int) -> Path:
    """Where OUT keeps the SB3 cross-check of one training seed."""
    return args.out / "sb3" / f"seed{seed_index}"


def llm_work(args) -> Path:
    """The LLM stage's work dir, one per server and model: a probe, a trained llm-ddqn or
    an eval cell of one server is never resumed as another's (the smoke run on the bundled
    model and a later run on a GPU server share --work)."""
    if args.bundled_llm or not args.llm_base_url:
        return args.work / "llm" / "bundled"
    server = f"{args.llm_base_url} {args.llm_model or 'default-model'}"
    return args.work / "llm" / re.sub(r"[^A-Za-z0-9.]+", "-", server).strip("-")


def llm_plan(args) -> tuple[list[int], list[int], int]:
    """(UAV counts, station counts, episodes per cell) of the LLM cells: the grid on a
    given server, one small cell on the bundled model."""
    if args.llm_base_url and not args.bundled_llm:
        return args.uavs, args.stations, args.llm_episodes
    return [5], [10], 2
