"""How UAVs collide in one or more runs, and whether the learners could have seen it coming:
for each collision step, how many UAVs collided; for each pair of UAVs that collided
together, whether they were in one lane or adjacent lanes one decision step before and
whether either changed lane, their longitudinal distance then, and whether each was among
the other's M nearest UAVs by the `rl` encoder's distance (along the road and in
altitude: `Observation::nearest`), i.e. whether the state the learner saw held the UAV it
then hit. A step-0 collision has no step before it and is counted apart.
Usage: python -m skylane_research.tools.collision_anatomy [--neighbours M] STEPS...
(each the steps.csv, or steps.parquet, of a run)
"""

from __future__ import annotations

import argparse
from collections import Counter, defaultdict
from dataclasses import dataclass, field

from ..traces import read_table


@dataclass
class Anatomy:
    """What the collisions of one trace look like."""

    collided_per_step: Counter = field(default_factory=Counter)
    at_step_zero: int = 0
    pairs: Counter = field(default_factory=Counter)
    partner_visible: int = 0
    partner_hidden: int = 0
    gaps_m: list = field(default_factory=list)


def by_step(rows: list[dict]) -> dict:
    """The rows keyed by (episode, step), then by UAV."""
    steps = defaultdict(dict)
    for r in rows:
        steps[(int(r["episode"]), int(r["step"]))][r["uav"]] = r
    return steps


def distance_sq(a: dict, b: dict) -> float:
    """The encoder's squared distance: along the road (x, the corridor's heading) and in
    altitude (z); lanes are altitudes, so SUMO's lateral y is not counted."""
    return (float(a["x"]) - float(b["x"])) ** 2 + (float(a["z"]) - float(b["z"])) ** 2


def among_nearest(step: dict, ego: dict, other: dict, m: int) -> bool:
    """Whether `other` is among the `m` UAVs of `step` nearest to `ego`."""
    mine = distance_sq(ego, other)
    closer = sum(1 for u, r in step.items() if u != ego["uav"] and distance_sq(ego, r) < mine)
    return closer < m


def pair_kind(before: tuple[dict, dict], now: tuple[dict, dict]) -> str:
    """`same lane` or `lanes N apart` one step before, and whether either changed lane."""
    apart = abs(int(before[0]["lane"]) - int(before[1]["lane"]))
    kind = "same lane" if apart == 0 else f"lanes {apart} apart"
    if any(r["action"].startswith("LANE") for r in now):
        kind += ", a lane change"
    return kind


def anatomy(rows: list[dict], neighbours: int) -> Anatomy:
    """Counts the collisions of one trace's rows."""
    out = Anatomy()
    steps = by_step(rows)
    for (episode, step), uavs in steps.items():
        hit = [r for r in uavs.values() if r["collided"] == "true"]
        if not hit:
            continue
        out.collided_per_step[len(hit)] += 1
        if step == 0:
            out.at_step_zero += 1
            continue
        before = steps.get((episode, step - 1), {})
        if len(hit) != 2 or any(r["uav"] not in before for r in hit):
            continue
        a, b = before[hit[0]["uav"]], before[hit[1]["uav"]]
        out.pairs[pair_kind((a, b), (hit[0], hit[1]))] += 1
        out.gaps_m.append(abs(float(a["x"]) - float(b["x"])))
        for ego, other in ((a, b), (b, a)):
            if among_nearest(before, ego, other, neighbours):
                out.partner_visible += 1
            else:
                out.partner_hidden += 1
    return out


def report(name: str, found: Anatomy, neighbours: int) -> list[str]:
    """The lines printed for one trace."""
    lines = [f"{name}: collision steps by UAVs collided {sorted(found.collided_per_step.items())}, "
             f"{found.at_step_zero} at step 0 (no step before)"]
    pairs = sum(found.pairs.values())
    lines.append(f"  {pairs} two-UAV collisions after step 0, one step before:")
    lines += [f"    {kind}: {n}" for kind, n in found.pairs.most_common()]
    seen = found.partner_visible + found.partner_hidden
    if seen:
        lines.append(f"  the partner among the {neighbours} nearest: {found.partner_visible} of {seen} "
                     f"({found.partner_visible / seen:.0%})")
    if found.gaps_m:
        gaps = sorted(found.gaps_m)
        median, p10, p90 = (quantile(gaps, q) for q in (0.5, 0.1, 0.9))
        lines.append(f"  |dx| one step before (m): median {median:.1f}, p10 {p10:.1f}, p90 {p90:.1f}")
    return lines


def quantile(ordered: list[float], q: float) -> float:
    """The value at fraction `q` of a sorted list (the nearest rank below)."""
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def main(argv: list[str] | None = None) -> None:
    """Prints each trace's collision anatomy."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--neighbours", type=int, default=4, help="the encoder's M1 (default 4)")
    parser.add_argument("steps", nargs="+", help="steps.csv or steps.parquet of a run")
    args = parser.parse_args(argv)
    for path in args.steps:
        print("\n".join(report(path, anatomy(read_table(path), args.neighbours), args.neighbours)))


if __name__ == "__main__":
    main()
