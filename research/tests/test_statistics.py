"""Confidence intervals, the convergence test, and eval.csv and summary.csv, on inputs
small enough to check by hand."""

import csv
import json
import math
import sys

import pytest

from skylane_research.ci import incomplete_beta, mean_ci, t975, t_cdf, welch_ci
from skylane_research.reproduce.console import Failure
from skylane_research.reproduce.statistics import converged, merge_eval, summarise


@pytest.mark.parametrize("df, published", [(1, 12.7062), (2, 4.3027), (4, 2.7764),
                                             (30, 2.0423), (39, 2.0227), (60, 2.0003),
                                             (200, 1.9719)])
def test_t_quantiles_are_the_published_ones(df, published):
    assert t975(df) == pytest.approx(published, abs=1e-4)


def test_t_quantiles_match_their_closed_forms_for_one_and_two_degrees():
    # df 1 is Cauchy: tan(0.475 pi). df 2: (2p - 1) / sqrt(2 p (1 - p)) at p = 0.975.
    assert t975(1) == pytest.approx(math.tan(0.475 * math.pi), rel=1e-12)
    assert t975(2) == pytest.approx(0.95 / math.sqrt(2 * 0.975 * 0.025), rel=1e-12)


def test_fractional_degrees_lie_between_their_neighbours_and_invert_the_cdf():
    # Welch's df 50/17 = 2.94: between t(3) = 3.1824 and t(2) = 4.3027, not rounded down.
    t = t975(50 / 17)
    assert t975(3) < t < t975(2)
    assert t_cdf(t, 50 / 17) == pytest.approx(0.975, abs=1e-12)
    assert t975(10 ** 7) == pytest.approx(1.959964, abs=1e-6)  # the normal quantile
    assert math.isnan(t975(0)) and math.isnan(t975(math.nan))


def test_the_incomplete_beta_at_hand_computed_points():
    # I_x(1, 1) = x; I_x(2, 1) = x^2; I_0.5(a, a) = 0.5 by symmetry.
    assert incomplete_beta(1, 1, 0.3) == pytest.approx(0.3, abs=1e-14)
    assert incomplete_beta(2, 1, 0.6) == pytest.approx(0.36, abs=1e-14)
    assert incomplete_beta(7.5, 7.5, 0.5) == pytest.approx(0.5, abs=1e-14)
    assert (incomplete_beta(3, 2, 0), incomplete_beta(3, 2, 1)) == (0.0, 1.0)


def test_mean_ci_of_one_to_five():
    # mean 3, sample sd sqrt(2.5); half = t(4) 2.776445 * sqrt(2.5) / sqrt(5) = 1.963243.
    mean, half = mean_ci([1, 2, 3, 4, 5])
    assert mean == 3
    assert half == pytest.approx(1.963243, abs=1e-6)


def test_mean_ci_beyond_30_degrees_is_still_student_t():
    # 20 zeros and 20 ones: sd sqrt(10 / 39) = 0.506370; half = t(39) 2.022691 * 0.506370
    # / sqrt(40) = 0.161945 (the normal 1.96 gave 0.156926).
    mean, half = mean_ci([0.0] * 20 + [1.0] * 20)
    assert mean == 0.5
    assert half == pytest.approx(0.161945, abs=1e-6)


def test_mean_ci_drops_nan_and_has_no_interval_for_one_value():
    assert mean_ci([2.0, math.nan, 4.0]) == (3.0, pytest.approx(12.7062, abs=1e-4))
    mean, half = mean_ci([7.0])
    assert mean == 7.0 and math.isnan(half)
    assert all(math.isnan(x) for x in mean_ci([]))


def test_welch_ci_of_two_small_samples():
    # Means 2 and 6; variances of the means 1/3 and 4/3, so se = sqrt(5/3) = 1.290994;
    # df = (5/3)^2 / ((1/3)^2/2 + (4/3)^2/2) = 50/17 = 2.94, t(2.94) = 3.218759.
    diff, half = welch_ci([1, 2, 3], [4, 6, 8])
    assert diff == -4
    assert half == pytest.approx(3.218759 * 1.290994, abs=1e-5)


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


def recording_binary(tmp_path):
    """A stand-in for the skylane binary that appends each command line it gets to
    calls.jsonl, so a test sees what the driver asks of it."""
    calls = tmp_path / "calls.jsonl"
    binary = tmp_path / "skylane"
    binary.write_text(f"#!{sys.executable}\nimport json, sys\n"
                      f"open({str(calls)!r}, 'a').write(json.dumps(sys.argv[1:]) + '\\n')\n")
    binary.chmod(0o755)
    return binary, calls


def test_summarise_asks_skylane_summary_for_both_summaries(make_args, tmp_path):
    binary, calls = recording_binary(tmp_path)
    args = make_args(bin=binary)
    summarise(args)
    metrics = ("total_reward,transport_reward,telecom_reward,collision_rate,collision_episode,"
               "steps,uav_steps,total_reward_per_uav_step")
    by = "policy,trained_shield,shield,uavs_grid=uavs"
    eval_csv = str(args.out / "eval.csv")
    assert [json.loads(line) for line in calls.read_text().splitlines()] == [
        ["summary", eval_csv, "--by", by, "--metrics", metrics,
         "--out", str(args.out / "summary.csv")],
        ["summary", eval_csv, "--by", by + ",stations", "--metrics", metrics,
         "--out", str(args.out / "summary-stations.csv")]]
