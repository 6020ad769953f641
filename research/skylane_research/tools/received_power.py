"""How the paper's received-power range [P_min, P_max] = [-100, -80] dBm sits against our
link budget: the received power of every UAV x station link, and of each UAV's best
station, at random positions over the bundled corridor's lanes and altitudes, from
`skylane channel` (TR 36.777, eqs. 1-8, mean fading).

    python -m skylane_research.tools.received_power --bin target/release/skylane

We keep P_min as the candidate threshold (`[channel] candidate_threshold_dbm`) and do not
clamp at P_max; this prints why: nearly every link, and every best link, is above it.
"""

from __future__ import annotations

import argparse
import csv
import io
import random
import subprocess
import sys
import tempfile
from pathlib import Path

from ..checkout import ROOT

P_MIN_DBM, P_MAX_DBM = -100.0, -80.0
LANE_Y_M = (-36.0, -28.0, -20.0, -12.0, -4.0)
LANE_Z_M = (50.0, 75.0, 100.0, 125.0, 150.0)


def positions(count: int, seed: int) -> str:
    """`count` UAV positions on the corridor's lanes, as `skylane channel` reads them."""
    rng = random.Random(seed)
    lines = ["uav,x,y,z"]
    for n in range(count):
        lane = rng.randrange(len(LANE_Y_M))
        lines.append(f"u{n},{rng.uniform(0, 3000):.1f},{LANE_Y_M[lane]},{LANE_Z_M[lane]}")
    return "\n".join(lines) + "\n"


def probe(binary: Path, text: str) -> list[dict]:
    """The link rows of `skylane channel` for these positions, without fading."""
    with tempfile.NamedTemporaryFile("w", suffix=".csv") as file:
        file.write(text)
        file.flush()
        out = subprocess.run([str(binary), "channel", "--scenario",
                              str(ROOT / "sumo-scenarios/aerial-highway"), "--positions",
                              file.name, "--no-fading", "--format", "csv"],
                             check=True, capture_output=True, text=True).stdout
    return [r for r in csv.DictReader(io.StringIO(out)) if r["kind"] == "TBS"]


def quantiles(values: list[float]) -> str:
    """p10 / p50 / p90 of `values`, in dBm."""
    ordered = sorted(values)
    pick = [ordered[int(q * (len(ordered) - 1))] for q in (0.1, 0.5, 0.9)]
    return " / ".join(f"{v:.1f}" for v in pick)


def main(argv: list[str]) -> int:
    """Prints the two distributions and the shares above P_max."""
    parser = argparse.ArgumentParser(prog="python -m skylane_research.tools.received_power",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", type=Path, required=True)
    parser.add_argument("--uavs", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    links = probe(args.bin, positions(args.uavs, args.seed))
    power = [float(r["rx_power_dbm"]) for r in links]
    best: dict[str, float] = {}
    for row in links:
        best[row["uav"]] = max(best.get(row["uav"], -1e9), float(row["rx_power_dbm"]))
    above = lambda values: sum(v > P_MAX_DBM for v in values) / len(values)
    print(f"{len(links)} UAV x station links at {args.uavs} positions (10 stations, seed 42 layout)")
    print(f"every link:       p10 / p50 / p90 {quantiles(power)} dBm; above {P_MAX_DBM:.0f} dBm: {above(power):.2f}")
    print(f"best per UAV:     p10 / p50 / p90 {quantiles(list(best.values()))} dBm; above {P_MAX_DBM:.0f} dBm: {above(list(best.values())):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
