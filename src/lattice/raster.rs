//! The rasteriser: the exact cells (from the engine) scanned onto the lattice. For each cell and
//! each lattice row (fixed y, z) inside its bounding box, the face planes give the interval of
//! x inside the cell; points deep inside are labelled at once, points within a tiny margin of a
//! face plane are decided by the exact distance comparison, and exactly equidistant points are
//! handed to the nearest-seed labeller so both labellers apply the same tie rule.

use super::{Labeller, Lattice, NearestSeed, UNLABELLED, cmp_dist2, dist2};
use crate::error::{Error, Result};
use crate::geometry::PlaneId;
use crate::tessellate::{Domain, compute_cell, grid::Grid};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

/// Relative width of the band around a face plane inside which points are decided exactly:
/// 2^-28 of the cell's squared size, about 10^6 times the float error of a plane test
/// (~80 u R^2, docs/lattice.md).
const BAND: f64 = 1.0 / (1u64 << 28) as f64;

/// One prepared cell: id, face neighbours, lattice index box, band.
type Prepared = (u32, Vec<u32>, [u32; 6], f64);

/// Counters of a rasteriser's work (sums over planes, independent of scheduling).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct RasterStats {
    /// Points inside a face plane's uncertainty band, decided exactly.
    pub exact_checks: u64,
    /// Points exactly equidistant from two or more seeds (resolved by the tie rule).
    pub ties: u64,
    /// Points claimed by two cells (must be 0: the cells tile space).
    pub overlaps: u64,
    /// Points no cell claimed, labelled by the nearest-seed search (must be 0).
    pub fallbacks: u64,
}

/// The exact cells prepared for rasterising: each cell's face neighbours, lattice index box and
/// uncertainty band, and the cells crossing each z-plane. About 130 bytes per cell.
pub struct Rasteriser<'a> {
    lattice: Lattice,
    seeds: &'a [[f64; 3]],
    nearest: &'a NearestSeed<'a>,
    nb_start: Vec<u32>,
    nb: Vec<u32>,
    /// imin, imax, jmin, jmax, kmin, kmax (only cells that meet the lattice are listed).
    boxes: Vec<[u32; 6]>,
    band: Vec<f64>,
    plane_start: Vec<u32>,
    plane_cells: Vec<u32>,
    exact_checks: AtomicU64,
    ties: AtomicU64,
    overlaps: AtomicU64,
    fallbacks: AtomicU64,
}

impl<'a> Rasteriser<'a> {
    /// Computes the exact cells of `seeds` in the walled `seeded` box (one at a time, kept as
    /// face-neighbour lists) and prepares them for `lattice`, which must lie inside the box.
    pub fn new(
        seeded: &Domain,
        seeds: &'a [[f64; 3]],
        lattice: Lattice,
        nearest: &'a NearestSeed<'a>,
    ) -> Result<Self> {
        lattice.check_inside(seeded)?;
        seeded.validate(seeds)?;
        if nearest.lattice() != &lattice {
            return Err(Error::Input(
                "rasteriser and nearest-seed labeller use different lattices".into(),
            ));
        }
        let grid = Grid::new(seeded, seeds);
        let n = seeds.len();
        const CHUNK: usize = 256;
        let per: Vec<Vec<Prepared>> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut out = Vec::new();
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    let p = compute_cell(seeded, seeds, &grid, i);
                    let s = seeds[i];
                    let mut lo = [f64::INFINITY; 3];
                    let mut hi = [f64::NEG_INFINITY; 3];
                    let mut r2: f64 = 0.0;
                    for v in &p.vertices {
                        r2 = r2.max(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                        for a in 0..3 {
                            lo[a] = lo[a].min(s[a] + v[a]);
                            hi[a] = hi[a].max(s[a] + v[a]);
                        }
                    }
                    let mut b = [0u32; 6];
                    let mut meets = !p.vertices.is_empty();
                    for a in 0..3 {
                        match lattice.index_range(a, lo[a], hi[a]) {
                            Some((x0, x1)) => {
                                b[2 * a] = x0 as u32;
                                b[2 * a + 1] = x1 as u32;
                            }
                            None => meets = false,
                        }
                    }
                    if !meets {
                        continue;
                    }
                    let nbs: Vec<u32> = p
                        .faces
                        .iter()
                        .filter_map(|f| match f.id {
                            PlaneId::Bisector { j, .. } => Some(j),
                            PlaneId::Wall { .. } => None,
                        })
                        .collect();
                    let scale = 8.0 * (r2 + 4.0 * lattice.spacing * lattice.spacing);
                    out.push((i as u32, nbs, b, BAND * scale));
                }
                out
            })
            .collect();
        let mut r = Rasteriser {
            lattice,
            seeds,
            nearest,
            nb_start: vec![0; n + 1],
            nb: Vec::new(),
            boxes: vec![[1, 0, 1, 0, 1, 0]; n],
            band: vec![0.0; n],
            plane_start: vec![0; lattice.pixels + 1],
            plane_cells: Vec::new(),
            exact_checks: AtomicU64::new(0),
            ties: AtomicU64::new(0),
            overlaps: AtomicU64::new(0),
            fallbacks: AtomicU64::new(0),
        };
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (i, nbs, b, band) in per.into_iter().flatten() {
            let i = i as usize;
            r.boxes[i] = b;
            r.band[i] = band;
            lists[i] = nbs;
            for k in b[4]..=b[5] {
                r.plane_start[k as usize + 1] += 1;
            }
        }
        for (i, l) in lists.iter().enumerate() {
            r.nb.extend_from_slice(l);
            r.nb_start[i + 1] = r.nb.len() as u32;
        }
        for k in 0..lattice.pixels {
            r.plane_start[k + 1] += r.plane_start[k];
        }
        r.plane_cells = vec![0; r.plane_start[lattice.pixels] as usize];
        let mut fill = r.plane_start.clone();
        for (i, b) in r.boxes.iter().enumerate() {
            if b[4] > b[5] {
                continue;
            }
            for k in b[4]..=b[5] {
                r.plane_cells[fill[k as usize] as usize] = i as u32;
                fill[k as usize] += 1;
            }
        }
        Ok(r)
    }

    /// Work counters so far (summed over all planes labelled).
    pub fn stats(&self) -> RasterStats {
        RasterStats {
            exact_checks: self.exact_checks.load(Relaxed),
            ties: self.ties.load(Relaxed),
            overlaps: self.overlaps.load(Relaxed),
            fallbacks: self.fallbacks.load(Relaxed),
        }
    }

    /// Bytes held (neighbour lists, boxes, plane lists).
    pub fn bytes(&self) -> usize {
        (self.nb_start.len() + self.nb.len() + self.plane_start.len() + self.plane_cells.len()) * 4
            + self.boxes.len() * 24
            + self.band.len() * 8
    }

    /// The face neighbours of cell `i` (seed indices; walls left out).
    pub fn neighbours(&self, i: usize) -> &[u32] {
        &self.nb[self.nb_start[i] as usize..self.nb_start[i + 1] as usize]
    }

    /// Exact membership of lattice point `x` in the closed cell `c`: `Some(tied)` when inside.
    fn inside_exact(&self, c: usize, x: &[f64; 3]) -> Option<bool> {
        let s = &self.seeds[c];
        let dc = dist2(x, s);
        let mut tie = false;
        for &j in self.neighbours(c) {
            let sj = &self.seeds[j as usize];
            match cmp_dist2(x, sj, dist2(x, sj), s, dc) {
                Ordering::Less => return None,
                Ordering::Equal => tie = true,
                Ordering::Greater => {}
            }
        }
        Some(tie)
    }
}

impl Labeller for Rasteriser<'_> {
    fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    fn label_plane(&self, k: usize, out: &mut [u32]) -> u64 {
        let l = &self.lattice;
        let p = l.pixels;
        out.fill(UNLABELLED);
        let z = l.coord(2, k);
        let (mut exact, mut ties, mut overlaps) = (0u64, 0u64, 0u64);
        let mut planes: Vec<[f64; 4]> = Vec::with_capacity(64);
        let cells =
            &self.plane_cells[self.plane_start[k] as usize..self.plane_start[k + 1] as usize];
        for &c in cells {
            let c = c as usize;
            let s = self.seeds[c];
            let zp = z - s[2];
            let mt = self.band[c];
            planes.clear();
            for &j in self.neighbours(c) {
                let q = self.seeds[j as usize];
                let n = [q[0] - s[0], q[1] - s[1], q[2] - s[2]];
                let rhs = 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                planes.push([n[0], n[1], n[2], rhs - n[2] * zp]);
            }
            let b = self.boxes[c];
            for jy in b[2] as usize..=b[3] as usize {
                let yp = l.coord(1, jy) - s[1];
                // certain-in interval (ci) and possibly-in interval (pi) of x' = x - s_x
                let (mut ci_lo, mut ci_hi) = (f64::NEG_INFINITY, f64::INFINITY);
                let (mut pi_lo, mut pi_hi) = (f64::NEG_INFINITY, f64::INFINITY);
                let mut empty = false;
                for q in &planes {
                    let r = q[3] - q[1] * yp;
                    if q[0] > 0.0 {
                        ci_hi = ci_hi.min((r - mt) / q[0]);
                        pi_hi = pi_hi.min((r + mt) / q[0]);
                    } else if q[0] < 0.0 {
                        ci_lo = ci_lo.max((r - mt) / q[0]);
                        pi_lo = pi_lo.max((r + mt) / q[0]);
                    } else if r < -mt {
                        empty = true;
                        break;
                    } else if r <= mt {
                        ci_lo = f64::INFINITY;
                    }
                }
                if empty || pi_lo > pi_hi {
                    continue;
                }
                let Some((i0, i1)) = l.index_range(0, pi_lo + s[0], pi_hi + s[0]) else {
                    continue;
                };
                let (i0, i1) = (i0.max(b[0] as usize), i1.min(b[1] as usize));
                let row = jy * p;
                for ix in i0..=i1 {
                    let xp = l.coord(0, ix) - s[0];
                    if xp < pi_lo || xp > pi_hi {
                        continue;
                    }
                    if !(xp > ci_lo && xp < ci_hi) {
                        exact += 1;
                        let x = l.point(ix, jy, k);
                        match self.inside_exact(c, &x) {
                            None => continue,
                            Some(true) => {
                                if self.nearest.label(&x).id as usize != c {
                                    continue;
                                }
                                ties += 1;
                            }
                            Some(false) => {}
                        }
                    }
                    let at = row + ix;
                    if out[at] != UNLABELLED {
                        overlaps += 1;
                        out[at] = out[at].min(c as u32);
                    } else {
                        out[at] = c as u32;
                    }
                }
            }
        }
        let mut fallbacks = 0;
        for (at, v) in out.iter_mut().enumerate() {
            if *v == UNLABELLED {
                fallbacks += 1;
                let n = self.nearest.label(&l.point(at % p, at / p, k));
                ties += (n.ties > 0) as u64;
                *v = n.id;
            }
        }
        self.exact_checks.fetch_add(exact, Relaxed);
        self.ties.fetch_add(ties, Relaxed);
        self.overlaps.fetch_add(overlaps, Relaxed);
        self.fallbacks.fetch_add(fallbacks, Relaxed);
        ties
    }
}
