//! SUMO's command line for an episode: the scenario's SUMO options and the episode's seed.

use super::Scenario;

impl Scenario {
    /// SUMO arguments for an episode with this seed.
    pub fn sumo_args(&self, seed: u64) -> Vec<String> {
        let sumo = &self.sumo;
        let mut args = vec![
            "-c".to_string(),
            sumo.config.display().to_string(),
            "--step-length".into(),
            sumo.step_length_s.to_string(),
            "--seed".into(),
            seed.to_string(),
            "--collision.action".into(),
            sumo.collision_action.as_sumo().into(),
            "--collision.mingap-factor".into(),
            sumo.collision_mingap_factor.to_string(),
            "--no-step-log".into(),
            "true".into(),
        ];
        if !sumo.show_warnings {
            args.push("--no-warnings".into());
            args.push("true".into());
        }
        if let Some(demand) = &sumo.demand {
            args.push("--route-files".into());
            args.push(demand.display().to_string());
        }
        args.extend(sumo.extra_args.iter().cloned());
        args
    }
}
