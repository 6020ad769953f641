"""The driver's command line: its help text, the types of its options, the parser, and
the argument lists built from it (the README's command, the flags handed to skylane)."""

import argparse
from pathlib import Path

from ..checkout import ROOT
from .methods import LEARNERS, README_STAGE, STAGES

# What --help prints above the options, as the driver has always printed it.
DESCRIPTION = """Reproduces the seed paper's Figs. 2-3 (its training curves and its sweep over UAV
density) and judges its claims; run through scripts/reproduce-paper.sh.

Stages, each resumable (a rerun skips what is done and ends with the same files):
  calibrate  times a few training episodes and eval episodes per density, then prints
             what every later stage will cost on this machine;
  train      trains each learner at each density and seed with `skylane train --resume`,
             in chunks of --check-every episodes, until the convergence test passes or
             --max-episodes is reached;
  eval       runs every method, with and without the shield, over the density x station
             grid with `skylane eval` (its own cells resume) on each seed's checkpoints;
  llm        the LLM methods: on --llm-base-url over the grid, or, without one, two
             episodes per method on the bundled CPU model (not the paper's setting);
  sb3        Stable-Baselines3's DQN on each seed's DDQN budget at the lowest density
             (installs PyTorch and SB3 into .venv; experiments.sb3_crosscheck);
  report     merges the grids, summarises them with `skylane summary`, draws Figs. 2-3
             (95% CIs; Fig. 3 at --train-stations) with `skylane plot`, and writes
             results/paper/README.md with one row and a verdict per claim of the paper.
Outside the default stages, `--stages readme` rebuilds OUT/README.md from the files in OUT
alone (no --work, no binary), and with --check compares instead of writing, so a
committed README can be proved to be what its files say.

Each finished training run is copied into OUT at once (curve, status and its policy, the
checkpoint without the replay buffer). With --reuse-out, a --work lost between sessions is
first refilled from OUT, and the stages compute only what OUT lacks.

The convergence test: at a check point e (a multiple of --check-every, at least
--min-episodes), with exploration at its floor (epsilon unchanged over the last
--check-every episodes), the mean greedy return of the evaluations (every --greedy-every
episodes, --greedy-episodes held-out seeds each) within the last --check-every episodes
differs from that of the --check-every before by at most --tolerance (relative).
"""


def integer_list(text: str) -> list[int]:
    """A comma-separated list of counts (UAVs, stations), each at least 1."""
    try:
        values = [int(x) for x in text.split(",") if x]
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a comma-separated list of integers")
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"'{text}' is not a list of counts of 1 or more")
    return values


def at_least(low: int):
    """An argparse type: an integer of `low` or more."""
    def parse(text: str) -> int:
        """`text` as an integer of `low` or more; argparse reports the error otherwise."""
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"'{text}' is below {low}")
        return value
    return parse


def non_negative_float(text: str) -> float:
    """An argparse type: a number of 0 or more (NaN is not)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"'{text}' is not 0 or more")
    return value


def name_list(text: str) -> list[str]:
    """An argparse type: a comma-separated list of names (empty entries dropped)."""
    return [x for x in text.split(",") if x]


def layout_seed(text: str) -> int | str:
    """An argparse type: a station-layout seed of 0 or more, or 'run'."""
    if text == "run":
        return text
    try:
        seed = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is neither a seed nor 'run'") from None
    if seed < 0:
        raise argparse.ArgumentTypeError(f"'{text}' is negative")
    return seed


class HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """The module docs as written, and every option's default where its help does not
    already say what the default means."""

    def _get_help_string(self, action):
        if "(default:" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The driver's options from `argv`; argparse exits on a bad one."""
    p = argparse.ArgumentParser(
        prog="scripts/reproduce-paper.sh",
        description=DESCRIPTION,
        formatter_class=HelpFormatter,
    )
    # --help lists the options in the order these add them.
    add_grid_options(p)
    add_training_options(p)
    add_eval_options(p)
    add_llm_options(p)
    add_stage_options(p)
    return p.parse_args(argv)


def add_grid_options(p: argparse.ArgumentParser) -> None:
    """Where the driver reads and writes, and the grid of densities, stations and methods."""
    ints, names = integer_list, name_list
    p.add_argument("--out", type=Path, default=ROOT / "results/paper", help="committed results")
    p.add_argument("--work", type=Path, default=ROOT / "runs/paper", help="checkpoints and traces")
    p.add_argument("--bin", type=Path, help="the skylane binary (default: the release build)")
    p.add_argument("--scenario", type=Path, default=ROOT / "sumo-scenarios/aerial-highway")
    p.add_argument("--uavs", type=ints, default=[5, 10, 20, 30, 40])
    p.add_argument("--stations", type=ints, default=[5, 10, 15, 20])
    p.add_argument("--train-stations", type=at_least(1), default=10)
    p.add_argument("--layout-seed", type=layout_seed, default=None,
                   help="seed of the one station deployment every training and evaluation "
                   "run flies over (default: the scenario's channel.tbs_layout_seed, else its "
                   "episode.seed); 'run' lets each run's --seed lay out its own, so learners "
                   "are tested on unseen stations")
    p.add_argument("--seeds", type=at_least(1), default=3, help="training seeds per density")
    p.add_argument("--methods", type=names, default=["sumo", "rule", "rule-meta", *LEARNERS])
    p.add_argument("--shields", type=names, default=["none", "ttc"], help="eval modes")
    p.add_argument("--train-shielded", type=names, default=["ddqn"],
                   help="learners also trained with --shield ttc (evaluated with it)")


def add_training_options(p: argparse.ArgumentParser) -> None:
    """Where a training run stops: the horizon and the convergence test."""
    p.add_argument("--max-episodes", type=at_least(1), default=10_000, help="the paper's horizon")
    p.add_argument("--min-episodes", type=at_least(0), default=1_000, help="no convergence before")
    p.add_argument("--check-every", type=at_least(1), default=500,
                   help="training chunk, convergence window and checkpoint interval")
    p.add_argument("--tolerance", type=non_negative_float, default=0.02,
                   help="relative change between windows that counts as converged")
    p.add_argument("--greedy-every", type=at_least(1), default=None,
                   help="training episodes between greedy evaluations, which the "
                   "convergence test reads (default: a fifth of --check-every); must divide it")
    p.add_argument("--greedy-episodes", type=at_least(1), default=10,
                   help="held-out episodes per greedy evaluation")
    p.add_argument("--calibration-episodes", type=at_least(1), default=40,
                   help="training episodes timed per learner and density (past the replay warm-up)")


def add_eval_options(p: argparse.ArgumentParser) -> None:
    """How much is evaluated, where the work runs, and the SB3 cross-check's seeds."""
    p.add_argument("--eval-episodes", type=at_least(1), default=200, help="per cell, over the seeds")
    p.add_argument("--jobs", type=at_least(1), default=2, help="training runs and eval cells at once")
    p.add_argument("--executor", choices=["local", "slurm"], default="local",
                   help="slurm: training through srun, eval as Slurm job arrays")
    p.add_argument("--sb3-seeds", type=at_least(0), default=0,
                   help="training seeds the SB3 cross-check repeats (default: all)")


def add_llm_options(p: argparse.ArgumentParser) -> None:
    """The LLM stage's server and scale."""
    p.add_argument("--llm-base-url", help="OpenAI-compatible server for the LLM cells "
                   "(Ollama, vLLM, llama.cpp); without it the bundled CPU model runs a smoke test")
    p.add_argument("--llm-model", help="the model name that server serves")
    p.add_argument("--llm-episodes", type=at_least(1), default=2, help="per LLM cell")
    p.add_argument("--llm-train-episodes", type=at_least(0), default=2, help="llm-ddqn's training")
    # The driver's rerun of itself under the bundled model's server (see the llm stage).
    p.add_argument("--bundled-llm", action="store_true", help=argparse.SUPPRESS)


def add_stage_options(p: argparse.ArgumentParser) -> None:
    """Which stages run, and the reuse of OUT and the README check."""
    p.add_argument(
        "--stages",
        type=name_list,
        default=list(STAGES),
        help="comma-separated subset of " + ",".join(STAGES) + f", or {README_STAGE} "
        "(rebuilds OUT/README.md from OUT's files alone)",
    )
    p.add_argument("--reuse-out", action="store_true",
                   help="take the finished training runs (curve, status and exported policy) "
                   "and the evaluated cells (their rows of eval.csv) that OUT already holds "
                   "and --work lacks, instead of computing them again: a --work lost between "
                   "sessions is rebuilt from the committed results")
    p.add_argument("--check", action="store_true",
                   help=f"with --stages {README_STAGE}: fail at the first line where "
                   "OUT/README.md differs from what OUT's files say, instead of writing it")


def strip_option(argv: list[str], name: str) -> list[str]:
    """`argv` without option `name` and its value (as `NAME VALUE` or `NAME=VALUE`)."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
            continue
        if a == name:
            skip = True
            continue
        if a.startswith(name + "="):
            continue
        out.append(a)
    return out


def shown_argv(argv: list[str], args) -> list[str]:
    """The command as the README shows it: machine-specific paths left out, and --stages
    and --reuse-out (a run split into stages, or over work dirs, is one run, and its
    README says the same)."""
    shown = argv
    for option in ("--bin", "--work", "--out", "--stages"):
        shown = strip_option(shown, option)
    shown = [a for a in shown if a not in ("--check", "--reuse-out")]
    # Other --out and --work dirs in the checkout are part of the command: without them a
    # rerun would write over results/paper, or resume another run's training.
    defaults = parse_args([])
    for option, path, default in (("--out", args.out, defaults.out),
                                  ("--work", args.work, defaults.work)):
        if path != default.resolve() and path.is_relative_to(ROOT):
            shown = [*shown, option, str(path.relative_to(ROOT))]
    return shown


def layout_flags(args) -> list:
    """`--layout-seed S` for every training and evaluation run, unless each run's own
    --seed lays its stations out."""
    return [] if args.layout_seed == "run" else ["--layout-seed", args.layout_seed]


def executor_flags(args) -> list:
    """`--executor` for `skylane eval`, left out for the local one (its default)."""
    return ["--executor", args.executor] if args.executor != "local" else []
