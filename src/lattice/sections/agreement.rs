//! Agreement of the lattice sections with the exact ones (distances, coverage, counts).

use super::*;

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

/// The cells on each side of a network face (walls have one).
fn face_cells(t: &Tessellation, face: u32) -> [Option<u32>; 2] {
    let f = &t.faces[face as usize];
    match f.neighbor() {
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
        .filter_map(|s| crate::sections::segment_in_box(s.a, s.b, lat.lo, hi))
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
        .map(|f| (f.area, sup_norm(&t.face_normal(f.face as usize))))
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
        .map(|a| 2.0 * sup_norm(&t.face_normal(a.face as usize)) * (a.t1 - a.t0) * r / d)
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
