//! Normalisation, histograms, moments and fits of the volume PDFs (SPEC section 4, Table 3).
//!
//! chi^2 is Pearson's sum (O - E)^2 / E over the NBIN classes of [0, max x], with E the law's
//! probability of each class (integrated, not the pdf at the centre) times N; the last class
//! extends to infinity so that the expected counts sum to N. Adjacent classes are merged from
//! the left until each group holds at least `MIN_COUNT` observed cells (a grouping fixed by the
//! data, so chi^2 is a smooth function of the fitted parameter).

use super::laws::VolumeLaw;
use super::tails::chi2_sf;
use crate::error::{Error, Result};
use crate::numeric::gamma::{digamma, trigamma};
use crate::numeric::golden_max;

/// Minimum observed count of a chi^2 group.
pub const MIN_COUNT: u64 = 5;

/// x = V / <V> of positive finite volumes.
///
/// ```
/// use voronet::stats::fit::normalise;
/// let x = normalise(&[1.0, 2.0, 3.0, 6.0])?;
/// assert_eq!(x, vec![1.0 / 3.0, 2.0 / 3.0, 1.0, 2.0]); // divided by the mean, 3
/// assert!(normalise(&[1.0, 0.0]).is_err()); // a zero (or negative, NaN) volume
/// assert!(normalise(&[1.0]).is_err()); // one volume has no statistics
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn normalise(volumes: &[f64]) -> Result<Vec<f64>> {
    if volumes.len() < 2 {
        return Err(Error::Input(format!(
            "{} volumes: at least 2 are needed for volume statistics",
            volumes.len()
        )));
    }
    if let Some((i, v)) = volumes
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v > 0.0))
    {
        return Err(Error::Input(format!(
            "volume {i} is {v}: volumes must be positive and finite"
        )));
    }
    let mean = volumes.iter().sum::<f64>() / volumes.len() as f64;
    Ok(volumes.iter().map(|v| v / mean).collect())
}

/// Sample moments of the normalised volumes, with the standard error of the variance.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Moments {
    pub n: usize,
    pub mean: f64,
    pub variance: f64,
    /// Standard error of the variance, sqrt((m4 - m2^2) / n) (independent cells assumed).
    pub variance_error: f64,
    pub skewness: f64,
    pub excess_kurtosis: f64,
    /// Moment estimate of the gamma shape, 1 / variance (mean is 1).
    pub shape_moments: f64,
    /// Its standard error (propagated from `variance_error`).
    pub shape_moments_error: f64,
}

/// Moments of a sample (two passes, sequential sums: deterministic).
///
/// ```
/// use voronet::stats::fit::moments;
/// // x = 0.5, 1, 1.5 (mean 1): m2 = 1/6, the unbiased variance 1/4, skewness 0; the excess
/// // kurtosis of three equally spaced points is m4 / m2^2 - 3 = (1/24) / (1/36) - 3 = -1.5.
/// let m = moments(&[0.5, 1.0, 1.5]);
/// assert_eq!(m.mean, 1.0);
/// assert!((m.variance - 0.25).abs() < 1e-15);
/// assert!(m.skewness.abs() < 1e-15);
/// assert!((m.excess_kurtosis + 1.5).abs() < 1e-13);
/// assert!((m.shape_moments - 4.0).abs() < 1e-13); // the gamma shape 1 / variance
/// ```
pub fn moments(x: &[f64]) -> Moments {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let (mut m2, mut m3, mut m4) = (0.0, 0.0, 0.0);
    for &v in x {
        let d = v - mean;
        let d2 = d * d;
        m2 += d2;
        m3 += d2 * d;
        m4 += d2 * d2;
    }
    m2 /= n;
    m3 /= n;
    m4 /= n;
    let variance_error = ((m4 - m2 * m2) / n).sqrt();
    let variance = m2 * n / (n - 1.0);
    Moments {
        n: x.len(),
        mean,
        variance,
        variance_error,
        skewness: m3 / m2.powf(1.5),
        excess_kurtosis: m4 / (m2 * m2) - 3.0,
        shape_moments: mean * mean / variance,
        shape_moments_error: mean * mean * variance_error / (variance * variance),
    }
}

/// A histogram of normalised volumes in `nbin` equal classes of [0, max x].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Histogram {
    pub width: f64,
    pub counts: Vec<u64>,
    pub n: usize,
}

impl Histogram {
    /// Histograms `x` (all finite, >= 0) in `nbin` classes of [0, max x].
    ///
    /// ```
    /// use voronet::stats::fit::Histogram;
    /// // Classes of width max / nbin = 0.5 on [0, 2]; the maximum falls in the last class.
    /// let h = Histogram::new(&[0.1, 0.6, 0.7, 1.2, 2.0], 4)?;
    /// assert_eq!(h.width, 0.5);
    /// assert_eq!(h.counts, vec![1, 2, 1, 1]);
    /// assert_eq!(h.edges(), vec![0.0, 0.5, 1.0, 1.5, 2.0]);
    /// assert!(Histogram::new(&[0.1, f64::NAN], 4).is_err());
    /// # Ok::<(), voronet::Error>(())
    /// ```
    pub fn new(x: &[f64], nbin: usize) -> Result<Histogram> {
        if nbin < 2 {
            return Err(Error::param("nbin", nbin, "at least 2 classes are needed"));
        }
        crate::limits::classes("nbin", nbin)?;
        if x.is_empty() {
            return Err(Error::Input("no volumes to histogram".into()));
        }
        let max = x.iter().fold(0.0f64, |m, &v| m.max(v));
        if !(max.is_finite() && max > 0.0) || x.iter().any(|v| v.is_nan() || *v < 0.0) {
            return Err(Error::Input(
                "normalised volumes must be finite, >= 0 and not all 0".into(),
            ));
        }
        let width = max / nbin as f64;
        let mut counts = vec![0u64; nbin];
        for &v in x {
            counts[((v / width) as usize).min(nbin - 1)] += 1;
        }
        Ok(Histogram {
            width,
            counts,
            n: x.len(),
        })
    }

    /// Class edges (nbin + 1 values, from 0).
    pub fn edges(&self) -> Vec<f64> {
        (0..=self.counts.len())
            .map(|i| i as f64 * self.width)
            .collect()
    }

    /// Frequency density per class: count / (N width), comparable with a pdf.
    pub fn density(&self) -> Vec<f64> {
        let s = self.n as f64 * self.width;
        self.counts.iter().map(|&c| c as f64 / s).collect()
    }

    /// Groups of classes [first, last] holding >= MIN_COUNT observed cells each.
    fn groups(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let (mut start, mut acc) = (0, 0);
        for (i, &c) in self.counts.iter().enumerate() {
            acc += c;
            if acc >= MIN_COUNT {
                out.push((start, i));
                start = i + 1;
                acc = 0;
            }
        }
        if start < self.counts.len() {
            match out.last_mut() {
                Some(last) => last.1 = self.counts.len() - 1,
                None => out.push((0, self.counts.len() - 1)),
            }
        }
        out
    }

    /// Expected counts of `law` in each class (last class extends to infinity).
    pub fn expected(&self, law: &VolumeLaw) -> Vec<f64> {
        let nb = self.counts.len();
        let n = self.n as f64;
        (0..nb)
            .map(|i| {
                let a = i as f64 * self.width;
                if i + 1 == nb {
                    n * law.sf(a)
                } else {
                    n * law.prob_between(a, a + self.width)
                }
            })
            .collect()
    }
}

/// Pearson chi^2 of a law against a histogram.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ChiSquare {
    pub chi2: f64,
    /// Groups used minus 1 minus the number of fitted parameters.
    pub dof: usize,
    pub groups: usize,
    /// Upper-tail probability of chi2 on dof (0 when it underflows) and its log10.
    pub p_value: f64,
    pub log10_p_value: f64,
}

/// chi^2 of `law` against `h`, `fitted` parameters having been adjusted on the data.
pub(crate) fn chi_square(h: &Histogram, law: &VolumeLaw, fitted: usize) -> ChiSquare {
    let e = h.expected(law);
    let groups = h.groups();
    let mut chi2 = 0.0;
    for &(a, b) in &groups {
        let o: u64 = h.counts[a..=b].iter().sum();
        let ex: f64 = e[a..=b].iter().sum();
        let d = o as f64 - ex;
        chi2 += if ex > 0.0 { d * d / ex } else { f64::INFINITY };
    }
    let dof = groups.len().saturating_sub(1 + fitted).max(1);
    let (p_value, log10_p_value) = chi2_sf(chi2, dof as f64);
    ChiSquare {
        chi2,
        dof,
        groups: groups.len(),
        p_value,
        log10_p_value,
    }
}

/// A fitted Kiang law: shape c_k = 2d with its 1-sigma uncertainty, and its chi^2.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct KiangFit {
    pub d: f64,
    pub sigma_d: f64,
    pub shape: f64,
    pub sigma_shape: f64,
    pub chi2: ChiSquare,
}

impl KiangFit {
    fn from_shape(h: &Histogram, k: f64, sigma_k: f64) -> Result<KiangFit> {
        let law = VolumeLaw::kiang_shape(k)?;
        Ok(KiangFit {
            d: 0.5 * k,
            sigma_d: 0.5 * sigma_k,
            shape: k,
            sigma_shape: sigma_k,
            chi2: chi_square(h, &law, 1),
        })
    }

    /// The fitted law.
    pub fn law(&self) -> VolumeLaw {
        VolumeLaw::Kiang { d: self.d }
    }
}

fn chi2_of_shape(h: &Histogram, k: f64) -> f64 {
    chi_square(h, &VolumeLaw::Kiang { d: 0.5 * k }, 1).chi2
}

/// Kiang with d free, by minimum chi^2 on the histogram: a scan of c_k over [0.5, 60] and a
/// golden-section refinement; sigma from the curvature (Delta chi^2 = 1).
pub fn fit_kiang_chi2(h: &Histogram) -> Result<KiangFit> {
    let groups = h.groups().len();
    if groups < 3 {
        return Err(Error::Input(format!(
            "{} cells give {groups} chi^2 group(s) of >= {MIN_COUNT} cells: a one-parameter chi^2 fit needs at least 3",
            h.n
        )));
    }
    let grid: Vec<f64> = (0..=200)
        .map(|i| 0.5 * 120f64.powf(i as f64 / 200.0))
        .collect();
    let vals: Vec<f64> = grid.iter().map(|&k| chi2_of_shape(h, k)).collect();
    let (imin, _) = vals
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| Error::Internal("empty shape grid".into()))?;
    if !vals[imin].is_finite() {
        return Err(Error::Input(
            "chi^2 is infinite for every Kiang shape: the histogram has observed cells where every law predicts none".into(),
        ));
    }
    let lo = grid[imin.saturating_sub(1)];
    let hi = grid[(imin + 1).min(grid.len() - 1)];
    let k = golden_max(|k| -chi2_of_shape(h, k), lo, hi, 1e-10 * hi);
    let step = 1e-3 * k;
    let c0 = chi2_of_shape(h, k);
    let curv = (chi2_of_shape(h, k + step) - 2.0 * c0 + chi2_of_shape(h, k - step)) / (step * step);
    let sigma = if curv > 0.0 {
        (2.0 / curv).sqrt()
    } else {
        f64::NAN
    };
    KiangFit::from_shape(h, k, sigma)
}

/// Kiang with d free, by maximum likelihood on the raw normalised volumes (the gamma MLE of
/// shape and scale: ln k - psi(k) = ln mean(x) - mean(ln x)); sigma from the Fisher information,
/// var(k) = k / (N (k psi'(k) - 1)). The chi^2 is computed on `h`.
///
/// ```
/// use voronet::numeric::gamma::{digamma, trigamma};
/// use voronet::stats::fit::{Histogram, fit_kiang_mle, normalise};
/// let x = normalise(&[0.4, 0.7, 0.9, 1.0, 1.1, 1.2, 1.6, 2.1])?;
/// let k = fit_kiang_mle(&x, &Histogram::new(&x, 4)?)?;
/// // The gamma MLE solves ln k - psi(k) = ln mean(x) - mean(ln x) (Newton to 1e-14).
/// let n = x.len() as f64;
/// let s = (x.iter().sum::<f64>() / n).ln() - x.iter().map(|v| v.ln()).sum::<f64>() / n;
/// assert!((k.shape.ln() - digamma(k.shape) - s).abs() < 1e-12, "{}", k.shape);
/// // Its error from the Fisher information: var(k) = k / (N (k psi'(k) - 1)).
/// let var = k.shape / (n * (k.shape * trigamma(k.shape) - 1.0));
/// assert!((k.sigma_shape / var.sqrt() - 1.0).abs() < 1e-12);
/// assert_eq!(k.d, 0.5 * k.shape); // Kiang's d = k / 2
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn fit_kiang_mle(x: &[f64], h: &Histogram) -> Result<KiangFit> {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let mean_ln = x.iter().map(|v| v.ln()).sum::<f64>() / n;
    let s = mean.ln() - mean_ln;
    if !(s.is_finite() && s > 0.0) {
        return Err(Error::Input(format!(
            "ln mean - mean ln = {s}: the gamma MLE needs positive, not all equal volumes"
        )));
    }
    // Minka's starting point, then Newton on f(k) = ln k - psi(k) - s (decreasing, convex).
    let mut k = (3.0 - s + ((s - 3.0).powi(2) + 24.0 * s).sqrt()) / (12.0 * s);
    for _ in 0..100 {
        let f = k.ln() - digamma(k) - s;
        let fp = 1.0 / k - trigamma(k);
        let next = (k - f / fp).max(0.5 * k);
        let done = (next - k).abs() < 1e-14 * k;
        k = next;
        if done {
            break;
        }
    }
    let sigma = (k / (n * (k * trigamma(k) - 1.0))).sqrt();
    KiangFit::from_shape(h, k, sigma)
}

/// Everything Table 3 needs for one sample of volumes.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VolumeStatistics {
    pub cells: usize,
    pub nbin: usize,
    pub moments: Moments,
    pub kiang_free_chi2: KiangFit,
    pub kiang_mle: KiangFit,
    pub kiang_d3: ChiSquare,
    pub fn_d3: ChiSquare,
    /// chi^2 of Kiang at the paper's d = 2.75 on our histogram.
    pub kiang_d275: ChiSquare,
    #[serde(skip)]
    pub histogram: Histogram,
    #[serde(skip)]
    pub normalised: Vec<f64>,
}

/// Normalises raw volumes (any source: exact cells or lattice counts), histograms them in
/// `nbin` classes and fits the three PDFs of Table 3.
///
/// ```
/// use rand::{Rng, SeedableRng};
/// // 4000 volumes from a gamma law of shape 5 (sums of five exponentials, in any units): the
/// // Kiang fit by maximum likelihood recovers k = 5, d = k / 2 = 2.5, within 4 of its errors.
/// let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
/// let v: Vec<f64> = (0..4000)
///     .map(|_| (0..5).map(|_| -(1.0 - rng.random::<f64>()).ln()).sum::<f64>() * 7.3)
///     .collect();
/// let s = voronet::analyse(&v, 20)?;
/// assert_eq!(s.cells, 4000);
/// assert!((s.moments.mean - 1.0).abs() < 1e-12); // normalised by the mean
/// let k = &s.kiang_mle;
/// assert!((k.shape - 5.0).abs() < 4.0 * k.sigma_shape, "{} +- {}", k.shape, k.sigma_shape);
/// assert!((k.d - 2.5).abs() < 4.0 * k.sigma_d);
/// // The histogram holds every volume.
/// assert_eq!(s.histogram.counts.iter().sum::<u64>(), 4000);
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn analyse(volumes: &[f64], nbin: usize) -> Result<VolumeStatistics> {
    let x = normalise(volumes)?;
    let h = Histogram::new(&x, nbin)?;
    let kiang_free_chi2 = fit_kiang_chi2(&h)?;
    let kiang_mle = fit_kiang_mle(&x, &h)?;
    Ok(VolumeStatistics {
        cells: x.len(),
        nbin,
        moments: moments(&x),
        kiang_free_chi2,
        kiang_mle,
        kiang_d3: chi_square(&h, &VolumeLaw::Kiang { d: 3.0 }, 0),
        fn_d3: chi_square(&h, &VolumeLaw::FerencNeda { d: 3.0 }, 0),
        kiang_d275: chi_square(&h, &VolumeLaw::Kiang { d: 2.75 }, 0),
        histogram: h,
        normalised: x,
    })
}
