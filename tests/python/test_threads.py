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


def test_the_gil_is_released_during_computation():
    # While one Python thread tessellates, another keeps running Python code: it ticks
    # throughout the call (with the GIL held it could not tick at all between the call's start
    # and end).
    import threading
    import time

    pts = voronet.poisson(60_000, periodic=True, seed=13)
    span = {}

    def work():
        span["start"] = time.perf_counter()
        voronet.tessellate(pts, periodic=True, threads=1)
        span["end"] = time.perf_counter()

    th = threading.Thread(target=work)
    ticks = []
    th.start()
    while th.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    th.join()
    assert span["end"] - span["start"] > 0.3, "the call is too short to show anything"
    inside = [x for x in ticks if span["start"] + 0.1 < x < span["end"] - 0.1]
    assert len(inside) > 50, (len(inside), span)
