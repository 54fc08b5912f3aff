#!/usr/bin/env bash
# Peer benchmark of the exact engine (issue 13 part 3): voronet (the default clipping engine
# and `--engine delaunay`, the Delaunay-dual engine) against voro++ (Debian
# voro++-dev), CGAL Delaunay_triangulation_3 + dual cell volumes (Debian libcgal-dev) and freud
# (PyPI freud-analysis), on the same point files, interleaved, 1 and 2 threads. Prints one
# markdown table. Usage: benches/peers/engine.sh [--quick] [--reps N]
#   --quick   10^5 points only (default: 10^5 and 10^6)
#   --reps N  interleaved repetitions per configuration (default 3); the table shows the median
# Installs what is missing (apt-get needs root; freud goes into a venv under target/peers/).
# Ends with the voro++ face-by-face agreement check (benches/peers/voro_agree.sh) on 10^4 and
# 10^5 points, walled and periodic, both voronet engines; the script fails if a cell disagrees.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUT="$ROOT/target/peers"
SRC="$ROOT/benches/peers/engine"
SIZES="100000 1000000"
REPS=3
while [ $# -gt 0 ]; do
    case "$1" in
        --quick) SIZES="100000" ;;
        --reps) REPS="$2"; shift ;;
        *) echo "usage: $0 [--quick] [--reps N]" >&2; exit 2 ;;
    esac
    shift
done
mkdir -p "$OUT"

# --- peers -------------------------------------------------------------------------------
need=""
for p in voro++-dev libcgal-dev libgmp-dev g++ time python3-venv; do
    dpkg -s "$p" >/dev/null 2>&1 || need="$need $p"
done
if [ -n "$need" ]; then
    echo "installing:$need" >&2
    apt-get update -q >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q $need >&2
fi
if [ ! -x "$OUT/venv/bin/python" ] || ! "$OUT/venv/bin/python" -c "import freud" 2>/dev/null; then
    python3 -m venv "$OUT/venv"
    "$OUT/venv/bin/python" -m pip install -q freud-analysis numpy >&2
fi
CXX="g++ -O3 -march=native -DNDEBUG"
[ "$OUT/genpoints" -nt "$SRC/genpoints.cc" ] || g++ -O2 -o "$OUT/genpoints" "$SRC/genpoints.cc"
[ "$OUT/voro" -nt "$SRC/voro.cc" ] || $CXX -o "$OUT/voro" "$SRC/voro.cc" -lvoro++
[ "$OUT/cgal" -nt "$SRC/cgal.cc" ] || $CXX -o "$OUT/cgal" "$SRC/cgal.cc" -lgmp
(cd "$ROOT" && cargo build --release --locked -q)
VN="$ROOT/target/release/voronet"

# --- inputs: Poisson points in [0,1)^3, the same file for the walled and the periodic box ---
for n in 1000 $SIZES; do
    [ -s "$OUT/points-$n.txt" ] || "$OUT/genpoints" "$n" 1 > "$OUT/points-$n.txt"
done

# --- one run: JSON line of the program + peak RSS (KB) from /usr/bin/time -------------------
RES="$OUT/results.jsonl"
: > "$RES"
run() { # label n box threads cmd...
    local label=$1 n=$2 box=$3 threads=$4
    shift 4
    local js
    js=$(RAYON_NUM_THREADS=$threads OMP_NUM_THREADS=$threads /usr/bin/time -f '%M' -o "$OUT/rss" "$@")
    printf '{"label":"%s","n":%s,"box":"%s","threads":%s,"rss_kb":%s,"out":%s}\n' \
        "$label" "$n" "$box" "$threads" "$(tail -1 "$OUT/rss")" "$js" >> "$RES"
}
configs() { # n box file: every configuration of one input
    local n=$1 box=$2 f=$3 per=""
    [ "$box" = periodic ] && per="--periodic"
    run "voro++" "$n" "$box" 1 "$OUT/voro" "$f" "$box"
    run "CGAL DT3 + dual" "$n" "$box" 1 "$OUT/cgal" "$f"
    for t in 1 2; do
        [ "$box" = periodic ] && run "freud" "$n" "$box" "$t" "$OUT/venv/bin/python" "$SRC/freud_driver.py" "$f" "$t"
        run "voronet full" "$n" "$box" "$t" "$VN" tessellate --points "$f" $per --threads "$t" --json
        run "voronet stream" "$n" "$box" "$t" "$VN" tessellate --points "$f" $per --threads "$t" --stream --json
        run "voronet delaunay full" "$n" "$box" "$t" "$VN" tessellate --points "$f" $per --threads "$t" --engine delaunay --json
        run "voronet delaunay stream" "$n" "$box" "$t" "$VN" tessellate --points "$f" $per --threads "$t" --engine delaunay --stream --json
    done
}
for box in walled periodic; do configs 1000 "$box" "$OUT/points-1000.txt"; done
for rep in $(seq "$REPS"); do
    for n in $SIZES; do
        for box in walled periodic; do
            echo "rep $rep/$REPS: $n points, $box" >&2
            configs "$n" "$box" "$OUT/points-$n.txt"
        done
    done
done

# --- the table ------------------------------------------------------------------------------
python3 - "$RES" "$(date -u '+%Y-%m-%d %H:%M UTC')" "$REPS" <<'PY'
import json, statistics, sys, os
rows = [json.loads(l) for l in open(sys.argv[1])]
base = {(r["label"], r["box"], r["threads"]): r["rss_kb"] for r in rows if r["n"] == 1000}
cpu = open("/proc/cpuinfo").read().split("model name")[1].split("\n")[0].strip(": \t")
print(f"Measured {sys.argv[2]} on {os.cpu_count()} cores ({cpu}), load average at the end "
      f"{os.getloadavg()[0]:.1f}; median of {sys.argv[3]} interleaved runs; cells/s from each "
      "program's own timer (computation only, file reading excluded); peak bytes per cell = "
      "(max RSS - max RSS of the same program on 1,000 points) / cells.\n")
print("| points | box | program | threads | cells/s | vs voro++ | peak B/cell | stored B/cell |")
print("|---|---|---|---|---|---|---|---|")
keys = []
for r in rows:
    k = (r["n"], r["box"], r["label"], r["threads"])
    if r["n"] != 1000 and k not in keys:
        keys.append(k)
med = {}
for k in keys:
    rs = [r for r in rows if (r["n"], r["box"], r["label"], r["threads"]) == k]
    cps = statistics.median(r["out"]["cells_per_s"] for r in rs)
    rss = statistics.median(r["rss_kb"] for r in rs)
    med[k] = (cps, rss, rs[0]["out"])
for k in keys:
    n, box, label, t = k
    cps, rss, out = med[k]
    ref = med.get((n, box, "voro++", 1))
    ratio = f"{cps / ref[0]:.2f}" if ref else "-"
    b0 = base.get((label, box, t), 0)
    peak = (rss - b0) * 1024 / n
    stored = out.get("bytes_per_cell") if "full" in label else None
    st = f"{stored:.0f}" if stored else "-"
    print(f"| {n:.0e} | {box} | {label} | {t} | {cps / 1e3:.1f}k | {ratio} | {peak:.0f} | {st} |")
print("\nCGAL computes the unbounded diagram of the same points (no walls, no periodic images; "
      "hull cells skipped); freud is periodic only; voro++ and CGAL run on one thread.")
PY

# --- voro++ face-by-face agreement (neighbour lists, face areas, volumes) ---------------------
echo >&2 "face-by-face agreement with voro++"
echo
"$ROOT/benches/peers/voro_agree.sh" 10000 100000
