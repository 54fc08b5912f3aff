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
/// Per-axis tables of a shell up to this many offsets live on the stack.
const AXIS_STACK: usize = 8;
/// Unit roundoff.
const U: f64 = crate::geometry::U;
/// Floor of the squared search limit: below 2^-1000 the rounding of squared distances is
/// no longer relative (gradual underflow), so the search never stops closer than that.
const LIM2_FLOOR: f64 = 9.332636185032189e-302;

/// Seeds bucketed by block (CSR layout), with their coordinates copied in block order.
///
/// The block table covers a window of the `dims` blocks: per axis the `wlen` blocks from
/// `wlo` on (wrapping past the last block), the whole grid unless [`Grid::windowed`] (the
/// distributed mode's rank grid: its held blocks only). On an axis the window does not cover,
/// the table has one more layer, never filled, that every block outside the window maps to:
/// outside blocks read as empty, at the cost of a table look-up like any other.
#[derive(Debug, Clone)]
pub struct Grid {
    pub dims: [usize; 3],
    pub block: [f64; 3],
    lo: [f64; 3],
    wlo: [usize; 3],
    wlen: [usize; 3],
    /// The table's extent per axis: `wlen`, plus the empty layer where `wlen < dims`.
    wdim: [usize; 3],
    start: Vec<u32>,
    idx: Vec<u32>,
    pts: Vec<[f64; 3]>,
}

/// A candidate neighbour: key, seed index, periodic shift. The key is a squared distance
/// with `key (1 - 8u) <= D^2` for the exact distance D of the (image) seed: a rigorous lower
/// bound up to that factor, which the search limit absorbs (docs/exactness.md).
pub type Candidate = (f64, u32, [i8; 3]);

/// The search limit on keys for a cell whose rigorous radius bound is `rb`: a candidate whose
/// key exceeds it is at an exact distance D with D^2 >= key (1 - 8u) > 4 rb^2, so D > 2 rb and
/// its bisector cannot cut the cell. Never NaN (an unbounded or NaN radius gives +inf).
#[inline]
fn search_limit(rb: f64) -> f64 {
    let l = 4.0 * rb * rb * (1.0 + 16.0 * U);
    if l.is_nan() {
        f64::INFINITY
    } else {
        l.max(LIM2_FLOOR)
    }
}

/// Absolute error bound of a coordinate difference or block edge computed in the grid on axis
/// `c` for periodic shift `k`: 4u (A + (|k| + 2) L) with A = max(|lo|, |hi|) and L the side.
#[inline]
fn pad(a: f64, l: f64, k: i64) -> f64 {
    4.0 * U * (a + (k.unsigned_abs() as f64 + 2.0) * l)
}

/// Block coordinates of point `p` in the grid of `dims` blocks of edges `block` from `lo`
/// (clamped into the grid).
#[inline]
fn block_in(lo: [f64; 3], block: [f64; 3], dims: [usize; 3], p: &[f64; 3]) -> [usize; 3] {
    let mut b = [0; 3];
    for c in 0..3 {
        let t = ((p[c] - lo[c]) / block[c]).floor();
        b[c] = if t < 0.0 {
            0
        } else {
            (t as usize).min(dims[c] - 1)
        };
    }
    b
}

/// The per-axis values of the offsets `lo..=hi` of a shell: in `stack` when they fit, else in
/// `heap`.
#[inline(always)]
fn axis_table<'b, T: Copy>(
    lo: i64,
    hi: i64,
    f: impl Fn(i64) -> T,
    stack: &'b mut [T; AXIS_STACK],
    heap: &'b mut Vec<T>,
) -> &'b [T] {
    let n = (hi - lo + 1) as usize;
    if n <= AXIS_STACK {
        for (k, o) in (lo..=hi).enumerate() {
            stack[k] = f(o);
        }
        &stack[..n]
    } else {
        heap.extend((lo..=hi).map(f));
        heap
    }
}

impl Grid {
    /// Buckets `seeds` into about `n / SEEDS_PER_BLOCK` blocks shaped like the box.
    pub fn new(domain: &Domain, seeds: &[[f64; 3]]) -> Grid {
        Grid::with_dims(domain, seeds, Grid::dims_for(domain, seeds.len()))
    }

    /// The block index only (`start`, `idx`, no copy of the points): all that the duplicate
    /// check needs, at 4 bytes per seed plus the blocks, so validating a seed set before the
    /// engine runs never holds a second copy of the points.
    pub(crate) fn index(domain: &Domain, seeds: &[[f64; 3]]) -> Grid {
        Grid::index_with_dims(domain, seeds, Grid::dims_for(domain, seeds.len()))
    }

    /// Buckets `seeds` into the given blocks (the geometry depends on `domain` and `dims`
    /// only; within a block seeds keep their index order).
    pub fn with_dims(domain: &Domain, seeds: &[[f64; 3]], dims: [usize; 3]) -> Grid {
        let mut g = Grid::index_with_dims(domain, seeds, dims);
        g.fill_points(seeds);
        g
    }

    /// As [`Grid::with_dims`], with the block table restricted to a window: per axis the
    /// blocks `lo[c]`, `lo[c] + 1`, ... (`len[c]` of them, wrapping modulo `dims[c]`; `len[c]`
    /// at least `dims[c]` is the whole axis). The geometry (block edges, the block of a point,
    /// the search order) is that of the whole grid; blocks outside the window are empty. Every
    /// seed must lie in the window (an internal error otherwise). The search of a cell reads
    /// exactly what the whole grid of the same seeds gives it, so a cell is bit-identical to
    /// the one the whole grid computes.
    pub fn windowed(
        domain: &Domain,
        seeds: &[[f64; 3]],
        dims: [usize; 3],
        lo: [usize; 3],
        len: [usize; 3],
    ) -> crate::error::Result<Grid> {
        let mut wlo = [0; 3];
        let mut wlen = dims;
        for c in 0..3 {
            if len[c] < dims[c] {
                wlo[c] = lo[c] % dims[c];
                wlen[c] = len[c];
            }
        }
        let block = Grid::edges(domain, dims);
        let outside = seeds.iter().find(|p| {
            let l = Self::local(wlo, wlen, dims, block_in(domain.lo, block, dims, p));
            (0..3).any(|c| l[c] == wlen[c])
        });
        if let Some(p) = outside {
            return Err(crate::error::Error::Internal(format!(
                "seed {p:?} outside the grid's window"
            )));
        }
        let mut g = Grid::index_in(domain, seeds, dims, wlo, wlen);
        g.fill_points(seeds);
        Ok(g)
    }

    /// The block counts per axis that [`Grid::new`] uses for `n` seeds in `domain`.
    pub fn dims_for(domain: &Domain, n: usize) -> [usize; 3] {
        let side = domain.side();
        let vol = side[0] * side[1] * side[2];
        let target = (n as f64 / SEEDS_PER_BLOCK).max(1.0);
        let mut edge = (vol / target).cbrt();
        let mut dims = [1usize; 3];
        // At most 4 target + 64 blocks, whatever the box's shape (an elongated box could ask
        // for 2^20 blocks on two axes): the edge grows until the count fits.
        let cap = 4.0 * target + 64.0;
        loop {
            for c in 0..3 {
                let d = side[c] / edge;
                dims[c] = if d.is_finite() {
                    (d.round() as usize).clamp(1, 1 << 20)
                } else {
                    1
                };
            }
            if (dims[0] as f64) * (dims[1] as f64) * (dims[2] as f64) <= cap || !edge.is_finite() {
                break;
            }
            edge *= 1.25;
        }
        dims
    }

    /// The block index for the given blocks, without the copy of the points.
    fn index_with_dims(domain: &Domain, seeds: &[[f64; 3]], dims: [usize; 3]) -> Grid {
        Grid::index_in(domain, seeds, dims, [0; 3], dims)
    }

    /// The block edges of `dims` blocks over `domain`.
    fn edges(domain: &Domain, dims: [usize; 3]) -> [f64; 3] {
        let side = domain.side();
        let mut block = [0.0; 3];
        for c in 0..3 {
            block[c] = side[c] / dims[c] as f64;
        }
        block
    }

    /// The table coordinates of block `b` (in [0, dims)): its offset in the window from
    /// `wlo` (wrapping), or `wlen` (the empty layer) outside the window.
    #[inline]
    fn local(wlo: [usize; 3], wlen: [usize; 3], dims: [usize; 3], b: [usize; 3]) -> [usize; 3] {
        [0, 1, 2].map(|c| Self::local_axis(wlo[c], wlen[c], dims[c], b[c]))
    }

    #[inline]
    fn local_axis(wlo: usize, wlen: usize, dims: usize, b: usize) -> usize {
        let l = if b >= wlo { b - wlo } else { b + dims - wlo };
        if l < wlen { l } else { wlen }
    }

    /// The block index for the given blocks and window, without the copy of the points.
    fn index_in(
        domain: &Domain,
        seeds: &[[f64; 3]],
        dims: [usize; 3],
        wlo: [usize; 3],
        wlen: [usize; 3],
    ) -> Grid {
        let block = Grid::edges(domain, dims);
        let wdim = [0, 1, 2].map(|c| {
            if wlen[c] < dims[c] {
                wlen[c] + 1
            } else {
                dims[c]
            }
        });
        let nb = wdim[0] * wdim[1] * wdim[2];
        let mut g = Grid {
            dims,
            block,
            lo: domain.lo,
            wlo,
            wlen,
            wdim,
            start: vec![0; nb + 1],
            idx: vec![0; seeds.len()],
            pts: Vec::new(),
        };
        // u32 block numbers: at most 4 target + 64 blocks, far below 2^32 for the supported
        // seed counts (`check_seed_count`)
        let keys: Vec<u32> = seeds.iter().map(|p| g.flat(g.block_of(p)) as u32).collect();
        for &k in &keys {
            g.start[k as usize + 1] += 1;
        }
        for b in 0..nb {
            g.start[b + 1] += g.start[b];
        }
        let mut fill = g.start.clone();
        for (i, &k) in keys.iter().enumerate() {
            let at = &mut fill[k as usize];
            g.idx[*at as usize] = i as u32;
            *at += 1;
        }
        g
    }

    /// Copies the points into block order (the search reads them there, cache-friendly).
    pub(crate) fn fill_points(&mut self, seeds: &[[f64; 3]]) {
        self.pts = self.idx.iter().map(|&i| seeds[i as usize]).collect();
    }

    /// The duplicate seeds with the smallest index, as (i, j) with i < j the two smallest
    /// indices of that point, or `None`. Equal points fall in the same block (the block index is
    /// a function of the coordinates), so each block's seeds are sorted by coordinates and
    /// compared with their successor: O(n log k) for blocks of k seeds.
    pub fn duplicate(&self, seeds: &[[f64; 3]]) -> Option<(u32, u32)> {
        let mut best: Option<(u32, u32)> = None;
        let mut at: Vec<usize> = Vec::new();
        for b in 0..self.start.len() - 1 {
            let (lo, hi) = (self.start[b] as usize, self.start[b + 1] as usize);
            if hi - lo < 2 {
                continue;
            }
            at.clear();
            at.extend(lo..hi);
            let idx = &self.idx;
            // `+ 0.0` maps -0.0 to +0.0, so the order agrees with `==` (which the check uses):
            // equal points are adjacent whatever the signs of their zeros.
            let key = |k: usize| seeds[idx[k] as usize].map(|x| x + 0.0);
            at.sort_unstable_by(|&a, &b| {
                let (p, q) = (key(a), key(b));
                p[0].total_cmp(&q[0])
                    .then(p[1].total_cmp(&q[1]))
                    .then(p[2].total_cmp(&q[2]))
                    .then(idx[a].cmp(&idx[b]))
            });
            for w in at.windows(2) {
                if seeds[idx[w[0]] as usize] == seeds[idx[w[1]] as usize] {
                    let pair = (idx[w[0]], idx[w[1]]);
                    if best.is_none_or(|b| pair < b) {
                        best = Some(pair);
                    }
                }
            }
        }
        best
    }

    /// Block coordinates of a point (clamped into the grid).
    pub fn block_of(&self, p: &[f64; 3]) -> [usize; 3] {
        block_in(self.lo, self.block, self.dims, p)
    }

    /// The table index of block `b` (in [0, dims)): the empty layer's outside the window.
    fn flat(&self, b: [usize; 3]) -> usize {
        let l = Self::local(self.wlo, self.wlen, self.dims, b);
        (l[2] * self.wdim[1] + l[1]) * self.wdim[0] + l[0]
    }

    /// The number of seeds bucketed in block `b` (block coordinates in [0, dims)).
    pub fn block_len(&self, b: [usize; 3]) -> usize {
        let f = self.flat(b);
        (self.start[f + 1] - self.start[f]) as usize
    }

    /// The seed ids of block `b` (block coordinates in [0, dims)), in grid order.
    pub(crate) fn block_seeds(&self, b: [usize; 3]) -> &[u32] {
        let f = self.flat(b);
        &self.idx[self.start[f] as usize..self.start[f + 1] as usize]
    }

    /// Seed ids in block order (the order in which cells are computed; for a windowed grid,
    /// the window's order).
    pub fn order(&self) -> &[u32] {
        &self.idx
    }

    /// The seed ids in grid order ([`Grid::order`]), the rest of the grid freed.
    pub(crate) fn into_order(self) -> Vec<u32> {
        self.idx
    }

    /// Memory held by the grid, in bytes.
    pub fn bytes(&self) -> usize {
        self.start.len() * 4 + self.idx.len() * 4 + self.pts.len() * 24
    }

    /// Builds the Voronoi cell of seed `i` into `cell`, clipping by neighbours nearest-first.
    /// Returns the number of clips attempted.
    ///
    /// Every stopping decision is rigorous (docs/exactness.md, "Neighbour search"): the radius
    /// is the cell's [`ConvexCell::radius_bound`] capped by the farthest point of the box the
    /// cell starts from, candidate keys and block gaps are lower bounds of exact distances.
    pub fn build_cell(
        &self,
        domain: &Domain,
        frame: &Frame,
        i: usize,
        cell: &mut ConvexCell,
        cand: &mut Vec<Candidate>,
    ) -> usize {
        self.build_cell_traced(domain, frame, i, cell, cand, &mut 0)
    }

    /// As [`Grid::build_cell`], also setting `last_shell` to the largest Chebyshev shell
    /// (around the seed's block) whose blocks were searched: the cell depends on the seeds of
    /// those blocks only (the distributed mode certifies a cell with it).
    pub fn build_cell_traced(
        &self,
        domain: &Domain,
        frame: &Frame,
        i: usize,
        cell: &mut ConvexCell,
        cand: &mut Vec<Candidate>,
        last_shell: &mut i64,
    ) -> usize {
        let s = frame.seeds[i];
        let ext = frame.extent();
        // The exact cell lies in the starting box: the walls, or (periodic) the half-periods
        // around the seed; no vertex is farther than its farthest corner.
        let box_r = if domain.periodic {
            0.5 * (0..3)
                .map(|c| frame.period[c] * frame.period[c])
                .sum::<f64>()
                .sqrt()
        } else {
            (0..3)
                .map(|c| {
                    let d = (s[c] - domain.lo[c]).abs().max((domain.hi[c] - s[c]).abs());
                    d * d
                })
                .sum::<f64>()
                .sqrt()
        } * (1.0 + 8.0 * U);
        let radius =
            |cell: &mut ConvexCell| -> f64 { search_limit(cell.radius_bound().min(box_r)) };
        if domain.periodic {
            cell.reset_periodic(frame, i);
        } else {
            cell.reset_walled(frame, i);
        }
        let home = self.block_of(&s);
        let mut clips = 0;
        let reach = (0..3)
            .map(|c| home[c].max(self.dims[c] - 1 - home[c]))
            .max()
            .unwrap_or(0) as i64;
        let mut r: i64 = 0;
        loop {
            let lim2 = radius(cell);
            if r >= 2 {
                // Every block of shell r is at offset |o| = r on some axis c, so at an exact
                // distance of at least (r - 1) block_c minus the rounding of block edges.
                let mut gap = f64::INFINITY;
                for c in 0..3 {
                    let g = (r - 1) as f64 * self.block[c] * (1.0 - 2.0 * U)
                        - pad(ext[c], frame.period[c], r + 1);
                    gap = gap.min(g);
                }
                if gap > 0.0 && gap * gap * (1.0 - 4.0 * U) > lim2 {
                    break;
                }
            }
            if !domain.periodic && r > reach {
                break;
            }
            let (r_lo, r_hi) = if r == 0 { (0, 1) } else { (r, r) };
            *last_shell = r_hi;
            cand.clear();
            for shell in r_lo..=r_hi {
                // a windowed table maps blocks to the window (`WINDOW`: the whole grid's
                // search is compiled without the mapping)
                if self.wlen == self.dims {
                    self.gather_shell::<false>(domain, frame, i, home, shell, lim2, cand);
                } else {
                    self.gather_shell::<true>(domain, frame, i, home, shell, lim2, cand);
                }
            }
            // Nearest first. The gather order is deterministic, so is the order of equal keys
            // (keys are non-negative, so their bit patterns order like the values). Large
            // batches are split: the nearest FIRST are selected and sorted, clipped, and the
            // rest is filtered by the (much smaller) new radius before it is sorted.
            let key = |c: &Candidate| c.0.to_bits();
            let mut from = 0;
            if cand.len() > 2 * FIRST {
                cand.select_nth_unstable_by_key(FIRST, key);
                cand[..FIRST].sort_unstable_by_key(key);
                clips += Self::clip_sorted(cell, frame, &cand[..FIRST], &radius);
                let lim2 = radius(cell);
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
            clips += Self::clip_sorted(cell, frame, &cand[from..], &radius);
            r = r_hi + 1;
        }
        clips
    }

    /// Clips by sorted candidates until the next one is beyond the security radius (keys are
    /// sorted, so every later one is beyond it too).
    fn clip_sorted(
        cell: &mut ConvexCell,
        frame: &Frame,
        cand: &[Candidate],
        radius: &impl Fn(&mut ConvexCell) -> f64,
    ) -> usize {
        let mut clips = 0;
        for &(key, j, shift) in cand {
            if key > radius(cell) {
                break;
            }
            cell.clip(frame, PlaneId::Bisector { j, shift });
            clips += 1;
        }
        clips
    }

    /// One axis entry of a shell's tables (see `gather_shell`): for offset `o` on axis `c`
    /// from the home block, the block's table coordinate, the periodic shift, the squared gap
    /// from the seed, the image coordinate's error and the shift kL.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn axis_entry<const WINDOW: bool>(
        &self,
        frame: &Frame,
        s: &[f64; 3],
        ext: &[f64; 3],
        home: [usize; 3],
        dims: [i64; 3],
        c: usize,
        o: i64,
    ) -> (usize, i8, f64, f64, f64) {
        let t = home[c] as i64 + o;
        // the shift, and the block's table coordinate: its offset in the window from wlo
        // (wrapped), or the empty layer wlen outside (`local_axis`, in one step)
        let k = t.div_euclid(dims[c]);
        let b = if WINDOW {
            let b = (t - self.wlo[c] as i64).rem_euclid(dims[c]) as usize;
            if b < self.wlen[c] { b } else { self.wlen[c] }
        } else {
            t.rem_euclid(dims[c]) as usize
        };
        let lo = self.lo[c] + t as f64 * self.block[c];
        let hi = lo + self.block[c];
        let e = pad(ext[c], frame.period[c], k);
        let g = if s[c] < lo {
            (lo - s[c] - e) * (1.0 - 3.0 * U)
        } else if s[c] > hi {
            (s[c] - hi - e) * (1.0 - 3.0 * U)
        } else {
            0.0
        };
        let g = if g > 0.0 { g } else { 0.0 };
        // the absolute error of a shifted image coordinate on this axis (0 unshifted)
        let es = if k == 0 { 0.0 } else { e };
        match i8::try_from(k) {
            Ok(k) => (
                b,
                k,
                g * g * (1.0 - 2.0 * U),
                es,
                k as f64 * frame.period[c],
            ),
            Err(_) => (b, 0, f64::INFINITY, 0.0, 0.0),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn gather_shell<const WINDOW: bool>(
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
        // the (shifted) block (a lower bound of the exact one), the image coordinate's error
        // and the shift kL; the gap is a lower bound of the exact one (block edges and the seed are
        // rounded: `pad`). Computed once per axis, so whole planes and rows of blocks beyond
        // the search radius are skipped without visiting them. A shift outside the i8 range
        // cannot be within reach (docs/exactness.md) and is skipped as infinitely far.
        let ext = frame.extent();
        let axis = |c: usize, o: i64| self.axis_entry::<WINDOW>(frame, &s, &ext, home, dims, c, o);
        let (x0, x1) = range(0);
        let (y0, y1) = range(1);
        let (z0, z1) = range(2);
        // The three axes once per shell (on the stack for the usual few offsets: no
        // allocation), so a block costs table look-ups only.
        let mut stack = [[(0usize, 0i8, 0.0f64, 0.0f64, 0.0f64); AXIS_STACK]; 3];
        let mut heap: [Vec<(usize, i8, f64, f64, f64)>; 3] = Default::default();
        let [sx, sy, sz] = &mut stack;
        let [hx, hy, hz] = &mut heap;
        let xs = axis_table(x0, x1, |o| axis(0, o), sx, hx);
        let ys = axis_table(y0, y1, |o| axis(1, o), sy, hy);
        let zs = axis_table(z0, z1, |o| axis(2, o), sz, hz);
        let nx = xs.len();
        for (iz, oz) in (z0..=z1).enumerate() {
            let (bz, kz, gz, ez, lz) = zs[iz];
            if gz > lim2 {
                continue;
            }
            for (iy, oy) in (y0..=y1).enumerate() {
                let (by, ky, gy, ey, ly) = ys[iy];
                if gy + gz > lim2 {
                    continue;
                }
                // only the blocks of Chebyshev shell r, in ascending x: all of the row when
                // it lies on the shell's y or z face, else its two ends x = -r and x = r
                let (first, step, count) = if oy.abs().max(oz.abs()) == r {
                    (0, 1, nx)
                } else {
                    match (x0 == -r, x1 == r && r != 0) {
                        (true, true) => (0, nx - 1, 2),
                        (true, false) => (0, 1, 1),
                        (false, true) => (nx - 1, 1, 1),
                        (false, false) => (0, 1, 0),
                    }
                };
                for k in 0..count {
                    let (bx, kx, gx, ex, lx) = xs[first + k * step];
                    if (gx + gy + gz) * (1.0 - 4.0 * U) > lim2 {
                        continue;
                    }
                    let shift = [kx, ky, kz];
                    let f = (bz * self.wdim[1] + by) * self.wdim[0] + bx;
                    let off = [lx, ly, lz];
                    // Unshifted: each difference is rounded once, so D^2 >= dd (1 - 5u).
                    // Shifted: the image coordinate carries an absolute error (pad), so the
                    // key is the square of a lower bound of D.
                    let e_shift = ex + ey + ez;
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
                        let key = if e_shift == 0.0 {
                            dd
                        } else {
                            let d = dd.sqrt() * (1.0 - 5.0 * U) - e_shift;
                            if d > 0.0 { d * d } else { 0.0 }
                        };
                        if key <= lim2 {
                            cand.push((key, j, shift));
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_validation_index_holds_no_copy_of_the_points() {
        // The duplicate check runs on the block index alone (4 bytes per seed plus the block
        // table); the points are copied into block order only for the search, and then equal
        // the seeds in `order()`.
        let d = Domain::cube(1.0, true).unwrap();
        let seeds = crate::seeds::poisson(1000, &d, 3);
        let index = Grid::index(&d, &seeds);
        let blocks = index.start.len();
        assert_eq!(index.bytes(), blocks * 4 + seeds.len() * 4);
        assert_eq!(index.duplicate(&seeds), None);
        let full = Grid::new(&d, &seeds);
        assert_eq!(full.bytes(), index.bytes() + seeds.len() * 24);
        assert_eq!(full.order(), index.order());
        for (k, &i) in full.order().iter().enumerate() {
            assert_eq!(full.pts[k], seeds[i as usize]);
        }
        // a duplicate (the smallest pair of indices of a repeated point) is found by the index
        let mut dup = seeds.clone();
        dup[700] = dup[12];
        dup[900] = dup[12];
        assert_eq!(Grid::index(&d, &dup).duplicate(&dup), Some((12, 700)));
    }

    #[test]
    fn a_windowed_grid_computes_the_cells_of_the_whole_grid() {
        // The seeds of a window of blocks (wrapping past the last block when periodic), in a
        // grid of the dims of 6,000 seeds: every cell (record, faces, last shell) computed
        // with the windowed table equals the one computed with the whole table of the same
        // seeds, bit for bit (the outside blocks are empty in both), and the windowed table
        // holds the window's blocks only (plus the empty layer of each partial axis).
        for periodic in [false, true] {
            let d = Domain::cube(1.0, periodic).unwrap();
            let all = crate::seeds::poisson(6000, &d, 11);
            let dims = Grid::dims_for(&d, all.len());
            let geometry = Grid::with_dims(&d, &[], dims);
            // walled: blocks 3..3+9 on x, the whole y axis, 0..7 on z; periodic: x wraps
            let (lo, len) = if periodic {
                ([dims[0] - 3, 0, 2], [9, dims[1], 7])
            } else {
                ([3, 0, 0], [9, dims[1], 7])
            };
            let inside = |b: [usize; 3]| {
                (0..3).all(|c| (b[c] + dims[c] - lo[c]) % dims[c] < len[c].min(dims[c]))
            };
            let seeds: Vec<[f64; 3]> = all
                .iter()
                .copied()
                .filter(|p| inside(geometry.block_of(p)))
                .collect();
            assert!(seeds.len() > 300 && seeds.len() < 3000, "{}", seeds.len());
            let whole = Grid::with_dims(&d, &seeds, dims);
            let window = Grid::windowed(&d, &seeds, dims, lo, len).unwrap();
            let ids: Vec<u32> = (0..seeds.len() as u32).collect();
            let a = crate::tessellate::subset::compute(&d, &seeds, &whole, &ids, true);
            let b = crate::tessellate::subset::compute(&d, &seeds, &window, &ids, true);
            assert!(a == b, "periodic {periodic}: the windowed cells differ");
            let table = (len[0] + 1) * dims[1] * (len[2] + 1) + 1;
            assert_eq!(window.bytes(), table * 4 + seeds.len() * 28);
            assert_eq!(
                whole.bytes(),
                (dims[0] * dims[1] * dims[2] + 1) * 4 + seeds.len() * 28
            );
            // a seed outside the window is refused
            let out = all.iter().find(|p| !inside(geometry.block_of(p))).unwrap();
            assert!(Grid::windowed(&d, &[*out], dims, lo, len).is_err());
        }
    }
}
