"""Reading and writing the CSV files that skylane writes and the driver merges."""

import csv
from pathlib import Path

# The columns that time a run on this machine: OUT keeps none of them, so a rerun
# elsewhere writes the same files.
TIMING_COLUMNS = {"wall_s", "reset_s", "llm_p50_ms", "llm_p95_ms"}


def read_csv(path: Path) -> list[dict]:
    """Every row of a CSV file, as dicts by column."""
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def read_csv_header(path: Path) -> list[str]:
    """A CSV file's columns, in order."""
    with path.open(newline="") as f:
        return next(csv.reader(f))


def write_csv(path: Path, rows: list[dict], columns: list[str]) -> None:
    """`rows` with `columns` (others left out), creating the directory."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
