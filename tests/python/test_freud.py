"""Volumes and neighbour sets against freud (voro++) on 10^4 periodic Poisson points."""

import numpy as np
import pytest

import voronet

import freud


def test_volumes_and_neighbours_against_freud():
    L = 1.0
    # freud computes in single precision from float32 positions: give both the same seeds.
    pts = voronet.poisson(10_000, L, periodic=True, seed=7).astype(np.float32).astype(np.float64)
    t = voronet.tessellate(pts, L, periodic=True)
    v = freud.locality.Voronoi()
    v.compute((freud.box.Box.cube(L), pts - L / 2))  # freud's box is [-L/2, L/2)^3
    # Volumes: freud works in float32 (measured worst relative difference 3.6e-6).
    np.testing.assert_allclose(v.volumes, t.volumes, rtol=1e-5)
    assert abs(np.sum(v.volumes) - 1.0) < 1e-6
    nl = v.nlist
    theirs = {}
    for i, j, a in zip(nl.query_point_indices, nl.point_indices, nl.weights):
        theirs[(int(i), int(j))] = theirs.get((int(i), int(j)), 0.0) + float(a)
    ours = {}
    for i in range(len(t)):
        for k in range(t.neighbor_offsets[i], t.neighbor_offsets[i + 1]):
            key = (i, int(t.neighbors[k]))
            ours[key] = ours.get(key, 0.0) + t.face_area[t.neighbor_faces[k]]
    # Every neighbour pair freud reports is ours, with the same face area (float32 areas:
    # measured worst relative difference 2.6e-4 on the smallest faces).
    missing = set(theirs) - set(ours)
    assert not missing, sorted(missing)[:10]
    for key, a in theirs.items():
        assert abs(a - ours[key]) <= 1e-3 * ours[key] + 1e-9, key
    # freud 3.4's neighbour list leaves out some faces (~7% of the pairs here, some of area
    # 5x the mean: its per-cell weights do not sum to the cell's surface). Each pair only we
    # report is checked by brute force: the centroid of the face is equidistant from the two
    # seeds and strictly closer to them than to any other seed (minimum image).
    extra = [key for key in ours if key not in theirs]
    assert len(extra) < 0.1 * len(ours)
    centroid = {}
    for i, j in extra:
        for k in range(t.neighbor_offsets[i], t.neighbor_offsets[i + 1]):
            if t.neighbors[k] == j:
                f = t.neighbor_faces[k]
                c = t.face_polygon(f).mean(axis=0)
                d = pts - c
                d -= np.round(d / L) * L
                r = np.sqrt(np.einsum("ij,ij->i", d, d))
                order = np.argsort(r)
                assert {int(order[0]), int(order[1])} == {i, j}, (i, j, order[:3])
                assert abs(r[i] - r[j]) < 1e-12
                assert r[order[2]] > r[order[1]] * (1 + 1e-9)
