"""Shared helpers: the driver's options as a namespace, built without argparse, so each
test states only the options it depends on."""

from pathlib import Path
from types import SimpleNamespace

import pytest

# What parse_args gives for the options the pure parts read, at a small scale.
DEFAULTS = dict(
    uavs=[5], stations=[10], train_stations=10, seeds=1, methods=["rule", "ddqn"],
    shields=["none", "ttc"], train_shielded=["ddqn"], max_episodes=30, min_episodes=20,
    check_every=10, tolerance=0.02, greedy_every=None, greedy_episodes=10, eval_episodes=4, layout_seed=42, llm_base_url=None,
    llm_model=None, llm_episodes=2, bundled_llm=False, check=False, argv=[],
)


@pytest.fixture
def make_args(tmp_path: Path):
    """A factory of option namespaces with --work and --out under the test's tmp dir."""
    def make(**options) -> SimpleNamespace:
        """The defaults above, with `options` in their place."""
        values = {"work": tmp_path / "work", "out": tmp_path / "out", **DEFAULTS, **options}
        return SimpleNamespace(**values)
    return make
