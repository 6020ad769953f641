"""What the driver reads of the scenario: scenario.toml's values and the demand files."""

import tomllib
from pathlib import Path

from .console import Failure


def scenario_value(args, section: str, key: str, default: int) -> int:
    """A value of the scenario's scenario.toml, or skylane's default when it is not set."""
    path = args.scenario / "scenario.toml"
    table = tomllib.loads(path.read_text()) if path.is_file() else {}
    return int(table.get(section, {}).get(key, default))


def steps_per_episode(args) -> int:
    """Decision steps of a full-length episode."""
    return scenario_value(args, "episode", "steps", 30)


def demand(args, uavs: int) -> Path:
    """The scenario's route file for `uavs` UAVs; a failure when it has none."""
    path = args.scenario / f"uavs-{uavs}.rou.xml"
    if not path.is_file():
        raise Failure(f"the scenario has no demand for {uavs} UAVs: {path} is missing")
    return path
