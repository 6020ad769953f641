"""The driver's entry: checks the options before any stage spends time, runs the stages
asked for, and ends with one line on a failure or an interruption."""

import argparse
import os
import signal
import sys
import time
from pathlib import Path

from .console import Failure, hours, log
from .methods import EVAL_METHODS, LEARNERS, LLM_METHODS, README_STAGE, SHIELDS, STAGES
from .options import parse_args, shown_argv
from .readme import readme
from .restore import restore_from_out
from .scenario import scenario_value
from .stages.calibrate import calibrate, print_costs
from .stages.evaluate import eval_all
from .stages.llm import llm_stage
from .stages.report import report
from .stages.sb3 import sb3_stage
from .stages.train import train_all
from .timings import timed

# Node-local temporary directories, as `skylane eval --executor slurm` refuses them.
NODE_LOCAL = (Path("/tmp"), Path("/var/tmp"), Path("/dev/shm"))


def check_choices(args) -> None:
    """Refuses, before any stage, a method, shield or scenario that a later stage (hours
    in) would fail on."""
    for option, given, known in (("--methods", args.methods, EVAL_METHODS),
                                 ("--shields", args.shields, SHIELDS),
                                 ("--train-shielded", args.train_shielded, LEARNERS)):
        unknown = [name for name in given if name not in known]
        if unknown:
            hint = " (the LLM methods run in the llm stage)" if set(unknown) & set(LLM_METHODS) else ""
            raise Failure(f"{option}: unknown {', '.join(unknown)}; known: {', '.join(known)}{hint}")
    if not (args.scenario / "scenario.toml").is_file():
        raise Failure(f"--scenario '{args.scenario}' is not a scenario directory (no scenario.toml)")
    if args.greedy_every and args.check_every % args.greedy_every:
        raise Failure(f"--greedy-every {args.greedy_every} must divide --check-every "
                      f"{args.check_every}, so every window ends on an evaluation")


def check_shared(work: Path) -> None:
    """Refuses --work under a node-local directory before any stage spends time: the
    Slurm tasks on other nodes would write where this machine never sees them."""
    for local in NODE_LOCAL:
        if work.is_relative_to(local.resolve()):
            raise Failure(f"--work '{work}' is under {local}, which is local to each node; "
                          "the Slurm executor needs a directory on a filesystem every node shares")


def prepared(argv: list[str]) -> argparse.Namespace:
    """The options of `argv`, their paths resolved and the layout seed defaulted from the
    scenario; a failure on a method, shield, scenario or stage no stage could run."""
    args = parse_args(argv)
    args.raw_argv = list(argv)
    args.work = args.work.resolve()
    args.out = args.out.resolve()
    args.argv = shown_argv(argv, args)
    args.bin = (args.bin or Path(os.environ.get("SKYLANE_BIN", ""))).resolve()
    check_choices(args)
    if args.layout_seed is None:
        args.layout_seed = scenario_value(
            args, "channel", "tbs_layout_seed", scenario_value(args, "episode", "seed", 42))
    unknown = set(args.stages) - {*STAGES, README_STAGE}
    if unknown:
        raise Failure(f"unknown stage(s) {sorted(unknown)}; stages: {','.join(STAGES)}, "
                      f"or {README_STAGE}")
    return args


def check_runnable(args) -> None:
    """Refuses stages that cannot run together, or without a binary, or (under Slurm) on
    a node-local --work."""
    if README_STAGE in args.stages:
        raise Failure(f"--stages {README_STAGE} runs alone (the report stage ends with it)")
    if args.check:
        raise Failure(f"--check goes with --stages {README_STAGE} alone")
    if not args.bin.is_file():
        raise Failure(f"no skylane binary at '{args.bin}' (pass --bin or SKYLANE_BIN)")
    if args.executor == "slurm":
        check_shared(args.work)


def main(argv: list[str]) -> int:
    """The driver on `argv`: 0 once every stage asked for is done."""
    args = prepared(argv)
    if args.stages == [README_STAGE]:  # from OUT's files alone: no binary, no --work
        readme(args)
        return 0
    check_runnable(args)
    if args.bundled_llm:
        llm_stage(args)
        return 0
    if args.reuse_out:
        restore_from_out(args)
    run_stages(args)
    return 0


def run_stages(args) -> None:
    """The stages of --stages in their order, each timed into work/timings.jsonl."""
    started = time.monotonic()
    stages = {
        "calibrate": lambda: print_costs(args, calibrate(args)),
        "train": lambda: train_all(args),
        "eval": lambda: eval_all(args),
        "llm": lambda: llm_stage(args),
        "sb3": lambda: sb3_stage(args),
        "report": lambda: report(args),
    }
    for name, stage in stages.items():
        if name in args.stages:
            timed(args, name, stage)
    log(f"done in {hours(time.monotonic() - started)}")


def interrupt(signum, frame) -> None:
    """SIGTERM (`kill`, a job manager's stop) ends the driver as Ctrl-C does: it stops its
    running commands, and a rerun resumes. Without this, the default action would end
    Python at once and leave its `skylane train` running."""
    raise KeyboardInterrupt


def entry() -> int:
    """The command line's exit status: main's, 1 after a failure (said in one line), 130
    after an interruption."""
    signal.signal(signal.SIGTERM, interrupt)
    try:
        return main(sys.argv[1:])
    except Failure as e:
        print(f"reproduce-paper: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("reproduce-paper: interrupted; rerun the same command to resume", file=sys.stderr)
        return 130
