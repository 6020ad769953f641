"""What the shield did in one run: its overrides by kind (chosen -> executed), how many
choices lay outside their mask, and each UAV-step it predicted unavoidable, with the UAVs
near it in its lane over that step and the one before.
Usage: python -m skylane_research.tools.shield_overrides STEPS   (the steps.csv, or
steps.parquet, of a `skylane run --shield ttc`)
"""

import sys
from collections import Counter

from ..traces import read_table

LETTER = {"LANE_LEFT": "L", "IDLE": "I", "LANE_RIGHT": "R", "FASTER": "F", "SLOWER": "S"}


def main():
    """Prints the overrides, the choices outside their mask and each unavoidable UAV-step."""
    rows = read_table(sys.argv[1])
    kinds = Counter((r["shield_override"], r["shield_chosen"], r["action"])
                    for r in rows if r["shield_override"] != "none")
    print(f"{len(rows)} UAV-steps, {sum(kinds.values())} overridden")
    for (how, chosen, action), n in kinds.most_common():
        print(f"  {how:<12} {chosen:>10} -> {action:<10} {n}")
    outside = sum(LETTER[r["shield_chosen"]] not in r["shield_mask"] for r in rows)
    print(f"choices outside their mask: {outside}")
    for r in (r for r in rows if r["shield_unavoidable"] == "true"):
        print(f"unavoidable: episode {r['episode']} step {r['step']} {r['uav']} lane {r['lane']}")
        before = str(int(r["step"]) - 1)
        for q in rows:
            near = abs(float(q["x"]) - float(r["x"])) < 40
            if q["episode"] == r["episode"] and q["step"] in (before, r["step"]) and near:
                print(f"  step {q['step']} {q['uav']:>6} x {float(q['x']):8.2f} lane {q['lane']} "
                      f"speed {float(q['speed']):5.2f} {q['shield_chosen']:>10} -> {q['action']:<10} "
                      f"mask {q['shield_mask']}")


if __name__ == "__main__":
    main()
