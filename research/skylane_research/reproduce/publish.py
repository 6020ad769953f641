"""OUT's copy of a finished training run, made the moment it finishes."""

import shutil

from .csvfiles import TIMING_COLUMNS, read_csv, read_csv_header, write_csv
from .layout import POLICY_DIR, evaluated_policy, published_dir, train_dir
from .process import run


def publish_run(args, uavs: int, seed_index: int, learner: str, trained: str) -> None:
    """Copies a finished run into OUT as soon as it finishes, so that a --work lost later
    loses none of it (--reuse-out): its curve without the wall times, its greedy curve, its
    status.json, and
    its policy, the checkpoint it is evaluated by (`layout.evaluated_policy`) without the
    replay buffer (`skylane export-policy`; about 125 KB where the full checkpoint takes
    16 MB at 40 UAVs)."""
    src = train_dir(args, uavs, seed_index, learner, trained)
    dst = published_dir(args, uavs, seed_index, learner, trained)
    dst.mkdir(parents=True, exist_ok=True)
    rows = read_csv(src / "train.csv")
    if trained != "none":  # its own curve in the figure
        for row in rows:
            row["policy"] = src.name
    header = [c for c in read_csv_header(src / "train.csv") if c not in TIMING_COLUMNS]
    write_csv(dst / "train.csv", rows, header)
    if (src / "greedy.csv").is_file():  # the convergence test's curve
        shutil.copy(src / "greedy.csv", dst / "greedy.csv")
    shutil.copy(src / "status.json", dst / "status.json")
    policy = evaluated_policy(src)
    if (policy / "rl-manifest.json").is_file():
        shutil.rmtree(dst / POLICY_DIR, ignore_errors=True)  # its state file stays -000000
        run([args.bin, "export-policy", policy, dst / POLICY_DIR])
