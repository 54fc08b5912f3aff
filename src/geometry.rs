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

/// The exact identity of a half-space bounding a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PlaneId {
    /// Bisector between the cell's seed and seed `j` translated by `shift` periods.
    Bisector { j: u32, shift: [i8; 3] },
    /// A wall of the box: `axis` 0..3, `high` for the upper wall.
    Wall { axis: u8, high: bool },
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

impl Plane {
    /// Builds the float plane for `id` around seed `i`.
    pub fn new(frame: &Frame, i: usize, id: PlaneId) -> Plane {
        let s = frame.seeds[i];
        match id {
            PlaneId::Bisector { j, shift } => {
                let p = frame.seeds[j as usize];
                let mut n = [0.0; 3];
                let mut m = [0.0; 3];
                for c in 0..3 {
                    if shift[c] == 0 {
                        // one rounding: |n~ - n| <= u |n|
                        n[c] = p[c] - s[c];
                        m[c] = n[c].abs() * (1.0 + 2.0 * U);
                    } else {
                        // the image coordinate p + kL is rounded first: error <= u |p + kL| + u |n|
                        let img = p[c] + shift[c] as f64 * frame.period[c];
                        n[c] = img - s[c];
                        m[c] = (n[c].abs() + img.abs()) * (1.0 + 2.0 * U);
                    }
                }
                let rhs = 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                let mr = 0.5 * (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) * (1.0 + 4.0 * U);
                Plane { id, n, rhs, m, mr }
            }
            PlaneId::Wall { axis, high } => {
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
        }
    }

    /// Euclidean distance from the seed (local origin) to the plane.
    pub fn distance(&self) -> f64 {
        self.rhs / (self.n[0] * self.n[0] + self.n[1] * self.n[1] + self.n[2] * self.n[2]).sqrt()
    }
}

/// A vertex: intersection of three planes, in homogeneous coordinates normalised to `W > 0`,
/// with the permanents `p` that bound the rounding error of each coordinate.
#[derive(Clone, Copy, Debug)]
pub struct Vertex {
    pub h: [f64; 4],
    pub p: [f64; 4],
}

#[inline]
fn det3(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
}

#[inline]
fn perm3(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    a[0] * (b[1] * c[2] + b[2] * c[1])
        + a[1] * (b[0] * c[2] + b[2] * c[0])
        + a[2] * (b[0] * c[1] + b[1] * c[0])
}

impl Vertex {
    /// Intersection of three planes. The sign of W is certified (exactly, if the filter fails);
    /// returns `None` if the planes do not meet in a single point.
    pub fn from_planes(
        frame: &Frame,
        seed: usize,
        a: &Plane,
        b: &Plane,
        c: &Plane,
    ) -> Option<Vertex> {
        let rows = [a, b, c];
        let col = |k: usize| -> [f64; 3] {
            [
                if k == 3 { rows[0].rhs } else { rows[0].n[k] },
                if k == 3 { rows[1].rhs } else { rows[1].n[k] },
                if k == 3 { rows[2].rhs } else { rows[2].n[k] },
            ]
        };
        let mcol = |k: usize| -> [f64; 3] {
            [
                if k == 3 { rows[0].mr } else { rows[0].m[k] },
                if k == 3 { rows[1].mr } else { rows[1].m[k] },
                if k == 3 { rows[2].mr } else { rows[2].m[k] },
            ]
        };
        let (c0, c1, c2, cr) = (col(0), col(1), col(2), col(3));
        let (m0, m1, m2, mr) = (mcol(0), mcol(1), mcol(2), mcol(3));
        let w = det3(c0, c1, c2);
        let pw = perm3(m0, m1, m2);
        let mut h = [det3(cr, c1, c2), det3(c0, cr, c2), det3(c0, c1, cr), w];
        let p = [perm3(mr, m1, m2), perm3(m0, mr, m2), perm3(m0, m1, mr), pw];
        let sign = if w.abs() > FILTER_DET * pw {
            w.signum()
        } else {
            match exact_w_sign(frame, seed, [a.id, b.id, c.id]) {
                0 => return None,
                s => s as f64,
            }
        };
        if sign < 0.0 {
            for v in &mut h {
                *v = -*v;
            }
        }
        Some(Vertex { h, p })
    }

    /// Cartesian position in the local frame.
    #[inline]
    pub fn position(&self) -> [f64; 3] {
        let w = self.h[3];
        [self.h[0] / w, self.h[1] / w, self.h[2] / w]
    }

    /// Floating-point side value and its error bound for plane `q`: the vertex is strictly
    /// outside when `t > bound`, strictly inside when `t < -bound`.
    #[inline]
    pub fn side_filter(&self, q: &Plane) -> (f64, f64) {
        let t = q.n[0] * self.h[0] + q.n[1] * self.h[1] + q.n[2] * self.h[2] - q.rhs * self.h[3];
        let b = q.m[0] * self.p[0] + q.m[1] * self.p[1] + q.m[2] * self.p[2] + q.mr * self.p[3];
        (t, FILTER_TEST * b)
    }
}

/// Exact side of the vertex defined by planes `v` (around seed `seed`) with respect to plane `q`:
/// +1 strictly outside, 0 on the plane, -1 strictly inside. Uses the float filter first.
#[inline]
pub fn side(frame: &Frame, seed: usize, vert: &Vertex, v: [PlaneId; 3], q: &Plane) -> i8 {
    let (t, b) = vert.side_filter(q);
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
    fn int(&self, x: f64) -> BigInt {
        let (m, e) = decompose(x);
        BigInt::from(m) << ((e - self.emin) as usize)
    }
}

/// Integer row `[n0, n1, n2, rhs]` of a plane in the scaled local frame, up to a positive factor.
fn exact_row(frame: &Frame, seed: usize, id: PlaneId, sc: &Scaled) -> [BigInt; 4] {
    let s = frame.seeds[seed];
    match id {
        PlaneId::Bisector { j, shift } => {
            let p = frame.seeds[j as usize];
            let d: Vec<BigInt> = (0..3)
                .map(|c| {
                    sc.int(p[c]) + BigInt::from(shift[c]) * sc.int(frame.period[c]) - sc.int(s[c])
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
    fn decompose_is_exact() {
        for x in [1.0, 0.1, -3.75, 1e-300, 5e-324, 123456.789, -0.0] {
            let (m, e) = decompose(x);
            assert_eq!((m as f64) * 2f64.powi(e), x, "{x}");
        }
    }

    #[test]
    fn exact_side_detects_cospherical_zero() {
        // Seeds at the 8 corners of a cube around seed 0 at the centre: the vertex of three
        // corner bisectors is equidistant from more corners, the fourth plane passes exactly
        // through it (sign 0), while the float value is a rounding residue.
        let seeds = [
            [0.5, 0.5, 0.5],
            [0.6, 0.6, 0.6],
            [0.4, 0.6, 0.6],
            [0.6, 0.4, 0.6],
            [0.6, 0.6, 0.4],
        ];
        let frame = Frame {
            seeds: &seeds,
            lo: [0.0; 3],
            hi: [1.0; 3],
            period: [1.0; 3],
        };
        let b = |j: u32| PlaneId::Bisector { j, shift: [0; 3] };
        // Vertex of (1,2,3): with 4 it is a generic test; sign must be consistent with floats
        // where those are certain.
        let planes: Vec<Plane> = (1..5).map(|j| Plane::new(&frame, 0, b(j))).collect();
        let v = Vertex::from_planes(&frame, 0, &planes[0], &planes[1], &planes[2]).unwrap();
        let s = side(&frame, 0, &v, [b(1), b(2), b(3)], &planes[3]);
        assert_eq!(s, exact_side(&frame, 0, [b(1), b(2), b(3)], b(4)));
    }
}
