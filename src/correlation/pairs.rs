//! Exact pair counting in separation bins: auto (DD) and cross (DR) counts, walled or periodic
//! (minimum image), optional weights and jackknife regions.
//!
//! Convention (exactness): the separation of a pair is evaluated in f64 as
//! `r2 = (dx*dx + dy*dy) + dz*dz` with `dx = x_j - x_i` (periodic: `dx` shifted by exactly
//! `+-L` into the minimum image), and a pair belongs to bin k when `lo2[k] <= r2 < lo2[k+1]` with
//! `lo2 = edge*edge` rounded in f64. Every unordered pair (auto) or every (a, b) pair (cross)
//! satisfying this is counted exactly once; [`brute_auto`] / [`brute_cross`] use the same
//! arithmetic and are the O(N^2) reference.
//!
//! Method: a linked-cell grid of cells at least r_max/refine wide; points sorted by cell into
//! structure-of-arrays (grouped by jackknife region inside a cell); auto counts visit only half
//! of the neighbour offsets. Per (point, cell) the distances to the cell's bounding box bound
//! every r^2, so only the few bins they meet are examined: vector compare-and-count against
//! those edges (explicit AVX2 when present, [`Kernel`]), a whole cell at once when one bin
//! holds it, and constant-time lookup-table binning for wide ranges. The cells are cut into a
//! fixed number of chunks (independent of the thread count) whose histograms are summed in
//! chunk order, so counts and weighted sums are identical for any thread count.

use crate::error::{Error, Result};
use rayon::prelude::*;

pub use super::bins::Bins;
pub use super::grid::Workspace;
pub(super) use super::grid::{Grid, Sorted};
pub use super::kernel::Kernel;
pub(super) use super::kernel::{CHUNKS, Hist, Job, SMALL_RUN, axis_range, box_range};
/// Boundary conditions: walls (plain Euclidean separations) or a periodic cube [0, L]^3 with
/// the minimum-image convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Boundary {
    Walled,
    Periodic(f64),
}

/// A point set with optional weights and jackknife region labels (0..n_regions).
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    pub pos: &'a [[f64; 3]],
    pub weights: Option<&'a [f64]>,
    pub regions: Option<&'a [u32]>,
}

impl<'a> Sample<'a> {
    /// Unweighted points without regions.
    pub fn new(pos: &'a [[f64; 3]]) -> Self {
        Sample {
            pos,
            weights: None,
            regions: None,
        }
    }
    /// Checks the points (and weights and labels) and returns the points' per-axis bounds
    /// ([`EMPTY`] for none), taken in the same pass: the grid's walled box and the rounding
    /// bound come from them (each was a parallel pass over the points of its own).
    pub(super) fn check(&self, what: &'static str, boundary: Boundary) -> Result<Bounds> {
        let n = self.pos.len();
        let ok = |c: f64| match boundary {
            Boundary::Walled => c.is_finite(),
            Boundary::Periodic(l) => (0.0..=l).contains(&c),
        };
        // In parallel over fixed blocks (the first failing point, as a sequential scan finds
        // it): this scan was part of the sequential set-up that two threads cannot share.
        // (rayon's position_first cost about 78 instructions per point, 4.9e6 on the bench.)
        let blocks: Vec<(Option<usize>, Bounds)> = self
            .pos
            .par_chunks(CHECK_BLOCK)
            .map(|b| {
                let bad = b.iter().position(|p| !p.iter().all(|&c| ok(c)));
                (bad, b.iter().fold(EMPTY, |m, p| join(m, (*p, *p))))
            })
            .collect();
        let bad = blocks
            .iter()
            .enumerate()
            .find_map(|(k, h)| h.0.map(|i| k * CHECK_BLOCK + i));
        if let Some(i) = bad {
            let p = &self.pos[i];
            return Err(Error::param(
                what,
                format!("point {i} = {p:?}"),
                match boundary {
                    Boundary::Walled => "coordinates must be finite".to_string(),
                    Boundary::Periodic(l) => {
                        format!("must lie in the periodic box [0, {l}]^3")
                    }
                },
            ));
        }
        if let Some(w) = self.weights {
            if w.len() != n {
                return Err(Error::param(
                    what,
                    w.len(),
                    format!("{} weights for {n} points", w.len()),
                ));
            }
            if let Some(i) = first_in_blocks(w, |x| !x.is_finite()) {
                return Err(Error::param(
                    what,
                    w[i],
                    format!("weight {i} is not finite"),
                ));
            }
        }
        if let Some(r) = self.regions
            && r.len() != n
        {
            return Err(Error::param(
                what,
                r.len(),
                format!("{} region labels for {n} points", r.len()),
            ));
        }
        Ok(blocks.iter().fold(EMPTY, |m, b| join(m, b.1)))
    }
    pub(super) fn weight(&self, i: usize) -> f64 {
        self.weights.map_or(1.0, |w| w[i])
    }
    pub(super) fn region(&self, i: usize) -> u32 {
        self.regions.map_or(0, |r| r[i])
    }
    /// Sum of the weights and of their squares.
    pub fn weight_sums(&self) -> (f64, f64) {
        match self.weights {
            None => (self.pos.len() as f64, self.pos.len() as f64),
            Some(w) => (w.iter().sum(), w.iter().map(|x| x * x).sum()),
        }
    }
}

/// Items per block of the parallel checks (fixed: nothing depends on the thread count).
const CHECK_BLOCK: usize = 1 << 14;

/// The index of the first item where `bad` holds: each fixed block of `CHECK_BLOCK` items
/// scanned sequentially, the blocks in parallel, the first block with a hit decides.
fn first_in_blocks<T: Sync>(v: &[T], bad: impl Fn(&T) -> bool + Sync) -> Option<usize> {
    let hits: Vec<Option<usize>> = v
        .par_chunks(CHECK_BLOCK)
        .map(|c| c.iter().position(&bad))
        .collect();
    hits.iter()
        .enumerate()
        .find_map(|(k, h)| h.map(|i| k * CHECK_BLOCK + i))
}

/// Per-axis minima and maxima of a point set.
pub(super) type Bounds = ([f64; 3], [f64; 3]);
/// The bounds of no point.
pub(super) const EMPTY: Bounds = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);

/// The bounds of the union (by comparison: finite coordinates, and the minimum and maximum do
/// not depend on the grouping).
pub(super) fn join(a: Bounds, b: Bounds) -> Bounds {
    let mut r = a;
    for d in 0..3 {
        r.0[d] = if b.0[d] < r.0[d] { b.0[d] } else { r.0[d] };
        r.1[d] = if b.1[d] > r.1[d] { b.1[d] } else { r.1[d] };
    }
    r
}

/// Counting options.
#[derive(Debug, Clone, Copy)]
pub struct Config {
    pub boundary: Boundary,
    /// Cells are at least r_max/refine wide (1..=8); 0 chooses: the largest refine in 1..=4
    /// leaving at least `MIN_PER_CELL` points per cell on average (measured best on the benches).
    pub refine: usize,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            boundary: Boundary::Walled,
            refine: 0,
        }
    }
}

/// Pair counts per bin, with weighted sums and jackknife "pairs involving region k" counts.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PairCounts {
    pub edges: Vec<f64>,
    /// Number of pairs per bin (unordered pairs for auto counts).
    pub counts: Vec<u64>,
    /// Sum of w_i w_j per bin (equal to `counts` when unweighted).
    pub weighted: Vec<f64>,
    /// Number of jackknife regions (0 without labels).
    pub regions: usize,
    /// `involving[k * nbins + b]`: weighted sum of the pairs in bin b with at least one member
    /// in region k (each pair once per region it touches).
    pub involving: Vec<f64>,
    /// Distances evaluated (a measure of the work done).
    pub evaluated: u64,
}

impl PairCounts {
    pub fn nbins(&self) -> usize {
        self.counts.len()
    }
    /// Total number of pairs in range.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }
    /// Weighted counts of bin b with region k removed.
    pub fn without_region(&self, k: usize, b: usize) -> f64 {
        self.weighted[b] - self.involving[k * self.nbins() + b]
    }
}

/// Minimum-image displacement, the reference arithmetic of the convention.
#[inline(always)]
pub(super) fn min_image(d: f64, l: f64, half: f64) -> f64 {
    if d > half {
        d - l
    } else if d < -half {
        d + l
    } else {
        d
    }
}

/// The displacement b - a of the convention (minimum image in a periodic box).
#[inline(always)]
pub(super) fn displacement(a: [f64; 3], b: [f64; 3], boundary: Boundary) -> [f64; 3] {
    let (mut dx, mut dy, mut dz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    if let Boundary::Periodic(l) = boundary {
        let h = 0.5 * l;
        dx = min_image(dx, l, h);
        dy = min_image(dy, l, h);
        dz = min_image(dz, l, h);
    }
    [dx, dy, dz]
}

/// The convention's r^2 of a displacement: (dx dx + dy dy) + dz dz.
#[inline(always)]
pub(super) fn norm2(d: [f64; 3]) -> f64 {
    (d[0] * d[0] + d[1] * d[1]) + d[2] * d[2]
}

#[inline(always)]
fn sep2(a: [f64; 3], b: [f64; 3], boundary: Boundary) -> f64 {
    norm2(displacement(a, b, boundary))
}

/// Checks the refine and the periodic side of `cfg`; returns the side when periodic.
pub(super) fn check_config(cfg: &Config) -> Result<Option<f64>> {
    if cfg.refine > 8 {
        return Err(Error::param(
            "refine",
            cfg.refine,
            "must be in 0..=8 (0: automatic)",
        ));
    }
    match cfg.boundary {
        Boundary::Periodic(l) if !(l.is_finite() && l > 0.0) => {
            Err(Error::param("periodic", l, "box side must be positive"))
        }
        Boundary::Periodic(l) => Ok(Some(l)),
        Boundary::Walled => Ok(None),
    }
}

pub(super) fn check_common(bins: &Bins, cfg: &Config) -> Result<()> {
    if let Some(l) = check_config(cfg)?
        && bins.rmax() > 0.5 * l
    {
        return Err(Error::param(
            "rmax",
            bins.rmax(),
            format!("must be <= half the periodic box side {l} (minimum image)"),
        ));
    }
    Ok(())
}

pub(super) fn n_regions(samples: &[&Sample]) -> usize {
    samples
        .iter()
        .filter_map(|s| {
            s.regions
                .map(|r| r.iter().map(|&x| x as usize + 1).max().unwrap_or(0))
        })
        .max()
        .unwrap_or(0)
}

pub(super) fn empty_counts(bins: &Bins, regions: usize) -> PairCounts {
    empty_flat(bins.edges.clone(), bins.len(), regions)
}

/// Zero counts for `nb` bins with the given edges (flattened 2D bins carry the outer edges).
pub(super) fn empty_flat(edges: Vec<f64>, nb: usize, regions: usize) -> PairCounts {
    PairCounts {
        edges,
        counts: vec![0; nb],
        weighted: vec![0.0; nb],
        regions,
        involving: vec![0.0; regions * nb],
        evaluated: 0,
    }
}

pub(super) fn add_pair(out: &mut PairCounts, b: usize, w: f64, ra: u32, rb: u32) {
    let nb = out.nbins();
    out.counts[b] += 1;
    out.weighted[b] += w;
    if out.regions > 0 {
        out.involving[ra as usize * nb + b] += w;
        if rb != ra {
            out.involving[rb as usize * nb + b] += w;
        }
    }
}

/// O(N^2) reference for auto counts (every unordered pair i < j).
pub fn brute_auto(s: &Sample, bins: &Bins, cfg: &Config) -> Result<PairCounts> {
    check_common(bins, cfg)?;
    s.check("data", cfg.boundary)?;
    let mut out = empty_counts(bins, n_regions(&[s]));
    for i in 0..s.pos.len() {
        for j in i + 1..s.pos.len() {
            out.evaluated += 1;
            if let Some(b) = bins.bin_of_r2(sep2(s.pos[i], s.pos[j], cfg.boundary)) {
                add_pair(
                    &mut out,
                    b,
                    s.weight(i) * s.weight(j),
                    s.region(i),
                    s.region(j),
                );
            }
        }
    }
    Ok(out)
}

/// O(N M) reference for cross counts (every pair (a_i, b_j)).
pub fn brute_cross(a: &Sample, b: &Sample, bins: &Bins, cfg: &Config) -> Result<PairCounts> {
    check_common(bins, cfg)?;
    a.check("data", cfg.boundary)?;
    b.check("randoms", cfg.boundary)?;
    let mut out = empty_counts(bins, n_regions(&[a, b]));
    for i in 0..a.pos.len() {
        for j in 0..b.pos.len() {
            out.evaluated += 1;
            if let Some(k) = bins.bin_of_r2(sep2(a.pos[i], b.pos[j], cfg.boundary)) {
                add_pair(
                    &mut out,
                    k,
                    a.weight(i) * b.weight(j),
                    a.region(i),
                    b.region(j),
                );
            }
        }
    }
    Ok(out)
}

fn run(
    a: &Sample,
    b: Option<&Sample>,
    bins: &Bins,
    cfg: &Config,
    kernel: Kernel,
    ws: &mut Workspace,
) -> Result<PairCounts> {
    check_common(bins, cfg)?;
    let mut bounds = a.check("data", cfg.boundary)?;
    if let Some(b) = b {
        bounds = join(bounds, b.check("randoms", cfg.boundary)?);
    }
    let regions = match b {
        Some(b) => n_regions(&[a, b]),
        None => n_regions(&[a]),
    };
    let sets: Vec<&[[f64; 3]]> = match b {
        Some(b) => vec![a.pos, b.pos],
        None => vec![a.pos],
    };
    let grid = Grid::new(
        &sets,
        bounds,
        bins.rmax(),
        cfg.refine,
        cfg.boundary,
        super::grid::MIN_PER_CELL,
    );
    // Weighted when either side has weights; then both carry explicit weights.
    let weighted = a.weights.is_some() || b.is_some_and(|b| b.weights.is_some());
    // (the kernels read the bounding boxes of cells of more than SMALL_RUN points only)
    let sa = sorted_for(&grid, a, weighted, regions, true, SMALL_RUN, ws);
    let sb = b.map(|b| sorted_for(&grid, b, weighted, regions, true, SMALL_RUN, ws));
    let ranges = chunk_ranges(grid.ncells());
    let jk = regions > 0;
    let delta = rounding_delta(bounds, grid.periodic);
    let job = Job {
        grid: &grid,
        bins,
        a: &sa,
        b: sb.as_ref(),
        regions,
        delta,
        kernel,
    };
    let hists: Vec<Hist> = ranges
        .into_par_iter()
        // One task per chunk: rayon would otherwise cut the list into one contiguous half per
        // thread, and the walled grid's first cells (all their half-offsets on the grid) carry
        // more work than its last ones (measured: 0.364 s against 0.261 s busy on the 40 log
        // bins, 1.7x at best).
        .with_max_len(1)
        .map(|r| match (weighted, jk) {
            (false, false) => job.run::<false, false>(r),
            (true, false) => job.run::<true, false>(r),
            (false, true) => job.run::<false, true>(r),
            (true, true) => job.run::<true, true>(r),
        })
        .collect();
    ws.keep(sa);
    if let Some(sb) = sb {
        ws.keep(sb);
    }
    let mut out = empty_counts(bins, regions);
    for h in &hists {
        out.evaluated += h.evaluated;
        for (o, c) in out.counts.iter_mut().zip(&h.counts) {
            *o += c;
        }
        if weighted || jk {
            for (o, c) in out.weighted.iter_mut().zip(&h.weighted) {
                *o += c;
            }
        }
        for (o, c) in out.involving.iter_mut().zip(&h.involving) {
            *o += c;
        }
    }
    if !(weighted || jk) {
        out.weighted = out.counts.iter().map(|&c| c as f64).collect();
    }
    Ok(out)
}

/// A sample sorted into `grid`, with explicit unit weights when the count is weighted and
/// region 0 labels when it has regions (and, with `runs`, its per-cell region runs), and the
/// bounding boxes of the cells of more than `boxed_above` points (in `ws`'s buffers).
pub(super) fn sorted_for(
    grid: &Grid,
    s: &Sample,
    weighted: bool,
    regions: usize,
    runs: bool,
    boxed_above: usize,
    ws: &mut Workspace,
) -> Sorted {
    let mut so = Sorted::new(grid, s, boxed_above, ws);
    if weighted && so.w.is_empty() {
        so.w = vec![1.0; so.x.len()];
    }
    if regions > 0 {
        if so.r.is_empty() {
            so.r = vec![0; so.x.len()];
        }
        if runs {
            so.label_cells();
        }
    }
    so
}

/// The fixed chunks of `nc` cells (at most CHUNKS, independent of the thread count).
pub(super) fn chunk_ranges(nc: usize) -> Vec<std::ops::Range<usize>> {
    let per = nc.div_ceil(CHUNKS).max(1);
    (0..nc.div_ceil(per))
        .map(|k| k * per..((k + 1) * per).min(nc))
        .collect()
}

/// The rounding bound of one computed separation component or box gap: each is
/// within 2u (|q| + |p| + |s|) <= 2u * 3 scale of the exact value (scale = the largest
/// |coordinate| + L), so 16 eps * scale covers both. `bounds`: those of every point counted
/// (the largest |coordinate| is the largest |bound|, the same double as a scan's).
pub(super) fn rounding_delta(bounds: Bounds, periodic: Option<f64>) -> f64 {
    let max = |m: f64, c: f64| if c.abs() > m { c.abs() } else { m };
    let (lo, hi) = bounds;
    let largest = if lo[0] <= hi[0] {
        (0..3).fold(0.0f64, |m, d| max(max(m, lo[d]), hi[d]))
    } else {
        0.0
    };
    16.0 * f64::EPSILON * (largest + periodic.unwrap_or(0.0))
}

/// Auto counts DD: every unordered pair of `s` once, in the convention of the module docs.
///
/// ```
/// use voronet::correlation::{Bins, Boundary, Config, Sample, count_auto, pairs::brute_auto};
/// let pos = voronet::correlation::randoms::uniform_box(2000, [0.0; 3], [100.0; 3], 9)?;
/// let s = Sample::new(&pos);
/// let bins = Bins::log(0.5, 30.0, 12)?;
/// for boundary in [Boundary::Walled, Boundary::Periodic(100.0)] {
///     let cfg = Config { boundary, refine: 0 };
///     // The linked-cell counter is exact: bin by bin equal to the O(N^2) loop.
///     let fast = count_auto(&s, &bins, &cfg)?;
///     let slow = brute_auto(&s, &bins, &cfg)?;
///     assert_eq!(fast.counts, slow.counts);
/// }
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn count_auto(s: &Sample, bins: &Bins, cfg: &Config) -> Result<PairCounts> {
    Workspace::new().count_auto(s, bins, cfg)
}

/// [`count_auto`] with a chosen inner loop.
pub fn count_auto_with(s: &Sample, bins: &Bins, cfg: &Config, k: Kernel) -> Result<PairCounts> {
    run(s, None, bins, cfg, k, &mut Workspace::new())
}

/// Cross counts DR: every pair (a_i, b_j) once.
pub fn count_cross(a: &Sample, b: &Sample, bins: &Bins, cfg: &Config) -> Result<PairCounts> {
    Workspace::new().count_cross(a, b, bins, cfg)
}

/// [`count_cross`] with a chosen inner loop.
pub fn count_cross_with(
    a: &Sample,
    b: &Sample,
    bins: &Bins,
    cfg: &Config,
    k: Kernel,
) -> Result<PairCounts> {
    run(a, Some(b), bins, cfg, k, &mut Workspace::new())
}

impl Workspace {
    /// [`count_auto`] in this workspace's buffers.
    pub fn count_auto(&mut self, s: &Sample, bins: &Bins, cfg: &Config) -> Result<PairCounts> {
        run(s, None, bins, cfg, Kernel::Auto, self)
    }

    /// [`count_cross`] in this workspace's buffers.
    pub fn count_cross(
        &mut self,
        a: &Sample,
        b: &Sample,
        bins: &Bins,
        cfg: &Config,
    ) -> Result<PairCounts> {
        run(a, Some(b), bins, cfg, Kernel::Auto, self)
    }
}
