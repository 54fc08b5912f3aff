//! An exact incremental 3D Delaunay triangulation and its dual Voronoi cells (issue 13,
//! session 10: the first step of the Delaunay-dual engine; docs/engine.md, docs/exactness.md).
//!
//! Points are the seeds (walled box) or the seeds and their periodic images within a margin
//! (periodic box), each a seed index and an integer shift, so every predicate is evaluated on
//! the exact input with the engine's own machinery ([`crate::geometry`]: the certified float
//! filter, then big integers): the orientation of (a, b, c, d) is the sign of W of the bisectors
//! of a with b, c, d, and "p lies strictly inside the circumsphere of (a, b, c, d)" is "the
//! vertex of those bisectors lies strictly outside the half-space of a's bisector with p",
//! the clipping engine's side test. Exactly co-spherical cases are decided by a symbolic
//! perturbation of the lifted heights ordered by point id (Devillers and Teillaud), so the
//! triangulation is always defined; the cells whose star touches such a case are recognised
//! (a tetrahedron whose neighbour's apex lies exactly on its circumsphere) and are not built
//! from the dual.
//!
//! The hull is an enclosing tetrahedron of four extra points (seed indices n..n+4 of an
//! extended seed array), far enough that each of its vertices' bisectors with any seed leaves
//! the whole box on the seed's side (docs/exactness.md, "The Delaunay-dual engine").
//!
//! Insertion is Bowyer-Watson in Morton order: a visibility walk from the last tetrahedron
//! locates the point, the cavity (the tetrahedra in conflict, perturbed) is grown from it, and
//! the new tetrahedra join the point to the cavity's boundary faces as the search finds them.
//! Each new tetrahedron caches a [`Sphere`] (the centre in global coordinates and certified
//! bounds of the squared radius) for the float conflict filter that decides before the exact
//! test (docs/exactness.md, "The sphere filter"), computed without the circumcentre's
//! permanents ("The lazy circumcentre"); its circumcentre as a [`Vertex`] of the bisectors of
//! its first vertex is computed only for the surviving tetrahedra (`classify`: shared by the
//! four dual cells it bounds) and on demand for an undecided conflict test.

use crate::cell::{Measures, Polyhedron};
use crate::error::{Error, Result};
use crate::geometry::{self, Frame, Plane, PlaneId, U, Vertex};

const NONE: u32 = u32::MAX;
/// 2^-1066 bounds the underflow errors of the orientation filter: each of its 18 products
/// may lose 2^-1075 absolutely, multiplied by further factors of magnitude at most
/// 2 (1 + m)^2, m the largest row norm.
const TINY: f64 = f64::from_bits(1 << 8);
/// The weight kappa = 2^-30 of the arithmetic-geometric split of the sphere filter
/// (docs/exactness.md, "The sphere filter"): 2 sqrt(S) h <= kappa S + h^2 / kappa.
const KAPPA: f64 = 1.0 / (1u64 << 30) as f64;
/// The sphere filter's relative factor: kappa plus the roundings of S and R (16u).
const SPHERE_REL: f64 = KAPPA + 16.0 * U;
/// The sphere filter's factor of the squared absolute errors: 1 + 1/kappa, plus 1 for the
/// roundings of the error terms themselves.
const SPHERE_ABS: f64 = (1u64 << 30) as f64 + 2.0;
/// Magnitude limit of the sphere filter's cached bounds (beyond it the filter never decides).
const SPHERE_MAX: f64 = 1.0e300;

/// A point in global coordinates as computed, fl(s + kL), with `rho` bounding the L2 distance
/// to the exact point (docs/exactness.md, "The sphere filter").
#[derive(Clone, Copy, Debug)]
pub(crate) struct Query {
    x: [f64; 3],
    rho: f64,
    /// 2 (1 + 1/kappa) rho^2 + eta: the query's share of the filter's absolute error.
    q: f64,
}

/// A tetrahedron's circumsphere for the float conflict filter: the centre in global
/// coordinates as computed, and the bounds `lo` and `hi` of the squared radius such that
/// S (1 + rel) + q < lo certifies the query strictly inside and S (1 - rel) - q > hi strictly
/// outside, S the computed squared distance of the query from `c` (docs/exactness.md).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sphere {
    c: [f64; 3],
    lo: f64,
    hi: f64,
}

impl Sphere {
    /// The certified conflict decision: `Some(true)` when the query is strictly inside the
    /// circumsphere, `Some(false)` strictly outside, `None` when the bound does not decide
    /// (then the exact test does; NaN never decides).
    #[inline(always)]
    fn test(&self, q: &Query) -> Option<bool> {
        let d = [self.c[0] - q.x[0], self.c[1] - q.x[1], self.c[2] - q.x[2]];
        let s = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if s * (1.0 - SPHERE_REL) - q.q > self.hi {
            Some(false)
        } else if s * (1.0 + SPHERE_REL) + q.q < self.lo {
            Some(true)
        } else {
            None
        }
    }
}

/// A vertex of the triangulation: seed `j` (of the extended seed array) translated by `shift`
/// periods.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Point {
    pub j: u32,
    pub shift: [i8; 3],
}

/// Tetrahedron flags (`Delaunay::flags`).
/// A vertex of the enclosing tetrahedron.
pub(crate) const SUPER: u8 = 1;
/// A neighbour's apex lies exactly on the circumsphere (exactly co-spherical points).
pub(crate) const COSPHERICAL: u8 = 2;
/// Walled: the circumcentre is not certainly strictly inside the box. Periodic: the
/// circumsphere is not certainly inside the region whose images are all included.
pub(crate) const OUTSIDE: u8 = 4;
/// Walled, triangulated by chunks: the circumsphere is not certainly inside the region on its
/// inner sides (seeds beyond it may lie in the sphere).
pub(crate) const HALO: u8 = 8;

/// What the dual gives for one cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum CellKind {
    /// The cell was built from the dual (no degeneracy, no wall, certified star).
    Dual,
    /// Clip the starting box by exactly these Delaunay neighbours (`Delaunay::neighbours`):
    /// walls, co-spherical stars, hull cells.
    Clip,
    /// The star is not certified (periodic, outside the imaged region): use the clipping
    /// engine with its own neighbour search.
    Search,
}

/// Counts of the construction (for the measurements of docs/engine.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DelaunayStats {
    /// Points triangulated (seeds and periodic images, without the enclosing tetrahedron).
    pub points: usize,
    /// Tetrahedra of the final triangulation (with those of the enclosing tetrahedron).
    pub tetrahedra: usize,
    /// Insphere tests that were exactly zero and decided by the perturbation.
    pub perturbed: usize,
}

/// The input of the triangulation: the extended seeds (input seeds, then the four vertices of
/// the enclosing tetrahedron), their bounds (for the underflow slack) and the points.
pub(crate) struct Geo {
    ext: Vec<[f64; 3]>,
    lo: [f64; 3],
    hi: [f64; 3],
    period: [f64; 3],
    eta: f64,
    pts: Vec<Point>,
    /// Point id of each input seed's own (unshifted) point.
    orig: Vec<u32>,
    /// The box (walled) or the certified imaged region, shrunk by the rounding of the image
    /// coordinates (periodic).
    region_lo: [f64; 3],
    region_hi: [f64; 3],
    /// Walled: the halo's inner sides (a circumsphere must lie above `cover_lo` and below
    /// `cover_hi`; infinite on the sides at a wall and for a periodic box).
    cover_lo: [f64; 3],
    cover_hi: [f64; 3],
    /// Walled with an inner side: the hull of the triangulated points is not the box's.
    chunked: bool,
    periodic: bool,
}

/// The region a triangulation covers ([`Delaunay::build_points`]): every point (seed or
/// image) whose computed coordinates lie in `[lo, hi]` is triangulated; `inner[c][s]`
/// (walled) marks the sides (axis c, low s = 0 or high s = 1) inside the box, where seeds are
/// missing beyond the region.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Region {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub inner: [[bool; 2]; 3],
}

impl Geo {
    /// The extended frame: predicates on any two points of the triangulation.
    pub(crate) fn frame(&self) -> Frame<'_> {
        Frame {
            seeds: &self.ext,
            lo: self.lo,
            hi: self.hi,
            period: self.period,
        }
    }

    /// Point `p` seen from point `base`: the bisector identity of `base`'s seed.
    #[inline]
    fn rel(&self, base: u32, p: u32) -> PlaneId {
        let (b, q) = (self.pts[base as usize], self.pts[p as usize]);
        PlaneId::Bisector {
            j: q.j,
            shift: [0, 1, 2].map(|c| q.shift[c] - b.shift[c]),
        }
    }

    #[inline]
    fn plane(&self, fr: &Frame, base: u32, p: u32) -> Plane {
        Plane::new(fr, self.pts[base as usize].j as usize, self.rel(base, p))
    }

    /// Point `p` relative to point `base` in floats, with a bound of each coordinate's error:
    /// t1 = fl(s_p - s_b) (error <= u |t1| / (1 - u)), kL exact (|k| <= 2), t = fl(t1 + kL)
    /// (error <= u |t| / (1 - u)); 2u (|t1| + |t|) bounds the sum (no underflow error in a sum).
    #[inline(always)]
    fn diff(&self, base: u32, p: u32) -> ([f64; 3], [f64; 3]) {
        let (b, q) = (self.pts[base as usize], self.pts[p as usize]);
        let (sb, sq) = (self.ext[b.j as usize], self.ext[q.j as usize]);
        let mut d = [0.0; 3];
        let mut e = [0.0; 3];
        for c in 0..3 {
            let t1 = sq[c] - sb[c];
            let k = (q.shift[c] - b.shift[c]) as f64;
            let t = t1 + k * self.period[c];
            d[c] = t;
            e[c] = 2.0 * U * (t1.abs() + t.abs());
        }
        (d, e)
    }

    /// The float filter of the orientation (docs/exactness.md, "The Delaunay-dual engine"):
    /// the sign of det(b - a, c - a, d - a) when certain, else `None`.
    #[inline]
    fn orient_filter(&self, t: [u32; 4]) -> Option<i8> {
        det_filter(
            self.diff(t[0], t[1]),
            self.diff(t[0], t[2]),
            self.diff(t[0], t[3]),
        )
    }

    /// Exact orientation of (a, b, c, d): the sign of det(b - a, c - a, d - a).
    #[inline]
    fn orient(&self, fr: &Frame, t: [u32; 4]) -> i8 {
        match self.orient_filter(t) {
            Some(s) => s,
            None => self.orient_exact(fr, t),
        }
    }

    /// The orientation by the bisector planes (`geometry::w_sign`: its own filter, then
    /// big integers).
    #[inline(never)]
    fn orient_exact(&self, fr: &Frame, t: [u32; 4]) -> i8 {
        let pb = self.plane(fr, t[0], t[1]);
        let pc = self.plane(fr, t[0], t[2]);
        let pd = self.plane(fr, t[0], t[3]);
        geometry::w_sign(
            fr,
            self.pts[t[0] as usize].j as usize,
            &pb,
            &pc,
            &pd,
            self.eta,
        )
    }

    /// The circumcentre of a positively oriented tetrahedron as the vertex of its first
    /// point's bisectors with the other three ([`Geo::circumcentre_of`]).
    fn circumcentre(&self, fr: &Frame, t: [u32; 4]) -> Result<Vertex> {
        let pb = self.plane(fr, t[0], t[1]);
        let pc = self.plane(fr, t[0], t[2]);
        let pd = self.plane(fr, t[0], t[3]);
        self.circumcentre_of(fr, t, [&pb, &pc, &pd])
    }

    /// The circumcentre of tetrahedron `t` from the bisectors of its first point with the
    /// other three: the homogeneous coordinates as computed ([`Vertex::homogeneous`]), valid
    /// for the side filter because the exact W is checked positive here (an error if the
    /// tetrahedron is not positively oriented: never for a correct insertion; the check is
    /// one determinant). Used on demand (an undecided conflict test, the enclosing
    /// tetrahedron, tests); `classify` computes the survivors' own (then [`Vertex::accurate`]).
    #[inline(never)]
    fn circumcentre_of(&self, fr: &Frame, t: [u32; 4], pl: [&Plane; 3]) -> Result<Vertex> {
        let s = self.pts[t[0] as usize].j as usize;
        let (h, p) = Vertex::homogeneous(pl[0], pl[1], pl[2]);
        // the sign of W as `geometry::w_sign` decides it: h[3] and p[3] are `normals_det` of
        // the same planes (bit for bit), so the filter is the same, the exact sign otherwise
        let slack = geometry::FILTER_DET * p[3] + self.eta;
        if !(h[3] > slack) && geometry::exact_w_sign(fr, s, [pl[0].id, pl[1].id, pl[2].id]) <= 0 {
            return Err(Error::Internal(format!(
                "Delaunay: tetrahedron {t:?} is not positively oriented"
            )));
        }
        Ok(Vertex { h, p })
    }

    /// Exact insphere sign: +1 when `p` is strictly inside the circumsphere of `t`, 0 on it.
    #[inline]
    fn insphere(&self, fr: &Frame, t: &[u32; 4], cc: &Vertex, p: u32) -> i8 {
        self.insphere_q(fr, t, cc, &self.plane(fr, t[0], p))
    }

    /// As [`Geo::insphere`], with the plane of `t[0]`'s bisector with the query given.
    #[inline]
    fn insphere_q(&self, fr: &Frame, t: &[u32; 4], cc: &Vertex, q: &Plane) -> i8 {
        let ids = [
            self.rel(t[0], t[1]),
            self.rel(t[0], t[2]),
            self.rel(t[0], t[3]),
        ];
        geometry::side_eta(fr, self.pts[t[0] as usize].j as usize, cc, ids, q, self.eta)
    }

    /// The conflict test of Bowyer-Watson, with the symbolic perturbation of the lifted
    /// heights (point id = priority) when the exact sign is 0: the point of highest priority
    /// among the five decides; if it is `p`, `p` is outside; if it is vertex k of `t`, the
    /// sign is the orientation of `t` with vertex k replaced by `p` (Devillers and Teillaud,
    /// as CGAL's `side_of_oriented_sphere`); two rounds always decide for distinct points.
    fn conflict(
        &self,
        fr: &Frame,
        t: &[u32; 4],
        cc: &Vertex,
        p: u32,
        q: &Plane,
        perturbed: &mut usize,
    ) -> Result<bool> {
        let s = self.insphere_q(fr, t, cc, q);
        if s != 0 {
            return Ok(s > 0);
        }
        *perturbed += 1;
        let mut ids = [t[0], t[1], t[2], t[3], p];
        ids.sort_unstable_by(|a, b| b.cmp(a));
        for q in ids {
            if q == p {
                return Ok(false);
            }
            let k = t.iter().position(|&x| x == q).unwrap_or(0);
            let mut u = *t;
            u[k] = p;
            let o = self.orient(fr, u);
            if o != 0 {
                return Ok(o > 0);
            }
        }
        Err(Error::Internal(
            "Delaunay: perturbation undecided (duplicate points)".into(),
        ))
    }

    /// Point `p` in global coordinates for the sphere filter: fl(s + kL) (kL exact, |k| <= 1;
    /// one rounding, none with an underflow error since it is a sum: |x~_c - x_c| <= u |x~_c|),
    /// rho = u |x~|_1 (1 + 4u) + eta >= the L2 error (eta covers the underflow of u |x~_c|).
    #[inline(always)]
    fn query(&self, p: u32) -> Query {
        let q = self.pts[p as usize];
        let s = self.ext[q.j as usize];
        let x = [0, 1, 2].map(|c| s[c] + q.shift[c] as f64 * self.period[c]);
        let rho = U * (x[0].abs() + x[1].abs() + x[2].abs()) * (1.0 + 4.0 * U) + self.eta;
        let q = 2.0 * SPHERE_ABS * rho * rho * (1.0 + 4.0 * U) + self.eta;
        Query { x, rho, q }
    }

    /// The cached circumsphere of a tetrahedron whose first point is `a` (global coordinates
    /// and error of `a` in `qa`), given its circumcentre in `a`'s frame as computed, `x`, with
    /// `e` >= |x~ - x|_1 (docs/exactness.md, "The sphere filter"): c~ = fl(a~ + x~),
    /// g = (rho_a + e + u |c~|_1)(1 + 8u) + eta bounds |c~ - c|_2, R = fl(|x~|^2), and
    /// lo, hi = R (1 -+ rel) -+ 3 (1 + 1/kappa) g^2 (1 + 4u) -+ eta; non-finite or beyond
    /// `SPHERE_MAX`: never decides.
    #[inline(always)]
    fn sphere(&self, qa: &Query, x: [f64; 3], e: f64) -> Sphere {
        let c = [qa.x[0] + x[0], qa.x[1] + x[1], qa.x[2] + x[2]];
        let g =
            (qa.rho + e + U * (c[0].abs() + c[1].abs() + c[2].abs())) * (1.0 + 8.0 * U) + self.eta;
        let r = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
        let gg = 3.0 * SPHERE_ABS * g * g * (1.0 + 4.0 * U) + self.eta;
        let lo = r * (1.0 - SPHERE_REL) - gg;
        let hi = r * (1.0 + SPHERE_REL) + gg;
        // `<` is false for NaN
        if hi < SPHERE_MAX && lo > -SPHERE_MAX {
            Sphere { c, lo, hi }
        } else {
            Sphere {
                c,
                lo: f64::NEG_INFINITY,
                hi: f64::INFINITY,
            }
        }
    }

    /// The float filter's circumsphere of tetrahedron `t` (first point's global coordinates
    /// in `qa`) from the bisector planes of its first point with the other three, without the
    /// circumcentre's permanents (docs/exactness.md, "The lazy circumcentre"): X, Y, Z, W as
    /// [`Vertex::homogeneous`] computes them, the permanents replaced by the upper bounds of
    /// [`Vertex::permanent_bounds`], the position by one reciprocal. Checks that the exact W
    /// is positive (an error if not: never for a correct insertion; the float bound decides
    /// all but slivers, else the exact sign). A sphere whose W is not certainly away from
    /// zero never decides.
    #[inline(always)]
    fn new_sphere(&self, fr: &Frame, qa: &Query, t: [u32; 4], pl: [&Plane; 3]) -> Result<Sphere> {
        let h = Vertex::homogeneous_h(pl[0], pl[1], pl[2]);
        let (px, pw) = Vertex::permanent_bounds(pl[0], pl[1], pl[2]);
        let slack = geometry::FILTER_DET * pw + self.eta;
        if !(h[3] > slack) {
            let s = self.pts[t[0] as usize].j as usize;
            if geometry::exact_w_sign(fr, s, [pl[0].id, pl[1].id, pl[2].id]) <= 0 {
                return Err(Error::Internal(format!(
                    "Delaunay: tetrahedron {t:?} is not positively oriented"
                )));
            }
        }
        Ok(
            match Vertex::reciprocal_position(&h, h[3], 3.0 * px, pw, self.eta) {
                Some((x, e)) => self.sphere(qa, x, e),
                None => Sphere {
                    c: [0.0; 3],
                    lo: f64::NEG_INFINITY,
                    hi: f64::INFINITY,
                },
            },
        )
    }

    /// [`Geo::new_sphere`] of tetrahedron `t` with its planes computed here (the enclosing
    /// tetrahedron, tests).
    fn tet_sphere(&self, fr: &Frame, t: [u32; 4]) -> Result<Sphere> {
        let pb = self.plane(fr, t[0], t[1]);
        let pc = self.plane(fr, t[0], t[2]);
        let pd = self.plane(fr, t[0], t[3]);
        self.new_sphere(fr, &self.query(t[0]), t, [&pb, &pc, &pd])
    }

    /// Circumcentre of `cc` (relative to point `base`) in global coordinates, with a bound of
    /// its error per coordinate, and a bound of the circumradius.
    fn global_centre(&self, base: u32, cc: &Vertex) -> ([f64; 3], [f64; 3], f64) {
        let b = self.pts[base as usize];
        let s = self.ext[b.j as usize];
        let x = cc.position();
        let e = cc.position_error(self.eta);
        let r = cc.distance_bound(self.eta);
        let mut g = [0.0; 3];
        let mut err = [0.0; 3];
        for c in 0..3 {
            let kl = b.shift[c] as f64 * self.period[c];
            let sb = s[c] + kl;
            g[c] = sb + x[c];
            // fl(p + kL): u |p + kL| <= u (|p| + |kL|); the sum: u |g~|; the position: e
            err[c] = e + 2.0 * U * (s[c].abs() + kl.abs() + g[c].abs());
        }
        (g, err, r)
    }
}

/// The float filter of a 3x3 determinant whose rows r~ are computed with per-coordinate error
/// bounds e (docs/exactness.md, "The Delaunay-dual engine"): the sign of det(r) when certain,
/// else `None`.
#[inline]
fn det_filter(
    (r1, e1): ([f64; 3], [f64; 3]),
    (r2, e2): ([f64; 3], [f64; 3]),
    (r3, e3): ([f64; 3], [f64; 3]),
) -> Option<i8> {
    let m0 = r2[1] * r3[2] - r2[2] * r3[1];
    let m1 = r2[2] * r3[0] - r2[0] * r3[2];
    let m2 = r2[0] * r3[1] - r2[1] * r3[0];
    let det = r1[0] * m0 + r1[1] * m1 + r1[2] * m2;
    let perm = r1[0].abs() * ((r2[1] * r3[2]).abs() + (r2[2] * r3[1]).abs())
        + r1[1].abs() * ((r2[2] * r3[0]).abs() + (r2[0] * r3[2]).abs())
        + r1[2].abs() * ((r2[0] * r3[1]).abs() + (r2[1] * r3[0]).abs());
    let l1 = |r: [f64; 3]| r[0].abs() + r[1].abs() + r[2].abs();
    let (a1, a2, a3) = (l1(r1), l1(r2), l1(r3));
    let (s1, s2, s3) = (l1(e1), l1(e2), l1(e3));
    // Hadamard: |det(r~ + D) - det(r~)| <= prod(|r~_i|_1 + |D_i|_1) - prod |r~_i|_1
    let input = s1 * (a2 + s2) * (a3 + s3) + a1 * (s2 * (a3 + s3) + a2 * s3);
    let m = a1.max(a2).max(a3);
    let tiny = (1.0 + m) * (1.0 + m) * (1.0 + m) * TINY;
    let bound = (8.0 * U * perm + input + tiny) * (1.0 + 64.0 * U);
    if det > bound {
        Some(1)
    } else if -det > bound {
        Some(-1)
    } else {
        None
    }
}

/// The enclosing tetrahedron around the box `[lo, hi]`: centre c, half-diagonal h, vertices
/// c + S (+-1, +-1, +-1) with an even number of minus signs, S the power of two >= 8 h. It
/// contains the ball of radius S / sqrt(3) >= 4.6 h around c, hence the box, and each vertex is
/// at distance >= sqrt(3) S - h >= 12.8 h from the box, more than its diameter 2 h: the
/// bisector of any seed with a vertex leaves the whole box on the seed's side.
fn enclosing(lo: [f64; 3], hi: [f64; 3]) -> [[f64; 3]; 4] {
    let c = [0, 1, 2].map(|k| 0.5 * lo[k] + 0.5 * hi[k]);
    let h = 0.5 * ((0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>()).sqrt();
    let mut s = 1.0f64;
    while s < 8.0 * h * (1.0 + 1e-6) {
        s *= 2.0;
    }
    while s >= 16.0 * h * (1.0 + 1e-6) {
        s *= 0.5;
    }
    let v = |a: f64, b: f64, d: f64| [c[0] + a * s, c[1] + b * s, c[2] + d * s];
    [
        v(1.0, 1.0, 1.0),
        v(1.0, -1.0, -1.0),
        v(-1.0, 1.0, -1.0),
        v(-1.0, -1.0, 1.0),
    ]
}

/// Interleaves the low 16 bits of three integers (Morton order).
fn morton(x: [u32; 3]) -> u64 {
    let spread = |v: u32| {
        let mut v = (v & 0xffff) as u64;
        v = (v | (v << 16)) & 0x0000_ff00_00ff;
        v = (v | (v << 8)) & 0x00f0_0f00_f00f;
        v = (v | (v << 4)) & 0x0c30_c30c_30c3;
        (v | (v << 2)) & 0x2492_4924_9249
    };
    spread(x[0]) | (spread(x[1]) << 1) | (spread(x[2]) << 2)
}

/// An entry of the insertion's edge table: the key of a boundary edge (its two point ids)
/// and the new tetrahedron and face index waiting for its partner (`NONE` once joined),
/// valid when `stamp` is the insertion's.
#[derive(Clone, Copy, Debug)]
struct Edge {
    key: u64,
    val: u32,
    stamp: u32,
}

/// A tetrahedron's record (docs/engine.md, "Round 3"): its vertices (point ids, positively
/// oriented; `NONE` in a free slot), its neighbours (`n[k]` across the face opposite `v[k]`,
/// `NONE` on the hull), its circumsphere for the float conflict filter ([`Sphere`]) and the
/// insertion's cavity mark (inside or outside by the insertion's stamp): 80 bytes, the two
/// cache lines the walk and the cavity search read instead of four separate arrays.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
struct Tet {
    v: [u32; 4],
    n: [u32; 4],
    sph: Sphere,
    mark: u32,
}

/// A tetrahedron's circumcentre ([`Vertex`], 64 bytes) aligned to a cache line, so that
/// reading it touches one line, not two (docs/engine.md, "Round 3"); written by `classify`
/// for the surviving tetrahedra only (session 12).
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug)]
struct Centre(Vertex);

/// The triangulation.
pub(crate) struct Delaunay {
    pub(crate) geo: Geo,
    /// What the walk and the cavity search read together, one record per tetrahedron
    /// ([`Tet`]); the circumcentres and flags apart.
    tets: Vec<Tet>,
    /// The circumcentres of the surviving tetrahedra, by slot (filled by `classify`).
    cc: Vec<Centre>,
    flags: Vec<u8>,
    free: Vec<u32>,
    /// One tetrahedron incident to each point.
    vt: Vec<u32>,
    pub(crate) stats: DelaunayStats,
    // insertion scratch
    stamp: u32,
    stack: Vec<u32>,
    cavity: Vec<u32>,
    /// The edge table of the new tetrahedra ([`Edge`]).
    table: Vec<Edge>,
    /// The planes of the inserted point's bisectors with the boundary points (this
    /// insertion's: `pc[w] = [stamp, index in pcs]`, one record per point so that one bounds
    /// check and one cache line serve both).
    pcs: Vec<Plane>,
    pc: Vec<[u32; 2]>,
    /// The inserted point's planes around the first points of tested tetrahedra (this
    /// insertion's: `qc[b] = [stamp, index in qcs]`).
    qcs: Vec<Plane>,
    qc: Vec<[u32; 2]>,
    last: u32,
}

/// A tetrahedron's entry in [`CellScratch`]: in the star when `stamp` is the cell's, at
/// index `loc` of `star` (one record: read and written together).
#[derive(Clone, Copy, Debug, Default)]
struct TetMark {
    stamp: u32,
    loc: u32,
}

/// A point's entry in [`CellScratch`], valid when `stamp` is the cell's: the first star
/// tetrahedron found holding it and its index in `nbrs`.
#[derive(Clone, Copy, Debug, Default)]
struct PointMark {
    stamp: u32,
    first: u32,
    idx: u32,
}

/// Per-cell scratch of [`Delaunay::cell`].
#[derive(Default)]
pub(crate) struct CellScratch {
    tm: Vec<TetMark>,
    pm: Vec<PointMark>,
    /// The bisector planes of the cell's seed with its neighbours, aligned with `nbrs` (the
    /// faces' planes and the vertices' moves into the seed's frame).
    planes: Vec<Plane>,
    stamp: u32,
    star: Vec<u32>,
    /// Per star tetrahedron (aligned with `star`), for each of its three vertices other than
    /// the seed's point: (the vertex's index in `nbrs`, the local index of the next
    /// tetrahedron around that edge, `NONE` if the ring is open).
    ring: Vec<[(u32, u32); 3]>,
    /// The Delaunay neighbours of the last cell (point ids).
    pub(crate) nbrs: Vec<u32>,
}

impl Delaunay {
    /// Triangulates the seeds (walled) or the seeds and their images within `margin` of the
    /// box on every side (periodic; `margin` at most the smallest side). The seeds must have
    /// been validated (in the box, no duplicates). For the tests (the engine triangulates by
    /// chunks, [`Delaunay::build_points`]).
    #[cfg(test)]
    pub(crate) fn build(
        seeds: &[[f64; 3]],
        lo: [f64; 3],
        hi: [f64; 3],
        periodic: bool,
        margin: f64,
    ) -> Result<Delaunay> {
        let n = seeds.len();
        let period = [0, 1, 2].map(|c| hi[c] - lo[c]);
        let (rlo, rhi) = if periodic {
            (
                [0, 1, 2].map(|c| lo[c] - margin),
                [0, 1, 2].map(|c| hi[c] + margin),
            )
        } else {
            (lo, hi)
        };
        // points: every seed, and (periodic) every image whose computed coordinates lie in
        // the region [rlo, rhi]
        let mut pts: Vec<Point> = Vec::with_capacity(n + 4);
        for (j, p) in seeds.iter().enumerate() {
            pts.push(Point {
                j: j as u32,
                shift: [0; 3],
            });
            if periodic {
                let ks = |c: usize| -> Vec<i8> {
                    [-1i8, 0, 1]
                        .into_iter()
                        .filter(|&k| {
                            let x = p[c] + k as f64 * period[c];
                            x >= rlo[c] && x <= rhi[c]
                        })
                        .collect()
                };
                let (kx, ky, kz) = (ks(0), ks(1), ks(2));
                for &a in &kx {
                    for &b in &ky {
                        for &c in &kz {
                            if [a, b, c] != [0; 3] {
                                pts.push(Point {
                                    j: j as u32,
                                    shift: [a, b, c],
                                });
                            }
                        }
                    }
                }
            }
        }
        let region = Region {
            lo: rlo,
            hi: rhi,
            inner: [[false; 2]; 3],
        };
        Delaunay::build_points(seeds.to_vec(), pts, lo, hi, periodic, region)
    }

    /// Triangulates the given points (`seeds[j]` shifted by `shift` periods of the box
    /// `[lo, hi]`; unshifted points must lie in the box, shifted ones are periodic images)
    /// which must hold every point whose computed coordinates lie in `region` (the seeds and
    /// images of a chunk and its halo, docs/engine.md "Session 12"). A periodic star is
    /// certified when its circumspheres lie inside the region (else [`CellKind::Search`]); a
    /// walled star when they lie inside it on the region's inner sides (`region.inner`, else
    /// `Search`), and then it is clipped by the walls when a circumcentre is not strictly
    /// inside the box. The seeds must have been validated (in the box, no duplicates).
    pub(crate) fn build_points(
        seeds: Vec<[f64; 3]>,
        pts: Vec<Point>,
        lo: [f64; 3],
        hi: [f64; 3],
        periodic: bool,
        region: Region,
    ) -> Result<Delaunay> {
        let n = seeds.len();
        if n >= (1 << 25) {
            return Err(Error::Input(format!(
                "the Delaunay engine supports fewer than {} seeds",
                1u32 << 25
            )));
        }
        let period = [0, 1, 2].map(|c| hi[c] - lo[c]);
        let xyz: Vec<[f64; 3]> = pts
            .iter()
            .map(|q| {
                let p = seeds[q.j as usize];
                [0, 1, 2].map(|c| p[c] + q.shift[c] as f64 * period[c])
            })
            .collect();
        // the points' region: the given one (walled: within the box), widened to every
        // point's coordinates (the enclosing tetrahedron must contain them all)
        let (mut rlo, mut rhi) = if periodic {
            (region.lo, region.hi)
        } else {
            (
                [0, 1, 2].map(|c| region.lo[c].max(lo[c])),
                [0, 1, 2].map(|c| region.hi[c].min(hi[c])),
            )
        };
        for x in &xyz {
            for c in 0..3 {
                rlo[c] = rlo[c].min(x[c]);
                rhi[c] = rhi[c].max(x[c]);
            }
        }
        // Morton order over the region
        let ext_of = |c: usize| (rhi[c] - rlo[c]).max(f64::MIN_POSITIVE);
        let mut keyed: Vec<(u64, u32)> = xyz
            .iter()
            .enumerate()
            .map(|(k, x)| {
                let q = [0, 1, 2].map(|c| {
                    let t = ((x[c] - rlo[c]) / ext_of(c) * 65535.0).clamp(0.0, 65535.0);
                    t as u32
                });
                (morton(q), k as u32)
            })
            .collect();
        keyed.sort_unstable();
        let sup = enclosing(rlo, rhi);
        let mut ordered = Vec::with_capacity(pts.len() + 4);
        for (q, _) in sup.iter().enumerate() {
            ordered.push(Point {
                j: (n + q) as u32,
                shift: [0; 3],
            });
        }
        ordered.extend(keyed.iter().map(|&(_, k)| pts[k as usize]));
        drop(keyed);
        drop(xyz);
        let mut orig = vec![NONE; n];
        for (id, p) in ordered.iter().enumerate() {
            if p.shift == [0; 3] && (p.j as usize) < n {
                orig[p.j as usize] = id as u32;
            }
        }
        let mut ext = seeds;
        ext.extend_from_slice(&sup);
        let mut elo = rlo;
        let mut ehi = rhi;
        for v in &sup {
            for c in 0..3 {
                elo[c] = elo[c].min(v[c]);
                ehi[c] = ehi[c].max(v[c]);
            }
        }
        // the certified region: shrunk by the rounding of the image coordinates and bounds
        // (|fl(x + kL) - (x + kL)| <= u (|x| + L), |x| <= max(|lo|, |hi|))
        let (region_lo, region_hi) = if periodic {
            let d = |c: usize| {
                let m = (lo[c] - region.lo[c])
                    .abs()
                    .max((region.hi[c] - hi[c]).abs());
                8.0 * U * (lo[c].abs() + hi[c].abs() + 2.0 * period[c] + m)
            };
            (
                [0, 1, 2].map(|c| region.lo[c] + d(c)),
                [0, 1, 2].map(|c| region.hi[c] - d(c)),
            )
        } else {
            (lo, hi)
        };
        // walled: the chunk's inner sides (seeds are exact, no shrink)
        let cover_lo = [0, 1, 2].map(|c| {
            if !periodic && region.inner[c][0] {
                region.lo[c]
            } else {
                f64::NEG_INFINITY
            }
        });
        let cover_hi = [0, 1, 2].map(|c| {
            if !periodic && region.inner[c][1] {
                region.hi[c]
            } else {
                f64::INFINITY
            }
        });
        let chunked = !periodic && region.inner.iter().flatten().any(|&b| b);
        let mut geo = Geo {
            ext,
            lo: elo,
            hi: ehi,
            period,
            eta: 0.0,
            pts: ordered,
            orig,
            region_lo,
            region_hi,
            cover_lo,
            cover_hi,
            chunked,
            periodic,
        };
        geo.eta = geo.frame().underflow_slack();
        let np = geo.pts.len();
        let mut d = Delaunay {
            geo,
            tets: Vec::with_capacity(7 * np),
            cc: Vec::new(),
            flags: Vec::new(),
            free: Vec::new(),
            vt: vec![NONE; np],
            stats: DelaunayStats {
                points: np - 4,
                ..Default::default()
            },
            stamp: 0,
            stack: Vec::new(),
            cavity: Vec::new(),
            table: Vec::new(),
            pcs: Vec::new(),
            pc: vec![[0; 2]; np],
            qcs: Vec::new(),
            qc: vec![[0; 2]; np],
            last: 0,
        };
        d.start()?;
        for p in 4..np as u32 {
            d.insert(p)?;
        }
        d.classify();
        d.stats.tetrahedra = d.tets.len() - d.free.len();
        Ok(d)
    }

    /// The enclosing tetrahedron as the first tetrahedron.
    fn start(&mut self) -> Result<()> {
        let fr = self.geo.frame();
        let mut t = [0, 1, 2, 3];
        if self.geo.orient(&fr, t) < 0 {
            t.swap(0, 1);
        }
        let sph = self.geo.tet_sphere(&fr, t)?;
        self.tets.push(Tet {
            v: t,
            n: [NONE; 4],
            sph,
            mark: 0,
        });
        for v in t {
            self.vt[v as usize] = 0;
        }
        Ok(())
    }

    /// The tetrahedron containing point `p` (visibility walk from the last one created). The
    /// face test of tetrahedron v towards p is the orientation of v with vertex k replaced by
    /// p, which is (-1)^k det(v_a - p, v_b - p, v_c - p) over the three other vertices in
    /// order: the four differences from p are computed once per tetrahedron of the walk (at
    /// most), the float filter decides ([`det_filter`]), else the exact orientation.
    #[inline(never)]
    fn locate(&self, fr: &Frame, p: u32) -> Result<u32> {
        let mut t = self.last;
        let mut prev = NONE;
        let limit = 16 * self.tets.len() + 1024;
        const OTHERS: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
        for step in 0..limit {
            let v = self.tets[t as usize].v;
            let nb = self.tets[t as usize].n;
            let mut d: [Option<([f64; 3], [f64; 3])>; 4] = [None; 4];
            let mut moved = false;
            for kk in 0..4 {
                let k = (kk + step) & 3;
                let u = nb[k];
                if u == prev && u != NONE {
                    continue;
                }
                let o = OTHERS[k];
                let mut rows = [([0.0; 3], [0.0; 3]); 3];
                for (r, &x) in rows.iter_mut().zip(&o) {
                    *r = *d[x].get_or_insert_with(|| self.geo.diff(p, v[x]));
                }
                let sign = match det_filter(rows[0], rows[1], rows[2]) {
                    Some(s) => {
                        if k & 1 == 0 {
                            s
                        } else {
                            -s
                        }
                    }
                    None => {
                        let mut w = v;
                        w[k] = p;
                        self.geo.orient_exact(fr, w)
                    }
                };
                if sign < 0 {
                    if u == NONE {
                        return Err(Error::Internal(
                            "Delaunay: a point outside the enclosing tetrahedron".into(),
                        ));
                    }
                    prev = t;
                    t = u;
                    moved = true;
                    break;
                }
            }
            if !moved {
                return Ok(t);
            }
        }
        Err(Error::Internal("Delaunay: the walk did not end".into()))
    }

    /// Bowyer-Watson insertion of point `p`.
    #[inline(never)]
    fn insert(&mut self, p: u32) -> Result<()> {
        let geo = &self.geo;
        let fr = geo.frame();
        let t0 = self.locate(&fr, p)?;
        if self.stamp >= u32::MAX - 4 {
            self.tets.iter_mut().for_each(|t| t.mark = 0);
            self.pc.iter_mut().for_each(|m| m[0] = 0);
            self.qc.iter_mut().for_each(|m| m[0] = 0);
            self.table.iter_mut().for_each(|e| e.stamp = 0);
            self.stamp = 0;
        }
        self.stamp += 2;
        let (inside, outside) = (self.stamp, self.stamp + 1);
        self.cavity.clear();
        self.qcs.clear();
        self.stack.clear();
        let query = geo.query(p);
        self.tets[t0 as usize].mark = inside;
        self.cavity.push(t0);
        self.stack.push(t0);
        self.pcs.clear();
        let mut count = 0usize;
        let mut last = NONE;
        // the cavity by a depth-first search; each boundary face (t, k) is joined to p as soon
        // as it is found (no slot of the cavity is reused before every new tetrahedron exists:
        // the cavity's slots are freed at the end)
        while let Some(t) = self.stack.pop() {
            // t's vertices and neighbours, read once: t is in the cavity, whose records are
            // not written before the end of the insertion (only the outside neighbours' and
            // the new tetrahedra's are)
            let (tv0, tn) = {
                let r = &self.tets[t as usize];
                (r.v, r.n)
            };
            // (a range over a fixed-size array: no bounds check, and cheaper here than an
            // enumerated iterator, by 27M instructions of 20,000 periodic seeds)
            for k in 0..4 {
                let u = tn[k];
                if u != NONE {
                    let ur = &self.tets[u as usize];
                    let m = ur.mark;
                    if m == inside {
                        continue;
                    }
                    let in_conflict = m != outside
                        && match ur.sph.test(&query) {
                            Some(c) => c,
                            None => {
                                // the query's plane around the tetrahedron's first point, once
                                // per first point and insertion
                                let tv = ur.v;
                                let b = tv[0] as usize;
                                if self.qc[b][0] != self.stamp {
                                    self.qc[b] = [self.stamp, self.qcs.len() as u32];
                                    self.qcs.push(geo.plane(&fr, b as u32, p));
                                }
                                // the circumcentre only now (the filter decides almost
                                // every test: docs/engine.md, session 12)
                                let cc = geo.circumcentre(&fr, tv)?;
                                geo.conflict(
                                    &fr,
                                    &tv,
                                    &cc,
                                    p,
                                    &self.qcs[self.qc[b][1] as usize],
                                    &mut self.stats.perturbed,
                                )?
                            }
                        };
                    if in_conflict {
                        self.tets[u as usize].mark = inside;
                        self.cavity.push(u);
                        self.stack.push(u);
                        continue;
                    }
                    self.tets[u as usize].mark = outside;
                }
                // the boundary face (t, k): the new tetrahedron, p first by an even
                // permutation (orientation kept), so every new tetrahedron's circumcentre is a
                // vertex of p's bisectors, each computed once per insertion
                let mut v = tv0;
                v[k] = p;
                if k != 0 {
                    v.swap(0, k);
                    let (a, c) = match k {
                        1 => (2, 3),
                        2 => (1, 3),
                        _ => (1, 2),
                    };
                    v.swap(a, c);
                }
                let mut pl = [0usize; 3];
                for q in 0..3 {
                    let w = v[q + 1] as usize;
                    let e = &mut self.pc[w];
                    if e[0] != self.stamp {
                        *e = [self.stamp, self.pcs.len() as u32];
                        self.pcs.push(geo.plane(&fr, p, w as u32));
                    }
                    pl[q] = e[1] as usize;
                }
                let sph = geo.new_sphere(
                    &fr,
                    &query,
                    v,
                    [&self.pcs[pl[0]], &self.pcs[pl[1]], &self.pcs[pl[2]]],
                )?;
                let rec = Tet {
                    v,
                    n: [u, NONE, NONE, NONE],
                    sph,
                    mark: 0,
                };
                let nt = if let Some(f) = self.free.pop() {
                    self.tets[f as usize] = rec;
                    f
                } else {
                    self.tets.push(rec);
                    (self.tets.len() - 1) as u32
                };
                if u != NONE {
                    let nu = &mut self.tets[u as usize].n;
                    if let Some(q) = nu.iter().position(|&x| x == t) {
                        nu[q] = nt;
                    }
                }
                for &w in &v {
                    self.vt[w as usize] = nt;
                }
                last = nt;
                // join it around the edges of the boundary: its face opposite vertex m
                // (m = 1, 2, 3) holds p and the edge of the two other vertices, shared with
                // exactly one other new tetrahedron (a table of edge keys, entries of this
                // insertion by stamp)
                count += 1;
                if 4 * count > self.table.len() {
                    grow_table(&mut self.table, self.stamp);
                }
                let mask = self.table.len() - 1;
                for (m, (a, b)) in [(1usize, (2usize, 3usize)), (2, (1, 3)), (3, (1, 2))] {
                    let (e0, e1) = (v[a], v[b]);
                    let key = ((e0.min(e1) as u64) << 32) | e0.max(e1) as u64;
                    let mut h = (key.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 40) as usize & mask;
                    loop {
                        let slot = &mut self.table[h];
                        if slot.stamp != self.stamp {
                            *slot = Edge {
                                key,
                                val: (nt << 2) | m as u32,
                                stamp: self.stamp,
                            };
                            break;
                        }
                        if slot.key == key && slot.val != NONE {
                            let (ot, om) = (slot.val >> 2, (slot.val & 3) as usize);
                            slot.val = NONE;
                            self.tets[nt as usize].n[m] = ot;
                            self.tets[ot as usize].n[om] = nt;
                            break;
                        }
                        h = (h + 1) & mask;
                    }
                }
            }
        }
        for &t in &self.cavity {
            self.tets[t as usize].v = [NONE; 4];
        }
        self.free.extend_from_slice(&self.cavity);
        if last != NONE {
            self.last = last;
        }
        Ok(())
    }

    /// The flags of every tetrahedron (computed once): enclosing vertices, exactly
    /// co-spherical neighbours, and the certification of the circumsphere.
    #[inline(never)]
    fn classify(&mut self) {
        let geo = &self.geo;
        let fr = geo.frame();
        let n = geo.ext.len() - 4;
        self.flags = vec![0u8; self.tets.len()];
        let zero = Centre(Vertex {
            h: [0.0; 4],
            p: [0.0; 4],
        });
        self.cc = vec![zero; self.tets.len()];
        // the live tetrahedra grouped by first point (a counting sort), so that each of its
        // bisector planes is computed once per first point, not once per tetrahedron
        let np = geo.pts.len();
        let mut first = vec![0u32; np + 1];
        for r in &self.tets {
            if r.v[0] != NONE {
                first[r.v[0] as usize + 1] += 1;
            }
        }
        for q in 0..np {
            first[q + 1] += first[q];
        }
        let mut order = vec![0u32; first[np] as usize];
        let mut fill = first.clone();
        for (t, r) in self.tets.iter().enumerate() {
            if r.v[0] != NONE {
                let f = &mut fill[r.v[0] as usize];
                order[*f as usize] = t as u32;
                *f += 1;
            }
        }
        drop(fill);
        // the plane of the current first point with point w: `planes[pl_idx[w]]` when
        // `pl_base[w]` is that first point
        let mut pl_base = vec![NONE; np];
        let mut pl_idx = vec![0u32; np];
        let mut planes: Vec<Plane> = Vec::new();
        let mut cur = NONE;
        for &t in &order {
            let t = t as usize;
            let v = self.tets[t].v;
            // each first point's group is contiguous: an entry of an earlier first point is
            // never read again
            if v[0] != cur {
                cur = v[0];
                planes.clear();
            }
            let mut pl = [0usize; 3];
            for k in 0..3 {
                let w = v[k + 1] as usize;
                if pl_base[w] != v[0] {
                    pl_base[w] = v[0];
                    pl_idx[w] = planes.len() as u32;
                    planes.push(geo.plane(&fr, v[0], w as u32));
                }
                pl[k] = pl_idx[w] as usize;
            }
            let (pb, pc, pd) = (&planes[pl[0]], &planes[pl[1]], &planes[pl[2]]);
            // the circumcentre of a surviving tetrahedron, computed only now (docs/engine.md,
            // session 12): the homogeneous vertex of its first point's bisectors, bit for bit
            // what the insertion computed before (the same planes, `Geo::plane`), its exact W
            // checked positive when the tetrahedron was created (`Geo::new_sphere`)
            let (h, p) = Vertex::homogeneous(pb, pc, pd);
            self.cc[t] = Centre(Vertex { h, p });
            let ids = [pb.id, pc.id, pd.id];
            let mut f = 0u8;
            if v.iter().any(|&w| geo.pts[w as usize].j as usize >= n) {
                f |= SUPER;
            } else {
                // the output position: 2^-36 of the distance, or exact (docs/exactness.md)
                let s = geo.pts[v[0] as usize].j as usize;
                self.cc[t].0 = self.cc[t].0.accurate(&fr, s, ids, geo.eta);
                let (g, e, r) = geo.global_centre(v[0], &self.cc[t].0);
                let ok = (0..3).all(|c| {
                    let slack = 4.0 * U * (g[c].abs() + r);
                    let (a, b) = (geo.region_lo[c], geo.region_hi[c]);
                    let pad = e[c] + slack + 2.0 * U * (a.abs() + b.abs());
                    if geo.periodic {
                        g[c] - r - pad > a && g[c] + r + pad < b
                    } else {
                        g[c] - pad > a && g[c] + pad < b
                    }
                });
                if !ok {
                    f |= OUTSIDE;
                }
                if geo.chunked {
                    // walled chunk: the sphere inside the halo on its inner sides
                    let inside = (0..3).all(|c| {
                        let slack = 4.0 * U * (g[c].abs() + r);
                        let (a, b) = (geo.cover_lo[c], geo.cover_hi[c]);
                        let lo_ok = a == f64::NEG_INFINITY
                            || g[c] - r - (e[c] + slack + 2.0 * U * a.abs()) > a;
                        let hi_ok =
                            b == f64::INFINITY || g[c] + r + (e[c] + slack + 2.0 * U * b.abs()) < b;
                        lo_ok && hi_ok
                    });
                    if !inside {
                        f |= HALO;
                    }
                }
            }
            for k in 0..4 {
                let u = self.tets[t].n[k];
                if u == NONE || (u as usize) < t {
                    continue;
                }
                let Some(q) = self.tets[u as usize].n.iter().position(|&x| x == t as u32) else {
                    continue;
                };
                let apex = self.tets[u as usize].v[q];
                if self.tets[t].sph.test(&geo.query(apex)).is_none()
                    && geo.insphere(&fr, &v, &self.cc[t].0, apex) == 0
                {
                    f |= COSPHERICAL;
                    self.flags[u as usize] |= COSPHERICAL;
                }
            }
            self.flags[t] |= f;
        }
    }

    /// Point id of input seed `i`.
    #[cfg(test)]
    pub(crate) fn point_of(&self, i: usize) -> u32 {
        self.geo.orig[i]
    }

    /// Plane identity of point `w` seen from input seed `i`.
    pub(crate) fn plane_id(&self, i: usize, w: u32) -> PlaneId {
        self.geo.rel(self.geo.orig[i], w)
    }

    /// Whether point `w` is a vertex of the enclosing tetrahedron.
    pub(crate) fn is_super(&self, w: u32) -> bool {
        self.geo.pts[w as usize].j as usize >= self.geo.ext.len() - 4
    }

    /// The dual cell of input seed `i`: built into `out` when the star allows it
    /// ([`CellKind::Dual`]), else the Delaunay neighbours are left in `sc.nbrs` for the
    /// clipping fallback. Vertices are in the local frame of seed `i`, faces counter-clockwise
    /// seen from outside, the measures by [`Measures`] (as the clipping engine).
    #[inline(never)]
    pub(crate) fn cell(
        &self,
        i: usize,
        sc: &mut CellScratch,
        out: &mut Polyhedron,
    ) -> Result<CellKind> {
        let geo = &self.geo;
        let fr = geo.frame();
        let v = geo.orig[i];
        if sc.tm.len() < self.tets.len() {
            sc.tm.resize(self.tets.len(), TetMark::default());
        }
        if sc.pm.len() < geo.pts.len() {
            sc.pm.resize(geo.pts.len(), PointMark::default());
        }
        if sc.stamp == u32::MAX {
            sc.tm.iter_mut().for_each(|x| x.stamp = 0);
            sc.pm.iter_mut().for_each(|x| x.stamp = 0);
            sc.stamp = 0;
        }
        sc.stamp += 1;
        let g = sc.stamp;
        // the star of v: the tetrahedra around it, by faces that contain v
        sc.star.clear();
        sc.nbrs.clear();
        sc.ring.clear();
        let t0 = self.vt[v as usize];
        sc.tm[t0 as usize].stamp = g;
        sc.tm[t0 as usize].loc = 0;
        sc.star.push(t0);
        let mut flags = 0u8;
        let mut q = 0;
        while q < sc.star.len() {
            let t = sc.star[q];
            q += 1;
            let tv = self.tets[t as usize].v;
            let tn = self.tets[t as usize].n;
            flags |= self.flags[t as usize];
            for k in 0..4 {
                let w = tv[k];
                if w == v {
                    continue;
                }
                if sc.pm[w as usize].stamp != g {
                    sc.pm[w as usize].stamp = g;
                    sc.pm[w as usize].first = t;
                    sc.pm[w as usize].idx = sc.nbrs.len() as u32;
                    sc.nbrs.push(w);
                }
                // the face opposite w contains v
                let u = tn[k];
                if u != NONE && sc.tm[u as usize].stamp != g {
                    sc.tm[u as usize].stamp = g;
                    sc.tm[u as usize].loc = sc.star.len() as u32;
                    sc.star.push(u);
                }
            }
        }
        // walled chunks: a star beyond the halo's inner sides, or on the hull of the chunk's
        // points (its far vertices' spheres are not inside the halo), is not certified
        if flags & HALO != 0 || (geo.chunked && flags & SUPER != 0) {
            return Ok(CellKind::Search);
        }
        if flags & (SUPER | OUTSIDE) != 0 {
            return Ok(if geo.periodic {
                CellKind::Search
            } else {
                CellKind::Clip
            });
        }
        if flags & COSPHERICAL != 0 {
            return Ok(CellKind::Clip);
        }
        // the ring successors of every star tetrahedron: around the edge (v, w), w = tv[k],
        // the next tetrahedron is across the face opposite x, (v, w, x, y) even
        for &t in &sc.star {
            let tv = self.tets[t as usize].v;
            let tn = self.tets[t as usize].n;
            let iv = tv.iter().position(|&x| x == v).unwrap_or(4);
            if iv == 4 {
                return Err(Error::Internal("Delaunay: broken star".into()));
            }
            let mut r = [(NONE, NONE); 3];
            let mut n = 0;
            for k in 0..4 {
                if k == iv {
                    continue;
                }
                let (ix, _) = even_rest(iv, k);
                let u = tn[ix];
                let next = if u != NONE && sc.tm[u as usize].stamp == g {
                    sc.tm[u as usize].loc
                } else {
                    NONE
                };
                r[n] = (sc.pm[tv[k] as usize].idx, next);
                n += 1;
            }
            sc.ring.push(r);
        }
        // the bisector planes, once per neighbour
        sc.planes.clear();
        for &w in &sc.nbrs {
            sc.planes.push(geo.plane(&fr, v, w));
        }
        // vertices: the circumcentres moved into seed i's frame (the first point of every
        // tetrahedron of the star is v or a neighbour)
        out.vertices.clear();
        out.faces.clear();
        out.face_verts.clear();
        for &t in &sc.star {
            let b = self.tets[t as usize].v[0];
            let x = self.cc[t as usize].0.position();
            if b == v {
                out.vertices.push(x);
            } else {
                let d = sc.planes[sc.pm[b as usize].idx as usize].n;
                out.vertices.push([d[0] + x[0], d[1] + x[1], d[2] + x[2]]);
            }
        }
        // faces: the ring of tetrahedra around each Delaunay edge (v, w), turning so that
        // (v, w, x, y) stays positively oriented: counter-clockwise seen from w's side
        let mut acc = Measures::default();
        for wi in 0..sc.nbrs.len() {
            let w = sc.nbrs[wi];
            let start = sc.tm[sc.pm[w as usize].first as usize].loc;
            let fstart = out.face_verts.len();
            let mut l = start;
            let mut steps = 0;
            loop {
                out.face_verts.push(l);
                let r = &sc.ring[l as usize];
                let wi = wi as u32;
                l = if r[0].0 == wi {
                    r[0].1
                } else if r[1].0 == wi {
                    r[1].1
                } else if r[2].0 == wi {
                    r[2].1
                } else {
                    NONE
                };
                steps += 1;
                if l == start {
                    break;
                }
                if l == NONE || steps > sc.star.len() {
                    return Err(Error::Internal("Delaunay: broken edge ring".into()));
                }
            }
            if out.face_verts.len() - fstart < 3 {
                return Ok(CellKind::Clip);
            }
            acc.push_face(out, fstart, &sc.planes[wi]);
        }
        acc.finish(out);
        Ok(CellKind::Dual)
    }
}

impl Delaunay {
    /// Rigorous L1 error bounds of the vertices of the dual cell of seed `i` just built by
    /// [`Delaunay::cell`] (same scratch): the circumcentre's own bound
    /// ([`Vertex::position_error`]) plus the move into seed i's frame, fl(d~ + x~) with
    /// |d~_c - d_c| <= u m_c (the bisector's magnitudes) and one rounding per coordinate.
    pub(crate) fn vertex_errors(&self, i: usize, sc: &CellScratch) -> Vec<f64> {
        let geo = &self.geo;
        let v = geo.orig[i];
        sc.star
            .iter()
            .map(|&t| {
                let cc = &self.cc[t as usize].0;
                let e = cc.position_error(geo.eta);
                let b = self.tets[t as usize].v[0];
                if b == v {
                    e
                } else {
                    // the plane `cell` used for the move (`geo.plane(v, b)`)
                    let pl = &sc.planes[sc.pm[b as usize].idx as usize];
                    let x = cc.position();
                    let l1: f64 = (0..3).map(|c| (pl.n[c] + x[c]).abs()).sum();
                    (e + U * (pl.m[0] + pl.m[1] + pl.m[2]) + U * l1) * (1.0 + 4.0 * U)
                }
            })
            .collect()
    }
}

/// Doubles the edge table of an insertion, keeping the entries of this insertion (`stamp`).
#[cold]
#[inline(never)]
fn grow_table(table: &mut Vec<Edge>, stamp: u32) {
    let cap = (2 * table.len()).max(1024);
    let empty = Edge {
        key: 0,
        val: 0,
        stamp: 0,
    };
    let old = std::mem::replace(table, vec![empty; cap]);
    let mask = cap - 1;
    for e in old {
        if e.stamp == stamp {
            let mut h = (e.key.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 40) as usize & mask;
            while table[h].stamp == stamp {
                h = (h + 1) & mask;
            }
            table[h] = e;
        }
    }
}

/// The two indices other than `a` and `b` of 0..4, ordered so that (a, b, x, y) is an even
/// permutation of (0, 1, 2, 3) (a table; the unit test `even_rest_is_even` checks it).
#[inline]
fn even_rest(a: usize, b: usize) -> (usize, usize) {
    const T: [[(u8, u8); 4]; 4] = [
        [(0, 0), (2, 3), (3, 1), (1, 2)],
        [(3, 2), (0, 0), (0, 3), (2, 0)],
        [(1, 3), (3, 0), (0, 0), (0, 1)],
        [(2, 1), (0, 2), (1, 0), (0, 0)],
    ];
    let (x, y) = T[a & 3][b & 3];
    (x as usize, y as usize)
}

#[cfg(test)]
mod tests;
