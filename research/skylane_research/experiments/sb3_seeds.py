"""Our DDQN against Stable-Baselines3's DQN over many seeds (the SB3 cross-check, repeated).

`sb3_crosscheck` compares one seed; a greedy policy's held-out reward varies
by more than a reward point from one training seed to the next, so three seeds cannot
separate the two learners. This script trains both on N seeds at 5 UAVs (ours with
`skylane train`, SB3 through `skylane.parallel_env` on the transitions ours used), runs
both greedy policies on the same held-out seeds, and writes OUT/README.md: per seed, the
training plateau and the held-out reward, and the difference of the means with a Welch
95% confidence interval; OUT/curves/learning_total.png draws both learning curves (mean of
the seeds, 95% CI over seeds). Each seed's outputs stay in OUT/k<k>/, so a rerun skips them.

    .venv/bin/python -m skylane_research.experiments.sb3_seeds --bin SKYLANE \\
        --out results/sb3-seeds --seeds 10

A variant of our DDQN (`--ours-config truncation=bootstrap`, any [agents.ddqn] key) trains
on a copy of the scenario with those keys set; `--sb3-from results/sb3-seeds` compares it
with the SB3 policies already trained there on the same seeds instead of training new ones.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

from ..checkout import ROOT
from ..ci import mean_ci, welch_ci
from ..reproduce.console import Failure
from ..reproduce.csvfiles import read_csv, write_csv
from ..reproduce.layout import train_seed
from ..reproduce.stages.sb3 import CROSSCHECK, draw_sb3_curves, ensure_sb3

EPISODES = 1000
PLATEAU = 250
# sb3_crosscheck's default held-out seeds, 42 to 141.
HELDOUT_SEED, HELDOUT_EPISODES = 42, 100


def parse_args(argv):
    """The study's options."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", type=Path, required=True, help="the skylane binary")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--seeds", type=int, default=10, help="training seeds k = 0..N-1")
    p.add_argument("--episodes", type=int, default=EPISODES, help="our DDQN's training")
    p.add_argument("--uavs", type=int, default=5)
    p.add_argument("--stations", type=int, default=10)
    p.add_argument("--scenario", type=Path, default=ROOT / "sumo-scenarios/aerial-highway",
                   help="its [agents.ddqn] section configures our DDQN")
    p.add_argument("--ours-config", action="append", default=[], metavar="KEY=VALUE",
                   help="an [agents.ddqn] key for our DDQN (repeatable)")
    p.add_argument("--sb3-from", type=Path,
                   help="a finished OUT of this script whose SB3 policies to compare with")
    return p.parse_args(argv)


def toml_value(text: str) -> str:
    """A --ours-config value as TOML: a number as it is, anything else quoted."""
    try:
        float(text)
        return text
    except ValueError:
        return '"' + text + '"'


def variant_scenario(args) -> Path:
    """A copy of the scenario under OUT/scenario with `--ours-config` in [agents.ddqn]."""
    toml = (args.scenario / "scenario.toml").read_text()
    if "[agents.ddqn]" in toml:
        sys.exit(f"sb3_seeds: {args.scenario}/scenario.toml already has [agents.ddqn]; "
                 "edit a copy of it instead of --ours-config")
    pairs = [kv.split("=", 1) for kv in args.ours_config]
    if any(len(kv) != 2 for kv in pairs):
        sys.exit(f"sb3_seeds: --ours-config takes KEY=VALUE, got {args.ours_config}")
    copy = args.out / "scenario"
    shutil.rmtree(copy, ignore_errors=True)
    shutil.copytree(args.scenario, copy)
    lines = "".join(f"{k.strip()} = {toml_value(v.strip())}\n" for k, v in pairs)
    (copy / "scenario.toml").write_text(toml + "\n[agents.ddqn]\n" + lines)
    return copy


def train_ours(args, k: int, out: Path) -> None:
    """Our DDQN on seed k for --episodes, unless OUT holds that run finished."""
    finished = (out / "checkpoint" / "rl-manifest.json").is_file()
    if finished and len(read_csv(out / "train.csv")) == args.episodes:
        return
    scenario = args.scenario
    subprocess.run([str(args.bin), "train", "--policy", "ddqn", "--episodes", str(args.episodes),
                    "--seed", str(train_seed(k)), "--scenario", str(scenario),
                    "--uavs", str(args.uavs),
                    "--stations", str(args.stations), "--out", str(out), "--resume"],
                   check=True, stdout=subprocess.DEVNULL)


def train_sb3(args, k: int, ours: Path, out: Path) -> None:
    """SB3 on seed k against our run `ours` (or taken from --sb3-from), unless done."""
    if (out / "summary.json").is_file():
        return
    if args.sb3_from:
        heldout_ours_only(args, ours, out)
        return
    subprocess.run([sys.executable, "-m", CROSSCHECK, "--ours", str(ours),
                    "--bin", str(args.bin), "--out", str(out), "--uavs", str(args.uavs),
                    "--stations", str(args.stations), "--train-seed", str(train_seed(k)),
                    "--scenario", str(args.scenario)], check=True, stdout=subprocess.DEVNULL)


def heldout_ours_only(args, ours: Path, out: Path) -> None:
    """OUT/k<k>/sb3 as sb3_crosscheck writes it, with SB3's rows from `--sb3-from`."""
    from .sb3_crosscheck import heldout_ours, write_rows  # imports PyTorch: only when needed
    source = args.sb3_from / ours.parent.name / "sb3"
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy(source / "train.csv", out / "train.csv")
    (out / "ddqn").mkdir(exist_ok=True)
    shutil.copy(ours / "train.csv", out / "ddqn" / "train.csv")
    run = SimpleNamespace(out=out, bin=args.bin, ours=ours, scenario=args.scenario,
                          uavs=args.uavs, stations=args.stations, heldout_seed=HELDOUT_SEED,
                          heldout_episodes=HELDOUT_EPISODES)
    mine = heldout_ours(run)
    sb3 = [r for r in read_csv(source / "heldout.csv") if r["policy"] == "sb3-dqn"]
    write_rows(out / "heldout.csv",
               sb3 + [{"policy": "ddqn", "episode": e, "seed": HELDOUT_SEED + e, **t}
                      for e, t in enumerate(mine)])
    totals = [t["total_reward"] for t in mine]
    ours_rows = read_csv(ours / "train.csv")
    summary = json.loads((source / "summary.json").read_text())
    summary.update({
        "sb3_from": str(source), "transitions_ours": int(ours_rows[-1]["transitions"]),
        "episodes_ours": len(ours_rows),
        "ours_train_wall_s": round(sum(float(r["wall_s"]) for r in ours_rows), 1),
        "heldout_mean_ours": statistics.fmean(totals), "heldout_sd_ours": statistics.stdev(totals),
    })
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")


# Compared over seeds: (table label, summary.csv key, where, the train/held-out column).
# The parts of the total say which trade-off each learner settled on.
MEASURES = (
    ("plateau", "plateau", "plateau", "total_reward"),
    ("held out", "heldout", "heldout", "total_reward"),
    ("plateau collision rate", "plateau_collision_rate", "plateau", "collision_rate"),
    ("plateau transport reward", "plateau_transport", "plateau", "transport_reward"),
    ("plateau telecom reward", "plateau_telecom", "plateau", "telecom_reward"),
    ("held-out transport reward", "heldout_transport", "heldout", "transport_reward"),
    ("held-out telecom reward", "heldout_telecom", "heldout", "telecom_reward"),
    ("held-out lane changes per episode", "heldout_lane_changes", "heldout", "lane_changes"),
)


def plateau(path: Path, column: str = "total_reward") -> float:
    """A learning curve's mean over its last PLATEAU episodes."""
    return statistics.fmean(float(r[column]) for r in read_csv(path)[-PLATEAU:])


def heldout(path: Path, policy: str, column: str = "total_reward") -> float:
    """One policy's mean over the held-out episodes of heldout.csv."""
    return statistics.fmean(float(r[column]) for r in read_csv(path) if r["policy"] == policy)


def seed_row(args, k: int) -> dict:
    """Seed k trained both ways (when not yet), and its row of every MEASURES column."""
    base = args.out / f"k{k}"
    train_ours(args, k, base / "ours")
    train_sb3(args, k, base / "ours", base / "sb3")
    summary = json.loads((base / "sb3" / "summary.json").read_text())
    row = {"seed_index": k, "train_seed": train_seed(k), "transitions": summary["transitions"]}
    for _, key, where, column in MEASURES:
        if where == "plateau":
            row[f"ours_{key}"] = plateau(base / "ours" / "train.csv", column)
            row[f"sb3_{key}"] = plateau(base / "sb3" / "train.csv", column)
        else:
            row[f"ours_{key}"] = heldout(base / "sb3" / "heldout.csv", "ddqn", column)
            row[f"sb3_{key}"] = heldout(base / "sb3" / "heldout.csv", "sb3-dqn", column)
    return row


def verdict(diff: float, half: float) -> str:
    """Whether ours minus SB3 (`diff`, CI `half`) is above, below or not separable from 0."""
    if diff - half > 0:
        return "ours above SB3"
    if diff + half < 0:
        return "ours below SB3"
    return "not separable"


def variant_lines(args) -> list[str]:
    """The README's lines naming --ours-config and --sb3-from, when given."""
    lines = []
    if args.ours_config:
        lines.append(f"Our DDQN ran with `[agents.ddqn]` {', '.join(args.ours_config)}.")
    if args.sb3_from:
        lines.append(f"SB3's policies are those of `{args.sb3_from}` (trained there on the "
                     "same seeds, on the transitions of that run's DDQN); the transitions "
                     "column is theirs.")
    return ["", *lines] if lines else []


def shown_argv(argv: list[str]) -> list[str]:
    """`argv` with the machine-specific --bin path shown as SKYLANE."""
    shown = list(argv)
    for i, arg in enumerate(shown):
        if arg == "--bin" and i + 1 < len(shown):
            shown[i + 1] = "SKYLANE"
        elif arg.startswith("--bin="):
            shown[i] = "--bin=SKYLANE"
    return shown


def write_report(args, table: list[dict]) -> None:
    """OUT/summary.csv and OUT/README.md (also printed) from every seed's row."""
    write_csv(args.out / "summary.csv", table, list(table[0]))
    lines = [
        "# Our DDQN against Stable-Baselines3's DQN, over training seeds",
        "",
        f"`{' '.join(['.venv/bin/python', 'scripts/sb3_seeds.py'] + shown_argv(sys.argv[1:]))}`,"
        " where SKYLANE is a release `skylane`",
        "",
        f"{args.uavs} UAVs, {args.stations} stations, {args.episodes} training episodes of ours; SB3 "
        "trains on the same number of transitions with DdqnConfig's hyper-parameters "
        "(`scripts/sb3_crosscheck.py`). Plateau: mean total reward of the last "
        f"{PLATEAU} training episodes (with exploration). Held out: the greedy policy on "
        f"{HELDOUT_EPISODES} held-out seeds ({HELDOUT_SEED}-"
        f"{HELDOUT_SEED + HELDOUT_EPISODES - 1}).",
        *variant_lines(args),
        "",
        "| seed | transitions | ours, plateau | SB3, plateau | ours, held out | SB3, held out |",
        "|---|---|---|---|---|---|",
    ]
    lines += [f"| {r['seed_index']} | {r['transitions']} | {r['ours_plateau']:.2f} | "
              f"{r['sb3_plateau']:.2f} | {r['ours_heldout']:.2f} | {r['sb3_heldout']:.2f} |"
              for r in table]
    lines += ["", "| measure | ours (mean ± 95% CI) | SB3 | ours − SB3 (Welch 95% CI) | verdict |",
              "|---|---|---|---|---|"]
    for name, key, _, _ in MEASURES:
        ours = [r[f"ours_{key}"] for r in table]
        sb3 = [r[f"sb3_{key}"] for r in table]
        (om, oh), (sm, sh) = mean_ci(ours), mean_ci(sb3)
        diff, half = welch_ci(ours, sb3)
        d = 3 if "collision" in key else 2
        lines.append(f"| {name} | {om:.{d}f} ± {oh:.{d}f} | {sm:.{d}f} ± {sh:.{d}f} | "
                     f"{diff:+.{d}f} ± {half:.{d}f} | {verdict(diff, half)} |")
    (args.out / "README.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main(argv) -> int:
    """The study on `argv`; a failed step is one line and exit status 1."""
    try:
        return compare(parse_args(argv))
    except (Failure, subprocess.CalledProcessError) as e:
        print(f"sb3_seeds: {e}", file=sys.stderr)
        return 1


def compare(args) -> int:
    """Both learners on every seed, then the report and the curves."""
    args.out.mkdir(parents=True, exist_ok=True)
    ensure_sb3()
    if args.ours_config:
        args.scenario = variant_scenario(args)
    table = []
    for k in range(args.seeds):
        table.append(seed_row(args, k))
        r = table[-1]
        print(f"seed {k}: held out ours {r['ours_heldout']:.2f}, SB3 {r['sb3_heldout']:.2f}",
              flush=True)
    write_report(args, table)
    draw_sb3_curves(args.bin, args.out / "curves",
                    [args.out / f"k{k}" / "sb3" for k in range(args.seeds)])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
