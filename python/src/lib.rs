//! `skylane._native`: the Rust engine ([`skylane::env::Env`]) as a Python class. The
//! PettingZoo and Gymnasium envs in `skylane/envs.py` wrap it; nothing of the loop, the
//! channel or the rewards is written again in Python. libsumo is imported through the
//! interpreter that imported this module: nothing is embedded.

use std::collections::HashMap;
use std::path::PathBuf;

use pyo3::exceptions::{PyOverflowError, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyList};
use pyo3::{create_exception, intern};
use skylane::env::{AgentInfo, AgentStep, Env, EnvConfig, EnvMode, EnvStep, MetaKind};

create_exception!(
    _native,
    SkylaneError,
    PyRuntimeError,
    "A skylane error: bad input (scenario, arguments, actions) or a SUMO failure, in one line."
);

/// An anyhow error as a one-line `SkylaneError`.
fn to_py(err: anyhow::Error) -> PyErr {
    SkylaneError::new_err(skylane::one_line(&err))
}

/// The engine of one env. Only one may be open per process (libsumo's rule).
#[pyclass(unsendable, module = "skylane._native")]
struct Engine {
    env: Env,
}

#[pymethods]
impl Engine {
    /// Opens the scenario and claims this process's libsumo; `ego` or `others` given
    /// makes an ego engine, else a parallel one with `meta` inside.
    #[new]
    #[pyo3(signature = (scenario, demand=None, uavs=None, stations=None, seed=None, layout_seed=None, encoder="rl", max_steps=None, trace_dir=None, trace_format=None, meta="none", ego=None, others=None, shield=None, llm_base_url=None, llm_api_key=None, prompts_dir=None))]
    #[allow(clippy::too_many_arguments)] // mirrors the Python keyword arguments one to one
    fn new(
        scenario: PathBuf,
        demand: Option<PathBuf>,
        uavs: Option<usize>,
        stations: Option<usize>,
        seed: Option<u64>,
        layout_seed: Option<u64>,
        encoder: &str,
        max_steps: Option<u32>,
        trace_dir: Option<PathBuf>,
        trace_format: Option<&str>,
        meta: &str,
        ego: Option<String>,
        others: Option<String>,
        shield: Option<&str>,
        llm_base_url: Option<String>,
        llm_api_key: Option<String>,
        prompts_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        let shield = shield.map(parse_shield).transpose()?;
        let trace_format = trace_format.map(parse_trace_format).transpose()?;
        let mode = match others {
            Some(others) => EnvMode::Ego { ego, others },
            None if ego.is_some() => {
                return Err(SkylaneError::new_err(
                    "ego= needs others= (rule, sumo, random)",
                ));
            }
            None => EnvMode::Parallel {
                meta: meta.parse::<MetaKind>().map_err(to_py)?,
            },
        };
        let config = EnvConfig {
            scenario,
            demand,
            uavs,
            stations,
            seed,
            layout_seed,
            encoder: encoder.to_string(),
            max_steps,
            trace_dir,
            trace_format,
            mode,
            shield,
            fallbacks: skylane::scenario::Fallbacks {
                llm_base_url,
                llm_api_key,
                prompts_dir,
            },
        };
        Ok(Engine {
            env: Env::new(&config).map_err(to_py)?,
        })
    }

    /// Every UAV the demand can bring.
    #[getter]
    fn possible_agents(&self) -> Vec<String> {
        self.env.possible_agents().to_vec()
    }

    /// The ego UAV's id (ego engines), else `None`.
    #[getter]
    fn ego(&self) -> Option<String> {
        self.env.ego().map(str::to_string)
    }

    /// Length of every observation vector.
    #[getter]
    fn observation_size(&self) -> usize {
        self.env.observation_size()
    }

    /// Each observation feature's `(low, high)` range.
    #[getter]
    fn observation_bounds(&self) -> Vec<(f32, f32)> {
        self.env.observation_bounds()
    }

    /// Decision steps per episode.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.env.scenario().episode.steps
    }

    /// Starts an episode; returns `(agents, done, episode)` as `step` does.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyAny>> {
        let answer = self.env.reset(seed).map_err(to_py)?;
        answer_to_py(py, &answer)
    }

    /// Plays one step with `{agent: action index}`; returns `(agents, done, episode)`:
    /// `agents` a list of `(id, observation bytes, reward, terminated, truncated, info)`,
    /// `episode` the `episodes.csv` row as a dict once `done`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let actions = action_indices(actions)?;
        let answer = self.env.step(&actions).map_err(to_py)?;
        answer_to_py(py, &answer)
    }

    /// The current state as `height x width x 3` RGB bytes.
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let frame = self.env.render(width, height).map_err(to_py)?;
        Ok(PyBytes::new(py, &frame))
    }

    /// Ends the episode in progress and releases SUMO (and libsumo for another env).
    fn close(&mut self) -> PyResult<()> {
        self.env.close().map_err(to_py)
    }
}

/// `{agent: action}` as the engine takes it, every action checked by [`action_index`].
fn action_indices(actions: &Bound<'_, PyDict>) -> PyResult<HashMap<String, usize>> {
    let mut indices = HashMap::with_capacity(actions.len());
    for (agent, action) in actions.iter() {
        let Ok(id) = agent.extract::<String>() else {
            return Err(SkylaneError::new_err(format!(
                "agent {} is not an agent id (a str like 'uav0')",
                shown(&agent)
            )));
        };
        let index = action_index(&id, &action)?;
        indices.insert(id, index);
    }
    Ok(indices)
}

/// The joint-action index `action` stands for, for agent `id`: a Python int or numpy
/// integer in 0..15. A bool (True is not an action, though Python counts it as 1), a float
/// (2.5 would be truncated to 2), a string or anything else is a one-line `SkylaneError`
/// naming the agent and the value.
fn action_index(id: &str, action: &Bound<'_, PyAny>) -> PyResult<usize> {
    let refuse = |why: &str| {
        SkylaneError::new_err(skylane::env::bad_action(id, &shown(action), why).to_string())
    };
    if is_bool(action) {
        return Err(refuse("is a bool, not an action index"));
    }
    // Extracting an integer goes through `__index__`, Python's mark of an integer: int
    // and numpy's integer scalars have it, float and str do not.
    match action.extract::<i64>() {
        Ok(value) => skylane::env::action_index(id, i128::from(value)).map_err(to_py),
        Err(err) if err.is_instance_of::<PyOverflowError>(action.py()) => {
            Err(refuse("is out of range"))
        }
        Err(_) => {
            let kind = action
                .get_type()
                .name()
                .map_or_else(|_| "?".to_string(), |n| n.to_string());
            Err(refuse(&format!("is not an integer (a {kind})")))
        }
    }
}

/// Whether `value` is a Python bool, a numpy bool or a 0-d numpy bool array (dtype kind
/// 'b'), which numpy would still hand out as an index.
fn is_bool(value: &Bound<'_, PyAny>) -> bool {
    value.is_instance_of::<PyBool>()
        || value
            .getattr("dtype")
            .and_then(|dtype| dtype.getattr("kind"))
            .and_then(|kind| kind.extract::<String>())
            .is_ok_and(|kind| kind == "b")
}

/// `value` as Python's `repr` writes it, for error messages.
fn shown(value: &Bound<'_, PyAny>) -> String {
    value
        .repr()
        .map_or_else(|_| "<unprintable>".to_string(), |r| r.to_string())
}

/// `none` or `ttc`, as `--shield` takes them.
fn parse_shield(name: &str) -> PyResult<skylane::scenario::ShieldMode> {
    use skylane::scenario::ShieldMode;
    match name {
        "none" => Ok(ShieldMode::None),
        "ttc" => Ok(ShieldMode::Ttc),
        _ => Err(SkylaneError::new_err(format!(
            "shield='{name}' is not a shield (none, ttc)"
        ))),
    }
}

fn parse_trace_format(name: &str) -> PyResult<skylane::scenario::TraceFormat> {
    name.parse()
        .map_err(|err| SkylaneError::new_err(format!("trace_format: {err}")))
}

fn answer_to_py<'py>(py: Python<'py>, answer: &EnvStep) -> PyResult<Bound<'py, PyAny>> {
    let agents = PyList::empty(py);
    for agent in &answer.agents {
        agents.append(agent_to_py(py, agent)?)?;
    }
    // The row as episodes.csv has it, every field by name.
    let episode = match &answer.episode {
        Some(row) => {
            let text =
                serde_json::to_string(row).map_err(|err| SkylaneError::new_err(err.to_string()))?;
            Some(py.import("json")?.call_method1("loads", (text,))?)
        }
        None => None,
    };
    Ok((agents, answer.done, episode).into_pyobject(py)?.into_any())
}

fn agent_to_py<'py>(py: Python<'py>, agent: &AgentStep) -> PyResult<Bound<'py, PyAny>> {
    let bytes: Vec<u8> = agent
        .observation
        .iter()
        .flat_map(|value| value.to_ne_bytes())
        .collect();
    Ok((
        agent.id.as_str(),
        PyBytes::new(py, &bytes),
        agent.reward,
        agent.terminated,
        agent.truncated,
        info_to_py(py, &agent.info)?,
    )
        .into_pyobject(py)?
        .into_any())
}

fn info_to_py<'py>(py: Python<'py>, info: &AgentInfo) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item(intern!(py, "r_tran"), info.r_tran)?;
    dict.set_item(intern!(py, "r_tele"), info.r_tele)?;
    dict.set_item(intern!(py, "r_meta"), info.r_meta)?;
    dict.set_item(intern!(py, "serving"), info.serving)?;
    dict.set_item(intern!(py, "serving_kind"), info.serving_kind.as_deref())?;
    dict.set_item(intern!(py, "sinr_db"), info.sinr_db)?;
    dict.set_item(intern!(py, "rate_mbps"), info.rate_mbps)?;
    dict.set_item(intern!(py, "wr_mbps"), info.wr_mbps)?;
    dict.set_item(intern!(py, "handover"), info.handover.as_str())?;
    dict.set_item(intern!(py, "position"), info.position.to_vec())?;
    dict.set_item(intern!(py, "speed"), info.speed)?;
    dict.set_item(intern!(py, "lane"), info.lane)?;
    dict.set_item(intern!(py, "invalid"), info.invalid)?;
    dict.set_item(intern!(py, "collided"), info.collided)?;
    dict.set_item(intern!(py, "shield_override"), info.shield_override)?;
    let mask: Vec<i8> = (0..agents::JointAction::COUNT)
        .map(|i| i8::from(info.action_mask & (1 << i) != 0))
        .collect();
    dict.set_item(intern!(py, "action_mask"), mask)?;
    Ok(dict)
}

/// The 15 joint actions in index order, as `(transport, telecom)` names.
fn action_names() -> Vec<(String, String)> {
    (0..agents::JointAction::COUNT)
        .map(|index| {
            let action = agents::JointAction::from_index(index);
            (action.transport.to_string(), action.telecom.to_string())
        })
        .collect()
}

#[pymodule]
fn _native(module: &Bound<'_, PyModule>) -> PyResult<()> {
    // skylane's Python calls (libsumo) go through this very interpreter.
    bridge::ensure_interpreter().map_err(|err| SkylaneError::new_err(err.to_string()))?;
    module.add_class::<Engine>()?;
    module.add("SkylaneError", module.py().get_type::<SkylaneError>())?;
    module.add("ACTIONS", action_names())?;
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
