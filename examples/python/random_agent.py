"""A random agent on skylane's PettingZoo ParallelEnv: every UAV picks one of the 15 joint
actions at random each step. Prints each episode's summed reward and how it ended.

    .venv/bin/python examples/python/random_agent.py [episodes]
"""

import sys

import skylane


def main() -> None:
    episodes = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    env = skylane.parallel_env(seed=42)
    try:
        for episode in range(episodes):
            observations, infos = env.reset(seed=42 + episode)
            total = 0.0
            while env.agents:
                actions = {agent: env.action_space(agent).sample() for agent in env.agents}
                observations, rewards, terminations, truncations, infos = env.step(actions)
                total += sum(rewards.values())
            row = env.last_episode
            print(f"episode {episode}: reward {total:.2f} over {row['steps']} steps, "
                  f"ended by {row['end_reason']}, {row['collisions']} collisions")
    finally:
        env.close()


if __name__ == "__main__":
    main()
