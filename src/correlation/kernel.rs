//! The inner loops of the 1D pair counter: per (point, cell) the conservative range of r^2
//! from the cell's bounding box, whole-cell counts inside one bin, vector compare-and-count
//! against the edges in range (explicit AVX-512 or AVX2, runtime-detected, or portable), lookup-
//! table binning for wide ranges, and the chunk loop over cells.

use super::bins::Bins;
use super::grid::{Grid, Sorted};
use super::pairs::min_image;

/// One point of the first sample as the kernels see it: position, the periodic shift of the
/// neighbour cell being visited, weight and jackknife region.
#[derive(Debug, Clone, Copy)]
pub(super) struct Probe {
    pub(super) p: [f64; 3],
    pub(super) sh: [f64; 3],
    pub(super) w: f64,
    pub(super) r: u32,
}

impl Probe {
    /// Adds `count` pairs between the probe and points of region `rq` to bin k of `h`; `w` is
    /// the sum of those points' weights (read only when weighted: the pairs' weight is then
    /// the probe's weight times it, and otherwise `count`).
    #[inline(always)]
    fn add<const W: bool, const J: bool>(
        &self,
        h: &mut Hist,
        nb: usize,
        k: usize,
        count: u64,
        w: f64,
        rq: u32,
    ) {
        let w = if W { self.w * w } else { count as f64 };
        h.add::<W, J>(nb, k, count, w, self.r, rq);
    }
}

/// Histogram of one chunk: counts (with an overflow slot), weights and regions when asked.
pub(super) struct Hist {
    pub(super) counts: Vec<u64>,
    pub(super) weighted: Vec<f64>,
    pub(super) involving: Vec<f64>,
    pub(super) evaluated: u64,
}

impl Hist {
    /// Adds `count` pairs of total weight `w` to bin k (of `nb`); with J, to the jackknife sums
    /// of the regions rp and (if different) rq of their two members.
    #[inline(always)]
    pub(super) fn add<const W: bool, const J: bool>(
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

pub(super) const BLOCK: usize = 64;
/// Chunks of cells per count: fixed, so results do not depend on the thread count.
pub(super) const CHUNKS: usize = 256;

/// How a separation is formed: plain q - p, a periodic image fl(fl(q - p) + shift), or the
/// minimum image of fl(q - p) (the reference's arithmetic in every case).
pub(super) const PLAIN: u8 = 0;
pub(super) const SHIFTED: u8 = 1;
pub(super) const MINIMAGE: u8 = 2;

/// Fills `buf[..mp]` with the r^2 from p to the points `base..base + m` of `b` (mp = m rounded
/// up to whole groups of LANES: the arrays carry LANES padding entries; the extra values are
/// set to NaN, which no comparison counts). MODE: plain, shifted by `sh`, or minimum image in
/// a cube of side `l`, always the convention's arithmetic. Returns mp.
#[inline(always)]
pub(super) fn fill_r2<const MODE: u8>(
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
pub(super) fn kernel<const W: bool, const J: bool, const MODE: u8>(
    bins: &Bins,
    pr: &Probe,
    l: f64,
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
        fill_r2::<MODE>(b, range.start + base, m, pr.p, pr.sh, l, &mut buf);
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
            let rq = if J { b.r[q] } else { 0 };
            pr.add::<W, J>(h, nb, bin, 1, if W { b.w[q] } else { 0.0 }, rq);
        }
        base += m;
    }
}

/// The convention's r^2 from p to point q of `b` (shifted by `sh` when SH), each component
/// formed negated: -dx = fl(fl(p - q) - s) is exactly the negation of dx = fl(fl(q - p) + s)
/// (round-to-nearest is symmetric), so the square and r^2 are the convention's bit for bit,
/// and the point's coordinate is the subtraction's second operand (a memory operand).
#[inline(always)]
fn r2_at<const SH: bool>(b: &Sorted, q: usize, p: [f64; 3], sh: [f64; 3]) -> f64 {
    let mut d = [p[0] - b.x[q], p[1] - b.y[q], p[2] - b.z[q]];
    if SH {
        for (c, s) in d.iter_mut().zip(sh) {
            *c -= s;
        }
    }
    (d[0] * d[0] + d[1] * d[1]) + d[2] * d[2]
}

/// Runs of at most this many points are binned pair by pair without the bounding-box range:
/// on the 32 log bins to 16 Mpc/h bench (about 2 points per cell) 1.5x faster than 0 or 4
/// (8 and 16 equal).
pub(super) const SMALL_RUN: usize = 8;
/// Edges tested by compare-and-count per (point, cell) pair; wider spans use the lookup table.
pub(super) const MAX_EDGES: usize = 16;
/// Edges tested by the AVX2 compare-and-count of a range over more than `MAX_EDGES` edges
/// (unweighted, no jackknife): its top ones, the points below them binned by the lookup table.
/// Callgrind on the bench (walled): 16 -> 24 gives 40 linear bins 10.41e9 -> 9.58e9
/// instructions (-8%), 40 log bins 4.44e9 -> 4.50e9 (+1.3%); 12 is worse for both.
pub(super) const SPLIT_EDGES: usize = 24;
/// The same with AVX-512 (a compare into a mask register and a popcount per edge).
pub(super) const MAX_EDGES_512: usize = 48;
/// Proof that the CPU has AVX2: [`Avx2::detect`] is the only way to make one, so the AVX2
/// block runs only where a value of this type reached it (checked by the type system, not by
/// a convention on a constant).
#[derive(Debug, Clone, Copy)]
pub(super) struct Avx2(());

impl Avx2 {
    /// `Some` exactly when the CPU supports AVX2.
    pub(super) fn detect() -> Option<Avx2> {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            return Some(Avx2(()));
        }
        None
    }
}

/// The portable inner loop (auto-vectorised by the compiler).
#[derive(Debug, Clone, Copy)]
pub(super) struct Portable;

/// Proof that the CPU has AVX-512 F (8 lanes of f64, compares into mask registers):
/// [`Avx512::detect`] is the only way to make one.
#[derive(Debug, Clone, Copy)]
pub(super) struct Avx512(());

impl Avx512 {
    /// `Some` exactly when the CPU supports AVX-512 F.
    pub(super) fn detect() -> Option<Avx512> {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("popcnt") {
            return Some(Avx512(()));
        }
        None
    }
}

/// The vector unit a count runs on: the portable loop, AVX2 or AVX-512, each with its proof.
pub(super) trait Unit: Copy {
    fn avx2(self) -> Option<Avx2>;
    fn avx512(self) -> Option<Avx512> {
        None
    }
}
impl Unit for Portable {
    #[inline(always)]
    fn avx2(self) -> Option<Avx2> {
        None
    }
}
impl Unit for Avx2 {
    #[inline(always)]
    fn avx2(self) -> Option<Avx2> {
        Some(self)
    }
}
impl Unit for Avx512 {
    #[inline(always)]
    fn avx2(self) -> Option<Avx2> {
        None
    }
    #[inline(always)]
    fn avx512(self) -> Option<Avx512> {
        Some(self)
    }
}

/// What every (point, cell) kernel call shares: the bins, the rounding bound of a separation
/// component (see [`super::pairs::rounding_delta`]) and the vector unit.
#[derive(Clone, Copy)]
pub(super) struct Ctx<'a, V> {
    pub(super) bins: &'a Bins,
    pub(super) delta: f64,
    pub(super) unit: V,
}
/// Vector group of the ranged kernel (a multiple of 4 and 8 lanes of f64).
pub(super) const LANES: usize = 8;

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
        let (gap, far) = axis_range::<SH>(bb, p, sh, delta, d);
        lo2 += gap * gap;
        hi2 += far * far;
    }
    (lo2 * (1.0 - 1e-14), hi2 * (1.0 + 1e-14))
}

/// On axis d: a lower bound (>= 0) and an upper bound of the computed |component| from p to
/// every point of the box `bb` (shifted by `sh` when SH): the box gap shrunk and the far
/// distance grown by `delta`.
#[inline(always)]
pub(super) fn axis_range<const SH: bool>(
    bb: &[f64; 6],
    p: [f64; 3],
    sh: [f64; 3],
    delta: f64,
    d: usize,
) -> (f64, f64) {
    let (mut a, mut c) = (bb[d] - p[d], bb[d + 3] - p[d]);
    if SH {
        a += sh[d];
        c += sh[d];
    }
    // (comparisons, not f64::max: the operands are finite, and f64::max's NaN handling cost
    // a compare and a blend per call, about 30 of the ~230 instructions of a (point, cell)
    // range on the periodic 40 log bins)
    let gap = fmax(fmax(fmax(a, -c), 0.0) - delta, 0.0);
    (gap, fmax(a.abs(), c.abs()) + delta)
}

/// max(a, b) for operands that are not NaN (one `maxsd`).
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// The axes on which a periodic shift is not zero: bit d set when `sh[d] != 0` (the AVX2
/// count adds the shift only on those; adding +0 to a component changes nothing but a -0
/// into +0, whose square is the same).
#[inline(always)]
fn shifted_axes(sh: [f64; 3]) -> u8 {
    u8::from(sh[0] != 0.0) | (u8::from(sh[1] != 0.0) << 1) | (u8::from(sh[2] != 0.0) << 2)
}

/// Calls `$f::<S>` with the const axis mask S equal to the runtime mask `$s` (0..=7).
macro_rules! by_axes {
    ($s:expr, $S:ident => $body:expr) => {
        match $s {
            0 => {
                const $S: u8 = 0;
                $body
            }
            1 => {
                const $S: u8 = 1;
                $body
            }
            2 => {
                const $S: u8 = 2;
                $body
            }
            3 => {
                const $S: u8 = 3;
                $body
            }
            4 => {
                const $S: u8 = 4;
                $body
            }
            5 => {
                const $S: u8 = 5;
                $body
            }
            6 => {
                const $S: u8 = 6;
                $body
            }
            _ => {
                const $S: u8 = 7;
                $body
            }
        }
    };
}

/// Counts the pairs between point p (region rp) and the points `from..to` of cell `cell` of `b`
/// (shifted by `sh` when SH; all in region rq when J), unweighted or weighted (W).
///
/// The separations from p to the cell's tight bounding box give a conservative range of r^2
/// (widened by `delta` per axis and 1e-14 relative, far above the rounding of either side), so
/// only the few bins meeting that range can hold a pair. When a single bin holds the whole
/// range, the points are counted without any distance; otherwise each block of r^2 is compared
/// with the edges of those bins (<= `MAX_EDGES_512` with AVX-512, <= `MAX_EDGES` otherwise;
/// vectorised compare-and-count, no scatter into the histogram): bin k gets
/// #(r2 >= e_k) - #(r2 >= e_{k+1}). Every comparison is the convention's `e_k <= r2`, so the
/// counts are those of [`brute_auto`].
#[inline(always)]
pub(super) fn kernel_ranged<const W: bool, const J: bool, const SH: bool, V: Unit>(
    ctx: &Ctx<V>,
    pr: &Probe,
    b: &Sorted,
    cell: usize,
    (from, to, rq): (usize, usize, u32),
    h: &mut Hist,
) {
    let (bins, delta) = (ctx.bins, ctx.delta);
    if from >= to {
        return;
    }
    let nb = bins.len();
    let add = |h: &mut Hist, k: usize, count: u64, w: f64| pr.add::<W, J>(h, nb, k, count, w, rq);
    if to - from <= SMALL_RUN {
        // A few points: each pair binned directly by the lookup table (the bounding-box range
        // and the vector set-up cost more than the pairs).
        h.evaluated += (to - from) as u64;
        let e = &bins.edges2;
        for q in from..to {
            let r2 = r2_at::<SH>(b, q, pr.p, pr.sh);
            if r2 >= e[0] && r2 < e[nb] {
                add(h, bins.bin_in_range(r2), 1, if W { b.w[q] } else { 0.0 });
            }
        }
        return;
    }
    let bb = &b.bbox[cell];
    #[cfg(target_arch = "x86_64")]
    let (lo2, hi2) = match ctx.unit.avx2() {
        // SAFETY: `t` proves the CPU has AVX2.
        Some(t) => unsafe { avx2::box_range::<SH>(t, bb, pr.p, pr.sh, delta) },
        None => box_range::<SH>(bb, pr.p, pr.sh, delta),
    };
    #[cfg(not(target_arch = "x86_64"))]
    let (lo2, hi2) = box_range::<SH>(bb, pr.p, pr.sh, delta);
    kernel_in_range::<W, J, SH, V>(ctx, pr, b, (from, to, rq), (lo2, hi2), h);
}

/// The rest of [`kernel_ranged`] once the range [lo2, hi2] of the computed r^2 from the probe
/// to the points `from..to` (more than `SMALL_RUN` of them) of `b` is known.
#[inline(always)]
pub(super) fn kernel_in_range<const W: bool, const J: bool, const SH: bool, V: Unit>(
    ctx: &Ctx<V>,
    pr: &Probe,
    b: &Sorted,
    (from, to, rq): (usize, usize, u32),
    (lo2, hi2): (f64, f64),
    h: &mut Hist,
) {
    let bins = ctx.bins;
    let nb = bins.len();
    let add = |h: &mut Hist, k: usize, count: u64, w: f64| pr.add::<W, J>(h, nb, k, count, w, rq);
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
    #[cfg(target_arch = "x86_64")]
    if let Some(t) = ctx.unit.avx512()
        && ne <= MAX_EDGES_512
    {
        h.evaluated += (to - from) as u64;
        let t0 = usize::from(lo2 >= e[kmin]);
        let t1 = ne - usize::from(hi2 < e[kmax + 1]);
        let mut cum = [0u64; MAX_EDGES_512];
        let mut wsum = [0.0f64; MAX_EDGES_512];
        // SAFETY: `t` proves AVX-512 F; the arrays carry LANES padding entries.
        unsafe {
            avx512::count::<W, SH>(
                t,
                b,
                from..to,
                pr,
                &e[kmin..kmin + ne],
                (t0, t1),
                &mut cum,
                &mut wsum,
            );
        }
        for t in 0..ne - 1 {
            add(h, kmin + t, cum[t] - cum[t + 1], wsum[t]);
        }
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if !W
        && !J
        && ne > MAX_EDGES
        && let Some(t) = ctx.unit.avx2()
    {
        // Many edges: the top SPLIT_EDGES edges of the range, e[ks..=kmax + 1], by
        // compare-and-count over all the points, and the few points below e[ks] (the volume
        // grows as r^3) binned one by one by the lookup table.
        h.evaluated += (to - from) as u64;
        let w = ne.min(SPLIT_EDGES);
        let ks = kmax + 2 - w;
        let t1 = w - usize::from(hi2 < e[kmax + 1]);
        let mut cum = [0u64; SPLIT_EDGES];
        // SAFETY: as for the call below.
        let axes = if SH { shifted_axes(pr.sh) } else { 0 };
        unsafe {
            by_axes!(axes, S => avx2::count::<S, true, SPLIT_EDGES>(
                t,
                b,
                from..to,
                pr,
                &e[ks..ks + t1],
                &mut cum[..t1],
                (bins, &mut h.counts),
            ))
        };
        for t in 0..w - 1 {
            h.add::<false, false>(nb, ks + t, cum[t] - cum[t + 1], 0.0, 0, 0);
        }
        return;
    }
    if ne > MAX_EDGES {
        if SH {
            kernel::<W, J, SHIFTED>(bins, pr, 0.0, b, from..to, h);
        } else {
            kernel::<W, J, PLAIN>(bins, pr, 0.0, b, from..to, h);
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
    #[cfg(target_arch = "x86_64")]
    if !W && let Some(t) = ctx.unit.avx2() {
        // SAFETY: `t` proves the CPU has AVX2; the coordinate arrays carry LANES padding
        // entries, so whole groups of 4 from any index below `to` stay in bounds.
        let axes = if SH { shifted_axes(pr.sh) } else { 0 };
        let (edges, c) = (&e[kmin + t0..kmin + t1], &mut cum[t0..t1]);
        // (vector counters for at most 4 or 8 edges when that is enough, the common case:
        // 16 counters zeroed per call and the larger frame cost 3% of the periodic 40 log bins)
        unsafe {
            if t1 - t0 <= 4 {
                by_axes!(axes, S => avx2::count::<S, false, 4>(
                    t, b, from..to, pr, edges, c, (bins, &mut h.counts),
                ))
            } else if t1 - t0 <= 8 {
                by_axes!(axes, S => avx2::count::<S, false, 8>(
                    t, b, from..to, pr, edges, c, (bins, &mut h.counts),
                ))
            } else {
                by_axes!(axes, S => avx2::count::<S, false, MAX_EDGES>(
                    t, b, from..to, pr, edges, c, (bins, &mut h.counts),
                ))
            }
        };
        for t in 0..ne - 1 {
            add(h, kmin + t, cum[t] - cum[t + 1], 0.0);
        }
        return;
    }
    let mut wsum = [0.0f64; MAX_EDGES];
    let mut buf = [0.0f64; BLOCK];
    let mut base = from;
    while base < to {
        let m = (to - base).min(BLOCK);
        #[cfg(target_arch = "x86_64")]
        if let Some(t) = ctx.unit.avx2() {
            // SAFETY: `t` proves the CPU has AVX2 (only Avx2::detect makes one); the
            // coordinate and weight arrays carry LANES padding entries, so whole groups stay
            // in bounds.
            unsafe {
                avx2::block::<SH>(
                    t,
                    b,
                    base..base + m,
                    pr,
                    &e[kmin + t0..kmin + t1],
                    &mut cum[t0..t1],
                    &mut buf,
                );
                if W {
                    avx2::weights(t, b, base, m, &e[kmin..kmin + ne], &mut wsum, &buf);
                }
            };
            base += m;
            continue;
        }
        let mp = if SH {
            fill_r2::<SHIFTED>(b, base, m, pr.p, pr.sh, 0.0, &mut buf)
        } else {
            fill_r2::<PLAIN>(b, base, m, pr.p, pr.sh, 0.0, &mut buf)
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
    use super::{Avx2, BLOCK, Bins, LANES, Probe, Sorted};
    use std::arch::x86_64::*;

    /// The probe's broadcast coordinates and shift, and the cell's coordinate arrays.
    struct Probe4 {
        p: [__m256d; 3],
        sh: [__m256d; 3],
        xyz: [*const f64; 3],
    }

    impl Probe4 {
        /// The convention's r^2 from the probe to the 4 points from index o.
        ///
        /// Each component is formed negated, -dx = fl(fl(p - q) - s) instead of
        /// dx = fl(fl(q - p) + s): round-to-nearest is symmetric under negation, so this is
        /// exactly -dx and its square exactly dx dx (the same r^2, bit for bit), and the point's
        /// coordinate is the second operand of the subtraction, a memory operand of `vsubpd`
        /// (one instruction instead of a load and a subtraction: 3 of about 11 per group).
        #[inline(always)]
        /// S: the axes whose shift is added (bit d for axis d; the others' shift is 0).
        unsafe fn r2<const S: u8>(&self, o: usize) -> __m256d {
            // SAFETY: the caller guarantees 4 readable entries from o (padding included).
            unsafe {
                let d = |k: usize| {
                    let d = _mm256_sub_pd(self.p[k], _mm256_loadu_pd(self.xyz[k].add(o)));
                    if S & (1 << k) != 0 {
                        _mm256_sub_pd(d, self.sh[k])
                    } else {
                        d
                    }
                };
                let (dx, dy, dz) = (d(0), d(1), d(2));
                _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                    _mm256_mul_pd(dz, dz),
                )
            }
        }
    }

    /// G groups of 4 points from k, their r^2 kept in registers (the lanes of the last group
    /// at or past `valid` lanes set to NaN, which no comparison counts), then per edge G
    /// compares whose all-ones lanes are subtracted from the edge's vector counter acc[t].
    ///
    /// With SPLIT, the lanes below edges[0] are binned one by one by the lookup table into
    /// `low.1` (those at or above the first edge of `low.0`).
    #[inline(always)]
    unsafe fn groups<const G: usize, const S: u8, const SPLIT: bool>(
        p: &Probe4,
        k: usize,
        valid: usize,
        edges: &[f64],
        acc: &mut [__m256i],
        low: &mut (&Bins, &mut Vec<u64>),
    ) {
        // SAFETY: the caller guarantees 4 G readable entries from k (padding included) and
        // acc.len() == edges.len().
        unsafe {
            let mut r2 = [_mm256_setzero_pd(); G];
            for (g, r) in r2.iter_mut().enumerate() {
                *r = p.r2::<S>(k + 4 * g);
            }
            if valid < 4 {
                // Lanes 0..valid kept: lane i of the mask is i < valid.
                let keep = _mm256_castsi256_pd(_mm256_cmpgt_epi64(
                    _mm256_set1_epi64x(valid as i64),
                    _mm256_setr_epi64x(0, 1, 2, 3),
                ));
                r2[G - 1] = _mm256_blendv_pd(_mm256_set1_pd(f64::NAN), r2[G - 1], keep);
            }
            if SPLIT {
                let split = _mm256_set1_pd(*edges.get_unchecked(0));
                for r in &r2 {
                    let below = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(*r, split));
                    if below != 0 {
                        binned(*r, below as u32, low);
                    }
                }
            }
            for (t, a) in acc.iter_mut().enumerate() {
                let e = _mm256_set1_pd(*edges.get_unchecked(t));
                let mut c = *a;
                for r in &r2 {
                    // A true lane is all ones (-1 as i64): subtracting counts it.
                    c = _mm256_sub_epi64(
                        c,
                        _mm256_castpd_si256(_mm256_cmp_pd::<_CMP_GE_OQ>(*r, e)),
                    );
                }
                *a = c;
            }
        }
    }

    /// The lanes of `r2` set in `below` binned one by one into `low.1` (r2 < the split edge,
    /// so below the last edge; those below the first edge of `low.0` are not counted).
    #[inline(never)]
    fn binned(r2: __m256d, below: u32, low: &mut (&Bins, &mut Vec<u64>)) {
        let mut v = [0.0f64; 4];
        // SAFETY: an unaligned store of 4 f64 into a 4-entry array.
        unsafe { _mm256_storeu_pd(v.as_mut_ptr(), r2) };
        let (bins, counts) = low;
        let lo = bins.edges2[0];
        for (i, &r) in v.iter().enumerate() {
            if below & (1 << i) != 0 && r >= lo {
                counts[bins.bin_in_range(r)] += 1;
            }
        }
    }

    /// Adds to `cum[t]` the number of points of `run` with r2 >= `edges[t]` (at most N
    /// edges): blocks of 32 points whose r^2 stay in 8 registers, then the rest as one block of
    /// at most 8 groups; one vector counter per edge, summed once at the end. The periodic
    /// shift is added on the axes of S only (bit d: axis d; the others' shift is 0). With SPLIT
    /// the points below edges[0] are binned by the lookup table into `low.1` (see [`groups`]).
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn count<const S: u8, const SPLIT: bool, const N: usize>(
        _proof: Avx2,
        b: &Sorted,
        run: std::ops::Range<usize>,
        pr: &Probe,
        edges: &[f64],
        cum: &mut [u64],
        mut low: (&Bins, &mut Vec<u64>),
    ) {
        let ne = edges.len();
        debug_assert!(ne <= N && ne <= cum.len());
        // SAFETY: every load reads 4 entries from an index below run.end <= n, and the arrays
        // carry LANES = 8 padding entries past the last point; AVX2 is present (the proof).
        unsafe {
            let p4 = Probe4 {
                p: pr.p.map(|c| _mm256_set1_pd(c)),
                sh: pr.sh.map(|c| _mm256_set1_pd(c)),
                xyz: [b.x.as_ptr(), b.y.as_ptr(), b.z.as_ptr()],
            };
            let mut acc = [_mm256_setzero_si256(); N];
            let acc = &mut acc[..ne];
            let mut k = run.start;
            while run.end - k >= 32 {
                groups::<8, S, SPLIT>(&p4, k, 4, edges, acc, &mut low);
                k += 32;
            }
            // The rest (r < 32 points) as one call of ceil(r / 4) groups, the last one's
            // lanes past r set to NaN: one pass over the edges instead of up to four (16 + 8
            // + 4 + a partial group), whose per-edge set-up cost about as much as the groups.
            let r = run.end - k;
            let v = r - 4 * (r.saturating_sub(1) / 4);
            match r.div_ceil(4) {
                0 => {}
                1 => groups::<1, S, SPLIT>(&p4, k, v, edges, acc, &mut low),
                2 => groups::<2, S, SPLIT>(&p4, k, v, edges, acc, &mut low),
                3 => groups::<3, S, SPLIT>(&p4, k, v, edges, acc, &mut low),
                4 => groups::<4, S, SPLIT>(&p4, k, v, edges, acc, &mut low),
                5 => groups::<5, S, SPLIT>(&p4, k, v, edges, acc, &mut low),
                6 => groups::<6, S, SPLIT>(&p4, k, v, edges, acc, &mut low),
                7 => groups::<7, S, SPLIT>(&p4, k, v, edges, acc, &mut low),
                _ => groups::<8, S, SPLIT>(&p4, k, v, edges, acc, &mut low),
            }
            for (c, a) in cum.iter_mut().zip(acc.iter()) {
                let mut lanes = [0u64; 4];
                _mm256_storeu_si256(lanes.as_mut_ptr().cast(), *a);
                *c += (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
            }
        }
    }

    /// [`super::box_range`] with the three axes in the lanes of one vector: the same
    /// operations on each axis (max by `vmaxpd`: the operands are finite) and the same sums
    /// ((x + y) + z), so the same two values, in about a third of the instructions (the
    /// scalar version was about 60 of the ~230 instructions of a (point, cell) range).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn box_range<const SH: bool>(
        _proof: Avx2,
        bb: &[f64; 6],
        p: [f64; 3],
        sh: [f64; 3],
        delta: f64,
    ) -> (f64, f64) {
        // SAFETY: the loads read bb[0..4] and bb[2..6], inside the 6 entries; AVX2 is present.
        unsafe {
            // lanes (x, y, z, -): the box's low corner, its high corner (permuted from
            // bb[2..6] = (lo z, hi x, hi y, hi z)), the point and the shift; lane 3 is unused.
            let lo = _mm256_loadu_pd(bb.as_ptr());
            let hi = _mm256_permute4x64_pd::<0b00_11_10_01>(_mm256_loadu_pd(bb.as_ptr().add(2)));
            let pv = _mm256_setr_pd(p[0], p[1], p[2], 0.0);
            let (mut a, mut c) = (_mm256_sub_pd(lo, pv), _mm256_sub_pd(hi, pv));
            if SH {
                let s = _mm256_setr_pd(sh[0], sh[1], sh[2], 0.0);
                a = _mm256_add_pd(a, s);
                c = _mm256_add_pd(c, s);
            }
            let z = _mm256_setzero_pd();
            let d = _mm256_set1_pd(delta);
            let sign = _mm256_set1_pd(-0.0);
            // gap = max(max(a, -c), 0) - delta, at least 0; far = max(|a|, |c|) + delta
            let gap = _mm256_max_pd(_mm256_xor_pd(c, sign), a);
            let gap = _mm256_max_pd(_mm256_sub_pd(_mm256_max_pd(gap, z), d), z);
            let far = _mm256_add_pd(
                _mm256_max_pd(_mm256_andnot_pd(sign, c), _mm256_andnot_pd(sign, a)),
                d,
            );
            let (g2, f2) = (_mm256_mul_pd(gap, gap), _mm256_mul_pd(far, far));
            // (x + y) + z of each
            let sum = |v: __m256d| {
                let xy = _mm256_castpd256_pd128(v);
                let zw = _mm256_extractf128_pd::<1>(v);
                _mm_cvtsd_f64(_mm_add_sd(_mm_add_sd(xy, _mm_unpackhi_pd(xy, xy)), zw))
            };
            (sum(g2) * (1.0 - 1e-14), sum(f2) * (1.0 + 1e-14))
        }
    }

    /// [`box_range`] from each of the points `probes` of `a` (4 at a time, one per lane) to
    /// the box `bb` (shifted by `sh` when SH): per axis the same operations as [`box_range`]
    /// on each point, and the same sums (x + y) + z, so the same lo2 and hi2, into
    /// `lo[k]`, `hi[k]` for the k-th point (the slices hold at least the points rounded up to
    /// 4). Done once per (cell, neighbour cell) instead of once per (point, cell), with the
    /// reshuffles of the axes-in-lanes version gone.
    #[inline]
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn box_ranges<const SH: bool>(
        _proof: Avx2,
        bb: &[f64; 6],
        a: &Sorted,
        probes: std::ops::Range<usize>,
        sh: [f64; 3],
        delta: f64,
        lo: &mut [f64],
        hi: &mut [f64],
    ) {
        let m = probes.len();
        debug_assert!(lo.len() >= m.div_ceil(4) * 4 && hi.len() >= m.div_ceil(4) * 4);
        debug_assert!(probes.start + m.div_ceil(4) * 4 <= a.x.len());
        // SAFETY: the loads read 4 entries from an index below probes.end <= n (the arrays
        // carry LANES = 8 padding entries), the stores 4 entries from k < m into slices of at
        // least m rounded up to 4 (checked above in debug builds, guaranteed by the caller);
        // AVX2 is present (the proof).
        unsafe {
            let xyz = [a.x.as_ptr(), a.y.as_ptr(), a.z.as_ptr()];
            let z = _mm256_setzero_pd();
            let d = _mm256_set1_pd(delta);
            let sign = _mm256_set1_pd(-0.0);
            let mut k = 0;
            while k < m {
                let (mut g2, mut f2) = (z, z);
                for ax in 0..3 {
                    let pv = _mm256_loadu_pd(xyz[ax].add(probes.start + k));
                    let mut av = _mm256_sub_pd(_mm256_set1_pd(bb[ax]), pv);
                    let mut cv = _mm256_sub_pd(_mm256_set1_pd(bb[ax + 3]), pv);
                    if SH {
                        let s = _mm256_set1_pd(sh[ax]);
                        av = _mm256_add_pd(av, s);
                        cv = _mm256_add_pd(cv, s);
                    }
                    let gap = _mm256_max_pd(_mm256_xor_pd(cv, sign), av);
                    let gap = _mm256_max_pd(_mm256_sub_pd(_mm256_max_pd(gap, z), d), z);
                    let far = _mm256_add_pd(
                        _mm256_max_pd(_mm256_andnot_pd(sign, cv), _mm256_andnot_pd(sign, av)),
                        d,
                    );
                    let (gg, ff) = (_mm256_mul_pd(gap, gap), _mm256_mul_pd(far, far));
                    // (x + y) + z: the x term alone first (0 + x would turn -0 into +0, but
                    // a square is never -0 and x + 0 = x otherwise)
                    if ax == 0 {
                        (g2, f2) = (gg, ff);
                    } else {
                        (g2, f2) = (_mm256_add_pd(g2, gg), _mm256_add_pd(f2, ff));
                    }
                }
                let lo2 = _mm256_mul_pd(g2, _mm256_set1_pd(1.0 - 1e-14));
                let hi2 = _mm256_mul_pd(f2, _mm256_set1_pd(1.0 + 1e-14));
                _mm256_storeu_pd(lo.as_mut_ptr().add(k), lo2);
                _mm256_storeu_pd(hi.as_mut_ptr().add(k), hi2);
                k += 4;
            }
        }
    }

    /// Adds to `cum[t]` the number of the `m` points from `base` with r2 >= `edges[t]`.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn block<const SH: bool>(
        _proof: Avx2,
        b: &Sorted,
        run: std::ops::Range<usize>,
        pr: &Probe,
        edges: &[f64],
        cum: &mut [u64],
        buf: &mut [f64; BLOCK],
    ) {
        let (p, sh) = (pr.p, pr.sh);
        let (base, m) = (run.start, run.len());
        // SAFETY: base + mp <= x.len() (LANES padding entries past the last point) and
        // mp <= BLOCK, so every vector load and store is in bounds; AVX2 is present (the `Avx2` proof).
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
                // (negated components, exactly -dx: see `Probe4::r2`)
                let mut dx = _mm256_sub_pd(px, _mm256_loadu_pd(x.add(k)));
                let mut dy = _mm256_sub_pd(py, _mm256_loadu_pd(y.add(k)));
                let mut dz = _mm256_sub_pd(pz, _mm256_loadu_pd(z.add(k)));
                if SH {
                    dx = _mm256_sub_pd(dx, sx);
                    dy = _mm256_sub_pd(dy, sy);
                    dz = _mm256_sub_pd(dz, sz);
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
        _proof: Avx2,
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

/// The AVX-512 count of [`kernel_ranged`]: r^2 of 8 points at a time with exactly the
/// convention's operations (subtract, optional shift, (dx dx + dy dy) + dz dz, no fused
/// multiply-add), each compared with the edges in range into a mask register whose popcount is
/// added: cum[t] gets the number of points with r2 >= edges[t] for t in t0..t1 (the outer ones
/// follow from the caller's range), and with weights wsum[t] the weights of those in
/// [edges[t], edges[t + 1]).
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Avx512, Probe, Sorted};
    use std::arch::x86_64::*;

    /// The probe's broadcast coordinates and shift, and the cell's coordinate arrays.
    struct Probe8 {
        p: [__m512d; 3],
        sh: [__m512d; 3],
        xyz: [*const f64; 3],
    }

    impl Probe8 {
        /// The convention's r^2 from the probe to the 8 points from index o.
        #[inline(always)]
        unsafe fn r2<const SH: bool>(&self, o: usize) -> __m512d {
            // SAFETY: the caller guarantees 8 readable entries from o (padding included).
            unsafe {
                let d = |k: usize| {
                    let d = _mm512_sub_pd(_mm512_loadu_pd(self.xyz[k].add(o)), self.p[k]);
                    if SH { _mm512_add_pd(d, self.sh[k]) } else { d }
                };
                let (dx, dy, dz) = (d(0), d(1), d(2));
                _mm512_add_pd(
                    _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                    _mm512_mul_pd(dz, dz),
                )
            }
        }
    }

    /// G groups of 8 points from k (the last group's lanes limited by `last`): their r^2 kept
    /// in registers, then per edge G compares into masks whose popcounts go to cum[t] (one
    /// memory update per edge and block, not per group).
    #[inline(always)]
    unsafe fn groups<const G: usize, const SH: bool>(
        p: &Probe8,
        k: usize,
        last: __mmask8,
        edges: &[f64],
        (t0, t1): (usize, usize),
        cum: &mut [u64],
    ) {
        // SAFETY: the caller guarantees 8 G readable entries from k (padding included) and
        // t1 <= edges.len(), cum.len().
        unsafe {
            let mut r2 = [_mm512_setzero_pd(); G];
            for (g, r) in r2.iter_mut().enumerate() {
                *r = p.r2::<SH>(k + 8 * g);
            }
            for t in t0..t1 {
                let e = _mm512_set1_pd(*edges.get_unchecked(t));
                let mut c = 0u32;
                for (g, r) in r2.iter().enumerate() {
                    let lane = if g + 1 == G { last } else { 0xff };
                    c += _mm512_mask_cmp_pd_mask::<_CMP_GE_OQ>(lane, *r, e).count_ones();
                }
                *cum.get_unchecked_mut(t) += c as u64;
            }
        }
    }

    #[target_feature(enable = "avx512f,popcnt")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn count<const W: bool, const SH: bool>(
        _proof: Avx512,
        b: &Sorted,
        run: std::ops::Range<usize>,
        pr: &Probe,
        edges: &[f64],
        (t0, t1): (usize, usize),
        cum: &mut [u64],
        wsum: &mut [f64],
    ) {
        let ne = edges.len();
        debug_assert!(t1 <= ne && ne <= cum.len() && ne <= wsum.len() + 1);
        if t0 == 1 {
            cum[0] = run.len() as u64;
        }
        // SAFETY: every load reads 8 entries from an index below run.end <= n, and the arrays
        // carry LANES = 8 padding entries past the last point; AVX-512 F and POPCNT are present
        // (the proof); t1 <= ne <= cum.len().
        unsafe {
            let p8 = Probe8 {
                p: pr.p.map(|c| _mm512_set1_pd(c)),
                sh: pr.sh.map(|c| _mm512_set1_pd(c)),
                xyz: [b.x.as_ptr(), b.y.as_ptr(), b.z.as_ptr()],
            };
            let mut k = run.start;
            if !W {
                // Blocks of 64 points, then the remaining whole groups as 4 + 2 + 1, then the
                // partial group: the r^2 of a block stay in registers.
                while run.end - k >= 64 {
                    groups::<8, SH>(&p8, k, 0xff, edges, (t0, t1), cum);
                    k += 64;
                }
                let r = run.end - k;
                let full = r / 8;
                if full & 4 != 0 {
                    groups::<4, SH>(&p8, k, 0xff, edges, (t0, t1), cum);
                    k += 32;
                }
                if full & 2 != 0 {
                    groups::<2, SH>(&p8, k, 0xff, edges, (t0, t1), cum);
                    k += 16;
                }
                if full & 1 != 0 {
                    groups::<1, SH>(&p8, k, 0xff, edges, (t0, t1), cum);
                    k += 8;
                }
                if r % 8 != 0 {
                    let last = (0xffu16 >> (8 - r % 8)) as u8;
                    groups::<1, SH>(&p8, k, last, edges, (t0, t1), cum);
                }
                return;
            }
            let mut wacc = [_mm512_setzero_pd(); super::MAX_EDGES_512];
            while k < run.end {
                let m = (run.end - k).min(8);
                let lane = (0xffu16 >> (8 - m)) as u8;
                let r2 = p8.r2::<SH>(k);
                let wv = _mm512_loadu_pd(b.w.as_ptr().add(k));
                let ge = |t: usize| {
                    _mm512_mask_cmp_pd_mask::<_CMP_GE_OQ>(lane, r2, _mm512_set1_pd(edges[t]))
                };
                // prev, cur: the lanes >= edges[t - 1], edges[t]; bin t - 1 holds prev & !cur.
                let mut prev = if t0 == 1 { lane } else { ge(0) };
                if t0 == 0 {
                    cum[0] += prev.count_ones() as u64;
                }
                for t in 1..ne {
                    let cur = if t < t1 { ge(t) } else { 0 };
                    cum[t] += cur.count_ones() as u64;
                    wacc[t - 1] = _mm512_mask_add_pd(wacc[t - 1], prev & !cur, wacc[t - 1], wv);
                    prev = cur;
                }
                k += 8;
            }
            for t in 0..ne - 1 {
                wsum[t] += _mm512_reduce_add_pd(wacc[t]);
            }
        }
    }
}

/// [`kernel_ranged`] over the points `from..` of cell `cell`: in one call, or with jackknife
/// labels one call per region run of the cell.
#[inline(always)]
pub(super) fn ranged<const W: bool, const J: bool, V: Unit>(
    ctx: &Ctx<V>,
    pr: &Probe,
    b: &Sorted,
    cell: usize,
    from: usize,
    h: &mut Hist,
) {
    // No closure here: the closure this had was a function of its own (called 4.1e6 times on
    // the 40 log bins, walled), compiled without the caller's target features, so the
    // AVX-512 count was a call too. Direct calls: 0.346 -> 0.322 s walled, 0.657 -> 0.610 s
    // periodic (one thread, min of 3, 3 interleaved pairs, load 3.6).
    let shifted = pr.sh != [0.0; 3];
    if J {
        for r in b.runs_of(cell, from) {
            if shifted {
                kernel_ranged::<W, J, true, V>(ctx, pr, b, cell, r, h);
            } else {
                kernel_ranged::<W, J, false, V>(ctx, pr, b, cell, r, h);
            }
        }
    } else {
        let r = (from, b.start[cell + 1], 0);
        if shifted {
            kernel_ranged::<W, J, true, V>(ctx, pr, b, cell, r, h);
        } else {
            kernel_ranged::<W, J, false, V>(ctx, pr, b, cell, r, h);
        }
    }
}

/// Every pair between the points `ar` of `a` and `br` of `b` (cell `br` shifted by `sh` when
/// SH; with `tri`, the pairs i < q of one cell) binned directly by the lookup table, in the
/// order the per-point kernel visits them (the same sums): for cells of at most `SMALL_RUN`
/// points, where a call per point and its range cost more than the pairs (without jackknife
/// labels, whose region runs take the per-point kernel).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn small<const W: bool, const SH: bool>(
    bins: &Bins,
    a: &Sorted,
    ar: std::ops::Range<usize>,
    b: &Sorted,
    br: std::ops::Range<usize>,
    sh: [f64; 3],
    tri: bool,
    h: &mut Hist,
) {
    let nb = bins.len();
    let e = &bins.edges2;
    for i in ar {
        let p = [a.x[i], a.y[i], a.z[i]];
        let from = if tri { i + 1 } else { br.start };
        h.evaluated += (br.end - from.min(br.end)) as u64;
        for q in from..br.end {
            let r2 = r2_at::<SH>(b, q, p, sh);
            if r2 >= e[0] && r2 < e[nb] {
                let w = if W { a.w[i] * b.w[q] } else { 1.0 };
                h.add::<W, false>(nb, bins.bin_in_range(r2), 1, w, 0, 0);
            }
        }
    }
}

/// Counts of one chunk of cells of `a` against `b` (auto when `b` is `None`). `delta` bounds the
/// rounding of one separation component (see [`kernel_ranged`]).
#[inline(always)]
pub(super) fn chunk<const W: bool, const J: bool, V: Unit>(
    grid: &Grid,
    ctx: &Ctx<V>,
    a: &Sorted,
    b: Option<&Sorted>,
    cells: std::ops::Range<usize>,
    regions: usize,
) -> Hist {
    let bins = ctx.bins;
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
    // The per-point ranges to one neighbour cell (AVX2 path).
    #[cfg(target_arch = "x86_64")]
    let (mut lo, mut hi) = (Vec::<f64>::new(), Vec::<f64>::new());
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
                    let pr = Probe {
                        p,
                        sh: z,
                        w: wp,
                        r: rp,
                    };
                    kernel::<W, J, MINIMAGE>(bins, &pr, l, other, from..e2, &mut h);
                }
            }
            continue;
        }
        if auto && !J && e - s <= SMALL_RUN {
            small::<W, false>(bins, a, s..e, a, s..e, z, true, &mut h);
        } else if auto {
            for i in s..e {
                let (p, wp, rp) = pt(i);
                let pr = Probe {
                    p,
                    sh: z,
                    w: wp,
                    r: rp,
                };
                ranged::<W, J, V>(ctx, &pr, other, ci, i + 1, &mut h);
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
            if !J && e2 - s2 <= SMALL_RUN {
                if sh == z {
                    small::<W, false>(bins, a, s..e, other, s2..e2, sh, false, &mut h);
                } else {
                    small::<W, true>(bins, a, s..e, other, s2..e2, sh, false, &mut h);
                }
                continue;
            }
            #[cfg(target_arch = "x86_64")]
            if !J && let Some(t) = ctx.unit.avx2() {
                // The ranges of every point of the cell at once (vectorised over the points),
                // then the count of each point whose range meets the bins.
                let m4 = (e - s).div_ceil(4) * 4;
                if lo.len() < m4 {
                    lo.resize(m4, 0.0);
                    hi.resize(m4, 0.0);
                }
                let bb = &other.bbox[cj];
                // SAFETY: `t` proves AVX2; lo and hi hold m4 entries; the coordinate arrays
                // carry LANES padding entries.
                let shifted = sh != z;
                unsafe {
                    if shifted {
                        avx2::box_ranges::<true>(t, bb, a, s..e, sh, ctx.delta, &mut lo, &mut hi);
                    } else {
                        avx2::box_ranges::<false>(t, bb, a, s..e, sh, ctx.delta, &mut lo, &mut hi);
                    }
                }
                let (rlo, rhi) = (bins.ext2[0], bins.ext2[nb]);
                for (k, i) in (s..e).enumerate() {
                    let (lo2, hi2) = (lo[k], hi[k]);
                    if lo2 >= rhi || hi2 < rlo {
                        continue;
                    }
                    let (p, wp, rp) = pt(i);
                    let pr = Probe {
                        p,
                        sh,
                        w: wp,
                        r: rp,
                    };
                    let run = (s2, e2, 0);
                    if shifted {
                        kernel_in_range::<W, J, true, V>(ctx, &pr, other, run, (lo2, hi2), &mut h);
                    } else {
                        kernel_in_range::<W, J, false, V>(ctx, &pr, other, run, (lo2, hi2), &mut h);
                    }
                }
                continue;
            }
            for i in s..e {
                let (p, wp, rp) = pt(i);
                let from = other.start[cj];
                let pr = Probe {
                    p,
                    sh,
                    w: wp,
                    r: rp,
                };
                ranged::<W, J, V>(ctx, &pr, other, cj, from, &mut h);
            }
        }
    }
    h
}

/// One count's shared inputs; `run` picks the widest vector unit the CPU has (the results are
/// the same integers and the same f64 sums either way: no fused operations are used).
pub(super) struct Job<'a> {
    pub(super) grid: &'a Grid,
    pub(super) bins: &'a Bins,
    pub(super) a: &'a Sorted,
    pub(super) b: Option<&'a Sorted>,
    pub(super) regions: usize,
    pub(super) delta: f64,
    pub(super) kernel: Kernel,
}

impl Job<'_> {
    pub(super) fn run<const W: bool, const J: bool>(&self, cells: std::ops::Range<usize>) -> Hist {
        #[cfg(target_arch = "x86_64")]
        if self.kernel == Kernel::Auto
            && let Some(t) = Avx512::detect()
        {
            // SAFETY: run_avx512 is compiled for AVX-512 F, and `t` proves the CPU has it.
            return unsafe { self.run_avx512::<W, J>(cells, t) };
        }
        #[cfg(target_arch = "x86_64")]
        if matches!(self.kernel, Kernel::Auto | Kernel::Avx2)
            && let Some(t) = Avx2::detect()
        {
            // SAFETY: run_avx2 is compiled for AVX2, and `t` proves the CPU has it.
            return unsafe { self.run_avx2::<W, J>(cells, t) };
        }
        self.run_on::<W, J, Portable>(cells, Portable)
    }

    #[inline(always)]
    fn run_on<const W: bool, const J: bool, V: Unit>(
        &self,
        cells: std::ops::Range<usize>,
        unit: V,
    ) -> Hist {
        let ctx = Ctx {
            bins: self.bins,
            delta: self.delta,
            unit,
        };
        chunk::<W, J, V>(self.grid, &ctx, self.a, self.b, cells, self.regions)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,popcnt")]
    fn run_avx512<const W: bool, const J: bool>(
        &self,
        cells: std::ops::Range<usize>,
        t: Avx512,
    ) -> Hist {
        self.run_on::<W, J, Avx512>(cells, t)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn run_avx2<const W: bool, const J: bool>(
        &self,
        cells: std::ops::Range<usize>,
        t: Avx2,
    ) -> Hist {
        self.run_on::<W, J, Avx2>(cells, t)
    }
}

/// Which inner loop counts the pairs; both give identical counts (a test checks it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Kernel {
    /// The widest unit the CPU has: explicit AVX-512 F, else AVX2 (x86-64), else portable.
    #[default]
    Auto,
    /// Explicit AVX2 when the CPU has it (even with AVX-512), else portable.
    Avx2,
    /// Portable Rust only (auto-vectorised by the compiler).
    Portable,
}
