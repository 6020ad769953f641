//! The CLI's side of configuration: the environment's stand-ins for scenario keys (read
//! here and nowhere else) and the flags turned into the library's overrides, with
//! errors that name the flags. The resolution itself is [`crate::session::resolve`].

use std::path::{Path, PathBuf};

use super::args::{LlmArgs, ScenarioArgs};
use crate::scenario::{Fallbacks, Scenario, TraceFormat};
use crate::session::{
    API_KEY_VAR, BASE_URL_VAR, OverrideError, PROMPTS_DIR_VAR, Resolved, ScenarioOverrides,
    load_scenario,
};

/// The environment's stand-ins for scenario keys a file leaves out; empty variables
/// count as unset.
pub fn env_fallbacks() -> Fallbacks {
    fallbacks_from(|name| std::env::var(name).ok())
}

/// [`env_fallbacks`] over any variable lookup (for tests).
pub fn fallbacks_from(var: impl Fn(&str) -> Option<String>) -> Fallbacks {
    let nonempty = |name: &str| var(name).filter(|value| !value.trim().is_empty());
    Fallbacks {
        llm_base_url: nonempty(BASE_URL_VAR),
        llm_api_key: nonempty(API_KEY_VAR),
        prompts_dir: var(PROMPTS_DIR_VAR)
            .filter(|value| !value.is_empty())
            .map(PathBuf::from),
    }
}

/// Loads and validates a scenario with the environment's fallbacks and no overrides.
pub fn load(path: &Path) -> anyhow::Result<Scenario> {
    load_scenario(path, &env_fallbacks())
}

impl ScenarioArgs {
    /// The overrides these flags make; a bad `--trace-format` is refused in one line.
    pub fn overrides(&self) -> anyhow::Result<ScenarioOverrides> {
        Ok(ScenarioOverrides {
            demand: self.demand.clone(),
            uavs: self.uavs,
            seed: self.seed,
            layout_seed: self.layout_seed,
            stations: self.stations,
            shield: self.shield.map(Into::into),
            trace_format: trace_format(self.trace_format.as_deref())?,
        })
    }

    /// The scenario as `run` and `train` use it: file, environment, these overrides and
    /// the LLM flags, in that order of increasing precedence.
    pub fn resolve(&self, llm: &LlmArgs) -> anyhow::Result<Resolved> {
        Resolved::from_file(
            &self.scenario,
            &env_fallbacks(),
            &self.overrides()?,
            &llm.overrides()?,
        )
        .map_err(name_the_flag)
    }
}

/// `--trace-format`, parsed here rather than by clap, whose refusals run to several lines.
pub fn trace_format(flag: Option<&str>) -> anyhow::Result<Option<TraceFormat>> {
    flag.map(|text| {
        text.parse::<TraceFormat>()
            .map_err(|err| anyhow::anyhow!("--trace-format: {err}"))
    })
    .transpose()
}

/// An override's error as the flag that made it.
fn name_the_flag(err: anyhow::Error) -> anyhow::Error {
    match err.downcast::<OverrideError>() {
        Ok(OverrideError::MissingDemand(demand)) => {
            anyhow::anyhow!("--demand '{}' does not exist", demand.display())
        }
        Ok(OverrideError::Stations { count, source }) => {
            anyhow::anyhow!("--stations {count}: {source}")
        }
        Ok(OverrideError::DemandAndUavs { .. }) => {
            anyhow::anyhow!(
                "--demand names a demand file and --uavs asks for generated demand; give one"
            )
        }
        Ok(OverrideError::NoUavs) => anyhow::anyhow!("--uavs must be at least 1"),
        Ok(other) => other.into(),
        Err(err) => err,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let pairs: Vec<(String, String)> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |name| {
            pairs
                .iter()
                .find(|(k, _)| k == name)
                .map(|(_, v)| v.clone())
        }
    }

    fn scenario_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo-scenarios/aerial-highway")
    }

    #[test]
    fn empty_variables_count_as_unset() {
        let fallbacks = fallbacks_from(env(&[(BASE_URL_VAR, " "), (PROMPTS_DIR_VAR, "")]));
        assert!(fallbacks.llm_base_url.is_none());
        assert!(fallbacks.llm_api_key.is_none());
        assert!(fallbacks.prompts_dir.is_none());
    }

    #[test]
    fn flag_beats_file_beats_environment_beats_default() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("scenario.toml");
        let original = std::fs::read_to_string(scenario_dir().join("scenario.toml")).unwrap();
        let config = scenario_dir().join("aerial-highway.sumocfg");
        let text = original.replace(
            "config = \"aerial-highway.sumocfg\"",
            &format!("config = {:?}", config.display().to_string()),
        );
        let fallbacks = fallbacks_from(env(&[
            (BASE_URL_VAR, "http://env:1/v1"),
            (API_KEY_VAR, "sk-env"),
            (PROMPTS_DIR_VAR, "/env/prompts"),
        ]));
        std::fs::write(&file, &text).unwrap();
        let from_env = crate::session::read_scenario(&file, &fallbacks).unwrap();
        let client = &from_env.agents.llm.client;
        assert_eq!(client.base_url, "http://env:1/v1");
        assert_eq!(client.api_key.as_deref(), Some("sk-env"));
        assert_eq!(
            from_env.agents.llm.prompts.dir,
            PathBuf::from("/env/prompts")
        );

        let pure = crate::session::read_scenario(&file, &Fallbacks::default()).unwrap();
        assert_eq!(
            pure.agents.llm.client.base_url,
            agents::llm::config::DEFAULT_BASE_URL
        );
        assert_eq!(
            pure.agents.llm.prompts.dir,
            agents::llm::prompt::default_prompts_dir()
        );

        let in_file = format!(
            "{text}\n[agents.llm.client]\nbase_url = \"http://file:2/v1\"\napi_key = \"sk-file\"\n\n[agents.llm.prompts]\ndir = \"/file/prompts\"\n"
        );
        std::fs::write(&file, in_file).unwrap();
        let mut from_file = crate::session::read_scenario(&file, &fallbacks).unwrap();
        let client = &from_file.agents.llm.client;
        assert_eq!(client.base_url, "http://file:2/v1");
        assert_eq!(client.api_key.as_deref(), Some("sk-file"));
        assert_eq!(
            from_file.agents.llm.prompts.dir,
            PathBuf::from("/file/prompts")
        );

        let flags = LlmArgs {
            llm_base_url: Some("http://flag:3/v1".into()),
            ..LlmArgs::default()
        };
        flags.apply(&mut from_file).unwrap();
        assert_eq!(from_file.agents.llm.client.base_url, "http://flag:3/v1");
    }
}
