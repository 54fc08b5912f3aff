#!/usr/bin/env bash
# Face-by-face agreement of voronet with voro++ (issue 13: "the voro++ face-by-face
# agreement"): the same Poisson points (10^4 and 10^5 in the unit cube, walled and periodic),
# every cell's neighbour list, face areas and volume compared (benches/peers/engine/agree.py has
# the tolerances and why), for both voronet engines (`--engine clip` and `--engine delaunay`).
# Prints one line per configuration; exit status 1 on a disagreement.
# Usage: benches/peers/voro_agree.sh [N ...]   (default: 10000 100000)
# Needs voro++-dev and g++ (benches/peers/engine.sh installs them and calls this script).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUT="$ROOT/target/peers"
SRC="$ROOT/benches/peers/engine"
SIZES="${*:-10000 100000}"
mkdir -p "$OUT"
[ "$OUT/genpoints" -nt "$SRC/genpoints.cc" ] || g++ -O2 -o "$OUT/genpoints" "$SRC/genpoints.cc"
[ "$OUT/voro_cells" -nt "$SRC/voro_cells.cc" ] || g++ -O2 -o "$OUT/voro_cells" "$SRC/voro_cells.cc" -lvoro++
(cd "$ROOT" && cargo build --release --locked -q)
VN="$ROOT/target/release/voronet"
TMP=$(mktemp -d "$OUT/agree.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
status=0
for n in $SIZES; do
    [ -s "$OUT/points-$n.txt" ] || "$OUT/genpoints" "$n" 1 > "$OUT/points-$n.txt"
    for box in walled periodic; do
        per=""
        [ "$box" = periodic ] && per="--periodic"
        "$OUT/voro_cells" "$OUT/points-$n.txt" "$box" > "$TMP/voro.txt"
        for engine in clip delaunay; do
            "$VN" tessellate --quiet --points "$OUT/points-$n.txt" $per --engine $engine \
                --cells "$TMP/cells.csv" --faces "$TMP/faces.csv" 2> /dev/null
            python3 "$SRC/agree.py" "$TMP/voro.txt" "$TMP/cells.csv" "$TMP/faces.csv" \
                "$n points, $box, --engine $engine" || status=1
        done
    done
done
exit $status
