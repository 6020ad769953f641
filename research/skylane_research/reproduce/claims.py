"""results/paper/README.md: one row per claim of the seed paper, ours beside it.

Rendered by the driver's readme step (the report stage's last, or `--stages readme`
alone) from the files beside the README and nothing else: summary.csv, eval.csv,
curves/*/status.json and train.csv, sb3/, llm/eval.csv and llm/fallbacks.csv. So
`--stages readme --check` can prove a committed README is what its files say.
"""

from __future__ import annotations

import json
import shlex
import statistics

from ..ci import mean_ci
from .csvfiles import read_csv
from .layout import episodes_per_seed, run_name, sb3_dir, training_runs
from .methods import LEARNERS

PAPER_DDQN_PLATEAU = 23.0
PAPER_ENVELOPE_PLATEAU = 20.0
PAPER_COLLISION_LINE = 0.08


def fmt(mean: float, half: float | None = None, digits: int = 2) -> str:
    """A mean, and its CI half-width when given, as the tables print them."""
    if half is None:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {half:.{digits}f}"


def cell(summary: list[dict], policy: str, shield: str, uavs: int, trained: str) -> dict | None:
    """summary.csv's row of one method, shield, density and training shield, if any."""
    for row in summary:
        if (row["policy"], row["shield"], int(row["uavs"]), row["trained_shield"]) == (
                policy, shield, uavs, trained):
            return row
    return None


def metric(summary, policy, shield, uavs, name, trained="none") -> tuple[float, float]:
    """A summary.csv value and its CI; `trained` is the shield the learner trained under."""
    row = cell(summary, policy, shield, uavs, trained)
    if row is None:
        return float("nan"), float("nan")
    return float(row[name]), float(row[f"{name}_ci95"])


def trained_learners(args) -> list[str]:
    """The methods of --methods that train."""
    return [m for m in args.methods if m in LEARNERS]


def curves(args, learner: str, uavs: int) -> list[tuple[dict, list[dict]]]:
    """(status.json, train.csv rows) of each seed's published run of `learner`."""
    out = []
    for seed_index in range(args.seeds):
        d = args.out / "curves" / f"u{uavs}" / f"{learner}-seed{seed_index}"
        out.append((json.loads((d / "status.json").read_text()), read_csv(d / "train.csv")))
    return out


def last_window(args, rows: list[dict], column: str) -> float:
    """A training curve's mean over its last --check-every episodes."""
    return statistics.fmean(float(r[column]) for r in rows[-args.check_every:])


def plateau(args, learner: str, uavs: int, column: str = "total_reward") -> tuple[float, float]:
    """Mean over the last --check-every training episodes, mean and CI over seeds."""
    return mean_ci([last_window(args, rows, column) for _, rows in curves(args, learner, uavs)])


def training_table(args) -> list[str]:
    """Each training run's stop and its last window: with ε at its floor, a random action
    among many UAVs ends episodes early, so beside the greedy scores this shows how far
    exploration holds a curve under the policy it trains."""
    lines = ["| run | UAVs | seed | episodes | total reward | steps |",
             "|---|---|---|---|---|---|"]
    for learner, trained in training_runs(args):
        name = run_name(learner, trained)
        for u in sorted(args.uavs):
            for k, (status, rows) in enumerate(curves(args, name, u)):
                stop = f"{status['episodes']}" + ("" if status["converged"] else " (not converged)")
                lines.append(f"| {name} | {u} | {k} | {stop} | "
                             f"{fmt(last_window(args, rows, 'total_reward'))} | "
                             f"{fmt(last_window(args, rows, 'steps'), digits=1)} |")
    return lines


def series(summary, policy, shield, name, uavs_grid) -> str:
    """One measure of one method at each density, as `density: mean ± CI` pairs."""
    return ", ".join(
        f"{u}: {fmt(*metric(summary, policy, shield, u, name), digits=3 if 'rate' in name else 2)}"
        for u in uavs_grid
    )


def u_shaped(summary, policy, name, uavs_grid) -> bool:
    """Lowest at an interior density, with both ends above it by more than the CIs
    (`u_shape_rows` leaves the claim unchecked on a grid that stops at 20 UAVs, the paper's
    minimum, as such a grid cannot show the rise)."""
    values = [metric(summary, policy, "none", u, name) for u in uavs_grid]
    low = min(range(len(values)), key=lambda i: values[i][0])
    if low in (0, len(values) - 1):
        return False
    m, h = values[low]
    return all(values[i][0] - values[i][1] > m + h for i in (0, len(values) - 1))


def unchecked(needs: str) -> str:
    """The verdict of a claim about density that this run's --uavs cannot test."""
    return f"not checked: needs {needs} in --uavs"


def claim_rows(args, summary: list[dict]) -> list[tuple[str, str, str, str]]:
    """(claim, paper, ours, holds) for every claim of the paper these results can speak to."""
    grid = sorted(args.uavs)
    learners = trained_learners(args)
    return [*convergence_rows(args, learners, grid[0]),
            *ddqn_plateau_rows(args, learners, grid[0]),
            *envelope_rows(args, learners, grid[0]),
            *u_shape_rows(args, summary, grid),
            *collision_rows(summary, learners, grid),
            *telecom_rows(summary, learners, grid),
            *steps_rows(args, summary, grid),
            *episode_length_rows(args, learners, grid[0])]


def convergence_rows(args, learners: list[str], first: int) -> list[tuple]:
    """Each learner converging near 10⁴ episodes, an order of magnitude after the dual LLM."""
    rows = []
    for learner in learners:
        statuses = [s for s, _ in curves(args, learner, first)]
        eps = ", ".join(f"{s['episodes']}{'' if s['converged'] else ' (not converged)'}"
                        for s in statuses)
        slower = all(s["converged"] and s["episodes"] >= 5_000 for s in statuses)
        rows.append((
            f"{learner} converges about an order of magnitude later than the dual LLM "
            f"(1.5×10³ episodes), i.e. near 10⁴",
            "≈10⁴ episodes (Fig. 2a)",
            f"{eps} episodes at {first} UAVs (convergence test, {args.seeds} seeds)",
            "yes" if slower else "no: ours converge (or stop) sooner",
        ))
    return rows


def ddqn_plateau_rows(args, learners: list[str], first: int) -> list[tuple]:
    """DDQN's training plateau beside the paper's 23."""
    if "ddqn" not in learners:
        return []
    m, h = plateau(args, "ddqn", first)
    return [("DDQN saturates near 23", f"{PAPER_DDQN_PLATEAU:.0f}",
             f"{fmt(m, h)} (last {args.check_every} training episodes, {first} UAVs)",
             "scale differs (see *Reward scale*)")]


def envelope_rows(args, learners: list[str], first: int) -> list[tuple]:
    """Envelope's plateau under DDQN's, when both learners ran."""
    if set(learners) != {"ddqn", "envelope"}:
        return []
    d, dh = plateau(args, "ddqn", first)
    e, eh = plateau(args, "envelope", first)
    return [("Envelope plateaus below 20, under DDQN", "< 20, below DDQN's 23",
             f"envelope {fmt(e, eh)} vs ddqn {fmt(d, dh)}",
             "yes" if e + eh < d - dh else ("no" if e - eh > d + dh else "within the CIs"))]


def u_shape_rows(args, summary: list[dict], grid: list[int]) -> list[tuple]:
    """Each method's total reward falling to 20 UAVs and rising after (Fig. 3a)."""
    rows = []
    for policy in args.methods:
        shaped = u_shaped(summary, policy, "total_reward", grid)
        rows.append((f"U-shape of total reward against density ({policy})",
                     "falls from 5 to 20 UAVs, rises after (Fig. 3a)",
                     series(summary, policy, "none", "total_reward", grid),
                     unchecked("3 densities or more, one above 20") if len(grid) < 3
                     or grid[-1] <= 20 else "yes" if shaped else "no"))
    return rows


def collision_rows(summary: list[dict], learners: list[str], grid: list[int]) -> list[tuple]:
    """Each learner's collision rate low up to 20 UAVs and sharply higher above 30."""
    low = [u for u in grid if u <= 20]
    high = [u for u in grid if u > 30]
    rows = []
    for policy in learners:
        lows = [metric(summary, policy, "none", u, "collision_rate")[0] for u in low]
        highs = [metric(summary, policy, "none", u, "collision_rate")[0] for u in high]
        # "Sharply": every density above 30 at more than twice the worst low-density rate.
        holds = bool(lows and highs) and max(lows) < 0.12 and min(highs) > 2 * max(lows)
        rows.append((f"collision rate below 0.12 at low density (M ≤ 20), rising sharply "
                     f"(to over twice that) at M > 30 ({policy})",
                     "< 0.12, then up (Fig. 3c); dual LLM < 0.08",
                     series(summary, policy, "none", "collision_rate", grid),
                     unchecked("densities both at most 20 and above 30") if not (lows and highs)
                     else "yes" if holds else "no"))
    return rows


def telecom_rows(summary: list[dict], learners: list[str], grid: list[int]) -> list[tuple]:
    """DDQN's telecom reward dropping beyond 25 UAVs, on a grid with 20 and more than 25."""
    if not ("ddqn" in learners and 20 in grid and any(u > 25 for u in grid)):
        return []
    base, bh = metric(summary, "ddqn", "none", 20, "telecom_reward")
    beyond = [metric(summary, "ddqn", "none", u, "telecom_reward") for u in grid if u > 25]
    holds = all(m + h < base - bh for m, h in beyond)
    return [("DDQN's telecom reward drops beyond 25 UAVs", "drops (Fig. 3b)",
             series(summary, "ddqn", "none", "telecom_reward", grid),
             "yes" if holds else "no")]


def steps_rows(args, summary: list[dict], grid: list[int]) -> list[tuple]:
    """Each method's average episode length rising with density (Fig. 3d)."""
    rows = []
    for policy in args.methods:
        steps = [metric(summary, policy, "none", u, "steps")[0] for u in grid]
        rising = all(b > a for a, b in zip(steps, steps[1:]))
        rows.append((f"average steps grow nearly linearly with density ({policy})",
                     "rise with M (Fig. 3d)",
                     series(summary, policy, "none", "steps", grid),
                     unchecked("2 densities or more") if len(grid) < 2 else "yes" if rising
                     else "no: episodes are capped at 30 steps and end at the first collision"))
    return rows


def episode_length_rows(args, learners: list[str], first: int) -> list[tuple]:
    """Each learner's episodes lengthening from its first training window to its last."""
    rows = []
    w = args.check_every
    for learner in learners:
        early, late = [], []
        for _, r in curves(args, learner, first):
            early.append(statistics.fmean(float(x["steps"]) for x in r[:w]))
            late.append(statistics.fmean(float(x["steps"]) for x in r[-w:]))
        e, eh = mean_ci(early)
        l, lh = mean_ci(late)
        rows.append((f"episode length rises during training ({learner})", "rises (Fig. 2d)",
                     f"first {w} episodes {fmt(e, eh)}, last {w} {fmt(l, lh)} at {first} UAVs",
                     "yes" if l > e else "no"))
    return rows


def shield_table(args, summary) -> list[str]:
    """Per density: each learner's collision rate and total reward without the shield,
    with it at evaluation, and (for --train-shielded) trained and evaluated with it."""
    variants = [("no shield", "none", "none"), ("shield at eval", "none", "ttc")]
    lines = []
    for learner in trained_learners(args):
        runs = variants + ([("trained and evaluated with shield", "ttc", "ttc")]
                           if learner in args.train_shielded else [])
        lines += ["", f"**{learner}**", "",
                  "| UAVs | " + " | ".join(f"collision rate, {v[0]} | total reward, {v[0]}"
                                          for v in runs) + " | paper's line |",
                  "|" + "---|" * (2 + 2 * len(runs))]
        for u in sorted(args.uavs):
            cells = []
            for _, trained, shield in runs:
                cells.append(fmt(*metric(summary, learner, shield, u, "collision_rate", trained), digits=3))
                cells.append(fmt(*metric(summary, learner, shield, u, "total_reward", trained)))
            lines.append(f"| {u} | " + " | ".join(cells) + f" | {PAPER_COLLISION_LINE} |")
    return lines


def seed_table(args, rows: list[dict]) -> list[str]:
    """Each trained learner's greedy total reward per training seed, without the shield:
    one poor final checkpoint shows here, where the pooled mean hides it."""
    lines = ["| learner | UAVs | " + " | ".join(f"seed {k}" for k in range(args.seeds)) + " |",
             "|---|---|" + "---|" * args.seeds]
    for learner in trained_learners(args):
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
    for learner in trained_learners(args):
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
    for learner in trained_learners(args):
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
        "(`scripts/sb3_crosscheck.py` maps each one; SB3's DQN is not double). Figure: "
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


def layout_line(args) -> str:
    """How the stations were laid out, for the README's grid list."""
    if args.layout_seed == "run":
        return ("each run's `--seed` lays its own out (`--layout-seed run`), so every learner "
                "is evaluated over deployments it never trained on.")
    return (f"one deployment per station count, laid out from seed {args.layout_seed} "
            "(`--layout-seed`) for every training and evaluation run; the seeds vary the "
            "traffic, fading and exploration, not the stations.")


def render(args, summary: list[dict], rows: list[dict], llm: list[dict]) -> str:
    """OUT/README.md's text from summary.csv's, eval.csv's and llm/eval.csv's rows."""
    lines = [*header_lines(args), *notes_lines(args), *claims_section(args, summary),
             *training_section(args),
             *shield_section(args, summary), *seed_section(args, rows),
             *station_section(args, rows), *reward_scale_section(),
             *llm_section(args, llm), *sb3_section(args), *wall_time_section()]
    return "\n".join(lines) + "\n"


def notes_lines(args) -> list[str]:
    """OUT/NOTES.md verbatim, when there is one: what a reader must know before trusting
    the numbers below (the traffic they were made on, a machine's calibration, ...)."""
    path = args.out / "NOTES.md"
    if not path.is_file():
        return []
    return [*path.read_text().rstrip("\n").split("\n"), ""]


def header_lines(args) -> list[str]:
    """The README's title, the command that made it, and the grid and training it ran."""
    first = sorted(args.uavs)[0]
    return [
        "# Reproduction of the seed paper's Figs. 2-3 (issue 14)",
        "",
        "Made by `" + shlex.join(["scripts/reproduce-paper.sh", *args.argv]) + "`; every number below "
        "comes from the files beside this README. Fig. 2 is `curves/u%d/learning_*.png` "
        "(mean of %d seeds, 95%% CI over seeds); Fig. 3 is `fig3/uavs_*.png` and "
        "`fig3/stations_*.png` (mean, 95%% CI over episodes), with the shielded variants "
        "in `fig3-shield/`. `summary.csv` pools stations, seeds and episodes per method, "
        "shield and density." % (first, args.seeds),
        "",
        f"- **Grid:** UAVs {args.uavs}, stations {args.stations}, methods {args.methods}, "
        f"shields {args.shields}; {episodes_per_seed(args)} episodes per cell and seed, "
        f"{args.seeds} training seeds ({episodes_per_seed(args) * args.seeds} per method, density and station count).",
        f"- **Training:** each learner at each density on {args.train_stations} stations, up to "
        f"{args.max_episodes} episodes, stopped by the convergence test (`scripts/reproduce-paper.sh --help`: "
        f"window {args.check_every}, tolerance {args.tolerance}, at least {args.min_episodes} episodes).",
        "- **Stations:** " + layout_line(args),
        "",
    ]


def claims_section(args, summary: list[dict]) -> list[str]:
    """The table of the paper's claims."""
    return ["## The paper's claims", "", "| claim | paper | ours | holds |", "|---|---|---|---|",
            *(f"| {c} | {p} | {o} | {h} |" for c, p, o, h in claim_rows(args, summary))]


def training_section(args) -> list[str]:
    """Where each training run stopped."""
    return ["", "## The training runs", "",
            f"Where each run stopped, and its mean total reward and steps over its last "
            f"{args.check_every} training episodes (ε at its floor), from `curves/`.", "",
            *training_table(args)]


def shield_section(args, summary: list[dict]) -> list[str]:
    """The learners with and without the shield."""
    return ["", "## The trained learners with and without the shield", "",
            "Collision rate (collided UAVs / UAVs) and total reward, mean ± 95% CI, beside "
            "the paper's 0.08 line for its dual LLM agent.",
            *shield_table(args, summary)]


def seed_section(args, rows: list[dict]) -> list[str]:
    """The learners' greedy reward per training seed."""
    return ["", "## The trained learners per training seed", "",
            "Total reward without the shield, mean ± 95% CI over each seed's evaluation "
            "episodes (all station counts), from `eval.csv`.", "",
            *seed_table(args, rows)]


def station_section(args, rows: list[dict]) -> list[str]:
    """The learners per seed and station count, with the worst collision rates."""
    at_trained, elsewhere = worst_collision_rates(args, rows)
    return ["", "## The trained learners per seed and station count", "",
            "Total reward (collision rate), without the shield, mean over each seed's "
            f"evaluation episodes, from `eval.csv`. Every learner trained on "
            f"{args.train_stations} stations; the other counts are new to it. "
            + worst_rates_line(at_trained, elsewhere), "",
            *station_table(args, rows)]


def reward_scale_section() -> list[str]:
    """Why our reward's scale cannot be compared with the paper's."""
    return ["", "## Reward scale", "",
            "Our total reward sums, over an episode's steps, the mean reward over its UAVs "
            "(`src/sim/stats.rs`); `total_reward_per_uav_step` in `eval.csv` and `summary.csv` "
            "divides it by the episode's steps. The paper does not say how its totals (dual "
            "LLM about 30, DDQN about 23, Envelope under 20) are scaled, so their absolute "
            "values cannot be compared with ours; the fair comparisons are the rankings, "
            "ratios and trends, which the table above checks.", ""]


def llm_section(args, llm: list[dict]) -> list[str]:
    """The LLM methods' section."""
    return ["## LLM methods", "", *llm_lines(args, llm), ""]


def sb3_section(args) -> list[str]:
    """The SB3 cross-check's section."""
    return ["## Cross-check against Stable-Baselines3", "", *sb3_lines(args), ""]


def wall_time_section() -> list[str]:
    """What timings.json holds."""
    return ["## Wall time", "", "`timings.json`: seconds per stage on this machine, summed over "
            "every (resumed) invocation, and the training done before a kill up to its last "
            "finished chunk.", ""]
