//! The paper's local correlation analysis on thick faces (section "The correlation function
//! for galaxies", eq. `gaussian`): galaxies are placed with probability
//! p(x) ~ exp(-x^2 / (2 sigma^2)) of the distance x to the nearest Voronoi face (the one
//! profile, [`crate::sampling::Thickness`], shared with the face sampler).
//!
//! Two samplers: [`Method::Exact`] uses the exact distance from each candidate point to the
//! nearest face polygon of its cell (rejection sampling, our method); [`Method::Grid`] follows
//! the paper's P(i,j,k) stored on a `pixels^3` grid, here evaluated with the exact distance at
//! the grid points (not a lattice labelling), galaxies drawn voxel by voxel with probability
//! proportional to P and placed uniformly inside the voxel.

use super::estimators::{Estimator, Normalised, Totals, XiBin, xi};
use super::fit::{PowerLaw, fit_power_law};
use super::pairs::{Bins, Config, Sample, Workspace};
use super::randoms::uniform_box;
use crate::error::{Error, Result};
use crate::presets::NetworkPreset;
use crate::rng::stream as rng;
use crate::sampling::Thickness;
use crate::tessellate::Neighbor;
use rand::Rng;
use rayon::prelude::*;

pub use crate::sampling::thick_faces::{FaceNetwork, closest_point_on_polygon, local_network};

/// How galaxies are placed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Method {
    /// Exact distance to the nearest face polygon, rejection sampling.
    Exact,
    /// The grid P(i,j,k) with `pixels` points per side, exact distance at the grid points.
    Grid { pixels: usize },
    /// The paper's P(i,j,k): the lattice method labels the `pixels^3` grid by nearest seed,
    /// and P uses the distance from each grid point to the nearest face pixel.
    Pixels { pixels: usize },
}

/// Parameters of the local analysis.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LocalParams {
    pub preset: NetworkPreset,
    /// Thickness sigma (Mpc) of eq. `gaussian`.
    pub sigma: f64,
    pub method: Method,
    /// Side of the cube (centred on the face point nearest the centre) holding the galaxies.
    pub sub_side: f64,
    /// Galaxies in that cube.
    pub galaxies: usize,
    /// Randoms per galaxy (the paper: 1, a Poisson sample of equal size).
    pub randoms_per_galaxy: usize,
    /// Bins of r (Mpc) and the power-law fit range.
    pub rmax: f64,
    pub nbins: usize,
    pub fit_min: f64,
    pub fit_max: f64,
    pub seed: u64,
}

impl LocalParams {
    /// The paper's run: 12 seeds, side 96.24 Mpc, amplify 1.2, sigma 0.8 Mpc, pixels 60,
    /// xi over 0-16 Mpc in 1 Mpc bins, fitted over bin centres 1-16 Mpc (the first bin, below
    /// ~sigma, is flattened by the face thickness).
    pub fn paper(method: Method, seed: u64) -> LocalParams {
        LocalParams {
            preset: NetworkPreset::LOCAL_CORRELATION,
            sigma: 0.8,
            method,
            sub_side: 48.12,
            galaxies: 20_000,
            randoms_per_galaxy: 1,
            rmax: 16.0,
            nbins: 16,
            fit_min: 1.0,
            fit_max: 16.0,
            seed,
        }
    }
}

/// Result of the local analysis.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LocalResult {
    /// Face point nearest the centre of the box (the sub-cube's centre) and its distance.
    pub centre: [f64; 3],
    pub centre_distance: f64,
    pub faces: usize,
    pub galaxies: Vec<[f64; 3]>,
    pub bins: Vec<XiBin>,
    pub fit: Option<PowerLaw>,
    /// Acceptance of the rejection sampler (exact method).
    pub acceptance: f64,
}

/// P(i,j,k) = exp(-x^2/(2 sigma^2)) on the `pixels^3` grid over [lo, hi]^3 (spacing
/// (hi-lo)/(pixels-1)), x the exact distance from the grid point to the nearest face; index
/// (i * pixels + j) * pixels + k.
pub fn probability_grid(
    net: &FaceNetwork,
    lo: f64,
    hi: f64,
    pixels: usize,
    sigma: f64,
) -> Result<Vec<f64>> {
    let th = Thickness::new(sigma)?;
    on_grid(lo, hi, pixels, |_, p| {
        net.nearest_face(p).map_or(0.0, |(x, _)| th.weight(x))
    })
}

/// `f([i, j, k], point)` at every point of the `pixels^3` grid over [lo, hi]^3 (spacing
/// (hi-lo)/(pixels-1)), in the layout of [`probability_grid`]: index (i * pixels + j) * pixels
/// + k, i along x. Computed in parallel, in index order.
fn on_grid(
    lo: f64,
    hi: f64,
    pixels: usize,
    f: impl Fn([usize; 3], [f64; 3]) -> f64 + Sync,
) -> Result<Vec<f64>> {
    if pixels < 2 {
        return Err(Error::param("pixels", pixels, "must be at least 2"));
    }
    let delta = (hi - lo) / (pixels - 1) as f64;
    Ok((0..pixels * pixels * pixels)
        .into_par_iter()
        .map(|n| {
            let ijk = [n / (pixels * pixels), (n / pixels) % pixels, n % pixels];
            f(ijk, ijk.map(|i| lo + i as f64 * delta))
        })
        .collect())
}

/// The paper's P(i,j,k) ("in each lattice point we search for the nearest element belonging
/// to a Voronoi face"): the `pixels^3` lattice over [lo, hi]^3 is labelled by nearest seed
/// (`lattice::NearestSeed`, exact ties), face pixels are the points with a 6-neighbour of
/// another label (`lattice::face_pixels`; walls are no faces), and
/// P = exp(-d^2 / (2 sigma^2)) with d the distance to the nearest face pixel (0 on one). Same
/// index layout as [`probability_grid`]; all zero when there is no face pixel.
pub fn probability_grid_pixels(
    seeds: &[[f64; 3]],
    lo: f64,
    hi: f64,
    pixels: usize,
    sigma: f64,
) -> Result<Vec<f64>> {
    use crate::lattice::{Lattice, NearestSeed, face_pixels, label_all};
    use kiddo::{ImmutableKdTree, SquaredEuclidean};
    if pixels < 2 {
        return Err(Error::param("pixels", pixels, "must be at least 2"));
    }
    let lat = Lattice::new(pixels, [lo; 3], hi - lo)?;
    let ns = NearestSeed::new(seeds, lat)?;
    let (labels, _ties) = label_all(&ns);
    let (p, plane) = (pixels, pixels * pixels);
    let mut face = vec![false; plane * p];
    for (k, out) in face.chunks_mut(plane).enumerate() {
        let at = |k: usize| &labels[k * plane..(k + 1) * plane];
        let below = (k > 0).then(|| at(k - 1));
        let above = (k + 1 < p).then(|| at(k + 1));
        face_pixels(p, below, at(k), above, out);
    }
    let pts: Vec<[f64; 3]> = face
        .iter()
        .enumerate()
        .filter(|(_, f)| **f)
        .map(|(n, _)| lat.point(n % p, (n / p) % p, n / plane))
        .collect();
    if pts.is_empty() {
        return Ok(vec![0.0; plane * p]);
    }
    let tree: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(&pts)
        .map_err(|e| Error::Internal(format!("building the kd-tree of face pixels: {e:?}")))?;
    let one = std::num::NonZero::new(1).expect("1 is non-zero");
    let th = Thickness::new(sigma)?;
    on_grid(lo, hi, pixels, |[i, j, k], x| {
        if face[(k * p + j) * p + i] {
            return 1.0;
        }
        let d2 = tree
            .query(&x)
            .nearest_n::<SquaredEuclidean<f64>>(one)
            .execute()[0]
            .distance;
        th.weight_sq(d2)
    })
}

fn check(p: &LocalParams) -> Result<()> {
    p.preset.validate()?;
    if !(p.sigma.is_finite() && p.sigma > 0.0) {
        return Err(Error::param("sigma", p.sigma, "must be positive"));
    }
    if !(p.sub_side > 0.0 && p.sub_side <= p.preset.side) {
        return Err(Error::param("sub_side", p.sub_side, "must be in (0, side]"));
    }
    if p.galaxies < 2 || p.randoms_per_galaxy == 0 {
        return Err(Error::param(
            "galaxies",
            p.galaxies,
            "need >= 2 galaxies and >= 1 random per galaxy",
        ));
    }
    Ok(())
}

/// Runs the local analysis: network, face point nearest the centre, galaxies on thick faces
/// in the sub-cube around it, natural estimator against a uniform random sample in the same
/// cube, Poisson errors, power-law fit.
pub fn local_analysis(p: &LocalParams) -> Result<LocalResult> {
    check(p)?;
    crate::limits::units("galaxies", p.galaxies, crate::limits::BYTES_PER_POINT)?;
    let (seeds, t, net) = local_network(&p.preset, p.seed)?;
    let faces = t
        .faces
        .iter()
        .filter(|f| matches!(f.neighbor(), Neighbor::Cell(_)))
        .count();
    let (centre_distance, centre) = net
        .nearest_face([0.0; 3])
        .ok_or_else(|| Error::param("seeds", p.preset.seeds, "a single cell has no faces"))?;
    // Sub-cube around the face point, kept inside the analysis cube.
    let half = 0.5 * p.preset.side;
    let hs = 0.5 * p.sub_side;
    let c: [f64; 3] = centre.map(|x| x.clamp(-half + hs, half - hs));
    let lo = c.map(|x| x - hs);
    let hi = c.map(|x| x + hs);
    let th = Thickness::new(p.sigma)?;
    let mut r = rng(p.seed, 10);
    let mut galaxies = Vec::with_capacity(p.galaxies);
    let mut tries = 0u64;
    match p.method {
        Method::Exact => {
            while galaxies.len() < p.galaxies {
                let q = [0, 1, 2].map(|d| lo[d] + (hi[d] - lo[d]) * r.random::<f64>());
                tries += 1;
                let x = net.nearest_face(q).map_or(f64::INFINITY, |(x, _)| x);
                if r.random::<f64>() < th.weight(x) {
                    galaxies.push(q);
                }
                if tries > 1000 * p.galaxies as u64 {
                    return Err(Error::param("sigma", p.sigma, "acceptance below 1e-3"));
                }
            }
        }
        Method::Grid { pixels } | Method::Pixels { pixels } => {
            let grid = match p.method {
                Method::Grid { .. } => probability_grid(&net, -half, half, pixels, p.sigma)?,
                _ => probability_grid_pixels(&seeds, -half, half, pixels, p.sigma)?,
            };
            let delta = p.preset.side / (pixels - 1) as f64;
            // Voxels (centred on grid points) whose centre lies in the sub-cube.
            let mut cdf = Vec::new();
            let mut idx = Vec::new();
            let mut acc = 0.0;
            for (n, &pr) in grid.iter().enumerate() {
                let g = [n / (pixels * pixels), (n / pixels) % pixels, n % pixels]
                    .map(|i| -half + i as f64 * delta);
                if pr > 0.0 && (0..3).all(|d| g[d] >= lo[d] && g[d] < hi[d]) {
                    acc += pr;
                    cdf.push(acc);
                    idx.push(g);
                }
            }
            if idx.is_empty() {
                return Err(Error::param(
                    "pixels",
                    pixels,
                    "no grid point in the sub-cube",
                ));
            }
            while galaxies.len() < p.galaxies {
                let u = r.random::<f64>() * acc;
                let k = cdf.partition_point(|&v| v <= u).min(idx.len() - 1);
                let g = idx[k];
                tries += 1;
                galaxies.push([0, 1, 2].map(|d| g[d] + delta * (r.random::<f64>() - 0.5)));
            }
        }
    }
    let randoms = uniform_box(
        p.galaxies * p.randoms_per_galaxy,
        lo,
        hi,
        p.seed.wrapping_add(7),
    )?;
    let bins = Bins::linear(0.0, p.rmax, p.nbins)?;
    let cfg = Config::default();
    let ds = Sample::new(&galaxies);
    let rs = Sample::new(&randoms);
    let ws = &mut Workspace::new();
    let dd = ws.count_auto(&ds, &bins, &cfg)?;
    let rr = ws.count_auto(&rs, &bins, &cfg)?;
    let nd = Normalised::auto(&dd, &Totals::of(&ds, 0));
    let nr = Normalised::auto(&rr, &Totals::of(&rs, 0));
    let mut out = xi(Estimator::Natural, &bins, &nd, None, &nr, &dd.counts)?;
    // Poisson error of the natural estimator with both counts noisy: (1+xi) sqrt(1/DD + 1/RR).
    for (b, x) in out.iter_mut().enumerate() {
        x.xi_err_poisson =
            (1.0 + x.xi).abs() * (1.0 / dd.counts[b] as f64 + 1.0 / rr.counts[b] as f64).sqrt();
    }
    let fit = fit_power_law(&out, p.fit_min, p.fit_max).ok();
    Ok(LocalResult {
        centre,
        centre_distance,
        faces,
        galaxies,
        bins: out,
        fit,
        acceptance: p.galaxies as f64 / tries as f64,
    })
}
