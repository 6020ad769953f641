//! `--policy python:package.module:Class`: a policy written in Python, run in the embedded
//! interpreter (the project venv's), imported from the venv or the working directory.
//!
//! The class is built with no arguments. Each step its `act(observation)` gets a dict of
//! SUMO id to a float32 numpy vector from the state encoder its class attribute `encoder`
//! names (default `rl`, as the Python envs), and returns a dict of SUMO id to joint-action
//! index (0..15, transport-major: `transport * 3 + telecom`, the order of
//! `skylane.ACTIONS`). An optional `feedback(rewards, collided, done)` gets each UAV's
//! r_tran + r_tele and collision flag after the step.
//!
//! An exception in the user's code stops the run with one line: its type, its message
//! and the user's file:line.

use std::collections::HashMap;

use agents::{JointAction, Observation, Policy, StateEncoder, StepFeedback};
use anyhow::{Context, bail};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use super::{Build, BuildContext, PolicyEntry};

/// The prefix that marks a Python policy on the command line.
pub const PREFIX: &str = "python:";

/// The registry's stand-in for every `python:` name: what it learns and how it is listed.
pub const ENTRY: PolicyEntry = PolicyEntry {
    name: "python:MODULE:CLASS",
    summary: "your Python class: act(observation) -> {uav_id: action} (README: Python policies)",
    section: None,
    build: Build::Fixed(refuse_without_spec),
};

/// `python:package.module:Class`, split.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PythonSpec {
    /// Dotted module path.
    pub module: String,
    /// Class name inside the module.
    pub class: String,
}

impl PythonSpec {
    /// `None` when `name` is not a Python policy; an error when it is one, malformed.
    pub fn parse(name: &str) -> Option<anyhow::Result<PythonSpec>> {
        let rest = name.strip_prefix(PREFIX)?;
        let parsed = match rest.rsplit_once(':') {
            Some((module, class)) if is_dotted_name(module) && is_identifier(class) => {
                Ok(PythonSpec {
                    module: module.to_string(),
                    class: class.to_string(),
                })
            }
            _ => Err(anyhow::anyhow!(
                "--policy '{name}': a Python policy is named python:package.module:Class"
            )),
        };
        Some(parsed)
    }
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_alphabetic() || c == '_')
        && chars.all(|c| c.is_alphanumeric() || c == '_')
}

fn is_dotted_name(s: &str) -> bool {
    s.split('.').all(is_identifier)
}

fn refuse_without_spec(_: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    bail!("a Python policy is named python:package.module:Class")
}

/// Imports the class and builds the policy.
pub fn build(spec: &PythonSpec, ctx: &BuildContext) -> anyhow::Result<Box<dyn Policy>> {
    bridge::ensure_interpreter()?;
    let name = format!("{PREFIX}{}:{}", spec.module, spec.class);
    Python::attach(|py| -> anyhow::Result<Box<dyn Policy>> {
        let object = instantiate(py, spec).map_err(|err| user_error(py, &name, &err))?;
        let encoder_name = match object.getattr(py, "encoder") {
            Ok(value) => value.extract::<String>(py).map_err(|_| {
                anyhow::anyhow!("{name}: the class attribute 'encoder' must be a string")
            })?,
            Err(_) => agents::encoder::RlEncoder::NAME.to_string(),
        };
        let encoder = agents::build_encoder(
            &encoder_name,
            &super::encoder_params(ctx.scenario, &encoder_name),
        )
        .with_context(|| format!("{name}.encoder"))?;
        let has_feedback = object.bind(py).hasattr("feedback").unwrap_or(false);
        let frombuffer = py.import("numpy")?.getattr("frombuffer")?.unbind();
        Ok(Box::new(PythonPolicy {
            name,
            object,
            encoder,
            has_feedback,
            frombuffer,
        }))
    })
}

/// Puts the working directory first on `sys.path`, imports the module, builds the class.
fn instantiate(py: Python<'_>, spec: &PythonSpec) -> PyResult<Py<PyAny>> {
    let sys_path = py.import("sys")?.getattr("path")?;
    let cwd = py.import("os")?.call_method0("getcwd")?;
    if !sys_path.contains(&cwd)? {
        sys_path.call_method1("insert", (0, cwd))?;
    }
    let module = py.import(spec.module.as_str())?;
    Ok(module.getattr(spec.class.as_str())?.call0()?.unbind())
}

/// A Python exception in the user's code as one line: type, message, file:line.
fn user_error(py: Python<'_>, policy: &str, err: &PyErr) -> anyhow::Error {
    let kind = err
        .get_type(py)
        .name()
        .map(|name| name.to_string())
        .unwrap_or_else(|_| "Exception".into());
    let message = err.value(py).to_string();
    let message = message.split_whitespace().collect::<Vec<_>>().join(" ");
    let at = innermost_frame(py, err)
        .map(|(file, line)| format!(" (at {file}:{line})"))
        .unwrap_or_default();
    anyhow::anyhow!("{policy} raised {kind}: {message}{at}")
}

/// The file and line where the exception was raised.
fn innermost_frame(py: Python<'_>, err: &PyErr) -> Option<(String, u32)> {
    let traceback = err.traceback(py)?;
    let frames = py
        .import("traceback")
        .ok()?
        .call_method1("extract_tb", (traceback,))
        .ok()?;
    let last = frames.get_item(-1).ok()?;
    let file: String = last.getattr("filename").ok()?.extract().ok()?;
    let line: u32 = last.getattr("lineno").ok()?.extract().ok()?;
    Some((file, line))
}

/// A Python object that decides for every UAV.
struct PythonPolicy {
    name: String,
    object: Py<PyAny>,
    encoder: Box<dyn StateEncoder>,
    has_feedback: bool,
    /// `numpy.frombuffer`, looked up once.
    frombuffer: Py<PyAny>,
}

impl PythonPolicy {
    /// `{uav_id: float32 vector}` for every UAV that decides.
    fn observations<'py>(
        &self,
        py: Python<'py>,
        observation: &Observation,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (n, uav) in observation.uavs.iter().enumerate() {
            let vector = self.encoder.encode(observation, n);
            let bytes: Vec<u8> = vector.iter().flat_map(|v| v.to_ne_bytes()).collect();
            let array = self
                .frombuffer
                .bind(py)
                .call1((PyBytes::new(py, &bytes), "float32"))?;
            dict.set_item(&uav.id, array)?;
        }
        Ok(dict)
    }

    /// The reply of `act`, checked: one action index in range per UAV.
    fn actions(
        &self,
        reply: &Bound<'_, PyAny>,
        observation: &Observation,
    ) -> anyhow::Result<Vec<JointAction>> {
        let reply: HashMap<String, i64> = reply.extract().map_err(|_| {
            anyhow::anyhow!(
                "{}: act() must return a dict of UAV id to action index (0..{})",
                self.name,
                JointAction::COUNT
            )
        })?;
        observation
            .uavs
            .iter()
            .map(|uav| match reply.get(&uav.id) {
                Some(&index) if (0..JointAction::COUNT as i64).contains(&index) => {
                    Ok(JointAction::from_index(index as usize))
                }
                Some(index) => bail!(
                    "{}: act() gave '{}' the action {index}, outside 0..{}",
                    self.name,
                    uav.id,
                    JointAction::COUNT
                ),
                None => bail!("{}: act() gave no action for '{}'", self.name, uav.id),
            })
            .collect()
    }
}

impl Policy for PythonPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        Python::attach(|py| {
            let reply = self
                .observations(py, observation)
                .and_then(|obs| self.object.bind(py).call_method1("act", (obs,)))
                .map_err(|err| user_error(py, &self.name, &err))?;
            self.actions(&reply, observation)
        })
    }

    fn feedback(
        &mut self,
        observation: &Observation,
        feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        if !self.has_feedback {
            return Ok(());
        }
        Python::attach(|py| {
            let call = || -> PyResult<()> {
                let rewards = PyDict::new(py);
                let collided = PyDict::new(py);
                for (uav, outcome) in observation.uavs.iter().zip(&feedback.uavs) {
                    rewards.set_item(&uav.id, outcome.transport_reward + outcome.telecom_reward)?;
                    collided.set_item(&uav.id, outcome.collided)?;
                }
                self.object
                    .bind(py)
                    .call_method1("feedback", (rewards, collided, feedback.done))?;
                Ok(())
            };
            call().map_err(|err| user_error(py, &self.name, &err))
        })
    }
}
