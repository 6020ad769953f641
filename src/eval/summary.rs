//! The one summary of skylane's tables: rows grouped by some columns, each metric's mean
//! and the half-width of its 95% Student-t interval. `skylane eval` writes its
//! `summary.csv` with it, and `skylane summary` gives it to the reproduction driver, so
//! one data set never gets two intervals.

use std::cmp::Ordering;
use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, bail};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// A sample mean with the half-width of its 95% confidence interval (Student t).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeanCi {
    /// Sample mean.
    pub mean: f64,
    /// Half-width of the two-sided 95% interval; 0 for a single sample.
    pub half_width: f64,
}

impl MeanCi {
    /// Mean and 95% half-width of `values`, NaN ones left out.
    pub fn of(values: &[f64]) -> MeanCi {
        let values: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
        let n = values.len();
        if n == 0 {
            return MeanCi {
                mean: f64::NAN,
                half_width: f64::NAN,
            };
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        if n == 1 {
            return MeanCi {
                mean,
                half_width: 0.0,
            };
        }
        let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        MeanCi {
            mean,
            half_width: t_quantile_975(n - 1) * (variance / n as f64).sqrt(),
        }
    }
}

/// The two-sided 95% Student-t quantile for `df` degrees of freedom, exact (statrs),
/// where the table it replaces jumped from 2.042 at 30 to 2.000 up to 60.
pub fn t_quantile_975(df: usize) -> f64 {
    match StudentsT::new(0.0, 1.0, df as f64) {
        Ok(t) => t.inverse_cdf(0.975),
        Err(_) => f64::NAN,
    }
}

/// A metric's value: a number, or a flag as 1 (`true`) and 0 (`false`), so its mean is
/// the fraction of rows where it held; NaN when it is neither.
pub fn metric_value(field: &str) -> f64 {
    match field {
        "true" => 1.0,
        "false" => 0.0,
        number => number.parse().unwrap_or(f64::NAN),
    }
}

/// A grouping column: its name in the input, and in the summary.
#[derive(Clone, Debug)]
pub struct GroupBy {
    /// The input's column.
    pub column: String,
    /// The summary's header for it.
    pub header: String,
}

impl GroupBy {
    /// Parses `column` or `column=header`.
    pub fn parse(text: &str) -> GroupBy {
        let (column, header) = text.split_once('=').unwrap_or((text, text));
        GroupBy {
            column: column.trim().to_string(),
            header: header.trim().to_string(),
        }
    }
}

/// A group's key, ordered field by field: numerically where both fields are numbers.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Key(Vec<String>);

impl Ord for Key {
    fn cmp(&self, other: &Self) -> Ordering {
        for (a, b) in self.0.iter().zip(&other.0) {
            let order = match (a.parse::<f64>(), b.parse::<f64>()) {
                (Ok(x), Ok(y)) => x.total_cmp(&y),
                _ => a.cmp(b),
            };
            if order != Ordering::Equal {
                return order;
            }
        }
        self.0.len().cmp(&other.0.len())
    }
}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Each group's metric values, one row per input row.
type Groups = BTreeMap<Key, Vec<Vec<f64>>>;

/// Summarises the table `input` (CSV, or Parquet: a file or a part directory) into
/// `output`: one row per group of `by`, holding the group's columns, its row count `n`,
/// and `<metric>_mean` and `<metric>_ci95` for each of `metrics`. Returns the number of
/// groups.
pub fn summarise_file(
    input: &Path,
    by: &[GroupBy],
    metrics: &[&str],
    output: &Path,
) -> anyhow::Result<usize> {
    let groups = read_groups(input, by, metrics)?;
    write_groups(output, by, metrics, &groups)?;
    Ok(groups.len())
}

/// The rows of `input`, grouped.
fn read_groups(input: &Path, by: &[GroupBy], metrics: &[&str]) -> anyhow::Result<Groups> {
    let table = crate::trace::read_table(input)?;
    let index = |name: &str| table.index(name, input);
    let keys: Vec<usize> = by
        .iter()
        .map(|g| index(&g.column))
        .collect::<Result<_, _>>()?;
    let values: Vec<usize> = metrics.iter().map(|m| index(m)).collect::<Result<_, _>>()?;
    let mut groups = Groups::new();
    for record in &table.rows {
        let key = Key(keys.iter().map(|&i| record[i].clone()).collect());
        let row = values.iter().map(|&i| metric_value(&record[i])).collect();
        groups.entry(key).or_default().push(row);
    }
    Ok(groups)
}

/// Writes the summary of `groups`.
fn write_groups(
    output: &Path,
    by: &[GroupBy],
    metrics: &[&str],
    groups: &Groups,
) -> anyhow::Result<()> {
    if by.is_empty() {
        bail!("a summary needs at least one column to group by");
    }
    let mut writer = csv::Writer::from_path(output)
        .with_context(|| format!("cannot create '{}'", output.display()))?;
    let mut header: Vec<String> = by.iter().map(|g| g.header.clone()).collect();
    header.push("n".into());
    for metric in metrics {
        header.push(format!("{metric}_mean"));
        header.push(format!("{metric}_ci95"));
    }
    writer.write_record(&header)?;
    for (key, rows) in groups {
        let mut record = key.0.clone();
        record.push(rows.len().to_string());
        for m in 0..metrics.len() {
            let column: Vec<f64> = rows.iter().map(|row| row[m]).collect();
            let stats = MeanCi::of(&column);
            record.push(stats.mean.to_string());
            record.push(stats.half_width.to_string());
        }
        writer.write_record(&record)?;
    }
    writer.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confidence_interval_by_hand() {
        // values 1, 2, 3: mean 2, sample sd 1, se 1/sqrt(3) = 0.57735, t(2) = 4.3027
        // half-width = 4.3027 * 0.57735 = 2.4841.
        let ci = MeanCi::of(&[1.0, 2.0, 3.0]);
        assert_eq!(ci.mean, 2.0);
        assert!((ci.half_width - 2.4841).abs() < 1e-3);
        assert_eq!(MeanCi::of(&[5.0]).half_width, 0.0);
    }

    #[test]
    fn the_t_quantile_is_exact_past_the_old_table() {
        // Published values: t(0.975; 30) = 2.0423, t(0.975; 60) = 2.0003, t(0.975; 200) = 1.9719.
        for (df, t) in [(1, 12.7062), (30, 2.0423), (60, 2.0003), (200, 1.9719)] {
            assert!(
                (t_quantile_975(df) - t).abs() < 1e-4,
                "df {df}: {}",
                t_quantile_975(df)
            );
        }
    }

    #[test]
    fn groups_sort_numbers_as_numbers_and_flags_average_to_fractions() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.csv");
        std::fs::write(
            &input,
            "policy,uavs,hit,reward\nrule,10,true,2\nrule,5,false,1\nrule,10,false,4\nddqn,5,true,3\n",
        )
        .unwrap();
        let output = dir.path().join("out.csv");
        let by = [GroupBy::parse("policy"), GroupBy::parse("uavs=density")];
        assert_eq!(
            summarise_file(&input, &by, &["hit", "reward"], &output).unwrap(),
            3
        );
        let text = std::fs::read_to_string(&output).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "policy,density,n,hit_mean,hit_ci95,reward_mean,reward_ci95"
        );
        assert!(lines[1].starts_with("ddqn,5,1,1,0,3,0"), "{text}");
        assert!(
            lines[2].starts_with("rule,5,1,0,0,1,0"),
            "5 before 10: {text}"
        );
        assert!(lines[3].starts_with("rule,10,2,0.5,"), "{text}");
    }
}
