"""The report stage: merges the grids, summarises them with `skylane summary`, draws
Figs. 2-3 (95% CIs) with `skylane plot`, and writes OUT/README.md with one row per claim
of the paper."""

import shutil
from collections import Counter
from pathlib import Path

from ...traces import read_table
from ..console import Failure, log
from ..csvfiles import read_csv, read_csv_header, write_csv
from ..layout import learners, llm_plan, llm_work, published_dir, train_dir, training_runs
from ..methods import LEARNERS
from ..process import run
from ..publish import publish_run
from ..readme import readme
from ..results import FINAL_EPISODES
from ..statistics import merge_eval, summarise

# What fig3-training/eval.csv holds: the columns skylane plot reads that a training
# episode (train.csv) and an evaluation episode (eval.csv) both have.
FIG3_TRAINING_COLUMNS = ["policy", "shield", "uavs_grid", "stations", "train_seed", "episode",
                         "total_reward", "transport_reward", "telecom_reward",
                         "collision_rate", "collision_episode", "steps"]


def report(args) -> None:
    """OUT's tables, figures, curves and README from --work (timings.json follows, once
    the stage's own time is counted)."""
    calibration = args.work / "calibration.json"
    if calibration.is_file():  # the measured costs the calibrate stage printed
        args.out.mkdir(parents=True, exist_ok=True)
        shutil.copy(calibration, args.out / "calibration.json")
    rows = merge_eval(args)
    summarise(args)
    copy_curves(args)
    draw_eval(args, rows)
    draw_fig3_training(args, rows)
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
    """Fig. 3 as the paper draws it (no shield) at the trained station count, the shielded
    variants beside it, and every station count without the shield (fig3-stations/)."""
    def trained(row: dict) -> bool:
        """At the station count the learners trained on."""
        return int(row["stations"]) == args.train_stations
    figures = [("fig3-stations", lambda r: r["shield"] == "none")]
    if args.train_stations in args.stations:
        figures += [("fig3", lambda r: r["shield"] == "none" and trained(r)),
                    ("fig3-shield", trained)]
    else:
        log(f"no Fig. 3 at the trained count: --stations lacks {args.train_stations}")
    columns = read_csv_header(args.out / "eval.csv")
    for name, keep in figures:
        plot_rows(args, name, [as_series(row) for row in filter(keep, rows)], columns)


def plot_rows(args, name: str, rows: list[dict], columns: list[str]) -> None:
    """OUT/<name>/*.png from `rows` by `skylane plot`; the CSV it reads is removed after,
    as OUT already holds what it was made from."""
    write_csv(args.out / name / "eval.csv", rows, columns)
    run([args.bin, "plot", args.out / name])
    (args.out / name / "eval.csv").unlink()


def draw_fig3_training(args, rows: list[dict]) -> None:
    """fig3-training/: Fig. 3's literal reading, each learner's last FINAL_EPISODES
    training episodes per density, and the methods that do not learn from their evaluation
    episodes, all at the trained station count."""
    if args.train_stations not in args.stations:
        return
    plot_rows(args, "fig3-training", fig3_training_rows(args, rows), FIG3_TRAINING_COLUMNS)


def fig3_training_rows(args, rows: list[dict]) -> list[dict]:
    """fig3-training's eval.csv-shaped rows: the unshielded learners' last training
    episodes (published curves), the other methods' unshielded evaluation episodes."""
    out = [r for r in rows if r["policy"] not in LEARNERS and r["shield"] == "none"
           and int(r["stations"]) == args.train_stations]
    for learner in learners(args):
        for uavs in sorted(args.uavs):
            for seed_index in range(args.seeds):
                path = published_dir(args, uavs, seed_index, learner, "none") / "train.csv"
                out += [{**r, "shield": "none", "uavs_grid": uavs,
                         "stations": args.train_stations, "train_seed": seed_index}
                        for r in read_csv(path)[-FINAL_EPISODES:]]
    return out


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
    """One LLM cell's fell-back decisions per reason, from its decisions traces (CSV or
    Parquet)."""
    paths = [p for p in (grid / "cells").glob(f"{policy}-u{uavs}-*/decisions.*")
             if p.suffix in (".csv", ".parquet")]
    counts = Counter(row["reason"] for path in sorted(paths)
                     for row in read_table(path) if row["fell_back"] == "true")
    return [{"policy": policy, "uavs": uavs, "reason": reason, "decisions": n}
            for reason, n in sorted(counts.items())]
