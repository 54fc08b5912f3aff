//! Random catalogs for the estimators: uniform in a box, uniform in a survey slice (a range of
//! RA, Dec and distance), the paper's z^2 radial law, and a radial law following a given N(z).
//! Sky randoms are (ra, dec, z) triples; [`to_cartesian`] places them with a distance law.

use crate::error::{Error, Result};
use crate::rng::stream as rng;
use rand::Rng;

/// `n` points uniform in the box [lo, hi].
pub fn uniform_box(n: usize, lo: [f64; 3], hi: [f64; 3], seed: u64) -> Result<Vec<[f64; 3]>> {
    crate::limits::units("n", n, crate::limits::BYTES_PER_POINT)?;
    for d in 0..3 {
        if !(lo[d].is_finite() && hi[d].is_finite() && hi[d] > lo[d]) {
            return Err(Error::param(
                "box",
                format!("{lo:?}..{hi:?}"),
                "need lo < hi, finite",
            ));
        }
    }
    let mut r = rng(seed, 1);
    Ok((0..n)
        .map(|_| [0, 1, 2].map(|d| lo[d] + (hi[d] - lo[d]) * r.random::<f64>()))
        .collect())
}

/// The angular footprint of a slice: RA in [ra_min, ra_max] (deg, may wrap through 0 when
/// ra_min > ra_max) and Dec in [dec_min, dec_max] (deg).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Footprint {
    pub ra_min: f64,
    pub ra_max: f64,
    pub dec_min: f64,
    pub dec_max: f64,
}

impl Footprint {
    fn check(&self) -> Result<()> {
        if !(-90.0..=90.0).contains(&self.dec_min)
            || !(-90.0..=90.0).contains(&self.dec_max)
            || self.dec_max <= self.dec_min
        {
            return Err(Error::param(
                "dec",
                format!("[{}, {}]", self.dec_min, self.dec_max),
                "need -90 <= dec_min < dec_max <= 90",
            ));
        }
        if !(self.ra_min.is_finite() && self.ra_max.is_finite()) || self.ra_min == self.ra_max {
            return Err(Error::param(
                "ra",
                format!("[{}, {}]", self.ra_min, self.ra_max),
                "need two different finite RA limits",
            ));
        }
        Ok(())
    }
    /// A direction uniform on the sphere inside the footprint (uniform in RA and in sin Dec).
    pub fn sample(&self, r: &mut impl Rng) -> (f64, f64) {
        let width = (self.ra_max - self.ra_min).rem_euclid(360.0);
        let ra = (self.ra_min + width * r.random::<f64>()).rem_euclid(360.0);
        let (s0, s1) = (
            self.dec_min.to_radians().sin(),
            self.dec_max.to_radians().sin(),
        );
        let dec = (s0 + (s1 - s0) * r.random::<f64>()).asin().to_degrees();
        (ra, dec)
    }
}

/// The radial law of sky randoms.
#[derive(Debug, Clone)]
pub enum Radial {
    /// The paper's law: p(z) proportional to z^2 on [z_min, z_max] (uniform in volume for
    /// D proportional to z).
    Z2 { z_min: f64, z_max: f64 },
    /// A tabulated N(z): histogram with `edges` (increasing) and non-negative `counts`;
    /// sampled piecewise uniformly inside the chosen bin.
    Nz { edges: Vec<f64>, counts: Vec<f64> },
}

impl Radial {
    /// The N(z) histogram of a set of redshifts in `nbins` equal bins over their range.
    pub fn nz_of(zs: &[f64], nbins: usize) -> Result<Radial> {
        if zs.len() < 2 || nbins == 0 {
            return Err(Error::param(
                "redshifts",
                zs.len(),
                "need at least two redshifts and one bin",
            ));
        }
        let lo = zs.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = zs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        if hi <= lo {
            return Err(Error::param("redshifts", lo, "all redshifts are equal"));
        }
        let w = (hi - lo) / nbins as f64;
        let mut counts = vec![0.0; nbins];
        for &z in zs {
            counts[(((z - lo) / w) as usize).min(nbins - 1)] += 1.0;
        }
        let edges = (0..=nbins)
            .map(|k| if k == nbins { hi } else { lo + w * k as f64 })
            .collect();
        Ok(Radial::Nz { edges, counts })
    }

    fn check(&self) -> Result<()> {
        match self {
            Radial::Z2 { z_min, z_max } => {
                if !(*z_min >= 0.0 && z_max > z_min && z_max.is_finite()) {
                    return Err(Error::param(
                        "z range",
                        format!("[{z_min}, {z_max}]"),
                        "need 0 <= z_min < z_max",
                    ));
                }
            }
            Radial::Nz { edges, counts } => {
                if edges.len() != counts.len() + 1
                    || counts.is_empty()
                    || edges
                        .windows(2)
                        .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
                    || counts.iter().any(|c| c.is_nan() || *c < 0.0)
                    || counts.iter().sum::<f64>() <= 0.0
                {
                    return Err(Error::param(
                        "N(z)",
                        counts.len(),
                        "need increasing edges, one more than counts, counts >= 0 not all zero",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Samples `n` redshifts.
    pub fn sample(&self, n: usize, seed: u64) -> Result<Vec<f64>> {
        self.check()?;
        let mut r = rng(seed, 2);
        Ok(match self {
            Radial::Z2 { z_min, z_max } => {
                let (a, b) = (z_min.powi(3), z_max.powi(3));
                (0..n)
                    .map(|_| (a + (b - a) * r.random::<f64>()).cbrt())
                    .collect()
            }
            Radial::Nz { edges, counts } => {
                let total: f64 = counts.iter().sum();
                let mut cdf = Vec::with_capacity(counts.len());
                let mut acc = 0.0;
                for c in counts {
                    acc += c / total;
                    cdf.push(acc);
                }
                (0..n)
                    .map(|_| {
                        let u: f64 = r.random();
                        let k = cdf.partition_point(|&c| c <= u).min(counts.len() - 1);
                        edges[k] + (edges[k + 1] - edges[k]) * r.random::<f64>()
                    })
                    .collect()
            }
        })
    }
}

/// `n` sky randoms (ra, dec, z) in a footprint with a radial law.
pub fn sky(n: usize, fp: &Footprint, radial: &Radial, seed: u64) -> Result<Vec<(f64, f64, f64)>> {
    crate::limits::units("n", n, crate::limits::BYTES_PER_POINT)?;
    fp.check()?;
    let zs = radial.sample(n, seed)?;
    let mut r = rng(seed, 3);
    Ok(zs
        .into_iter()
        .map(|z| {
            let (ra, dec) = fp.sample(&mut r);
            (ra, dec, z)
        })
        .collect())
}

/// `n` points uniform in volume in a slice: footprint times distances [d_min, d_max].
pub fn uniform_slice(
    n: usize,
    fp: &Footprint,
    d_min: f64,
    d_max: f64,
    seed: u64,
) -> Result<Vec<[f64; 3]>> {
    let pts = sky(
        n,
        fp,
        &Radial::Z2 {
            z_min: d_min,
            z_max: d_max,
        },
        seed,
    )?;
    Ok(pts
        .into_iter()
        .map(|(ra, dec, d)| crate::catalog::coords::cartesian([0.0; 3], ra, dec, d))
        .collect())
}

/// Cartesian positions of sky points with distance D = `per_z` * z (e.g. c/100 for Mpc/h).
pub fn to_cartesian(pts: &[(f64, f64, f64)], per_z: f64) -> Vec<[f64; 3]> {
    to_cartesian_by(pts, |z| per_z * z)
}

/// [`to_cartesian`] at the distances of a cosmology (Hubble law or flat Lambda-CDM).
pub fn to_cartesian_in(
    pts: &[(f64, f64, f64)],
    cosmo: &crate::cosmology::Cosmology,
) -> Vec<[f64; 3]> {
    to_cartesian_by(pts, |z| cosmo.distance_mpc(z))
}

fn to_cartesian_by(pts: &[(f64, f64, f64)], dist: impl Fn(f64) -> f64) -> Vec<[f64; 3]> {
    pts.iter()
        .map(|&(ra, dec, z)| crate::catalog::coords::cartesian([0.0; 3], ra, dec, dist(z)))
        .collect()
}

/// `n` uniform randoms filling the periodic box [0, L]^3, or else the bounding box of `data`;
/// an error names the flat axis when the data's box has no volume.
pub fn uniform_around(
    data: &[[f64; 3]],
    periodic: Option<f64>,
    n: usize,
    seed: u64,
) -> Result<Vec<[f64; 3]>> {
    let (lo, hi) = match periodic {
        Some(l) => ([0.0; 3], [l; 3]),
        None => (
            data.iter()
                .fold([f64::INFINITY; 3], |m, q| [0, 1, 2].map(|k| m[k].min(q[k]))),
            data.iter().fold([f64::NEG_INFINITY; 3], |m, q| {
                [0, 1, 2].map(|k| m[k].max(q[k]))
            }),
        ),
    };
    if let Some(d) = (0..3).find(|&k| lo[k].is_nan() || lo[k] >= hi[k]) {
        let ax = ["x", "y", "z"][d];
        return Err(Error::param(
            "randoms",
            n,
            format!(
                "the data's bounding box is flat in {ax} ({ax} = {} for every point), so \
                 uniform randoms have no volume to fill: give a randoms file or a periodic box",
                lo[d]
            ),
        ));
    }
    uniform_box(n, lo, hi, seed)
}
