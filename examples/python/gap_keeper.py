"""A Python policy for the skylane CLI: FASTER on the best-rate station (t1) unless the
leader is close, then SLOWER; never changes lane. Run it through the evaluation grid like
a built-in policy:

    target/release/skylane eval --policies python:examples.python.gap_keeper:GapKeeper,rule \
        --uavs 5,10 --stations 10 --episodes 5 --seeds 1 --out runs/gap-keeper

The class gets ``{uav_id: observation}`` with the ``rl`` encoder's vectors (the DDQN
baseline's features), and returns ``{uav_id: action index}`` (``skylane.ACTIONS`` order:
transport * 3 + telecom).
"""

FASTER_T1 = 9
SLOWER_T1 = 12
# The rl encoder's leader gap over 200 m (1.0 when none is in view) follows the ego row
# and the 4 neighbour rows of 7 features each, then WR / C and the target speed
# (agents/src/features.rs).
LEADER_GAP_INDEX = (1 + 4) * 7 + 2
LEADER_GAP_SCALE_M = 200.0


class GapKeeper:
    """Keeps at least ``min_gap_m`` to the leader, else flies as fast as allowed."""

    encoder = "rl"
    min_gap_m = 25.0

    def act(self, observation):
        return {uav: self.choose(vector) for uav, vector in observation.items()}

    def choose(self, vector):
        leader_gap_m = float(vector[LEADER_GAP_INDEX]) * LEADER_GAP_SCALE_M
        return SLOWER_T1 if leader_gap_m < self.min_gap_m else FASTER_T1

    def feedback(self, rewards, collided, done):
        """The CLI calls this after every step; a learning policy would update here."""
