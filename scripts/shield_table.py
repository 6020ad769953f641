"""The table of results/shield/README.md, from the eval grids under OUT/{none,ttc}/*/.

Per policy and UAV count, with the shield off (none) and on (ttc): episodes, collision
rate (collided UAVs / UAVs, mean over episodes), episodes with a collision, total reward
(mean, 95% CI half-width), and with the shield on its override rate (overridden
UAV-steps / UAV-steps) and the UAV-steps it predicted unavoidable.
Usage: shield_table.py OUT [--merge MERGED.csv]   (prints Markdown; --merge writes every
row of every grid into one eval.csv for `skylane plot`)
"""

import csv
import glob
import math
import statistics
import sys
from collections import defaultdict

# Student t 97.5% quantiles for small samples (df 1-30), then the normal value.
T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201,
        2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074,
        2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042]


def mean_ci(values):
    n = len(values)
    mean = statistics.fmean(values)
    if n < 2:
        return mean, float("nan")
    t = T975[n - 2] if n - 1 <= len(T975) else 1.96
    return mean, t * statistics.stdev(values) / math.sqrt(n)


def main():
    out = sys.argv[1]
    merge = sys.argv[sys.argv.index("--merge") + 1] if "--merge" in sys.argv else None
    rows, header = [], None
    for path in sorted(glob.glob(f"{out}/none/*/eval.csv") + glob.glob(f"{out}/ttc/*/eval.csv")):
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            header = header or reader.fieldnames
            rows.extend(reader)
    if not rows:
        sys.exit(f"no eval.csv under {out}/none or {out}/ttc")
    if merge:
        with open(merge, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=header)
            writer.writeheader()
            writer.writerows(rows)
    groups = defaultdict(list)
    for r in rows:
        groups[(r["policy"], int(r["uavs_grid"]), r["shield"])].append(r)
    print("| policy | UAVs | episodes | collision rate, none | collision rate, ttc "
          "| episodes with a collision, none / ttc | total reward, none | total reward, ttc "
          "| override rate, ttc | unavoidable UAV-steps, ttc |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    keys = sorted({(p, u) for p, u, _ in groups}, key=lambda k: (k[0], k[1]))
    for policy, uavs in keys:
        none = groups.get((policy, uavs, "none"), [])
        ttc = groups.get((policy, uavs, "ttc"), [])
        def rate(rs):
            return f"{statistics.fmean(float(r['collision_rate']) for r in rs):.4f}" if rs else "-"
        def hit(rs):
            return str(sum(int(r["collided_uavs"]) > 0 for r in rs)) if rs else "-"
        def reward(rs):
            if not rs:
                return "-"
            m, h = mean_ci([float(r["total_reward"]) for r in rs])
            return f"{m:.2f} ± {h:.2f}"
        override = (f"{statistics.fmean(float(r['shield_override_rate']) for r in ttc):.4f}"
                    if ttc else "-")
        unavoidable = str(sum(int(r["shield_unavoidable"]) for r in ttc)) if ttc else "-"
        n = f"{len(none)} / {len(ttc)}"
        print(f"| {policy} | {uavs} | {n} | {rate(none)} | {rate(ttc)} | {hit(none)} / {hit(ttc)} "
              f"| {reward(none)} | {reward(ttc)} | {override} | {unavoidable} |")
    print()
    print("Override rate per policy (mean over its shielded episodes, all UAV counts):")
    for policy in sorted({p for p, _, _ in groups}):
        ttc = [r for (p, _, mode), rs in groups.items() if p == policy and mode == "ttc" for r in rs]
        if ttc:
            mean = statistics.fmean(float(r["shield_override_rate"]) for r in ttc)
            print(f"- {policy}: {mean:.4f} over {len(ttc)} episodes")


if __name__ == "__main__":
    main()
