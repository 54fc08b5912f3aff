//! Planes bounding a Voronoi cell and the exact predicate that decides on which side of a plane
//! a cell vertex lies.
//!
//! Every plane is kept with its *exact* definition ([`PlaneId`]: a bisector with a (possibly
//! periodic-image) seed, or a box wall) next to its floating-point coefficients. A vertex is the
//! intersection of three planes, stored in homogeneous coordinates `(X, Y, Z, W)` obtained by
//! Cramer's rule. The side test of a vertex against a fourth plane is evaluated in floating point
//! with a rigorous forward error bound ([`FILTER_TEST`], derivation in `docs/exactness.md`); only
//! when the bound cannot certify the sign is it recomputed exactly, in big integers, from the
//! input coordinates (which are dyadic rationals). All tolerances live in this module.

use num_bigint::BigInt;
use num_traits::{Signed, Zero};

/// Unit roundoff of f64 (2^-53).
pub const U: f64 = f64::EPSILON * 0.5;
/// Filter constant for a plane-side test: |T~ - T| <= 55 u B (see docs/exactness.md); 64 u leaves
/// room for the rounding of the bound itself.
pub const FILTER_TEST: f64 = 64.0 * U;
/// Filter constant for the sign of a 3x3 determinant of plane coefficients: |W~ - W| <= 40 u P.
pub const FILTER_DET: f64 = 48.0 * U;
/// A vertex computed in floating point is kept only when its rigorous position error bound is
/// at most this fraction of its distance from the seed; otherwise its coordinates are computed
/// from the exact determinants (docs/exactness.md, "Vertex coordinates").
pub const VERTEX_ACCURACY: f64 = 1.0 / (1u64 << 36) as f64;
/// Largest supported magnitude of a box bound (and so of a seed coordinate): 2^128.
pub const MAX_COORD: f64 = 340_282_366_920_938_463_463_374_607_431_768_211_456.0;
/// Smallest supported side of a box: 2^-128.
pub const MIN_SIDE: f64 = 1.0 / MAX_COORD;
/// Largest supported ratio of the longest to the shortest side of a periodic box (periodic
/// shifts are stored as `i8`; the search never needs a shift beyond 2 sqrt(3) x 64 + 3 < 127).
pub const MAX_PERIODIC_ASPECT: f64 = 64.0;

/// The exact identity of a half-space bounding a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PlaneId {
    /// Bisector between the cell's seed and seed `j` translated by `shift` periods.
    Bisector { j: u32, shift: [i8; 3] },
    /// A wall of the box: `axis` 0..3, `high` for the upper wall.
    Wall { axis: u8, high: bool },
}

impl PlaneId {
    /// An integer with the order of `PlaneId`'s `Ord` (bisectors by `j`, then `shift`
    /// lexicographically as signed bytes; then walls by axis and side), for sorting a cell's
    /// faces without comparing enums: kind in bit 63, `j` in bits 24..56, each shift byte with
    /// its sign bit flipped (so that signed order becomes unsigned order) in bits 0..24.
    #[inline]
    pub fn sort_key(&self) -> u64 {
        match *self {
            PlaneId::Bisector { j, shift } => {
                let b = |s: i8| ((s as u8) ^ 0x80) as u64;
                ((j as u64) << 24) | (b(shift[0]) << 16) | (b(shift[1]) << 8) | b(shift[2])
            }
            PlaneId::Wall { axis, high } => (1 << 63) | ((axis as u64) << 1) | high as u64,
        }
    }
}

/// The input data a plane refers to: the seeds and the box.
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    pub seeds: &'a [[f64; 3]],
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    /// Box side per axis (hi - lo), used for periodic shifts.
    pub period: [f64; 3],
}

impl Frame<'_> {
    /// Largest magnitude `A` of a box bound, per axis.
    pub fn extent(&self) -> [f64; 3] {
        [0, 1, 2].map(|c| self.lo[c].abs().max(self.hi[c].abs()))
    }

    /// Absolute slack `eta` for gradual underflow, added to every float error bound (W, X, Y,
    /// Z, the side test T): a product that underflows has an absolute error up to 2^-1075,
    /// which is not relative to the magnitudes. With `K` a bound on every plane coefficient
    /// magnitude (`m`, `sqrt(mr)`) of this frame and `L = max(1, K)`, the underflow errors of
    /// the determinants are below 2^-1066 L^2 and that of T below 2^-1060 L^3; `eta` =
    /// 2^-1058 L^3 covers both and the underflow of the bounds themselves (docs/exactness.md).
    /// Never NaN for a frame of finite values; in the supported range at most 2^-630.
    pub fn underflow_slack(&self) -> f64 {
        let a = self.extent();
        let mut k: f64 = 1.0;
        for c in 0..3 {
            // |n| <= |img| + |s| and |img| <= A + 127 L, m <= (|n| + |img| + |kL|)(1 + 2u)
            k = k.max(4.0 * (2.0 * a[c] + 128.0 * self.period[c].abs()));
        }
        let k = 2.0 * k; // sqrt(mr) <= sqrt(1.5) max m
        k * k * k * TWO_M1058
    }
}

/// 2^-1058 (a subnormal power of two: mantissa bit 16).
const TWO_M1058: f64 = f64::from_bits(1 << 16);

/// A plane `n . x' <= rhs` in the local frame of the cell's seed (x' = x - s_i), with magnitude
/// bounds `m` (for n) and `mr` (for rhs): each bounds the exact and the computed coefficient, and
/// every computed coefficient is within `11 u m` of its exact value (docs/exactness.md).
#[derive(Clone, Copy, Debug)]
pub struct Plane {
    pub id: PlaneId,
    pub n: [f64; 3],
    pub rhs: f64,
    pub m: [f64; 3],
    pub mr: f64,
}

/// The unit vector of a plane's float normal `n` (the face normals of finished cells and of
/// stored faces: written once so both are bit for bit the same).
#[inline]
pub fn unit_normal(n: &[f64; 3]) -> [f64; 3] {
    let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    [n[0] / nn, n[1] / nn, n[2] / nn]
}

impl Plane {
    /// Builds the float plane for `id` around seed `i`.
    #[inline]
    pub fn new(frame: &Frame, i: usize, id: PlaneId) -> Plane {
        let s = frame.seeds[i];
        match id {
            PlaneId::Bisector { j, shift } => {
                let p = frame.seeds[j as usize];
                let mut n = [0.0; 3];
                let mut m = [0.0; 3];
                for c in 0..3 {
                    // one rounding: |n~ - n| <= u |n|
                    n[c] = p[c] - s[c];
                    m[c] = n[c].abs() * (1.0 + 2.0 * U);
                }
                if shift != [0; 3] {
                    Self::shifted(frame, p, s, shift, &mut n, &mut m);
                }
                let rhs = 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                let mr = 0.5 * (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) * (1.0 + 4.0 * U);
                Plane { id, n, rhs, m, mr }
            }
            PlaneId::Wall { axis, high } => Self::wall(frame, s, id, axis, high),
        }
    }

    /// The normal components of a bisector with a periodic image (out of line: most planes
    /// are unshifted).
    #[inline(never)]
    fn shifted(
        frame: &Frame,
        p: [f64; 3],
        s: [f64; 3],
        shift: [i8; 3],
        n: &mut [f64; 3],
        m: &mut [f64; 3],
    ) {
        for c in 0..3 {
            if shift[c] == 0 {
                continue;
            }
            // d = (p - s) + kL, summed without losing the small difference: p - s
            // and kL are split exactly into rounded parts and errors (TwoSum, fma),
            // the large parts added exactly, the errors folded in last. Error
            // <= u |n~| (1 + 2u) + 4u^2 (1 + 2u) (|p - s| + |kL|) <= u m
            // (docs/exactness.md).
            let (hi, lo) = two_sum(p[c], -s[c]);
            let k = shift[c] as f64;
            let kh = k * frame.period[c];
            let kl = k.mul_add(frame.period[c], -kh);
            let (t, te) = two_sum(hi, kh);
            n[c] = t + ((te + lo) + kl);
            m[c] = n[c].abs() * (1.0 + 2.0 * U) + 5.0 * U * (hi.abs() + kh.abs());
        }
    }

    /// A wall plane (out of line: six per cell at most).
    #[inline(never)]
    fn wall(frame: &Frame, s: [f64; 3], id: PlaneId, axis: u8, high: bool) -> Plane {
        let a = axis as usize;
        let mut n = [0.0; 3];
        let mut m = [0.0; 3];
        // one rounding: |rhs~ - rhs| <= u |rhs|
        let (sign, rhs) = if high {
            (1.0, frame.hi[a] - s[a])
        } else {
            (-1.0, s[a] - frame.lo[a])
        };
        let mr = rhs.abs() * (1.0 + 2.0 * U);
        n[a] = sign;
        m[a] = 1.0;
        Plane { id, n, rhs, m, mr }
    }

    /// Euclidean distance from the seed (local origin) to the plane (float estimate).
    pub fn distance(&self) -> f64 {
        self.rhs / (self.n[0] * self.n[0] + self.n[1] * self.n[1] + self.n[2] * self.n[2]).sqrt()
    }

    /// A rigorous lower bound of the exact distance from the seed to the exact plane (never
    /// NaN for finite coefficients; 0 when nothing better is certain). Bisector with the exact
    /// point p + kL: the distance is |d|/2 with d = p + kL - s, and each computed component has
    /// |n~_c - d_c| <= u m_c, so |d| >= |n~| - u (m_0 + m_1 + m_2). Wall: the distance is the
    /// exact rhs, computed with one rounding. Derivation in docs/exactness.md.
    #[inline]
    pub fn distance_lower_bound(&self) -> f64 {
        let d = match self.id {
            PlaneId::Wall { .. } => self.rhs.abs() * (1.0 - 2.0 * U),
            PlaneId::Bisector { .. } => {
                let nn =
                    (self.n[0] * self.n[0] + self.n[1] * self.n[1] + self.n[2] * self.n[2]).sqrt();
                let e = U * (1.0 + 4.0 * U) * (self.m[0] + self.m[1] + self.m[2]);
                // sqrt of the rounded sum of squares is within 3u of |n~| (relative), plus at
                // most 2^-536 absolute when the squares underflow (TINY_LENGTH).
                0.5 * (nn * (1.0 - 4.0 * U) - e - TINY_LENGTH) * (1.0 - 2.0 * U)
            }
        };
        if d > 0.0 { d } else { 0.0 }
    }
}

/// `a + b` and its rounding error, exactly (Knuth's TwoSum; exact also for subnormals).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// 2^-530: covers the absolute error of a Euclidean norm whose squares underflow (at most
/// sqrt(3 x 2^-1074) = 2^-536.2).
pub const TINY_LENGTH: f64 = 1.0
    / (1u128 << 106) as f64
    / (1u128 << 106) as f64
    / (1u128 << 106) as f64
    / (1u128 << 106) as f64
    / (1u128 << 106) as f64;

/// A vertex: intersection of three planes, in homogeneous coordinates normalised to `W > 0`,
/// with the permanents `p` that bound the rounding error of each coordinate.
#[derive(Clone, Copy, Debug)]
pub struct Vertex {
    pub h: [f64; 4],
    pub p: [f64; 4],
}

/// W = det(n_a; n_b; n_c) of three planes and its permanent P_W, expanded as
/// [`Vertex::from_planes_bounded`] expands them (along the first row, 2x2 minors of the other
/// two): |W~ - W| <= FILTER_DET P_W + eta (docs/exactness.md). For bisectors of seed s with
/// points b, c, d (n = point - s) W is det(b - s; c - s; d - s), the orientation of the
/// tetrahedron (s, b, c, d).
#[inline]
pub fn normals_det(a: &Plane, b: &Plane, c: &Plane) -> (f64, f64) {
    let mi = |i: usize, j: usize| b.n[i] * c.n[j] - b.n[j] * c.n[i];
    let pi = |i: usize, j: usize| b.m[i] * c.m[j] + b.m[j] * c.m[i];
    let w = a.n[0] * mi(1, 2) - a.n[1] * mi(0, 2) + a.n[2] * mi(0, 1);
    let pw = a.m[0] * pi(1, 2) + a.m[1] * pi(0, 2) + a.m[2] * pi(0, 1);
    (w, pw)
}

/// The exact sign of W of three planes around `seed` ([`normals_det`]): the float filter,
/// else the exact determinant.
#[inline]
pub fn w_sign(frame: &Frame, seed: usize, a: &Plane, b: &Plane, c: &Plane, eta: f64) -> i8 {
    let (w, pw) = normals_det(a, b, c);
    let slack = FILTER_DET * pw + eta;
    if w > slack {
        1
    } else if w < -slack {
        -1
    } else {
        exact_w_sign(frame, seed, [a.id, b.id, c.id])
    }
}

impl Vertex {
    /// Intersection of three planes. The sign of W is certified (exactly, if the filter fails);
    /// returns `None` if the planes do not meet in a single point. The coordinates are accurate:
    /// when the float evaluation cannot guarantee a position error below
    /// [`VERTEX_ACCURACY`] times the distance from the seed (nearly parallel planes, e.g. the
    /// bisectors with two seeds one ulp apart), the vertex is recomputed from the exact
    /// determinants and stored normalised, `(x, y, z, 1)`, with matching bounds.
    pub fn from_planes(
        frame: &Frame,
        seed: usize,
        a: &Plane,
        b: &Plane,
        c: &Plane,
    ) -> Option<Vertex> {
        Self::from_planes_bounded(frame, seed, a, b, c, frame.underflow_slack()).map(|v| v.0)
    }

    /// X, Y, Z, W of three planes and their permanents, as computed, without the sign of W
    /// folded in: |h_c - H_c| <= FILTER_DET p_c + eta for the exact homogeneous coordinates
    /// (docs/exactness.md). When the caller knows the exact W > 0 (the Delaunay engine's
    /// positively oriented tetrahedra), `Vertex { h, p }` satisfies the premises of
    /// [`Vertex::side_filter`] as it is, whatever the float sign of h[3].
    #[inline]
    pub fn homogeneous(a: &Plane, b: &Plane, c: &Plane) -> ([f64; 4], [f64; 4]) {
        (Self::homogeneous_h(a, b, c), Self::permanents(a, b, c))
    }

    /// X, Y, Z, W of three planes as computed, without the sign of W folded in (the first
    /// half of [`Vertex::homogeneous`]). X, Y, Z, W are the four 3x3 determinants of the 3x4
    /// matrix of rows [n | rhs], expanded along the first row and sharing the six 2x2 minors
    /// of the other two rows. Each term is a product of three entries with the roundings of
    /// any cofactor expansion, so FILTER_DET applies unchanged (docs/exactness.md).
    #[inline]
    pub fn homogeneous_h(a: &Plane, b: &Plane, c: &Plane) -> [f64; 4] {
        let ra = [a.n[0], a.n[1], a.n[2], a.rhs];
        let (rb, rc) = (
            [b.n[0], b.n[1], b.n[2], b.rhs],
            [c.n[0], c.n[1], c.n[2], c.rhs],
        );
        let mi = |i: usize, j: usize| rb[i] * rc[j] - rb[j] * rc[i];
        let (m01, m02, m03, m12, m13, m23) =
            (mi(0, 1), mi(0, 2), mi(0, 3), mi(1, 2), mi(1, 3), mi(2, 3));
        // det(columns i, j, k) = a_i m_jk - a_j m_ik + a_k m_ij (column 3 is rhs); W by
        // `normals_det`, the same operations on the same minors (bit for bit)
        let (w, _) = normals_det(a, b, c);
        [
            ra[3] * m12 + ra[1] * m23 - ra[2] * m13,
            ra[2] * m03 - ra[0] * m23 - ra[3] * m02,
            ra[0] * m13 - ra[1] * m03 + ra[3] * m01,
            w,
        ]
    }

    /// The permanents P_X, P_Y, P_Z, P_W of the magnitudes of three planes, as computed (the
    /// second half of [`Vertex::homogeneous`]: the same expansion as the determinants with
    /// every sign +).
    #[inline]
    pub fn permanents(a: &Plane, b: &Plane, c: &Plane) -> [f64; 4] {
        let ma = [a.m[0], a.m[1], a.m[2], a.mr];
        let (mb, mc) = (
            [b.m[0], b.m[1], b.m[2], b.mr],
            [c.m[0], c.m[1], c.m[2], c.mr],
        );
        let pi = |i: usize, j: usize| mb[i] * mc[j] + mb[j] * mc[i];
        let (p01, p02, p03, p12, p13, p23) =
            (pi(0, 1), pi(0, 2), pi(0, 3), pi(1, 2), pi(1, 3), pi(2, 3));
        let (_, pw) = normals_det(a, b, c);
        [
            ma[3] * p12 + ma[1] * p23 + ma[2] * p13,
            ma[2] * p03 + ma[0] * p23 + ma[3] * p02,
            ma[0] * p13 + ma[1] * p03 + ma[3] * p01,
            pw,
        ]
    }

    /// Upper bounds of the permanents without computing them (docs/exactness.md, "The
    /// lazy circumcentre"): with l_i = |M_i|_1 the L1 norm of plane i's normal magnitudes,
    /// P_W <= l_a l_b l_c (the expanded product holds every term of the permanent) and each
    /// of P_X, P_Y, P_Z <= mr_a l_b l_c + mr_b l_a l_c + mr_c l_a l_b (each term of the
    /// permanent has one factor mr_i of the rhs column and two normal magnitudes of the other
    /// rows). Returns (the bound of P_X, P_Y and P_Z, the bound of P_W); the roundings of the
    /// bounds (at most 8u relative) are within the margin of FILTER_DET (48u for 40u).
    #[inline]
    pub fn permanent_bounds(a: &Plane, b: &Plane, c: &Plane) -> (f64, f64) {
        let l = |q: &Plane| q.m[0] + q.m[1] + q.m[2];
        let (la, lb, lc) = (l(a), l(b), l(c));
        let bc = lb * lc;
        (a.mr * bc + (b.mr * lc + c.mr * lb) * la, la * bc)
    }

    /// The position x~ = (X~/W~, Y~/W~, Z~/W~) by one reciprocal of `aw` = |W~| (the sign
    /// folded into `h` already) and a rigorous bound of its L1 error (docs/exactness.md,
    /// "Vertex coordinates"), given `psum` >= P_X + P_Y + P_Z and `pw` >= P_W (computed or
    /// bounded permanents): `None` unless W is certainly away from zero.
    #[inline]
    pub fn reciprocal_position(
        h: &[f64; 4],
        aw: f64,
        psum: f64,
        pw: f64,
        eta: f64,
    ) -> Option<([f64; 3], f64)> {
        let slack = FILTER_DET * pw + eta;
        if aw > 2.0 * slack {
            let inv = 1.0 / aw;
            let x = [h[0] * inv, h[1] * inv, h[2] * inv];
            let l1 = x[0].abs() + x[1].abs() + x[2].abs();
            // 1/W rounded, then multiplied: two roundings per coordinate instead of one, which
            // the factor 2 of the bound covers (docs/exactness.md).
            let err = 2.0 * (FILTER_DET * psum + 3.0 * eta + l1 * slack) / (aw - slack);
            Some((x, err))
        } else {
            None
        }
    }

    /// The vertex made accurate as [`Vertex::from_planes_bounded`] makes it: kept when W is
    /// certainly positive and the position error is at most [`VERTEX_ACCURACY`] of the
    /// distance, else recomputed exactly from the plane identities `ids` around `seed`.
    pub fn accurate(self, frame: &Frame, seed: usize, ids: [PlaneId; 3], eta: f64) -> Vertex {
        match Self::accept(self.h, self.p, self.h[3], eta) {
            Some(v) => v.0,
            None => match Self::exact_bounded(frame, seed, ids, eta) {
                Some(v) => v.0,
                None => self,
            },
        }
    }

    /// As [`Vertex::from_planes`], with the frame's [`Frame::underflow_slack`] precomputed;
    /// also returns [`Vertex::distance_bound`].
    pub fn from_planes_bounded(
        frame: &Frame,
        seed: usize,
        a: &Plane,
        b: &Plane,
        c: &Plane,
        eta: f64,
    ) -> Option<(Vertex, f64)> {
        let (mut h, p) = Self::homogeneous(a, b, c);
        let w = h[3];
        if w < 0.0 {
            for v in &mut h {
                *v = -*v;
            }
        }
        match Self::accept(h, p, w.abs(), eta) {
            Some(v) => Some(v),
            None => Self::exact_bounded(frame, seed, [a.id, b.id, c.id], eta),
        }
    }

    /// The accuracy test of [`Vertex::from_planes_bounded`] for `h` with `h[3] = |W~| = aw`
    /// (sign already folded in): the vertex and its distance bound when W is certainly away
    /// from zero and the position error is at most [`VERTEX_ACCURACY`] times the distance,
    /// else `None` (then the exact computation decides).
    #[inline]
    fn accept(h: [f64; 4], p: [f64; 4], aw: f64, eta: f64) -> Option<(Vertex, f64)> {
        // As `position_error`, sharing the one division by W.
        if let Some(([x, y, z], err)) =
            Self::reciprocal_position(&h, aw, p[0] + p[1] + p[2], p[3], eta)
        {
            let r = (x * x + y * y + z * z).sqrt();
            // `<=` is false for NaN: an uncertain bound goes to the exact computation.
            if err <= VERTEX_ACCURACY * r {
                return Some((Vertex { h, p }, Self::bound(r, err)));
            }
        }
        None
    }

    /// The vertex of three walls of distinct axes (a corner of a walled box cell), bit for bit
    /// what [`Vertex::from_planes_bounded`] computes for the planes in the given order, without
    /// the determinants. Every entry of those rows is 0, +-1 or a wall's rhs, so W = +-1 and
    /// each minor, cofactor and permanent is exact: after the sign of W is folded in,
    /// h = (corner, 1) with the coordinate n_a rhs_a on axis a, and P = (mr_x, mr_y, mr_z, 1).
    /// A wall through the seed (rhs 0) could give a zero of the other sign, so it takes the
    /// general path, as does anything else (other planes, a corner failing the accuracy
    /// test). The unit test `walled_start_matches_the_general_reset` checks the identity.
    #[inline]
    pub fn box_corner(
        frame: &Frame,
        seed: usize,
        planes: [&Plane; 3],
        eta: f64,
    ) -> Option<(Vertex, f64)> {
        let mut h = [0.0, 0.0, 0.0, 1.0];
        let mut p = [0.0, 0.0, 0.0, 1.0];
        let mut axes = 0u8;
        let mut fast = true;
        for q in planes {
            match q.id {
                PlaneId::Wall { axis, .. } if axis < 3 => {
                    let a = axis as usize;
                    h[a] = q.n[a] * q.rhs;
                    p[a] = q.mr;
                    axes |= 1 << a;
                    fast &= q.rhs > 0.0;
                }
                _ => fast = false,
            }
        }
        if fast
            && axes == 0b111
            && let Some(v) = Self::accept(h, p, 1.0, eta)
        {
            return Some(v);
        }
        Self::from_planes_bounded(frame, seed, planes[0], planes[1], planes[2], eta)
    }

    /// The exact fallback of [`Vertex::from_planes_bounded`] (rare: kept out of line).
    #[cold]
    #[inline(never)]
    fn exact_bounded(
        frame: &Frame,
        seed: usize,
        ids: [PlaneId; 3],
        eta: f64,
    ) -> Option<(Vertex, f64)> {
        let x = exact_position(frame, seed, ids)?;
        let v = Vertex {
            h: [x[0], x[1], x[2], 1.0],
            p: [
                x[0].abs() * (1.0 + 4.0 * U),
                x[1].abs() * (1.0 + 4.0 * U),
                x[2].abs() * (1.0 + 4.0 * U),
                1.0,
            ],
        };
        Some((v, v.distance_bound(eta)))
    }

    /// Euclidean norm of [`Vertex::position`] as computed (see [`Vertex::distance_bound`]).
    #[inline]
    fn norm(&self) -> f64 {
        let [x, y, z] = self.position();
        (x * x + y * y + z * z).sqrt()
    }

    /// Upper bound of the exact distance from the computed norm `r` and the position error.
    #[inline]
    fn bound(r: f64, err: f64) -> f64 {
        // sqrt of the rounded sum of squares: relative error <= 3u, absolute <= 2^-536 when
        // the squares underflow.
        let b = ((r * (1.0 + 4.0 * U) + TINY_LENGTH) + err) * (1.0 + 2.0 * U);
        if b.is_nan() { f64::INFINITY } else { b }
    }

    /// Cartesian position in the local frame.
    #[inline]
    pub fn position(&self) -> [f64; 3] {
        let w = self.h[3];
        [self.h[0] / w, self.h[1] / w, self.h[2] / w]
    }

    /// A rigorous bound of the L1 distance between [`Vertex::position`] and the exact vertex
    /// (`+inf` when W is not certainly away from zero, NaN only for NaN input). With
    /// |X~ - X| <= FILTER_DET P_X + eta (each coordinate) and |W~ - W| <= FILTER_DET P_W + eta,
    /// |x~ - x|_1 <= (sum |X~ - X| + |x~|_1 |W~ - W|) / (|W~| - |W~ - W|), doubled for the
    /// rounding of the division and of this bound (docs/exactness.md).
    #[inline]
    pub fn position_error(&self, eta: f64) -> f64 {
        let w = self.h[3];
        let slack = FILTER_DET * self.p[3] + eta;
        if w > 2.0 * slack {
            let [x, y, z] = self.position();
            let l1 = x.abs() + y.abs() + z.abs();
            2.0 * (FILTER_DET * (self.p[0] + self.p[1] + self.p[2]) + 3.0 * eta + l1 * slack)
                / (w - slack)
        } else if w.is_nan() {
            f64::NAN
        } else {
            f64::INFINITY
        }
    }

    /// A rigorous upper bound of the exact vertex's distance from the seed (`+inf` when no
    /// finite bound is certain; never NaN).
    #[inline]
    pub fn distance_bound(&self, eta: f64) -> f64 {
        Self::bound(self.norm(), self.position_error(eta))
    }

    /// Floating-point side value and its error bound for plane `q`: the vertex is certainly
    /// strictly outside when `t > bound`, certainly strictly inside when `t < -bound`, and
    /// undecided otherwise (including a NaN value or bound). `eta` is the frame's
    /// [`Frame::underflow_slack`].
    #[inline]
    pub fn side_filter(&self, q: &Plane, eta: f64) -> (f64, f64) {
        let t = q.n[0] * self.h[0] + q.n[1] * self.h[1] + q.n[2] * self.h[2] - q.rhs * self.h[3];
        let b = q.m[0] * self.p[0] + q.m[1] * self.p[1] + q.m[2] * self.p[2] + q.mr * self.p[3];
        (t, FILTER_TEST * b + eta)
    }
}

/// Exact side of the vertex defined by planes `v` (around seed `seed`) with respect to plane `q`:
/// +1 strictly outside, 0 on the plane, -1 strictly inside. Uses the float filter first.
#[inline]
pub fn side(frame: &Frame, seed: usize, vert: &Vertex, v: [PlaneId; 3], q: &Plane) -> i8 {
    side_eta(frame, seed, vert, v, q, frame.underflow_slack())
}

/// As [`side`], with the frame's [`Frame::underflow_slack`] precomputed.
#[inline]
pub fn side_eta(
    frame: &Frame,
    seed: usize,
    vert: &Vertex,
    v: [PlaneId; 3],
    q: &Plane,
    eta: f64,
) -> i8 {
    let (t, b) = vert.side_filter(q, eta);
    if t > b {
        1
    } else if t < -b {
        -1
    } else {
        exact_side(frame, seed, v, q.id)
    }
}

// ---------------------------------------------------------------------------------------------
// Exact arithmetic: every input f64 is m * 2^e with integer m; scaled by 2^-emin all plane
// coefficients become integers and determinants are evaluated in BigInt.

fn decompose(x: f64) -> (i64, i32) {
    if x == 0.0 {
        return (0, 0);
    }
    let bits = x.to_bits();
    let sign = if bits >> 63 == 0 { 1i64 } else { -1 };
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = (bits & 0xf_ffff_ffff_ffff) as i64;
    let (mut m, mut e) = if exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1i64 << 52), exp - 1075)
    };
    let tz = m.trailing_zeros() as i32;
    m >>= tz;
    e += tz;
    (sign * m, e)
}

/// Collects the f64 values a set of planes depends on.
fn values(frame: &Frame, seed: usize, ids: &[PlaneId], out: &mut Vec<f64>) {
    out.extend_from_slice(&frame.seeds[seed]);
    for id in ids {
        match *id {
            PlaneId::Bisector { j, shift } => {
                out.extend_from_slice(&frame.seeds[j as usize]);
                for (k, l) in shift.iter().zip(frame.period) {
                    if *k != 0 {
                        out.push(l);
                    }
                }
            }
            PlaneId::Wall { axis, high } => out.push(if high {
                frame.hi[axis as usize]
            } else {
                frame.lo[axis as usize]
            }),
        }
    }
}

struct Scaled {
    emin: i32,
}

impl Scaled {
    fn new(vals: &[f64]) -> Scaled {
        let emin = vals
            .iter()
            .filter(|v| **v != 0.0)
            .map(|v| decompose(*v).1)
            .min()
            .unwrap_or(0);
        Scaled { emin }
    }
    /// `x` as an integer in units of 2^emin. Every value passed here was collected by `values`
    /// (zero has no exponent), so `e >= emin`.
    fn int(&self, x: f64) -> BigInt {
        let (m, e) = decompose(x);
        if m == 0 {
            return BigInt::zero();
        }
        debug_assert!(
            e >= self.emin,
            "value {x} not collected for the common scale"
        );
        BigInt::from(m) << ((e - self.emin) as usize)
    }
}

/// Integer row `[n0, n1, n2, rhs]` of a plane in the scaled local frame, up to a positive factor.
fn exact_row(frame: &Frame, seed: usize, id: PlaneId, sc: &Scaled) -> [BigInt; 4] {
    let s = frame.seeds[seed];
    match id {
        PlaneId::Bisector { j, shift } => {
            let p = frame.seeds[j as usize];
            // The period enters only for shifted components: `values` collects it only there,
            // so the common scale may be finer than the period's exponent otherwise.
            let d: Vec<BigInt> = (0..3)
                .map(|c| {
                    let img = if shift[c] == 0 {
                        sc.int(p[c])
                    } else {
                        sc.int(p[c]) + BigInt::from(shift[c]) * sc.int(frame.period[c])
                    };
                    img - sc.int(s[c])
                })
                .collect();
            let r = &d[0] * &d[0] + &d[1] * &d[1] + &d[2] * &d[2];
            [&d[0] * 2, &d[1] * 2, &d[2] * 2, r]
        }
        PlaneId::Wall { axis, high } => {
            let a = axis as usize;
            let mut row = [
                BigInt::zero(),
                BigInt::zero(),
                BigInt::zero(),
                BigInt::zero(),
            ];
            if high {
                row[a] = BigInt::from(1);
                row[3] = sc.int(frame.hi[a]) - sc.int(s[a]);
            } else {
                row[a] = BigInt::from(-1);
                row[3] = sc.int(s[a]) - sc.int(frame.lo[a]);
            }
            row
        }
    }
}

fn bdet3(r: &[[BigInt; 4]; 3], cols: [usize; 3]) -> BigInt {
    let a = |i: usize, k: usize| &r[i][cols[k]];
    a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1))
        - a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0))
        + a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0))
}

fn sgn(x: &BigInt) -> i8 {
    if x.is_zero() {
        0
    } else if x.is_positive() {
        1
    } else {
        -1
    }
}

/// Exact homogeneous coordinates of the vertex of three planes, scaled.
fn exact_vertex(frame: &Frame, seed: usize, v: [PlaneId; 3], sc: &Scaled) -> [BigInt; 4] {
    let rows = [
        exact_row(frame, seed, v[0], sc),
        exact_row(frame, seed, v[1], sc),
        exact_row(frame, seed, v[2], sc),
    ];
    [
        bdet3(&rows, [3, 1, 2]),
        bdet3(&rows, [0, 3, 2]),
        bdet3(&rows, [0, 1, 3]),
        bdet3(&rows, [0, 1, 2]),
    ]
}

/// `num / den * 2^e` to within 2.1 u relative (plus the absolute rounding of a subnormal
/// result): the quotient is truncated to at least 66 significant bits, then rounded once.
fn ratio_to_f64(num: &BigInt, den: &BigInt, e: i32) -> f64 {
    if num.is_zero() {
        return 0.0;
    }
    let k = 66 - (num.bits() as i64 - den.bits() as i64);
    let q = if k >= 0 {
        (num << k as usize) / den
    } else {
        num / (den << (-k) as usize)
    };
    // 65 <= bits(q) <= 67, so q fits an i128 and converts with one rounding.
    let qf = i128::try_from(&q).map(|v| v as f64).unwrap_or(f64::NAN);
    ldexp(qf, e as i64 - k)
}

/// x 2^n without intermediate overflow or underflow for |n| up to a few thousand.
fn ldexp(mut x: f64, mut n: i64) -> f64 {
    let big = 2f64.powi(900);
    let small = 2f64.powi(-900);
    while n > 900 {
        x *= big;
        n -= 900;
    }
    while n < -900 {
        x *= small;
        n += 900;
    }
    x * 2f64.powi(n as i32)
}

/// Exact vertex of three planes, rounded to f64 (each coordinate within 2.1 u relative);
/// `None` if the planes do not meet in one point.
fn exact_position(frame: &Frame, seed: usize, v: [PlaneId; 3]) -> Option<[f64; 3]> {
    let mut vals = Vec::with_capacity(16);
    values(frame, seed, &v, &mut vals);
    let sc = Scaled::new(&vals);
    let h = exact_vertex(frame, seed, v, &sc);
    if h[3].is_zero() {
        return None;
    }
    // Rows are integers in units of 2^emin (lengths) and 2^2emin (bisector rhs), so the
    // Cramer quotient is the position in units of 2^emin.
    Some([0, 1, 2].map(|c| ratio_to_f64(&h[c], &h[3], sc.emin)))
}

/// Exact sign of W = det(normals) of three planes.
pub fn exact_w_sign(frame: &Frame, seed: usize, v: [PlaneId; 3]) -> i8 {
    let mut vals = Vec::with_capacity(16);
    values(frame, seed, &v, &mut vals);
    let sc = Scaled::new(&vals);
    let rows = [
        exact_row(frame, seed, v[0], &sc),
        exact_row(frame, seed, v[1], &sc),
        exact_row(frame, seed, v[2], &sc),
    ];
    sgn(&bdet3(&rows, [0, 1, 2]))
}

/// Exact side of the vertex of planes `v` with respect to plane `q` (+1 outside, 0 on, -1 inside).
pub fn exact_side(frame: &Frame, seed: usize, v: [PlaneId; 3], q: PlaneId) -> i8 {
    let mut vals = Vec::with_capacity(20);
    values(frame, seed, &[v[0], v[1], v[2], q], &mut vals);
    let sc = Scaled::new(&vals);
    let h = exact_vertex(frame, seed, v, &sc);
    let r = exact_row(frame, seed, q, &sc);
    let t = &r[0] * &h[0] + &r[1] * &h[1] + &r[2] * &h[2] - &r[3] * &h[3];
    sgn(&t) * sgn(&h[3])
}

/// Exact comparison of squared distances `|x - a|^2` and `|x - b|^2` (Less: `x` is strictly
/// nearer `a`), for f64 inputs taken as exact dyadic rationals. Used by the lattice labellers to
/// decide points equidistant from two seeds (docs/lattice.md).
pub fn exact_cmp_dist2(x: [f64; 3], a: [f64; 3], b: [f64; 3]) -> std::cmp::Ordering {
    let mut vals = Vec::with_capacity(9);
    vals.extend_from_slice(&x);
    vals.extend_from_slice(&a);
    vals.extend_from_slice(&b);
    let sc = Scaled::new(&vals);
    let d2 = |p: &[f64; 3]| -> BigInt {
        (0..3)
            .map(|c| {
                let d = sc.int(x[c]) - sc.int(p[c]);
                &d * &d
            })
            .sum()
    };
    d2(&a).cmp(&d2(&b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sort_key_orders_like_plane_id() {
        // every pair of a set covering both kinds, shift signs and extremes, j boundaries
        let mut ids = Vec::new();
        for j in [0u32, 1, 2, 255, 256, 65_535, u32::MAX - 1, u32::MAX] {
            for s in [
                [0i8; 3],
                [-1, 0, 0],
                [1, 0, 0],
                [0, -128, 127],
                [127, 127, 127],
                [-128, -1, 1],
            ] {
                ids.push(PlaneId::Bisector { j, shift: s });
            }
        }
        for axis in 0..3u8 {
            for high in [false, true] {
                ids.push(PlaneId::Wall { axis, high });
            }
        }
        for a in &ids {
            for b in &ids {
                assert_eq!(a.sort_key().cmp(&b.sort_key()), a.cmp(b), "{a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn decompose_is_exact() {
        for x in [1.0, 0.1, -3.75, 1e-300, 5e-324, 123456.789, -0.0] {
            let (m, e) = decompose(x);
            assert_eq!((m as f64) * 2f64.powi(e), x, "{x}");
        }
    }

    #[test]
    fn exact_side_detects_cospherical_zero() {
        // Seed 0 and seeds 1-4 lie on one sphere (centre c = (0.5, 0.5, 0.5), radius 1/4, all
        // coordinates dyadic, so exactly): seed 0 = c - e_z/4, seeds 1-4 = c +- e_x/4, c +- e_y/4.
        // The vertex of the bisectors with 1, 2, 3 is the centre of the sphere through 0-3,
        // which is c; seed 4 is on the same sphere, so its bisector passes exactly through the
        // vertex: the exact sign is 0. A control seed 5 off the sphere gives a nonzero sign
        // equal to the float filter's where that is certain.
        let seeds = [
            [0.5, 0.5, 0.25],
            [0.75, 0.5, 0.5],
            [0.25, 0.5, 0.5],
            [0.5, 0.75, 0.5],
            [0.5, 0.25, 0.5],
            [0.5, 0.5, 0.8],
        ];
        let frame = Frame {
            seeds: &seeds,
            lo: [0.0; 3],
            hi: [1.0; 3],
            period: [1.0; 3],
        };
        let b = |j: u32| PlaneId::Bisector { j, shift: [0; 3] };
        assert_eq!(exact_side(&frame, 0, [b(1), b(2), b(3)], b(4)), 0);
        let planes: Vec<Plane> = (1..6).map(|j| Plane::new(&frame, 0, b(j))).collect();
        let v = Vertex::from_planes(&frame, 0, &planes[0], &planes[1], &planes[2]).unwrap();
        let s = side(&frame, 0, &v, [b(1), b(2), b(3)], &planes[4]);
        let e = exact_side(&frame, 0, [b(1), b(2), b(3)], b(5));
        assert_ne!(e, 0, "seed 5 is off the sphere");
        assert_eq!(s, e);
    }
}
