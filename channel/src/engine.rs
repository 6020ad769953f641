//! The per-episode radio engine: link budgets, HAPS commands, association, handovers.
//! The modelling choices are listed in the crate docs.

use std::collections::HashMap;

use nalgebra::Point3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::assoc::{Candidate, HandoverKind, HapsCommand, TelecomAction, choose, weighted_rate};
use crate::config::ChannelConfig;
use crate::error::ChannelError;
use crate::haps::HapsLink;
use crate::ids::UavKey;
use crate::link::LinkBudget;
use crate::station::{Station, StationKind, validate_stations};
use crate::units;

/// ChaCha stream for fading draws, kept apart from the layout's stream 0 under the same seed.
const FADING_STREAM: u64 = 1;

/// Per-UAV input each step. `key` is a stable per-episode UAV index chosen by the caller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavRadioInput {
    /// Stable per-episode UAV id; keys must be unique within a step.
    pub key: UavKey,
    /// UAV position in metres (z = altitude).
    pub position: Point3<f64>,
    /// The UAV's station-selection action this step.
    pub telecom: TelecomAction,
}

/// One UAV's radio outcome for a step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UavRadio {
    /// The input's key.
    pub key: UavKey,
    /// Serving station id, `None` in outage.
    pub serving: Option<usize>,
    /// Kind of the serving station.
    pub serving_kind: Option<StationKind>,
    /// SINR of the serving TBS link, or SNR of the HAPS link at the UAV's share b; −∞ in outage.
    pub sinr_db: f64,
    /// Rate in Mbps: full-band Shannon rate on a TBS, eq. 11 with b on the HAPS, 0 in outage.
    pub rate_mbps: f64,
    /// Weighted rate (eq. 12) with the final station loads and this step's μ; 0 in outage.
    pub wr_mbps: f64,
    /// Handover made this step.
    pub handover: HandoverKind,
    /// TBS in range (P ≥ threshold) whose rate meets the target rate.
    pub n_r: u32,
    /// 1 while the HAPS is open to this UAV (not offloaded, room under quota) and meets the target rate.
    pub n_h: u32,
    /// Horizontal handovers so far this episode.
    pub horizontal_handovers: u32,
    /// Vertical handovers so far this episode.
    pub vertical_handovers: u32,
    /// Empirical handover probability ξ: handovers / steps this UAV has been present.
    pub xi: f64,
    /// Barred from the HAPS by an Offload until a Recall.
    pub offloaded: bool,
}

/// The HAPS after a step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HapsState {
    /// Load B_t: sum of the attached UAVs' rates, Mbps.
    pub load_mbps: f64,
    /// Capacity C, Mbps.
    pub capacity_mbps: f64,
    /// B_t > C.
    pub saturated: bool,
    /// Keys of the attached UAVs, ascending.
    pub attached: Vec<UavKey>,
    /// UAVs moved off (Offload) or onto (Recall) the HAPS by this step's command.
    pub enforced_handovers: u32,
    /// The command as applied: ids present this step, ascending, without duplicates.
    pub command: HapsCommand,
    /// ΣWR over all UAVs this step (the network throughput of eq. 13), Mbps.
    pub sum_wr_mbps: f64,
}

/// Everything one step produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RadioStep {
    /// One entry per input UAV, same order as the input.
    pub uavs: Vec<UavRadio>,
    /// HAPS state after association.
    pub haps: HapsState,
}

/// One UAV × station link budget for the probe; HAPS rows use b = 1, p = 1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkRow {
    /// UAV name from the positions file.
    pub uav: String,
    /// Station id.
    pub station: usize,
    /// Station kind.
    pub kind: StationKind,
    /// 3D distance, metres.
    pub distance_m: f64,
    /// Elevation of the UAV seen from the station, degrees, positive upward (so negative for the HAPS).
    pub elevation_deg: f64,
    /// Station gain toward the UAV (best sector + array) or G_H, dBi.
    pub gain_dbi: f64,
    /// LoS probability; 1 for the HAPS.
    pub p_los: f64,
    /// Mean path loss (eq. 7), or free-space loss for the HAPS, dB.
    pub path_loss_db: f64,
    /// Received power at the UAV (TBS) or at the HAPS (uplink, fading included), dBm.
    pub rx_power_dbm: f64,
    /// SINR (TBS, eq. 9) or SNR (HAPS, b = 1), dB.
    pub sinr_db: f64,
    /// Rate at full bandwidth, Mbps.
    pub rate_mbps: f64,
}

/// What the engine remembers about a UAV between steps.
#[derive(Debug, Clone, Default)]
struct UavState {
    serving: Option<usize>,
    offloaded: bool,
    horizontal: u32,
    vertical: u32,
    steps: u32,
    seen_at: u64,
}

/// Reused per-step buffers, indexed by input position.
#[derive(Debug, Clone, Default)]
struct Scratch {
    order: Vec<usize>,
    positions: Vec<Point3<f64>>,
    haps_snr: Vec<f64>,
    haps_rate: Vec<f64>,
    prev: Vec<Option<usize>>,
    assign: Vec<Option<usize>>,
    offloaded: Vec<bool>,
    pinned: Vec<bool>,
    counts: Vec<u32>,
    on_haps: Vec<usize>,
    cands: Vec<Candidate>,
    ids: Vec<UavKey>,
}

/// Stateful per-episode engine: remembers each UAV's serving station, offload flag and handover
/// counts. UAV keys missing from a step's input are forgotten.
#[derive(Debug, Clone)]
pub struct RadioEngine {
    cfg: ChannelConfig,
    stations: Vec<Station>,
    links: LinkBudget,
    haps: HapsLink,
    rng: ChaCha8Rng,
    fading: bool,
    states: HashMap<UavKey, UavState>,
    step_index: u64,
    s: Scratch,
}

fn fading_rng(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(FADING_STREAM);
    rng
}

impl RadioEngine {
    /// Validates the config and station list (TBS first, the HAPS last) and precomputes link constants.
    pub fn new(
        cfg: ChannelConfig,
        stations: Vec<Station>,
        seed: u64,
    ) -> Result<Self, ChannelError> {
        cfg.validate()?;
        validate_stations(&stations)?;
        let links = LinkBudget::new(&cfg, &stations)?;
        let haps_position = stations[stations.len() - 1].position;
        let haps = HapsLink::new(&cfg, haps_position);
        Ok(Self {
            cfg,
            stations,
            links,
            haps,
            rng: fading_rng(seed),
            fading: true,
            states: HashMap::new(),
            step_index: 0,
            s: Scratch::default(),
        })
    }

    /// New episode: forget UAV state, reseed the fading RNG.
    pub fn reset(&mut self, seed: u64) {
        self.states.clear();
        self.step_index = 0;
        self.rng = fading_rng(seed);
    }

    /// `false` fixes |h|² = 1 (its mean), for the probe's `--no-fading`.
    pub fn set_fading(&mut self, enabled: bool) {
        self.fading = enabled;
    }

    /// All stations, TBS first, the HAPS last.
    pub fn stations(&self) -> &[Station] {
        &self.stations
    }

    /// The validated configuration.
    pub fn config(&self) -> &ChannelConfig {
        &self.cfg
    }

    fn haps_id(&self) -> usize {
        self.stations.len() - 1
    }

    /// Full-band HAPS SNR per UAV, fading drawn in ascending key order so the draws do not depend
    /// on how the caller orders its input.
    fn haps_snr(&mut self, order: &[usize], positions: &[Point3<f64>], out: &mut Vec<f64>) {
        out.clear();
        out.resize(positions.len(), 0.0);
        for &j in order {
            let d = self.haps.distance(positions[j]);
            let fade = if self.fading {
                self.haps.draw_fading(&mut self.rng)
            } else {
                1.0
            };
            out[j] = self.haps.snr_full_band(d, fade, self.haps.power_share);
        }
    }

    /// One control step: the HAPS command applies first, then every UAV associates per its telecom action.
    pub fn step(&mut self, uavs: &[UavRadioInput], command: &HapsCommand) -> RadioStep {
        self.step_index += 1;
        let n_tbs = self.links.n_tbs();
        let mut s = std::mem::take(&mut self.s);
        self.evaluate_links(uavs, &mut s);
        self.resume_attachments(uavs, &mut s);
        let (enforced, applied) = self.apply_command(command, uavs, &mut s);
        for oi in 0..uavs.len() {
            let j = s.order[oi];
            if !s.pinned[j] {
                self.associate(j, uavs[j].telecom, &mut s);
            }
        }
        let out = self.finish(uavs, &mut s, enforced, applied, n_tbs);
        self.s = s;
        out
    }

    /// Orders the inputs by key and evaluates every TBS link and the HAPS SNR at their positions.
    fn evaluate_links(&mut self, uavs: &[UavRadioInput], s: &mut Scratch) {
        s.order.clear();
        s.order.extend(0..uavs.len());
        s.order.sort_unstable_by_key(|&j| uavs[j].key);
        debug_assert!(
            s.order.windows(2).all(|w| uavs[w[0]].key != uavs[w[1]].key),
            "duplicate UAV keys in one step"
        );

        s.positions.clear();
        s.positions.extend(uavs.iter().map(|u| u.position));
        debug_assert!(
            s.positions.iter().all(|q| q.iter().all(|v| v.is_finite())),
            "UAV positions must be finite"
        );
        self.links.evaluate(&s.positions);
        let mut haps_snr = std::mem::take(&mut s.haps_snr);
        self.haps_snr(&s.order, &s.positions, &mut haps_snr);
        s.haps_snr = haps_snr;
    }

    /// Loads last step's stations and offload flags as this step's tentative attachments.
    fn resume_attachments(&self, uavs: &[UavRadioInput], s: &mut Scratch) {
        let n = uavs.len();
        let h = self.haps_id();
        // Start from last step's attachments: incumbents hold their slot until their turn.
        s.prev.clear();
        s.offloaded.clear();
        for u in uavs {
            let st = self.states.get(&u.key);
            s.prev.push(st.and_then(|st| st.serving));
            s.offloaded.push(st.is_some_and(|st| st.offloaded));
        }
        s.assign.clone_from(&s.prev);
        s.pinned.clear();
        s.pinned.resize(n, false);
        s.counts.clear();
        s.counts.resize(h + 1, 0);
        s.on_haps.clear();
        // Key order, so float sums over the HAPS members do not depend on the caller's ordering.
        for &j in &s.order {
            if let Some(i) = s.assign[j] {
                s.counts[i] += 1;
                if i == h {
                    s.on_haps.push(j);
                }
            }
        }
    }

    /// Applies Offload / Recall; returns the enforced-handover count and the command as applied.
    fn apply_command(
        &self,
        command: &HapsCommand,
        uavs: &[UavRadioInput],
        s: &mut Scratch,
    ) -> (u32, HapsCommand) {
        let h = self.haps_id();
        let (ids, offload) = match command {
            HapsCommand::Idle => return (0, HapsCommand::Idle),
            HapsCommand::Offload(ids) => (ids, true),
            HapsCommand::Recall(ids) => (ids, false),
        };
        let mut sorted = std::mem::take(&mut s.ids);
        sorted.clear();
        sorted.extend_from_slice(ids);
        sorted.sort_unstable();
        sorted.dedup();
        let mut applied = Vec::with_capacity(sorted.len());
        let mut enforced = 0;
        for &id in &sorted {
            let Ok(pos) = s.order.binary_search_by_key(&id, |&j| uavs[j].key) else {
                continue;
            };
            let j = s.order[pos];
            applied.push(id);
            if offload {
                s.offloaded[j] = true;
                if s.assign[j] == Some(h) {
                    detach(s, j, h);
                    enforced += 1;
                }
            } else {
                s.offloaded[j] = false;
                if s.assign[j] != Some(h) && s.counts[h] < self.cfg.quota_haps {
                    detach(s, j, h);
                    attach(s, j, h, h);
                    s.pinned[j] = true;
                    enforced += 1;
                }
            }
        }
        s.ids = sorted;
        let applied = if offload {
            HapsCommand::Offload(applied)
        } else {
            HapsCommand::Recall(applied)
        };
        (enforced, applied)
    }

    /// μ for moving from `prev` to station `to` (eq. 12); a UAV with no previous link pays none.
    fn mu(&self, prev: Option<usize>, to: usize) -> f64 {
        let h = self.haps_id();
        match prev {
            None => 0.0,
            Some(p) if p == to => self.cfg.mu_stay,
            Some(p) if p != h && to != h => self.cfg.mu_tbs_to_tbs,
            Some(_) => self.cfg.mu_tbs_haps,
        }
    }

    /// Greedy association of UAV j given everyone else's current (tentative) stations.
    fn associate(&self, j: usize, action: TelecomAction, s: &mut Scratch) {
        let h = self.haps_id();
        let n = s.assign.len();
        detach(s, j, h);
        let cfg = &self.cfg;
        s.cands.clear();
        for i in 0..self.links.n_tbs() {
            let at = i * n + j;
            // `>=` is false for NaN, so a NaN power is never a candidate.
            let in_range = self.links.rx_dbm[at] >= cfg.candidate_threshold_dbm;
            if !in_range || s.counts[i] >= cfg.quota_tbs {
                continue;
            }
            let rate = self.links.rate[at];
            let n_i = s.counts[i] + 1;
            s.cands.push(Candidate {
                station: i,
                rate,
                wr: weighted_rate(rate, cfg.quota_tbs, n_i, self.mu(s.prev[j], i)),
                wr_no_mu: weighted_rate(rate, cfg.quota_tbs, n_i, 0.0),
                saturated: false,
            });
        }
        if !s.offloaded[j] && s.counts[h] < cfg.quota_haps {
            let n_h = s.counts[h] + 1;
            let share = 1.0 / f64::from(n_h);
            let rate = self.haps.rate_mbps(s.haps_snr[j], share);
            let load: f64 = rate
                + s.on_haps
                    .iter()
                    .map(|&k| self.haps.rate_mbps(s.haps_snr[k], share))
                    .sum::<f64>();
            s.cands.push(Candidate {
                station: h,
                rate,
                wr: weighted_rate(rate, cfg.quota_haps, n_h, self.mu(s.prev[j], h)),
                wr_no_mu: weighted_rate(rate, cfg.quota_haps, n_h, 0.0),
                saturated: load > cfg.haps_capacity_mbps,
            });
        }
        if let Some(i) = choose(action, &s.cands) {
            attach(s, j, i, h);
        }
    }

    /// Final HAPS shares, rates, WR, handover bookkeeping and the outputs.
    fn finish(
        &mut self,
        uavs: &[UavRadioInput],
        s: &mut Scratch,
        enforced: u32,
        command: HapsCommand,
        n_tbs: usize,
    ) -> RadioStep {
        let haps = self.share_haps(uavs, s);
        let mut out = Vec::with_capacity(uavs.len());
        for (j, u) in uavs.iter().enumerate() {
            out.push(self.uav_outcome(j, u.key, s, &haps, n_tbs));
        }
        let sum_wr = s.order.iter().map(|&j| out[j].wr_mbps).sum();
        let now = self.step_index;
        self.states.retain(|_, st| st.seen_at == now);
        let cfg = &self.cfg;
        RadioStep {
            uavs: out,
            haps: HapsState {
                load_mbps: haps.load,
                capacity_mbps: cfg.haps_capacity_mbps,
                saturated: haps.load > cfg.haps_capacity_mbps,
                attached: haps.attached,
                enforced_handovers: enforced,
                command,
                sum_wr_mbps: sum_wr,
            },
        }
    }

    /// Splits the HAPS band among its final members: their rates go to `s.haps_rate`.
    fn share_haps(&self, uavs: &[UavRadioInput], s: &mut Scratch) -> HapsShares {
        let n_att = s.counts[self.haps_id()];
        let share = 1.0 / f64::from(n_att.max(1));
        s.haps_rate.clear();
        s.haps_rate.resize(uavs.len(), 0.0);
        let mut load = 0.0;
        for &k in &s.on_haps {
            s.haps_rate[k] = self.haps.rate_mbps(s.haps_snr[k], share);
            load += s.haps_rate[k];
        }
        let mut attached: Vec<UavKey> = s.on_haps.iter().map(|&k| uavs[k].key).collect();
        attached.sort_unstable();
        HapsShares {
            n_att,
            share,
            join_share: 1.0 / f64::from(n_att + 1),
            load,
            attached,
        }
    }

    /// UAV j's outcome of the step, booked into its memory under `key`.
    fn uav_outcome(
        &mut self,
        j: usize,
        key: UavKey,
        s: &Scratch,
        haps: &HapsShares,
        n_tbs: usize,
    ) -> UavRadio {
        let serving = s.assign[j];
        let (rate, sinr_db, wr) = self.serving_link(j, s, haps, n_tbs);
        let handover = handover_kind(s.prev[j], serving, self.haps_id());
        let n_r = self.tbs_meeting_target(j, s.assign.len(), n_tbs);
        let n_h = self.haps_open_at_target(j, s, haps);
        let st = self.states.entry(key).or_default();
        st.record(serving, s.offloaded[j], self.step_index, handover);
        UavRadio {
            key,
            serving,
            serving_kind: serving.map(|i| self.stations[i].kind),
            sinr_db,
            rate_mbps: rate,
            wr_mbps: wr,
            handover,
            n_r,
            n_h,
            horizontal_handovers: st.horizontal,
            vertical_handovers: st.vertical,
            xi: f64::from(st.horizontal + st.vertical) / f64::from(st.steps),
            offloaded: s.offloaded[j],
        }
    }

    /// Rate, SINR (dB) and WR of UAV j on its final station; an outage has none.
    fn serving_link(
        &self,
        j: usize,
        s: &Scratch,
        haps: &HapsShares,
        n_tbs: usize,
    ) -> (f64, f64, f64) {
        let n = s.assign.len();
        let cfg = &self.cfg;
        match s.assign[j] {
            Some(i) if i < n_tbs => {
                let r = self.links.rate[i * n + j];
                (
                    r,
                    self.links.sinr_db[i * n + j],
                    weighted_rate(r, cfg.quota_tbs, s.counts[i], self.mu(s.prev[j], i)),
                )
            }
            Some(_) => {
                let r = s.haps_rate[j];
                (
                    r,
                    units::lin_to_db(s.haps_snr[j] / haps.share),
                    weighted_rate(
                        r,
                        cfg.quota_haps,
                        haps.n_att,
                        self.mu(s.prev[j], self.haps_id()),
                    ),
                )
            }
            None => (0.0, f64::NEG_INFINITY, 0.0),
        }
    }

    /// N_R of UAV j: TBS in range whose rate meets the target rate.
    fn tbs_meeting_target(&self, j: usize, n: usize, n_tbs: usize) -> u32 {
        let cfg = &self.cfg;
        (0..n_tbs)
            .filter(|&i| {
                let at = i * n + j;
                self.links.rx_dbm[at] >= cfg.candidate_threshold_dbm
                    && self.links.rate[at] >= cfg.target_rate_mbps
            })
            .count() as u32
    }

    /// N_H of UAV j: 1 while the HAPS is open to it at a rate that meets the target rate.
    fn haps_open_at_target(&self, j: usize, s: &Scratch, haps: &HapsShares) -> u32 {
        let cfg = &self.cfg;
        let on_haps = s.assign[j] == Some(self.haps_id());
        let haps_open = !s.offloaded[j] && (on_haps || haps.n_att < cfg.quota_haps);
        let haps_rate = if on_haps {
            s.haps_rate[j]
        } else {
            self.haps.rate_mbps(s.haps_snr[j], haps.join_share)
        };
        u32::from(haps_open && haps_rate >= cfg.target_rate_mbps)
    }

    /// One row per UAV × station (TBS then the HAPS); HAPS rows use b = 1, p = 1 and draw fading if enabled.
    pub fn probe(&mut self, positions: &[(String, Point3<f64>)]) -> Vec<LinkRow> {
        let mut pts = std::mem::take(&mut self.s.positions);
        pts.clear();
        pts.extend(positions.iter().map(|(_, q)| *q));
        self.links.evaluate(&pts);
        self.s.positions = pts;
        let n_tbs = self.links.n_tbs();
        let h = self.haps_id();
        let mut rows = Vec::with_capacity(positions.len() * (n_tbs + 1));
        for (j, (name, q)) in positions.iter().enumerate() {
            for i in 0..n_tbs {
                let l = self.links.link(i, j);
                rows.push(LinkRow {
                    uav: name.clone(),
                    station: i,
                    kind: StationKind::Tbs,
                    distance_m: l.distance_m,
                    elevation_deg: l.elevation_deg,
                    gain_dbi: l.gain_dbi,
                    p_los: l.p_los,
                    path_loss_db: l.path_loss_db,
                    rx_power_dbm: l.rx_power_dbm,
                    sinr_db: l.sinr_db,
                    rate_mbps: l.rate_mbps,
                });
            }
            let d = self.haps.distance(*q);
            let fade = if self.fading {
                self.haps.draw_fading(&mut self.rng)
            } else {
                1.0
            };
            let snr = self.haps.snr_full_band(d, fade, 1.0);
            let p = self.haps.position;
            rows.push(LinkRow {
                uav: name.clone(),
                station: h,
                kind: StationKind::Haps,
                distance_m: d,
                elevation_deg: (q.z - p.z).atan2((q.x - p.x).hypot(q.y - p.y)).to_degrees(),
                gain_dbi: self.haps.gain_dbi,
                p_los: 1.0,
                path_loss_db: self.haps.path_loss_db(d),
                rx_power_dbm: self.haps.rx_power_dbm(d, fade),
                sinr_db: units::lin_to_db(snr),
                rate_mbps: self.haps.rate_mbps(snr, 1.0),
            });
        }
        rows
    }

    /// Best terrestrial SINR and the HAPS SNR (b = 1, p = 1, no fading) at a point, in dB:
    /// the two layers of a coverage map.
    pub fn coverage_at(&self, position: Point3<f64>) -> (f64, f64) {
        let tbs = self.links.best_sinr_db_at(position);
        let haps = units::lin_to_db(self.haps.snr_full_band(
            self.haps.distance(position),
            1.0,
            1.0,
        ));
        (tbs, haps)
    }
}

/// The HAPS after association, as every UAV's outcome needs it.
struct HapsShares {
    /// UAVs attached to the HAPS.
    n_att: u32,
    /// Each member's bandwidth share b.
    share: f64,
    /// The share b of a UAV that would join.
    join_share: f64,
    /// Load B_t, Mbps.
    load: f64,
    /// Keys of the members, ascending.
    attached: Vec<UavKey>,
}

impl UavState {
    /// Books one step present on `serving` (with its offload flag and handover) at step `now`.
    fn record(
        &mut self,
        serving: Option<usize>,
        offloaded: bool,
        now: u64,
        handover: HandoverKind,
    ) {
        self.serving = serving;
        self.offloaded = offloaded;
        self.steps += 1;
        self.seen_at = now;
        match handover {
            HandoverKind::Horizontal => self.horizontal += 1,
            HandoverKind::Vertical => self.vertical += 1,
            HandoverKind::None => {}
        }
    }
}

/// The handover from `prev` to `serving`: vertical when the HAPS (`haps`) is at either end.
fn handover_kind(prev: Option<usize>, serving: Option<usize>, haps: usize) -> HandoverKind {
    match (prev, serving) {
        (Some(a), Some(b)) if a != b => {
            if a == haps || b == haps {
                HandoverKind::Vertical
            } else {
                HandoverKind::Horizontal
            }
        }
        _ => HandoverKind::None,
    }
}

/// Removes UAV j from its tentative station, if any.
fn detach(s: &mut Scratch, j: usize, haps: usize) {
    if let Some(i) = s.assign[j].take() {
        s.counts[i] -= 1;
        if i == haps {
            s.on_haps.retain(|&k| k != j);
        }
    }
}

/// Puts UAV j (currently unattached) on station i.
fn attach(s: &mut Scratch, j: usize, i: usize, haps: usize) {
    s.assign[j] = Some(i);
    s.counts[i] += 1;
    if i == haps {
        s.on_haps.push(j);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::station::{Corridor, layout_stations};

    /// TBS at the given ground points (sector 0 along +x), HAPS straight above the origin.
    fn engine_with(tbs: &[[f64; 2]], tweak: impl FnOnce(&mut ChannelConfig)) -> RadioEngine {
        let mut cfg = ChannelConfig {
            tbs_positions: Some(tbs.to_vec()),
            tbs_azimuths_deg: Some(vec![0.0; tbs.len()]),
            haps_xy: Some([0.0, 0.0]),
            ..ChannelConfig::default()
        };
        tweak(&mut cfg);
        let st = layout_stations(
            &cfg,
            &Corridor {
                start: [0.0, 0.0],
                end: [1.0, 0.0],
            },
            0,
        )
        .unwrap();
        let mut e = RadioEngine::new(cfg, st, 9).unwrap();
        e.set_fading(false);
        e
    }

    fn keys(ids: &[u32]) -> Vec<UavKey> {
        ids.iter().copied().map(UavKey).collect()
    }

    fn uav(key: u32, x: f64, y: f64, z: f64, telecom: TelecomAction) -> UavRadioInput {
        UavRadioInput {
            key: UavKey(key),
            position: Point3::new(x, y, z),
            telecom,
        }
    }

    #[test]
    fn t1_t2_t3_in_the_engine() {
        // One 20 dBm TBS 1.5 km away (single cell, ~40 Mbps) against the HAPS overhead with
        // b = 1 (~78 Mbps). A 1 Mbps capacity makes the HAPS saturated for anyone joining.
        let mut e = engine_with(&[[0.0, 0.0]], |c| {
            c.haps_capacity_mbps = 1.0;
            c.tbs_tx_power_dbm = 20.0;
        });
        let rows = e.probe(&[("u".into(), Point3::new(1500.0, 0.0, 100.0))]);
        let (tbs, haps) = (&rows[0], &rows[1]);
        assert!(
            tbs.rx_power_dbm >= -100.0,
            "TBS must be a candidate: {tbs:?}"
        );
        assert!(
            haps.rate_mbps > tbs.rate_mbps,
            "HAPS must win on rate: {haps:?} vs {tbs:?}"
        );
        let picks: Vec<_> = TelecomAction::ALL
            .iter()
            .map(|&a| {
                e.reset(1);
                e.step(&[uav(0, 1500.0, 0.0, 100.0, a)], &HapsCommand::Idle)
                    .uavs[0]
                    .serving
            })
            .collect();
        // New UAV, μ = 0, alone everywhere: t1 = t3 = HAPS (largest WR = R); t2 skips the saturated HAPS.
        assert_eq!(picks, [Some(1), Some(0), Some(1)]);
        e.reset(1);
        let r = e.step(
            &[uav(0, 1500.0, 0.0, 100.0, TelecomAction::T3)],
            &HapsCommand::Idle,
        );
        assert!(
            (r.uavs[0].rate_mbps - haps.rate_mbps).abs() < 1e-9,
            "alone on the HAPS, b = 1"
        );
        assert!(r.haps.saturated && r.haps.attached == keys(&[0]));
        assert!((r.haps.load_mbps - haps.rate_mbps).abs() < 1e-9);
    }

    #[test]
    fn quotas_block_and_overflow_is_an_outage() {
        // Four UAVs 200 m from a single TBS (rate far above the HAPS's), Q_R = 2, Q_H = 1, all t3.
        // Key order: 0 and 1 fill the TBS, 2 overflows to the HAPS, 3 finds both full → outage.
        let mut e = engine_with(&[[0.0, 0.0]], |c| {
            c.quota_tbs = 2;
            c.quota_haps = 1;
        });
        let input: Vec<_> = [3, 1, 2, 0]
            .iter()
            .map(|&k| uav(k, 200.0, f64::from(k), 100.0, TelecomAction::T3))
            .collect();
        let r = e.step(&input, &HapsCommand::Idle);
        let by_key = |k: u32| r.uavs.iter().find(|u| u.key == UavKey(k)).unwrap();
        assert_eq!(
            r.uavs.iter().map(|u| u.key.0).collect::<Vec<_>>(),
            [3, 1, 2, 0],
            "output keeps input order"
        );
        assert!(
            by_key(0).rate_mbps > 100.0,
            "TBS rate {}",
            by_key(0).rate_mbps
        );
        assert_eq!(
            (by_key(0).serving, by_key(1).serving, by_key(2).serving),
            (Some(0), Some(0), Some(1))
        );
        let out = by_key(3);
        assert_eq!(
            (out.serving, out.serving_kind, out.rate_mbps, out.wr_mbps),
            (None, None, 0.0, 0.0)
        );
        assert_eq!(out.sinr_db, f64::NEG_INFINITY);
        assert_eq!(
            (out.n_r, out.n_h),
            (1, 0),
            "the full TBS is still in range; the full HAPS is closed"
        );
        // Two on the TBS, Q_R = 2: WR = R / min(2, 2) = R/2 (μ = 0, fresh attach).
        assert!((by_key(0).wr_mbps - by_key(0).rate_mbps / 2.0).abs() < 1e-9);
        assert_eq!(r.haps.attached, keys(&[2]));
    }

    /// One step of a scripted flight: the UAV's x, the HAPS command, the checks.
    type FlightStep = (f64, HapsCommand, fn(&RadioStep));

    #[test]
    fn handovers_offload_and_recall() {
        // TBS 0 at x = 0, TBS 1 at x = 2000; the UAV flies from x = 100 to x = 1900 with t3.
        let mut e = engine_with(&[[0.0, 0.0], [2000.0, 0.0]], |_| {});
        let steps: [FlightStep; 5] = [
            (
                100.0,
                HapsCommand::Offload(keys(&[7, 7, 99])),
                offload_bars_the_haps,
            ),
            (1900.0, HapsCommand::Idle, next_tbs_is_a_horizontal_handover),
            (
                1900.0,
                HapsCommand::Recall(keys(&[7])),
                recall_enforces_the_haps,
            ),
            (
                1900.0,
                HapsCommand::Offload(keys(&[7])),
                offload_enforces_a_tbs,
            ),
            (1900.0, HapsCommand::Idle, staying_put_is_no_handover),
        ];
        for (x, command, check) in steps {
            check(&e.step(&[uav(7, x, 0.0, 100.0, TelecomAction::T3)], &command));
        }
    }

    /// Step 1: Offload bars the HAPS (it is not on it: no enforced handover); TBS 0 serves.
    fn offload_bars_the_haps(r: &RadioStep) {
        assert_eq!(
            r.haps.command,
            HapsCommand::Offload(keys(&[7])),
            "duplicates and absent ids dropped"
        );
        let u = &r.uavs[0];
        assert_eq!(
            (
                u.serving,
                u.handover,
                u.offloaded,
                r.haps.enforced_handovers
            ),
            (Some(0), HandoverKind::None, true, 0)
        );
        assert_eq!(u.n_h, 0, "offloaded: HAPS not available");
    }

    /// Step 2: near TBS 1 → horizontal handover; WR = R/1·(1 − 0.2).
    fn next_tbs_is_a_horizontal_handover(r: &RadioStep) {
        let u = &r.uavs[0];
        assert_eq!(
            (
                u.serving,
                u.handover,
                u.horizontal_handovers,
                u.vertical_handovers
            ),
            (Some(1), HandoverKind::Horizontal, 1, 0)
        );
        assert!((u.wr_mbps - 0.8 * u.rate_mbps).abs() < 1e-9);
        assert!((u.xi - 0.5).abs() < 1e-12, "1 handover in 2 steps");
    }

    /// Step 3: Recall moves it onto the HAPS although t3 prefers TBS 1: vertical, enforced.
    fn recall_enforces_the_haps(r: &RadioStep) {
        let u = &r.uavs[0];
        assert_eq!(
            (u.serving, u.serving_kind, u.handover, u.offloaded),
            (
                Some(2),
                Some(StationKind::Haps),
                HandoverKind::Vertical,
                false
            )
        );
        assert_eq!(
            (r.haps.enforced_handovers, r.haps.attached.as_slice()),
            (1, &[UavKey(7)][..])
        );
        assert!(
            (u.wr_mbps - 0.5 * u.rate_mbps).abs() < 1e-9,
            "TBS→HAPS μ = 0.5"
        );
        assert_eq!(u.n_h, 1);
    }

    /// Step 4: Offload forces it back to a TBS: vertical, enforced.
    fn offload_enforces_a_tbs(r: &RadioStep) {
        let u = &r.uavs[0];
        assert_eq!(
            (
                u.serving,
                u.handover,
                u.horizontal_handovers,
                u.vertical_handovers
            ),
            (Some(1), HandoverKind::Vertical, 1, 2)
        );
        assert_eq!((r.haps.enforced_handovers, r.haps.attached.len()), (1, 0));
        assert!((u.xi - 0.75).abs() < 1e-12);
    }

    /// Step 5: staying put is no handover, and WR = R (μ_stay = 0).
    fn staying_put_is_no_handover(r: &RadioStep) {
        let u = &r.uavs[0];
        assert_eq!(u.handover, HandoverKind::None);
        assert!((u.wr_mbps - u.rate_mbps).abs() < 1e-12);
        assert!((u.xi - 3.0 / 5.0).abs() < 1e-12);
    }

    #[test]
    fn recall_respects_the_haps_quota() {
        let mut e = engine_with(&[[0.0, 0.0]], |c| c.quota_haps = 1);
        let two = [
            uav(1, 200.0, 0.0, 100.0, TelecomAction::T1),
            uav(2, 200.0, 5.0, 100.0, TelecomAction::T1),
        ];
        e.step(&two, &HapsCommand::Idle);
        let r = e.step(&two, &HapsCommand::Recall(keys(&[1, 2])));
        assert_eq!(r.haps.attached.len(), 1, "only one fits");
        assert_eq!(r.haps.enforced_handovers, 1);
    }

    #[test]
    fn no_candidate_is_an_outage_not_a_panic() {
        let mut e = engine_with(&[[0.0, 0.0]], |_| {});
        let far = [uav(1, 1e6, 0.0, 100.0, TelecomAction::T2)];
        let r = e.step(&far, &HapsCommand::Offload(keys(&[1])));
        let u = &r.uavs[0];
        assert_eq!((u.serving, u.rate_mbps, u.n_r, u.n_h), (None, 0.0, 0, 0));
        assert_eq!(r.haps.sum_wr_mbps, 0.0);
        let r = e.step(&[], &HapsCommand::Recall(keys(&[1])));
        assert!(r.uavs.is_empty() && r.haps.attached.is_empty());
        assert_eq!(r.haps.command, HapsCommand::Recall(keys(&[])));
    }

    #[test]
    fn missing_keys_are_forgotten_and_reset_clears_state() {
        let mut e = engine_with(&[[0.0, 0.0], [2000.0, 0.0]], |_| {});
        let a = |x| uav(4, x, 0.0, 100.0, TelecomAction::T3);
        e.step(&[a(100.0)], &HapsCommand::Offload(keys(&[4])));
        e.step(&[a(1900.0)], &HapsCommand::Idle);
        e.step(&[], &HapsCommand::Idle);
        let r = e.step(&[a(1900.0)], &HapsCommand::Idle);
        let u = &r.uavs[0];
        assert_eq!(
            (u.handover, u.horizontal_handovers, u.offloaded, u.xi),
            (HandoverKind::None, 0, false, 0.0)
        );
        e.reset(3);
        let r = e.step(&[a(1900.0)], &HapsCommand::Idle);
        assert_eq!(r.uavs[0].handover, HandoverKind::None);
    }

    #[test]
    fn haps_splits_bandwidth_and_saturates() {
        // Ten UAVs far from any TBS all on the HAPS: b = 1/10 each; load = Σ rates; C = 100 Mbps.
        let mut e = engine_with(&[[50_000.0, 0.0]], |_| {});
        let input: Vec<_> = (0..10)
            .map(|k| uav(k, 0.0, f64::from(k), 0.0, TelecomAction::T3))
            .collect();
        let r = e.step(&input, &HapsCommand::Idle);
        assert_eq!(r.haps.attached, (0..10).map(UavKey).collect::<Vec<_>>());
        let load: f64 = r.uavs.iter().map(|u| u.rate_mbps).sum();
        assert!((r.haps.load_mbps - load).abs() < 1e-9);
        // UAV 0 sits 20 km below the HAPS: b = 0.1 gives 2·log2(1 + 141.277) = 14.3051 Mbps
        // (haps_rate_by_hand), so ten of them carry ~143 Mbps > 100: saturated.
        assert!((r.uavs[0].rate_mbps - 14.305_118_851_600_54).abs() < 1e-6);
        assert!(r.haps.saturated);
        // WR = R / min(10, 10) with μ = 0 for a fresh attach.
        assert!((r.uavs[0].wr_mbps - r.uavs[0].rate_mbps / 10.0).abs() < 1e-12);
        assert!((r.haps.sum_wr_mbps - load / 10.0).abs() < 1e-9);
        // SNR reported at the UAV's share: 21.5007 dB.
        assert!((r.uavs[0].sinr_db - 21.500_716_994_917_568).abs() < 1e-6);
    }

    #[test]
    fn target_rate_gates_n_r_and_n_h() {
        let mut e = engine_with(&[[0.0, 0.0]], |c| c.target_rate_mbps = 1e4);
        let r = e.step(
            &[uav(0, 200.0, 0.0, 100.0, TelecomAction::T1)],
            &HapsCommand::Idle,
        );
        assert_eq!((r.uavs[0].n_r, r.uavs[0].n_h), (0, 0));
        let mut e = engine_with(&[[0.0, 0.0]], |_| {});
        let r = e.step(
            &[uav(0, 200.0, 0.0, 100.0, TelecomAction::T1)],
            &HapsCommand::Idle,
        );
        assert_eq!((r.uavs[0].n_r, r.uavs[0].n_h), (1, 1));
    }

    #[test]
    fn probe_rows_match_coverage_layers() {
        let mut e = engine_with(&[[0.0, 0.0], [800.0, 0.0]], |c| {
            c.haps_altitude_m = 20_100.0
        });
        let pts = [
            ("a".to_string(), Point3::new(0.0, 0.0, 100.0)),
            ("b".to_string(), Point3::new(400.0, 30.0, 60.0)),
        ];
        let rows = e.probe(&pts);
        assert_eq!(rows.len(), 2 * 3);
        let h = &rows[2];
        // UAV "a" is 20 km below the HAPS: the haps_rate_by_hand numbers at b = 1.
        assert_eq!(
            (h.uav.as_str(), h.station, h.kind, h.p_los, h.gain_dbi),
            ("a", 2, StationKind::Haps, 1.0, 17.0)
        );
        assert!((h.distance_m - 20_000.0).abs() < 1e-9);
        assert!((h.elevation_deg + 90.0).abs() < 1e-9);
        assert!((h.rate_mbps - 78.382_429_667_560_49).abs() < 1e-9);
        assert!((h.sinr_db - 11.500_716_994_917_568).abs() < 1e-9);
        // The coverage map's two layers are the probe's best TBS row and its HAPS row.
        for p in &pts {
            let of_kind = |kind: StationKind| {
                rows.iter()
                    .filter(|r| r.uav == p.0 && r.kind == kind)
                    .map(|r| r.sinr_db)
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            let (tbs, haps) = e.coverage_at(p.1);
            assert!((tbs - of_kind(StationKind::Tbs)).abs() < 1e-9);
            assert!((haps - of_kind(StationKind::Haps)).abs() < 1e-9);
        }
        let json = serde_json::to_string(&rows[0]).unwrap();
        assert!(
            json.starts_with("{\"uav\":\"a\",\"station\":0,\"kind\":\"TBS\",\"distance_m\":"),
            "{json}"
        );
    }

    #[test]
    fn fading_is_seeded_and_switchable() {
        let cfg = ChannelConfig {
            n_tbs: 5,
            ..ChannelConfig::default()
        };
        let st = layout_stations(
            &cfg,
            &Corridor {
                start: [0.0, -20.0],
                end: [3000.0, -20.0],
            },
            5,
        )
        .unwrap();
        let input: Vec<_> = (0..12)
            .map(|k| {
                uav(
                    k,
                    250.0 * f64::from(k),
                    -20.0,
                    100.0,
                    TelecomAction::ALL[k as usize % 3],
                )
            })
            .collect();
        let run = |seed, fading| {
            let mut e = RadioEngine::new(cfg.clone(), st.clone(), seed).unwrap();
            e.set_fading(fading);
            (0..4)
                .map(|_| e.step(&input, &HapsCommand::Idle))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(1, true), run(1, true));
        assert_ne!(run(1, true), run(2, true));
        assert_eq!(run(1, false), run(2, false));
        // Input order does not change the outcome per key.
        let mut rev = input.clone();
        rev.reverse();
        let mut e = RadioEngine::new(cfg.clone(), st.clone(), 1).unwrap();
        let fwd = run(1, true).remove(0);
        let back = e.step(&rev, &HapsCommand::Idle);
        for u in &fwd.uavs {
            assert_eq!(Some(u), back.uavs.iter().find(|b| b.key == u.key));
        }
        // No station exceeds its quota.
        for r in run(3, true) {
            for (i, s) in st.iter().enumerate() {
                let q = if s.kind == StationKind::Tbs {
                    cfg.quota_tbs
                } else {
                    cfg.quota_haps
                };
                assert!(r.uavs.iter().filter(|u| u.serving == Some(i)).count() <= q as usize);
            }
        }
    }

    #[test]
    fn engine_rejects_bad_inputs_at_construction() {
        let cfg = ChannelConfig::default();
        let st = layout_stations(
            &cfg,
            &Corridor {
                start: [0.0, 0.0],
                end: [3000.0, 0.0],
            },
            0,
        )
        .unwrap();
        assert!(
            RadioEngine::new(
                ChannelConfig {
                    quota_tbs: 0,
                    ..cfg.clone()
                },
                st.clone(),
                0
            )
            .is_err()
        );
        let mut bad = st.clone();
        bad[0].position.z = f64::NAN;
        assert!(RadioEngine::new(cfg.clone(), bad, 0).is_err());
        assert!(RadioEngine::new(cfg, st[..1].to_vec(), 0).is_err());
    }
}
