//! `voronet simulate 2dfgrs|allsky|survey`: catalogs of galaxies on the faces of the network.

use super::common::progress_bar;
use clap::Subcommand;
use std::path::PathBuf;
use voronet::presets::NetworkPreset;
use voronet::tessellate::{Options, Tessellation};

/// Arguments of `voronet simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    #[command(subcommand)]
    pub kind: Kind,
}

/// The simulations.
#[derive(Debug, Subcommand)]
pub enum Kind {
    /// The paper's simulated 2dFGRS: two 75 x 3 deg slices, Schechter N(z), Table 4, cones.
    #[command(name = "2dfgrs")]
    TwoDf(TwoDfArgs),
    /// An all-sky catalog like a real one (RC3, 2MRS): z and latitude distributions, the
    /// version without the Zone of Avoidance, the radio sub-sample, Table 5, sky maps.
    Allsky(super::simulate_allsky::AllskyArgs),
    /// A mock of a real redshift survey: its footprint (from randoms), N(z) and total on the
    /// faces; with --compare, xi(s) of the data against mocks of several cell sizes.
    Survey(super::simulate_survey::SurveyArgs),
}

/// Checks the number of galaxies and of shells of a simulation against the memory budget.
pub fn check_sizes(galaxies: usize, shells: usize) -> anyhow::Result<()> {
    Ok(voronet::limits::simulation(galaxies, shells)?)
}

/// The network of a simulation: the paper's preset unless overridden.
#[derive(Debug, Clone, clap::Args)]
pub struct NetworkArgs {
    /// Number of Poisson seeds N_s (default: the paper's 137,998).
    #[arg(long, default_value_t = NetworkPreset::PAPER.seeds)]
    pub seeds: usize,
    /// Side of the analysis cube in km/s (default: the paper's 131,908).
    #[arg(long, default_value_t = NetworkPreset::PAPER.side)]
    pub side: f64,
    /// Seeded cube side / analysis cube side (default: the paper's 1.2).
    #[arg(long, default_value_t = NetworkPreset::PAPER.amplify)]
    pub amplify: f64,
    /// RNG seed (network, galaxies and magnitudes each derive their own stream).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores); the output does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Distributed runs (under mpirun): the first halo width in grid blocks of about two
    /// seeds (default 3); widened automatically until every cell is certified.
    #[cfg(feature = "mpi")]
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub halo: Option<usize>,
}

impl NetworkArgs {
    pub fn preset(&self) -> anyhow::Result<NetworkPreset> {
        use voronet::limits;
        limits::network_seeds(self.seeds)?;
        limits::side("--side", self.side)?;
        limits::amplify(self.amplify)?;
        let p = NetworkPreset {
            seeds: self.seeds,
            side: self.side,
            amplify: self.amplify,
        };
        p.validate()?;
        Ok(p)
    }

    /// The preset, its walled seeded box and the Poisson seeds of the network.
    pub fn seeds(
        &self,
    ) -> anyhow::Result<(NetworkPreset, voronet::tessellate::Domain, Vec<[f64; 3]>)> {
        let (p, domain) = self.seeded_box()?;
        let seeds = voronet::seeds::try_poisson(p.seeds, &domain, self.seed)?;
        Ok((p, domain, seeds))
    }

    /// The preset and its walled seeded box: the network's seeds are
    /// `seeds::try_poisson(p.seeds, &domain, self.seed)` (a distributed run generates each
    /// rank's range of them).
    pub fn seeded_box(&self) -> anyhow::Result<(NetworkPreset, voronet::tessellate::Domain)> {
        let p = self.preset()?;
        let domain = p.seeded_box()?;
        Ok((p, domain))
    }

    /// Builds the walled network about the observer at the origin.
    pub fn build(
        &self,
        progress: bool,
    ) -> anyhow::Result<(NetworkPreset, Vec<[f64; 3]>, Tessellation, f64)> {
        let (p, domain, seeds) = self.seeds()?;
        let bar = progress_bar(progress, seeds.len() as u64, "cells");
        let cb = |n: usize| bar.set_position(n as u64);
        let t0 = std::time::Instant::now();
        let t = Tessellation::new(
            &domain,
            &seeds,
            &Options {
                progress: Some(&cb),
                ..Default::default()
            },
        )?;
        bar.finish_and_clear();
        Ok((p, seeds, t, t0.elapsed().as_secs_f64()))
    }

    pub fn describe(&self, p: &NetworkPreset) -> String {
        format!(
            "N_s = {}, side = {} km/s, amplify = {} (walled), seed {}, observer at the centre",
            p.seeds, p.side, p.amplify, self.seed
        )
    }
}

/// Arguments of `voronet simulate 2dfgrs`.
#[derive(Debug, clap::Args)]
pub struct TwoDfArgs {
    #[command(flatten)]
    pub network: NetworkArgs,
    /// Output directory (catalog.csv, catalog.fits, voro_2df_cones*, table4.csv, manifest.json).
    #[arg(long, default_value = "out/simulate/2dfgrs")]
    pub out: PathBuf,
    /// Number of galaxies N_C.
    #[arg(long, default_value_t = 62_563)]
    pub galaxies: usize,
    /// The catalog's magnitude range (its flux limits), bJ.
    #[arg(long, default_value_t = 13.34, allow_hyphen_values = true)]
    pub mag_min: f64,
    #[arg(long, default_value_t = 16.94, allow_hyphen_values = true)]
    pub mag_max: f64,
    /// The band of the sub-sample, bJ.
    #[arg(long, default_value_t = 15.02, allow_hyphen_values = true)]
    pub band_min: f64,
    #[arg(long, default_value_t = 15.31, allow_hyphen_values = true)]
    pub band_max: f64,
    /// Redshift range.
    #[arg(long, default_value_t = 0.001)]
    pub z_min: f64,
    #[arg(long, default_value_t = 0.2)]
    pub z_max: f64,
    /// Opening angle of each slice (deg).
    #[arg(long, default_value_t = 3.0)]
    pub alpha: f64,
    /// Length of each slice in RA (deg).
    #[arg(long, default_value_t = 75.0)]
    pub strip_width: f64,
    /// Shells in z (the law is followed shell by shell).
    #[arg(long, default_value_t = 200)]
    pub shells: usize,
    /// Thick faces: Gaussian offset along the normal, sigma in km/s (default: thin faces).
    #[arg(long)]
    pub sigma: Option<f64>,
    /// Also run the lattice (pixel) version with PIXELS^3 points over the analysis cube.
    #[arg(long, value_name = "PIXELS")]
    pub lattice: Option<usize>,
    /// Print one JSON summary object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Distributed runs (under mpirun): no rank gathers the galaxies; every rank R writes
    /// its run of catalog rows to `OUT/catalog.rank<R>.csv`, rank 0 Table 4, the run
    /// manifest and this JSON manifest of the parts (the FITS catalog and the cone figures,
    /// which need every galaxy, are not written).
    #[cfg(feature = "mpi")]
    #[arg(long, value_name = "MANIFEST")]
    pub per_rank: Option<PathBuf>,
}

pub fn run(
    a: SimulateArgs,
    progress: bool,
    dist: Option<&super::common::Dist>,
) -> anyhow::Result<()> {
    match a.kind {
        Kind::TwoDf(a) => {
            #[cfg(feature = "mpi")]
            if let Some(comm) = dist {
                return super::distributed::simulate_twodf(a, progress, comm);
            }
            #[cfg(feature = "mpi")]
            if let Some(m) = &a.per_rank {
                anyhow::bail!(
                    "invalid --per-rank {}: per-rank catalogs are written by a distributed run (under mpirun); one process writes the catalog whole",
                    m.display()
                );
            }
            #[cfg(not(feature = "mpi"))]
            if let Some(d) = dist {
                match *d {}
            }
            run_twodf(a, progress)
        }
        Kind::Allsky(a) => {
            #[cfg(feature = "mpi")]
            if let Some(comm) = dist {
                return super::distributed::simulate_allsky(a, progress, comm);
            }
            super::simulate_allsky::run(a, progress)
        }
        Kind::Survey(a) => {
            #[cfg(feature = "mpi")]
            if let Some(comm) = dist {
                return super::distributed::simulate_survey(a, progress, comm);
            }
            super::simulate_survey::run(a, progress)
        }
    }
}

/// Ends a simulation: the run manifest (parameters and outputs) beside the files, then every
/// staged file moved into the output directory at once.
pub fn finish(
    staged: super::common::StagedDir,
    command: &str,
    summary: &mut serde_json::Value,
    outputs: &[String],
    t_start: std::time::Instant,
) -> anyhow::Result<()> {
    summary["total_s"] = t_start.elapsed().as_secs_f64().into();
    let mut manifest = voronet::output::Manifest::new(command, summary.clone());
    manifest.outputs = outputs.to_vec();
    manifest.elapsed_s = t_start.elapsed().as_secs_f64();
    manifest.write(&staged.path().join("manifest.json"))?;
    staged.commit()
}

/// The parameters of `simulate 2dfgrs`, checked against the network before it is built.
pub fn twodf_params(a: &TwoDfArgs) -> anyhow::Result<voronet::surveys::twodf::TwoDfParams> {
    use voronet::sampling::Thickness;
    use voronet::surveys::twodf::TwoDfParams;
    check_sizes(a.galaxies, a.shells)?;
    let mut p = TwoDfParams::paper(a.network.seed)?;
    p.galaxies = a.galaxies;
    p.catalog_mags = (a.mag_min, a.mag_max);
    p.band_mags = (a.band_min, a.band_max);
    p.z_min = a.z_min;
    p.z_max = a.z_max;
    p.alpha_deg = a.alpha;
    p.strip_width_deg = a.strip_width;
    p.shells = a.shells;
    p.thickness = a.sigma.map(Thickness::new).transpose()?;
    // Check everything that can be checked before the network is built.
    let preset = a.network.preset()?;
    if !(a.z_max * p.scale.per_z <= 0.5 * preset.side * preset.amplify) {
        anyhow::bail!(
            "invalid --z-max {}: the slices reach r = c z = {} km/s, beyond the network's half side {} km/s",
            a.z_max,
            a.z_max * p.scale.per_z,
            0.5 * preset.side * preset.amplify
        );
    }
    voronet::surveys::twodf::slices(&p, [0.0; 3])?;
    Ok(p)
}

/// Writes the files of `simulate 2dfgrs` (and runs the lattice version if asked) into `dir`;
/// returns their names and the JSON summary.
pub fn twodf_outputs(
    a: &TwoDfArgs,
    r: &voronet::surveys::twodf::TwoDfResult,
    seeds: &[[f64; 3]],
    net_s: f64,
    dir: &std::path::Path,
    pool: &rayon::ThreadPool,
) -> anyhow::Result<(Vec<String>, serde_json::Value)> {
    let preset = a.network.preset()?;
    let network = a.network.describe(&preset);
    let mut outputs = voronet::paper::surveys::write_twodf(r, dir, "", &network)?;
    let mut summary = voronet::paper::surveys::twodf_json(r);
    summary["network_s"] = net_s.into();
    if let Some(pixels) = a.lattice {
        let analysis = preset.analysis_box()?;
        let lat = pool
            .install(|| voronet::surveys::twodf::simulate_lattice(seeds, &analysis, r, pixels))?;
        outputs.extend(voronet::paper::surveys::write_twodf_lattice(
            &lat, r, dir, "",
        )?);
        summary["lattice"] = serde_json::to_value(&lat.summary)?;
    }
    Ok((outputs, summary))
}

/// The closing line (or JSON) of `simulate 2dfgrs`.
pub fn twodf_report(
    a: &TwoDfArgs,
    r: &voronet::surveys::twodf::TwoDfResult,
    summary: &serde_json::Value,
    files: usize,
) -> anyhow::Result<()> {
    let p = &r.params;
    if a.json {
        println!("{}", serde_json::to_string_pretty(summary)?);
    } else {
        eprintln!(
            "{} galaxies (band {}: {}, expected {:.0} +- {:.0}); z_pos-max {:.3}, z_ave {:.4}; wrote {} files to {}",
            r.stats.n,
            format_args!("{}..{}", p.band_mags.0, p.band_mags.1),
            r.band_galaxies,
            r.band_expected,
            r.band_sd,
            r.stats.z_pos_max,
            r.stats.z_ave,
            files,
            a.out.display()
        );
    }
    Ok(())
}

fn run_twodf(a: TwoDfArgs, progress: bool) -> anyhow::Result<()> {
    use voronet::surveys::twodf::simulate;
    let t_start = std::time::Instant::now();
    let p = twodf_params(&a)?;
    let staged = super::common::StagedDir::new(&a.out)?;
    let dir = staged.path().to_path_buf();
    let pool = super::common::pool(a.network.threads)?;
    let (_, seeds, t, net_s) = pool.install(|| a.network.build(progress))?;
    let r = pool.install(|| simulate(&t, [0.0; 3], &p))?;
    let (outputs, mut summary) = twodf_outputs(&a, &r, &seeds, net_s, &dir, &pool)?;
    finish(staged, "simulate 2dfgrs", &mut summary, &outputs, t_start)?;
    twodf_report(&a, &r, &summary, outputs.len() + 1)
}
