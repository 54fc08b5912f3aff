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
//! structure-of-arrays; auto counts visit only half of the neighbour offsets; a bin is found in
//! constant time from a lookup table on r^2 followed by an exact edge correction; the cells are
//! cut into a fixed number of chunks (independent of the thread count) whose histograms are
//! summed in chunk order, so counts and weighted sums are identical for any thread count.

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
        if edges2.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::param(
                "bins",
                format!("{edges:?}"),
                "edges too close: squares not increasing",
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
    fn check(&self, what: &'static str, boundary: Boundary) -> Result<()> {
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
    fn weight(&self, i: usize) -> f64 {
        self.weights.map_or(1.0, |w| w[i])
    }
    fn region(&self, i: usize) -> u32 {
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

/// Counting options.
#[derive(Debug, Clone, Copy)]
pub struct Config {
    pub boundary: Boundary,
    /// Cells are at least r_max/refine wide (1..=8); 0 chooses: the largest refine in 1..=4
    /// leaving at least 2 points per cell on average (measured best on the bench workloads).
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

#[inline(always)]
fn sep2(a: [f64; 3], b: [f64; 3], boundary: Boundary) -> f64 {
    let (mut dx, mut dy, mut dz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    if let Boundary::Periodic(l) = boundary {
        let h = 0.5 * l;
        dx = min_image(dx, l, h);
        dy = min_image(dy, l, h);
        dz = min_image(dz, l, h);
    }
    (dx * dx + dy * dy) + dz * dz
}

fn check_common(bins: &Bins, cfg: &Config) -> Result<()> {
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

fn n_regions(samples: &[&Sample]) -> usize {
    samples
        .iter()
        .filter_map(|s| {
            s.regions
                .map(|r| r.iter().map(|&x| x as usize + 1).max().unwrap_or(0))
        })
        .max()
        .unwrap_or(0)
}

fn empty_counts(bins: &Bins, regions: usize) -> PairCounts {
    let nb = bins.len();
    PairCounts {
        edges: bins.edges.clone(),
        counts: vec![0; nb],
        weighted: vec![0.0; nb],
        regions,
        involving: vec![0.0; regions * nb],
        evaluated: 0,
    }
}

fn add_pair(out: &mut PairCounts, b: usize, w: f64, ra: u32, rb: u32) {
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
struct Grid {
    lo: [f64; 3],
    inv: [f64; 3],
    nc: [usize; 3],
    periodic: Option<f64>,
    /// Offsets (dx, dy, dz) within reach; `half` keeps those lexicographically > 0.
    full: Vec<[i64; 3]>,
    half: Vec<[i64; 3]>,
    /// Periodic grid too small for distinct images (nc < 2 reach + 1 on some axis): neighbour
    /// cells are deduplicated and separations use the minimum image directly.
    wrapped: bool,
}

impl Grid {
    fn new(points: &[&[[f64; 3]]], rmax: f64, refine: usize, boundary: Boundary) -> Grid {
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
        let refine = if refine > 0 {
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
                    n as f64 / cells >= 2.0
                })
                .unwrap_or(1)
        };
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
    fn distinct_neighbours(&self, c: [usize; 3]) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .full
            .iter()
            .filter_map(|&o| self.neighbour(c, o).map(|(j, _)| j))
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    fn ncells(&self) -> usize {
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
    fn neighbour(&self, c: [usize; 3], o: [i64; 3]) -> Option<(usize, [f64; 3])> {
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
struct Sorted {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    w: Vec<f64>,
    r: Vec<u32>,
    start: Vec<usize>,
}

impl Sorted {
    fn new(grid: &Grid, s: &Sample) -> Sorted {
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
        Sorted {
            x: order.iter().map(|&i| s.pos[i][0]).collect(),
            y: order.iter().map(|&i| s.pos[i][1]).collect(),
            z: order.iter().map(|&i| s.pos[i][2]).collect(),
            w: if s.weights.is_some() {
                order.iter().map(|&i| s.weight(i)).collect()
            } else {
                Vec::new()
            },
            r: if s.regions.is_some() {
                order.iter().map(|&i| s.region(i)).collect()
            } else {
                Vec::new()
            },
            start,
        }
    }
}

/// Histogram of one chunk: counts (with an overflow slot), weights and regions when asked.
struct Hist {
    counts: Vec<u64>,
    weighted: Vec<f64>,
    involving: Vec<f64>,
    evaluated: u64,
}

const BLOCK: usize = 64;
/// Chunks of cells per count: fixed, so results do not depend on the thread count.
const CHUNKS: usize = 256;

/// How a separation is formed: plain q - p, a periodic image fl(fl(q - p) + shift), or the
/// minimum image of fl(q - p) (the reference's arithmetic in every case).
const PLAIN: u8 = 0;
const SHIFTED: u8 = 1;
const MINIMAGE: u8 = 2;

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
    let half = 0.5 * l;
    let (xs, ys, zs) = (
        &b.x[range.clone()],
        &b.y[range.clone()],
        &b.z[range.clone()],
    );
    h.evaluated += xs.len() as u64;
    let (r2lo, r2hi) = (bins.edges2[0], bins.edges2[nb]);
    let mut buf = [0.0f64; BLOCK];
    let mut val = [0.0f64; BLOCK];
    let mut idx = [0u8; BLOCK];
    let mut base = 0;
    while base < xs.len() {
        let m = (xs.len() - base).min(BLOCK);
        let (bx, by, bz) = (
            &xs[base..base + m],
            &ys[base..base + m],
            &zs[base..base + m],
        );
        #[allow(clippy::needless_range_loop)] // indexed form vectorises
        for k in 0..m {
            let (mut dx, mut dy, mut dz) = (bx[k] - p[0], by[k] - p[1], bz[k] - p[2]);
            if MODE == SHIFTED {
                dx += sh[0];
                dy += sh[1];
                dz += sh[2];
            } else if MODE == MINIMAGE {
                dx = min_image(dx, l, half);
                dy = min_image(dy, l, half);
                dz = min_image(dz, l, half);
            }
            buf[k] = (dx * dx + dy * dy) + dz * dz;
        }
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
            h.counts[bin] += 1;
            if W || J {
                let q = range.start + base + idx[t] as usize;
                let w = if W { wp * b.w[q] } else { 1.0 };
                h.weighted[bin] += w;
                if J {
                    let rq = b.r[q];
                    h.involving[rp as usize * nb + bin] += w;
                    if rq != rp {
                        h.involving[rq as usize * nb + bin] += w;
                    }
                }
            }
        }
        base += m;
    }
}

/// Counts of one chunk of cells of `a` against `b` (auto when `b` is `None`).
fn chunk<const W: bool, const J: bool>(
    grid: &Grid,
    bins: &Bins,
    a: &Sorted,
    b: Option<&Sorted>,
    cells: std::ops::Range<usize>,
    regions: usize,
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
                kernel::<W, J, PLAIN>(bins, p, z, l, wp, rp, other, i + 1..e, &mut h);
            }
        }
        for &o in offsets {
            let Some((cj, sh)) = grid.neighbour(c3, o) else {
                continue;
            };
            let (s2, e2) = (other.start[cj], other.start[cj + 1]);
            if s2 == e2 {
                continue;
            }
            for i in s..e {
                let (p, wp, rp) = pt(i);
                if sh == z {
                    kernel::<W, J, PLAIN>(bins, p, z, l, wp, rp, other, s2..e2, &mut h);
                } else {
                    kernel::<W, J, SHIFTED>(bins, p, sh, l, wp, rp, other, s2..e2, &mut h);
                }
            }
        }
    }
    h
}

fn run(a: &Sample, b: Option<&Sample>, bins: &Bins, cfg: &Config) -> Result<PairCounts> {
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
        if regions > 0 && so.r.is_empty() {
            so.r = vec![0; so.x.len()];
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
    let hists: Vec<Hist> = ranges
        .into_par_iter()
        .map(|r| match (weighted, jk) {
            (false, false) => chunk::<false, false>(&grid, bins, &sa, sb.as_ref(), r, regions),
            (true, false) => chunk::<true, false>(&grid, bins, &sa, sb.as_ref(), r, regions),
            (false, true) => chunk::<false, true>(&grid, bins, &sa, sb.as_ref(), r, regions),
            (true, true) => chunk::<true, true>(&grid, bins, &sa, sb.as_ref(), r, regions),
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

/// Auto counts DD: every unordered pair of `s` once, in the convention of the module docs.
pub fn count_auto(s: &Sample, bins: &Bins, cfg: &Config) -> Result<PairCounts> {
    run(s, None, bins, cfg)
}

/// Cross counts DR: every pair (a_i, b_j) once.
pub fn count_cross(a: &Sample, b: &Sample, bins: &Bins, cfg: &Config) -> Result<PairCounts> {
    run(a, Some(b), bins, cfg)
}
