"""Confidence intervals, the convergence test, and eval.csv and summary.csv, on inputs
small enough to check by hand."""

import csv
import math

import pytest

from skylane_research.ci import mean_ci, t975, welch_ci
from skylane_research.reproduce.console import Failure
from skylane_research.reproduce.statistics import converged, merge_eval, summarise


def test_t_quantiles_come_from_the_table_up_to_30_degrees_then_the_normal():
    assert t975(1) == 12.706
    assert t975(4) == 2.776
    assert t975(2.9) == 4.303  # fractional degrees round down
    assert t975(0.5) == 12.706  # and never below one
    assert t975(30) == 2.042
    assert t975(31) == 1.96


def test_mean_ci_of_one_to_five():
    # mean 3, sample sd sqrt(2.5) = 1.58114; half = 2.776 * 1.58114 / sqrt(5) = 1.96293.
    mean, half = mean_ci([1, 2, 3, 4, 5])
    assert mean == 3
    assert half == pytest.approx(1.962928, abs=1e-6)


def test_mean_ci_beyond_30_degrees_uses_1_96():
    # 20 zeros and 20 ones: sd sqrt(10 / 39) = 0.506370; half = 1.96 * 0.506370 / sqrt(40).
    mean, half = mean_ci([0.0] * 20 + [1.0] * 20)
    assert mean == 0.5
    assert half == pytest.approx(0.156926, abs=1e-6)


def test_mean_ci_drops_nan_and_has_no_interval_for_one_value():
    assert mean_ci([2.0, math.nan, 4.0]) == (3.0, pytest.approx(12.706))
    mean, half = mean_ci([7.0])
    assert mean == 7.0 and math.isnan(half)
    assert all(math.isnan(x) for x in mean_ci([]))


def test_welch_ci_of_two_small_samples():
    # Means 2 and 6; variances of the means 1/3 and 4/3, so se = sqrt(5/3) = 1.290994;
    # df = (5/3)^2 / ((1/3)^2/2 + (4/3)^2/2) = 50/17 = 2.94, rounded down to 2: t = 4.303.
    diff, half = welch_ci([1, 2, 3], [4, 6, 8])
    assert diff == -4
    assert half == pytest.approx(5.555149, abs=1e-6)


def curve(epsilons, rewards) -> list[dict]:
    """train.csv rows with the two columns the convergence test reads."""
    return [{"epsilon": e, "total_reward": str(r)} for e, r in zip(epsilons, rewards)]


def greedy(evaluations) -> list[dict]:
    """greedy.csv rows: (training episodes done, greedy return) pairs."""
    return [{"after_episodes": str(a), "total_reward": str(r)} for a, r in evaluations]


def test_a_run_converges_when_its_greedy_returns_of_two_windows_agree(make_args):
    rows = curve(["0.05"] * 4, [3, 1, 2, 0])  # exploration crashes: the test ignores them
    evaluations = greedy([(1, 10), (2, 10), (3, 10.1), (4, 10.1)])  # windows: 10 and 10.1
    assert converged(rows, evaluations, make_args(check_every=2, min_episodes=4, tolerance=0.02))
    assert not converged(rows, evaluations,
                         make_args(check_every=2, min_episodes=4, tolerance=0.005))


def test_no_convergence_before_min_episodes_nor_while_exploration_decays(make_args):
    rows = curve(["0.05"] * 4, [10, 10, 10, 10])
    flat = greedy([(2, 10), (4, 10)])
    assert not converged(rows, flat, make_args(check_every=2, min_episodes=5, tolerance=0.02))
    decaying = curve(["0.5", "0.4", "0.3", "0.2"], [10, 10, 10, 10])
    assert not converged(decaying, flat,
                         make_args(check_every=2, min_episodes=4, tolerance=0.02))
    assert not converged(rows, [], make_args(check_every=2, min_episodes=4, tolerance=0.02)), \
        "no greedy evaluation, no convergence"


EVAL_COLUMNS = ["policy", "shield", "uavs_grid", "stations", "episode", "total_reward",
                "transport_reward", "telecom_reward", "collision_rate", "steps", "wall_s"]


def eval_row(policy, total, steps, shield="none") -> dict:
    """One `skylane eval` episode row at 5 UAVs and 10 stations."""
    return {"policy": policy, "shield": shield, "uavs_grid": "5", "stations": "10",
            "episode": "0", "total_reward": str(total), "transport_reward": "1",
            "telecom_reward": "0.5", "collision_rate": "0", "steps": str(steps), "wall_s": "9.9"}


def write_cell(path, rows) -> None:
    """An eval.csv as `skylane eval` writes it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=EVAL_COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


def test_merge_eval_tags_each_row_and_drops_the_wall_times(make_args):
    args = make_args(methods=["rule"], shields=["none"], train_shielded=[], seeds=2)
    write_cell(args.work / "eval/none/u5-seed0/eval.csv", [eval_row("rule", 3, 4)])
    write_cell(args.work / "eval/none/u5-seed1/eval.csv", [eval_row("rule", 5, 0)])
    rows = merge_eval(args)
    assert [(r["train_seed"], r["trained_shield"]) for r in rows] == [("0", "none"), ("1", "none")]
    # 3 / 4 steps, and 5 over a 0-step episode counted as one step.
    assert [r["total_reward_per_uav_step"] for r in rows] == ["0.750000", "5.000000"]
    lines = (args.out / "eval.csv").read_text().splitlines()
    assert lines[0] == ("policy,shield,uavs_grid,stations,episode,total_reward,transport_reward,"
                        "telecom_reward,collision_rate,steps,train_seed,trained_shield,"
                        "total_reward_per_uav_step")
    assert lines[1] == "rule,none,5,10,0,3,1,0.5,0,4,0,none,0.750000"


def test_merge_eval_names_the_first_cell_not_evaluated(make_args):
    args = make_args(methods=["rule"], shields=["none"], train_shielded=[], seeds=2)
    write_cell(args.work / "eval/none/u5-seed0/eval.csv", [eval_row("rule", 3, 4)])
    with pytest.raises(Failure, match=r"no evaluation at .*/eval/none/u5-seed1/eval.csv"):
        merge_eval(args)


def test_summarise_gives_mean_and_ci_per_method_shield_and_density(make_args):
    args = make_args()
    rows = [{**eval_row("rule", total, 30), "trained_shield": "none",
             "total_reward_per_uav_step": str(total / 30)} for total in (1, 3)]
    rows.append({**eval_row("ddqn", 6, 30, shield="ttc"), "trained_shield": "ttc",
                 "total_reward_per_uav_step": "0.2"})
    summary = summarise(args, rows)
    # Sorted by (policy, trained shield, shield, density): ddqn before rule.
    assert [(s["policy"], s["episodes"]) for s in summary] == [("ddqn", 1), ("rule", 2)]
    rule = summary[1]
    # Rewards 1 and 3: mean 2, sd sqrt(2), half = 12.706 * sqrt(2) / sqrt(2) = 12.706.
    assert (rule["total_reward"], rule["total_reward_ci95"]) == ("2.0000", "12.7060")
    assert (rule["steps"], rule["steps_ci95"]) == ("30.0000", "0.0000")
    assert summary[0]["total_reward_ci95"] == "nan"  # one episode has no interval
    lines = (args.out / "summary.csv").read_text().splitlines()
    assert lines[0].startswith("policy,trained_shield,shield,uavs,episodes,total_reward,"
                               "total_reward_ci95,transport_reward,")
    assert lines[2].startswith("rule,none,none,5,2,2.0000,12.7060,1.0000,0.0000,")
