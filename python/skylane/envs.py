"""PettingZoo and Gymnasium envs over skylane's Rust engine (``skylane._native.Engine``).

Observations are float32 vectors from a named state encoder (``rl`` by default: the
features the DDQN baseline sees). Actions are ``Discrete(15)`` joint actions, index
``transport * 3 + telecom`` with transport in (LANE_LEFT, IDLE, LANE_RIGHT, FASTER,
SLOWER) and telecom in (t1, t2, t3): see ``skylane.ACTIONS``. An action is a Python int
or a numpy integer from 0 to 14; anything else (a bool, a float such as 2.5, a string, -1,
15) is refused with a one-line ``skylane.SkylaneError`` naming the agent and the value,
and the episode stays where it was. A UAV's reward is the seed paper's r_tran + r_tele
(eqs. 14-15) with the scenario's weights; ``infos`` carry each term, the serving station
and its kind, SINR, rate, weighted rate and handover.
"""

from __future__ import annotations

import os
import pathlib
from typing import Any, NamedTuple

import gymnasium
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ._data import bundled_prompts, bundled_scenario
from ._native import ACTIONS, Engine

_RENDER_SIZE = (640, 240)


def default_scenario() -> pathlib.Path:
    """``$SKYLANE_SCENARIO``, else the bundled aerial-highway scenario, package data of the
    wheel (in a checkout, a link to ``sumo-scenarios/aerial-highway``); pass
    ``scenario=`` to use your own."""
    explicit = os.environ.get("SKYLANE_SCENARIO")
    if explicit:
        return pathlib.Path(explicit)
    return bundled_scenario()


def _environment_fallbacks() -> dict:
    """The environment's stand-ins for LLM keys a scenario file leaves out, read here at
    the package's boundary as the CLI reads them at its own (empty counts as unset); the
    prompt templates default to the package's own."""
    def nonempty(name: str) -> str | None:
        value = os.environ.get(name, "")
        return value if value.strip() else None

    return {
        "llm_base_url": nonempty("OPENAI_BASE_URL"),
        "llm_api_key": nonempty("OPENAI_API_KEY"),
        "prompts_dir": os.environ.get("SKYLANE_PROMPTS_DIR") or str(bundled_prompts()),
    }


class _Answer(NamedTuple):
    """One UAV in the engine's answer to a reset or a step."""

    id: str
    observation: bytes
    reward: float
    terminated: bool
    truncated: bool
    info: dict


def _answers(agents) -> list[_Answer]:
    """The engine's per-UAV tuples, by name."""
    return [_Answer(*agent) for agent in agents]


def _observation(raw: bytes) -> np.ndarray:
    return np.frombuffer(raw, dtype=np.float32).copy()


def _info(raw: dict) -> dict:
    """The engine's info with its action mask as PettingZoo's int8 array."""
    raw["action_mask"] = np.asarray(raw["action_mask"], dtype=np.int8)
    return raw


def _frame(engine: Engine) -> np.ndarray:
    width, height = _RENDER_SIZE
    raw = engine.render(width, height)
    return np.frombuffer(raw, dtype=np.uint8).reshape(height, width, 3).copy()


def _arguments(scope: dict) -> dict:
    """An env's constructor arguments, from its ``locals()`` at the top of ``__init__``."""
    return {name: value for name, value in scope.items() if name not in ("self", "__class__")}


def _rebuild(cls, arguments):
    return cls(**arguments)


class _EngineEnv:
    """What both envs share: the engine built from the constructor's arguments, pickling,
    rendering and closing.

    Pickling an env gives a fresh env with the same arguments (SUMO is not copied):
    vector wrappers (gymnasium's AsyncVectorEnv, SuperSuit's concat_vec_envs_v1) copy envs
    and send them to worker processes, where each claims libsumo at its first reset."""

    def _open(self, arguments: dict) -> None:
        self._arguments = arguments
        render_mode = arguments["render_mode"]
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r}: skylane renders 'rgb_array' only")
        self.render_mode = render_mode
        options = {k: v for k, v in arguments.items() if k not in ("scenario", "render_mode")}
        for path in ("demand", "trace_dir", "others"):
            if isinstance(options.get(path), os.PathLike):
                options[path] = os.fspath(options[path])
        scenario = str(arguments["scenario"] or default_scenario())
        self._engine = Engine(scenario, **options, **_environment_fallbacks())
        low, high = (np.array(side, dtype=np.float32) for side in zip(*self._engine.observation_bounds))
        self._box = spaces.Box(low, high, dtype=np.float32)

    def __reduce__(self):
        return (_rebuild, (type(self), self._arguments))

    def render(self):
        if self.render_mode is None:
            gymnasium.logger.warn("render() without render_mode='rgb_array' draws nothing")
            return None
        return _frame(self._engine)

    def close(self) -> None:
        self._engine.close()


class _SeedSequence:
    """Episode seeds as ``skylane run`` numbers them: a reset's seed, then seed + 1, ...
    A reset without a seed before any seed uses the scenario's (its base seed + episode)."""

    def __init__(self) -> None:
        self._next: int | None = None

    def take(self, seed: int | None) -> int | None:
        if seed is not None:
            if seed < 0:
                raise ValueError(f"seed must be non-negative, got {seed}")
            self._next = seed
        chosen = self._next
        if self._next is not None:
            self._next += 1
        return chosen


class SkylaneParallelEnv(_EngineEnv, ParallelEnv):
    """Every controlled UAV is an agent; agents appear as SUMO inserts UAVs and leave as
    they collide or arrive. ``meta`` picks the HAPS meta-controller that runs inside:
    ``none``, ``rule`` or ``llm`` (the scenario's ``[agents.llm]`` server)."""

    metadata = {"name": "skylane_parallel_v0", "render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(
        self,
        scenario: str | os.PathLike | None = None,
        demand: str | os.PathLike | None = None,
        uavs: int | None = None,
        stations: int | None = None,
        seed: int | None = None,
        layout_seed: int | None = None,
        encoder: str = "rl",
        meta: str = "none",
        max_steps: int | None = None,
        render_mode: str | None = None,
        trace_dir: str | os.PathLike | None = None,
        trace_format: str | None = None,
        shield: str | None = None,
    ) -> None:
        self._open(_arguments(locals()))
        self.possible_agents = list(self._engine.possible_agents)
        self.agents: list[str] = []
        self.observation_spaces = {agent: self._box for agent in self.possible_agents}
        self.action_spaces = {agent: spaces.Discrete(len(ACTIONS)) for agent in self.possible_agents}
        self.max_steps = self._engine.max_steps
        # The episodes.csv row of the latest finished episode, as a dict.
        self.last_episode: dict | None = None
        self._seeds = _SeedSequence()

    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        agents, _done, _episode = self._engine.reset(self._seeds.take(seed))
        agents = _answers(agents)
        self.agents = [agent.id for agent in agents]
        observations = {agent.id: _observation(agent.observation) for agent in agents}
        infos = {agent.id: _info(agent.info) for agent in agents}
        return observations, infos

    def step(self, actions: dict[str, Any]):
        # The engine checks each action (int() here would turn 2.5 into 2 and True into 1).
        agents, done, episode = self._engine.step(dict(actions))
        observations, rewards, terminations, truncations, infos = {}, {}, {}, {}, {}
        for agent in _answers(agents):
            observations[agent.id] = _observation(agent.observation)
            rewards[agent.id] = agent.reward
            terminations[agent.id] = agent.terminated
            truncations[agent.id] = agent.truncated
            infos[agent.id] = _info(agent.info)
        self.agents = [] if done else [a for a in observations if not (terminations[a] or truncations[a])]
        self.last_episode = episode
        return observations, rewards, terminations, truncations, infos


class SkylaneEgoEnv(_EngineEnv, gymnasium.Env):
    """highway-env's style: the agent drives the ego UAV (the demand's first UAV unless
    ``ego`` names one); the other UAVs fly ``others``: a built-in policy (``rule``,
    ``sumo``, ``random``, ...) or a checkpoint directory that ``skylane train`` wrote (a
    DDQN or Envelope policy, flown greedily). The episode ends when the ego collides or
    arrives (terminated) or at the step limit or another UAV's collision (truncated)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(
        self,
        scenario: str | os.PathLike | None = None,
        demand: str | os.PathLike | None = None,
        uavs: int | None = None,
        stations: int | None = None,
        seed: int | None = None,
        layout_seed: int | None = None,
        encoder: str = "rl",
        others: str | os.PathLike = "rule",
        ego: str | None = None,
        max_steps: int | None = None,
        render_mode: str | None = None,
        trace_dir: str | os.PathLike | None = None,
        trace_format: str | None = None,
        shield: str | None = None,
    ) -> None:
        self._open(_arguments(locals()))
        self.ego = self._engine.ego
        self.observation_space = self._box
        self.action_space = spaces.Discrete(len(ACTIONS))
        self._seeds = _SeedSequence()
        self._last_observation = np.zeros(self.observation_space.shape, dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        agents, _done, _episode = self._engine.reset(self._seeds.take(seed))
        ego = self._ego_of(agents)
        self._last_observation = _observation(ego.observation)
        return self._last_observation, _info(ego.info)

    def step(self, action):
        agents, _done, episode = self._engine.step({self.ego: action})
        ego = self._ego_of(agents)
        self._last_observation = _observation(ego.observation)
        info = _info(ego.info)
        if episode is not None:
            info["episode_row"] = episode
        return self._last_observation, ego.reward, ego.terminated, ego.truncated, info

    def _ego_of(self, agents) -> _Answer:
        for agent in _answers(agents):
            if agent.id == self.ego:
                return agent
        raise RuntimeError(f"the ego UAV '{self.ego}' is not in the engine's answer")


def parallel_env(**kwargs) -> SkylaneParallelEnv:
    """A PettingZoo ``ParallelEnv`` (see :class:`SkylaneParallelEnv` for the arguments)."""
    return SkylaneParallelEnv(**kwargs)


def ego_env(**kwargs) -> SkylaneEgoEnv:
    """A Gymnasium ``Env`` (see :class:`SkylaneEgoEnv` for the arguments)."""
    return SkylaneEgoEnv(**kwargs)
