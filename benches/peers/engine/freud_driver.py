"""freud (PyPI freud-analysis) peer: periodic Voronoi volumes and polytopes of the points in the
unit cube (freud boxes are periodic). Usage: freud_driver.py POINTS THREADS. One JSON line;
elapsed excludes reading. Coordinates are shifted to [-1/2, 1/2) (freud's box is centred)."""
import json
import sys
import time

import freud
import numpy as np

path, threads = sys.argv[1], int(sys.argv[2])
pts = np.loadtxt(path, dtype=np.float64) - 0.5
freud.parallel.set_num_threads(threads)
t0 = time.perf_counter()
box = freud.box.Box.cube(1.0)
vor = freud.locality.Voronoi()
vor.compute((box, pts))
vol = vor.volumes
nl = vor.nlist
faces = len(nl.point_indices)
el = time.perf_counter() - t0
n = len(pts)
print(json.dumps({"peer": "freud", "cells": n, "elapsed_s": el, "cells_per_s": n / el,
                  "total_volume": float(np.sum(vol)), "mean_faces": faces / n,
                  "threads": threads}))
