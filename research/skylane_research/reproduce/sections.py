"""OUT/README.md's text, section by section, from OUT's files alone (read by readme.py)."""

from __future__ import annotations

import shlex

from .claims import VERDICTS, claim_rows
from .layout import episodes_per_seed
from .results import FINAL_EPISODES, at_stations
from .tables import (llm_lines, sb3_lines, seed_table, shield_table, station_table,
                     training_table, transfer_table, worst_collision_rates, worst_rates_line)

TITLE = "# Reproduction of the seed paper's Figs. 2-3 (training curves and the density sweep)"


def render(args, by_stations: list[dict], rows: list[dict], llm: list[dict]) -> str:
    """OUT/README.md's text from summary-stations.csv's, eval.csv's and llm/eval.csv's rows."""
    at_trained = (at_stations(by_stations, args.train_stations)
                  if args.train_stations in args.stations else None)
    lines = [*header_lines(args), *notes_lines(args), *claims_section(args, at_trained, llm),
             *training_section(args), *shield_section(args, at_trained),
             *transfer_section(args, by_stations), *seed_section(args, rows),
             *station_section(args, rows), *reward_scale_section(),
             *llm_section(args, llm), *sb3_section(args), *wall_time_section()]
    return "\n".join(lines) + "\n"


def layout_line(args) -> str:
    """How the stations were laid out, for the README's grid list."""
    if args.layout_seed == "run":
        return ("each run's `--seed` lays its own out (`--layout-seed run`), so every learner "
                "is evaluated over deployments it never trained on.")
    return (f"one deployment per station count, laid out from seed {args.layout_seed} "
            "(`--layout-seed`) for every training and evaluation run; the seeds vary the "
            "traffic, fading and exploration, not the stations.")


def notes_lines(args) -> list[str]:
    """OUT/NOTES.md verbatim, when there is one: what a reader must know before trusting
    the numbers below (the traffic they were made on, a machine's calibration, ...)."""
    path = args.out / "NOTES.md"
    if not path.is_file():
        return []
    return [*path.read_text().rstrip("\n").split("\n"), ""]


def fig3_training_note() -> str:
    """What fig3-training/ draws."""
    return (f"each learner's last {FINAL_EPISODES} training episodes per density, the "
            "paper's \"averaged over the final 200 episodes\" read literally (the methods "
            "that do not learn have no training: theirs are their evaluation episodes)")


def figures_line(args) -> str:
    """Where the README's figures are, and what each draws."""
    first, n = sorted(args.uavs)[0], args.train_stations
    fig2 = (f"Fig. 2 is `curves/u{first}/learning_*.png` (mean of {args.seeds} seeds, 95% CI "
            "over seeds), each run's greedy evaluations in its `greedy.csv`.")
    if n not in args.stations:
        fig3 = (f"Fig. 3 is not drawn: --stations lacks the trained count {n}; "
                "`fig3-stations/` draws every count.")
    else:
        fig3 = (f"Fig. 3, at the trained count of {n} stations, is `fig3/uavs_*.png` from the "
                "greedy evaluation (mean, 95% CI over episodes) and `fig3-training/uavs_*.png` "
                f"from {fig3_training_note()}, with the shielded variants in `fig3-shield/`; "
                "`fig3-stations/` draws every station count without the shield (its "
                "`stations_*.png` are the transfer to counts the learners never trained on).")
    return (f"{fig2} {fig3} `summary.csv` pools stations, seeds and episodes per method, "
            "shield and density; `summary-stations.csv` keeps the station counts apart.")


def header_lines(args) -> list[str]:
    """The README's title, the command that made it, and the grid and training it ran."""
    made_by = shlex.join(["scripts/reproduce-paper.sh", *args.argv])
    return [
        TITLE, "",
        f"Made by `{made_by}`; every number below comes from the files beside this README. "
        + figures_line(args), "",
        f"- **Grid:** UAVs {args.uavs}, stations {args.stations}, methods {args.methods}, "
        f"shields {args.shields}; {episodes_per_seed(args)} episodes per cell and seed, "
        f"{args.seeds} training seeds ({episodes_per_seed(args) * args.seeds} per method, density and station count).",
        f"- **Training:** each learner at each density on {args.train_stations} stations, up to "
        f"{args.max_episodes} episodes, stopped by the convergence test (`scripts/reproduce-paper.sh --help`: "
        f"window {args.check_every}, tolerance {args.tolerance}, at least {args.min_episodes} episodes).",
        "- **Stations:** " + layout_line(args),
        "",
    ]


def claims_section(args, at_trained: list[dict] | None, llm: list[dict]) -> list[str]:
    """The table of the paper's claims, with what its verdicts mean."""
    kinds = ", ".join(f"*{k}*" for k in VERDICTS)
    return ["## The paper's claims", "",
            f"Each verdict is one of {kinds}, then its reason. Fig. 3's claims are judged at "
            f"the trained count of {args.train_stations} stations (`summary-stations.csv`), "
            "mean ± 95% CI over seeds and episodes; a comparison holds or fails only where "
            "the CIs are apart.", "",
            "| claim | paper | ours (95% CI) | verdict |", "|---|---|---|---|",
            *(f"| {c} | {p} | {o} | {v} |" for c, p, o, v in claim_rows(args, at_trained, llm))]


def training_section(args) -> list[str]:
    """Where each training run stopped."""
    return ["", "## The training runs", "",
            f"Where each run stopped; its mean greedy return over the evaluations of its last "
            f"{args.check_every} episodes (`greedy.csv`, what the convergence test reads), and "
            "its mean total reward and steps over those training episodes (ε at its floor, "
            "`train.csv`), from `curves/`.", "",
            *training_table(args)]


def shield_section(args, at_trained: list[dict] | None) -> list[str]:
    """The learners with and without the shield, at the trained station count."""
    head = ["", "## The trained learners with and without the shield", ""]
    if at_trained is None:
        return [*head, f"Not shown: --stations lacks the trained count {args.train_stations}."]
    return [*head, f"At the trained count of {args.train_stations} stations, mean ± 95% CI: "
            "the fraction of episodes with a collision against the paper's 0.08 line for its "
            "dual LLM agent (holds where the CI is below it), the per-UAV collision rate "
            "(collided UAVs / UAVs) and the total reward.", "",
            *shield_table(args, at_trained)]


def transfer_section(args, by_stations: list[dict]) -> list[str]:
    """The learners' greedy scores at each station count."""
    return ["", "## The trained learners at each station count", "",
            "Total reward (fraction of episodes with a collision) without the shield, mean ± "
            f"95% CI over seeds and episodes, from `summary-stations.csv`. Every learner "
            f"trained on {args.train_stations} stations; the other counts are new to it, and "
            "the claims above are judged at the trained count only.", "",
            *transfer_table(args, by_stations)]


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
    """Why our reward's absolute scale cannot be compared with the paper's."""
    return ["", "## Reward scale", "",
            "Our total reward sums, over an episode's steps, the mean reward over its UAVs "
            "(`src/sim/stats.rs`). The transport reward of eq. 14 is mapped onto [0, 1] per "
            "step (`[channel.rewards] transport_map = \"unit_interval\"`, our reading of the "
            "paper's \"negative returns are avoided\"), so an episode of 30 steps totals up to "
            "30 in transport plus its telecom reward; `total_reward_per_uav_step` in "
            "`eval.csv` and the summaries divides the total by the episode's steps. The paper "
            "does not say how its totals (dual LLM about 30, DDQN about 23, Envelope under "
            "20) are scaled, so the table calls its absolute numbers *ambiguous*; the "
            "rankings and trends are what it judges.", ""]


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
