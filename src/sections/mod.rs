//! Analytic sections of the network (SPEC section 3): the plane section V_p(2,3), the survey
//! slice (a double-cone region limited in azimuth and distance) and the sphere section
//! V_s(2,3), all computed face by face from the exact face polygons, in closed form (the slice's
//! conic arcs by adaptive Gauss-Kronrod quadrature of Green's integrand on the analytic curve).
//!
//! Periodic boxes: every face is also tried at its periodic images (shifts -1, 0, 1 per axis)
//! whose bounding box meets the section, so sections of the torus are complete.
//!
//! Hook for the lattice method (issue 4, item 4): [`slice::Slice::contains`],
//! [`sphere::in_shell`] and [`plane::near_plane`] are the membership predicates a labelled set
//! of sample points (face pixels) is filtered with, so lattice and analytic sections are cut by
//! the same regions; `crate::lattice::sections` makes that comparison.

pub mod plane;
pub mod slice;
pub mod sphere;

use crate::tessellate::{Face, Tessellation};
use rayon::prelude::*;

pub(crate) use crate::vec3::{V3, add, cross, dot, norm, scale, sub};

/// The part of segment a-b inside the box [lo, hi] in D dimensions (Liang-Barsky), if any:
/// the one segment clipper of the sections, the lattice figures and the paper's network views.
/// Unclipped ends are returned exactly (no a + 1 (b - a) rounding).
///
/// ```
/// use voronet::sections::segment_in_box;
/// let s = segment_in_box([-2.0, 0.5], [2.0, 0.5], [-1.0; 2], [1.0; 2]).unwrap();
/// assert_eq!(s, ([-1.0, 0.5], [1.0, 0.5]));
/// assert_eq!(segment_in_box([2.0, 0.0], [2.0, 1.0], [-1.0; 2], [1.0; 2]), None);
/// ```
pub fn segment_in_box<const D: usize>(
    a: [f64; D],
    b: [f64; D],
    lo: [f64; D],
    hi: [f64; D],
) -> Option<([f64; D], [f64; D])> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for c in 0..D {
        let e = b[c] - a[c];
        // a + t e stays inside while s t <= q, for both walls of the axis.
        for (q, s) in [(a[c] - lo[c], -e), (hi[c] - a[c], e)] {
            if s == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / s;
                if s < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
    }
    let at = |t: f64| match t {
        0.0 => a,
        1.0 => b,
        _ => std::array::from_fn(|c| a[c] + t * (b[c] - a[c])),
    };
    (t1 > t0).then(|| (at(t0), at(t1)))
}

/// Clips a convex polygon to the side f(x) >= 0 of an affine function f (Sutherland-Hodgman):
/// the one polygon clip of the sections and the sampler. Empty when fewer than 3 vertices stay.
pub(crate) fn clip_polygon(poly: &[V3], f: impl Fn(V3) -> f64) -> Vec<V3> {
    let n = poly.len();
    let mut out = Vec::with_capacity(n + 2);
    for k in 0..n {
        let (p, q) = (poly[k], poly[(k + 1) % n]);
        let (fp, fq) = (f(p), f(q));
        if fp >= 0.0 {
            out.push(p);
        }
        if (fp >= 0.0) != (fq >= 0.0) {
            let t = fp / (fp - fq);
            out.push(add(p, scale(sub(q, p), t)));
        }
    }
    if out.len() < 3 { Vec::new() } else { out }
}

/// An orthonormal pair (e1, e2) spanning the plane of unit normal `n`, with e1 x e2 = n
/// (nalgebra vectors; the helper axis is the one farther from `n`, so the cross product never
/// degenerates).
pub(crate) fn plane_basis(n: V3) -> (V3, V3) {
    use nalgebra::Vector3;
    let n = Vector3::from(n);
    let helper = if n.x.abs() < 0.6 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = helper.cross(&n).normalize();
    let e2 = n.cross(&e1);
    (e1.into(), e2.into())
}

/// Roots in [0, 2 pi) of A cos t + B sin t + C = 0 (none when A = B = 0 or |C| > hypot(A, B)).
pub(crate) fn trig_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    let r = a.hypot(b);
    if r.is_nan() || r <= 0.0 || c.abs() > r {
        return Vec::new();
    }
    let base = b.atan2(a);
    let d = (-c / r).clamp(-1.0, 1.0).acos();
    let tau = std::f64::consts::TAU;
    let mut v = vec![(base + d).rem_euclid(tau), (base - d).rem_euclid(tau)];
    if d == 0.0 {
        v.pop();
    }
    v
}

/// A face at one of its periodic images: index and image (zero in walled boxes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaceImage {
    pub face: u32,
    /// The polygon is the stored one plus image * period.
    pub image: [i8; 3],
}

/// The faces (and, periodic, their images) whose bounding box meets the box [lo, hi]; only the
/// axes flagged in `image_axes` are tried at shifted images. In face order, image order.
pub(crate) fn faces_meeting(
    t: &Tessellation,
    lo: V3,
    hi: V3,
    image_axes: [bool; 3],
    include_walls: bool,
) -> Vec<FaceImage> {
    let period = t.domain.side();
    let periodic = t.domain.periodic;
    let range = |axis: usize| -> std::ops::RangeInclusive<i8> {
        if periodic && image_axes[axis] {
            -1..=1
        } else {
            0..=0
        }
    };
    t.faces
        .par_iter()
        .enumerate()
        .flat_map_iter(|(k, f): (usize, &Face)| {
            let mut out = Vec::new();
            if !include_walls && matches!(f.neighbor(), crate::tessellate::Neighbor::Wall { .. }) {
                return out;
            }
            let vs = t.face_vertices(k);
            let mut bl = [f64::INFINITY; 3];
            let mut bh = [f64::NEG_INFINITY; 3];
            for v in vs {
                for c in 0..3 {
                    bl[c] = bl[c].min(v[c]);
                    bh[c] = bh[c].max(v[c]);
                }
            }
            // Shifts that overlap on each axis on its own, then their combinations.
            let mut ok = [[0i8; 3]; 3];
            let mut cnt = [0usize; 3];
            for c in 0..3 {
                for sh in range(c) {
                    let d = sh as f64 * period[c];
                    if bl[c] + d <= hi[c] && bh[c] + d >= lo[c] {
                        ok[c][cnt[c]] = sh;
                        cnt[c] += 1;
                    }
                }
                if cnt[c] == 0 {
                    return out;
                }
            }
            for &sx in &ok[0][..cnt[0]] {
                for &sy in &ok[1][..cnt[1]] {
                    for &sz in &ok[2][..cnt[2]] {
                        out.push(FaceImage {
                            face: k as u32,
                            image: [sx, sy, sz],
                        });
                    }
                }
            }
            out
        })
        .collect()
}

/// Calls `f(vertices, normal, offset)` with the polygon of a face image (translated only when
/// the image is not zero).
pub(crate) fn with_face<R>(
    t: &Tessellation,
    fi: FaceImage,
    f: impl FnOnce(&[V3], V3, f64) -> R,
) -> R {
    let k = fi.face as usize;
    let vs = t.face_vertices(k);
    let (normal, offset) = (t.face_normal(k), t.face_offset(k));
    if fi.image == [0; 3] {
        return f(&vs.to_vec(), normal, offset);
    }
    let p = t.domain.side();
    let d = [0, 1, 2].map(|c| fi.image[c] as f64 * p[c]);
    let moved: Vec<V3> = vs.iter().map(|&v| add(v, d)).collect();
    f(&moved, normal, offset + dot(normal, d))
}

/// The largest radius of a ball about `observer` inside the box (distance to the nearest wall).
pub(crate) fn inscribed_radius(t: &Tessellation, observer: V3) -> f64 {
    let d = t.domain;
    (0..3)
        .map(|c| (observer[c] - d.lo[c]).min(d.hi[c] - observer[c]))
        .fold(f64::INFINITY, f64::min)
}

/// Checks that a ball of radius `r` about `observer` lies in the box (no face exists beyond a
/// wall; a periodic ball larger than half the period would meet itself).
pub(crate) fn check_radius(
    t: &Tessellation,
    observer: V3,
    name: &'static str,
    r: f64,
) -> crate::Result<()> {
    let lim = inscribed_radius(t, observer);
    if !(r.is_finite() && r >= 0.0) {
        return Err(crate::Error::param(
            name,
            r,
            "must be a finite distance >= 0",
        ));
    }
    if r > lim {
        return Err(crate::Error::param(
            name,
            r,
            format!(
                "exceeds the distance {lim} from the observer to the nearest wall of the box: the section would leave the network"
            ),
        ));
    }
    Ok(())
}
