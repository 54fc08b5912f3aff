"""Plane, sphere and slice sections: exact invariants of the geometry."""

import numpy as np

import voronet


def _tess(periodic=False):
    return voronet.tessellate(voronet.poisson(2000, 2.0, periodic=periodic, seed=21), 2.0,
                              periodic=periodic)


def test_plane_section_tiles_the_cross_section():
    for periodic in (False, True):
        t = _tess(periodic)
        s = voronet.plane(t, 0.73)
        # The section's cells tile the box's cross-section 2 x 2 (rounding: 1e-12).
        assert abs(s["total_area"] / 4.0 - 1) < 1e-12
        # Network length = sum of the non-wall segments.
        a, b = s["a"], s["b"]
        lengths = np.hypot(*(b - a).T)
        assert abs(lengths[~s["wall"]].sum() - s["total_length"]) < 1e-12 * s["total_length"]
        # Every segment is the cut of its face by z = 0.73: its endpoints lie on the face's
        # plane (1e-12 of the box size), in the owner's frame.
        for k in range(0, len(a), max(1, len(a) // 50)):
            f = s["face"][k]
            for p in (a[k], b[k]):
                x = np.array([p[0], p[1], 0.73]) - 2.0 * s["image"][k]
                assert abs(x @ t.face_normal[f] - t.face_offset[f]) < 1e-12 * 2.0 + 1e-12


def test_sphere_arcs_lie_on_the_sphere_and_on_their_faces():
    t = _tess()
    r = 0.6
    arcs = voronet.sphere(t, r)
    assert np.allclose(arcs["observer"], [1.0, 1.0, 1.0])
    pts = voronet.arc_points(arcs, 8)
    dist = np.linalg.norm(pts, axis=2)
    assert np.max(np.abs(dist - r)) < 1e-12
    x = pts + np.asarray(arcs["observer"])
    n = t.face_normal[arcs["face"]]
    off = t.face_offset[arcs["face"]]
    assert np.max(np.abs(np.einsum("akj,aj->ak", x, n) - off[:, None])) < 1e-12
    np.testing.assert_allclose(arcs["length"], arcs["rho"] * (arcs["t1"] - arcs["t0"]),
                               rtol=1e-14)


def test_slice_pieces_stay_in_the_slice():
    t = _tess()
    alpha, width, r0, r1 = 10.0, 60.0, 0.1, 0.9
    s = voronet.slice(t, alpha, width, r0, r1)
    assert len(s["face"]) > 0 and np.all(s["area"] > 0)
    p = s["points"]
    r = np.linalg.norm(p, axis=1)
    assert r.min() > r0 * (1 - 1e-9) and r.max() < r1 * (1 + 1e-9)
    lat = np.degrees(np.arcsin(p[:, 2] / r))
    assert np.max(np.abs(lat)) < alpha / 2 + 1e-7
    lon = np.degrees(np.arctan2(p[:, 1], p[:, 0]))
    off = np.minimum(np.abs(lon), 180 - np.abs(lon))  # distance to azimuth 0 or 180
    assert off.max() < width / 2 + 1e-7
    assert s["piece_offsets"][-1] == len(s["piece_kind"])
    assert s["point_offsets"][-1] == len(p)
