"""The report stage's figures: which eval rows each Fig. 3 directory draws, and the
training episodes fig3-training/ reads, with a stand-in for `skylane plot`."""

import csv
import json
import sys

from constructed import publish
from skylane_research.reproduce.stages import report

COLUMNS = ["policy", "shield", "trained_shield", "uavs_grid", "stations", "total_reward"]


def eval_row(policy, stations, shield="none") -> dict:
    """An OUT/eval.csv row at 5 UAVs."""
    return {"policy": policy, "shield": shield, "trained_shield": "none", "uavs_grid": "5",
            "stations": str(stations), "total_reward": "1"}


def plotting_binary(tmp_path):
    """A stand-in for the skylane binary: `plot DIR` appends DIR's name and its eval.csv's
    (policy, shield, stations) rows to plots.jsonl."""
    plots = tmp_path / "plots.jsonl"
    binary = tmp_path / "skylane"
    binary.write_text(
        f"#!{sys.executable}\nimport csv, json, pathlib, sys\n"
        "d = pathlib.Path(sys.argv[2])\n"
        "rows = [[r['policy'], r['shield'], r['stations']]\n"
        "        for r in csv.DictReader(open(d / 'eval.csv'))]\n"
        f"open({str(plots)!r}, 'a').write(json.dumps([d.name, rows]) + '\\n')\n")
    binary.chmod(0o755)
    return binary, plots


def write_eval(out, rows) -> None:
    """OUT/eval.csv of `rows`."""
    out.mkdir(parents=True, exist_ok=True)
    with (out / "eval.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


def test_fig3_draws_the_trained_count_and_fig3_stations_every_count(make_args, tmp_path):
    binary, plots = plotting_binary(tmp_path)
    args = make_args(bin=binary, stations=[5, 10], train_stations=10)
    rows = [eval_row("rule", 5), eval_row("rule", 10), eval_row("rule", 10, "ttc")]
    write_eval(args.out, rows)
    report.draw_eval(args, rows)
    drawn = dict(json.loads(line) for line in plots.read_text().splitlines())
    assert drawn == {"fig3-stations": [["rule", "none", "5"], ["rule", "none", "10"]],
                     "fig3": [["rule", "none", "10"]],
                     "fig3-shield": [["rule", "none", "10"], ["rule", "ttc", "10"]]}
    assert not (args.out / "fig3" / "eval.csv").exists(), "a copy of OUT/eval.csv's rows stayed"


def test_without_the_trained_count_only_fig3_stations_is_drawn(make_args, tmp_path):
    binary, plots = plotting_binary(tmp_path)
    args = make_args(bin=binary, stations=[5], train_stations=10)
    rows = [eval_row("rule", 5)]
    write_eval(args.out, rows)
    report.draw_eval(args, rows)
    report.draw_fig3_training(args, rows)
    assert [json.loads(line)[0] for line in plots.read_text().splitlines()] == ["fig3-stations"]


def test_fig3_training_takes_the_learners_last_episodes_and_the_others_evaluation(
        make_args, monkeypatch):
    monkeypatch.setattr(report, "FINAL_EPISODES", 2)
    args = make_args(methods=["rule", "ddqn"], uavs=[5], seeds=1, stations=[5, 10],
                     train_stations=10)
    publish(args.out, "ddqn", 0, {"episodes": 3, "converged": True}, [1, 2, 3], [10, 20, 30])
    rows = [eval_row("rule", 5), eval_row("rule", 10), eval_row("rule", 10, "ttc"),
            eval_row("ddqn", 10)]
    got = report.fig3_training_rows(args, rows)
    assert got[0] == eval_row("rule", 10)  # evaluation: rule does not train
    assert [(r["policy"], r["total_reward"], r["steps"], r["uavs_grid"], r["stations"],
             r["shield"], r["train_seed"]) for r in got[1:]] == [
        ("ddqn", "2", "20", 5, 10, "none", 0), ("ddqn", "3", "30", 5, 10, "none", 0)]
