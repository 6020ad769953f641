"""Checks of Parquet traces with pyarrow, for tests/traces.rs.

    check.py same CSV_DIR PARQUET_DIR   the two runs' traces hold the same rows and values,
                                        read with pyarrow and with skylane_research
    check.py whole DIR                  a killed run's traces hold only whole episodes

Prints one line per trace and exits non-zero, saying why, on the first difference."""

import csv
import math
import sys
from pathlib import Path

import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

TRACES = ["steps", "haps", "episodes", "decisions"]
# Wall-clock columns differ between any two runs (tests/golden.rs leaves out the same).
TIMES = {"reset_s", "wall_s", "llm_p50_ms", "llm_p95_ms", "latency_ms", "queued_ms"}


def fail(message: str) -> None:
    print(f"FAIL: {message}")
    sys.exit(1)


def parsed(text: str, kind: pa.DataType):
    """A CSV field as the Parquet column's type would hold it (empty or NaN: null)."""
    if pa.types.is_dictionary(kind):
        kind = kind.value_type
    if text == "" or (pa.types.is_floating(kind) and text == "NaN"):
        return None
    if pa.types.is_integer(kind):
        return int(text)
    if pa.types.is_floating(kind):
        return float(text)
    if pa.types.is_boolean(kind):
        return {"true": True, "false": False}[text]
    return text


def same_value(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def check_types(name: str, schema: pa.Schema) -> None:
    """Integers as integers, floats as floats, text dictionary-encoded, the empty ones nullable."""
    want = {"episode": pa.types.is_integer, "step": pa.types.is_integer,
            "uavs": pa.types.is_integer, "lane": pa.types.is_integer,
            "sinr_db": pa.types.is_floating, "total_reward": pa.types.is_floating,
            "collided": pa.types.is_boolean, "fell_back": pa.types.is_boolean,
            "serving": pa.types.is_integer, "prompt_tokens": pa.types.is_integer,
            "policy": pa.types.is_dictionary, "action": pa.types.is_dictionary,
            "level": pa.types.is_dictionary, "reason": pa.types.is_dictionary,
            "end_reason": pa.types.is_dictionary, "handover": pa.types.is_dictionary}
    for field in schema:
        if field.name in want and not want[field.name](field.type):
            fail(f"{name}.{field.name} is {field.type}")
    for nullable in ["sinr_db", "serving", "serving_kind", "prompt_tokens", "reason", "llm_p50_ms"]:
        if nullable in schema.names and not schema.field(nullable).nullable:
            fail(f"{name}.{nullable} is not nullable")


def check_same(csv_dir: Path, parquet_dir: Path) -> None:
    for name in TRACES:
        table = ds.dataset(parquet_dir / f"{name}.parquet", format="parquet").to_table()
        with open(csv_dir / f"{name}.csv", newline="") as f:
            rows = list(csv.reader(f))
        if not rows:
            if table.num_rows:
                fail(f"{name}: the CSV is empty, the Parquet has {table.num_rows} rows")
            print(f"{name}: no rows in either")
            continue
        header, rows = rows[0], rows[1:]
        if header != table.column_names:
            fail(f"{name}: columns {table.column_names} against the CSV's {header}")
        if len(rows) != table.num_rows:
            fail(f"{name}: {table.num_rows} rows against the CSV's {len(rows)}")
        check_types(name, table.schema)
        for at, column in enumerate(table.column_names):
            if column in TIMES:
                continue
            kind = table.schema.field(column).type
            values = table.column(column).to_pylist()
            for n, (row, value) in enumerate(zip(rows, values)):
                if not same_value(parsed(row[at], kind), value):
                    fail(f"{name} row {n} {column}: CSV {row[at]!r}, Parquet {value!r}")
        parts = sorted((parquet_dir / f"{name}.parquet").glob("part-*.parquet"))
        groups = [pq.ParquetFile(p).metadata.num_row_groups for p in parts]
        if any(g != 1 for g in groups):
            fail(f"{name}: row groups per part {groups}, not one per episode")
        print(f"{name}: {len(rows)} rows x {len(header)} columns equal, {len(parts)} parts")


def as_number(text: str):
    """A field of the research package's rows as a number where it is one (NaN and the
    empty field alike: no value), else the text."""
    if text in ("", "NaN", "nan"):
        return None
    try:
        return float(text)
    except ValueError:
        return text


def check_research_reader(csv_dir: Path, parquet_dir: Path) -> None:
    """skylane_research.traces.read_trace gives a Parquet run's rows as the CSV run's."""
    from skylane_research.traces import read_trace

    for name in TRACES:
        csv_rows, parquet_rows = read_trace(csv_dir, name), read_trace(parquet_dir, name)
        if len(csv_rows) != len(parquet_rows):
            fail(f"read_trace {name}: {len(parquet_rows)} rows against the CSV's {len(csv_rows)}")
        for n, (a, b) in enumerate(zip(csv_rows, parquet_rows)):
            if list(a) != list(b):
                fail(f"read_trace {name} row {n}: columns {list(b)} against {list(a)}")
            for column in a:
                if column not in TIMES and as_number(a[column]) != as_number(b[column]):
                    fail(f"read_trace {name} row {n} {column}: {a[column]!r} against {b[column]!r}")
    print("read_trace: the same rows from both runs")


def check_whole(run: Path) -> None:
    episodes = ds.dataset(run / "episodes.parquet", format="parquet").to_table().to_pylist()
    done = {row["episode"]: row for row in episodes}
    if len(done) != len(episodes):
        fail("an episode appears twice in episodes.parquet")
    hidden = sorted(p.name for p in run.glob("*.parquet/.part-*"))
    # pandas' and pyarrow's one-call readers open the directories too, hidden part or not.
    for name in TRACES:
        pq.read_table(run / f"{name}.parquet")
    steps = ds.dataset(run / "steps.parquet", format="parquet").to_table(columns=["episode", "step"])
    haps = ds.dataset(run / "haps.parquet", format="parquet").to_table(columns=["episode", "step"])
    for name, table, count in [("steps", steps, "uav_steps"), ("haps", haps, "steps")]:
        per_episode = {}
        for episode in table.column("episode").to_pylist():
            per_episode[episode] = per_episode.get(episode, 0) + 1
        # episodes.parquet is renamed into place last: every episode it lists is whole in
        # every trace, and a kill between the renames leaves a trace one whole episode ahead.
        ahead = set(per_episode) - set(done)
        if not set(done) <= set(per_episode) or (ahead and ahead != {max(done) + 1}):
            fail(f"{name} holds episodes {sorted(per_episode)}, episodes.parquet {sorted(done)}")
        for episode in done:
            rows = per_episode[episode]
            if rows != done[episode][count]:
                fail(f"{name}: episode {episode} has {rows} rows, its {count} is {done[episode][count]}")
    print(f"whole: {len(done)} episodes, {steps.num_rows} step rows, {haps.num_rows} haps rows, "
          f"hidden parts left by the kill: {hidden or 'none'}")


if __name__ == "__main__":
    if sys.argv[1] == "same":
        check_same(Path(sys.argv[2]), Path(sys.argv[3]))
        check_research_reader(Path(sys.argv[2]), Path(sys.argv[3]))
    else:
        check_whole(Path(sys.argv[2]))
