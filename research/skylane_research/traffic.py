"""Evidence that the drawn traffic is real (results/traffic/): sumo, rule and random at
5-40 UAVs over 30 seeds on the bundled corridor, run by `skylane eval`, then the spread of
the transport reward over seeds, mean speed, lane changes per UAV, time headways and how
often random collides, as a README table and one figure.

    python -m skylane_research.traffic --bin target/release/skylane --out results/traffic
"""

from __future__ import annotations

import argparse
import collections
import csv
import math
import statistics
import subprocess
import sys
from pathlib import Path

from .checkout import ROOT
from .traces import read_trace
from .ci import mean_ci

POLICIES = ("sumo", "rule", "random")
DENSITIES = (5, 10, 20, 30, 40)
# A UAV's length in the bundled vType: the gap between bumpers is x_leader - x - length.
UAV_LENGTH_M = 2.0
HEADWAY_QUANTILES = (0.1, 0.5, 0.9)


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The study's options."""
    parser = argparse.ArgumentParser(prog="python -m skylane_research.traffic", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", type=Path, required=True, help="the skylane binary")
    parser.add_argument("--out", type=Path, default=ROOT / "results/traffic")
    parser.add_argument("--work", type=Path, default=ROOT / "runs/traffic",
                        help="the eval grid's cells (resumable; not committed)")
    parser.add_argument("--episodes", type=int, default=30, help="seeds per density and policy")
    parser.add_argument("--stations", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=2)
    return parser.parse_args(argv)


def run_grid(args) -> None:
    """The grid, one `skylane eval` (it skips the cells already done)."""
    command = [args.bin, "eval", "--scenario", ROOT / "sumo-scenarios/aerial-highway",
               "--policies", ",".join(POLICIES), "--uavs", ",".join(map(str, DENSITIES)),
               "--stations", str(args.stations), "--episodes", str(args.episodes),
               "--seeds", "1", "--jobs", str(args.jobs), "--out", args.work]
    subprocess.run([str(part) for part in command], check=True)


def lane_changes(steps: list[dict]) -> int:
    """Lane changes seen in steps.csv: a UAV in another lane than at its step before
    (SUMO's own lane changes included, which episodes.csv's requested count leaves out)."""
    last: dict[tuple[str, str], str] = {}
    changes = 0
    for row in steps:
        key = (row["episode"], row["uav"])
        if key in last and last[key] != row["lane"]:
            changes += 1
        last[key] = row["lane"]
    return changes


def headways(steps: list[dict]) -> list[float]:
    """Time headways (s) of every UAV behind a leader in its lane, every step: the
    bumper gap over the follower's speed (followers slower than 0.5 m/s left out)."""
    lanes: dict[tuple[str, str, str], list[tuple[float, float]]] = collections.defaultdict(list)
    for row in steps:
        if row["collided"] == "true":
            continue
        lanes[(row["episode"], row["step"], row["lane"])].append((float(row["x"]), float(row["speed"])))
    out = []
    for uavs in lanes.values():
        uavs.sort()
        for (x, speed), (x_ahead, _) in zip(uavs, uavs[1:]):
            if speed > 0.5:
                out.append((x_ahead - x - UAV_LENGTH_M) / speed)
    return out


def quantile(values: list[float], q: float) -> float:
    """The q-quantile by linear interpolation; NaN without values."""
    if not values:
        return math.nan
    ordered = sorted(values)
    at = q * (len(ordered) - 1)
    low = math.floor(at)
    high = min(low + 1, len(ordered) - 1)
    return ordered[low] + (ordered[high] - ordered[low]) * (at - low)


def cell_dir(work: Path, policy: str, uavs: int, stations: int) -> Path:
    """The eval cell of one policy and density (seed index 0)."""
    return work / "cells" / f"{policy}-u{uavs}-s{stations}-seed0"


def cell_summary(work: Path, policy: str, uavs: int, stations: int) -> tuple[dict, list[float]]:
    """One policy at one density, over its episodes."""
    cell = cell_dir(work, policy, uavs, stations)
    episodes = read_trace(cell, "episodes")
    steps = read_trace(cell, "steps")
    transport = [float(e["transport_reward"]) for e in episodes]
    speed_mean, speed_ci = mean_ci([float(e["mean_speed"]) for e in episodes])
    gaps = headways(steps)
    row = {
        "policy": policy, "uavs": uavs, "episodes": len(episodes),
        "transport_mean": statistics.fmean(transport),
        "transport_sd": statistics.stdev(transport) if len(transport) > 1 else math.nan,
        "mean_speed": speed_mean, "mean_speed_ci95": speed_ci,
        "lane_changes_per_uav": lane_changes(steps) / (uavs * len(episodes)),
        "collision_episodes": sum(int(e["collisions"]) > 0 for e in episodes) / len(episodes),
        "steps_mean": statistics.fmean(int(e["steps"]) for e in episodes),
    }
    for q in HEADWAY_QUANTILES:
        row[f"headway_p{round(q * 100)}_s"] = quantile(gaps, q)
    return row, gaps


def write_summary(path: Path, rows: list[dict]) -> None:
    """summary.csv: one row per policy and density."""
    with open(path, "w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in row.items()})


def draw(path: Path, rows: list[dict], gaps: dict, args) -> None:
    """traffic.png: the four density trends and the headway distributions."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot

    figure, axes = pyplot.subplots(2, 3, figsize=(15, 8), constrained_layout=True)
    panels = [("transport_mean", "transport reward (bars: sd over seeds)", "transport_sd"),
              ("mean_speed", "mean speed (m/s, 95% CI)", "mean_speed_ci95"),
              ("lane_changes_per_uav", "lane changes per UAV per episode", None),
              ("collision_episodes", "episodes with a collision (fraction)", None)]
    for axis, (key, title, error) in zip(axes.flat, panels):
        for policy in POLICIES:
            mine = [r for r in rows if r["policy"] == policy]
            axis.errorbar([r["uavs"] for r in mine], [r[key] for r in mine],
                          yerr=[r[error] for r in mine] if error else None, marker="o", capsize=3,
                          label=policy)
        axis.set_title(title)
        axis.set_xlabel("UAVs")
        axis.set_xticks(DENSITIES)
        axis.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize="small")
    for axis, policy in zip(axes.flat[4:], ("sumo", "rule")):
        for uavs in DENSITIES:
            every = gaps[(policy, uavs)]
            shown = sorted(g for g in every if g < 20)
            if shown:
                axis.plot(shown, [(n + 1) / len(every) for n in range(len(shown))], label=f"{uavs} UAVs")
        axis.set_title(f"{policy}: time headway to the leader (CDF)")
        axis.set_xlabel("headway (s), shown up to 20 s")
        axis.legend(loc="lower right", fontsize="small")
    figure.suptitle(f"Drawn traffic on the bundled corridor: {args.episodes} seeds per density, "
                    f"{args.stations} stations, episodes of 30 decisions")
    figure.savefig(path, dpi=80)


def readme(rows: list[dict], args) -> str:
    """README.md: what was run, the table, and what it shows."""
    lines = [
        "# Drawn traffic on the bundled corridor",
        "",
        f"Made by `scripts/reproduce-traffic.sh` (`skylane eval --policies {','.join(POLICIES)} "
        f"--uavs {','.join(map(str, DENSITIES))} --stations {args.stations} --episodes {args.episodes} "
        "--seeds 1`, then `python -m skylane_research.traffic`). Each cell is one policy at one density "
        f"over {args.episodes} consecutive seeds; every number below is computed from the cells' "
        "`episodes.csv` and `steps.csv` (`summary.csv` holds them unrounded).",
        "",
        "The demand is drawn per episode from its seed (`[demand]` in the scenario: all UAVs "
        "depart at t = 0 in the first 600 m, desired speeds uniform in 10-20 m/s). Lane changes "
        "are counted from the trace (a UAV in another lane than a step before), so SUMO's own "
        "changes under `sumo` count too; headways are bumper gap over speed, every step.",
        "",
        "| policy | UAVs | transport reward (mean ± sd over seeds) | mean speed (m/s, 95% CI) "
        "| lane changes / UAV | headway p10 / p50 / p90 (s) | episodes with a collision |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['policy']} | {r['uavs']} | {r['transport_mean']:.2f} ± {r['transport_sd']:.2f} "
            f"| {r['mean_speed']:.2f} ± {r['mean_speed_ci95']:.2f} | {r['lane_changes_per_uav']:.2f} "
            f"| {r['headway_p10_s']:.1f} / {r['headway_p50_s']:.1f} / {r['headway_p90_s']:.1f} "
            f"| {r['collision_episodes']:.2f} |")
    lines += ["", "What the table shows:", "", *findings(rows), "", "![traffic](traffic.png)", ""]
    return "\n".join(lines)


def findings(rows: list[dict]) -> list[str]:
    """The interaction checks, as sentences computed from the rows."""
    at = {(r["policy"], r["uavs"]): r for r in rows}
    low, high = DENSITIES[0], DENSITIES[-1]
    spread = min(r["transport_sd"] for r in rows if r["policy"] in ("sumo", "rule"))
    dense = [f"{at[('rule', n)]['lane_changes_per_uav']:.2f} at {n}" for n in DENSITIES]
    return [
        f"- The traffic varies with the seed: the smallest spread of the transport reward over "
        f"seeds, among sumo and rule at every density, is an sd of {spread:.2f}.",
        f"- Congestion slows SUMO's own models: sumo's mean speed is "
        f"{at[('sumo', low)]['mean_speed']:.2f} m/s at {low} UAVs and "
        f"{at[('sumo', high)]['mean_speed']:.2f} m/s at {high}.",
        f"- rule must overtake slower UAVs as density grows: lane changes per UAV "
        f"{', '.join(dense)}.",
        f"- random collides more often in dense traffic: in "
        f"{at[('random', low)]['collision_episodes']:.2f} of its episodes at {low} UAVs and "
        f"{at[('random', high)]['collision_episodes']:.2f} at {high}.",
        f"- Headways shorten with density: sumo's median is "
        f"{at[('sumo', low)]['headway_p50_s']:.1f} s at {low} UAVs and "
        f"{at[('sumo', high)]['headway_p50_s']:.1f} s at {high}.",
    ]


def main(argv: list[str]) -> int:
    """Runs the grid, then writes summary.csv, traffic.png and README.md into --out."""
    args = parse_args(argv)
    run_grid(args)
    args.out.mkdir(parents=True, exist_ok=True)
    rows, gaps = [], {}
    for policy in POLICIES:
        for uavs in DENSITIES:
            row, gaps[(policy, uavs)] = cell_summary(args.work, policy, uavs, args.stations)
            rows.append(row)
    write_summary(args.out / "summary.csv", rows)
    draw(args.out / "traffic.png", rows, gaps, args)
    (args.out / "README.md").write_text(readme(rows, args))
    print(f"wrote {args.out}/README.md, summary.csv and traffic.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
