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
        let fractions: Vec<f64> = bins
            .edges()
            .windows(2)
            .map(|e| shell_volume(e[0], e[1]) / volume)
            .collect();
        Normalised::analytic(&fractions, n)
    }

    /// Expected pairs of N uniform points given each bin's fraction of the box volume.
    pub fn analytic(fractions: &[f64], n: usize) -> Normalised {
        let npairs = n as f64 * (n as f64 - 1.0) / 2.0;
        Normalised {
            counts: fractions.iter().map(|f| npairs * f).collect(),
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

/// xi per (flattened) bin and per delete-one jackknife resample (empty without resamples).
#[derive(Debug, Clone)]
pub struct XiFlat {
    pub xi: Vec<f64>,
    /// `jack[k][b]`: xi of bin b with region k removed.
    pub jack: Vec<Vec<f64>>,
}

/// Delete-one jackknife error of the resampled values: sqrt((K-1)/K sum (x_k - mean)^2) over
/// the finite ones.
///
/// ```
/// use voronet::correlation::estimators::jackknife_error;
/// // K = 4 resamples 1, 2, 3, 4 (mean 2.5): sqrt(3/4 * 5) = sqrt(3.75); non-finite ones dropped.
/// let e = jackknife_error([1.0, 2.0, f64::NAN, 3.0, 4.0]);
/// assert!((e - 3.75f64.sqrt()).abs() < 1e-15);
/// ```
pub fn jackknife_error(xs: impl IntoIterator<Item = f64>) -> f64 {
    let xs: Vec<f64> = xs.into_iter().filter(|x| x.is_finite()).collect();
    let kk = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / kk;
    ((kk - 1.0) / kk * xs.iter().map(|x| (x - m).powi(2)).sum::<f64>()).sqrt()
}

/// xi of every bin of the normalised counts (any binning, flattened), with the jackknife
/// resamples when every count set carries the same K >= 2 of them.
pub fn xi_flat(
    est: Estimator,
    dd: &Normalised,
    dr: Option<&Normalised>,
    rr: &Normalised,
) -> Result<XiFlat> {
    if est == Estimator::LandySzalay && dr.is_none() {
        return Err(Error::param(
            "estimator",
            "ls",
            "Landy-Szalay needs data-random cross counts",
        ));
    }
    let nb = dd.counts.len();
    for (name, n) in [
        ("rr", rr.counts.len()),
        ("dr", dr.map_or(nb, |d| d.counts.len())),
    ] {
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
    let one = |dc: &[f64], dn: f64, x: Option<(&[f64], f64)>, rc: &[f64], rn: f64| -> Vec<f64> {
        (0..nb)
            .map(|b| {
                estimate(
                    est,
                    dc[b] / dn,
                    x.map_or(0.0, |(c, n)| c[b] / n),
                    rc[b] / rn,
                )
            })
            .collect()
    };
    let xi = one(
        &dd.counts,
        dd.norm,
        dr.map(|d| (d.counts.as_slice(), d.norm)),
        &rr.counts,
        rr.norm,
    );
    let k = dd.jack.len();
    let use_jack = k >= 2 && rr.jack.len() == k && dr.is_none_or(|d| d.jack.len() == k);
    let jack = if use_jack {
        (0..k)
            .map(|j| {
                one(
                    &dd.jack[j].0,
                    dd.jack[j].1,
                    dr.map(|d| (d.jack[j].0.as_slice(), d.jack[j].1)),
                    &rr.jack[j].0,
                    rr.jack[j].1,
                )
            })
            .collect()
    } else {
        Vec::new()
    };
    Ok(XiFlat { xi, jack })
}

/// xi per bin. `dr` is required for Landy-Szalay; `dd_raw` are the unweighted DD counts (for
/// the Poisson error). Jackknife errors when every count set carries the same K >= 2 resamples.
///
/// ```
/// use voronet::correlation::estimators::{Estimator, Normalised, Totals, xi};
/// use voronet::correlation::{Bins, Boundary, Config, Sample, count_auto, randoms::uniform_box};
/// // Uniform points in a periodic box: DD against the analytic RR of the shells.
/// let pos = uniform_box(3000, [0.0; 3], [100.0; 3], 11)?;
/// let s = Sample::new(&pos);
/// let bins = Bins::log(2.0, 20.0, 5)?;
/// let cfg = Config { boundary: Boundary::Periodic(100.0), refine: 0 };
/// let pc = count_auto(&s, &bins, &cfg)?;
/// let dd = Normalised::auto(&pc, &Totals::of(&s, 0));
/// let rr = Normalised::analytic_rr(&bins, pos.len(), 1e6);
/// let out = xi(Estimator::Natural, &bins, &dd, None, &rr, &pc.counts)?;
/// let npairs = 3000.0 * 2999.0 / 2.0;
/// for (b, x) in out.iter().enumerate() {
///     // natural estimator: (DD / N_pairs) / (shell volume / V) - 1
///     let shell = 4.0 / 3.0 * std::f64::consts::PI * (x.rmax.powi(3) - x.rmin.powi(3));
///     let by_hand = (pc.counts[b] as f64 / npairs) / (shell / 1e6) - 1.0;
///     assert!((x.xi - by_hand).abs() < 1e-12);
///     // Poisson points: xi = 0 within 5 Poisson errors (1 + xi) / sqrt(DD)
///     assert!(x.xi.abs() < 5.0 * x.xi_err_poisson, "bin {b}: {} +- {}", x.xi, x.xi_err_poisson);
/// }
/// // Landy-Szalay needs the data-random counts.
/// assert!(xi(Estimator::LandySzalay, &bins, &dd, None, &rr, &pc.counts).is_err());
/// # Ok::<(), voronet::Error>(())
/// ```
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
    if dd.counts.len() != nb {
        return Err(Error::param(
            "dd",
            dd.counts.len(),
            format!("expected {nb} bins"),
        ));
    }
    let f = xi_flat(est, dd, dr, rr)?;
    let centres = bins.centres();
    let e = bins.edges();
    let mut out = Vec::with_capacity(nb);
    for b in 0..nb {
        let v = f.xi[b];
        out.push(XiBin {
            rmin: e[b],
            rmax: e[b + 1],
            r: centres[b],
            dd: dd.counts[b],
            dr: dr.map(|n| n.counts[b]),
            rr: rr.counts[b],
            xi: v,
            xi_err_poisson: (1.0 + v).abs() / (dd_raw[b] as f64).sqrt(),
            xi_err_jack: (!f.jack.is_empty()).then(|| jackknife_error(f.jack.iter().map(|x| x[b]))),
        });
    }
    Ok(out)
}

/// One bin of the projected correlation function w_p(r_p) = 2 sum_j xi(r_p, pi_j) dpi_j
/// (Corrfunc's `wp` convention: the sum over the pi bins up to pi_max).
#[derive(Debug, Clone, serde::Serialize)]
pub struct WpBin {
    pub rp_min: f64,
    pub rp_max: f64,
    pub rp: f64,
    pub wp: f64,
    /// sqrt(sum_j (2 dpi_j (1 + xi_j))^2 / DD_j): the Poisson errors of the pi bins combined.
    pub wp_err_poisson: f64,
    pub wp_err_jack: Option<f64>,
}

impl WpBin {
    /// The quoted error: jackknife when available, Poisson otherwise.
    pub fn err(&self) -> f64 {
        self.wp_err_jack.unwrap_or(self.wp_err_poisson)
    }
}

/// w_p per r_p bin from xi over r_p pi bins (`bins.kind` must be r_p pi).
pub fn wp(bins: &crate::correlation::Bins2, f: &XiFlat, dd_raw: &[u64]) -> Result<Vec<WpBin>> {
    if bins.kind != crate::correlation::Kind::RpPi {
        return Err(Error::param("bins", "s mu", "w_p needs r_p pi bins"));
    }
    let ni = bins.inner.len();
    let dpi: Vec<f64> = bins.inner.edges().windows(2).map(|e| e[1] - e[0]).collect();
    let proj =
        |x: &[f64], o: usize| -> f64 { (0..ni).map(|j| 2.0 * x[o * ni + j] * dpi[j]).sum::<f64>() };
    let (e, c) = (bins.outer.edges(), bins.outer.centres());
    Ok((0..bins.outer.len())
        .map(|o| {
            let var: f64 = (0..ni)
                .map(|j| {
                    let k = o * ni + j;
                    (2.0 * dpi[j] * (1.0 + f.xi[k])).powi(2) / dd_raw[k] as f64
                })
                .sum();
            WpBin {
                rp_min: e[o],
                rp_max: e[o + 1],
                rp: c[o],
                wp: proj(&f.xi, o),
                wp_err_poisson: var.sqrt(),
                wp_err_jack: (!f.jack.is_empty())
                    .then(|| jackknife_error(f.jack.iter().map(|x| proj(x, o)))),
            }
        })
        .collect())
}

/// One bin of the multipoles xi_l(s) = (2l + 1) sum_j xi(s, mu_j) int_{mu_j}^{mu_j+1} P_l,
/// l = 0, 2 (mu over [0, mu_max), symmetric in mu; the Legendre integrals are exact).
#[derive(Debug, Clone, serde::Serialize)]
pub struct MultipoleBin {
    pub s_min: f64,
    pub s_max: f64,
    pub s: f64,
    pub xi0: f64,
    pub xi2: f64,
    pub xi0_err_jack: Option<f64>,
    pub xi2_err_jack: Option<f64>,
}

/// int_a^b P_l(mu) dmu for l = 0 (mu) and l = 2 ((mu^3 - mu) / 2).
fn legendre_integral(l: usize, a: f64, b: f64) -> f64 {
    let prim = |m: f64| if l == 0 { m } else { 0.5 * (m * m * m - m) };
    prim(b) - prim(a)
}

/// xi_0 and xi_2 per s bin from xi over s mu bins.
pub fn multipoles(bins: &crate::correlation::Bins2, f: &XiFlat) -> Result<Vec<MultipoleBin>> {
    if bins.kind != crate::correlation::Kind::SMu {
        return Err(Error::param("bins", "r_p pi", "multipoles need s mu bins"));
    }
    let ni = bins.inner.len();
    let mu = bins.inner.edges();
    let ell = |x: &[f64], o: usize, l: usize| -> f64 {
        (2 * l + 1) as f64
            * (0..ni)
                .map(|j| x[o * ni + j] * legendre_integral(l, mu[j], mu[j + 1]))
                .sum::<f64>()
    };
    let (e, c) = (bins.outer.edges(), bins.outer.centres());
    let jk = |o: usize, l: usize| {
        (!f.jack.is_empty()).then(|| jackknife_error(f.jack.iter().map(|x| ell(x, o, l))))
    };
    Ok((0..bins.outer.len())
        .map(|o| MultipoleBin {
            s_min: e[o],
            s_max: e[o + 1],
            s: c[o],
            xi0: ell(&f.xi, o, 0),
            xi2: ell(&f.xi, o, 2),
            xi0_err_jack: jk(o, 0),
            xi2_err_jack: jk(o, 2),
        })
        .collect())
}
