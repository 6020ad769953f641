"""The claims table of the README, on a constructed OUT and summary."""

import json

from skylane_research.reproduce import claims

COLUMNS = ("epsilon", "total_reward", "steps")


def publish(out, run, seed, status, totals, steps) -> None:
    """A published training run, OUT/curves/u5/<run>-seed<k>/: its status and curve."""
    d = out / "curves" / "u5" / f"{run}-seed{seed}"
    d.mkdir(parents=True)
    (d / "status.json").write_text(json.dumps(status))
    lines = [",".join(COLUMNS)] + [f"0.05,{t},{s}" for t, s in zip(totals, steps)]
    (d / "train.csv").write_text("\n".join(lines) + "\n")


def summary_row(policy, uavs, **values) -> dict:
    """summary.csv's row of `policy` at `uavs`, each value given as (mean, CI half-width)."""
    row = {"policy": policy, "shield": "none", "trained_shield": "none", "uavs": str(uavs)}
    for name, (mean, half) in values.items():
        row[name], row[f"{name}_ci95"] = str(mean), str(half)
    return row


def test_the_claims_of_a_one_density_two_seed_run(make_args):
    args = make_args(methods=["rule", "ddqn"], uavs=[5], seeds=2, check_every=2)
    publish(args.out, "ddqn", 0, {"episodes": 4, "converged": True}, [1, 2, 3, 5], [10, 12, 20, 30])
    publish(args.out, "ddqn", 1, {"episodes": 4, "converged": False}, [1, 1, 3, 3], [10, 10, 16, 22])
    summary = [summary_row(p, 5, total_reward=(2.5, 0.5), collision_rate=(0.1, 0.02),
                           steps=(25, 1)) for p in ("rule", "ddqn")]
    rows = claims.claim_rows(args, summary)
    assert rows[0] == (
        "ddqn converges about an order of magnitude later than the dual LLM "
        "(1.5×10³ episodes), i.e. near 10⁴", "≈10⁴ episodes (Fig. 2a)",
        "4, 4 (not converged) episodes at 5 UAVs (convergence test, 2 seeds)",
        "no: ours converge (or stop) sooner")
    # Last windows 4 and 3: mean 3.5, half 12.706 * sd 0.7071 / sqrt(2) = 6.353.
    assert rows[1] == ("DDQN saturates near 23", "23",
                       "3.50 ± 6.35 (last 2 training episodes, 5 UAVs)",
                       "scale differs (see *Reward scale*)")
    u_shape = "not checked: needs 3 densities or more, one above 20 in --uavs"
    assert rows[2] == ("U-shape of total reward against density (rule)",
                       "falls from 5 to 20 UAVs, rises after (Fig. 3a)", "5: 2.50 ± 0.50", u_shape)
    assert rows[3][2:] == ("5: 2.50 ± 0.50", u_shape)
    assert rows[4][2:] == ("5: 0.100 ± 0.020",
                           "not checked: needs densities both at most 20 and above 30 in --uavs")
    assert rows[5][2:] == ("5: 25.00 ± 1.00", "not checked: needs 2 densities or more in --uavs")
    # First windows 11 and 10, last 25 and 19: halves 12.706 * 0.7071 and 12.706 * 4.2426,
    # each over sqrt(2).
    assert rows[7] == ("episode length rises during training (ddqn)", "rises (Fig. 2d)",
                       "first 2 episodes 10.50 ± 6.35, last 2 22.00 ± 38.12 at 5 UAVs", "yes")
    assert len(rows) == 8


def test_the_u_shape_holds_only_with_an_interior_minimum_clear_of_the_cis():
    def rule(at40):
        """rule's total reward at 5, 20 and 40 UAVs, `at40` at the last."""
        return [summary_row("rule", 5, total_reward=(10, 1)),
                summary_row("rule", 20, total_reward=(5, 1)),
                summary_row("rule", 40, total_reward=(at40, 1))]
    assert claims.u_shaped(rule(9), "rule", "total_reward", [5, 20, 40])
    assert not claims.u_shaped(rule(6.5), "rule", "total_reward", [5, 20, 40])  # 5.5 < 6
    assert not claims.u_shaped(rule(4), "rule", "total_reward", [5, 20, 40])  # lowest at 40


def test_collision_rates_rise_sharply_only_past_twice_the_worst_low_density_rate(make_args):
    def ddqn(at40):
        """ddqn's collision rate at 5, 20 and 40 UAVs, `at40` at the last."""
        return [summary_row("ddqn", u, collision_rate=(r, 0.01))
                for u, r in ((5, 0.05), (20, 0.1), (40, at40))]
    [row] = claims.collision_rows(ddqn(0.3), ["ddqn"], [5, 20, 40])
    assert row[2:] == ("5: 0.050 ± 0.010, 20: 0.100 ± 0.010, 40: 0.300 ± 0.010", "yes")
    assert claims.collision_rows(ddqn(0.15), ["ddqn"], [5, 20, 40])[0][3] == "no"


def test_the_telecom_claim_needs_20_uavs_and_a_density_beyond_25():
    summary = [summary_row("ddqn", 20, telecom_reward=(2, 0.1)),
               summary_row("ddqn", 30, telecom_reward=(1, 0.1))]
    [row] = claims.telecom_rows(summary, ["ddqn"], [20, 30])
    assert row == ("DDQN's telecom reward drops beyond 25 UAVs", "drops (Fig. 3b)",
                   "20: 2.00 ± 0.10, 30: 1.00 ± 0.10", "yes")
    assert claims.telecom_rows(summary, ["ddqn"], [5, 30]) == []


def test_envelope_is_compared_with_ddqn_only_when_both_trained(make_args):
    args = make_args(seeds=1, check_every=2)
    publish(args.out, "ddqn", 0, {"episodes": 2, "converged": True}, [4, 4], [30, 30])
    publish(args.out, "envelope", 0, {"episodes": 2, "converged": True}, [1, 1], [30, 30])
    [row] = claims.envelope_rows(args, ["ddqn", "envelope"], 5)
    # One seed each: no interval, so NaN CIs make neither "yes" nor "no" hold.
    assert row[2:] == ("envelope 1.00 ± nan vs ddqn 4.00 ± nan", "within the CIs")
    assert claims.envelope_rows(args, ["ddqn"], 5) == []


def test_a_missing_summary_cell_reads_as_nan():
    assert claims.fmt(*claims.metric([], "rule", "none", 5, "steps")) == "nan ± nan"
    assert claims.fmt(1.23456, digits=3) == "1.235"


def test_the_sb3_verdict_needs_the_cis_apart_to_say_no():
    assert claims.sb3_verdict(10, 1, 9, 1, 3) == "yes"
    assert claims.sb3_verdict(8, 1, 10, 0.5, 1) == "no, on the one seed run"
    assert claims.sb3_verdict(8, 1, 10, 0.5, 3) == "no"
    assert claims.sb3_verdict(9, 1, 10, 0.5, 3) == "not resolved at this many seeds"


def test_the_worst_collision_rates_line():
    assert claims.worst_rates_line({5: 0.1234, 40: 0.5}, None) == (
        "The highest collision rate of any seed at the trained count is 0.123 at 5 UAVs, "
        "0.500 at 40 UAVs.")
    assert claims.worst_rates_line({}, 0.25) == (
        "The highest collision rate of any seed at the trained count is -; at the other "
        "counts it is 0.250.")
