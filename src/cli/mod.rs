//! The command-line interface: one subcommand per capability, each in its own file.

use clap::{Parser, Subcommand};

mod catalog;
mod common;
mod correlate;
#[cfg(feature = "mpi")]
mod distributed;
mod lattice;
mod paper;
mod photometry;
mod section;
mod simulate;
mod simulate_allsky;
mod simulate_survey;
mod tessellate;
mod volumes;

/// voronet: exact 3D Poisson-Voronoi networks as a model for catalogs of galaxies.
#[derive(Debug, Parser)]
#[command(name = "voronet", version, about)]
pub struct Cli {
    /// Suppress progress bars.
    #[arg(long, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Reproduce the paper's figures and tables into an output directory (default out/paper).
    Paper(paper::PaperArgs),
    /// Exact Voronoi tessellation of Poisson or given seeds in a walled or periodic cube.
    Tessellate(tessellate::TessellateArgs),
    /// Luminosity functions, fluxes, N(z), z_pos-max, MLEs and completeness.
    Photometry(photometry::PhotometryArgs),
    /// Read, summarise, map and convert real galaxy catalogs.
    Catalog(catalog::CatalogArgs),
    /// Cell-volume statistics: histogram, Kiang and Ferenc-Neda fits (Table 3).
    Volumes(volumes::VolumesArgs),
    /// Probabilities of large voids (pdf values and survival functions, volume and diameter).
    Voids(volumes::VoidsArgs),
    /// The paper's lattice (pixel) method: labels, lattice volumes, face pixels, middle cut.
    Lattice(lattice::LatticeArgs),
    /// Cross-check the exact engine with the lattice method (volumes, face pixels, orders).
    Crosscheck(lattice::CrosscheckArgs),
    /// Analytic sections of the network: plane V_p(2,3), survey slice, sphere V_s(2,3).
    Section(section::SectionArgs),
    /// Catalogs of galaxies on the faces: the 2dFGRS slices, all-sky catalogs, survey mocks.
    Simulate(simulate::SimulateArgs),
    /// Two-point correlation function xi(r) of a catalog, points file or the thick-face simulation.
    Correlate(correlate::CorrelateArgs),
    /// Raw counts of unordered pairs in separation bins (DD, and DR, RR with --randoms).
    Paircount(correlate::PaircountArgs),
}

/// Parses the arguments and runs the chosen command.
pub fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let progress = !cli.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr());
    // Under an MPI launcher a binary built with `--features mpi` runs distributed
    // (docs/distributed.md); the universe lives until the command has returned.
    #[cfg(feature = "mpi")]
    let universe = if voronet::distributed::launched_by_mpi() {
        Some(mpi::initialize().ok_or_else(|| anyhow::anyhow!("MPI initialisation failed"))?)
    } else {
        None
    };
    #[cfg(feature = "mpi")]
    let dist = universe
        .as_ref()
        .map(|u| voronet::distributed::Comm::new(u.world()));
    #[cfg(not(feature = "mpi"))]
    let dist: Option<common::Dist> = None;
    let progress = progress && dist.as_ref().is_none_or(rank_zero);
    if let Some(d) = &dist
        && world_size(d) > 1
        && !matches!(
            cli.command,
            Command::Tessellate(_) | Command::Paircount(_) | Command::Simulate(_)
        )
    {
        anyhow::bail!(
            "only `tessellate`, `paircount` and `simulate` run distributed; run this command \
             without mpirun (or with -np 1)"
        );
    }
    match cli.command {
        Command::Paper(a) => paper::run(a, progress),
        Command::Tessellate(a) => tessellate::run(a, progress, dist.as_ref()),
        Command::Photometry(a) => photometry::run(a),
        Command::Catalog(a) => catalog::run(a),
        Command::Volumes(a) => volumes::run(a, progress),
        Command::Voids(a) => volumes::run_voids(a),
        Command::Lattice(a) => lattice::run_lattice(a, progress),
        Command::Crosscheck(a) => lattice::run_crosscheck(a),
        Command::Section(a) => section::run(a, progress),
        Command::Simulate(a) => simulate::run(a, progress, dist.as_ref()),
        Command::Correlate(a) => correlate::run_correlate(a),
        Command::Paircount(a) => correlate::run_paircount(a, dist.as_ref()),
    }
}

#[cfg(feature = "mpi")]
fn rank_zero(d: &common::Dist) -> bool {
    d.rank == 0
}
#[cfg(feature = "mpi")]
fn world_size(d: &common::Dist) -> usize {
    d.size
}
#[cfg(not(feature = "mpi"))]
fn rank_zero(d: &common::Dist) -> bool {
    match *d {}
}
#[cfg(not(feature = "mpi"))]
fn world_size(d: &common::Dist) -> usize {
    match *d {}
}
