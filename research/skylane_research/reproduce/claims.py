"""The claims table of OUT/README.md: one row per claim of the seed paper, each with the
paper's number, ours with its 95% CI, and a verdict (one of VERDICTS, then its reason).

Fig. 2's claims read the published training runs (curves/); Fig. 3's read
summary-stations.csv at the trained station count (`--train-stations`), where the
learners were trained, and llm/eval.csv for the LLM agents.
"""

from __future__ import annotations

import math
import statistics

from ..ci import mean_ci
from .layout import learners
from .results import (PAPER_COLLISION_LINE, curves, fmt, greedy_plateau,
                      plateau, series, unshielded)

VERDICTS = ("holds", "does not hold", "not testable as stated", "ambiguous")
PAPER_DDQN_PLATEAU = 23.0
PAPER_ENVELOPE_PLATEAU = 20.0
PAPER_LOW_DENSITY_LINE = 0.12
# The densities Fig. 3's text names: low up to 20 UAVs, the telecom drop beyond 25, the
# collision rise beyond 30.
LOW_DENSITY, TELECOM_DENSITY, HIGH_DENSITY = 20, 25, 30
# Why the LLM claims need a server: the bundled CPU model only shows the path runs.
NO_LLM_ROWS = ("no llm-llm rows at the paper's setting here (the llm stage on a GPU server, "
               "--llm-base-url, at the trained station count)")
SCALE = ("its absolute value depends on the reward scale, our reading of the paper's "
         "normalisation (see *Reward scale*)")


def verdict(kind: str, reason: str) -> str:
    """A verdict cell: one of VERDICTS, then why."""
    if kind not in VERDICTS:
        raise ValueError(f"not a verdict: {kind}")
    return f"{kind}: {reason}"


def compare(a: float, ah: float, b: float, bh: float) -> str:
    """'above' or 'below' when a's 95% CI clears b's, 'overlap' when they overlap, and
    'no interval' when either has none (NaN: one seed)."""
    if math.isnan(ah) or math.isnan(bh):
        return "no interval"
    if a - ah > b + bh:
        return "above"
    if a + ah < b - bh:
        return "below"
    return "overlap"


def against_line(values: list[tuple[int, float, float]], line: float) -> tuple[str, str]:
    """Whether every (density, mean, CI) lies below `line`: (verdict kind, reason)."""
    above = [(u, m, h) for u, m, h in values if m - h >= line]
    if above:
        u, m, h = above[0]
        return "does not hold", f"{fmt(m, h, 3)} at {u} UAVs is at or above {line}"
    if all(m + h < line for _, m, h in values):
        return "holds", f"every density's CI is below {line}"
    return "ambiguous", f"a CI reaches {line}"


def claim_rows(args, at_trained: list[dict] | None, llm: list[dict]) -> list[tuple]:
    """(claim, paper, ours, verdict) for every claim of the paper, in its order; the Fig. 3
    rows at the trained station count (`at_trained`: None when the grid lacks it)."""
    grid, trained = sorted(args.uavs), learners(args)
    fig2 = [*convergence_rows(args, trained, grid[0]), *plateau_rows(args, trained, grid[0]),
            llm_training_row(), *episode_length_rows(args, trained, grid[0])]
    if at_trained is None:
        return [*fig2, ("Fig. 3's claims (the density sweep)", "Fig. 3a-d", "-", verdict(
            "not testable as stated", f"--stations {args.stations} lacks the trained count "
            f"{args.train_stations}, where Fig. 3 is judged"))]
    return [*fig2, *u_shape_rows(args, at_trained, grid), llm_best_row(args, at_trained, llm),
            telecom_row(args, at_trained, grid),
            *collision_rows(at_trained, trained, grid),
            dual_llm_collision_row(args, llm), *steps_rows(args, at_trained, grid)]


def convergence_rows(args, learners: list[str], first: int) -> list[tuple]:
    """Each learner converging near 10⁴ episodes, an order of magnitude after the dual LLM."""
    rows = []
    for learner in learners:
        eps = ", ".join(f"{s['episodes']}{'' if s['converged'] else ' (not converged)'}"
                        for s, _ in curves(args, learner, first))
        rows.append((
            f"{learner} converges about an order of magnitude later than the dual LLM "
            "(1.5×10³ episodes), i.e. near 10⁴", "≈10⁴ episodes (Fig. 2a)",
            f"{eps} episodes at {first} UAVs ({args.seeds} seeds)",
            verdict("not testable as stated", "the episodes to converge depend on our ε "
                    "schedule and convergence test (greedy returns, window "
                    f"{args.check_every}, tolerance {args.tolerance}), which the paper does "
                    "not give"),
        ))
    return rows


def plateau_text(args, run: str, first: int) -> str:
    """A learner's greedy plateau with its ε-greedy training window beside."""
    return (f"greedy {fmt(*greedy_plateau(args, run, first))}, ε-greedy training "
            f"{fmt(*plateau(args, run, first))} (last {args.check_every} episodes at {first} "
            f"UAVs, over {args.seeds} seeds)")


def plateau_rows(args, learners: list[str], first: int) -> list[tuple]:
    """DDQN near 23 and Envelope below 20 (scale-bound), and Envelope below DDQN."""
    rows = []
    if "ddqn" in learners:
        rows.append(("DDQN saturates near 23", f"{PAPER_DDQN_PLATEAU:.0f} (Fig. 2a)",
                     plateau_text(args, "ddqn", first), verdict("ambiguous", SCALE)))
    if "envelope" in learners:
        rows.append(("Envelope plateaus below 20", f"< {PAPER_ENVELOPE_PLATEAU:.0f} (Fig. 2a)",
                     plateau_text(args, "envelope", first), verdict("ambiguous", SCALE)))
    if {"ddqn", "envelope"} <= set(learners):
        rows.append(envelope_below_ddqn_row(args, first))
    return rows


def envelope_below_ddqn_row(args, first: int) -> tuple:
    """Envelope's greedy plateau below DDQN's, by non-overlapping CIs over seeds."""
    (e, eh), (d, dh) = greedy_plateau(args, "envelope", first), greedy_plateau(args, "ddqn", first)
    both = f"Envelope's {fmt(e, eh)} against DDQN's {fmt(d, dh)}"
    kind, reason = {"below": ("holds", f"{both}, CIs apart"),
                    "above": ("does not hold", f"{both}: above it, CIs apart"),
                    "overlap": ("ambiguous", f"within the CIs ({both})"),
                    "no interval": ("ambiguous", f"one seed gives no CI ({both})")}[
        compare(e, eh, d, dh)]
    return ("Envelope plateaus below DDQN", "below DDQN's 23 (Fig. 2a)",
            f"greedy {fmt(e, eh)} against {fmt(d, dh)} (last {args.check_every} episodes at "
            f"{first} UAVs)", verdict(kind, reason))


def llm_training_row() -> tuple:
    """The dual LLM agent's Fig. 2 lead, which no run of the driver can show."""
    return ("the dual LLM agent converges fastest and leads DDQN in transport and telecom",
            "within 1.5×10³ episodes, peak 30; ~25% more transport, 2-3 more telecom "
            "(Fig. 2a-c)", "-", verdict(
                "not testable as stated", "the driver trains no LLM agent (they are prompted; "
                "their experience memory is not grown here), so they have no learning curve"))


def episode_length_rows(args, learners: list[str], first: int) -> list[tuple]:
    """Each learner's episodes lengthening from its first training window to its last."""
    rows, w = [], args.check_every
    for learner in learners:
        runs = [r for _, r in curves(args, learner, first)]
        e, eh = mean_ci([statistics.fmean(float(x["steps"]) for x in r[:w]) for r in runs])
        l, lh = mean_ci([statistics.fmean(float(x["steps"]) for x in r[-w:]) for r in runs])
        kind, reason = {"above": ("holds", "the last window's CI is above the first's"),
                        "below": ("does not hold", "the last window's CI is below the first's"),
                        "overlap": ("ambiguous", "within the CIs"),
                        "no interval": ("ambiguous", "one seed gives no CI")}[
            compare(l, lh, e, eh)]
        rows.append((f"episode length rises during training ({learner})", "rises (Fig. 2d)",
                     f"first {w} episodes {fmt(e, eh)}, last {w} {fmt(l, lh)} at {first} UAVs",
                     verdict(kind, reason)))
    return rows


def u_shaped(summary, policy: str, name: str, grid: list[int]) -> bool:
    """Lowest at an interior density, with both ends above it by more than the CIs."""
    values = [unshielded(summary, policy, u, name) for u in grid]
    low = min(range(len(values)), key=lambda i: values[i][0])
    if low in (0, len(values) - 1):
        return False
    return all(compare(*values[i], *values[low]) == "above" for i in (0, len(values) - 1))


def u_shape_rows(args, summary: list[dict], grid: list[int]) -> list[tuple]:
    """Each method's total reward falling to 20 UAVs and rising after (Fig. 3a)."""
    rows = []
    for policy in args.methods:
        if len(grid) < 3 or grid[-1] <= LOW_DENSITY:
            kind = "not testable as stated"
            reason = "needs 3 densities or more, one above 20, in --uavs"
        else:
            shaped = "is" if u_shaped(summary, policy, "total_reward", grid) else "is not"
            kind, reason = "ambiguous", (
                "Fig. 3a is captioned 'Transportation Cost' while the text says the reward "
                f"falls and rises again; our total reward {shaped} U-shaped at "
                f"{args.train_stations} stations (U-shaped meaning lowest at an inner "
                "density, with both ends above it, CIs apart)")
        rows.append((f"U-shape of total reward against density ({policy})",
                     "falls from 5 to 20 UAVs, rises after (Fig. 3a)",
                     series(summary, policy, "total_reward", grid), verdict(kind, reason)))
    return rows


def paper_llm_rows(args, llm: list[dict], policy: str) -> dict[int, list[dict]]:
    """llm/eval.csv's rows of `policy` per density at the trained station count, when they
    ran on a server (--llm-base-url), not the bundled CPU model's smoke cell."""
    by: dict[int, list[dict]] = {}
    if not args.llm_base_url:
        return by
    for r in llm:
        if (r["policy"] == policy and int(r["stations"]) == args.train_stations
                and r.get("shield", "none") == "none"):
            by.setdefault(int(r["uavs_grid"]), []).append(r)
    return dict(sorted(by.items()))


def llm_best_row(args, summary: list[dict], llm: list[dict]) -> tuple:
    """The dual LLM agent's total reward above every other method's at each density."""
    claim = ("the dual LLM agent yields the highest total reward at every density, about "
             "16.3% above the strongest baseline")
    ours = paper_llm_rows(args, llm, "llm-llm")
    if not ours:
        return claim, "+16.3% (Fig. 3a)", "-", verdict("not testable as stated", NO_LLM_ROWS)
    others = {u: rivals(args, summary, llm, u) for u in ours}
    return claim, "+16.3% (Fig. 3a)", *llm_best_verdict(ours, others)


def rivals(args, summary: list[dict], llm: list[dict], uavs: int) -> list[tuple]:
    """(method, mean, CI) of the total reward of every other method evaluated at `uavs`:
    the grid's, and the other LLM methods' where they ran on the server."""
    out = [(p, *unshielded(summary, p, uavs, "total_reward")) for p in args.methods]
    for policy in ("llm-ddqn", "llm-rulemeta", "rule-llmmeta"):
        rows = paper_llm_rows(args, llm, policy).get(uavs, [])
        if rows:
            out.append((policy, *mean_ci([float(r["total_reward"]) for r in rows])))
    return [r for r in out if not math.isnan(r[1])]


def llm_best_verdict(ours: dict[int, list[dict]], others: dict[int, list[tuple]]) -> tuple:
    """(ours, verdict) of `llm_best_row`: the strongest other method per density."""
    cells, gains, kinds = [], [], []
    for u, rows in ours.items():
        m, h = mean_ci([float(r["total_reward"]) for r in rows])
        best, bm, bh = max(others[u], key=lambda o: o[1])
        gains.append(m / bm - 1)
        cells.append(f"{u}: {fmt(m, h)} against {best}'s {fmt(bm, bh)}")
        kinds.append((compare(m, h, bm, bh), u, best))
    gain = (f"{100 * statistics.fmean(gains):+.1f}% on average over the strongest, a ratio "
            "the reward scale moves too")
    below = [(u, b) for k, u, b in kinds if k == "below"]
    if below:
        kind, reason = "does not hold", f"{below[0][1]} is above it at {below[0][0]} UAVs"
    elif all(k == "above" for k, _, _ in kinds):
        kind, reason = "holds", "highest at every density, CIs apart"
    else:
        kind, reason = "ambiguous", "within the CIs of the strongest other method"
    return "; ".join(cells), verdict(kind, f"{reason}; {gain}")


def relative_drop(base: tuple[float, float], at: tuple[float, float]) -> tuple[float, float]:
    """1 - at/base and its 95% half-width (delta method, the two samples independent)."""
    (b, bh), (a, ah) = base, at
    if not b:
        return math.nan, math.nan
    ratio = a / b
    half = abs(ratio) * math.hypot(ah / a if a else 0.0, bh / b)
    return 1 - ratio, half


def telecom_drops(args, summary, grid) -> dict[str, dict[int, tuple[float, float]]]:
    """Each method's relative drop of telecom reward from 20 UAVs to each density above 25."""
    return {p: {u: relative_drop(unshielded(summary, p, LOW_DENSITY, "telecom_reward"),
                                 unshielded(summary, p, u, "telecom_reward"))
                for u in grid if u > TELECOM_DENSITY}
            for p in args.methods}


def telecom_row(args, summary: list[dict], grid: list[int]) -> tuple:
    """DDQN's telecom reward dropping beyond 25 UAVs more than every other method's."""
    claim = "DDQN suffers significantly when the UAVs exceed 25 (telecom reward)"
    paper = "drops beyond 25 UAVs (Fig. 3b)"
    if not ("ddqn" in args.methods and len(args.methods) > 1 and LOW_DENSITY in grid
            and any(u > TELECOM_DENSITY for u in grid)):
        return claim, paper, "-", verdict("not testable as stated", "needs ddqn and another "
                                          "method, and 20 UAVs and a density above 25 in --uavs")
    drops = telecom_drops(args, summary, grid)
    ours = "drop from 20 UAVs: " + "; ".join(
        f"{p} " + ", ".join(f"{u}: {fmt(100 * d, 100 * h, 1)}%" for u, (d, h) in by.items())
        for p, by in drops.items())
    return claim, paper, ours, telecom_verdict(drops)


def telecom_verdict(drops: dict[str, dict[int, tuple[float, float]]]) -> str:
    """`telecom_row`'s verdict: DDQN's drop the largest at every density above 25, and
    clear of zero by its CI."""
    ddqn = drops["ddqn"]
    for u, (d, _) in ddqn.items():
        # The other method that drops most at u: the one to name where DDQN's is not larger.
        p, (o, _) = max(((p, by[u]) for p, by in drops.items() if p != "ddqn"),
                        key=lambda pd: pd[1][0])
        if o >= d:
            return verdict("does not hold", f"{p}'s telecom reward drops as much or more "
                           f"({100 * o:.1f}% against DDQN's {100 * d:.1f}% at {u} UAVs)")
    if all(d - h > 0 for d, h in ddqn.values()):
        return verdict("holds", "DDQN's drop is larger than every other method's at every "
                       "density above 25, and its CI is clear of 0")
    return verdict("ambiguous", "DDQN's drop is the largest, but its CI reaches 0")


def collision_text(summary, policy: str, grid: list[int]) -> str:
    """A learner's episode-level collision rate per density, the per-UAV rate beside."""
    return (f"episodes with a collision {series(summary, policy, 'collision_episode', grid)}; "
            f"per UAV {series(summary, policy, 'collision_rate', grid)}")


def collision_rows(summary: list[dict], learners: list[str], grid: list[int]) -> list[tuple]:
    """Each learner's episode-level collision rate below 0.12 up to 20 UAVs, and rising
    sharply above 30 (Fig. 3c). Episode-level, as an episode ends at its first collision:
    the per-UAV rate cannot pass about 2/M."""
    rows = []
    for policy in learners:
        ours = collision_text(summary, policy, grid)
        rows += [(f"collision rate below 0.12 at low density, M ≤ 20 ({policy})",
                  "< 0.12 (Fig. 3c)", ours, low_collision_verdict(summary, policy, grid)),
                 (f"collision rate rises sharply at M > 30, i.e. every density above 30 at "
                  f"more than twice the highest rate at M ≤ 20 ({policy})",
                  "sharp rise (Fig. 3c)", ours, sharp_rise_verdict(summary, policy, grid))]
    return rows


def episode_rates(summary, policy: str, densities: list[int]) -> list[tuple[int, float, float]]:
    """(density, mean, CI) of a method's episode-level collision rate."""
    return [(u, *unshielded(summary, policy, u, "collision_episode")) for u in densities]


def low_collision_verdict(summary, policy: str, grid: list[int]) -> str:
    """Every density up to 20 UAVs below 0.12 by its CI."""
    low = [u for u in grid if u <= LOW_DENSITY]
    if not low:
        return verdict("not testable as stated", "needs a density of at most 20 in --uavs")
    return verdict(*against_line(episode_rates(summary, policy, low), PAPER_LOW_DENSITY_LINE))


def sharp_rise_verdict(summary, policy: str, grid: list[int]) -> str:
    """Every density above 30 more than twice the highest rate up to 20, CIs apart."""
    low = episode_rates(summary, policy, [u for u in grid if u <= LOW_DENSITY])
    high = episode_rates(summary, policy, [u for u in grid if u > HIGH_DENSITY])
    if not (low and high):
        return verdict("not testable as stated",
                       "needs densities both at most 20 and above 30 in --uavs")
    lu, lm, lh = max(low, key=lambda v: v[1])
    twice = f"twice {fmt(lm, lh, 3)} at {lu} UAVs"
    for u, m, h in high:
        if m + h <= 2 * (lm - lh):
            return verdict("does not hold", f"{fmt(m, h, 3)} at {u} UAVs is not above {twice}")
    if all(m - h > 2 * (lm + lh) for _, m, h in high):
        return verdict("holds", f"every density above 30 is above {twice}, CIs apart")
    return verdict("ambiguous", f"within the CIs of {twice}")


def dual_llm_collision_row(args, llm: list[dict]) -> tuple:
    """The dual LLM agent's episode-level collision rate below 0.08 at every density."""
    claim, paper = "the dual LLM agent keeps the collision rate below 0.08", "< 0.08 (Fig. 3c)"
    ours = paper_llm_rows(args, llm, "llm-llm")
    if not ours:
        return claim, paper, "-", verdict("not testable as stated", NO_LLM_ROWS)
    rates = [(u, *mean_ci([1.0 if r["collision_episode"] == "true" else 0.0 for r in rows]))
             for u, rows in ours.items()]
    text = "episodes with a collision " + ", ".join(f"{u}: {fmt(m, h, 3)}" for u, m, h in rates)
    return claim, paper, text, verdict(*against_line(rates, PAPER_COLLISION_LINE))


def steps_rows(args, summary: list[dict], grid: list[int]) -> list[tuple]:
    """Each method's steps and UAV-steps per episode against density (Fig. 3d)."""
    return [(f"average steps grow nearly linearly with density ({policy})",
             "rise with M (Fig. 3d)",
             f"steps {series(summary, policy, 'steps', grid)}; UAV-steps "
             f"{series(summary, policy, 'uav_steps', grid)}",
             verdict("not testable as stated", "episodes are capped at 30 steps and end at "
                     "the first collision, so their steps cannot grow with M"))
            for policy in args.methods]

