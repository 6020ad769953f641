//! Stations placed by hand as POIs in a SUMO additional file (netedit can edit them).

use std::path::Path;

use anyhow::{Context, bail};

/// One terrestrial station placed by hand in a SUMO additional file, as
/// `<poi type="tbs" x=".." y="..">` with optional `height`, `azimuth` and `power` params.
#[derive(Clone, Debug, PartialEq)]
pub struct StationPoi {
    /// The POI's id.
    pub id: String,
    /// Ground position (m, network coordinates).
    pub xy: [f64; 2],
    /// Antenna height (m), from the `height` param.
    pub height_m: Option<f64>,
    /// Sector-0 azimuth (degrees), from the `azimuth` param.
    pub azimuth_deg: Option<f64>,
    /// Transmit power (dBm), from the `power` param.
    pub tx_power_dbm: Option<f64>,
}

/// The `<poi type="tbs">` elements of a SUMO additional file, in file order; an error
/// naming the file when it cannot be read or holds none.
pub fn read_station_pois(path: &Path) -> anyhow::Result<Vec<StationPoi>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read station POI file '{}'", path.display()))?;
    let doc = roxmltree::Document::parse(&text).map_err(|err| {
        anyhow::anyhow!(
            "station POI file '{}' is not valid XML: {err}",
            path.display()
        )
    })?;
    let pois = doc
        .descendants()
        .filter(|node| node.has_tag_name("poi") && node.attribute("type") == Some("tbs"))
        .map(|node| read_poi(&node))
        .collect::<Result<Vec<_>, String>>()
        .map_err(|err| anyhow::anyhow!("station POI file '{}': {err}", path.display()))?;
    if pois.is_empty() {
        bail!(
            "station POI file '{}' has no <poi type=\"tbs\"> element",
            path.display()
        );
    }
    Ok(pois)
}

fn read_poi(node: &roxmltree::Node<'_, '_>) -> Result<StationPoi, String> {
    let id = node.attribute("id").unwrap_or("?").to_string();
    let number = |value: &str, what: &str| -> Result<f64, String> {
        value
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("poi '{id}': {what} '{value}' is not a number"))
    };
    let coordinate = |name: &str| -> Result<f64, String> {
        let value = node.attribute(name).ok_or_else(|| {
            format!("poi '{id}' has no {name} (only x/y POIs are read, not lon/lat)")
        })?;
        number(value, name)
    };
    let param = |key: &str| -> Result<Option<f64>, String> {
        node.children()
            .find(|child| child.has_tag_name("param") && child.attribute("key") == Some(key))
            .and_then(|child| child.attribute("value"))
            .map(|value| number(value, key))
            .transpose()
    };
    Ok(StationPoi {
        xy: [coordinate("x")?, coordinate("y")?],
        height_m: param("height")?,
        azimuth_deg: param("azimuth")?,
        tx_power_dbm: param("power")?,
        id,
    })
}
