"""The options a training run records, and the refusal to go on with a run begun or
stopped under others."""

import json
from pathlib import Path

from .console import Failure


def run_settings(args) -> dict:
    """The options that decide where a run stops and what it trains on (not
    --max-episodes, which may grow), recorded when a run starts and when it stops."""
    return {"min_episodes": args.min_episodes, "check_every": args.check_every,
            "tolerance": args.tolerance, "layout_seed": args.layout_seed,
            "train_stations": args.train_stations, "greedy_every": greedy_every(args),
            "greedy_episodes": args.greedy_episodes}


def greedy_every(args) -> int:
    """Training episodes between greedy evaluations: --greedy-every, else a fifth of
    --check-every (at least 1)."""
    return args.greedy_every or max(args.check_every // 5, 1)


def check_settings(args, out: Path) -> None:
    """Refuses to resume or reuse a run begun under other settings: its episodes so far
    were stopped, or checked, by another test. Runs from before settings were recorded
    (neither file holds them) are accepted."""
    for name, verb in (("status.json", "stopped"), ("settings.json", "started")):
        path = out / name
        recorded = json.loads(path.read_text()) if path.is_file() else {}
        if name == "status.json":
            recorded = recorded.get("settings", {})
        if recorded and recorded != run_settings(args):
            raise Failure(f"{out} {verb} under other settings ({recorded}); rerun with "
                          "those options, or give these another --work")
