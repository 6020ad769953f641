#!/usr/bin/env bash
# Rebuilds osm-a10-motorway.net.xml from the OpenStreetMap network that SUMO's Python
# package ships for its game (tools/game/A10KW/osm.net.xml): only the motorway and its
# ramps are kept, so the stations laid along the roads follow the motorway. Run from
# anywhere after scripts/setup.sh; writes into this script's folder.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="$root/.venv"
source="$("$venv/bin/python" -c 'import sumo, os; print(os.path.join(sumo.SUMO_HOME, "tools", "game", "A10KW", "osm.net.xml"))')"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# netconvert records its input path in the output's header: a relative one keeps the
# committed file free of this machine's paths.
cp "$source" "$work/osm.net.xml"
(
    cd "$work"
    "$venv/bin/netconvert" --sumo-net-file osm.net.xml \
        --keep-edges.by-type highway.motorway,highway.motorway_link \
        --remove-edges.isolated --no-turnarounds --output.street-names \
        --no-warnings --output-file osm-a10-motorway.net.xml
)
cp "$work/osm-a10-motorway.net.xml" "$here/osm-a10-motorway.net.xml"
echo "wrote $here/osm-a10-motorway.net.xml"
