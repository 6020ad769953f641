//! A SUMO config (`.sumocfg`) as skylane reads it: the files it names.

use std::path::{Path, PathBuf};

use anyhow::Context;

/// The files a SUMO config names, read by [`SumoFiles::read`].
#[derive(Clone, Debug)]
pub struct SumoFiles {
    /// The network (`net-file`).
    pub net: PathBuf,
    /// The route files (`route-files`), possibly none.
    pub routes: Vec<PathBuf>,
    /// The additional files (`additional-files`), possibly none.
    pub additionals: Vec<PathBuf>,
}

impl SumoFiles {
    /// Reads a SUMO config (`.sumocfg`): the network and route files it names.
    pub fn read(config: &Path) -> anyhow::Result<SumoFiles> {
        let text = std::fs::read_to_string(config)
            .with_context(|| format!("cannot read SUMO config '{}'", config.display()))?;
        let doc = roxmltree::Document::parse(&text).map_err(|err| {
            anyhow::anyhow!("SUMO config '{}' is not valid XML: {err}", config.display())
        })?;
        let base = config.parent().unwrap_or(Path::new("."));
        let net = doc
            .descendants()
            .find(|node| node.has_tag_name("net-file"))
            .and_then(|node| node.attribute("value"))
            .with_context(|| format!("SUMO config '{}' names no net-file", config.display()))?;
        let listed = |tag: &str| -> Vec<PathBuf> {
            doc.descendants()
                .filter(|node| node.has_tag_name(tag))
                .filter_map(|node| node.attribute("value"))
                .flat_map(|value| value.split(',').map(|part| base.join(part.trim())))
                .collect()
        };
        Ok(SumoFiles {
            net: base.join(net),
            routes: listed("route-files"),
            additionals: listed("additional-files"),
        })
    }

    /// Reads the network.
    pub fn network(&self) -> anyhow::Result<super::Network> {
        super::Network::read(&self.net)
    }
}
