"""The eval stage: every method, with and without the shield, over the density x station
grid with `skylane eval` (its own cells resume) on each seed's checkpoints."""

from pathlib import Path

from ..console import Failure, log
from ..layout import (RESTORED, episodes_per_seed, eval_cells, eval_dir, eval_seed,
                      evaluated_policy, train_dir, training_runs)
from ..options import executor_flags, layout_flags
from ..process import run


def checkpoint_root(args, uavs: int, seed_index: int, trained: str = "none") -> Path:
    """ROOT/<learner> for `skylane eval`, pointing at this density's and seed's runs."""
    suffix = "" if trained == "none" else f"-trained-{trained}"
    root = args.work / "checkpoints" / f"u{uavs}-seed{seed_index}{suffix}"
    root.mkdir(parents=True, exist_ok=True)
    for learner, t in training_runs(args):
        link = root / learner
        if t == trained and not link.exists():
            link.symlink_to(evaluated_policy(train_dir(args, uavs, seed_index, learner, t).resolve()))
    return root


def check_policies(args, trained: str, methods: list[str], uavs: int, seed_index: int) -> None:
    """Refuses an eval cell whose learner has no checkpoint to load: not trained yet, or
    restored from OUT (--reuse-out) without its policy and without this cell's rows."""
    for learner, t in training_runs(args):
        checkpoint = evaluated_policy(train_dir(args, uavs, seed_index, learner, t))
        if t == trained and learner in methods and not (checkpoint / "rl-manifest.json").is_file():
            raise Failure(f"no checkpoint at {checkpoint} to evaluate: the train stage writes "
                          "it, and a run that --reuse-out took from OUT without its policy can "
                          "be evaluated only from OUT's rows of eval.csv")


def eval_all(args) -> None:
    """Every eval cell not yet evaluated nor restored from OUT, a line per grid."""
    for trained, shield, methods in eval_cells(args):
        kept = 0
        for uavs in args.uavs:
            for seed_index in range(args.seeds):
                kept += eval_cell(args, trained, shield, methods, uavs, seed_index)
        what = f"{','.join(methods)} (trained with shield {trained}) with --shield {shield}"
        if kept == len(args.uavs) * args.seeds:
            log(f"kept the cells of {what} from OUT (--reuse-out)")
        else:
            log(f"evaluated {what}" + (f"; kept {kept} cell(s) from OUT" if kept else ""))


def eval_cell(args, trained: str, shield: str, methods: list[str], uavs: int,
              seed_index: int) -> bool:
    """Evaluates one cell with `skylane eval`; True when its rows came from OUT instead."""
    out = eval_dir(args, trained, shield, uavs, seed_index)
    if (out / RESTORED).is_file():
        return True  # its rows came from OUT (--reuse-out)
    check_policies(args, trained, methods, uavs, seed_index)
    run([args.bin, "eval", "--policies", ",".join(methods), "--uavs", uavs,
         "--stations", ",".join(map(str, args.stations)),
         "--episodes", episodes_per_seed(args), "--seeds", 1,
         "--seed", eval_seed(seed_index), "--shield", shield,
         "--checkpoint-root", checkpoint_root(args, uavs, seed_index, trained),
         "--scenario", args.scenario, "--jobs", args.jobs,
         "--out", out, *layout_flags(args), *executor_flags(args)])
    return False
