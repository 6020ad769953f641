//! What skylane reads from a SUMO network (`.net.xml`) without starting SUMO: its edges,
//! their lanes, which vehicle classes each lane permits, and the lanes' shapes. Positions
//! are network coordinates, as in SUMO's own outputs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

/// One lane of an edge.
#[derive(Clone, Debug, PartialEq)]
pub struct Lane {
    /// SUMO's lane index; 0 is the rightmost lane.
    pub index: i32,
    /// Vehicle classes the lane is restricted to (`allow`), if it names any.
    pub allow: Option<Vec<String>>,
    /// Vehicle classes barred from the lane (`disallow`).
    pub disallow: Vec<String>,
    /// Centre line, in network coordinates (m).
    pub shape: Vec<[f64; 2]>,
    /// Length along the lane (m).
    pub length_m: f64,
    /// Speed limit (m/s).
    pub speed_mps: f64,
}

impl Lane {
    /// Whether vehicles of class `vclass` may drive on it, with SUMO's rules: an `allow`
    /// list admits only what it names, otherwise every class not disallowed may.
    pub fn permits(&self, vclass: &str) -> bool {
        let named = |list: &[String]| list.iter().any(|c| c == vclass || c == "all");
        match &self.allow {
            Some(allow) => named(allow),
            None => !named(&self.disallow),
        }
    }
}

/// One edge (a road), with its lanes.
#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    /// SUMO's edge id.
    pub id: String,
    /// Junction-internal edges (`function="internal"`) connect roads inside a junction.
    pub internal: bool,
    /// Its lanes.
    pub lanes: Vec<Lane>,
}

impl Edge {
    /// The edge's centre line: the mean of its lanes' shapes point by point, or the
    /// middle lane's shape when the lanes have different numbers of points.
    pub fn centre_line(&self) -> Vec<[f64; 2]> {
        let Some(first) = self.lanes.first() else {
            return Vec::new();
        };
        if self
            .lanes
            .iter()
            .any(|l| l.shape.len() != first.shape.len())
        {
            return self.lanes[self.lanes.len() / 2].shape.clone();
        }
        let n = self.lanes.len() as f64;
        (0..first.shape.len())
            .map(|i| {
                let sum = self.lanes.iter().fold([0.0, 0.0], |acc, lane| {
                    [acc[0] + lane.shape[i][0], acc[1] + lane.shape[i][1]]
                });
                [sum[0] / n, sum[1] / n]
            })
            .collect()
    }

    /// Whether any lane of the edge admits vehicles of class `vclass`.
    pub fn usable_by(&self, vclass: &str) -> bool {
        self.lanes.iter().any(|lane| lane.permits(vclass))
    }

    /// Its length (m): its first lane's, as netconvert gives every lane of an edge one.
    pub fn length_m(&self) -> f64 {
        self.lanes.first().map_or(0.0, |lane| lane.length_m)
    }
}

/// A SUMO network as skylane reads it.
#[derive(Clone, Debug)]
pub struct Network {
    /// The `.net.xml` it was read from.
    pub path: PathBuf,
    /// Every edge, junction-internal ones included, in file order.
    pub edges: Vec<Edge>,
    /// The road edges each road edge leads to (its `<connection>`s), in file order.
    pub successors: BTreeMap<String, Vec<String>>,
}

impl Network {
    /// Reads a `.net.xml`, with a one-line error naming it when it cannot.
    pub fn read(path: &Path) -> anyhow::Result<Network> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read network '{}'", path.display()))?;
        let doc = roxmltree::Document::parse(&text).map_err(|err| {
            anyhow::anyhow!("network '{}' is not valid XML: {err}", path.display())
        })?;
        let edges = doc
            .root_element()
            .children()
            .filter(|node| node.has_tag_name("edge"))
            .map(|node| read_edge(&node))
            .collect::<Result<Vec<_>, String>>()
            .map_err(|err| anyhow::anyhow!("network '{}': {err}", path.display()))?;
        if edges.is_empty() {
            bail!("network '{}' has no edges", path.display());
        }
        Ok(Network {
            path: path.to_path_buf(),
            edges,
            successors: read_connections(&doc),
        })
    }

    /// The road edge with the most lanes among those vehicles of class `vclass` may use
    /// (junction-internal edges aside); the first such edge on a tie.
    pub fn widest_edge_for(&self, vclass: &str) -> Option<&Edge> {
        self.edges
            .iter()
            .filter(|edge| !edge.internal && edge.usable_by(vclass))
            .fold(None, |widest: Option<&Edge>, edge| match widest {
                Some(w) if w.lanes.len() >= edge.lanes.len() => Some(w),
                _ => Some(edge),
            })
    }

    /// The roads UAVs of class `vclass` may use, as the station layouts see them: the
    /// centre lines of those edges (junction-internal ones aside) and the network's extent.
    pub fn roads_for(&self, vclass: &str) -> anyhow::Result<channel::Roads> {
        let Some(bounds) = self.bounds() else {
            bail!(
                "network '{}' has no lanes with a usable shape",
                self.path.display()
            );
        };
        let lines: Vec<Vec<[f64; 2]>> = self
            .edges
            .iter()
            .filter(|edge| !edge.internal && edge.usable_by(vclass))
            .map(Edge::centre_line)
            .collect();
        Ok(channel::Roads::new(&lines, bounds))
    }

    /// The extent of every lane shape: ([x_min, y_min], [x_max, y_max]).
    pub fn bounds(&self) -> Option<([f64; 2], [f64; 2])> {
        let points = self
            .edges
            .iter()
            .flat_map(|edge| &edge.lanes)
            .flat_map(|lane| &lane.shape);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
        lo[0].is_finite().then_some((lo, hi))
    }

    /// The edge called `id`.
    pub fn edge(&self, id: &str) -> Option<&Edge> {
        self.edges.iter().find(|edge| edge.id == id)
    }
}

/// Which road edge leads to which: the `<connection>`s between non-internal edges.
fn read_connections(doc: &roxmltree::Document<'_>) -> BTreeMap<String, Vec<String>> {
    let mut successors: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let connections = doc
        .root_element()
        .children()
        .filter(|node| node.has_tag_name("connection"));
    for connection in connections {
        let (Some(from), Some(to)) = (connection.attribute("from"), connection.attribute("to"))
        else {
            continue;
        };
        if from.starts_with(':') || to.starts_with(':') {
            continue;
        }
        let next = successors.entry(from.to_string()).or_default();
        if !next.iter().any(|edge| edge == to) {
            next.push(to.to_string());
        }
    }
    successors
}

fn read_edge(node: &roxmltree::Node<'_, '_>) -> Result<Edge, String> {
    let id = node.attribute("id").ok_or("an edge has no id")?.to_string();
    let lanes = node
        .children()
        .filter(|child| child.has_tag_name("lane"))
        .map(|lane| read_lane(&lane).map_err(|err| format!("edge '{id}': {err}")))
        .collect::<Result<Vec<_>, String>>()?;
    Ok(Edge {
        internal: node.attribute("function") == Some("internal"),
        id,
        lanes,
    })
}

fn read_lane(node: &roxmltree::Node<'_, '_>) -> Result<Lane, String> {
    let index = node
        .attribute("index")
        .and_then(|index| index.parse().ok())
        .ok_or("a lane without a whole-number index")?;
    let classes = |name: &str| -> Option<Vec<String>> {
        node.attribute(name)
            .map(|list| list.split_whitespace().map(String::from).collect())
    };
    let shape: Vec<[f64; 2]> = node
        .attribute("shape")
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|point| {
            let (x, y) = point.split_once(',')?;
            // A 3D shape has a third, ignored coordinate after y.
            let y = y.split(',').next()?;
            Some([x.parse().ok()?, y.parse().ok()?])
        })
        .collect();
    let number = |name: &str| node.attribute(name).and_then(|v| v.parse::<f64>().ok());
    let length_m = number("length").unwrap_or_else(|| polyline_length(&shape));
    Ok(Lane {
        index,
        allow: classes("allow"),
        disallow: classes("disallow").unwrap_or_default(),
        length_m,
        // SUMO's default lane speed when a network gives none.
        speed_mps: number("speed").unwrap_or(13.89),
        shape,
    })
}

/// The length of a polyline (m).
fn polyline_length(points: &[[f64; 2]]) -> f64 {
    points
        .windows(2)
        .map(|pair| (pair[1][0] - pair[0][0]).hypot(pair[1][1] - pair[0][1]))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lane(allow: Option<&str>, disallow: &str) -> Lane {
        Lane {
            index: 0,
            allow: allow.map(|a| a.split_whitespace().map(String::from).collect()),
            disallow: disallow.split_whitespace().map(String::from).collect(),
            shape: Vec::new(),
            length_m: 100.0,
            speed_mps: 20.0,
        }
    }

    #[test]
    fn permissions_follow_sumo() {
        assert!(lane(None, "").permits("passenger"));
        assert!(!lane(None, "pedestrian passenger").permits("passenger"));
        assert!(lane(Some("passenger bus"), "").permits("passenger"));
        assert!(!lane(Some("bus"), "").permits("passenger"));
        assert!(lane(Some("all"), "").permits("drone"));
    }

    #[test]
    fn reads_edges_lanes_and_the_widest_usable_edge() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("n.net.xml");
        std::fs::write(
            &path,
            r#"<net>
              <edge id=":j_0" function="internal"><lane id=":j_0_0" index="0" shape="0,0 1,1"/></edge>
              <edge id="a"><lane id="a_0" index="0" shape="0,0 100,0"/><lane id="a_1" index="1" shape="0,3 100,3"/></edge>
              <edge id="b"><lane id="b_0" index="0" allow="bus" shape="100,0 200,50"/>
                <lane id="b_1" index="1" allow="bus" shape="100,3 200,53"/><lane id="b_2" index="2" allow="bus" shape="100,6 200,56"/></edge>
            </net>"#,
        )
        .unwrap();
        let net = Network::read(&path).unwrap();
        assert_eq!(net.edges.len(), 3);
        assert_eq!(net.widest_edge_for("passenger").unwrap().id, "a");
        assert_eq!(net.widest_edge_for("bus").unwrap().id, "b");
        assert_eq!(net.bounds(), Some(([0.0, 0.0], [200.0, 56.0])));
        std::fs::write(&path, "<net><edge/></net>").unwrap();
        let err = Network::read(&path).unwrap_err().to_string();
        assert!(err.contains("n.net.xml") && err.contains("no id"), "{err}");
    }
}
