"""skylane: UAV swarms on a 3D aerial highway, as Python envs.

SUMO runs the traffic in this process (libsumo); skylane's Rust engine computes the
3GPP TR 36.777 ground-to-air channels, the UAV-HAPS link, association, handovers and the
seed paper's rewards. The envs are thin wrappers over that engine, the same one the
``skylane`` command line runs.

* :func:`parallel_env` - a PettingZoo ``ParallelEnv``: one agent per UAV.
* :func:`ego_env` - a Gymnasium ``Env``: one ego UAV among UAVs flying a built-in policy.
* :data:`ACTIONS` - the 15 joint actions, ``(transport, telecom)`` by action index.

libsumo holds one simulation per process, so one env per process: use
``gymnasium.vector.AsyncVectorEnv`` or one subprocess per env for more.
"""

from ._native import ACTIONS, SkylaneError, __version__
from .envs import SkylaneEgoEnv, SkylaneParallelEnv, default_scenario, ego_env, parallel_env

__all__ = [
    "ACTIONS",
    "SkylaneError",
    "SkylaneEgoEnv",
    "SkylaneParallelEnv",
    "__version__",
    "default_scenario",
    "ego_env",
    "parallel_env",
]
