//! Checks of a scenario's values, so a bad file fails before SUMO starts, with one line
//! naming the file and the key.

use anyhow::bail;

use super::{BACKGROUND_TYPE, Scenario, VTypeSection};

impl Scenario {
    /// Checks values that would otherwise fail mid-run.
    pub fn validate(&self) -> anyhow::Result<()> {
        self.validate_all_but_channel()?;
        self.channel
            .validate()
            .map_err(|err| anyhow::anyhow!("{}: {err}", self.path.display()))
    }

    /// [`Scenario::validate`] without the `[channel]` section, for callers that override
    /// the channel first and validate it themselves.
    pub fn validate_all_but_channel(&self) -> anyhow::Result<()> {
        let where_ = self.path.display();
        let sumo = &self.sumo;
        if !sumo.config.is_file() {
            bail!(
                "{where_}: sumo.config '{}' does not exist",
                sumo.config.display()
            );
        }
        if let Some(demand) = &sumo.demand
            && !demand.is_file()
        {
            bail!(
                "{where_}: demand file '{}' does not exist",
                demand.display()
            );
        }
        if !(sumo.step_length_s > 0.0 && sumo.step_length_s.is_finite()) {
            bail!(
                "{where_}: sumo.step_length_s must be positive, got {}",
                sumo.step_length_s
            );
        }
        let ratio = sumo.decision_interval_s / sumo.step_length_s;
        if !(ratio >= 1.0 && (ratio - ratio.round()).abs() < 1e-6) {
            bail!(
                "{where_}: sumo.decision_interval_s ({}) must be a positive whole multiple of sumo.step_length_s ({})",
                sumo.decision_interval_s,
                sumo.step_length_s
            );
        }
        if sumo.leader_lookahead_m.is_nan() || sumo.leader_lookahead_m <= 0.0 {
            bail!("{where_}: sumo.leader_lookahead_m must be positive");
        }
        // Duration::from_secs_f64 panics on values that are not finite and positive.
        if !(sumo.traci_timeout_s > 0.0 && sumo.traci_timeout_s.is_finite()) {
            bail!(
                "{where_}: sumo.traci_timeout_s must be a positive number of seconds, got {}",
                sumo.traci_timeout_s
            );
        }
        if self.agents.meta_every_steps == 0 {
            bail!("{where_}: agents.meta_every_steps must be at least 1");
        }
        if self.episode.steps == 0 {
            bail!("{where_}: episode.steps must be at least 1");
        }
        self.validate_shield()?;
        self.validate_demand()?;
        self.validate_motion()
    }

    /// Checks `[demand]`.
    fn validate_demand(&self) -> anyhow::Result<()> {
        let where_ = self.path.display();
        let demand = &self.demand;
        if demand.uavs == Some(0) {
            bail!(
                "{where_}: demand.uavs must be at least 1 (leave it out to fly the SUMO config's demand)"
            );
        }
        if demand.generated() && self.sumo.demand.is_some() {
            bail!(
                "{where_}: sumo.demand names a demand file and demand.uavs asks for generated demand; keep one"
            );
        }
        if self.sumo.uav_type == BACKGROUND_TYPE {
            bail!(
                "{where_}: sumo.uav_type cannot be '{BACKGROUND_TYPE}', the background vehicles' vType"
            );
        }
        let positive = |value: f64| value > 0.0 && value.is_finite();
        if !positive(demand.start_zone_m) {
            bail!(
                "{where_}: demand.start_zone_m must be a positive length, got {}",
                demand.start_zone_m
            );
        }
        if !(demand.min_gap_m >= 0.0 && demand.min_gap_m.is_finite()) {
            bail!(
                "{where_}: demand.min_gap_m must be a length >= 0, got {}",
                demand.min_gap_m
            );
        }
        let [low, high] = demand.desired_speed_mps;
        let top = demand
            .uav_vtype
            .max_speed_mps
            .min(demand.background_vtype.max_speed_mps);
        if !(positive(low) && high >= low && high <= top) {
            bail!(
                "{where_}: demand.desired_speed_mps must be [low, high] with 0 < low <= high <= the vTypes' max_speed_mps ({top}), got [{low}, {high}]"
            );
        }
        for (name, vtype) in [
            ("uav_vtype", &demand.uav_vtype),
            ("background_vtype", &demand.background_vtype),
        ] {
            validate_vtype(&where_, name, vtype)?;
        }
        Ok(())
    }

    /// Checks `[shield]`.
    fn validate_shield(&self) -> anyhow::Result<()> {
        let where_ = self.path.display();
        let shield = &self.shield;
        if !(shield.ttc_s > 0.0 && shield.ttc_s.is_finite()) {
            bail!(
                "{where_}: shield.ttc_s must be a positive number of seconds, got {}",
                shield.ttc_s
            );
        }
        if !(shield.min_gap_m >= 0.0 && shield.min_gap_m.is_finite()) {
            bail!(
                "{where_}: shield.min_gap_m must be a number of metres >= 0, got {}",
                shield.min_gap_m
            );
        }
        Ok(())
    }

    /// Checks `[motion]`.
    fn validate_motion(&self) -> anyhow::Result<()> {
        let where_ = self.path.display();
        let motion = &self.motion;
        let [v_min, v_max] = motion.speed_range_mps;
        if !(v_min >= 0.0 && v_max > v_min) {
            bail!(
                "{where_}: motion.speed_range_mps must be [v_min, v_max] with 0 <= v_min < v_max, got [{v_min}, {v_max}]"
            );
        }
        let levels = &motion.target_speeds_mps;
        if levels.is_empty()
            || levels.windows(2).any(|pair| pair[0] >= pair[1])
            || levels.iter().any(|&level| level < v_min || level > v_max)
        {
            bail!(
                "{where_}: motion.target_speeds_mps must be ascending, non-empty and inside speed_range_mps, got {levels:?}"
            );
        }
        if motion.lane_altitudes_m.is_empty()
            || motion
                .lane_altitudes_m
                .iter()
                .any(|z| !z.is_finite() || *z < 0.0)
        {
            bail!("{where_}: motion.lane_altitudes_m must list a non-negative altitude per lane");
        }
        Ok(())
    }

    /// Checks that `[motion] lane_altitudes_m` gives an altitude to every lane of the
    /// widest road UAVs of class `vclass` may use, so no UAV flies at an altitude the
    /// table does not know.
    pub fn check_lane_altitudes(
        &self,
        network: &crate::inputs::Network,
        vclass: &str,
    ) -> anyhow::Result<()> {
        let table = self.motion.lane_altitudes_m.len();
        match network.widest_edge_for(vclass) {
            None => bail!(
                "network '{}' has no road that vehicles of class '{vclass}' (vType '{}') may use",
                network.path.display(),
                self.sumo.uav_type
            ),
            Some(edge) if edge.lanes.len() > table => bail!(
                "{}: motion.lane_altitudes_m gives {table} altitudes, but edge '{}' of '{}' has {} lanes that UAVs (vClass '{vclass}') may use; give one altitude per lane index 0..{}",
                self.path.display(),
                edge.id,
                network.path.display(),
                edge.lanes.len(),
                edge.lanes.len() - 1
            ),
            Some(_) => Ok(()),
        }
    }
}

/// Checks one `[demand.*_vtype]` table: SUMO rejects non-positive sizes and limits.
fn validate_vtype(
    where_: &std::path::Display<'_>,
    name: &str,
    vtype: &VTypeSection,
) -> anyhow::Result<()> {
    let fields = [
        ("length_m", vtype.length_m),
        ("width_m", vtype.width_m),
        ("accel", vtype.accel),
        ("decel", vtype.decel),
        ("emergency_decel", vtype.emergency_decel),
        ("max_speed_mps", vtype.max_speed_mps),
        ("tau_s", vtype.tau_s),
    ];
    for (key, value) in fields {
        if !(value > 0.0 && value.is_finite()) {
            bail!("{where_}: demand.{name}.{key} must be positive, got {value}");
        }
    }
    if !(vtype.min_gap_m >= 0.0 && vtype.min_gap_m.is_finite()) {
        bail!(
            "{where_}: demand.{name}.min_gap_m must be >= 0, got {}",
            vtype.min_gap_m
        );
    }
    Ok(())
}
