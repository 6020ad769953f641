//! libsumo and TraCI backends. Both expose the same Python API shape (`vehicle.getSpeed`,
//! `simulation.step`, ...) so one [`PyApi`] of cached bound methods serves both; what
//! differs is how SUMO is started and how per-step state is read.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::python::ensure_interpreter;
use crate::roster::Roster;
use crate::{
    Backend, Collision, LaneChangeMode, Leader, SimError, SpeedMode, StepEvents, TrafficSim,
    TypeLimits, VehicleState,
};

/// Set while a [`LibsumoSim`] exists: libsumo holds one simulation per process, and a
/// second `start()` silently replaces the first.
static LIBSUMO_CLAIMED: AtomicBool = AtomicBool::new(false);
/// Gives each TraCI connection its own label.
static TRACI_LABELS: AtomicUsize = AtomicUsize::new(0);
/// How long a [`TraciSim`] waits for SUMO's answer to a command unless told otherwise.
pub const DEFAULT_TRACI_TIMEOUT: Duration = Duration::from_secs(60);
/// What the `traci` package raises when its socket read fails, a timeout included.
const TRACI_CLOSED: &str = "Connection closed by SUMO.";

// TraCI variable ids (traci.constants) used for subscriptions.
const VAR_SPEED: i32 = 0x40;
const VAR_POSITION: i32 = 0x42;
const VAR_ANGLE: i32 = 0x43;
const VAR_LANE_ID: i32 = 0x51;
const VAR_LANE_INDEX: i32 = 0x52;
const VAR_LEADER: i32 = 0x68;

fn sumo_error(py: Python<'_>, err: PyErr) -> SimError {
    let message = err.value(py).to_string();
    let message = if message.is_empty() {
        err.get_type(py).to_string()
    } else {
        message
    };
    SimError::Sumo(message.trim().to_string())
}

fn import<'py>(py: Python<'py>, module: &str) -> Result<Bound<'py, PyModule>, SimError> {
    py.import(module).map_err(|err| {
        SimError::Environment(format!(
            "cannot import the Python module '{module}' ({}); run scripts/setup.sh",
            err.value(py)
        ))
    })
}

/// Bound methods of a libsumo module or a TraCI connection, looked up once.
struct PyApi {
    simulation_step: Py<PyAny>,
    simulation_time: Py<PyAny>,
    vehicle_ids: Py<PyAny>,
    collisions: Py<PyAny>,
    net_boundary: Py<PyAny>,
    position: Py<PyAny>,
    speed: Py<PyAny>,
    angle: Py<PyAny>,
    lane_index: Py<PyAny>,
    lane_id: Py<PyAny>,
    leader: Py<PyAny>,
    type_id: Py<PyAny>,
    set_speed: Py<PyAny>,
    set_max_speed: Py<PyAny>,
    set_speed_mode: Py<PyAny>,
    set_lane_change_mode: Py<PyAny>,
    change_lane: Py<PyAny>,
    remove: Py<PyAny>,
    subscribe: Py<PyAny>,
    subscription_results: Py<PyAny>,
    lane_edge: Py<PyAny>,
    version: Py<PyAny>,
    edge_lane_count: Py<PyAny>,
    type_accel: Py<PyAny>,
    type_decel: Py<PyAny>,
    type_length: Py<PyAny>,
    type_min_gap: Py<PyAny>,
}

impl PyApi {
    fn new(root: &Bound<'_, PyAny>) -> PyResult<Self> {
        let simulation = root.getattr("simulation")?;
        let vehicle = root.getattr("vehicle")?;
        let lane = root.getattr("lane")?;
        let edge = root.getattr("edge")?;
        let vehicletype = root.getattr("vehicletype")?;
        let get = |obj: &Bound<'_, PyAny>, name: &str| obj.getattr(name).map(Bound::unbind);
        Ok(Self {
            simulation_step: get(root, "simulationStep")?,
            simulation_time: get(&simulation, "getTime")?,
            vehicle_ids: get(&vehicle, "getIDList")?,
            collisions: get(&simulation, "getCollisions")?,
            net_boundary: get(&simulation, "getNetBoundary")?,
            position: get(&vehicle, "getPosition")?,
            speed: get(&vehicle, "getSpeed")?,
            angle: get(&vehicle, "getAngle")?,
            lane_index: get(&vehicle, "getLaneIndex")?,
            lane_id: get(&vehicle, "getLaneID")?,
            leader: get(&vehicle, "getLeader")?,
            type_id: get(&vehicle, "getTypeID")?,
            set_speed: get(&vehicle, "setSpeed")?,
            set_max_speed: get(&vehicle, "setMaxSpeed")?,
            set_speed_mode: get(&vehicle, "setSpeedMode")?,
            set_lane_change_mode: get(&vehicle, "setLaneChangeMode")?,
            change_lane: get(&vehicle, "changeLane")?,
            remove: get(&vehicle, "remove")?,
            subscribe: get(&vehicle, "subscribe")?,
            subscription_results: get(&vehicle, "getAllSubscriptionResults")?,
            lane_edge: get(&lane, "getEdgeID")?,
            version: get(root, "getVersion")?,
            edge_lane_count: get(&edge, "getLaneNumber")?,
            type_accel: get(&vehicletype, "getAccel")?,
            type_decel: get(&vehicletype, "getDecel")?,
            type_length: get(&vehicletype, "getLength")?,
            type_min_gap: get(&vehicletype, "getMinGap")?,
        })
    }
}

/// The batched read: one Python function that reads every listed vehicle in a loop and
/// returns a list of `(position, leader, speed, angle, lane index, lane id)` tuples, so
/// a step costs one call from Rust instead of six per vehicle. It calls libsumo's own
/// SWIG functions (`_libsumo.vehicle_getSpeed`, ...), which the public
/// `libsumo.vehicle.getSpeed` only wraps in a Python frame each: the same C++ getters,
/// in the same order as the per-getter read.
const BATCH_READER: &std::ffi::CStr = cr#"
def make_reader(position, leader, speed, angle, lane_index, lane_id):
    def read(ids, lookahead):
        return [
            (position(i, False), leader(i, lookahead), speed(i), angle(i), lane_index(i), lane_id(i))
            for i in ids
        ]
    return read
"#;

/// libsumo's batched reader over its SWIG functions (see [`BATCH_READER`]).
fn batch_reader(py: Python<'_>) -> PyResult<Py<PyAny>> {
    let raw = py.import("libsumo._libsumo")?;
    let code = PyModule::from_code(
        py,
        BATCH_READER,
        c"skylane_bridge_reader.py",
        c"skylane_bridge_reader",
    )?;
    let getters = [
        "vehicle_getPosition",
        "vehicle_getLeader",
        "vehicle_getSpeed",
        "vehicle_getAngle",
        "vehicle_getLaneIndex",
        "vehicle_getLaneID",
    ]
    .map(|name| raw.getattr(name));
    let [position, leader, speed, angle, lane_index, lane_id] = getters;
    let args = (position?, leader?, speed?, angle?, lane_index?, lane_id?);
    Ok(code.getattr("make_reader")?.call1(args)?.unbind())
}

fn parse_leader(value: &Bound<'_, PyAny>) -> PyResult<Option<Leader>> {
    // libsumo answers ("", -1) when there is no leader, TraCI answers None.
    if value.is_none() {
        return Ok(None);
    }
    let (id, gap_m): (String, f64) = value.extract()?;
    Ok((!id.is_empty()).then_some(Leader { id, gap_m }))
}

fn extend_strings(list: &Bound<'_, PyAny>, out: &mut Vec<String>) -> PyResult<()> {
    for item in list.try_iter()? {
        out.push(item?.extract()?);
    }
    Ok(())
}

/// How per-step state is read; chosen by backend from measurements.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ReadStrategy {
    /// One Python call from Rust per vehicle and variable (libsumo, kept to measure the
    /// batched read against: [`LibsumoSim::set_per_getter_reads`]).
    Getters,
    /// One Python call per step that runs the getters in a Python loop: fastest
    /// in-process (libsumo's default). libsumo computes subscriptions on every SUMO step
    /// and builds a dict per vehicle per read, which costs more than the getters.
    Batched,
    /// Subscriptions fetched in one round trip: 5-10x faster over TCP.
    Subscriptions,
}

/// How long a TraCI peer may take to answer, and what to call it in the error.
#[derive(Clone, Copy, Debug)]
struct AnswerLimit {
    limit: Duration,
    program: &'static str,
}

impl AnswerLimit {
    /// `err`, raised by a TraCI call that began at `started`, as a [`SimError`]. The
    /// `traci` package reports a socket timeout exactly like SUMO closing the connection;
    /// only the time the call took tells the two apart.
    fn error(&self, py: Python<'_>, err: PyErr, started: Instant) -> SimError {
        let err = sumo_error(py, err);
        match err {
            SimError::Sumo(message)
                if message == TRACI_CLOSED && started.elapsed() >= self.limit =>
            {
                SimError::NoAnswer {
                    program: self.program,
                    seconds: self.limit.as_secs_f64(),
                }
            }
            other => other,
        }
    }
}

/// State common to both backends.
struct Session {
    api: Option<PyApi>,
    /// The batched reader, for [`ReadStrategy::Batched`].
    reader: Option<Py<PyAny>>,
    strategy: ReadStrategy,
    /// Set for TraCI only; libsumo runs in-process and cannot hang on a socket.
    answer_limit: Option<AnswerLimit>,
    /// Set once a call timed out: the peer is presumed hung and is killed on close.
    timed_out: AtomicBool,
    lane_counts: HashMap<String, i32>,
    roster: Roster,
}

impl Session {
    fn new(strategy: ReadStrategy, answer_limit: Option<AnswerLimit>) -> Self {
        Self {
            api: None,
            reader: None,
            strategy,
            answer_limit,
            timed_out: AtomicBool::new(false),
            lane_counts: HashMap::new(),
            roster: Roster::default(),
        }
    }

    /// Forgets per-run caches; called whenever SUMO (re)starts.
    fn restarted(&mut self) {
        self.lane_counts.clear();
        self.roster.clear();
    }

    fn refresh_vehicles(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
        let mut ids = Vec::new();
        self.call(|py, api| extend_strings(api.vehicle_ids.call0(py)?.bind(py), &mut ids))?;
        self.roster.refresh(ids, events);
        Ok(())
    }

    fn api(&self) -> Result<&PyApi, SimError> {
        self.api.as_ref().ok_or(SimError::NotStarted)
    }

    fn call<T>(
        &self,
        f: impl for<'py> FnOnce(Python<'py>, &PyApi) -> PyResult<T>,
    ) -> Result<T, SimError> {
        let api = self.api()?;
        let Some(limit) = self.answer_limit else {
            return Python::attach(|py| f(py, api).map_err(|err| sumo_error(py, err)));
        };
        let started = Instant::now();
        Python::attach(|py| {
            f(py, api).map_err(|err| {
                let err = limit.error(py, err, started);
                if matches!(err, SimError::NoAnswer { .. }) {
                    self.timed_out.store(true, Ordering::Relaxed);
                }
                err
            })
        })
    }

    fn step(&self, events: &mut StepEvents) -> Result<(), SimError> {
        self.call(|py, api| {
            api.simulation_step.call0(py)?;
            let collisions = api.collisions.call0(py)?;
            for item in collisions.bind(py).try_iter()? {
                let item = item?;
                events.collisions.push(Collision {
                    collider: item.getattr("collider")?.extract()?,
                    victim: item.getattr("victim")?.extract()?,
                    kind: item.getattr("type")?.extract()?,
                    lane: item.getattr("lane")?.extract()?,
                    position_m: item.getattr("pos")?.extract()?,
                });
            }
            Ok(())
        })
    }

    fn track(&self, id: &str, leader_lookahead_m: f64) -> Result<(), SimError> {
        if self.strategy != ReadStrategy::Subscriptions {
            return Ok(());
        }
        self.call(|py, api| {
            let vars = PyTuple::new(
                py,
                [
                    VAR_POSITION,
                    VAR_SPEED,
                    VAR_ANGLE,
                    VAR_LANE_INDEX,
                    VAR_LANE_ID,
                    VAR_LEADER,
                ],
            )?;
            let parameters = PyDict::new(py);
            parameters.set_item(VAR_LEADER, ("d", leader_lookahead_m))?;
            let kwargs = PyDict::new(py);
            kwargs.set_item("parameters", parameters)?;
            api.subscribe.call(py, (id, vars), Some(&kwargs))?;
            Ok(())
        })
    }

    fn read_states(
        &self,
        ids: &[String],
        leader_lookahead_m: f64,
        out: &mut Vec<VehicleState>,
    ) -> Result<(), SimError> {
        out.clear();
        match self.strategy {
            ReadStrategy::Getters => {
                self.call(|py, api| read_by_getters(py, api, ids, leader_lookahead_m, out))
            }
            ReadStrategy::Batched => {
                let reader = self.reader.as_ref().ok_or(SimError::NotStarted)?;
                self.call(|py, _| read_batched(py, reader, ids, leader_lookahead_m, out))
            }
            ReadStrategy::Subscriptions => self.call(|py, api| read_subscribed(py, api, ids, out)),
        }
    }

    fn lane_count(&mut self, lane_id: &str) -> Result<i32, SimError> {
        if let Some(&count) = self.lane_counts.get(lane_id) {
            return Ok(count);
        }
        let count = self.call(|py, api| {
            let edge = api.lane_edge.call1(py, (lane_id,))?;
            api.edge_lane_count.call1(py, (edge,))?.extract(py)
        })?;
        self.lane_counts.insert(lane_id.to_string(), count);
        Ok(count)
    }
}

/// Six getter calls from Rust per vehicle.
fn read_by_getters(
    py: Python<'_>,
    api: &PyApi,
    ids: &[String],
    leader_lookahead_m: f64,
    out: &mut Vec<VehicleState>,
) -> PyResult<()> {
    for id in ids {
        let (x, y): (f64, f64) = api.position.call1(py, (id,))?.extract(py)?;
        let leader = api.leader.call1(py, (id, leader_lookahead_m))?;
        out.push(VehicleState {
            id: id.clone(),
            x,
            y,
            speed: api.speed.call1(py, (id,))?.extract(py)?,
            angle_deg: api.angle.call1(py, (id,))?.extract(py)?,
            lane_index: api.lane_index.call1(py, (id,))?.extract(py)?,
            lane_id: api.lane_id.call1(py, (id,))?.extract(py)?,
            leader: parse_leader(leader.bind(py))?,
        });
    }
    Ok(())
}

/// One call of the batched reader for every vehicle.
fn read_batched(
    py: Python<'_>,
    reader: &Py<PyAny>,
    ids: &[String],
    leader_lookahead_m: f64,
    out: &mut Vec<VehicleState>,
) -> PyResult<()> {
    let list = PyList::new(py, ids)?;
    let states = reader.call1(py, (list, leader_lookahead_m))?;
    out.reserve(ids.len());
    for (id, item) in ids.iter().zip(states.bind(py).try_iter()?) {
        type Row<'py> = ((f64, f64), Bound<'py, PyAny>, f64, f64, i32, String);
        let ((x, y), leader, speed, angle_deg, lane_index, lane_id): Row = item?.extract()?;
        out.push(VehicleState {
            id: id.clone(),
            x,
            y,
            speed,
            angle_deg,
            lane_index,
            lane_id,
            leader: parse_leader(&leader)?,
        });
    }
    Ok(())
}

/// Every vehicle's subscription results, fetched in one call.
fn read_subscribed(
    py: Python<'_>,
    api: &PyApi,
    ids: &[String],
    out: &mut Vec<VehicleState>,
) -> PyResult<()> {
    let all = api.subscription_results.call0(py)?;
    let all = all.bind(py);
    for id in ids {
        let values = all.get_item(id)?;
        let (x, y): (f64, f64) = values.get_item(VAR_POSITION)?.extract()?;
        out.push(VehicleState {
            id: id.clone(),
            x,
            y,
            speed: values.get_item(VAR_SPEED)?.extract()?,
            angle_deg: values.get_item(VAR_ANGLE)?.extract()?,
            lane_index: values.get_item(VAR_LANE_INDEX)?.extract()?,
            lane_id: values.get_item(VAR_LANE_ID)?.extract()?,
            leader: parse_leader(&values.get_item(VAR_LEADER)?)?,
        });
    }
    Ok(())
}

macro_rules! delegate_common {
    () => {
        fn step(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
            self.session.step(events)
        }
        fn refresh_vehicles(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
            self.session.refresh_vehicles(events)
        }
        fn time(&self) -> Result<f64, SimError> {
            self.session
                .call(|py, api| api.simulation_time.call0(py)?.extract(py))
        }
        fn track(&mut self, id: &str, leader_lookahead_m: f64) -> Result<(), SimError> {
            self.session.track(id, leader_lookahead_m)
        }
        fn read_states(
            &mut self,
            ids: &[String],
            leader_lookahead_m: f64,
            out: &mut Vec<VehicleState>,
        ) -> Result<(), SimError> {
            self.session.read_states(ids, leader_lookahead_m, out)
        }
        fn vehicle_type(&self, id: &str) -> Result<String, SimError> {
            self.session
                .call(|py, api| api.type_id.call1(py, (id,))?.extract(py))
        }
        fn lane_count(&mut self, lane_id: &str) -> Result<i32, SimError> {
            self.session.lane_count(lane_id)
        }
        fn type_limits(&mut self, type_id: &str) -> Result<TypeLimits, SimError> {
            self.session.call(|py, api| {
                let read =
                    |f: &Py<PyAny>| -> PyResult<f64> { f.call1(py, (type_id,))?.extract(py) };
                Ok(TypeLimits {
                    accel: read(&api.type_accel)?,
                    decel: read(&api.type_decel)?,
                    length_m: read(&api.type_length)?,
                    min_gap_m: read(&api.type_min_gap)?,
                })
            })
        }
        fn speed(&self, id: &str) -> Result<f64, SimError> {
            self.session
                .call(|py, api| api.speed.call1(py, (id,))?.extract(py))
        }
        fn set_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError> {
            self.session
                .call(|py, api| api.set_speed.call1(py, (id, speed)).map(drop))
        }
        fn set_max_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError> {
            self.session
                .call(|py, api| api.set_max_speed.call1(py, (id, speed)).map(drop))
        }
        fn set_speed_mode(&mut self, id: &str, mode: SpeedMode) -> Result<(), SimError> {
            self.session.call(|py, api| {
                api.set_speed_mode
                    .call1(py, (id, mode.bits() as i32))
                    .map(drop)
            })
        }
        fn set_lane_change_mode(&mut self, id: &str, mode: LaneChangeMode) -> Result<(), SimError> {
            self.session.call(|py, api| {
                api.set_lane_change_mode
                    .call1(py, (id, mode.bits()))
                    .map(drop)
            })
        }
        fn change_lane(
            &mut self,
            id: &str,
            lane_index: i32,
            duration_s: f64,
        ) -> Result<(), SimError> {
            self.session.call(|py, api| {
                api.change_lane
                    .call1(py, (id, lane_index, duration_s))
                    .map(drop)
            })
        }
        fn remove(&mut self, id: &str) -> Result<(), SimError> {
            self.session
                .call(|py, api| api.remove.call1(py, (id,)).map(drop))
        }
        fn version(&self) -> Result<String, SimError> {
            self.session.call(|py, api| {
                let (_, name): (i32, String) = api.version.call0(py)?.extract(py)?;
                Ok(name)
            })
        }
        fn net_boundary(&self) -> Result<[f64; 4], SimError> {
            self.session.call(|py, api| {
                let ((x0, y0), (x1, y1)): ((f64, f64), (f64, f64)) =
                    api.net_boundary.call0(py)?.extract(py)?;
                Ok([x0, y0, x1, y1])
            })
        }
    };
}

/// In-process SUMO through the `libsumo` Python module. At most one exists per process.
pub struct LibsumoSim {
    session: Session,
    module: Py<PyModule>,
    running: bool,
}

impl LibsumoSim {
    /// Claims this process's libsumo; fails with [`SimError::AlreadyOpen`] if taken.
    pub fn new() -> Result<Self, SimError> {
        ensure_interpreter()?;
        if LIBSUMO_CLAIMED
            .compare_exchange(false, true, Ordering::AcqRel, Ordering::Acquire)
            .is_err()
        {
            return Err(SimError::AlreadyOpen);
        }
        let module = Python::attach(|py| import(py, "libsumo").map(Bound::unbind));
        match module {
            Ok(module) => Ok(Self {
                session: Session::new(ReadStrategy::Batched, None),
                module,
                running: false,
            }),
            Err(err) => {
                LIBSUMO_CLAIMED.store(false, Ordering::Release);
                Err(err)
            }
        }
    }
}

impl LibsumoSim {
    /// With `per_getter`, reads states with one Python call from Rust per vehicle and
    /// variable, the read before the batched one (the same values, slower at scale);
    /// without, batched (the default). For benchmarks.
    pub fn set_per_getter_reads(&mut self, per_getter: bool) {
        self.session.strategy = if per_getter {
            ReadStrategy::Getters
        } else {
            ReadStrategy::Batched
        };
    }
}

impl TrafficSim for LibsumoSim {
    fn backend(&self) -> Backend {
        Backend::Libsumo
    }

    fn start(&mut self, args: &[String]) -> Result<(), SimError> {
        // load() restarts SUMO in place; it is as fast as close()+start() and keeps
        // the cached method objects valid.
        let running = self.running;
        let api = Python::attach(|py| -> PyResult<Option<(PyApi, Py<PyAny>)>> {
            let module = self.module.bind(py);
            if running {
                module.call_method1("load", (args.to_vec(),))?;
                Ok(None)
            } else {
                let mut cmd = vec!["sumo".to_string()];
                cmd.extend_from_slice(args);
                // Built first: it needs no simulation, and cannot fail one half-started.
                let reader = batch_reader(py)?;
                module.call_method1("start", (cmd,))?;
                Ok(Some((PyApi::new(module.as_any())?, reader)))
            }
        })
        .map_err(|err| Python::attach(|py| sumo_error(py, err)));
        match api {
            Ok(Some((api, reader))) => {
                self.session.api = Some(api);
                self.session.reader = Some(reader);
                self.running = true;
            }
            Ok(None) => {}
            Err(err) => {
                // A failed load leaves libsumo closed.
                self.close();
                return Err(err);
            }
        }
        self.session.restarted();
        Ok(())
    }

    delegate_common!();

    fn close(&mut self) {
        if self.running {
            Python::attach(|py| {
                let _ = self.module.bind(py).call_method0("close");
            });
        }
        self.running = false;
        self.session.api = None;
        self.session.reader = None;
    }
}

impl Drop for LibsumoSim {
    fn drop(&mut self) {
        self.close();
        LIBSUMO_CLAIMED.store(false, Ordering::Release);
    }
}

/// SUMO in a separate `sumo` or `sumo-gui` process, over TCP with the `traci` package.
pub struct TraciSim {
    session: Session,
    gui: bool,
    label: String,
    connection: Option<Py<PyAny>>,
    /// The SUMO process (a `subprocess.Popen`), so close() can bound its wait for it.
    process: Option<Py<PyAny>>,
}

impl TraciSim {
    /// Prepares a TraCI client; with `gui`, SUMO runs in `sumo-gui` (needs a display).
    pub fn new(gui: bool) -> Result<Self, SimError> {
        if gui
            && std::env::var_os("DISPLAY").is_none()
            && std::env::var_os("WAYLAND_DISPLAY").is_none()
        {
            return Err(SimError::NoDisplay);
        }
        ensure_interpreter()?;
        Python::attach(|py| import(py, "traci").map(drop))?;
        let label = format!("skylane-{}", TRACI_LABELS.fetch_add(1, Ordering::Relaxed));
        let limit = AnswerLimit {
            limit: DEFAULT_TRACI_TIMEOUT,
            program: if gui { "sumo-gui" } else { "sumo" },
        };
        Ok(Self {
            session: Session::new(ReadStrategy::Subscriptions, Some(limit)),
            gui,
            label,
            connection: None,
            process: None,
        })
    }

    /// Gives up, with [`SimError::NoAnswer`], on a SUMO that takes longer than `timeout`
    /// to answer one command (default [`DEFAULT_TRACI_TIMEOUT`]); set before `start`.
    pub fn with_timeout(mut self, timeout: Duration) -> Self {
        if let Some(limit) = &mut self.session.answer_limit {
            limit.limit = timeout;
        }
        self
    }

    fn limit(&self) -> AnswerLimit {
        self.session
            .answer_limit
            .expect("a TraciSim always has an answer limit")
    }
}

impl TrafficSim for TraciSim {
    fn backend(&self) -> Backend {
        Backend::Traci { gui: self.gui }
    }

    fn start(&mut self, args: &[String]) -> Result<(), SimError> {
        let mut args = args.to_vec();
        if self.gui {
            // Run without waiting for the play button, and quit when TraCI closes (else
            // close() waits for a window nobody shuts). A TraCI load replaces every option,
            // so the reload of each episode needs them as much as the first start does.
            args.extend(["--start".into(), "--quit-on-end".into()]);
        }
        let limit = self.limit();
        let started = Instant::now();
        let result = Python::attach(|py| -> PyResult<()> {
            if let Some(connection) = &self.connection {
                connection.bind(py).call_method1("load", (args,))?;
                return Ok(());
            }
            let binary_name = if self.gui { "sumo-gui" } else { "sumo" };
            let binary: String = py
                .import("sumolib")?
                .call_method1("checkBinary", (binary_name,))?
                .extract()?;
            let mut cmd = vec![binary];
            cmd.extend(args);
            let traci = py.import("traci")?;
            let kwargs = PyDict::new(py);
            kwargs.set_item("label", &self.label)?;
            traci.call_method("start", (cmd,), Some(&kwargs))?;
            let connection = traci.call_method1("getConnection", (&self.label,))?;
            // Kept before anything else can fail, so that close() cleans up after it.
            self.connection = Some(connection.clone().unbind());
            // traci offers neither a timeout nor the process it started, so both are
            // taken from the connection's private attributes (traci is pinned, and
            // bridge/tests/traci.rs checks both). The default timeout for new sockets
            // would avoid that but is global to the interpreter, so racy across threads.
            self.process = Some(connection.getattr("_process")?.unbind());
            connection
                .getattr("_socket")?
                .call_method1("settimeout", (limit.limit.as_secs_f64(),))?;
            self.session.api = Some(PyApi::new(&connection)?);
            Ok(())
        });
        self.session.restarted();
        result.map_err(|err| {
            let err = Python::attach(|py| limit.error(py, err, started));
            if matches!(err, SimError::NoAnswer { .. }) {
                self.session.timed_out.store(true, Ordering::Relaxed);
            }
            self.close();
            err
        })
    }

    delegate_common!();

    fn close(&mut self) {
        let hung = self.session.timed_out.swap(false, Ordering::Relaxed);
        let wait_s = self.limit().limit.as_secs_f64();
        let connection = self.connection.take();
        let process = self.process.take();
        Python::attach(|py| {
            if let Some(connection) = connection {
                let connection = connection.bind(py);
                // wait=false: traci's own wait has no limit, so a SUMO that never exits
                // would keep skylane forever; the process is waited for below instead.
                // A close that fails half-way leaves the label registered; the second
                // call, with the socket already gone, only unregisters it.
                if connection.call_method1("close", (false,)).is_err() {
                    let _ = connection.call_method1("close", (false,));
                }
            }
            if let Some(process) = process {
                let process = process.bind(py);
                let kwargs = PyDict::new(py);
                let exited = !hung
                    && kwargs.set_item("timeout", wait_s).is_ok()
                    && process.call_method("wait", (), Some(&kwargs)).is_ok();
                if !exited {
                    // Hung, or still running after the close: it would never quit.
                    let _ = process.call_method0("kill");
                    let _ = process.call_method0("wait");
                }
            }
        });
        self.session.api = None;
    }
}

impl Drop for TraciSim {
    fn drop(&mut self) {
        self.close();
    }
}
