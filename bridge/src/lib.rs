//! The only crate that talks to SUMO.
//!
//! Three backends sit behind [`TrafficSim`]: [`LibsumoCppSim`] drives libsumo's C++
//! library in-process without Python in the loop (the fastest; its C interface is built
//! into the venv by setup); [`LibsumoSim`] drives the same SUMO build's `libsumo` Python
//! module in-process through embedded CPython (where that interface is missing); and
//! [`TraciSim`] drives a `sumo` or `sumo-gui` process over TCP with the `traci` package
//! (so a run can be watched). The rest of skylane never knows which one runs.
//!
//! Per-step reads all go through [`TrafficSim::read_states`], which uses the fastest way
//! measured for each backend: direct getters under libsumo, subscriptions over TCP.

mod cpp;
mod modes;
mod pysumo;
mod python;
mod roster;

pub use cpp::LibsumoCppSim;
pub use modes::{LaneChangeMode, LaneChangeUse, SpeedMode, TraciLaneChangeSafety};
pub use pysumo::{DEFAULT_TRACI_TIMEOUT, LibsumoSim, TraciSim};
pub use python::{VENV_ENV, ensure_interpreter};

/// Everything that can go wrong while driving SUMO.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The Python environment with SUMO is missing or broken.
    #[error("{0}")]
    Environment(String),
    /// SUMO (or the TraCI client) reported an error; its own message is passed through.
    #[error("SUMO: {0}")]
    Sumo(String),
    /// A second libsumo simulation was requested in a process that already holds one.
    #[error(
        "libsumo holds one simulation per process and one is already open; run parallel simulations as separate processes"
    )]
    AlreadyOpen,
    /// `--gui` was asked for on a machine without a display.
    #[error("--gui needs a display, but neither DISPLAY nor WAYLAND_DISPLAY is set")]
    NoDisplay,
    /// A TraCI peer did not answer one command in time (hung, or waiting for input).
    #[error(
        "{program} did not answer within {seconds} s (hung, or waiting for input?); skylane gave up on it. [sumo] traci_timeout_s sets this limit"
    )]
    NoAnswer {
        /// `sumo` or `sumo-gui`.
        program: &'static str,
        /// The limit that was reached (s).
        seconds: f64,
    },
    /// A call needed a running simulation.
    #[error("no SUMO simulation is running")]
    NotStarted,
}

/// Which backend a [`TrafficSim`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// In-process libsumo, through its Python module.
    Libsumo,
    /// In-process libsumo, through its C++ library.
    LibsumoCpp,
    /// TraCI over TCP; `gui` when the process is `sumo-gui`.
    Traci {
        /// Whether the SUMO process is `sumo-gui`.
        gui: bool,
    },
}

/// The vehicle ahead in the same lane, as SUMO's `getLeader` reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct Leader {
    /// Leader's vehicle id.
    pub id: String,
    /// Bumper-to-bumper gap in metres, minGap excluded.
    pub gap_m: f64,
}

/// One vehicle's state as read each decision step.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleState {
    /// SUMO vehicle id.
    pub id: String,
    /// Front-bumper x in network coordinates (m).
    pub x: f64,
    /// Front-bumper y in network coordinates (m).
    pub y: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// Heading in SUMO's convention: degrees clockwise from north.
    pub angle_deg: f64,
    /// Lane index on its edge; 0 is the rightmost lane.
    pub lane_index: i32,
    /// Lane id, e.g. `corridor_2`.
    pub lane_id: String,
    /// Vehicle ahead within the look-ahead distance, if any.
    pub leader: Option<Leader>,
}

/// A vType's longitudinal limits and size, as SUMO holds them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TypeLimits {
    /// Largest acceleration (m/s²).
    pub accel: f64,
    /// Largest deceleration, positive (m/s²).
    pub decel: f64,
    /// Length (m).
    pub length_m: f64,
    /// Gap kept to the leader when stopped (m); SUMO's leader gaps exclude it.
    pub min_gap_m: f64,
}

/// A collision as SUMO reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct Collision {
    /// The vehicle that ran into the other.
    pub collider: String,
    /// The vehicle that was hit.
    pub victim: String,
    /// SUMO's collision type, e.g. `collision` or `frontal`.
    pub kind: String,
    /// Lane where it happened.
    pub lane: String,
    /// Position on that lane (m).
    pub position_m: f64,
}

/// What happened since the events were last cleared: collisions from every
/// [`TrafficSim::step`], vehicle arrivals and departures from
/// [`TrafficSim::refresh_vehicles`].
#[derive(Clone, Debug, Default)]
pub struct StepEvents {
    /// Vehicles that entered the network.
    pub departed: Vec<String>,
    /// Vehicles that left the network (collision removals included).
    pub arrived: Vec<String>,
    /// Collisions, as SUMO reported them on each step.
    pub collisions: Vec<Collision>,
}

impl StepEvents {
    /// Empties all lists, keeping their allocations for the next step.
    pub fn clear(&mut self) {
        self.departed.clear();
        self.arrived.clear();
        self.collisions.clear();
    }
}

/// A SUMO simulation stepped the TraCI way.
pub trait TrafficSim {
    /// Which backend this is.
    fn backend(&self) -> Backend;
    /// Starts SUMO with these arguments (no binary name), or reloads it when running.
    fn start(&mut self, args: &[String]) -> Result<(), SimError>;
    /// Advances one SUMO step and appends its collisions to `events` (SUMO reports a
    /// collision only on the step it happens, so every step must be read).
    fn step(&mut self, events: &mut StepEvents) -> Result<(), SimError>;
    /// Appends the vehicles that entered or left the network since the last call (one
    /// `getIDList` per decision instead of two list reads per SUMO step).
    fn refresh_vehicles(&mut self, events: &mut StepEvents) -> Result<(), SimError>;
    /// Simulation time (s).
    fn time(&self) -> Result<f64, SimError>;
    /// Declares a vehicle whose state [`TrafficSim::read_states`] will be asked for.
    fn track(&mut self, id: &str, leader_lookahead_m: f64) -> Result<(), SimError>;
    /// Reads the state of each listed (tracked) vehicle into `out`, in order.
    fn read_states(
        &mut self,
        ids: &[String],
        leader_lookahead_m: f64,
        out: &mut Vec<VehicleState>,
    ) -> Result<(), SimError>;
    /// The vType id of a vehicle.
    fn vehicle_type(&self, id: &str) -> Result<String, SimError>;
    /// The acceleration and deceleration limits, length and minGap of a vType.
    fn type_limits(&mut self, type_id: &str) -> Result<TypeLimits, SimError>;
    /// The speed of any vehicle in the network (m/s), tracked or not.
    fn speed(&self, id: &str) -> Result<f64, SimError>;
    /// Number of lanes on the edge a lane belongs to.
    fn lane_count(&mut self, lane_id: &str) -> Result<i32, SimError>;
    /// Commands a target speed (m/s); how it is reached depends on the speed mode.
    fn set_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError>;
    /// Caps one vehicle's speed (m/s), commanded or its own: its `maxSpeed`.
    fn set_max_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError>;
    /// Sets which checks SUMO applies to commanded speeds.
    fn set_speed_mode(&mut self, id: &str, mode: SpeedMode) -> Result<(), SimError>;
    /// Sets which lane changes SUMO makes on its own and how requested ones behave.
    fn set_lane_change_mode(&mut self, id: &str, mode: LaneChangeMode) -> Result<(), SimError>;
    /// Requests a change to `lane_index`, held for `duration_s`.
    fn change_lane(&mut self, id: &str, lane_index: i32, duration_s: f64) -> Result<(), SimError>;
    /// Removes a vehicle from the simulation.
    fn remove(&mut self, id: &str) -> Result<(), SimError>;
    /// SUMO's version string, e.g. `SUMO v1_28_0` (needs a running simulation).
    fn version(&self) -> Result<String, SimError>;
    /// Network boundary `[xmin, ymin, xmax, ymax]` (m).
    fn net_boundary(&self) -> Result<[f64; 4], SimError>;
    /// Ends the simulation; a later [`TrafficSim::start`] starts a fresh one.
    fn close(&mut self);
}
