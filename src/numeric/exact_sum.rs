//! The exact sum of floating-point values, rounded once: a fixed-point integer over every
//! bit position an `f64` can hold (2^-1074 to 2^1023), so the sum is the same in any order
//! and can be reduced over processes as a vector of integers (docs/distributed.md,
//! "Per-rank catalogs").
//!
//! A finite `f64` is an integer m < 2^53 times 2^(p - 1074) with 0 <= p <= 2045; it is added
//! to 32-bit digits held in u64 limbs (positive and negative values apart), each addition
//! adding less than 2^32 to at most three limbs. A limb therefore holds the additions of
//! 2^32 values without overflow; the digits are renormalised (carries propagated) every 2^31
//! additions and before the limbs leave the accumulator ([`ExactSum::limbs`]), so the limbs
//! of fewer than 2^32 accumulators can be added element-wise in u64 and normalised again.
//! The value is rounded to the nearest `f64` (ties to even) once, at the end.

/// Number of 32-bit digits: 2045 + 85 bits of one addition, plus 64 bits of carries.
const DIGITS: usize = 70;

/// Renormalise after this many additions (a limb then holds below 2^63).
const RENORMALISE: u64 = 1 << 31;

/// An exact sum of finite `f64` values (non-finite values are refused by [`ExactSum::add`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ExactSum {
    pos: [u64; DIGITS],
    neg: [u64; DIGITS],
    pending: u64,
}

impl Default for ExactSum {
    fn default() -> Self {
        ExactSum {
            pos: [0; DIGITS],
            neg: [0; DIGITS],
            pending: 0,
        }
    }
}

fn normalise(d: &mut [u64]) {
    let mut carry = 0u64;
    for x in d.iter_mut() {
        let v = *x as u128 + carry as u128;
        *x = (v & 0xffff_ffff) as u64;
        carry = (v >> 32) as u64;
    }
    // the top digits are headroom: a carry out of them would need more than 2^64 additions
    debug_assert_eq!(carry, 0);
}

/// a - b for normalised digit vectors with a >= b.
fn sub(a: &[u64], b: &[u64]) -> Vec<u64> {
    let mut borrow = 0i64;
    a.iter()
        .zip(b)
        .map(|(&x, &y)| {
            let mut v = x as i64 - y as i64 - borrow;
            borrow = 0;
            if v < 0 {
                v += 1 << 32;
                borrow = 1;
            }
            v as u64
        })
        .collect()
}

fn cmp(a: &[u64], b: &[u64]) -> std::cmp::Ordering {
    a.iter().rev().cmp(b.iter().rev())
}

/// x 2^e for a normal result (exact: the scaling by powers of two in at most three steps
/// stays in the normal range when the result does).
fn scale(mut x: f64, mut e: i32) -> f64 {
    while e != 0 {
        let s = e.clamp(-1000, 1000);
        x *= f64::from_bits(((1023 + s) as u64) << 52);
        e -= s;
    }
    x
}

/// The nearest f64 of the normalised digits d (value sum d_i 2^(32 i - 1074)).
fn round(d: &[u64]) -> f64 {
    let Some(top) = d.iter().rposition(|&x| x != 0) else {
        return 0.0;
    };
    let h = 32 * top as u32 + (63 - d[top].leading_zeros()); // highest set bit
    if h < 64 {
        let v = d[0] | d.get(1).map_or(0, |&x| x << 32);
        // below 2^53 the value is exactly representable (possibly subnormal); above, the
        // conversion rounds correctly and the scaled result is normal
        return if v < 1 << 53 {
            v as f64 * f64::from_bits(1)
        } else {
            scale(v as f64, -1074)
        };
    }
    // the 64 bits from h down, the bits below folded into a sticky bit
    let lo = h - 63;
    let bit = |i: u32| (d[(i / 32) as usize] >> (i % 32)) & 1;
    let mut t = 0u64;
    for i in (lo..=h).rev() {
        t = t << 1 | bit(i);
    }
    let sticky = (0..lo).any(|i| bit(i) == 1);
    scale((t | sticky as u64) as f64, lo as i32 - 1074)
}

impl ExactSum {
    /// Adds a finite value; a NaN or an infinity is an error (its sum has no exact value).
    #[inline]
    pub fn add(&mut self, x: f64) -> crate::error::Result<()> {
        if !x.is_finite() {
            return Err(crate::error::Error::Input(format!(
                "an exact sum of a non-finite value ({x})"
            )));
        }
        let b = x.to_bits();
        let e = ((b >> 52) & 0x7ff) as u32;
        let f = b & ((1 << 52) - 1);
        let (m, p) = if e == 0 { (f, 0) } else { (f | 1 << 52, e - 1) };
        if m == 0 {
            return Ok(());
        }
        let d = if b >> 63 == 1 {
            &mut self.neg
        } else {
            &mut self.pos
        };
        let (i, off) = ((p / 32) as usize, p % 32);
        let v = (m as u128) << off;
        d[i] += (v & 0xffff_ffff) as u64;
        d[i + 1] += ((v >> 32) & 0xffff_ffff) as u64;
        d[i + 2] += (v >> 64) as u64;
        self.pending += 1;
        if self.pending >= RENORMALISE {
            normalise(&mut self.pos);
            normalise(&mut self.neg);
            self.pending = 0;
        }
        Ok(())
    }

    /// Adds the sum of another accumulator (exact; the order of merges and additions does not
    /// change the sum). Invariant: a digit is at most (pending + 1)(2^32 - 1), so after a merge
    /// it is at most the sum of both bounds, and the digits are renormalised first when that
    /// could pass the renormalisation threshold.
    pub fn merge(&mut self, o: &ExactSum) {
        if self.pending + o.pending + 1 >= RENORMALISE {
            normalise(&mut self.pos);
            normalise(&mut self.neg);
            let (mut p, mut n) = (o.pos, o.neg);
            normalise(&mut p);
            normalise(&mut n);
            self.pos.iter_mut().zip(&p).for_each(|(x, y)| *x += y);
            self.neg.iter_mut().zip(&n).for_each(|(x, y)| *x += y);
            self.pending = 1;
        } else {
            self.pos.iter_mut().zip(&o.pos).for_each(|(x, y)| *x += y);
            self.neg.iter_mut().zip(&o.neg).for_each(|(x, y)| *x += y);
            self.pending += o.pending + 1;
        }
    }

    /// The number of limbs of [`ExactSum::limbs`].
    pub const LIMBS: usize = 2 * DIGITS;

    /// The accumulator as normalised integers (each below 2^32): the element-wise sum of the
    /// limbs of fewer than 2^32 accumulators is the limbs of their sum ([`ExactSum::from_limbs`]).
    pub fn limbs(&self) -> Vec<u64> {
        let (mut p, mut n) = (self.pos, self.neg);
        normalise(&mut p);
        normalise(&mut n);
        let mut l = p.to_vec();
        l.extend(n);
        l
    }

    /// The accumulator of limbs summed element-wise over accumulators (see [`ExactSum::limbs`]);
    /// a vector of another length is an error.
    pub fn from_limbs(l: &[u64]) -> crate::error::Result<ExactSum> {
        if l.len() != 2 * DIGITS || l.iter().any(|&x| x >= 1 << 63) {
            return Err(crate::error::Error::Internal(format!(
                "exact sum limbs: {} values, want {} below 2^63",
                l.len(),
                2 * DIGITS
            )));
        }
        let mut s = ExactSum::default();
        s.pos.copy_from_slice(&l[..DIGITS]);
        s.neg.copy_from_slice(&l[DIGITS..]);
        normalise(&mut s.pos);
        normalise(&mut s.neg);
        Ok(s)
    }

    /// The sum rounded to the nearest f64 (ties to even); +0 for an empty or zero sum; an
    /// infinity when the exact sum exceeds the largest finite f64 (after rounding).
    pub fn value(&self) -> f64 {
        let (mut p, mut n) = (self.pos, self.neg);
        normalise(&mut p);
        normalise(&mut n);
        match cmp(&p, &n) {
            std::cmp::Ordering::Equal => 0.0,
            std::cmp::Ordering::Greater => round(&sub(&p, &n)),
            std::cmp::Ordering::Less => -round(&sub(&n, &p)),
        }
    }
}

/// The exact sum of finite values, rounded once.
///
/// ```
/// use voronet::numeric::exact_sum::exact_sum;
/// // naive summation loses the 1.0 in either order; the exact sum keeps it
/// assert_eq!(exact_sum(&[1e100, 1.0, -1e100]).unwrap(), 1.0);
/// assert_eq!(exact_sum(&[0.1, 0.2, 0.3]).unwrap(), 0.6);
/// ```
pub fn exact_sum(xs: &[f64]) -> crate::error::Result<f64> {
    let mut s = ExactSum::default();
    for &x in xs {
        s.add(x)?;
    }
    Ok(s.value())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Exact rational reference: the sum as a big integer of units 2^-1074, through i128 for
    /// values whose units fit (|x| < 2^40 and x a multiple of 2^-60 here).
    fn reference(xs: &[f64]) -> f64 {
        // every x = k 2^-60 exactly with |k| < 2^100: sum in i128, then one rounding of
        // k_total 2^-60 (i128 -> f64 conversion rounds to nearest even, scaling is exact)
        let k: i128 = xs.iter().map(|&x| (x * 2f64.powi(60)) as i128).sum();
        k as f64 * 2f64.powi(-60)
    }

    #[test]
    fn the_sum_is_exact_and_independent_of_the_order() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        for trial in 0..200 {
            let n = 1 + trial * 7;
            // multiples of 2^-60 below 2^30 in magnitude, mixed signs and magnitudes: the
            // i128 reference is exact for them
            let xs: Vec<f64> = (0..n)
                .map(|_| {
                    let mant = rng.random_range(0u64..1 << 53) as f64;
                    let e = rng.random_range(-60i32..-23);
                    let s = if rng.random::<bool>() { 1.0 } else { -1.0 };
                    s * mant * 2f64.powi(e)
                })
                .collect();
            let want = reference(&xs);
            let got = exact_sum(&xs).unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "trial {trial}");
            let mut rev = xs.clone();
            rev.reverse();
            assert_eq!(exact_sum(&rev).unwrap().to_bits(), got.to_bits());
            // split into two accumulators whose limbs are added: the same sum
            let (a, b) = xs.split_at(n / 2);
            let (mut sa, mut sb) = (ExactSum::default(), ExactSum::default());
            a.iter().for_each(|&x| sa.add(x).unwrap());
            b.iter().for_each(|&x| sb.add(x).unwrap());
            let l: Vec<u64> = sa
                .limbs()
                .iter()
                .zip(sb.limbs())
                .map(|(x, y)| x + y)
                .collect();
            assert_eq!(
                ExactSum::from_limbs(&l).unwrap().value().to_bits(),
                got.to_bits()
            );
        }
    }

    #[test]
    fn merges_are_exact_in_any_grouping() {
        // 0.1 summed 1000 times: the exact sum of the f64 0.1 (not 100) rounded once, the
        // same for one accumulator and for merges of uneven groups in two nestings
        let x = 0.1f64;
        let mut one = ExactSum::default();
        (0..1000).for_each(|_| one.add(x).unwrap());
        // the reference: the f64 0.1 is 3602879701896397 * 2^-55; times 1000 in i128, rounded
        // once (the i128 -> f64 conversion rounds to nearest, the scaling is exact)
        let want = (3602879701896397i128 * 1000) as f64 * 2f64.powi(-55);
        assert_eq!(one.value().to_bits(), want.to_bits());
        let mut acc = ExactSum::default();
        for g in [1usize, 7, 300, 692] {
            let mut part = ExactSum::default();
            (0..g).for_each(|_| part.add(x).unwrap());
            acc.merge(&part);
        }
        assert_eq!(acc.value().to_bits(), want.to_bits());
        // the renormalising branch: pending counts near the threshold
        let mut big = ExactSum::default();
        big.add(-2.5).unwrap();
        big.pending = RENORMALISE - 1;
        let mut other = ExactSum::default();
        other.add(4.0).unwrap();
        big.merge(&other);
        assert_eq!(big.pending, 1);
        assert_eq!(big.value(), 1.5);
    }

    #[test]
    fn extremes_round_correctly() {
        // ties to even: 2^53 + 1 is halfway between 2^53 and 2^53 + 2
        assert_eq!(
            exact_sum(&[9007199254740992.0, 1.0]).unwrap(),
            9007199254740992.0
        );
        // above the tie: the sticky bit far below decides
        let x = exact_sum(&[9007199254740992.0, 1.0, 2f64.powi(-1000)]).unwrap();
        assert_eq!(x, 9007199254740994.0);
        // subnormals are exact
        let tiny = f64::from_bits(1);
        assert_eq!(exact_sum(&[tiny, tiny, tiny]).unwrap(), f64::from_bits(3));
        // the largest values: MAX + MAX overflows to infinity, MAX - MAX is 0
        assert_eq!(exact_sum(&[f64::MAX, -f64::MAX]).unwrap(), 0.0);
        assert_eq!(exact_sum(&[f64::MAX, f64::MAX]).unwrap(), f64::INFINITY);
        assert_eq!(exact_sum(&[f64::MAX, 1.0]).unwrap(), f64::MAX);
        assert_eq!(exact_sum(&[-2.5, 1.0]).unwrap(), -1.5);
        assert!(exact_sum(&[1.0, f64::NAN]).is_err());
        assert_eq!(exact_sum(&[]).unwrap(), 0.0);
    }
}
