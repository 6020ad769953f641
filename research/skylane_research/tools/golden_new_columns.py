"""Checks that re-blessed golden traces differ from the committed ones only by new
columns: drops the named columns from each changed file under tests/golden/ and compares
what is left, byte for byte, with the file at a git revision.
Usage: python -m skylane_research.tools.golden_new_columns REV COLUMN...   (exit status 1
on any other difference)
"""

import csv
import io
import subprocess
import sys


def without(text, dropped):
    """CSV `text` without the `dropped` columns, rewritten by Python's CSV writer."""
    rows = list(csv.reader(io.StringIO(text)))
    keep = [i for i, name in enumerate(rows[0]) if name not in dropped]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    for row in rows:
        writer.writerow([row[i] for i in keep])
    return out.getvalue()


def main():
    """Compares each changed golden file with REV's, the named columns dropped."""
    rev, dropped = sys.argv[1], set(sys.argv[2:])
    changed = subprocess.run(["git", "diff", "--name-only", rev, "--", "tests/golden"],
                             check=True, capture_output=True, text=True).stdout.split()
    bad = 0
    for path in changed:
        old = subprocess.run(["git", "show", f"{rev}:{path}"], check=True,
                             capture_output=True, text=True).stdout
        new = open(path, newline="").read()
        # Rewritten through the same CSV writer, so quoting cannot differ on either side.
        same = without(new, dropped) == without(old, set())
        print(f"{'same' if same else 'DIFFERENT'} once {sorted(dropped)} are dropped: {path}")
        bad += not same
    print(f"{len(changed)} changed file(s), {bad} with other differences")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
