"""What a researcher would otherwise write, sumo-rl style: a multi-agent UAV env in plain
Python over libsumo. Per step it applies each UAV's joint action (a speed level or a lane
change), runs the SUMO steps of one decision interval, reads every UAV (position, speed,
lane index, lane id, leader), computes the TBS link budget for all UAV x station pairs
with the vectorised numpy reference of skylane's channel (channel_numpy_ref,
checked against the Rust engine by `scripts/bench.sh channel`), associates each UAV to its
best-rate station with an equal share, scores the transport and telecom rewards (seed
paper eqs. 14-15), builds one observation vector per UAV and writes one CSV row per UAV.

It leaves out what skylane also does (the HAPS link and quotas, the weighted-rate
association with handover costs, the meta-controller), so it does less work per step.
"""

import csv

import libsumo as traci
import numpy as np

from .channel_numpy_ref import link_budget, station_arrays

LEVELS = [5.0, 10.0, 15.0, 20.0]
ALTITUDES = [50.0, 75.0, 100.0, 125.0, 150.0]
SUBSTEPS, LOOKAHEAD, V_MIN, V_MAX = 10, 200.0, 5.0, 20.0
W1, W2, W3, W4 = 0.4, 1.0, 0.1, 1.0
CAPACITY_MBPS = 100.0
TRANSPORT = ["LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER"]


class PlainPythonEnv:
    """One libsumo simulation; `reset(args)` loads it, `step(actions)` plays one decision."""

    def __init__(self, cfg, tbs, trace_file):
        self.cfg, self.stations = cfg, station_arrays(tbs)
        self.writer = csv.writer(trace_file)
        self.trace_file = trace_file
        self.started = False

    def reset(self, sumo_args):
        """Starts (or reloads) SUMO with `sumo_args`; the first observations and states."""
        if self.started:
            traci.load(sumo_args)
        else:
            traci.start(["sumo"] + sumo_args)
            self.started = True
        traci.simulationStep()
        self.uavs = [v for v in traci.vehicle.getIDList() if traci.vehicle.getTypeID(v) == "uav"]
        self.level, self.lane_changes, self.steps = {}, {}, {}
        for uav in self.uavs:
            traci.vehicle.setSpeedMode(uav, 32)
            traci.vehicle.setLaneChangeMode(uav, 0)
            level = min(range(len(LEVELS)), key=lambda i: abs(LEVELS[i] - traci.vehicle.getSpeed(uav)))
            self.level[uav], self.lane_changes[uav], self.steps[uav] = level, 0, 0
            traci.vehicle.setSpeed(uav, LEVELS[level])
        return self.read()

    def step(self, actions):
        """Applies each UAV's joint action and plays one decision interval; (observations,
        rewards, collided UAVs)."""
        for uav, action in actions.items():
            transport = TRANSPORT[action // 3]
            if transport in ("FASTER", "SLOWER"):
                step = 1 if transport == "FASTER" else -1
                self.level[uav] = min(max(self.level[uav] + step, 0), len(LEVELS) - 1)
                traci.vehicle.setSpeed(uav, LEVELS[self.level[uav]])
            elif transport in ("LANE_LEFT", "LANE_RIGHT"):
                lane = traci.vehicle.getLaneIndex(uav) + (1 if transport == "LANE_LEFT" else -1)
                if 0 <= lane < len(ALTITUDES):
                    traci.vehicle.changeLane(uav, lane, 1.0)
                    self.lane_changes[uav] += 1
        collided = set()
        for _ in range(SUBSTEPS):
            traci.simulationStep()
            collided.update(traci.simulation.getCollidingVehiclesIDList())
        present = set(traci.vehicle.getIDList())
        self.uavs = [u for u in self.uavs if u in present]
        observations, states = self.read()
        rewards = self.score(actions, states, collided)
        self.trace_file.flush()
        return observations, rewards, collided

    def read(self):
        """Every UAV's state read from SUMO, and its observation vector."""
        states = {}
        for uav in self.uavs:
            x, y = traci.vehicle.getPosition(uav)
            leader = traci.vehicle.getLeader(uav, LOOKAHEAD)
            states[uav] = {
                "x": x, "y": y, "speed": traci.vehicle.getSpeed(uav),
                "angle": traci.vehicle.getAngle(uav), "lane": traci.vehicle.getLaneIndex(uav),
                "lane_id": traci.vehicle.getLaneID(uav),
                "gap": leader[1] if leader and leader[0] else LOOKAHEAD,
            }
        observations = {}
        for uav, s in states.items():
            others = sorted(states.values(), key=lambda o: abs(o["x"] - s["x"]))[1:5]
            row = [s["lane"] / 4, ALTITUDES[s["lane"]] / 150, s["speed"] / V_MAX, s["gap"] / LOOKAHEAD]
            for o in others:
                row += [(o["x"] - s["x"]) / 100, (o["lane"] - s["lane"]) / 4, (o["speed"] - s["speed"]) / V_MAX]
            observations[uav] = np.asarray(row + [0.0] * (16 - len(row)), dtype=np.float32)
        return observations, states

    def score(self, actions, states, collided):
        """Each UAV's transport and telecom reward, one trace row per UAV."""
        uavs = [u for u in actions if u in states]
        rewards = {}
        if uavs:
            positions = np.array([[states[u]["x"], states[u]["y"], ALTITUDES[states[u]["lane"]]] for u in uavs])
            rate = link_budget(self.cfg, self.stations, positions)["rate_mbps"]
            best = rate.argmax(axis=0)
            load = np.bincount(best, minlength=rate.shape[0])
        for n, uav in enumerate(uavs):
            s = states[uav]
            self.steps[uav] += 1
            share_rate = rate[best[n], n] / load[best[n]]
            speed_term = (s["speed"] - V_MIN) / (V_MAX - V_MIN)
            r_tran = W1 * speed_term - W2 * (uav in collided) - W3 * self.lane_changes[uav] / self.steps[uav]
            r_tele = W4 * share_rate / CAPACITY_MBPS
            rewards[uav] = r_tran + r_tele
            self.writer.writerow([uav, s["x"], s["y"], s["speed"], s["lane"], actions[uav], int(best[n]),
                                  share_rate, r_tran, r_tele])
        for uav in actions:
            rewards.setdefault(uav, -W2)
        return rewards

    def close(self):
        """Ends SUMO, if it runs."""
        if self.started:
            traci.close()
            self.started = False
