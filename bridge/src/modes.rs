//! Typed SUMO speed-mode and lane-change-mode bitsets (TraCI `setSpeedMode`,
//! `setLaneChangeMode`), so no caller writes a bare integer.

bitflags::bitflags! {
    /// Which checks SUMO applies to a speed set through TraCI (`vehicle.setSpeedMode`).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub struct SpeedMode: u32 {
        /// Bit 0: keep a safe speed with respect to the leader (car-following model).
        const SAFE_SPEED = 1 << 0;
        /// Bit 1: do not exceed the vType's maximum acceleration.
        const MAX_ACCEL = 1 << 1;
        /// Bit 2: do not exceed the vType's maximum deceleration.
        const MAX_DECEL = 1 << 2;
        /// Bit 3: respect right of way at junctions when approaching.
        const RIGHT_OF_WAY = 1 << 3;
        /// Bit 4: brake hard to avoid passing a red light.
        const BRAKE_AT_RED = 1 << 4;
        /// Bit 5: *disregard* right of way within intersections (inverted meaning).
        const DISREGARD_RIGHT_OF_WAY_IN_JUNCTION = 1 << 5;
        /// Bit 6: do not exceed the speed limit (with bit 0 unset, SUMO ignores limits).
        const SPEED_LIMIT = 1 << 6;
    }
}

impl SpeedMode {
    /// SUMO's default (31): every safety check on.
    pub const SUMO_DEFAULT: SpeedMode = SpeedMode::from_bits_truncate(31);
    /// Physics only: commanded speeds follow the vType's accel/decel limits but nothing
    /// stops a UAV from running into its leader, so collisions are possible.
    pub const PHYSICS_ONLY: SpeedMode = SpeedMode::MAX_ACCEL.union(SpeedMode::MAX_DECEL);
}

/// How one lane-change motivation of LC2013 may act (two bits each in the mode).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LaneChangeUse {
    /// The model never changes lanes for this reason.
    Off = 0,
    /// Changes only when it does not conflict with a TraCI request.
    UnlessTraciConflict = 1,
    /// Changes even if that overrides a TraCI request.
    OverrideTraci = 2,
}

/// How a lane change requested through TraCI treats other vehicles (bits 8-9).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TraciLaneChangeSafety {
    /// Change immediately, ignoring other vehicles: collisions are possible.
    IgnoreOthers = 0,
    /// Avoid immediate collisions, adapt speed to fulfil the request.
    AvoidCollisions = 1,
    /// Respect others' speed and braking gaps, adapt speed to fulfil the request.
    RespectGaps = 2,
    /// Respect others' gaps, never adapt speed for the request.
    RespectGapsNoSpeedAdaptation = 3,
}

/// A TraCI lane-change mode (`vehicle.setLaneChangeMode`) built from named parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LaneChangeMode {
    /// Changes needed to follow the route (bits 0-1).
    pub strategic: LaneChangeUse,
    /// Changes that help others merge (bits 2-3).
    pub cooperative: LaneChangeUse,
    /// Changes to gain speed (bits 4-5).
    pub speed_gain: LaneChangeUse,
    /// Changes back to the right lane (bits 6-7).
    pub keep_right: LaneChangeUse,
    /// Safety of TraCI-requested changes (bits 8-9).
    pub traci_request: TraciLaneChangeSafety,
}

impl LaneChangeMode {
    /// SUMO's default (1621, less the sublane bits): every motivation on unless it
    /// conflicts with TraCI; TraCI requests respect gaps.
    pub const SUMO_DEFAULT: LaneChangeMode = LaneChangeMode {
        strategic: LaneChangeUse::UnlessTraciConflict,
        cooperative: LaneChangeUse::UnlessTraciConflict,
        speed_gain: LaneChangeUse::UnlessTraciConflict,
        keep_right: LaneChangeUse::UnlessTraciConflict,
        traci_request: TraciLaneChangeSafety::RespectGaps,
    };

    /// Only the controller changes lanes, immediately and without safety checks.
    pub const CONTROLLER_ONLY: LaneChangeMode = LaneChangeMode {
        strategic: LaneChangeUse::Off,
        cooperative: LaneChangeUse::Off,
        speed_gain: LaneChangeUse::Off,
        keep_right: LaneChangeUse::Off,
        traci_request: TraciLaneChangeSafety::IgnoreOthers,
    };

    /// The integer SUMO expects.
    pub fn bits(self) -> i32 {
        (self.strategic as i32)
            | (self.cooperative as i32) << 2
            | (self.speed_gain as i32) << 4
            | (self.keep_right as i32) << 6
            | (self.traci_request as i32) << 8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_match_sumo_documentation() {
        assert_eq!(SpeedMode::SUMO_DEFAULT.bits(), 31);
        // 1621 = 1024 (sublane bits 10-11, not modelled) + 512 (TraCI safety 2 in bits 8-9)
        //      + 64 + 16 + 4 + 1 (value 1 in each of the four 2-bit motivation fields).
        assert_eq!(LaneChangeMode::SUMO_DEFAULT.bits() & 0x3ff, 1621 & 0x3ff);
        assert_eq!(LaneChangeMode::CONTROLLER_ONLY.bits(), 0);
        assert_eq!(SpeedMode::PHYSICS_ONLY.bits(), 6);
    }
}
