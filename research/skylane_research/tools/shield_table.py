"""The table of results/shield/README.md, from the eval grids under OUT/{none,ttc,ttc-trained}/*/
(ttc-trained: learners trained with the shield, evaluated with it).

Per policy and UAV count, with the shield off (none) and on (ttc): episodes, collision
rate (collided UAVs / UAVs, mean over episodes), episodes with a collision, total reward
(mean, 95% CI half-width), and with the shield on its override rate (overridden
UAV-steps / UAV-steps) and the UAV-steps it predicted unavoidable.
Usage: python -m skylane_research.tools.shield_table OUT [--merge MERGED.csv]   (prints
Markdown; --merge writes every row of every grid into one eval.csv for `skylane plot`)
"""

import csv
import glob
import statistics
import sys
from collections import defaultdict

from ..ci import mean_ci


def read_grids(out: str) -> tuple[list[dict], list[str] | None]:
    """Every eval row under OUT's grids, and the first grid's columns."""
    rows, header = [], None
    for path in sorted(glob.glob(f"{out}/none/*/eval.csv") + glob.glob(f"{out}/ttc/*/eval.csv")
                       + glob.glob(f"{out}/ttc-trained/*/eval.csv")):
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            header = header or reader.fieldnames
            for row in reader:
                # A learner trained with the shield is its own series ("ddqn-trained-ttc").
                if "/ttc-trained/" in path:
                    row["policy"] = f"{row['policy']}-trained-ttc"
                rows.append(row)
    return rows, header


def write_merged(path: str, rows: list[dict], header: list[str]) -> None:
    """Every grid's rows in one eval.csv."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=header)
        writer.writeheader()
        writer.writerows(rows)


def rate(rows: list[dict]) -> str:
    """The mean collision rate, or '-' without episodes."""
    return f"{statistics.fmean(float(r['collision_rate']) for r in rows):.4f}" if rows else "-"


def hit(rows: list[dict]) -> str:
    """How many episodes had a collision, or '-' without episodes."""
    return str(sum(int(r["collided_uavs"]) > 0 for r in rows)) if rows else "-"


def reward(rows: list[dict]) -> str:
    """The mean total reward and its CI half-width, or '-' without episodes."""
    if not rows:
        return "-"
    m, h = mean_ci([float(r["total_reward"]) for r in rows])
    return f"{m:.2f} ± {h:.2f}"


def print_table(groups: dict) -> None:
    """The Markdown table: one row per policy and UAV count, both shield modes beside."""
    print("| policy | UAVs | episodes | collision rate, none | collision rate, ttc "
          "| episodes with a collision, none / ttc | total reward, none | total reward, ttc "
          "| override rate, ttc | unavoidable UAV-steps, ttc |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    keys = sorted({(p, u) for p, u, _ in groups}, key=lambda k: (k[0], k[1]))
    for policy, uavs in keys:
        none = groups.get((policy, uavs, "none"), [])
        ttc = groups.get((policy, uavs, "ttc"), [])
        override = (f"{statistics.fmean(float(r['shield_override_rate']) for r in ttc):.4f}"
                    if ttc else "-")
        unavoidable = str(sum(int(r["shield_unavoidable"]) for r in ttc)) if ttc else "-"
        n = f"{len(none)} / {len(ttc)}"
        print(f"| {policy} | {uavs} | {n} | {rate(none)} | {rate(ttc)} | {hit(none)} / {hit(ttc)} "
              f"| {reward(none)} | {reward(ttc)} | {override} | {unavoidable} |")


def print_safety_cost(groups: dict) -> None:
    """ddqn's mean total reward without the shield, with it at eval, and trained with it."""
    print("The cost of safety, ddqn's mean total reward (three decimals):")
    for uavs in sorted({u for p, u, _ in groups if p == "ddqn"}):
        cells = [("ddqn, no shield", ("ddqn", uavs, "none")),
                 ("ddqn, shield at eval", ("ddqn", uavs, "ttc")),
                 ("ddqn-trained-ttc, shield", ("ddqn-trained-ttc", uavs, "ttc"))]
        parts = [f"{name} {statistics.fmean(float(r['total_reward']) for r in groups[key]):.3f}"
                 for name, key in cells if key in groups]
        print(f"- {uavs} UAVs: " + "; ".join(parts))


def print_override_rates(groups: dict) -> None:
    """Each policy's mean override rate over its shielded episodes."""
    print("Override rate per policy (mean over its shielded episodes, all UAV counts):")
    for policy in sorted({p for p, _, _ in groups}):
        ttc = [r for (p, _, mode), rs in groups.items() if p == policy and mode == "ttc" for r in rs]
        if ttc:
            mean = statistics.fmean(float(r["shield_override_rate"]) for r in ttc)
            print(f"- {policy}: {mean:.4f} over {len(ttc)} episodes")


def main():
    """The table and its summaries for OUT (argv), and the merged eval.csv with --merge."""
    out = sys.argv[1]
    merge = sys.argv[sys.argv.index("--merge") + 1] if "--merge" in sys.argv else None
    rows, header = read_grids(out)
    if not rows:
        sys.exit(f"no eval.csv under {out}/none or {out}/ttc")
    if merge:
        write_merged(merge, rows, header)
    groups = defaultdict(list)
    for r in rows:
        groups[(r["policy"], int(r["uavs_grid"]), r["shield"])].append(r)
    print_table(groups)
    print()
    print_safety_cost(groups)
    print()
    print_override_rates(groups)


if __name__ == "__main__":
    main()
