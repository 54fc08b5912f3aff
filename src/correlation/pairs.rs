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

/// Separation bins: strictly increasing edges r_0 < r_1 < ... < r_K (K >= 1), r_0 >= 0.
#[derive(Debug, Clone)]
pub struct Bins {
    edges: Vec<f64>,
    edges2: Vec<f64>,
    /// edges2 followed by +infinity (the overflow sentinel of the branchless lookup).
    ext2: Vec<f64>,
    lut: Vec<u16>,
    lut_scale: f64,
}

impl Bins {
    /// Bins from explicit edges; rejects fewer than two, negative, non-finite or non-increasing
    /// edges.
    pub fn new(edges: Vec<f64>) -> Result<Self> {
        if edges.len() < 2 {
            return Err(Error::param(
                "bins",
                edges.len(),
                "need at least two edges (one bin)",
            ));
        }
        for (k, e) in edges.iter().enumerate() {
            if !(e.is_finite() && *e >= 0.0) {
                return Err(Error::param(
                    "bins",
                    e,
                    format!("edge {k} must be finite and >= 0"),
                ));
            }
            if k > 0 && *e <= edges[k - 1] {
                return Err(Error::param(
                    "bins",
                    e,
                    format!("edge {k} is not larger than edge {}", k - 1),
                ));
            }
        }
        let edges2: Vec<f64> = edges.iter().map(|e| e * e).collect();
        if let Some(k) = edges2.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::param(
                "bins",
                format!(
                    "edges {k} and {} = {:e}, {:e}",
                    k + 1,
                    edges[k],
                    edges[k + 1]
                ),
                "edges too close: their squares are not increasing",
            ));
        }
        let nb = edges.len() - 1;
        if nb >= u16::MAX as usize {
            return Err(Error::param("bins", nb, "at most 65534 bins"));
        }
        let span = edges2[nb] - edges2[0];
        let min_w = edges2
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        // At most ~2 corrections per lookup at the narrowest bin, capped in size.
        let len = ((2.0 * span / min_w).ceil() as usize).clamp(64, 1 << 15);
        let lut_scale = len as f64 / span;
        let mut lut = Vec::with_capacity(len + 2);
        let mut b = 0usize;
        for k in 0..len + 2 {
            // The bin holding the start of cell k-1: never above the true bin of any r2 that
            // rounds into cell k, so the forward correction alone is exact.
            let r2 = edges2[0] + (k.saturating_sub(1)) as f64 / lut_scale;
            while b + 1 < nb && r2 >= edges2[b + 1] {
                b += 1;
            }
            lut.push(b as u16);
        }
        let mut ext2 = edges2.clone();
        ext2.push(f64::INFINITY);
        Ok(Bins {
            edges,
            edges2,
            ext2,
            lut,
            lut_scale,
        })
    }

    /// `n` equal-width bins from `rmin` to `rmax`.
    pub fn linear(rmin: f64, rmax: f64, n: usize) -> Result<Self> {
        check_range(rmin, rmax, n, false)?;
        Bins::new(
            (0..=n)
                .map(|k| {
                    if k == n {
                        rmax
                    } else {
                        rmin + (rmax - rmin) * k as f64 / n as f64
                    }
                })
                .collect(),
        )
    }

    /// `n` logarithmic bins from `rmin > 0` to `rmax`.
    pub fn log(rmin: f64, rmax: f64, n: usize) -> Result<Self> {
        check_range(rmin, rmax, n, true)?;
        let (a, b) = (rmin.ln(), rmax.ln());
        Bins::new(
            (0..=n)
                .map(|k| match k {
                    0 => rmin,
                    _ if k == n => rmax,
                    _ => (a + (b - a) * k as f64 / n as f64).exp(),
                })
                .collect(),
        )
    }

    pub fn edges(&self) -> &[f64] {
        &self.edges
    }
    pub fn len(&self) -> usize {
        self.edges.len() - 1
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn rmin(&self) -> f64 {
        self.edges[0]
    }
    pub fn rmax(&self) -> f64 {
        self.edges[self.len()]
    }
    /// Bin centres: geometric mean of the edges for rmin > 0 (log bins), arithmetic otherwise.
    pub fn centres(&self) -> Vec<f64> {
        self.edges
            .windows(2)
            .map(|w| {
                if w[0] > 0.0 {
                    (w[0] * w[1]).sqrt()
                } else {
                    0.5 * (w[0] + w[1])
                }
            })
            .collect()
    }

    /// The bin of a squared separation, or `None` outside [r_0^2, r_K^2): constant time.
    #[inline(always)]
    pub fn bin_of_r2(&self, r2: f64) -> Option<usize> {
        if !(r2 >= self.edges2[0] && r2 < self.edges2[self.len()]) {
            return None;
        }
        Some(self.bin_in_range(r2))
    }

    /// The bin of r2 known to lie in [r_0^2, r_K^2).
    #[inline(always)]
    fn bin_in_range(&self, r2: f64) -> usize {
        let k = (((r2 - self.edges2[0]) * self.lut_scale) as usize).min(self.lut.len() - 1);
        // SAFETY-free: indices are bounded by construction (lut entries < nbins).
        let mut b = self.lut[k] as usize;
        while r2 >= self.edges2[b + 1] {
            b += 1;
        }
        b
    }

    /// The bin holding r2, clamped: 0 below r_0^2, `len()` at or above r_K^2.
    #[inline(always)]
    fn bin_clamped(&self, r2: f64) -> usize {
        if r2 >= self.edges2[self.len()] {
            self.len()
        } else if r2 >= self.edges2[0] {
            self.bin_in_range(r2)
        } else {
            0
        }
    }

    /// The bin of any r2 >= 0, or `len()` (the overflow slot) outside the range: two
    /// branch-free correction steps, then a loop that almost never runs.
    #[inline(always)]
    fn bin_or_overflow(&self, r2: f64) -> usize {
        let nb = self.len();
        // `as usize` saturates: negative (r2 < r_0^2) maps to 0.
        let k = (((r2 - self.edges2[0]) * self.lut_scale) as usize).min(self.lut.len() - 1);
        let e = &self.ext2;
        let mut b = self.lut[k] as usize;
        b += (r2 >= e[b + 1]) as usize;
        b += (r2 >= e[b + 1]) as usize;
        while r2 >= e[b + 1] {
            b += 1;
        }
        if r2 < e[0] { nb } else { b }
    }
}

fn check_range(rmin: f64, rmax: f64, n: usize, log: bool) -> Result<()> {
    if n == 0 {
        return Err(Error::param("nbins", n, "must be at least 1"));
    }
    crate::limits::classes("nbins", n)?;
    if !(rmin.is_finite() && (rmin > 0.0 || (!log && rmin == 0.0))) {
        return Err(Error::param(
            "rmin",
            rmin,
            if log {
                "must be > 0 for logarithmic bins"
            } else {
                "must be finite and >= 0"
            },
        ));
    }
    if !(rmax.is_finite() && rmax > rmin) {
        return Err(Error::param("rmax", rmax, "must be finite and > rmin"));
    }
    Ok(())
}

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
    pub(super) fn check(&self, what: &'static str, boundary: Boundary) -> Result<()> {
        let n = self.pos.len();
        for (i, p) in self.pos.iter().enumerate() {
            for &c in p {
                let ok = match boundary {
                    Boundary::Walled => c.is_finite(),
                    Boundary::Periodic(l) => (0.0..=l).contains(&c),
                };
                if !ok {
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
            }
        }
        if let Some(w) = self.weights {
            if w.len() != n {
                return Err(Error::param(
                    what,
                    w.len(),
                    format!("{} weights for {n} points", w.len()),
                ));
            }
            if let Some(i) = w.iter().position(|x| !x.is_finite()) {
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
        Ok(())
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

/// Automatic refine: the largest refine in 1..=4 with at least this many points per cell. The
/// ranged kernel pays a fixed cost per (point, cell) pair, so fuller cells win: on the bench's
/// 40-bin workload refine 3 (182 points per cell) beat refine 4 (62) by 1.2-1.4x.
const MIN_PER_CELL: f64 = 100.0;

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
fn min_image(d: f64, l: f64, half: f64) -> f64 {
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

pub(super) fn check_common(bins: &Bins, cfg: &Config) -> Result<()> {
    if cfg.refine > 8 {
        return Err(Error::param(
            "refine",
            cfg.refine,
            "must be in 0..=8 (0: automatic)",
        ));
    }
    if let Boundary::Periodic(l) = cfg.boundary {
        if !(l.is_finite() && l > 0.0) {
            return Err(Error::param("periodic", l, "box side must be positive"));
        }
        if bins.rmax() > 0.5 * l {
            return Err(Error::param(
                "rmax",
                bins.rmax(),
                format!("must be <= half the periodic box side {l} (minimum image)"),
            ));
        }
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
    pub(super) fn new(points: &[&[[f64; 3]]], rmax: f64, refine: usize, boundary: Boundary) -> Grid {
        let n: usize = points.iter().map(|p| p.len()).sum();
        let (lo, hi) = match boundary {
            Boundary::Periodic(l) => ([0.0; 3], [l; 3]),
            Boundary::Walled => {
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for p in points.iter().flat_map(|s| s.iter()) {
                    for d in 0..3 {
                        lo[d] = lo[d].min(p[d]);
                        hi[d] = hi[d].max(p[d]);
                    }
                }
                if n == 0 {
                    ([0.0; 3], [1.0; 3])
                } else {
                    (lo, hi)
                }
            }
        };
        let r0 = if refine > 0 {
            refine
        } else {
            let ext: Vec<f64> = (0..3).map(|d| (hi[d] - lo[d]).max(0.0)).collect();
            (1..=4usize)
                .rev()
                .find(|&r| {
                    let cells: f64 = ext
                        .iter()
                        .map(|e| (e * r as f64 / rmax).floor().max(1.0))
                        .product();
                    n as f64 / cells >= MIN_PER_CELL
                })
                .unwrap_or(1)
        };
        let g = Grid::build(lo, hi, n, rmax, r0, boundary);
        if refine == 0 && g.wrapped {
            // A periodic grid too coarse for distinct images (e.g. 4 cells of 125 for r_max
            // 200 in a box of 500) takes the slow minimum-image path: a finer automatic grid
            // avoids it when one exists (7 cells of 71.4 reach 200 in 3).
            for r in r0 + 1..=8 {
                let h = Grid::build(lo, hi, n, rmax, r, boundary);
                if !h.wrapped {
                    return h;
                }
            }
        }
        g
    }

    fn build(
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

    fn cell3(&self, p: [f64; 3]) -> [usize; 3] {
        let mut c = [0usize; 3];
        for d in 0..3 {
            let f = (p[d] - self.lo[d]) * self.inv[d];
            c[d] = (f.max(0.0) as usize).min(self.nc[d] - 1);
        }
        c
    }

    fn index(&self, c: [usize; 3]) -> usize {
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
                    let k = v.div_euclid(n);
                    v -= k * n;
                    s[d] = k as f64 * l;
                }
            }
            j[d] = v as usize;
        }
        Some((self.index(j), s))
    }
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
}

impl Sorted {
    pub(super) fn new(grid: &Grid, s: &Sample) -> Sorted {
        let nc = grid.ncells();
        let cells: Vec<usize> = s.pos.iter().map(|p| grid.index(grid.cell3(*p))).collect();
        let mut start = vec![0usize; nc + 1];
        for &c in &cells {
            start[c + 1] += 1;
        }
        for k in 0..nc {
            start[k + 1] += start[k];
        }
        let mut next = start.clone();
        let n = s.pos.len();
        let mut order = vec![0usize; n];
        for (i, &c) in cells.iter().enumerate() {
            order[next[c]] = i;
            next[c] += 1;
        }
        // With jackknife labels, each cell's points are grouped by region (stable), so that the
        // ranged kernel takes one region run at a time.
        if s.regions.is_some() {
            for w in start.windows(2) {
                order[w[0]..w[1]].sort_by_key(|&i| s.region(i));
            }
        }
        let mut bbox = vec![
            [
                f64::INFINITY,
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY
            ];
            nc
        ];
        for (p, &c) in s.pos.iter().zip(&cells) {
            let b = &mut bbox[c];
            for d in 0..3 {
                b[d] = b[d].min(p[d]);
                b[d + 3] = b[d + 3].max(p[d]);
            }
        }
        // LANES padding entries past the last point: the ranged kernel reads whole groups.
        let coord = |d: usize| -> Vec<f64> {
            let mut v: Vec<f64> = order.iter().map(|&i| s.pos[i][d]).collect();
            v.resize(n + LANES, 0.0);
            v
        };
        Sorted {
            bbox,
            x: coord(0),
            y: coord(1),
            z: coord(2),
            w: if s.weights.is_some() {
                let mut w: Vec<f64> = order.iter().map(|&i| s.weight(i)).collect();
                w.resize(n + LANES, 0.0);
                w
            } else {
                Vec::new()
            },
            r: if s.regions.is_some() {
                order.iter().map(|&i| s.region(i)).collect()
            } else {
                Vec::new()
            },
            start,
            runs: Vec::new(),
            cell_runs: Vec::new(),
        }
    }

    /// Fills the region runs from the labels `r` (all zero when the sample has none).
    fn label_cells(&mut self) {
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
    fn runs_of(&self, c: usize, from: usize) -> impl Iterator<Item = (usize, usize, u32)> + '_ {
        let rs = &self.runs[self.cell_runs[c]..self.cell_runs[c + 1]];
        let end = self.start[c + 1];
        rs.iter().enumerate().filter_map(move |(k, &(s, r))| {
            let e = rs.get(k + 1).map_or(end, |x| x.0);
            let s = s.max(from);
            (s < e).then_some((s, e, r))
        })
    }
}

/// Histogram of one chunk: counts (with an overflow slot), weights and regions when asked.
struct Hist {
    counts: Vec<u64>,
    weighted: Vec<f64>,
    involving: Vec<f64>,
    evaluated: u64,
}

impl Hist {
    /// Adds `count` pairs of total weight `w` to bin k (of `nb`); with J, to the jackknife sums
    /// of the regions rp and (if different) rq of their two members.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn add<const W: bool, const J: bool>(
        &mut self,
        nb: usize,
        k: usize,
        count: u64,
        w: f64,
        rp: u32,
        rq: u32,
    ) {
        self.counts[k] += count;
        if W || J {
            self.weighted[k] += w;
            if J {
                self.involving[rp as usize * nb + k] += w;
                if rq != rp {
                    self.involving[rq as usize * nb + k] += w;
                }
            }
        }
    }
}

const BLOCK: usize = 64;
/// Chunks of cells per count: fixed, so results do not depend on the thread count.
pub(super) const CHUNKS: usize = 256;

/// How a separation is formed: plain q - p, a periodic image fl(fl(q - p) + shift), or the
/// minimum image of fl(q - p) (the reference's arithmetic in every case).
const PLAIN: u8 = 0;
const SHIFTED: u8 = 1;
const MINIMAGE: u8 = 2;

/// Fills `buf[..mp]` with the r^2 from p to the points `base..base + m` of `b` (mp = m rounded
/// up to whole groups of LANES: the arrays carry LANES padding entries; the extra values are
/// set to NaN, which no comparison counts). MODE: plain, shifted by `sh`, or minimum image in
/// a cube of side `l`, always the convention's arithmetic. Returns mp.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn fill_r2<const MODE: u8>(
    b: &Sorted,
    base: usize,
    m: usize,
    p: [f64; 3],
    sh: [f64; 3],
    l: f64,
    buf: &mut [f64; BLOCK],
) -> usize {
    let mp = m.div_ceil(LANES) * LANES;
    let half = 0.5 * l;
    let (bx, by, bz) = (
        &b.x[base..base + mp],
        &b.y[base..base + mp],
        &b.z[base..base + mp],
    );
    for (((o, gx), gy), gz) in buf[..mp]
        .chunks_exact_mut(LANES)
        .zip(bx.chunks_exact(LANES))
        .zip(by.chunks_exact(LANES))
        .zip(bz.chunks_exact(LANES))
    {
        for l_ in 0..LANES {
            let (mut dx, mut dy, mut dz) = (gx[l_] - p[0], gy[l_] - p[1], gz[l_] - p[2]);
            if MODE == SHIFTED {
                dx += sh[0];
                dy += sh[1];
                dz += sh[2];
            } else if MODE == MINIMAGE {
                dx = min_image(dx, l, half);
                dy = min_image(dy, l, half);
                dz = min_image(dz, l, half);
            }
            o[l_] = (dx * dx + dy * dy) + dz * dz;
        }
    }
    buf[m..mp].fill(f64::NAN);
    mp
}

/// Counts the pairs between point p and the points of `b` in `range` into `h`. W: weighted,
/// J: jackknife labels. Pass 1 fills a block of r^2 (vectorisable), pass 2 bins branch-free.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn kernel<const W: bool, const J: bool, const MODE: u8>(
    bins: &Bins,
    p: [f64; 3],
    sh: [f64; 3],
    l: f64,
    wp: f64,
    rp: u32,
    b: &Sorted,
    range: std::ops::Range<usize>,
    h: &mut Hist,
) {
    let nb = bins.len();
    h.evaluated += range.len() as u64;
    let (r2lo, r2hi) = (bins.edges2[0], bins.edges2[nb]);
    let mut buf = [0.0f64; BLOCK];
    let mut val = [0.0f64; BLOCK];
    let mut idx = [0u8; BLOCK];
    let mut base = 0;
    while base < range.len() {
        let m = (range.len() - base).min(BLOCK);
        fill_r2::<MODE>(b, range.start + base, m, p, sh, l, &mut buf);
        // Branch-free compaction of the in-range separations (index and r^2), then binning:
        // out-of-range pairs never touch the histogram.
        let mut kept = 0;
        for (k, &r2) in buf[..m].iter().enumerate() {
            idx[kept] = k as u8;
            val[kept] = r2;
            kept += (r2 >= r2lo && r2 < r2hi) as usize;
        }
        for t in 0..kept {
            let r2 = val[t];
            let bin = bins.bin_or_overflow(r2);
            let q = range.start + base + idx[t] as usize;
            let w = if W { wp * b.w[q] } else { 1.0 };
            let rq = if J { b.r[q] } else { 0 };
            h.add::<W, J>(nb, bin, 1, w, rp, rq);
        }
        base += m;
    }
}

/// Edges tested by compare-and-count per (point, cell) pair; wider spans use the lookup table.
const MAX_EDGES: usize = 16;
/// Kernel variants: portable Rust (auto-vectorised) or explicit AVX2.
const PORTABLE: u8 = 0;
const AVX2: u8 = 1;
/// Vector group of the ranged kernel (a multiple of 4 and 8 lanes of f64).
const LANES: usize = 8;

/// A range [lo2, hi2] holding the computed r^2 from p to every point of the bounding box `bb`
/// (shifted by `sh` when SH): each axis gap shrunk and far distance grown by `delta` (the
/// rounding bound of one component, see [`run`]), then lo2 x (1 - 1e-14), hi2 x (1 + 1e-14)
/// for the rounding of the sums of squares.
#[inline(always)]
pub(super) fn box_range<const SH: bool>(
    bb: &[f64; 6],
    p: [f64; 3],
    sh: [f64; 3],
    delta: f64,
) -> (f64, f64) {
    let (mut lo2, mut hi2) = (0.0f64, 0.0f64);
    for d in 0..3 {
        let (mut a, mut c) = (bb[d] - p[d], bb[d + 3] - p[d]);
        if SH {
            a += sh[d];
            c += sh[d];
        }
        let gap = (a.max(-c)).max(0.0) - delta;
        let far = a.abs().max(c.abs()) + delta;
        if gap > 0.0 {
            lo2 += gap * gap;
        }
        hi2 += far * far;
    }
    (lo2 * (1.0 - 1e-14), hi2 * (1.0 + 1e-14))
}

/// Counts the pairs between point p (region rp) and the points `from..to` of cell `cell` of `b`
/// (shifted by `sh` when SH; all in region rq when J), unweighted or weighted (W).
///
/// The separations from p to the cell's tight bounding box give a conservative range of r^2
/// (widened by `delta` per axis and 1e-14 relative, far above the rounding of either side), so
/// only the few bins meeting that range can hold a pair. When a single bin holds the whole
/// range, the points are counted without any distance; otherwise each block of r^2 is compared
/// with the <= `MAX_EDGES` edges of those bins (vectorised compare-and-count, no scatter into
/// the histogram): bin k gets #(r2 >= e_k) - #(r2 >= e_{k+1}). Every comparison is the
/// convention's `e_k <= r2`, so the counts are those of [`brute_auto`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn kernel_ranged<const W: bool, const J: bool, const SH: bool, const V: u8>(
    bins: &Bins,
    p: [f64; 3],
    sh: [f64; 3],
    wp: f64,
    rp: u32,
    b: &Sorted,
    cell: usize,
    (from, to, rq): (usize, usize, u32),
    delta: f64,
    h: &mut Hist,
) {
    if from >= to {
        return;
    }
    let nb = bins.len();
    let add = |h: &mut Hist, k: usize, count: u64, w: f64| {
        let w = if W { wp * w } else { count as f64 };
        h.add::<W, J>(nb, k, count, w, rp, rq);
    };
    let (lo2, hi2) = box_range::<SH>(&b.bbox[cell], p, sh, delta);
    let e = &bins.ext2;
    if lo2 >= e[nb] || hi2 < e[0] {
        return;
    }
    let kmin = bins.bin_clamped(lo2);
    let kmax = bins.bin_clamped(hi2).min(nb - 1);
    if kmin == kmax && lo2 >= e[kmin] && hi2 < e[kmin + 1] {
        let sw: f64 = if W { b.w[from..to].iter().sum() } else { 0.0 };
        add(h, kmin, (to - from) as u64, sw);
        return;
    }
    let ne = kmax + 2 - kmin;
    if ne > MAX_EDGES {
        if SH {
            kernel::<W, J, SHIFTED>(bins, p, sh, 0.0, wp, rp, b, from..to, h);
        } else {
            kernel::<W, J, PLAIN>(bins, p, sh, 0.0, wp, rp, b, from..to, h);
        }
        return;
    }
    h.evaluated += (to - from) as u64;
    // cum[t] = #(r2 >= e[kmin + t]); the outer two are known when the range starts inside bin
    // kmin (all pairs >= e[kmin]) and ends inside bin kmax (none >= e[kmax + 1]).
    let n = (to - from) as u64;
    let t0 = usize::from(lo2 >= e[kmin]);
    let t1 = ne - usize::from(hi2 < e[kmax + 1]);
    let mut cum = [0u64; MAX_EDGES];
    if t0 == 1 {
        cum[0] = n;
    }
    let mut wsum = [0.0f64; MAX_EDGES];
    let mut buf = [0.0f64; BLOCK];
    let mut base = from;
    while base < to {
        let m = (to - base).min(BLOCK);
        #[cfg(target_arch = "x86_64")]
        if V == AVX2 {
            // SAFETY: V == AVX2 only inside Job::run_avx2, which runs on AVX2 CPUs only; the
            // coordinate and weight arrays carry LANES padding entries, so whole groups stay
            // in bounds.
            unsafe {
                avx2::block::<SH>(
                    b,
                    base,
                    m,
                    p,
                    sh,
                    &e[kmin + t0..kmin + t1],
                    &mut cum[t0..t1],
                    &mut buf,
                );
                if W {
                    avx2::weights(b, base, m, &e[kmin..kmin + ne], &mut wsum, &buf);
                }
            };
            base += m;
            continue;
        }
        let mp = if SH {
            fill_r2::<SHIFTED>(b, base, m, p, sh, 0.0, &mut buf)
        } else {
            fill_r2::<PLAIN>(b, base, m, p, sh, 0.0, &mut buf)
        };
        let r2s = &buf[..mp];
        for t in t0..t1 {
            let ek = e[kmin + t];
            let mut acc = [0u64; LANES];
            for g in r2s.chunks_exact(LANES) {
                for (a, &r2) in acc.iter_mut().zip(g) {
                    *a += (r2 >= ek) as u64;
                }
            }
            cum[t] += acc.iter().sum::<u64>();
        }
        if W {
            let ws = &b.w[base..base + m];
            for t in 0..ne - 1 {
                let (ea, eb) = (e[kmin + t], e[kmin + t + 1]);
                let mut sw = 0.0;
                for (&r2, &w) in r2s.iter().zip(ws) {
                    sw += if r2 >= ea && r2 < eb { w } else { 0.0 };
                }
                wsum[t] += sw;
            }
        }
        base += m;
    }
    for t in 0..ne - 1 {
        add(h, kmin + t, cum[t] - cum[t + 1], wsum[t]);
    }
}

/// The AVX2 block of [`kernel_ranged`]: r^2 of 4 points at a time with exactly the
/// convention's operations (subtract, optional shift, (dx dx + dy dy) + dz dz, no fused
/// multiply-add), then for each edge a vector compare `r2 >= e` counted in 64-bit lanes.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{BLOCK, LANES, Sorted};
    use std::arch::x86_64::*;

    /// Adds to `cum[t]` the number of the `m` points from `base` with r2 >= `edges[t]`.
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn block<const SH: bool>(
        b: &Sorted,
        base: usize,
        m: usize,
        p: [f64; 3],
        sh: [f64; 3],
        edges: &[f64],
        cum: &mut [u64],
        buf: &mut [f64; BLOCK],
    ) {
        // SAFETY: base + mp <= x.len() (LANES padding entries past the last point) and
        // mp <= BLOCK, so every vector load and store is in bounds; AVX2 is present (caller).
        unsafe {
            let mp = m.div_ceil(LANES) * LANES;
            debug_assert!(base + mp <= b.x.len() && mp <= BLOCK);
            let (px, py, pz) = (
                _mm256_set1_pd(p[0]),
                _mm256_set1_pd(p[1]),
                _mm256_set1_pd(p[2]),
            );
            let (sx, sy, sz) = (
                _mm256_set1_pd(sh[0]),
                _mm256_set1_pd(sh[1]),
                _mm256_set1_pd(sh[2]),
            );
            let (x, y, z) = (
                b.x.as_ptr().add(base),
                b.y.as_ptr().add(base),
                b.z.as_ptr().add(base),
            );
            let out = buf.as_mut_ptr();
            let mut k = 0;
            while k < mp {
                let mut dx = _mm256_sub_pd(_mm256_loadu_pd(x.add(k)), px);
                let mut dy = _mm256_sub_pd(_mm256_loadu_pd(y.add(k)), py);
                let mut dz = _mm256_sub_pd(_mm256_loadu_pd(z.add(k)), pz);
                if SH {
                    dx = _mm256_add_pd(dx, sx);
                    dy = _mm256_add_pd(dy, sy);
                    dz = _mm256_add_pd(dz, sz);
                }
                let r2 = _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                    _mm256_mul_pd(dz, dz),
                );
                _mm256_storeu_pd(out.add(k), r2);
                k += 4;
            }
            buf[m..mp].fill(f64::NAN);
            for (c, &e) in cum.iter_mut().zip(edges) {
                let ev = _mm256_set1_pd(e);
                let (mut a0, mut a1) = (_mm256_setzero_si256(), _mm256_setzero_si256());
                let mut k = 0;
                while k < mp {
                    let m0 = _mm256_cmp_pd::<_CMP_GE_OQ>(_mm256_loadu_pd(out.add(k)), ev);
                    let m1 = _mm256_cmp_pd::<_CMP_GE_OQ>(_mm256_loadu_pd(out.add(k + 4)), ev);
                    // A true lane is all ones (-1 as i64): subtracting counts it.
                    a0 = _mm256_sub_epi64(a0, _mm256_castpd_si256(m0));
                    a1 = _mm256_sub_epi64(a1, _mm256_castpd_si256(m1));
                    k += 8;
                }
                let mut lanes = [0u64; 4];
                _mm256_storeu_si256(lanes.as_mut_ptr().cast(), _mm256_add_epi64(a0, a1));
                *c += lanes.iter().sum::<u64>();
            }
        }
    }

    /// Adds to `wsum[t]` the sum of the weights of the `m` points from `base` whose r^2 in
    /// `buf` (filled by [`block`], NaN past m) lies in [edges[t], edges[t + 1]), 4 lanes.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn weights(
        b: &Sorted,
        base: usize,
        m: usize,
        edges: &[f64],
        wsum: &mut [f64],
        buf: &[f64; BLOCK],
    ) {
        let mp = m.div_ceil(LANES) * LANES;
        debug_assert!(base + mp <= b.w.len() && mp <= BLOCK);
        // SAFETY: base + mp <= w.len() (LANES padding entries) and mp <= BLOCK: in bounds.
        unsafe {
            let w = b.w.as_ptr().add(base);
            let r = buf.as_ptr();
            for (t, ws) in wsum.iter_mut().enumerate().take(edges.len() - 1) {
                let (ea, eb) = (_mm256_set1_pd(edges[t]), _mm256_set1_pd(edges[t + 1]));
                let mut acc = _mm256_setzero_pd();
                let mut k = 0;
                while k < mp {
                    let r2 = _mm256_loadu_pd(r.add(k));
                    let inside = _mm256_and_pd(
                        _mm256_cmp_pd::<_CMP_GE_OQ>(r2, ea),
                        _mm256_cmp_pd::<_CMP_LT_OQ>(r2, eb),
                    );
                    acc = _mm256_add_pd(acc, _mm256_and_pd(inside, _mm256_loadu_pd(w.add(k))));
                    k += 4;
                }
                let mut lanes = [0.0f64; 4];
                _mm256_storeu_pd(lanes.as_mut_ptr(), acc);
                *ws += (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
            }
        }
    }
}

/// [`kernel_ranged`] over the points `from..` of cell `cell`: in one call, or with jackknife
/// labels one call per region run of the cell.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn ranged<const W: bool, const J: bool, const V: u8>(
    bins: &Bins,
    p: [f64; 3],
    sh: [f64; 3],
    wp: f64,
    rp: u32,
    b: &Sorted,
    cell: usize,
    from: usize,
    delta: f64,
    h: &mut Hist,
) {
    let shifted = sh != [0.0; 3];
    let mut go = |r: (usize, usize, u32)| {
        if shifted {
            kernel_ranged::<W, J, true, V>(bins, p, sh, wp, rp, b, cell, r, delta, h);
        } else {
            kernel_ranged::<W, J, false, V>(bins, p, sh, wp, rp, b, cell, r, delta, h);
        }
    };
    if J {
        for r in b.runs_of(cell, from) {
            go(r);
        }
    } else {
        go((from, b.start[cell + 1], 0));
    }
}

/// Counts of one chunk of cells of `a` against `b` (auto when `b` is `None`). `delta` bounds the
/// rounding of one separation component (see [`kernel_ranged`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn chunk<const W: bool, const J: bool, const V: u8>(
    grid: &Grid,
    bins: &Bins,
    a: &Sorted,
    b: Option<&Sorted>,
    cells: std::ops::Range<usize>,
    regions: usize,
    delta: f64,
) -> Hist {
    let nb = bins.len();
    let mut h = Hist {
        counts: vec![0; nb + 1],
        weighted: if W || J { vec![0.0; nb] } else { Vec::new() },
        involving: if J {
            vec![0.0; regions * nb]
        } else {
            Vec::new()
        },
        evaluated: 0,
    };
    let auto = b.is_none();
    let other = b.unwrap_or(a);
    let offsets = if auto { &grid.half } else { &grid.full };
    let l = grid.periodic.unwrap_or(0.0);
    let (n1, n2) = (grid.nc[1], grid.nc[2]);
    let z = [0.0; 3];
    for ci in cells {
        let (s, e) = (a.start[ci], a.start[ci + 1]);
        if s == e {
            continue;
        }
        let c3 = [ci / (n1 * n2), (ci / n2) % n1, ci % n2];
        let pt = |i: usize| {
            (
                [a.x[i], a.y[i], a.z[i]],
                if W { a.w[i] } else { 1.0 },
                if J { a.r[i] } else { 0 },
            )
        };
        if grid.wrapped {
            for cj in grid.distinct_neighbours(c3) {
                if auto && cj < ci {
                    continue;
                }
                let (s2, e2) = (other.start[cj], other.start[cj + 1]);
                for i in s..e {
                    let (p, wp, rp) = pt(i);
                    let from = if auto && cj == ci { i + 1 } else { s2 };
                    kernel::<W, J, MINIMAGE>(bins, p, z, l, wp, rp, other, from..e2, &mut h);
                }
            }
            continue;
        }
        if auto {
            for i in s..e {
                let (p, wp, rp) = pt(i);
                ranged::<W, J, V>(bins, p, z, wp, rp, other, ci, i + 1, delta, &mut h);
            }
        }
        for &o in offsets {
            let Some((cj, sh)) = grid.neighbour(c3, o) else {
                continue;
            };
            if other.start[cj] == other.start[cj + 1] {
                continue;
            }
            for i in s..e {
                let (p, wp, rp) = pt(i);
                let from = other.start[cj];
                ranged::<W, J, V>(bins, p, sh, wp, rp, other, cj, from, delta, &mut h);
            }
        }
    }
    h
}

/// One count's shared inputs; `run` picks the widest vector unit the CPU has (the results are
/// the same integers and the same f64 sums either way: no fused operations are used).
struct Job<'a> {
    grid: &'a Grid,
    bins: &'a Bins,
    a: &'a Sorted,
    b: Option<&'a Sorted>,
    regions: usize,
    delta: f64,
    kernel: Kernel,
}

impl Job<'_> {
    fn run<const W: bool, const J: bool>(&self, cells: std::ops::Range<usize>) -> Hist {
        #[cfg(target_arch = "x86_64")]
        {
            if self.kernel == Kernel::Auto && std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked just above).
                return unsafe { self.run_avx2::<W, J>(cells) };
            }
        }
        self.run_base::<W, J>(cells)
    }

    fn run_base<const W: bool, const J: bool>(&self, cells: std::ops::Range<usize>) -> Hist {
        chunk::<W, J, PORTABLE>(
            self.grid,
            self.bins,
            self.a,
            self.b,
            cells,
            self.regions,
            self.delta,
        )
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn run_avx2<const W: bool, const J: bool>(&self, cells: std::ops::Range<usize>) -> Hist {
        chunk::<W, J, AVX2>(
            self.grid,
            self.bins,
            self.a,
            self.b,
            cells,
            self.regions,
            self.delta,
        )
    }
}

/// Which inner loop counts the pairs; both give identical counts (a test checks it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Kernel {
    /// Explicit AVX2 when the CPU has it (x86-64), else portable.
    #[default]
    Auto,
    /// Portable Rust only (auto-vectorised by the compiler).
    Portable,
}

fn run(
    a: &Sample,
    b: Option<&Sample>,
    bins: &Bins,
    cfg: &Config,
    kernel: Kernel,
) -> Result<PairCounts> {
    check_common(bins, cfg)?;
    a.check("data", cfg.boundary)?;
    if let Some(b) = b {
        b.check("randoms", cfg.boundary)?;
    }
    let regions = match b {
        Some(b) => n_regions(&[a, b]),
        None => n_regions(&[a]),
    };
    let sets: Vec<&[[f64; 3]]> = match b {
        Some(b) => vec![a.pos, b.pos],
        None => vec![a.pos],
    };
    let grid = Grid::new(&sets, bins.rmax(), cfg.refine, cfg.boundary);
    // Weighted when either side has weights; then both carry explicit weights.
    let weighted = a.weights.is_some() || b.is_some_and(|b| b.weights.is_some());
    let fill = |s: &Sample| -> Sorted {
        let mut so = Sorted::new(&grid, s);
        if weighted && so.w.is_empty() {
            so.w = vec![1.0; so.x.len()];
        }
        if regions > 0 {
            if so.r.is_empty() {
                so.r = vec![0; so.x.len()];
            }
            so.label_cells();
        }
        so
    };
    let sa = fill(a);
    let sb = b.map(fill);
    let nc = grid.ncells();
    let per = nc.div_ceil(CHUNKS).max(1);
    let ranges: Vec<_> = (0..nc.div_ceil(per))
        .map(|k| k * per..((k + 1) * per).min(nc))
        .collect();
    let jk = regions > 0;
    let delta = rounding_delta(&sets, grid.periodic);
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
        .map(|r| match (weighted, jk) {
            (false, false) => job.run::<false, false>(r),
            (true, false) => job.run::<true, false>(r),
            (false, true) => job.run::<false, true>(r),
            (true, true) => job.run::<true, true>(r),
        })
        .collect();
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

/// The rounding bound of one computed separation component or box gap: each is
/// within 2u (|q| + |p| + |s|) <= 2u * 3 scale of the exact value (scale = the largest
/// |coordinate| + L), so 16 eps * scale covers both.
pub(super) fn rounding_delta(sets: &[&[[f64; 3]]], periodic: Option<f64>) -> f64 {
    let scale = sets
        .iter()
        .flat_map(|s| s.iter())
        .flat_map(|p| p.iter())
        .fold(0.0f64, |m, c| m.max(c.abs()))
        + periodic.unwrap_or(0.0);
    16.0 * f64::EPSILON * scale
}

/// Auto counts DD: every unordered pair of `s` once, in the convention of the module docs.
pub fn count_auto(s: &Sample, bins: &Bins, cfg: &Config) -> Result<PairCounts> {
    run(s, None, bins, cfg, Kernel::Auto)
}

/// [`count_auto`] with a chosen inner loop.
pub fn count_auto_with(s: &Sample, bins: &Bins, cfg: &Config, k: Kernel) -> Result<PairCounts> {
    run(s, None, bins, cfg, k)
}

/// Cross counts DR: every pair (a_i, b_j) once.
pub fn count_cross(a: &Sample, b: &Sample, bins: &Bins, cfg: &Config) -> Result<PairCounts> {
    run(a, Some(b), bins, cfg, Kernel::Auto)
}

/// [`count_cross`] with a chosen inner loop.
pub fn count_cross_with(
    a: &Sample,
    b: &Sample,
    bins: &Bins,
    cfg: &Config,
    k: Kernel,
) -> Result<PairCounts> {
    run(a, Some(b), bins, cfg, k)
}
