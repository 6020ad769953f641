//! Gradient steps of our DDQN on chosen rows of a checkpoint's replay, for
//! `scripts/sb3_update_check.py`, which takes the same steps with SB3's DQN and compares.
//!
//! ```text
//! cargo run --release -p agents --example ddqn_replay_updates -- CHECKPOINT ROWS OUT MARKS
//! ```
//!
//! CHECKPOINT is a `skylane train` checkpoint directory; ROWS a file of little-endian u32
//! replay rows, one mini-batch of `batch_size` rows per update; MARKS comma-separated update
//! counts (e.g. `1,10,100`). After each mark the learner is saved to OUT/after-<mark>/.
//! The target is always the target net's own argmax (`next_action_by = "target"`, plain
//! DQN), as SB3's is, whatever the checkpoint was trained with.

use std::path::{Path, PathBuf};

use agents::rl::{DdqnConfig, DdqnPolicy, NextActionBy, Trainable};
use anyhow::{Context, bail};

fn main() {
    if let Err(e) = run(std::env::args().skip(1).collect()) {
        eprintln!("ddqn_replay_updates: {e:#}");
        std::process::exit(2);
    }
}

fn run(args: Vec<String>) -> anyhow::Result<()> {
    let [checkpoint, rows, out, marks] = args.as_slice() else {
        bail!(
            "usage: ddqn_replay_updates CHECKPOINT ROWS OUT MARKS (got {} arguments)",
            args.len()
        );
    };
    let marks = parse_marks(marks)?;
    let mut policy = plain_dqn_from(Path::new(checkpoint))?;
    let rows = read_rows(Path::new(rows))?;
    let batch = policy.config().batch_size;
    let needed = marks.last().copied().unwrap_or(0) * batch;
    if rows.len() < needed {
        bail!(
            "{rows_path}: {} rows, the last mark needs {needed}",
            rows.len(),
            rows_path = args[1]
        );
    }
    for (update, batch_rows) in rows.chunks(batch).take(needed / batch).enumerate() {
        policy.update_on_rows(batch_rows)?;
        if marks.contains(&(update + 1)) {
            let dir = PathBuf::from(out).join(format!("after-{}", update + 1));
            policy.save_checkpoint(&dir)?;
        }
    }
    Ok(())
}

/// Increasing update counts from `1,10,100`.
fn parse_marks(text: &str) -> anyhow::Result<Vec<usize>> {
    let marks: Vec<usize> = text
        .split(',')
        .map(|m| {
            m.trim()
                .parse()
                .with_context(|| format!("MARKS: {m:?} is not a count"))
        })
        .collect::<anyhow::Result<_>>()?;
    if marks.is_empty() || marks.contains(&0) || !marks.is_sorted() {
        bail!("MARKS must be increasing positive counts, got {text:?}");
    }
    Ok(marks)
}

/// The checkpoint's learner with its own settings, but SB3's plain-DQN target.
fn plain_dqn_from(dir: &Path) -> anyhow::Result<DdqnPolicy> {
    let manifest = dir.join("rl-manifest.json");
    let text = std::fs::read_to_string(&manifest)
        .with_context(|| format!("reading {}", manifest.display()))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", manifest.display()))?;
    let config: DdqnConfig = serde_json::from_value(value["config"].clone())
        .with_context(|| format!("{}: config is not a DDQN config", manifest.display()))?;
    let mut policy = DdqnPolicy::new(DdqnConfig {
        next_action_by: NextActionBy::Target,
        ..config
    })?;
    policy.load_checkpoint(dir)?;
    Ok(policy)
}

fn read_rows(path: &Path) -> anyhow::Result<Vec<usize>> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    if bytes.len() % 4 != 0 {
        bail!(
            "{}: {} bytes is not a whole number of u32 rows",
            path.display(),
            bytes.len()
        );
    }
    Ok(bytes
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
        .collect())
}
