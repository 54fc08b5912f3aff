//! The linked-cell grid of the pair counters (cell geometry, neighbour offsets, periodic
//! images) and the points sorted by cell in structure-of-arrays form.

use super::kernel::LANES;
use super::pairs::{Boundary, Bounds, Sample};
use rayon::prelude::*;

/// Automatic refine of the 1D counter: the largest refine in 1..=4 with at least this many
/// points per occupied cell. The ranged kernel pays a fixed cost per (point, cell) pair, so fuller
/// cells win: on the bench's 40-bin workload refine 3 (182 points per cell) beat refine 4 (62)
/// by 1.2-1.4x.
pub(super) const MIN_PER_CELL: f64 = 100.0;
/// The same for the 2D counter, which evaluates every pair of the cells it visits: finer
/// cells win earlier (DDrppi and DDsmu benches: refine 2 at 7.8 points per cell beat refine 1
/// and refine 3).
pub(super) const MIN_PER_CELL_2D: f64 = 5.0;

/// The linked-cell grid: cell geometry and neighbour offsets.
pub(super) struct Grid {
    lo: [f64; 3],
    inv: [f64; 3],
    pub(super) nc: [usize; 3],
    pub(super) periodic: Option<f64>,
    /// Offsets (dx, dy, dz) within reach; `half` keeps those lexicographically > 0.
    pub(super) full: Vec<[i64; 3]>,
    pub(super) half: Vec<[i64; 3]>,
    /// Periodic grid too small for distinct images (nc < 2 reach + 1 on some axis): neighbour
    /// cells are deduplicated and separations use the minimum image directly.
    pub(super) wrapped: bool,
}

impl Grid {
    /// The grid of the point sets `points`, whose joined per-axis bounds are `bounds` (from
    /// `Sample::check`).
    pub(super) fn new(
        points: &[&[[f64; 3]]],
        bounds: Bounds,
        rmax: f64,
        refine: usize,
        boundary: Boundary,
        min_per_cell: f64,
    ) -> Grid {
        let n: usize = points.iter().map(|p| p.len()).sum();
        let (lo, hi) = match boundary {
            Boundary::Periodic(l) => ([0.0; 3], [l; 3]),
            // (the bounds come from the check's pass over the points: the grid's own parallel
            // scan for them was one more pass and one more fork-join of the set-up)
            Boundary::Walled if n == 0 => ([0.0; 3], [1.0; 3]),
            Boundary::Walled => bounds,
        };
        if refine > 0 {
            Grid::build(lo, hi, n, rmax, refine, boundary)
        } else {
            // Points per occupied cell: the same as per cell for points filling a volume, far
            // more for points on a surface (directions on the sphere: angular counts). A grid
            // passes when occupied <= n / min_per_cell: at once when it has no more cells than
            // that, and otherwise the scan stops at the first occupied cell too many (the
            // sequential set-up of the short-range count was 5 ms of its 23 ms, most of it
            // here: the full scan of three failing grids).
            let limit = (n as f64 / min_per_cell).floor() as usize;
            let passes = |g: &Grid| {
                if n == 0 {
                    return false;
                }
                if g.ncells() <= limit {
                    return true;
                }
                let mut used = vec![false; g.ncells()];
                let mut occupied = 0usize;
                for p in points.iter().flat_map(|s| s.iter()) {
                    let c = g.index(g.cell3(*p));
                    occupied += usize::from(!used[c]);
                    used[c] = true;
                    if occupied > limit {
                        return false;
                    }
                }
                true
            };
            let mut chosen = None;
            for r in (1..=4usize).rev() {
                let g = Grid::build(lo, hi, n, rmax, r, boundary);
                if r == 1 || passes(&g) {
                    chosen = Some((r, g));
                    break;
                }
            }
            let Some((r0, g)) = chosen else {
                unreachable!("refine 1 is always chosen when no finer grid passes")
            };
            if g.wrapped {
                // A periodic grid too coarse for distinct images (e.g. 4 cells of 125 for
                // r_max 200 in a box of 500) takes the slow minimum-image path: a finer
                // automatic grid avoids it when one exists (7 cells of 71.4 reach 200 in 3).
                for r in r0 + 1..=8 {
                    let h = Grid::build(lo, hi, n, rmax, r, boundary);
                    if !h.wrapped {
                        return h;
                    }
                }
            }
            g
        }
    }

    pub(super) fn build(
        lo: [f64; 3],
        hi: [f64; 3],
        n: usize,
        rmax: f64,
        refine: usize,
        boundary: Boundary,
    ) -> Grid {
        // Target width slightly above r_max/refine so that `refine` cells always reach r_max
        // despite rounding in the cell assignment; at most ~2 cells per point (memory O(N)).
        let mut target = rmax * (1.0 + 1e-9) / refine as f64;
        let ext: Vec<f64> = (0..3).map(|d| (hi[d] - lo[d]).max(0.0)).collect();
        let cells_for = |t: f64| -> f64 {
            ext.iter()
                .map(|e| (e / t).floor().max(1.0))
                .product::<f64>()
        };
        let cap = (2 * n).max(1) as f64;
        while cells_for(target) > cap {
            target *= 1.25;
        }
        let mut nc = [1usize; 3];
        let mut inv = [0.0; 3];
        let mut reach = [0i64; 3];
        for d in 0..3 {
            nc[d] = ((ext[d] / target).floor() as usize).max(1);
            let w = ext[d] / nc[d] as f64;
            inv[d] = if w > 0.0 { 1.0 / w } else { 0.0 };
            reach[d] = if w > 0.0 {
                ((rmax * (1.0 + 1e-9)) / w).ceil() as i64
            } else {
                0
            };
            if boundary == Boundary::Walled {
                reach[d] = reach[d].min(nc[d] as i64 - 1);
            }
        }
        // Offsets whose cells can hold a pair closer than r_max: the gap between closed cells
        // |o|-1 widths apart (a small margin covers rounding in the cell assignment).
        let widths: Vec<f64> = (0..3)
            .map(|d| if inv[d] > 0.0 { 1.0 / inv[d] } else { 0.0 })
            .collect();
        let r2m = (rmax * (1.0 + 1e-6)).powi(2);
        let mut full = Vec::new();
        for dx in -reach[0]..=reach[0] {
            for dy in -reach[1]..=reach[1] {
                for dz in -reach[2]..=reach[2] {
                    let o = [dx, dy, dz];
                    let gap2: f64 = (0..3)
                        .map(|d| ((o[d].abs() - 1).max(0) as f64 * widths[d]).powi(2))
                        .sum();
                    if gap2 < r2m {
                        full.push(o);
                    }
                }
            }
        }
        let half = full.iter().copied().filter(|o| *o > [0, 0, 0]).collect();
        let wrapped =
            boundary != Boundary::Walled && (0..3).any(|d| (nc[d] as i64) < 2 * reach[d] + 1);
        Grid {
            lo,
            inv,
            nc,
            periodic: match boundary {
                Boundary::Periodic(l) => Some(l),
                Boundary::Walled => None,
            },
            full,
            half,
            wrapped,
        }
    }

    /// Distinct neighbour cells of `c` (wrapped mode), sorted.
    pub(super) fn distinct_neighbours(&self, c: [usize; 3]) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .full
            .iter()
            .filter_map(|&o| self.neighbour(c, o).map(|(j, _)| j))
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    pub(super) fn ncells(&self) -> usize {
        self.nc[0] * self.nc[1] * self.nc[2]
    }

    pub(super) fn cell3(&self, p: [f64; 3]) -> [usize; 3] {
        let mut c = [0usize; 3];
        for d in 0..3 {
            let f = (p[d] - self.lo[d]) * self.inv[d];
            c[d] = (f.max(0.0) as usize).min(self.nc[d] - 1);
        }
        c
    }

    pub(super) fn index(&self, c: [usize; 3]) -> usize {
        (c[0] * self.nc[1] + c[1]) * self.nc[2] + c[2]
    }

    /// The neighbour cell of `c` at offset `o` and its periodic shift, or `None` off the grid.
    #[inline(always)]
    pub(super) fn neighbour(&self, c: [usize; 3], o: [i64; 3]) -> Option<(usize, [f64; 3])> {
        let mut j = [0usize; 3];
        let mut s = [0.0; 3];
        for d in 0..3 {
            let n = self.nc[d] as i64;
            let mut v = c[d] as i64 + o[d];
            match self.periodic {
                None => {
                    if v < 0 || v >= n {
                        return None;
                    }
                }
                Some(l) => {
                    // v may be several boxes away when nc < 2 reach + 1: each image once.
                    // The common cases by comparison, the same k (an integer division per
                    // axis and offset cost 5% of the instructions of the short-range periodic
                    // count: 234e6 -> 222e6, callgrind).
                    let k = if v >= 0 && v < n {
                        0
                    } else if v < 0 && v >= -n {
                        -1
                    } else if v >= n && v < 2 * n {
                        1
                    } else {
                        v.div_euclid(n)
                    };
                    v -= k * n;
                    s[d] = k as f64 * l;
                }
            }
            j[d] = v as usize;
        }
        Some((self.index(j), s))
    }
}

/// Points per block of the parallel counting sort (fixed: the blocks do not depend on the
/// thread count, and neither does the result).
const SORT_BLOCK: usize = 1 << 14;
/// Cell ranges of its parallel prefix sum.
const SORT_RANGES: usize = 64;

/// The integer type of the sort's point indices and per-block histograms: `u32` whenever
/// every index and count fits (fewer than 2^31 points, hence at most 2^32 cells), `usize`
/// otherwise. Half the bytes of `usize`: on the short-range count (62,563 points, 29,791 cells)
/// the cell indices, the order and the four block histograms were 1.95 MB of fresh pages.
pub(super) trait Index:
    Copy + Send + Sync + Default + std::ops::AddAssign + 'static
{
    fn of(i: usize) -> Self;
    fn at(self) -> usize;
    /// A spare buffer of this type taken from `v` (only `u32` buffers are kept).
    fn take(v: &mut Vec<u32>) -> Vec<Self>;
    /// Returns a buffer to `v` for a later count.
    fn keep(b: Vec<Self>, v: &mut Vec<u32>);
}
impl Index for u32 {
    #[inline(always)]
    fn of(i: usize) -> Self {
        i as u32
    }
    #[inline(always)]
    fn at(self) -> usize {
        self as usize
    }
    fn take(v: &mut Vec<u32>) -> Vec<u32> {
        std::mem::take(v)
    }
    fn keep(b: Vec<u32>, v: &mut Vec<u32>) {
        *v = b;
    }
}
impl Index for usize {
    #[inline(always)]
    fn of(i: usize) -> Self {
        i
    }
    #[inline(always)]
    fn at(self) -> usize {
        self
    }
    fn take(_: &mut Vec<u32>) -> Vec<usize> {
        Vec::new()
    }
    fn keep(_: Vec<usize>, _: &mut Vec<u32>) {}
}

/// A raw pointer that tasks share, each writing entries no other task writes.
#[derive(Clone, Copy)]
struct Shared<T>(*mut T);
// SAFETY: used only by `counting_sort`, whose tasks write disjoint entries.
unsafe impl<T> Send for Shared<T> {}
unsafe impl<T> Sync for Shared<T> {}

/// The stable counting sort of the points 0..n by cell (`cell(i) < nc`): `start` (nc + 1
/// entries, cell c owning `order[start[c]..start[c + 1]]`) and `order` (point indices by
/// cell, then by index), the same as the sequential sort. In parallel over fixed blocks of
/// points: each block's cell indices and cell histogram (one pass: the cell indices were a
/// parallel phase of their own) and its point count in each range of cells, then each (cell,
/// block) slot from a prefix sum over cells then blocks (in parallel over the ranges, from
/// their totals), then each block scattered to its slots.
/// Done sequentially (one histogram, prefix and scatter) it was about 1.3e6 of the 7e6
/// sequential instructions of the short-range count (callgrind), which two threads cannot
/// share. `T` must hold every index below max(n, nc) + 1 (see [`Index`]).
fn counting_sort<T: Index>(
    n: usize,
    nc: usize,
    cell: impl Fn(usize) -> usize + Sync,
    sp: &mut Spare,
) -> (Vec<usize>, Vec<T>) {
    // (buffers from `sp` when it has them: `start` reset to zero, every entry of `order`
    // written before it is read)
    let mut start = reuse(std::mem::take(&mut sp.start), nc + 1, 0usize);
    start.fill(0);
    let mut order = reuse(T::take(&mut sp.order), n, T::default());
    if n <= SORT_BLOCK {
        let cells: Vec<T> = (0..n).map(|i| T::of(cell(i))).collect();
        for &c in &cells {
            start[c.at() + 1] += 1;
        }
        for k in 0..nc {
            start[k + 1] += start[k];
        }
        let mut next = start.clone();
        for (i, &c) in cells.iter().enumerate() {
            order[next[c.at()]] = T::of(i);
            next[c.at()] += 1;
        }
        return (start, order);
    }
    // Per block: its points' cells, and the count of its points in each cell, turned in place
    // into the first slot of the block's points of that cell.
    let nblocks = n.div_ceil(SORT_BLOCK);
    // (not kept for a later count: the first count of a process, which reuses their freed
    // pages, took 567 fresh-page faults without keeping them and 711 with)
    let per = nc.div_ceil(SORT_RANGES).max(1);
    // (with each block's point count in every range of `per` cells, summed in the same task:
    // the ranges' totals were a parallel phase, and one more fork-join, of their own)
    // (at most SORT_RANGES ranges: per >= nc / SORT_RANGES)
    type Totals = [usize; SORT_RANGES];
    let (cells, (mut slot, in_ranges)): (Vec<Vec<T>>, (Vec<_>, Vec<Totals>)) = (0..nblocks)
        .into_par_iter()
        .map(|b| {
            let r = b * SORT_BLOCK..((b + 1) * SORT_BLOCK).min(n);
            let cs: Vec<T> = r.map(|i| T::of(cell(i))).collect();
            let mut h = vec![T::default(); nc];
            for &c in &cs {
                h[c.at()] += T::of(1);
            }
            let mut t = [0usize; SORT_RANGES];
            for (t, c) in t.iter_mut().zip(h.chunks(per)) {
                *t = c.iter().map(|&t| t.at()).sum();
            }
            (cs, (h, t))
        })
        .unzip();
    // pieces[r]: every block's counts of the cells of range r, and start's entries of them.
    let mut pieces: Vec<(Vec<&mut [T]>, &mut [usize])> = Vec::new();
    {
        let mut rests: Vec<&mut [T]> = slot.iter_mut().map(|h| &mut h[..]).collect();
        let mut srest = &mut start[..nc];
        while !srest.is_empty() {
            let len = per.min(srest.len());
            let mut ps = Vec::with_capacity(rests.len());
            for r in rests.iter_mut() {
                let (a, b) = std::mem::take(r).split_at_mut(len);
                ps.push(a);
                *r = b;
            }
            let (a, b) = std::mem::take(&mut srest).split_at_mut(len);
            srest = b;
            pieces.push((ps, a));
        }
    }
    let mut bases = Vec::with_capacity(pieces.len());
    let mut acc = 0usize;
    for r in 0..pieces.len() {
        bases.push(acc);
        acc += in_ranges.iter().map(|t| t[r]).sum::<usize>();
    }
    pieces
        .into_par_iter()
        .zip(bases)
        .for_each(|((mut ps, st), base)| {
            let mut acc = base;
            for (k, s) in st.iter_mut().enumerate() {
                *s = acc;
                for h in ps.iter_mut() {
                    let t = h[k].at();
                    h[k] = T::of(acc);
                    acc += t;
                }
            }
        });
    start[nc] = n;
    let out = Shared(order.as_mut_ptr());
    cells
        .par_iter()
        .zip(slot.par_iter_mut())
        .enumerate()
        .for_each(|(b, (cs, h))| {
            let out = out;
            for (k, &c) in cs.iter().enumerate() {
                let c = c.at();
                // SAFETY: the slots of the (cell, block) pairs partition 0..n, and block b alone
                // advances its own slots, so every index is written once, by one task, and is
                // below n = order.len().
                unsafe { out.0.add(h[c].at()).write(T::of(b * SORT_BLOCK + k)) };
                h[c] += T::of(1);
            }
        });
    (start, order)
}

/// The large buffers of a [`Sorted`], kept after its count for a later one.
#[derive(Default)]
struct Spare {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    start: Vec<usize>,
    bbox: Vec<[f64; 6]>,
    /// The sort's order (u32 indices only).
    order: Vec<u32>,
}

/// Buffers for pair counts that follow one another (DD, DR, RR of an estimator; repeated
/// counts), owned by the caller: each count takes the sorted-copy buffers (coordinates, cell
/// starts, boxes, order) that an earlier count of the same workspace left, and leaves its own
/// for the next one, instead of freeing them and faulting fresh pages in again (glibc returns
/// freed blocks of these sizes to the system, or not, by heuristics of its own: the short-range
/// count took 40 to 690 fresh-page faults per warm count without reuse, at about 2.6 us each on
/// the test VM; docs/correlation.md, sessions 11 and 12). It holds at most two sets (a cross
/// count sorts two samples) until it is dropped: the memory of the largest counts run in it.
/// Reuse never changes a result (every entry a count reads is written by that count). The
/// one-shot functions ([`count_auto`](super::pairs::count_auto) and the others) each use a
/// fresh workspace.
///
/// ```
/// use voronet::correlation::{Bins, Boundary, Config, Sample, Workspace, count_auto};
/// let pos = voronet::correlation::randoms::uniform_box(3000, [0.0; 3], [50.0; 3], 2)?;
/// let ran = voronet::correlation::randoms::uniform_box(4000, [0.0; 3], [50.0; 3], 3)?;
/// let (d, r) = (Sample::new(&pos), Sample::new(&ran));
/// let bins = Bins::log(0.5, 10.0, 8)?;
/// let cfg = Config { boundary: Boundary::Periodic(50.0), refine: 0 };
/// let mut ws = Workspace::new();
/// let dd = ws.count_auto(&d, &bins, &cfg)?;
/// let _dr = ws.count_cross(&d, &r, &bins, &cfg)?;
/// let rr = ws.count_auto(&r, &bins, &cfg)?;
/// assert_eq!(dd, count_auto(&d, &bins, &cfg)?);
/// assert_eq!(rr, count_auto(&r, &bins, &cfg)?);
/// # Ok::<(), voronet::Error>(())
/// ```
#[derive(Default)]
pub struct Workspace {
    sets: Vec<Spare>,
}

/// Sets a workspace keeps (a cross count holds two sorted samples).
const KEPT_SETS: usize = 2;

impl Workspace {
    /// An empty workspace (no buffers until a count leaves some).
    pub fn new() -> Workspace {
        Workspace::default()
    }

    /// Keeps the buffers of a finished count's sorted copy for the next count.
    pub(super) fn keep(&mut self, s: Sorted) {
        if self.sets.len() >= KEPT_SETS {
            return;
        }
        let mut sp = s.spare;
        sp.x = s.x;
        sp.y = s.y;
        sp.z = s.z;
        sp.start = s.start;
        sp.bbox = s.bbox;
        self.sets.push(sp);
    }
}

/// `v` resized to `len` entries (`zero` fills only entries beyond its old length), or a new
/// zeroed vector when its capacity is too small (`vec!` of zeros: calloc, whose fresh pages
/// stay unfaulted until written).
fn reuse<T: Clone>(mut v: Vec<T>, len: usize, zero: T) -> Vec<T> {
    if v.capacity() < len {
        return vec![zero; len];
    }
    v.truncate(len);
    v.resize(len, zero);
    v
}

/// Points sorted by cell, structure of arrays.
pub(super) struct Sorted {
    pub(super) x: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) z: Vec<f64>,
    pub(super) w: Vec<f64>,
    pub(super) r: Vec<u32>,
    pub(super) start: Vec<usize>,
    /// Per cell: the tight bounding box of its points (min x, y, z, max x, y, z).
    pub(super) bbox: Vec<[f64; 6]>,
    /// Jackknife labels: the runs of equal region inside each cell, `(start, region)`, cell c
    /// owning `runs[cell_runs[c]..cell_runs[c + 1]]` (empty without labels).
    runs: Vec<(usize, u32)>,
    cell_runs: Vec<usize>,
    /// The sort's buffers, returned to the workspace after the count ([`Workspace::keep`]).
    spare: Spare,
}

impl Sorted {
    /// The points of `s` sorted into `grid`, with the bounding box of every cell holding more
    /// than `boxed_above` points (the other entries stay zero and must not be read: the 1D
    /// counter reads only the boxes of cells of more than `SMALL_RUN` points, the 2D counter
    /// every box, with 0), in buffers an earlier count left in `ws` when it has some.
    pub(super) fn new(grid: &Grid, s: &Sample, boxed_above: usize, ws: &mut Workspace) -> Sorted {
        let (n, nc) = (s.pos.len(), grid.ncells());
        let sp = ws.sets.pop().unwrap_or_default();
        if n.max(nc) < u32::MAX as usize {
            Sorted::fill::<u32>(grid, s, boxed_above, sp)
        } else {
            Sorted::fill::<usize>(grid, s, boxed_above, sp)
        }
    }

    fn fill<T: Index>(grid: &Grid, s: &Sample, boxed_above: usize, mut sp: Spare) -> Sorted {
        let nc = grid.ncells();
        let (start, mut order) = counting_sort::<T>(
            s.pos.len(),
            nc,
            |i| grid.index(grid.cell3(s.pos[i])),
            &mut sp,
        );
        let n = s.pos.len();
        // With jackknife labels, each cell's points are grouped by region (stable), so that the
        // ranged kernel takes one region run at a time.
        if s.regions.is_some() {
            for w in start.windows(2) {
                order[w[0]..w[1]].sort_by_key(|&i| s.region(i.at()));
            }
        }
        // Per cell: gather its points' coordinates and take its bounding box, in parallel over
        // runs of cells (each owns a contiguous stretch of the arrays). This and the cell
        // indices are the parallel part of the set-up; done sequentially (three gathers and a
        // per-point scatter into the boxes) it took 3-4 ms of the short-range count's 18 ms,
        // which two threads cannot share.
        // (reused buffers keep their old entries: the gather below overwrites 0..n, the
        // padding is reset, and the boxes it does not write are never read)
        let pad = |v: Vec<f64>| {
            let mut v = reuse(v, n + LANES, 0.0);
            v[n..].fill(0.0);
            v
        };
        let (mut x, mut y, mut z) = (
            pad(std::mem::take(&mut sp.x)),
            pad(std::mem::take(&mut sp.y)),
            pad(std::mem::take(&mut sp.z)),
        );
        let mut bbox = reuse(std::mem::take(&mut sp.bbox), nc, [0.0f64; 6]);
        {
            let per = nc.div_ceil(64).max(1);
            let mut parts = Vec::new();
            let (mut xr, mut yr, mut zr, mut br) =
                (&mut x[..n], &mut y[..n], &mut z[..n], &mut bbox[..]);
            for c0 in (0..nc).step_by(per) {
                let c1 = (c0 + per).min(nc);
                let len = start[c1] - start[c0];
                let (xa, xb) = std::mem::take(&mut xr).split_at_mut(len);
                let (ya, yb) = std::mem::take(&mut yr).split_at_mut(len);
                let (za, zb) = std::mem::take(&mut zr).split_at_mut(len);
                let (ba, bb) = std::mem::take(&mut br).split_at_mut(c1 - c0);
                (xr, yr, zr, br) = (xb, yb, zb, bb);
                parts.push((c0..c1, xa, ya, za, ba));
            }
            parts.into_par_iter().for_each(|(cs, xa, ya, za, ba)| {
                let off = start[cs.start];
                for (c, b) in cs.zip(ba.iter_mut()) {
                    let (k0, k1) = (start[c] - off, start[c + 1] - off);
                    for k in k0..k1 {
                        let p = s.pos[order[k + off].at()];
                        (xa[k], ya[k], za[k]) = (p[0], p[1], p[2]);
                    }
                    // (a cell whose box is never read leaves its entry, and usually its page
                    // of `bbox`, untouched: 1.4 MB of fresh pages on the short count)
                    if k1 - k0 > boxed_above {
                        let mut bx = [
                            f64::INFINITY,
                            f64::INFINITY,
                            f64::INFINITY,
                            f64::NEG_INFINITY,
                            f64::NEG_INFINITY,
                            f64::NEG_INFINITY,
                        ];
                        for k in k0..k1 {
                            for (d, v) in [&xa, &ya, &za].into_iter().enumerate() {
                                bx[d] = bx[d].min(v[k]);
                                bx[d + 3] = bx[d + 3].max(v[k]);
                            }
                        }
                        *b = bx;
                    }
                }
            });
        }
        // (LANES padding entries past the last point: the ranged kernel reads whole groups.)
        Sorted {
            bbox,
            x,
            y,
            z,
            w: if s.weights.is_some() {
                let mut w: Vec<f64> = order.iter().map(|&i| s.weight(i.at())).collect();
                w.resize(n + LANES, 0.0);
                w
            } else {
                Vec::new()
            },
            r: if s.regions.is_some() {
                order.iter().map(|&i| s.region(i.at())).collect()
            } else {
                Vec::new()
            },
            start,
            runs: Vec::new(),
            cell_runs: Vec::new(),
            spare: {
                T::keep(order, &mut sp.order);
                sp
            },
        }
    }

    /// Fills the region runs from the labels `r` (all zero when the sample has none).
    pub(super) fn label_cells(&mut self) {
        self.runs.clear();
        self.cell_runs = Vec::with_capacity(self.start.len());
        for w in self.start.windows(2) {
            self.cell_runs.push(self.runs.len());
            for i in w[0]..w[1] {
                if i == w[0] || self.r[i] != self.r[i - 1] {
                    self.runs.push((i, self.r[i]));
                }
            }
        }
        self.cell_runs.push(self.runs.len());
    }

    /// The region runs of cell c clipped to `from..`: (start, end, region).
    pub(super) fn runs_of(
        &self,
        c: usize,
        from: usize,
    ) -> impl Iterator<Item = (usize, usize, u32)> + '_ {
        let rs = &self.runs[self.cell_runs[c]..self.cell_runs[c + 1]];
        let end = self.start[c + 1];
        rs.iter().enumerate().filter_map(move |(k, &(s, r))| {
            let e = rs.get(k + 1).map_or(end, |x| x.0);
            let s = s.max(from);
            (s < e).then_some((s, e, r))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::{SORT_BLOCK, Spare, counting_sort};

    /// The parallel counting sort (above SORT_BLOCK points) against the stable sort of the
    /// indices by cell: dense cells (many points each), sparse ones (most cells empty), block
    /// boundaries (SORT_BLOCK and one past it), under 1 and 3 threads, with `usize` and `u32`
    /// indices.
    #[test]
    fn counting_sort_equals_the_stable_sort_by_cell() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for (n, nc) in [
            (50_000, 3_000),
            (50_000, 100_000),
            (SORT_BLOCK, 700),
            (SORT_BLOCK + 1, 700),
            (3 * SORT_BLOCK + 5, 1),
            (1_000, 50),
        ] {
            let cells: Vec<usize> = (0..n).map(|_| (next() % nc as u64) as usize).collect();
            let mut want: Vec<usize> = (0..n).collect();
            want.sort_by_key(|&i| cells[i]);
            let mut counts = vec![0usize; nc + 1];
            for &c in &cells {
                counts[c + 1] += 1;
            }
            for k in 0..nc {
                counts[k + 1] += counts[k];
            }
            for threads in [1, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let (start, order) = pool
                    .install(|| counting_sort::<usize>(n, nc, |i| cells[i], &mut Spare::default()));
                assert_eq!(order, want, "order, n {n} cells {nc} threads {threads}");
                assert_eq!(start, counts, "start, n {n} cells {nc} threads {threads}");
                let (start, order) = pool.install(|| {
                    // a spare set holding stale entries, as an earlier count leaves it
                    let mut sp = Spare {
                        start: vec![7; nc + 5],
                        order: vec![7; n + 3],
                        ..Spare::default()
                    };
                    counting_sort::<u32>(n, nc, |i| cells[i], &mut sp)
                });
                let order: Vec<usize> = order.into_iter().map(|i| i as usize).collect();
                assert_eq!(order, want, "u32 order, n {n} cells {nc} threads {threads}");
                assert_eq!(
                    start, counts,
                    "u32 start, n {n} cells {nc} threads {threads}"
                );
            }
        }
    }
}
