//! Starting the embedded CPython interpreter inside skylane's project venv.
//!
//! An embedded interpreter ignores virtual environments: `VIRTUAL_ENV` has no effect,
//! `PYTHONHOME=<venv>` crashes it, and `site.addsitedir` leaves the base site-packages
//! ahead of the venv's. What works in every case is to initialise the interpreter
//! ourselves with a `PyConfig` whose `executable` is the venv's python, before pyo3's
//! first use: Python's own start-up then finds `pyvenv.cfg` exactly as `.venv/bin/python`
//! would, and `sys.path` is the venv's.

use std::ffi::{CStr, CString};
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::SimError;

/// Environment variable that names the project venv explicitly.
pub const VENV_ENV: &str = "SKYLANE_VENV";

static INTERPRETER: OnceLock<Result<PathBuf, String>> = OnceLock::new();

/// Initialises Python from the project venv once per process; later calls return the
/// venv that was used (or the same error). Inside a Python process (skylane's extension
/// module) the interpreter is already running: it is used as it is, with its own
/// `sys.path`, and its `sys.prefix` is returned.
pub fn ensure_interpreter() -> Result<&'static Path, SimError> {
    INTERPRETER
        .get_or_init(|| {
            // SAFETY: Py_IsInitialized may be called at any time, even before Python starts.
            if unsafe { pyo3::ffi::Py_IsInitialized() } != 0 {
                return host_prefix();
            }
            let venv = locate_venv()?;
            init_from_venv(&venv)?;
            Ok(venv)
        })
        .as_ref()
        .map(PathBuf::as_path)
        .map_err(|message| SimError::Environment(message.clone()))
}

/// Finds the venv: `$SKYLANE_VENV`, else a `.venv` next to the executable or any of its
/// parents (covers `target/release/skylane` in a checkout), else one above the current
/// directory, else the checkout this crate was built from.
fn locate_venv() -> Result<PathBuf, String> {
    if let Some(explicit) = std::env::var_os(VENV_ENV) {
        let path = PathBuf::from(explicit);
        return if path.join("bin/python").exists() {
            Ok(path)
        } else {
            Err(format!(
                "{VENV_ENV}={} has no bin/python; run scripts/setup.sh or fix the variable",
                path.display()
            ))
        };
    }
    let mut starts: Vec<PathBuf> = Vec::new();
    if let Ok(exe) = std::env::current_exe() {
        starts.push(exe);
    }
    if let Ok(cwd) = std::env::current_dir() {
        starts.push(cwd);
    }
    starts.push(PathBuf::from(env!("CARGO_MANIFEST_DIR")));
    for start in &starts {
        for dir in start.ancestors() {
            let candidate = dir.join(".venv");
            if candidate.join("bin/python").exists() && candidate.join("pyvenv.cfg").exists() {
                return Ok(candidate);
            }
        }
    }
    Err(format!(
        "no project venv found (looked for .venv above the executable and the current directory); run scripts/setup.sh or set {VENV_ENV}"
    ))
}

/// `sys.prefix` of the Python process skylane was imported into.
fn host_prefix() -> Result<PathBuf, String> {
    use pyo3::prelude::*;
    Python::attach(|py| {
        py.import("sys")
            .and_then(|sys| sys.getattr("prefix"))
            .and_then(|prefix| prefix.extract::<PathBuf>())
            .map_err(|err| format!("cannot read sys.prefix: {err}"))
    })
}

fn init_from_venv(venv: &Path) -> Result<(), String> {
    use pyo3::ffi;
    let executable = CString::new(venv.join("bin/python").as_os_str().as_bytes())
        .map_err(|_| format!("venv path {} contains a NUL byte", venv.display()))?;
    // SAFETY: runs once (OnceLock) before any other use of Python in this process; the
    // config is initialised, filled and cleared on this thread following the CPython
    // initialisation API, and the GIL is released at the end so pyo3 can attach from
    // any thread.
    unsafe {
        let mut config = std::mem::MaybeUninit::<ffi::PyConfig>::uninit();
        ffi::PyConfig_InitPythonConfig(config.as_mut_ptr());
        let mut config = config.assume_init();
        // Ctrl-C must stop skylane, not raise KeyboardInterrupt inside libsumo.
        config.install_signal_handlers = 0;
        config.parse_argv = 0;
        let status =
            ffi::PyConfig_SetBytesString(&mut config, &mut config.executable, executable.as_ptr());
        if ffi::PyStatus_Exception(status) != 0 {
            ffi::PyConfig_Clear(&mut config);
            return Err(format!(
                "cannot configure Python: {}",
                status_message(status)
            ));
        }
        let status = ffi::Py_InitializeFromConfig(&config);
        ffi::PyConfig_Clear(&mut config);
        if ffi::PyStatus_Exception(status) != 0 {
            return Err(format!(
                "cannot start Python from {}: {}",
                venv.display(),
                status_message(status)
            ));
        }
        ffi::PyEval_SaveThread();
    }
    Ok(())
}

fn status_message(status: pyo3::ffi::PyStatus) -> String {
    if status.err_msg.is_null() {
        "unknown error".into()
    } else {
        // SAFETY: CPython sets err_msg to a static NUL-terminated string.
        unsafe { CStr::from_ptr(status.err_msg) }
            .to_string_lossy()
            .into_owned()
    }
}
