//! Points on the faces of the network: the galaxies of the model.
//!
//! A [`Region`] says where galaxies may lie: the whole network, a survey [`Slice`], or a
//! spherical [`Shell`] about an observer (optionally restricted to a sky [`SkyMask`]). Its
//! distance range is cut into shells; [`AreaTable::new`] computes, for every face image and
//! shell, the exact area of face ∩ region ∩ shell (the analytic section areas of
//! [`crate::sections`]: Green's integral for slices, polygon ∩ disk in closed form for spheres).
//!
//! [`AreaTable::sample`] then places a requested number of points in each shell:
//! 1. the points are split between the face pieces in proportion to their exact areas (a
//!    multinomial split down a fixed binary tree over the pieces' keys, in exact integer
//!    masses: module `draw`);
//! 2. each piece draws its points uniformly on its face polygon, clipped first by planes that
//!    bound the region (exactly: every clip is a half-space containing face ∩ region ∩
//!    shell), by a triangle fan weighted by triangle area, until each lies in the region and
//!    the shell (the region's exact boundary): uniform points of the piece;
//! 3. a point is kept if it lies in the sky mask (if any) and then with the caller's weight
//!    w(p) in [0, 1] (a latitude selection); with rejections the shell draws in rounds, and
//!    when a round accepts more points than the shell still needs, the needed number is
//!    chosen uniformly among them.
//!
//! Steps 1-2 give uniform points on the face area in the region and the shell, and step 3
//! turns them into points of density proportional to w: exact in distribution. Every random
//! number comes from a stream keyed by (seed, shell, round, tree node or piece key), the keys
//! built from seed ids, so the output does not depend on the thread count, nor on how the
//! faces are split between processes (the distributed `simulate`, docs/distributed.md).
//!
//! Thick faces ([`Thickness`]): each point is then moved along the face normal by a Gaussian
//! offset of standard deviation sigma, the paper's p(x) ∝ exp(-x^2 / 2 sigma^2) (eq.
//! `gaussian`); [`Thickness::weight`] is the same profile, used by the thick-face correlation
//! analysis ([`crate::correlation::thick`]).

pub(crate) mod draw;
pub mod thick_faces;

use crate::error::{Error, Result};
use crate::sections::{
    FaceImage, V3, add, cross, dot, faces_meeting, norm, plane_basis, scale, slice, sub, with_face,
};
use crate::tessellate::{Neighbor, Tessellation};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

pub use crate::sections::slice::Slice;

/// A spherical shell r_min <= |x - observer| <= r_max (the whole sky).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Shell {
    pub observer: V3,
    pub r_min: f64,
    pub r_max: f64,
}

impl Shell {
    fn validate(&self) -> Result<()> {
        if !(self.observer.iter().all(|x| x.is_finite())) {
            return Err(Error::param(
                "observer",
                format!("{:?}", self.observer),
                "must be finite",
            ));
        }
        if !(self.r_min.is_finite() && self.r_min >= 0.0 && self.r_max.is_finite())
            || self.r_max <= self.r_min
        {
            return Err(Error::param(
                "r_max",
                format!("[{}, {}]", self.r_min, self.r_max),
                "distances must be finite with 0 <= r_min < r_max",
            ));
        }
        Ok(())
    }
}

/// An equal-area sky mask: the sphere cut into `rows` bands of equal width in sin(latitude)
/// and `cols` equal ranges of longitude, each pixel in or out. Latitude and longitude are those
/// of the box axes seen from the observer (longitude from +X towards +Y, latitude towards +Z).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SkyMask {
    pub rows: usize,
    pub cols: usize,
    /// Row-major, `rows * cols` flags; row 0 is the southernmost band.
    pub pixels: Vec<bool>,
}

impl SkyMask {
    /// The largest mask accepted (pixels), a memory bound: 64 M pixels.
    pub const MAX_PIXELS: usize = 1 << 26;

    /// A mask with every pixel in (`full`) or out.
    pub fn new(rows: usize, cols: usize, full: bool) -> Result<SkyMask> {
        if rows == 0 || cols == 0 || rows.saturating_mul(cols) > Self::MAX_PIXELS {
            return Err(Error::param(
                "mask",
                format!("{rows} x {cols}"),
                format!("need 1 <= rows x cols <= {}", Self::MAX_PIXELS),
            ));
        }
        Ok(SkyMask {
            rows,
            cols,
            pixels: vec![full; rows * cols],
        })
    }

    /// The pixel of a direction (any non-zero vector).
    pub fn pixel(&self, d: V3) -> usize {
        let r = norm(d);
        let s = (d[2] / r).clamp(-1.0, 1.0);
        let row = (((s + 1.0) * 0.5 * self.rows as f64) as usize).min(self.rows - 1);
        let phi = d[1].atan2(d[0]).rem_euclid(TAU);
        let col = ((phi / TAU * self.cols as f64) as usize).min(self.cols - 1);
        row * self.cols + col
    }

    /// Whether a direction is in the mask.
    pub fn contains(&self, d: V3) -> bool {
        self.pixels[self.pixel(d)]
    }

    /// The pixel of (longitude, latitude) in degrees.
    pub fn pixel_lon_lat(&self, lon_deg: f64, lat_deg: f64) -> usize {
        let (lo, la) = (lon_deg.to_radians(), lat_deg.to_radians());
        self.pixel([la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin()])
    }

    /// The fraction of the sky in the mask (pixels have equal area).
    pub fn sky_fraction(&self) -> f64 {
        self.pixels.iter().filter(|&&p| p).count() as f64 / self.pixels.len() as f64
    }

    /// The mask of the pixels holding at least `min_count` of the given directions
    /// (longitude, latitude in degrees): a survey footprint from its randoms.
    pub fn from_directions(
        rows: usize,
        cols: usize,
        lon_lat_deg: &[(f64, f64)],
        min_count: usize,
    ) -> Result<SkyMask> {
        let mut m = SkyMask::new(rows, cols, false)?;
        let mut counts = vec![0usize; rows * cols];
        for &(lo, la) in lon_lat_deg {
            if lo.is_finite() && la.is_finite() {
                counts[m.pixel_lon_lat(lo, la)] += 1;
            }
        }
        for (p, &c) in m.pixels.iter_mut().zip(&counts) {
            *p = c >= min_count.max(1);
        }
        if !m.pixels.iter().any(|&p| p) {
            return Err(Error::Input(format!(
                "empty footprint: no pixel of the {rows} x {cols} equal-area grid holds {} of the {} directions",
                min_count.max(1),
                lon_lat_deg.len()
            )));
        }
        Ok(m)
    }
}

/// Where the points may lie.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Region {
    /// Every interior face of the network (faces on the walls of a walled box excluded).
    Network,
    /// A survey slice (its distance range is cut into the shells).
    Slice(Slice),
    /// A spherical shell about the observer, optionally inside a sky mask.
    Sky { shell: Shell, mask: Option<SkyMask> },
}

impl Region {
    fn validate(&self) -> Result<()> {
        match self {
            Region::Network => Ok(()),
            Region::Slice(s) => s.validate(),
            Region::Sky { shell, .. } => shell.validate(),
        }
    }

    /// The observer, for regions that have one.
    pub fn observer(&self) -> Option<V3> {
        match self {
            Region::Network => None,
            Region::Slice(s) => Some(s.observer),
            Region::Sky { shell, .. } => Some(shell.observer),
        }
    }

    /// The region's distance range.
    pub fn distance_range(&self) -> Option<(f64, f64)> {
        match self {
            Region::Network => None,
            Region::Slice(s) => Some((s.r_min, s.r_max)),
            Region::Sky { shell, .. } => Some((shell.r_min, shell.r_max)),
        }
    }

    /// Whether p lies in the region with its distance in [a, b] (the exact boundary, in floating
    /// point), the sky mask aside.
    fn contains(&self, p: V3, a: f64, b: f64) -> bool {
        match self {
            Region::Network => true,
            Region::Slice(s) => {
                let x = sub(p, s.observer);
                let r2 = dot(x, x);
                r2 >= a * a && r2 <= b * b && s.contains(p)
            }
            Region::Sky { shell, .. } => {
                let x = sub(p, shell.observer);
                let r2 = dot(x, x);
                r2 >= a * a && r2 <= b * b
            }
        }
    }

    /// Whether a point of the region's shells lies inside its sky mask (true without one). The
    /// exact areas are those of the unmasked shells, so the mask acts as a rejection of whole
    /// draws (step 3), never inside a piece.
    fn in_mask(&self, p: V3) -> bool {
        match self {
            Region::Sky {
                shell,
                mask: Some(m),
            } => m.contains(sub(p, shell.observer)),
            _ => true,
        }
    }

    /// The polygon clipped by half-spaces that contain region ∩ {a <= r <= b} (any superset
    /// keeps the rejection sampling exact; a tighter one only makes it faster).
    fn clip_to_bounds(&self, poly: Vec<V3>, a: f64, b: f64) -> Vec<V3> {
        // The cube |x_c - o_c| <= b about the observer contains the ball of radius b.
        let poly = match self.observer() {
            Some(o) => {
                let mut p = poly;
                for c in 0..3 {
                    for sg in [1.0, -1.0] {
                        let mut h = [0.0; 3];
                        h[c] = sg;
                        p = clip(&p, o, h, b);
                    }
                }
                p
            }
            None => poly,
        };
        let Region::Slice(s) = self else {
            return poly;
        };
        if poly.is_empty() {
            return poly;
        }
        let o = s.observer;
        let lat = 0.5 * s.alpha;
        // |Z| <= r sin(alpha/2) <= b sin(alpha/2) inside the slice.
        let zmax = b * lat.sin();
        let mut p = clip(&poly, o, [0.0, 0.0, 1.0], zmax);
        p = clip(&p, o, [0.0, 0.0, -1.0], zmax);
        if p.is_empty() {
            return p;
        }
        // The strips' wedges are disjoint: when the polygon meets exactly one, clip by it.
        let mut only: Option<Vec<V3>> = None;
        for &(p0, p1) in &s.strips {
            let mut q = clip(&p, o, [p0.sin(), -p0.cos(), 0.0], 0.0);
            q = clip(&q, o, [-p1.sin(), p1.cos(), 0.0], 0.0);
            let w = p1 - p0;
            if !q.is_empty() && w < PI {
                // Along the strip's central direction d: x . d = rho cos(phi - phi_c) lies in
                // [a cos(alpha/2) cos(w/2), b].
                let pc = 0.5 * (p0 + p1);
                let d = [pc.cos(), pc.sin(), 0.0];
                q = clip(&q, o, d, b);
                q = clip(&q, o, scale(d, -1.0), -a * lat.cos() * (0.5 * w).cos());
            }
            if !q.is_empty() {
                if only.is_some() {
                    return p;
                }
                only = Some(q);
            }
        }
        only.unwrap_or_default()
    }
}

/// The paper's thick faces: a Gaussian profile of standard deviation sigma about the face
/// plane, p(x) ∝ exp(-x^2 / (2 sigma^2)) (eq. `gaussian`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Thickness {
    pub sigma: f64,
}

impl Thickness {
    /// Checks sigma > 0 and finite.
    pub fn new(sigma: f64) -> Result<Thickness> {
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(Error::param(
                "sigma",
                sigma,
                "the face thickness must be a positive finite length",
            ));
        }
        Ok(Thickness { sigma })
    }

    /// p(x) / p(0) = exp(-x^2 / (2 sigma^2)).
    pub fn weight(&self, x: f64) -> f64 {
        self.weight_sq(x * x)
    }

    /// The same profile of the squared distance x^2.
    pub fn weight_sq(&self, x2: f64) -> f64 {
        (-x2 / (2.0 * self.sigma * self.sigma)).exp()
    }

    /// An offset along the normal drawn from p(x).
    pub fn offset<R: Rng>(&self, rng: &mut R) -> f64 {
        let z: f64 = rng.sample(rand_distr::StandardNormal);
        self.sigma * z
    }
}

/// One face image's exact area inside one shell of the region.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Piece {
    pub face: u32,
    pub image: [i8; 3],
    pub shell: u32,
    pub area: f64,
}

/// A sampled point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FacePoint {
    /// Position (box coordinates), after the thickness offset if any.
    pub pos: V3,
    /// The face it was drawn on (index into `Tessellation::faces`) and its periodic image.
    pub face: u32,
    pub image: [i8; 3],
    /// The shell it was drawn in.
    pub shell: u32,
    /// Signed offset along the face normal (0 without thickness).
    pub offset: f64,
}

/// Exact face areas per shell of a region.
#[derive(Debug, Clone)]
pub struct AreaTable {
    pub region: Region,
    /// Shell edges in distance (for [`Region::Network`]: one shell, edges [0, 0]).
    pub edges: Vec<f64>,
    /// Pieces grouped by shell (shell order, then key order: owner seed, face among the
    /// owner's faces, image).
    pub pieces: Vec<Piece>,
    /// Index range of each shell's pieces in `pieces`.
    pub shell_ranges: Vec<(usize, usize)>,
    /// Total face area in each shell (the exact sum of the pieces' masses, rounded once).
    pub shell_area: Vec<f64>,
    /// Per piece: its key and mass (module [`draw`]).
    pub(crate) keys: Vec<u64>,
    pub(crate) mass: Vec<u128>,
    /// Per shell: the total mass over every process.
    pub(crate) shell_mass: Vec<u128>,
    /// Bits of the key space.
    pub(crate) key_bits: u32,
}

/// Relative tolerance (of a face's size squared) of the slice areas' conic quadrature: the areas
/// only weight the choice of a face, and an error of 1e-11 of a face's area in a probability is
/// far below any statistical resolution (the area of a piece is otherwise in closed form).
pub const AREA_REL_TOL: f64 = 1e-11;

/// The largest number of shells accepted (a memory and time bound).
pub const MAX_SHELLS: usize = 100_000;

/// Tries allowed per requested point before a shell is declared unable to hold its points.
const TRIES_PER_POINT: u64 = 20_000;
/// Tries allowed per shell in any case.
const TRIES_BASE: u64 = 2_000_000;

/// Area of the part of a convex polygon (planar, unit normal n, plane n . x = offset) inside
/// the ball |x - centre| <= radius, in closed form: the plane meets the ball in a disk, and
/// the area is the sum over edges of the signed area of triangle (foot, p_i, p_i+1) ∩ disk
/// (triangle parts inside, circular sectors outside).
pub(crate) fn polygon_ball_area(vs: &[V3], n: V3, offset: f64, centre: V3, radius: f64) -> f64 {
    if vs.len() < 3 {
        return 0.0;
    }
    let c = offset - dot(n, centre);
    let rho2 = radius * radius - c * c;
    if rho2 <= 0.0 {
        return 0.0;
    }
    let foot = add(centre, scale(n, c));
    let (e1, e2) = plane_basis(n);
    let p2: Vec<[f64; 2]> = vs
        .iter()
        .map(|&v| {
            let d = sub(v, foot);
            [dot(d, e1), dot(d, e2)]
        })
        .collect();
    // Decide disjoint / contained exactly in geometric terms first, so that a polygon the
    // disk does not reach gets 0 (not the rounding residue of a sum of sectors).
    let m = p2.len();
    let d2 = |p: [f64; 2]| p[0] * p[0] + p[1] * p[1];
    if p2.iter().all(|&p| d2(p) <= rho2) {
        return polygon_area(vs);
    }
    if !origin_in_polygon(&p2) {
        let mut best = f64::INFINITY;
        for k in 0..m {
            best = best.min(segment_dist2(p2[k], p2[(k + 1) % m]));
        }
        if best >= rho2 {
            return 0.0;
        }
    }
    let mut area = 0.0;
    for k in 0..m {
        area += triangle_disk_area(p2[k], p2[(k + 1) % m], rho2);
    }
    area.abs()
}

/// Whether the origin lies inside (or on) a convex polygon of either orientation.
fn origin_in_polygon(p: &[[f64; 2]]) -> bool {
    let m = p.len();
    let (mut pos, mut neg) = (false, false);
    for k in 0..m {
        let (a, b) = (p[k], p[(k + 1) % m]);
        let c = a[0] * b[1] - a[1] * b[0];
        pos |= c > 0.0;
        neg |= c < 0.0;
    }
    !(pos && neg)
}

/// Squared distance from the origin to the segment [a, b].
fn segment_dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let dd = d[0] * d[0] + d[1] * d[1];
    let t = if dd > 0.0 {
        (-(a[0] * d[0] + a[1] * d[1]) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + t * d[0], a[1] + t * d[1]];
    q[0] * q[0] + q[1] * q[1]
}

/// Signed area of triangle (0, a, b) ∩ disk |x| <= sqrt(r2).
fn triangle_disk_area(a: [f64; 2], b: [f64; 2], r2: f64) -> f64 {
    let cr = |p: [f64; 2], q: [f64; 2]| p[0] * q[1] - p[1] * q[0];
    let dt = |p: [f64; 2], q: [f64; 2]| p[0] * q[0] + p[1] * q[1];
    let sector = |p: [f64; 2], q: [f64; 2]| 0.5 * r2 * cr(p, q).atan2(dt(p, q));
    let d = [b[0] - a[0], b[1] - a[1]];
    // |a + t d|^2 = r2: t^2 (d.d) + 2 t (a.d) + a.a - r2 = 0.
    let (qa, qb, qc) = (dt(d, d), dt(a, d), dt(a, a) - r2);
    if qa == 0.0 {
        return 0.0;
    }
    let disc = qb * qb - qa * qc;
    if disc <= 0.0 {
        // The line misses the disk: all outside.
        return sector(a, b);
    }
    let s = disc.sqrt();
    // Stable roots of qa t^2 + 2 qb t + qc.
    let (mut t0, mut t1) = if qb >= 0.0 {
        let q = -(qb + s);
        (q / qa, if q != 0.0 { qc / q } else { 0.0 })
    } else {
        let q = -qb + s;
        (qc / q, q / qa)
    };
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    let at = |t: f64| [a[0] + t * d[0], a[1] + t * d[1]];
    let (u0, u1) = (t0.clamp(0.0, 1.0), t1.clamp(0.0, 1.0));
    if u0 >= u1 {
        // The chord lies outside [0, 1]: the segment is outside the disk.
        return sector(a, b);
    }
    let (p, q) = (at(u0), at(u1));
    let mut s_area = 0.5 * cr(p, q);
    if u0 > 0.0 {
        s_area += sector(a, p);
    }
    if u1 < 1.0 {
        s_area += sector(q, b);
    }
    s_area
}

/// Clips a convex polygon by h . (x - o) <= k.
fn clip(poly: &[V3], o: V3, h: V3, k: f64) -> Vec<V3> {
    crate::sections::clip_polygon(poly, |x| k - dot(h, sub(x, o)))
}

/// A polygon ready for uniform sampling: fan triangles from vertex 0, cumulative areas.
struct Fan {
    v: Vec<V3>,
    cum: Vec<f64>,
}

impl Fan {
    fn new(v: Vec<V3>) -> Option<Fan> {
        if v.len() < 3 {
            return None;
        }
        let mut cum = Vec::with_capacity(v.len() - 2);
        let mut acc = 0.0;
        for k in 1..v.len() - 1 {
            acc += 0.5 * norm(cross(sub(v[k], v[0]), sub(v[k + 1], v[0])));
            cum.push(acc);
        }
        (acc > 0.0).then_some(Fan { v, cum })
    }

    fn point<R: Rng>(&self, rng: &mut R) -> V3 {
        let total = *self.cum.last().expect("a fan has a triangle");
        let u = rng.random::<f64>() * total;
        let k = self
            .cum
            .partition_point(|&c| c <= u)
            .min(self.cum.len() - 1);
        let (a, b, c) = (self.v[0], self.v[k + 1], self.v[k + 2]);
        let (mut s, mut t): (f64, f64) = (rng.random(), rng.random());
        if s + t > 1.0 {
            s = 1.0 - s;
            t = 1.0 - t;
        }
        add(a, add(scale(sub(b, a), s), scale(sub(c, a), t)))
    }
}

/// Where a sampled point comes from, in the order of the catalog: shell, round of the draw,
/// piece key, index among the piece's accepted points of that round (rank-independent).
pub(crate) type Tag = (u32, u32, u64, u32);

impl AreaTable {
    /// The exact area of every face image in every shell of the region; `edges` are the
    /// shells' distance edges (increasing, inside the region's distance range; ignored for
    /// [`Region::Network`]). Faces on the walls of a walled box are never sampled.
    ///
    /// ```
    /// use voronet::sampling::{AreaTable, Region, Shell};
    /// use voronet::tessellate::{Domain, Options, Tessellation};
    /// let d = Domain::cube(1.0, true).unwrap();
    /// let seeds = voronet::seeds::poisson(200, &d, 1);
    /// let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
    /// let sky = Region::Sky { shell: Shell { observer: [0.5; 3], r_min: 0.0, r_max: 0.4 }, mask: None };
    /// let table = AreaTable::new(&t, sky, &[0.0, 0.2, 0.4]).unwrap();
    /// // Face area per unit volume (each face once) is S_V = 2.9105 n^(1/3) for Poisson-Voronoi
    /// // (n = 200 seeds per unit volume); one realisation in a ball of 0.27: within 15%.
    /// let sv = table.total_area() / (4.0 / 3.0 * std::f64::consts::PI * 0.4f64.powi(3));
    /// let theory = voronet::stats::poisson_voronoi::face_area_per_volume(200.0);
    /// assert!((sv / theory - 1.0).abs() < 0.15, "{sv} vs {theory}");
    /// ```
    pub fn new(t: &Tessellation, region: Region, edges: &[f64]) -> Result<AreaTable> {
        Self::build(t, region, edges, t.cells.len(), &draw::Alone)
    }

    /// [`AreaTable::new`] over the faces one process holds of a network of `seeds` seeds (the
    /// whole network with [`draw::Alone`]); the shell areas are summed over every process.
    /// Collective under a distributed [`draw::Parts`].
    pub(crate) fn build(
        t: &Tessellation,
        region: Region,
        edges: &[f64],
        seeds: usize,
        parts: &dyn draw::Parts,
    ) -> Result<AreaTable> {
        let r = Self::local(t, region, edges, seeds);
        let (mut table, mut shell_mass) = draw::agreed(parts, r)?;
        draw::sum_u128(parts, &mut shell_mass)?;
        let q = draw::mass_quantum(t.domain.side().into_iter().fold(0.0, f64::max));
        table.shell_area = shell_mass.iter().map(|&m| m as f64 * q).collect();
        table.shell_mass = shell_mass;
        Ok(table)
    }

    /// The table of this process's faces, with the shell masses of its pieces.
    fn local(
        t: &Tessellation,
        region: Region,
        edges: &[f64],
        seeds: usize,
    ) -> Result<(AreaTable, Vec<u128>)> {
        region.validate()?;
        let face_keys = face_keys(t)?;
        let interior =
            |fi: &FaceImage| !matches!(t.faces[fi.face as usize].neighbor(), Neighbor::Wall { .. });
        let (edges, pieces): (Vec<f64>, Vec<Piece>) = match &region {
            Region::Network => {
                let pieces = t
                    .faces
                    .iter()
                    .enumerate()
                    .filter(|(_, f)| !matches!(f.neighbor(), Neighbor::Wall { .. }) && f.area > 0.0)
                    .map(|(k, f)| Piece {
                        face: k as u32,
                        image: [0; 3],
                        shell: 0,
                        area: f.area,
                    })
                    .collect();
                (vec![0.0, 0.0], pieces)
            }
            _ => {
                let (r0, r1) = region
                    .distance_range()
                    .expect("observer regions have a range");
                check_edges(edges, r0, r1)?;
                let obs = region.observer().expect("observer regions have one");
                crate::sections::check_radius(t, obs, "r_max", r1)?;
                let lo = obs.map(|x| x - r1);
                let hi = obs.map(|x| x + r1);
                let placed: Vec<FaceImage> = faces_meeting(t, lo, hi, [true; 3], false)
                    .into_iter()
                    .filter(interior)
                    .collect();
                let pieces: Vec<Piece> = placed
                    .par_iter()
                    .flat_map_iter(|&fi| {
                        let areas = with_face(t, fi, |vs, n, off| match &region {
                            Region::Slice(s) => {
                                slice::area_per_shell_tol(vs, n, off, s, edges, AREA_REL_TOL)
                            }
                            Region::Sky { shell, .. } => {
                                ball_areas_per_shell(vs, n, off, shell.observer, edges)
                            }
                            Region::Network => unreachable!("handled above"),
                        });
                        areas
                            .into_iter()
                            .enumerate()
                            .filter(|&(_, a)| a > 0.0)
                            .map(move |(k, a)| Piece {
                                face: fi.face,
                                image: fi.image,
                                shell: k as u32,
                                area: a,
                            })
                            .collect::<Vec<_>>()
                    })
                    .collect();
                (edges.to_vec(), pieces)
            }
        };
        let shells = edges.len() - 1;
        let q = draw::mass_quantum(t.domain.side().into_iter().fold(0.0, f64::max));
        // Pieces of zero mass (below one unit, 2^-88 of the box's face) are never drawn.
        let mut keyed: Vec<(u64, u128, Piece)> = pieces
            .into_iter()
            .map(|p| {
                let key = draw::piece_key(face_keys[p.face as usize], p.image);
                (key, draw::mass_of(p.area, q), p)
            })
            .filter(|x| x.1 > 0)
            .collect();
        keyed.par_sort_unstable_by_key(|x| (x.2.shell, x.0));
        let mut shell_ranges = vec![(0usize, 0usize); shells];
        let mut shell_mass = vec![0u128; shells];
        let mut i = 0;
        for (k, range) in shell_ranges.iter_mut().enumerate() {
            let start = i;
            while i < keyed.len() && keyed[i].2.shell as usize == k {
                shell_mass[k] += keyed[i].1;
                i += 1;
            }
            *range = (start, i);
        }
        let keys = keyed.iter().map(|x| x.0).collect();
        let mass = keyed.iter().map(|x| x.1).collect();
        let pieces = keyed.into_iter().map(|x| x.2).collect();
        let table = AreaTable {
            region,
            edges,
            pieces,
            shell_ranges,
            shell_area: vec![0.0; shells],
            keys,
            mass,
            shell_mass: Vec::new(),
            key_bits: draw::key_bits(seeds),
        };
        Ok((table, shell_mass))
    }

    /// Number of shells.
    pub fn shells(&self) -> usize {
        self.shell_area.len()
    }

    /// Total face area in the region.
    pub fn total_area(&self) -> f64 {
        self.shell_area.iter().sum()
    }

    /// Draws `counts[k]` points in shell k (see the module doc), each kept with probability
    /// `weight(p, k)` (in [0, 1]; p relative to the observer, or absolute for
    /// [`Region::Network`]), then offset by the thickness if given. Deterministic for a seed
    /// and independent of the thread count, and of how the network's faces are split between
    /// processes in the distributed mode (the streams are keyed by seed ids: see
    /// docs/catalogs.md, "How the points are drawn"). Points come in shell order.
    ///
    /// ```
    /// use voronet::sampling::{AreaTable, Region};
    /// use voronet::tessellate::{Domain, Options, Tessellation};
    /// let d = Domain::cube(1.0, true).unwrap();
    /// let seeds = voronet::seeds::poisson(100, &d, 2);
    /// let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
    /// let table = AreaTable::new(&t, Region::Network, &[]).unwrap();
    /// let pts = table.sample(&t, &[1000], &|_, _| 1.0, None, 7).unwrap();
    /// assert_eq!(pts.len(), 1000);
    /// // Every point lies on the plane of its face.
    /// for p in &pts {
    ///     let (n, offset) = (t.face_normal(p.face as usize), t.face_offset(p.face as usize));
    ///     let s: f64 = (0..3).map(|c| n[c] * p.pos[c]).sum();
    ///     assert!((s - offset).abs() < 1e-12);
    /// }
    /// ```
    pub fn sample(
        &self,
        t: &Tessellation,
        counts: &[usize],
        weight: &(dyn Fn(V3, usize) -> f64 + Sync),
        thickness: Option<Thickness>,
        seed: u64,
    ) -> Result<Vec<FacePoint>> {
        let pts = self.sample_parts(t, counts, weight, thickness, seed, &draw::Alone)?;
        Ok(pts.into_iter().map(|x| x.1).collect())
    }

    fn shell_label(&self, k: usize) -> String {
        match self.region {
            Region::Network => "the whole network".into(),
            _ => format!("distance {} to {}", self.edges[k], self.edges[k + 1]),
        }
    }

    /// This process's weight of the keys [lo, hi) of shell k (`pre`: per shell, the prefix
    /// sums of the weights of the shell's pieces in key order).
    fn weight_in(&self, pre: &[Vec<u128>], k: u32, lo: u64, hi: u64) -> u128 {
        let (i0, i1) = self.shell_ranges[k as usize];
        let keys = &self.keys[i0..i1];
        let a = keys.partition_point(|&x| x < lo);
        let b = keys.partition_point(|&x| x < hi);
        pre[k as usize][b] - pre[k as usize][a]
    }

    /// [`AreaTable::sample`] over the pieces of this process, with each point's [`Tag`]; the
    /// points of every process together, in tag order, are the one-process sample.
    /// Collective under a distributed [`draw::Parts`].
    pub(crate) fn sample_parts(
        &self,
        t: &Tessellation,
        counts: &[usize],
        weight: &(dyn Fn(V3, usize) -> f64 + Sync),
        thickness: Option<Thickness>,
        seed: u64,
        parts: &dyn draw::Parts,
    ) -> Result<Vec<(Tag, FacePoint)>> {
        if counts.len() != self.shells() {
            return Err(Error::param(
                "counts",
                counts.len(),
                format!("one count per shell: {} shells", self.shells()),
            ));
        }
        for (k, &n) in counts.iter().enumerate() {
            if n > 0 && self.shell_mass[k] == 0 {
                return Err(Error::Input(format!(
                    "shell {k} ({}) holds no face area but {n} points were asked for it",
                    self.shell_label(k)
                )));
            }
        }
        let shells = self.shells();
        let prefix = |w: &dyn Fn(usize) -> u128| -> Vec<Vec<u128>> {
            self.shell_ranges
                .iter()
                .map(|&(i0, i1)| {
                    let mut acc = 0u128;
                    std::iter::once(0)
                        .chain((i0..i1).map(|i| {
                            acc += w(i);
                            acc
                        }))
                        .collect()
                })
                .collect()
        };
        let area_pre = prefix(&|i| self.mass[i]);
        let cap = |k: usize| TRIES_BASE + TRIES_PER_POINT * counts[k] as u64;
        // global figures per shell: points kept, proposals made
        let mut placed = vec![0u64; shells];
        let mut proposed = vec![0u64; shells];
        let mut out: Vec<(Tag, FacePoint)> = Vec::new();
        let mut round = 0u32;
        loop {
            let mut roots = Vec::new();
            for k in 0..shells {
                let n = counts[k] as u64;
                if placed[k] >= n {
                    continue;
                }
                let need = n - placed[k];
                let left = cap(k).saturating_sub(proposed[k]);
                if left == 0 {
                    return Err(Error::Input(format!(
                        "shell {k} ({}): only {} of {n} points placed after {} tries; the region's face area there is too small for its weight",
                        self.shell_label(k),
                        placed[k],
                        proposed[k]
                    )));
                }
                // the first round proposes what is needed; later ones scale by the observed
                // acceptance (global figures, so every process proposes the same)
                let m = if round == 0 {
                    need
                } else if placed[k] == 0 {
                    4 * proposed[k]
                } else {
                    (need as f64 * proposed[k] as f64 / placed[k] as f64 * 1.1).ceil() as u64 + 16
                };
                roots.push(draw::Root {
                    shell: k as u32,
                    count: m.min(left),
                    total: self.shell_mass[k],
                });
            }
            if roots.is_empty() {
                break;
            }
            let local = |k: u32, lo: u64, hi: u64| self.weight_in(&area_pre, k, lo, hi);
            let leaves = draw::descend(
                parts,
                seed,
                round,
                self.key_bits,
                draw::Split::Binomial,
                &roots,
                &local,
            )?;
            // the leaves this process holds: (piece index, count)
            let mine: Vec<(usize, u64)> = leaves
                .iter()
                .filter_map(|l| {
                    let (i0, i1) = self.shell_ranges[l.shell as usize];
                    let p = self.keys[i0..i1].binary_search(&l.key).ok()?;
                    Some((i0 + p, l.count))
                })
                .collect();
            let drawn: Result<Vec<Vec<FacePoint>>> = mine
                .par_iter()
                .map(|&(i, m)| self.draw_piece(t, i, m, round, weight, thickness, seed))
                .collect();
            let drawn = draw::agreed(parts, drawn)?;
            let mut accepted = vec![0u64; shells];
            for (&(i, _), d) in mine.iter().zip(&drawn) {
                accepted[self.pieces[i].shell as usize] += d.len() as u64;
            }
            parts.sum(&mut accepted)?;
            // shells whose accepted points exceed what they still need choose among them
            let mut choose = Vec::new();
            for r in &roots {
                let k = r.shell as usize;
                proposed[k] += r.count;
                let need = counts[k] as u64 - placed[k];
                if accepted[k] > need {
                    choose.push(draw::Root {
                        shell: r.shell,
                        count: need,
                        total: accepted[k] as u128,
                    });
                }
            }
            let mut keep: Vec<Option<u64>> = vec![None; mine.len()];
            if !choose.is_empty() {
                let mut acc_pre: Vec<Vec<u128>> = vec![vec![0]; shells];
                let mut acc_keys: Vec<Vec<u64>> = vec![Vec::new(); shells];
                for (&(i, _), d) in mine.iter().zip(&drawn) {
                    let k = self.pieces[i].shell as usize;
                    let last = *acc_pre[k].last().expect("starts with 0");
                    acc_pre[k].push(last + d.len() as u128);
                    acc_keys[k].push(self.keys[i]);
                }
                let local = |k: u32, lo: u64, hi: u64| -> u128 {
                    let keys = &acc_keys[k as usize];
                    let a = keys.partition_point(|&x| x < lo);
                    let b = keys.partition_point(|&x| x < hi);
                    acc_pre[k as usize][b] - acc_pre[k as usize][a]
                };
                let picks = draw::descend(
                    parts,
                    seed,
                    round,
                    self.key_bits,
                    draw::Split::Hypergeometric,
                    &choose,
                    &local,
                )?;
                let chosen: std::collections::HashSet<u32> =
                    choose.iter().map(|r| r.shell).collect();
                let picked: std::collections::HashMap<(u32, u64), u64> =
                    picks.iter().map(|l| ((l.shell, l.key), l.count)).collect();
                for (slot, &(i, _)) in keep.iter_mut().zip(&mine) {
                    let p = &self.pieces[i];
                    if chosen.contains(&p.shell) {
                        *slot = Some(picked.get(&(p.shell, self.keys[i])).copied().unwrap_or(0));
                    }
                }
            }
            for ((&(i, _), d), keep) in mine.iter().zip(drawn).zip(keep) {
                let p = &self.pieces[i];
                let key = self.keys[i];
                let idx: Vec<usize> = match keep {
                    None => (0..d.len()).collect(),
                    Some(q) => {
                        let mut rng = draw::stream(seed, draw::TAG_PICK, p.shell, round, key);
                        draw::choose(&mut rng, d.len(), q as usize)
                    }
                };
                for j in idx {
                    out.push(((p.shell, round, key, j as u32), d[j]));
                }
            }
            for r in &roots {
                let k = r.shell as usize;
                placed[k] = (placed[k] + accepted[k]).min(counts[k] as u64);
            }
            round += 1;
        }
        out.par_sort_unstable_by_key(|x| x.0);
        Ok(out)
    }

    /// The accepted points of `m` proposals on piece `i` in a round, from the piece's stream.
    #[allow(clippy::too_many_arguments)]
    fn draw_piece(
        &self,
        t: &Tessellation,
        i: usize,
        m: u64,
        round: u32,
        weight: &(dyn Fn(V3, usize) -> f64 + Sync),
        thickness: Option<Thickness>,
        seed: u64,
    ) -> Result<Vec<FacePoint>> {
        let piece = self.pieces[i];
        let k = piece.shell as usize;
        let mut rng = draw::stream(seed, draw::TAG_DRAW, piece.shell, round, self.keys[i]);
        let (a, b) = (self.edges[k], self.edges[k + 1]);
        let obs = self.region.observer().unwrap_or([0.0; 3]);
        let fi = FaceImage {
            face: piece.face,
            image: piece.image,
        };
        let poly = with_face(t, fi, |vs, _, _| vs.to_vec());
        let Some(fan) = Fan::new(self.region.clip_to_bounds(poly, a, b)) else {
            return Err(Error::Input(format!(
                "shell {k} ({}): face {} has area {} in the shell but its bounding polygon is empty",
                self.shell_label(k),
                piece.face,
                piece.area
            )));
        };
        let cap = TRIES_BASE + TRIES_PER_POINT * m;
        let mut tries = 0u64;
        let mut out = Vec::new();
        for _ in 0..m {
            // Uniform on the piece: retry inside the same piece until the point lies in the
            // region and the shell (re-picking the piece would weight it by its acceptance).
            let p = loop {
                tries += 1;
                if tries > cap {
                    return Err(Error::Input(format!(
                        "shell {k} ({}): face {} holds area {} in the shell, but no point of its bounding polygon fell in it after {cap} tries",
                        self.shell_label(k),
                        piece.face,
                        piece.area
                    )));
                }
                let p = fan.point(&mut rng);
                if self.region.contains(p, a, b) {
                    break p;
                }
            };
            if !self.region.in_mask(p) {
                continue;
            }
            let rel = match self.region {
                Region::Network => p,
                _ => sub(p, obs),
            };
            let w = weight(rel, k);
            if !(0.0..=1.0 + 1e-12).contains(&w) {
                return Err(Error::Input(format!(
                    "sampling weight {w} outside [0, 1] in shell {k}"
                )));
            }
            if w < 1.0 && rng.random::<f64>() >= w {
                continue;
            }
            let (pos, offset) = match thickness {
                Some(th) => {
                    let o = th.offset(&mut rng);
                    (add(p, scale(t.face_normal(piece.face as usize), o)), o)
                }
                None => (p, 0.0),
            };
            out.push(FacePoint {
                pos,
                face: piece.face,
                image: piece.image,
                shell: k as u32,
                offset,
            });
        }
        Ok(out)
    }
}

/// Per face of `t`, the rank-independent part of its piece keys: owner seed << 16 | index of
/// the face among its owner's faces (a cell's owned faces are contiguous, in key order, in
/// the full tessellation and in a distributed part).
pub(crate) fn face_keys(t: &Tessellation) -> Result<Vec<u64>> {
    let mut keys = Vec::with_capacity(t.faces.len());
    let (mut owner, mut start) = (u32::MAX, 0usize);
    for (k, f) in t.faces.iter().enumerate() {
        if f.owner != owner {
            owner = f.owner;
            start = k;
        }
        if k - start >= draw::MAX_OWNED_FACES {
            return Err(Error::Input(format!(
                "cell {owner} owns more than {} faces: the face sampler's keys hold 16 bits per cell",
                draw::MAX_OWNED_FACES
            )));
        }
        keys.push((f.owner as u64) << 16 | (k - start) as u64);
    }
    Ok(keys)
}

/// Area of the polygon inside each shell [edges[k], edges[k+1]] about `centre` (differences of
/// polygon ∩ ball areas).
pub(crate) fn ball_areas_per_shell(
    vs: &[V3],
    n: V3,
    offset: f64,
    centre: V3,
    edges: &[f64],
) -> Vec<f64> {
    let c = (offset - dot(n, centre)).abs();
    let far = vs
        .iter()
        .map(|&v| norm(sub(v, centre)))
        .fold(0.0f64, f64::max);
    let full = polygon_area(vs);
    let inside = |r: f64| -> f64 {
        if r <= c {
            0.0
        } else if r >= far {
            full
        } else {
            polygon_ball_area(vs, n, offset, centre, r).min(full)
        }
    };
    let cum: Vec<f64> = edges.iter().map(|&r| inside(r)).collect();
    cum.windows(2).map(|w| (w[1] - w[0]).max(0.0)).collect()
}

/// Area of a planar convex polygon.
pub fn polygon_area(vs: &[V3]) -> f64 {
    if vs.len() < 3 {
        return 0.0;
    }
    let mut s = [0.0; 3];
    for k in 1..vs.len() - 1 {
        s = add(s, cross(sub(vs[k], vs[0]), sub(vs[k + 1], vs[0])));
    }
    0.5 * norm(s)
}

fn check_edges(edges: &[f64], r0: f64, r1: f64) -> Result<()> {
    if edges.len() < 2 || edges.len() > MAX_SHELLS + 1 {
        return Err(Error::param(
            "shells",
            edges.len().saturating_sub(1),
            format!("need 1 to {MAX_SHELLS} distance shells"),
        ));
    }
    let tol = 1e-12 * r1.abs().max(1.0);
    if !(edges.iter().all(|e| e.is_finite()) && edges.windows(2).all(|w| w[1] > w[0])) {
        return Err(Error::param(
            "shells",
            format!("{edges:?}"),
            "shell edges must be finite and increasing",
        ));
    }
    if edges[0] < r0 - tol || edges[edges.len() - 1] > r1 + tol {
        return Err(Error::param(
            "shells",
            format!("[{}, {}]", edges[0], edges[edges.len() - 1]),
            format!("shell edges must lie in the region's distance range [{r0}, {r1}]"),
        ));
    }
    Ok(())
}

/// Counts per shell drawn from a multinomial law: `n` points over shells with probabilities
/// proportional to `mass` (shells of zero mass get none). Deterministic for a seed.
///
/// ```
/// let c = voronet::sampling::multinomial_counts(10_000, &[1.0, 0.0, 3.0], 8)?;
/// assert_eq!(c.iter().sum::<usize>(), 10_000);
/// assert_eq!(c[1], 0);
/// // Binomial(10^4, 1/4): mean 2500, sd 43; 5 sd allowed.
/// assert!((c[0] as f64 - 2500.0).abs() < 220.0, "{c:?}");
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn multinomial_counts(n: usize, mass: &[f64], seed: u64) -> Result<Vec<usize>> {
    let total: f64 = mass.iter().sum();
    if !(total.is_finite() && total > 0.0) || mass.iter().any(|m| !(*m >= 0.0)) {
        return Err(Error::Input(format!(
            "the radial law has no mass on the region's faces (total {total})"
        )));
    }
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0x6d75_6c74_696e_6f6d);
    let mut left = n as u64;
    let mut rest = total;
    let mut out = Vec::with_capacity(mass.len());
    for &m in mass {
        let k = if left == 0 || m <= 0.0 {
            0
        } else if m >= rest {
            left
        } else {
            let p = (m / rest).clamp(0.0, 1.0);
            let d = rand_distr::Binomial::new(left, p).map_err(|e| Error::Input(e.to_string()))?;
            rng.sample(d)
        };
        out.push(k as usize);
        left -= k;
        rest -= m;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_ball_area_matches_closed_forms() {
        // Unit square [0,1]^2 at z = 0 about the origin: radius 1 covers a quarter disk (pi/4),
        // radius sqrt(2) covers it all, radius 0.5 a quarter disk of pi/16.
        let sq = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let n = [0.0, 0.0, 1.0];
        let a = |r: f64| polygon_ball_area(&sq, n, 0.0, [0.0; 3], r);
        assert!((a(1.0) - PI / 4.0).abs() < 1e-14);
        assert!((a(0.5) - PI / 16.0).abs() < 1e-15);
        assert!((a(2f64.sqrt()) - 1.0).abs() < 1e-14);
        assert!((a(5.0) - 1.0).abs() < 1e-14);
        // Radius 1 < r < sqrt 2: area = sqrt(r^2-1) + r^2 (pi/4 - acos(1/r)) (two triangles and
        // a sector).
        let r: f64 = 1.2;
        let exact = (r * r - 1.0).sqrt() + r * r * (PI / 4.0 - (1.0 / r).acos());
        assert!((a(r) - exact).abs() < 1e-14, "{} {}", a(r), exact);
        // The plane at height 0.6 above the centre: disk radius sqrt(r^2 - 0.36).
        let up = polygon_ball_area(&sq, n, 0.0, [0.0, 0.0, -0.6], 1.0);
        assert!((up - PI * 0.64 / 4.0).abs() < 1e-14);
        // A disk strictly inside a polygon: pi r^2.
        let big = [
            [-2.0, -2.0, 0.0],
            [2.0, -2.0, 0.0],
            [2.0, 2.0, 0.0],
            [-2.0, 2.0, 0.0],
        ];
        let d = polygon_ball_area(&big, n, 0.0, [0.1, 0.2, 0.0], 0.7);
        assert!((d - PI * 0.49).abs() < 1e-14);
    }

    #[test]
    fn multinomial_counts_sum_and_follow_the_mass() {
        let c = multinomial_counts(100_000, &[1.0, 0.0, 3.0, 6.0], 5).unwrap();
        assert_eq!(c.iter().sum::<usize>(), 100_000);
        assert_eq!(c[1], 0);
        // Binomial sd of the last: sqrt(1e5 * 0.6 * 0.4) = 155; 5 sd.
        assert!((c[3] as f64 - 60_000.0).abs() < 775.0, "{c:?}");
        assert_eq!(
            c,
            multinomial_counts(100_000, &[1.0, 0.0, 3.0, 6.0], 5).unwrap()
        );
        assert!(multinomial_counts(5, &[0.0, 0.0], 1).is_err());
    }

    #[test]
    fn sky_mask_pixels_have_equal_area_and_invert() {
        let m = SkyMask::new(8, 16, true).unwrap();
        assert_eq!(m.pixel([0.0, 0.0, 1.0]), 7 * 16);
        assert_eq!(m.pixel([1.0, 1e-9, 0.0]), 4 * 16);
        // Equal-area rows: sin(b) edges -1, -0.75, ...; b = 30 deg (sin 0.5) starts row 6.
        assert_eq!(m.pixel_lon_lat(10.0, 30.0 + 1e-9) / 16, 6);
        assert_eq!(m.pixel_lon_lat(10.0, 30.0 - 1e-9) / 16, 5);
        assert!(SkyMask::new(0, 3, true).is_err());
        assert!(SkyMask::from_directions(4, 4, &[(10.0, 10.0)], 2).is_err());
        let f = SkyMask::from_directions(4, 4, &[(10.0, 10.0), (11.0, 11.0)], 2).unwrap();
        assert!((f.sky_fraction() - 1.0 / 16.0).abs() < 1e-15);
    }
}

/// The draw's independence of how the faces are split between processes, checked without
/// MPI: K threads each hold the faces of the cells `owner % K == part` (far more interleaved
/// than a real decomposition) and sum, agree and gather through shared memory.
#[cfg(test)]
mod parts_tests {
    use super::draw::threads::{Shared, ThreadParts};
    use super::draw::{Alone, Parts};
    use super::*;
    use crate::tessellate::subset::SubsetFace;
    use crate::tessellate::{Domain, Options};

    /// The sample of `region` drawn by K threads, each holding a share of the faces.
    fn split_sample(
        t: &Tessellation,
        k: usize,
        region: &Region,
        edges: &[f64],
        counts: &[usize],
        weight: &(dyn Fn(V3, usize) -> f64 + Sync),
        thickness: Option<Thickness>,
    ) -> Result<Vec<FacePoint>> {
        let mut starts = vec![u32::MAX; t.cells.len()];
        for (i, f) in t.faces.iter().enumerate() {
            let s = &mut starts[f.owner as usize];
            *s = (*s).min(i as u32);
        }
        let sh = Shared::new(k);
        let results: Vec<Result<Option<Vec<FacePoint>>>> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..k)
                .map(|me| {
                    let (sh, starts) = (&sh, &starts);
                    s.spawn(move || {
                        // this part's faces, owners in seed order (not the network's order)
                        let mut mine: Vec<(u32, SubsetFace)> = t
                            .faces
                            .iter()
                            .enumerate()
                            .filter(|(_, f)| f.owner as usize % k == me)
                            .map(|(fk, f)| {
                                (
                                    f.owner,
                                    SubsetFace {
                                        neighbor: f.neighbor(),
                                        shift: f.shift,
                                        normal: t.face_normal(fk),
                                        offset: t.face_offset(fk),
                                        area: f.area,
                                        vertices: t.face_vertices(fk).to_vec(),
                                    },
                                )
                            })
                            .collect();
                        mine.sort_by_key(|x| x.0);
                        // the seeds the part's faces need only (owners, cell neighbours), as
                        // a rank holds them
                        let mut ids: Vec<u32> = mine
                            .iter()
                            .flat_map(|(o, f)| {
                                let nb = match f.neighbor {
                                    crate::tessellate::Neighbor::Cell(j) => Some(j),
                                    _ => None,
                                };
                                std::iter::once(*o).chain(nb)
                            })
                            .collect();
                        ids.sort_unstable();
                        ids.dedup();
                        let pts = ids.iter().map(|&i| t.seeds()[i as usize]).collect();
                        let part = Tessellation::from_owned_faces(&t.domain, ids, pts, mine)?;
                        let parts = ThreadParts { me, sh, starts };
                        let n = t.cells.len();
                        let table = AreaTable::build(&part, region.clone(), edges, n, &parts)?;
                        let pts =
                            table.sample_parts(&part, counts, weight, thickness, 5, &parts)?;
                        parts.gather(pts)
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let mut first = None;
        for (me, r) in results.into_iter().enumerate() {
            match (me, r?) {
                (0, Some(p)) => first = Some(p),
                (0, None) | (_, Some(_)) => panic!("only part 0 gathers"),
                _ => {}
            }
        }
        Ok(first.expect("part 0 gathers"))
    }

    fn check(
        t: &Tessellation,
        region: Region,
        edges: &[f64],
        counts: &[usize],
        w: &(dyn Fn(V3, usize) -> f64 + Sync),
        th: Option<Thickness>,
    ) {
        let table = AreaTable::new(t, region.clone(), edges).unwrap();
        let one = table.sample(t, counts, w, th, 5).unwrap();
        assert_eq!(one.len(), counts.iter().sum::<usize>());
        // thread count: a pool of 1 and of 3 threads give the same points
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let serial = pool.install(|| table.sample(t, counts, w, th, 5).unwrap());
        assert_eq!(one, serial, "{region:?}: one thread");
        for k in [2, 3] {
            let split = split_sample(t, k, &region, edges, counts, w, th).unwrap();
            // bit for bit: positions, faces, images, shells, offsets
            assert_eq!(one, split, "{region:?} on {k} parts");
        }
        // the single-process draw through the same entry point with Alone
        let alone = table.sample_parts(t, counts, w, th, 5, &Alone).unwrap();
        assert_eq!(alone.len(), one.len());
    }

    #[test]
    fn the_sample_does_not_depend_on_the_split_of_the_faces() {
        // periodic: the whole network with a weight (rejection, rounds, choice among the
        // accepted), and a sky shell about a corner (periodic images) inside a sky mask
        let d = Domain::cube(1.0, true).unwrap();
        let seeds = crate::seeds::poisson(400, &d, 3);
        let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
        check(
            &t,
            Region::Network,
            &[],
            &[2000],
            &|p, _| p[0].clamp(0.0, 1.0),
            None,
        );
        let mut mask = SkyMask::new(4, 8, true).unwrap();
        mask.pixels[3] = false;
        mask.pixels[20] = false;
        let sky = Region::Sky {
            shell: Shell {
                observer: [0.45, 0.5, 0.5],
                r_min: 0.05,
                r_max: 0.45,
            },
            mask: Some(mask),
        };
        check(
            &t,
            sky,
            &[0.05, 0.2, 0.3, 0.45],
            &[300, 0, 700],
            &|p, _| 0.5 + 0.5 * (p[2] / 0.45).clamp(-1.0, 1.0),
            Some(Thickness::new(0.003).unwrap()),
        );
        // walled: a survey slice
        let d = Domain::cube(2.0, false).unwrap();
        let seeds = crate::seeds::poisson(500, &d, 4);
        let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
        let s = Slice::two_strips([1.0; 3], 20.0, 70.0, 0.1, 0.9).unwrap();
        check(
            &t,
            Region::Slice(s),
            &[0.1, 0.5, 0.9],
            &[400, 600],
            &|_, _| 1.0,
            None,
        );
    }
}
