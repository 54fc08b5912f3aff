//! Seed container: a grid of blocks over the box, and the search that feeds a cell its
//! neighbours nearest-first, shell by shell, until the security radius proves that no further
//! seed can cut it (a seed at distance D cuts only if D < 2 R, R the farthest vertex distance).

use super::Domain;
use crate::cell::ConvexCell;
use crate::geometry::{Frame, PlaneId};

/// Average number of seeds per block (tuned with `benches/tessellate.rs`).
pub const SEEDS_PER_BLOCK: f64 = 2.0;
/// Size of the first sorted batch when a shell yields many candidates.
const FIRST: usize = 16;
/// Relative safety margin on the stopping tests (float rounding of distances).
const MARGIN: f64 = 1e-9;

/// Seeds bucketed by block (CSR layout), with their coordinates copied in block order.
#[derive(Debug, Clone)]
pub struct Grid {
    pub dims: [usize; 3],
    pub block: [f64; 3],
    lo: [f64; 3],
    start: Vec<u32>,
    idx: Vec<u32>,
    pts: Vec<[f64; 3]>,
}

/// A candidate neighbour: squared distance, seed index, periodic shift.
pub type Candidate = (f64, u32, [i8; 3]);

impl Grid {
    /// Buckets `seeds` into about `n / SEEDS_PER_BLOCK` blocks shaped like the box.
    pub fn new(domain: &Domain, seeds: &[[f64; 3]]) -> Grid {
        let side = domain.side();
        let vol = side[0] * side[1] * side[2];
        let target = (seeds.len() as f64 / SEEDS_PER_BLOCK).max(1.0);
        let edge = (vol / target).cbrt();
        let mut dims = [1usize; 3];
        let mut block = [0.0; 3];
        for c in 0..3 {
            dims[c] = ((side[c] / edge).round() as usize).clamp(1, 1 << 20);
            block[c] = side[c] / dims[c] as f64;
        }
        let nb = dims[0] * dims[1] * dims[2];
        let mut g = Grid {
            dims,
            block,
            lo: domain.lo,
            start: vec![0; nb + 1],
            idx: vec![0; seeds.len()],
            pts: vec![[0.0; 3]; seeds.len()],
        };
        let keys: Vec<usize> = seeds.iter().map(|p| g.flat(g.block_of(p))).collect();
        for &k in &keys {
            g.start[k + 1] += 1;
        }
        for b in 0..nb {
            g.start[b + 1] += g.start[b];
        }
        let mut fill = g.start.clone();
        for (i, &k) in keys.iter().enumerate() {
            let at = fill[k] as usize;
            g.idx[at] = i as u32;
            g.pts[at] = seeds[i];
            fill[k] += 1;
        }
        g
    }

    /// Block coordinates of a point (clamped into the grid).
    pub fn block_of(&self, p: &[f64; 3]) -> [usize; 3] {
        let mut b = [0; 3];
        for c in 0..3 {
            let t = ((p[c] - self.lo[c]) / self.block[c]).floor();
            b[c] = if t < 0.0 {
                0
            } else {
                (t as usize).min(self.dims[c] - 1)
            };
        }
        b
    }

    fn flat(&self, b: [usize; 3]) -> usize {
        (b[2] * self.dims[1] + b[1]) * self.dims[0] + b[0]
    }

    /// Seed ids in block order (the order in which cells are computed).
    pub fn order(&self) -> &[u32] {
        &self.idx
    }

    /// Memory held by the grid, in bytes.
    pub fn bytes(&self) -> usize {
        self.start.len() * 4 + self.idx.len() * 4 + self.pts.len() * 24
    }

    /// Builds the Voronoi cell of seed `i` into `cell`, clipping by neighbours nearest-first.
    /// Returns the number of clips attempted.
    pub fn build_cell(
        &self,
        domain: &Domain,
        frame: &Frame,
        i: usize,
        cell: &mut ConvexCell,
        cand: &mut Vec<Candidate>,
    ) -> usize {
        let s = frame.seeds[i];
        if domain.periodic {
            cell.reset_periodic(frame, i);
        } else {
            cell.reset_walled(frame, i);
        }
        let home = self.block_of(&s);
        let bmin = self.block[0].min(self.block[1]).min(self.block[2]);
        let mut clips = 0;
        let reach = (0..3)
            .map(|c| home[c].max(self.dims[c] - 1 - home[c]))
            .max()
            .unwrap_or(0) as i64;
        let mut r: i64 = 0;
        loop {
            let r2 = cell.max_radius2();
            let lim2 = 4.0 * r2 * (1.0 + MARGIN);
            if r >= 2 {
                let gap = (r - 1) as f64 * bmin * (1.0 - MARGIN);
                if gap * gap > lim2 {
                    break;
                }
            }
            if !domain.periodic && r > reach {
                break;
            }
            let (r_lo, r_hi) = if r == 0 { (0, 1) } else { (r, r) };
            cand.clear();
            for shell in r_lo..=r_hi {
                self.gather_shell(domain, frame, i, home, shell, lim2, cand);
            }
            // Nearest first. The gather order is deterministic, so is the order of equal keys
            // (distances are non-negative, so their bit patterns order like the values). Large
            // batches are split: the nearest FIRST are selected and sorted, clipped, and the
            // rest is filtered by the (much smaller) new radius before it is sorted.
            let key = |c: &Candidate| c.0.to_bits();
            let mut from = 0;
            if cand.len() > 2 * FIRST {
                cand.select_nth_unstable_by_key(FIRST, key);
                cand[..FIRST].sort_unstable_by_key(key);
                clips += Self::clip_sorted(cell, frame, &cand[..FIRST]);
                let lim2 = 4.0 * cell.max_radius2() * (1.0 + MARGIN);
                let mut keep = FIRST;
                for k in FIRST..cand.len() {
                    if cand[k].0 <= lim2 {
                        cand.swap(keep, k);
                        keep += 1;
                    }
                }
                cand.truncate(keep);
                from = FIRST;
            }
            cand[from..].sort_unstable_by_key(key);
            clips += Self::clip_sorted(cell, frame, &cand[from..]);
            r = r_hi + 1;
        }
        clips
    }

    /// Clips by sorted candidates until the next one is beyond the security radius.
    fn clip_sorted(cell: &mut ConvexCell, frame: &Frame, cand: &[Candidate]) -> usize {
        let mut clips = 0;
        for &(d2, j, shift) in cand {
            let lim2 = 4.0 * cell.max_radius2() * (1.0 + MARGIN);
            if d2 > lim2 {
                break;
            }
            cell.clip(frame, PlaneId::Bisector { j, shift });
            clips += 1;
        }
        clips
    }

    #[allow(clippy::too_many_arguments)]
    fn gather_shell(
        &self,
        domain: &Domain,
        frame: &Frame,
        i: usize,
        home: [usize; 3],
        r: i64,
        lim2: f64,
        cand: &mut Vec<Candidate>,
    ) {
        let s = frame.seeds[i];
        let dims = [
            self.dims[0] as i64,
            self.dims[1] as i64,
            self.dims[2] as i64,
        ];
        let range = |c: usize| -> (i64, i64) {
            if domain.periodic {
                (-r, r)
            } else {
                (
                    (-r).max(-(home[c] as i64)),
                    r.min(dims[c] - 1 - home[c] as i64),
                )
            }
        };
        // Per axis and offset: wrapped block index, periodic shift, squared gap from the seed to
        // the (shifted) block. Computed once per axis, so whole planes and rows of blocks beyond
        // the search radius are skipped without visiting them.
        let axis = |c: usize, o: i64| -> (usize, i8, f64) {
            let t = home[c] as i64 + o;
            let (k, b) = (t.div_euclid(dims[c]), t.rem_euclid(dims[c]));
            let lo = self.lo[c] + t as f64 * self.block[c];
            let hi = lo + self.block[c];
            let pad = MARGIN * self.block[c];
            let g = if s[c] < lo - pad {
                lo - pad - s[c]
            } else if s[c] > hi + pad {
                s[c] - hi - pad
            } else {
                0.0
            };
            (b as usize, k as i8, g * g)
        };
        let (x0, x1) = range(0);
        let (y0, y1) = range(1);
        let (z0, z1) = range(2);
        let xs: Vec<(usize, i8, f64)> = (x0..=x1).map(|o| axis(0, o)).collect();
        for oz in z0..=z1 {
            let (bz, kz, gz) = axis(2, oz);
            if gz > lim2 {
                continue;
            }
            for oy in y0..=y1 {
                let (by, ky, gy) = axis(1, oy);
                if gy + gz > lim2 {
                    continue;
                }
                let on_shell_yz = oy.abs().max(oz.abs()) == r;
                for (ix, ox) in (x0..=x1).enumerate() {
                    // only the blocks of Chebyshev shell r
                    if !on_shell_yz && ox.abs() != r {
                        continue;
                    }
                    let (bx, kx, gx) = xs[ix];
                    if gx + gy + gz > lim2 {
                        continue;
                    }
                    let shift = [kx, ky, kz];
                    let f = (bz * self.dims[1] + by) * self.dims[0] + bx;
                    let off = [
                        kx as f64 * frame.period[0],
                        ky as f64 * frame.period[1],
                        kz as f64 * frame.period[2],
                    ];
                    for at in self.start[f] as usize..self.start[f + 1] as usize {
                        let j = self.idx[at];
                        if j as usize == i && shift == [0; 3] {
                            continue;
                        }
                        let p = self.pts[at];
                        let dx = (p[0] + off[0]) - s[0];
                        let dy = (p[1] + off[1]) - s[1];
                        let dz = (p[2] + off[2]) - s[2];
                        let dd = dx * dx + dy * dy + dz * dz;
                        if dd <= lim2 {
                            cand.push((dd, j, shift));
                        }
                    }
                }
            }
        }
    }
}
