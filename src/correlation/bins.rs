//! Separation bins: edges, squared edges and the constant-time lookup of a squared separation.

use crate::error::{Error, Result};

/// Separation bins: strictly increasing edges r_0 < r_1 < ... < r_K (K >= 1), r_0 >= 0.
#[derive(Debug, Clone)]
pub struct Bins {
    pub(super) edges: Vec<f64>,
    pub(super) edges2: Vec<f64>,
    /// edges2 followed by +infinity (the overflow sentinel of the branchless lookup).
    pub(super) ext2: Vec<f64>,
    lut: Vec<u16>,
    lut_base: u64,
    /// Every lookup cell holds at most one edge above its entry's bin (so that one branch-free
    /// correction step is exact for any r2 in range).
    one_step: bool,
}

/// Lookup cells per octave of r^2: 2^LUT_SUB (1.1% of r per cell), so that common bins need at
/// most one correction step; the table is at most LUT_MAX entries (a few kB, in L1 cache).
const LUT_SUB: u32 = 5;
const LUT_SHIFT: u32 = 52 - LUT_SUB;
const LUT_MAX: usize = 4096;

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
        // Lookup cells uniform in log2(r^2): the cell of r2 is its f64 bit pattern shifted
        // (exponent and the top LUT_SUB mantissa bits, monotone in r2 >= 0), counted from the
        // cell of `floor` (r_0^2, or r_1^2 when r_0 = 0), every r2 below it in cell 0. Each
        // entry is the bin of the smallest r2 of its cell (0 for cell 0; clamped to 0..nb), so
        // it never exceeds the true bin and the forward correction alone is exact.
        let floor = if edges2[0] > 0.0 {
            edges2[0]
        } else {
            edges2[1]
        };
        let lut_base = floor.to_bits() >> LUT_SHIFT;
        let top = edges2[nb].to_bits() >> LUT_SHIFT;
        let len = ((top - lut_base + 2) as usize).min(LUT_MAX);
        let mut lut = Vec::with_capacity(len);
        let mut b = 0usize;
        // Cell 0 also takes every r2 below the floor (bin 0 or below the range).
        lut.push(0);
        for c in 1..len as u64 {
            let r2 = f64::from_bits((lut_base + c) << LUT_SHIFT);
            while b + 1 < nb && r2 >= edges2[b + 1] {
                b += 1;
            }
            lut.push(b as u16);
        }
        // One step suffices when, for every cell c with entry b, every in-range r2 of the cell
        // (below the next cell's start, or r_K^2 for the last cell) is below edge b + 2.
        let one_step = lut.iter().enumerate().all(|(c, &b)| {
            let b = b as usize;
            let hi = if c + 1 < lut.len() {
                f64::from_bits((lut_base + c as u64 + 1) << LUT_SHIFT)
            } else {
                f64::INFINITY
            };
            b + 2 > nb || edges2[b + 2] >= hi
        });
        let mut ext2 = edges2.clone();
        ext2.push(f64::INFINITY);
        Ok(Bins {
            edges,
            edges2,
            ext2,
            lut,
            lut_base,
            one_step,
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

    /// The lookup cell of r2 >= 0 (0 below the floor, the last cell above the table).
    #[inline(always)]
    fn cell(&self, r2: f64) -> usize {
        (((r2.to_bits() >> LUT_SHIFT).saturating_sub(self.lut_base)) as usize)
            .min(self.lut.len() - 1)
    }

    /// The bin of r2 known to lie in [r_0^2, r_K^2).
    #[inline(always)]
    pub(super) fn bin_in_range(&self, r2: f64) -> usize {
        let mut b = self.lut[self.cell(r2)] as usize;
        if self.one_step {
            // Branch-free: the step's compare is the mispredicted loop exit otherwise.
            return b + usize::from(r2 >= self.edges2[b + 1]);
        }
        while r2 >= self.edges2[b + 1] {
            b += 1;
        }
        b
    }

    /// The bin holding r2, clamped: 0 below r_0^2, `len()` at or above r_K^2.
    #[inline(always)]
    pub(super) fn bin_clamped(&self, r2: f64) -> usize {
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
    pub(super) fn bin_or_overflow(&self, r2: f64) -> usize {
        let nb = self.len();
        let e = &self.ext2;
        let mut b = self.lut[self.cell(r2)] as usize;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The bin by a linear scan of the squared edges (the definition).
    fn scan(b: &Bins, r2: f64) -> usize {
        (0..b.len()).rfind(|&k| r2 >= b.edges2[k]).unwrap()
    }

    /// Both lookup paths (one branch-free step, and the loop) against the definition, at every
    /// squared edge, its neighbouring floats and a dense sweep of the range.
    #[test]
    fn bin_in_range_matches_scan_on_both_paths() {
        let cases = [
            (Bins::log(0.1, 50.0, 20).unwrap(), true),
            (Bins::linear(0.0, 1.0, 20).unwrap(), true),
            // Edges 0.3, 0.31, 0.310001: two edges in one lookup cell, the loop is needed.
            (
                Bins::new(vec![0.3, 0.31, 0.310001, 1.0, 4.9]).unwrap(),
                false,
            ),
            (Bins::linear(0.0, 200.0, 2000).unwrap(), false),
        ];
        for (b, one) in &cases {
            assert_eq!(b.one_step, *one, "edges {:?}", &b.edges[..4]);
            let (lo, hi) = (b.edges2[0], b.edges2[b.len()]);
            let mut probes: Vec<f64> = Vec::new();
            for &e in &b.edges2 {
                probes.extend([e, f64::from_bits(e.to_bits() + 1)]);
                if e > 0.0 {
                    probes.push(f64::from_bits(e.to_bits() - 1));
                }
            }
            probes.extend((0..20_000).map(|k| lo + (hi - lo) * k as f64 / 20_000.0));
            for r2 in probes.into_iter().filter(|&r2| r2 >= lo && r2 < hi) {
                assert_eq!(b.bin_in_range(r2), scan(b, r2), "r2 {r2:e}");
            }
        }
    }
}
