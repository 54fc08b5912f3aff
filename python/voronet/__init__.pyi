from os import PathLike
from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Box = float | tuple[ArrayLike, ArrayLike]

class Tessellation:
    summary: dict[str, Any]
    volumes: npt.NDArray[np.float64]
    centroids: npt.NDArray[np.float64]
    areas: npt.NDArray[np.float64]
    face_counts: npt.NDArray[np.uint32]
    vertex_counts: npt.NDArray[np.uint32]
    edge_counts: npt.NDArray[np.uint32]
    neighbor_offsets: npt.NDArray[np.int64]
    neighbors: npt.NDArray[np.int64]
    neighbor_faces: npt.NDArray[np.int64]
    face_owner: npt.NDArray[np.uint32]
    face_neighbor: npt.NDArray[np.int64]
    face_shift: npt.NDArray[np.int8]
    face_area: npt.NDArray[np.float64]
    face_normal: npt.NDArray[np.float64]
    face_offset: npt.NDArray[np.float64]
    face_vertices: npt.NDArray[np.float64]
    face_vertex_offsets: npt.NDArray[np.int64]
    @property
    def box(self) -> tuple[tuple[float, ...], tuple[float, ...]]: ...
    @property
    def periodic(self) -> bool: ...
    def __len__(self) -> int: ...
    def cell_neighbors(self, i: int) -> npt.NDArray[np.int64]: ...
    def face_polygon(self, f: int) -> npt.NDArray[np.float64]: ...

def tessellate(
    points: ArrayLike,
    box: Box = 1.0,
    periodic: bool = False,
    faces: bool = True,
    threads: int | None = None,
) -> Tessellation: ...
def poisson(n: int, box: Box = 1.0, periodic: bool = False, seed: int = 1) -> npt.NDArray[np.float64]: ...
def plane(t: Tessellation, z: float, threads: int | None = None) -> dict[str, Any]: ...
def sphere(
    t: Tessellation, radius: float, observer: ArrayLike | None = None, threads: int | None = None
) -> dict[str, Any]: ...
def arc_points(arcs: dict[str, Any], n: int = 16) -> npt.NDArray[np.float64]: ...
def slice(
    t: Tessellation,
    alpha: float,
    width: float,
    r_min: float,
    r_max: float,
    observer: ArrayLike | None = None,
    points_per_curve: int = 16,
    threads: int | None = None,
) -> dict[str, Any]: ...
def sample_faces(
    t: Tessellation,
    n: int,
    seed: int = 1,
    sigma: float | None = None,
    observer: ArrayLike | None = None,
    r_min: float = 0.0,
    r_max: float | None = None,
    threads: int | None = None,
) -> np.ndarray: ...
def simulate_2dfgrs(
    t: Tessellation | None = None,
    observer: ArrayLike | None = None,
    *,
    seeds: int = 137_998,
    side: float = 131_908.0,
    amplify: float = 1.2,
    seed: int = 1,
    galaxies: int = 62_563,
    mag_min: float = 13.34,
    mag_max: float = 16.94,
    band_min: float = 15.02,
    band_max: float = 15.31,
    z_min: float = 0.001,
    z_max: float = 0.2,
    alpha: float = 3.0,
    strip_width: float = 75.0,
    shells: int = 200,
    sigma: float | None = None,
    threads: int | None = None,
) -> tuple[np.ndarray, npt.NDArray[np.int64], dict[str, Any]]: ...
def simulate_allsky(
    like_z: ArrayLike,
    like_b: ArrayLike,
    *,
    z_max: float | None = None,
    seeds: int = 137_998,
    side: float = 131_908.0,
    amplify: float = 1.2,
    seed: int = 1,
    shells: int = 100,
    strip: float = 6.0,
    p_radio: float = 0.09,
    threads: int | None = None,
) -> dict[str, Any]: ...
def simulate_survey(
    z: ArrayLike,
    footprint_ra: ArrayLike,
    footprint_dec: ArrayLike,
    *,
    cell_diameter: float = 27.0,
    sigma: float | None = None,
    shell_dz: float = 0.001,
    mask_rows: int = 114,
    mask_min_randoms: int = 1,
    edge_completeness: bool = True,
    seed: int = 1,
    threads: int | None = None,
) -> dict[str, Any]: ...
def read_catalog(path: str | PathLike[str], format: str, skip_bad: bool = False) -> np.ndarray: ...
def paircount(
    points: ArrayLike,
    edges: ArrayLike,
    boxsize: float | None = None,
    weights: ArrayLike | None = None,
    points2: ArrayLike | None = None,
    weights2: ArrayLike | None = None,
    threads: int | None = None,
) -> dict[str, Any]: ...
def DD(
    autocorr: int,
    nthreads: int,
    binfile: ArrayLike | str | PathLike[str],
    X1: ArrayLike,
    Y1: ArrayLike,
    Z1: ArrayLike,
    weights1: ArrayLike | None = None,
    periodic: bool = True,
    boxsize: float | ArrayLike | None = None,
    X2: ArrayLike | None = None,
    Y2: ArrayLike | None = None,
    Z2: ArrayLike | None = None,
    weights2: ArrayLike | None = None,
    verbose: bool = False,
    output_ravg: bool = False,
    weight_type: str | None = None,
    **tuning: Any,
) -> np.ndarray: ...
def volume_statistics(volumes: ArrayLike, nbin: int = 40) -> dict[str, Any]: ...
def void_probabilities(ratio: float, kiang_d: float = 2.75) -> dict[str, Any]: ...
def volume_law(x: ArrayLike, law: str = "kiang", d: float = 3.0, sf: bool = False) -> npt.NDArray[np.float64]: ...
def photometry_flux(mag: float, *, h0: float | None = None, h: float | None = None, msun: float = 5.33) -> dict[str, Any]: ...
def photometry_zmax(
    mag_min: float, mag_max: float, *, h0: float | None = None, h: float | None = None, msun: float = 5.33
) -> dict[str, Any]: ...
def photometry_nz(
    z: ArrayLike, mag_min: float, mag_max: float, *, h0: float | None = None, h: float | None = None,
    msun: float = 5.33,
) -> dict[str, npt.NDArray[np.float64]]: ...
def photometry_mle(z: ArrayLike, *, h0: float | None = None, h: float | None = None, msun: float = 5.33) -> dict[str, Any]: ...
def as_table(catalog: np.ndarray) -> Any: ...
