"""The collision anatomy tool on constructed steps rows."""

from skylane_research.tools import collision_anatomy


def row(episode, step, uav, x, lane, action="IDLE", collided=False):
    """A steps row with only the columns the tool reads; lanes are 25 m apart in altitude."""
    return {"episode": str(episode), "step": str(step), "uav": uav, "x": str(x),
            "z": str(50.0 + 25.0 * lane), "lane": str(lane), "action": action,
            "collided": "true" if collided else "false"}


ROWS = [
    # Episode 0: uav0 changes into uav1's lane alongside it (2 m ahead); uav2 is 10 m
    # behind uav0 in uav0's own lane, nearer to it than uav1 (25 m up).
    row(0, 0, "uav0", 100.0, 1), row(0, 0, "uav1", 102.0, 2), row(0, 0, "uav2", 90.0, 1),
    row(0, 1, "uav0", 116.0, 2, "LANE_LEFT", True), row(0, 1, "uav1", 118.0, 2, collided=True),
    row(0, 1, "uav2", 106.0, 1),
    # Episode 1: a collision on the very first step.
    row(1, 0, "uav0", 10.0, 0, "FASTER", True), row(1, 0, "uav1", 12.0, 0, collided=True),
]


def test_a_lane_change_collision_is_told_apart_with_its_gap_and_visibility():
    found = collision_anatomy.anatomy(ROWS, neighbours=4)
    assert found.collided_per_step == {2: 2}
    assert found.at_step_zero == 1
    assert found.pairs == {"lanes 1 apart, a lane change": 1}
    assert found.gaps_m == [2.0]
    assert (found.partner_visible, found.partner_hidden) == (2, 0)


def test_a_partner_beyond_the_nearest_m_counts_as_hidden():
    # With one neighbour, uav0 sees uav2 (10 m) and not uav1 (sqrt(2^2 + 25^2) m); uav1's
    # nearest is uav0.
    found = collision_anatomy.anatomy(ROWS, neighbours=1)
    assert (found.partner_visible, found.partner_hidden) == (1, 1)
    lines = collision_anatomy.report("t", found, 1)
    assert "the partner among the 1 nearest: 1 of 2 (50%)" in "\n".join(lines)
