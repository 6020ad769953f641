//! What an episode adds up to: the accumulator behind `episodes.csv`.

use serde::Serialize;

use super::rows::EpisodeRow;
use crate::scenario::ShieldMode;

/// Why an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// It ran the scenario's `episode.steps`.
    StepLimit,
    /// A collision ended it (`end_on_collision = "any"`).
    Collision,
    /// Every UAV collided (`end_on_collision = "all"`).
    AllCollided,
    /// No controlled UAV was left flying.
    NoUavs,
}

/// One UAV's contribution to the step's totals.
#[derive(Clone, Copy, Debug)]
pub struct UavTally {
    /// Speed after the step (m/s).
    pub speed: f64,
    /// Transport reward, eq. 14.
    pub r_tran: f64,
    /// Telecom reward, eq. 15.
    pub r_tele: f64,
    /// The transport action could not take effect.
    pub invalid: bool,
    /// Handover made this step.
    pub handover: channel::HandoverKind,
    /// The safety shield changed its action.
    pub shield_override: bool,
    /// Even the shield's brake was predicted to collide.
    pub shield_unavoidable: bool,
}

/// Running sums of one episode, turned into its [`EpisodeRow`] at the end.
#[derive(Debug)]
pub struct EpisodeStats {
    row: EpisodeRow,
    speed_sum: f64,
    speed_count: usize,
    llm_latencies_ms: Vec<f64>,
}

impl EpisodeStats {
    /// Empty sums for episode `episode` of `policy`; `reset_s` is the time SUMO took to start.
    pub fn new(episode: u64, seed: u64, policy: &str, shield: ShieldMode, reset_s: f64) -> Self {
        Self {
            row: EpisodeRow {
                episode,
                seed,
                policy: policy.to_string(),
                uavs: 0,
                steps: 0,
                uav_steps: 0,
                end_reason: EndReason::StepLimit,
                total_reward: 0.0,
                transport_reward: 0.0,
                telecom_reward: 0.0,
                meta_return: 0.0,
                mean_speed: 0.0,
                collisions: 0,
                collided_uavs: 0,
                collision_rate: 0.0,
                collision_episode: false,
                lane_changes: 0,
                invalid_actions: 0,
                horizontal_handovers: 0,
                vertical_handovers: 0,
                llm_decisions: 0,
                llm_fallbacks: 0,
                llm_p50_ms: None,
                llm_p95_ms: None,
                reset_s,
                wall_s: 0.0,
                shield,
                shield_overrides: 0,
                shield_override_rate: 0.0,
                shield_unavoidable: 0,
            },
            speed_sum: 0.0,
            speed_count: 0,
            llm_latencies_ms: Vec::new(),
        }
    }

    /// Counts one LLM decision.
    pub fn add_llm_decision(&mut self, latency_ms: f64, fell_back: bool) {
        self.llm_latencies_ms.push(latency_ms);
        self.row.llm_decisions += 1;
        self.row.llm_fallbacks += usize::from(fell_back);
    }

    /// Adds one finished step: its UAVs in decision order, and the HAPS reward.
    pub fn add_step(&mut self, step: u32, uavs: &[UavTally], r_meta: f64) {
        let (mut tran_sum, mut tele_sum) = (0.0, 0.0);
        for uav in uavs {
            tran_sum += uav.r_tran;
            tele_sum += uav.r_tele;
            self.speed_sum += uav.speed;
            self.speed_count += 1;
            self.row.invalid_actions += u32::from(uav.invalid);
            self.row.shield_overrides += u32::from(uav.shield_override);
            self.row.shield_unavoidable += u32::from(uav.shield_unavoidable);
            match uav.handover {
                channel::HandoverKind::Horizontal => self.row.horizontal_handovers += 1,
                channel::HandoverKind::Vertical => self.row.vertical_handovers += 1,
                channel::HandoverKind::None => {}
            }
        }
        // The episode's reward sums, over steps, the mean over UAVs (the paper's per-UAV
        // average), so densities compare on one scale.
        let count = uavs.len() as f64;
        self.row.transport_reward += tran_sum / count;
        self.row.telecom_reward += tele_sum / count;
        self.row.meta_return += r_meta;
        self.row.steps = step + 1;
    }

    /// Records why the episode ended (a step limit unless said otherwise).
    pub fn end(&mut self, reason: EndReason) {
        self.row.end_reason = reason;
    }

    /// The episode's row, from the sums and the swarm's final counts.
    pub fn finish(mut self, swarm: &super::swarm::Swarm, wall_s: f64) -> EpisodeRow {
        let row = &mut self.row;
        row.uavs = swarm.len();
        row.total_reward = row.transport_reward + row.telecom_reward;
        row.mean_speed = if self.speed_count > 0 {
            self.speed_sum / self.speed_count as f64
        } else {
            0.0
        };
        row.collisions = swarm.collisions();
        row.collided_uavs = swarm.collided_total();
        row.collision_rate = swarm.collided_total() as f64 / swarm.len().max(1) as f64;
        row.collision_episode = swarm.collisions() > 0;
        row.uav_steps = self.speed_count as u32;
        row.lane_changes = swarm.lane_change_requests();
        row.shield_override_rate = f64::from(row.shield_overrides) / self.speed_count.max(1) as f64;
        self.llm_latencies_ms.sort_by(f64::total_cmp);
        row.llm_p50_ms = agents::percentile(&self.llm_latencies_ms, 0.50);
        row.llm_p95_ms = agents::percentile(&self.llm_latencies_ms, 0.95);
        row.wall_s = wall_s;
        self.row
    }
}
