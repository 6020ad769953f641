//! The demand files SUMO reads (`.rou.xml`): which vehicles of the UAV type they bring,
//! and that type's vehicle class.

use std::path::{Path, PathBuf};

use anyhow::Context;

/// A demand file's text, with a one-line error naming it.
fn read_demand(file: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(file)
        .with_context(|| format!("cannot read demand file '{}'", file.display()))
}

/// A demand file's XML, with a one-line error naming it.
fn parse_demand<'a>(file: &Path, text: &'a str) -> anyhow::Result<roxmltree::Document<'a>> {
    roxmltree::Document::parse(text)
        .map_err(|err| anyhow::anyhow!("demand file '{}' is not valid XML: {err}", file.display()))
}

/// Counts the vehicles, flows and trips of vType `uav_type` in the demand files, so a
/// demand without UAVs fails before SUMO starts.
pub fn count_uav_demand(files: &[PathBuf], uav_type: &str) -> anyhow::Result<usize> {
    let mut count = 0;
    for file in files {
        let text = read_demand(file)?;
        let doc = parse_demand(file, &text)?;
        count += doc
            .descendants()
            .filter(|node| matches!(node.tag_name().name(), "vehicle" | "flow" | "trip"))
            .filter(|node| node.attribute("type") == Some(uav_type))
            .count();
    }
    Ok(count)
}

/// The ids of the UAVs (vType `uav_type`) the demand files can bring, in file order: each
/// vehicle and trip, and each vehicle of a flow with a `number` (SUMO names them
/// `<flow>.<i>`). A flow without a `number` has no fixed set of ids and is refused.
pub fn uav_ids_in_demand(files: &[PathBuf], uav_type: &str) -> anyhow::Result<Vec<String>> {
    let mut ids = Vec::new();
    for file in files {
        let text = read_demand(file)?;
        let doc = parse_demand(file, &text)?;
        let uavs = doc
            .descendants()
            .filter(|node| node.attribute("type") == Some(uav_type));
        for node in uavs {
            let id = node.attribute("id").unwrap_or_default();
            match node.tag_name().name() {
                "vehicle" | "trip" => ids.push(id.to_string()),
                "flow" => ids.extend(flow_ids(node, id, file)?),
                _ => {}
            }
        }
    }
    Ok(ids)
}

fn flow_ids(node: roxmltree::Node, id: &str, file: &Path) -> anyhow::Result<Vec<String>> {
    let number: usize = node
        .attribute("number")
        .and_then(|n| n.parse().ok())
        .with_context(|| {
            format!(
                "flow '{id}' in '{}' has no 'number', so its UAVs have no fixed ids; give it one",
                file.display()
            )
        })?;
    Ok((0..number).map(|i| format!("{id}.{i}")).collect())
}

/// The vehicle class of vType `uav_type` in the demand files; SUMO's default,
/// `passenger`, when the type names none or is not found there.
pub fn vehicle_class(demand: &[PathBuf], uav_type: &str) -> anyhow::Result<String> {
    Ok(vtype_class(demand, uav_type)?.unwrap_or_else(|| "passenger".to_string()))
}

/// The vehicle class of vType `id` if one of `files` defines it (`passenger` when it
/// names none); `None` when none does.
pub fn vtype_class(files: &[PathBuf], id: &str) -> anyhow::Result<Option<String>> {
    for file in files {
        let text = read_demand(file)?;
        let doc = parse_demand(file, &text)?;
        let vtype = doc
            .descendants()
            .find(|node| node.has_tag_name("vType") && node.attribute("id") == Some(id));
        if let Some(vtype) = vtype {
            return Ok(Some(
                vtype.attribute("vClass").unwrap_or("passenger").to_string(),
            ));
        }
    }
    Ok(None)
}
