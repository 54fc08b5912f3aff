"""voronet.DD against Corrfunc.theory.DD (same call, same field names) and a brute force."""

import numpy as np
import pytest
from Corrfunc.theory.DD import DD as corrfunc_DD

import voronet

FIELDS = ["rmin", "rmax", "ravg", "npairs", "weightavg"]


def _points(n, L, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(0, L, size=(3, n))


def _same(ours, theirs, weighted=False):
    assert ours.dtype.names == theirs.dtype.names == tuple(FIELDS)
    np.testing.assert_array_equal(ours["rmin"], theirs["rmin"])
    np.testing.assert_array_equal(ours["rmax"], theirs["rmax"])
    # Counts are exact in both (a pair is in [rmin, rmax) in both conventions).
    np.testing.assert_array_equal(ours["npairs"], theirs["npairs"])
    if weighted:
        # Sums of w_i w_j in a different order: 1e-12 relative.
        np.testing.assert_allclose(ours["weightavg"], theirs["weightavg"], rtol=1e-12)
    else:
        np.testing.assert_array_equal(ours["weightavg"], theirs["weightavg"])


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("first_edge", [0.0, 0.5])
def test_auto_counts_equal_corrfunc(periodic, first_edge):
    L = 50.0
    x, y, z = _points(20_000, L, 1)
    bins = np.concatenate([[first_edge], np.geomspace(1.0, 20.0, 12)])
    kw = dict(periodic=periodic, boxsize=L)
    _same(voronet.DD(1, 2, bins, x, y, z, **kw), corrfunc_DD(1, 2, bins, x, y, z, **kw))


def test_weighted_and_cross_counts_equal_corrfunc():
    L = 40.0
    x, y, z = _points(8000, L, 2)
    x2, y2, z2 = _points(5000, L, 3)
    rng = np.random.default_rng(4)
    w1, w2 = rng.uniform(0.5, 2.0, 8000), rng.uniform(0.5, 2.0, 5000)
    bins = np.linspace(0.0, 15.0, 16)
    for periodic in (False, True):
        kw = dict(periodic=periodic, boxsize=L, weight_type="pair_product")
        _same(
            voronet.DD(1, 2, bins, x, y, z, weights1=w1, **kw),
            corrfunc_DD(1, 2, bins, x, y, z, weights1=w1, **kw),
            weighted=True,
        )
        cross = dict(X2=x2, Y2=y2, Z2=z2, **kw)
        _same(
            voronet.DD(0, 2, bins, x, y, z, weights1=w1, weights2=w2, **cross),
            corrfunc_DD(0, 2, bins, x, y, z, weights1=w1, weights2=w2, **cross),
            weighted=True,
        )
        cross = dict(X2=x2, Y2=y2, Z2=z2, periodic=periodic, boxsize=L)
        _same(voronet.DD(0, 2, bins, x, y, z, **cross), corrfunc_DD(0, 2, bins, x, y, z, **cross))


def test_binfile_as_file(tmp_path):
    L = 10.0
    x, y, z = _points(2000, L, 5)
    edges = np.linspace(0.1, 3.0, 8)
    f = tmp_path / "bins.txt"
    f.write_text("".join(f"{float(a)!r} {float(b)!r}\n" for a, b in zip(edges[:-1], edges[1:])))
    _same(voronet.DD(1, 1, str(f), x, y, z, periodic=False),
          corrfunc_DD(1, 1, str(f), x, y, z, periodic=False))


def test_paircount_against_brute_force():
    # Unordered pairs, every one once: O(N^2) numpy reference on 600 walled points.
    rng = np.random.default_rng(6)
    p = rng.uniform(0, 1, size=(600, 3))
    edges = np.array([0.0, 0.05, 0.1, 0.2, 0.4])
    c = voronet.paircount(p, edges)
    d = p[:, None, :] - p[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", d, d)[np.triu_indices(600, 1)]
    ref = np.histogram(r2, edges**2)[0]
    np.testing.assert_array_equal(c["counts"], ref)
    np.testing.assert_array_equal(c["weighted"], ref.astype(float))
