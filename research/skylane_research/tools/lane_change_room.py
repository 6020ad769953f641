"""Whether a policy changes lanes only where there is room: for every UAV and decision step
and each side with a lane, the distance along the road from the UAV to the nearest UAV in
that lane one decision step before (the state the policy saw: a steps row holds the
positions after its step's action), binned; per bin, how often the policy changed into
that lane, and how many of those changes ended in a collision on that step. A policy that
sees the room changes lanes less the nearer the nearest UAV is; one that does not, as
often into a UAV alongside as into an empty lane.
Usage: python -m skylane_research.tools.lane_change_room [--lanes L] STEPS...
(each the steps.csv, or steps.parquet, of a run)
"""

from __future__ import annotations

import argparse
from collections import Counter
from dataclasses import dataclass, field

from ..traces import read_table
from .collision_anatomy import by_step

#: Upper edges (m) of the distance bins; the last bin is open.
BIN_EDGES_M = (3.0, 6.0, 12.0, 25.0)
#: The actions that change lane, and the side they go to (+1 up, -1 down).
LANE_CHANGES = {"LANE_LEFT": 1, "LANE_RIGHT": -1}


@dataclass
class Room:
    """Per distance bin: sides offered, lane changes taken into them, and collisions."""

    offered: Counter = field(default_factory=Counter)
    taken: Counter = field(default_factory=Counter)
    collided: Counter = field(default_factory=Counter)


def bin_label(distance_m: float) -> str:
    """The bin a distance falls in, as `a-b m`, `<b m` or `>a m`."""
    low = 0.0
    for edge in BIN_EDGES_M:
        if distance_m < edge:
            return f"<{edge:g} m" if low == 0.0 else f"{low:g}-{edge:g} m"
        low = edge
    return f">{low:g} m"


def labels() -> list[str]:
    """Every bin's label, nearest first."""
    return [bin_label(e - 1e-9) for e in BIN_EDGES_M] + [bin_label(BIN_EDGES_M[-1])]


def nearest_in_lane(before: dict, ego: dict, lane: int) -> float:
    """Distance along the road from `ego` to the nearest other UAV in `lane` (inf if none)."""
    x = float(ego["x"])
    gaps = [abs(float(r["x"]) - x) for u, r in before.items()
            if u != ego["uav"] and int(r["lane"]) == lane]
    return min(gaps, default=float("inf"))


def room(rows: list[dict], lanes: int) -> Room:
    """Counts the sides offered and taken in one trace's rows (invalid actions skipped)."""
    out = Room()
    steps = by_step(rows)
    for (episode, step), uavs in steps.items():
        before = steps.get((episode, step - 1))
        if not before:
            continue
        for uav, now in uavs.items():
            if uav not in before or now.get("invalid") == "true":
                continue
            lane = int(before[uav]["lane"])
            for side in (1, -1):
                if not 0 <= lane + side < lanes:
                    continue
                label = bin_label(nearest_in_lane(before, before[uav], lane + side))
                out.offered[label] += 1
                if LANE_CHANGES.get(now["action"]) == side:
                    out.taken[label] += 1
                    out.collided[label] += now["collided"] == "true"
    return out


def report(name: str, found: Room) -> list[str]:
    """The lines printed for one trace: one per bin."""
    lines = [f"{name}: nearest UAV in the lane beside, one step before | sides offered | "
             "changed into it | of those, collided"]
    for label in labels():
        offered, taken = found.offered[label], found.taken[label]
        share = taken / offered if offered else 0.0
        lines.append(f"  {label:>8} | {offered:6} | {taken:5} ({share:.3f}) | {found.collided[label]}")
    return lines


def main(argv: list[str] | None = None) -> None:
    """Prints each trace's lane-change room table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lanes", type=int, default=5, help="lanes of the corridor (default 5)")
    parser.add_argument("steps", nargs="+", help="steps.csv or steps.parquet of a run")
    args = parser.parse_args(argv)
    for path in args.steps:
        print("\n".join(report(path, room(read_table(path), args.lanes))))


if __name__ == "__main__":
    main()
