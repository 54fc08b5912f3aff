"""Overhead of the Python bindings over the Rust program, on the same inputs and parameters.

    python python/bench/overhead.py [--seeds 1000000] [--points 200000] [--repeats 3]

1. `voronet.tessellate` on N periodic Poisson seeds (the CLI's `--seeds N --seed 1`) against
   `voronet tessellate --seeds N --periodic --json`'s `elapsed_s` (the CLI times only the
   tessellation; the Python figure is the whole call: array hand-over, validation, result).
2. `voronet.DD` (Corrfunc's call: separate X, Y, Z columns, ordered-pair conventions) and
   `voronet.paircount` (an (n, 3) array, no copy) against `voronet paircount --json`'s
   `elapsed_s` on the same points (written to a file for the CLI) and bins.

The CPU figures (user + system seconds of the CLI process, `time.process_time()` of the call)
are less sensitive to other load than wall times. Runs are interleaved (CLI, Python, CLI,
Python, ...) and the median of each is reported, so load from other processes affects both
alike. The CLI binary: $VORONET_BIN or
target/release/voronet.
"""

import argparse
import json
import os
import pathlib
import resource
import statistics
import subprocess
import tempfile
import time

import numpy as np

import voronet

ROOT = pathlib.Path(__file__).resolve().parents[2]


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def cli(*args):
    """The CLI's JSON output, with the process's CPU seconds (user + system) as `cpu_s`."""
    exe = os.environ.get("VORONET_BIN", str(ROOT / "target" / "release" / "voronet"))
    c0 = children_cpu()
    out = subprocess.run([exe, *map(str, args)], check=True, capture_output=True, text=True)
    res = json.loads(out.stdout)
    res["cpu_s"] = children_cpu() - c0
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=1_000_000)
    ap.add_argument("--points", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()

    pts = voronet.poisson(a.seeds, periodic=True, seed=1)
    rust, py, rust_cpu, py_cpu = [], [], [], []
    for _ in range(a.repeats):
        ref = cli("tessellate", "--seeds", a.seeds, "--seed", 1, "--periodic", "--json",
                  "--threads", a.threads)
        rust.append(ref["elapsed_s"])
        rust_cpu.append(ref["cpu_s"])
        c0, t0 = time.process_time(), time.perf_counter()
        t = voronet.tessellate(pts, periodic=True, threads=a.threads)
        py.append(time.perf_counter() - t0)
        py_cpu.append(time.process_time() - c0)
        assert t.summary["total_volume"] == ref["total_volume"]
        del t
    r, p = statistics.median(rust), statistics.median(py)
    rc, pc_ = statistics.median(rust_cpu), statistics.median(py_cpu)
    print(f"tessellate {a.seeds} periodic seeds, {a.threads} threads: CLI elapsed_s {r:.3f} s, "
          f"voronet.tessellate {p:.3f} s, ratio {p / r:.3f}; CPU: CLI process {rc:.3f} s, "
          f"Python call {pc_:.3f} s, ratio {pc_ / rc:.3f}  (runs CLI {rust}, Python {py}; "
          f"CPU CLI {rust_cpu}, Python {py_cpu})")

    rng = np.random.default_rng(2)
    L = 100.0
    x = rng.uniform(0, L, size=(a.points, 3))
    edges = np.linspace(0.0, 10.0, 21)
    with tempfile.TemporaryDirectory() as d:
        f = pathlib.Path(d) / "points.txt"
        np.savetxt(f, x, fmt="%.17g")
        xr = np.loadtxt(f)  # exactly the CLI's points
        assert np.array_equal(xr, x)
        rust, dd, pc = [], [], []
        for _ in range(a.repeats):
            ref = cli("paircount", "--data", f, "--rmin", 0, "--rmax", 10, "--nbins", 20,
                      "--periodic", L, "--json", "--threads", a.threads)
            rust.append(ref["elapsed_s"])
            t0 = time.perf_counter()
            res = voronet.DD(1, a.threads, edges, x[:, 0], x[:, 1], x[:, 2], periodic=True,
                             boxsize=L)
            dd.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            c = voronet.paircount(x, edges, boxsize=L, threads=a.threads)
            pc.append(time.perf_counter() - t0)
        counts = [b["dd"] for b in ref["bins"]]
        assert c["counts"].tolist() == counts
        # DD's auto counts are ordered pairs plus the self pairs in the first bin (Corrfunc).
        assert (res["npairs"][1:] == 2 * np.array(counts[1:])).all()
    r, q, s = statistics.median(rust), statistics.median(dd), statistics.median(pc)
    print(f"pair counts {a.points} periodic points, 20 bins to r = 10 (box 100), "
          f"{a.threads} threads: CLI elapsed_s {r:.3f} s, voronet.DD {q:.3f} s (ratio "
          f"{q / r:.3f}), voronet.paircount {s:.3f} s (ratio {s / r:.3f})  (runs CLI {rust}, "
          f"DD {dd}, paircount {pc})")


if __name__ == "__main__":
    main()
