"""The lane-change room tool on constructed steps rows."""

from skylane_research.tools import lane_change_room


def row(step, uav, x, lane, action="IDLE", collided=False, invalid=False):
    """A steps row of episode 0 with only the columns the tool reads."""
    return {"episode": "0", "step": str(step), "uav": uav, "x": str(x), "lane": str(lane),
            "action": action, "collided": "true" if collided else "false",
            "invalid": "true" if invalid else "false"}


ROWS = [
    # Step 0 (the state seen): uav0 in lane 1, uav1 2 m ahead in lane 2, uav2 40 m
    # behind uav0 in lane 0.
    row(0, "uav0", 100.0, 1), row(0, "uav1", 102.0, 2), row(0, "uav2", 60.0, 0),
    # Step 1: uav0 changes up into uav1 and both collide; uav1 (lane 2) offers lane 3
    # (empty) and lane 1 (uav0, 2 m); uav2 tries to change below lane 0: invalid, skipped.
    row(1, "uav0", 116.0, 2, "LANE_LEFT", collided=True),
    row(1, "uav1", 118.0, 2, collided=True),
    row(1, "uav2", 76.0, 0, "LANE_RIGHT", invalid=True),
]


def test_sides_are_binned_by_the_nearest_uav_in_the_state_seen():
    found = lane_change_room.room(ROWS, lanes=5)
    # uav0: up 2 m (<3), down 40 m (>25); uav1: up empty (>25), down 2 m (<3).
    assert found.offered == {"<3 m": 2, ">25 m": 2}
    assert found.taken == {"<3 m": 1}
    assert found.collided == {"<3 m": 1}
    lines = lane_change_room.report("t", found)
    assert "      <3 m |      2 |     1 (0.500) | 1" in lines


def test_bin_labels_cover_the_edges():
    assert lane_change_room.labels() == ["<3 m", "3-6 m", "6-12 m", "12-25 m", ">25 m"]
    assert lane_change_room.bin_label(3.0) == "3-6 m"
    assert lane_change_room.bin_label(float("inf")) == ">25 m"
