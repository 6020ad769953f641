"""The stages' wall times: laps appended to work/timings.jsonl as a stage goes, summed
into OUT/timings.json by the report."""

import json
import threading
import time
from pathlib import Path


class StageClock:
    """A stage's wall time, appended to work/timings.jsonl in parts: each `lap` adds the
    seconds since the last one. The train stage laps after every chunk, so a run killed
    mid-stage (at a session's end, say) loses at most one chunk's time, not the stage's.
    Each lap names the densities of its invocation (see `write_timings`)."""

    def __init__(self, work: Path, stage: str, uavs: list[int]):
        self.path, self.stage, self.uavs = work / "timings.jsonl", stage, sorted(uavs)
        self.last = time.monotonic()
        self.lock = threading.Lock()

    def lap(self) -> None:
        """Appends the seconds since the last lap (training threads lap concurrently)."""
        with self.lock:
            now = time.monotonic()
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with self.path.open("a") as f:
                f.write(json.dumps({"stage": self.stage, "wall_s": round(now - self.last, 1),
                                    "uavs": self.uavs}) + "\n")
            self.last = now


def timed(args, name: str, stage) -> None:
    """Runs a stage and adds its wall time to work/timings.jsonl (every invocation,
    resumed ones included, and an interrupted one up to its last lap); the report sums
    them into OUT/timings.json."""
    args.clock = StageClock(args.work, name, args.uavs)
    try:
        stage()
    finally:
        args.clock.lap()
    if name == "report":
        write_timings(args)


def write_timings(args) -> None:
    """OUT/timings.json: wall seconds per stage on this machine, the only file of OUT
    that depends on the machine's speed. Laps of an invocation with a density this report
    leaves out are not counted: a --work shared with a run that grows the grid (--uavs
    5,...,40 going while 5,...,30 are reported) holds time spent on results not in OUT.
    Laps from before they named their densities count."""
    totals: dict[str, float] = {}
    for line in (args.work / "timings.jsonl").read_text().splitlines():
        entry = json.loads(line)
        if not set(entry.get("uavs", args.uavs)) <= set(args.uavs):
            continue
        totals[entry["stage"]] = round(totals.get(entry["stage"], 0.0) + entry["wall_s"], 1)
    totals["total"] = round(sum(totals.values()), 1)
    (args.out / "timings.json").write_text(json.dumps(totals, indent=1, sort_keys=True) + "\n")
