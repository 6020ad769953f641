"""`python -m skylane_research.reproduce`, which scripts/reproduce-paper.sh runs."""

import sys

from .cli import entry

if __name__ == "__main__":
    sys.exit(entry())
