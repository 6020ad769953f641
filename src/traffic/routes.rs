//! The routes generated vehicles fly: the scenario's named ones, checked against the
//! network, or else the longest route through it.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap};

use anyhow::{Context, bail};

use crate::inputs::{Edge, Network};

/// At most this many start edges are searched for the longest route, so a city-sized
/// network (thousands of edges) costs milliseconds, not minutes.
const MAX_START_EDGES: usize = 64;

/// One edge of a route, as the generator needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct RouteEdge {
    /// SUMO's edge id.
    pub id: String,
    /// Its length (m).
    pub length_m: f64,
    /// Where it starts along the route (m).
    pub start_m: f64,
    /// The lanes the vehicle class may use: (index, speed limit in m/s).
    pub lanes: Vec<(i32, f64)>,
}

/// A route: consecutive edges the vehicle class may use.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// Its edges, in driving order.
    pub edges: Vec<RouteEdge>,
}

impl Route {
    /// Its length (m).
    pub fn length_m(&self) -> f64 {
        self.edges
            .last()
            .map_or(0.0, |edge| edge.start_m + edge.length_m)
    }

    /// The edge at `s_m` along the route, with its index.
    pub fn edge_at(&self, s_m: f64) -> (usize, &RouteEdge) {
        let index = self
            .edges
            .iter()
            .rposition(|edge| edge.start_m <= s_m)
            .unwrap_or(0);
        (index, &self.edges[index])
    }

    /// The edge ids from `index` on, space-separated, as a SUMO route lists them.
    pub fn edges_from(&self, index: usize) -> String {
        let ids: Vec<&str> = self.edges[index..].iter().map(|e| e.id.as_str()).collect();
        ids.join(" ")
    }

    fn from_edges(edges: &[&Edge], vclass: &str) -> Route {
        let mut start_m = 0.0;
        let edges = edges
            .iter()
            .map(|edge| {
                let lanes = edge
                    .lanes
                    .iter()
                    .filter(|lane| lane.permits(vclass))
                    .map(|lane| (lane.index, lane.speed_mps))
                    .collect();
                let out = RouteEdge {
                    id: edge.id.clone(),
                    length_m: edge.length_m(),
                    start_m,
                    lanes,
                };
                start_m += edge.length_m();
                out
            })
            .collect();
        Route { edges }
    }
}

/// The scenario's routes, each checked: its edges exist, the class may use them, and each
/// leads to the next.
pub fn named_routes(
    network: &Network,
    vclass: &str,
    routes: &[Vec<String>],
) -> anyhow::Result<Vec<Route>> {
    routes
        .iter()
        .enumerate()
        .map(|(n, ids)| {
            named_route(network, vclass, ids).with_context(|| format!("demand.routes[{n}]"))
        })
        .collect()
}

fn named_route(network: &Network, vclass: &str, ids: &[String]) -> anyhow::Result<Route> {
    if ids.is_empty() {
        bail!("a route needs at least one edge");
    }
    let mut edges = Vec::with_capacity(ids.len());
    for id in ids {
        let edge = network
            .edge(id)
            .with_context(|| format!("edge '{id}' is not in '{}'", network.path.display()))?;
        if edge.internal || !edge.usable_by(vclass) {
            bail!("edge '{id}' has no lane that vehicles of class '{vclass}' may use");
        }
        edges.push(edge);
    }
    for pair in ids.windows(2) {
        let leads = network
            .successors
            .get(&pair[0])
            .is_some_and(|next| next.contains(&pair[1]));
        if !leads {
            bail!("edge '{}' does not lead to edge '{}'", pair[0], pair[1]);
        }
    }
    Ok(Route::from_edges(&edges, vclass))
}

/// The longest of the shortest routes between two edges the class may use: from each
/// start edge (those no usable edge leads to, else every edge; at most
/// [`MAX_START_EDGES`], longest first), the farthest edge it reaches.
pub fn longest_route(network: &Network, vclass: &str) -> anyhow::Result<Route> {
    let usable: BTreeMap<&str, &Edge> = network
        .edges
        .iter()
        .filter(|edge| !edge.internal && edge.usable_by(vclass))
        .map(|edge| (edge.id.as_str(), edge))
        .collect();
    if usable.is_empty() {
        bail!(
            "network '{}' has no road that vehicles of class '{vclass}' may use",
            network.path.display()
        );
    }
    let next = |id: &str| -> Vec<&str> {
        network
            .successors
            .get(id)
            .into_iter()
            .flatten()
            .map(String::as_str)
            .filter(|to| usable.contains_key(to))
            .collect()
    };
    let best = start_edges(&usable, &next)
        .into_iter()
        .map(|start| farthest_path(start, &usable, &next))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, path)| path)
        .context("no route")?;
    let edges: Vec<&Edge> = best.iter().map(|id| usable[id]).collect();
    Ok(Route::from_edges(&edges, vclass))
}

/// The edges a longest route may start on, longest first.
fn start_edges<'a>(
    usable: &BTreeMap<&'a str, &'a Edge>,
    next: &dyn Fn(&str) -> Vec<&'a str>,
) -> Vec<&'a str> {
    let reached: std::collections::BTreeSet<&str> = usable.keys().flat_map(|id| next(id)).collect();
    let mut starts: Vec<&str> = usable
        .keys()
        .copied()
        .filter(|id| !reached.contains(id))
        .collect();
    if starts.is_empty() {
        starts = usable.keys().copied().collect();
    }
    starts.sort_by(|a, b| usable[b].length_m().total_cmp(&usable[a].length_m()));
    starts.truncate(MAX_START_EDGES);
    starts
}

/// Dijkstra from `start` by length (each edge costs its own length); the farthest edge
/// reached, as its route length and path.
fn farthest_path<'a>(
    start: &'a str,
    usable: &BTreeMap<&'a str, &'a Edge>,
    next: &dyn Fn(&str) -> Vec<&'a str>,
) -> (f64, Vec<&'a str>) {
    let mut distance: BTreeMap<&str, f64> = BTreeMap::from([(start, usable[start].length_m())]);
    let mut previous: BTreeMap<&str, &str> = BTreeMap::new();
    // Millimetres as integers, so the heap orders exactly and ties break by id.
    let mut queue = BinaryHeap::from([Reverse((millimetres(distance[start]), start))]);
    while let Some(Reverse((at_mm, id))) = queue.pop() {
        if at_mm > millimetres(distance[id]) {
            continue;
        }
        for to in next(id) {
            let through = distance[id] + usable[to].length_m();
            if distance.get(to).is_none_or(|&known| through < known) {
                distance.insert(to, through);
                previous.insert(to, id);
                queue.push(Reverse((millimetres(through), to)));
            }
        }
    }
    let (&end, &length) = distance
        .iter()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .expect("the start edge itself");
    let mut path = vec![end];
    while let Some(&before) = previous.get(path[path.len() - 1]) {
        path.push(before);
    }
    path.reverse();
    (length, path)
}

fn millimetres(metres: f64) -> u64 {
    (metres * 1000.0).round() as u64
}
