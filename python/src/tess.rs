//! `tessellate`, the `Tessellation` object (cells, faces, neighbours) and its sections.

use crate::convert::{arr1, arr2, rows3, run, to_py, value_err};
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use voronet::sections::{plane, slice, sphere};
use voronet::tessellate::{CellRecord, Domain, Options, Summary, Tessellation};

/// A tessellation computed by `voronet.tessellate`: the per-cell records, and unless
/// `faces=False` the faces shared by their two cells.
#[pyclass(module = "voronet._voronet", frozen, name = "RawTessellation")]
pub struct PyTessellation {
    domain: Domain,
    cells: Vec<CellRecord>,
    full: Option<Tessellation>,
    summary: Summary,
    elapsed_s: f64,
    threads: usize,
}

impl PyTessellation {
    fn full(&self) -> PyResult<&Tessellation> {
        self.full.as_ref().ok_or_else(|| {
            value_err("the tessellation was computed with faces=False: no faces are kept")
        })
    }
    fn cells(&self) -> &[CellRecord] {
        match &self.full {
            Some(t) => &t.cells,
            None => &self.cells,
        }
    }
}

/// The default observer: the centre of the tessellation's box.
fn box_centre(t: &Tessellation) -> [f64; 3] {
    let d = &t.domain;
    [0, 1, 2].map(|c| 0.5 * (d.lo[c] + d.hi[c]))
}

pub fn observer_or_centre(t: &Tessellation, observer: Option<[f64; 3]>) -> [f64; 3] {
    observer.unwrap_or_else(|| box_centre(t))
}

#[pymethods]
impl PyTessellation {
    /// The summary dict of `voronet tessellate --json` (without `parameters`, which the Python
    /// layer adds).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = &self.summary;
        let bytes = self
            .full
            .as_ref()
            .map(|t| t.bytes())
            .unwrap_or(std::mem::size_of_val(self.cells.as_slice()));
        let mut v = serde_json::to_value(s)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("JSON: {e}")))?;
        // The run's numbers beside the library's summary, under the CLI's keys.
        for (k, x) in [
            (
                "faces_stored",
                serde_json::json!(self.full.as_ref().map(|t| t.faces.len())),
            ),
            ("bytes", bytes.into()),
            ("bytes_per_cell", (bytes as f64 / s.cells as f64).into()),
            ("elapsed_s", self.elapsed_s.into()),
            ("cells_per_s", (s.cells as f64 / self.elapsed_s).into()),
            ("threads", self.threads.into()),
            ("periodic", self.domain.periodic.into()),
            ("stream", self.full.is_none().into()),
        ] {
            v[k] = x;
        }
        crate::convert::json(py, &v)
    }

    /// Box bounds and periodicity: (lo, hi, periodic).
    fn domain(&self) -> ([f64; 3], [f64; 3], bool) {
        (self.domain.lo, self.domain.hi, self.domain.periodic)
    }

    /// Per-cell columns: volume, centroid (n, 3), area, faces, vertices, edges, clips.
    fn cell_arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.cells();
        let d = PyDict::new(py);
        d.set_item("volumes", arr1(py, c.iter().map(|r| r.volume).collect()))?;
        d.set_item(
            "centroids",
            arr2(py, c.iter().map(|r| r.centroid).collect())?,
        )?;
        d.set_item("areas", arr1(py, c.iter().map(|r| r.area).collect()))?;
        d.set_item("face_counts", arr1(py, c.iter().map(|r| r.faces).collect()))?;
        d.set_item(
            "vertex_counts",
            arr1(py, c.iter().map(|r| r.vertices).collect()),
        )?;
        d.set_item("edge_counts", arr1(py, c.iter().map(|r| r.edges).collect()))?;
        Ok(d)
    }

    /// Neighbours of every cell as CSR: (offsets (n + 1), ids); walls are -(1 + 2 axis + high).
    fn neighbor_arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = self.full()?;
        let n = t.cells.len();
        let mut offsets = Vec::with_capacity(n + 1);
        let mut ids = Vec::new();
        let mut faces = Vec::new();
        offsets.push(0i64);
        for i in 0..n {
            for r in t.cell_faces(i) {
                let f = &t.faces[r.face as usize];
                ids.push(if r.reversed {
                    f.owner as i64
                } else {
                    f.neighbor().code()
                });
                faces.push(r.face as i64);
            }
            offsets.push(ids.len() as i64);
        }
        let d = PyDict::new(py);
        d.set_item("offsets", arr1(py, offsets))?;
        d.set_item("ids", arr1(py, ids))?;
        d.set_item("faces", arr1(py, faces))?;
        Ok(d)
    }

    /// Every face once: owner, neighbour code, shift, area, normal, offset, and the polygons as
    /// a flat (m, 3) vertex array with offsets (faces + 1).
    fn face_arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = self.full()?;
        let nf = t.faces.len();
        let mut offsets = Vec::with_capacity(nf + 1);
        let mut verts: Vec<[f64; 3]> = Vec::new();
        offsets.push(0i64);
        for k in 0..nf {
            verts.extend(t.face_vertices(k));
            offsets.push(verts.len() as i64);
        }
        let d = PyDict::new(py);
        d.set_item("owner", arr1(py, t.faces.iter().map(|f| f.owner).collect()))?;
        d.set_item(
            "neighbor",
            arr1(py, t.faces.iter().map(|f| f.neighbor().code()).collect()),
        )?;
        d.set_item(
            "shift",
            arr2(py, t.faces.iter().map(|f| f.shift).collect())?,
        )?;
        d.set_item("area", arr1(py, t.faces.iter().map(|f| f.area).collect()))?;
        d.set_item(
            "normal",
            arr2(py, (0..nf).map(|k| t.face_normal(k)).collect())?,
        )?;
        d.set_item(
            "offset",
            arr1(py, (0..nf).map(|k| t.face_offset(k)).collect()),
        )?;
        d.set_item("vertex_offsets", arr1(py, offsets))?;
        d.set_item("vertices", arr2(py, verts)?)?;
        Ok(d)
    }

    /// Section by the plane z = z0: segments (a, b in (x, y)), and the section's cells.
    #[pyo3(signature = (z, threads=None))]
    fn plane<'py>(
        &self,
        py: Python<'py>,
        z: f64,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let t = self.full()?;
        let s = run(py, threads, || plane::plane_section(t, z))?;
        let d = PyDict::new(py);
        d.set_item("z", s.z)?;
        d.set_item("a", arr2(py, s.segments.iter().map(|g| g.a).collect())?)?;
        d.set_item("b", arr2(py, s.segments.iter().map(|g| g.b).collect())?)?;
        d.set_item(
            "face",
            arr1(py, s.segments.iter().map(|g| g.face).collect()),
        )?;
        d.set_item(
            "image",
            arr2(py, s.segments.iter().map(|g| g.image).collect())?,
        )?;
        d.set_item(
            "wall",
            arr1(py, s.segments.iter().map(|g| g.wall).collect()),
        )?;
        d.set_item("total_length", s.total_length())?;
        d.set_item("total_area", s.total_area())?;
        d.set_item("cell", arr1(py, s.cells.iter().map(|c| c.cell).collect()))?;
        d.set_item(
            "cell_image",
            arr2(py, s.cells.iter().map(|c| c.image).collect())?,
        )?;
        d.set_item(
            "cell_area",
            arr1(py, s.cells.iter().map(|c| c.area).collect()),
        )?;
        d.set_item(
            "cell_sides",
            arr1(py, s.cells.iter().map(|c| c.sides).collect()),
        )?;
        Ok(d)
    }

    /// Section by the sphere |x - observer| = radius: arcs (relative to the observer).
    #[pyo3(signature = (radius, observer=None, threads=None))]
    fn sphere<'py>(
        &self,
        py: Python<'py>,
        radius: f64,
        observer: Option<[f64; 3]>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let t = self.full()?;
        let obs = observer_or_centre(t, observer);
        let arcs = run(py, threads, || sphere::sphere_section(t, obs, radius))?;
        let d = PyDict::new(py);
        d.set_item("observer", obs)?;
        d.set_item("face", arr1(py, arcs.iter().map(|a| a.face).collect()))?;
        d.set_item("image", arr2(py, arcs.iter().map(|a| a.image).collect())?)?;
        d.set_item("centre", arr2(py, arcs.iter().map(|a| a.centre).collect())?)?;
        d.set_item("e1", arr2(py, arcs.iter().map(|a| a.e1).collect())?)?;
        d.set_item("e2", arr2(py, arcs.iter().map(|a| a.e2).collect())?)?;
        d.set_item("rho", arr1(py, arcs.iter().map(|a| a.rho).collect()))?;
        d.set_item("t0", arr1(py, arcs.iter().map(|a| a.t0).collect()))?;
        d.set_item("t1", arr1(py, arcs.iter().map(|a| a.t1).collect()))?;
        d.set_item("a", arr2(py, arcs.iter().map(|a| a.a).collect())?)?;
        d.set_item("b", arr2(py, arcs.iter().map(|a| a.b).collect())?)?;
        d.set_item("closed", arr1(py, arcs.iter().map(|a| a.closed).collect()))?;
        d.set_item(
            "length",
            arr1(py, arcs.iter().map(|a| a.length()).collect()),
        )?;
        Ok(d)
    }

    /// The faces inside a two-strip slice (the paper's 2dFGRS geometry): face, area, and the
    /// boundary pieces as polylines (relative to the observer).
    #[pyo3(signature = (alpha_deg, width_deg, r_min, r_max, observer=None, points_per_curve=16, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn slice<'py>(
        &self,
        py: Python<'py>,
        alpha_deg: f64,
        width_deg: f64,
        r_min: f64,
        r_max: f64,
        observer: Option<[f64; 3]>,
        points_per_curve: usize,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let t = self.full()?;
        let obs = observer_or_centre(t, observer);
        let sl = slice::Slice::two_strips(obs, alpha_deg, width_deg, r_min, r_max)
            .map_err(crate::convert::py_err)?;
        let faces = run(py, threads, || slice::slice_section(t, &sl))?;
        let mut piece_offsets = vec![0i64];
        let mut point_offsets = vec![0i64];
        let mut kinds: Vec<u8> = Vec::new();
        let mut points: Vec<[f64; 3]> = Vec::new();
        for f in &faces {
            for p in &f.pieces {
                points.extend(p.sample(points_per_curve.max(1)));
                point_offsets.push(points.len() as i64);
                kinds.push(match p {
                    slice::Piece::Segment { .. } => 0,
                    slice::Piece::Circle { .. } => 1,
                    slice::Piece::Conic { .. } => 2,
                });
            }
            piece_offsets.push(kinds.len() as i64);
        }
        let d = PyDict::new(py);
        d.set_item("observer", obs)?;
        d.set_item("face", arr1(py, faces.iter().map(|f| f.face).collect()))?;
        d.set_item("image", arr2(py, faces.iter().map(|f| f.image).collect())?)?;
        d.set_item("area", arr1(py, faces.iter().map(|f| f.area).collect()))?;
        d.set_item("piece_offsets", arr1(py, piece_offsets))?;
        d.set_item("piece_kind", arr1(py, kinds))?;
        d.set_item("point_offsets", arr1(py, point_offsets))?;
        d.set_item("points", arr2(py, points)?)?;
        d.set_item("slice", to_py(py, &sl)?)?;
        Ok(d)
    }
}

impl PyTessellation {
    pub fn tessellation(&self) -> PyResult<&Tessellation> {
        self.full()
    }
}

/// The box of `lo`, `hi`, or with `side` the cube [0, side]^3 checked as the CLI's `--side`.
fn domain_of(side: Option<f64>, lo: [f64; 3], hi: [f64; 3], periodic: bool) -> PyResult<Domain> {
    match side {
        Some(s) => {
            voronet::limits::side("--side", s).map_err(crate::convert::py_err)?;
            Domain::cube(s, periodic)
        }
        None => Domain::new(lo, hi, periodic),
    }
    .map_err(crate::convert::py_err)
}

/// `voronet tessellate` on given points: the full tessellation (faces=True) or the per-cell
/// records only (faces=False, the CLI's `--stream --cells`).
#[pyfunction]
#[pyo3(signature = (points, side, lo, hi, periodic=false, faces=true, threads=None))]
#[allow(clippy::too_many_arguments)]
fn tessellate(
    py: Python<'_>,
    points: PyReadonlyArray2<'_, f64>,
    side: Option<f64>,
    lo: [f64; 3],
    hi: [f64; 3],
    periodic: bool,
    faces: bool,
    threads: Option<usize>,
) -> PyResult<PyTessellation> {
    let domain = domain_of(side, lo, hi, periodic)?;
    let seeds = rows3("points", &points)?;
    let opts = Options::default();
    let (full, cells, summary, elapsed_s, threads) = run(py, threads, || {
        let t0 = std::time::Instant::now();
        let threads = rayon::current_num_threads();
        if faces {
            let t = Tessellation::new(&domain, seeds, &opts)?;
            let s = t.summary();
            Ok((Some(t), Vec::new(), s, t0.elapsed().as_secs_f64(), threads))
        } else {
            let (cells, s) = voronet::tessellate::cell_statistics(&domain, seeds, &opts)?;
            Ok((None, cells, s, t0.elapsed().as_secs_f64(), threads))
        }
    })?;
    Ok(PyTessellation {
        domain,
        cells,
        full,
        summary,
        elapsed_s,
        threads,
    })
}

/// The Poisson seeds of `voronet tessellate --seeds N --seed K` in the box.
#[pyfunction]
#[pyo3(signature = (n, side, lo, hi, periodic=false, seed=1))]
#[allow(clippy::too_many_arguments)]
fn poisson<'py>(
    py: Python<'py>,
    n: usize,
    side: Option<f64>,
    lo: [f64; 3],
    hi: [f64; 3],
    periodic: bool,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    if n == 0 {
        return Err(value_err("invalid --seeds 0: at least one seed is needed"));
    }
    let domain = domain_of(side, lo, hi, periodic)?;
    let pts = run(py, None, || voronet::seeds::try_poisson(n, &domain, seed))?;
    arr2(py, pts)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTessellation>()?;
    m.add_function(wrap_pyfunction!(tessellate, m)?)?;
    m.add_function(wrap_pyfunction!(poisson, m)?)?;
    Ok(())
}
