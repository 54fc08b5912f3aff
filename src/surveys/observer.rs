//! The observer's tessellation: the 2D Voronoi diagram of the galaxies of a thin survey slice
//! projected on the slice's plane, as an observer draws it on a cone diagram. Its cell areas
//! measure how the galaxies fill the slice: a Poisson point set gives the classical 2D
//! Poisson-Voronoi law (variance of the normalised area 0.280), galaxies on the faces of a 3D
//! network give a broader law, and a real slice can be set against a simulated one.
//!
//! The diagram is the dual of spade's Delaunay triangulation (exact orientation and in-circle
//! predicates): the cell of a site is the polygon of the circumcentres of its triangles, in
//! counter-clockwise order. Cells on the convex hull are unbounded and never counted; a cell
//! counts only when its whole polygon lies inside the footprint the caller gives, so the
//! survey's edges do not bias the areas.

use crate::error::{Error, Result};
use spade::{DelaunayTriangulation, Point2, Triangulation};

/// Variance of the normalised cell area A / <A> of the 2D Poisson-Voronoi tessellation,
/// 0.2802 (Weaire, Kermode & Wejchert 1986; Hinde & Miles 1980 give 0.280).
pub const POISSON_VAR_NORM_AREA_2D: f64 = 0.2802;

/// The bounded Voronoi cell of every site (counter-clockwise polygon), `None` for the sites on
/// the convex hull, whose cells are unbounded. Sites must be finite and distinct.
pub fn voronoi_cells(points: &[[f64; 2]]) -> Result<Vec<Option<Vec<[f64; 2]>>>> {
    if let Some((i, p)) = points
        .iter()
        .enumerate()
        .find(|(_, p)| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(Error::param(
            "point",
            format!("{p:?} (index {i})"),
            "coordinates must be finite",
        ));
    }
    let sites: Vec<Point2<f64>> = points.iter().map(|p| Point2::new(p[0], p[1])).collect();
    let dt: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::bulk_load_stable(sites)
        .map_err(|e| Error::Input(format!("observer's tessellation: {e:?}")))?;
    if dt.num_vertices() != points.len() {
        return Err(Error::Input(format!(
            "observer's tessellation: {} of the {} projected points coincide with another \
             (a Voronoi diagram needs distinct sites)",
            points.len() - dt.num_vertices(),
            points.len()
        )));
    }
    // bulk_load_stable keeps the input order: vertex k is point k.
    Ok(dt
        .vertices()
        .map(|v| {
            let mut poly = Vec::new();
            for e in v.out_edges() {
                let f = e.face().as_inner()?;
                let c = f.circumcenter();
                poly.push([c.x, c.y]);
            }
            // Out-edges turn counter-clockwise; the face left of each is the next triangle.
            (poly.len() >= 3).then_some(poly)
        })
        .collect())
}

/// Signed area of a polygon (shoelace; positive counter-clockwise).
pub fn polygon_area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    let mut s = 0.0;
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        s += a[0] * b[1] - a[1] * b[0];
    }
    0.5 * s
}

/// Cell-area statistics of an observer's tessellation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ProjectedCells {
    /// Projected points (sites).
    pub sites: usize,
    /// Sites whose bounded cell lies inside the footprint: (site index, area).
    pub cells: Vec<(usize, f64)>,
    /// Mean area of the counted cells.
    pub mean_area: f64,
    /// Variance of A / <A> over the counted cells.
    pub var_norm_area: f64,
}

/// The observer's tessellation of `points`, counting the cells whose every vertex satisfies
/// `inside` (the footprint: e.g. the slice's wedge between two distances).
///
/// ```
/// use voronet::surveys::observer::{POISSON_VAR_NORM_AREA_2D, projected_cells};
/// use rand::{Rng, SeedableRng};
/// let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
/// let pts: Vec<[f64; 2]> = (0..4000).map(|_| [rng.random(), rng.random()]).collect();
/// let inner = |p: [f64; 2]| p.iter().all(|&x| (0.05..=0.95).contains(&x));
/// let pc = projected_cells(&pts, &inner)?;
/// // 2D Poisson-Voronoi: Var(A / <A>) = 0.280; ~3200 cells give a standard error ~0.007.
/// assert!((pc.var_norm_area - POISSON_VAR_NORM_AREA_2D).abs() < 0.035, "{}", pc.var_norm_area);
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn projected_cells(
    points: &[[f64; 2]],
    inside: &dyn Fn([f64; 2]) -> bool,
) -> Result<ProjectedCells> {
    let polys = voronoi_cells(points)?;
    let cells: Vec<(usize, f64)> = polys
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let p = p.as_ref()?;
            p.iter().all(|&v| inside(v)).then(|| (i, polygon_area(p)))
        })
        .collect();
    if cells.len() < 2 {
        return Err(Error::Input(format!(
            "observer's tessellation: {} of {} cells lie inside the footprint; at least 2 are \
             needed for the statistics",
            cells.len(),
            points.len()
        )));
    }
    let n = cells.len() as f64;
    let mean_area = cells.iter().map(|c| c.1).sum::<f64>() / n;
    let var_norm_area = cells
        .iter()
        .map(|c| (c.1 / mean_area - 1.0).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    Ok(ProjectedCells {
        sites: points.len(),
        cells,
        mean_area,
        var_norm_area,
    })
}

/// Positions relative to `observer` projected on the plane z = observer z (the plane of a
/// slice of small opening about the XY plane): (x, y).
pub fn project_on_slice_plane(pos: &[[f64; 3]], observer: [f64; 3]) -> Vec<[f64; 2]> {
    pos.iter()
        .map(|p| [p[0] - observer[0], p[1] - observer[1]])
        .collect()
}
