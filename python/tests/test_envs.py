"""The Python envs against real SUMO: API conformance (PettingZoo, Gymnasium), determinism,
equality with the CLI's traces, one env per process, subprocess vector envs, rendering.

Run by tests/python_api.rs (cargo test), which passes the CLI binary as SKYLANE_BIN.
"""

import contextlib
import csv
import os
import pathlib
import re
import subprocess

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import skylane

STEPS = 8


@contextlib.contextmanager
def opened(env):
    try:
        yield env
    finally:
        env.close()


def cli_binary() -> str:
    binary = os.environ.get("SKYLANE_BIN")
    if not binary or not pathlib.Path(binary).is_file():
        pytest.fail("SKYLANE_BIN must name the built skylane binary (tests/python_api.rs sets it)")
    return binary


def test_parallel_env_passes_pettingzoo_api_test():
    with opened(skylane.parallel_env(max_steps=STEPS, meta="rule")) as env:
        parallel_api_test(env, num_cycles=3 * STEPS)


def test_ego_env_passes_gymnasium_check_env():
    with opened(skylane.ego_env(max_steps=STEPS, others="rule")) as env:
        check_env(env, skip_render_check=True)


def traffic(infos):
    """Where each UAV is (position, lane) and how fast it flies: the traffic alone, none of
    the radio that fading or the station layout would change."""
    return sorted((agent, info["position"], info["lane"], info["speed"]) for agent, info in infos.items())


def rollout(env, seed, actions_per_step):
    """The traffic at the reset, then the observations and rewards of one episode with
    fixed action choices."""
    observations, infos = env.reset(seed=seed)
    trace = [traffic(infos), sorted((agent, obs.tolist()) for agent, obs in observations.items())]
    for step in range(STEPS):
        if not env.agents:
            break
        actions = {agent: actions_per_step[step % len(actions_per_step)] for agent in env.agents}
        observations, rewards, *_ = env.step(actions)
        trace.append(sorted(rewards.items()))
        trace.append(sorted((agent, obs.tolist()) for agent, obs in observations.items()))
    return trace


def test_the_same_seed_gives_the_same_observations_and_rewards():
    with opened(skylane.parallel_env(max_steps=STEPS)) as env:
        first = rollout(env, 5, [9, 4, 0, 13])
        second = rollout(env, 5, [9, 4, 0, 13])
        other = rollout(env, 6, [9, 4, 0, 13])
    assert first == second
    # The drawn demand varies with the seed: another seed starts another traffic, which
    # the observations and rewards (the radio's fading varies with it too) cannot show alone.
    assert first[0] != other[0], f"another seed starts the same traffic: {first[0]}"
    assert first != other, "another seed gives another episode"


def start_positions(env, seed):
    """Every UAV's position and speed right after a reset."""
    _, infos = env.reset(seed=seed)
    return {agent: (info["position"], info["speed"]) for agent, info in infos.items()}


def test_another_seed_draws_another_traffic_and_uavs_sets_the_count():
    with opened(skylane.parallel_env(uavs=12, max_steps=STEPS)) as env:
        assert len(env.possible_agents) == 12
        first, again, other = (start_positions(env, seed) for seed in (5, 5, 6))
    assert first == again, "one seed, one traffic"
    assert sorted(first) == sorted(other) and len(first) == 12, "every UAV departs at t = 0"
    moved = [agent for agent in first if first[agent] != other[agent]]
    assert len(moved) == 12, f"another seed places every UAV elsewhere: {moved}"


def observations_after(env, steps, seed=5):
    """Each step's observations and truncation flags, IDLE+t1 for every UAV."""
    env.reset(seed=seed)
    seen = []
    for _ in range(steps):
        observations, _, _, truncations, _ = env.step({a: 3 for a in env.agents})
        seen.append(({a: o.tolist() for a, o in observations.items()}, truncations))
    return seen


def test_the_last_observation_is_the_state_after_the_last_step():
    # SB3 and other learners bootstrap a truncated transition from the final observation,
    # so it must be the state the last step led to, which a longer episode shows next.
    with opened(skylane.parallel_env(max_steps=STEPS)) as env:
        short = observations_after(env, STEPS)
    with opened(skylane.parallel_env(max_steps=STEPS + 1)) as env:
        longer = observations_after(env, STEPS)
    final, truncated = short[-1]
    assert all(truncated.values()), f"the step limit truncates every UAV: {truncated}"
    assert final == longer[-1][0]
    assert final != short[-2][0], "the final observation is not the one before the step"


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def joint_index(row):
    transport = ["LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER"].index(row["action"])
    telecom = ["t1", "t2", "t3"].index(row["telecom"])
    index = transport * 3 + telecom
    assert skylane.ACTIONS[index] == (row["action"], row["telecom"])
    return index


def replay_cli_episode(out, seed, layout_seed=None):
    """Runs one CLI random episode, replays its actions through an env on the same seeds,
    checks every reward and position, and returns the CLI's steps.csv."""
    layout = [] if layout_seed is None else ["--layout-seed", str(layout_seed)]
    cli_out = out / "cli"
    subprocess.run(
        [cli_binary(), "run", "--policy", "random", "--seed", str(seed), "--episodes", "1",
         "--out", str(cli_out), *layout],
        check=True, capture_output=True,
    )
    cli_steps = read_rows(cli_out / "steps.csv")
    by_step = {}
    for row in cli_steps:
        by_step.setdefault(int(row["step"]), []).append(row)
    env_out = out / "env"
    with opened(skylane.parallel_env(seed=seed, layout_seed=layout_seed, trace_dir=env_out)) as env:
        env.reset(seed=seed)
        for step in sorted(by_step):
            rows = by_step[step]
            assert sorted(env.agents) == sorted(row["uav"] for row in rows), f"step {step}"
            _, rewards, _, _, infos = env.step({row["uav"]: joint_index(row) for row in rows})
            for row in rows:
                uav = row["uav"]
                assert infos[uav]["r_tran"] == float(row["r_tran"]), (step, uav)
                assert infos[uav]["r_tele"] == float(row["r_tele"]), (step, uav)
                assert rewards[uav] == float(row["r_tran"]) + float(row["r_tele"]), (step, uav)
                x, y, _ = infos[uav]["position"]
                assert (x, y) == (float(row["x"]), float(row["y"])), (step, uav)
        assert not env.agents, "the CLI's episode ended here too"
    # One engine, not two: the env's own traces are the CLI's, byte for byte.
    for name in ["steps.csv", "haps.csv"]:
        assert (env_out / name).read_bytes() == (cli_out / name).read_bytes(), name
    return (cli_out / "steps.csv").read_bytes()


def test_replaying_the_clis_random_actions_gives_the_clis_traces(tmp_path):
    replay_cli_episode(tmp_path, 17)


def test_layout_seed_is_the_clis_layout_seed(tmp_path):
    own_layout = replay_cli_episode(tmp_path / "own", 17)
    other_layout = replay_cli_episode(tmp_path / "fixed", 17, layout_seed=3)
    assert own_layout != other_layout, "another layout seed places the stations elsewhere"


def test_a_second_env_in_one_process_is_refused_with_the_reason_and_the_fix():
    with opened(skylane.parallel_env(max_steps=STEPS)) as first:
        first.reset(seed=1)
        # An env claims libsumo at its first reset, so building a second one is allowed
        # (vector wrappers copy envs); stepping it is not.
        with opened(skylane.ego_env(max_steps=STEPS)) as second:
            with pytest.raises(skylane.SkylaneError) as refused:
                second.reset(seed=1)
    message = str(refused.value)
    assert "one simulation per process" in message and "AsyncVectorEnv" in message
    # Closing the first frees libsumo for the next.
    with opened(skylane.ego_env(max_steps=STEPS)) as env:
        env.reset(seed=1)


def make_ego(seed):
    return lambda: skylane.ego_env(max_steps=STEPS, seed=seed)


def test_two_envs_in_two_subprocesses_run_at_once():
    vector = gymnasium.vector.AsyncVectorEnv([make_ego(3), make_ego(4)])
    try:
        observations, _ = vector.reset(seed=[3, 4])
        vector_rewards = []
        for _ in range(3):
            observations, rewards, *_ = vector.step(np.array([9, 9]))
            vector_rewards.append(rewards.tolist())
    finally:
        vector.close()
    # Each subprocess ran the same episode a lone env runs on its seed.
    for column, seed in enumerate([3, 4]):
        with opened(skylane.ego_env(max_steps=STEPS, seed=seed)) as env:
            env.reset(seed=seed)
            alone = [env.step(9)[1] for _ in range(3)]
        assert [rewards[column] for rewards in vector_rewards] == alone


def test_supersuit_vector_env_runs_one_env_per_worker_process():
    import supersuit

    env = supersuit.black_death_v3(skylane.parallel_env(max_steps=STEPS))
    vector = supersuit.concat_vec_envs_v1(
        supersuit.pettingzoo_env_to_vec_env_v1(env), 2, num_cpus=2, base_class="gymnasium"
    )
    try:
        observations, _ = vector.reset(seed=7)
        # 2 copies x 5 UAVs, one row each.
        assert observations.shape == (10, env.observation_space("uav0").shape[0])
        for _ in range(3):
            observations, rewards, *_ = vector.step(np.full(10, 9))
        assert np.isfinite(rewards).all()
    finally:
        vector.close()


def test_the_shield_masks_reach_the_infos_and_the_env_applies_them():
    overrides = collided = 0
    with opened(skylane.parallel_env(uavs=40, shield="ttc", max_steps=STEPS)) as env:
        _, infos = env.reset(seed=4)
        while env.agents:
            for agent in env.agents:
                mask = infos[agent]["action_mask"]
                assert mask.dtype == np.int8 and mask.shape == (15,) and mask.any()
            # Ignoring the masks: the env's shield replaces what they forbid.
            actions = {agent: env.action_space(agent).sample() for agent in env.agents}
            _, _, _, _, infos = env.step(actions)
            overrides += sum(info["shield_override"] for info in infos.values())
            collided += sum(info["collided"] for info in infos.values())
    assert collided == 0, "no collision under the shield"
    assert overrides > 0, "random actions get overridden"


def test_rgb_array_render_draws_a_frame():
    with opened(skylane.parallel_env(max_steps=STEPS, render_mode="rgb_array")) as env:
        env.reset(seed=2)
        frame = env.render()
    assert frame.shape == (240, 640, 3) and frame.dtype == np.uint8
    colours = {tuple(pixel) for pixel in frame.reshape(-1, 3)[::7]}
    assert len(colours) > 3, "roads, stations and UAVs are drawn"


def test_trace_format_parquet_writes_the_clis_rows_as_parquet(tmp_path):
    """The env's Parquet traces hold the rows its CSV traces hold, one part per episode."""
    import pyarrow.dataset as ds  # pinned in scripts/requirements.txt: a missing one fails

    tables = {}
    for trace_format in ["csv", "parquet"]:
        out = tmp_path / trace_format
        with opened(skylane.parallel_env(max_steps=STEPS, trace_dir=out, trace_format=trace_format)) as env:
            for seed in [3, 4]:
                env.reset(seed=seed)
                while env.agents:
                    env.step({agent: 4 for agent in env.agents})
        tables[trace_format] = out
    assert not (tables["parquet"] / "steps.csv").exists()
    for name in ["steps", "haps", "episodes"]:
        parquet = ds.dataset(tables["parquet"] / f"{name}.parquet", format="parquet").to_table()
        rows = read_rows(tables["csv"] / f"{name}.csv")
        assert parquet.num_rows == len(rows), name
        assert parquet.column("episode").to_pylist() == [int(r["episode"]) for r in rows], name
        assert len(list((tables["parquet"] / f"{name}.parquet").glob("part-*.parquet"))) == 2, name
    steps = ds.dataset(tables["parquet"] / "steps.parquet", format="parquet").to_table()
    rows = read_rows(tables["csv"] / "steps.csv")
    assert steps.column("uav").to_pylist() == [r["uav"] for r in rows]
    assert steps.column("r_tran").to_pylist() == [float(r["r_tran"]) for r in rows]


def test_bad_arguments_are_one_line_errors():
    with pytest.raises(skylane.SkylaneError, match=r"trace_format: 'xml' is not a trace format \(one of: csv, parquet\)"):
        skylane.parallel_env(trace_format="xml")
    with pytest.raises(skylane.SkylaneError, match="meta='oracle'"):
        skylane.parallel_env(meta="oracle")
    with pytest.raises(skylane.SkylaneError, match="unknown state encoder"):
        skylane.parallel_env(encoder="pixels")
    with opened(skylane.parallel_env(max_steps=STEPS)) as env:
        env.reset(seed=1)
        with pytest.raises(skylane.SkylaneError, match="out of range"):
            env.step({agent: 15 for agent in env.agents})
        with pytest.raises(skylane.SkylaneError, match="no action for agent"):
            env.step({})


def test_ego_among_sumo_driven_uavs_is_the_only_one_commanded():
    with opened(skylane.ego_env(max_steps=STEPS, others="sumo")) as env:
        _, info = env.reset(seed=3)
        speeds = [info["speed"]]
        for _ in range(4):
            _, reward, terminated, truncated, info = env.step(9)  # FASTER, t1
            speeds.append(info["speed"])
            assert np.isfinite(reward)
            if terminated or truncated:
                break
    assert speeds[-1] > speeds[0], f"the ego accelerates on FASTER: {speeds}"


def test_others_flies_a_checkpoint_that_skylane_train_wrote(tmp_path):
    """A DDQN checkpoint as others: replaying the ego's actions of a CLI run of that
    checkpoint gives the CLI's traces, so the others flew the checkpoint greedily."""
    train = tmp_path / "ddqn"
    subprocess.run(
        [cli_binary(), "train", "--policy", "ddqn", "--episodes", "2", "--out", str(train)],
        check=True, capture_output=True,
    )
    checkpoint = train / "checkpoint"
    cli_out = tmp_path / "cli"
    subprocess.run(
        [cli_binary(), "run", "--policy", "ddqn", "--checkpoint", str(checkpoint),
         "--seed", "17", "--episodes", "1", "--out", str(cli_out)],
        check=True, capture_output=True,
    )
    cli_steps = read_rows(cli_out / "steps.csv")
    ego_rows = [row for row in cli_steps if row["uav"] == "uav0"]
    env_out = tmp_path / "env"
    with opened(skylane.ego_env(seed=17, others=checkpoint, trace_dir=env_out)) as env:
        env.reset(seed=17)
        for row in ego_rows:
            _, _, terminated, truncated, info = env.step(joint_index(row))
            assert info["r_tran"] == float(row["r_tran"]), row["step"]
        assert terminated or truncated, "the CLI's episode ended here too"
    others = {row["uav"] for row in cli_steps} - {"uav0"}
    assert others, "the drawn demand has UAVs beside the ego"
    assert (env_out / "steps.csv").read_bytes() == (cli_out / "steps.csv").read_bytes()


def test_others_naming_a_directory_that_is_no_checkpoint_is_a_one_line_error(tmp_path):
    with pytest.raises(skylane.SkylaneError) as refused:
        skylane.ego_env(others=tmp_path)
    message = str(refused.value)
    assert "\n" not in message
    assert f"others='{tmp_path}'" in message, message
    assert "no checkpoint written by `skylane train`" in message, message


@pytest.mark.parametrize(
    "action, why",
    [
        (-1, "is out of range"),
        (15, "is out of range"),
        (2**70, "is out of range"),
        (2.5, r"is not an integer \(a float\)"),
        (np.float64(3.0), r"is not an integer \(a float64\)"),
        ("3", r"is not an integer \(a str\)"),
        (None, r"is not an integer \(a NoneType\)"),
        (True, "is a bool, not an action index"),
        (np.True_, "is a bool, not an action index"),
    ],
)
def test_an_action_that_is_not_an_integer_from_0_to_14_names_the_agent_and_the_value(action, why):
    with opened(skylane.parallel_env(max_steps=STEPS)) as env:
        env.reset(seed=1)
        agent = env.agents[0]
        actions = {other: 0 for other in env.agents}
        actions[agent] = action
        with pytest.raises(skylane.SkylaneError) as refused:
            env.step(actions)
        message = str(refused.value)
        assert "\n" not in message
        assert f"action {action!r} for agent '{agent}' " in message, message
        assert re.search(why, message), message
        assert "an integer from 0 to 14" in message, message
        # The refused step left the episode as it was: a good step still plays.
        observations, *_ = env.step({other: 0 for other in env.agents})
        assert observations


def test_python_and_numpy_integers_are_actions_in_both_envs():
    with opened(skylane.parallel_env(max_steps=STEPS)) as env:
        env.reset(seed=1)
        kinds = [14, np.int64(9), np.int8(4), np.uint8(1), np.array(13)]
        actions = {agent: kinds[n % len(kinds)] for n, agent in enumerate(env.agents)}
        observations, *_ = env.step(actions)
        assert observations
    with opened(skylane.ego_env(max_steps=STEPS, others="rule")) as env:
        env.reset(seed=1)
        env.step(np.int64(9))
        with pytest.raises(skylane.SkylaneError, match=rf"action 2\.5 for agent '{env.ego}'"):
            env.step(2.5)
