//! The paper's all-sky simulation (its RC3 runs) for any all-sky catalog: face points selected
//! to follow the catalog's distribution in z (shell by shell) and in galactic latitude (so the
//! Zone of Avoidance comes out of the selection), the version without avoidance (sum_i N_i
//! galaxies with N_i = M dOmega_i, M = max(F_i) / max(dOmega_i), eq. `nteorico`, drawn
//! isotropically, so strip i holds N_i of them in expectation), and its radio sub-sample (each galaxy a radio source with probability p_rs).
//!
//! The network's axes are read as galactic: longitude l from +X towards +Y, latitude b towards
//! +Z. The network is isotropic, so the latitude selection is a rejection of isotropic face
//! points with probability w_i = (F_i / dOmega_i) / max_j (F_j / dOmega_j) in strip i.

use super::{DistanceScale, SimGalaxy, ZStats, histogram_mass, mass_on_faces, z_edges};
use crate::error::{Error, Result};
use crate::sampling::{AreaTable, Region, Shell, multinomial_counts};
use crate::tessellate::Tessellation;
use rand::Rng;

/// The paper's Table 5, RC3 column: elements, z_min, z_pos-max, z_ave, z_max.
pub const PAPER_RC3: [f64; 5] = [3316.0, 5.7e-7, 5.6e-3, 1.52e-2, 9.4e-2];
/// The paper's Table 5, simulation without the Zone of Avoidance.
pub const PAPER_NOAVOID: [f64; 5] = [4326.0, 8.9e-3, 8.9e-2, 7.96e-2, 0.14];
/// The paper's radio-source probability p_rs (Fig. `rc3_radio`).
pub const PAPER_P_RADIO: f64 = 0.09;

/// Parameters of the all-sky simulation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AllskyParams {
    /// Upper redshift of the simulation (the catalog's galaxies beyond it are left out).
    pub z_max: f64,
    /// Equal shells in z over [0, z_max].
    pub shells: usize,
    /// Width of the latitude strips (deg), dividing 180.
    pub strip_deg: f64,
    /// Probability that a galaxy is a radio source.
    pub p_radio: f64,
    pub scale: DistanceScale,
    pub seed: u64,
}

impl AllskyParams {
    /// The paper's choices: 6-deg strips, p_rs = 0.09, 100 shells, km/s network.
    pub fn paper(z_max: f64, seed: u64) -> AllskyParams {
        AllskyParams {
            z_max,
            shells: 100,
            strip_deg: 6.0,
            p_radio: PAPER_P_RADIO,
            scale: DistanceScale::KM_S,
            seed,
        }
    }
}

/// The latitude histogram of the catalog and of the simulations.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Latitudes {
    /// Strip edges in b (deg), from -90 to 90.
    pub edges: Vec<f64>,
    pub solid_angle: Vec<f64>,
    /// The catalog's counts F_i.
    pub like: Vec<usize>,
    /// The simulation with avoidance.
    pub mix: Vec<usize>,
    /// The simulation without avoidance (multinomial about N_i).
    pub noavoid: Vec<usize>,
    /// The paper's N_i = M dOmega_i (rounded), and M.
    pub n_i: Vec<usize>,
    pub m: f64,
    /// The selection probabilities w_i.
    pub weight: Vec<f64>,
}

/// Result of the all-sky simulation.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AllskyResult {
    pub params: AllskyParams,
    /// The catalog's galaxies used (0 < z <= z_max) and their statistics.
    pub like: ZStats,
    /// With the Zone of Avoidance (z and latitude selected as the catalog's).
    #[serde(skip)]
    pub mix: Vec<SimGalaxy>,
    pub mix_stats: ZStats,
    /// Without avoidance.
    #[serde(skip)]
    pub noavoid: Vec<SimGalaxy>,
    pub noavoid_stats: ZStats,
    /// Indices into `noavoid` of the radio sources.
    #[serde(skip)]
    pub radio: Vec<usize>,
    pub radio_stats: Option<ZStats>,
    pub latitudes: Latitudes,
    pub law_mass_without_faces: f64,
    pub face_area: f64,
    pub area_s: f64,
    pub sample_s: f64,
}

/// The strip of latitude b, as `LatitudeHistogram` bins it.
fn strip_of(b: f64, edges: &[f64]) -> usize {
    let n = edges.len() - 1;
    let w = edges[1] - edges[0];
    (((b + 90.0) / w).floor() as isize).clamp(0, n as isize - 1) as usize
}

/// Runs the simulation for a catalog given by its redshifts and galactic latitudes (deg).
pub fn simulate(
    t: &Tessellation,
    observer: [f64; 3],
    like_z: &[f64],
    like_b: &[f64],
    p: &AllskyParams,
) -> Result<AllskyResult> {
    let alone = crate::sampling::draw::Alone;
    simulate_parts(t, t.cells.len(), observer, like_z, like_b, p, &alone)?
        .ok_or_else(|| Error::Internal("one process gathers its own points".into()))
}

/// [`simulate`] on the faces `t` this process holds of a network of `seeds` seeds: the
/// first process gets the result, the others `None` (collective under distributed parts).
pub(crate) fn simulate_parts(
    t: &Tessellation,
    seeds: usize,
    observer: [f64; 3],
    like_z: &[f64],
    like_b: &[f64],
    p: &AllskyParams,
    parts: &dyn crate::sampling::draw::Parts,
) -> Result<Option<AllskyResult>> {
    Ok(simulate_core(t, seeds, observer, like_z, like_b, p, parts, None)?.map(|x| x.0))
}

/// [`simulate`] with its catalogs left in parts (`simulate allsky --per-rank`): `share` gives
/// each process its run of rows of a catalog from its own points and the shell counts
/// (collective). Every process gets the result of its rows (`mix`, `noavoid`, `radio` hold its
/// rows only, `radio` indexing its `noavoid` rows; statistics and latitude counts are those of
/// the whole catalogs, identical to one process) and the first rows of its `mix` and
/// `noavoid` runs. Collective.
#[cfg(feature = "mpi")]
pub(crate) fn simulate_share(
    t: &Tessellation,
    seeds: usize,
    observer: [f64; 3],
    like_z: &[f64],
    like_b: &[f64],
    p: &AllskyParams,
    parts: &dyn crate::sampling::draw::Parts,
    share: &super::twodf::ShareFn<'_>,
) -> Result<(AllskyResult, [usize; 2])> {
    simulate_core(t, seeds, observer, like_z, like_b, p, parts, Some(share))?
        .ok_or_else(|| Error::Internal("a per-rank run returns on every process".into()))
}

#[allow(clippy::too_many_arguments)]
fn simulate_core(
    t: &Tessellation,
    seeds: usize,
    observer: [f64; 3],
    like_z: &[f64],
    like_b: &[f64],
    p: &AllskyParams,
    parts: &dyn crate::sampling::draw::Parts,
    share: Option<&super::twodf::ShareFn<'_>>,
) -> Result<Option<(AllskyResult, [usize; 2])>> {
    if like_z.len() != like_b.len() {
        return Err(Error::param(
            "like",
            format!("{} z, {} b", like_z.len(), like_b.len()),
            "one latitude per redshift",
        ));
    }
    let strips = 180.0 / p.strip_deg;
    if !(p.strip_deg >= 0.1 && (strips - strips.round()).abs() < 1e-9) {
        return Err(Error::param(
            "strip",
            p.strip_deg,
            "the latitude strip width must divide 180 deg and be at least 0.1 deg",
        ));
    }
    if !(0.0..=1.0).contains(&p.p_radio) {
        return Err(Error::param(
            "p-radio",
            p.p_radio,
            "a probability in [0, 1]",
        ));
    }
    // The catalog's galaxies in range: this process's rows of the catalog (every row in one
    // process; a distributed run's ranks each pass their part), its statistics reduced over
    // the processes in integers (counts, histograms; `ZStats::of_parts`), so they are the
    // whole catalog's bit for bit.
    let (zs, bs): (Vec<f64>, Vec<f64>) = like_z
        .iter()
        .zip(like_b)
        .filter(|&(&z, &b)| z > 0.0 && z <= p.z_max && b.is_finite())
        .map(|(&z, &b)| (z, b))
        .unzip();
    let mut n_like = [zs.len() as u64];
    parts.sum(&mut n_like)?;
    let n_like = n_like[0] as usize;
    if n_like < 2 {
        return Err(Error::Input(format!(
            "the catalog has {n_like} galaxies with 0 < z <= {}: at least 2 are needed to follow its distributions",
            p.z_max
        )));
    }
    let like =
        ZStats::of_parts(&zs, parts)?.ok_or_else(|| Error::Input("no finite redshifts".into()))?;
    let ze = z_edges(0.0, p.z_max, p.shells)?;
    // the latitude strips' and z shells' counts, summed (the strips checked as one process
    // checks them; the same outcome on every process)
    let (strip_counts, n_hi) = crate::catalog::LatitudeHistogram::count(&bs, p.strip_deg, 30.0)?;
    let ns = strip_counts.len();
    let mut v: Vec<u64> = std::iter::once(n_hi)
        .chain(strip_counts)
        .map(|x| x as u64)
        .chain(histogram_mass(&zs, &ze).iter().map(|&m| m as u64))
        .collect();
    parts.sum(&mut v)?;
    let n_hi = v[0] as usize;
    let strip_counts: Vec<usize> = v[1..1 + ns].iter().map(|&c| c as usize).collect();
    let z_mass: Vec<f64> = v[1 + ns..].iter().map(|&c| c as f64).collect();
    drop((zs, bs));
    let edges: Vec<f64> = ze.iter().map(|z| z * p.scale.per_z).collect();
    let t0 = std::time::Instant::now();
    let region = Region::Sky {
        shell: Shell {
            observer,
            r_min: 0.0,
            r_max: p.z_max * p.scale.per_z,
        },
        mask: None,
    };
    let table = AreaTable::build(t, region, &edges, seeds, parts)?;
    let area_s = t0.elapsed().as_secs_f64();
    let (mass, lost) = mass_on_faces(&z_mass, &table.shell_area);
    // Latitude strips: the catalog's histogram and the paper's N_i = M dOmega_i.
    let hist = crate::catalog::LatitudeHistogram::from_counts(
        p.strip_deg,
        30.0,
        strip_counts,
        n_hi,
        n_like,
    );
    let be = hist.edges.clone();
    let omega = hist.solid_angle_sr.clone();
    let f = hist.counts.clone();
    let dens: Vec<f64> = f.iter().zip(&omega).map(|(&c, &o)| c as f64 / o).collect();
    let dmax = dens.iter().cloned().fold(0.0, f64::max);
    let weight: Vec<f64> = dens.iter().map(|d| d / dmax).collect();
    let m = hist.paper_m;
    let n_i: Vec<usize> = hist
        .expected_paper
        .iter()
        .map(|e| e.round() as usize)
        .collect();
    let obs = observer;
    let lat_of = |x: [f64; 3]| {
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        (x[2] / r).clamp(-1.0, 1.0).asin().to_degrees()
    };
    let t1 = std::time::Instant::now();
    // With avoidance: the catalog's number, z shells and latitude selection.
    let counts = multinomial_counts(n_like, &mass, p.seed)?;
    let w = |x: [f64; 3], _k: usize| weight[strip_of(lat_of(x), &be)];
    let pts = table.sample_parts(t, &counts, &w, None, p.seed, parts)?;
    // gathered on the first process, or dealt in runs of rows to every process
    let collect = |pts, counts: &[usize]| -> Result<(usize, Option<Vec<_>>)> {
        match share {
            None => Ok((0, parts.gather(pts)?)),
            Some(f) => f(pts, counts).map(|(first, v)| (first, Some(v))),
        }
    };
    let (mix_first, mix) = collect(pts, &counts)?;
    // Without avoidance: sum N_i galaxies, z shells as the catalog's, no latitude selection.
    // The network is isotropic, so the count of strip i has expectation
    // sum_j N_j dOmega_i / 4 pi = N_i exactly (N_i ∝ dOmega_i); the realised counts are
    // reported beside N_i.
    let n_total: usize = n_i.iter().sum();
    let seed_n = p.seed ^ 0x6e6f_6176_6f69_6400;
    let counts = multinomial_counts(n_total, &mass, seed_n)?;
    let pts = table.sample_parts(t, &counts, &|_, _| 1.0, None, seed_n, parts)?;
    let (noavoid_first, noavoid) = collect(pts, &counts)?;
    let sample_s = t1.elapsed().as_secs_f64();
    let (Some(mix), Some(noavoid)) = (mix, noavoid) else {
        return Ok(None);
    };
    // the statistics: of the rows gathered here, or reduced over every process's rows
    let alone = crate::sampling::draw::Alone;
    let red: &dyn crate::sampling::draw::Parts = if share.is_some() { parts } else { &alone };
    let mix: Vec<SimGalaxy> = mix.iter().map(|q| SimGalaxy::at(q, obs, p.scale)).collect();
    let noavoid: Vec<SimGalaxy> = noavoid
        .iter()
        .map(|q| SimGalaxy::at(q, obs, p.scale))
        .collect();
    // one draw per row of the catalog without avoidance: a run of rows starting at row g
    // takes the stream advanced by g
    let mut rng = super::stream(p.seed, 0x7261_6469, 0);
    rng.advance(noavoid_first as u128);
    let radio: Vec<usize> = (0..noavoid.len())
        .filter(|_| rng.random::<f64>() < p.p_radio)
        .collect();
    let mut mix_counts = vec![0usize; ns];
    for g in &mix {
        mix_counts[strip_of(g.lat, &be)] += 1;
    }
    let mut noavoid_counts = vec![0usize; ns];
    for g in &noavoid {
        noavoid_counts[strip_of(g.lat, &be)] += 1;
    }
    let sum_counts = |c: Vec<usize>| -> Result<Vec<usize>> {
        let mut v: Vec<u64> = c.iter().map(|&x| x as u64).collect();
        red.sum(&mut v)?;
        Ok(v.into_iter().map(|x| x as usize).collect())
    };
    let mix_counts = sum_counts(mix_counts)?;
    let noavoid_counts = sum_counts(noavoid_counts)?;
    let zs_of = |g: &[SimGalaxy]| g.iter().map(|x| x.z).collect::<Vec<f64>>();
    let radio_z: Vec<f64> = radio.iter().map(|&i| noavoid[i].z).collect();
    let mix_stats = ZStats::of_parts(&zs_of(&mix), red)?;
    let noavoid_stats = ZStats::of_parts(&zs_of(&noavoid), red)?;
    let radio_stats = ZStats::of_parts(&radio_z, red)?;
    Ok(Some((
        AllskyResult {
            params: p.clone(),
            like,
            mix_stats: mix_stats.ok_or_else(|| Error::Input("no galaxies".into()))?,
            noavoid_stats: noavoid_stats.ok_or_else(|| Error::Input("no galaxies".into()))?,
            radio_stats,
            mix,
            noavoid,
            radio,
            latitudes: Latitudes {
                edges: be,
                solid_angle: omega,
                like: f,
                mix: mix_counts,
                noavoid: noavoid_counts,
                n_i,
                m,
                weight,
            },
            law_mass_without_faces: lost,
            face_area: table.total_area(),
            area_s,
            sample_s,
        },
        [mix_first, noavoid_first],
    )))
}
