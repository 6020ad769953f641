"""Summarises scripts/memory-growth.sh: one row per arm and round of replayed seeds.

Reads OUT/{no-memory,with-memory,strict-memory}/{train.csv,decisions.csv}; writes OUT/rounds.csv and
prints it as a table. Usage: python -m skylane_research.bench.memory_rounds OUT SEEDS
"""

import csv
import json
import sys
from collections import Counter, defaultdict
from pathlib import Path

from ..traces import read_trace


def rounds(arm_dir: Path, seeds: int):
    """rounds.csv's rows of one arm: one per round of its replayed seeds."""
    episodes = list(csv.DictReader(open(arm_dir / "train.csv")))
    decisions = defaultdict(list)
    for row in read_trace(arm_dir, "decisions"):
        if row["level"] == "uav":
            decisions[int(row["episode"])].append(row)
    by_round = defaultdict(list)
    for row in episodes:
        by_round[int(row["episode"]) // seeds].append(row)
    memory_before = 0
    for index in sorted(by_round):
        rows = by_round[index]
        mean = lambda key: sum(float(r[key]) for r in rows) / len(rows)
        made = [d for r in rows for d in decisions[int(r["episode"])]]
        actions = Counter(d["action"].split()[0] for d in made)
        top, top_count = actions.most_common(1)[0] if actions else ("", 0)
        yield {
            "round": index,
            "seeds": " ".join(r["seed"] for r in rows),
            "memory_before": memory_before,
            "total_reward": round(mean("total_reward"), 3),
            "transport_reward": round(mean("transport_reward"), 3),
            "telecom_reward": round(mean("telecom_reward"), 3),
            "collision_rate": round(mean("collision_rate"), 4),
            "uav_decisions": len(made),
            "fallbacks": sum(d["fell_back"] == "true" for d in made),
            "top_transport": top,
            "top_transport_share": round(top_count / len(made), 3) if made else 0.0,
        }
        memory_before = int(rows[-1]["transitions"])


def memory_verdicts(arm_dir: Path):
    """(stored, good, threshold) for the arm's UAV memory, judged as skylane judges it."""
    run = json.load(open(arm_dir / "run.json"))
    threshold = run["scenario"]["agents"]["llm"]["memory"]["good_min_reward"]
    stored = good = 0
    for line in open(arm_dir / "checkpoint" / "memory.jsonl"):
        experience = json.loads(line)
        stored += 1
        good += experience["reward"] >= threshold and not experience["collided"]
    return stored, good, threshold


def main() -> None:
    """Every arm's rounds into OUT/rounds.csv and a table, then each arm's memory verdict."""
    out, seeds = Path(sys.argv[1]), int(sys.argv[2])
    table = []
    for arm in ("no-memory", "with-memory", "strict-memory"):
        if not (out / arm / "train.csv").is_file():
            print(f"memory_rounds: no {out / arm / 'train.csv'}; arm skipped", file=sys.stderr)
            continue
        for row in rounds(out / arm, seeds):
            table.append({"arm": arm, **row})
    with open(out / "rounds.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)
    columns = list(table[0])
    widths = [max(len(c), *(len(str(r[c])) for r in table)) for c in columns]
    print("  ".join(c.ljust(w) for c, w in zip(columns, widths)))
    for r in table:
        print("  ".join(str(r[c]).ljust(w) for c, w in zip(columns, widths)))
    for arm in sorted({r["arm"] for r in table}):
        stored, good, threshold = memory_verdicts(out / arm)
        print(f"{arm}: {good} of {stored} stored UAV experiences are good (reward >= {threshold}, no collision)")


if __name__ == "__main__":
    main()
