"""The sb3 stage: Stable-Baselines3's DQN on each seed's DDQN budget at the lowest
density (installs PyTorch and SB3 into .venv), both learners' curves in one figure."""

import importlib.util
import sys
from pathlib import Path

from ...checkout import ROOT
from ..console import log
from ..csvfiles import TIMING_COLUMNS, read_csv, read_csv_header, write_csv
from ..layout import sb3_dir, train_dir, train_seed
from ..process import run, run_streamed

# The cross-check of one training seed, run in its own process (it imports PyTorch).
CROSSCHECK = "skylane_research.experiments.sb3_crosscheck"


def sb3_stage(args) -> None:
    """SB3's DQN on each seed's DDQN budget at the lowest density (`experiments.sb3_crosscheck`),
    then both sets of curves in one figure (OUT/sb3/curves/learning_total.png)."""
    uavs = sorted(args.uavs)[0]
    seeds = range(min(args.sb3_seeds, args.seeds) if args.sb3_seeds else args.seeds)
    todo = [k for k in seeds if not (sb3_dir(args, k) / "summary.json").is_file()]
    if todo:
        ensure_sb3()
    for k in todo:
        run_streamed([sys.executable, "-m", CROSSCHECK,
                      "--ours", train_dir(args, uavs, k, "ddqn"), "--bin", args.bin,
                      "--out", sb3_dir(args, k), "--uavs", uavs,
                      "--stations", args.train_stations, "--train-seed", train_seed(k),
                      "--scenario", args.scenario])
    draw_sb3_curves(args.bin, args.out / "sb3" / "curves", [sb3_dir(args, k) for k in seeds])


def ensure_sb3() -> None:
    """Installs the pinned PyTorch and SB3 (scripts/requirements-sb3.txt) into .venv; pip
    leaves them be when they are there."""
    if importlib.util.find_spec("stable_baselines3") is None:
        log("installing PyTorch and Stable-Baselines3 into .venv (several GB the first time)")
    run_streamed([sys.executable, "-m", "pip", "install", "-q", "-r",
                  ROOT / "scripts/requirements-sb3.txt"])


def draw_sb3_curves(skylane: Path, curves: Path, seed_dirs: list[Path]) -> None:
    """Both learners' curves of each sb3_crosscheck output in seed_dirs (seed k = index
    k), drawn by `skylane plot` as means over the seeds with 95% CIs."""
    for k, d in enumerate(seed_dirs):
        for name, src in (("sb3-dqn", d / "train.csv"), ("ddqn", d / "ddqn" / "train.csv")):
            header = [c for c in read_csv_header(src) if c not in TIMING_COLUMNS]
            write_csv(curves / f"{name}-seed{k}" / "train.csv", read_csv(src), header)
    run([skylane, "plot", curves])
