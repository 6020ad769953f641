"""What the greedy policies of `sb3_seeds` choose, and by what Q margins.

For each seed in OUT (a finished `sb3_seeds` output), it plays our DDQN's online net, its
target net (both from the checkpoint) and SB3's DQN (OUT/k<k>/sb3/sb3-dqn.zip) greedily on
the held-out seeds through `skylane.parallel_env`, and writes OUT/qvalues.csv: per net, the
mean total reward; the mean greedy Q and the mean spread of Q over the 15 actions; the
greedy Q at an episode's first step beside the discounted return that followed it up to the
episode's end; the share of choices that request a lane change; the share whose telecom
action differs from the same UAV's previous one; and the share of each telecom action.

    .venv/bin/python -m skylane_research.experiments.sb3_qvalues --out results/sb3-seeds --seeds 6
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import sys
from pathlib import Path

import numpy as np
import torch
from safetensors.numpy import load_file
from stable_baselines3 import DQN

import skylane

from ..checkout import ROOT

LAYERS = 3
# DdqnConfig's γ, which both learners use (sb3_crosscheck maps it).
GAMMA = 0.95


def parse_args(argv):
    """The study's options."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True, help="a finished sb3_seeds OUT")
    p.add_argument("--seeds", type=int, required=True)
    p.add_argument("--episodes", type=int, default=20, help="held-out seeds 42, 43, …")
    p.add_argument("--uavs", type=int, default=5)
    p.add_argument("--stations", type=int, default=10)
    p.add_argument("--scenario", type=Path, default=ROOT / "sumo-scenarios/aerial-highway")
    return p.parse_args(argv)


def layer_arrays(state: dict, prefix: str) -> list[np.ndarray]:
    """The weight and bias of each layer of net `prefix` in our checkpoint's state file."""
    return [state[f"{prefix}.l{layer}.{part}"] for layer in range(LAYERS)
            for part in ("weight", "bias")]


def relu_mlp(params: list[np.ndarray]):
    """Our net's Q function from its layers' weights and biases (ReLU between layers)."""
    def q(x: np.ndarray) -> np.ndarray:
        """Q of every action for each row of `x`."""
        for layer in range(LAYERS):
            x = x @ params[2 * layer].T + params[2 * layer + 1]
            if layer < LAYERS - 1:
                x = np.maximum(x, 0.0)
        return x
    return q


def sb3_q(model: DQN):
    """SB3's Q function, on numpy arrays."""
    def q(x: np.ndarray) -> np.ndarray:
        """Q of every action for each row of `x`."""
        with torch.no_grad():
            return model.q_net(torch.as_tensor(x)).numpy()
    return q


def nets(seed_dir: Path) -> dict:
    """The three Q functions of one seed: our online and target nets, and SB3's."""
    checkpoint = seed_dir / "ours" / "checkpoint"
    manifest = json.loads((checkpoint / "rl-manifest.json").read_text())
    state = load_file(checkpoint / manifest["state_file"])
    return {"ours-online": relu_mlp(layer_arrays(state, "online")),
            "ours-target": relu_mlp(layer_arrays(state, "target")),
            "sb3-dqn": sb3_q(DQN.load(sb3_model(seed_dir), device="cpu"))}


def sb3_model(seed_dir: Path) -> Path:
    """SB3's model of this seed, or of the run `sb3_seeds --sb3-from` took it from."""
    summary = json.loads((seed_dir / "sb3" / "summary.json").read_text())
    return Path(summary.get("sb3_from", seed_dir / "sb3")) / "sb3-dqn.zip"


def play(env, q, episodes: int) -> dict:
    """Plays `q` greedily on the held-out seeds; the measures of qvalues.csv's row."""
    lane = {i for i, (motion, _) in enumerate(skylane.ACTIONS) if motion.startswith("LANE")}
    telecoms = sorted({t for _, t in skylane.ACTIONS})
    picked = dict.fromkeys(telecoms, 0)
    totals, max_q, spread, lane_choices, switches, choices = [], [], [], 0, 0, 0
    first_q, first_return = [], []
    for e in range(episodes):
        obs, _ = env.reset(seed=42 + e)
        last_telecom, discounted, step = {}, {}, 0
        while env.agents:
            agents = list(obs)
            values = q(np.stack([obs[a] for a in agents]))
            actions = values.argmax(axis=1)
            if step == 0:
                first_q.extend(values.max(axis=1))
            max_q.extend(values.max(axis=1))
            spread.extend(values.max(axis=1) - values.min(axis=1))
            for agent, action in zip(agents, actions):
                telecom = skylane.ACTIONS[action][1]
                choices += 1
                picked[telecom] += 1
                lane_choices += action in lane
                switches += agent in last_telecom and last_telecom[agent] != telecom
                last_telecom[agent] = telecom
            obs, rewards, *_ = env.step({a: int(x) for a, x in zip(agents, actions)})
            for agent, r in rewards.items():
                discounted[agent] = discounted.get(agent, 0.0) + GAMMA ** step * r
            step += 1
        first_return.extend(discounted.values())
        totals.append(env.last_episode["total_reward"])
    return {"total_reward": statistics.fmean(totals), "mean_greedy_q": float(np.mean(max_q)),
            "mean_q_spread": float(np.mean(spread)), "first_step_q": float(np.mean(first_q)),
            "first_step_return": statistics.fmean(first_return),
            "lane_change_choices": lane_choices / choices, "telecom_switches": switches / choices,
            **{f"telecom_{t}": n / choices for t, n in picked.items()}}


def main(argv) -> int:
    """Every net of every seed played, OUT/qvalues.csv written and each net's means printed."""
    args = parse_args(argv)
    env = skylane.parallel_env(scenario=args.scenario, uavs=args.uavs, stations=args.stations)
    table = []
    for k in range(args.seeds):
        for name, q in nets(args.out / f"k{k}").items():
            table.append({"seed_index": k, "net": name, **play(env, q, args.episodes)})
            r = table[-1]
            print(f"| {k} | {name} | {r['total_reward']:.2f} | {r['mean_greedy_q']:.2f} | "
                  f"{r['mean_q_spread']:.2f} | {r['lane_change_choices']:.3f} | "
                  f"{r['telecom_switches']:.3f} | {r['telecom_t1']:.2f} / {r['telecom_t2']:.2f} / "
                  f"{r['telecom_t3']:.2f} |", flush=True)
    env.close()
    with (args.out / "qvalues.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(table)
    for name in ("ours-online", "ours-target", "sb3-dqn"):
        rows = [r for r in table if r["net"] == name]
        print(name, {c: round(statistics.fmean(r[c] for r in rows), 3)
                     for c in rows[0] if c not in ("seed_index", "net")})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
