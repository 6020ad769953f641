//! Where an episode's traffic comes from: the SUMO config's demand files as written, or
//! demand drawn per episode from the episode's seed (`[demand] uavs`, `--uavs`).
//!
//! A generated episode places `uavs` controlled UAVs and `background` uncontrolled
//! vehicles along the scenario's routes (or the network's longest one) within one start
//! zone, lane by lane at least `min_gap_m` apart, each with its own desired speed and a
//! departure speed below it; every vehicle departs at t = 0. The draw uses only the seed
//! (ChaCha8), so one seed gives byte-identical traffic everywhere and two seeds differ
//! from the first step. SUMO reads the result as a route file: it drives the background
//! vehicles toward their desired speeds (`speedFactor`), and the pipeline caps each
//! controlled UAV at its own (`maxSpeed`).

mod draw;
mod routes;
mod xml;

use std::collections::HashMap;
use std::path::PathBuf;

use anyhow::Context;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::inputs::{Network, SumoFiles, vtype_class};
use crate::scenario::{BACKGROUND_TYPE, DemandSection, Scenario};
use draw::{DrawParams, Placement};
pub use routes::Route;

/// Mixed into the episode seed, so the demand's draws are not the same numbers as the
/// other users of the seed (the fading, the random policy) draw.
const DEMAND_STREAM: u64 = 0x5eed_de3a_9d00_0001;

/// The demand of a scenario's episodes.
#[derive(Debug)]
pub enum Traffic {
    /// The SUMO config's route files (or `[sumo] demand`), the same every episode.
    Files,
    /// Drawn per episode.
    Generated(Box<Generator>),
}

/// One generated episode: its route file and each controlled UAV's desired speed.
#[derive(Clone, Debug, Default)]
pub struct EpisodeDemand {
    /// The route file SUMO reads for the episode.
    pub route_file: PathBuf,
    /// Desired speed (m/s) of each controlled UAV, by SUMO id.
    pub desired_mps: HashMap<String, f64>,
}

impl Traffic {
    /// The traffic `scenario` asks for, on `network`; `vclass` is the UAVs' class.
    pub fn new(
        scenario: &Scenario,
        files: &SumoFiles,
        network: &Network,
        vclass: &str,
    ) -> anyhow::Result<Traffic> {
        if !scenario.demand.generated() {
            return Ok(Traffic::Files);
        }
        let generator = Generator::new(scenario, files, network, vclass)?;
        Ok(Traffic::Generated(Box::new(generator)))
    }

    /// SUMO's command line for the episode with this seed, on its demand (written now
    /// when generated), and each controlled UAV's desired speed (none for demand files).
    pub fn episode_args(
        &self,
        scenario: &Scenario,
        seed: u64,
    ) -> anyhow::Result<(Vec<String>, HashMap<String, f64>)> {
        let mut args = scenario.sumo_args(seed);
        let Some(demand) = self.episode(seed)? else {
            return Ok((args, HashMap::new()));
        };
        args.extend([
            "--route-files".into(),
            demand.route_file.display().to_string(),
        ]);
        Ok((args, demand.desired_mps))
    }

    /// The episode's generated demand, written now; `None` for the config's files.
    pub fn episode(&self, seed: u64) -> anyhow::Result<Option<EpisodeDemand>> {
        match self {
            Traffic::Files => Ok(None),
            Traffic::Generated(generator) => generator.episode(seed).map(Some),
        }
    }

    /// The ids of every UAV an episode can bring, when generated (`uav0`, `uav1`, ...).
    pub fn uav_ids(&self) -> Option<Vec<String>> {
        match self {
            Traffic::Files => None,
            Traffic::Generated(generator) => Some(generator.uav_ids()),
        }
    }
}

/// Draws and writes generated episodes.
#[derive(Debug)]
pub struct Generator {
    demand: DemandSection,
    uav_type: String,
    min_depart_speed_mps: f64,
    routes: Vec<Route>,
    /// Whether the SUMO config leaves the UAV / background vType for us to define.
    define_uav_type: bool,
    define_background_type: bool,
    /// Holds the episode's route file; removed with the generator.
    dir: tempfile::TempDir,
}

impl Generator {
    fn new(
        scenario: &Scenario,
        files: &SumoFiles,
        network: &Network,
        vclass: &str,
    ) -> anyhow::Result<Generator> {
        let demand = scenario.demand.clone();
        let routes = if demand.routes.is_empty() {
            vec![routes::longest_route(network, vclass)?]
        } else {
            routes::named_routes(network, vclass, &demand.routes)?
        };
        let uav_type = scenario.sumo.uav_type.clone();
        let defined = |id: &str| vtype_class(&files.additionals, id).map(|class| class.is_some());
        Ok(Generator {
            define_uav_type: !defined(&uav_type)?,
            define_background_type: !defined(BACKGROUND_TYPE)?,
            min_depart_speed_mps: scenario.motion.speed_range_mps[0],
            demand,
            uav_type,
            routes,
            dir: tempfile::tempdir().context("cannot create a directory for the demand")?,
        })
    }

    fn uav_ids(&self) -> Vec<String> {
        let count = self.demand.uavs.unwrap_or(0);
        (0..count)
            .map(|n| format!("{}{n}", self.uav_type))
            .collect()
    }

    fn episode(&self, seed: u64) -> anyhow::Result<EpisodeDemand> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ DEMAND_STREAM);
        let placements = draw::draw(&self.routes, &self.params(), &mut rng)?;
        let vehicles = self.name(&placements);
        let file = xml::DemandFile {
            seed,
            vtypes: self.vtypes(),
            routes: &self.routes,
            vehicles: vehicles
                .iter()
                .map(|(id, vtype, p)| (id.clone(), *vtype, *p))
                .collect(),
        };
        let route_file = self.dir.path().join("demand.rou.xml");
        std::fs::write(&route_file, file.render())
            .with_context(|| format!("cannot write '{}'", route_file.display()))?;
        let desired_mps = vehicles
            .iter()
            .filter(|(_, vtype, _)| *vtype != BACKGROUND_TYPE)
            .map(|(id, _, placement)| (id.clone(), placement.desired_mps))
            .collect();
        Ok(EpisodeDemand {
            route_file,
            desired_mps,
        })
    }

    fn params(&self) -> DrawParams {
        let demand = &self.demand;
        DrawParams {
            uavs: demand.uavs.unwrap_or(0),
            background: demand.background,
            start_zone_m: demand.start_zone_m,
            min_gap_m: demand.min_gap_m,
            desired_speed_mps: demand.desired_speed_mps,
            min_depart_speed_mps: self.min_depart_speed_mps,
            length_m: demand
                .uav_vtype
                .length_m
                .max(demand.background_vtype.length_m),
            decel_mps2: demand.uav_vtype.decel.min(demand.background_vtype.decel),
        }
    }

    /// Ids in order along the route: `<uav_type>0, 1, ...` and `background0, 1, ...`.
    fn name<'p>(&self, placements: &'p [Placement]) -> Vec<(String, &str, &'p Placement)> {
        let (mut uavs, mut others) = (0, 0);
        placements
            .iter()
            .map(|placement| {
                let (kind, count) = if placement.background {
                    (BACKGROUND_TYPE, &mut others)
                } else {
                    (self.uav_type.as_str(), &mut uavs)
                };
                let id = format!("{kind}{count}");
                *count += 1;
                (id, kind, placement)
            })
            .collect()
    }

    fn vtypes(&self) -> Vec<(&str, &crate::scenario::VTypeSection)> {
        let mut out = Vec::new();
        if self.define_uav_type {
            out.push((self.uav_type.as_str(), &self.demand.uav_vtype));
        }
        if self.define_background_type && self.demand.background > 0 {
            out.push((BACKGROUND_TYPE, &self.demand.background_vtype));
        }
        out
    }
}
