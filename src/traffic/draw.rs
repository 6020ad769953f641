//! Where each vehicle of an episode starts and how fast it wants to fly, drawn from the
//! episode's seed alone, so one seed gives one traffic on every machine.

use anyhow::bail;
use rand::Rng;
use rand::seq::SliceRandom;

use super::routes::Route;

/// Tries per vehicle before the start zone counts as too full.
const PLACEMENT_TRIES: usize = 500;

/// What the draw needs to know.
#[derive(Clone, Debug)]
pub struct DrawParams {
    /// Controlled UAVs.
    pub uavs: usize,
    /// Background vehicles.
    pub background: usize,
    /// The stretch at the start of each route the vehicles depart on (m).
    pub start_zone_m: f64,
    /// Smallest bumper-to-bumper gap in one lane at departure (m).
    pub min_gap_m: f64,
    /// Desired speeds, uniform in [low, high] (m/s).
    pub desired_speed_mps: [f64; 2],
    /// The lowest departure speed (m/s): the scenario's v_min, or the desired speed when
    /// that is lower.
    pub min_depart_speed_mps: f64,
    /// A vehicle's length (m): the larger of the two vTypes'.
    pub length_m: f64,
    /// The comfortable deceleration (m/s²) departures are made safe for: the smaller of
    /// the two vTypes'.
    pub decel_mps2: f64,
}

/// One vehicle's departure.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// Which route (index into the generator's routes).
    pub route: usize,
    /// Its departure edge (index into the route's edges).
    pub edge: usize,
    /// Departure lane index.
    pub lane: i32,
    /// Front-bumper position along the route (m).
    pub along_m: f64,
    /// Front-bumper position on the departure edge (m).
    pub depart_pos_m: f64,
    /// Departure speed (m/s).
    pub depart_speed_mps: f64,
    /// Desired speed (m/s).
    pub desired_mps: f64,
    /// The speed limit of its departure lane (m/s), which SUMO's speed factor scales.
    pub lane_speed_mps: f64,
    /// A background vehicle (else a controlled UAV).
    pub background: bool,
}

/// Places every vehicle of the episode, ordered by position along its route (UAV ids
/// follow this order). Fails when the start zone cannot hold them at the gap asked for.
pub fn draw(
    routes: &[Route],
    params: &DrawParams,
    rng: &mut impl Rng,
) -> anyhow::Result<Vec<Placement>> {
    let total = params.uavs + params.background;
    let mut placed: Vec<Placement> = Vec::with_capacity(total);
    for _ in 0..total {
        let placement = place_one(routes, params, &placed, rng)?;
        placed.push(placement);
    }
    let mut kinds: Vec<bool> = (0..total).map(|n| n >= params.uavs).collect();
    kinds.shuffle(rng);
    for (placement, background) in placed.iter_mut().zip(kinds) {
        placement.background = background;
    }
    placed.sort_by(|a, b| a.along_m.total_cmp(&b.along_m).then(a.lane.cmp(&b.lane)));
    slow_to_safe_departures(&mut placed, params);
    Ok(placed)
}

/// Lowers each departure speed that could not brake, at the comfortable deceleration,
/// to the speed of the vehicle ahead in its lane within their gap (v² − v_ahead² ≤
/// 2·b·gap): without it some pairs start in a crash no policy can avoid, and a
/// collision in the first step ends the episode for everyone. Front to back, so each
/// vehicle is checked against its leader's final speed.
fn slow_to_safe_departures(placed: &mut [Placement], params: &DrawParams) {
    for n in (0..placed.len()).rev() {
        let me = &placed[n];
        let ahead = placed[n + 1..]
            .iter()
            .filter(|other| other.route == me.route && other.lane == me.lane)
            .min_by(|a, b| a.along_m.total_cmp(&b.along_m));
        let Some(ahead) = ahead else { continue };
        let gap = (ahead.along_m - me.along_m - params.length_m).max(0.0);
        let safe = (ahead.depart_speed_mps.powi(2) + 2.0 * params.decel_mps2 * gap).sqrt();
        let floor = (safe * 100.0).floor() / 100.0;
        placed[n].depart_speed_mps = placed[n].depart_speed_mps.min(floor);
    }
}

/// One vehicle clear of those `placed`, by rejection sampling.
fn place_one(
    routes: &[Route],
    params: &DrawParams,
    placed: &[Placement],
    rng: &mut impl Rng,
) -> anyhow::Result<Placement> {
    for _ in 0..PLACEMENT_TRIES {
        let candidate = candidate(routes, params, rng);
        if placed
            .iter()
            .all(|other| clear_of(&candidate, other, routes, params))
        {
            return Ok(candidate);
        }
    }
    bail!(
        "cannot place {} vehicles {} m apart in the first {} m of the route (demand.start_zone_m); lengthen it or lower demand.min_gap_m",
        params.uavs + params.background,
        params.min_gap_m,
        params.start_zone_m
    )
}

/// A position, lane and speeds drawn at random, not yet checked against the others.
fn candidate(routes: &[Route], params: &DrawParams, rng: &mut impl Rng) -> Placement {
    let route_index = rng.random_range(0..routes.len());
    let route = &routes[route_index];
    // The rear bumper must be on the route, and a vehicle must not start at its end.
    let low = params.length_m + 0.01;
    let high = params
        .start_zone_m
        .min(route.length_m() - 1.0)
        .max(low + 0.01);
    let along_m = round2(rng.random_range(low..high));
    let (edge_index, edge) = route.edge_at(along_m);
    let (lane, lane_speed_mps) = edge.lanes[rng.random_range(0..edge.lanes.len())];
    let [slow, fast] = params.desired_speed_mps;
    let desired_mps = round2(if fast > slow {
        rng.random_range(slow..=fast)
    } else {
        slow
    });
    let floor = params.min_depart_speed_mps.min(desired_mps);
    let depart_speed_mps = round2(rng.random_range(floor..=desired_mps));
    Placement {
        route: route_index,
        edge: edge_index,
        lane,
        along_m,
        depart_pos_m: round2(along_m - edge.start_m),
        depart_speed_mps,
        desired_mps,
        lane_speed_mps,
        background: false,
    }
}

/// Whether two vehicles leave each other the gap asked for: in one lane of one edge, or
/// in the same lane index along the same route (across an edge boundary).
fn clear_of(a: &Placement, b: &Placement, routes: &[Route], params: &DrawParams) -> bool {
    let spacing = params.length_m + params.min_gap_m;
    let same_edge = routes[a.route].edges[a.edge].id == routes[b.route].edges[b.edge].id;
    let close_on_edge = same_edge && (a.depart_pos_m - b.depart_pos_m).abs() < spacing;
    let close_on_route = a.route == b.route && (a.along_m - b.along_m).abs() < spacing;
    a.lane != b.lane || !(close_on_edge || close_on_route)
}

/// Two decimals, as the demand file writes them, so what is drawn is what SUMO reads.
fn round2(value: f64) -> f64 {
    (value * 100.0).round() / 100.0
}
