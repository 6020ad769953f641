"""Our DDQN's gradient step against SB3's DQN.train() on the same mini-batches.

Both learners start from one checkpoint of `skylane train` (its online and target nets and
its Adam moments) and take the same updates on the same rows of that checkpoint's replay:
ours through `agents/examples/ddqn_replay_updates.rs`, SB3 by its own `DQN.train()` with
its replay sampler handed those rows. The target net is synced every `target_sync_every`
updates in both, counted as our checkpoint counts them. Both use SB3's plain-DQN target
(the target net's own argmax), whatever the checkpoint was trained with.

If the two learners compute the same update, the weights agree to float32 rounding and
drift apart only slowly, as two float implementations of one computation do; a learner bug
shows up at the first update. Writes OUT/update_check.csv: per mark, the largest and the
relative difference of the online weights and each net's mean greedy Q over the replay's
first 5,000 states.

With `--sb3-replay P` (an `sb3-replay.pkl` that `sb3_crosscheck` saves) it also
asks whether the data, rather than the learner, drives Q up: SB3's `DQN.train()` learns from
one fresh init on each fixed replay, ours (the checkpoint's) and SB3's, with the same
batches drawn, and OUT/fixed_replays.csv gives its mean greedy Q over each replay's states
every 5,000 updates, beside r̄/(1 − γ), the value of the replay's mean reward kept forever.

    cargo build --release -p agents --example ddqn_replay_updates
    .venv/bin/python -m skylane_research.experiments.sb3_update_check \\
        --bin TARGET/release/examples/ddqn_replay_updates \\
        --checkpoint results/sb3-seeds-sb3like/k5/ours/checkpoint --out results/sb3-update-check

(the checkpoint is remade by `sb3_seeds`'s SB3-like run, README; add
`--sb3-replay results/sb3-seeds/k5/sb3/sb3-replay.pkl` for the fixed-replay study)
"""

from __future__ import annotations

import argparse
import copy
import json
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import torch as th
from safetensors.numpy import load_file
from stable_baselines3 import DQN
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.utils import polyak_update

import skylane

from ..checkout import ROOT
from ..reproduce.csvfiles import write_csv
from .sb3_crosscheck import SharedPolicyVecEnv
from .sb3_qvalues import layer_arrays

PROBE_STATES = 5_000


def parse_args(argv):
    """The check's options."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", type=Path, required=True,
                   help="the ddqn_replay_updates example (cargo build --release -p agents "
                        "--example ddqn_replay_updates)")
    p.add_argument("--checkpoint", type=Path, required=True, help="a skylane train checkpoint")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--marks", default="1,10,100,1000,2000,5000,10000",
                   help="update counts at which the two learners are compared")
    p.add_argument("--rows-seed", type=int, default=7,
                   help="seed of the drawn replay rows (and of the fresh init)")
    p.add_argument("--sb3-replay", type=Path, help="an sb3-replay.pkl: run the fixed-replay study")
    p.add_argument("--fixed-updates", type=int, default=30_000,
                   help="updates per replay in the fixed-replay study")
    p.add_argument("--scenario", type=Path, default=ROOT / "sumo-scenarios/aerial-highway",
                   help="only its observation and action spaces are used")
    return p.parse_args(argv)


def read_checkpoint(directory: Path) -> tuple[dict, dict]:
    """A checkpoint's manifest and its state file's arrays."""
    manifest = json.loads((directory / "rl-manifest.json").read_text())
    return manifest, load_file(directory / manifest["state_file"])


def sb3_learner(args, config: dict) -> DQN:
    """SB3's DQN with our checkpoint's hyper-parameters and a fresh (seeded) init."""
    th.manual_seed(args.rows_seed)
    env = skylane.parallel_env(scenario=args.scenario, uavs=5)
    model = DQN("MlpPolicy", SharedPolicyVecEnv(env, 0, lambda *_: None),
                learning_rate=config["lr"], gamma=config["gamma"],
                batch_size=config["batch_size"], buffer_size=config["batch_size"],
                max_grad_norm=config["max_grad_norm"],
                policy_kwargs={"net_arch": config["hidden"],
                               "optimizer_kwargs": {"eps": config["adam_eps"],
                                                    "betas": (config["adam_beta1"],
                                                              config["adam_beta2"])}},
                device="cpu", verbose=0)
    env.close()
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def sb3_learner_from(args, manifest: dict, state: dict) -> DQN:
    """SB3's DQN holding our checkpoint's nets and Adam moments."""
    model = sb3_learner(args, manifest["config"])
    load_net(model.q_net, state, "online")
    load_net(model.q_net_target, state, "target")
    moments = zip(model.q_net.parameters(), layer_arrays(state, "adam_m"),
                  layer_arrays(state, "adam_v"))
    for param, m, v in moments:
        model.policy.optimizer.state[param] = {
            "step": th.tensor(float(manifest["adam_step"])),
            "exp_avg": th.from_numpy(m.copy()), "exp_avg_sq": th.from_numpy(v.copy()),
        }
    return model


def load_net(q_network, state: dict, prefix: str) -> None:
    """Copies net `prefix` of our state into an SB3 Q-network."""
    with th.no_grad():
        for param, value in zip(q_network.parameters(), layer_arrays(state, prefix)):
            param.copy_(th.from_numpy(value))


def ours_replay(state: dict) -> dict:
    """Our checkpoint's replay as tensors; the reward is the sum of its two parts, as the
    reward_weights (1, 1) that both learners use make it."""
    return {"obs": th.from_numpy(state["replay.states"]),
            "next_obs": th.from_numpy(state["replay.next_states"]),
            "actions": th.from_numpy(state["replay.actions"].astype(np.int64)).view(-1, 1),
            "rewards": th.from_numpy(state["replay.rewards"].sum(axis=1, keepdims=True)),
            "dones": th.from_numpy(state["replay.dones"].astype(np.float32)).view(-1, 1)}


def sb3_replay(path: Path) -> dict:
    """SB3's saved replay buffer as tensors, its env slots flattened; a truncation is not a
    terminal, as SB3's own sampler treats `timeouts`."""
    with path.open("rb") as f:
        buffer = pickle.load(f)
    rows = buffer.buffer_size if buffer.full else buffer.pos

    def slots_flat(a: np.ndarray, dtype=np.float32) -> th.Tensor:
        """`a`'s stored rows with the env slots as more rows."""
        return th.from_numpy(a[:rows].reshape(-1, *a.shape[2:]).astype(dtype))

    dones = buffer.dones * (1 - buffer.timeouts)
    return {"obs": slots_flat(buffer.observations), "next_obs": slots_flat(buffer.next_observations),
            "actions": slots_flat(buffer.actions, np.int64).view(-1, 1),
            "rewards": slots_flat(buffer.rewards).view(-1, 1), "dones": slots_flat(dones).view(-1, 1)}


def batches_from(replay: dict, rows: np.ndarray):
    """SB3 replay samples of `replay`'s `rows`, one mini-batch per row of `rows`."""
    for batch in rows:
        b = th.from_numpy(batch.astype(np.int64))
        yield ReplayBufferSamples(replay["obs"][b], replay["actions"][b], replay["next_obs"][b],
                                  replay["dones"][b], replay["rewards"][b], None)


def mean_greedy_q(q, probe: th.Tensor) -> float:
    """The mean over `probe`'s states of their greedy action's Q."""
    with th.no_grad():
        return float(q(probe).max(dim=1).values.mean())


def flat(parameters) -> np.ndarray:
    """Every weight of `parameters` in one float64 vector."""
    return np.concatenate([np.asarray(p, dtype=np.float64).ravel() for p in parameters])


def ours_net(state: dict, template) -> th.nn.Module:
    """SB3's Q-network shape holding our online net of `state`."""
    net = copy.deepcopy(template)
    load_net(net, state, "online")
    return net


def same_batches(args, manifest: dict, state: dict, marks: list[int]) -> list[dict]:
    """Both learners from the checkpoint on the same rows; one row per mark."""
    batch = manifest["config"]["batch_size"]
    stored = state["replay.actions"].shape[0]
    rows = np.random.default_rng(args.rows_seed).integers(0, stored, size=(marks[-1], batch),
                                                           dtype=np.uint32)
    with tempfile.TemporaryDirectory() as tmp:
        rows.tofile(Path(tmp) / "rows.u32")
        subprocess.run([str(args.bin), str(args.checkpoint), str(Path(tmp) / "rows.u32"), tmp,
                        args.marks], check=True)
        ours = {m: read_checkpoint(Path(tmp) / f"after-{m}")[1] for m in marks}
    model = sb3_learner_from(args, manifest, state)
    batches = batches_from(ours_replay(state), rows)
    model.replay_buffer.sample = lambda *_a, **_k: next(batches)
    probe = th.from_numpy(state["replay.states"][:PROBE_STATES])
    table = []
    for update in train_steps(model, manifest, marks[-1], manifest["counters"]["updates"]):
        if update in marks:
            mine = flat(layer_arrays(ours[update], "online"))
            theirs = flat(p.detach().numpy() for p in model.q_net.parameters())
            table.append({
                "update": update, "max_abs_weight_diff": float(np.abs(mine - theirs).max()),
                "relative_weight_diff": float(np.linalg.norm(mine - theirs) / np.linalg.norm(theirs)),
                "ours_mean_greedy_q": mean_greedy_q(ours_net(ours[update], model.q_net), probe),
                "sb3_mean_greedy_q": mean_greedy_q(model.q_net, probe)})
            print_row(table[-1])
    return table


def train_steps(model: DQN, manifest: dict, updates: int, done_before: int):
    """Runs SB3's DQN.train() one update at a time, syncing the target net every
    target_sync_every updates as our checkpoint counts them; yields each update's count."""
    config = manifest["config"]
    for update in range(1, updates + 1):
        model.train(gradient_steps=1, batch_size=config["batch_size"])
        if (done_before + update) % config["target_sync_every"] == 0:
            polyak_update(model.q_net.parameters(), model.q_net_target.parameters(), 1.0)
        yield update


def fixed_replays(args, manifest: dict, state: dict) -> list[dict]:
    """SB3's learner from one fresh init on each fixed replay; a row per replay and 5,000
    updates."""
    table = []
    for name, replay in (("ours", ours_replay(state)), ("sb3", sb3_replay(args.sb3_replay))):
        stored = replay["actions"].shape[0]
        rows = np.random.default_rng(args.rows_seed).integers(
            0, stored, size=(args.fixed_updates, manifest["config"]["batch_size"]))
        model = sb3_learner(args, manifest["config"])
        batches = batches_from(replay, rows)
        model.replay_buffer.sample = lambda *_a, _b=batches, **_k: next(_b)
        probe = replay["obs"][:PROBE_STATES]
        endless = float(replay["rewards"].mean()) / (1 - manifest["config"]["gamma"])
        for update in train_steps(model, manifest, args.fixed_updates, 0):
            if update % 5_000 == 0:
                table.append({"replay": name, "update": update,
                              "mean_greedy_q": mean_greedy_q(model.q_net, probe),
                              "mean_reward_forever": endless,
                              "terminal_share": float(replay["dones"].mean())})
                print_row(table[-1])
    return table


def print_row(row: dict) -> None:
    """A table row as one line of `name value` pairs."""
    print(" ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()),
          flush=True)


def main(argv) -> int:
    """The same-batches check, and the fixed-replay study with --sb3-replay."""
    args = parse_args(argv)
    marks = [int(m) for m in args.marks.split(",")]
    manifest, state = read_checkpoint(args.checkpoint)
    table = same_batches(args, manifest, state, marks)
    write_csv(args.out / "update_check.csv", table, list(table[0]))
    if args.sb3_replay:
        table = fixed_replays(args, manifest, state)
        write_csv(args.out / "fixed_replays.csv", table, list(table[0]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
