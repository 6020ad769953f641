"""The claims table of the README, on a constructed OUT and summary: each verdict one of
the four kinds, decided by the CIs, with numbers worked by hand."""

import pytest

from constructed import publish, summary_row
from skylane_research.reproduce import claims

def test_a_verdict_is_one_of_four_kinds_then_its_reason():
    assert claims.verdict("holds", "why") == "holds: why"
    with pytest.raises(ValueError):
        claims.verdict("yes", "why")


def test_two_means_compare_only_where_their_cis_are_apart():
    assert claims.compare(10, 1, 7, 1) == "above"  # 9 > 8
    assert claims.compare(7, 1, 10, 1) == "below"
    assert claims.compare(9, 1, 7, 1) == "overlap"  # 8 is not above 8
    assert claims.compare(9, float("nan"), 1, 0) == "no interval"


def test_a_line_holds_below_every_ci_and_fails_at_a_ci_above_it():
    assert claims.against_line([(5, 0.05, 0.01), (20, 0.1, 0.01)], 0.12)[0] == "holds"
    assert claims.against_line([(5, 0.15, 0.01)], 0.12) == (
        "does not hold", "0.150 ± 0.010 at 5 UAVs is at or above 0.12")
    assert claims.against_line([(5, 0.115, 0.01)], 0.12) == ("ambiguous", "a CI reaches 0.12")


@pytest.fixture
def two_seeds(make_args):
    """A one-density, two-seed OUT of DDQN's and Envelope's runs."""
    args = make_args(methods=["rule", "ddqn", "envelope"], uavs=[5], seeds=2, check_every=2)
    publish(args.out, "ddqn", 0, {"episodes": 4, "converged": True}, [1, 2, 3, 5],
            [10, 12, 20, 30], greedy=[(2, 10), (4, 20), (4, 22)])
    publish(args.out, "ddqn", 1, {"episodes": 4, "converged": False}, [1, 1, 3, 3],
            [10, 10, 16, 22], greedy=[(2, 12), (4, 19)])
    for k, greedy in enumerate((5, 7)):
        publish(args.out, "envelope", k, {"episodes": 4, "converged": True}, [0, 0, 1, 1],
                [5, 5, 5, 5], greedy=[(4, greedy)])
    return args


def test_convergence_is_not_testable_but_shows_our_episodes(two_seeds):
    [row, _] = claims.convergence_rows(two_seeds, ["ddqn", "envelope"], 5)
    assert row[2] == "4, 4 (not converged) episodes at 5 UAVs (2 seeds)"
    assert row[3].startswith("not testable as stated: the episodes to converge depend on our "
                             "ε schedule and convergence test (greedy returns, window 2, ")


def test_plateaus_come_from_the_greedy_curve_with_the_training_window_beside(two_seeds):
    ddqn, envelope, relative = claims.plateau_rows(two_seeds, ["ddqn", "envelope"], 5)
    # Greedy, in the last 2 episodes: seed 0 (20 + 22) / 2 = 21, seed 1 19; mean 20, sd
    # sqrt(2), half t(1) 12.7062 * sqrt(2) / sqrt(2). Training: last windows 4 and 3, mean
    # 3.5, half 12.7062 * 0.7071 / sqrt(2) = 6.353.
    assert ddqn[2] == ("greedy 20.00 ± 12.71, ε-greedy training 3.50 ± 6.35 (last 2 episodes "
                       "at 5 UAVs, over 2 seeds)")
    assert ddqn[3].startswith("ambiguous: its absolute value depends on the reward scale")
    assert envelope[0] == "Envelope plateaus below 20" and envelope[3].startswith("ambiguous")
    # Envelope 6 ± 12.71 against DDQN's 20 ± 12.71: the CIs overlap.
    assert relative[3] == ("ambiguous: within the CIs (Envelope's 6.00 ± 12.71 against "
                           "DDQN's 20.00 ± 12.71)")
    assert claims.plateau_rows(two_seeds, ["ddqn"], 5)[1:] == []


def test_envelope_below_ddqn_holds_with_the_cis_apart(make_args):
    args = make_args(uavs=[5], seeds=2, check_every=2)
    for run, greedy in (("ddqn", (20, 20.2)), ("envelope", (5, 5.2))):
        for k, g in enumerate(greedy):
            publish(args.out, run, k, {"episodes": 2, "converged": True}, [1, 1], [5, 5],
                    greedy=[(2, g)])
    # Each pair: sd 0.1414, half 12.7062 * 0.1414 / sqrt(2) = 1.2706.
    assert claims.envelope_below_ddqn_row(args, 5)[3] == (
        "holds: Envelope's 5.10 ± 1.27 against DDQN's 20.10 ± 1.27, CIs apart")


def test_one_seed_gives_no_interval_to_decide_by(make_args):
    args = make_args(uavs=[5], seeds=1, check_every=2)
    publish(args.out, "ddqn", 0, {"episodes": 2, "converged": True}, [4, 4], [30, 30],
            greedy=[(2, 30)])
    publish(args.out, "envelope", 0, {"episodes": 2, "converged": True}, [1, 1], [30, 30],
            greedy=[(2, 10)])
    assert claims.envelope_below_ddqn_row(args, 5)[3] == (
        "ambiguous: one seed gives no CI (Envelope's 10.00 ± nan against DDQN's 30.00 ± nan)")


def test_episode_length_is_compared_from_the_first_window_to_the_last(two_seeds):
    [row] = claims.episode_length_rows(two_seeds, ["ddqn"], 5)
    # First windows 11 and 10, last 25 and 19: halves 12.7062 * 0.7071 and 12.7062 *
    # 4.2426, each over sqrt(2).
    assert row == ("episode length rises during training (ddqn)", "rises (Fig. 2d)",
                   "first 2 episodes 10.50 ± 6.35, last 2 22.00 ± 38.12 at 5 UAVs",
                   "ambiguous: within the CIs")


def rule_total(at40: float) -> list[dict]:
    """rule's total reward at 5, 20 and 40 UAVs, `at40` at the last."""
    return [summary_row("rule", u, total_reward=(m, 1)) for u, m in ((5, 10), (20, 5), (40, at40))]


def test_the_u_shape_needs_an_interior_minimum_clear_of_the_cis():
    assert claims.u_shaped(rule_total(9), "rule", "total_reward", [5, 20, 40])
    assert not claims.u_shaped(rule_total(6.5), "rule", "total_reward", [5, 20, 40])  # 5.5 < 6
    assert not claims.u_shaped(rule_total(4), "rule", "total_reward", [5, 20, 40])  # lowest at 40


def test_the_u_shape_is_ambiguous_as_the_figure_says_cost(make_args):
    args = make_args(methods=["rule"], uavs=[5, 20, 40])
    [row] = claims.u_shape_rows(args, rule_total(9), [5, 20, 40])
    assert row[2] == "5: 10.00 ± 1.00, 20: 5.00 ± 1.00, 40: 9.00 ± 1.00"
    assert row[3] == ("ambiguous: Fig. 3a is captioned 'Transportation Cost' while the text "
                      "says the reward falls and rises again; our total reward is U-shaped at "
                      "10 stations (U-shaped meaning lowest at an inner density, with both ends "
                      "above it, CIs apart)")
    [small] = claims.u_shape_rows(args, rule_total(9)[:1], [5])
    assert small[3] == ("not testable as stated: needs 3 densities or more, one above 20, "
                        "in --uavs")


def ddqn_collisions(at20: float, at40: float) -> list[dict]:
    """ddqn's episode-level collision rate at 5, 20 and 40 UAVs, each ± 0.01, and a
    per-UAV rate of a tenth of it."""
    return [summary_row("ddqn", u, collision_episode=(r, 0.01), collision_rate=(r / 10, 0.001))
            for u, r in ((5, 0.05), (20, at20), (40, at40))]


def test_the_low_density_collision_claim_reads_the_episode_level_rate():
    grid = [5, 20, 40]
    low, sharp = claims.collision_rows(ddqn_collisions(0.1, 0.3), ["ddqn"], grid)
    assert low[2] == ("episodes with a collision 5: 0.050 ± 0.010, 20: 0.100 ± 0.010, 40: "
                      "0.300 ± 0.010; per UAV 5: 0.005 ± 0.001, 20: 0.010 ± 0.001, 40: 0.030 "
                      "± 0.001")
    assert low[3] == "holds: every density's CI is below 0.12"
    assert claims.low_collision_verdict(ddqn_collisions(0.15, 0.3), "ddqn", grid) == (
        "does not hold: 0.150 ± 0.010 at 20 UAVs is at or above 0.12")
    assert claims.low_collision_verdict(ddqn_collisions(0.115, 0.3), "ddqn", grid) == (
        "ambiguous: a CI reaches 0.12")


def test_a_sharp_rise_is_every_density_above_30_over_twice_the_highest_low_one():
    grid = [5, 20, 40]
    # Highest low: 0.1 ± 0.01 at 20. 0.3 - 0.01 > 2 * 0.11; 0.15 + 0.01 <= 2 * 0.09;
    # 0.2 lies between.
    assert claims.sharp_rise_verdict(ddqn_collisions(0.1, 0.3), "ddqn", grid) == (
        "holds: every density above 30 is above twice 0.100 ± 0.010 at 20 UAVs, CIs apart")
    assert claims.sharp_rise_verdict(ddqn_collisions(0.1, 0.15), "ddqn", grid) == (
        "does not hold: 0.150 ± 0.010 at 40 UAVs is not above twice 0.100 ± 0.010 at 20 UAVs")
    assert claims.sharp_rise_verdict(ddqn_collisions(0.1, 0.2), "ddqn", grid) == (
        "ambiguous: within the CIs of twice 0.100 ± 0.010 at 20 UAVs")
    assert claims.sharp_rise_verdict(ddqn_collisions(0.1, 0.3), "ddqn", [5, 20]).startswith(
        "not testable as stated: needs densities both at most 20 and above 30")


def telecom(rule30: float, ddqn30: tuple[float, float] = (1, 0.1)) -> list[dict]:
    """Telecom reward at 20 and 30 UAVs: ddqn 2 ± 0.1 then `ddqn30`, rule 4 ± 0.2 then
    `rule30` ± 0.3."""
    return [summary_row("ddqn", 20, telecom_reward=(2, 0.1)),
            summary_row("ddqn", 30, telecom_reward=ddqn30),
            summary_row("rule", 20, telecom_reward=(4, 0.2)),
            summary_row("rule", 30, telecom_reward=(rule30, 0.3))]


def test_the_relative_drop_and_its_ci_by_the_delta_method():
    # 1 - 1/2 = 0.5; half 0.5 * sqrt((0.1/1)^2 + (0.1/2)^2) = 0.5 * 0.111803.
    drop, half = claims.relative_drop((2, 0.1), (1, 0.1))
    assert drop == 0.5 and half == pytest.approx(0.0559017, abs=1e-7)


def test_ddqns_telecom_drop_must_be_larger_than_every_other_methods(make_args):
    args = make_args(methods=["rule", "ddqn"], uavs=[20, 30])
    claim, paper, ours, holds = claims.telecom_row(args, telecom(3), [20, 30])
    # rule: 1 - 3/4 = 25%, half 0.75 * sqrt((0.3/3)^2 + (0.2/4)^2) = 8.4%.
    assert ours == "drop from 20 UAVs: rule 30: 25.0 ± 8.4%; ddqn 30: 50.0 ± 5.6%"
    assert holds == ("holds: DDQN's drop is larger than every other method's at every density "
                     "above 25, and its CI is clear of 0")
    assert claims.telecom_row(args, telecom(1.6), [20, 30])[3] == (
        "does not hold: rule's telecom reward drops as much or more (60.0% against DDQN's "
        "50.0% at 30 UAVs)")
    # Of two that drop more, the one that drops most is named: sumo 1 - 0.3/1 = 70%.
    three = make_args(methods=["sumo", "rule", "ddqn"], uavs=[20, 30])
    sumo = [summary_row("sumo", 20, telecom_reward=(1, 0.1)),
            summary_row("sumo", 30, telecom_reward=(0.3, 0.1))]
    assert claims.telecom_row(three, telecom(1.6) + sumo, [20, 30])[3].startswith(
        "does not hold: sumo's telecom reward drops as much or more (70.0% against DDQN's 50.0%")
    # ddqn 1 ± 1.5 at 30: half 0.5 * sqrt(1.5^2 + 0.05^2) = 0.75 > 0.5.
    assert claims.telecom_row(args, telecom(3, (1, 1.5)), [20, 30])[3] == (
        "ambiguous: DDQN's drop is the largest, but its CI reaches 0")
    assert claims.telecom_row(args, telecom(3), [5, 30])[3].startswith("not testable as stated")


def llm_rows(collided: list[bool], totals: list[float], stations: int = 10) -> list[dict]:
    """llm/eval.csv's llm-llm rows at 5 UAVs."""
    return [{"policy": "llm-llm", "uavs_grid": "5", "stations": str(stations), "shield": "none",
             "collision_episode": "true" if c else "false", "total_reward": str(t)}
            for c, t in zip(collided, totals)]


def test_the_dual_llm_claims_need_rows_from_a_server(make_args):
    rows = llm_rows([False] * 4, [10] * 4)
    bundled = make_args(methods=["rule"], uavs=[5])
    for row in (claims.dual_llm_collision_row(bundled, rows),
                claims.llm_best_row(bundled, [], rows)):
        assert row[2:] == ("-", f"not testable as stated: {claims.NO_LLM_ROWS}")
    served = make_args(methods=["rule"], uavs=[5], llm_base_url="http://gpu:8000/v1")
    other_count = llm_rows([False] * 4, [10] * 4, stations=5)
    assert claims.dual_llm_collision_row(served, other_count)[3].startswith("not testable")


def test_the_dual_llm_collision_line_on_the_episode_level_rate(make_args):
    args = make_args(methods=["rule"], uavs=[5], llm_base_url="http://gpu:8000/v1")
    row = claims.dual_llm_collision_row(args, llm_rows([False] * 4, [10] * 4))
    assert row[2:] == ("episodes with a collision 5: 0.000 ± 0.000",
                       "holds: every density's CI is below 0.08")
    # 1 of 4: mean 0.25, sd 0.5, half t(3) 3.1824 * 0.5 / 2 = 0.796.
    row = claims.dual_llm_collision_row(args, llm_rows([False, False, True, False], [10] * 4))
    assert row[2:] == ("episodes with a collision 5: 0.250 ± 0.796",
                       "ambiguous: a CI reaches 0.08")
    assert claims.dual_llm_collision_row(args, llm_rows([True] * 4, [10] * 4))[3] == (
        "does not hold: 1.000 ± 0.000 at 5 UAVs is at or above 0.08")


def test_the_dual_llm_agent_must_lead_every_method_at_every_density(make_args):
    args = make_args(methods=["rule"], uavs=[5], llm_base_url="http://gpu:8000/v1")
    summary = [summary_row("rule", 5, total_reward=(8, 0.5))]
    # 11 and 11.4: mean 11.2, half 12.7062 * 0.2828 / sqrt(2) = 2.54; 11.2 / 8 - 1 = 40%.
    row = claims.llm_best_row(args, summary, llm_rows([False] * 2, [11, 11.4]))
    assert row[2] == "5: 11.20 ± 2.54 against rule's 8.00 ± 0.50"
    assert row[3] == ("holds: highest at every density, CIs apart; +40.0% on average over "
                      "the strongest, a ratio the reward scale moves too")
    # 5.9 and 6.1: 6 ± 1.27, below 8 ± 0.5; 6 / 8 - 1 = -25%.
    row = claims.llm_best_row(args, summary, llm_rows([False] * 2, [5.9, 6.1]))
    assert row[3].startswith("does not hold: rule is above it at 5 UAVs; -25.0% on average")


def test_steps_cannot_grow_with_density_under_the_30_step_cap(make_args):
    args = make_args(methods=["rule"], uavs=[5])
    summary = [summary_row("rule", 5, steps=(30, 0), uav_steps=(150, 0))]
    [row] = claims.steps_rows(args, summary, [5])
    assert row[2] == "steps 5: 30.0 ± 0.0; UAV-steps 5: 150.0 ± 0.0"
    assert row[3].startswith("not testable as stated: episodes are capped at 30 steps")


def test_a_grid_without_the_trained_station_count_leaves_fig3_untested(two_seeds):
    two_seeds.stations = [5]
    rows = claims.claim_rows(two_seeds, None, [])
    assert rows[-1] == ("Fig. 3's claims (the density sweep)", "Fig. 3a-d", "-",
                        "not testable as stated: --stations [5] lacks the trained count 10, "
                        "where Fig. 3 is judged")
    assert all(row[3].split(":")[0] in claims.VERDICTS for row in rows)
