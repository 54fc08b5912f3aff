# %% [markdown]
# # voronet from Python: a notebook-style tour
#
# Run as a script (`python examples/python/quickstart.py [OUTDIR]`) or cell by cell (`# %%`)
# in Jupyter/VS Code. Figures go to OUTDIR (default out/python) when matplotlib is installed.

# %%
import pathlib
import sys

import numpy as np

import voronet

out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/python")

# %% [markdown]
# ## An exact Poisson-Voronoi network
# 20,000 Poisson seeds in the periodic unit cube (the CLI's `--seeds 20000 --periodic`).

# %%
points = voronet.poisson(20_000, 1.0, periodic=True, seed=1)
t = voronet.tessellate(points, 1.0, periodic=True)
s = t.summary
print(f"{s['cells']} cells in {s['elapsed_s']:.2f} s; mean faces {s['mean_faces']:.3f} "
      f"(Poisson-Voronoi: 15.535); var(V/<V>) {s['var_norm_volume']:.4f} (0.1790)")
assert abs(t.volumes.sum() - 1.0) < 1e-12

# %% [markdown]
# ## Void statistics of the cell volumes (Table 3 of the paper)

# %%
st = voronet.volume_statistics(t.volumes)
fit, mle = st["kiang_free_chi2"], st["kiang_mle"]
print(f"Kiang d: chi2 fit {fit['d']:.3f} +- {fit['sigma_d']:.3f}, MLE {mle['d']:.3f} "
      f"(the paper: 2.75)")
print("P(V > 5 <V>) under Kiang d = 2.75:", voronet.volume_law([5.0], "kiang", 2.75, sf=True)[0])

# %% [markdown]
# ## A plane section: the network's lines in z = 0.5

# %%
cut = voronet.plane(t, 0.5)
print(f"{len(cut['a'])} segments, total length {cut['total_length']:.3f}, "
      f"cells' area {cut['total_area']:.12f}")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
except ImportError:
    plt = None

if plt is not None:
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 6))
    net = ~cut["wall"]
    ax.add_collection(LineCollection(np.stack([cut["a"][net], cut["b"][net]], 1), lw=0.4))
    ax.set_xlim(0, 1), ax.set_ylim(0, 1), ax.set_aspect("equal")
    ax.set_title("voronet.plane(t, 0.5)")
    fig.savefig(out / "plane.png", dpi=120)
    print("wrote", out / "plane.png")

# %% [markdown]
# ## Galaxies on the faces, and their pair counts with Corrfunc's call

# %%
gal = voronet.sample_faces(t, 50_000, seed=2)
# Face points are in their face's frame (a periodic face may stick out of the box): wrap them.
x, y, z = (np.mod(gal[c], 1.0) for c in "xyz")
bins = np.geomspace(0.005, 0.1, 11)
dd = voronet.DD(1, 2, bins, x, y, z, periodic=True, boxsize=1.0)
n = len(gal)
rr = n * (n - 1) * 4 / 3 * np.pi * (dd["rmax"] ** 3 - dd["rmin"] ** 3)  # ordered pairs, box 1
for row, xi in zip(dd, dd["npairs"] / rr - 1):
    print(f"r {row['rmin']:.4f}-{row['rmax']:.4f}: DD {row['npairs']:9d}  xi {xi:8.3f}")

# %% [markdown]
# ## Photometry: the maximum of N(z) in the 2dFGRS band of the paper

# %%
print(voronet.photometry_zmax(15.27, 15.65))
