//! `skylane plot`: PNG figures mirroring the seed paper's, from `train.csv` learning
//! curves and an `eval.csv` grid.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use serde_json::Value;

use crate::eval::{MeanCi, metric_value};
use crate::plot::{Axis, ChartText, Scale, Series, line_chart};

/// Reads `path` (CSV or Parquet) into a header and rows of strings.
fn read(path: &Path) -> anyhow::Result<(Vec<String>, Vec<Vec<String>>)> {
    let table = crate::trace::read_table(path)?;
    Ok((table.header, table.rows))
}

/// The position of column `name` in `header`, or an error naming the file.
fn index(header: &[String], name: &str, path: &Path) -> anyhow::Result<usize> {
    header
        .iter()
        .position(|h| h == name)
        .with_context(|| format!("'{}' has no column '{name}'", path.display()))
}

/// One training run's rows: episode, total, transport, telecom reward, steps.
type Run = Vec<[f64; 5]>;

/// The learning curves of a directory, and how their runs were made.
struct Curves {
    /// Runs by policy.
    runs: BTreeMap<String, Vec<Run>>,
    /// Each run's policy and what the run.json beside its train.csv says (`None`: none).
    made: Vec<(String, Option<Made>)>,
}

/// Learning curves found as `DIR/train.csv` or `DIR/*/train.csv`, by policy: each file
/// is one run, so seeds of one policy in sibling directories become one curve with a
/// confidence band.
fn learning_curves(dir: &Path) -> anyhow::Result<Curves> {
    let mut files = vec![dir.join("train.csv")];
    if let Ok(entries) = std::fs::read_dir(dir) {
        let mut subdirs: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path().join("train.csv")))
            .collect();
        subdirs.sort();
        files.extend(subdirs);
    }
    let mut curves = Curves {
        runs: BTreeMap::new(),
        made: Vec::new(),
    };
    for file in files.iter().filter(|f| f.is_file()) {
        let made = Made::read(&file.with_file_name("run.json"));
        for (policy, run) in read_runs(file)? {
            curves.made.push((policy.clone(), made.clone()));
            curves.runs.entry(policy).or_default().push(run);
        }
    }
    Ok(curves)
}

/// The runs in one train.csv, one per policy it names (one, as `skylane train` writes).
fn read_runs(file: &Path) -> anyhow::Result<BTreeMap<String, Run>> {
    let (header, rows) = read(file)?;
    let columns = [
        "episode",
        "total_reward",
        "transport_reward",
        "telecom_reward",
        "steps",
    ]
    .map(|name| index(&header, name, file));
    let policy = index(&header, "policy", file)?;
    let mut runs: BTreeMap<String, Run> = BTreeMap::new();
    for row in rows {
        let mut values = [0.0; 5];
        for (value, column) in values.iter_mut().zip(&columns) {
            let column = *column.as_ref().map_err(|e| anyhow::anyhow!("{e}"))?;
            *value = row[column].parse().unwrap_or(f64::NAN);
        }
        runs.entry(row[policy].clone()).or_default().push(values);
    }
    Ok(runs)
}

/// One policy's curve of `column`: a single run as a moving average with the window's
/// standard deviation as band; several runs (seeds) as the mean of their moving
/// averages with a 95% confidence interval over the runs, episode by episode.
fn curve_series(policy: &str, runs: &[Run], column: usize) -> Series {
    let longest = runs.iter().map(Vec::len).max().unwrap_or(0);
    let window = (longest / 20).max(1);
    let averaged: Vec<Vec<(f64, f64, f64)>> = runs
        .iter()
        .map(|run| {
            let points: Vec<(f64, f64)> = run.iter().map(|r| (r[0], r[column])).collect();
            moving(&points, window)
        })
        .collect();
    if let [single] = averaged.as_slice() {
        return Series {
            label: format!("{policy} (moving average of {window})"),
            points: single.clone(),
        };
    }
    let points = (0..longest)
        .map(|i| {
            let at: Vec<&(f64, f64, f64)> = averaged.iter().filter_map(|run| run.get(i)).collect();
            let means: Vec<f64> = at.iter().map(|p| p.1).collect();
            let ci = MeanCi::of(&means);
            (at[0].0, ci.mean, ci.half_width)
        })
        .collect();
    Series {
        label: runs_label(policy, runs, window),
        points,
    }
}

/// The legend of several runs; runs of unequal length (each stopped by its own
/// convergence test) say so, as the mean and CI past the shortest cover fewer runs.
fn runs_label(policy: &str, runs: &[Run], window: usize) -> String {
    let shortest = runs.iter().map(Vec::len).min().unwrap_or(0);
    let longest = runs.iter().map(Vec::len).max().unwrap_or(0);
    if shortest == longest {
        return format!(
            "{policy} ({} runs, moving average of {window}, 95% CI over runs)",
            runs.len()
        );
    }
    format!(
        "{policy} ({} runs of {shortest}-{longest} episodes, moving average of {window}, \
         95% CI over the runs still going)",
        runs.len()
    )
}

/// Moving average over a trailing window, with the window's standard deviation as band.
fn moving(points: &[(f64, f64)], window: usize) -> Vec<(f64, f64, f64)> {
    (0..points.len())
        .map(|i| {
            let slice = &points[i.saturating_sub(window - 1)..=i];
            let n = slice.len() as f64;
            let mean = slice.iter().map(|p| p.1).sum::<f64>() / n;
            let var = slice.iter().map(|p| (p.1 - mean).powi(2)).sum::<f64>() / n;
            (points[i].0, mean, var.sqrt())
        })
        .collect()
}

/// The series a grid row belongs to: its policy, marked when a shield ran, so one
/// eval.csv holding both modes draws each policy with and without the shield.
fn series_label(policy: &str, shield: Option<&str>) -> String {
    match shield {
        None | Some("none") | Some("") => policy.to_string(),
        Some(mode) => format!("{policy} + shield {mode}"),
    }
}

/// The learning-curve panels: column in a [`Run`], file-name part, title.
const LEARNING_PANELS: [(usize, &str, &str); 4] = [
    (1, "total", "Total reward per episode"),
    (2, "transport", "Transport reward per episode"),
    (3, "telecom", "Telecom reward per episode"),
    (4, "steps", "Steps per episode"),
];

/// The x axes of the eval-grid figures: file-name part, eval.csv column, axis label.
const EVAL_AXES: [(&str, &str, &str); 2] = [
    ("uavs", "uavs_grid", "UAVs per episode"),
    ("stations", "stations", "terrestrial base stations"),
];

/// The metrics of the eval-grid figures: eval.csv column, title, unit.
const EVAL_METRICS: [(&str, &str, &str); 6] = [
    ("total_reward", "Total reward", "reward per episode"),
    ("telecom_reward", "Telecom reward", "reward per episode"),
    ("collision_rate", "Collision rate", "collided UAVs / UAVs"),
    (
        "collision_episode",
        "Episodes with a collision",
        "fraction of episodes",
    ),
    ("steps", "Average steps", "decision steps per episode"),
    ("uav_steps", "UAV-steps", "UAV decision steps per episode"),
];

/// Writes every figure the data in `dir` supports; returns the files written.
pub fn plot_dir(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = plot_learning_curves(dir, &learning_curves(dir)?)?;
    let eval = dir.join("eval.csv");
    if eval.is_file() {
        written.extend(plot_eval_grid(dir, &eval)?);
    }
    if written.is_empty() {
        bail!(
            "'{}' holds no train.csv (or */train.csv) and no eval.csv to plot",
            dir.display()
        );
    }
    Ok(written)
}

/// Writes one learning-curve figure per panel into `dir`; returns the files written.
fn plot_learning_curves(dir: &Path, curves: &Curves) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    if curves.runs.is_empty() {
        return Ok(written);
    }
    let subtitle = learning_subtitle(curves);
    for (column, name, title) in LEARNING_PANELS {
        let series: Vec<Series> = curves
            .runs
            .iter()
            .map(|(policy, runs)| curve_series(policy, runs, column))
            .collect();
        let path = dir.join(format!("learning_{name}.png"));
        let y = if name == "steps" {
            Axis::new("decision steps", Scale::Count)
        } else {
            Axis::new("reward (sum over steps)", Scale::Real)
        };
        let text = ChartText {
            title: title.to_string(),
            subtitle: subtitle.clone(),
            x: Axis::new("training episode", Scale::Count),
            y,
        };
        line_chart(&path, &text, &series)?;
        written.push(path);
    }
    Ok(written)
}

/// The learning curves' subtitle: traffic and stations from the runs' run.json, and the
/// episodes and runs of each policy from their train.csv.
fn learning_subtitle(curves: &Curves) -> String {
    let made = if curves.made.iter().any(|(_, m)| m.is_none()) {
        // Without a run.json a curve cannot say what it flew, and says so.
        "traffic and stations: not recorded (no run.json beside train.csv)".to_string()
    } else {
        let traffic = by_policy(curves, |m| m.traffic.describe(true));
        let stations = by_policy(curves, |m| m.stations.clone());
        format!("traffic: {traffic}; stations: {stations}")
    };
    let episodes: Vec<String> = curves
        .runs
        .iter()
        .map(|(policy, runs)| {
            let lengths: Vec<usize> = runs.iter().map(Vec::len).collect();
            let count = match runs.len() {
                1 => "1 run".to_string(),
                n => format!("{n} runs"),
            };
            format!("{policy} {} ({count})", span(&lengths))
        })
        .collect();
    format!("{made}; episodes: {}", episodes.join(", "))
}

/// What `fact` says of the curves' runs: one phrase where they agree, else one per
/// policy, so a reader sees which policy flew what.
fn by_policy(curves: &Curves, fact: impl Fn(&Made) -> String) -> String {
    let mut facts: BTreeMap<&str, BTreeSet<String>> = BTreeMap::new();
    for (policy, made) in &curves.made {
        if let Some(made) = made {
            facts.entry(policy).or_default().insert(fact(made));
        }
    }
    let all: BTreeSet<String> = facts.values().flatten().cloned().collect();
    if all.len() <= 1 {
        return join(&all);
    }
    let each: Vec<String> = facts
        .iter()
        .map(|(policy, set)| format!("{policy} {}", join(set)))
        .collect();
    each.join(", ")
}

/// `lo-hi` of `values`, or the one value when they agree.
fn span(values: &[usize]) -> String {
    let lo = values.iter().min().copied().unwrap_or(0);
    let hi = values.iter().max().copied().unwrap_or(0);
    if lo == hi {
        lo.to_string()
    } else {
        format!("{lo}-{hi}")
    }
}

/// The descriptions in `set`, listed.
fn join(set: &BTreeSet<String>) -> String {
    set.iter().cloned().collect::<Vec<_>>().join(", ")
}

/// Writes a figure per axis and metric of the grid `eval` into `dir`; returns the files.
fn plot_eval_grid(dir: &Path, eval: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let grid = EvalGrid::read(eval)?;
    let traffic = grid_traffic(dir);
    let mut written = Vec::new();
    for (axis, axis_column, axis_label) in EVAL_AXES {
        let x = index(&grid.header, axis_column, eval)?;
        let subtitle = grid.subtitle(x, &traffic);
        let mut x_axis = Axis::new(axis_label, Scale::Count);
        x_axis.at = grid.values(x);
        for (metric, label, unit) in EVAL_METRICS {
            // A grid written before a metric existed has no column for it.
            let Some(m) = grid.header.iter().position(|h| h == metric) else {
                continue;
            };
            let path = dir.join(format!("{axis}_{metric}.png"));
            let text = ChartText {
                title: format!("{label} against {axis_label} (mean, 95% CI)"),
                subtitle: subtitle.clone(),
                x: x_axis.clone(),
                y: Axis::new(unit, metric_scale(metric)),
            };
            line_chart(&path, &text, &grid.series(x, m))?;
            written.push(path);
        }
    }
    Ok(written)
}

/// The y scale of a grid metric: step counts are whole numbers, the rest measurements.
fn metric_scale(metric: &str) -> Scale {
    if metric.ends_with("steps") {
        Scale::Count
    } else {
        Scale::Real
    }
}

/// What a grid says of its traffic where its cells' run.json files are gone.
const NO_CELLS: &str = "not recorded (no cells/*/run.json beside eval.csv)";

/// The traffic of a grid's cells, from their `DIR/cells/*/run.json`: drawn per episode,
/// demand files or the SUMO config's routes.
fn grid_traffic(dir: &Path) -> String {
    let Ok(entries) = std::fs::read_dir(dir.join("cells")) else {
        return NO_CELLS.to_string();
    };
    let made: Vec<Made> = entries
        .filter_map(|e| Made::read(&e.ok()?.path().join("run.json")))
        .collect();
    if made.is_empty() {
        return NO_CELLS.to_string();
    }
    let mut described = BTreeSet::new();
    let mut files = BTreeSet::new();
    for m in &made {
        match &m.traffic {
            Traffic::File(name) => files.insert(name.clone()),
            other => described.insert(other.describe(false)),
        };
    }
    // One phrase for many demand files (a scenario's uavs-N.rou.xml), not one per file.
    match files.len() {
        0 => {}
        1 => {
            described.insert(format!("demand file {}", join(&files)));
        }
        n => {
            described.insert(format!("{n} demand files ({})", join(&files)));
        }
    }
    join(&described)
}

/// How a run was made, as its run.json records it.
#[derive(Clone, Debug)]
struct Made {
    /// Where its vehicles came from.
    traffic: Traffic,
    /// Its terrestrial stations, in words (a count, or the file listing them).
    stations: String,
}

/// Where a run's vehicles came from.
#[derive(Clone, Debug)]
enum Traffic {
    /// Drawn per episode from `[demand]`.
    Drawn {
        /// Controlled UAVs.
        uavs: u64,
        /// Uncontrolled vehicles among them.
        background: u64,
        /// The SUMO config's file name.
        network: String,
    },
    /// A demand file flown as written (its file name).
    File(String),
    /// The SUMO config's route files (the config's file name).
    Config(String),
}

impl Traffic {
    /// In words; `count` adds the UAV count, which an eval figure's x axis already gives.
    fn describe(&self, count: bool) -> String {
        match self {
            Traffic::Drawn {
                uavs,
                background,
                network,
            } => {
                let uavs = if count {
                    format!("{uavs} UAVs drawn per episode")
                } else {
                    "UAVs drawn per episode".to_string()
                };
                let background = match background {
                    0 => String::new(),
                    n => format!(" with {n} background vehicles"),
                };
                format!("{uavs}{background} on {network}")
            }
            Traffic::File(name) => format!("demand file {name}"),
            Traffic::Config(config) => format!("the route files of {config}"),
        }
    }
}

impl Made {
    /// What the run.json at `path` says; `None` where it is missing or unreadable.
    fn read(path: &Path) -> Option<Made> {
        let text = std::fs::read_to_string(path).ok()?;
        let json: Value = serde_json::from_str(&text).ok()?;
        let scenario = json.get("scenario")?;
        let text_at = |pointer: &str| scenario.pointer(pointer).and_then(Value::as_str);
        let network = file_name(text_at("/sumo/config").unwrap_or("?"));
        let traffic = match scenario.pointer("/demand/uavs").and_then(Value::as_u64) {
            Some(uavs) => Traffic::Drawn {
                uavs,
                background: scenario
                    .pointer("/demand/background")
                    .and_then(Value::as_u64)
                    .unwrap_or(0),
                network,
            },
            None => match text_at("/sumo/demand") {
                Some(file) => Traffic::File(file_name(file)),
                None => Traffic::Config(network),
            },
        };
        Some(Made {
            traffic,
            stations: stations(scenario.get("channel")?),
        })
    }
}

/// The stations a resolved `[channel]` lays out, in words: explicit positions or a POI
/// file override `n_tbs`.
fn stations(channel: &Value) -> String {
    if let Some(list) = channel.get("tbs_positions").and_then(Value::as_array) {
        return list.len().to_string();
    }
    if let Some(file) = channel.get("tbs_poi_file").and_then(Value::as_str) {
        return format!("from {}", file_name(file));
    }
    channel
        .get("n_tbs")
        .and_then(Value::as_u64)
        .map_or("?".to_string(), |n| n.to_string())
}

/// The last component of `path`, which is what a reader recognises.
fn file_name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map_or(path.to_string(), |n| n.to_string_lossy().into_owned())
}

/// An eval.csv grid with the columns that name each row's series.
struct EvalGrid {
    /// The column names.
    header: Vec<String>,
    /// The rows, one per cell and episode.
    rows: Vec<Vec<String>>,
    /// The `policy` column.
    policy: usize,
    /// The `shield` column, if the grid has one.
    shield: Option<usize>,
}

impl EvalGrid {
    /// Reads the grid in `path`, which must have a `policy` column.
    fn read(path: &Path) -> anyhow::Result<EvalGrid> {
        let (header, rows) = read(path)?;
        let policy = index(&header, "policy", path)?;
        // Grids from before the shield have no `shield` column: all ran without one.
        let shield = header.iter().position(|h| h == "shield");
        Ok(EvalGrid {
            header,
            rows,
            policy,
            shield,
        })
    }

    /// The distinct values of column `x`, ascending: the grid's own ticks.
    fn values(&self, x: usize) -> Vec<f64> {
        let values: BTreeSet<u64> = self.rows.iter().filter_map(|r| r[x].parse().ok()).collect();
        values.into_iter().map(|v| v as f64).collect()
    }

    /// The distinct values of the column `name`, listed, or `None` without that column.
    fn listed(&self, name: &str) -> Option<String> {
        let column = self.header.iter().position(|h| h == name)?;
        let values: Vec<String> = self.values(column).iter().map(|v| v.to_string()).collect();
        Some(values.join(", "))
    }

    /// The subtitle of the figures against column `x`: the traffic, the station and UAV
    /// counts (marked pooled where a point averages over several), and the episodes
    /// behind a point.
    fn subtitle(&self, x: usize, traffic: &str) -> String {
        let mut parts = vec![format!("traffic: {traffic}")];
        for (column, name) in [("stations", "stations"), ("uavs_grid", "UAVs")] {
            let Some(list) = self.listed(column) else {
                continue;
            };
            let note = if self.header[x] == column {
                " (x axis)"
            } else if list.contains(',') {
                " (pooled)"
            } else {
                ""
            };
            parts.push(format!("{name}: {list}{note}"));
        }
        parts.push(format!("episodes: {}", self.episodes(x)));
        parts.join("; ")
    }

    /// How many episodes each point of the figures against column `x` averages, with the
    /// episodes per cell and the seeds behind them.
    fn episodes(&self, x: usize) -> String {
        let mut per_point: BTreeMap<(String, &str), usize> = BTreeMap::new();
        for row in &self.rows {
            *per_point.entry((self.series_of(row), &row[x])).or_default() += 1;
        }
        let counts: Vec<usize> = per_point.values().copied().collect();
        let distinct = |name: &str| {
            let column = self.header.iter().position(|h| h == name)?;
            let set: BTreeSet<&str> = self.rows.iter().map(|r| r[column].as_str()).collect();
            Some(set.len())
        };
        let mut text = format!("{} per point", span(&counts));
        if let (Some(episodes), Some(seeds)) = (distinct("episode"), distinct("seed_index")) {
            let seeds = match seeds {
                1 => "1 seed".to_string(),
                n => format!("{n} seeds"),
            };
            text.push_str(&format!(" ({episodes} per cell, {seeds})"));
        }
        text
    }

    /// The series of `row`, as [`series_label`] names it.
    fn series_of(&self, row: &[String]) -> String {
        series_label(&row[self.policy], self.shield.map(|s| row[s].as_str()))
    }

    /// Column `m` against column `x`, one series per label: each x's mean and 95% CI.
    fn series(&self, x: usize, m: usize) -> Vec<Series> {
        let mut groups: BTreeMap<String, BTreeMap<u64, Vec<f64>>> = BTreeMap::new();
        for row in &self.rows {
            let key: u64 = row[x].parse().unwrap_or(0);
            let value = metric_value(&row[m]);
            groups
                .entry(self.series_of(row))
                .or_default()
                .entry(key)
                .or_default()
                .push(value);
        }
        groups
            .into_iter()
            .map(|(name, by_x)| Series {
                label: name,
                points: by_x
                    .into_iter()
                    .map(|(x, values)| {
                        let ci = MeanCi::of(&values);
                        (x as f64, ci.mean, ci.half_width)
                    })
                    .collect(),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run of `totals`, one per episode.
    fn run(totals: &[f64]) -> Run {
        totals
            .iter()
            .enumerate()
            .map(|(e, &t)| [e as f64, t, 0.0, 0.0, 30.0])
            .collect()
    }

    #[test]
    fn one_run_is_its_moving_average_with_the_window_sd() {
        let series = curve_series("ddqn", &[run(&[1.0, 3.0])], 1);
        assert_eq!(series.points, vec![(0.0, 1.0, 0.0), (1.0, 3.0, 0.0)]);
        assert!(series.label.contains("moving average of 1"));
    }

    #[test]
    fn seeds_become_their_mean_with_a_95_percent_ci_over_runs() {
        let series = curve_series("ddqn", &[run(&[1.0, 2.0]), run(&[3.0, 4.0, 9.0])], 1);
        // Episode 0: runs at 1 and 3, mean 2, half-width t(1) * sd / sqrt(2) = 12.706.
        assert_eq!(series.points.len(), 3);
        assert!((series.points[0].1 - 2.0).abs() < 1e-12);
        assert!((series.points[0].2 - 12.706).abs() < 1e-3);
        // Episode 2 only the longer run reached: its value, no band.
        assert_eq!(series.points[2], (2.0, 9.0, 0.0));
        assert!(
            series.label.contains("2 runs of 2-3 episodes"),
            "{}",
            series.label
        );
        assert!(
            series.label.contains("runs still going"),
            "{}",
            series.label
        );
    }

    #[test]
    fn runs_of_one_length_keep_the_plain_legend() {
        let series = curve_series("ddqn", &[run(&[1.0, 2.0]), run(&[3.0, 4.0])], 1);
        assert!(
            series
                .label
                .contains("(2 runs, moving average of 1, 95% CI over runs)")
        );
    }

    /// An eval grid of `rows` (uavs_grid, stations, seed_index, episode, policy).
    fn grid(rows: &[[&str; 5]]) -> EvalGrid {
        let header = ["uavs_grid", "stations", "seed_index", "episode", "policy"];
        EvalGrid {
            header: header.map(String::from).to_vec(),
            rows: rows.iter().map(|r| r.map(String::from).to_vec()).collect(),
            policy: 4,
            shield: None,
        }
    }

    #[test]
    fn a_grid_figure_names_its_traffic_stations_and_episodes_per_point() {
        let mut rows = Vec::new();
        for uavs in ["5", "10"] {
            for stations in ["5", "10"] {
                for episode in ["0", "1"] {
                    rows.push([uavs, stations, "0", episode, "rule"]);
                }
            }
        }
        let both = grid(&rows);
        assert_eq!(
            both.subtitle(0, "drawn"),
            "traffic: drawn; stations: 5, 10 (pooled); UAVs: 5, 10 (x axis); \
             episodes: 4 per point (2 per cell, 1 seed)"
        );
        assert_eq!(both.values(0), [5.0, 10.0]);
        let one_station: Vec<[&str; 5]> = rows.into_iter().filter(|r| r[1] == "10").collect();
        assert!(
            grid(&one_station)
                .subtitle(0, "drawn")
                .contains("stations: 10; UAVs")
        );
    }

    #[test]
    fn a_run_json_tells_drawn_traffic_from_a_demand_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.json");
        let run = |demand: &str, file: &str| {
            format!(
                r#"{{"scenario": {{"sumo": {{"config": "/x/osm.sumocfg", "demand": {file}}},
                "demand": {demand}, "channel": {{"n_tbs": 7}}}}}}"#
            )
        };
        std::fs::write(&path, run(r#"{"uavs": 5, "background": 2}"#, "null")).unwrap();
        let made = Made::read(&path).unwrap();
        assert_eq!(
            made.traffic.describe(true),
            "5 UAVs drawn per episode with 2 background vehicles on osm.sumocfg"
        );
        assert_eq!(made.stations, "7");
        std::fs::write(&path, run(r#"{"uavs": null}"#, r#""/d/uavs-5.rou.xml""#)).unwrap();
        let made = Made::read(&path).unwrap();
        assert_eq!(made.traffic.describe(true), "demand file uavs-5.rou.xml");
        assert!(Made::read(&dir.path().join("missing.json")).is_none());
    }
}
