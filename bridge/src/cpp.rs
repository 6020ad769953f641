//! In-process SUMO through libsumo's C++ API, without Python in the loop.
//!
//! The libsumo Python module's getters cost more per step than the rest of skylane's
//! loop (docs/performance.md), so this backend calls the same SUMO build's C++ library
//! (the eclipse-sumo wheel's `libsumocpp.so`) through the small C interface of
//! `bridge/cpp/skylane_sumo.cpp`, which `scripts/setup-sumo-cpp.sh` builds into the venv
//! and which is loaded here at run time. Both backends fly bit-identical traffic.

use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_int};
use std::mem::ManuallyDrop;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use libloading::Library;

use crate::python::ensure_interpreter;
use crate::roster::Roster;
use crate::{
    Backend, Collision, LaneChangeMode, Leader, SimError, SpeedMode, StepEvents, TrafficSim,
    TypeLimits, VehicleState,
};

/// Set while a [`LibsumoCppSim`] exists: the C++ library, like the Python module, holds
/// one simulation per process.
static CPP_CLAIMED: AtomicBool = AtomicBool::new(false);

/// The C interface's library inside the venv, as scripts/setup-sumo-cpp.sh builds it.
const LIBRARY_IN_VENV: &str = "lib/skylane/libskylane_sumo.so";

type Status = c_int;
type Text = *const c_char;

/// The C interface's functions (bridge/cpp/skylane_sumo.cpp documents each).
struct Api {
    last_error: unsafe extern "C" fn() -> Text,
    start: unsafe extern "C" fn(Text, usize, c_int) -> Status,
    close: unsafe extern "C" fn() -> Status,
    step: unsafe extern "C" fn() -> Status,
    time: unsafe extern "C" fn(*mut f64) -> Status,
    collisions: unsafe extern "C" fn(*mut Text, *mut usize, *mut *const f64, *mut usize) -> Status,
    vehicle_ids: unsafe extern "C" fn(*mut Text, *mut usize, *mut usize) -> Status,
    read_states: unsafe extern "C" fn(
        Text,
        usize,
        f64,
        *mut *const f64,
        *mut *const c_int,
        *mut Text,
        *mut usize,
    ) -> Status,
    vehicle_type: unsafe extern "C" fn(Text, *mut Text) -> Status,
    type_limits: unsafe extern "C" fn(Text, *mut f64) -> Status,
    speed: unsafe extern "C" fn(Text, *mut f64) -> Status,
    lane_count: unsafe extern "C" fn(Text, *mut c_int) -> Status,
    set_speed: unsafe extern "C" fn(Text, f64) -> Status,
    set_max_speed: unsafe extern "C" fn(Text, f64) -> Status,
    set_speed_mode: unsafe extern "C" fn(Text, c_int) -> Status,
    set_lane_change_mode: unsafe extern "C" fn(Text, c_int) -> Status,
    change_lane: unsafe extern "C" fn(Text, c_int, f64) -> Status,
    remove: unsafe extern "C" fn(Text) -> Status,
    version: unsafe extern "C" fn(*mut Text) -> Status,
    net_boundary: unsafe extern "C" fn(*mut f64) -> Status,
    /// Keeps the functions above loaded, for the rest of the process: SUMO's C++ library
    /// holds process-wide state (options, the network, xerces) that it was not written to
    /// rebuild after an unload, so a closed simulation leaves it loaded for the next one.
    _library: ManuallyDrop<Library>,
}

impl Api {
    /// Loads the C interface from `path`.
    fn load(path: &Path) -> Result<Self, libloading::Error> {
        // SAFETY: the library is ours (bridge/cpp/skylane_sumo.cpp); loading it runs only
        // the static initialisers of it and of libsumocpp.so.
        let library = unsafe { Library::new(path)? };
        macro_rules! function {
            ($name:literal) => {
                // SAFETY: each symbol has the signature of the field it is stored in, as
                // declared in bridge/cpp/skylane_sumo.cpp; `_library` outlives the pointer.
                unsafe { *library.get(concat!($name, "\0").as_bytes())? }
            };
        }
        Ok(Self {
            last_error: function!("sk_last_error"),
            start: function!("sk_start"),
            close: function!("sk_close"),
            step: function!("sk_step"),
            time: function!("sk_time"),
            collisions: function!("sk_collisions"),
            vehicle_ids: function!("sk_vehicle_ids"),
            read_states: function!("sk_read_states"),
            vehicle_type: function!("sk_vehicle_type"),
            type_limits: function!("sk_type_limits"),
            speed: function!("sk_speed"),
            lane_count: function!("sk_lane_count"),
            set_speed: function!("sk_set_speed"),
            set_max_speed: function!("sk_set_max_speed"),
            set_speed_mode: function!("sk_set_speed_mode"),
            set_lane_change_mode: function!("sk_set_lane_change_mode"),
            change_lane: function!("sk_change_lane"),
            remove: function!("sk_remove"),
            version: function!("sk_version"),
            net_boundary: function!("sk_net_boundary"),
            _library: ManuallyDrop::new(library),
        })
    }

    /// `status` as a result: SUMO's own message when it raised.
    fn check(&self, status: Status) -> Result<(), SimError> {
        if status == 0 {
            return Ok(());
        }
        // SAFETY: sk_last_error returns a NUL-terminated string the library owns.
        let message = unsafe { CStr::from_ptr((self.last_error)()) };
        Err(SimError::Sumo(message.to_string_lossy().trim().to_string()))
    }
}

/// The refusal of a string with a NUL byte, which no SUMO id or option holds.
fn nul_error(text: &str) -> SimError {
    SimError::Sumo(format!("'{text}' contains a NUL byte"))
}

/// `text` as a C string.
fn c_text(text: &str) -> Result<CString, SimError> {
    CString::new(text).map_err(|_| nul_error(text))
}

/// `items` back to back into `out`, each ended by a NUL, as the C interface takes lists
/// (and a single id: one item); `out`'s allocation is reused from call to call.
fn pack_into<S: AsRef<str>>(items: &[S], out: &mut Vec<u8>) -> Result<(), SimError> {
    out.clear();
    for item in items {
        let text = item.as_ref();
        if text.as_bytes().contains(&0) {
            return Err(nul_error(text));
        }
        out.extend_from_slice(text.as_bytes());
        out.push(0);
    }
    Ok(())
}

/// The NUL-ended strings of a buffer the C interface handed out.
fn unpacked(blob: Text, bytes: usize) -> impl Iterator<Item = String> {
    let slice: &[u8] = if bytes == 0 {
        &[]
    } else {
        // SAFETY: the C interface hands out `bytes` valid bytes at `blob`, unchanged until
        // its next call, and every caller here copies them out before making one.
        unsafe { std::slice::from_raw_parts(blob.cast::<u8>(), bytes) }
    };
    // Every string ends with a NUL, so the last one's is dropped before splitting, and
    // an empty buffer holds no string at all.
    slice
        .strip_suffix(&[0])
        .into_iter()
        .flat_map(|body| body.split(|&b| b == 0))
        .map(|s| String::from_utf8_lossy(s).into_owned())
}

/// In-process SUMO through libsumo's C++ API. At most one exists per process.
pub struct LibsumoCppSim {
    api: Api,
    running: bool,
    roster: Roster,
    lane_counts: HashMap<String, i32>,
    /// The ids of the last read or command, NUL-ended, in one reused buffer.
    scratch: Vec<u8>,
}

impl LibsumoCppSim {
    /// Loads the C interface from the project venv and claims this process's C++ libsumo;
    /// fails with [`SimError::AlreadyOpen`] if taken.
    pub fn new() -> Result<Self, SimError> {
        let path = ensure_interpreter()?.join(LIBRARY_IN_VENV);
        Self::from_library(&path)
    }

    /// As [`LibsumoCppSim::new`], with the C interface at `path`.
    pub fn from_library(path: &Path) -> Result<Self, SimError> {
        let api = Api::load(path).map_err(|err| missing_library(path, &err))?;
        if CPP_CLAIMED
            .compare_exchange(false, true, Ordering::AcqRel, Ordering::Acquire)
            .is_err()
        {
            return Err(SimError::AlreadyOpen);
        }
        Ok(Self {
            api,
            running: false,
            roster: Roster::default(),
            lane_counts: HashMap::new(),
            scratch: Vec::new(),
        })
    }

    fn running(&self) -> Result<&Api, SimError> {
        if self.running {
            Ok(&self.api)
        } else {
            Err(SimError::NotStarted)
        }
    }

    /// One number from an id-taking getter of the C interface.
    fn number_of<T: Default>(
        &self,
        id: &str,
        getter: unsafe extern "C" fn(Text, *mut T) -> Status,
    ) -> Result<T, SimError> {
        let api = self.running()?;
        let id = c_text(id)?;
        let mut out = T::default();
        // SAFETY: a valid C string and a valid out pointer, as the C interface takes them.
        api.check(unsafe { getter(id.as_ptr(), &mut out) })?;
        Ok(out)
    }

    /// One command of the C interface on vehicle `id` with one argument.
    fn command<A>(
        &mut self,
        id: &str,
        setter: unsafe extern "C" fn(Text, A) -> Status,
        value: A,
    ) -> Result<(), SimError> {
        self.running()?;
        pack_into(&[id], &mut self.scratch)?;
        // SAFETY: `scratch` holds one NUL-ended string, as the C interface takes an id.
        self.api
            .check(unsafe { setter(self.scratch.as_ptr().cast(), value) })
    }

    /// One string from a getter of the C interface.
    fn string_from(&self, getter: impl FnOnce(*mut Text) -> Status) -> Result<String, SimError> {
        let api = self.running()?;
        let mut text: Text = std::ptr::null();
        api.check(getter(&mut text))?;
        // SAFETY: on success the C interface points `text` at a NUL-terminated string.
        Ok(unsafe { CStr::from_ptr(text) }
            .to_string_lossy()
            .into_owned())
    }

    fn collisions(&self, events: &mut StepEvents) -> Result<(), SimError> {
        let api = self.running()?;
        let (mut blob, mut bytes, mut positions, mut count) =
            (std::ptr::null(), 0, std::ptr::null(), 0);
        // SAFETY: valid out pointers, as the C interface takes them.
        api.check(unsafe { (api.collisions)(&mut blob, &mut bytes, &mut positions, &mut count) })?;
        if count == 0 {
            return Ok(());
        }
        // SAFETY: on success `positions` holds `count` numbers until the next call.
        let positions = unsafe { std::slice::from_raw_parts(positions, count) };
        let mut strings = unpacked(blob, bytes);
        for &position_m in positions {
            let mut next = || strings.next().unwrap_or_default();
            events.collisions.push(Collision {
                collider: next(),
                victim: next(),
                kind: next(),
                lane: next(),
                position_m,
            });
        }
        Ok(())
    }
}

/// The error for a C interface that cannot be loaded from `path`.
fn missing_library(path: &Path, err: &libloading::Error) -> SimError {
    SimError::Environment(format!(
        "the libsumo-cpp backend cannot load {} ({err}); run scripts/setup.sh, which builds it with scripts/setup-sumo-cpp.sh",
        path.display()
    ))
}

impl Drop for LibsumoCppSim {
    fn drop(&mut self) {
        self.close();
        CPP_CLAIMED.store(false, Ordering::Release);
    }
}

impl TrafficSim for LibsumoCppSim {
    fn backend(&self) -> Backend {
        Backend::LibsumoCpp
    }

    fn start(&mut self, args: &[String]) -> Result<(), SimError> {
        let mut options = Vec::new();
        pack_into(args, &mut options)?;
        let reload = c_int::from(self.running);
        // SAFETY: `options` holds `args.len()` NUL-ended strings, as sk_start takes them.
        let status = unsafe { (self.api.start)(options.as_ptr().cast(), args.len(), reload) };
        // As with the Python module, a failed start or load leaves libsumo closed.
        self.running = true;
        if let Err(err) = self.api.check(status) {
            self.close();
            return Err(err);
        }
        self.lane_counts.clear();
        self.roster.clear();
        Ok(())
    }

    fn step(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
        let api = self.running()?;
        // SAFETY: no arguments.
        api.check(unsafe { (api.step)() })?;
        self.collisions(events)
    }

    fn refresh_vehicles(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
        let api = self.running()?;
        let (mut blob, mut bytes, mut count) = (std::ptr::null(), 0, 0);
        // SAFETY: valid out pointers, as the C interface takes them.
        api.check(unsafe { (api.vehicle_ids)(&mut blob, &mut bytes, &mut count) })?;
        self.roster.refresh(unpacked(blob, bytes), events);
        Ok(())
    }

    fn time(&self) -> Result<f64, SimError> {
        let api = self.running()?;
        let mut out = 0.0;
        // SAFETY: a valid out pointer.
        api.check(unsafe { (api.time)(&mut out) })?;
        Ok(out)
    }

    fn track(&mut self, _id: &str, _leader_lookahead_m: f64) -> Result<(), SimError> {
        // The getters read any vehicle; there is nothing to subscribe to.
        Ok(())
    }

    fn read_states(
        &mut self,
        ids: &[String],
        leader_lookahead_m: f64,
        out: &mut Vec<VehicleState>,
    ) -> Result<(), SimError> {
        out.clear();
        self.running()?;
        pack_into(ids, &mut self.scratch)?;
        let api = &self.api;
        let (mut values, mut lanes, mut blob, mut bytes) =
            (std::ptr::null(), std::ptr::null(), std::ptr::null(), 0);
        // SAFETY: `scratch` holds `ids.len()` NUL-ended strings; valid out pointers.
        api.check(unsafe {
            (api.read_states)(
                self.scratch.as_ptr().cast(),
                ids.len(),
                leader_lookahead_m,
                &mut values,
                &mut lanes,
                &mut blob,
                &mut bytes,
            )
        })?;
        if ids.is_empty() {
            return Ok(());
        }
        // SAFETY: on success, five numbers and one lane index per vehicle, valid until the
        // next call, which comes after they are copied out.
        let values = unsafe { std::slice::from_raw_parts(values, 5 * ids.len()) };
        let lanes = unsafe { std::slice::from_raw_parts(lanes, ids.len()) };
        let mut strings = unpacked(blob, bytes);
        for ((id, v), &lane_index) in ids.iter().zip(values.chunks_exact(5)).zip(lanes) {
            let lane_id = strings.next().unwrap_or_default();
            let leader_id = strings.next().unwrap_or_default();
            out.push(VehicleState {
                id: id.clone(),
                x: v[0],
                y: v[1],
                speed: v[2],
                angle_deg: v[3],
                lane_index,
                lane_id,
                // libsumo answers ("", -1) when there is no leader.
                leader: (!leader_id.is_empty()).then_some(Leader {
                    id: leader_id,
                    gap_m: v[4],
                }),
            });
        }
        Ok(())
    }

    fn vehicle_type(&self, id: &str) -> Result<String, SimError> {
        let id = c_text(id)?;
        let getter = self.api.vehicle_type;
        // SAFETY: a valid C string and out pointer.
        self.string_from(|out| unsafe { getter(id.as_ptr(), out) })
    }

    fn type_limits(&mut self, type_id: &str) -> Result<TypeLimits, SimError> {
        let api = self.running()?;
        let type_id = c_text(type_id)?;
        let mut out = [0.0; 4];
        // SAFETY: a valid C string and room for the four numbers sk_type_limits writes.
        api.check(unsafe { (api.type_limits)(type_id.as_ptr(), out.as_mut_ptr()) })?;
        let [accel, decel, length_m, min_gap_m] = out;
        Ok(TypeLimits {
            accel,
            decel,
            length_m,
            min_gap_m,
        })
    }

    fn speed(&self, id: &str) -> Result<f64, SimError> {
        self.number_of(id, self.api.speed)
    }

    fn lane_count(&mut self, lane_id: &str) -> Result<i32, SimError> {
        if let Some(&count) = self.lane_counts.get(lane_id) {
            return Ok(count);
        }
        let count = self.number_of(lane_id, self.api.lane_count)?;
        self.lane_counts.insert(lane_id.to_string(), count);
        Ok(count)
    }

    fn set_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError> {
        self.command(id, self.api.set_speed, speed)
    }

    fn set_max_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError> {
        self.command(id, self.api.set_max_speed, speed)
    }

    fn set_speed_mode(&mut self, id: &str, mode: SpeedMode) -> Result<(), SimError> {
        self.command(id, self.api.set_speed_mode, mode.bits() as c_int)
    }

    fn set_lane_change_mode(&mut self, id: &str, mode: LaneChangeMode) -> Result<(), SimError> {
        self.command(id, self.api.set_lane_change_mode, mode.bits())
    }

    fn change_lane(&mut self, id: &str, lane_index: i32, duration_s: f64) -> Result<(), SimError> {
        self.running()?;
        pack_into(&[id], &mut self.scratch)?;
        let id = self.scratch.as_ptr().cast();
        // SAFETY: `scratch` holds one NUL-ended string, as the C interface takes an id.
        self.api
            .check(unsafe { (self.api.change_lane)(id, lane_index, duration_s) })
    }

    fn remove(&mut self, id: &str) -> Result<(), SimError> {
        self.running()?;
        pack_into(&[id], &mut self.scratch)?;
        // SAFETY: `scratch` holds one NUL-ended string, as the C interface takes an id.
        self.api
            .check(unsafe { (self.api.remove)(self.scratch.as_ptr().cast()) })
    }

    fn version(&self) -> Result<String, SimError> {
        let getter = self.api.version;
        // SAFETY: a valid out pointer.
        let name = self.string_from(|out| unsafe { getter(out) })?;
        Ok(name)
    }

    fn net_boundary(&self) -> Result<[f64; 4], SimError> {
        let api = self.running()?;
        let mut out = [0.0; 4];
        // SAFETY: room for the four numbers sk_net_boundary writes.
        api.check(unsafe { (api.net_boundary)(out.as_mut_ptr()) })?;
        Ok(out)
    }

    fn close(&mut self) {
        if std::mem::take(&mut self.running) {
            // SAFETY: no arguments. Closing cannot be reported from here; a failed close
            // leaves nothing that a later start does not replace.
            let _ = unsafe { (self.api.close)() };
        }
    }
}
