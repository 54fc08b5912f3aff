"""Void statistics and photometry against the CLI's JSON on the same inputs."""

import numpy as np

import voronet


def _get(d, path):
    for k in path.split("."):
        d = d[k]
    return d


# `voronet volumes --json` key -> the library record's path.
VOLUMES = {
    "cells": "cells", "nbin": "nbin",
    "kiang_d_chi2": "kiang_free_chi2.d", "kiang_d_chi2_sigma": "kiang_free_chi2.sigma_d",
    "kiang_d_mle": "kiang_mle.d", "kiang_d_mle_sigma": "kiang_mle.sigma_d",
    "chi2_kiang_free": "kiang_free_chi2.chi2.chi2", "chi2_kiang_mle": "kiang_mle.chi2.chi2",
    "chi2_kiang_d3": "kiang_d3.chi2", "chi2_fn_d3": "fn_d3.chi2",
    "dof_kiang_free": "kiang_free_chi2.chi2.dof", "dof_fixed": "fn_d3.dof",
    "log10_p_kiang_free": "kiang_free_chi2.chi2.log10_p_value",
    "log10_p_kiang_d3": "kiang_d3.log10_p_value", "log10_p_fn_d3": "fn_d3.log10_p_value",
    "mean": "moments.mean", "variance": "moments.variance",
    "variance_error": "moments.variance_error", "shape_moments": "moments.shape_moments",
}


def test_volume_statistics_equal_the_cli(cli):
    ref = cli.json("volumes", "--seeds", 5000, "--seed", 3, "--periodic", "--json")
    t = voronet.tessellate(voronet.poisson(5000, periodic=True, seed=3), periodic=True,
                           faces=False)
    st = voronet.volume_statistics(t.volumes)
    assert set(ref) - set(VOLUMES) == {"selection", "lattice", "parameters"}
    for k, path in VOLUMES.items():
        assert _get(st, path) == ref[k], k
    assert st["counts"].sum() == 5000 and len(st["edges"]) == 41
    assert abs(np.mean(st["normalised"]) - 1) < 1e-12


def test_void_probabilities_equal_the_cli(cli):
    ref = cli.json("voids", "--ratio", 11.111111111111111, "--kiang-d", 2.75, "--json")
    p = voronet.void_probabilities(11.111111111111111, 2.75)
    assert p["ratio"] == ref["ratio"] and p["kiang_d"] == ref["kiang_d"]
    checked = {"ratio", "kiang_d", "note", "fn_d"}
    for side, reading in (("as_volume", "volume"), ("as_diameter", "diameter")):
        assert p[side]["x"] == ref[f"x_{reading}"]
        checked.add(f"x_{reading}")
        for law in ("fn", "kiang"):
            for q in ("sf", "log10_sf"):
                assert p[side][f"{q}_{law}"] == ref[f"{q}_{law}_{reading}"]
                checked.add(f"{q}_{law}_{reading}")
            if side == "as_volume":  # the CLI quotes the pdf at x = ratio
                for q in ("pdf", "log10_pdf"):
                    assert p[side][f"{q}_{law}"] == ref[f"{q}_{law}"]
                    checked.add(f"{q}_{law}")
    assert checked == set(ref)


def test_volume_laws_are_normalised_and_match_the_cli():
    x = np.linspace(1e-9, 30.0, 300_001)
    for law in ("kiang", "ferenc-neda"):
        pdf = voronet.volume_law(x, law, 3.0)
        # Normalised with mean 1 (trapezoid rule on a fine grid: 1e-6).
        assert abs(np.trapezoid(pdf, x) - 1) < 1e-6
        assert abs(np.trapezoid(x * pdf, x) - 1) < 1e-6
        # sf = 1 - cdf: P(X > x) at x = 1 against the integral of the pdf beyond 1.
        sf = voronet.volume_law(np.array([1.0]), law, 3.0, sf=True)[0]
        m = x >= 1.0
        assert abs(np.trapezoid(pdf[m], x[m]) - sf) < 1e-6
    p = voronet.void_probabilities(2.0, 2.75)
    assert voronet.volume_law(np.array([2.0]), "kiang", 2.75)[0] == p["as_volume"]["pdf_kiang"]
    assert voronet.volume_law(np.array([2.0]), "ferenc-neda", 3.0)[0] == p["as_volume"]["pdf_fn"]


def test_photometry_equals_the_cli(cli, tmp_path):
    ref = cli.json("photometry", "flux", "--mag", 15.65, "--json")
    assert voronet.photometry_flux(15.65) == ref
    ref = cli.json("photometry", "zmax", "--mag-min", 15.27, "--mag-max", 15.65, "--json")
    assert voronet.photometry_zmax(15.27, 15.65) == ref
    ref = cli.json("photometry", "nz", "--mag-min", 15.27, "--mag-max", 15.65, "--json")
    z = np.array([r["z"] for r in ref["rows"]])
    n = voronet.photometry_nz(z, 15.27, 15.65)
    np.testing.assert_array_equal(n["n_schechter"], [r["n_schechter"] for r in ref["rows"]])
    np.testing.assert_array_equal(n["n_ml"], [r["n_ml"] for r in ref["rows"]])
    ref = cli.json("photometry", "flux", "--mag", 15.0, "--h0", 70, "--json")
    assert voronet.photometry_flux(15.0, h0=70.0) == ref
