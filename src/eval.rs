//! The evaluation grid: every policy on exactly the same scenarios and seeds, scored by
//! the same loop. Each cell (policy x UAVs x stations x seed) is a separate `skylane run`
//! process, because libsumo holds one simulation per process; `--jobs` of them run at
//! once. A finished cell leaves a `DONE` marker, so an interrupted grid resumes where it
//! stopped.

pub mod slurm;
pub mod summary;

use std::ffi::OsString;
use std::fmt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use anyhow::{Context, bail};

pub use summary::{GroupBy, MeanCi, metric_value, summarise_file};

/// The marker a cell's directory gets once its run ended well; only such cells count
/// as done, under either executor.
pub const DONE: &str = "DONE";

/// File in eval's output directory recording the settings its cells ran under, so a
/// resumed grid is not mixed with cells run under others.
pub const CELL_SETTINGS: &str = "cell-settings.toml";

/// Refuses to resume the grid in `out` when its finished cells ran under other settings
/// than `now`, naming the first that differs. A directory whose cells predate the record,
/// or with no finished cell, is accepted.
pub fn check_cell_settings(out: &Path, now: &toml::Table) -> anyhow::Result<()> {
    let path = out.join(CELL_SETTINGS);
    if !path.is_file() || !any_cell_done(out) {
        return Ok(());
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read '{}'", path.display()))?;
    let before: toml::Table =
        toml::from_str(&text).with_context(|| format!("cannot parse '{}'", path.display()))?;
    // Through text, as the record went, so a value compares equal to itself read back.
    let now: toml::Table = toml::from_str(&toml::to_string(now)?)?;
    match first_difference("", &before.into(), &now.into()) {
        None => Ok(()),
        Some(difference) => bail!(
            "'{}' holds cells finished under other settings ({difference}); rerun with those, \
             or give another --out",
            out.display()
        ),
    }
}

/// Writes `settings` as the record [`check_cell_settings`] compares with.
pub fn record_cell_settings(out: &Path, settings: &toml::Table) -> anyhow::Result<()> {
    let path = out.join(CELL_SETTINGS);
    std::fs::write(&path, toml::to_string(settings)?)
        .with_context(|| format!("cannot write '{}'", path.display()))
}

/// Whether any cell under `out` has its `DONE` marker.
fn any_cell_done(out: &Path) -> bool {
    let Ok(entries) = std::fs::read_dir(out.join("cells")) else {
        return false;
    };
    entries
        .flatten()
        .any(|entry| entry.path().join(DONE).is_file())
}

/// The first key (dotted) whose value differs between two records, with both values.
fn first_difference(at: &str, before: &toml::Value, now: &toml::Value) -> Option<String> {
    let (toml::Value::Table(before), toml::Value::Table(now)) = (before, now) else {
        return (before != now).then(|| format!("{at} was {before}, now {now}"));
    };
    let keys: std::collections::BTreeSet<&String> = before.keys().chain(now.keys()).collect();
    keys.into_iter().find_map(|key| {
        let path = if at.is_empty() {
            key.clone()
        } else {
            format!("{at}.{key}")
        };
        match (before.get(key), now.get(key)) {
            (Some(b), Some(n)) => first_difference(&path, b, n),
            (b, n) => Some(format!("{path} was {}, now {}", shown(b), shown(n))),
        }
    })
}

/// A record's value as the refusal shows it.
fn shown(value: Option<&toml::Value>) -> String {
    value.map_or_else(|| "unset".to_string(), toml::Value::to_string)
}

/// One cell of the grid.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Cell {
    /// Policy name.
    pub policy: String,
    /// UAVs: generated per episode, or a scenario's own `uavs-N.rou.xml`.
    pub uavs: usize,
    /// Terrestrial base stations.
    pub stations: usize,
    /// Seed index; the cell's base seed is `seed_base + 1000 * seed`.
    pub seed: u64,
}

impl Cell {
    /// Directory of the cell under the grid's output directory (a `python:` policy's
    /// colons become underscores).
    pub fn dir(&self, out: &Path) -> PathBuf {
        out.join("cells").join(format!(
            "{}-u{}-s{}-seed{}",
            self.policy.replace(':', "_"),
            self.uavs,
            self.stations,
            self.seed
        ))
    }
}

/// An API key for the cells, handed over in their environment (`OPENAI_API_KEY`), never
/// on their command line or in a file; `Debug` does not show it.
#[derive(Clone, Default)]
pub struct CellApiKey(pub Option<String>);

impl fmt::Debug for CellApiKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.0.is_some() {
            "<redacted>"
        } else {
            "None"
        })
    }
}

/// The grid to run.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Scenario file every cell loads: the resolved one eval writes to its output
    /// directory, so each setting reaches the cells without naming its flag again.
    pub scenario: PathBuf,
    /// The scenario's directory, where `uavs-N.rou.xml` demand files may be.
    pub demand_dir: PathBuf,
    /// Policies.
    pub policies: Vec<String>,
    /// UAV counts.
    pub uavs: Vec<usize>,
    /// Station counts.
    pub stations: Vec<usize>,
    /// Episodes per cell.
    pub episodes: u64,
    /// Seeds per (policy, UAVs, stations).
    pub seeds: u64,
    /// Base seed.
    pub seed_base: u64,
    /// Directory with one checkpoint per learning policy (`ROOT/<policy>`).
    pub checkpoint_root: Option<PathBuf>,
    /// Further `skylane run` arguments for every cell (run options such as `--llm-log`,
    /// which are not scenario settings).
    pub extra_args: Vec<String>,
    /// The resolved scenario's API key, if any.
    pub api_key: CellApiKey,
}

impl Grid {
    /// The directory of a scenario given as a directory or a file, where its own
    /// `uavs-N.rou.xml` may be.
    pub fn demand_dir_of(scenario: &Path) -> PathBuf {
        if scenario.is_dir() {
            scenario.to_path_buf()
        } else {
            scenario.parent().unwrap_or(Path::new(".")).to_path_buf()
        }
    }

    /// All cells, checking the grid is not empty.
    pub fn cells(&self) -> anyhow::Result<Vec<Cell>> {
        for (name, empty) in [
            ("--policies", self.policies.is_empty()),
            ("--uavs", self.uavs.is_empty()),
            ("--stations", self.stations.is_empty()),
            ("--seeds", self.seeds == 0),
            ("--episodes", self.episodes == 0),
        ] {
            if empty {
                bail!("the evaluation grid is empty: {name} names nothing");
            }
        }
        let mut cells = Vec::new();
        for policy in &self.policies {
            for &uavs in &self.uavs {
                for &stations in &self.stations {
                    for seed in 0..self.seeds {
                        cells.push(Cell {
                            policy: policy.clone(),
                            uavs,
                            stations,
                            seed,
                        });
                    }
                }
            }
        }
        Ok(cells)
    }
}

impl Grid {
    /// How a cell flies `uavs` UAVs: a scenario that brings `uavs-N.rou.xml` files keeps
    /// flying them; any other draws its demand per episode (`--uavs N`).
    fn demand_args(&self, uavs: usize) -> Vec<OsString> {
        let file = self.demand_dir.join(format!("uavs-{uavs}.rou.xml"));
        if file.is_file() {
            vec!["--demand".into(), file.into()]
        } else {
            vec!["--uavs".into(), uavs.to_string().into()]
        }
    }

    /// The `skylane run` arguments every cell shares: the resolved scenario, the episodes
    /// and the forwarded run options.
    pub fn common_args(&self) -> Vec<OsString> {
        let mut args: Vec<OsString> = vec!["run".into(), "--scenario".into()];
        args.push(self.scenario.clone().into());
        args.extend(["--episodes".into(), self.episodes.to_string().into()]);
        args.extend(self.extra_args.iter().map(OsString::from));
        args
    }

    /// The `skylane run` arguments of one cell, after [`Grid::common_args`] and before
    /// its `--out`: demand, policy, stations, seed and checkpoint.
    pub fn cell_args(&self, cell: &Cell) -> anyhow::Result<Vec<OsString>> {
        let seed = self.seed_base + 1000 * cell.seed;
        let mut args: Vec<OsString> = vec!["--policy".into(), cell.policy.clone().into()];
        args.extend(self.demand_args(cell.uavs));
        args.extend(["--stations".into(), cell.stations.to_string().into()]);
        args.extend(["--seed".into(), seed.to_string().into()]);
        if let Some(root) = &self.checkpoint_root {
            let checkpoint = root.join(&cell.policy);
            // A policy without its directory gets none and fails in its own run, which
            // names the missing checkpoint; the other cells still run.
            if checkpoint.is_dir() {
                args.extend(["--checkpoint".into(), checkpoint.into()]);
            }
        }
        Ok(args)
    }
}

fn spawn(exe: &Path, grid: &Grid, cell: &Cell, dir: &Path) -> anyhow::Result<Child> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create '{}'", dir.display()))?;
    let log = std::fs::File::create(dir.join("run.log"))
        .with_context(|| format!("cannot create '{}'", dir.join("run.log").display()))?;
    let mut command = Command::new(exe);
    if let Some(key) = &grid.api_key.0 {
        command.env(crate::session::API_KEY_VAR, key);
    }
    command
        .args(grid.common_args())
        .args(grid.cell_args(cell)?)
        .arg("--out")
        .arg(dir)
        .stdout(log.try_clone()?)
        .stderr(log)
        .stdin(Stdio::null())
        .spawn()
        .with_context(|| format!("cannot start '{}'", exe.display()))
}

/// Runs every cell not yet done, `jobs` processes at a time; returns how many ran.
pub fn run_grid(
    grid: &Grid,
    out: &Path,
    jobs: usize,
    mut progress: impl FnMut(&Cell, bool),
) -> anyhow::Result<usize> {
    if jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    let exe = std::env::current_exe().context("cannot locate the skylane executable")?;
    let mut pending = pending_cells(grid, out, &mut progress)?;
    pending.reverse();
    let ran = pending.len();
    let mut running: Vec<(Cell, Child)> = Vec::new();
    while !pending.is_empty() || !running.is_empty() {
        while running.len() < jobs {
            let Some(cell) = pending.pop() else { break };
            let child = spawn(&exe, grid, &cell, &cell.dir(out))?;
            running.push((cell, child));
        }
        if let Err(err) = reap_finished(&mut running, out, &mut progress) {
            for (_, mut child) in running {
                let _ = child.kill();
                let _ = child.wait();
            }
            return Err(err);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(ran)
}

/// The cells without a `DONE` marker, in grid order; reports the others as done before.
pub fn pending_cells(
    grid: &Grid,
    out: &Path,
    progress: &mut impl FnMut(&Cell, bool),
) -> anyhow::Result<Vec<Cell>> {
    let pending: Vec<Cell> = grid
        .cells()?
        .into_iter()
        .filter(|cell| {
            let done = cell.dir(out).join(DONE).is_file();
            if done {
                progress(cell, true);
            }
            !done
        })
        .collect();
    Ok(pending)
}

/// Marks the cells whose process ended well as done and drops them from `running`; the
/// first that failed is an error naming its directory and the last line of its log
/// (cells that finished well beside it are still marked done).
fn reap_finished(
    running: &mut Vec<(Cell, Child)>,
    out: &Path,
    progress: &mut impl FnMut(&Cell, bool),
) -> anyhow::Result<()> {
    let mut failure = None;
    let mut index = 0;
    while index < running.len() {
        let Some(status) = running[index].1.try_wait()? else {
            index += 1;
            continue;
        };
        let (cell, _) = running.swap_remove(index);
        let dir = cell.dir(out);
        if status.success() {
            std::fs::write(dir.join(DONE), b"")?;
            progress(&cell, false);
        } else if failure.is_none() {
            failure = Some(anyhow::anyhow!(
                "cell {} failed ({status}): {}",
                dir.display(),
                last_log_line(&dir)
            ));
        }
    }
    failure.map_or(Ok(()), Err)
}

/// The last non-empty line of a cell's `run.log`: its error, when it failed.
fn last_log_line(dir: &Path) -> String {
    let log = std::fs::read_to_string(dir.join("run.log")).unwrap_or_default();
    log.lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .to_string()
}

/// Metrics aggregated in `summary.csv`, by their `episodes.csv` column names.
pub const METRICS: [&str; 10] = [
    "total_reward",
    "transport_reward",
    "telecom_reward",
    "meta_return",
    "collision_rate",
    "collision_episode",
    "steps",
    "uav_steps",
    "mean_speed",
    "shield_override_rate",
];

/// Builds `eval.csv` (one row per cell x episode) and `summary.csv` (means and 95%
/// confidence intervals per policy x UAVs x stations) from the cells' episodes.
pub fn aggregate(grid: &Grid, out: &Path) -> anyhow::Result<usize> {
    let eval_path = out.join("eval.csv");
    let mut eval = csv::Writer::from_path(&eval_path)
        .with_context(|| format!("cannot create '{}'", eval_path.display()))?;
    let mut rows = 0;
    for (n, cell) in grid.cells()?.iter().enumerate() {
        rows += append_cell(&mut eval, n == 0, cell, out)?;
    }
    eval.flush()?;
    drop(eval);
    let by = ["policy", "uavs_grid=uavs", "stations"].map(GroupBy::parse);
    summarise_file(&eval_path, &by, &METRICS, &out.join("summary.csv"))?;
    Ok(rows)
}

/// Appends a cell's episodes to `eval.csv`, with the header first when `first`; returns
/// the rows appended.
fn append_cell(
    eval: &mut csv::Writer<std::fs::File>,
    first: bool,
    cell: &Cell,
    out: &Path,
) -> anyhow::Result<usize> {
    // CSV or Parquet, whichever the cell wrote; the fields come back as the CSV's text.
    let path = crate::trace::trace_file(&cell.dir(out), "episodes");
    let table = crate::trace::read_table(&path)?;
    for metric in METRICS {
        if !table.header.iter().any(|h| h == metric) {
            bail!("'{}' has no column {metric}", path.display());
        }
    }
    if first {
        let mut full = vec!["uavs_grid", "stations", "seed_index"];
        full.extend(table.header.iter().map(String::as_str));
        eval.write_record(&full)?;
    }
    for record in &table.rows {
        let mut full = vec![
            cell.uavs.to_string(),
            cell.stations.to_string(),
            cell.seed.to_string(),
        ];
        full.extend(record.iter().cloned());
        eval.write_record(&full)?;
    }
    Ok(table.rows.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_grids_are_rejected() {
        let grid = Grid {
            scenario: PathBuf::from("."),
            demand_dir: PathBuf::from("."),
            policies: vec!["rule".into()],
            uavs: vec![],
            stations: vec![5],
            episodes: 1,
            seeds: 1,
            seed_base: 0,
            checkpoint_root: None,
            extra_args: vec![],
            api_key: CellApiKey::default(),
        };
        let err = grid.cells().unwrap_err().to_string();
        assert!(err.contains("--uavs"), "{err}");
    }
}
