//! `skylane plot`: PNG figures mirroring the seed paper's, from `train.csv` learning
//! curves and an `eval.csv` grid.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use crate::eval::{MeanCi, metric_value};
use crate::plot::{Series, line_chart};

/// Reads `path` into a header and rows of strings.
fn read(path: &Path) -> anyhow::Result<(Vec<String>, Vec<Vec<String>>)> {
    let mut reader = csv::Reader::from_path(path)
        .with_context(|| format!("cannot read '{}'", path.display()))?;
    let header = reader.headers()?.iter().map(String::from).collect();
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.with_context(|| format!("'{}' has a broken row", path.display()))?;
        rows.push(record.iter().map(String::from).collect());
    }
    Ok((header, rows))
}

fn index(header: &[String], name: &str, path: &Path) -> anyhow::Result<usize> {
    header
        .iter()
        .position(|h| h == name)
        .with_context(|| format!("'{}' has no column '{name}'", path.display()))
}

/// One training run's rows: episode, total, transport, telecom reward, steps.
type Run = Vec<[f64; 5]>;

/// Learning curves found as `DIR/train.csv` or `DIR/*/train.csv`, by policy: each file
/// is one run, so seeds of one policy in sibling directories become one curve with a
/// confidence band.
fn learning_curves(dir: &Path) -> anyhow::Result<BTreeMap<String, Vec<Run>>> {
    let mut files = vec![dir.join("train.csv")];
    if let Ok(entries) = std::fs::read_dir(dir) {
        let mut subdirs: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path().join("train.csv")))
            .collect();
        subdirs.sort();
        files.extend(subdirs);
    }
    let mut curves: BTreeMap<String, Vec<Run>> = BTreeMap::new();
    for file in files.iter().filter(|f| f.is_file()) {
        for (policy, run) in read_runs(file)? {
            curves.entry(policy).or_default().push(run);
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
    ("uavs", "uavs_grid", "UAVs on the corridor"),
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
fn plot_learning_curves(
    dir: &Path,
    curves: &BTreeMap<String, Vec<Run>>,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    if curves.is_empty() {
        return Ok(written);
    }
    for (column, name, title) in LEARNING_PANELS {
        let series: Vec<Series> = curves
            .iter()
            .map(|(policy, runs)| curve_series(policy, runs, column))
            .collect();
        let path = dir.join(format!("learning_{name}.png"));
        let unit = if name == "steps" {
            "decision steps"
        } else {
            "reward (sum over steps)"
        };
        line_chart(&path, title, "training episode", unit, &series)?;
        written.push(path);
    }
    Ok(written)
}

/// Writes a figure per axis and metric of the grid `eval` into `dir`; returns the files.
fn plot_eval_grid(dir: &Path, eval: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let grid = EvalGrid::read(eval)?;
    let mut written = Vec::new();
    for (axis, axis_column, axis_label) in EVAL_AXES {
        let x = index(&grid.header, axis_column, eval)?;
        for (metric, label, unit) in EVAL_METRICS {
            // A grid written before a metric existed has no column for it.
            let Some(m) = grid.header.iter().position(|h| h == metric) else {
                continue;
            };
            let path = dir.join(format!("{axis}_{metric}.png"));
            line_chart(
                &path,
                &format!("{label} against {axis_label} (mean, 95% CI)"),
                axis_label,
                unit,
                &grid.series(x, m),
            )?;
            written.push(path);
        }
    }
    Ok(written)
}

/// An eval.csv grid with the columns that name each row's series.
struct EvalGrid {
    header: Vec<String>,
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
}
