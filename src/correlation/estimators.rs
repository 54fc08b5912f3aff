//! Estimators of xi(r) from pair counts: natural DD/RR - 1 (the paper's eq. 16.4.6 of Coles &
//! Lucchin) and Landy-Szalay (DD - 2 DR + RR)/RR, each count normalised by its number of pairs,
//! with Poisson errors (1 + xi)/sqrt(DD) and delete-one jackknife errors over regions.

use super::pairs::{Bins, PairCounts, Sample};
use crate::error::{Error, Result};

/// Which estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Estimator {
    /// xi = (DD/N_DD) / (RR/N_RR) - 1.
    Natural,
    /// xi = (dd - 2 dr + rr) / rr with dd = DD/N_DD, dr = DR/N_DR, rr = RR/N_RR.
    LandySzalay,
}

impl std::str::FromStr for Estimator {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "natural" | "dd/rr" => Ok(Estimator::Natural),
            "ls" | "landy-szalay" => Ok(Estimator::LandySzalay),
            _ => Err(Error::param("estimator", s, "expected natural or ls")),
        }
    }
}

/// Weight totals of a sample, overall and with each jackknife region removed.
#[derive(Debug, Clone)]
pub struct Totals {
    /// Sum of weights and of squared weights.
    pub w: f64,
    pub w2: f64,
    /// Per region k: (sum w, sum w^2) of the points in region k.
    pub in_region: Vec<(f64, f64)>,
}

impl Totals {
    /// Totals of a sample over `regions` regions (labels must be < regions).
    pub fn of(s: &Sample, regions: usize) -> Totals {
        let (w, w2) = s.weight_sums();
        let mut in_region = vec![(0.0, 0.0); regions];
        if let Some(r) = s.regions {
            for (i, &k) in r.iter().enumerate() {
                let wi = s.weights.map_or(1.0, |w| w[i]);
                if (k as usize) < regions {
                    in_region[k as usize].0 += wi;
                    in_region[k as usize].1 += wi * wi;
                }
            }
        }
        Totals { w, w2, in_region }
    }
    fn without(&self, k: usize) -> (f64, f64) {
        let (a, b) = self.in_region[k];
        (self.w - a, self.w2 - b)
    }
}

/// Weighted counts per bin with their normalisation (number of pairs), and the same for every
/// delete-one jackknife resample.
#[derive(Debug, Clone)]
pub struct Normalised {
    pub counts: Vec<f64>,
    pub norm: f64,
    pub jack: Vec<(Vec<f64>, f64)>,
}

fn auto_norm(w: f64, w2: f64) -> f64 {
    0.5 * (w * w - w2)
}

impl Normalised {
    /// Auto counts: normalisation (W^2 - sum w^2)/2 (= N(N-1)/2 unweighted).
    pub fn auto(pc: &PairCounts, t: &Totals) -> Normalised {
        let nb = pc.nbins();
        let jack = (0..pc.regions)
            .map(|k| {
                let (w, w2) = t.without(k);
                (
                    (0..nb).map(|b| pc.without_region(k, b)).collect(),
                    auto_norm(w, w2),
                )
            })
            .collect();
        Normalised {
            counts: pc.weighted.clone(),
            norm: auto_norm(t.w, t.w2),
            jack,
        }
    }
    /// Cross counts: normalisation W_a W_b.
    pub fn cross(pc: &PairCounts, ta: &Totals, tb: &Totals) -> Normalised {
        let nb = pc.nbins();
        let jack = (0..pc.regions)
            .map(|k| {
                (
                    (0..nb).map(|b| pc.without_region(k, b)).collect(),
                    ta.without(k).0 * tb.without(k).0,
                )
            })
            .collect();
        Normalised {
            counts: pc.weighted.clone(),
            norm: ta.w * tb.w,
            jack,
        }
    }
    /// Expected RR of N uniform points in a periodic box of volume V: N(N-1)/2 x shell / V,
    /// normalised by N(N-1)/2 (so `counts / norm` is the shell's volume fraction).
    pub fn analytic_rr(bins: &Bins, n: usize, volume: f64) -> Normalised {
        let npairs = n as f64 * (n as f64 - 1.0) / 2.0;
        let counts = bins
            .edges()
            .windows(2)
            .map(|e| npairs * shell_volume(e[0], e[1]) / volume)
            .collect();
        Normalised {
            counts,
            norm: npairs,
            jack: Vec::new(),
        }
    }
}

/// Volume of the spherical shell lo <= r < hi.
pub fn shell_volume(lo: f64, hi: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * (hi.powi(3) - lo.powi(3))
}

/// One bin of an estimated correlation function.
#[derive(Debug, Clone, serde::Serialize)]
pub struct XiBin {
    pub rmin: f64,
    pub rmax: f64,
    /// Bin centre (geometric mean for rmin > 0).
    pub r: f64,
    pub dd: f64,
    pub dr: Option<f64>,
    pub rr: f64,
    /// xi; NaN when RR is 0 in the bin.
    pub xi: f64,
    /// Poisson error (1 + xi)/sqrt(DD) (infinite when DD = 0).
    pub xi_err_poisson: f64,
    /// Jackknife error sqrt((K-1)/K sum_k (xi_k - mean)^2), when regions were given.
    pub xi_err_jack: Option<f64>,
}

impl XiBin {
    /// The quoted error: jackknife when available, Poisson otherwise.
    pub fn err(&self) -> f64 {
        self.xi_err_jack.unwrap_or(self.xi_err_poisson)
    }
}

fn estimate(est: Estimator, dd: f64, dr: f64, rr: f64) -> f64 {
    if rr <= 0.0 {
        return f64::NAN;
    }
    match est {
        Estimator::Natural => dd / rr - 1.0,
        Estimator::LandySzalay => (dd - 2.0 * dr + rr) / rr,
    }
}

/// xi per bin. `dr` is required for Landy-Szalay; `dd_raw` are the unweighted DD counts (for
/// the Poisson error). Jackknife errors when every count set carries the same K >= 2 resamples.
pub fn xi(
    est: Estimator,
    bins: &Bins,
    dd: &Normalised,
    dr: Option<&Normalised>,
    rr: &Normalised,
    dd_raw: &[u64],
) -> Result<Vec<XiBin>> {
    if est == Estimator::LandySzalay && dr.is_none() {
        return Err(Error::param(
            "estimator",
            "ls",
            "Landy-Szalay needs data-random cross counts",
        ));
    }
    let nb = bins.len();
    for (name, n) in [("dd", dd.counts.len()), ("rr", rr.counts.len())] {
        if n != nb {
            return Err(Error::param(name, n, format!("expected {nb} bins")));
        }
    }
    if dd.norm <= 0.0 || rr.norm <= 0.0 {
        return Err(Error::param(
            "counts",
            dd.norm.min(rr.norm),
            "need at least two data points and two randoms",
        ));
    }
    let k = dd.jack.len();
    let use_jack = k >= 2 && rr.jack.len() == k && dr.is_none_or(|d| d.jack.len() == k);
    let centres = bins.centres();
    let mut out = Vec::with_capacity(nb);
    for b in 0..nb {
        let d = dd.counts[b] / dd.norm;
        let x = dr.map_or(0.0, |n| n.counts[b] / n.norm);
        let r = rr.counts[b] / rr.norm;
        let v = estimate(est, d, x, r);
        let jack = use_jack.then(|| {
            let xs: Vec<f64> = (0..k)
                .map(|j| {
                    let (dc, dn) = (&dd.jack[j].0, dd.jack[j].1);
                    let (rc, rn) = (&rr.jack[j].0, rr.jack[j].1);
                    let xj = dr.map_or(0.0, |n| n.jack[j].0[b] / n.jack[j].1);
                    estimate(est, dc[b] / dn, xj, rc[b] / rn)
                })
                .filter(|x| x.is_finite())
                .collect();
            let m = xs.iter().sum::<f64>() / xs.len() as f64;
            let kk = xs.len() as f64;
            ((kk - 1.0) / kk * xs.iter().map(|x| (x - m).powi(2)).sum::<f64>()).sqrt()
        });
        let e = bins.edges();
        out.push(XiBin {
            rmin: e[b],
            rmax: e[b + 1],
            r: centres[b],
            dd: dd.counts[b],
            dr: dr.map(|n| n.counts[b]),
            rr: rr.counts[b],
            xi: v,
            xi_err_poisson: (1.0 + v).abs() / (dd_raw[b] as f64).sqrt(),
            xi_err_jack: jack,
        });
    }
    Ok(out)
}
