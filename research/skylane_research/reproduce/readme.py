"""OUT/README.md: written from OUT's files alone (the report's last step, or `--stages
readme`), or, with --check, compared line by line with what those files say."""

from pathlib import Path

from .console import Failure, log
from .csvfiles import read_csv, read_csv_header
from .methods import README_STAGE
from .sections import render
from .statistics import SUMMARY, SUMMARY_STATIONS


def readme(args) -> None:
    """OUT/README.md from OUT's summaries, eval.csv, curves/, sb3/ and llm/ alone, or,
    with --check, a one-line failure at its first line that differs from them."""
    text = readme_text(args)
    path = args.out / "README.md"
    if args.check:
        check_readme(path, text)
        log(f"{path} is what the files beside it say")
    else:
        path.write_text(text)


def readme_text(args) -> str:
    """What OUT/README.md says, from OUT's files; a one-line failure when one is missing."""
    if (args.out / SUMMARY).is_file():  # before naming the file an older report lacks
        check_summary_columns(args.out / SUMMARY)
    for name in (SUMMARY, SUMMARY_STATIONS, "eval.csv"):
        if not (args.out / name).is_file():
            raise Failure(f"{args.out} has no {name}; the report stage writes it")
    llm_path = args.out / "llm" / "eval.csv"
    try:
        return render(args, read_csv(args.out / SUMMARY_STATIONS),
                      read_csv(args.out / "eval.csv"),
                      read_csv(llm_path) if llm_path.is_file() else [])
    except FileNotFoundError as e:
        raise Failure(f"{args.out} has no {Path(e.filename).relative_to(args.out)}, which "
                      "these options need; give the options that made it (its README's "
                      "'Made by' line)") from None


def check_summary_columns(path: Path) -> None:
    """A one-line failure for a summary.csv an older report wrote (its means under the
    metrics' bare names, no `n`), which this report's README cannot be built from."""
    header = read_csv_header(path)
    if "n" not in header or "collision_episode_mean" not in header:
        raise Failure(f"{path} was written by an older report (no n or "
                      "collision_episode_mean column, as `skylane summary` writes them); "
                      "rerun --stages report to rebuild it")


def excerpt(line: str, at: int, before: int = 20, after: int = 60) -> str:
    """The part of `line` around column `at`, marked with '…' where it is cut."""
    start, end = max(at - before, 0), at + after
    return ("…" if start else "") + line[start:end] + ("…" if end < len(line) else "")


def check_readme(path: Path, text: str) -> None:
    """Fails, naming the first differing line, unless `path` holds exactly `text`."""
    if not path.is_file():
        raise Failure(f"no {path} to check")
    have, want = path.read_text().splitlines(), text.splitlines()
    for number, (line, wanted) in enumerate(zip(have, want), start=1):
        if line != wanted:
            at = first_difference(line, wanted)
            raise Failure(f"{path}:{number}:{at + 1} has {excerpt(line, at)!r}, its files say "
                          f"{excerpt(wanted, at)!r}; rerun with --stages {README_STAGE} "
                          "(without --check) to rebuild it")
    if len(have) != len(want):
        raise Failure(f"{path} has {len(have)} lines, its files say {len(want)}; rerun with "
                      f"--stages {README_STAGE} (without --check) to rebuild it")


def first_difference(line: str, wanted: str) -> int:
    """The first column (from 0) where two lines differ, or where the shorter one ends."""
    return next((i for i, (a, b) in enumerate(zip(line, wanted)) if a != b),
                min(len(line), len(wanted)))
