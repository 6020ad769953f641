"""The paper-reproduction driver behind scripts/reproduce-paper.sh, run as
`python -m skylane_research.reproduce`; `--help` says what it does."""
