//! The paper's simulated surveys: galaxies sampled on the faces of the network
//! ([`crate::sampling`]) under a radial law, with redshifts from their distances and apparent
//! magnitudes from the luminosity function ([`crate::photometry`]).
//!
//! - [`twodf`]: the 2dFGRS slices (Table 4, Figs. `voro_2df_cones`, `voro_2df_cones_sel`);
//! - [`allsky`]: an all-sky catalog such as RC3 or 2MRS, with and without the Zone of
//!   Avoidance, and its radio sub-sample (Table 5, Figs. `mix_rc3`, `noavoid_rc3`, `rc3_radio`);
//! - [`mock`]: a mock of a real redshift survey (its footprint, N(z) and total).
//!
//! The radial law is followed shell by shell: the distance range is cut into shells of equal
//! width in z, the number of galaxies of each shell is drawn from a multinomial law whose
//! probabilities are the law's exact mass in the shell (closed-form integrals of N(z) for a
//! luminosity function; the data's counts for a catalog), renormalised over the shells that
//! hold face area, and inside a shell the galaxies are uniform on the face area. The mass of
//! shells without faces (near the observer, where a thin slice meets no face) is reported.

pub mod allsky;
pub mod mock;
pub mod observer;
pub mod twodf;

use crate::catalog::{self, Axes, Catalog, Galaxy};
use crate::error::{Error, Result};
use crate::photometry::flux::{C_KMS, PhotometricSetup};
use crate::photometry::lf::Lf;
use crate::photometry::nz::band_counts_below;
use crate::sampling::FacePoint;

/// Distance per unit redshift of the network's units: r = scale z (Hubble law). The paper's
/// networks are in km/s (scale = c); Mpc/h has scale c / 100.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DistanceScale {
    /// Distance per unit z, in the network's units.
    pub per_z: f64,
    /// Name of the unit ("km/s", "Mpc/h", "Mpc").
    pub unit: &'static str,
}

impl DistanceScale {
    /// r = c z in km/s (the paper's networks).
    pub const KM_S: DistanceScale = DistanceScale {
        per_z: C_KMS,
        unit: "km/s",
    };
    /// r = c z / (100 km/s/Mpc) in Mpc/h (survey analyses).
    pub const MPC_H: DistanceScale = DistanceScale {
        per_z: C_KMS / 100.0,
        unit: "Mpc/h",
    };
}

/// Summary of a redshift sample: the columns of the paper's Tables 4 and 5.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ZStats {
    pub n: usize,
    pub z_min: f64,
    /// Centre of the fullest bin of width [`catalog::stats::Z_POS_MAX_BIN`] (0.002).
    pub z_pos_max: f64,
    pub z_ave: f64,
    pub z_median: f64,
    pub z_max: f64,
}

impl ZStats {
    /// The statistics of `zs` (finite values only); None when empty.
    pub fn of(zs: &[f64]) -> Option<ZStats> {
        let mut v: Vec<f64> = zs.iter().copied().filter(|z| z.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        Some(ZStats {
            n,
            z_min: v[0],
            z_pos_max: catalog::stats::z_pos_max(&v, catalog::stats::Z_POS_MAX_BIN)?,
            // the exact sum rounded once (order-independent, so it reduces over processes:
            // [`ZStats::of_parts`])
            z_ave: crate::numeric::exact_sum::exact_sum(&v).ok()? / n as f64,
            z_median: catalog::stats::quantile_sorted(&v, 0.5).unwrap_or(f64::NAN),
            z_max: v[n - 1],
        })
    }

    /// [`ZStats::of`] of the union of every process's `zs` (collective under distributed
    /// parts; one process: `ZStats::of`, bit for bit): counts and the z_pos_max histogram are
    /// integer sums, z_ave the exact sum of the limbs of [`crate::numeric::exact_sum`], and
    /// z_min, z_max and the two order statistics of the median are found by bisection on the
    /// values' total order (64 steps, each an integer sum of counts). Every process gets the
    /// same value; `None` when no process holds a finite value.
    pub(crate) fn of_parts(
        zs: &[f64],
        parts: &dyn crate::sampling::draw::Parts,
    ) -> Result<Option<ZStats>> {
        use crate::numeric::exact_sum::ExactSum;
        let mut v: Vec<f64> = zs.iter().copied().filter(|z| z.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        // the total order of f64 as an unsigned key (increasing with f64::total_cmp)
        let key = |x: f64| {
            let b = x.to_bits();
            if b >> 63 == 1 { !b } else { b | 1 << 63 }
        };
        let unkey = |k: u64| f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k });
        let keys: Vec<u64> = v.iter().map(|&x| key(x)).collect();
        let mut acc = ExactSum::default();
        for &x in &v {
            acc.add(x)?;
        }
        let mut head = acc.limbs();
        head.push(v.len() as u64);
        parts.sum(&mut head)?;
        let n = head.pop().unwrap_or(0) as usize;
        if n == 0 {
            return Ok(None);
        }
        let sum = ExactSum::from_limbs(&head)?.value();
        // order statistics 0, n - 1 and the median's floor and ceiling of h = (n - 1) / 2
        let h = (n - 1) as f64 * 0.5;
        let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
        let want = [0, n - 1, lo, hi];
        // the smallest key k with #(keys <= k) > rank, by bisection over [a, b]
        let mut a = [0u64; 4];
        let mut b = [u64::MAX; 4];
        for _ in 0..64 {
            let mid: Vec<u64> = (0..4).map(|i| a[i] + (b[i] - a[i]) / 2).collect();
            let mut c: Vec<u64> = mid
                .iter()
                .map(|&m| keys.partition_point(|&k| k <= m) as u64)
                .collect();
            parts.sum(&mut c)?;
            for i in 0..4 {
                if c[i] > want[i] as u64 {
                    b[i] = mid[i];
                } else {
                    a[i] = mid[i] + 1;
                }
            }
        }
        let at: Vec<f64> = b.iter().map(|&k| unkey(k)).collect();
        let (z_min, z_max) = (at[0], at[1]);
        let median = at[2] + (h - lo as f64) * (at[3] - at[2]);
        // catalog::stats::z_pos_max over the union: the same bins (sized by the largest
        // value, at least 0), counts summed
        let bin = catalog::stats::Z_POS_MAX_BIN;
        let top = 0f64.max(z_max);
        let nb = ((top / bin) as usize + 1).min(1 << 24);
        let mut hist = vec![0u64; nb];
        for &z in &v {
            hist[((z.max(0.0) / bin) as usize).min(nb - 1)] += 1;
        }
        parts.sum(&mut hist)?;
        let (i, _) = hist
            .iter()
            .enumerate()
            .max_by_key(|&(i, c)| (*c, usize::MAX - i))
            .ok_or_else(|| Error::Internal("an empty z histogram".into()))?;
        Ok(Some(ZStats {
            n,
            z_min,
            z_pos_max: (i as f64 + 0.5) * bin,
            z_ave: sum / n as f64,
            z_median: median,
            z_max,
        }))
    }
}

/// `shells` equal shells in z over [z_lo, z_hi]: the z edges.
pub fn z_edges(z_lo: f64, z_hi: f64, shells: usize) -> Result<Vec<f64>> {
    if !(z_lo.is_finite() && z_hi.is_finite() && z_lo >= 0.0 && z_hi > z_lo) {
        return Err(Error::param(
            "z_max",
            format!("[{z_lo}, {z_hi}]"),
            "need finite 0 <= z_min < z_max",
        ));
    }
    if shells == 0 || shells > crate::sampling::MAX_SHELLS {
        return Err(Error::param(
            "shells",
            shells,
            format!("need 1 to {} shells", crate::sampling::MAX_SHELLS),
        ));
    }
    Ok((0..=shells)
        .map(|k| {
            if k == shells {
                z_hi
            } else {
                z_lo + (z_hi - z_lo) * k as f64 / shells as f64
            }
        })
        .collect())
}

/// The law's mass per shell for a luminosity function over a magnitude band: the exact
/// integral of N(z) over each shell (closed form, [`band_counts_below`]), per steradian.
pub(crate) fn lf_shell_mass(
    lf: &Lf,
    cosmo: &PhotometricSetup,
    mags: (f64, f64),
    z: &[f64],
) -> Result<Vec<f64>> {
    let band = cosmo.band(mags.0, mags.1)?;
    let cum: Vec<f64> = z
        .iter()
        .map(|&zz| band_counts_below(lf, cosmo, &band, zz))
        .collect::<Result<_>>()?;
    Ok(cum.windows(2).map(|w| (w[1] - w[0]).max(0.0)).collect())
}

/// The data's counts per shell (values outside the edges are not counted).
pub fn histogram_mass(zs: &[f64], z: &[f64]) -> Vec<f64> {
    let mut m = vec![0.0; z.len() - 1];
    for &v in zs {
        if v.is_finite() && v >= z[0] && v <= z[z.len() - 1] {
            let k = z.partition_point(|&e| e <= v).clamp(1, z.len() - 1) - 1;
            m[k] += 1.0;
        }
    }
    m
}

/// The law's mass restricted to the shells that hold face area, and the fraction left out.
pub(crate) fn mass_on_faces(mass: &[f64], shell_area: &[f64]) -> (Vec<f64>, f64) {
    let total: f64 = mass.iter().sum();
    let kept: Vec<f64> = mass
        .iter()
        .zip(shell_area)
        .map(|(&m, &a)| if a > 0.0 { m } else { 0.0 })
        .collect();
    let lost = if total > 0.0 {
        1.0 - kept.iter().sum::<f64>() / total
    } else {
        0.0
    };
    (kept, lost)
}

/// A simulated galaxy.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SimGalaxy {
    /// Position relative to the observer, in the network's units.
    pub pos: [f64; 3],
    /// Redshift |pos| / scale.
    pub z: f64,
    /// Longitude and latitude of the direction in the box axes (deg; longitude in [0, 360)).
    pub lon: f64,
    pub lat: f64,
    /// Apparent magnitude (NaN when the simulation draws none).
    pub mag: f64,
    /// The face it lies on.
    pub face: u32,
}

impl SimGalaxy {
    /// A galaxy at a sampled face point.
    pub fn at(p: &FacePoint, observer: [f64; 3], scale: DistanceScale) -> SimGalaxy {
        let x = [0, 1, 2].map(|c| p.pos[c] - observer[c]);
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let (lon, lat) = catalog::coords::lon_lat(x);
        SimGalaxy {
            pos: x,
            z: r / scale.per_z,
            lon: lon.rem_euclid(360.0),
            lat,
            mag: f64::NAN,
            face: p.face,
        }
    }
}

/// A catalog of simulated galaxies, with the box axes read as `axes` (equatorial: longitude is
/// RA, latitude Dec; galactic: l, b). Positions are in Mpc (D = c z / H0 of `h0`), ids are
/// serial numbers, tag is the face index.
pub fn to_catalog(
    gals: &[SimGalaxy],
    source: &str,
    axes: Axes,
    h0: f64,
    band: Option<&str>,
    m_sun: f64,
) -> Result<Catalog> {
    to_catalog_from(gals, 0, source, axes, h0, band, m_sun)
}

/// [`to_catalog`] of rows `first..first + gals.len()` of a catalog (a per-rank part): the ids
/// are the rows' serial numbers in the whole catalog (`first + 1` onwards).
pub fn to_catalog_from(
    gals: &[SimGalaxy],
    first: usize,
    source: &str,
    axes: Axes,
    h0: f64,
    band: Option<&str>,
    m_sun: f64,
) -> Result<Catalog> {
    let cosmology = catalog::Cosmology::with_h0(h0)?;
    let galaxies = gals
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let (ra, dec, l, b) = match axes {
                Axes::Equatorial => {
                    let (l, b) = catalog::coords::equatorial_to_galactic(g.lon, g.lat);
                    (g.lon, g.lat, l, b)
                }
                Axes::Galactic => {
                    let (ra, dec) = catalog::coords::galactic_to_equatorial(g.lon, g.lat);
                    (ra, dec, g.lon, g.lat)
                }
            };
            let d = cosmology.distance_mpc(g.z);
            let r = (g.pos[0] * g.pos[0] + g.pos[1] * g.pos[1] + g.pos[2] * g.pos[2]).sqrt();
            let pos = if r > 0.0 {
                Some(g.pos.map(|c| c / r * d))
            } else {
                None
            };
            let mag = g.mag.is_finite().then_some(g.mag);
            Galaxy {
                id: (first + i + 1).to_string(),
                ra,
                dec,
                l,
                b,
                z: Some(g.z),
                mag,
                flux: mag.map(|m| crate::photometry::flux::flux_of_magnitude(m, m_sun)),
                pos,
                weight: 1.0,
                tag: g.face as i64,
                flags: 0,
            }
        })
        .collect();
    Ok(Catalog {
        source: source.into(),
        format: "voronet-simulation".into(),
        band: band.map(str::to_string),
        m_sun,
        cosmology,
        observer: [0.0; 3],
        axes,
        galaxies,
        report: Default::default(),
    })
}

/// A deterministic random stream for item `k` of a run (chunks of galaxies, experiments).
pub(crate) fn stream(seed: u64, purpose: u64, k: u64) -> rand_pcg::Pcg64 {
    rand_pcg::Pcg64::new(
        ((seed as u128) << 64) | purpose as u128,
        ((k as u128) << 1) | 1,
    )
}

/// Rows per magnitude stream of [`draw_magnitudes`].
const MAG_CHUNK: usize = 4096;

/// Draws apparent magnitudes for the galaxies from the LF conditional on their z and on the
/// band `mags`, in parallel over fixed chunks with one stream per chunk (thread-independent).
pub(crate) fn draw_magnitudes(
    gals: &mut [SimGalaxy],
    lf: &Lf,
    cosmo: &PhotometricSetup,
    mags: (f64, f64),
    seed: u64,
) -> Result<()> {
    draw_magnitudes_from(gals, 0, lf, cosmo, mags, seed)
}

/// [`draw_magnitudes`] for rows `first..first + gals.len()` of a catalog: row g takes draw
/// g mod 4,096 of chunk g / 4,096's stream (the stream advanced to it, one `Pcg64` step per
/// row), so a process holding any run of rows draws exactly the magnitudes one process
/// draws for them.
pub(crate) fn draw_magnitudes_from(
    gals: &mut [SimGalaxy],
    first: usize,
    lf: &Lf,
    cosmo: &PhotometricSetup,
    mags: (f64, f64),
    seed: u64,
) -> Result<()> {
    use rand::Rng;
    use rayon::prelude::*;
    // runs of rows inside one global chunk: (chunk, draws to skip, rows)
    let mut runs: Vec<(usize, usize, &mut [SimGalaxy])> = Vec::new();
    let (mut g, mut rest) = (first, gals);
    while !rest.is_empty() {
        let take = (MAG_CHUNK - g % MAG_CHUNK).min(rest.len());
        let (run, tail) = rest.split_at_mut(take);
        runs.push((g / MAG_CHUNK, g % MAG_CHUNK, run));
        g += take;
        rest = tail;
    }
    runs.into_par_iter()
        .try_for_each(|(k, skip, chunk)| -> Result<()> {
            let mut rng = stream(seed, 0x6d61_6773, k as u64);
            rng.advance(skip as u128);
            for g in chunk {
                let (m, _) = crate::photometry::synthetic::draw_magnitude_given_z(
                    lf,
                    cosmo,
                    mags,
                    g.z,
                    rng.random::<f64>(),
                )?;
                g.mag = m;
            }
            Ok(())
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::draw::Alone;
    use crate::sampling::draw::threads::{Shared, ThreadParts};

    /// ZStats of `zs` dealt to `k` parts (value i to part i * 7 mod k), on every part.
    fn of_k_parts(zs: &[f64], k: usize) -> Vec<Option<ZStats>> {
        let sh = Shared::new(k);
        std::thread::scope(|s| {
            let hs: Vec<_> = (0..k)
                .map(|me| {
                    let sh = &sh;
                    let mine: Vec<f64> = (0..zs.len())
                        .filter(|i| i * 7 % k == me)
                        .map(|i| zs[i])
                        .collect();
                    s.spawn(move || {
                        ZStats::of_parts(
                            &mine,
                            &ThreadParts {
                                me,
                                sh,
                                starts: &[],
                            },
                        )
                        .unwrap()
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        })
    }

    #[test]
    fn zstats_over_parts_equal_one_process_bit_for_bit() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in [1usize, 2, 3, 10, 101, 2000] {
            // z in [0, 0.2) with repeated values (ties in the order statistics), a zero and
            // a NaN (ignored)
            let mut zs: Vec<f64> = (0..n).map(|_| 0.2 * next()).collect();
            if n > 3 {
                zs[1] = zs[2];
                zs[3] = 0.0;
                zs.push(f64::NAN);
            }
            let one = ZStats::of(&zs).unwrap();
            assert_eq!(ZStats::of_parts(&zs, &Alone).unwrap(), Some(one));
            for k in [2, 3, 5] {
                for got in of_k_parts(&zs, k) {
                    let got = got.unwrap();
                    assert_eq!(
                        [got.z_min, got.z_pos_max, got.z_ave, got.z_median, got.z_max]
                            .map(f64::to_bits),
                        [one.z_min, one.z_pos_max, one.z_ave, one.z_median, one.z_max]
                            .map(f64::to_bits),
                        "n {n}, {k} parts"
                    );
                    assert_eq!(got.n, one.n);
                }
            }
        }
        // the mean is the exact mean rounded: 0.1 + 0.2 + 0.3 sums to 0.6 exactly rounded
        // (a running float sum gives 0.6000000000000001)
        assert_eq!(ZStats::of(&[0.1, 0.2, 0.3]).unwrap().z_ave, 0.6 / 3.0);
        assert_eq!(of_k_parts(&[], 3), vec![None, None, None]);
    }

    #[test]
    fn magnitudes_of_a_run_of_rows_are_those_of_the_whole_catalog() {
        let cosmo = PhotometricSetup::default();
        let (lf, _) = Lf::paper_presets(&cosmo).unwrap();
        let gal = |i: usize| SimGalaxy {
            pos: [0.0; 3],
            z: 0.01 + 0.15 * (i as f64 * 0.618_034).fract(),
            lon: 0.0,
            lat: 0.0,
            mag: f64::NAN,
            face: 0,
        };
        let n = 3 * 4096 + 77;
        let mut whole: Vec<SimGalaxy> = (0..n).map(gal).collect();
        draw_magnitudes(&mut whole, &lf, &cosmo, (13.34, 16.94), 5).unwrap();
        // runs that start and end inside chunks and span chunk edges
        for (a, b) in [(0, 1), (5, 4100), (4095, 4097), (4096, 8192), (9000, n)] {
            let mut part: Vec<SimGalaxy> = (a..b).map(gal).collect();
            draw_magnitudes_from(&mut part, a, &lf, &cosmo, (13.34, 16.94), 5).unwrap();
            for (i, g) in part.iter().enumerate() {
                assert_eq!(g.mag.to_bits(), whole[a + i].mag.to_bits(), "row {}", a + i);
            }
        }
        // the magnitudes differ from row to row (a stream not advanced would repeat them)
        assert_ne!(whole[4096].mag, whole[4097].mag);
    }
}
