"""The skylane checkout this package sits in. The package is linked into .venv from
research/, never copied, so its own files tell where the scenarios, scripts and results
are."""

from pathlib import Path

# This file is research/skylane_research/checkout.py.
ROOT = Path(__file__).resolve().parents[2]
