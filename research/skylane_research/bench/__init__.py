"""The Python halves of scripts/bench.sh and scripts/memory-growth.sh, each run as
`python -m skylane_research.bench.<name>`."""
