"""The wheel stands alone: installed with its pinned SUMO into a fresh venv outside the
checkout, it runs both envs through PettingZoo's and Gymnasium's checkers with no
environment variables set, on the scenario and prompts it carries as package data.

The wheel is the one scripts/setup-python.sh built into $SKYLANE_CACHE/wheels and
installed into .venv; the test refuses any other. pip's cache is $SKYLANE_CACHE/pip, which
scripts/setup.sh filled with the same pinned SUMO, so the install downloads nothing new.
"""

import base64
import hashlib
import json
import os
import pathlib
import subprocess
import sys
import zipfile

import pytest

import skylane

ROOT = pathlib.Path(__file__).resolve().parents[2]
CACHE = pathlib.Path(os.environ.get("SKYLANE_CACHE") or pathlib.Path.home() / ".cache" / "skylane")

CHECK = r"""
import json, pathlib, sys, warnings
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test
import skylane

with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    env = skylane.parallel_env(max_steps=8, meta="rule")
    parallel_api_test(env, num_cycles=24)
    env.close()
    env = skylane.ego_env(max_steps=8)
    check_env(env, skip_render_check=True)
    env.close()
print(json.dumps({
    "package": skylane.__file__,
    "scenario": str(skylane.envs.default_scenario()),
    "prompts": skylane.envs._environment_fallbacks()["prompts_dir"],
    "warnings": [f"{w.category.__name__}: {w.message}" for w in caught],
}))
"""


def the_wheel() -> pathlib.Path:
    """The one wheel in $SKYLANE_CACHE/wheels, checked to be the build installed in .venv
    (same native module, by the hash pip recorded)."""
    wheels = sorted((CACHE / "wheels").glob("skylane-*.whl"))
    if len(wheels) != 1:
        pytest.fail(f"want exactly one skylane wheel in {CACHE / 'wheels'}, found {wheels}: run scripts/setup-python.sh")
    wheel = wheels[0]
    with zipfile.ZipFile(wheel) as archive:
        native = next(n for n in archive.namelist() if n.startswith("skylane/_native"))
        digest = hashlib.sha256(archive.read(native)).digest()
    recorded = base64.urlsafe_b64encode(digest).rstrip(b"=").decode()
    installed = pathlib.Path(skylane.__file__).parent / pathlib.Path(native).name
    here = base64.urlsafe_b64encode(hashlib.sha256(installed.read_bytes()).digest()).rstrip(b"=").decode()
    if recorded != here:
        pytest.fail(f"{wheel} is not the build installed in .venv ({installed}): run scripts/setup-python.sh")
    return wheel


def test_the_wheel_alone_in_a_fresh_venv_passes_both_api_checkers(tmp_path_factory):
    wheel = the_wheel()
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
    for data in ["skylane/data/aerial-highway/scenario.toml", "skylane/data/aerial-highway/corridor.net.xml",
                 "skylane/data/prompts/uav.txt", "skylane/data/prompts/meta.txt"]:
        assert data in names, f"{data} is not in the wheel"

    place = tmp_path_factory.mktemp("wheel-alone")
    assert ROOT not in place.resolve().parents, f"{place} must be outside the checkout {ROOT}"
    venv = place / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    # The wheel's own SUMO pins, held to the project's pins (a constraint, not an install).
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
         "--cache-dir", str(CACHE / "pip"), "-c", str(ROOT / "scripts" / "requirements.txt"), str(wheel)],
        capture_output=True, text=True,
    )
    assert install.returncode == 0, f"pip install of {wheel.name} failed:\n{install.stdout}{install.stderr}"

    work = place / "work"
    work.mkdir()
    run = subprocess.run([str(python), "-c", CHECK], env={}, cwd=work, capture_output=True, text=True)
    assert run.returncode == 0, f"the checks failed in the fresh venv:\n{run.stdout}{run.stderr}"
    report = json.loads(run.stdout.strip().splitlines()[-1])
    site = venv.resolve()
    for key in ["package", "scenario", "prompts"]:
        path = pathlib.Path(report[key]).resolve()
        assert site in path.parents, f"{key} comes from {path}, not from the fresh venv's package"
    assert report["warnings"] == [], f"the checkers warned: {report['warnings']}"
