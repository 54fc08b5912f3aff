//! Sphere section V_s(2,3): every face polygon cut by the sphere |x - observer| = R gives
//! circular arcs (the circle where the sphere meets the face's plane, inside the polygon), with
//! endpoints in closed form on the polygon's edges and exact lengths rho * (t1 - t0).

use super::{
    FaceImage, V3, add, check_radius, cross, dot, faces_meeting, norm, plane_basis, scale, sub,
    trig_roots, with_face,
};
use crate::tessellate::Tessellation;
use rayon::prelude::*;
use std::f64::consts::TAU;

/// One arc: centre + rho (cos t e1 + sin t e2), t from t0 to t1 (> t0), relative to the
/// observer; `a` and `b` are its endpoints (equal to the first and last points), also relative.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Arc {
    pub face: u32,
    pub image: [i8; 3],
    pub centre: V3,
    pub e1: V3,
    pub e2: V3,
    pub rho: f64,
    pub t0: f64,
    pub t1: f64,
    pub a: V3,
    pub b: V3,
    /// The whole circle lies inside the face (no endpoints).
    pub closed: bool,
}

impl Arc {
    /// Arc length rho * (t1 - t0).
    pub fn length(&self) -> f64 {
        self.rho * (self.t1 - self.t0)
    }

    /// The point at parameter t (relative to the observer).
    pub fn point(&self, t: f64) -> V3 {
        add(
            self.centre,
            add(
                scale(self.e1, self.rho * t.cos()),
                scale(self.e2, self.rho * t.sin()),
            ),
        )
    }

    /// (longitude, latitude) in degrees of `n + 1` points along the arc, for sky maps
    /// (longitude = atan2(y, x), latitude = asin(z / R) seen from the observer).
    pub fn lon_lat(&self, n: usize) -> Vec<(f64, f64)> {
        let n = n.max(1);
        (0..=n)
            .map(|i| {
                let p = self.point(self.t0 + (self.t1 - self.t0) * i as f64 / n as f64);
                let r = norm(p);
                (
                    p[1].atan2(p[0]).to_degrees(),
                    (p[2] / r).clamp(-1.0, 1.0).asin().to_degrees(),
                )
            })
            .collect()
    }
}

/// Whether a point lies in the spherical shell R - half <= |p - observer| <= R + half (lattice
/// hook: the face pixels of a sphere section).
pub fn in_shell(p: V3, observer: V3, r: f64, half: f64) -> bool {
    (norm(sub(p, observer)) - r).abs() <= half
}

/// The arcs of a convex polygon (counter-clockwise about unit `n`, plane n . x = offset, global
/// coordinates) on the sphere of radius `r` about `observer`. A plane tangent to the sphere
/// (rho = 0) gives no arc (a single point has no length).
pub fn polygon_arcs(vs: &[V3], n: V3, offset: f64, observer: V3, r: f64) -> Vec<Arc> {
    let c = offset - dot(n, observer);
    let rho2 = r * r - c * c;
    if rho2.is_nan() || rho2 <= 0.0 || vs.len() < 3 {
        return Vec::new();
    }
    let local: Vec<V3> = vs.iter().map(|&v| sub(v, observer)).collect();
    // Quick rejection: all vertices inside the sphere (convex polygon inside the ball).
    if local.iter().all(|&v| dot(v, v) < r * r) {
        return Vec::new();
    }
    let rho = rho2.sqrt();
    let centre = scale(n, c);
    let (e1, e2) = plane_basis(n);
    let m = local.len();
    let lines: Vec<(V3, V3)> = (0..m)
        .map(|k| {
            let p = local[k];
            (p, cross(sub(local[(k + 1) % m], p), n))
        })
        .collect();
    let mut ts = Vec::new();
    for &(p, l) in &lines {
        ts.extend(trig_roots(
            rho * dot(l, e1),
            rho * dot(l, e2),
            dot(l, sub(centre, p)),
        ));
    }
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    let proto = Arc {
        face: 0,
        image: [0; 3],
        centre,
        e1,
        e2,
        rho,
        t0: 0.0,
        t1: TAU,
        a: [0.0; 3],
        b: [0.0; 3],
        closed: ts.is_empty(),
    };
    let inside = |x: V3| lines.iter().all(|&(p, l)| dot(l, sub(x, p)) <= 0.0);
    let intervals: Vec<(f64, f64)> = if ts.is_empty() {
        vec![(0.0, TAU)]
    } else {
        (0..ts.len())
            .map(|i| {
                let b = if i + 1 < ts.len() {
                    ts[i + 1]
                } else {
                    ts[0] + TAU
                };
                (ts[i], b)
            })
            .collect()
    };
    intervals
        .into_iter()
        .filter(|&(a, b)| b > a && inside(proto.point(0.5 * (a + b))))
        .map(|(t0, t1)| Arc {
            t0,
            t1,
            a: proto.point(t0),
            b: proto.point(t1),
            ..proto
        })
        .collect()
}

/// The sphere section at radius `r` about `observer`: every network face's arcs, in face order.
///
/// ```
/// use voronet::{Domain, Options, Tessellation, sphere_section};
/// let d = Domain::cube(1.0, true)?;
/// let seeds = voronet::seeds::try_poisson(2000, &d, 7)?;
/// let t = Tessellation::new(&d, &seeds, &Options::default())?;
/// let arcs = sphere_section(&t, [0.5; 3], 0.3)?;
/// // Arc length per unit sphere area is L_A = (pi / 4) S_V, S_V = 2.9105 n^(1/3) (an isotropic
/// // section); over a sphere of area 1.13, about 40 cells' worth: within 15%.
/// let length: f64 = arcs.iter().map(|a| a.length()).sum();
/// let sv = voronet::stats::poisson_voronoi::face_area_per_volume(2000.0);
/// let expected = std::f64::consts::FRAC_PI_4 * sv * 4.0 * std::f64::consts::PI * 0.09;
/// assert!((length / expected - 1.0).abs() < 0.15, "{length} vs {expected}");
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn sphere_section(t: &Tessellation, observer: V3, r: f64) -> crate::Result<Vec<Arc>> {
    check_radius(t, observer, "radius", r)?;
    if r == 0.0 {
        return Err(crate::Error::param("radius", r, "must be positive"));
    }
    let lo = observer.map(|x| x - r);
    let hi = observer.map(|x| x + r);
    let placed = faces_meeting(t, lo, hi, [true; 3], false);
    Ok(placed
        .par_iter()
        .flat_map_iter(|&fi: &FaceImage| {
            let mut arcs = with_face(t, fi, |vs, n, off| polygon_arcs(vs, n, off, observer, r));
            for a in &mut arcs {
                a.face = fi.face;
                a.image = fi.image;
            }
            arcs
        })
        .collect())
}
