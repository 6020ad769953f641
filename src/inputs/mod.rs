//! SUMO's input files as skylane reads them without starting SUMO: the config
//! (`.sumocfg`), the network (`.net.xml`), the demand (`.rou.xml`) and station POIs
//! (additional files). Nothing here knows the scenario schema; the scenario and the
//! session call in with the paths and ids they hold.

mod config;
mod demand;
mod network;
mod pois;

pub use config::SumoFiles;
pub use demand::{count_uav_demand, uav_ids_in_demand, vehicle_class, vtype_class};
pub use network::{Edge, Lane, Network};
pub use pois::{StationPoi, read_station_pois};
