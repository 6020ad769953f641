"""Our candle DDQN against Stable-Baselines3's DQN: the paper reproduction's SB3 cross-check.

SB3's DQN trains through `skylane.parallel_env` with the UAVs sharing one network, as
our DDQN does: the env's agents become the slots of an SB3 VecEnv, so every UAV's
transition goes into one replay buffer. Hyper-parameters are mapped from
`agents/src/rl/config.rs` (DdqnConfig's defaults) and the budget is our run's: the same
number of transitions, with training episode e on seed base + e and the stations laid
out as our run laid them out: from its `--layout-seed` when its run.json records one,
else from the base seed, as `skylane train --seed base` plays it. Both greedy policies are
then evaluated on the same held-out seeds and layout (that layout seed, else the held-out
base seed's), as `skylane run` lays it out. SB3's DQN is not double (its target takes the
target net's max); ours is.

Writes OUT/train.csv (SB3's learning curve, the columns `skylane plot` reads), next to
OUT/ddqn/train.csv (ours, copied), the figure OUT/learning_total.png with both, and
OUT/heldout.csv: both greedy policies on the same held-out seeds, and SB3's model,
OUT/sb3-dqn.zip, with its replay buffer, OUT/sb3-replay.pkl.

    .venv/bin/python -m skylane_research.experiments.sb3_crosscheck \\
        --ours runs/paper/train/u5/seed0/ddqn --bin SKYLANE --out results/paper/sb3
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from gymnasium import spaces
from stable_baselines3 import DQN
from stable_baselines3.common.vec_env import VecEnv

import skylane

from ..traces import read_trace

# DdqnConfig::default() in agents/src/rl/config.rs, which `skylane train --policy ddqn` uses.
OURS = {"lr": 5e-4, "gamma": 0.95, "batch": 64, "replay": 50_000, "warmup": 1_000,
        "learn_every": 4, "target_sync_every": 250, "epsilon": (1.0, 0.05),
        "epsilon_decay_steps": 6_000, "hidden": [64, 64], "max_grad_norm": 10.0}


class SharedPolicyVecEnv(VecEnv):
    """A PettingZoo parallel env whose agents are VecEnv slots (parameter sharing).

    The bundled corridor inserts every UAV at the start and ends an episode for all of
    them at once, so the agent set stays fixed; anything else is refused."""

    def __init__(self, env, base_seed: int, on_episode):
        self.env = env
        self.base_seed = base_seed
        self.on_episode = on_episode
        self.episode = 0
        self.slots = list(env.possible_agents)
        space = env.observation_space(self.slots[0])
        self.render_mode = None
        super().__init__(len(self.slots), space, spaces.Discrete(len(skylane.ACTIONS)))
        self.actions = None

    def _reset_env(self) -> np.ndarray:
        obs, _ = self.env.reset(seed=self.base_seed + self.episode)
        if set(obs) != set(self.slots):
            raise RuntimeError(f"the agent set changed at reset: {sorted(obs)}")
        return np.stack([obs[a] for a in self.slots])

    def reset(self):
        """Every slot's first observation of the next episode."""
        return self._reset_env()

    def step_async(self, actions):
        """Keeps the slots' actions for `step_wait`."""
        self.actions = actions

    def step_wait(self):
        """Steps every UAV at once; at an episode's end, resets into the next one."""
        obs, rew, term, trunc, _ = self.env.step(
            {a: int(act) for a, act in zip(self.slots, self.actions)})
        if set(obs) != set(self.slots):
            raise RuntimeError(f"the agent set changed mid-episode: {sorted(obs)}")
        done = not self.env.agents
        stacked = np.stack([obs[a] for a in self.slots])
        rewards = np.array([rew[a] for a in self.slots], dtype=np.float32)
        dones = np.array([done] * self.num_envs)
        infos = [{"TimeLimit.truncated": bool(trunc[a] and not term[a])} for a in self.slots]
        if done:
            for i, info in enumerate(infos):
                info["terminal_observation"] = stacked[i]
            self.on_episode(self.episode, self.env.last_episode)
            self.episode += 1
            stacked = self._reset_env()
        return stacked, rewards, dones, infos

    def close(self):
        """Closes the env (and its SUMO)."""
        self.env.close()

    def get_attr(self, name, indices=None):
        """This VecEnv's attribute, for every slot."""
        return [getattr(self, name)] * self.num_envs

    def set_attr(self, name, value, indices=None):
        """Sets this VecEnv's attribute (the slots share it)."""
        setattr(self, name, value)

    def env_method(self, name, *args, indices=None, **kwargs):
        """No per-slot methods: None for each slot."""
        return [None] * self.num_envs

    def env_is_wrapped(self, wrapper_class, indices=None):
        """No slot is wrapped."""
        return [False] * self.num_envs

    def seed(self, seed=None):
        """Seeding is by episode (`base_seed`), not by call: None for each slot."""
        return [None] * self.num_envs


def parse_args(argv):
    """The cross-check's options."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ours", type=Path, required=True, help="our DDQN's train directory")
    p.add_argument("--bin", type=Path, required=True, help="the skylane binary")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--uavs", type=int, default=5)
    p.add_argument("--stations", type=int, default=10)
    p.add_argument("--train-seed", type=int, required=True, help="our run's --seed")
    p.add_argument("--heldout-seed", type=int, default=42)
    p.add_argument("--heldout-episodes", type=int, default=100)
    p.add_argument("--scenario", type=Path, default=Path("sumo-scenarios/aerial-highway"))
    return p.parse_args(argv)


def train_sb3(args, transitions: int) -> DQN:
    """SB3's DQN trained on `transitions`, its learning curve written to OUT/train.csv."""
    rows = []
    started = time.monotonic()

    def on_episode(episode, row):
        """Records a finished episode's row of the learning curve."""
        rows.append({"policy": "sb3-dqn", "episode": episode, "seed": row["seed"],
                     "total_reward": row["total_reward"],
                     "transport_reward": row["transport_reward"],
                     "telecom_reward": row["telecom_reward"], "steps": row["steps"],
                     "collision_rate": row["collision_rate"],
                     "wall_s": round(time.monotonic() - started, 3)})
        if episode % 100 == 0:
            print(f"sb3-dqn: episode {episode}, {row['total_reward']:.2f}", flush=True)

    # `skylane train --seed S` lays its stations out (and seeds its radio) from S unless
    # --layout-seed fixed them, so SB3 must train on that layout too.
    env = skylane.parallel_env(scenario=args.scenario, uavs=args.uavs, stations=args.stations,
                               seed=args.train_seed, layout_seed=args.layout_seed)
    vec = SharedPolicyVecEnv(env, args.train_seed, on_episode)
    n = vec.num_envs
    model = DQN(
        "MlpPolicy", vec, learning_rate=OURS["lr"], gamma=OURS["gamma"],
        batch_size=OURS["batch"], buffer_size=OURS["replay"], learning_starts=OURS["warmup"],
        # One vec step is n transitions; n updates every learn_every vec steps is our
        # one update per learn_every transitions.
        train_freq=OURS["learn_every"], gradient_steps=n,
        # SB3 counts its target interval in transitions; ours counts updates.
        target_update_interval=OURS["target_sync_every"] * OURS["learn_every"],
        exploration_initial_eps=OURS["epsilon"][0], exploration_final_eps=OURS["epsilon"][1],
        exploration_fraction=min(1.0, OURS["epsilon_decay_steps"] * n / transitions),
        max_grad_norm=OURS["max_grad_norm"], policy_kwargs={"net_arch": OURS["hidden"]},
        seed=args.train_seed % 2**31, device="cpu", verbose=0,
    )
    model.learn(total_timesteps=transitions)
    vec.close()
    write_rows(args.out / "train.csv", rows)
    return model


def write_rows(path: Path, rows: list[dict]) -> None:
    """A CSV file of `rows`, columns in the first row's order."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


HELDOUT_COLUMNS = ("total_reward", "transport_reward", "telecom_reward", "collision_rate", "steps",
                   "mean_speed", "lane_changes", "horizontal_handovers", "vertical_handovers")


def heldout_sb3(args, model: DQN) -> list[dict]:
    """SB3's greedy policy on the held-out seeds: each episode's totals."""
    env = skylane.parallel_env(scenario=args.scenario, uavs=args.uavs, stations=args.stations,
                               seed=args.heldout_seed, layout_seed=args.layout_seed)
    totals = []
    for e in range(args.heldout_episodes):
        obs, _ = env.reset(seed=args.heldout_seed + e)
        while env.agents:
            agents = list(obs)
            acts, _ = model.predict(np.stack([obs[a] for a in agents]), deterministic=True)
            obs, *_ = env.step({a: int(x) for a, x in zip(agents, acts)})
        totals.append({c: float(env.last_episode[c]) for c in HELDOUT_COLUMNS})
    env.close()
    return totals


def layout_flags(args) -> list[str]:
    """`--layout-seed` of our run, when it fixed one."""
    return [] if args.layout_seed is None else ["--layout-seed", str(args.layout_seed)]


def layout_seed_of(train_dir: Path) -> int | None:
    """The station-layout seed our run trained with, or None when its --seed laid the
    stations out: from its run.json, else from the settings.json the reproduction driver
    records (a run that `--reuse-out` restored from OUT has no run.json)."""
    run_json, settings = train_dir / "run.json", train_dir / "settings.json"
    if run_json.is_file():
        return json.loads(run_json.read_text())["scenario"]["channel"].get("tbs_layout_seed")
    if settings.is_file():
        return json.loads(settings.read_text())["layout_seed"]
    raise SystemExit(f"sb3_crosscheck: {train_dir} has neither run.json nor settings.json, "
                     "so the stations it trained on are unknown")


def heldout_ours(args) -> list[dict]:
    """Our DDQN's greedy policy (`skylane run`) on the held-out seeds: each episode's totals."""
    out = args.out / "heldout-ours"
    shutil.rmtree(out, ignore_errors=True)
    subprocess.run([str(args.bin), "run", "--policy", "ddqn", "--checkpoint",
                    str(args.ours / "checkpoint"), "--scenario", str(args.scenario),
                    "--uavs", str(args.uavs),
                    "--stations", str(args.stations), "--seed", str(args.heldout_seed),
                    "--episodes", str(args.heldout_episodes), "--out", str(out),
                    *layout_flags(args)],
                   check=True, capture_output=True)
    totals = [{c: float(r[c]) for c in HELDOUT_COLUMNS} for r in read_trace(out, "episodes")]
    shutil.rmtree(out)
    return totals


def ours_wall_s(ours: list[dict]) -> float | None:
    """Our run's training wall time from its train.csv, or None for a run that
    `--reuse-out` restored from OUT, whose curves keep no wall time."""
    if not ours or "wall_s" not in ours[0]:
        return None
    return round(sum(float(r["wall_s"]) for r in ours), 1)


def main(argv) -> int:
    """Trains SB3 on our run's budget, evaluates both, and writes OUT."""
    args = parse_args(argv)
    args.layout_seed = layout_seed_of(args.ours)
    with (args.ours / "train.csv").open() as f:
        ours = list(csv.DictReader(f))
    transitions = int(ours[-1]["transitions"])
    print(f"budget: {len(ours)} episodes of our DDQN, {transitions} transitions", flush=True)
    started = time.monotonic()
    model = train_sb3(args, transitions)
    sb3_wall = time.monotonic() - started
    (args.out / "ddqn").mkdir(parents=True, exist_ok=True)
    shutil.copy(args.ours / "train.csv", args.out / "ddqn" / "train.csv")
    subprocess.run([str(args.bin), "plot", str(args.out)], check=True, capture_output=True)
    sb3, mine = heldout_sb3(args, model), heldout_ours(args)
    model.save(args.out / "sb3-dqn.zip")
    # For sb3_update_check --sb3-replay: SB3's last 50,000 transitions.
    model.save_replay_buffer(args.out / "sb3-replay.pkl")
    write_rows(args.out / "heldout.csv",
               [{"policy": p, "episode": e, "seed": args.heldout_seed + e, **t}
                for p, totals in (("sb3-dqn", sb3), ("ddqn", mine)) for e, t in enumerate(totals)])
    sb3 = [t["total_reward"] for t in sb3]
    mine = [t["total_reward"] for t in mine]
    summary = {
        "transitions": transitions, "episodes_ours": len(ours), "layout_seed": args.layout_seed,
        "sb3_train_wall_s": round(sb3_wall, 1),
        "ours_train_wall_s": ours_wall_s(ours),
        "heldout_episodes": args.heldout_episodes,
        "heldout_mean_sb3": statistics.fmean(sb3), "heldout_mean_ours": statistics.fmean(mine),
        "heldout_sd_sb3": statistics.stdev(sb3), "heldout_sd_ours": statistics.stdev(mine),
    }
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
