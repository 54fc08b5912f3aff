//! The end-to-end measurement used by the CLI and the paper: counts DD (and DR, RR), the
//! estimator, errors and timing; plus helpers for sky catalogs (positions in Mpc/h, randoms
//! with the data's N(z), jackknife regions as equal-random RA slabs).

use super::estimators::{
    Estimator, MultipoleBin, Normalised, Totals, WpBin, XiBin, XiFlat, multipoles, wp, xi, xi_flat,
};
use super::modes::{Bins2, Kind};
use super::pairs::{Bins, Boundary, Config, PairCounts, Sample, Workspace};
use crate::cosmology::Cosmology;
use crate::error::{Error, Result};

/// Counts, estimate and timing of one correlation measurement.
#[derive(Debug, Clone)]
pub struct Measurement {
    pub bins: Vec<XiBin>,
    pub dd: PairCounts,
    pub dr: Option<PairCounts>,
    /// RR counts (None when the analytic periodic RR was used).
    pub rr: Option<PairCounts>,
    /// Wall time of the pair counts.
    pub elapsed_s: f64,
    /// Pairs in range counted (DD + DR + RR) per second of counting.
    pub pairs_per_s: f64,
    pub regions: usize,
}

/// The counts of one measurement in any binning (flattened), normalised for the estimator.
struct Counted {
    dd: PairCounts,
    dr: Option<PairCounts>,
    rr: Option<PairCounts>,
    nd: Normalised,
    ndr: Option<Normalised>,
    nr: Normalised,
    /// The estimator used: natural when RR is analytic (LS then equals natural).
    est: Estimator,
    elapsed_s: f64,
    pairs_per_s: f64,
    regions: usize,
}

/// DD (and DR for Landy-Szalay, RR) with `auto` / `cross`; without randoms the box must be
/// periodic and RR is N(N-1)/2 times the bins' volume fractions `fractions(V)`.
fn count_all(
    est: Estimator,
    data: &Sample,
    randoms: Option<&Sample>,
    boundary: Boundary,
    auto: impl Fn(&mut Workspace, &Sample) -> Result<PairCounts>,
    cross: impl Fn(&mut Workspace, &Sample, &Sample) -> Result<PairCounts>,
    fractions: impl Fn(f64) -> Vec<f64>,
) -> Result<Counted> {
    let t0 = std::time::Instant::now();
    // (one workspace for the three counts: each reuses the buffers the last one left)
    let ws = &mut Workspace::new();
    let dd = auto(ws, data)?;
    let (dr, rr) = match randoms {
        Some(r) => {
            let dr = if est == Estimator::LandySzalay {
                Some(cross(ws, data, r)?)
            } else {
                None
            };
            (dr, Some(auto(ws, r)?))
        }
        None => (None, None),
    };
    let elapsed_s = t0.elapsed().as_secs_f64();
    let regions = [Some(&dd), dr.as_ref(), rr.as_ref()]
        .into_iter()
        .flatten()
        .map(|c| c.regions)
        .max()
        .unwrap_or(0);
    let td = Totals::of(data, regions);
    let nd = Normalised::auto(&dd, &td);
    let (ndr, nr, est) = match (randoms, &rr) {
        (Some(r), Some(rrc)) => {
            let tr = Totals::of(r, regions);
            let nr = Normalised::auto(rrc, &tr);
            let ndr = dr.as_ref().map(|c| Normalised::cross(c, &td, &tr));
            (ndr, nr, est)
        }
        _ => {
            let Boundary::Periodic(l) = boundary else {
                return Err(Error::param(
                    "randoms",
                    "none",
                    "a walled sample needs randoms (analytic RR only in a periodic box)",
                ));
            };
            let f = fractions(l * l * l);
            (
                None,
                Normalised::analytic(&f, data.pos.len()),
                Estimator::Natural,
            )
        }
    };
    let total =
        dd.total() + dr.as_ref().map_or(0, |c| c.total()) + rr.as_ref().map_or(0, |c| c.total());
    Ok(Counted {
        dd,
        dr,
        rr,
        nd,
        ndr,
        nr,
        est,
        elapsed_s,
        pairs_per_s: total as f64 / elapsed_s.max(1e-12),
        regions,
    })
}

impl Counted {
    fn xi(&self, bins: &Bins) -> Result<Vec<XiBin>> {
        xi(
            self.est,
            bins,
            &self.nd,
            self.ndr.as_ref(),
            &self.nr,
            &self.dd.counts,
        )
    }
    fn into_measurement(self, bins: Vec<XiBin>) -> Measurement {
        Measurement {
            bins,
            dd: self.dd,
            dr: self.dr,
            rr: self.rr,
            elapsed_s: self.elapsed_s,
            pairs_per_s: self.pairs_per_s,
            regions: self.regions,
        }
    }
}

/// Measures xi with `est`. Without randoms the box must be periodic: RR (and DR) are then the
/// exact expectations of uniform points (shell volume / box volume), and LS equals natural.
pub fn measure(
    est: Estimator,
    data: &Sample,
    randoms: Option<&Sample>,
    bins: &Bins,
    cfg: &Config,
) -> Result<Measurement> {
    let c = count_all(
        est,
        data,
        randoms,
        cfg.boundary,
        |ws, s| ws.count_auto(s, bins, cfg),
        |ws, a, b| ws.count_cross(a, b, bins, cfg),
        |v| {
            bins.edges()
                .windows(2)
                .map(|e| super::estimators::shell_volume(e[0], e[1]) / v)
                .collect()
        },
    )?;
    let x = c.xi(bins)?;
    Ok(c.into_measurement(x))
}

/// Measures w(theta): `data` and `randoms` hold unit vectors ([`super::modes::directions`]),
/// bins in degrees (the XiBin edges are then degrees).
pub fn measure_theta(
    est: Estimator,
    data: &Sample,
    randoms: &Sample,
    theta_deg: &Bins,
) -> Result<Measurement> {
    let c = count_all(
        est,
        data,
        Some(randoms),
        Boundary::Walled,
        |ws, s| ws.count_theta_auto(s, theta_deg),
        |ws, a, b| ws.count_theta_cross(a, b, theta_deg),
        |_| Vec::new(),
    )?;
    let x = c.xi(theta_deg)?;
    Ok(c.into_measurement(x))
}

/// A measurement in r_p pi or s mu bins: counts (flattened), xi per bin, and w_p(r_p) or the
/// multipoles xi_0, xi_2.
#[derive(Debug, Clone)]
pub struct Measurement2 {
    pub dd: PairCounts,
    pub dr: Option<PairCounts>,
    pub rr: Option<PairCounts>,
    /// Normalised DD, DR, RR per flattened bin (count / number of pairs).
    pub dd_norm: Vec<f64>,
    pub dr_norm: Option<Vec<f64>>,
    pub rr_norm: Vec<f64>,
    pub xi: XiFlat,
    /// w_p(r_p) (r_p pi bins).
    pub wp: Option<Vec<WpBin>>,
    /// xi_0, xi_2 (s mu bins).
    pub multipoles: Option<Vec<MultipoleBin>>,
    pub elapsed_s: f64,
    pub pairs_per_s: f64,
    pub regions: usize,
}

/// Measures xi(r_p, pi) and w_p, or xi(s, mu) and its multipoles.
pub fn measure2(
    est: Estimator,
    data: &Sample,
    randoms: Option<&Sample>,
    bins: &Bins2,
    cfg: &Config,
) -> Result<Measurement2> {
    let c = count_all(
        est,
        data,
        randoms,
        cfg.boundary,
        |ws, s| ws.count_auto2(s, bins, cfg),
        |ws, a, b| ws.count_cross2(a, b, bins, cfg),
        |v| bins.analytic_fraction(v),
    )?;
    let f = xi_flat(c.est, &c.nd, c.ndr.as_ref(), &c.nr)?;
    let (w, m) = match bins.kind {
        Kind::RpPi => (Some(wp(bins, &f, &c.dd.counts)?), None),
        Kind::SMu => (None, Some(multipoles(bins, &f)?)),
    };
    let norm = |n: &Normalised| n.counts.iter().map(|x| x / n.norm).collect::<Vec<f64>>();
    Ok(Measurement2 {
        dd_norm: norm(&c.nd),
        dr_norm: c.ndr.as_ref().map(norm),
        rr_norm: norm(&c.nr),
        dd: c.dd,
        dr: c.dr,
        rr: c.rr,
        xi: f,
        wp: w,
        multipoles: m,
        elapsed_s: c.elapsed_s,
        pairs_per_s: c.pairs_per_s,
        regions: c.regions,
    })
}

/// Jackknife labels: `k` slabs of RA with equal numbers of randoms (quantiles of the randoms'
/// RA), applied to data and randoms. Returns (data labels, random labels).
pub fn ra_regions(ra_data: &[f64], ra_randoms: &[f64], k: usize) -> Result<(Vec<u32>, Vec<u32>)> {
    if k < 2 || ra_randoms.len() < k {
        return Err(Error::param(
            "jackknife",
            k,
            format!(
                "need 2 <= regions <= number of randoms ({})",
                ra_randoms.len()
            ),
        ));
    }
    let mut s = ra_randoms.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let cuts: Vec<f64> = (1..k).map(|j| s[j * s.len() / k]).collect();
    let label = |ra: &f64| cuts.partition_point(|c| c <= ra) as u32;
    Ok((
        ra_data.iter().map(label).collect(),
        ra_randoms.iter().map(label).collect(),
    ))
}

/// Jackknife labels on the sky: `k` regions of (nearly) equal area, as cells holding equal
/// numbers of the (uniform) randoms: k_ra slabs of RA, each cut into k_dec bands of Dec, with
/// k_dec the largest divisor of k not above sqrt(k). Returns (data labels, random labels).
pub fn sky_regions(
    data: (&[f64], &[f64]),
    randoms: (&[f64], &[f64]),
    k: usize,
) -> Result<(Vec<u32>, Vec<u32>)> {
    let kdec = (1..=k)
        .filter(|d| k.is_multiple_of(*d) && d * d <= k)
        .max()
        .unwrap_or(1);
    let kra = k / kdec;
    let (ld, lr) = ra_regions(data.0, randoms.0, kra.max(2))?;
    let (ld, lr) = if kra == 1 {
        (vec![0; data.0.len()], vec![0; randoms.0.len()])
    } else {
        (ld, lr)
    };
    let mut out_d = vec![0u32; ld.len()];
    let mut out_r = vec![0u32; lr.len()];
    for slab in 0..kra as u32 {
        let rsel: Vec<usize> = (0..lr.len()).filter(|&i| lr[i] == slab).collect();
        let dsel: Vec<usize> = (0..ld.len()).filter(|&i| ld[i] == slab).collect();
        let rdec: Vec<f64> = rsel.iter().map(|&i| randoms.1[i]).collect();
        let ddec: Vec<f64> = dsel.iter().map(|&i| data.1[i]).collect();
        let (a, b) = if kdec >= 2 {
            ra_regions(&ddec, &rdec, kdec)?
        } else {
            (vec![0; ddec.len()], vec![0; rdec.len()])
        };
        for (&i, &l) in dsel.iter().zip(&a) {
            out_d[i] = slab * kdec as u32 + l;
        }
        for (&i, &l) in rsel.iter().zip(&b) {
            out_r[i] = slab * kdec as u32 + l;
        }
    }
    Ok((out_d, out_r))
}

/// Jackknife labels from the randoms' own region index (e.g. the SDSS randoms' third column):
/// the indices are renumbered 0..K in increasing order, and each data point takes the label of
/// its nearest random on the sky (unit vectors, exact kd-tree query). Returns (data labels,
/// random labels, K).
pub fn regions_from_randoms(
    data_dirs: &[[f64; 3]],
    random_dirs: &[[f64; 3]],
    random_index: &[i64],
) -> Result<(Vec<u32>, Vec<u32>, usize)> {
    use kiddo::{ImmutableKdTree, SquaredEuclidean};
    if random_dirs.is_empty() || random_index.len() != random_dirs.len() {
        return Err(Error::param(
            "randoms",
            random_index.len(),
            "need one region index per random",
        ));
    }
    let mut ids = random_index.to_vec();
    ids.sort_unstable();
    ids.dedup();
    if ids.len() < 2 {
        return Err(Error::param(
            "jackknife",
            ids.len(),
            "the randoms' region column has fewer than 2 distinct regions",
        ));
    }
    let lr: Vec<u32> = random_index
        .iter()
        .map(|t| ids.binary_search(t).expect("every index is in ids") as u32)
        .collect();
    let tree: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(random_dirs)
        .map_err(|e| Error::Internal(format!("building the kd-tree of randoms: {e:?}")))?;
    let one = std::num::NonZero::new(1).expect("1 is non-zero");
    let ld = data_dirs
        .iter()
        .map(|x| {
            let n = tree
                .query(x)
                .nearest_n::<SquaredEuclidean<f64>>(one)
                .execute()[0]
                .item;
            lr[n as usize]
        })
        .collect();
    Ok((ld, lr, ids.len()))
}

/// The points of a sky catalog: positions (from the catalog's cosmology), weights, RA, Dec, z.
#[derive(Debug, Clone, Default)]
pub struct SkyPoints {
    pub pos: Vec<[f64; 3]>,
    pub w: Vec<f64>,
    pub ra: Vec<f64>,
    pub dec: Vec<f64>,
    /// NaN where the catalog has no redshift (random catalogs).
    pub z: Vec<f64>,
    /// The source's integer column (the zcat randoms' jackknife index).
    pub tag: Vec<i64>,
}

impl SkyPoints {
    /// Galaxies of `cat`; with `need_z`, only those with a Cartesian position (z > 0).
    pub fn of(cat: &crate::catalog::Catalog, need_z: bool) -> SkyPoints {
        let mut s = SkyPoints::default();
        for g in cat.galaxies.iter().filter(|g| !need_z || g.pos.is_some()) {
            s.pos.push(g.pos.unwrap_or([f64::NAN; 3]));
            s.w.push(g.weight);
            s.ra.push(g.ra);
            s.dec.push(g.dec);
            s.z.push(g.z.unwrap_or(f64::NAN));
            s.tag.push(g.tag);
        }
        s
    }

    /// A random subset: each point kept with probability `p` (not a stride: file order groups
    /// neighbours, and a stride would thin close pairs preferentially).
    pub fn thinned(&self, p: f64, rng: &mut impl rand::Rng) -> SkyPoints {
        let keep: Vec<usize> = (0..self.ra.len())
            .filter(|_| rng.random::<f64>() < p)
            .collect();
        SkyPoints {
            pos: keep.iter().map(|&i| self.pos[i]).collect(),
            w: keep.iter().map(|&i| self.w[i]).collect(),
            ra: keep.iter().map(|&i| self.ra[i]).collect(),
            dec: keep.iter().map(|&i| self.dec[i]).collect(),
            z: keep.iter().map(|&i| self.z[i]).collect(),
            tag: keep.iter().map(|&i| self.tag[i]).collect(),
        }
    }

    /// Unit vectors of the directions.
    pub fn directions(&self) -> Vec<[f64; 3]> {
        super::modes::directions(&self.ra, &self.dec)
    }

    /// Positions at the distance of `cosmo`, drawing missing redshifts from `radial` (randoms
    /// given as directions only take the data's N(z) this way).
    pub fn place(
        &self,
        radial: &super::randoms::Radial,
        cosmo: &Cosmology,
        seed: u64,
    ) -> Result<Vec<[f64; 3]>> {
        let zs = radial.sample(self.ra.len(), seed)?;
        let pts: Vec<(f64, f64, f64)> = (0..self.ra.len())
            .map(|i| {
                (
                    self.ra[i],
                    self.dec[i],
                    if self.z[i].is_finite() {
                        self.z[i]
                    } else {
                        zs[i]
                    },
                )
            })
            .collect();
        Ok(super::randoms::to_cartesian_in(&pts, cosmo))
    }
}
