#!/usr/bin/env bash
# Makes what the main job (scripts/run.sh) needs: the project's Python environment (.venv)
# with SUMO and libsumo from the package index, pinned in scripts/requirements.txt, the
# C interface to libsumo's C++ library (scripts/setup-sumo-cpp.sh), the local LLM server
# and model (scripts/setup-llm.sh), and the cargo target directory's claim. skylane's own
# Python package (the wheel) is scripts/setup-python.sh, and the GUI test's Xvfb and
# ImageMagick are scripts/test.sh's: the main job uses neither. Idempotent: a second run
# only checks stamps. One line per stage; tools' output goes to logs.
#
# Caches live outside the clone, under SKYLANE_CACHE (default ~/.cache/skylane), so a fresh
# clone or a CI run reuses downloaded wheels and the cargo target directory.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cache="${SKYLANE_CACHE:-$HOME/.cache/skylane}"
venv="$root/.venv"
requirements="$root/scripts/requirements.txt"
python="${SKYLANE_PYTHON:-python3}"
mkdir -p "$cache/pip"

stamp="$venv/.skylane-stamp"
want="$(sha256sum "$requirements" | cut -d' ' -f1) $("$python" -c 'import sys; print(sys.version.split()[0])')"
if [[ -f "$stamp" && "$(cat "$stamp")" == "$want" && -x "$venv/bin/python" ]]; then
    echo "setup: .venv is up to date"
else
    # The embedded interpreter needs a shared libpython; fail early and clearly if absent.
    if ! "$python" -c 'import sysconfig, sys; sys.exit(0 if sysconfig.get_config_var("Py_ENABLE_SHARED") else 1)'; then
        echo "setup: $python was built without a shared libpython; pyo3 embedding needs one" >&2
        exit 1
    fi
    echo "setup: creating .venv with SUMO (pinned in scripts/requirements.txt)"
    "$python" -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check --cache-dir "$cache/pip" -r "$requirements"
    echo "$want" > "$stamp"
fi

# The C interface to libsumo's C++ library, for the libsumo-cpp backend (seconds to build).
"$root/scripts/setup-sumo-cpp.sh"

# The local LLM server and model for the llm policies (built once into the cache).
"$root/scripts/setup-llm.sh"

# The cargo target directory, rebuilt for this checkout if another one used it last.
"$root/scripts/claim-target.sh"

# The research code (research/: the paper-reproduction driver, the SB3 cross-checks, the
# benchmark helpers and dev tools) as the skylane_research package of .venv. It finds the
# checkout from its own files, so it must stay in place: linked into site-packages, not
# copied. Not `pip install -e`: .venv's setuptools needs the `wheel` package for an
# editable build, and requirements.txt has none. The link's target is the stamp.
research_link="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_path("purelib"))')/skylane_research"
research_want="$root/research/skylane_research"
if [[ "$(readlink "$research_link" 2>/dev/null)" == "$research_want" ]]; then
    echo "setup: the skylane_research package is linked into .venv"
else
    # A real directory there is some other install of it; never delete one unasked.
    if [[ -e "$research_link" && ! -L "$research_link" ]]; then
        echo "setup: $research_link is not a link; remove that install of skylane_research" >&2
        exit 1
    fi
    echo "setup: linking research/skylane_research into .venv"
    ln -sfn "$research_want" "$research_link"
fi

# Sanity: libsumo imports and the real sumo binary exists.
"$venv/bin/python" - <<'PY'
import libsumo, sumolib
sumolib.checkBinary("sumo")
PY
