"""voronet: exact 3D Poisson-Voronoi networks as a model of galaxy catalogs, from Python.

numpy in, numpy out. Every computation runs in the Rust library with the GIL released; bad
input raises ValueError (OSError for files) with the message the command-line program prints.
The whole surface is described in docs/python.md.
"""

from __future__ import annotations

import functools
import os
from typing import Any

import numpy as np

from . import _voronet
from ._voronet import __version__

__all__ = [
    "__version__",
    "Tessellation",
    "tessellate",
    "poisson",
    "plane",
    "slice",
    "sphere",
    "arc_points",
    "sample_faces",
    "simulate_2dfgrs",
    "simulate_allsky",
    "simulate_survey",
    "read_catalog",
    "paircount",
    "DD",
    "volume_statistics",
    "void_probabilities",
    "volume_law",
    "photometry_flux",
    "photometry_zmax",
    "photometry_nz",
    "photometry_mle",
    "as_table",
]


def _box(box: Any) -> tuple[float | None, list[float], list[float]]:
    """A box as (side, lo, hi): a side L (the cube [0, L]^3, checked as the CLI's --side) or a
    pair (lo, hi) of 3-vectors (side None)."""
    if np.ndim(box) == 0:
        side = float(box)
        return side, [0.0, 0.0, 0.0], [side, side, side]
    lo, hi = box
    lo = [float(v) for v in np.broadcast_to(np.asarray(lo, dtype=np.float64), (3,))]
    hi = [float(v) for v in np.broadcast_to(np.asarray(hi, dtype=np.float64), (3,))]
    return None, lo, hi


def _points(points: Any, name: str = "points") -> np.ndarray:
    """An (n, 3) C-contiguous float64 view of `points` (no copy when it already is one)."""
    a = np.ascontiguousarray(points, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"invalid {name}: shape {a.shape}, expected (n, 3)")
    return a


def _column(x: Any, name: str) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"invalid {name}: shape {a.shape}, expected (n,)")
    return a


def _threads(threads: Any) -> int | None:
    """A worker count, checked as the CLI's --threads (the range is checked by the library)."""
    if threads is None:
        return None
    if isinstance(threads, bool) or not float(threads).is_integer():
        raise ValueError(f'invalid --threads {threads}: "{threads}" is not a whole number')
    t = int(threads)
    if t < 0:
        raise ValueError(
            f'invalid --threads {t}: "{t}" is negative: a count is a non-negative integer'
        )
    return t


def _structured(columns: dict[str, np.ndarray], names: list[str]) -> np.ndarray:
    """A numpy structured array with the given columns, in order."""
    n = len(columns[names[0]]) if names else 0
    out = np.empty(n, dtype=[(k, columns[k].dtype) for k in names])
    for k in names:
        out[k] = columns[k]
    return out


def as_table(catalog: np.ndarray) -> Any:
    """A structured array as an astropy Table when astropy is installed, else unchanged."""
    try:
        from astropy.table import Table
    except ImportError:
        return catalog
    return Table(catalog)


class Tessellation:
    """The exact Voronoi tessellation of a set of points (the result of `tessellate`).

    Per-cell arrays (index = point index): `volumes`, `centroids` (n, 3), `areas`,
    `face_counts`, `vertex_counts`, `edge_counts`. Neighbours as CSR: `neighbors[k]` for
    k in `neighbor_offsets[i]:neighbor_offsets[i + 1]` are the cells across the faces of cell i
    (walls as -(1 + 2 axis + high)), `neighbor_faces` the matching face indices. Faces (each
    stored once, in its owner's frame): `face_owner`, `face_neighbor`, `face_shift` (periodic
    image of the neighbour), `face_area`, `face_normal`, `face_offset`, and the polygons as
    `face_vertices` (m, 3) with `face_vertex_offsets` (faces + 1). `summary` is the dict
    `voronet tessellate --json` prints.
    """

    def __init__(self, raw: _voronet.RawTessellation, parameters: dict):
        self._raw = raw
        self._parameters = parameters

    @functools.cached_property
    def summary(self) -> dict:
        s = self._raw.summary()
        s["parameters"] = self._parameters
        return s

    @functools.cached_property
    def _cells(self) -> dict:
        return self._raw.cell_arrays()

    @functools.cached_property
    def _neighbors(self) -> dict:
        return self._raw.neighbor_arrays()

    @functools.cached_property
    def _faces(self) -> dict:
        return self._raw.face_arrays()

    @property
    def box(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        lo, hi, _ = self._raw.domain()
        return tuple(lo), tuple(hi)

    @property
    def periodic(self) -> bool:
        return self._raw.domain()[2]

    def __len__(self) -> int:
        return len(self._cells["volumes"])

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"<voronet.Tessellation: {s['cells']} cells, "
            f"{'periodic' if s['periodic'] else 'walled'}, "
            f"{s['faces_stored'] if s['faces_stored'] is not None else 'no'} faces>"
        )

    volumes = property(lambda self: self._cells["volumes"])
    centroids = property(lambda self: self._cells["centroids"])
    areas = property(lambda self: self._cells["areas"])
    face_counts = property(lambda self: self._cells["face_counts"])
    vertex_counts = property(lambda self: self._cells["vertex_counts"])
    edge_counts = property(lambda self: self._cells["edge_counts"])
    neighbor_offsets = property(lambda self: self._neighbors["offsets"])
    neighbors = property(lambda self: self._neighbors["ids"])
    neighbor_faces = property(lambda self: self._neighbors["faces"])
    face_owner = property(lambda self: self._faces["owner"])
    face_neighbor = property(lambda self: self._faces["neighbor"])
    face_shift = property(lambda self: self._faces["shift"])
    face_area = property(lambda self: self._faces["area"])
    face_normal = property(lambda self: self._faces["normal"])
    face_offset = property(lambda self: self._faces["offset"])
    face_vertices = property(lambda self: self._faces["vertices"])
    face_vertex_offsets = property(lambda self: self._faces["vertex_offsets"])

    def cell_neighbors(self, i: int) -> np.ndarray:
        """The neighbours of cell i (walls negative)."""
        o = self.neighbor_offsets
        return self.neighbors[o[i] : o[i + 1]]

    def face_polygon(self, f: int) -> np.ndarray:
        """The polygon of face f, (k, 3), counter-clockwise seen from outside its owner."""
        o = self.face_vertex_offsets
        return self.face_vertices[o[f] : o[f + 1]]


def tessellate(
    points: Any,
    box: Any = 1.0,
    periodic: bool = False,
    faces: bool = True,
    threads: int | None = None,
) -> Tessellation:
    """The exact Voronoi tessellation of `points` ((n, 3), float64; no copy when C-contiguous)
    in `box` (a side L for [0, L]^3, or (lo, hi)), walled or periodic. With faces=False only
    the per-cell records are kept (the CLI's `--stream --cells`). `threads`: worker threads
    (default all cores; the result does not depend on it)."""
    side, lo, hi = _box(box)
    pts = _points(points)
    raw = _voronet.tessellate(pts, side, lo, hi, bool(periodic), bool(faces), _threads(threads))
    params = {"seeds": len(pts), "box": {"lo": lo, "hi": hi}, "periodic": bool(periodic)}
    return Tessellation(raw, params)


def poisson(n: int, box: Any = 1.0, periodic: bool = False, seed: int = 1) -> np.ndarray:
    """The Poisson seeds of `voronet tessellate --seeds n --seed seed` in the box, (n, 3)."""
    if int(n) < 0:
        raise ValueError(f'invalid --seeds {n}: "{n}" is negative: a count is a non-negative integer')
    side, lo, hi = _box(box)
    return _voronet.poisson(int(n), side, lo, hi, bool(periodic), int(seed))


def _observer(observer: Any) -> list[float] | None:
    if observer is None:
        return None
    return [float(v) for v in np.asarray(observer, dtype=np.float64).reshape(3)]


def plane(t: Tessellation, z: float, threads: int | None = None) -> dict:
    """Section by the plane z: segments `a`, `b` ((m, 2) in x, y) with their `face`, `image`
    and `wall` flag; the section's cells (`cell`, `cell_area`, `cell_sides`, `cell_image`);
    `total_length` of the network segments and `total_area` of the cells."""
    return t._raw.plane(float(z), _threads(threads))


def sphere(
    t: Tessellation, radius: float, observer: Any = None, threads: int | None = None
) -> dict:
    """Section by the sphere |x - observer| = radius (observer: the box centre by default):
    arcs centre + rho (cos s e1 + sin s e2), s in [t0, t1], relative to the observer, with
    `face`, `image`, endpoints `a`, `b`, `closed` and `length`. `arc_points` samples them."""
    return t._raw.sphere(float(radius), _observer(observer), _threads(threads))


def arc_points(arcs: dict, n: int = 16) -> np.ndarray:
    """Points along every arc of `sphere(...)`: (arcs, n + 1, 3), relative to the observer."""
    s = np.linspace(0.0, 1.0, n + 1)
    t = arcs["t0"][:, None] + s[None, :] * (arcs["t1"] - arcs["t0"])[:, None]
    rho = arcs["rho"][:, None, None]
    return arcs["centre"][:, None, :] + rho * (
        np.cos(t)[:, :, None] * arcs["e1"][:, None, :]
        + np.sin(t)[:, :, None] * arcs["e2"][:, None, :]
    )


def slice(
    t: Tessellation,
    alpha: float,
    width: float,
    r_min: float,
    r_max: float,
    observer: Any = None,
    points_per_curve: int = 16,
    threads: int | None = None,
) -> dict:
    """The faces inside the paper's two-strip slice (opening `alpha` deg, strips of `width` deg
    centred on azimuths 0 and 180 deg, distances [r_min, r_max] from the observer): `face`,
    `area` inside the slice, and the boundary pieces of each face as polylines: pieces
    `piece_offsets[k]:piece_offsets[k + 1]` of face k, piece j's points
    `points[point_offsets[j]:point_offsets[j + 1]]` (relative to the observer), `piece_kind`
    0 segment, 1 circle, 2 conic."""
    return t._raw.slice(
        float(alpha),
        float(width),
        float(r_min),
        float(r_max),
        _observer(observer),
        int(points_per_curve),
        _threads(threads),
    )


_GALAXY_FIELDS = ["x", "y", "z", "redshift", "lon", "lat", "mag", "face"]


def sample_faces(
    t: Tessellation,
    n: int,
    seed: int = 1,
    sigma: float | None = None,
    observer: Any = None,
    r_min: float = 0.0,
    r_max: float | None = None,
    threads: int | None = None,
) -> np.ndarray:
    """`n` points uniform on the interior faces of the network (or, with `r_max`, on the faces
    inside the shell r_min <= |x - observer| <= r_max), thick faces with `sigma`: a structured
    array (x, y, z, face, image (3,), offset). Positions are in the frame of the face's owner
    cell: in a periodic box a point may lie outside [lo, hi) (wrap with numpy.mod)."""
    c = _voronet.sample_faces(
        t._raw, int(n), int(seed), sigma, _observer(observer), float(r_min), r_max,
        _threads(threads),
    )
    pos = c["pos"]
    out = np.empty(
        len(pos),
        dtype=[("x", "f8"), ("y", "f8"), ("z", "f8"), ("face", "u4"), ("image", "i1", (3,)),
               ("offset", "f8")],
    )
    out["x"], out["y"], out["z"] = pos[:, 0], pos[:, 1], pos[:, 2]
    out["face"], out["image"], out["offset"] = c["face"], c["image"], c["offset"]
    return out


def simulate_2dfgrs(t: Tessellation | None = None, observer: Any = None, **kw: Any) -> tuple:
    """`voronet simulate 2dfgrs`: the paper's two 3 x 75 deg slices on the faces. On `t` about
    `observer` (default: its box centre) when given, else on the paper's network (keywords
    `seeds`, `side`, `amplify`, `seed` as the CLI's flags). Other keywords: `galaxies`,
    `mag_min`, `mag_max`, `band_min`, `band_max`, `z_min`, `z_max`, `alpha`, `strip_width`,
    `shells`, `sigma`, `threads`. Returns (catalog, band, summary): a structured array
    (x, y, z relative to the observer, redshift, lon, lat, mag, face), the indices of the
    galaxies in the band, and the dict of `simulate 2dfgrs --json`."""
    if "threads" in kw:
        kw["threads"] = _threads(kw["threads"])
    cols, band, summary = _voronet.simulate_2dfgrs(
        None if t is None else t._raw, _observer(observer), **kw
    )
    return _structured(cols, _GALAXY_FIELDS), band, summary


def simulate_allsky(like_z: Any, like_b: Any, **kw: Any) -> dict:
    """`voronet simulate allsky`: a catalog like the one of redshifts `like_z` and galactic
    latitudes `like_b` (deg), on the paper's network (keywords `z_max`, `seeds`, `side`,
    `amplify`, `seed`, `shells`, `strip`, `p_radio`, `threads`). Returns a dict: `mix` (with
    the Zone of Avoidance) and `noavoid` catalogs (structured arrays), `radio` (indices into
    `mix`) and `summary` (the dict of `simulate allsky --json`)."""
    if "threads" in kw:
        kw["threads"] = _threads(kw["threads"])
    r = _voronet.simulate_allsky(_column(like_z, "like_z"), _column(like_b, "like_b"), **kw)
    r["mix"] = _structured(r["mix"], _GALAXY_FIELDS)
    r["noavoid"] = _structured(r["noavoid"], _GALAXY_FIELDS)
    return r


def simulate_survey(z: Any, footprint_ra: Any, footprint_dec: Any, **kw: Any) -> dict:
    """`voronet simulate survey`: a mock of a redshift survey with redshifts `z`, whose
    footprint is traced by randoms at (`footprint_ra`, `footprint_dec`) deg (keywords
    `cell_diameter` Mpc/h, `sigma`, `shell_dz`, `mask_rows`, `mask_min_randoms`,
    `edge_completeness`, `seed`, `threads`). Returns {"galaxies": structured array (lon = RA,
    lat = Dec), "summary": the mock's numbers}."""
    if "threads" in kw:
        kw["threads"] = _threads(kw["threads"])
    r = _voronet.simulate_survey(
        _column(z, "z"), _column(footprint_ra, "footprint_ra"),
        _column(footprint_dec, "footprint_dec"), **kw,
    )
    r["galaxies"] = _structured(r["galaxies"], _GALAXY_FIELDS)
    return r


def read_catalog(path: str | os.PathLike, format: str, skip_bad: bool = False) -> np.ndarray:
    """A galaxy catalog file (formats of `voronet catalog`: 2dfgrs, rc3, 2mrs-ned, zcat,
    zcat-randoms, csv) as a structured array (ra, dec, l, b, z, mag, weight; NaN when a
    catalog has no such column)."""
    c = _voronet.read_catalog(os.fspath(path), str(format), bool(skip_bad))
    return _structured(c, ["ra", "dec", "l", "b", "z", "mag", "weight"])


def paircount(
    points: Any,
    edges: Any,
    boxsize: float | None = None,
    weights: Any = None,
    points2: Any = None,
    weights2: Any = None,
    threads: int | None = None,
) -> dict:
    """Exact pair counts of `points` (n, 3) in the separation bins `edges` (every unordered pair
    once; with `points2` every cross pair once), walled or periodic in [0, boxsize]^3 (minimum
    image). Returns {"edges", "counts", "weighted" (sums of w_i w_j), "evaluated"}."""
    return _voronet.paircount(
        _points(points),
        [float(e) for e in np.asarray(edges, dtype=np.float64).ravel()],
        None if boxsize is None else float(boxsize),
        None if weights is None else _column(weights, "weights"),
        None if points2 is None else _points(points2, "points2"),
        None if weights2 is None else _column(weights2, "weights2"),
        _threads(threads),
    )


def _bin_edges(binfile: Any) -> np.ndarray:
    """Corrfunc's binfile: a file of `rmin rmax` lines, or an array of edges."""
    if isinstance(binfile, (str, os.PathLike)):
        try:
            rows = np.atleast_2d(np.loadtxt(os.fspath(binfile), dtype=np.float64))
        except OSError:
            raise
        except ValueError as e:
            raise ValueError(f"{os.fspath(binfile)}: {e}") from None
        if rows.shape[1] != 2 or np.any(rows[1:, 0] != rows[:-1, 1]):
            raise ValueError(
                f"{os.fspath(binfile)}: expected contiguous `rmin rmax` lines"
            )
        return np.concatenate([rows[:, 0], rows[-1:, 1]])
    return np.asarray(binfile, dtype=np.float64).ravel()


def _boxside(boxsize: Any) -> float:
    b = np.asarray(boxsize, dtype=np.float64).ravel()
    if b.size not in (1, 3) or np.any(b != b[0]):
        raise ValueError(
            f"invalid boxsize {boxsize}: periodic counts need a cube (one side length)"
        )
    return float(b[0])


def DD(
    autocorr: int,
    nthreads: int,
    binfile: Any,
    X1: Any,
    Y1: Any,
    Z1: Any,
    weights1: Any = None,
    periodic: bool = True,
    boxsize: Any = None,
    X2: Any = None,
    Y2: Any = None,
    Z2: Any = None,
    weights2: Any = None,
    verbose: bool = False,
    output_ravg: bool = False,
    weight_type: str | None = None,
    **tuning: Any,
) -> np.ndarray:
    """Corrfunc's `Corrfunc.theory.DD` with voronet's exact counter: the same arguments and
    conventions, so `from voronet import DD` replaces `from Corrfunc.theory.DD import DD`.

    A structured array (rmin, rmax, ravg, npairs, weightavg) per bin. As Corrfunc: auto counts
    are ordered pairs (each pair twice) and, when the first bin starts at 0, every point's pair
    with itself is in it; a pair is in [rmin, rmax); `weightavg` is the mean of w_i w_j
    (weight_type "pair_product") and 0 without weights; `periodic` (default True, as Corrfunc)
    needs `boxsize` and points in [0, boxsize]. Not supported: `output_ravg=True` (raises
    ValueError; `ravg` is 0, as Corrfunc's default). Corrfunc's tuning keywords
    (`xbin_refine_factor`, `isa`, ...) are accepted and ignored: they do not change counts."""
    known = {
        "xbin_refine_factor", "ybin_refine_factor", "zbin_refine_factor",
        "max_cells_per_dim", "copy_particles", "enable_min_sep_opt", "c_api_timer", "isa",
    }
    unknown = set(tuning) - known
    if unknown:
        raise TypeError(f"DD() got unexpected keyword arguments {sorted(unknown)}")
    if output_ravg:
        raise ValueError("output_ravg=True is not supported: voronet's counter does not sum r")
    if weight_type not in (None, "pair_product"):
        raise ValueError(f"invalid weight_type {weight_type!r}: only 'pair_product'")
    if autocorr not in (0, 1, True, False):
        raise ValueError(f"invalid autocorr {autocorr!r}: 0 or 1")
    edges = _bin_edges(binfile)
    p1 = np.column_stack([_column(X1, "X1"), _column(Y1, "Y1"), _column(Z1, "Z1")])
    w1 = None if weights1 is None else _column(weights1, "weights1")
    side = None
    if periodic:
        if boxsize is None:
            raise ValueError("periodic=True needs boxsize (the side of the periodic cube)")
        side = _boxside(boxsize)
    if autocorr:
        p2, w2 = None, None
    else:
        if X2 is None or Y2 is None or Z2 is None:
            raise ValueError("autocorr=0 needs X2, Y2 and Z2")
        p2 = np.column_stack([_column(X2, "X2"), _column(Y2, "Y2"), _column(Z2, "Z2")])
        w2 = None if weights2 is None else _column(weights2, "weights2")
        if (w1 is None) != (w2 is None):
            # Corrfunc uses weight 1 for the side without weights.
            if w1 is None:
                w1 = np.ones(len(p1))
            else:
                w2 = np.ones(len(p2))
    c = paircount(p1, edges, side, w1, p2, w2, threads=_threads(nthreads))
    npairs = c["counts"].astype(np.uint64)
    wsum = c["weighted"].astype(np.float64)
    if autocorr:
        npairs = 2 * npairs
        wsum = 2 * wsum
        if edges[0] == 0.0:
            npairs[0] += len(p1)
            wsum[0] += float(np.sum(w1 * w1)) if w1 is not None else float(len(p1))
    out = np.zeros(
        len(npairs),
        dtype=[("rmin", "f8"), ("rmax", "f8"), ("ravg", "f8"), ("npairs", "u8"),
               ("weightavg", "f8")],
    )
    out["rmin"], out["rmax"], out["npairs"] = edges[:-1], edges[1:], npairs
    if w1 is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            out["weightavg"] = np.where(npairs > 0, wsum / np.maximum(npairs, 1), 0.0)
    return out


def volume_statistics(volumes: Any, nbin: int = 40) -> dict:
    """`voronet volumes`: Table 3's statistics of cell volumes (normalised, Kiang fits by chi^2
    and MLE, chi^2 of Kiang and Ferenc-Neda at d = 3) as the library's record (`cells`, `nbin`,
    `moments`, `kiang_free_chi2`, `kiang_mle`, `kiang_d3`, `fn_d3`, `kiang_d275`; each fit with
    `d`, `sigma_d`, `chi2`), and the histogram (`edges`, `counts`, `density`) and the
    `normalised` volumes."""
    return _voronet.volume_statistics(_column(volumes, "volumes"), int(nbin))


def void_probabilities(ratio: float, kiang_d: float = 2.75) -> dict:
    """`voronet voids`: pdf and P(X > x) of a void `ratio` times the mean volume, FN (d = 3)
    and Kiang (d = kiang_d): {"ratio", "kiang_d", "as_volume": values at x = ratio,
    "as_diameter": at x = ratio^3}, each with x, pdf_fn, pdf_kiang, sf_fn, sf_kiang and their
    log10_* (the library's record; the paper quotes the pdf at x = ratio)."""
    return _voronet.void_probabilities(float(ratio), float(kiang_d))


def volume_law(x: Any, law: str = "kiang", d: float = 3.0, sf: bool = False) -> np.ndarray:
    """The pdf (sf=True: P(X > x)) of the normalised-volume law "kiang" or "ferenc-neda"
    with parameter d at `x`."""
    x = np.asarray(x, dtype=np.float64)
    y = _voronet.volume_law(np.ascontiguousarray(x.ravel()), str(law), float(d), bool(sf))
    return y.reshape(x.shape)


def photometry_flux(mag: float, **kw: Any) -> dict:
    """`voronet photometry flux`: flux of magnitude `mag`, z_crit and z_pos-max of the
    Schechter and M-L luminosity functions (keywords h0, h, msun)."""
    return _voronet.photometry_flux(float(mag), **kw)


def photometry_zmax(mag_min: float, mag_max: float, **kw: Any) -> dict:
    """`voronet photometry zmax`: the maximum of N(z) of a magnitude band, both laws."""
    return _voronet.photometry_zmax(float(mag_min), float(mag_max), **kw)


def photometry_nz(z: Any, mag_min: float, mag_max: float, **kw: Any) -> dict:
    """`voronet photometry nz`: N(z) [sr^-1] of a magnitude band at redshifts `z`, both laws:
    {"n_schechter": array, "n_ml": array}."""
    return _voronet.photometry_nz(_column(np.ravel(z), "z"), float(mag_min), float(mag_max), **kw)


def photometry_mle(z: Any, **kw: Any) -> dict:
    """Maximum-likelihood z_crit and z_pos-max of a redshift sample (corrected and the paper's
    formula), both laws (as `voronet photometry mle`)."""
    return _voronet.photometry_mle(_column(z, "z"), **kw)
