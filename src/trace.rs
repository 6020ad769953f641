//! CSV traces written during a run. Every row is flushed at the end of its step, so a
//! killed run leaves only complete rows.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use agents::{ActionMask, HapsCommand, TelecomAction, TransportAction};
use anyhow::Context;
use channel::{HandoverKind, StationKind};
use serde::{Serialize, Serializer};

use crate::scenario::ShieldMode;
use crate::sim::EndReason;
use crate::sim::shield::Override;

/// Writes a value as its `Display` text, the form the traces have always used.
fn display<T: std::fmt::Display, S: Serializer>(value: &T, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(value)
}

/// Writes `Some` as its `Display` text and `None` as an empty field.
fn display_or_empty<T: std::fmt::Display, S: Serializer>(
    value: &Option<T>,
    s: S,
) -> Result<S::Ok, S::Error> {
    match value {
        Some(value) => s.collect_str(value),
        None => s.serialize_str(""),
    }
}

/// One UAV over one decision step (`steps.csv`): state after the step, the action that
/// led there, and the radio and rewards of the step.
#[derive(Debug, Serialize)]
pub struct StepRow<'a> {
    /// Episode index.
    pub episode: u64,
    /// Decision step within the episode.
    pub step: u32,
    /// SUMO time at the end of the step (s).
    pub sim_time: f64,
    /// SUMO vehicle id.
    pub uav: &'a str,
    /// Position x (m).
    pub x: f64,
    /// Position y (m).
    pub y: f64,
    /// Altitude (m).
    pub z: f64,
    /// Lane index.
    pub lane: i32,
    /// Speed (m/s).
    pub speed: f64,
    /// Target speed after the action (m/s).
    pub target_speed: f64,
    /// Transport action.
    #[serde(serialize_with = "display")]
    pub action: TransportAction,
    /// Telecom action.
    #[serde(serialize_with = "display")]
    pub telecom: TelecomAction,
    /// The transport action could not take effect (lane change at the outermost lane,
    /// FASTER at the top level, SLOWER at the bottom).
    pub invalid: bool,
    /// The UAV collided during the step (and was removed).
    pub collided: bool,
    /// Serving station id, empty in outage.
    pub serving: Option<usize>,
    /// Kind of the serving station, empty in outage.
    #[serde(serialize_with = "display_or_empty")]
    pub serving_kind: Option<StationKind>,
    /// SINR (dB) on the serving link.
    pub sinr_db: f64,
    /// Rate (Mbps).
    pub rate_mbps: f64,
    /// Weighted rate WR (Mbps), seed paper eq. 12.
    pub wr_mbps: f64,
    /// Handover this step: none, horizontal or vertical.
    #[serde(serialize_with = "display")]
    pub handover: HandoverKind,
    /// Transport reward, eq. 14.
    pub r_tran: f64,
    /// Telecom reward, eq. 15.
    pub r_tele: f64,
    /// The transport actions the safety shield allowed (`LIRFS`, `-` where masked).
    #[serde(serialize_with = "display")]
    pub shield_mask: ActionMask,
    /// The transport action the policy chose; `action` is what SUMO was told.
    #[serde(serialize_with = "display")]
    pub shield_chosen: TransportAction,
    /// What the shield did: none, substituted or brake.
    #[serde(serialize_with = "display")]
    pub shield_override: Override,
    /// Even the shield's emergency brake was predicted to collide.
    pub shield_unavoidable: bool,
}

/// The HAPS over one decision step (`haps.csv`).
#[derive(Debug, Serialize)]
pub struct HapsRow<'a> {
    /// Episode index.
    pub episode: u64,
    /// Decision step.
    pub step: u32,
    /// SUMO time at the end of the step (s).
    pub sim_time: f64,
    /// Load B_t (Mbps).
    pub load_mbps: f64,
    /// Capacity C (Mbps).
    pub capacity_mbps: f64,
    /// B_t > C.
    pub saturated: bool,
    /// UAVs attached to the HAPS.
    pub attached: usize,
    /// Meta action applied this step.
    #[serde(serialize_with = "display")]
    pub meta_action: &'a HapsCommand,
    /// Handovers the meta action enforced.
    pub enforced_handovers: u32,
    /// HAPS reward, eq. 13.
    pub r_meta: f64,
}

/// One episode (`episodes.csv`).
#[derive(Clone, Debug, Serialize)]
pub struct EpisodeRow {
    /// Episode index.
    pub episode: u64,
    /// Seed of SUMO and the policy for this episode.
    pub seed: u64,
    /// Policy name.
    pub policy: String,
    /// UAVs that took part.
    pub uavs: usize,
    /// Decision steps run.
    pub steps: u32,
    /// Why the episode ended: step_limit, collision, all_collided or no_uavs.
    pub end_reason: EndReason,
    /// Sum over steps of the mean over UAVs of r_tran + r_tele.
    pub total_reward: f64,
    /// Same sum for r_tran alone.
    pub transport_reward: f64,
    /// Same sum for r_tele alone.
    pub telecom_reward: f64,
    /// Sum of r_meta over steps.
    pub meta_return: f64,
    /// Mean speed over all UAV-steps (m/s).
    pub mean_speed: f64,
    /// Collision events.
    pub collisions: usize,
    /// UAVs that collided.
    pub collided_uavs: usize,
    /// collided_uavs / uavs.
    pub collision_rate: f64,
    /// Lane changes requested inside the road (LANE_LEFT/LANE_RIGHT that had a lane to
    /// go to); with the controlled UAVs' lane-change safety off, SUMO carries each out.
    pub lane_changes: u32,
    /// Actions that could not take effect.
    pub invalid_actions: u32,
    /// Handovers between two terrestrial stations.
    pub horizontal_handovers: u32,
    /// Handovers between a terrestrial station and the HAPS.
    pub vertical_handovers: u32,
    /// LLM decisions made (UAV and meta).
    pub llm_decisions: usize,
    /// LLM decisions that fell back to the safe default.
    pub llm_fallbacks: usize,
    /// Median LLM decision latency (ms); empty without LLM decisions.
    pub llm_p50_ms: Option<f64>,
    /// 95th-percentile LLM decision latency (ms).
    pub llm_p95_ms: Option<f64>,
    /// Time to (re)start SUMO for the episode (s).
    pub reset_s: f64,
    /// Wall time of the episode, reset included (s).
    pub wall_s: f64,
    /// The safety shield the episode ran under.
    #[serde(serialize_with = "display")]
    pub shield: ShieldMode,
    /// UAV-steps whose action the shield changed.
    pub shield_overrides: u32,
    /// shield_overrides / UAV-steps.
    pub shield_override_rate: f64,
    /// UAV-steps where even the shield's brake was predicted to collide.
    pub shield_unavoidable: u32,
}

/// Where an LLM decision was made; `decisions.csv` is this followed by the
/// [`agents::DecisionRecord`] fields.
#[derive(Debug, Serialize)]
struct DecisionAt {
    /// Episode index.
    episode: u64,
    /// Decision step.
    step: u32,
}

/// One training episode (`train.csv`): the learning curve.
#[derive(Clone, Debug, Serialize)]
pub struct TrainRow {
    /// Policy name.
    pub policy: String,
    /// Episode index, counting from the first episode the policy ever trained.
    pub episode: u64,
    /// Seed of the episode.
    pub seed: u64,
    /// Sum over steps of the mean over UAVs of r_tran + r_tele.
    pub total_reward: f64,
    /// Transport part of the total.
    pub transport_reward: f64,
    /// Telecom part of the total.
    pub telecom_reward: f64,
    /// Sum of r_meta over steps.
    pub meta_reward: f64,
    /// Decision steps run.
    pub steps: u32,
    /// Collision events.
    pub collisions: usize,
    /// collided UAVs / UAVs.
    pub collision_rate: f64,
    /// Exploration rate after the episode.
    pub epsilon: f64,
    /// Gradient updates so far.
    pub updates: u64,
    /// Experiences collected so far: replay transitions, or memory entries for `llm-llm`.
    pub transitions: u64,
    /// Wall time of the episode, learning included (s).
    pub wall_s: f64,
}

/// Where a trace's rows go: its file, or nowhere ([`Traces::discard`]).
type Sink = Box<dyn Write + Send>;

/// The CSV traces of a run directory (`steps.csv`, `haps.csv`, `episodes.csv`,
/// `decisions.csv`) and the optional raw LLM log `llm.jsonl`.
pub struct Traces {
    steps: csv::Writer<Sink>,
    haps: csv::Writer<Sink>,
    episodes: csv::Writer<Sink>,
    decisions: csv::Writer<Sink>,
    llm_log: Option<std::io::BufWriter<File>>,
}

/// Creates `dir` if needed and checks that it can be written, with a one-line error.
pub fn prepare_out_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory '{}'", dir.display()))?;
    let probe = dir.join(".skylane-write-test");
    std::fs::write(&probe, b"")
        .with_context(|| format!("output directory '{}' is not writable", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// Opens a CSV trace for writing; with `append`, rows go after the existing ones and the
/// header is written only if the file is new or empty.
pub fn open_csv(path: &Path, append: bool) -> anyhow::Result<csv::Writer<File>> {
    let (file, header) = open_for_rows(path, append)?;
    Ok(csv::WriterBuilder::new()
        .has_headers(header)
        .from_writer(file))
}

/// Opens a trace file; returns it and whether it needs a header (it has no rows yet).
fn open_for_rows(path: &Path, append: bool) -> anyhow::Result<(File, bool)> {
    let has_rows = append
        && std::fs::metadata(path)
            .map(|m| m.len() > 0)
            .unwrap_or(false);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .append(append)
        .truncate(!append)
        .open(path)
        .with_context(|| format!("cannot create '{}'", path.display()))?;
    Ok((file, !has_rows))
}

fn open(dir: &Path, name: &str, append: bool) -> anyhow::Result<csv::Writer<Sink>> {
    let path: PathBuf = dir.join(name);
    let (file, header) = open_for_rows(&path, append)?;
    Ok(csv::WriterBuilder::new()
        .has_headers(header)
        .from_writer(Box::new(WholeRows::new(file)) as Sink))
}

/// A trace file that receives its bytes only on `flush`, in one write. The csv writer
/// empties its own 8 KiB buffer whenever it fills, which at 40 UAVs is mid-step and
/// mid-row: a kill before the step's flush then left half a row on disk.
struct WholeRows {
    file: File,
    pending: Vec<u8>,
}

impl WholeRows {
    fn new(file: File) -> WholeRows {
        WholeRows {
            file,
            pending: Vec::new(),
        }
    }
}

impl Write for WholeRows {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.pending.extend_from_slice(bytes);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.write_all(&self.pending)?;
        self.pending.clear();
        self.file.flush()
    }
}

fn discarding() -> csv::Writer<Sink> {
    csv::Writer::from_writer(Box::new(std::io::sink()) as Sink)
}

impl Traces {
    /// Opens `steps.csv`, `haps.csv`, `episodes.csv` and `decisions.csv` in `dir`,
    /// replacing old ones.
    pub fn create(dir: &Path) -> anyhow::Result<Traces> {
        Self::open(dir, false)
    }

    /// Opens the four traces, appending to existing ones when `append` (resumed training).
    pub fn open(dir: &Path, append: bool) -> anyhow::Result<Traces> {
        Ok(Traces {
            steps: open(dir, "steps.csv", append)?,
            haps: open(dir, "haps.csv", append)?,
            episodes: open(dir, "episodes.csv", append)?,
            decisions: open(dir, "decisions.csv", append)?,
            llm_log: None,
        })
    }

    /// Traces that write nothing, for a driver that wants the rewards but no files (a
    /// Python env without `trace_dir`).
    pub fn discard() -> Traces {
        Traces {
            steps: discarding(),
            haps: discarding(),
            episodes: discarding(),
            decisions: discarding(),
            llm_log: None,
        }
    }

    /// Also writes every raw LLM request and reply to `llm.jsonl` in `dir`.
    pub fn with_llm_log(mut self, dir: &Path, append: bool) -> anyhow::Result<Traces> {
        let path = dir.join("llm.jsonl");
        let file = std::fs::OpenOptions::new()
            .create(true)
            .write(true)
            .append(append)
            .truncate(!append)
            .open(&path)
            .with_context(|| format!("cannot create '{}'", path.display()))?;
        self.llm_log = Some(std::io::BufWriter::new(file));
        Ok(self)
    }

    /// Queues one LLM decision, and its raw exchange when `llm.jsonl` is on.
    pub fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        self.decisions
            .serialize((DecisionAt { episode, step }, record))
            .context("cannot write decisions.csv")?;
        if let (Some(log), Some(raw)) = (self.llm_log.as_mut(), record.raw.as_ref()) {
            let line = serde_json::json!({
                "episode": episode,
                "step": step,
                "level": record.level,
                "uav": record.uav,
                "request": {"system": raw.system, "user": raw.user},
                "reply": raw.reply,
                "action": record.action,
                "fell_back": record.fell_back,
                "reason": record.reason,
            });
            writeln!(log, "{line}").context("cannot write llm.jsonl")?;
        }
        Ok(())
    }

    /// Queues one UAV row.
    pub fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
        self.steps.serialize(row).context("cannot write steps.csv")
    }

    /// Queues one HAPS row.
    pub fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()> {
        self.haps.serialize(row).context("cannot write haps.csv")
    }

    /// Writes and flushes one episode row.
    pub fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
        self.episodes
            .serialize(row)
            .context("cannot write episodes.csv")?;
        self.episodes.flush().context("cannot write episodes.csv")
    }

    /// Flushes the rows of the step just finished.
    pub fn end_step(&mut self) -> anyhow::Result<()> {
        self.steps.flush().context("cannot write steps.csv")?;
        self.haps.flush().context("cannot write haps.csv")?;
        self.decisions
            .flush()
            .context("cannot write decisions.csv")?;
        if let Some(log) = self.llm_log.as_mut() {
            log.flush().context("cannot write llm.jsonl")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_larger_than_the_csv_buffer_reaches_the_file_only_whole() {
        let dir = tempfile::tempdir().unwrap();
        let mut writer = open(dir.path(), "rows.csv", false).unwrap();
        let row = ["x".repeat(300), "y".repeat(300)];
        for _ in 0..100 {
            writer.write_record(&row).unwrap(); // 60 kB, several csv buffers
        }
        let path = dir.path().join("rows.csv");
        assert_eq!(
            std::fs::metadata(&path).unwrap().len(),
            0,
            "rows before the flush"
        );
        writer.flush().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 100);
        assert!(text.ends_with('\n'));
    }
}
