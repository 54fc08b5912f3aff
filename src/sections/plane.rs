//! Plane section V_p(2,3): every face polygon cut by the plane z = z0 gives a segment; the
//! segments of each 3D cell close into its section polygon (convex), whose area is exact
//! (Green's theorem on the oriented segments).
//!
//! Degenerate positions are resolved by one consistent rule: a vertex with z = z0 counts as
//! above the plane (the plane is read as z0 - epsilon). A face lying in the plane is then not
//! cut, and the cells just below it are cut along their top edges, so the section is still a
//! tessellation of the box's cross-section.

use super::{FaceImage, V3, faces_meeting, with_face};
use crate::tessellate::{Neighbor, Tessellation};
use rayon::prelude::*;

/// One segment: face `face` (at periodic image `image`) cut by the plane; (x, y) endpoints.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Segment {
    pub face: u32,
    pub image: [i8; 3],
    pub a: [f64; 2],
    pub b: [f64; 2],
    /// The face is a wall of the box (not a network face).
    pub wall: bool,
}

impl Segment {
    pub fn length(&self) -> f64 {
        (self.b[0] - self.a[0]).hypot(self.b[1] - self.a[1])
    }
}

/// One cell of the 2D section: 3D cell `cell` at periodic translation `image` (zero when
/// walled), its exact area and number of sides.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SectionCell {
    pub cell: u32,
    pub image: [i8; 3],
    pub area: f64,
    pub sides: u32,
}

/// The plane section.
#[derive(Debug, Clone)]
pub struct PlaneSection {
    pub z: f64,
    /// All cut faces, network faces and walls, in face order.
    pub segments: Vec<Segment>,
    pub cells: Vec<SectionCell>,
}

impl PlaneSection {
    /// Network segments (walls excluded).
    pub fn network(&self) -> impl Iterator<Item = &Segment> {
        self.segments.iter().filter(|s| !s.wall)
    }

    /// Total length of the network segments.
    pub fn total_length(&self) -> f64 {
        self.network().map(|s| s.length()).sum()
    }

    /// Sum of the section cells' areas (equals the box's cross-section).
    pub fn total_area(&self) -> f64 {
        self.cells.iter().map(|c| c.area).sum()
    }
}

/// Whether a point lies within `half` of the plane z = z0 (lattice hook: face pixels of a
/// plane section are the labelled points passing this test).
pub fn near_plane(p: V3, z0: f64, half: f64) -> bool {
    (p[2] - z0).abs() <= half
}

/// The segment of a convex polygon cut by z = z0 (vertices with z = z0 count as above).
pub fn cut_polygon(vs: &[V3], z0: f64) -> Option<([f64; 2], [f64; 2])> {
    let mut pts: Vec<[f64; 2]> = Vec::with_capacity(2);
    let n = vs.len();
    for k in 0..n {
        let (p, q) = (vs[k], vs[(k + 1) % n]);
        let (ap, aq) = (p[2] >= z0, q[2] >= z0);
        if ap != aq {
            // Interpolate from the lower vertex for symmetry of rounding.
            let (lo, hi) = if ap { (q, p) } else { (p, q) };
            let t = (z0 - lo[2]) / (hi[2] - lo[2]);
            pts.push([lo[0] + t * (hi[0] - lo[0]), lo[1] + t * (hi[1] - lo[1])]);
        }
    }
    (pts.len() == 2).then(|| (pts[0], pts[1]))
}

/// The plane section at z = z0 (global coordinates). Periodic boxes: faces are also tried at
/// their images shifted by one period in z, so the section of the torus is complete.
///
/// ```
/// use voronet::seeds::{Lattice, lattice};
/// use voronet::{Domain, Options, Tessellation, plane_section};
/// // The 2^3 cubic lattice in a walled box of side 3 (cells are cubes of side 1.5): any plane
/// // z = z0 inside meets the four cubes of one layer, and the network segments are the two
/// // lines x = 1.5 and y = 1.5 across the square, 3 + 3 in length.
/// let d = Domain::new([0.0; 3], [3.0; 3], false)?;
/// let t = Tessellation::new(&d, &lattice(Lattice::Cubic, 2, 3.0), &Options::default())?;
/// let cut = plane_section(&t, 0.7)?;
/// assert_eq!(cut.cells.len(), 4);
/// for c in &cut.cells {
///     assert_eq!(c.sides, 4);
///     assert!((c.area - 2.25).abs() < 1e-14);
/// }
/// assert!((cut.total_length() - 6.0).abs() < 1e-14);
/// assert!((cut.total_area() - 9.0).abs() < 1e-13); // the box's cross-section
/// // A plane outside the walled box is an error.
/// assert!(plane_section(&t, 3.5).is_err());
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn plane_section(t: &Tessellation, z0: f64) -> crate::Result<PlaneSection> {
    let d = t.domain;
    // A walled box's plane must cross it strictly inside: on a wall it would meet the wall
    // faces edge-on (section area 0.23 instead of 1 on 300 seeds). A periodic box wraps z.
    let inside = if d.periodic {
        z0 >= d.lo[2] && z0 < d.hi[2]
    } else {
        z0 > d.lo[2] && z0 < d.hi[2]
    };
    if !(z0.is_finite() && inside) {
        return Err(crate::Error::param(
            "z",
            z0,
            format!(
                "the plane must lie inside the box: {} < z < {}{}",
                d.lo[2],
                d.hi[2],
                if d.periodic {
                    " (periodic: z = lo allowed)"
                } else {
                    " (not on a wall)"
                }
            ),
        ));
    }
    let inf = f64::INFINITY;
    let placed = faces_meeting(
        t,
        [-inf, -inf, z0],
        [inf, inf, z0],
        [false, false, true],
        true,
    );
    let period = d.side();
    // Per placed face: the segment, then one area contribution for each side's cell.
    type Contrib = (u32, [i8; 3], f64);
    let cut: Vec<(Segment, Vec<Contrib>)> = placed
        .par_iter()
        .filter_map(|&pf: &FaceImage| {
            let (a, b) = with_face(t, pf, |vs, _, _| cut_polygon(vs, z0))?;
            let f = &t.faces[pf.face as usize];
            let n = t.face_normal(pf.face as usize);
            // Orientation with the owner's interior on the left: direction (-n_y, n_x).
            let dir = [-n[1], n[0]];
            let (a, b) = if (b[0] - a[0]) * dir[0] + (b[1] - a[1]) * dir[1] >= 0.0 {
                (a, b)
            } else {
                (b, a)
            };
            let green =
                |o: [f64; 2]| 0.5 * ((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]));
            let seed_xy = |c: u32, s: [i8; 3]| {
                let p = t.cells[c as usize].centroid;
                [
                    p[0] + s[0] as f64 * period[0],
                    p[1] + s[1] as f64 * period[1],
                ]
            };
            let mut contrib = Vec::with_capacity(2);
            contrib.push((f.owner, pf.image, green(seed_xy(f.owner, pf.image))));
            let wall = match f.neighbor() {
                Neighbor::Cell(j) => {
                    // The key keeps the z image only (which copy of the cell meets the
                    // plane); x and y images of the same copy are one polygon, so they only
                    // move Green's reference point.
                    let s = [0, 1, 2].map(|c| f.shift[c] + pf.image[c]);
                    contrib.push((j, [0, 0, s[2]], -green(seed_xy(j, s))));
                    false
                }
                Neighbor::Wall { .. } => true,
            };
            Some((
                Segment {
                    face: pf.face,
                    image: pf.image,
                    a,
                    b,
                    wall,
                },
                contrib,
            ))
        })
        .collect();
    let mut contribs: Vec<Contrib> = Vec::with_capacity(2 * cut.len());
    let mut segments = Vec::with_capacity(cut.len());
    for (s, c) in cut {
        segments.push(s);
        contribs.extend(c);
    }
    // Stable sort: each cell's contributions are summed in face order (deterministic).
    contribs.sort_by_key(|c| (c.0, c.1));
    let mut cells: Vec<SectionCell> = Vec::new();
    for (cell, image, g) in contribs {
        match cells.last_mut() {
            Some(last) if last.cell == cell && last.image == image => {
                last.area += g;
                last.sides += 1;
            }
            _ => cells.push(SectionCell {
                cell,
                image,
                area: g,
                sides: 1,
            }),
        }
    }
    Ok(PlaneSection {
        z: z0,
        segments,
        cells,
    })
}

/// The part of a segment inside the azimuth strips about `observer` (x, y) within distance
/// `r_max` (for drawing the paper's two-strip plane cut); each strip is (start, end) in radians
/// with end - start in (0, pi].
pub fn clip_to_strips(
    s: &Segment,
    observer: [f64; 2],
    strips: &[(f64, f64)],
    r_max: f64,
) -> Vec<([f64; 2], [f64; 2])> {
    let mut out = Vec::new();
    let a = [s.a[0] - observer[0], s.a[1] - observer[1]];
    let e = [s.b[0] - s.a[0], s.b[1] - s.a[1]];
    for &(p0, p1) in strips {
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        // Half-planes: left of the ray at p0, right of the ray at p1.
        for (nx, ny) in [(-p0.sin(), p0.cos()), (p1.sin(), -p1.cos())] {
            let fa = nx * a[0] + ny * a[1];
            let fe = nx * e[0] + ny * e[1];
            if fe == 0.0 {
                if fa < 0.0 {
                    t1 = -1.0;
                }
            } else {
                let tc = -fa / fe;
                if fe > 0.0 {
                    t0 = t0.max(tc);
                } else {
                    t1 = t1.min(tc);
                }
            }
        }
        // Disc |a + t e| <= r_max.
        let qa = e[0] * e[0] + e[1] * e[1];
        let qb = 2.0 * (a[0] * e[0] + a[1] * e[1]);
        let qc = a[0] * a[0] + a[1] * a[1] - r_max * r_max;
        let r = crate::numeric::quadratic_roots(qa, qb, qc);
        if r.len() == 2 {
            t0 = t0.max(r[0].min(r[1]));
            t1 = t1.min(r[0].max(r[1]));
        } else {
            t1 = -1.0;
        }
        if t1 > t0 {
            let p = |t: f64| [s.a[0] + t * e[0], s.a[1] + t * e[1]];
            out.push((p(t0), p(t1)));
        }
    }
    out
}
