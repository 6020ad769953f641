#!/usr/bin/env bash
# The README's "Bring your own scenario" example, end to end: a bent road with a lane
# drop made with netconvert, random UAV and car trips from SUMO's randomTrips.py (both
# from the project's venv), a scenario.toml, one rule episode and the coverage picture.
#   scripts/example-bent-road.sh [SCENARIO_DIR] [RESULTS_DIR]
# defaults: sumo-scenarios/bent-road and results/bent-road.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh > /dev/null
cargo build --release --quiet
skylane="${CARGO_TARGET_DIR:-target}/release/skylane"
venv="$root/.venv"
tools="$("$venv/bin/python" -c 'import sumo, os; print(os.path.join(sumo.SUMO_HOME, "tools"))')"
scenario="${1:-sumo-scenarios/bent-road}"
results="${2:-results/bent-road}"
mkdir -p "$scenario" "$results"
cd "$scenario"

# 1.5 km north with 4 lanes, then 1.8 km north-east with 3.
cat > bent.nod.xml <<'XML'
<nodes>
    <node id="s" x="0" y="0"/>
    <node id="m" x="0" y="1500"/>
    <node id="e" x="1273" y="2773"/>
</nodes>
XML
cat > bent.edg.xml <<'XML'
<edges>
    <edge id="north" from="s" to="m" numLanes="4" speed="20"/>
    <edge id="northeast" from="m" to="e" numLanes="3" speed="20"/>
</edges>
XML
"$venv/bin/netconvert" --node-files bent.nod.xml --edge-files bent.edg.xml -o bent.net.xml --no-warnings
# UAVs (type uav, controlled by skylane) and cars (type car, left to SUMO).
for kind in uav car; do
    period=$([[ $kind == uav ]] && echo 2 || echo 5)
    "$venv/bin/python" "$tools/randomTrips.py" -n bent.net.xml -o "$kind.trips.xml" -e 60 \
        -p "$period" --seed 7 --prefix "$kind" --no-validate \
        -t "type=\"$kind\" departLane=\"random\" departSpeed=\"10\"" > /dev/null
done
cat > types.add.xml <<'XML'
<additional>
    <vType id="uav" vClass="passenger" length="2" minGap="5" maxSpeed="20" color="0,160,255"/>
    <vType id="car" vClass="passenger" length="2" minGap="5" maxSpeed="15"/>
</additional>
XML
cat > bent.sumocfg <<'XML'
<configuration>
    <input>
        <net-file value="bent.net.xml"/>
        <route-files value="uav.trips.xml,car.trips.xml"/>
        <additional-files value="types.add.xml"/>
    </input>
</configuration>
XML
cat > scenario.toml <<'TOML'
# A bent road with a lane drop, made by scripts/example-bent-road.sh. Every key not set
# here keeps its default; stations follow the road (tbs_layout = "along_roads").
[sumo]
config = "bent.sumocfg"
TOML
cd "$root"
"$skylane" run --scenario "$scenario" --policy rule --episodes 2 --out "$results/run"
"$skylane" coverage --scenario "$scenario" --cell 25 --out "$results"
rm -rf "$results/run"
