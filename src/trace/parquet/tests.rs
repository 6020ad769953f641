use std::fs::File;

use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use serde::Serialize;

use super::*;
use crate::scenario::TraceFormat;
use crate::trace::read_table;

/// A row with a field of each kind the traces have.
#[derive(Serialize)]
struct Row {
    episode: u64,
    lane: i32,
    uav: String,
    sinr_db: f64,
    speed: f64,
    prompt_tokens: Option<u32>,
    note: Option<u32>,
    collided: bool,
}

fn row(episode: u64, n: u32) -> Row {
    Row {
        episode,
        lane: -1,
        uav: if n == 0 {
            String::new()
        } else {
            format!("uav{n}")
        },
        sinr_db: if n == 1 { f64::NAN } else { 0.1 * f64::from(n) },
        speed: if n == 2 { f64::NAN } else { 12.5 },
        prompt_tokens: (n > 1).then_some(n),
        note: (n == 2).then_some(7),
        collided: n == 3,
    }
}

/// The rows as the CSV writer writes them.
fn csv_text(rows: &[Row]) -> Vec<Vec<String>> {
    let mut writer = ::csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    for row in rows {
        writer.serialize(row).unwrap();
    }
    let bytes = writer.into_inner().unwrap();
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(bytes.as_slice());
    reader
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect()
}

#[test]
fn parts_read_back_as_the_csv_text_with_typed_nullable_columns() {
    let dir = tempfile::tempdir().unwrap();
    let mut trace = Dataset::open(dir.path(), "t", false).unwrap();
    let rows: Vec<Row> = (0..4).map(|n| row(u64::from(n) / 2, n)).collect();
    for episode in rows.chunks(2) {
        for r in episode {
            trace.push(r).unwrap();
        }
        trace.commit().unwrap();
    }
    let table = read_table(&dir.path().join("t.parquet")).unwrap();
    let mut expected = csv_text(&rows);
    // Parquet keeps "no serving link" as null where the CSV writes NaN.
    expected[1][3] = String::new();
    assert_eq!(table.rows, expected);
    let part = File::open(dir.path().join("t.parquet/part-000000.parquet")).unwrap();
    let reader = ParquetRecordBatchReaderBuilder::try_new(part).unwrap();
    assert_eq!(reader.metadata().num_row_groups(), 1);
    let schema = reader.schema();
    let field = |name: &str| schema.field_with_name(name).unwrap().clone();
    assert_eq!(field("episode").data_type(), &DataType::UInt64);
    assert!(!field("episode").is_nullable());
    assert_eq!(field("lane").data_type(), &DataType::Int32);
    assert!(matches!(field("uav").data_type(), DataType::Dictionary(..)));
    assert!(field("uav").is_nullable() && field("sinr_db").is_nullable());
    assert_eq!(field("prompt_tokens").data_type(), &DataType::UInt32);
    assert!(field("prompt_tokens").is_nullable());
    // A field first seen empty and named nowhere is kept as text.
    assert!(matches!(
        field("note").data_type(),
        DataType::Dictionary(..)
    ));
    assert_eq!(field("collided").data_type(), &DataType::Boolean);
}

#[test]
fn a_kill_mid_episode_leaves_the_finished_episodes_whole() {
    let dir = tempfile::tempdir().unwrap();
    let mut trace = Dataset::open(dir.path(), "t", false).unwrap();
    for n in 0..3 {
        trace.push(&row(0, n)).unwrap();
    }
    trace.commit().unwrap();
    // Episode 1 is in flight, past a batch, when the process dies.
    for _ in 0..BATCH_ROWS + 5 {
        trace.push(&row(1, 2)).unwrap();
    }
    std::mem::forget(trace);
    let parts = dir.path().join("t.parquet");
    assert!(parts.join(".part-000001.parquet.tmp").is_file());
    assert_eq!(read_table(&parts).unwrap().rows.len(), 3);
    // A resumed run drops the dead part and numbers on; a fresh one starts over.
    let mut resumed = Dataset::open(dir.path(), "t", true).unwrap();
    assert!(!parts.join(".part-000001.parquet.tmp").exists());
    resumed.push(&row(1, 3)).unwrap();
    resumed.commit().unwrap();
    assert!(parts.join("part-000001.parquet").is_file());
    assert_eq!(read_table(&parts).unwrap().rows.len(), 4);
    Dataset::open(dir.path(), "t", false).unwrap();
    assert_eq!(read_table(&parts).unwrap().rows.len(), 0);
}

#[test]
fn an_episode_longer_than_a_row_group_splits_and_one_without_rows_leaves_no_part() {
    let dir = tempfile::tempdir().unwrap();
    let mut trace = Dataset::open(dir.path(), "t", false).unwrap();
    trace.commit().unwrap();
    for _ in 0..ROW_GROUP_ROWS + 1 {
        trace.push(&row(0, 3)).unwrap();
    }
    trace.commit().unwrap();
    let part = File::open(dir.path().join("t.parquet/part-000000.parquet")).unwrap();
    let reader = ParquetRecordBatchReaderBuilder::try_new(part).unwrap();
    assert_eq!(reader.metadata().num_row_groups(), 2);
}

#[test]
fn a_fresh_run_removes_the_other_formats_traces_and_a_resumed_one_refuses_them() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("episodes.csv"), "episode\n0\n").unwrap();
    let err = crate::trace::open_traces(dir.path(), TraceFormat::Parquet, true, false)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("resume with --trace-format csv"), "{err}");
    crate::trace::open_traces(dir.path(), TraceFormat::Parquet, false, false).unwrap();
    assert!(!dir.path().join("episodes.csv").exists());
    assert!(dir.path().join("episodes.parquet").is_dir());
    crate::trace::open_traces(dir.path(), TraceFormat::Csv, false, false).unwrap();
    assert!(!dir.path().join("episodes.parquet").exists());
}
