"""`--stages readme` and `--stages readme --check`: OUT/README.md rebuilt from OUT's files
alone, and a README that differs from them named at its first differing line."""

import csv
import shlex

import pytest

from skylane_research.checkout import ROOT
from skylane_research.reproduce import cli
from skylane_research.reproduce.console import Failure
from skylane_research.reproduce.readme import check_readme, excerpt, first_difference
from skylane_research.reproduce.sections import TITLE
from skylane_research.reproduce.statistics import SUMMARY_METRICS

# A grid without learners: its README needs OUT's summary.csv and eval.csv only.
RULE_ONLY = ["--methods", "rule", "--train-shielded", "", "--uavs", "5", "--stations", "10",
             "--seeds", "1", "--shields", "none"]


def write_rows(path, rows: list[dict]) -> None:
    """A CSV file of `rows`, columns in the first row's order."""
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


@pytest.fixture
def out(tmp_path):
    """An OUT of the rule-only grid: one row in each summary, as `skylane summary` writes
    them, and one eval row."""
    out = tmp_path / "out"
    out.mkdir()
    summary = {"policy": "rule", "trained_shield": "none", "shield": "none", "uavs": "5",
               "n": "1"}
    for m in SUMMARY_METRICS:
        summary |= {f"{m}_mean": "2", f"{m}_ci95": "0"}
    write_rows(out / "summary.csv", [summary])
    write_rows(out / "summary-stations.csv", [{**summary, "stations": "10"}])
    write_rows(out / "eval.csv", [{"policy": "rule", "shield": "none", "trained_shield": "none",
                                   "uavs_grid": "5", "stations": "10", "train_seed": "0",
                                   "total_reward": "2", "collision_rate": "0"}])
    return out


def readme_stage(out, *extra) -> int:
    """The driver's `--stages readme` on the rule-only grid's OUT."""
    return cli.main([*RULE_ONLY, "--out", str(out), "--stages", "readme", *extra])


def test_the_readme_is_rebuilt_from_outs_files_and_then_checks(out):
    assert readme_stage(out) == 0
    text = (out / "README.md").read_text()
    lines = text.splitlines()
    assert lines[0] == TITLE == ("# Reproduction of the seed paper's Figs. 2-3 (training curves "
                                 "and the density sweep)")
    assert lines[2].startswith("Made by `scripts/reproduce-paper.sh --methods rule "
                               "--train-shielded '' --uavs 5 --stations 10 --seeds 1 "
                               "--shields none`; ")
    assert ("| U-shape of total reward against density (rule) | falls from 5 to 20 UAVs, rises "
            "after (Fig. 3a) | 5: 2.00 ± 0.00 | not testable as stated: needs 3 densities or "
            "more, one above 20, in --uavs |") in lines
    assert "| claim | paper | ours (95% CI) | verdict |" in lines
    assert "The LLM stage did not run (`--stages` left it out)." in lines
    assert readme_stage(out, "--check") == 0
    assert (out / "README.md").read_text() == text


def test_an_edited_readme_fails_the_check_at_its_first_differing_line(out):
    readme_stage(out)
    lines = (out / "README.md").read_text().splitlines()
    number = lines.index("## The paper's claims") + 1
    lines[number - 1] = "## The papers claims"
    (out / "README.md").write_text("\n".join(lines) + "\n")
    with pytest.raises(Failure) as failure:
        readme_stage(out, "--check")
    assert str(failure.value) == (
        f"{out / 'README.md'}:{number}:13 has '## The papers claims', its files say "
        "\"## The paper's claims\"; rerun with --stages readme (without --check) to rebuild it")


def test_a_readme_missing_its_last_lines_fails_on_the_count(out):
    readme_stage(out)
    lines = (out / "README.md").read_text().splitlines()
    (out / "README.md").write_text("\n".join(lines[:-2]) + "\n")
    with pytest.raises(Failure, match=rf"README.md has {len(lines) - 2} lines, its files say "
                                      rf"{len(lines)}; rerun with --stages readme"):
        readme_stage(out, "--check")


def test_a_readme_stage_without_outs_tables_or_curves_is_one_line(out, tmp_path):
    with pytest.raises(Failure, match=r"has no summary.csv; the report stage writes it"):
        readme_stage(tmp_path / "empty")
    with pytest.raises(Failure, match=r"has no curves/u5/ddqn-seed0/status.json, which these "
                                      r"options need"):
        cli.main(["--methods", "rule,ddqn", "--uavs", "5", "--out", str(out),
                  "--stages", "readme"])


def test_the_check_compares_whole_lines_and_their_number(tmp_path):
    path = tmp_path / "README.md"
    with pytest.raises(Failure, match="no .*README.md to check"):
        check_readme(path, "a\n")
    path.write_text("a\nbc\n")
    check_readme(path, "a\nbc\n")
    with pytest.raises(Failure, match=r"README.md:2:2 has 'bc', its files say 'bd'"):
        check_readme(path, "a\nbd\n")
    with pytest.raises(Failure, match=r"README.md has 2 lines, its files say 3"):
        check_readme(path, "a\nbc\nd\n")


def test_a_difference_is_shown_around_its_column():
    assert first_difference("abcd", "abXd") == 2
    assert first_difference("ab", "abc") == 2  # where the shorter line ends
    line = "x" * 30 + "Y" + "z" * 70
    assert excerpt(line, 30) == "…" + "x" * 20 + "Y" + "z" * 59 + "…"
    assert excerpt("short", 1) == "short"


def committed_reproductions() -> list:
    """results/*/ that the driver made, by their README's title."""
    return sorted(p.parent.name for p in ROOT.glob("results/*/README.md")
                  if p.read_text().startswith("# Reproduction of the seed paper's Figs. 2-3"))


# What NOTES.md says of results an older report made, on the traffic before drawn demand:
# their summary.csv predates `skylane summary`, so this report cannot rebuild their README.
OLDER_REPORT = "**Made on the old traffic.**"


def made_by_an_older_report(name: str) -> bool:
    """Whether results/<name>/NOTES.md marks it as an older report's, on the old traffic."""
    notes = ROOT / "results" / name / "NOTES.md"
    return notes.is_file() and OLDER_REPORT in notes.read_text()


def test_the_committed_reproductions_are_found():
    assert {"paper", "paper-fig2", "paper-horizon"} <= set(committed_reproductions())


@pytest.mark.parametrize("name", committed_reproductions())
def test_a_committed_reproduction_is_what_its_files_say_or_is_refused_as_an_older_reports(
        name, monkeypatch):
    # As the Rust test does: the README's own command, from the checkout's root.
    monkeypatch.chdir(ROOT)
    monkeypatch.delenv("SKYLANE_BIN", raising=False)
    text = (ROOT / "results" / name / "README.md").read_text()
    line = next(l for l in text.splitlines() if l.startswith("Made by `"))
    argv = [*shlex.split(line.split("`")[1])[1:], "--stages", "readme", "--check"]
    if made_by_an_older_report(name):
        # Checked no further: only that this report refuses it in one line, not silently,
        # and that its rerun (which drops the note) will be checked in full.
        with pytest.raises(Failure, match=r"summary.csv was written by an older report"):
            cli.main(argv)
        return
    assert cli.main(argv) == 0


def test_a_summary_an_older_report_wrote_is_refused_in_one_line(out):
    write_rows(out / "summary.csv", [{"policy": "rule", "episodes": "1", "total_reward": "2"}])
    with pytest.raises(Failure, match=r"summary.csv was written by an older report \(no n or "
                                      r"collision_episode_mean column"):
        readme_stage(out)
