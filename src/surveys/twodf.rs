//! The paper's simulated 2dFGRS: galaxies on the faces inside two slices 75 deg long and 3 deg
//! wide about the observer at the centre of the network (z <= 0.2), distributed in z as the
//! Schechter N(z) integrated over the catalog's flux range, each with an apparent magnitude
//! from the LF conditional on its z; a magnitude band cut afterwards gives the paper's
//! N_SC = N_C x (integral over the band) / (integral over the catalog's range).

use super::{
    DistanceScale, SimGalaxy, ZStats, draw_magnitudes, lf_shell_mass, mass_on_faces, z_edges,
};
use crate::error::{Error, Result};
use crate::photometry::flux::PhotometricSetup;
use crate::photometry::lf::Lf;
use crate::photometry::nz::band_counts;
use crate::photometry::zmax::zpos_max_band;
use crate::sampling::{AreaTable, Region, Slice, Thickness, multinomial_counts};
use crate::tessellate::Tessellation;

/// The paper's Table 4, 2dFGRS column (the real slice).
pub const PAPER_2DFGRS: [f64; 5] = [62_559.0, 0.001, 0.029, 0.051, 0.2];
/// The paper's Table 4, simulation column.
pub const PAPER_SIMULATION: [f64; 5] = [62_563.0, 0.011, 0.042, 0.058, 0.2];
/// The paper's band sub-sample (Fig. `voro_2df_cones_sel`): N_SC = 2186 for N_C = 62,559.
pub const PAPER_BAND: (f64, f64) = (2186.0, 62_559.0);

/// Parameters of the 2dFGRS simulation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TwoDfParams {
    /// Opening angle of each slice (deg): |latitude| <= alpha / 2.
    pub alpha_deg: f64,
    /// Length of each slice in azimuth (deg); two slices centred on azimuths 0 and 180 deg.
    pub strip_width_deg: f64,
    /// Redshift range of the galaxies.
    pub z_min: f64,
    pub z_max: f64,
    /// Number of galaxies N_C.
    pub galaxies: usize,
    /// The catalog's magnitude range (its flux limits).
    pub catalog_mags: (f64, f64),
    /// The band of the sub-sample.
    pub band_mags: (f64, f64),
    pub lf: Lf,
    pub cosmo: PhotometricSetup,
    /// Number of equal shells in z over [z_min, z_max].
    pub shells: usize,
    pub thickness: Option<Thickness>,
    /// Units of the network (r = per_z z).
    pub scale: DistanceScale,
    pub seed: u64,
}

impl TwoDfParams {
    /// The paper's simulation: 3 x 75 deg slices, 0.001 <= z <= 0.2, 62,563 galaxies,
    /// 13.34 <= bJ <= 16.94 (the paper's catalog range, Fig. `maximum_flux_all`), band
    /// 15.02 <= bJ <= 15.31, Schechter LF of Madgwick et al. (2002), H0 = 62.3, M_sun = 5.33,
    /// 200 shells (Delta z = 0.001, 300 km/s wide), thin faces, network in km/s.
    pub fn paper(seed: u64) -> Result<TwoDfParams> {
        let cosmo = PhotometricSetup::default();
        let (schechter, _) = Lf::paper_presets(&cosmo)?;
        Ok(TwoDfParams {
            alpha_deg: 3.0,
            strip_width_deg: 75.0,
            z_min: 0.001,
            z_max: 0.2,
            galaxies: 62_563,
            catalog_mags: (13.34, 16.94),
            band_mags: (15.02, 15.31),
            lf: schechter,
            cosmo,
            shells: 200,
            thickness: None,
            scale: DistanceScale::KM_S,
            seed,
        })
    }

    fn validate(&self) -> Result<()> {
        let (c0, c1) = self.catalog_mags;
        let (b0, b1) = self.band_mags;
        if !(c0.is_finite() && c1.is_finite() && c0 < c1) {
            return Err(Error::param(
                "mag-min",
                format!("[{c0}, {c1}]"),
                "the catalog's magnitude range needs finite mag_min < mag_max",
            ));
        }
        if !(b0.is_finite() && b1.is_finite() && b0 < b1 && b0 >= c0 && b1 <= c1) {
            return Err(Error::param(
                "band",
                format!("[{b0}, {b1}]"),
                format!("the band must be a non-empty range inside the catalog's [{c0}, {c1}] mag"),
            ));
        }
        if self.galaxies == 0 || self.galaxies > MAX_GALAXIES {
            return Err(Error::param(
                "galaxies",
                self.galaxies,
                format!("need 1 to {MAX_GALAXIES} galaxies"),
            ));
        }
        Ok(())
    }
}

/// The largest number of galaxies of one simulation (memory: ~100 B each, 10 GB).
pub const MAX_GALAXIES: usize = 100_000_000;

/// Result of the 2dFGRS simulation.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TwoDfResult {
    pub params: TwoDfParams,
    #[serde(skip)]
    pub galaxies: Vec<SimGalaxy>,
    /// Table 4 of all galaxies.
    pub stats: ZStats,
    /// Indices of the galaxies in the band.
    #[serde(skip)]
    pub band: Vec<usize>,
    pub band_stats: Option<ZStats>,
    pub band_galaxies: usize,
    /// Expected band count given the drawn shell counts: sum_k n_k N_band,k / N_cat,k.
    pub band_expected: f64,
    /// Its binomial standard deviation.
    pub band_sd: f64,
    /// The paper's formula over [z_min, z_max]: N_C x int N_band / int N_cat.
    pub band_expected_formula: f64,
    /// z of the maximum of the theoretical N(z) of the catalog's range and of the band.
    pub theory_z_pos_max: f64,
    pub theory_band_z_pos_max: f64,
    /// Fraction of the law's mass in shells without face area (dropped, renormalised).
    pub law_mass_without_faces: f64,
    /// The shells without face area in the slices.
    pub shells_without_faces: Vec<usize>,
    /// Face area in the slices (network units squared) and face pieces (face x shell).
    pub face_area: f64,
    pub pieces: usize,
    pub slice: Slice,
    pub area_s: f64,
    pub sample_s: f64,
    pub magnitudes_s: f64,
}

/// The two slices of the simulation about `observer`.
pub fn slices(p: &TwoDfParams, observer: [f64; 3]) -> Result<Slice> {
    Slice::two_strips(
        observer,
        p.alpha_deg,
        p.strip_width_deg,
        p.z_min * p.scale.per_z,
        p.z_max * p.scale.per_z,
    )
}

/// Runs the simulation on a network with the observer at `observer`.
///
/// ```
/// use voronet::surveys::twodf::{TwoDfParams, simulate};
/// use voronet::{Domain, Options, Tessellation};
/// // A small network in km/s around the observer, reaching past z_max = 0.2 (60,000 km/s).
/// let domain = Domain::new([-61_000.0; 3], [61_000.0; 3], false)?;
/// let seeds = voronet::seeds::poisson(3_000, &domain, 7);
/// let t = Tessellation::new(&domain, &seeds, &Options::default())?;
/// let mut p = TwoDfParams::paper(7)?;
/// p.galaxies = 2_000;
/// let r = simulate(&t, [0.0; 3], &p)?;
/// // Every galaxy lies on a face inside the two 3 x 75 deg slices and the z range.
/// assert_eq!(r.galaxies.len(), 2_000);
/// for g in &r.galaxies {
///     assert!(g.lat.abs() <= 1.5 + 1e-9 && g.z >= p.z_min && g.z <= p.z_max + 1e-12);
///     let off = g.lon.min(360.0 - g.lon).min((g.lon - 180.0).abs());
///     assert!(off <= 37.5 + 1e-9); // azimuth within 37.5 deg of 0 or 180
/// }
/// // The band sub-sample is a binomial draw: within 5 standard deviations of its expectation.
/// assert!((r.band_galaxies as f64 - r.band_expected).abs() <= 5.0 * r.band_sd);
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn simulate(t: &Tessellation, observer: [f64; 3], p: &TwoDfParams) -> Result<TwoDfResult> {
    simulate_parts(t, t.cells.len(), observer, p, &crate::sampling::draw::Alone)?
        .ok_or_else(|| Error::Internal("one process gathers its own points".into()))
}

/// The sample of [`simulate`] before its galaxies are assembled: every process's own points
/// (tagged) and the figures every process shares.
struct Drawn {
    slice: Slice,
    counts: Vec<usize>,
    cat_mass: Vec<f64>,
    band_mass: Vec<f64>,
    lost: f64,
    shells_without_faces: Vec<usize>,
    face_area: f64,
    pieces: usize,
    area_s: f64,
    t_sample: std::time::Instant,
    pts: Vec<(crate::sampling::Tag, crate::sampling::FacePoint)>,
}

/// The shell areas, the shell counts and this process's points. Collective.
fn draw(
    t: &Tessellation,
    seeds: usize,
    observer: [f64; 3],
    p: &TwoDfParams,
    parts: &dyn crate::sampling::draw::Parts,
) -> Result<Drawn> {
    p.validate()?;
    let slice = slices(p, observer)?;
    let zs = z_edges(p.z_min, p.z_max, p.shells)?;
    let edges: Vec<f64> = zs.iter().map(|z| z * p.scale.per_z).collect();
    let t0 = std::time::Instant::now();
    let table = AreaTable::build(t, Region::Slice(slice.clone()), &edges, seeds, parts)?;
    let area_s = t0.elapsed().as_secs_f64();
    let cat_mass = lf_shell_mass(&p.lf, &p.cosmo, p.catalog_mags, &zs)?;
    let band_mass = lf_shell_mass(&p.lf, &p.cosmo, p.band_mags, &zs)?;
    let (mass, lost) = mass_on_faces(&cat_mass, &table.shell_area);
    if table.total_area() <= 0.0 {
        return Err(Error::Input(format!(
            "no face of the network lies in the slices for {} <= z <= {}",
            p.z_min, p.z_max
        )));
    }
    let counts = multinomial_counts(p.galaxies, &mass, p.seed)?;
    let t_sample = std::time::Instant::now();
    let pts = table.sample_parts(t, &counts, &|_, _| 1.0, p.thickness, p.seed, parts)?;
    let mut pieces = [table.pieces.len() as u64];
    parts.sum(&mut pieces)?;
    Ok(Drawn {
        slice,
        counts,
        cat_mass,
        band_mass,
        lost,
        shells_without_faces: (0..table.shells())
            .filter(|&k| table.shell_area[k] <= 0.0)
            .collect(),
        face_area: table.total_area(),
        pieces: pieces[0] as usize,
        area_s,
        t_sample,
        pts,
    })
}

/// The result for catalog rows `first..first + pts.len()` held by this process (all rows on
/// one process): their magnitudes and band membership, and the statistics of the union of
/// every process's rows ([`ZStats::of_parts`]). Collective.
fn assemble(
    p: &TwoDfParams,
    d: Drawn,
    pts: &[crate::sampling::FacePoint],
    first: usize,
    observer: [f64; 3],
    parts: &dyn crate::sampling::draw::Parts,
) -> Result<TwoDfResult> {
    use crate::sampling::draw::agreed;
    let sample_s = d.t_sample.elapsed().as_secs_f64();
    let mut gals: Vec<SimGalaxy> = pts
        .iter()
        .map(|q| SimGalaxy::at(q, observer, p.scale))
        .collect();
    let t2 = std::time::Instant::now();
    let drew =
        super::draw_magnitudes_from(&mut gals, first, &p.lf, &p.cosmo, p.catalog_mags, p.seed);
    agreed(parts, drew)?;
    let magnitudes_s = t2.elapsed().as_secs_f64();
    let band: Vec<usize> = (0..gals.len())
        .filter(|&i| gals[i].mag >= p.band_mags.0 && gals[i].mag <= p.band_mags.1)
        .collect();
    // Band count: binomial in each shell with probability N_band,k / N_cat,k.
    let (mut e, mut var) = (0.0, 0.0);
    for k in 0..d.counts.len() {
        if d.cat_mass[k] > 0.0 {
            let q = (d.band_mass[k] / d.cat_mass[k]).clamp(0.0, 1.0);
            e += d.counts[k] as f64 * q;
            var += d.counts[k] as f64 * q * (1.0 - q);
        }
    }
    let theory = (|| -> Result<_> {
        let cat_band = p.cosmo.band(p.catalog_mags.0, p.catalog_mags.1)?;
        let sub_band = p.cosmo.band(p.band_mags.0, p.band_mags.1)?;
        let formula = p.galaxies as f64
            * band_counts(&p.lf, &p.cosmo, &sub_band, p.z_min, p.z_max)?
            / band_counts(&p.lf, &p.cosmo, &cat_band, p.z_min, p.z_max)?;
        Ok((
            formula,
            zpos_max_band(&p.lf, &p.cosmo, &cat_band)?,
            zpos_max_band(&p.lf, &p.cosmo, &sub_band)?,
        ))
    })();
    let (formula, zpm, band_zpm) = agreed(parts, theory)?;
    let zs_all: Vec<f64> = gals.iter().map(|g| g.z).collect();
    let zs_band: Vec<f64> = band.iter().map(|&i| gals[i].z).collect();
    let stats =
        ZStats::of_parts(&zs_all, parts)?.ok_or_else(|| Error::Input("no galaxies".into()))?;
    let band_stats = ZStats::of_parts(&zs_band, parts)?;
    let mut band_galaxies = [band.len() as u64];
    parts.sum(&mut band_galaxies)?;
    Ok(TwoDfResult {
        params: p.clone(),
        stats,
        band_stats,
        band_galaxies: band_galaxies[0] as usize,
        band,
        band_expected: e,
        band_sd: var.sqrt(),
        band_expected_formula: formula,
        theory_z_pos_max: zpm,
        theory_band_z_pos_max: band_zpm,
        law_mass_without_faces: d.lost,
        shells_without_faces: d.shells_without_faces,
        face_area: d.face_area,
        pieces: d.pieces,
        slice: d.slice,
        galaxies: gals,
        area_s: d.area_s,
        sample_s,
        magnitudes_s,
    })
}

/// [`simulate`] on the faces `t` this process holds of a network of `seeds` seeds: the
/// first process gets the result, the others `None` (collective under distributed parts).
pub(crate) fn simulate_parts(
    t: &Tessellation,
    seeds: usize,
    observer: [f64; 3],
    p: &TwoDfParams,
    parts: &dyn crate::sampling::draw::Parts,
) -> Result<Option<TwoDfResult>> {
    let mut d = draw(t, seeds, observer, p, parts)?;
    let Some(pts) = parts.gather(std::mem::take(&mut d.pts))? else {
        return Ok(None);
    };
    // the gathering process holds every row: its statistics are its own
    assemble(p, d, &pts, 0, observer, &crate::sampling::draw::Alone).map(Some)
}

/// The catalog rows of one process in a per-rank run: the rows `first..first + len` of the
/// one-process catalog, with their faces numbered as in the whole network.
pub(crate) type Share = (usize, Vec<crate::sampling::FacePoint>);

/// The function that deals a catalog's rows to the processes (see [`simulate_share`]).
pub(crate) type ShareFn<'a> =
    dyn Fn(Vec<(crate::sampling::Tag, crate::sampling::FacePoint)>, &[usize]) -> Result<Share> + 'a;

/// [`simulate`] with the catalog left in parts: `share` gives each process its run of catalog
/// rows from its own points and the shell counts (collective); every process gets the result
/// of its rows (`galaxies` and `band` hold its rows only; the statistics, counts and figures
/// are those of the whole catalog, identical to one process) and its first row. Collective.
#[cfg(feature = "mpi")]
pub(crate) fn simulate_share(
    t: &Tessellation,
    seeds: usize,
    observer: [f64; 3],
    p: &TwoDfParams,
    parts: &dyn crate::sampling::draw::Parts,
    share: &dyn Fn(
        Vec<(crate::sampling::Tag, crate::sampling::FacePoint)>,
        &[usize],
    ) -> Result<Share>,
) -> Result<(TwoDfResult, usize)> {
    let mut d = draw(t, seeds, observer, p, parts)?;
    let (first, pts) = share(std::mem::take(&mut d.pts), &d.counts)?;
    let r = assemble(p, d, &pts, first, observer, parts)?;
    Ok((r, first))
}

/// The lattice ("pixel") version of the simulation: the paper's face pixels of the slices
/// (lattice points inside the slices with a 6-neighbour of another label, `pixels`^3 points
/// over the analysis cube), selected shell by shell following the same N(z).
#[derive(Debug, Clone, serde::Serialize)]
pub struct LatticeSummary {
    pub pixels: usize,
    /// Lattice spacing (network units).
    pub spacing: f64,
    /// Lattice points inside the slices and the face pixels among them.
    pub points: usize,
    pub face_pixels: usize,
    /// Table 4 columns of the lattice sample.
    pub stats: ZStats,
    pub band_galaxies: usize,
    pub band_stats: Option<ZStats>,
    /// Face pixels per shell against the exact face area per shell / spacing^2: the pixel
    /// density on the faces relative to one per spacing^2 (pooled over the shells).
    pub pixels_per_area: f64,
    /// Fraction of galaxies placed on a face pixel already taken (selection with replacement
    /// where a shell asks for more galaxies than it has face pixels).
    pub repeated: f64,
    /// Mean distance (network units) of the selected pixels from the observer minus the exact
    /// sample's mean: the radial bias of the pixel selection.
    pub mean_r_difference: f64,
    pub label_s: f64,
}

/// Result of the lattice version.
#[derive(Debug, Clone)]
pub struct TwoDfLattice {
    pub summary: LatticeSummary,
    pub galaxies: Vec<SimGalaxy>,
    pub band: Vec<usize>,
}

/// Runs the lattice version beside an exact result `r` on the same seeds (`analysis`: the
/// cube the lattice covers, inside the seeded box).
pub fn simulate_lattice(
    seeds: &[[f64; 3]],
    analysis: &crate::tessellate::Domain,
    r: &TwoDfResult,
    pixels: usize,
) -> Result<TwoDfLattice> {
    use crate::lattice::{Lattice, NearestSeed, sections::slice_lattice};
    use rand::Rng;
    let p = &r.params;
    let t0 = std::time::Instant::now();
    let lat = Lattice::over(analysis, pixels)?;
    let ns = NearestSeed::new(seeds, lat)?;
    let reg = slice_lattice(&ns, &lat, &r.slice)?;
    let label_s = t0.elapsed().as_secs_f64();
    let zs = z_edges(p.z_min, p.z_max, p.shells)?;
    let obs = r.slice.observer;
    // Face pixels per shell.
    let mut by_shell: Vec<Vec<usize>> = vec![Vec::new(); p.shells];
    for m in 0..reg.index.len() {
        if !reg.face[m] {
            continue;
        }
        let q = reg.point(m);
        let x = [q[0] - obs[0], q[1] - obs[1], q[2] - obs[2]];
        let z = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt() / p.scale.per_z;
        if z >= zs[0] && z <= zs[p.shells] {
            let k = zs.partition_point(|&e| e <= z).clamp(1, p.shells) - 1;
            by_shell[k].push(m);
        }
    }
    let face_pixels: usize = by_shell.iter().map(Vec::len).sum();
    let cat_mass = lf_shell_mass(&p.lf, &p.cosmo, p.catalog_mags, &zs)?;
    let have: Vec<f64> = by_shell.iter().map(|v| v.len() as f64).collect();
    let (mass, _) = mass_on_faces(&cat_mass, &have);
    let counts = multinomial_counts(p.galaxies, &mass, p.seed)?;
    let mut gals = Vec::with_capacity(p.galaxies);
    let mut repeated = 0usize;
    for (k, &n) in counts.iter().enumerate() {
        let mut rng = super::stream(p.seed, 0x6c61_7474, k as u64);
        let pool = &by_shell[k];
        let mut taken = std::collections::HashSet::new();
        for _ in 0..n {
            let m = pool[rng.random_range(0..pool.len())];
            if !taken.insert(m) {
                repeated += 1;
            }
            let q = reg.point(m);
            let fp = crate::sampling::FacePoint {
                pos: q,
                face: reg.labels[m],
                image: [0; 3],
                shell: k as u32,
                offset: 0.0,
            };
            gals.push(SimGalaxy::at(&fp, obs, p.scale));
        }
    }
    draw_magnitudes(
        &mut gals,
        &p.lf,
        &p.cosmo,
        p.catalog_mags,
        p.seed ^ 0x6c61_7474,
    )?;
    let band: Vec<usize> = (0..gals.len())
        .filter(|&i| gals[i].mag >= p.band_mags.0 && gals[i].mag <= p.band_mags.1)
        .collect();
    // Pixel density on the faces: face pixels / (exact area / spacing^2), shells pooled.
    let exact_area = r.face_area;
    let pixels_per_area = face_pixels as f64 / (exact_area / (lat.spacing * lat.spacing));
    let mean_r = |g: &[SimGalaxy]| {
        g.iter().map(|x| x.z).sum::<f64>() / g.len().max(1) as f64 * p.scale.per_z
    };
    let zs_all: Vec<f64> = gals.iter().map(|g| g.z).collect();
    let zs_band: Vec<f64> = band.iter().map(|&i| gals[i].z).collect();
    Ok(TwoDfLattice {
        summary: LatticeSummary {
            pixels,
            spacing: lat.spacing,
            points: reg.index.len(),
            face_pixels,
            stats: ZStats::of(&zs_all)
                .ok_or_else(|| Error::Input("the slices hold no face pixel".into()))?,
            band_galaxies: band.len(),
            band_stats: ZStats::of(&zs_band),
            pixels_per_area,
            repeated: repeated as f64 / gals.len().max(1) as f64,
            mean_r_difference: mean_r(&gals) - mean_r(&r.galaxies),
            label_s,
        },
        galaxies: gals,
        band,
    })
}

/// The radial law of random points in the slices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum RandomLaw {
    /// Uniform in volume: p(r) ∝ r^2 (the paper's z^2 randoms).
    Volume,
    /// The galaxies' own redshifts, drawn at random (standard practice: randoms with the
    /// data's N(z)).
    DataNz,
}

/// `n` random points in the slice (relative to the observer, network units): directions
/// uniform on the slice's solid angle (azimuth uniform over the strips, sin(latitude) uniform),
/// distances by `law` (`data_z`: the galaxies' redshifts, for [`RandomLaw::DataNz`]).
pub fn slice_randoms(
    s: &Slice,
    n: usize,
    law: RandomLaw,
    data_z: &[f64],
    scale: DistanceScale,
    seed: u64,
) -> Result<Vec<[f64; 3]>> {
    use rand::Rng;
    s.validate()?;
    if n > MAX_GALAXIES {
        return Err(Error::param(
            "randoms",
            n,
            format!("at most {MAX_GALAXIES}"),
        ));
    }
    if law == RandomLaw::DataNz && data_z.is_empty() {
        return Err(Error::Input(
            "randoms with the data's N(z) need data redshifts".into(),
        ));
    }
    let widths: Vec<f64> = s.strips.iter().map(|w| w.1 - w.0).collect();
    let total: f64 = widths.iter().sum();
    let sb = (0.5 * s.alpha).sin();
    let mut rng = super::stream(seed, 0x7261_6e64, law as u64);
    let (r0, r1) = (s.r_min.powi(3), s.r_max.powi(3));
    Ok((0..n)
        .map(|_| {
            let mut u = rng.random::<f64>() * total;
            let mut k = 0;
            while k + 1 < widths.len() && u >= widths[k] {
                u -= widths[k];
                k += 1;
            }
            let phi = s.strips[k].0 + u.min(widths[k]);
            let sinb = sb * (2.0 * rng.random::<f64>() - 1.0);
            let cosb = (1.0 - sinb * sinb).sqrt();
            let r = match law {
                RandomLaw::Volume => (r0 + rng.random::<f64>() * (r1 - r0)).cbrt(),
                RandomLaw::DataNz => data_z[rng.random_range(0..data_z.len())] * scale.per_z,
            };
            [r * cosb * phi.cos(), r * cosb * phi.sin(), r * sinb]
        })
        .collect())
}
