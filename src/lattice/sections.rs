//! Lattice ("pixel") versions of the analytic sections (issue 4 item 4; SPEC sections 2-3), and
//! their agreement with the exact ones of [`crate::sections`].
//!
//! - Plane z = z0: a 2D grid of points in the plane, each labelled by its nearest seed. A face
//!   pixel of the section has an in-plane 4-neighbour with another label; the paper's
//!   criterion (6 neighbours, with the planes z0 +- spacing) is also kept, as in its cut_middle.
//! - Slice and spherical shell: the points of the 3D lattice inside
//!   [`Slice::contains`] or [`in_shell`] (half a spacing about the sphere), labelled with their
//!   6 neighbours by [`NearestSeed::label_points`]; face pixels by the paper's 6-neighbour rule.
//!
//! The comparison ([`Agreement`]) measures the distance of every face pixel to the exact
//! section of its own cell, the exact section's coverage by face pixels, the face-pixel count
//! against its first-order expectation, and the labels against the exact cells. Theory and
//! measured numbers: docs/sections.md, "Lattice cross-check".

use super::NearestSeed;
use super::crosscheck::distance_to_cell_faces;
use crate::error::{Error, Result};
use crate::sections::plane::PlaneSection;
use crate::sections::slice::{FaceInSlice, Slice};
use crate::sections::sphere::{Arc, in_shell};
use crate::sections::{FaceImage, V3, add, dot, norm, plane_basis, scale, sub, with_face};
use crate::tessellate::{Neighbor, Tessellation};
use rayon::prelude::*;
use std::f64::consts::{FRAC_1_SQRT_2, TAU};

const SQRT_3: f64 = 1.732_050_807_568_877_2;

/// Distances, in lattice spacings, at which the agreement fractions are reported: 1/sqrt(2)
/// bounds the plane section's distance to its face pixels, 1 the face pixels' distance to a
/// face, sqrt(3) (a lattice cube's diagonal) a face's distance to its face pixels in 3D
/// (docs/sections.md, "Lattice cross-check").
pub const RADII: [f64; 4] = [0.5, FRAC_1_SQRT_2, 1.0, SQRT_3];

/// Largest absolute component (the sup norm): a plane of unit normal `n` crosses a lattice
/// segment of length `delta` along axis a from points within `delta |n_a|` of it, so its face
/// pixels form a band of half-width `delta * sup(n)`.
pub fn sup_norm(n: &[f64]) -> f64 {
    n.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// How far `x` lies outside the exact cell `c` (the largest signed distance beyond its face
/// planes; <= 0 inside).
pub fn outside_cell(t: &Tessellation, c: usize, x: &V3) -> f64 {
    t.cell_faces(c)
        .iter()
        .map(|r| {
            let f = &t.faces[r.face as usize];
            let s = dot(f.normal, *x) - f.offset;
            if r.reversed { -s } else { s }
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Points farther than the rounding tolerance outside their label's exact cell (must be 0:
/// the label is the nearest seed, the cell is the set of points nearest to it).
fn label_disagreements(t: &Tessellation, points: &[V3], labels: &[u32]) -> u64 {
    points
        .par_iter()
        .zip(labels)
        .filter(|(x, l)| {
            // |n . x - offset| carries a few eps of |x| (and of the face's offset).
            let tol = 1e-9 * (norm(**x) + 1.0);
            outside_cell(t, **l as usize, x) > tol
        })
        .count() as u64
}

/// The face pixels of the plane z = z0 on a `pixels x pixels` grid of the square
/// [lo, lo + side]^2 (spacing side / (pixels - 1)).
#[derive(Debug, Clone)]
pub struct PlaneLattice {
    pub z: f64,
    pub lo: [f64; 2],
    pub spacing: f64,
    pub pixels: usize,
    /// Labels of the points in the plane, index j * pixels + i (x fastest).
    pub labels: Vec<u32>,
    /// Section face pixels: an in-plane 4-neighbour has another label.
    pub face: Vec<bool>,
    /// The paper's face pixels: one of the 6 neighbours (incl. z0 +- spacing) differs.
    pub face_paper: Vec<bool>,
    /// Points (of the three planes) equidistant from two nearest seeds.
    pub ties: u64,
}

impl PlaneLattice {
    /// The point (i, j) of the plane.
    pub fn point(&self, i: usize, j: usize) -> V3 {
        [
            self.lo[0] + i as f64 * self.spacing,
            self.lo[1] + j as f64 * self.spacing,
            self.z,
        ]
    }
}

/// Labels the plane z = z0 on a grid over [lo, lo + side]^2 and the planes z0 +- spacing (for
/// the paper's criterion), and flags the face pixels.
pub fn plane_lattice(
    ns: &NearestSeed,
    z0: f64,
    lo: [f64; 2],
    side: f64,
    pixels: usize,
) -> Result<PlaneLattice> {
    // Same parameter checks as the 3D lattice.
    let lat = super::Lattice::new(pixels, [lo[0], lo[1], z0], side)?;
    let p = pixels;
    let d = lat.spacing;
    let mut planes = Vec::with_capacity(3);
    let mut ties = 0;
    for dz in [-1.0, 0.0, 1.0] {
        let z = z0 + dz * d;
        let pts: Vec<V3> = (0..p * p)
            .map(|n| [lo[0] + (n % p) as f64 * d, lo[1] + (n / p) as f64 * d, z])
            .collect();
        let (l, t) = ns.label_points(&pts);
        ties += t;
        planes.push(l);
    }
    let mut face = vec![false; p * p];
    let mut face_paper = vec![false; p * p];
    super::face_pixels(p, None, &planes[1], None, &mut face);
    super::face_pixels(
        p,
        Some(&planes[0]),
        &planes[1],
        Some(&planes[2]),
        &mut face_paper,
    );
    Ok(PlaneLattice {
        z: z0,
        lo,
        spacing: d,
        pixels: p,
        labels: planes.swap_remove(1),
        face,
        face_paper,
        ties,
    })
}

/// The face pixels of a region (slice, shell) of a 3D lattice: the lattice points inside it,
/// sorted by linear index (k * p + j) * p + i, their labels and face flags.
#[derive(Debug, Clone)]
pub struct RegionLattice {
    pub lattice: super::Lattice,
    /// Linear indices of the points inside the region, increasing.
    pub index: Vec<u64>,
    pub labels: Vec<u32>,
    /// The paper's face pixels: one of the 6 lattice neighbours has another label.
    pub face: Vec<bool>,
    /// Points labelled (the region's points and their neighbours).
    pub labelled: u64,
    pub ties: u64,
    /// Index box [lo, hi] (inclusive) of the region's points and their neighbours, and the
    /// position in `index` of each of its points (u32::MAX outside the region), x fastest.
    box_lo: [usize; 3],
    box_hi: [usize; 3],
    pos: Vec<u32>,
}

impl RegionLattice {
    /// Lattice indices (i, j, k) of a linear index.
    pub fn ijk(&self, n: u64) -> [usize; 3] {
        let p = self.lattice.pixels as u64;
        [
            (n % p) as usize,
            ((n / p) % p) as usize,
            (n / (p * p)) as usize,
        ]
    }

    /// Position of the region's point number `m`.
    pub fn point(&self, m: usize) -> V3 {
        let [i, j, k] = self.ijk(self.index[m]);
        self.lattice.point(i, j, k)
    }

    /// Position in the region's list of the lattice point (i, j, k), if it is inside.
    pub fn find(&self, i: usize, j: usize, k: usize) -> Option<usize> {
        let (l, h) = (self.box_lo, self.box_hi);
        if i < l[0] || j < l[1] || k < l[2] || i > h[0] || j > h[1] || k > h[2] {
            return None;
        }
        let (nx, ny) = (h[0] - l[0] + 1, h[1] - l[1] + 1);
        let at = ((k - l[2]) * ny + (j - l[1])) * nx + (i - l[0]);
        let m = self.pos[at];
        (m != u32::MAX).then_some(m as usize)
    }

    /// Number of face pixels.
    pub fn face_pixels(&self) -> u64 {
        self.face.iter().filter(|&&f| f).count() as u64
    }
}

/// The lattice points within the box [lo, hi] that satisfy `inside`, labelled with their 6
/// neighbours (only those points are labelled), with the paper's face-pixel flags. Memory:
/// about 9 bytes per lattice point of the index box (dense maps) and 40 per labelled point.
pub fn region_lattice(
    ns: &NearestSeed,
    lattice: &super::Lattice,
    lo: V3,
    hi: V3,
    inside: &(dyn Fn(V3) -> bool + Sync),
) -> Result<RegionLattice> {
    let p = lattice.pixels;
    let pu = p as u64;
    let empty = || {
        Error::Input("the region holds no lattice point: use more pixels or a larger region".into())
    };
    let ranges: Vec<(usize, usize)> = (0..3)
        .map(|a| lattice.index_range(a, lo[a], hi[a]))
        .collect::<Option<_>>()
        .ok_or_else(empty)?;
    // The dense box: the range widened by one point for the neighbours.
    let bl = [0, 1, 2].map(|a| ranges[a].0.saturating_sub(1));
    let bh = [0, 1, 2].map(|a| (ranges[a].1 + 1).min(p - 1));
    let (nx, ny, nz) = (bh[0] - bl[0] + 1, bh[1] - bl[1] + 1, bh[2] - bl[2] + 1);
    let slot = |i: usize, j: usize, k: usize| ((k - bl[2]) * ny + (j - bl[1])) * nx + (i - bl[0]);
    let ((i0, i1), (j0, j1), (k0, k1)) = (ranges[0], ranges[1], ranges[2]);
    let inside_flags: Vec<bool> = (0..nx * ny * nz)
        .into_par_iter()
        .map(|s| {
            let (i, j, k) = (bl[0] + s % nx, bl[1] + (s / nx) % ny, bl[2] + s / (nx * ny));
            (i0..=i1).contains(&i)
                && (j0..=j1).contains(&j)
                && (k0..=k1).contains(&k)
                && inside(lattice.point(i, j, k))
        })
        .collect();
    // Points needed: inside, or a 6-neighbour of an inside point (all within the box).
    let neighbours = |i: usize, j: usize, k: usize| {
        let mut v = [None; 6];
        if i > 0 {
            v[0] = Some((i - 1, j, k));
        }
        if i + 1 < p {
            v[1] = Some((i + 1, j, k));
        }
        if j > 0 {
            v[2] = Some((i, j - 1, k));
        }
        if j + 1 < p {
            v[3] = Some((i, j + 1, k));
        }
        if k > 0 {
            v[4] = Some((i, j, k - 1));
        }
        if k + 1 < p {
            v[5] = Some((i, j, k + 1));
        }
        v
    };
    let coords = |s: usize| (bl[0] + s % nx, bl[1] + (s / nx) % ny, bl[2] + s / (nx * ny));
    let needed: Vec<usize> = (0..nx * ny * nz)
        .into_par_iter()
        .filter(|&s| {
            let (i, j, k) = coords(s);
            inside_flags[s]
                || neighbours(i, j, k).into_iter().flatten().any(|(a, b, c)| {
                    (i0..=i1).contains(&a)
                        && (j0..=j1).contains(&b)
                        && (k0..=k1).contains(&c)
                        && inside_flags[slot(a, b, c)]
                })
        })
        .collect();
    let pts: Vec<V3> = needed
        .iter()
        .map(|&s| {
            let (i, j, k) = coords(s);
            lattice.point(i, j, k)
        })
        .collect();
    let (got, ties) = ns.label_points(&pts);
    let mut lab = vec![u32::MAX; nx * ny * nz];
    for (&s, &l) in needed.iter().zip(&got) {
        lab[s] = l;
    }
    let inside_slots: Vec<usize> = (0..nx * ny * nz).filter(|&s| inside_flags[s]).collect();
    if inside_slots.is_empty() {
        return Err(empty());
    }
    let mut pos = vec![u32::MAX; nx * ny * nz];
    for (m, &s) in inside_slots.iter().enumerate() {
        pos[s] = m as u32;
    }
    let (labels, face): (Vec<u32>, Vec<bool>) = inside_slots
        .par_iter()
        .map(|&s| {
            let (i, j, k) = coords(s);
            let l = lab[s];
            let f = neighbours(i, j, k)
                .into_iter()
                .flatten()
                .any(|(a, b, c)| lab[slot(a, b, c)] != l);
            (l, f)
        })
        .unzip();
    let index = inside_slots
        .iter()
        .map(|&s| {
            let (i, j, k) = coords(s);
            (k as u64 * pu + j as u64) * pu + i as u64
        })
        .collect();
    Ok(RegionLattice {
        lattice: *lattice,
        index,
        labels,
        face,
        labelled: needed.len() as u64,
        ties,
        box_lo: bl,
        box_hi: bh,
        pos,
    })
}

/// Agreement of a lattice section with the exact one.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Agreement {
    /// "plane", "slice" or "sphere".
    pub section: &'static str,
    pub spacing: f64,
    /// Lattice points of the section (plane grid, points in the slice or the shell).
    pub points: u64,
    /// Points labelled (with the neighbours needed by the face-pixel rule).
    pub labelled: u64,
    pub ties: u64,
    pub face_pixels: u64,
    /// Points lying outside their label's exact cell (beyond rounding): must be 0.
    pub label_disagreements: u64,
    /// Largest distance from a face pixel to the exact section, in spacings (plane: in-plane
    /// face pixels to the section segments of their own cell; slice: to the faces of their
    /// own cell; sphere: to the nearest arc).
    pub dist_max: f64,
    /// (d, fraction of face pixels within d spacings), d in [`RADII`].
    pub within: Vec<[f64; 2]>,
    /// (d, first-order prediction of that fraction from the faces' orientations): a face of
    /// normal n has its face pixels uniformly within `sup(n)` spacings of it, so the fraction
    /// is `sum w min(d, sup n) / sum w sup n` (w: length or area). None for the sphere.
    pub within_predicted: Option<Vec<[f64; 2]>>,
    /// Exact section inside the lattice region: length (plane, sphere) or area (slice).
    pub exact_measure: f64,
    /// First-order expected number of face pixels (see docs/sections.md).
    pub expected_face_pixels: f64,
    /// face_pixels / expected_face_pixels.
    pub density_ratio: f64,
    /// Sample points of the exact section used for the coverage.
    pub samples: u64,
    /// (d, fraction of the exact samples with a face pixel within d spacings).
    pub covered: Vec<[f64; 2]>,
    /// Largest distance from an exact sample to the nearest face pixel, in spacings
    /// (infinite when none lies within the 4 x 4 (x 4) lattice points about the sample).
    pub covered_max: f64,
    /// Plane only: the paper's 6-neighbour face pixels, and the fraction of them within one
    /// spacing of their cell's section (the rest mark faces nearly parallel to the plane).
    pub paper_face_pixels: Option<u64>,
    pub paper_within_1: Option<f64>,
}

/// Inputs of an [`Agreement`] besides the distances.
struct Parts {
    section: &'static str,
    spacing: f64,
    points: u64,
    labelled: u64,
    ties: u64,
    label_disagreements: u64,
    within_predicted: Option<Vec<[f64; 2]>>,
    exact_measure: f64,
    expected_face_pixels: f64,
}

impl Parts {
    /// The record from the face pixels' distances to the section and the exact samples'
    /// distances to the face pixels (both in spacings).
    fn finish(self, dist: &[f64], near: &[f64]) -> Agreement {
        let face_pixels = dist.len() as u64;
        Agreement {
            section: self.section,
            spacing: self.spacing,
            points: self.points,
            labelled: self.labelled,
            ties: self.ties,
            face_pixels,
            label_disagreements: self.label_disagreements,
            dist_max: dist.iter().copied().fold(0.0, f64::max),
            within: fractions(dist),
            within_predicted: self.within_predicted,
            exact_measure: self.exact_measure,
            expected_face_pixels: self.expected_face_pixels,
            density_ratio: face_pixels as f64 / self.expected_face_pixels,
            samples: near.len() as u64,
            covered: fractions(near),
            covered_max: near.iter().copied().fold(0.0, f64::max),
            paper_face_pixels: None,
            paper_within_1: None,
        }
    }
}

/// Fractions of `dist` (in spacings) within each of [`RADII`].
fn fractions(dist: &[f64]) -> Vec<[f64; 2]> {
    let n = dist.len().max(1) as f64;
    RADII
        .iter()
        .map(|&d| [d, dist.iter().filter(|&&x| x <= d).count() as f64 / n])
        .collect()
}

/// Orientation prediction of the within-d fractions from (weight, sup norm) pairs.
fn predicted(w: &[(f64, f64)]) -> Vec<[f64; 2]> {
    let den: f64 = w.iter().map(|(a, s)| a * s).sum();
    RADII
        .iter()
        .map(|&d| [d, w.iter().map(|(a, s)| a * s.min(d)).sum::<f64>() / den])
        .collect()
}

fn dist2d(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let e = [b[0] - a[0], b[1] - a[1]];
    let w = [p[0] - a[0], p[1] - a[1]];
    let ee = e[0] * e[0] + e[1] * e[1];
    let t = if ee > 0.0 {
        ((w[0] * e[0] + w[1] * e[1]) / ee).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (w[0] - t * e[0]).hypot(w[1] - t * e[1])
}

/// The part of segment ab inside the square [lo, hi]^2 (Liang-Barsky), if any.
fn clip_square(
    a: [f64; 2],
    b: [f64; 2],
    lo: [f64; 2],
    hi: [f64; 2],
) -> Option<([f64; 2], [f64; 2])> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for c in 0..2 {
        let e = b[c] - a[c];
        for (q, s) in [(a[c] - lo[c], -e), (hi[c] - a[c], e)] {
            if s == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                // a + t e stays inside while s t <= q.
                let r = q / s;
                if s < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
    }
    let at = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    (t1 > t0).then(|| (at(t0), at(t1)))
}

/// The cells on each side of a network face (walls have one).
fn face_cells(t: &Tessellation, face: u32) -> [Option<u32>; 2] {
    let f = &t.faces[face as usize];
    match f.neighbor {
        Neighbor::Cell(j) => [Some(f.owner), Some(j)],
        Neighbor::Wall { .. } => [Some(f.owner), None],
    }
}

/// Per cell, the indices of the items whose face borders it.
fn by_cell(t: &Tessellation, faces: impl Iterator<Item = u32>) -> Vec<Vec<u32>> {
    let mut v = vec![Vec::new(); t.cells.len()];
    for (k, f) in faces.enumerate() {
        for c in face_cells(t, f).into_iter().flatten() {
            v[c as usize].push(k as u32);
        }
    }
    v
}

/// Agreement of the plane lattice with the exact plane section (walled tessellation of the
/// same seeds; the section must be at the lattice's z).
pub fn plane_agreement(
    t: &Tessellation,
    section: &PlaneSection,
    lat: &PlaneLattice,
) -> Result<Agreement> {
    if section.z != lat.z {
        return Err(Error::param(
            "z",
            lat.z,
            format!(
                "the lattice plane must be the section's plane z = {}",
                section.z
            ),
        ));
    }
    let p = lat.pixels;
    let d = lat.spacing;
    let hi = [
        lat.lo[0] + (p - 1) as f64 * d,
        lat.lo[1] + (p - 1) as f64 * d,
    ];
    let segs: Vec<_> = section.network().collect();
    let cell_segs = by_cell(t, segs.iter().map(|s| s.face));
    // Face pixels: distance to the section boundary of their own cell.
    let dist_of = |m: usize, face: &[bool]| -> Option<f64> {
        if !face[m] {
            return None;
        }
        let q = lat.point(m % p, m / p);
        let l = lat.labels[m] as usize;
        Some(
            cell_segs[l]
                .iter()
                .map(|&s| dist2d([q[0], q[1]], segs[s as usize].a, segs[s as usize].b))
                .fold(f64::INFINITY, f64::min)
                / d,
        )
    };
    let dist: Vec<f64> = (0..p * p)
        .into_par_iter()
        .filter_map(|m| dist_of(m, &lat.face))
        .collect();
    let paper: Vec<f64> = (0..p * p)
        .into_par_iter()
        .filter_map(|m| dist_of(m, &lat.face_paper))
        .collect();
    // The exact curve inside the grid's square, its orientation and its coverage.
    let clipped: Vec<([f64; 2], [f64; 2])> = segs
        .iter()
        .filter_map(|s| clip_square(s.a, s.b, lat.lo, hi))
        .collect();
    let weights: Vec<(f64, f64)> = clipped
        .iter()
        .map(|&(a, b)| {
            let e = [b[0] - a[0], b[1] - a[1]];
            let l = e[0].hypot(e[1]);
            (
                l,
                if l > 0.0 {
                    sup_norm(&[e[0] / l, e[1] / l])
                } else {
                    1.0
                },
            )
        })
        .collect();
    let length: f64 = weights.iter().map(|w| w.0).sum();
    let expected: f64 = weights.iter().map(|(l, s)| 2.0 * l * s / d).sum();
    let near: Vec<f64> = clipped
        .par_iter()
        .flat_map_iter(|&(a, b)| {
            let l = (b[0] - a[0]).hypot(b[1] - a[1]);
            let n = (8.0 * l / d).ceil().max(1.0) as usize;
            (0..n).map(move |k| {
                let s = (k as f64 + 0.5) / n as f64;
                let q = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
                let gi = ((q[0] - lat.lo[0]) / d).floor() as isize;
                let gj = ((q[1] - lat.lo[1]) / d).floor() as isize;
                let mut best = f64::INFINITY;
                for j in gj - 1..=gj + 2 {
                    for i in gi - 1..=gi + 2 {
                        if i < 0 || j < 0 || i >= p as isize || j >= p as isize {
                            continue;
                        }
                        let (i, j) = (i as usize, j as usize);
                        if lat.face[j * p + i] {
                            let x = lat.point(i, j);
                            best = best.min((x[0] - q[0]).hypot(x[1] - q[1]));
                        }
                    }
                }
                best / d
            })
        })
        .collect();
    let points: Vec<V3> = (0..p * p).map(|m| lat.point(m % p, m / p)).collect();
    let mut a = Parts {
        section: "plane",
        spacing: d,
        points: (p * p) as u64,
        labelled: 3 * (p * p) as u64,
        ties: lat.ties,
        label_disagreements: label_disagreements(t, &points, &lat.labels),
        within_predicted: Some(predicted(&weights)),
        exact_measure: length,
        expected_face_pixels: expected,
    }
    .finish(&dist, &near);
    a.paper_face_pixels = Some(paper.len() as u64);
    a.paper_within_1 =
        Some(paper.iter().filter(|&&x| x <= 1.0).count() as f64 / paper.len().max(1) as f64);
    Ok(a)
}

/// Distances (in spacings) from each exact sample point to the nearest face pixel of a region
/// lattice, looking at the lattice points within two spacings.
fn region_coverage(reg: &RegionLattice, samples: &[V3]) -> Vec<f64> {
    let lat = &reg.lattice;
    let d = lat.spacing;
    let p = lat.pixels as isize;
    samples
        .par_iter()
        .map(|q| {
            let g = [0, 1, 2].map(|a| ((q[a] - lat.lo[a]) / d).floor() as isize);
            let mut best = f64::INFINITY;
            for k in g[2] - 1..=g[2] + 2 {
                for j in g[1] - 1..=g[1] + 2 {
                    for i in g[0] - 1..=g[0] + 2 {
                        if [i, j, k].iter().any(|&x| x < 0 || x >= p) {
                            continue;
                        }
                        let (i, j, k) = (i as usize, j as usize, k as usize);
                        if let Some(m) = reg.find(i, j, k)
                            && reg.face[m]
                        {
                            best = best.min(norm(sub(lat.point(i, j, k), *q)));
                        }
                    }
                }
            }
            best / d
        })
        .collect()
}

/// Whether the 8 corners of the lattice cube holding `q` are all points of the region (then a
/// face through q has a face pixel within sqrt(2) spacings: docs/sections.md).
fn cube_in_region(reg: &RegionLattice, q: &V3) -> bool {
    let lat = &reg.lattice;
    let g = [0, 1, 2].map(|a| ((q[a] - lat.lo[a]) / lat.spacing).floor() as isize);
    if g.iter().any(|&x| x < 0 || x + 1 >= lat.pixels as isize) {
        return false;
    }
    (0..8).all(|c| {
        let [i, j, k] = [0, 1, 2].map(|a| (g[a] + ((c >> a) & 1) as isize) as usize);
        reg.find(i, j, k).is_some()
    })
}

/// The lattice points of a slice (within the lattice cube), labelled.
pub fn slice_lattice(
    ns: &NearestSeed,
    lattice: &super::Lattice,
    s: &Slice,
) -> Result<RegionLattice> {
    s.validate()?;
    let h = s.r_max * (0.5 * s.alpha).sin();
    let lo = [
        s.observer[0] - s.r_max,
        s.observer[1] - s.r_max,
        s.observer[2] - h,
    ];
    let hi = [
        s.observer[0] + s.r_max,
        s.observer[1] + s.r_max,
        s.observer[2] + h,
    ];
    region_lattice(ns, lattice, lo, hi, &|x| s.contains(x))
}

/// Agreement of a slice lattice with the exact faces in the slice (`slice_section`).
pub fn slice_agreement(
    t: &Tessellation,
    faces: &[FaceInSlice],
    s: &Slice,
    reg: &RegionLattice,
) -> Agreement {
    let d = reg.lattice.spacing;
    let m_all = reg.index.len();
    let points: Vec<V3> = (0..m_all).map(|m| reg.point(m)).collect();
    let dist: Vec<f64> = (0..m_all)
        .into_par_iter()
        .filter(|&m| reg.face[m])
        .map(|m| distance_to_cell_faces(t, reg.labels[m] as usize, &points[m]) / d)
        .collect();
    let weights: Vec<(f64, f64)> = faces
        .iter()
        .map(|f| (f.area, sup_norm(&t.faces[f.face as usize].normal)))
        .collect();
    let area: f64 = weights.iter().map(|w| w.0).sum();
    let expected: f64 = weights.iter().map(|(a, sn)| 2.0 * a * sn / (d * d)).sum();
    // Samples of the exact faces inside the slice on a grid of one spacing in each face's
    // plane, kept where the whole lattice cube around them lies in the slice.
    let h = d;
    let samples: Vec<V3> = faces
        .par_iter()
        .flat_map_iter(|f| {
            let fi = FaceImage {
                face: f.face,
                image: f.image,
            };
            with_face(t, fi, |vs, n, off| {
                let (e1, e2) = plane_basis(n);
                let uv: Vec<[f64; 2]> = vs.iter().map(|&v| [dot(v, e1), dot(v, e2)]).collect();
                let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                for q in &uv {
                    for c in 0..2 {
                        lo[c] = lo[c].min(q[c]);
                        hi[c] = hi[c].max(q[c]);
                    }
                }
                let inside = |q: [f64; 2]| {
                    let m = uv.len();
                    (0..m).all(|k| {
                        let (a, b) = (uv[k], uv[(k + 1) % m]);
                        (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) >= 0.0
                    })
                };
                let base = scale(n, off);
                let mut out = Vec::new();
                let nu = ((hi[0] - lo[0]) / h).ceil() as usize;
                let nv = ((hi[1] - lo[1]) / h).ceil() as usize;
                for b in 0..nv {
                    for a in 0..nu {
                        let q = [lo[0] + (a as f64 + 0.5) * h, lo[1] + (b as f64 + 0.5) * h];
                        if !inside(q) {
                            continue;
                        }
                        let x = add(base, add(scale(e1, q[0]), scale(e2, q[1])));
                        if s.contains(x) && cube_in_region(reg, &x) {
                            out.push(x);
                        }
                    }
                }
                out
            })
        })
        .collect();
    let near = region_coverage(reg, &samples);
    Parts {
        section: "slice",
        spacing: d,
        points: m_all as u64,
        labelled: reg.labelled,
        ties: reg.ties,
        label_disagreements: label_disagreements(t, &points, &reg.labels),
        within_predicted: Some(predicted(&weights)),
        exact_measure: area,
        expected_face_pixels: expected,
    }
    .finish(&dist, &near)
}

/// The lattice points of the spherical shell |r - R| <= spacing/2 about `observer`, labelled.
pub fn shell_lattice(
    ns: &NearestSeed,
    lattice: &super::Lattice,
    observer: V3,
    r: f64,
) -> Result<RegionLattice> {
    let half = 0.5 * lattice.spacing;
    let lo = observer.map(|x| x - r - half);
    let hi = observer.map(|x| x + r + half);
    region_lattice(ns, lattice, lo, hi, &|x| in_shell(x, observer, r, half))
}

/// Distance from `x` (relative to the observer) to an arc.
fn arc_distance(a: &Arc, x: V3) -> f64 {
    let w = sub(x, a.centre);
    let (u, v) = (dot(w, a.e1), dot(w, a.e2));
    let h2 = (dot(w, w) - u * u - v * v).max(0.0);
    let th = v.atan2(u);
    let inside = a.closed || (th - a.t0).rem_euclid(TAU) <= a.t1 - a.t0;
    if inside {
        (h2 + (u.hypot(v) - a.rho).powi(2)).sqrt()
    } else {
        norm(sub(x, a.a)).min(norm(sub(x, a.b)))
    }
}

/// Agreement of a shell lattice with the exact sphere section (`sphere_section`, radius r).
pub fn shell_agreement(
    t: &Tessellation,
    arcs: &[Arc],
    observer: V3,
    r: f64,
    reg: &RegionLattice,
) -> Agreement {
    let d = reg.lattice.spacing;
    let m_all = reg.index.len();
    let points: Vec<V3> = (0..m_all).map(|m| reg.point(m)).collect();
    // Arcs bucketed by their points sampled every spacing, in cubes of 3 spacings: an arc
    // within 2.5 spacings of x has a sample in one of the 27 cubes about x's cube. A face pixel
    // with no arc that near (a face nearly tangent to the sphere) is compared with all arcs.
    let b = 3.0 * d;
    let key = |x: V3| x.map(|c| (c / b).floor() as i64);
    let mut buckets: std::collections::HashMap<[i64; 3], Vec<u32>> = Default::default();
    for (k, a) in arcs.iter().enumerate() {
        let n = (a.length() / d).ceil().max(1.0) as usize;
        for i in 0..=n {
            let v = buckets
                .entry(key(a.point(a.t0 + (a.t1 - a.t0) * i as f64 / n as f64)))
                .or_default();
            if v.last() != Some(&(k as u32)) {
                v.push(k as u32);
            }
        }
    }
    let dist: Vec<f64> = (0..m_all)
        .into_par_iter()
        .filter(|&m| reg.face[m])
        .map(|m| {
            let x = sub(points[m], observer);
            let g = key(x);
            let mut best = f64::INFINITY;
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        if let Some(v) = buckets.get(&[g[0] + dx, g[1] + dy, g[2] + dz]) {
                            for &k in v {
                                best = best.min(arc_distance(&arcs[k as usize], x));
                            }
                        }
                    }
                }
            }
            if best > 2.5 * d {
                best = arcs
                    .iter()
                    .map(|a| arc_distance(a, x))
                    .fold(f64::INFINITY, f64::min);
            }
            best / d
        })
        .collect();
    let length: f64 = arcs.iter().map(|a| a.length()).sum();
    // Face area in the shell |r - R| <= d/2 is (t1 - t0) R d per arc (first order), and a
    // face's pixels fill a band of thickness 2 d sup(n).
    let expected: f64 = arcs
        .iter()
        .map(|a| 2.0 * sup_norm(&t.faces[a.face as usize].normal) * (a.t1 - a.t0) * r / d)
        .sum();
    let samples: Vec<V3> = arcs
        .iter()
        .flat_map(|a| {
            let n = (8.0 * a.length() / d).ceil().max(1.0) as usize;
            (0..n).map(move |k| {
                let s = (k as f64 + 0.5) / n as f64;
                add(observer, a.point(a.t0 + s * (a.t1 - a.t0)))
            })
        })
        .collect();
    let near = region_coverage(reg, &samples);
    Parts {
        section: "sphere",
        spacing: d,
        points: m_all as u64,
        labelled: reg.labelled,
        ties: reg.ties,
        label_disagreements: label_disagreements(t, &points, &reg.labels),
        within_predicted: None,
        exact_measure: length,
        expected_face_pixels: expected,
    }
    .finish(&dist, &near)
}
