//! The rank-independent draw of [`super::AreaTable::sample`]: integer face masses, a fixed
//! binary tree over the piece keys, and random streams keyed by global ids (docs/catalogs.md,
//! "How the points are drawn"; docs/distributed.md, "simulate").
//!
//! Every piece (face image in one shell) has a **key** that does not depend on how the faces
//! are split between processes: `owner seed << 21 | index of the face among its owner's
//! faces << 5 | image code`. Its **mass** is its area in units of a power of two fixed by the
//! box (so the integer is the floating-point area itself, shifted: no rounding for any piece
//! above 2^-37 of the box's face), and sums of masses are exact integers, equal in any order.
//!
//! Counts are split down the binary tree over the key space `[0, 2^bits)`: a node with n
//! points and mass W sends Binomial(n, W_left / W) to its left child, drawn from the stream
//! of (seed, shell, round, node). The masses W_left are sums over whatever pieces a process
//! holds, added over the processes ([`Parts::sum`]): exact, so every process sees the same
//! tree, draws the same counts and ends with the count of every piece. A piece then draws its
//! points from its own stream (seed, shell, round, key). So the points depend on the seed and
//! the network only, not on the number of processes or threads.
//!
//! Rejection (sky masks, weights) needs rounds: a round proposes m points of a shell (split by
//! area, as above), each piece keeps the ones its tests accept; when the accepted ones exceed
//! what the shell still needs, the needed number is chosen uniformly among them (without
//! replacement, hypergeometric splits down the same tree over the accepted counts, then a
//! uniform choice inside each piece). Given their number, the accepted points of a round are
//! independent draws of the target law, and a uniform subset of them is too: exact.

use crate::error::{Error, Result};
use rand::Rng;
use rayon::prelude::*;

/// Element-wise integer sums over the processes that each hold part of one network's faces
/// (the distributed mode); a single process holds everything and sums nothing.
pub(crate) trait Parts {
    /// Replaces `v` by its element-wise sum over the processes (each passes a vector of the
    /// same length; every total fits in a u64).
    fn sum(&self, v: &mut [u64]) -> Result<()>;
    /// Agreement on a local step's outcome: an error on any process becomes an error on all
    /// (one process: the outcome itself).
    fn agree(&self, r: Result<()>) -> Result<()>;
    /// Every process's tagged points on the first process, in tag order, with their faces
    /// numbered as in the whole network (`None` on the other processes).
    fn gather(
        &self,
        pts: Vec<(super::Tag, super::FacePoint)>,
    ) -> Result<Option<Vec<super::FacePoint>>>;
}

/// A local result agreed by every process ([`Parts::agree`]).
pub(crate) fn agreed<T>(parts: &dyn Parts, r: Result<T>) -> Result<T> {
    match r {
        Ok(v) => parts.agree(Ok(())).map(|_| v),
        Err(e) => Err(parts
            .agree(Err(e))
            .err()
            .unwrap_or_else(|| Error::Internal("an agreement lost an error".into()))),
    }
}

/// One process holding every face.
pub(crate) struct Alone;

impl Parts for Alone {
    fn sum(&self, _: &mut [u64]) -> Result<()> {
        Ok(())
    }
    fn agree(&self, r: Result<()>) -> Result<()> {
        r
    }
    fn gather(
        &self,
        pts: Vec<(super::Tag, super::FacePoint)>,
    ) -> Result<Option<Vec<super::FacePoint>>> {
        Ok(Some(pts.into_iter().map(|x| x.1).collect()))
    }
}

/// Sums u128 values over the processes, exactly: as four 32-bit limbs per value (a limb's
/// total over fewer than 2^32 processes fits a u64), recombined with carries.
pub(crate) fn sum_u128(parts: &dyn Parts, v: &mut [u128]) -> Result<()> {
    let mut limbs: Vec<u64> = v
        .iter()
        .flat_map(|&x| (0..4).map(move |j| ((x >> (32 * j)) as u32) as u64))
        .collect();
    parts.sum(&mut limbs)?;
    for (x, l) in v.iter_mut().zip(limbs.chunks_exact(4)) {
        *x = (0..4).fold(0u128, |acc, j| {
            acc.wrapping_add((l[j] as u128).wrapping_shl(32 * j as u32))
        });
    }
    Ok(())
}

/// Bits of a piece key below the owner seed: 16 for the face's index among its owner's faces,
/// 5 for the periodic image (27 codes).
pub(crate) const KEY_LOW_BITS: u32 = 21;

/// The largest number of faces a cell may own (the key's 16 bits).
pub(crate) const MAX_OWNED_FACES: usize = 1 << 16;

/// The key of face `index` of owner `owner` at periodic image `image` (each in {-1, 0, 1}).
pub(crate) fn piece_key(face_key: u64, image: [i8; 3]) -> u64 {
    let code = (image[0] + 1) as u64 * 9 + (image[1] + 1) as u64 * 3 + (image[2] + 1) as u64;
    face_key << 5 | code
}

/// Number of key bits for a network of `seeds` seeds (owner ids below `seeds`).
pub(crate) fn key_bits(seeds: usize) -> u32 {
    let b = 64 - (seeds.max(1) as u64 - 1).leading_zeros();
    b + KEY_LOW_BITS
}

/// The unit of mass for a box whose largest side is `side`: a power of two 2^e with
/// 2^88 units above any face area (4 side^2), so a shell's total over fewer than 2^39 pieces
/// fits a u128.
pub(crate) fn mass_quantum(side: f64) -> f64 {
    let e = (4.0 * side * side).log2().ceil() as i32 - 88;
    2f64.powi(e)
}

/// The mass of an area (exact shift of the float, rounded below one unit).
pub(crate) fn mass_of(area: f64, quantum: f64) -> u128 {
    (area / quantum).round() as u128
}

/// What the tree splits: counts by mass (multinomial) or a choice without replacement among
/// accepted points (multivariate hypergeometric).
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Split {
    Binomial,
    Hypergeometric,
}

/// Stream tags (the high half of the PCG state beside the seed).
pub(crate) const TAG_SPLIT: u64 = 0x7370_6c69_7400_0001;
pub(crate) const TAG_CHOOSE: u64 = 0x7370_6c69_7400_0002;
pub(crate) const TAG_DRAW: u64 = 0x6472_6177_0000_0003;
pub(crate) const TAG_PICK: u64 = 0x7069_636b_0000_0004;

/// The stream of (seed, purpose tag, shell, round, id).
pub(crate) fn stream(seed: u64, tag: u64, shell: u32, round: u32, id: u64) -> rand_pcg::Pcg64 {
    rand_pcg::Pcg64::new(
        (seed as u128) << 64 | tag as u128,
        (shell as u128) << 96 | (round as u128) << 64 | id as u128,
    )
}

/// A count to split in one shell: the shell, the count and the shell's total weight (over
/// every process).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Root {
    pub shell: u32,
    pub count: u64,
    pub total: u128,
}

/// A leaf of the tree that received points: shell, piece key, count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Leaf {
    pub shell: u32,
    pub key: u64,
    pub count: u64,
}

#[derive(Clone, Copy)]
struct Node {
    shell: u32,
    index: u64,
    count: u64,
    total: u128,
}

/// Splits each root's count over the keys of `[0, 2^bits)` down the fixed binary tree;
/// `local(shell, lo, hi)` is this process's weight of the keys in [lo, hi). Collective: every
/// process calls it with the same roots and gets the same leaves (in shell, key order).
pub(crate) fn descend(
    parts: &dyn Parts,
    seed: u64,
    round: u32,
    bits: u32,
    split: Split,
    roots: &[Root],
    local: &(dyn Fn(u32, u64, u64) -> u128 + Sync),
) -> Result<Vec<Leaf>> {
    let mut nodes: Vec<Node> = roots
        .iter()
        .filter(|r| r.count > 0)
        .map(|r| Node {
            shell: r.shell,
            index: 0,
            count: r.count,
            total: r.total,
        })
        .collect();
    let tag = match split {
        Split::Binomial => TAG_SPLIT,
        Split::Hypergeometric => TAG_CHOOSE,
    };
    for d in 0..bits {
        let half = bits - d - 1;
        let mut left: Vec<u128> = nodes
            .par_iter()
            .map(|n| {
                let lo = (2 * n.index) << half;
                local(n.shell, lo, lo + (1u64 << half))
            })
            .collect();
        sum_u128(parts, &mut left)?;
        let next: Vec<Result<[Option<Node>; 2]>> = nodes
            .par_iter()
            .zip(&left)
            .map(|(n, &wl)| {
                let Some(wr) = n.total.checked_sub(wl) else {
                    return Err(Error::Internal(format!(
                        "sampling tree: left weight {wl} above the node's {}",
                        n.total
                    )));
                };
                let cl = if wl == 0 {
                    0
                } else if wr == 0 {
                    n.count
                } else {
                    let heap = (1u64 << d) | n.index;
                    let mut rng = stream(seed, tag, n.shell, round, heap);
                    match split {
                        Split::Binomial => {
                            let p = wl as f64 / n.total as f64;
                            let b = rand_distr::Binomial::new(n.count, p.clamp(0.0, 1.0))
                                .map_err(|e| Error::Internal(e.to_string()))?;
                            rng.sample(b)
                        }
                        Split::Hypergeometric => {
                            hypergeometric(&mut rng, n.total as u64, wl as u64, n.count)?
                        }
                    }
                };
                let child = |i: u64, c: u64, w: u128| {
                    (c > 0).then_some(Node {
                        shell: n.shell,
                        index: i,
                        count: c,
                        total: w,
                    })
                };
                Ok([
                    child(2 * n.index, cl, wl),
                    child(2 * n.index + 1, n.count - cl, wr),
                ])
            })
            .collect();
        let mut out = Vec::with_capacity(nodes.len() * 2);
        for pair in next {
            out.extend(pair?.into_iter().flatten());
        }
        nodes = out;
    }
    Ok(nodes
        .into_iter()
        .map(|n| Leaf {
            shell: n.shell,
            key: n.index,
            count: n.count,
        })
        .collect())
}

/// `q` of the indices 0..a chosen uniformly without replacement from the stream, ascending.
pub(crate) fn choose(rng: &mut impl Rng, a: usize, q: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..a).collect();
    for i in 0..q.min(a) {
        let j = rng.random_range(i..a);
        idx.swap(i, j);
    }
    idx.truncate(q.min(a));
    idx.sort_unstable();
    idx
}

/// A hypergeometric variate: how many of `draws` points chosen without replacement among
/// `total` fall among `marked` of them. For a small mode (below 10) an inversion from
/// ln P(X = lowest), computed with ln-gamma; otherwise rand_distr's H2PE sampler. (rand_distr
/// also inverts for small modes, but forms P(X = lowest) as a running product of factorial
/// ratios, O(draws) per set-up, which overflows once ~50 marked points meet a large
/// population: 100 marked of 10^7, 10^5 draws gives "total_population_size is too large",
/// as the paper's full 2dFGRS run met.)
pub(crate) fn hypergeometric<R: Rng>(
    rng: &mut R,
    total: u64,
    marked: u64,
    draws: u64,
) -> Result<u64> {
    if marked > total || draws > total {
        return Err(Error::Internal(format!(
            "hypergeometric({total}, {marked}, {draws}): more marked or drawn than in all"
        )));
    }
    let mode = (draws as f64 + 1.0) * (marked as f64 + 1.0) / (total as f64 + 2.0);
    if mode < 10.0 {
        return Ok(hypergeometric_inversion(rng, total, marked, draws));
    }
    match rand_distr::Hypergeometric::new(total, marked, draws) {
        Ok(h) => Ok(rng.sample(h)),
        Err(rand_distr::HyperGeoError::PopulationTooLarge) => {
            Ok(hypergeometric_inversion(rng, total, marked, draws))
        }
        Err(e) => Err(Error::Internal(format!(
            "hypergeometric({total}, {marked}, {draws}): {e}"
        ))),
    }
}

/// Inversion of the hypergeometric law from its lowest value x0 = max(0, draws - (total -
/// marked)) upward, p(x + 1) = p(x) (marked - x)(draws - x) / ((x + 1)(total - marked - draws
/// + x + 1)); ln p(x0) from ln-gamma (relative error ~1e-8 at total ~ 1e7). Used where the
/// mode is small, so the walk is short; it never passes min(marked, draws).
fn hypergeometric_inversion<R: Rng>(rng: &mut R, total: u64, marked: u64, draws: u64) -> u64 {
    use statrs::function::gamma::ln_gamma;
    let lnc = |a: u64, b: u64| -> f64 {
        // ln C(a, b)
        ln_gamma(a as f64 + 1.0) - ln_gamma(b as f64 + 1.0) - ln_gamma((a - b) as f64 + 1.0)
    };
    let unmarked = total - marked;
    let x0 = draws.saturating_sub(unmarked);
    let x1 = marked.min(draws);
    let mut p = (lnc(marked, x0) + lnc(unmarked, draws - x0) - lnc(total, draws)).exp();
    let u: f64 = rng.random();
    let (mut x, mut cdf) = (x0, p);
    while u > cdf && x < x1 {
        p *= (marked - x) as f64 * (draws - x) as f64
            / ((x + 1) as f64 * (unmarked + x + 1 - draws) as f64);
        x += 1;
        cdf += p;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn u128_sums_recombine_their_limbs() {
        struct Twice;
        impl Parts for Twice {
            // two processes holding the same values
            fn sum(&self, v: &mut [u64]) -> Result<()> {
                v.iter_mut().for_each(|x| *x *= 2);
                Ok(())
            }
            fn agree(&self, r: Result<()>) -> Result<()> {
                r
            }
            fn gather(
                &self,
                _: Vec<(crate::sampling::Tag, crate::sampling::FacePoint)>,
            ) -> Result<Option<Vec<crate::sampling::FacePoint>>> {
                Ok(None)
            }
        }
        let mut v = [u128::MAX / 3, 1 << 100 | 7, 0];
        let want = [v[0] * 2, v[1] * 2, 0];
        sum_u128(&Twice, &mut v).unwrap();
        assert_eq!(v, want);
    }

    #[test]
    fn masses_are_the_areas_shifted() {
        let q = mass_quantum(1.0);
        // 2^88 units above 4 side^2: the quantum is 2^(2 - 88).
        assert_eq!(q, 2f64.powi(-86));
        let a = 0.123_456_789_012_345_67;
        assert_eq!(mass_of(a, q) as f64 * q, a);
        assert_eq!(key_bits(1), KEY_LOW_BITS);
        assert_eq!(key_bits(1024), 10 + KEY_LOW_BITS);
        assert_eq!(key_bits(1025), 11 + KEY_LOW_BITS);
        assert_eq!(piece_key(3, [0; 3]), 3 << 5 | 13);
    }

    #[test]
    fn the_tree_splits_a_count_by_weight_and_conserves_it() {
        // Four leaves of weights 1, 0, 3, 6 at keys 0, 1, 2, 7 of a 3-bit key space.
        let w = [(0u64, 1u128), (1, 0), (2, 3), (7, 6)];
        let local = |_: u32, lo: u64, hi: u64| -> u128 {
            w.iter()
                .filter(|x| x.0 >= lo && x.0 < hi)
                .map(|x| x.1)
                .sum()
        };
        let roots = [Root {
            shell: 0,
            count: 100_000,
            total: 10,
        }];
        let leaves = descend(&Alone, 9, 0, 3, Split::Binomial, &roots, &local).unwrap();
        assert_eq!(leaves.iter().map(|l| l.count).sum::<u64>(), 100_000);
        assert!(
            leaves.iter().all(|l| l.key != 1),
            "a weightless key gets nothing"
        );
        let at = |k: u64| leaves.iter().find(|l| l.key == k).map_or(0, |l| l.count);
        // Binomial sd at 0.6: sqrt(1e5 * 0.24) = 155; 5 sd.
        assert!((at(7) as f64 - 60_000.0).abs() < 775.0, "{leaves:?}");
        let again = descend(&Alone, 9, 0, 3, Split::Binomial, &roots, &local).unwrap();
        assert_eq!(leaves, again);
        // Without replacement: choosing all 10 units returns each leaf's weight exactly.
        let all = [Root {
            shell: 0,
            count: 10,
            total: 10,
        }];
        let got = descend(&Alone, 9, 0, 3, Split::Hypergeometric, &all, &local).unwrap();
        assert_eq!(
            got.iter().map(|l| (l.key, l.count)).collect::<Vec<_>>(),
            vec![(0, 1), (2, 3), (7, 6)]
        );
    }

    #[test]
    fn hypergeometric_where_rand_distr_overflows() {
        use rand::SeedableRng;
        // rand_distr's set-up overflows here (the paper's full 2dFGRS run met such a node):
        // mode n K / N = 1 takes its inversion, whose product grows by ~N per marked point
        let (n_tot, k, n) = (10_000_000u64, 100u64, 100_000u64);
        assert!(rand_distr::Hypergeometric::new(n_tot, k, n).is_err());
        // exact pmf: C(K,x) prod_{i<x} (n-i)/(N-i) prod_{j<K-x} (N-n-j)/(N-x-j)
        let binom = |a: u64, b: u64| (0..b).fold(1.0, |c, i| c * (a - i) as f64 / (i + 1) as f64);
        let pmf: Vec<f64> = (0..=k)
            .map(|x| {
                let a: f64 = (0..x)
                    .map(|i| (n - i) as f64 / (n_tot - i) as f64)
                    .product();
                let b: f64 = (0..k - x)
                    .map(|j| (n_tot - n - j) as f64 / (n_tot - x - j) as f64)
                    .product();
                binom(k, x) * a * b
            })
            .collect();
        assert!((pmf.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let draws = 40_000;
        let mut seen = [0u64; 5]; // x = 0, 1, 2, 3, >= 4
        for _ in 0..draws {
            let x = hypergeometric(&mut rng, n_tot, k, n).unwrap();
            assert!(x <= k);
            seen[(x as usize).min(4)] += 1;
        }
        let expect = [pmf[0], pmf[1], pmf[2], pmf[3], pmf[4..].iter().sum()];
        let chi2: f64 = (0..5)
            .map(|c| {
                let e = expect[c] * draws as f64;
                (seen[c] as f64 - e).powi(2) / e
            })
            .sum();
        // 4 degrees of freedom: P(chi2 > 18.47) = 0.001
        assert!(chi2 < 18.47, "chi2 {chi2}: {seen:?} vs {expect:?}");
        // both sides large, mode near 0: mean n K / N = 0.04 (sd of the mean 0.0014)
        assert!(rand_distr::Hypergeometric::new(1_000_000, 200, 200).is_err());
        let m: f64 = (0..20_000)
            .map(|_| hypergeometric(&mut rng, 1_000_000, 200, 200).unwrap() as f64)
            .sum::<f64>()
            / 20_000.0;
        assert!((m - 0.04).abs() < 5.0 * (0.04f64 / 20_000.0).sqrt(), "{m}");
        // all points drawn, or none marked: certain outcomes
        assert_eq!(
            hypergeometric(&mut rng, 1_000_000, 7, 1_000_000).unwrap(),
            7
        );
        assert_eq!(hypergeometric(&mut rng, 1_000_000, 0, 500_000).unwrap(), 0);
    }
}

/// `k` in-process parts on threads (tests): sums, agreements and the gather through shared
/// memory behind barriers, as the MPI parts do over messages.
#[cfg(test)]
pub(crate) mod threads {
    use super::{KEY_LOW_BITS, Parts};
    use crate::error::{Error, Result};
    use crate::sampling::{FacePoint, Tag};
    use std::sync::{Barrier, Mutex};

    pub(crate) struct Shared {
        sums: Mutex<Vec<Vec<u64>>>,
        errs: Mutex<Vec<Option<String>>>,
        pts: Mutex<Vec<Vec<(Tag, FacePoint)>>>,
        barrier: Barrier,
    }

    pub(crate) struct ThreadParts<'a> {
        pub(crate) me: usize,
        pub(crate) sh: &'a Shared,
        /// The whole network's first face id of each owner.
        pub(crate) starts: &'a [u32],
    }

    impl Shared {
        /// The shared state of `k` parts.
        pub(crate) fn new(k: usize) -> Shared {
            Shared {
                sums: Mutex::new(vec![Vec::new(); k]),
                errs: Mutex::new(vec![None; k]),
                pts: Mutex::new(vec![Vec::new(); k]),
                barrier: Barrier::new(k),
            }
        }
    }

    impl Parts for ThreadParts<'_> {
        fn sum(&self, v: &mut [u64]) -> Result<()> {
            self.sh.sums.lock().unwrap()[self.me] = v.to_vec();
            self.sh.barrier.wait();
            {
                let all = self.sh.sums.lock().unwrap();
                for (i, x) in v.iter_mut().enumerate() {
                    *x = all.iter().map(|s| s[i]).sum();
                }
            }
            self.sh.barrier.wait();
            Ok(())
        }
        fn agree(&self, r: Result<()>) -> Result<()> {
            self.sh.errs.lock().unwrap()[self.me] = r.err().map(|e| e.to_string());
            self.sh.barrier.wait();
            let first = self
                .sh
                .errs
                .lock()
                .unwrap()
                .iter()
                .enumerate()
                .find_map(|(k, e)| e.clone().map(|e| (k, e)));
            self.sh.barrier.wait();
            match first {
                None => Ok(()),
                Some((k, e)) => Err(Error::Input(format!("part {k} failed: {e}"))),
            }
        }
        fn gather(&self, pts: Vec<(Tag, FacePoint)>) -> Result<Option<Vec<FacePoint>>> {
            self.sh.pts.lock().unwrap()[self.me] = pts;
            self.sh.barrier.wait();
            let out = (self.me == 0).then(|| {
                let mut all: Vec<(Tag, FacePoint)> =
                    self.sh.pts.lock().unwrap().drain(..).flatten().collect();
                all.sort_unstable_by_key(|x| x.0);
                all.into_iter()
                    .map(|(tag, mut p)| {
                        let owner = (tag.2 >> KEY_LOW_BITS) as usize;
                        p.face = self.starts[owner] + ((tag.2 >> 5) & 0xffff) as u32;
                        p
                    })
                    .collect()
            });
            self.sh.barrier.wait();
            Ok(out)
        }
    }
}
