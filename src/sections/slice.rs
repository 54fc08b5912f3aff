//! The survey slice: seen from the observer, the region |Z| <= sqrt(X^2 + Y^2) tan(alpha/2)
//! (a double cone about the plane Z = 0, i.e. latitudes |b| <= alpha/2), limited to azimuth
//! strips and to distances r_min <= r <= r_max.
//!
//! For each face polygon, the part inside the slice is the set of the face's plane where all of
//! these hold: inside the polygon (clipped by the strip's two half-spaces), g_cone = Z^2 -
//! t^2 (X^2 + Y^2) <= 0 with t = tan(alpha/2), |x|^2 <= r_max^2, |x|^2 >= r_min^2. Its
//! boundary is made of pieces of each constraint's curve lying inside all the others: polygon
//! edges, circles (sphere meets plane) and conic arcs (cone meets plane). Every break point is
//! in closed form (quadratics, or A cos + B sin + C = 0 in the conic's azimuth parameter,
//! because the cone meets a sphere about its apex along the two planes Z = +-r sin(alpha/2)).
//! The area is Green's integral (1/2) n . (x - o) x dx along the oriented boundary: closed form
//! on segments and circles, adaptive Gauss-Kronrod on the conic's parametrisation
//! x(phi) = c d(phi) / (n . d(phi)), d the cone's generator at azimuth phi.

use super::{
    FaceImage, V3, add, check_radius, cross, dot, faces_meeting, norm, plane_basis, scale, sub,
    trig_roots, with_face,
};
use crate::numeric::{integrate_gk, quadratic_roots};
use crate::tessellate::Tessellation;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// The slice: observer, opening angle, azimuth strips and distance range.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Slice {
    pub observer: V3,
    /// Opening angle alpha in radians, in [0, pi): |latitude| <= alpha / 2.
    pub alpha: f64,
    /// Azimuth strips (start, end) in radians, end - start in (0, pi], measured
    /// counter-clockwise from +X about +Z.
    pub strips: Vec<(f64, f64)>,
    pub r_min: f64,
    pub r_max: f64,
}

/// Smallest nonzero opening angle of a slice, in degrees. Below it the face area inside the
/// slice loses digits to cancellation (measured on 300 seeds: relative error 1e-7 at 1e-4 deg,
/// 1e-4 at 1e-5 deg, 8 % at 1e-7 deg, a factor 45 at 1e-9 deg), so such slices are refused.
pub const MIN_ALPHA_DEG: f64 = 1e-3;

impl Slice {
    /// The paper's 2dFGRS-like slice: two strips of `width_deg` centred on azimuths 0 and 180
    /// deg, opening `alpha_deg`, distances [r_min, r_max].
    pub fn two_strips(
        observer: V3,
        alpha_deg: f64,
        width_deg: f64,
        r_min: f64,
        r_max: f64,
    ) -> crate::Result<Slice> {
        let w = width_deg.to_radians();
        let s = Slice {
            observer,
            alpha: alpha_deg.to_radians(),
            strips: vec![(-0.5 * w, 0.5 * w), (PI - 0.5 * w, PI + 0.5 * w)],
            r_min,
            r_max,
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks the parameters (angles, strips, distances).
    pub fn validate(&self) -> crate::Result<()> {
        use crate::Error;
        if !(self.alpha.is_finite() && self.alpha >= 0.0 && self.alpha < PI) {
            return Err(Error::param(
                "alpha",
                format!("{} deg", self.alpha.to_degrees()),
                "the opening angle must be in [0, 180) deg",
            ));
        }
        if self.alpha > 0.0 && self.alpha < MIN_ALPHA_DEG.to_radians() {
            return Err(Error::param(
                "alpha",
                format!("{} deg", self.alpha.to_degrees()),
                format!(
                    "a slice thinner than {MIN_ALPHA_DEG} deg loses the face area to rounding \
                     (0 gives the empty slice)"
                ),
            ));
        }
        for &(a, b) in &self.strips {
            let w = b - a;
            if !(a.is_finite() && b.is_finite() && w > 0.0 && w <= PI * (1.0 + 1e-15)) {
                return Err(Error::param(
                    "strip",
                    format!("[{}, {}] deg", a.to_degrees(), b.to_degrees()),
                    "a strip must be 0 < width <= 180 deg",
                ));
            }
        }
        if self.strips.is_empty() {
            return Err(Error::param("strips", 0, "at least one azimuth strip"));
        }
        if !(self.r_min.is_finite()
            && self.r_min >= 0.0
            && self.r_max.is_finite()
            && self.r_max > self.r_min)
        {
            return Err(Error::param(
                "r_max",
                format!("[{}, {}]", self.r_min, self.r_max),
                "distances must be finite with 0 <= r_min < r_max",
            ));
        }
        Ok(())
    }

    /// Volume of the slice: (sum of strip widths) * 2 sin(alpha/2) * (r_max^3 - r_min^3) / 3.
    pub fn volume(&self) -> f64 {
        let w: f64 = self.strips.iter().map(|s| s.1 - s.0).sum();
        w * 2.0 * (0.5 * self.alpha).sin() * (self.r_max.powi(3) - self.r_min.powi(3)) / 3.0
    }

    /// Whether a point lies in the slice (lattice hook: selects the face pixels of a slice).
    pub fn contains(&self, p: V3) -> bool {
        let x = sub(p, self.observer);
        let rho = x[0].hypot(x[1]);
        let r = norm(x);
        if x[2].abs() > rho * (0.5 * self.alpha).tan() || r < self.r_min || r > self.r_max {
            return false;
        }
        let phi = x[1].atan2(x[0]);
        self.strips
            .iter()
            .any(|&(a, b)| (phi - a).rem_euclid(TAU) <= b - a)
    }
}

/// One piece of a slice region's boundary, oriented with the region on its left (seen from
/// the face normal's side). Coordinates relative to the observer.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Piece {
    /// A part of a polygon edge (or of a strip's side wall).
    Segment { a: V3, b: V3 },
    /// An arc of the circle where a sphere r = radius meets the face's plane: centre + rho
    /// (cos t e1 + sin t e2) for t from t0 to t1.
    Circle {
        radius: f64,
        centre: V3,
        e1: V3,
        e2: V3,
        rho: f64,
        t0: f64,
        t1: f64,
    },
    /// An arc of the cone: c d(phi) / (n . d(phi)) with d = (cos a cos phi, cos a sin phi,
    /// sigma sin a), a = alpha/2, for phi from p0 to p1.
    Conic {
        n: V3,
        c: f64,
        half_angle: f64,
        sigma: f64,
        p0: f64,
        p1: f64,
    },
}

fn generator(phi: f64, half: f64, sigma: f64) -> V3 {
    let (ca, sa) = (half.cos(), half.sin());
    [ca * phi.cos(), ca * phi.sin(), sigma * sa]
}

fn conic_point(n: V3, c: f64, half: f64, sigma: f64, phi: f64) -> V3 {
    let d = generator(phi, half, sigma);
    scale(d, c / dot(n, d))
}

fn conic_derivative(n: V3, c: f64, half: f64, sigma: f64, phi: f64) -> V3 {
    let d = generator(phi, half, sigma);
    let ca = half.cos();
    let dd = [-ca * phi.sin(), ca * phi.cos(), 0.0];
    let den = dot(n, d);
    let dden = dot(n, dd);
    scale(sub(scale(dd, den), scale(d, dden)), c / (den * den))
}

impl Piece {
    /// The point at fraction s in [0, 1] along the piece.
    pub fn point(&self, s: f64) -> V3 {
        match *self {
            Piece::Segment { a, b } => add(a, scale(sub(b, a), s)),
            Piece::Circle {
                centre,
                e1,
                e2,
                rho,
                t0,
                t1,
                ..
            } => {
                let t = t0 + s * (t1 - t0);
                add(
                    centre,
                    add(scale(e1, rho * t.cos()), scale(e2, rho * t.sin())),
                )
            }
            Piece::Conic {
                n,
                c,
                half_angle,
                sigma,
                p0,
                p1,
            } => conic_point(n, c, half_angle, sigma, p0 + s * (p1 - p0)),
        }
    }

    /// Points along the piece (2 for a segment, `n + 1` for a curve).
    pub fn sample(&self, n: usize) -> Vec<V3> {
        let n = if matches!(self, Piece::Segment { .. }) {
            1
        } else {
            n.max(1)
        };
        (0..=n).map(|i| self.point(i as f64 / n as f64)).collect()
    }

    /// Kind as a short name (for CSV).
    pub fn kind(&self) -> &'static str {
        match self {
            Piece::Segment { .. } => "segment",
            Piece::Circle { .. } => "circle",
            Piece::Conic { .. } => "conic",
        }
    }
}

/// The part of one face inside the slice.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FaceInSlice {
    pub face: u32,
    pub image: [i8; 3],
    pub area: f64,
    /// Boundary pieces (relative to the observer), all strips together.
    pub pieces: Vec<Piece>,
}

/// Clips a convex polygon by the half-space h . x >= 0 (Sutherland-Hodgman).
fn clip_halfspace(poly: &[V3], h: V3) -> Vec<V3> {
    super::clip_polygon(poly, |x| dot(h, x))
}

/// The constraints of one region in one face's plane (observer at the origin).
struct Region<'a> {
    /// Convex polygon, counter-clockwise about n.
    poly: &'a [V3],
    n: V3,
    /// Plane offset n . x = c.
    c: f64,
    /// tan(alpha/2), alpha/2.
    t: f64,
    half: f64,
    r_min: f64,
    r_max: f64,
    /// Green's origin (a point of the polygon, for precision).
    o: V3,
}

impl Region<'_> {
    fn g_cone(&self, x: V3) -> f64 {
        x[2] * x[2] - self.t * self.t * (x[0] * x[0] + x[1] * x[1])
    }

    fn in_cone(&self, x: V3) -> bool {
        self.g_cone(x) <= 0.0
    }

    fn in_shell(&self, x: V3) -> bool {
        let r2 = dot(x, x);
        r2 <= self.r_max * self.r_max && r2 >= self.r_min * self.r_min
    }

    fn in_polygon(&self, x: V3) -> bool {
        let m = self.poly.len();
        (0..m).all(|k| {
            let p = self.poly[k];
            let e = sub(self.poly[(k + 1) % m], p);
            dot(cross(self.n, e), sub(x, p)) >= 0.0
        })
    }

    fn green_segment(&self, a: V3, b: V3) -> f64 {
        0.5 * dot(self.n, cross(sub(a, self.o), sub(b, self.o)))
    }

    /// Edge pieces: each polygon edge split where it meets the cone and the spheres.
    fn edges(&self, pieces: &mut Vec<Piece>) -> f64 {
        let m = self.poly.len();
        let tt = self.t * self.t;
        let mut area = 0.0;
        for k in 0..m {
            let p = self.poly[k];
            let q = self.poly[(k + 1) % m];
            let e = sub(q, p);
            let mut ts = vec![0.0, 1.0];
            let mut add_roots =
                |r: Vec<f64>| ts.extend(r.into_iter().filter(|&x| x > 0.0 && x < 1.0));
            add_roots(quadratic_roots(
                e[2] * e[2] - tt * (e[0] * e[0] + e[1] * e[1]),
                2.0 * (p[2] * e[2] - tt * (p[0] * e[0] + p[1] * e[1])),
                self.g_cone(p),
            ));
            for r in [self.r_min, self.r_max] {
                if r > 0.0 {
                    add_roots(quadratic_roots(
                        dot(e, e),
                        2.0 * dot(p, e),
                        dot(p, p) - r * r,
                    ));
                }
            }
            ts.sort_by(f64::total_cmp);
            for w in ts.windows(2) {
                if w[1] <= w[0] {
                    continue;
                }
                let mid = add(p, scale(e, 0.5 * (w[0] + w[1])));
                if self.in_cone(mid) && self.in_shell(mid) {
                    let a = add(p, scale(e, w[0]));
                    let b = add(p, scale(e, w[1]));
                    area += self.green_segment(a, b);
                    pieces.push(Piece::Segment { a, b });
                }
            }
        }
        area
    }

    /// Circle pieces for the sphere of radius r (outer: region inside; inner: outside).
    fn circle(&self, r: f64, outer: bool, pieces: &mut Vec<Piece>) -> f64 {
        let rho2 = r * r - self.c * self.c;
        if rho2.is_nan() || rho2 <= 0.0 {
            return 0.0;
        }
        let rho = rho2.sqrt();
        let centre = scale(self.n, self.c);
        let (e1, e2) = plane_basis(self.n);
        let mut ts = Vec::new();
        let m = self.poly.len();
        for k in 0..m {
            let p = self.poly[k];
            let l = cross(sub(self.poly[(k + 1) % m], p), self.n);
            ts.extend(trig_roots(
                rho * dot(l, e1),
                rho * dot(l, e2),
                dot(l, sub(centre, p)),
            ));
        }
        if self.t.is_finite() {
            let zs = r * self.half.sin();
            for z in [zs, -zs] {
                ts.extend(trig_roots(rho * e1[2], rho * e2[2], centre[2] - z));
            }
        }
        let pt = |th: f64| {
            add(
                centre,
                add(scale(e1, rho * th.cos()), scale(e2, rho * th.sin())),
            )
        };
        let w = sub(centre, self.o);
        let (w1, w2) = (dot(w, e1), dot(w, e2));
        let prim = |th: f64| 0.5 * (rho * (w1 * th.sin() - w2 * th.cos()) + rho2 * th);
        let intervals = cyclic_intervals(&mut ts);
        let mut area = 0.0;
        for (a, b) in intervals {
            if b <= a {
                continue;
            }
            let mid = pt(0.5 * (a + b));
            let other_ok = if outer {
                dot(mid, mid) >= self.r_min * self.r_min
            } else {
                dot(mid, mid) <= self.r_max * self.r_max
            };
            if self.in_polygon(mid) && self.in_cone(mid) && other_ok {
                let (t0, t1) = if outer { (a, b) } else { (b, a) };
                area += prim(t1) - prim(t0);
                pieces.push(Piece::Circle {
                    radius: r,
                    centre,
                    e1,
                    e2,
                    rho,
                    t0,
                    t1,
                });
            }
        }
        area
    }

    /// Cone pieces on both sheets (sigma = +1, -1), for a plane not through the apex.
    fn conic(&self, pieces: &mut Vec<Piece>, tol: f64) -> f64 {
        let (n, c, half) = (self.n, self.c, self.half);
        let (ca, sa) = (half.cos(), half.sin());
        let mut area = 0.0;
        for sigma in [1.0, -1.0] {
            // n . d = A cos + B sin + C.
            let (an, bn, cn) = (ca * n[0], ca * n[1], sigma * sa * n[2]);
            let mut ps = trig_roots(an, bn, cn);
            let m = self.poly.len();
            for k in 0..m {
                let p = self.poly[k];
                let l = cross(sub(self.poly[(k + 1) % m], p), n);
                let kk = dot(l, p);
                ps.extend(trig_roots(
                    ca * (c * l[0] - kk * n[0]),
                    ca * (c * l[1] - kk * n[1]),
                    sigma * sa * (c * l[2] - kk * n[2]),
                ));
            }
            for r in [self.r_min, self.r_max] {
                if r > 0.0 {
                    ps.extend(trig_roots(an, bn, cn - c / r));
                }
            }
            let intervals = cyclic_intervals(&mut ps);
            for (a, b) in intervals {
                if b <= a {
                    continue;
                }
                let phm = 0.5 * (a + b);
                let den = an * phm.cos() + bn * phm.sin() + cn;
                if (den * c).is_nan() || den * c <= 0.0 {
                    continue;
                }
                let mid = conic_point(n, c, half, sigma, phm);
                if !(self.in_polygon(mid) && self.in_shell(mid)) {
                    continue;
                }
                // Orientation: along n x grad(g_cone) (region g <= 0 on the left).
                let grad = [
                    -2.0 * self.t * self.t * mid[0],
                    -2.0 * self.t * self.t * mid[1],
                    2.0 * mid[2],
                ];
                let tang = cross(n, grad);
                let dx = conic_derivative(n, c, half, sigma, phm);
                let (p0, p1) = if dot(tang, dx) >= 0.0 { (a, b) } else { (b, a) };
                let o = self.o;
                let f = |ph: f64| {
                    let x = conic_point(n, c, half, sigma, ph);
                    let dx = conic_derivative(n, c, half, sigma, ph);
                    let xo = sub(x, o);
                    (0.5 * dot(n, cross(xo, dx)), (norm(x) + norm(xo)) * norm(dx))
                };
                area += integrate_gk(&f, p0, p1, tol);
                pieces.push(Piece::Conic {
                    n,
                    c,
                    half_angle: half,
                    sigma,
                    p0,
                    p1,
                });
            }
        }
        area
    }

    /// Cone pieces for a plane through the apex (c = 0): the cone meets the plane in rays from
    /// the observer along the generators with n . d = 0.
    fn conic_through_apex(&self, pieces: &mut Vec<Piece>) -> f64 {
        let (ca, sa) = (self.half.cos(), self.half.sin());
        let n = self.n;
        let mut area = 0.0;
        // Far enough to leave the polygon.
        let reach = self.poly.iter().map(|&v| norm(v)).fold(0.0f64, f64::max) * 2.0 + 1.0;
        for sigma in [1.0, -1.0] {
            for phi in trig_roots(ca * n[0], ca * n[1], sigma * sa * n[2]) {
                let d = generator(phi, self.half, sigma);
                let far = scale(d, reach);
                let mut ts = vec![0.0, 1.0];
                let m = self.poly.len();
                for k in 0..m {
                    let p = self.poly[k];
                    let l = cross(sub(self.poly[(k + 1) % m], p), n);
                    let den = dot(l, far);
                    if den != 0.0 {
                        ts.push(dot(l, p) / den);
                    }
                }
                for r in [self.r_min, self.r_max] {
                    if r > 0.0 {
                        ts.push(r / reach);
                    }
                }
                ts.retain(|&x| (0.0..=1.0).contains(&x));
                ts.sort_by(f64::total_cmp);
                for w in ts.windows(2) {
                    if w[1] <= w[0] {
                        continue;
                    }
                    let mid = scale(far, 0.5 * (w[0] + w[1]));
                    if !(self.in_polygon(mid) && self.in_shell(mid)) {
                        continue;
                    }
                    let grad = [
                        -2.0 * self.t * self.t * mid[0],
                        -2.0 * self.t * self.t * mid[1],
                        2.0 * mid[2],
                    ];
                    let (a, b) = (scale(far, w[0]), scale(far, w[1]));
                    let (a, b) = if dot(cross(n, grad), d) >= 0.0 {
                        (a, b)
                    } else {
                        (b, a)
                    };
                    area += self.green_segment(a, b);
                    pieces.push(Piece::Segment { a, b });
                }
            }
        }
        area
    }
}

/// Quick rejections (no allocation): plane beyond r_max, polygon within r_min, polygon inside
/// one nappe of the polar cones (a convex set), polygon outside every strip. True only when
/// the polygon has no part in the slice.
fn slice_rejects(vs: &[V3], n: V3, offset: f64, s: &Slice) -> bool {
    let c = offset - dot(n, s.observer);
    if c.abs() > s.r_max {
        return true;
    }
    let t = (0.5 * s.alpha).tan();
    let (mut far, mut all_above, mut all_below) = (0.0f64, true, true);
    for &v in vs {
        let x = sub(v, s.observer);
        far = far.max(dot(x, x));
        let lim = t * x[0].hypot(x[1]);
        all_above &= x[2] > lim;
        all_below &= -x[2] > lim;
    }
    if far.sqrt() < s.r_min || all_above || all_below {
        return true;
    }
    let outside = |h: V3| vs.iter().all(|&v| dot(h, sub(v, s.observer)) < 0.0);
    s.strips
        .iter()
        .all(|&(p0, p1)| outside([-p0.sin(), p0.cos(), 0.0]) || outside([p1.sin(), -p1.cos(), 0.0]))
}

/// The part of a convex polygon (counter-clockwise about the unit normal `n`, plane
/// `n . x = offset`, global coordinates) inside the slice: exact area and boundary pieces.
pub fn polygon_in_slice(vs: &[V3], n: V3, offset: f64, s: &Slice) -> (f64, Vec<Piece>) {
    polygon_in_slice_tol(vs, n, offset, s, 1e-15)
}

/// [`polygon_in_slice`] with the conic arcs' quadrature tolerance `rel_tol` x (polygon size)^2
/// (the other boundary pieces are closed forms).
pub(crate) fn polygon_in_slice_tol(
    vs: &[V3],
    n: V3,
    offset: f64,
    s: &Slice,
    rel_tol: f64,
) -> (f64, Vec<Piece>) {
    let mut pieces = Vec::new();
    let mut area = 0.0;
    if s.alpha == 0.0 || vs.len() < 3 {
        return (0.0, pieces);
    }
    if slice_rejects(vs, n, offset, s) {
        return (0.0, pieces);
    }
    let c = offset - dot(n, s.observer);
    let t = (0.5 * s.alpha).tan();
    let local: Vec<V3> = vs.iter().map(|&v| sub(v, s.observer)).collect();
    let size = local
        .iter()
        .map(|&v| norm(sub(v, local[0])))
        .fold(0.0f64, f64::max);
    for &(p0, p1) in &s.strips {
        let mut q = clip_halfspace(&local, [-p0.sin(), p0.cos(), 0.0]);
        if q.is_empty() {
            continue;
        }
        q = clip_halfspace(&q, [p1.sin(), -p1.cos(), 0.0]);
        if q.is_empty() {
            continue;
        }
        let region = Region {
            poly: &q,
            n,
            c,
            t,
            half: 0.5 * s.alpha,
            r_min: s.r_min,
            r_max: s.r_max,
            o: q[0],
        };
        area += region.edges(&mut pieces);
        area += region.circle(s.r_max, true, &mut pieces);
        if s.r_min > 0.0 {
            area += region.circle(s.r_min, false, &mut pieces);
        }
        if c == 0.0 {
            area += region.conic_through_apex(&mut pieces);
        } else {
            area += region.conic(&mut pieces, rel_tol * size * size);
        }
    }
    (area.max(0.0), pieces)
}

/// Every face's part in the slice (faces with a non-empty part only), in face order.
///
/// ```
/// use voronet::{Domain, Options, Slice, Tessellation, slice_section};
/// let d = Domain::cube(1.0, true)?;
/// let seeds = voronet::seeds::try_poisson(2000, &d, 7)?;
/// let t = Tessellation::new(&d, &seeds, &Options::default())?;
/// // Two 75 deg strips, opening 30 deg, distances 0.05-0.45 from the box centre.
/// let s = Slice::two_strips([0.5; 3], 30.0, 75.0, 0.05, 0.45)?;
/// let faces = slice_section(&t, &s)?;
/// let area: f64 = faces.iter().map(|f| f.area).sum();
/// // Face area per volume S_V = 2.9105 n^(1/3); the slice's volume is
/// // 2 w (r1^3 - r0^3) / 3 * 2 sin(alpha / 2), about 80 cells' worth: within 20%.
/// let vol = 2.0 * 75f64.to_radians() * (0.45f64.powi(3) - 0.05f64.powi(3)) / 3.0
///     * 2.0 * 15f64.to_radians().sin();
/// let expected = voronet::stats::poisson_voronoi::face_area_per_volume(2000.0) * vol;
/// assert!((area / expected - 1.0).abs() < 0.2, "{area} vs {expected}");
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn slice_section(t: &Tessellation, s: &Slice) -> crate::Result<Vec<FaceInSlice>> {
    s.validate()?;
    check_radius(t, s.observer, "r_max", s.r_max)?;
    let lo = s.observer.map(|x| x - s.r_max);
    let hi = s.observer.map(|x| x + s.r_max);
    let placed = faces_meeting(t, lo, hi, [true; 3], false);
    Ok(placed
        .par_iter()
        .filter_map(|&fi: &FaceImage| {
            let (area, pieces) = with_face(t, fi, |vs, n, off| polygon_in_slice(vs, n, off, s));
            (!pieces.is_empty()).then_some(FaceInSlice {
                face: fi.face,
                image: fi.image,
                area,
                pieces,
            })
        })
        .collect())
}

/// Face area within the slice per distance shell [edges[k], edges[k+1]] (clipped to the
/// slice's [r_min, r_max]); for a sampler that needs area within slice x [z, z + dz].
pub fn area_per_shell(vs: &[V3], n: V3, offset: f64, s: &Slice, edges: &[f64]) -> Vec<f64> {
    area_per_shell_tol(vs, n, offset, s, edges, 1e-15)
}

/// [`area_per_shell`] with the conic quadrature tolerance of [`polygon_in_slice_tol`].
pub(crate) fn area_per_shell_tol(
    vs: &[V3],
    n: V3,
    offset: f64,
    s: &Slice,
    edges: &[f64],
    rel_tol: f64,
) -> Vec<f64> {
    // One quick rejection for the whole slice first (most faces of a network miss a thin
    // slice): no shell can hold area when the whole slice holds none.
    if slice_rejects(vs, n, offset, s) {
        return vec![0.0; edges.len().saturating_sub(1)];
    }
    let rmax_v = vs
        .iter()
        .map(|&v| norm(sub(v, s.observer)))
        .fold(0.0f64, f64::max);
    let dmin = (offset - dot(n, s.observer)).abs();
    edges
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0].max(s.r_min), w[1].min(s.r_max));
            if b <= a || a > rmax_v || b < dmin {
                return 0.0;
            }
            let sub = Slice {
                r_min: a,
                r_max: b,
                ..s.clone()
            };
            polygon_in_slice_tol(vs, n, offset, &sub, rel_tol).0
        })
        .collect()
}

/// The arcs between consecutive angles of a circle (sorted and deduplicated in place), the last
/// one wrapping past 2 pi; the whole circle when there are no angles.
fn cyclic_intervals(ts: &mut Vec<f64>) -> Vec<(f64, f64)> {
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    if ts.is_empty() {
        return vec![(0.0, TAU)];
    }
    (0..ts.len())
        .map(|i| {
            (
                ts[i],
                if i + 1 < ts.len() {
                    ts[i + 1]
                } else {
                    ts[0] + TAU
                },
            )
        })
        .collect()
}
