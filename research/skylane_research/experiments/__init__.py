"""Our DDQN against Stable-Baselines3's DQN: the cross-check the reproduction's sb3 stage
runs, and the studies over seeds, Q-values and single updates built on it. They need
scripts/requirements-sb3.txt (PyTorch and SB3)."""
