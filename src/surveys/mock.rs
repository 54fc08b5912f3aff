//! A mock of a real redshift survey: galaxies on the faces of a Poisson-Voronoi network seen
//! through the survey's footprint, with the survey's N(z) and total, and the comparison of the
//! mock's two-point correlation function with the real catalog's.
//!
//! The recipe ([`simulate`]):
//! 1. **Network.** N_s Poisson seeds in a walled cube centred on the observer, half side
//!    r_max + `margin_cells` x D (r_max = c z_max / H0 of the data, D the mean cell diameter),
//!    N_s from [`NetworkPreset::seeds_for_mean_diameter`] (mean cell volume = pi D^3 / 6).
//!    The margin keeps the cells inside the survey away from the walls (walled cells are
//!    truncated, and faces on the walls are never sampled).
//! 2. **Footprint.** An equal-area [`SkyMask`] of the randoms' directions: `mask_rows` bands
//!    equal in sin(Dec) and round(pi x rows) ranges of RA (pixels about square at the equator),
//!    a pixel in when it holds at least `mask_min_randoms` randoms. The default 114 x 358 grid
//!    has pixels of 1.011 deg^2: for the SDSS zcat randoms (about 13 per deg^2 inside the
//!    footprint) an interior pixel is empty with probability e^-13.5 = 1.4e-6, so the mask has
//!    no holes that the randoms do not have, while its edge is 1 deg coarse. Edge pixels (fewer
//!    than half the median randoms of the mask's pixels; [`MockResult::mask_edge_fraction`])
//!    are thinned by their completeness count / median ([`pixel_completeness`]), so that the
//!    mock's sky density follows the randoms' at the edge too. Box axes are equatorial:
//!    longitude = RA, latitude = Dec.
//! 3. **N(z) and total.** The data's redshift range [z_lo, z_hi] is cut into shells of width
//!    about `shell_dz` (default 0.001, the correlation analysis's bins of the randoms' N(z));
//!    the data's counts per shell ([`histogram_mass`]) are the law, and the mock's counts per
//!    shell are a multinomial draw of the data's total with these probabilities.
//! 4. **Empty shells.** The face areas of [`AreaTable`] are per shell over the whole sky; a
//!    point is kept only inside the mask (rejection). A shell whose footprint part holds no face
//!    would make the sampler fail, so a pilot draws `pilot_tries` points on each shell's
//!    all-sky face area: a shell where none falls in the mask is dropped and the law is
//!    renormalised over the others ([`MockResult::law_mass_dropped`] reports the data's
//!    fraction in dropped shells). If the footprint holds a fraction f of a shell's face area,
//!    the shell is dropped by mistake with probability (1 - f)^pilot_tries: below 1.3e-9 for
//!    f >= 0.5 % with the default 4096 tries (the footprint's sky fraction is the typical f).
//! 5. **Inside a shell** the points are uniform on the face area in the mask, thinned by the
//!    weight (r_lo / r)^2 (r_lo the shell's inner distance): the expected density per unit
//!    distance is then flat inside the shell, as for the randoms, whose redshifts are uniform
//!    inside each bin of the data's N(z) (`Radial::Nz`) (shells starting at r = 0 are not
//!    thinned), and by the pixel's completeness.
//! 6. **Thick faces** (optional sigma): each galaxy is moved along its face's normal by a
//!    Gaussian offset (the paper's p(x)); a galaxy moved out of the survey's selection (out of
//!    the mask or of [z_lo, z_hi]) is redrawn from its shell, so the mock keeps the footprint
//!    and its shell counts. Thick faces just outside the footprint do not send galaxies in, so
//!    the density dips within about sigma of the footprint's edge.
//!
//! Output is deterministic for a seed and identical for any thread count (each shell and each
//! redraw round has its own random stream).
//!
//! The comparison ([`compare`]): Landy-Szalay xi(s) of the data and of each mock with the same
//! randoms (the footprint's directions with redshifts from the data's N(z) in the shells' bins,
//! as `voronet correlate` does), jackknife errors over RA slabs of equal randoms, power-law
//! fits, and chi^2 of each mock's xi against the data's.

use super::{DistanceScale, SimGalaxy, ZStats, histogram_mass, mass_on_faces, z_edges};
use crate::correlation::estimators::{Estimator, XiBin};
use crate::correlation::fit::{PowerLaw, fit_power_law};
use crate::correlation::pairs::{Bins, Config, Sample};
use crate::correlation::randoms::Radial;
use crate::correlation::survey::{Measurement, measure, ra_regions};
use crate::error::{Error, Result};
use crate::presets::NetworkPreset;
use crate::sampling::{
    AreaTable, FacePoint, Region, Shell, SkyMask, Thickness, multinomial_counts,
};
use crate::tessellate::{Domain, Options, Tessellation};
use crate::vec3::sub;
use rayon::prelude::*;

/// The paper's mean void diameter, 2700 km/s, in Mpc/h (D = v / 100 km/s/Mpc).
pub const PAPER_CELL_DIAMETER: f64 = 27.0;

/// The largest network built for a mock (seeds): a memory bound (about 2 kB per cell).
pub const MAX_SEEDS: usize = 4_000_000;

/// The largest number of galaxies of one mock.
pub const MAX_GALAXIES: usize = 20_000_000;

/// Redraw rounds allowed for thick-face galaxies leaving the survey's selection.
const MAX_ROUNDS: u64 = 64;

/// Parameters of a survey mock.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MockParams {
    /// Mean cell diameter D (network units, Mpc/h by default): N_s gives a mean cell volume
    /// pi D^3 / 6.
    pub cell_diameter: f64,
    /// Face thickness (Gaussian sigma along the normal), none for thin faces.
    pub thickness: Option<Thickness>,
    /// Target shell width in z (the shells are equal in z over the data's range).
    pub shell_dz: f64,
    /// RNG seed (network, counts, points).
    pub seed: u64,
    /// Rows of the equal-area mask (columns: round(pi x rows)).
    pub mask_rows: usize,
    /// Randoms a pixel must hold to be in the footprint.
    pub mask_min_randoms: usize,
    /// Margin between r_max and the walls, in cell diameters.
    pub margin_cells: f64,
    /// Pilot points per shell for the empty-footprint test.
    pub pilot_tries: usize,
    /// Thin the mask's edge pixels by their completeness ([`pixel_completeness`]), so that
    /// the mock's sky density follows the randoms' at the footprint's edge.
    pub edge_completeness: bool,
    /// Units of the network: r = per_z z (Mpc/h by default).
    pub scale: DistanceScale,
}

impl MockParams {
    /// The defaults: D = 27 Mpc/h (the paper's 2700 km/s), thin faces, shells of dz = 0.001,
    /// a 114 x 358 mask (1.011 deg^2 pixels) with one random per pixel, edge pixels thinned by
    /// their completeness, a margin of 3 cell diameters, 4096 pilot points per shell, Mpc/h
    /// units.
    pub fn new(seed: u64) -> MockParams {
        MockParams {
            cell_diameter: PAPER_CELL_DIAMETER,
            thickness: None,
            shell_dz: 0.001,
            seed,
            mask_rows: 114,
            mask_min_randoms: 1,
            margin_cells: 3.0,
            pilot_tries: 4096,
            edge_completeness: true,
            scale: DistanceScale::MPC_H,
        }
    }

    /// Columns of the mask: round(pi x rows), so pixels are about square at the equator.
    pub fn mask_cols(&self) -> usize {
        ((std::f64::consts::PI * self.mask_rows as f64).round() as usize).max(1)
    }

    fn validate(&self) -> Result<()> {
        if !(self.cell_diameter.is_finite() && self.cell_diameter > 0.0) {
            return Err(Error::param(
                "cell-diameter",
                self.cell_diameter,
                "must be a positive finite length",
            ));
        }
        if !(self.shell_dz.is_finite() && self.shell_dz > 0.0) {
            return Err(Error::param(
                "shell-dz",
                self.shell_dz,
                "must be a positive finite redshift width",
            ));
        }
        if !(self.margin_cells.is_finite() && self.margin_cells >= 0.0) {
            return Err(Error::param(
                "margin",
                self.margin_cells,
                "must be >= 0 cell diameters",
            ));
        }
        if self.pilot_tries == 0 {
            return Err(Error::param("pilot", 0, "need at least one pilot point"));
        }
        if !(self.scale.per_z.is_finite() && self.scale.per_z > 0.0) {
            return Err(Error::param("scale", self.scale.per_z, "must be positive"));
        }
        Ok(())
    }
}

/// The numbers of a mock: the `--json` keys.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MockStats {
    /// Galaxies of the mock.
    pub galaxies: usize,
    pub z_median: f64,
    /// Galaxies of the data with a redshift (z > 0) and their median.
    pub like_galaxies: usize,
    pub like_z_median: f64,
    /// Sky fraction of the footprint mask.
    pub sky_fraction: f64,
}

/// A mock survey.
#[derive(Debug, Clone, serde::Serialize)]
pub struct MockResult {
    pub params: MockParams,
    /// The galaxies, in shell order (relative to the observer; lon = RA, lat = Dec).
    #[serde(skip)]
    pub galaxies: Vec<SimGalaxy>,
    /// The footprint.
    #[serde(skip)]
    pub mask: SkyMask,
    pub stats: MockStats,
    /// Mock statistics of the Tables (z_min, z_pos-max, z_ave, z_max) over [0, z_hi].
    pub z_stats: ZStats,
    /// Shell edges in z and the data's counts per shell.
    pub z_edges: Vec<f64>,
    pub data_counts: Vec<f64>,
    /// The mock's counts per shell (multinomial, after dropping empty shells).
    pub counts: Vec<usize>,
    /// Shells holding data but no face in the footprint (pilot), and the data's fraction there.
    pub dropped_shells: Vec<usize>,
    pub law_mass_dropped: f64,
    /// Pilot points per shell that fell in the mask (of `pilot_tries`).
    pub pilot_hits: Vec<usize>,
    /// Fraction of the mask's pixels holding fewer than half the median randoms of the mask's
    /// pixels: the footprint's edge pixels, where the mask and the randoms differ.
    pub mask_edge_fraction: f64,
    /// Randoms (directions) given and those inside the mask.
    pub footprint_directions: usize,
    /// Network: seeds, half side of the cube about the observer, r range of the shells.
    pub seeds: usize,
    pub half_side: f64,
    pub r_min: f64,
    pub r_max: f64,
    /// Face area (all sky) in the shells and face pieces.
    pub face_area: f64,
    pub pieces: usize,
    /// Redraw rounds used for thick faces (0 for thin faces) and galaxies redrawn.
    pub redraw_rounds: u64,
    pub redrawn: usize,
    /// Timings (s).
    pub tessellate_s: f64,
    pub area_s: f64,
    pub sample_s: f64,
}

/// The footprint of a set of directions (RA, Dec in degrees) as the mask of `params`.
pub fn footprint_mask(directions: &[(f64, f64)], params: &MockParams) -> Result<SkyMask> {
    if directions.is_empty() {
        return Err(Error::Input(
            "empty footprint: no directions (randoms) were given".into(),
        ));
    }
    SkyMask::from_directions(
        params.mask_rows,
        params.mask_cols(),
        directions,
        params.mask_min_randoms,
    )
}

/// The data's valid redshifts (finite, z > 0), or an error naming the problem.
pub fn valid_redshifts(data_z: &[f64]) -> Result<Vec<f64>> {
    let zs: Vec<f64> = data_z
        .iter()
        .copied()
        .filter(|z| z.is_finite() && *z > 0.0)
        .collect();
    if zs.len() < 2 {
        return Err(Error::Input(format!(
            "the data hold {} galaxies with a redshift (z > 0) of {} given: a mock needs the N(z) of at least 2",
            zs.len(),
            data_z.len()
        )));
    }
    Ok(zs)
}

/// The shells of the data: equal in z over [z_lo, z_hi] of the valid redshifts, about
/// `shell_dz` wide. Returns the z edges.
pub(crate) fn data_shells(zs: &[f64], shell_dz: f64) -> Result<Vec<f64>> {
    let lo = zs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = zs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(hi > lo) {
        return Err(Error::Input(format!(
            "all {} redshifts equal {lo}: no N(z) to follow",
            zs.len()
        )));
    }
    let n = ((hi - lo) / shell_dz).round().max(1.0) as usize;
    z_edges(lo, hi, n.min(crate::sampling::MAX_SHELLS))
}

/// The radial law of the randoms: the data's counts per shell, uniform in z inside a shell.
pub(crate) fn randoms_law(z_edges: &[f64], data_counts: &[f64]) -> Radial {
    Radial::Nz {
        edges: z_edges.to_vec(),
        counts: data_counts.to_vec(),
    }
}

/// The walled cube about the origin for a survey reaching `r_max`, with its seeds.
pub(crate) fn network_box(r_max: f64, p: &MockParams) -> Result<(Domain, usize)> {
    let half = r_max + p.margin_cells * p.cell_diameter;
    let n = NetworkPreset::seeds_for_mean_diameter(2.0 * half, 1.0, p.cell_diameter)?;
    if n > MAX_SEEDS {
        return Err(Error::param(
            "cell-diameter",
            p.cell_diameter,
            format!(
                "the network would need {n} seeds in a cube of side {:.1} (more than {MAX_SEEDS}): use a larger cell diameter",
                2.0 * half
            ),
        ));
    }
    Ok((Domain::new([-half; 3], [half; 3], false)?, n))
}

/// The mock: the network is built here (see the module doc). `footprint` holds the randoms'
/// directions (RA, Dec in degrees).
pub fn simulate(
    data_z: &[f64],
    footprint: &[(f64, f64)],
    params: &MockParams,
) -> Result<MockResult> {
    let (zs, mask, domain, seeds) = plan(data_z, footprint, params)?;
    let t0 = std::time::Instant::now();
    let t = Tessellation::new(&domain, &seeds, &Options::default())?;
    let tessellate_s = t0.elapsed().as_secs_f64();
    let mut r = simulate_on(&t, [0.0; 3], &zs, footprint, mask, params)?;
    r.seeds = seeds.len();
    r.tessellate_s = tessellate_s;
    Ok(r)
}

/// The checked inputs of [`simulate`] before the network is built: the valid redshifts, the
/// footprint mask, the walled cube about the observer and its Poisson seeds.
pub(crate) fn plan(
    data_z: &[f64],
    footprint: &[(f64, f64)],
    params: &MockParams,
) -> Result<(Vec<f64>, SkyMask, Domain, Vec<[f64; 3]>)> {
    let (zs, mask, domain, n) = plan_box(data_z, footprint, params)?;
    let seeds = crate::seeds::try_poisson(n, &domain, params.seed)?;
    Ok((zs, mask, domain, seeds))
}

/// [`plan`] without the seeds: the valid redshifts, the footprint mask, the walled cube and
/// its seed count (the seeds are `seeds::try_poisson(n, &domain, params.seed)`; a distributed
/// run generates each rank's range of them).
pub(crate) fn plan_box(
    data_z: &[f64],
    footprint: &[(f64, f64)],
    params: &MockParams,
) -> Result<(Vec<f64>, SkyMask, Domain, usize)> {
    params.validate()?;
    let zs = valid_redshifts(data_z)?;
    let mask = footprint_mask(footprint, params)?;
    let edges_z = data_shells(&zs, params.shell_dz)?;
    let r_max = edges_z[edges_z.len() - 1] * params.scale.per_z;
    let (domain, n) = network_box(r_max, params)?;
    Ok((zs, mask, domain, n))
}

/// The mock on a given network with the observer at `observer` (box axes equatorial), for
/// the valid redshifts `zs` and a footprint `mask` made from `footprint`.
pub(crate) fn simulate_on(
    t: &Tessellation,
    observer: [f64; 3],
    data_z: &[f64],
    footprint: &[(f64, f64)],
    mask: SkyMask,
    params: &MockParams,
) -> Result<MockResult> {
    let alone = crate::sampling::draw::Alone;
    simulate_on_parts(
        t,
        t.cells.len(),
        observer,
        data_z,
        footprint,
        mask,
        params,
        &alone,
    )?
    .ok_or_else(|| Error::Internal("one process gathers its own points".into()))
}

/// [`simulate_on`] on the faces `t` this process holds of a network of `seeds` seeds: the
/// first process gets the result, the others `None` (collective under distributed parts:
/// the pilot's hits and the redraw rounds' kept counts are summed over the processes, and
/// each round's kept points gathered in the one-process order).
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_on_parts(
    t: &Tessellation,
    seeds: usize,
    observer: [f64; 3],
    data_z: &[f64],
    footprint: &[(f64, f64)],
    mask: SkyMask,
    params: &MockParams,
    parts: &dyn crate::sampling::draw::Parts,
) -> Result<Option<MockResult>> {
    Ok(simulate_core(
        t, seeds, observer, data_z, footprint, mask, params, parts, None,
    )?
    .map(|x| x.0))
}

/// [`simulate_on_parts`] with the catalog left in parts (`simulate survey --per-rank`):
/// `share` gives each process its run of catalog rows from its own kept points (of every
/// redraw round) and the shell counts (collective). Every process gets the result of its rows
/// (`galaxies` holds its rows only; the statistics are those of the whole catalog, identical
/// to one process) and its first row. Collective.
#[cfg(feature = "mpi")]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_share(
    t: &Tessellation,
    seeds: usize,
    observer: [f64; 3],
    data_z: &[f64],
    footprint: &[(f64, f64)],
    mask: SkyMask,
    params: &MockParams,
    parts: &dyn crate::sampling::draw::Parts,
    share: &super::twodf::ShareFn<'_>,
) -> Result<(MockResult, usize)> {
    simulate_core(
        t,
        seeds,
        observer,
        data_z,
        footprint,
        mask,
        params,
        parts,
        Some(share),
    )?
    .ok_or_else(|| Error::Internal("a per-rank run returns on every process".into()))
}

/// The bits of a sample tag's round field that hold the sampler's own round; the redraw
/// round sits above them, so that one sort by tag orders a shell's rows by redraw round,
/// then as within one round (the one-process catalog order).
const SAMPLER_ROUND_BITS: u32 = 26;

#[allow(clippy::too_many_arguments)]
fn simulate_core(
    t: &Tessellation,
    seeds: usize,
    observer: [f64; 3],
    data_z: &[f64],
    footprint: &[(f64, f64)],
    mask: SkyMask,
    params: &MockParams,
    parts: &dyn crate::sampling::draw::Parts,
    share: Option<&super::twodf::ShareFn<'_>>,
) -> Result<Option<(MockResult, usize)>> {
    params.validate()?;
    let zs = valid_redshifts(data_z)?;
    let per_z = params.scale.per_z;
    let edges_z = data_shells(&zs, params.shell_dz)?;
    let edges: Vec<f64> = edges_z.iter().map(|z| z * per_z).collect();
    let (z_lo, z_hi) = (edges_z[0], edges_z[edges_z.len() - 1]);
    let data_counts = histogram_mass(&zs, &edges_z);
    let shell = Shell {
        observer,
        r_min: edges[0],
        r_max: edges[edges.len() - 1],
    };
    let t0 = std::time::Instant::now();
    let table = AreaTable::build(t, Region::Sky { shell, mask: None }, &edges, seeds, parts)?;
    let area_s = t0.elapsed().as_secs_f64();
    if table.total_area() <= 0.0 {
        return Err(Error::Input(format!(
            "no face of the network lies between z = {z_lo} and z = {z_hi}"
        )));
    }
    let (mass, _) = mass_on_faces(&data_counts, &table.shell_area);
    // Pilot: uniform points on each shell's all-sky face area; shells where none falls in
    // the mask hold no face in the footprint (with the false-empty probability of the doc).
    let t1 = std::time::Instant::now();
    let pilot_counts: Vec<usize> = mass
        .iter()
        .map(|&m| if m > 0.0 { params.pilot_tries } else { 0 })
        .collect();
    let pilot = table.sample_parts(
        t,
        &pilot_counts,
        &|_, _| 1.0,
        None,
        params.seed ^ 0x7069_6c6f_7400_0000,
        parts,
    )?;
    let mut hits = vec![0u64; edges.len() - 1];
    for (_, p) in &pilot {
        if mask.contains(sub(p.pos, observer)) {
            hits[p.shell as usize] += 1;
        }
    }
    drop(pilot);
    parts.sum(&mut hits)?;
    let pilot_hits: Vec<usize> = hits.iter().map(|&h| h as usize).collect();
    let mut dropped_shells = Vec::new();
    let kept: Vec<f64> = (0..mass.len())
        .map(|k| {
            if data_counts[k] > 0.0 && pilot_hits[k] == 0 {
                dropped_shells.push(k);
                0.0
            } else {
                mass[k]
            }
        })
        .collect();
    let total: f64 = data_counts.iter().sum();
    let law_mass_dropped = 1.0 - kept.iter().sum::<f64>() / total;
    if kept.iter().sum::<f64>() <= 0.0 {
        return Err(Error::Input(format!(
            "no face of the network lies in the footprint between z = {z_lo} and z = {z_hi}"
        )));
    }
    if zs.len() > MAX_GALAXIES {
        return Err(Error::param(
            "galaxies",
            zs.len(),
            format!("a mock holds at most {MAX_GALAXIES} galaxies"),
        ));
    }
    let counts = multinomial_counts(zs.len(), &kept, params.seed)?;
    let table = AreaTable {
        region: Region::Sky {
            shell,
            mask: Some(mask.clone()),
        },
        ..table
    };
    let comp = pixel_completeness(&mask, footprint);
    let weight = |p: [f64; 3], k: usize| -> f64 {
        let c = if params.edge_completeness {
            comp.completeness[mask.pixel(p)]
        } else {
            1.0
        };
        let a = edges[k];
        if a <= 0.0 {
            return c;
        }
        let r2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        c * (a * a / r2).min(1.0)
    };
    // Redraw rounds: galaxies moved out of the selection by the thickness are redrawn from
    // their shell with the round's own streams.
    // `have[k]`: the points of shell k kept so far by every process; `per_shell` holds them
    // on the first process (each round's gathered in the one-process order).
    let mut per_shell: Vec<Vec<FacePoint>> = vec![Vec::new(); counts.len()];
    let mut have = vec![0u64; counts.len()];
    let mut first = false;
    // with `share`: this process's kept points of every round, tagged by round
    let mut mine: Vec<(crate::sampling::Tag, FacePoint)> = Vec::new();
    let mut want = counts.clone();
    let (mut rounds, mut redrawn) = (0u64, 0usize);
    let in_selection = |p: &FacePoint| -> bool {
        let x = sub(p.pos, observer);
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        mask.contains(x) && r >= z_lo * per_z && r <= z_hi * per_z
    };
    loop {
        let seed = if rounds == 0 {
            params.seed
        } else {
            params.seed ^ (0x7265_6472_6177_0000 + rounds)
        };
        let mut pts = table.sample_parts(t, &want, &weight, params.thickness, seed, parts)?;
        pts.retain(|(_, p)| params.thickness.is_none() || in_selection(p));
        let mut now = vec![0u64; counts.len()];
        for (_, p) in &pts {
            now[p.shell as usize] += 1;
        }
        parts.sum(&mut now)?;
        if share.is_some() {
            // kept here, tagged with the redraw round, until the rows are dealt at the end
            for ((shell, round, key, j), p) in pts {
                if round >> SAMPLER_ROUND_BITS != 0 {
                    return Err(Error::Internal(format!(
                        "sampler round {round} above 2^{SAMPLER_ROUND_BITS}"
                    )));
                }
                let tagged = (rounds as u32) << SAMPLER_ROUND_BITS | round;
                mine.push(((shell, tagged, key, j), p));
            }
        } else if let Some(pts) = parts.gather(pts)? {
            first = true;
            for p in pts {
                per_shell[p.shell as usize].push(p);
            }
        }
        let mut short = 0usize;
        for k in 0..want.len() {
            have[k] += now[k];
            want[k] = counts[k] - have[k] as usize;
            short += want[k];
        }
        if short == 0 {
            break;
        }
        redrawn += short;
        rounds += 1;
        if rounds >= MAX_ROUNDS {
            return Err(Error::Input(format!(
                "{short} thick-face galaxies still outside the footprint after {MAX_ROUNDS} redraws: the thickness is too large for the footprint"
            )));
        }
    }
    let sample_s = t1.elapsed().as_secs_f64();
    let mut pieces = [table.pieces.len() as u64];
    parts.sum(&mut pieces)?;
    // the rows: gathered on the first process (the others are done), or dealt in runs of
    // rows to every process
    let (first_row, rows, red): (usize, Vec<FacePoint>, &dyn crate::sampling::draw::Parts) =
        match share {
            Some(f) => {
                let (first_row, rows) = f(mine, &counts)?;
                (first_row, rows, parts)
            }
            None if first => (
                0,
                per_shell.into_iter().flatten().collect(),
                &crate::sampling::draw::Alone,
            ),
            None => return Ok(None),
        };
    let galaxies: Vec<SimGalaxy> = rows
        .iter()
        .map(|q| SimGalaxy::at(q, observer, params.scale))
        .collect();
    drop(rows);
    let mz: Vec<f64> = galaxies.iter().map(|g| g.z).collect();
    let z_stats = ZStats::of_parts(&mz, red)?.ok_or_else(|| Error::Input("no galaxies".into()))?;
    let like = ZStats::of(&zs).ok_or_else(|| Error::Input("no redshifts".into()))?;
    let mask_edge_fraction = comp.edge_fraction;
    let footprint_inside = comp.inside;
    let face_area = table.total_area();
    let pieces = pieces[0] as usize;
    Ok(Some((
        MockResult {
            params: params.clone(),
            stats: MockStats {
                galaxies: counts.iter().sum(),
                z_median: z_stats.z_median,
                like_galaxies: zs.len(),
                like_z_median: like.z_median,
                sky_fraction: mask.sky_fraction(),
            },
            galaxies,
            z_stats,
            z_edges: edges_z,
            data_counts,
            counts,
            dropped_shells,
            law_mass_dropped,
            pilot_hits,
            mask_edge_fraction,
            footprint_directions: footprint_inside,
            mask,
            seeds,
            half_side: (0..3)
                .map(|c| (observer[c] - t.domain.lo[c]).min(t.domain.hi[c] - observer[c]))
                .fold(f64::INFINITY, f64::min),
            r_min: edges[0],
            r_max: edges[edges.len() - 1],
            face_area,
            pieces,
            redraw_rounds: rounds,
            redrawn,
            tessellate_s: 0.0,
            area_s,
            sample_s,
        },
        first_row,
    )))
}

/// The randoms' coverage of the mask's pixels.
#[derive(Debug, Clone)]
pub struct Completeness {
    /// Per pixel: 0 outside the mask; inside, 1, or count / median for an edge pixel.
    pub completeness: Vec<f64>,
    /// Median randoms of the mask's pixels.
    pub median: f64,
    /// Fraction of the mask's pixels that are edge pixels.
    pub edge_fraction: f64,
    /// Directions inside the mask.
    pub inside: usize,
}

/// The completeness of the mask's pixels from the randoms: an edge pixel (fewer than half the
/// median count of the mask's pixels: the footprint covers part of it) has completeness
/// count / median, the others 1. Interior pixels are left at 1, since their counts differ from
/// the median by Poisson noise alone (about 27 % for 13 randoms), which thinning would imprint
/// on the mock as spurious angular structure.
pub(crate) fn pixel_completeness(mask: &SkyMask, footprint: &[(f64, f64)]) -> Completeness {
    let mut pix = vec![0usize; mask.pixels.len()];
    for &(lo, la) in footprint {
        if lo.is_finite() && la.is_finite() {
            pix[mask.pixel_lon_lat(lo, la)] += 1;
        }
    }
    let mut inside: Vec<usize> = (0..pix.len())
        .filter(|&i| mask.pixels[i])
        .map(|i| pix[i])
        .collect();
    inside.sort_unstable();
    let median = inside.get(inside.len() / 2).copied().unwrap_or(0).max(1) as f64;
    let mut edge = 0usize;
    let completeness = (0..pix.len())
        .map(|i| {
            if !mask.pixels[i] {
                0.0
            } else if (pix[i] as f64) < 0.5 * median {
                edge += 1;
                pix[i] as f64 / median
            } else {
                1.0
            }
        })
        .collect();
    Completeness {
        completeness,
        median,
        edge_fraction: edge as f64 / inside.len().max(1) as f64,
        inside: inside.iter().sum(),
    }
}

// ---------------------------------------------------------------------------------------------
// The comparison with the data.

/// Settings of the xi comparison.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct XiConfig {
    /// Logarithmic bins of s (Mpc/h).
    pub rmin: f64,
    pub rmax: f64,
    pub nbins: usize,
    /// Jackknife regions (RA slabs of equal randoms).
    pub jackknife: usize,
    /// Power-law fit range (bin centres).
    pub fit_min: f64,
    pub fit_max: f64,
    /// Chi^2 range (bin centres).
    pub chi2_min: f64,
    pub chi2_max: f64,
}

impl Default for XiConfig {
    /// 20 log bins over 1-100 Mpc/h (0.1 dex), 20 jackknife regions, power law fitted over
    /// 1-10 Mpc/h, chi^2 over 1-50 Mpc/h.
    fn default() -> Self {
        XiConfig {
            rmin: 1.0,
            rmax: 100.0,
            nbins: 20,
            jackknife: 20,
            fit_min: 1.0,
            fit_max: 10.0,
            chi2_min: 1.0,
            chi2_max: 50.0,
        }
    }
}

/// Chi^2 of a mock's xi against the data's over a range of s.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Chi2 {
    /// sum (xi_mock - xi_data)^2 / err_data^2 (the data's jackknife errors).
    pub chi2: f64,
    /// The same with both samples' jackknife errors in quadrature.
    pub chi2_both: f64,
    /// Bins used.
    pub bins: usize,
}

/// sum over bins with chi2_min <= s <= chi2_max of ((xi_m - xi_d) / err)^2, err the data's
/// error (jackknife when available), and with the mock's error added in quadrature.
pub fn chi2(mock: &[XiBin], data: &[XiBin], smin: f64, smax: f64) -> Result<Chi2> {
    if mock.len() != data.len() {
        return Err(Error::param(
            "bins",
            mock.len(),
            format!("the mock's bins must be the data's ({})", data.len()),
        ));
    }
    let (mut c, mut cb, mut n) = (0.0, 0.0, 0usize);
    for (m, d) in mock.iter().zip(data) {
        if d.r < smin || d.r > smax {
            continue;
        }
        let e = d.err();
        if !(e > 0.0 && e.is_finite() && m.xi.is_finite() && d.xi.is_finite()) {
            continue;
        }
        let diff = m.xi - d.xi;
        c += (diff / e).powi(2);
        let em = m.err();
        let eb = (e * e + if em.is_finite() { em * em } else { 0.0 }).sqrt();
        cb += (diff / eb).powi(2);
        n += 1;
    }
    if n == 0 {
        return Err(Error::Input(format!(
            "no bin with a finite xi and error between s = {smin} and {smax}"
        )));
    }
    Ok(Chi2 {
        chi2: c,
        chi2_both: cb,
        bins: n,
    })
}

/// The randoms of a comparison: positions (Mpc/h for the default scale), RA, and their count.
#[derive(Debug, Clone)]
pub struct Randoms {
    pub pos: Vec<[f64; 3]>,
    pub ra: Vec<f64>,
}

impl Randoms {
    /// The footprint's directions at redshifts drawn from `law` (as `voronet correlate`).
    pub fn new(directions: &[(f64, f64)], law: &Radial, per_z: f64, seed: u64) -> Result<Self> {
        let zs = law.sample(directions.len(), seed)?;
        let pts: Vec<(f64, f64, f64)> = directions
            .iter()
            .zip(&zs)
            .map(|(&(ra, dec), &z)| (ra, dec, z))
            .collect();
        Ok(Randoms {
            pos: crate::correlation::randoms::to_cartesian(&pts, per_z),
            ra: directions.iter().map(|d| d.0).collect(),
        })
    }
}

/// Landy-Szalay xi of points (positions, RA, optional weights) with the randoms, jackknife
/// over `cfg.jackknife` RA slabs of equal randoms.
pub(crate) fn xi_of(
    pos: &[[f64; 3]],
    ra: &[f64],
    weights: Option<&[f64]>,
    randoms: &Randoms,
    cfg: &XiConfig,
) -> Result<Measurement> {
    let bins = Bins::log(cfg.rmin, cfg.rmax, cfg.nbins)?;
    let (ld, lr) = ra_regions(ra, &randoms.ra, cfg.jackknife)?;
    let ds = Sample {
        pos,
        weights,
        regions: Some(&ld),
    };
    let rs = Sample {
        pos: &randoms.pos,
        weights: None,
        regions: Some(&lr),
    };
    measure(
        Estimator::LandySzalay,
        &ds,
        Some(&rs),
        &bins,
        &Config::default(),
    )
}

/// One sample of the comparison.
#[derive(Debug, Clone, serde::Serialize)]
pub struct XiRow {
    pub label: String,
    /// The mock's cell diameter and sigma (None for the data; sigma None for thin faces).
    pub cell_diameter: Option<f64>,
    pub sigma: Option<f64>,
    pub galaxies: usize,
    pub bins: Vec<XiBin>,
    pub fit: Option<PowerLaw>,
    /// Against the data (None for the data itself).
    pub chi2: Option<Chi2>,
    /// Seconds: mock simulation (network included) and pair counts.
    pub simulate_s: f64,
    pub count_s: f64,
    /// The mock's numbers (None for the data and the null sample).
    pub mock: Option<MockStats>,
    pub law_mass_dropped: Option<f64>,
    /// The mock's seconds: tessellation, area table, sampling (pilot included).
    pub stages_s: Option<[f64; 3]>,
}

/// The comparison: the data first, then one row per mock.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Comparison {
    pub cfg: XiConfig,
    pub randoms: usize,
    pub rows: Vec<XiRow>,
}

/// The data's points for the comparison.
#[derive(Debug, Clone)]
pub struct DataPoints<'a> {
    pub pos: &'a [[f64; 3]],
    pub ra: &'a [f64],
    pub z: &'a [f64],
    pub weights: Option<&'a [f64]>,
}

/// xi of the data and of a mock for each (cell diameter, sigma) of `models` (the other
/// parameters from `base`, the seed `base.seed + k` for mock k), with the same randoms: the
/// footprint's directions with the data's N(z) in the mock's shells. A mock of `prebuilt`
/// with the same cell diameter and sigma is used instead of simulating that model again.
pub fn compare(
    data: &DataPoints,
    footprint: &[(f64, f64)],
    models: &[(f64, Option<f64>)],
    base: &MockParams,
    cfg: &XiConfig,
    prebuilt: &[&MockResult],
    with_null: bool,
    mut progress: impl FnMut(&str),
) -> Result<Comparison> {
    let zs = valid_redshifts(data.z)?;
    let edges = data_shells(&zs, base.shell_dz)?;
    let law = randoms_law(&edges, &histogram_mass(&zs, &edges));
    let randoms = Randoms::new(
        footprint,
        &law,
        base.scale.per_z,
        base.seed ^ 0x72_616e_646f_6d73,
    )?;
    progress("xi of the data");
    let m = xi_of(data.pos, data.ra, data.weights, &randoms, cfg)?;
    let fit = fit_power_law(&m.bins, cfg.fit_min, cfg.fit_max).ok();
    let mut rows = vec![XiRow {
        label: "data".into(),
        cell_diameter: None,
        sigma: None,
        galaxies: data.pos.len(),
        fit,
        chi2: None,
        simulate_s: 0.0,
        count_s: m.elapsed_s,
        mock: None,
        law_mass_dropped: None,
        stages_s: None,
        bins: m.bins,
    }];
    for (k, &(d, s)) in models.iter().enumerate() {
        let label = mock_label(d, s);
        progress(&format!("mock {label}"));
        let p = MockParams {
            cell_diameter: d,
            thickness: s.map(Thickness::new).transpose()?,
            seed: base.seed.wrapping_add(k as u64),
            ..base.clone()
        };
        let t0 = std::time::Instant::now();
        let same = |m: &&&MockResult| {
            m.params.cell_diameter == d && m.params.thickness.map(|t| t.sigma) == s
        };
        let owned;
        let mock: &MockResult = match prebuilt.iter().find(same) {
            Some(m) => m,
            None => {
                owned = simulate(data.z, footprint, &p)?;
                &owned
            }
        };
        let simulate_s = if prebuilt.iter().any(|m| same(&m)) {
            mock.tessellate_s + mock.area_s + mock.sample_s
        } else {
            t0.elapsed().as_secs_f64()
        };
        let pos: Vec<[f64; 3]> = mock.galaxies.iter().map(|g| g.pos).collect();
        let ra: Vec<f64> = mock.galaxies.iter().map(|g| g.lon).collect();
        progress(&format!("xi of mock {label}"));
        let mm = xi_of(&pos, &ra, None, &randoms, cfg)?;
        let fit = fit_power_law(&mm.bins, cfg.fit_min, cfg.fit_max).ok();
        let c = chi2(&mm.bins, &rows[0].bins, cfg.chi2_min, cfg.chi2_max)?;
        rows.push(XiRow {
            label,
            cell_diameter: Some(d),
            sigma: s,
            galaxies: pos.len(),
            fit,
            chi2: Some(c),
            simulate_s,
            count_s: mm.elapsed_s,
            mock: Some(mock.stats),
            law_mass_dropped: Some(mock.law_mass_dropped),
            stages_s: Some([mock.tessellate_s, mock.area_s, mock.sample_s]),
            bins: mm.bins,
        });
    }
    if with_null {
        // The null sample: as many points uniform in the mask (no network), redshifts from the
        // data's N(z). Its xi against the randoms measures what the mask's 1-degree edge and the
        // in-shell radial law contribute on their own.
        progress("xi of the null sample");
        let mask = footprint_mask(footprint, base)?;
        let comp = pixel_completeness(&mask, footprint);
        let (pos, ra) = uniform_in_mask(
            &mask,
            base.edge_completeness
                .then_some(comp.completeness.as_slice()),
            zs.len(),
            &law,
            base.scale.per_z,
            base.seed ^ 0x6e75_6c6c,
        )?;
        let mm = xi_of(&pos, &ra, None, &randoms, cfg)?;
        let c = chi2(&mm.bins, &rows[0].bins, cfg.chi2_min, cfg.chi2_max)?;
        rows.push(XiRow {
            label: NULL_LABEL.into(),
            cell_diameter: None,
            sigma: None,
            galaxies: pos.len(),
            // Its xi is noise about 0: no power law to fit.
            fit: None,
            chi2: Some(c),
            simulate_s: 0.0,
            count_s: mm.elapsed_s,
            mock: None,
            law_mass_dropped: None,
            stages_s: None,
            bins: mm.bins,
        });
    }
    Ok(Comparison {
        cfg: *cfg,
        randoms: randoms.pos.len(),
        rows,
    })
}

/// Label of the null sample of [`compare`].
pub const NULL_LABEL: &str = "null: uniform in the mask, no network";

/// `n` points uniform in the mask's pixels (uniform on the sphere inside the mask; a pixel kept
/// with probability `completeness[pixel]` when given), with
/// redshifts from `law`, at D = per_z z: positions and RA. Deterministic for a seed.
pub(crate) fn uniform_in_mask(
    mask: &SkyMask,
    completeness: Option<&[f64]>,
    n: usize,
    law: &Radial,
    per_z: f64,
    seed: u64,
) -> Result<(Vec<[f64; 3]>, Vec<f64>)> {
    use rand::Rng;
    let inside: Vec<usize> = (0..mask.pixels.len()).filter(|&i| mask.pixels[i]).collect();
    if inside.is_empty() {
        return Err(Error::Input(
            "empty footprint: the mask has no pixel".into(),
        ));
    }
    let zs = law.sample(n, seed)?;
    let mut rng = super::stream(seed, 0x6d61_736b, 0);
    let (rows, cols) = (mask.rows as f64, mask.cols as f64);
    let mut pts = Vec::with_capacity(n);
    for &z in &zs {
        let p = loop {
            let p = inside[rng.random_range(0..inside.len())];
            if completeness.is_none_or(|c| c[p] >= 1.0 || rng.random::<f64>() < c[p]) {
                break p;
            }
        };
        let (row, col) = ((p / mask.cols) as f64, (p % mask.cols) as f64);
        let s = -1.0 + 2.0 * (row + rng.random::<f64>()) / rows;
        let ra = 360.0 * (col + rng.random::<f64>()) / cols;
        pts.push((ra, s.clamp(-1.0, 1.0).asin().to_degrees(), z));
    }
    let ra = pts.iter().map(|p| p.0).collect();
    Ok((crate::correlation::randoms::to_cartesian(&pts, per_z), ra))
}

/// "D = 27, thin" / "D = 27, sigma = 2" (Mpc/h).
pub(crate) fn mock_label(d: f64, sigma: Option<f64>) -> String {
    match sigma {
        Some(s) => format!("mock D = {d} Mpc/h, sigma = {s} Mpc/h"),
        None => format!("mock D = {d} Mpc/h, thin faces"),
    }
}

/// Mock galaxies as (positions, RA) for a pair count.
pub fn positions(g: &[SimGalaxy]) -> (Vec<[f64; 3]>, Vec<f64>) {
    g.par_iter().map(|g| (g.pos, g.lon)).unzip()
}
