"""What the driver reads of the scenario: scenario.toml's values and how it flies a UAV count."""

import tomllib


def scenario_value(args, section: str, key: str, default: int) -> int:
    """A value of the scenario's scenario.toml, or skylane's default when it is not set."""
    path = args.scenario / "scenario.toml"
    table = tomllib.loads(path.read_text()) if path.is_file() else {}
    return int(table.get(section, {}).get(key, default))


def steps_per_episode(args) -> int:
    """Decision steps of a full-length episode."""
    return scenario_value(args, "episode", "steps", 30)


def demand_flags(args, uavs: int) -> list:
    """How a run flies `uavs` UAVs, as `skylane eval` decides it: the scenario's own
    uavs-N.rou.xml when it has one, else demand drawn per episode (`--uavs N`)."""
    path = args.scenario / f"uavs-{uavs}.rou.xml"
    return ["--demand", path] if path.is_file() else ["--uavs", uavs]
