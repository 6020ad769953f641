"""What a researcher would otherwise write: a plain Python libsumo loop doing the same
per-step reads and commands as skylane's loop with the rule policy (position, speed,
heading, lane index, lane id and leader of every UAV; one speed or lane command per UAV;
one CSV row per UAV per step, written to a file and flushed every step as skylane does).
It computes no radio, rewards or association, so it does less work than skylane's loop.

Usage: python -m skylane_research.bench.bench_loop_python <uavs> <episodes>; prints one
JSON line.
"""
import csv
import json
import sys
import tempfile
import time

import libsumo as traci

from ..checkout import ROOT

SCENARIO = ROOT / "sumo-scenarios" / "aerial-highway"
# Fixed-departure demand: every side of the comparison flies the same traffic.
PARADE = ROOT / "tests" / "fixtures" / "parade"
LEVELS = [5.0, 10.0, 15.0, 20.0]
STEPS, SUBSTEPS, LOOKAHEAD = 30, 10, 200.0


def main() -> None:
    """Runs the loop over the episodes and prints its JSON line."""
    uavs, episodes = int(sys.argv[1]), int(sys.argv[2])
    args = ["-c", str(SCENARIO / "aerial-highway.sumocfg"),
            "--route-files", str(PARADE / f"uavs-{uavs}.rou.xml"),
            "--step-length", "0.1", "--collision.action", "remove", "--collision.mingap-factor", "0",
            "--no-step-log", "true"]
    sink = tempfile.TemporaryFile("w+", newline="")
    writer = csv.writer(sink)
    started = time.perf_counter()
    steps_run = 0
    for episode in range(episodes):
        cmd = ["sumo"] + args + ["--seed", str(42 + episode)]
        if episode == 0:
            traci.start(cmd)
        else:
            traci.load(cmd[1:])
        traci.simulationStep()
        ids = [v for v in traci.simulation.getDepartedIDList() if traci.vehicle.getTypeID(v) == "uav"]
        level = {}
        for v in ids:
            traci.vehicle.setSpeedMode(v, 6)
            traci.vehicle.setLaneChangeMode(v, 0)
            level[v] = min(range(len(LEVELS)), key=lambda i: abs(LEVELS[i] - traci.vehicle.getSpeed(v)))
            traci.vehicle.setSpeed(v, LEVELS[level[v]])
        for step in range(STEPS):
            alive = set(traci.vehicle.getIDList())
            ids = [v for v in ids if v in alive]
            states = {}
            for v in ids:
                states[v] = (traci.vehicle.getPosition(v), traci.vehicle.getSpeed(v), traci.vehicle.getAngle(v),
                             traci.vehicle.getLaneIndex(v), traci.vehicle.getLaneID(v),
                             traci.vehicle.getLeader(v, LOOKAHEAD))
            for v, (pos, speed, angle, lane, lane_id, leader) in states.items():
                gap = leader[1] if leader and leader[0] else None
                action = "IDLE"
                if gap is not None and gap < 10.0 + 2.0 * speed:
                    if lane < 4:
                        traci.vehicle.changeLane(v, lane + 1, 1.0)
                        action = "LANE_LEFT"
                    elif level[v] > 0:
                        level[v] -= 1
                        traci.vehicle.setSpeed(v, LEVELS[level[v]])
                        action = "SLOWER"
                elif level[v] < len(LEVELS) - 1:
                    level[v] += 1
                    traci.vehicle.setSpeed(v, LEVELS[level[v]])
                    action = "FASTER"
                writer.writerow([episode, step, v, pos[0], pos[1], lane, speed, action])
            sink.flush()
            for _ in range(SUBSTEPS):
                traci.simulationStep()
                traci.simulation.getCollisions()
            steps_run += 1
    elapsed = time.perf_counter() - started
    traci.close()
    print(json.dumps({"uavs": uavs, "episodes": episodes, "python_decision_steps_per_s": steps_run / elapsed}))


if __name__ == "__main__":
    main()
