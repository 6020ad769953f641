"""The report stage: merges the grids, draws Figs. 2-3 (95% CIs) with `skylane plot`,
and writes OUT/README.md with one row per claim of the paper."""

import shutil
from collections import Counter
from pathlib import Path

from ..console import Failure, log
from ..csvfiles import read_csv, read_csv_header, write_csv
from ..layout import llm_plan, llm_work, train_dir, training_runs
from ..process import run
from ..publish import publish_run
from ..readme import readme
from ..statistics import merge_eval, summarise


def report(args) -> None:
    """OUT's tables, figures, curves and README from --work (timings.json follows, once
    the stage's own time is counted)."""
    calibration = args.work / "calibration.json"
    if calibration.is_file():  # the measured costs the calibrate stage printed
        args.out.mkdir(parents=True, exist_ok=True)
        shutil.copy(calibration, args.out / "calibration.json")
    rows = merge_eval(args)
    summarise(args, rows)
    copy_curves(args)
    draw_eval(args, rows)
    copy_llm(args)
    readme(args)
    log(f"wrote {args.out}")


def copy_curves(args) -> None:
    """Training curves per density: OUT/curves/u<M>/<learner>-seed<k>/train.csv (see
    `publish_run`), drawn per density."""
    for uavs in args.uavs:
        for seed_index in range(args.seeds):
            for learner, trained in training_runs(args):
                src = train_dir(args, uavs, seed_index, learner, trained)
                if not (src / "status.json").is_file():
                    raise Failure(f"no finished training run at {src}; the train stage "
                                  "finishes it (--stages train,eval,report)")
                publish_run(args, uavs, seed_index, learner, trained)
        run([args.bin, "plot", args.out / "curves" / f"u{uavs}"])


def draw_eval(args, rows: list[dict]) -> None:
    """Fig. 3 as the paper draws it (no shield) and with the shielded variants beside."""
    columns = read_csv_header(args.out / "eval.csv")
    for name, keep in [("fig3", lambda r: r["shield"] == "none"), ("fig3-shield", lambda r: True)]:
        kept = [as_series(row) for row in filter(keep, rows)]
        write_csv(args.out / name / "eval.csv", kept, columns)
        run([args.bin, "plot", args.out / name])
        (args.out / name / "eval.csv").unlink()  # a subset of OUT/eval.csv; keep one copy


def as_series(row: dict) -> dict:
    """A copy of an eval row, a shield-trained learner's named as its own series."""
    row = dict(row)
    if row["trained_shield"] != "none":
        row["policy"] = f"{row['policy']}-trained-{row['trained_shield']}"
    return row


def copy_llm(args) -> None:
    """OUT/llm/eval.csv, the LLM cells' rows, and OUT/llm/fallbacks.csv, how many of each
    cell's decisions fell back and why (counted from its decisions.csv under --work)."""
    rows, fallbacks = [], []
    for uavs in llm_plan(args)[0]:
        grid = llm_work(args) / "eval" / f"u{uavs}"
        if not (grid / "eval.csv").is_file():
            continue
        cells = read_csv(grid / "eval.csv")
        rows += cells
        header = read_csv_header(grid / "eval.csv")
        for policy in sorted({r["policy"] for r in cells}):
            fallbacks += fallback_counts(grid, policy, uavs)
    if rows:
        write_csv(args.out / "llm" / "eval.csv", rows, header)
        write_csv(args.out / "llm" / "fallbacks.csv", fallbacks,
                  ["policy", "uavs", "reason", "decisions"])


def fallback_counts(grid: Path, policy: str, uavs: int) -> list[dict]:
    """One LLM cell's fell-back decisions per reason, from its decisions.csv files."""
    counts = Counter(row["reason"]
                     for path in sorted((grid / "cells").glob(f"{policy}-u{uavs}-*/decisions.csv"))
                     for row in read_csv(path) if row["fell_back"] == "true")
    return [{"policy": policy, "uavs": uavs, "reason": reason, "decisions": n}
            for reason, n in sorted(counts.items())]
