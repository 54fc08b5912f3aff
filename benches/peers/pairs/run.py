"""Driver of benches/peers/pairs.sh: the same points for voronet and Corrfunc, interleaved runs,
median of the timed runs, counts compared bin by bin. Times are the counting alone on both
sides: Corrfunc's call (arrays already in memory) and voronet's reported `elapsed_s` (files
already parsed)."""
import argparse, json, os, statistics, subprocess, sys, time
import numpy as np
from Corrfunc.theory import DD, DDrppi, DDsmu
from Corrfunc.mocks import DDtheta_mocks

ap = argparse.ArgumentParser()
ap.add_argument("--voronet", required=True)
ap.add_argument("--work", required=True)
ap.add_argument("--quick", action="store_true")
a = ap.parse_args()
os.makedirs(a.work, exist_ok=True)
N = 20_000 if a.quick else 62_563
REPS = 1 if a.quick else 3
# The short-range count takes about 20 ms: a median of 3 single runs does not resolve its
# two-thread speed-up (one descheduling of either side moves it by 10-50 %), so it gets more.
SHORT_REPS = 3 if a.quick else 15
SHORT = "32 log bins 0.1-16"
L = 500.0
rng = np.random.default_rng(1)
X, Y, Z = (rng.random(N) * L for _ in range(3))
pts = os.path.join(a.work, f"box{N}.txt")
np.savetxt(pts, np.column_stack([X, Y, Z]), fmt="%.17g")
# Directions for DDtheta: a cap RA 0-90, Dec 0-60 (uniform on the sphere there).
ra = rng.random(N) * 90.0
dec = np.degrees(np.arcsin(rng.random(N) * np.sin(np.radians(60.0))))
u = np.column_stack([np.cos(np.radians(dec)) * np.cos(np.radians(ra)),
                     np.cos(np.radians(dec)) * np.sin(np.radians(ra)), np.sin(np.radians(dec))])
sky = os.path.join(a.work, f"sky{N}.txt")
np.savetxt(sky, u, fmt="%.17g")

def edges(kind, lo, hi, n):
    # The same edges as voronet's Bins::linear / Bins::log (k/n of the range, ends exact).
    k = np.arange(n + 1)
    if kind == "lin":
        e = lo + (hi - lo) * k / n
    else:
        e = np.exp(np.log(lo) + (np.log(hi) - np.log(lo)) * k / n)
    e[0], e[-1] = lo, hi
    return e

# The short-range count also runs WARM_REPEAT times in its process (`--repeat`): the first run
# is the cold figure of the main table (unchanged), the later ones are warm counts (the same
# pool and buffers), the fairer match for Corrfunc's calls in this long-lived process. Their
# median per process, then the median over the processes, goes to a separate table.
WARM_REPEAT = 6

def voronet(args, threads, repeat=1):
    extra = ["--repeat", str(repeat)] if repeat > 1 else []
    out = subprocess.run([a.voronet, "paircount", "--json", "--threads", str(threads)] + extra +
                         args, check=True, capture_output=True, text=True)
    v = json.loads(out.stdout)
    warm = statistics.median(v["repeat_s"][1:]) if repeat > 1 else None
    return v["elapsed_s"], [b["dd"] for b in v["bins"]], warm

cases = []
for periodic in (False, True):
    box = ["--periodic", str(L)] if periodic else []
    for name, kind, lo, hi, n in [("40 linear bins 0-200", "lin", 0.0, 200.0, 40),
                                  ("40 log bins 0.1-200", "log", 0.1, 200.0, 40),
                                  ("32 log bins 0.1-16", "log", 0.1, 16.0, 32)]:
        e = edges(kind, lo, hi, n)
        for th in (1, 2):
            vargs = ["--data", pts, "--rmin", str(lo), "--rmax", str(hi), "--nbins", str(n)] + \
                (["--log"] if kind == "log" else []) + box
            cf = (lambda e=e, th=th, periodic=periodic: DD(1, th, e, X, Y, Z, periodic=periodic,
                                                          boxsize=L)["npairs"])
            cases.append(("DD r", name, periodic, th, vargs, cf, lo == 0.0))
    e = edges("log", 0.1, 30.0, 15)
    vargs = ["--mode", "rppi", "--data", pts, "--rmin", "0.1", "--rmax", "30", "--nbins", "15",
             "--log", "--pimax", "40"] + box
    cases.append(("DDrppi", "15 log r_p bins 0.1-30, pimax 40 (unit pi bins)", periodic, 1, vargs,
                  lambda e=e, periodic=periodic: DDrppi(1, 1, 40.0, e, X, Y, Z, periodic=periodic,
                                                        boxsize=L)["npairs"], False))
    e = edges("log", 0.1, 50.0, 20)
    vargs = ["--mode", "smu", "--data", pts, "--rmin", "0.1", "--rmax", "50", "--nbins", "20",
             "--log", "--nmu", "20"] + box
    cases.append(("DDsmu", "20 log s bins 0.1-50, 20 mu bins", periodic, 1, vargs,
                  lambda e=e, periodic=periodic: DDsmu(1, 1, e, 1.0, 20, X, Y, Z,
                                                       periodic=periodic, boxsize=L)["npairs"],
                  False))
e = edges("log", 0.01, 10.0, 20)
cases.append(("DDtheta", "20 log theta bins 0.01-10 deg (cap 90 x 60 deg)", False, 1,
              ["--mode", "theta", "--data", sky, "--rmin", "0.01", "--rmax", "10", "--nbins", "20",
               "--log"],
              lambda e=e: DDtheta_mocks(1, 1, e, ra, dec)["npairs"], False))

rows = []
medians = {}
warm = {}
for mode, name, periodic, th, vargs, cf, zero_lo in cases:
    tv, tc, tw = [], [], []
    for _ in range(SHORT_REPS if name == SHORT else REPS):
        t, dv, w = voronet(vargs, th, WARM_REPEAT if name == SHORT else 1)
        tv.append(t)
        if w is not None:
            tw.append(w)
        t0 = time.perf_counter()
        dc = np.asarray(cf(), dtype=np.int64)
        tc.append(time.perf_counter() - t0)
    # Corrfunc counts ordered pairs (each twice) and, with r_min = 0, the N self-pairs.
    dc = dc.copy()
    if zero_lo:
        dc[0] -= N
    same = np.array_equal(dc, 2 * np.asarray(dv, dtype=np.int64))
    mv, mc = statistics.median(tv), statistics.median(tc)
    medians[(mode, name, periodic, th)] = (mv, mc)
    if tw:
        warm[(periodic, th)] = (mv, statistics.median(tw), mc)
    rows.append(f"| {mode} | {name} | {'periodic' if periodic else 'walled'} | {th} | "
                f"{mv:.3f} | {mc:.3f} | {mc / mv:.2f}x | {'yes' if same else 'NO'} |")
    print(rows[-1], file=sys.stderr, flush=True)

print(f"{N} uniform points in a {L:g} Mpc/h cube (DDtheta: {N} directions), "
      f"median of {REPS} interleaved runs ({SHORT_REPS} for the {SHORT}), Corrfunc 2.5.3 "
      f"(PyPI). Times: voronet's `elapsed_s` (the count in a fresh process after the input is "
      f"parsed and the thread pool built: checks, grid, sort, count, sums), Corrfunc's DD call "
      f"from Python (its grid, sort and count).\n")
print("| mode | bins | boundary | threads | voronet s | Corrfunc s | speed-up | counts identical |")
print("|---|---|---|---|---|---|---|---|")
print("\n".join(rows))
print("\nTwo threads against one (the ratio of the medians above):\n")
print("| bins | boundary | voronet 1 / 2 threads | Corrfunc 1 / 2 threads |")
print("|---|---|---|---|")
for (mode, name, periodic, th), (mv, mc) in medians.items():
    two = medians.get((mode, name, periodic, 2))
    if th == 1 and two:
        print(f"| {name} | {'periodic' if periodic else 'walled'} | {mv / two[0]:.2f}x | "
              f"{mc / two[1]:.2f}x |")
print(f"\n{SHORT}, warm: voronet's counts 2-{WARM_REPEAT} of each process (`paircount --repeat "
      f"{WARM_REPEAT}`: the same thread pool and buffers; the median per process, then over the "
      f"{SHORT_REPS} processes) beside its cold first count (the main table's figure) and the "
      f"same Corrfunc calls as above (a long-lived process).\n")
print("| boundary | threads | voronet cold s | voronet warm s | Corrfunc s | speed-up cold | "
      "speed-up warm |")
print("|---|---|---|---|---|---|---|")
for (periodic, th), (mv, mw, mc) in warm.items():
    print(f"| {'periodic' if periodic else 'walled'} | {th} | {mv:.4f} | {mw:.4f} | {mc:.4f} | "
          f"{mc / mv:.2f}x | {mc / mw:.2f}x |")
for periodic in (False, True):
    one, two = warm.get((periodic, 1)), warm.get((periodic, 2))
    if one and two:
        print(f"\nTwo threads against one, {'periodic' if periodic else 'walled'}: voronet cold "
              f"{one[0] / two[0]:.2f}x, warm {one[1] / two[1]:.2f}x; Corrfunc {one[2] / two[2]:.2f}x")
