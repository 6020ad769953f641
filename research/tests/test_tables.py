"""The README's tables beside the claims and what they read from OUT, on constructed
summaries and runs."""

import math

from constructed import publish, summary_row
from skylane_research.reproduce import results, tables


def test_a_missing_summary_cell_reads_as_nan():
    assert results.fmt(*results.metric([], "rule", "none", 5, "steps")) == "nan ± nan"
    assert results.fmt(1.23456, digits=3) == "1.235"


def test_a_summary_value_is_read_from_its_mean_and_ci_columns():
    row = summary_row("ddqn", 5, shield="ttc", trained="ttc", total_reward=(3.5, 0.25))
    assert results.metric([row], "ddqn", "ttc", 5, "total_reward", "ttc") == (3.5, 0.25)
    assert results.at_stations([row, {**row, "stations": "5"}], 10) == [row]


def test_the_greedy_window_is_the_evaluations_of_the_last_check_every_episodes(make_args):
    args = make_args(check_every=4)
    greedy = [{"after_episodes": str(a), "total_reward": str(t)}
              for a, t in ((4, 100), (6, 10), (8, 20), (8, 30))]
    # Done 8: evaluations after 5-8 episodes, (10 + 20 + 30) / 3 = 20.
    assert results.greedy_window(args, 8, greedy) == 20
    assert math.isnan(results.greedy_window(args, 12, greedy))  # none after 9-12


def test_the_training_table_shows_the_greedy_window_beside_the_training_one(make_args):
    args = make_args(methods=["ddqn"], train_shielded=[], uavs=[5], seeds=1, check_every=2)
    publish(args.out, "ddqn", 0, {"episodes": 4, "converged": False}, [1, 2, 3, 5],
            [10, 12, 20, 30], greedy=[(2, 9), (4, 21)])
    # Greedy: the evaluation after 4 episodes (the window is 3-4); training: (3 + 5) / 2
    # and (20 + 30) / 2.
    assert tables.training_table(args)[2] == (
        "| ddqn | 5 | 0 | 4 (not converged) | 21.00 | 4.00 | 25.0 |")


def test_the_shield_table_judges_each_variant_against_the_papers_line(make_args):
    args = make_args(methods=["ddqn"], train_shielded=["ddqn"], uavs=[5])
    summary = [summary_row("ddqn", 5, collision_episode=(0.2, 0.05),
                           collision_rate=(0.04, 0.01), total_reward=(20, 1)),
               summary_row("ddqn", 5, shield="ttc", collision_episode=(0.0, 0.0),
                           collision_rate=(0.0, 0.0), total_reward=(25, 1)),
               summary_row("ddqn", 5, shield="ttc", trained="ttc",
                           collision_episode=(0.05, 0.05), collision_rate=(0.01, 0.01),
                           total_reward=(26, 1))]
    lines = tables.shield_table(args, summary)
    assert lines[2:] == [
        "| ddqn | 5 | no shield | 0.200 ± 0.050 | 0.040 ± 0.010 | 20.00 ± 1.00 | does not hold |",
        "| ddqn | 5 | shield at eval | 0.000 ± 0.000 | 0.000 ± 0.000 | 25.00 ± 1.00 | holds |",
        "| ddqn | 5 | trained and evaluated with shield | 0.050 ± 0.050 | 0.010 ± 0.010 "
        "| 26.00 ± 1.00 | ambiguous |"]


def test_the_transfer_table_marks_the_trained_count(make_args):
    args = make_args(methods=["ddqn"], uavs=[5], stations=[5, 10], train_stations=10)
    by_stations = [{**summary_row("ddqn", 5, total_reward=(t, 1), collision_episode=(c, 0.01)),
                    "stations": str(s)} for s, t, c in ((5, 12, 0.3), (10, 20, 0.1))]
    assert tables.transfer_table(args, by_stations) == [
        "| learner | UAVs | 5 stations | 10 stations (trained) |", "|---|---|---|---|",
        "| ddqn | 5 | 12.00 ± 1.00 (0.300 ± 0.010) | 20.00 ± 1.00 (0.100 ± 0.010) |"]


def test_the_sb3_verdict_needs_the_cis_apart_to_say_no():
    assert tables.sb3_verdict(10, 1, 9, 1, 3) == "yes"
    assert tables.sb3_verdict(8, 1, 10, 0.5, 1) == "no, on the one seed run"
    assert tables.sb3_verdict(8, 1, 10, 0.5, 3) == "no"
    assert tables.sb3_verdict(9, 1, 10, 0.5, 3) == "not resolved at this many seeds"


def test_the_worst_collision_rates_line():
    assert tables.worst_rates_line({5: 0.1234, 40: 0.5}, None) == (
        "The highest collision rate of any seed at the trained count is 0.123 at 5 UAVs, "
        "0.500 at 40 UAVs.")
    assert tables.worst_rates_line({}, 0.25) == (
        "The highest collision rate of any seed at the trained count is -; at the other "
        "counts it is 0.250.")
