"""voronet.tessellate against the CLI on the same seeds, and the tessellation's invariants."""

import numpy as np
import pytest

import voronet

# Summary keys that are deterministic functions of the seeds (not timings or memory).
EXACT_KEYS = [
    "cells", "box_volume", "total_volume", "mean_faces", "var_faces", "mean_volume",
    "var_norm_volume", "mean_area", "mean_vertices", "mean_clips", "faces_stored",
    "periodic",
]


@pytest.mark.parametrize("periodic", [False, True])
def test_summary_and_cells_equal_the_cli(cli, tmp_path, periodic):
    # Same seeds (--seeds 3000 --seed 5 is voronet.poisson(3000, seed=5)) and the same library
    # code: every deterministic summary value and every cell record must be identical.
    flags = ["--seeds", 3000, "--seed", 5, "--side", 2.0] + (["--periodic"] if periodic else [])
    cells_csv = tmp_path / "cells.csv"
    ref = cli.json("tessellate", *flags, "--json", "--cells", cells_csv)
    pts = voronet.poisson(3000, 2.0, periodic=periodic, seed=5)
    t = voronet.tessellate(pts, 2.0, periodic=periodic)
    for k in EXACT_KEYS:
        assert t.summary[k] == ref[k], k
    lines = [l for l in cells_csv.read_text().splitlines() if not l.startswith("#")][1:]
    rows = np.array([[float(x) for x in l.split(",")] for l in lines])
    rows = rows[np.argsort(rows[:, 0])]
    np.testing.assert_array_equal(rows[:, 1:4], pts)  # the CLI's seeds: written with {:e}
    np.testing.assert_array_equal(rows[:, 4], t.volumes)
    np.testing.assert_array_equal(rows[:, 5:8], t.centroids)
    np.testing.assert_array_equal(rows[:, 8], t.areas)
    np.testing.assert_array_equal(rows[:, 9], t.face_counts)
    np.testing.assert_array_equal(rows[:, 10], t.vertex_counts)
    np.testing.assert_array_equal(rows[:, 11], t.edge_counts)


def test_faces_equal_the_cli_faces_csv(cli, tmp_path):
    faces_csv = tmp_path / "faces.csv"
    cli.run("tessellate", "--seeds", 500, "--seed", 2, "--periodic", "--faces", faces_csv)
    t = voronet.tessellate(voronet.poisson(500, periodic=True, seed=2), periodic=True)
    lines = [l for l in faces_csv.read_text().splitlines() if not l.startswith("#")][1:]
    assert len(lines) == len(t.face_area) == t.summary["faces_stored"]
    for k in (0, len(lines) // 2, len(lines) - 1):
        f = lines[k].split(",")
        assert int(f[1]) == t.face_owner[k] and int(f[2]) == t.face_neighbor[k]
        assert [int(x) for x in f[3:6]] == t.face_shift[k].tolist()
        assert float(f[6]) == t.face_area[k]
        verts = np.array([[float(c) for c in v.split(";")] for v in f[12].split("|")])
        np.testing.assert_array_equal(verts, t.face_polygon(k))


@pytest.mark.parametrize("periodic", [False, True])
def test_invariants(periodic):
    side = 3.0
    t = voronet.tessellate(voronet.poisson(2000, side, periodic=periodic, seed=9), side,
                           periodic=periodic)
    n = len(t)
    # The cells tile the box: volumes sum to its volume (rounding: 1e-12 relative).
    assert abs(t.volumes.sum() / side**3 - 1) < 1e-12
    # CSR layout: one neighbour per face of each cell.
    assert t.neighbor_offsets[0] == 0 and t.neighbor_offsets[-1] == t.face_counts.sum()
    np.testing.assert_array_equal(np.diff(t.neighbor_offsets), t.face_counts)
    # Each cell's surface is the sum of its faces' areas (1e-12 relative: the same polygons).
    per_cell = np.add.reduceat(t.face_area[t.neighbor_faces], t.neighbor_offsets[:-1])
    np.testing.assert_allclose(per_cell, t.areas, rtol=1e-12)
    # Neighbourhood is symmetric: j in N(i) iff i in N(j) (walls excepted).
    pairs = set()
    for i in range(n):
        for j in t.cell_neighbors(i):
            if j >= 0:
                pairs.add((i, int(j)))
    assert all((j, i) in pairs for i, j in pairs)
    # Walls appear only in walled boxes, and there they carry the box's surface 6 side^2.
    walls = t.face_neighbor < 0
    if periodic:
        assert not walls.any()
    else:
        assert abs(t.face_area[walls].sum() / (6 * side**2) - 1) < 1e-12
    # Every vertex of a face lies on the face's plane (1e-12 of the box size).
    owner_of_vertex = np.repeat(np.arange(len(t.face_area)), np.diff(t.face_vertex_offsets))
    d = np.einsum("ij,ij->i", t.face_vertices, t.face_normal[owner_of_vertex])
    assert np.max(np.abs(d - t.face_offset[owner_of_vertex])) < 1e-12 * side


def test_faces_false_keeps_the_same_cells():
    pts = voronet.poisson(1500, seed=4)
    full = voronet.tessellate(pts)
    stream = voronet.tessellate(pts, faces=False)
    np.testing.assert_array_equal(full.volumes, stream.volumes)
    np.testing.assert_array_equal(full.centroids, stream.centroids)
    assert stream.summary["faces_stored"] is None and stream.summary["stream"]
    with pytest.raises(ValueError, match="faces=False"):
        stream.neighbors


def test_layouts_and_dtypes_give_the_same_result():
    pts = voronet.poisson(800, seed=3)
    ref = voronet.tessellate(pts).volumes
    # Fortran order, a list and float32 input are converted (the last changes the seeds).
    np.testing.assert_array_equal(voronet.tessellate(np.asfortranarray(pts)).volumes, ref)
    np.testing.assert_array_equal(voronet.tessellate(pts.tolist()).volumes, ref)
    p32 = pts.astype(np.float32)
    np.testing.assert_array_equal(
        voronet.tessellate(p32).volumes, voronet.tessellate(p32.astype(np.float64)).volumes
    )


def test_general_box():
    lo, hi = (-1.0, 2.0, 0.5), (1.0, 3.0, 4.5)
    rng = np.random.default_rng(1)
    pts = rng.uniform(lo, hi, size=(1000, 3))
    t = voronet.tessellate(pts, (lo, hi), periodic=True)
    assert abs(t.volumes.sum() / 8.0 - 1) < 1e-12
    assert t.box == (lo, hi) and t.periodic
