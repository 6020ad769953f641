"""The README's tables beside the claims: the training runs, the learners with and
without the shield, per training seed and per station count (the transfer table), the
LLM methods and the SB3 cross-check."""

from __future__ import annotations

import json
import statistics

from ..ci import mean_ci
from .claims import against_line
from .csvfiles import read_csv
from .layout import learners, run_name, sb3_dir, training_runs
from .results import (PAPER_COLLISION_LINE, curves, fmt, greedy_curves, greedy_window,
                      last_window, metric)


def training_table(args) -> list[str]:
    """Each training run's stop, its greedy plateau (the convergence test's curve) and its
    last ε-greedy window: with ε at its floor, a random action among many UAVs ends
    episodes early, so this shows how far exploration holds a curve under the policy it
    trains."""
    lines = ["| run | UAVs | seed | episodes | greedy total reward | ε-greedy total reward "
             "| ε-greedy steps |", "|---|---|---|---|---|---|---|"]
    for learner, trained in training_runs(args):
        name = run_name(learner, trained)
        for u in sorted(args.uavs):
            greedy = greedy_curves(args, name, u)
            for k, (status, rows) in enumerate(curves(args, name, u)):
                stop = f"{status['episodes']}" + ("" if status["converged"] else " (not converged)")
                lines.append(f"| {name} | {u} | {k} | {stop} | "
                             f"{fmt(greedy_window(args, *greedy[k]))} | "
                             f"{fmt(last_window(args, rows, 'total_reward'))} | "
                             f"{fmt(last_window(args, rows, 'steps'), digits=1)} |")
    return lines


def shield_variants(args, learner: str) -> list[tuple[str, str, str]]:
    """(name, shield trained under, shield evaluated under) of a learner's variants."""
    variants = [("no shield", "none", "none"), ("shield at eval", "none", "ttc")]
    if learner in args.train_shielded:
        variants.append(("trained and evaluated with shield", "ttc", "ttc"))
    return variants


def shield_table(args, summary: list[dict]) -> list[str]:
    """Per learner, density and shield variant: the episode-level collision rate against
    the paper's 0.08 line (by its CI), the per-UAV rate and the total reward."""
    lines = ["| learner | UAVs | variant | episodes with a collision | per-UAV collision rate "
             f"| total reward | below the paper's {PAPER_COLLISION_LINE} |",
             "|---|---|---|---|---|---|---|"]
    for learner in learners(args):
        for u in sorted(args.uavs):
            for name, trained, shield in shield_variants(args, learner):
                def value(m: str) -> tuple[float, float]:
                    """This variant's mean and CI of measure `m`."""
                    return metric(summary, learner, shield, u, m, trained)
                episodes = value("collision_episode")
                below = against_line([(u, *episodes)], PAPER_COLLISION_LINE)[0]
                lines.append(f"| {learner} | {u} | {name} | {fmt(*episodes, digits=3)} | "
                             f"{fmt(*value('collision_rate'), digits=3)} | "
                             f"{fmt(*value('total_reward'))} | {below} |")
    return lines


def transfer_table(args, by_stations: list[dict]) -> list[str]:
    """Each learner's greedy total reward (episode-level collision rate) at each station
    count, mean ± 95% CI over seeds and episodes, the trained count marked."""
    header = [f"{s} stations" + (" (trained)" if s == args.train_stations else "")
              for s in args.stations]
    lines = ["| learner | UAVs | " + " | ".join(header) + " |",
             "|---|---|" + "---|" * len(args.stations)]
    for learner in learners(args):
        for u in sorted(args.uavs):
            cells = []
            for s in args.stations:
                at = [r for r in by_stations if int(r["stations"]) == s]
                total = metric(at, learner, "none", u, "total_reward")
                rate = metric(at, learner, "none", u, "collision_episode")
                cells.append(f"{fmt(*total)} ({fmt(*rate, digits=3)})")
            lines.append(f"| {learner} | {u} | " + " | ".join(cells) + " |")
    return lines
def seed_table(args, rows: list[dict]) -> list[str]:
    """Each trained learner's greedy total reward per training seed, without the shield:
    one poor final checkpoint shows here, where the pooled mean hides it."""
    lines = ["| learner | UAVs | " + " | ".join(f"seed {k}" for k in range(args.seeds)) + " |",
             "|---|---|" + "---|" * args.seeds]
    for learner in learners(args):
        for u in sorted(args.uavs):
            cells = []
            for k in range(args.seeds):
                values = [float(r["total_reward"]) for r in greedy_rows(rows, learner, u, k)]
                cells.append(fmt(*mean_ci(values)) if values else "-")
            lines.append(f"| {learner} | {u} | " + " | ".join(cells) + " |")
    return lines


def greedy_rows(rows: list[dict], learner: str, uavs: int, seed_index: int,
                stations: int | None = None) -> list[dict]:
    """One trained seed's unshielded eval rows at one density, at one station count or
    (None) at every one."""
    return [r for r in rows
            if r["policy"] == learner and r["shield"] == "none" and r["trained_shield"] == "none"
            and int(r["uavs_grid"]) == uavs and r["train_seed"] == str(seed_index)
            and (stations is None or int(r["stations"]) == stations)]


def greedy_means(rows: list[dict], learner: str, uavs: int, seed_index: int,
                 stations: int) -> tuple[float, float] | None:
    """One trained seed's unshielded mean total reward and collision rate at one station
    count, or None when the grid has no such cell."""
    got = greedy_rows(rows, learner, uavs, seed_index, stations)
    if not got:
        return None
    return (statistics.fmean(float(r["total_reward"]) for r in got),
            statistics.fmean(float(r["collision_rate"]) for r in got))


def station_table(args, rows: list[dict]) -> list[str]:
    """Each trained seed's greedy reward and collision rate per station count: a learner
    trained on --train-stations stations meets the other counts only at evaluation, and a
    seed that fails there fails in nearly every episode, which the pooled means average away."""
    header = [f"{s} stations" + (" (trained)" if s == args.train_stations else "")
              for s in args.stations]
    lines = ["| learner | UAVs | seed | " + " | ".join(header) + " |",
             "|---|---|---|" + "---|" * len(args.stations)]
    for learner in learners(args):
        for u in sorted(args.uavs):
            for k in range(args.seeds):
                means = [greedy_means(rows, learner, u, k, s) for s in args.stations]
                cells = ["-" if m is None else f"{fmt(m[0])} ({fmt(m[1], digits=3)})"
                         for m in means]
                lines.append(f"| {learner} | {u} | {k} | " + " | ".join(cells) + " |")
    return lines


def worst_collision_rates(args, rows: list[dict]) -> tuple[dict[int, float], float | None]:
    """The highest mean collision rate of any trained seed at the training station count,
    per density, and at the other counts over every density (None on a grid without any)."""
    trained: dict[int, float] = {}
    other = None
    for learner in learners(args):
        for u in args.uavs:
            for k in range(args.seeds):
                for s in args.stations:
                    means = greedy_means(rows, learner, u, k, s)
                    if means is None:
                        continue
                    if s == args.train_stations:
                        trained[u] = max(trained.get(u, 0.0), means[1])
                    else:
                        other = means[1] if other is None else max(other, means[1])
    return trained, other


def worst_rates_line(at_trained: dict[int, float], elsewhere: float | None) -> str:
    """The sentence naming `worst_collision_rates`' rates."""
    per_density = ", ".join(f"{fmt(rate, digits=3)} at {u} UAVs" for u, rate in at_trained.items())
    line = f"The highest collision rate of any seed at the trained count is {per_density or '-'}"
    if elsewhere is None:
        return line + "."
    return line + f"; at the other counts it is {fmt(elsewhere, digits=3)}."


def fallback_reasons(args, policy: str, uavs: int) -> str:
    """Why the cell's LLM decisions fell back, from OUT/llm/fallbacks.csv."""
    path = args.out / "llm" / "fallbacks.csv"
    if not path.is_file():
        return "not recorded (no llm/fallbacks.csv)"
    rows = read_csv(path)
    counts = [(r["reason"], r["decisions"]) for r in rows
              if r["policy"] == policy and int(r["uavs"]) == uavs]
    return ", ".join(f"{n} {reason}" for reason, n in counts) or "-"


def llm_lines(args, llm: list[dict]) -> list[str]:
    """The LLM methods' section: one table row per method and density, or why there is none."""
    if not llm:
        return ["The LLM stage did not run (`--stages` left it out)."]
    by: dict[tuple, list[dict]] = {}
    for r in llm:
        by.setdefault((r["policy"], int(r["uavs_grid"])), []).append(r)
    lines = []
    if not args.llm_base_url:
        lines.append("**Not the paper's setting.** Without `--llm-base-url` the LLM methods ran "
                     "2 episodes each at 5 UAVs and 10 stations on the bundled SmolLM2-135M CPU "
                     "model, which answers nearly every state alike; these rows only show the path runs.")
    lines += ["", "| method | UAVs | episodes | total reward | collision rate | LLM decisions "
              "| fallbacks | their reasons (decisions.csv) |", "|---|---|---|---|---|---|---|---|"]
    lines += [llm_row(args, policy, u, rows) for (policy, u), rows in sorted(by.items())]
    return lines


def llm_row(args, policy: str, uavs: int, rows: list[dict]) -> str:
    """The LLM table's row of one method at one density, from its llm/eval.csv rows."""
    m, h = mean_ci([float(r["total_reward"]) for r in rows])
    c, ch = mean_ci([float(r["collision_rate"]) for r in rows])
    dec = sum(int(r.get("llm_decisions") or 0) for r in rows)
    fb = sum(int(r.get("llm_fallbacks") or 0) for r in rows)
    return (f"| {policy} | {uavs} | {len(rows)} | {fmt(m, h)} | {fmt(c, ch, 3)} | {dec} | {fb} "
            f"| {fallback_reasons(args, policy, uavs)} |")


def sb3_lines(args) -> list[str]:
    """Our DDQN against SB3's DQN, seed by seed, on the same budgets."""
    seeds = [k for k in range(args.seeds) if (sb3_dir(args, k) / "summary.json").is_file()]
    if not seeds:
        return ["The SB3 stage did not run (`--stages` left it out)."]
    w = args.check_every
    lines = [
        f"Stable-Baselines3's DQN trained through `skylane.parallel_env` (the UAVs share one "
        f"network, as ours do) at {sorted(args.uavs)[0]} UAVs on each training seed's budget "
        "(the transitions our DDQN used), with DdqnConfig's hyper-parameters "
        "(`skylane_research.experiments.sb3_crosscheck` maps each one; SB3's DQN is not "
        "double). Figure: "
        "`sb3/curves/learning_total.png` (mean of the seeds, 95% CI over seeds).",
        "",
        f"| seed | transitions | ours, last {w} training episodes | SB3, last {w} training episodes "
        "| ours, greedy on 100 held-out seeds | SB3, greedy on the same seeds | ours / SB3 |",
        "|---|---|---|---|---|---|---|",
    ]
    ours_all, theirs_all = [], []
    for k in seeds:
        line, ours, theirs = sb3_row(args, k)
        lines.append(line)
        ours_all.append(ours)
        theirs_all.append(theirs)
    o, oh = mean_ci(ours_all)
    t, th = mean_ci(theirs_all)
    lines += ["", f"Held out, over the seeds: ours {fmt(o, oh)}, SB3 {fmt(t, th)}. "
              f"Our DDQN reaches at least SB3's reward: **{sb3_verdict(o, oh, t, th, len(seeds))}**."]
    return lines


def sb3_row(args, k: int) -> tuple[str, float, float]:
    """Seed k's row of the SB3 table, with its held-out means, ours and SB3's."""
    d = sb3_dir(args, k)
    w = args.check_every
    summary = json.loads((d / "summary.json").read_text())
    finals = {name: mean_ci([float(r["total_reward"]) for r in read_csv(path)[-w:]])
              for name, path in (("sb3", d / "train.csv"), ("ours", d / "ddqn" / "train.csv"))}
    ours, theirs = summary["heldout_mean_ours"], summary["heldout_mean_sb3"]
    line = (f"| {k} | {summary['transitions']} | {fmt(*finals['ours'])} | {fmt(*finals['sb3'])} "
            f"| {ours:.2f} | {theirs:.2f} | {ours / theirs:.3f} |")
    return line, ours, theirs


def sb3_verdict(o: float, oh: float, t: float, th: float, seeds: int) -> str:
    """Whether our held-out mean `o` (CI `oh`) reaches SB3's `t` (CI `th`) over `seeds`."""
    if o >= t:
        return "yes"
    if seeds == 1:
        return "no, on the one seed run"
    return "no" if o + oh < t - th else "not resolved at this many seeds"


