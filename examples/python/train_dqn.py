"""A CleanRL-style DQN (one file: replay buffer, target network, linear epsilon schedule)
on skylane's Gymnasium ego env, with JAX and optax. The ego UAV learns among 4 UAVs
flying skylane's rule policy; then the greedy network and a random agent fly the same
held-out seeds.

    .venv/bin/python examples/python/train_dqn.py --out results/python-dqn

Writes OUT/train.csv (one row per training episode, the columns `skylane plot` reads),
OUT/heldout.csv (the held-out episodes of both agents) and prints the comparison;
`skylane plot OUT` then draws the learning curve (OUT/learning_total.png).
"""

import argparse
import csv
import pathlib
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax

import skylane


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results/python-dqn"))
    parser.add_argument("--total-steps", type=int, default=9000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--eval-episodes", type=int, default=30)
    parser.add_argument("--learning-rate", type=float, default=5e-4)
    parser.add_argument("--buffer-size", type=int, default=10_000)
    parser.add_argument("--batch-size", type=int, default=64)
    parser.add_argument("--gamma", type=float, default=0.95)
    parser.add_argument("--learning-starts", type=int, default=500)
    parser.add_argument("--train-frequency", type=int, default=2)
    parser.add_argument("--target-every", type=int, default=300)
    parser.add_argument("--epsilon-fraction", type=float, default=0.5)
    return parser.parse_args()


def init_mlp(key, sizes):
    """He-initialised dense layers."""
    params = []
    for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
        key, sub = jax.random.split(key)
        weights = jax.random.normal(sub, (fan_in, fan_out)) * jnp.sqrt(2.0 / fan_in)
        params.append((weights, jnp.zeros(fan_out)))
    return params


def q_values(params, observations):
    x = observations
    for weights, bias in params[:-1]:
        x = jax.nn.relu(x @ weights + bias)
    weights, bias = params[-1]
    return x @ weights + bias


def make_update(optimiser, gamma):
    @jax.jit
    def update(params, target, opt_state, obs, actions, rewards, next_obs, dones):
        next_q = q_values(target, next_obs).max(axis=1)
        targets = rewards + gamma * (1.0 - dones) * next_q

        def loss(p):
            chosen = q_values(p, obs)[jnp.arange(obs.shape[0]), actions]
            return jnp.mean((chosen - jax.lax.stop_gradient(targets)) ** 2)

        value, grads = jax.value_and_grad(loss)(params)
        updates, opt_state = optimiser.update(grads, opt_state)
        return optax.apply_updates(params, updates), opt_state, value

    return update


class Replay:
    """A ring buffer of transitions."""

    def __init__(self, size, dim):
        self.obs = np.zeros((size, dim), np.float32)
        self.next_obs = np.zeros((size, dim), np.float32)
        self.actions = np.zeros(size, np.int32)
        self.rewards = np.zeros(size, np.float32)
        self.dones = np.zeros(size, np.float32)
        self.size, self.count = size, 0

    def add(self, obs, action, reward, next_obs, done):
        i = self.count % self.size
        self.obs[i], self.actions[i], self.rewards[i] = obs, action, reward
        self.next_obs[i], self.dones[i] = next_obs, done
        self.count += 1

    def sample(self, rng, batch):
        idx = rng.integers(0, min(self.count, self.size), batch)
        return self.obs[idx], self.actions[idx], self.rewards[idx], self.next_obs[idx], self.dones[idx]


def train(env, args, writer):
    rng = np.random.default_rng(args.seed)
    dim = env.observation_space.shape[0]
    params = init_mlp(jax.random.PRNGKey(args.seed), [dim, 128, 128, env.action_space.n])
    target = params
    optimiser = optax.adam(args.learning_rate)
    opt_state = optimiser.init(params)
    update = make_update(optimiser, args.gamma)
    greedy = jax.jit(lambda p, o: jnp.argmax(q_values(p, o)))
    replay = Replay(args.buffer_size, dim)
    obs, _ = env.reset(seed=args.seed)
    episode, totals = 0, {"total": 0.0, "transport": 0.0, "telecom": 0.0, "steps": 0}
    for step in range(args.total_steps):
        epsilon = max(0.05, 1.0 - step / (args.epsilon_fraction * args.total_steps))
        action = int(rng.integers(env.action_space.n)) if rng.random() < epsilon else int(greedy(params, obs))
        next_obs, reward, terminated, truncated, info = env.step(action)
        # A truncated episode still has a future: bootstrap through it (CleanRL's rule).
        replay.add(obs, action, reward, next_obs, float(terminated))
        totals["total"] += reward
        totals["transport"] += info["r_tran"]
        totals["telecom"] += info["r_tele"]
        totals["steps"] += 1
        obs = next_obs
        if terminated or truncated:
            writer.writerow({"policy": "jax-dqn", "episode": episode, "epsilon": round(epsilon, 4),
                             "total_reward": totals["total"], "transport_reward": totals["transport"],
                             "telecom_reward": totals["telecom"], "steps": totals["steps"]})
            episode += 1
            totals = dict.fromkeys(totals, 0.0) | {"steps": 0}
            obs, _ = env.reset()
        if step >= args.learning_starts and step % args.train_frequency == 0:
            batch = replay.sample(rng, args.batch_size)
            params, opt_state, _ = update(params, target, opt_state, *map(jnp.asarray, batch))
        if step % args.target_every == 0:
            target = params
    return params, greedy, episode


def evaluate(env, choose, seeds):
    """Summed ego reward per episode on each seed."""
    returns = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(choose(obs))
            total += reward
            done = terminated or truncated
        returns.append(total)
    return returns


def main() -> None:
    args = parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    env = skylane.ego_env(seed=args.seed, others="rule")
    started = time.perf_counter()
    try:
        with open(args.out / "train.csv", "w", newline="") as f:
            columns = ["policy", "episode", "epsilon", "total_reward", "transport_reward", "telecom_reward", "steps"]
            writer = csv.DictWriter(f, fieldnames=columns)
            writer.writeheader()
            params, greedy, episodes = train(env, args, writer)
        train_s = time.perf_counter() - started
        seeds = range(10_000, 10_000 + args.eval_episodes)
        dqn = evaluate(env, lambda obs: int(greedy(params, obs)), seeds)
        rng = np.random.default_rng(args.seed + 1)
        random = evaluate(env, lambda obs: int(rng.integers(env.action_space.n)), seeds)
    finally:
        env.close()
    with open(args.out / "heldout.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["policy", "seed", "total_reward"])
        writer.writerows([("jax-dqn", s, r) for s, r in zip(seeds, dqn)])
        writer.writerows([("random", s, r) for s, r in zip(seeds, random)])
    print(f"trained {args.total_steps} steps ({episodes} episodes) in {train_s:.0f} s")
    print(f"held-out seeds {seeds.start}..{seeds.stop - 1}: mean ego reward "
          f"jax-dqn {np.mean(dqn):.3f} vs random {np.mean(random):.3f}")
    if np.mean(dqn) <= np.mean(random):
        raise SystemExit("the trained DQN did not beat random on the held-out seeds")


if __name__ == "__main__":
    main()
