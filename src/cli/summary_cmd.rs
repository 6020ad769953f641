//! `skylane summary`: any table, CSV or Parquet, summarised by the grid's own summary
//! (means and 95% Student-t intervals per group).

use std::path::PathBuf;

use crate::eval::{GroupBy, summarise_file};

/// Arguments of `skylane summary`.
#[derive(clap::Args, Debug)]
pub struct SummaryArgs {
    /// The table to summarise (eval.csv, episodes.csv, train.csv, episodes.parquet, ...).
    pub input: PathBuf,
    /// Columns to group by, comma-separated; `column=header` renames one in the output.
    #[arg(long, value_delimiter = ',', required = true)]
    pub by: Vec<String>,
    /// Metrics to summarise, comma-separated (default: the grid's summary.csv metrics).
    #[arg(long, value_delimiter = ',')]
    pub metrics: Vec<String>,
    /// Where the summary goes.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `skylane summary`.
pub fn summary(args: SummaryArgs) -> anyhow::Result<()> {
    let by: Vec<GroupBy> = args.by.iter().map(|b| GroupBy::parse(b)).collect();
    let metrics: Vec<&str> = if args.metrics.is_empty() {
        crate::eval::METRICS.to_vec()
    } else {
        args.metrics.iter().map(String::as_str).collect()
    };
    let groups = summarise_file(&args.input, &by, &metrics, &args.out)?;
    println!("wrote {}: {groups} groups", args.out.display());
    Ok(())
}
