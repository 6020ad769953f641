"""Small dev tools: golden-trace checks and the shield's tables, each run as
`python -m skylane_research.tools.<name>`."""
