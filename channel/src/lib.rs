//! Radio engine of skylane: ground-to-air channels, the UAV-HAPS link, association,
//! handovers and rewards. Geometry in, link budgets out; no I/O.
//!
//! Equation numbers refer to the seed paper's system model in order of appearance:
//! (1) B_az, (2) B_el, (3) element gain, (4) array factor F, (5) station gain B^ij, (6) P_LoS,
//! (7) path loss L, (8) received power P, (9) SINR, (10) UAV-HAPS channel gain, (11) UAV-HAPS
//! rate, (12) weighted rate WR, (13) meta reward, (14) transport reward, (15) telecom reward.
//! Every constant is a field of [`ChannelConfig`] (the scenario's `[channel]` section).
//!
//! # Link model
//! * **TBS links** follow eqs. 1-9 literally: ζ = atan2(z − h, d2) positive upward, ζ_d = −down-tilt,
//!   φ = wrap(β − α_s) for sectors at α + offset_s, station gain = best sector's element gain plus
//!   the array gain 10·log10(max(F², 10⁻³)). F is computed as U_{N−1}(cos ψ)/√N (Chebyshev form of
//!   sin(Nψ)/(√N sin ψ)), which is exactly √N at ψ = 0 without a special case. A UAV straight
//!   above a mast (d2 = 0) has no azimuth; φ = 0 is used. Distances are clamped at
//!   `min_distance_m` so co-located nodes stay finite.
//! * **SINR** (eq. 9) counts every other TBS as a full-power interferer; the HAPS uplink is on its
//!   own band and neither causes nor sees TBS interference.
//! * **HAPS link** (eqs. 10-11) is the UAV uplink: SNR₁ = p·P_max·G_H(c/4πdf_H)²|h|² / (B·N0),
//!   R = b·B·log2(1 + SNR₁/b). |h|² is unit-mean Rician with K = `haps_rician_k_db`: LoS amplitude
//!   √(K/(K+1)) plus CN(0, 1/(K+1)) scatter from `rand_distr::Normal`, drawn once per UAV per
//!   step (in ascending key order) from a ChaCha8 RNG seeded by the engine seed (stream 1).
//!   [`RadioEngine::set_fading`]`(false)` fixes |h|² = 1.
//!
//! # Association (one step)
//! 1. **HAPS command first.** `Offload{ids}` sets each listed UAV's offload flag; one that was on
//!    the HAPS is detached and counts one enforced handover, then associates among TBS only.
//!    `Recall{ids}` clears the flag and, while the HAPS is under quota, moves the UAV onto it
//!    (one enforced handover) and pins it there for this step so its telecom action cannot undo
//!    the recall. Ids not present this step are ignored; recalls are served in ascending key order.
//! 2. **Greedy sequential association** in ascending key order (independent of input order). Each
//!    UAV starts the step on last step's station (incumbents keep their slot until their turn).
//!    On its turn UAV j leaves its station, then sees as candidates every TBS with P ≥
//!    `candidate_threshold_dbm` that has fewer than Q_R UAVs, plus the HAPS if j is not offloaded
//!    and it has fewer than Q_H UAVs. For station i, n_i = UAVs currently on i + 1 (j itself), so a
//!    station at quota takes no new UAV, and WR = R/min(Q_i, n_i)·(1 − μ) (eq. 12).
//!    μ = `mu_stay` for j's previous station, `mu_tbs_to_tbs` for another TBS, `mu_tbs_haps` for a
//!    TBS↔HAPS switch, and 0 for a UAV that had no link. For the HAPS, R already carries the share
//!    b = 1/n_H that j would get, and eq. 12 still divides by min(Q_H, n_H) as the paper writes it.
//!    * t1: largest WR. t3: largest R (HAPS R at b = 1/n_H).
//!    * t2: rank by WR with μ = 0 and take the first not saturated. A TBS is never saturated
//!      (its quota already removes it); the HAPS is saturated for j when the attached UAVs' rates
//!      plus j's, all re-split equally, would exceed C. If every candidate is saturated, t2 keeps
//!      the top one rather than drop the link.
//!    * Ties go to the lower station id (TBS before the HAPS).
//!    * No candidate at all is an **outage**: `serving = None`, rate and WR 0, SINR −∞.
//! 3. **After association** the HAPS splits B equally among the n attached UAVs (b = 1/n) and the
//!    reported HAPS rates use that b. Load B_t = Σ rates of attached UAVs; saturated = B_t > C.
//!    Reported WR uses the final loads and the μ of this step's move; `sum_wr_mbps` sums WR over
//!    all UAVs (network throughput in eq. 13).
//!
//! # Counters
//! * A handover is a change between two stations (outage → link or link → outage is not one):
//!   horizontal TBS → TBS, vertical TBS ↔ HAPS; enforced moves count too. ξ = handovers / steps
//!   the UAV has been present this episode.
//! * n_R = TBS with P ≥ threshold whose rate ≥ `target_rate_mbps` (default 0: plain candidate
//!   count, quotas ignored). n_H = 1 when the UAV is not offloaded, the HAPS has room for it (or
//!   already serves it) and the rate it gets or would get (b = 1/(n + 1)) meets the target rate.
//!
//! # Performance
//! [`LinkBudget`] evaluates all UAV × TBS pairs with branch-free, vectorisable math
//! (`fastmath`) chosen at run time for AVX-512 / AVX2 / baseline; results are bit-identical
//! across the paths because no fused multiply-add is used.

#![warn(missing_docs)]

mod assoc;
mod config;
mod engine;
mod error;
mod fastmath;
mod haps;
mod ids;
mod link;
mod reward;
mod station;
mod units;

pub use assoc::{HandoverKind, HapsCommand, TelecomAction};
pub use config::{ChannelConfig, LosConfig, RewardConfig, TbsLayout, TransportMap};
pub use engine::{HapsState, LinkRow, RadioEngine, RadioStep, UavRadio, UavRadioInput};
pub use error::ChannelError;
pub use ids::UavKey;
pub use link::{LinkBudget, TbsLink};
pub use reward::{meta_reward, telecom_reward, transport_reward};
pub use station::{Corridor, Roads, Station, StationKind, layout_stations};
