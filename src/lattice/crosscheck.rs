//! The cross-check of the exact engine by the lattice method (SPEC section 2): on the same seeds,
//! the two labellers must agree point by point (ties aside), lattice volumes must converge to the
//! exact volumes like a power of the spacing, every face pixel must lie within sqrt(3) spacing
//! of an exact face, and the mean-faces and volume-variance statistics must agree.

use super::{Lattice, NearestSeed, RasterStats, Rasteriser, stream};
use crate::error::Result;
use crate::tessellate::{Domain, Neighbor, Tessellation};
use rayon::prelude::*;

/// The cross-check at one lattice size.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Level {
    pub pixels: usize,
    pub spacing: f64,
    pub points: u64,
    /// Exactly equidistant points found by the nearest-seed labeller and by the rasteriser.
    pub ties_nearest: u64,
    pub ties_raster: u64,
    /// Points whose two labels differ (must be 0: the tie rule is shared).
    pub label_disagreements: u64,
    pub raster: RasterStats,
    /// Cells entirely inside the analysis cube, whose exact volumes are compared.
    pub cells_compared: usize,
    /// max and rms over those cells of |V_lattice - V_exact| / V_exact.
    pub volume_rel_err_max: f64,
    pub volume_rel_err_rms: f64,
    /// Signed mean of (V_lattice - V_exact) / V_exact (a bias shows up here).
    pub volume_rel_err_mean: f64,
    /// The paper's convention on every cell meeting the analysis cube: lattice volume against
    /// the exact volume of the cell inside the cube, in units of the mean cell volume there
    /// (max, rms). The lattice's boundary planes carry half-voxels outside the cube.
    pub cells_all: usize,
    pub volume_err_all_max_over_mean: f64,
    pub volume_err_all_rms_over_mean: f64,
    /// Sum of lattice volumes / cube volume - 1 (= (pixels/(pixels-1))^3 - 1).
    pub volume_sum_rel_excess: f64,
    pub face_pixels: u64,
    /// Largest distance of a face pixel to the nearest exact face, and in units of the spacing.
    pub face_pixel_dist_max: f64,
    pub face_pixel_dist_max_over_spacing: f64,
    /// Quantiles 0.5, 0.9, 0.99 of that distance over the spacing.
    pub face_pixel_dist_quantiles: [f64; 3],
    /// Mean number of faces of the compared cells: exact, and distinct neighbour labels on the
    /// lattice (6-neighbourhood).
    pub mean_faces_exact: f64,
    pub mean_faces_lattice: f64,
    /// Variance of V / <V> over the compared cells: exact, lattice.
    pub var_norm_volume_exact: f64,
    pub var_norm_volume_lattice: f64,
    /// Seconds spent in each labeller.
    pub nearest_s: f64,
    pub raster_s: f64,
}

/// Distance from `x` to the convex polygon `v` (plane `n . y = offset`, `n` unit, vertices
/// counter-clockwise seen from the side `n` points to).
pub(crate) fn point_polygon_distance(
    x: &[f64; 3],
    v: crate::tessellate::Polygon<'_>,
    n: &[f64; 3],
    offset: f64,
) -> f64 {
    let sub = |a: &[f64; 3], b: &[f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let h = dot(n, x) - offset;
    let q = [x[0] - h * n[0], x[1] - h * n[1], x[2] - h * n[2]];
    let m = v.len();
    let mut inside = true;
    for k in 0..m {
        let e = sub(&v[(k + 1) % m], &v[k]);
        let w = sub(&q, &v[k]);
        let c = [
            e[1] * w[2] - e[2] * w[1],
            e[2] * w[0] - e[0] * w[2],
            e[0] * w[1] - e[1] * w[0],
        ];
        if dot(&c, n) < 0.0 {
            inside = false;
            break;
        }
    }
    if inside {
        return h.abs();
    }
    let mut best = f64::INFINITY;
    for k in 0..m {
        let (a, b) = (&v[k], &v[(k + 1) % m]);
        let e = sub(b, a);
        let w = sub(x, a);
        let t = (dot(&w, &e) / dot(&e, &e).max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
        let d = sub(&w, &[t * e[0], t * e[1], t * e[2]]);
        best = best.min(dot(&d, &d));
    }
    best.sqrt()
}

/// Distance from `x` to the nearest face of cell `c` shared with another cell.
pub(crate) fn distance_to_cell_faces(t: &Tessellation, c: usize, x: &[f64; 3]) -> f64 {
    let mut best = f64::INFINITY;
    for r in t.cell_faces(c) {
        let k = r.face as usize;
        if matches!(t.faces[k].neighbor(), Neighbor::Wall { .. }) {
            continue;
        }
        best = best.min(point_polygon_distance(
            x,
            t.face_vertices(k),
            &t.face_normal(k),
            t.face_offset(k),
        ));
    }
    best
}

/// Cells of `t` lying entirely inside the cube `[lo, hi]` (all face vertices inside).
pub fn cells_inside(t: &Tessellation, lo: [f64; 3], hi: [f64; 3]) -> Vec<bool> {
    (0..t.cells.len())
        .map(|c| {
            t.cell_faces(c).iter().all(|r| {
                let f = &t.faces[r.face as usize];
                !matches!(f.neighbor(), Neighbor::Wall { .. })
                    && t.face_vertices(r.face as usize)
                        .iter()
                        .all(|v| (0..3).all(|a| v[a] >= lo[a] && v[a] <= hi[a]))
            })
        })
        .collect()
}

/// Volume of cell `c` of `t` inside the box `[lo, hi]`: the cell's polygons clipped by the six
/// box planes (Sutherland-Hodgman, with the cut closed by a cap polygon), then the divergence
/// theorem about the seed. Float arithmetic: a reference for lattice errors >= 1e-8.
pub fn volume_in_box(
    t: &Tessellation,
    seed: [f64; 3],
    c: usize,
    lo: [f64; 3],
    hi: [f64; 3],
) -> f64 {
    let mut polys: Vec<Vec<[f64; 3]>> = t
        .cell_faces(c)
        .iter()
        .map(|r| {
            let mut v = t.face_vertices(r.face as usize).to_vec();
            if r.reversed {
                v.reverse();
            }
            v
        })
        .collect();
    for a in 0..3 {
        for (value, below) in [(hi[a], true), (lo[a], false)] {
            polys = clip_axis(&polys, a, value, below);
        }
    }
    let mut vol = 0.0;
    for p in &polys {
        let q: Vec<[f64; 3]> = p
            .iter()
            .map(|v| [v[0] - seed[0], v[1] - seed[1], v[2] - seed[2]])
            .collect();
        for k in 1..q.len().saturating_sub(1) {
            let (a, b, d) = (q[0], q[k], q[k + 1]);
            vol += a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0])
                + a[2] * (b[0] * d[1] - b[1] * d[0]);
        }
    }
    vol / 6.0
}

/// Clips a closed convex polyhedron (polygons counter-clockwise from outside) to the side
/// `x[axis] <= value` (`below`) or `>= value`, adding the cap polygon.
fn clip_axis(polys: &[Vec<[f64; 3]>], axis: usize, value: f64, below: bool) -> Vec<Vec<[f64; 3]>> {
    let sd = |p: &[f64; 3]| {
        if below {
            p[axis] - value
        } else {
            value - p[axis]
        }
    };
    let mut out = Vec::with_capacity(polys.len() + 1);
    let mut cap: Vec<[f64; 3]> = Vec::new();
    let mut cut = false;
    for poly in polys {
        let m = poly.len();
        let mut q = Vec::with_capacity(m + 2);
        for k in 0..m {
            let (a, b) = (poly[k], poly[(k + 1) % m]);
            let (da, db) = (sd(&a), sd(&b));
            cut |= da > 0.0;
            if da <= 0.0 {
                q.push(a);
            }
            if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
                let t = da / (da - db);
                let mut x = [0.0; 3];
                for i in 0..3 {
                    x[i] = a[i] + t * (b[i] - a[i]);
                }
                x[axis] = value;
                q.push(x);
                cap.push(x);
            } else if da == 0.0 {
                cap.push(a);
            }
        }
        if q.len() >= 3 {
            out.push(q);
        }
    }
    if cut && cap.len() >= 3 {
        let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
        let n = cap.len() as f64;
        let mb = cap.iter().map(|p| p[b]).sum::<f64>() / n;
        let mc = cap.iter().map(|p| p[c]).sum::<f64>() / n;
        let ang = |p: &[f64; 3]| (p[c] - mc).atan2(p[b] - mb);
        cap.sort_by(|p, q| ang(p).total_cmp(&ang(q)));
        if !below {
            cap.reverse();
        }
        out.push(cap);
    }
    out
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Runs both labellers on `pixels^3` points over the `analysis` cube for the seeds of the
/// exact tessellation `t` (walled `seeded` box) and compares everything.
pub fn level(
    seeded: &Domain,
    analysis: &Domain,
    seeds: &[[f64; 3]],
    t: &Tessellation,
    pixels: usize,
) -> Result<Level> {
    let lattice = Lattice::over(analysis, pixels)?;
    let nearest = NearestSeed::new(seeds, lattice)?;
    let raster = Rasteriser::new(seeded, seeds, lattice, &nearest)?;
    let p = pixels;
    let inside = cells_inside(t, lattice.lo, lattice.hi());
    let mut ties_nearest = 0u64;
    let mut disagree = 0u64;
    let mut dists: Vec<f64> = Vec::new();
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    let mut prev: Vec<u32> = Vec::new();
    let mut nearest_s = 0.0;
    let mut nl = vec![0u32; lattice.plane_len()];
    let t0 = std::time::Instant::now();
    let run = stream(&raster, seeds.len(), None, |v| {
        let tn = std::time::Instant::now();
        ties_nearest += nl
            .par_chunks_mut(p)
            .enumerate()
            .map(|(j, row)| {
                let mut ties = 0;
                for (i, o) in row.iter_mut().enumerate() {
                    let n = nearest.label(&lattice.point(i, j, v.k));
                    ties += (n.ties > 0) as u64;
                    *o = n.id;
                }
                ties
            })
            .sum::<u64>();
        nearest_s += tn.elapsed().as_secs_f64();
        disagree += nl.iter().zip(v.labels).filter(|(a, b)| a != b).count() as u64;
        let mut d: Vec<f64> = (0..p)
            .into_par_iter()
            .flat_map_iter(|j| {
                (0..p).filter_map(move |i| {
                    let at = j * p + i;
                    v.face[at].then(|| {
                        distance_to_cell_faces(t, v.labels[at] as usize, &lattice.point(i, j, v.k))
                    })
                })
            })
            .collect();
        dists.append(&mut d);
        let mut pl: Vec<(u32, u32)> = Vec::new();
        let mut push = |a: u32, b: u32| {
            if a != b {
                pl.push((a.min(b), a.max(b)));
            }
        };
        for j in 0..p {
            for i in 0..p {
                let at = j * p + i;
                let l = v.labels[at];
                if i + 1 < p {
                    push(l, v.labels[at + 1]);
                }
                if j + 1 < p {
                    push(l, v.labels[at + p]);
                }
                if !prev.is_empty() {
                    push(l, prev[at]);
                }
            }
        }
        pl.sort_unstable();
        pl.dedup();
        pairs.append(&mut pl);
        prev.clear();
        prev.extend_from_slice(v.labels);
        Ok(())
    })?;
    let total_s = t0.elapsed().as_secs_f64();
    pairs.sort_unstable();
    pairs.dedup();
    let mut lat_faces = vec![0u32; seeds.len()];
    for &(a, b) in &pairs {
        lat_faces[a as usize] += 1;
        lat_faces[b as usize] += 1;
    }
    let ids: Vec<usize> = (0..seeds.len()).filter(|&c| inside[c]).collect();
    let nc = ids.len() as f64;
    let errs: Vec<f64> = ids
        .iter()
        .map(|&c| (run.volume(c) - t.cells[c].volume) / t.cells[c].volume)
        .collect();
    let mean = |f: &dyn Fn(usize) -> f64| ids.iter().map(|&c| f(c)).sum::<f64>() / nc;
    let var_norm = |f: &dyn Fn(usize) -> f64| {
        let m = mean(f);
        mean(&|c| (f(c) / m - 1.0).powi(2))
    };
    let cube = analysis.volume();
    let cut: Vec<(usize, f64)> = (0..seeds.len())
        .into_par_iter()
        .map(|c| (c, volume_in_box(t, seeds[c], c, analysis.lo, analysis.hi)))
        .filter(|&(c, v)| v > 0.0 || run.counts[c] > 0)
        .collect();
    let mean_cut = cube / cut.len() as f64;
    let err_all: Vec<f64> = cut
        .iter()
        .map(|&(c, v)| (run.volume(c) - v) / mean_cut)
        .collect();
    let lat_sum: f64 = run.counts.iter().sum::<u64>() as f64 * lattice.voxel_volume();
    dists.sort_unstable_by(f64::total_cmp);
    let dmax = dists.last().copied().unwrap_or(0.0);
    let sp = lattice.spacing;
    Ok(Level {
        pixels,
        spacing: sp,
        points: lattice.len(),
        ties_nearest,
        ties_raster: run.ties,
        label_disagreements: disagree,
        raster: raster.stats(),
        cells_compared: ids.len(),
        volume_rel_err_max: errs.iter().fold(0.0, |m: f64, e| m.max(e.abs())),
        volume_rel_err_rms: (errs.iter().map(|e| e * e).sum::<f64>() / nc).sqrt(),
        volume_rel_err_mean: errs.iter().sum::<f64>() / nc,
        cells_all: cut.len(),
        volume_err_all_max_over_mean: err_all.iter().fold(0.0, |m: f64, e| m.max(e.abs())),
        volume_err_all_rms_over_mean: (err_all.iter().map(|e| e * e).sum::<f64>()
            / err_all.len() as f64)
            .sqrt(),
        volume_sum_rel_excess: lat_sum / cube - 1.0,
        face_pixels: run.face_pixels,
        face_pixel_dist_max: dmax,
        face_pixel_dist_max_over_spacing: dmax / sp,
        face_pixel_dist_quantiles: [0.5, 0.9, 0.99].map(|q| quantile(&dists, q) / sp),
        mean_faces_exact: mean(&|c| t.cells[c].faces as f64),
        mean_faces_lattice: mean(&|c| lat_faces[c] as f64),
        var_norm_volume_exact: var_norm(&|c| t.cells[c].volume),
        var_norm_volume_lattice: var_norm(&|c| run.volume(c)),
        nearest_s,
        raster_s: total_s - nearest_s,
    })
}

/// Convergence order: the least-squares slope of -log(err) against log(pixels).
pub fn order(pixels: &[usize], err: &[f64]) -> f64 {
    let (x, y): (Vec<f64>, Vec<f64>) = pixels
        .iter()
        .zip(err)
        .filter(|(_, e)| **e > 0.0)
        .map(|(&p, &e)| ((p as f64).ln(), e.ln()))
        .unzip();
    crate::numeric::lsq::fit_line(&x, &y, None).map_or(f64::NAN, |f| -f.b)
}
