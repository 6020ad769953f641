//! A trace or table read back whole, in either format, as the text the CSV writer gives
//! each field: what `eval`'s aggregation, `plot` and `summary` read, so none of them
//! cares which format a run wrote.

use std::fs::File;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use arrow_array::cast::AsArray;
use arrow_array::types::{
    Float64Type, Int32Type, Int64Type, UInt8Type, UInt16Type, UInt32Type, UInt64Type,
};
use arrow_array::{Array, RecordBatch};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// A table as text: its header and its rows, a null as the empty field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, one field per column.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// The position of column `name`, or an error naming `path`.
    pub fn index(&self, name: &str, path: &Path) -> anyhow::Result<usize> {
        self.header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("'{}' has no column '{name}'", path.display()))
    }
}

/// Where the trace `name` (`episodes`, `steps`, ...) of run directory `dir` is:
/// `NAME.parquet` when the run wrote Parquet, else `NAME.csv`.
pub fn trace_file(dir: &Path, name: &str) -> PathBuf {
    let parquet = dir.join(format!("{name}.parquet"));
    if parquet.exists() {
        parquet
    } else {
        dir.join(format!("{name}.csv"))
    }
}

/// Reads a CSV file, a Parquet file or a directory of Parquet parts.
pub fn read_table(path: &Path) -> anyhow::Result<Table> {
    if path.is_dir() {
        return read_parts(path);
    }
    if path.extension().is_some_and(|e| e == "parquet") {
        let mut table = Table::default();
        read_parquet(path, &mut table)?;
        return Ok(table);
    }
    read_csv(path)
}

fn read_csv(path: &Path) -> anyhow::Result<Table> {
    let mut reader = csv::Reader::from_path(path)
        .with_context(|| format!("cannot read '{}'", path.display()))?;
    let header = reader.headers()?.iter().map(String::from).collect();
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.with_context(|| format!("'{}' has a broken row", path.display()))?;
        rows.push(record.iter().map(String::from).collect());
    }
    Ok(Table { header, rows })
}

/// The parts of a directory in name order (the order they were written), leaving out the
/// hidden part of an episode still in flight.
fn read_parts(dir: &Path) -> anyhow::Result<Table> {
    let mut parts: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read '{}'", dir.display()))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().unwrap_or_default().to_string_lossy();
            !name.starts_with(['.', '_']) && name.ends_with(".parquet")
        })
        .collect();
    parts.sort();
    let mut table = Table::default();
    for part in &parts {
        read_parquet(part, &mut table)?;
    }
    Ok(table)
}

/// Appends the rows of one Parquet file; the first file read sets the header.
fn read_parquet(path: &Path, table: &mut Table) -> anyhow::Result<()> {
    let unreadable = || format!("cannot read '{}'", path.display());
    let file = File::open(path).with_context(unreadable)?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).with_context(unreadable)?;
    let header: Vec<String> = builder
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let reader = builder.build().with_context(unreadable)?;
    if table.header.is_empty() {
        table.header = header;
    } else if table.header != header {
        bail!(
            "'{}' has other columns than the parts before it",
            path.display()
        );
    }
    for batch in reader {
        let batch = batch.with_context(unreadable)?;
        append_batch(&batch, table).with_context(unreadable)?;
    }
    Ok(())
}

fn append_batch(batch: &RecordBatch, table: &mut Table) -> anyhow::Result<()> {
    let columns = batch.columns();
    for row in 0..batch.num_rows() {
        let fields = columns
            .iter()
            .map(|column| cell_text(column.as_ref(), row))
            .collect::<anyhow::Result<_>>()?;
        table.rows.push(fields);
    }
    Ok(())
}

/// One value as the CSV writer writes it: floats shortest round-trip (ryu, as the csv
/// crate), flags `true`/`false`, null as the empty field.
fn cell_text(array: &dyn Array, row: usize) -> anyhow::Result<String> {
    if array.is_null(row) {
        return Ok(String::new());
    }
    Ok(match array.data_type() {
        DataType::Boolean => array.as_boolean().value(row).to_string(),
        DataType::Int32 => array.as_primitive::<Int32Type>().value(row).to_string(),
        DataType::Int64 => array.as_primitive::<Int64Type>().value(row).to_string(),
        DataType::UInt8 => array.as_primitive::<UInt8Type>().value(row).to_string(),
        DataType::UInt16 => array.as_primitive::<UInt16Type>().value(row).to_string(),
        DataType::UInt32 => array.as_primitive::<UInt32Type>().value(row).to_string(),
        DataType::UInt64 => array.as_primitive::<UInt64Type>().value(row).to_string(),
        DataType::Float64 => {
            let value = array.as_primitive::<Float64Type>().value(row);
            ryu::Buffer::new().format(value).to_string()
        }
        DataType::Utf8 => array.as_string::<i32>().value(row).to_string(),
        DataType::LargeUtf8 => array.as_string::<i64>().value(row).to_string(),
        DataType::Dictionary(key, _) if **key == DataType::Int32 => {
            let dictionary = array.as_dictionary::<Int32Type>();
            let at = dictionary.keys().value(row) as usize;
            cell_text(dictionary.values().as_ref(), at)?
        }
        other => bail!("a column of type {other} is not a skylane trace column"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_csv_reads_as_its_text() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        std::fs::write(&path, "a,b\n1,\n2,x\n").unwrap();
        let table = read_table(&path).unwrap();
        assert_eq!(table.header, ["a", "b"]);
        assert_eq!(table.rows, [["1", ""], ["2", "x"]]);
        assert_eq!(table.index("b", &path).unwrap(), 1);
        assert!(
            table
                .index("c", &path)
                .unwrap_err()
                .to_string()
                .contains("'c'")
        );
    }

    #[test]
    fn the_parquet_trace_is_preferred_when_there_is_one() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(
            trace_file(dir.path(), "steps"),
            dir.path().join("steps.csv")
        );
        std::fs::create_dir(dir.path().join("steps.parquet")).unwrap();
        assert_eq!(
            trace_file(dir.path(), "steps"),
            dir.path().join("steps.parquet")
        );
    }
}
