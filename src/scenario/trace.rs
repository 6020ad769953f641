//! `[trace]`: the format a run's trace files are written in. `--trace-format` and the
//! Python envs' `trace_format=` override it.

use serde::{Deserialize, Serialize};

/// The file format of `steps`, `haps`, `episodes` and `decisions`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TraceFormat {
    /// `NAME.csv`, one text file per trace, durable step by step.
    #[default]
    Csv,
    /// `NAME.parquet/`, a directory of one Parquet part per episode, durable episode by
    /// episode (`src/trace/parquet.rs`).
    Parquet,
}

impl TraceFormat {
    /// Every format, as `--trace-format` spells them.
    pub const NAMES: [&'static str; 2] = ["csv", "parquet"];

    /// The format's name, which is also its files' extension.
    pub fn name(self) -> &'static str {
        match self {
            TraceFormat::Csv => "csv",
            TraceFormat::Parquet => "parquet",
        }
    }
}

impl std::fmt::Display for TraceFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for TraceFormat {
    type Err = anyhow::Error;

    fn from_str(text: &str) -> anyhow::Result<TraceFormat> {
        match text {
            "csv" => Ok(TraceFormat::Csv),
            "parquet" => Ok(TraceFormat::Parquet),
            other => anyhow::bail!(
                "'{other}' is not a trace format (one of: {})",
                TraceFormat::NAMES.join(", ")
            ),
        }
    }
}

/// `[trace]`: how the run's rows are written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TraceSection {
    /// `csv` (the default) or `parquet`.
    pub format: TraceFormat,
}

impl TraceSection {
    /// Whether the section holds only defaults: it is then left out of run.json and of an
    /// evaluation's recorded cell settings, which stay as they were before it existed.
    pub fn is_default(&self) -> bool {
        *self == TraceSection::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_name_is_refused_naming_the_formats() {
        let err = "xml".parse::<TraceFormat>().unwrap_err().to_string();
        assert_eq!(err, "'xml' is not a trace format (one of: csv, parquet)");
        assert_eq!(
            "parquet".parse::<TraceFormat>().unwrap(),
            TraceFormat::Parquet
        );
    }

    #[test]
    fn the_section_reads_from_toml() {
        let section: TraceSection = toml::from_str("format = \"parquet\"").unwrap();
        assert_eq!(section.format, TraceFormat::Parquet);
        let err = toml::from_str::<TraceSection>("format = \"xml\"").unwrap_err();
        assert!(err.to_string().contains("`csv`"), "{err}");
    }
}
