"""A run's traces read in either format skylane writes (``--trace-format csv|parquet``):
``NAME.csv``, or ``NAME.parquet/``, a directory of one Parquet part per episode. Rows come
back as dicts of the text the CSV holds, so code written against the CSV traces reads a
Parquet run unchanged. pyarrow is imported only when a Parquet trace is read."""

from __future__ import annotations

import csv
from pathlib import Path


def trace_path(run: Path, name: str) -> Path:
    """Where the trace ``name`` (steps, haps, episodes, decisions) of run directory ``run``
    is: ``NAME.parquet`` when the run wrote Parquet, else ``NAME.csv``."""
    parquet = Path(run) / f"{name}.parquet"
    return parquet if parquet.exists() else Path(run) / f"{name}.csv"


def read_trace(run: Path, name: str) -> list[dict]:
    """Every row of one trace of a run directory, as dicts of CSV text."""
    return read_table(trace_path(run, name))


def read_table(path: Path) -> list[dict]:
    """Every row of a CSV file, a Parquet file or a directory of Parquet parts, as dicts
    of CSV text (an empty field for a null, ``true``/``false`` for a flag)."""
    path = Path(path)
    if path.suffix != ".parquet":
        with path.open(newline="") as f:
            return list(csv.DictReader(f))
    import pyarrow.dataset as ds  # only a Parquet run needs pyarrow

    table = ds.dataset(path, format="parquet").to_table()
    columns = {name: [_text(v) for v in table.column(name).to_pylist()] for name in table.column_names}
    return [dict(zip(columns, values)) for values in zip(*columns.values())]


def _text(value) -> str:
    """A value as the CSV writes it."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)
