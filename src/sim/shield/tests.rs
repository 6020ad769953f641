//! The predictor on constructed situations, each asserting exactly which actions are
//! masked. The UAV vType of the bundled scenario: accel 2.5, decel 4.5 m/s², length 2 m;
//! target speeds 5, 10, 15, 20 m/s; τ = 2 s, g = 2 m, a 1 s interval in 0.1 s steps.

use super::*;

const PARAMS: Params = Params {
    ttc_s: 2.0,
    min_gap_m: 2.0,
    horizon_s: 1.0,
    step_s: 0.1,
};

const UAV: Motion = Motion {
    accel: 2.5,
    decel: 4.5,
    length_m: 2.0,
    floor_mps: 5.0,
    top_mps: 20.0,
};

/// A UAV at `offset_m` (front bumper, ahead of the ego's) flying at `speed`.
fn at(offset_m: f64, speed: f64) -> Option<Neighbour> {
    Some(Neighbour {
        offset_m,
        speed,
        motion: UAV,
    })
}

/// The ego at `speed` with target level `level` (index into 5, 10, 15, 20).
fn ego(
    speed: f64,
    level: usize,
    right: Option<Lane>,
    current: Lane,
    left: Option<Lane>,
) -> Situation {
    let levels = [5.0, 10.0, 15.0, 20.0];
    Situation {
        speed,
        motion: UAV,
        targets: Targets {
            keep: levels[level],
            faster: levels[(level + 1).min(3)],
            slower: levels[level.saturating_sub(1)],
            brake: levels[0],
        },
        right,
        current,
        left,
    }
}

fn empty() -> Option<Lane> {
    Some(Lane::default())
}

fn mask(situation: &Situation) -> String {
    assess(situation, &PARAMS).mask().to_string()
}

#[test]
fn an_empty_road_allows_everything() {
    let situation = ego(15.0, 2, empty(), Lane::default(), empty());
    let verdict = assess(&situation, &PARAMS);
    assert_eq!(verdict.safe, ActionMask::ALL);
    assert!(!verdict.brake_collides);
}

#[test]
fn closing_on_a_slow_leader_masks_keeping_speed() {
    // 20 m/s behind a UAV at 5 m/s with a 48 m gap. Holding 20 m/s leaves 33 m after the
    // interval, less than the 41.7 m needed to brake to 5 m/s: IDLE and FASTER (the same
    // at the top level) are unsafe. SLOWER brakes 4.5 m/s² for the whole interval and
    // keeps 35.5 m against 23.9 m of braking. Both side lanes are empty.
    let current = Lane {
        leader: at(50.0, 5.0),
        follower: None,
    };
    let situation = ego(20.0, 3, empty(), current, empty());
    assert_eq!(mask(&situation), "L-R-S");
    assert_eq!(assess(&situation, &PARAMS).safe.to_string(), "L-R-S");
}

#[test]
fn a_slow_leader_far_enough_ahead_masks_nothing() {
    let current = Lane {
        leader: at(120.0, 5.0),
        follower: None,
    };
    assert_eq!(mask(&ego(20.0, 3, empty(), current, empty())), "LIRFS");
}

#[test]
fn cutting_in_ahead_of_a_fast_follower_is_masked() {
    // At 10 m/s in the middle lane; in the left lane a UAV at 20 m/s, 13 m behind
    // (bumper to bumper): cutting in gives a time-to-collision of 1.3 s < τ at once.
    // The right lane is empty, so only LANE_LEFT goes.
    let left = Lane {
        leader: None,
        follower: at(-15.0, 20.0),
    };
    let situation = ego(10.0, 1, empty(), Lane::default(), Some(left));
    assert_eq!(mask(&situation), "-IRFS");
}

#[test]
fn a_follower_only_matters_in_the_target_lane() {
    // The same fast UAV behind, but in the ego's own lane: that follower's own shield
    // brakes for the ego, so nothing of the ego's is masked.
    let current = Lane {
        leader: None,
        follower: at(-15.0, 20.0),
    };
    assert_eq!(mask(&ego(10.0, 1, empty(), current, empty())), "LIRFS");
}

#[test]
fn both_neighbours_of_a_lane_change_are_checked() {
    // In the right lane of two at 15 m/s; the left lane holds a leader and a follower,
    // both at 15 m/s. LANE_RIGHT has no lane to go to and is judged as IDLE.
    let go_left = |leader: f64, follower: f64| {
        let left = Lane {
            leader: at(leader, 15.0),
            follower: at(follower, 15.0),
        };
        mask(&ego(15.0, 2, None, Lane::default(), Some(left)))
    };
    // Both far: allowed.
    assert_eq!(go_left(60.0, -60.0), "LIRFS");
    // Leader 10 m ahead (bumper to bumper): if it brakes, the gap closes under τ and the
    // pair cannot brake apart in time.
    assert_eq!(go_left(12.0, -60.0), "-IRFS");
    // Follower 8 m behind: if it accelerates while it has not seen the cut-in, it cannot
    // brake in time behind the ego.
    assert_eq!(go_left(60.0, -10.0), "-IRFS");
    // A UAV level with the ego: the change would overlap it.
    assert_eq!(go_left(1.0, -60.0), "-IRFS");
}

#[test]
fn an_unavoidable_collision_is_reported_not_hidden() {
    // 20 m/s, 4 m behind a UAV at 5 m/s on a one-lane road: nothing is safe, and even
    // the brake is predicted to collide.
    let current = Lane {
        leader: at(6.0, 5.0),
        follower: None,
    };
    let verdict = assess(&ego(20.0, 3, None, current, None), &PARAMS);
    assert_eq!(verdict.safe, ActionMask::NONE);
    assert_eq!(verdict.mask().to_string(), "----S");
    assert!(verdict.brake_collides);
}

#[test]
fn a_masked_choice_goes_to_idle_then_to_the_brake() {
    let idle_ok = Assessment {
        safe: ActionMask::NONE
            .with(TransportAction::Idle)
            .with(TransportAction::Slower),
        brake_collides: false,
    };
    assert_eq!(
        substitute(TransportAction::Faster, &idle_ok),
        (TransportAction::Idle, Override::Substituted)
    );
    assert_eq!(
        substitute(TransportAction::Slower, &idle_ok),
        (TransportAction::Slower, Override::None)
    );
    let only_left = Assessment {
        safe: ActionMask::NONE.with(TransportAction::LaneLeft),
        brake_collides: false,
    };
    assert_eq!(
        substitute(TransportAction::LaneLeft, &only_left),
        (TransportAction::LaneLeft, Override::None)
    );
    // SLOWER is allowed but one level down is not safe: the brake takes over.
    assert_eq!(
        substitute(TransportAction::Idle, &only_left),
        (TransportAction::Slower, Override::Brake)
    );
    assert_eq!(
        substitute(TransportAction::Slower, &only_left),
        (TransportAction::Slower, Override::Brake)
    );
}

#[test]
fn lanes_come_from_sumo_lane_ids() {
    assert_eq!(edge_of("corridor_2"), "corridor");
    assert_eq!(edge_of(":junction_0_1"), ":junction_0");
}
