"""The face sampler and the simulated catalogs against the CLI on the same parameters."""

import json

import numpy as np

import voronet


def _timing(k):
    return k.endswith("_s") or k in ("outputs", "parameters", "threads", "elapsed_s")


def test_sampled_points_lie_on_their_faces():
    t = voronet.tessellate(voronet.poisson(1000, seed=31))
    pts = voronet.sample_faces(t, 5000, seed=2)
    assert len(pts) == 5000
    x = np.column_stack([pts["x"], pts["y"], pts["z"]])
    f = pts["face"]
    # On the plane of the face (1e-12: the plane test of the library's doc example).
    assert np.max(np.abs(np.einsum("ij,ij->i", x, t.face_normal[f]) - t.face_offset[f])) < 1e-12
    assert np.all(t.face_neighbor[f] >= 0)  # interior faces only
    # Faces are drawn by area: the mean count per unit area is uniform. Chi-square of the
    # counts on the 20 largest faces against n a_f / A (5 sigma of a 19-dof chi-square).
    interior = t.face_neighbor >= 0
    area = t.face_area * interior
    big = np.argsort(area)[-20:]
    expected = 5000 * area[big] / area.sum()
    observed = np.bincount(f, minlength=len(area))[big]
    chi2 = np.sum((observed - expected) ** 2 / expected)
    assert chi2 < 19 + 5 * np.sqrt(2 * 19)
    shell = voronet.sample_faces(t, 2000, seed=3, r_min=0.1, r_max=0.4)
    r = np.linalg.norm(np.column_stack([shell["x"], shell["y"], shell["z"]]) - 0.5, axis=1)
    assert r.min() >= 0.1 * (1 - 1e-12) and r.max() <= 0.4 * (1 + 1e-12)


def test_2dfgrs_equals_the_cli(cli, tmp_path):
    flags = dict(seeds=3000, side=20000.0, galaxies=2000, z_max=0.03, seed=4)
    ref = cli.json("simulate", "2dfgrs", "--seeds", 3000, "--side", 20000, "--galaxies", 2000,
                   "--z-max", 0.03, "--seed", 4, "--out", tmp_path / "d", "--json")
    cat, band, summary = voronet.simulate_2dfgrs(**flags)
    for k, v in ref.items():
        if not _timing(k):
            assert summary[k] == v, k
    rows = [l for l in (tmp_path / "d" / "catalog.csv").read_text().splitlines()
            if not l.startswith("#")]
    head = rows[0].split(",")
    table = np.array([[float(x) for x in r.split(",")] for r in rows[1:]])
    col = {h: table[:, i] for i, h in enumerate(head)}
    assert len(cat) == len(table) == 2000
    np.testing.assert_array_equal(col["z"], cat["redshift"])
    np.testing.assert_array_equal(col["mag"], cat["mag"])
    np.testing.assert_array_equal(col["tag"], cat["face"])
    np.testing.assert_array_equal(col["ra"], cat["lon"])
    np.testing.assert_array_equal(col["dec"], cat["lat"])
    assert len(band) == ref["band_galaxies"]
    m = cat["mag"][band]
    assert np.all((m >= 15.02) & (m <= 15.31))


def test_allsky_equals_the_cli(cli, tmp_path):
    rng = np.random.default_rng(7)
    like = tmp_path / "like.csv"
    n = 300
    ra, dec, z = rng.uniform(0, 360, n), np.degrees(np.arcsin(rng.uniform(-1, 1, n))), \
        rng.uniform(0.002, 0.035, n)
    like.write_text("ra,dec,z\n" + "".join(f"{a!r},{d!r},{c!r}\n" for a, d, c in
                                         zip(ra.tolist(), dec.tolist(), z.tolist())))
    ref = cli.json("simulate", "allsky", "--like", like, "--format", "csv", "--seeds", 3000,
                   "--side", 25000, "--out", tmp_path / "d", "--json")
    c = voronet.read_catalog(like, "csv")
    r = voronet.simulate_allsky(c["z"], c["b"], seeds=3000, side=25000.0)
    for k, v in ref.items():
        if not _timing(k) and k != "like":
            assert r["summary"][k] == v, k
    assert len(r["mix"]) == ref["galaxies"]
    assert len(r["noavoid"]) == ref["noavoid_galaxies"]
    assert len(r["radio"]) == ref["radio"]


def test_survey_mock_equals_the_cli(cli, tmp_path):
    rng = np.random.default_rng(8)
    zc, fp = tmp_path / "zc.csv", tmp_path / "fp.csv"
    ra, dec, z = rng.uniform(150, 200, 400), rng.uniform(0, 30, 400), rng.uniform(0.005, 0.03, 400)
    zc.write_text("ra,dec,z\n" + "".join(f"{a!r},{d!r},{c!r}\n" for a, d, c in
                                       zip(ra.tolist(), dec.tolist(), z.tolist())))
    fra, fdec = rng.uniform(150, 200, 5000), rng.uniform(0, 30, 5000)
    fp.write_text("ra,dec\n" + "".join(f"{a!r},{d!r}\n" for a, d in zip(fra.tolist(), fdec.tolist())))
    ref = cli.json("simulate", "survey", "--like", zc, "--format", "csv", "--footprint", fp,
                   "--footprint-format", "csv", "--out", tmp_path / "d", "--json")
    data, foot = voronet.read_catalog(zc, "csv"), voronet.read_catalog(fp, "csv")
    m = voronet.simulate_survey(data["z"], foot["ra"], foot["dec"])
    s = m["summary"]
    for k in ("galaxies", "like_galaxies", "like_z_median", "sky_fraction", "z_median"):
        assert s["stats"][k] == ref[k], k
    for k in ("seeds", "face_area", "pieces", "half_side", "mask_edge_fraction"):
        assert s[k] == ref[k], k
    for k in ("z_min", "z_ave", "z_max"):
        assert s["z_stats"][k] == ref[k], k
    assert len(m["galaxies"]) == ref["galaxies"]


def test_catalogs_become_astropy_tables_only_when_astropy_is_installed():
    t = voronet.tessellate(voronet.poisson(2000, 1000.0, seed=5), 1000.0)
    cat, band, _ = voronet.simulate_2dfgrs(t, galaxies=300, z_max=0.0015, z_min=0.0002,
                                           shells=10)
    assert len(cat) == 300 and cat.dtype.names == ("x", "y", "z", "redshift", "lon", "lat",
                                                   "mag", "face")
    # Distances are c z in the network's units (km/s): |x| = 299792.458 z to 1e-12.
    r = np.sqrt(cat["x"] ** 2 + cat["y"] ** 2 + cat["z"] ** 2)
    np.testing.assert_allclose(r, 299_792.458 * cat["redshift"], rtol=1e-12)
    tab = voronet.as_table(cat)
    try:
        import astropy  # noqa: F401
    except ImportError:
        assert tab is cat
    else:
        assert list(tab.colnames) == list(cat.dtype.names) and len(tab) == 300
