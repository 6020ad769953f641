#!/usr/bin/env bash
# Builds the bridge's C interface to libsumo's C++ API (bridge/cpp/skylane_sumo.cpp) into
# .venv/lib/skylane/libskylane_sumo.so, against the headers and libsumocpp.so that the
# eclipse-sumo wheel installed (scripts/setup.sh runs this after making .venv). The
# `libsumo-cpp` backend loads it at run time; the default backend needs it not.
# Idempotent: rebuilt only when the source or the SUMO wheel changes (the stamp beside it).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
source="$root/bridge/cpp/skylane_sumo.cpp"
out_dir="$venv/lib/skylane"
library="$out_dir/libskylane_sumo.so"
sumo="$("$venv/bin/python" -c 'import os, sumo; print(os.path.dirname(sumo.__file__))')"
if [[ ! -f "$sumo/include/libsumo/libsumo.h" || ! -f "$sumo/lib64/libsumocpp.so" ]]; then
    echo "setup-sumo-cpp: $sumo has no include/libsumo/libsumo.h or lib64/libsumocpp.so (the eclipse-sumo wheel's C++ API)" >&2
    exit 1
fi
compiler="${CXX:-g++}"
if ! command -v "$compiler" > /dev/null && [[ "$compiler" == g++ && $(id -u) -eq 0 ]]; then
    echo "setup-sumo-cpp: installing g++"
    DEBIAN_FRONTEND=noninteractive apt-get update -qq \
        && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq g++ > /dev/null || true
fi
if ! command -v "$compiler" > /dev/null; then
    echo "setup-sumo-cpp: no C++ compiler ($compiler); install g++ (Debian: apt-get install g++)" >&2
    exit 1
fi
want="$(cat "$source" "$sumo/lib64/libsumocpp.so" | sha256sum | cut -d' ' -f1)"
stamp="$library.stamp"
if [[ -f "$library" && -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
    echo "setup-sumo-cpp: $library is up to date"
    exit 0
fi
echo "setup-sumo-cpp: building $library"
mkdir -p "$out_dir"
"$compiler" -O2 -std=c++17 -shared -fPIC -Wall -Wextra -I"$sumo/include" "$source" \
    -L"$sumo/lib64" -lsumocpp -Wl,-rpath,"$sumo/lib64" -o "$library.tmp"
mv "$library.tmp" "$library"
echo "$want" > "$stamp"
