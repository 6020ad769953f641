"""`scripts/bench.sh python`: decision steps per second of skylane's ParallelEnv against the
Rust CLI loop and a plain-Python libsumo env, all on the very same episodes and actions.

The CLI ran `skylane run --policy rule` first (its traces in CLI_DIR). This script replays
the actions of its steps.csv through `skylane.parallel_env` (writing the same traces) and
through the plain-Python env of bench_env_python.py. All three are timed over whole
episodes, resets included: the CLI by its episodes' `wall_s`, the envs around their
`reset()` and `step()` calls. The CLI's time also holds the rule policy's decisions.

Usage: python -m skylane_research.bench.bench_env UAVS CLI_DIR DUMP; prints one JSON line.
"""

import csv
import json
import pathlib
import sys
import tempfile
import time

import skylane

from ..checkout import ROOT
from .bench_env_python import PlainPythonEnv

SCENARIO = ROOT / "sumo-scenarios" / "aerial-highway"
# Fixed-departure demand: every side of the comparison flies the same traffic.
PARADE = ROOT / "tests" / "fixtures" / "parade"


def cli_actions(cli_dir):
    """{episode: {seed, steps: [{uav: action index}]}} from the CLI's traces."""
    episodes = {}
    with open(cli_dir / "episodes.csv", newline="") as f:
        for row in csv.DictReader(f):
            episodes[int(row["episode"])] = {"seed": int(row["seed"]), "steps": []}
    with open(cli_dir / "steps.csv", newline="") as f:
        for row in csv.DictReader(f):
            index = skylane.ACTIONS.index((row["action"], row["telecom"]))
            steps = episodes[int(row["episode"])]["steps"]
            step = int(row["step"])
            while len(steps) <= step:
                steps.append({})
            steps[step][row["uav"]] = index
    return episodes


def cli_steps_per_s(cli_dir):
    """(decision steps, steps per second) of the CLI's run, by its episodes' wall times."""
    with open(cli_dir / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    steps = sum(int(r["steps"]) for r in rows)
    seconds = sum(float(r["wall_s"]) for r in rows)
    return steps, steps / seconds


def time_skylane_env(uavs, episodes, trace_dir):
    """(decision steps, steps per second) of `skylane.parallel_env` replaying `episodes`."""
    env = skylane.parallel_env(demand=PARADE / f"uavs-{uavs}.rou.xml", trace_dir=trace_dir)
    try:
        seconds, steps = 0.0, 0
        for episode in episodes.values():
            started = time.perf_counter()
            env.reset(seed=episode["seed"])
            for actions in episode["steps"]:
                env.step(actions)
            seconds += time.perf_counter() - started
            steps += len(episode["steps"])
        return steps, steps / seconds
    finally:
        env.close()


def sumo_args(uavs, seed):
    """SUMO's arguments for the bundled scenario at `uavs` UAVs, as skylane starts it."""
    return ["-c", str(SCENARIO / "aerial-highway.sumocfg"), "--route-files", str(PARADE / f"uavs-{uavs}.rou.xml"),
            "--step-length", "0.1", "--collision.action", "remove", "--collision.mingap-factor", "0",
            "--no-step-log", "true", "--no-warnings", "true", "--seed", str(seed)]


def time_plain_env(uavs, episodes, dump):
    """(decision steps, steps per second) of the plain-Python env replaying `episodes`."""
    with open(dump) as f:
        data = json.load(f)
    case = min(data["cases"], key=lambda c: abs(c["stations"] - 10))  # the scenario has 10 TBS
    with tempfile.TemporaryFile("w+", newline="") as sink:
        env = PlainPythonEnv(data["config"], case["tbs"], sink)
        try:
            seconds, steps = 0.0, 0
            for episode in episodes.values():
                started = time.perf_counter()
                env.reset(sumo_args(uavs, episode["seed"]))
                for actions in episode["steps"]:
                    # The CLI's actions for the UAVs this env still flies.
                    env.step({u: a for u, a in actions.items() if u in env.uavs})
                seconds += time.perf_counter() - started
                steps += len(episode["steps"])
            return steps, steps / seconds
        finally:
            env.close()


def main():
    """Times all three on the CLI's episodes and prints the JSON line."""
    uavs, cli_dir, dump = int(sys.argv[1]), pathlib.Path(sys.argv[2]), sys.argv[3]
    episodes = cli_actions(cli_dir)
    cli_steps, cli_rate = cli_steps_per_s(cli_dir)
    with tempfile.TemporaryDirectory() as traces:
        env_steps, env_rate = time_skylane_env(uavs, episodes, traces)
    plain_steps, plain_rate = time_plain_env(uavs, episodes, dump)
    assert cli_steps == env_steps == plain_steps, (cli_steps, env_steps, plain_steps)
    print(json.dumps({"uavs": uavs, "decision_steps": cli_steps, "cli_steps_per_s": cli_rate,
                      "env_steps_per_s": env_rate, "plain_python_steps_per_s": plain_rate}))


if __name__ == "__main__":
    main()
