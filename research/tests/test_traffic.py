"""The traffic study's measures on constructed steps.csv rows, with numbers by hand."""

import math

from skylane_research import traffic


def row(episode, step, uav, lane, x, speed, collided="false"):
    return {"episode": str(episode), "step": str(step), "uav": uav, "lane": str(lane),
            "x": str(x), "speed": str(speed), "collided": collided}


def test_lane_changes_count_a_uav_in_another_lane_than_a_step_before():
    steps = [row(0, 0, "a", 1, 0, 10), row(0, 1, "a", 2, 10, 10), row(0, 2, "a", 2, 20, 10),
             row(0, 0, "b", 0, 5, 10), row(0, 1, "b", 0, 15, 10),
             # A new episode starts afresh: no change against the old one's lane.
             row(1, 0, "a", 4, 0, 10)]
    assert traffic.lane_changes(steps) == 1


def test_headways_are_the_bumper_gap_over_the_followers_speed_per_lane_and_step():
    steps = [row(0, 0, "a", 0, 100, 10), row(0, 0, "b", 0, 52, 12), row(0, 0, "c", 0, 20, 0.2),
             row(0, 0, "d", 1, 50, 10),  # alone in its lane: no headway
             row(0, 0, "e", 0, 140, 5, collided="true")]  # left: not a leader any more
    # b behind a: (100 - 52 - 2) / 12; c is too slow to count; a leads nobody.
    assert traffic.headways(steps) == [(100 - 52 - 2) / 12]


def test_quantiles_interpolate_between_the_sorted_values():
    assert traffic.quantile([4.0, 1.0, 3.0, 2.0], 0.5) == 2.5
    assert traffic.quantile([1.0, 2.0, 3.0], 0.9) == 2.8
    assert math.isnan(traffic.quantile([], 0.5))
