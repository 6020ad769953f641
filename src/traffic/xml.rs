//! An episode's demand as a SUMO route file.

use std::fmt::Write;

use super::draw::Placement;
use super::routes::Route;
use crate::scenario::VTypeSection;

/// The vehicles of one episode, ready to write.
pub struct DemandFile<'a> {
    /// The episode's seed, named in the file's comment.
    pub seed: u64,
    /// The vTypes to define, by id (those the SUMO config does not define itself).
    pub vtypes: Vec<(&'a str, &'a VTypeSection)>,
    /// The routes the placements refer to.
    pub routes: &'a [Route],
    /// Every vehicle with its id and vType id, in departure order.
    pub vehicles: Vec<(String, &'a str, &'a Placement)>,
}

impl DemandFile<'_> {
    /// The file's text.
    pub fn render(&self) -> String {
        let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            out,
            "<!-- Drawn by skylane from seed {}: every vehicle departs at t = 0. -->",
            self.seed
        );
        out.push_str("<routes>\n");
        for (id, vtype) in &self.vtypes {
            out.push_str(&vtype_element(id, vtype));
        }
        for (id, vtype, placement) in &self.vehicles {
            out.push_str(&self.vehicle_element(id, vtype, placement));
        }
        out.push_str("</routes>\n");
        out
    }

    fn vehicle_element(&self, id: &str, vtype: &str, placement: &Placement) -> String {
        let route = &self.routes[placement.route];
        // SUMO's desired speed is speedFactor x the lane's limit; rounded up, so it never
        // falls below the departure speed, which SUMO would refuse.
        let factor = (placement.desired_mps / placement.lane_speed_mps * 1e6).ceil() / 1e6;
        // Only physical overlap blocks insertion: the draw keeps the gaps, and SUMO's own
        // safe-gap checks would hold some vehicles back past t = 0.
        format!(
            "    <vehicle id=\"{}\" type=\"{}\" depart=\"0.00\" departLane=\"{}\" departPos=\"{:.2}\" departSpeed=\"{:.2}\" speedFactor=\"{factor:.6}\" insertionChecks=\"collision\">\n        <route edges=\"{}\"/>\n    </vehicle>\n",
            escape(id),
            escape(vtype),
            placement.lane,
            placement.depart_pos_m,
            placement.depart_speed_mps,
            escape(&route.edges_from(placement.edge)),
        )
    }
}

fn vtype_element(id: &str, vtype: &VTypeSection) -> String {
    let mut out = format!("    <vType id=\"{}\"", escape(id));
    for (name, value) in vtype.sumo_attributes() {
        let _ = write!(out, " {name}=\"{}\"", escape(&value));
    }
    out.push_str("/>\n");
    out
}

/// Escapes the five characters XML gives a meaning to.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}
