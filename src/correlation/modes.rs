//! Pair counts in two dimensions, as Corrfunc's `DDrppi` / `DDrppi_mocks` (projected
//! separation r_p and line-of-sight separation pi) and `DDsmu` (separation s and mu, the cosine
//! of its angle to the line of sight), and angular counts (`DDtheta`).
//!
//! Convention (exactness), extending the module [`super::pairs`]'s: d = q - p (minimum image
//! in a periodic box), s2 = (dx dx + dy dy) + dz dz. The squared line-of-sight component par2
//! is dz dz for [`Los::Z`] (Corrfunc's theory codes) and, for [`Los::Midpoint`] (its mocks:
//! the line of sight is l = p + q, the direction of the pair's midpoint seen from the origin),
//! par2 = dl dl / ll with dl = (dx lx + dy ly) + dz lz, ll = (lx lx + ly ly) + lz lz. Then
//! - r_p pi: rp2 = max(s2 - par2, 0), bin (i, j) when rp_i^2 <= rp2 < rp_{i+1}^2 and
//!   pi_j^2 <= par2 < pi_{j+1}^2 (pi bins from 0 to pimax, so pi < pimax as in Corrfunc);
//! - s mu: s_i^2 <= s2 < s_{i+1}^2 and mu_j^2 <= mu2 < mu_{j+1}^2 with mu2 = par2 / s2 (0 when
//!   s2 = 0), mu bins from 0 to mu_max (mu < mu_max, "no equality" as in Corrfunc).
//!
//! The flattened bin is i * (inner bins) + j. Every decision uses these computed values; the
//! brute force [`brute_auto2`] / [`brute_cross2`] evaluates the same function per pair.
//!
//! Method: the linked-cell grid of [`super::pairs`] with search radius
//! R = sqrt(rp_max^2 + pi_max^2) (r_p pi) or s_max (s mu), enlarged by 1e-9 relative and by
//! the rounding bound of a component: a counted pair has rp2 + par2 (or s2) below the squared
//! maximum up to rounding, so its exact separation is below R and the grid reaches it. Cells
//! whose bounding box is farther than R from a point are skipped (the same conservative box
//! range as the 1D kernel), and for r_p pi along z those outside the cylinder r_p < rp_max,
//! |pi| < pi_max (per-axis box gaps, see `Job2::reachable`); every other pair is evaluated.
//!
//! Angular counts: directions are unit vectors, theta bins become chord bins 2 sin(theta/2),
//! and the 1D counter counts the chords (its convention: chord^2 against the squared chord
//! edges), so angular counts share the fast kernel and its brute-force reference.

use super::kernel::{Avx2, Portable, Unit};
use super::pairs::{
    Bins, Boundary, Bounds, Config, Grid, Kernel, PairCounts, Sample, Sorted, Workspace, add_pair,
    axis_range, box_range, check_config, chunk_ranges, displacement, empty_flat, join, n_regions,
    norm2, rounding_delta, sorted_for,
};
use crate::error::{Error, Result};
use rayon::prelude::*;

/// The line of sight of a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Los {
    /// The z axis (Corrfunc's theory `DDrppi`, `DDsmu`: simulation boxes, x y z input).
    Z,
    /// The direction of p + q from the origin (Corrfunc's `DDrppi_mocks`, `DDsmu_mocks`: sky
    /// catalogs with the observer at the origin). Walled only.
    Midpoint,
}

/// Which two separations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Kind {
    /// Projected r_p (outer) and line-of-sight pi (inner).
    RpPi,
    /// Separation s (outer) and mu = |cos| to the line of sight (inner).
    SMu,
}

/// Two-dimensional bins: outer (r_p or s, any [`Bins`]) times inner (pi or mu, linear from 0).
#[derive(Debug, Clone)]
pub struct Bins2 {
    pub kind: Kind,
    pub los: Los,
    pub outer: Bins,
    pub inner: Bins,
}

impl Bins2 {
    /// r_p bins times `npibins` equal pi bins over [0, pimax) (Corrfunc: unit-width bins,
    /// `npibins = pimax`, by default).
    pub fn rppi(rp: Bins, pimax: f64, npibins: usize, los: Los) -> Result<Bins2> {
        if !(pimax.is_finite() && pimax > 0.0) {
            return Err(Error::param("pimax", pimax, "must be finite and > 0"));
        }
        Ok(Bins2 {
            kind: Kind::RpPi,
            los,
            outer: rp,
            inner: Bins::linear(0.0, pimax, npibins)?,
        })
    }

    /// s bins times `nmu` equal mu bins over [0, mu_max), 0 < mu_max <= 1.
    pub fn smu(s: Bins, mu_max: f64, nmu: usize, los: Los) -> Result<Bins2> {
        if !(mu_max > 0.0 && mu_max <= 1.0) {
            return Err(Error::param("mu-max", mu_max, "must be in (0, 1]"));
        }
        Ok(Bins2 {
            kind: Kind::SMu,
            los,
            outer: s,
            inner: Bins::linear(0.0, mu_max, nmu)?,
        })
    }

    /// Number of flattened bins.
    pub fn len(&self) -> usize {
        self.outer.len() * self.inner.len()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The largest exact separation of a counted pair, before rounding margins.
    pub fn reach(&self) -> f64 {
        match self.kind {
            Kind::RpPi => self.outer.rmax().hypot(self.inner.rmax()),
            Kind::SMu => self.outer.rmax(),
        }
    }

    /// The flattened bin of the pair (p, q) with displacement d = q - p, or `None`.
    #[inline(always)]
    pub fn bin(&self, p: [f64; 3], q: [f64; 3], d: [f64; 3]) -> Option<usize> {
        let (o, i) = self.coords(p, q, d);
        Bins2::in_range(&self.limits(), o, i).then(|| self.bin_in_range(o, i))
    }

    /// The pair's two binned values (outer, inner): (rp2, par2) for r_p pi, (s2, mu2) for
    /// s mu, in the convention of the module docs. [`Bins2::bin`] and the grid counter's block
    /// loop both go through this one function ([`Bins2::raw`] then [`Bins2::finish`]).
    #[inline(always)]
    pub(super) fn coords(&self, p: [f64; 3], q: [f64; 3], d: [f64; 3]) -> (f64, f64) {
        self.finish(self.raw(p, q, d))
    }

    /// The pair's s2 and par2.
    #[inline(always)]
    pub(super) fn raw(&self, p: [f64; 3], q: [f64; 3], d: [f64; 3]) -> (f64, f64) {
        let s2 = norm2(d);
        let par2 = match self.los {
            Los::Z => d[2] * d[2],
            Los::Midpoint => {
                let l = [p[0] + q[0], p[1] + q[1], p[2] + q[2]];
                let dl = (d[0] * l[0] + d[1] * l[1]) + d[2] * l[2];
                let ll = norm2(l);
                if ll > 0.0 { dl * dl / ll } else { 0.0 }
            }
        };
        (s2, par2)
    }

    /// The binned values from s2 and par2.
    #[inline(always)]
    pub(super) fn finish(&self, (s2, par2): (f64, f64)) -> (f64, f64) {
        match self.kind {
            Kind::RpPi => ((s2 - par2).max(0.0), par2),
            Kind::SMu => (s2, if s2 > 0.0 { par2 / s2 } else { 0.0 }),
        }
    }

    /// A necessary condition of [`Bins2::in_range`] on s2 and par2 without a division: both
    /// ranges for r_p pi, the s range for s mu.
    #[inline(always)]
    pub(super) fn may_count(&self, lim: &[f64; 4], (s2, par2): (f64, f64)) -> bool {
        match self.kind {
            Kind::RpPi => {
                let (o, i) = self.finish((s2, par2));
                Bins2::in_range(lim, o, i)
            }
            Kind::SMu => (s2 >= lim[0]) & (s2 < lim[1]),
        }
    }

    /// The ranges [lo, hi) of the outer and inner values: the tests of [`Bins::bin_of_r2`].
    #[inline(always)]
    pub(super) fn limits(&self) -> [f64; 4] {
        let (eo, ei) = (&self.outer.edges2, &self.inner.edges2);
        [eo[0], eo[self.outer.len()], ei[0], ei[self.inner.len()]]
    }

    /// Whether both values lie in their ranges (`lim` from [`Bins2::limits`]).
    #[inline(always)]
    pub(super) fn in_range(lim: &[f64; 4], o: f64, i: f64) -> bool {
        (o >= lim[0]) & (o < lim[1]) & (i >= lim[2]) & (i < lim[3])
    }

    /// The flattened bin of two values that pass [`Bins2::in_range`].
    #[inline(always)]
    pub(super) fn bin_in_range(&self, o: f64, i: f64) -> usize {
        self.outer.bin_in_range(o) * self.inner.len() + self.inner.bin_in_range(i)
    }

    /// Expected counts of N uniform points in a periodic box of volume V (z line of sight):
    /// N(N-1)/2 x the volume of the bin / V, the volume pi (rp_b^2 - rp_a^2) 2 (pi_b - pi_a)
    /// for r_p pi and 4 pi/3 (s_b^3 - s_a^3) (mu_b - mu_a) for s mu (|mu| is uniform).
    pub fn analytic_fraction(&self, volume: f64) -> Vec<f64> {
        let (eo, ei) = (self.outer.edges(), self.inner.edges());
        let mut v = Vec::with_capacity(self.len());
        for o in eo.windows(2) {
            for i in ei.windows(2) {
                let vol = match self.kind {
                    Kind::RpPi => {
                        std::f64::consts::PI * (o[1] * o[1] - o[0] * o[0]) * 2.0 * (i[1] - i[0])
                    }
                    Kind::SMu => super::estimators::shell_volume(o[0], o[1]) * (i[1] - i[0]),
                };
                v.push(vol / volume);
            }
        }
        v
    }

    fn check(&self, cfg: &Config) -> Result<()> {
        if let Some(l) = check_config(cfg)? {
            if self.los == Los::Midpoint {
                return Err(Error::param(
                    "los",
                    "midpoint",
                    "the midpoint line of sight needs an observer: walled (sky) samples only",
                ));
            }
            if self.reach() > 0.5 * l {
                return Err(Error::param(
                    "rmax",
                    self.reach(),
                    format!(
                        "the largest separation counted (sqrt(rp_max^2 + pi_max^2) or s_max) \
                         must be <= half the periodic box side {l} (minimum image)"
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Pair counts in flattened 2D bins (`counts[i * inner + j]`); `edges` holds the outer edges.
///
/// ```
/// use voronet::correlation::modes::brute_auto2;
/// use voronet::correlation::{Bins, Bins2, Boundary, Config, Los, Sample, count_auto2};
/// let pos = voronet::correlation::randoms::uniform_box(1500, [0.0; 3], [60.0; 3], 4)?;
/// let s = Sample::new(&pos);
/// // Corrfunc's DDrppi: log r_p bins, unit pi bins to pi_max = 10, line of sight along z.
/// let bins = Bins2::rppi(Bins::log(0.5, 12.0, 6)?, 10.0, 10, Los::Z)?;
/// let cfg = Config { boundary: Boundary::Periodic(60.0), refine: 0 };
/// assert_eq!(count_auto2(&s, &bins, &cfg)?.counts, brute_auto2(&s, &bins, &cfg)?.counts);
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn count_auto2(s: &Sample, bins: &Bins2, cfg: &Config) -> Result<PairCounts> {
    Workspace::new().count_auto2(s, bins, cfg)
}

/// Cross counts in flattened 2D bins.
pub fn count_cross2(a: &Sample, b: &Sample, bins: &Bins2, cfg: &Config) -> Result<PairCounts> {
    Workspace::new().count_cross2(a, b, bins, cfg)
}

/// [`count_auto2`] with a chosen inner loop (s mu along z: explicit AVX2 or portable; the
/// other modes have the portable loop only). Every choice gives identical counts.
pub fn count_auto2_with(s: &Sample, bins: &Bins2, cfg: &Config, k: Kernel) -> Result<PairCounts> {
    run2(s, None, bins, cfg, k, &mut Workspace::new())
}

/// [`count_cross2`] with a chosen inner loop.
pub fn count_cross2_with(
    a: &Sample,
    b: &Sample,
    bins: &Bins2,
    cfg: &Config,
    k: Kernel,
) -> Result<PairCounts> {
    run2(a, Some(b), bins, cfg, k, &mut Workspace::new())
}

impl Workspace {
    /// [`count_auto2`] in this workspace's buffers.
    pub fn count_auto2(&mut self, s: &Sample, bins: &Bins2, cfg: &Config) -> Result<PairCounts> {
        run2(s, None, bins, cfg, Kernel::Auto, self)
    }

    /// [`count_cross2`] in this workspace's buffers.
    pub fn count_cross2(
        &mut self,
        a: &Sample,
        b: &Sample,
        bins: &Bins2,
        cfg: &Config,
    ) -> Result<PairCounts> {
        run2(a, Some(b), bins, cfg, Kernel::Auto, self)
    }

    /// [`count_theta_auto`] in this workspace's buffers.
    pub fn count_theta_auto(&mut self, s: &Sample, theta_deg: &Bins) -> Result<PairCounts> {
        let mut c = self.count_auto(s, &chord_bins(theta_deg)?, &Config::default())?;
        c.edges = theta_deg.edges().to_vec();
        Ok(c)
    }

    /// [`count_theta_cross`] in this workspace's buffers.
    pub fn count_theta_cross(
        &mut self,
        a: &Sample,
        b: &Sample,
        theta_deg: &Bins,
    ) -> Result<PairCounts> {
        let mut c = self.count_cross(a, b, &chord_bins(theta_deg)?, &Config::default())?;
        c.edges = theta_deg.edges().to_vec();
        Ok(c)
    }
}

/// O(N^2) reference of [`count_auto2`].
pub fn brute_auto2(s: &Sample, bins: &Bins2, cfg: &Config) -> Result<PairCounts> {
    brute2(s, None, bins, cfg)
}

/// O(N M) reference of [`count_cross2`].
pub fn brute_cross2(a: &Sample, b: &Sample, bins: &Bins2, cfg: &Config) -> Result<PairCounts> {
    brute2(a, Some(b), bins, cfg)
}

/// Checks the inputs; returns the number of regions and the points' bounds.
fn validate(a: &Sample, b: Option<&Sample>, bins: &Bins2, cfg: &Config) -> Result<(usize, Bounds)> {
    bins.check(cfg)?;
    let mut bounds = a.check("data", cfg.boundary)?;
    if let Some(b) = b {
        bounds = join(bounds, b.check("randoms", cfg.boundary)?);
    }
    let regions = match b {
        Some(b) => n_regions(&[a, b]),
        None => n_regions(&[a]),
    };
    Ok((regions, bounds))
}

fn brute2(a: &Sample, b: Option<&Sample>, bins: &Bins2, cfg: &Config) -> Result<PairCounts> {
    let (regions, _) = validate(a, b, bins, cfg)?;
    let mut out = empty_flat(bins.outer.edges().to_vec(), bins.len(), regions);
    let other = b.unwrap_or(a);
    for i in 0..a.pos.len() {
        let from = if b.is_none() { i + 1 } else { 0 };
        for j in from..other.pos.len() {
            out.evaluated += 1;
            let (p, q) = (a.pos[i], other.pos[j]);
            if let Some(k) = bins.bin(p, q, displacement(p, q, cfg.boundary)) {
                let w = a.weight(i) * other.weight(j);
                add_pair(&mut out, k, w, a.region(i), other.region(j));
            }
        }
    }
    Ok(out)
}

/// Points per block of the 2D pair loop (indices kept in a u8).
const BLOCK2: usize = 16;

/// Everything one chunk of the 2D count reads.
struct Job2<'a> {
    grid: &'a Grid,
    bins: &'a Bins2,
    a: &'a Sorted,
    b: Option<&'a Sorted>,
    regions: usize,
    delta: f64,
    /// Squared search radius with its margins.
    reach2: f64,
    weighted: bool,
    /// [`Bins2::limits`] of `bins`, read once (per (point, cell) call it was 4 bounds-checked
    /// loads).
    lim: [f64; 4],
    /// The explicit AVX2 pair values (s mu along z only) when chosen and present.
    avx2: Option<Avx2>,
}

impl Job2<'_> {
    /// Counts the pairs of the points `ar` of `a` with the points `q.0..q.1` of `b` (one cell),
    /// displaced by `sh` (MI: the minimum image in a cube of side `l` instead), pair by pair
    /// in the order point of `a`, then point of `b`. `tri`: `ar` lies in `q` (the same cell)
    /// and each point takes only the later ones. BOX: a point of `a` whose
    /// [`Job2::reachable`] test against the box `bb` fails is skipped.
    ///
    /// One call per cell pair (the cells hold about 5 points: a call per point of `a` cost
    /// more than its pairs). Per point, in blocks of `BLOCK2` points of `b`: the two values of
    /// every pair ([`Bins2::raw`]) into arrays, a branch-free compaction of those that may
    /// count, then their bins by the lookup tables.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn cells<const MI: bool, const BOX: bool, V: Unit>(
        &self,
        unit: V,
        out: &mut PairCounts,
        ar: std::ops::Range<usize>,
        q: (usize, usize),
        sh: [f64; 3],
        l: f64,
        tri: bool,
        bb: &[f64; 6],
    ) {
        let a = self.a;
        let b = self.b.unwrap_or(self.a);
        let (bx, by, bz) = (&b.x[q.0..q.1], &b.y[q.0..q.1], &b.z[q.0..q.1]);
        let n = bx.len();
        let (by, bz) = (&by[..n], &bz[..n]);
        let plain = !self.weighted && self.regions == 0;
        let lim = self.lim;
        let mut vo = [0.0f64; BLOCK2];
        let mut vi = [0.0f64; BLOCK2];
        let mut idx = [0u8; BLOCK2];
        for i in ar {
            let p = [a.x[i], a.y[i], a.z[i]];
            if BOX && !self.reachable(bb, p, sh) {
                continue;
            }
            let from = if tri { i + 1 - q.0 } else { 0 };
            if from >= n {
                continue;
            }
            out.evaluated += (n - from) as u64;
            let wp = if self.weighted { a.w[i] } else { 1.0 };
            let rp = if self.regions > 0 { a.r[i] } else { 0 };
            let mut base = from;
            while base < n {
                let m = (n - base).min(BLOCK2);
                let (xs, ys, zs) = (
                    &bx[base..base + m],
                    &by[base..base + m],
                    &bz[base..base + m],
                );
                let (mut kept, mut k0) = (0, 0);
                #[cfg(target_arch = "x86_64")]
                if !MI && let Some(t) = unit.avx2() {
                    // SAFETY: `t` proves AVX2 (this path is compiled inside `chunk_avx2`).
                    (kept, k0) = unsafe {
                        avx2::smu_z(t, p, sh, (xs, ys, zs), lim, &mut vo, &mut vi, &mut idx)
                    };
                }
                for k in k0..m {
                    let qq = [xs[k], ys[k], zs[k]];
                    let d = if MI {
                        displacement(p, qq, Boundary::Periodic(l))
                    } else {
                        let d = displacement(p, qq, Boundary::Walled);
                        [d[0] + sh[0], d[1] + sh[1], d[2] + sh[2]]
                    };
                    let r = self.bins.raw(p, qq, d);
                    // kept <= k < BLOCK2 (a power of two): the mask only drops the bounds check.
                    (vo[kept & (BLOCK2 - 1)], vi[kept & (BLOCK2 - 1)]) = r;
                    idx[kept & (BLOCK2 - 1)] = k as u8;
                    kept += usize::from(self.bins.may_count(&lim, r));
                }
                for t in 0..kept {
                    let (o, iv) = self.bins.finish((vo[t], vi[t]));
                    if !Bins2::in_range(&lim, o, iv) {
                        continue;
                    }
                    let k = self.bins.bin_in_range(o, iv);
                    if plain {
                        // Plain counts: the weighted sums are the counts (set once at the end).
                        out.counts[k] += 1;
                        continue;
                    }
                    let j = q.0 + base + idx[t] as usize;
                    let w = if self.weighted { wp * b.w[j] } else { 1.0 };
                    let rq = if self.regions > 0 { b.r[j] } else { 0 };
                    add_pair(out, k, w, rp, rq);
                }
                base += m;
            }
        }
    }

    /// False when no point of the box `bb` (shifted by `sh`) can make a counted pair with p:
    /// beyond the search radius, or, for r_p pi along z, outside the cylinder. Along z the
    /// computed par2 = fl(dz dz) >= gz^2 (1 - u) and rp2 = fl(s2 - par2) >= G (1 - 4u) - u par2
    /// (G = gx^2 + gy^2, gx, gy, gz the per-axis lower bounds of [`axis_range`]), and a counted
    /// pair has par2 < pimax^2: so the box is skipped only when every pair has par2 >= pimax^2
    /// or rp2 >= rp_max^2.
    #[inline(always)]
    fn reachable(&self, bb: &[f64; 6], p: [f64; 3], sh: [f64; 3]) -> bool {
        let (lo2, _) = box_range::<true>(bb, p, sh, self.delta);
        if lo2 >= self.reach2 {
            return false;
        }
        if self.bins.kind == Kind::RpPi && self.bins.los == Los::Z {
            let g = |d| axis_range::<true>(bb, p, sh, self.delta, d).0;
            let (gx, gy, gz) = (g(0), g(1), g(2));
            let pi2 = self.bins.inner.edges2[self.bins.inner.len()];
            let rp2 = self.bins.outer.edges2[self.bins.outer.len()];
            if gz * gz * (1.0 - 1e-14) >= pi2
                || (gx * gx + gy * gy) * (1.0 - 1e-14) - 1e-15 * pi2 >= rp2
            {
                return false;
            }
        }
        true
    }

    fn chunk(&self, cells: std::ops::Range<usize>) -> PairCounts {
        #[cfg(target_arch = "x86_64")]
        if let Some(t) = self.avx2 {
            // SAFETY: chunk_avx2 is compiled for AVX2, and `t` proves the CPU has it.
            return unsafe { self.chunk_avx2(cells, t) };
        }
        self.chunk_on(cells, Portable)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn chunk_avx2(&self, cells: std::ops::Range<usize>, t: Avx2) -> PairCounts {
        self.chunk_on(cells, t)
    }

    #[inline(always)]
    fn chunk_on<V: Unit>(&self, cells: std::ops::Range<usize>, unit: V) -> PairCounts {
        let g = self.grid;
        let mut out = empty_flat(Vec::new(), self.bins.len(), self.regions);
        let auto = self.b.is_none();
        let (a, other) = (self.a, self.b.unwrap_or(self.a));
        let offsets = if auto { &g.half } else { &g.full };
        let (n1, n2) = (g.nc[1], g.nc[2]);
        let (z, bb0, l) = ([0.0; 3], [0.0; 6], g.periodic.unwrap_or(0.0));
        for ci in cells {
            let (s, e) = (a.start[ci], a.start[ci + 1]);
            if s == e {
                continue;
            }
            let c3 = [ci / (n1 * n2), (ci / n2) % n1, ci % n2];
            if g.wrapped {
                for cj in g.distinct_neighbours(c3) {
                    if auto && cj < ci {
                        continue;
                    }
                    let (s2, e2) = (other.start[cj], other.start[cj + 1]);
                    let tri = auto && cj == ci;
                    self.cells::<true, false, V>(unit, &mut out, s..e, (s2, e2), z, l, tri, &bb0);
                }
                continue;
            }
            if auto {
                self.cells::<false, false, V>(unit, &mut out, s..e, (s, e), z, 0.0, true, &bb0);
            }
            for &o in offsets {
                let Some((cj, sh)) = g.neighbour(c3, o) else {
                    continue;
                };
                let (s2, e2) = (other.start[cj], other.start[cj + 1]);
                if s2 == e2 {
                    continue;
                }
                let bb = &other.bbox[cj];
                self.cells::<false, true, V>(unit, &mut out, s..e, (s2, e2), sh, 0.0, false, bb);
            }
        }
        out
    }
}

fn run2(
    a: &Sample,
    b: Option<&Sample>,
    bins: &Bins2,
    cfg: &Config,
    kernel: Kernel,
    ws: &mut Workspace,
) -> Result<PairCounts> {
    let (regions, bounds) = validate(a, b, bins, cfg)?;
    let sets: Vec<&[[f64; 3]]> = match b {
        Some(b) => vec![a.pos, b.pos],
        None => vec![a.pos],
    };
    let periodic = match cfg.boundary {
        Boundary::Periodic(l) => Some(l),
        Boundary::Walled => None,
    };
    let delta = rounding_delta(bounds, periodic);
    // A counted pair has computed rp2 + par2 (or s2) < reach^2 up to a few ulps, and its
    // computed components are within delta of the exact ones: reach (1 + 1e-9) + 2 delta
    // bounds its exact separation.
    let reach = bins.reach() * (1.0 + 1e-9) + 2.0 * delta;
    // (A reach above L/2 by the margins alone makes the grid take its wrapped path, which
    // uses the minimum image per pair: still exact.)
    let grid = Grid::new(
        &sets,
        bounds,
        reach,
        cfg.refine,
        cfg.boundary,
        super::grid::MIN_PER_CELL_2D,
    );
    let weighted = a.weights.is_some() || b.is_some_and(|b| b.weights.is_some());
    // (every non-empty cell's bounding box is read)
    let sa = sorted_for(&grid, a, weighted, regions, false, 0, ws);
    let sb = b.map(|b| sorted_for(&grid, b, weighted, regions, false, 0, ws));
    let job = Job2 {
        grid: &grid,
        bins,
        a: &sa,
        b: sb.as_ref(),
        regions,
        delta,
        reach2: reach * reach * (1.0 + 1e-12),
        weighted,
        lim: bins.limits(),
        avx2: if bins.kind == Kind::SMu && bins.los == Los::Z && kernel != Kernel::Portable {
            Avx2::detect()
        } else {
            None
        },
    };
    let parts: Vec<PairCounts> = chunk_ranges(grid.ncells())
        .into_par_iter()
        // One task per chunk (see `pairs::run`: equal halves of the walled grid are unequal work).
        .with_max_len(1)
        .map(|r| job.chunk(r))
        .collect();
    ws.keep(sa);
    if let Some(sb) = sb {
        ws.keep(sb);
    }
    let mut out = empty_flat(bins.outer.edges().to_vec(), bins.len(), regions);
    for h in &parts {
        out.evaluated += h.evaluated;
        for (o, c) in out.counts.iter_mut().zip(&h.counts) {
            *o += c;
        }
        for (o, c) in out.weighted.iter_mut().zip(&h.weighted) {
            *o += c;
        }
        for (o, c) in out.involving.iter_mut().zip(&h.involving) {
            *o += c;
        }
    }
    if !weighted && regions == 0 {
        out.weighted = out.counts.iter().map(|&c| c as f64).collect();
    }
    Ok(out)
}

/// The explicit AVX2 pair values of the s mu count along z.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Avx2, BLOCK2};
    use std::arch::x86_64::*;

    /// The first 4 floor(m / 4) of the block's m points `q` (m <= BLOCK2) against p shifted
    /// by `sh`, 4 at a time: the same values and compaction as the scalar loop of
    /// `Job2::cells` (s2 = (dx dx + dy dy) + dz dz and par2 = dz dz of [`super::Bins2::raw`]
    /// along z, kept when lim[0] <= s2 < lim[1], [`super::Bins2::may_count`] of s mu), each
    /// component formed negated, -dx = fl(fl(p - q) - s), exactly -dx under round-to-nearest,
    /// so every square, s2 and par2 is the scalar one bit for bit (no fused multiply-add).
    /// Returns the number kept and the first point left to the scalar loop.
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn smu_z(
        _proof: Avx2,
        p: [f64; 3],
        sh: [f64; 3],
        q: (&[f64], &[f64], &[f64]),
        lim: [f64; 4],
        vo: &mut [f64; BLOCK2],
        vi: &mut [f64; BLOCK2],
        idx: &mut [u8; BLOCK2],
    ) -> (usize, usize) {
        let (xs, ys, zs) = q;
        let m = xs.len().min(ys.len()).min(zs.len()).min(BLOCK2);
        let mut kept = 0;
        let mut k = 0;
        // SAFETY: every load reads 4 entries from k with k + 4 <= m <= each slice's length;
        // AVX2 is present (the proof).
        unsafe {
            let pv = p.map(|c| _mm256_set1_pd(c));
            let sv = sh.map(|c| _mm256_set1_pd(c));
            let (lo, hi) = (_mm256_set1_pd(lim[0]), _mm256_set1_pd(lim[1]));
            let mut s2a = [0.0f64; 4];
            let mut p2a = [0.0f64; 4];
            while k + 4 <= m {
                let dx = _mm256_sub_pd(
                    _mm256_sub_pd(pv[0], _mm256_loadu_pd(xs.as_ptr().add(k))),
                    sv[0],
                );
                let dy = _mm256_sub_pd(
                    _mm256_sub_pd(pv[1], _mm256_loadu_pd(ys.as_ptr().add(k))),
                    sv[1],
                );
                let dz = _mm256_sub_pd(
                    _mm256_sub_pd(pv[2], _mm256_loadu_pd(zs.as_ptr().add(k))),
                    sv[2],
                );
                let par2 = _mm256_mul_pd(dz, dz);
                let s2 = _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                    par2,
                );
                let ok = _mm256_and_pd(
                    _mm256_cmp_pd::<_CMP_GE_OQ>(s2, lo),
                    _mm256_cmp_pd::<_CMP_LT_OQ>(s2, hi),
                );
                let mask = _mm256_movemask_pd(ok) as usize;
                _mm256_storeu_pd(s2a.as_mut_ptr(), s2);
                _mm256_storeu_pd(p2a.as_mut_ptr(), par2);
                for l in 0..4 {
                    // kept <= k + l < BLOCK2 (a power of two): the mask only drops the check.
                    vo[kept & (BLOCK2 - 1)] = s2a[l];
                    vi[kept & (BLOCK2 - 1)] = p2a[l];
                    idx[kept & (BLOCK2 - 1)] = (k + l) as u8;
                    kept += (mask >> l) & 1;
                }
                k += 4;
            }
        }
        (kept, k)
    }
}

/// Chord bins of angular bins: theta edges in degrees (0 <= theta <= 180) to 2 sin(theta/2).
pub fn chord_bins(theta_deg: &Bins) -> Result<Bins> {
    if theta_deg.rmax() > 180.0 {
        return Err(Error::param(
            "theta",
            theta_deg.rmax(),
            "angular separations are at most 180 degrees",
        ));
    }
    Bins::new(
        theta_deg
            .edges()
            .iter()
            .map(|t| 2.0 * (0.5 * t.to_radians()).sin())
            .collect(),
    )
}

/// Unit vectors of (RA, Dec) in degrees.
pub fn directions(ra: &[f64], dec: &[f64]) -> Vec<[f64; 3]> {
    ra.iter()
        .zip(dec)
        .map(|(&a, &d)| crate::catalog::coords::unit_vector(a, d))
        .collect()
}

/// Angular auto counts: `s` holds unit vectors ([`directions`]), bins in degrees.
pub fn count_theta_auto(s: &Sample, theta_deg: &Bins) -> Result<PairCounts> {
    Workspace::new().count_theta_auto(s, theta_deg)
}

/// Angular cross counts of unit vectors, bins in degrees.
pub fn count_theta_cross(a: &Sample, b: &Sample, theta_deg: &Bins) -> Result<PairCounts> {
    Workspace::new().count_theta_cross(a, b, theta_deg)
}
