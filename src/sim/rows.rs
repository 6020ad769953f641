//! The rows the pipeline records, one schema for every trace format: a UAV's step
//! (`steps`), the HAPS's step (`haps`) and an episode (`episodes`). A [`super::TraceSink`]
//! writes them; enums serialise as their `Display` text.

use std::borrow::Cow;

use agents::{ActionMask, HapsCommand, TelecomAction, TransportAction};
use channel::{HandoverKind, StationKind};
use serde::{Serialize, Serializer};

use super::EndReason;
use super::shield::Override;
use crate::scenario::ShieldMode;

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
    /// SUMO vehicle id (borrowed from the swarm, owned once handed to a writer thread).
    pub uav: Cow<'a, str>,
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

impl StepRow<'_> {
    /// The same row owning its id, for a writer on another thread.
    pub fn to_owned_row(&self) -> StepRow<'static> {
        StepRow {
            episode: self.episode,
            step: self.step,
            sim_time: self.sim_time,
            uav: Cow::Owned(self.uav.clone().into_owned()),
            x: self.x,
            y: self.y,
            z: self.z,
            lane: self.lane,
            speed: self.speed,
            target_speed: self.target_speed,
            action: self.action,
            telecom: self.telecom,
            invalid: self.invalid,
            collided: self.collided,
            serving: self.serving,
            serving_kind: self.serving_kind,
            sinr_db: self.sinr_db,
            rate_mbps: self.rate_mbps,
            wr_mbps: self.wr_mbps,
            handover: self.handover,
            r_tran: self.r_tran,
            r_tele: self.r_tele,
            shield_mask: self.shield_mask,
            shield_chosen: self.shield_chosen,
            shield_override: self.shield_override,
            shield_unavoidable: self.shield_unavoidable,
        }
    }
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
    pub meta_action: Cow<'a, HapsCommand>,
    /// Handovers the meta action enforced.
    pub enforced_handovers: u32,
    /// HAPS reward, eq. 13.
    pub r_meta: f64,
}

impl HapsRow<'_> {
    /// The same row owning its meta action, for a writer on another thread.
    pub fn to_owned_row(&self) -> HapsRow<'static> {
        HapsRow {
            episode: self.episode,
            step: self.step,
            sim_time: self.sim_time,
            load_mbps: self.load_mbps,
            capacity_mbps: self.capacity_mbps,
            saturated: self.saturated,
            attached: self.attached,
            meta_action: Cow::Owned(self.meta_action.clone().into_owned()),
            enforced_handovers: self.enforced_handovers,
            r_meta: self.r_meta,
        }
    }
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
    /// UAV-steps: one per UAV per decision step it took part in (steps.csv's rows).
    pub uav_steps: u32,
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
    /// collided_uavs / uavs: per UAV, so under `end_on_collision = "any"` one pairwise
    /// crash scores 2 / UAVs whatever the density.
    pub collision_rate: f64,
    /// Whether any UAV collided: its mean over episodes is the episode-level collision
    /// rate, the fraction of episodes with a collision.
    pub collision_episode: bool,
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
