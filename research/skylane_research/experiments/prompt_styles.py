"""The compact UAV prompts against the paper-style ones (results/prompt-styles/): llm-llm
on the same seeds, server and model under each `[agents.llm.prompts] style` (and the
compact style with spelled-out replies), then each arm's fallback rate, action
distribution, rewards, and what the server processed.

    python -m skylane_research.experiments.prompt_styles --bin target/release/skylane \\
        --url http://127.0.0.1:8089/v1

Each arm is `skylane run --policy llm-llm` on a copy of the bundled scenario whose
`[agents.llm.prompts]` names the style and whose `[agents.llm.client]` names the reply
format; nothing else differs. The per-request timeout is
long (`--timeout`), so that a fallback means a reply the parser refused, not a slow
machine. The meta-controller's prompt has one style; its decisions are left out of the
UAV figures.
"""

from __future__ import annotations

import argparse
import collections
import csv
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from ..checkout import ROOT
from ..traces import read_trace

# Each arm: its name, the UAV prompts' style and the UAV reply format. The third arm
# separates the reply format's effect from the prompt style's.
ARMS = (("compact", "compact", "code"), ("paper", "paper", "code"),
        ("compact-spelled", "compact", "compact"))
TRANSPORT = ("FASTER", "SLOWER", "LANE_LEFT", "LANE_RIGHT", "IDLE")
TELECOM = ("t1", "t2", "t3")


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The experiment's options."""
    parser = argparse.ArgumentParser(prog="python -m skylane_research.experiments.prompt_styles",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", type=Path, required=True, help="the skylane binary")
    parser.add_argument("--url", required=True, help="the LLM server's base URL (.../v1)")
    parser.add_argument("--out", type=Path, default=ROOT / "results/prompt-styles")
    parser.add_argument("--work", type=Path, default=ROOT / "runs/prompt-styles")
    parser.add_argument("--uavs", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=42)
    parser.add_argument("--timeout", type=float, default=300.0,
                        help="seconds per LLM request, so a slow machine does not fall back")
    return parser.parse_args(argv)


def scenario_for(args, arm: str, style: str, reply: str) -> Path:
    """A copy of the bundled scenario whose UAV prompts are written in `style` and whose
    UAV replies take the `reply` format."""
    target = args.work / f"scenario-{arm}"
    if not target.is_dir():
        shutil.copytree(ROOT / "sumo-scenarios/aerial-highway", target)
        with open(target / "scenario.toml", "a") as file:
            file.write(f'\n[agents.llm.prompts]\nstyle = "{style}"\n'
                       f'\n[agents.llm.client]\nbatch_deadline_s = {10 * args.timeout}\n'
                       f'uav_reply = "{reply}"\n')
    return target


def run(args, arm: str, style: str, reply: str) -> tuple[Path, float]:
    """One arm's episodes and their wall time; skipped when they are complete."""
    out = args.work / arm
    wall_file = out / "wall_s.txt"
    if wall_file.is_file():
        return out, float(wall_file.read_text())
    shutil.rmtree(out, ignore_errors=True)
    command = [args.bin, "run", "--policy", "llm-llm", "--scenario",
               scenario_for(args, arm, style, reply),
               "--uavs", args.uavs, "--episodes", args.episodes, "--seed", args.seed,
               "--llm-base-url", args.url, "--llm-timeout", args.timeout, "--out", out]
    started = time.monotonic()
    subprocess.run([str(part) for part in command], check=True, stdout=subprocess.DEVNULL)
    wall = time.monotonic() - started
    wall_file.write_text(f"{wall:.1f}\n")
    return out, wall


def shares(counter: collections.Counter, names: tuple[str, ...]) -> dict:
    """Each name's share of the counted decisions."""
    total = sum(counter.values()) or 1
    return {name: counter[name] / total for name in names}


def number(text: str) -> float:
    """A trace field as a number; a flag (`true`/`false`) counts as 1 or 0."""
    flags = {"true": 1.0, "false": 0.0}
    return flags[text] if text in flags else float(text)


def mean_of(rows: list[dict], column: str) -> float:
    """The mean of a numeric (or flag) column over the rows that have it."""
    values = [number(r[column]) for r in rows if r.get(column, "") != ""]
    return statistics.fmean(values) if values else float("nan")


def arm_summary(out: Path, wall: float) -> dict:
    """One arm's figures from its decisions and episodes traces."""
    decisions = [r for r in read_trace(out, "decisions") if r["level"] == "uav"]
    episodes = read_trace(out, "episodes")
    parsed = [r for r in decisions if r["fell_back"] == "false"]
    transport = collections.Counter(r["action"].split(" ")[0] for r in parsed)
    telecom = collections.Counter(r["action"].split(" ")[-1] for r in parsed)
    requested = [r for r in decisions if r["from_cache"] != "true"]
    return {
        "uav_decisions": len(decisions),
        "fallback_rate": 1 - len(parsed) / max(1, len(decisions)),
        "fallback_reasons": dict(collections.Counter(
            r["reason"] for r in decisions if r["fell_back"] == "true")),
        "from_reply_cache": 1 - len(requested) / max(1, len(decisions)),
        "prompt_tokens": mean_of(requested, "prompt_tokens"),
        "uncached_tokens": mean_of(requested, "uncached_tokens"),
        "completion_tokens": mean_of(requested, "completion_tokens"),
        "transport": shares(transport, TRANSPORT),
        "telecom": shares(telecom, TELECOM),
        "total_reward": mean_of(episodes, "total_reward"),
        "transport_reward": mean_of(episodes, "transport_reward"),
        "telecom_reward": mean_of(episodes, "telecom_reward"),
        "steps": mean_of(episodes, "steps"),
        "collision_episodes": mean_of(episodes, "collision_episode")
        if "collision_episode" in episodes[0] else float("nan"),
        "decisions_per_s": len(decisions) / wall if wall > 0 else float("nan"),
        "wall_s": wall,
    }


ROWS = (
    ("UAV decisions", "uav_decisions", "{:.0f}"),
    ("fallback rate", "fallback_rate", "{:.3f}"),
    ("served by the reply cache", "from_reply_cache", "{:.3f}"),
    ("prompt tokens per request", "prompt_tokens", "{:.1f}"),
    ("uncached prompt tokens per request (server's count)", "uncached_tokens", "{:.1f}"),
    ("reply tokens per request", "completion_tokens", "{:.1f}"),
    ("mean total reward per episode", "total_reward", "{:.3f}"),
    ("mean transport reward per episode", "transport_reward", "{:.3f}"),
    ("mean telecom reward per episode", "telecom_reward", "{:.3f}"),
    ("mean steps per episode", "steps", "{:.1f}"),
    ("episodes with a collision", "collision_episodes", "{:.3f}"),
    ("UAV decisions per second (this machine, as loaded)", "decisions_per_s", "{:.3f}"),
)


def table(summaries: dict) -> list[str]:
    """The README's comparison table, one column per style."""
    lines = ["| measure | " + " | ".join(summaries) + " |",
             "|---|" + "---|" * len(summaries)]
    for label, key, form in ROWS:
        cells = [form.format(s[key]) for s in summaries.values()]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    for group, names in (("transport", TRANSPORT), ("telecom", TELECOM)):
        for name in names:
            cells = [f"{s[group][name]:.3f}" for s in summaries.values()]
            lines.append(f"| share of {name} among parsed decisions | " + " | ".join(cells) + " |")
    return lines


def write(args, summaries: dict) -> None:
    """README.md and summary.csv under --out."""
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "summary.csv", "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["arm"] + [key for _, key, _ in ROWS]
                        + [f"transport_{n}" for n in TRANSPORT] + [f"telecom_{n}" for n in TELECOM])
        for arm, s in summaries.items():
            writer.writerow([arm] + [s[key] for _, key, _ in ROWS]
                            + [s["transport"][n] for n in TRANSPORT]
                            + [s["telecom"][n] for n in TELECOM])
    reasons = "; ".join(f"{arm}: {s['fallback_reasons'] or 'none'}"
                        for arm, s in summaries.items())
    text = [
        "# Compact UAV prompts against the paper-style ones",
        "",
        "Made by `scripts/compare-prompt-styles.sh` (`python -m "
        "skylane_research.experiments.prompt_styles`): `skylane run --policy llm-llm` with "
        f"{args.uavs} UAVs, {args.episodes} episodes from seed {args.seed}, the bundled "
        "scenario, model and server, in three arms: `compact` (`[agents.llm.prompts] style = "
        "\"compact\"` with code replies such as `\"F1\"`, both defaults), `paper` (the "
        "appendix's template with brief examples, code replies) and `compact-spelled` (the "
        "compact prompts with the spelled-out reply `\"FASTER t1\"`, `[agents.llm.client] "
        "uav_reply = \"compact\"`), which separates the reply format from the prompt style. "
        "Each request may take up to "
        f"{args.timeout:.0f} s, so a fallback is a refused reply, not a slow machine.",
        "",
        *table(summaries),
        "",
        f"Fallback reasons: {reasons}.",
        "",
        "The seeds fix the first step's traffic; after it, each arm's decisions move the "
        "UAVs differently, so later steps are not paired. With a 135M-parameter model the "
        "decisions say more about the model than about the prompt; the comparison shows "
        "whether the compact form changes them, not which form a capable model prefers.",
    ]
    (args.out / "README.md").write_text("\n".join(text) + "\n")


def main(argv: list[str] | None = None) -> int:
    """Runs every arm (resumable per arm) and writes the comparison."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    args.work.mkdir(parents=True, exist_ok=True)
    summaries = {}
    for arm, style, reply in ARMS:
        print(f"[prompt-styles] {arm} ...", file=sys.stderr, flush=True)
        summaries[arm] = arm_summary(*run(args, arm, style, reply))
    write(args, summaries)
    print(f"wrote {args.out}/README.md and summary.csv", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
