"""Results do not depend on the number of threads (fixed work units, ordered merges)."""

import numpy as np

import voronet


def test_tessellation_is_thread_independent():
    pts = voronet.poisson(20_000, periodic=True, seed=11)
    one = voronet.tessellate(pts, periodic=True, threads=1)
    two = voronet.tessellate(pts, periodic=True, threads=2)
    assert one.summary["threads"] == 1 and two.summary["threads"] == 2
    for name in ("volumes", "centroids", "areas", "neighbors", "neighbor_offsets",
                 "face_vertices", "face_area", "face_owner"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name), err_msg=name)


def test_sampling_and_pair_counts_are_thread_independent():
    t = voronet.tessellate(voronet.poisson(3000, seed=12))
    a = voronet.sample_faces(t, 20_000, seed=3, threads=1)
    b = voronet.sample_faces(t, 20_000, seed=3, threads=2)
    np.testing.assert_array_equal(a, b)
    x, y, z = np.random.default_rng(5).uniform(0, 1, size=(3, 30_000))
    bins = np.linspace(0.0, 0.2, 21)
    w = np.random.default_rng(6).uniform(0.5, 1.5, 30_000)
    np.testing.assert_array_equal(
        voronet.DD(1, 1, bins, x, y, z, weights1=w, periodic=True, boxsize=1.0),
        voronet.DD(1, 2, bins, x, y, z, weights1=w, periodic=True, boxsize=1.0),
    )
