"""Constructed pieces of an OUT that the README tests share: published runs and
summary rows."""

import json

COLUMNS = ("policy", "epsilon", "total_reward", "steps")


def publish(out, run, seed, status, totals, steps, greedy=(), uavs=5) -> None:
    """A published training run, OUT/curves/u<M>/<run>-seed<k>/: its status, its curve
    and its greedy evaluations, (episodes trained, greedy return) pairs."""
    d = out / "curves" / f"u{uavs}" / f"{run}-seed{seed}"
    d.mkdir(parents=True)
    (d / "status.json").write_text(json.dumps(status))
    lines = [",".join(COLUMNS)] + [f"{run},0.05,{t},{s}" for t, s in zip(totals, steps)]
    (d / "train.csv").write_text("\n".join(lines) + "\n")
    rows = ["after_episodes,total_reward"] + [f"{a},{t}" for a, t in greedy]
    (d / "greedy.csv").write_text("\n".join(rows) + "\n")


def summary_row(policy, uavs, shield="none", trained="none", **values) -> dict:
    """summary-stations.csv's row of `policy` at `uavs`, each value (mean, CI half-width)."""
    row = {"policy": policy, "shield": shield, "trained_shield": trained, "uavs": str(uavs),
           "stations": "10"}
    for name, (mean, half) in values.items():
        row[f"{name}_mean"], row[f"{name}_ci95"] = str(mean), str(half)
    return row
