//! `voronet simulate allsky`: the paper's RC3 simulation for any all-sky catalog.

use super::simulate::NetworkArgs;
use std::path::PathBuf;
use voronet::catalog::{self, Cosmology, Format, ReadOptions};
use voronet::surveys::allsky::{AllskyParams, AllskyResult, simulate};

/// Arguments of `voronet simulate allsky`.
#[derive(Debug, clap::Args)]
pub struct AllskyArgs {
    #[command(flatten)]
    pub network: NetworkArgs,
    /// The all-sky catalog to follow (e.g. ../shared/data/2mrs-ned/allgalaxies_indexed.txt).
    #[arg(long)]
    pub like: PathBuf,
    /// Its format: 2mrs-ned, rc3, zcat, csv, fits, 2dfgrs.
    #[arg(long, short = 'f')]
    pub format: String,
    /// Output directory (catalogs, mix_rc3, noavoid_rc3, rc3_radio, latitudes, table5.csv).
    #[arg(long, default_value = "out/simulate/allsky")]
    pub out: PathBuf,
    /// Upper redshift (default: the catalog's largest z).
    #[arg(long)]
    pub z_max: Option<f64>,
    /// Shells in z over [0, z_max].
    #[arg(long, default_value_t = 100)]
    pub shells: usize,
    /// Latitude strip width (deg), dividing 180.
    #[arg(long, default_value_t = 6.0)]
    pub strip: f64,
    /// Probability that a galaxy is a radio source (the paper's p_rs).
    #[arg(long, default_value_t = 0.09)]
    pub p_radio: f64,
    /// Count and skip malformed lines of the catalog instead of stopping at the first.
    #[arg(long)]
    pub skip_bad: bool,
    /// Print one JSON summary object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Distributed runs (under mpirun): no rank gathers the galaxies; every rank R writes
    /// its runs of rows of the three catalogs to `OUT/<catalog>.rank<R>.csv`, rank 0 the
    /// latitude table and figure, Table 5, the run manifest and this JSON manifest of the parts
    /// (the FITS catalogs and the sky maps, which need every galaxy, are not written).
    #[cfg(feature = "mpi")]
    #[arg(long, value_name = "MANIFEST")]
    pub per_rank: Option<PathBuf>,
}

/// The checked inputs of `simulate allsky` before the network is built: the catalog's
/// redshifts and latitudes (galaxies with z > 0) and the simulation's parameters.
pub fn prepare(a: &AllskyArgs) -> anyhow::Result<(Vec<f64>, Vec<f64>, AllskyParams)> {
    prepare_with(
        a,
        |path, format, opts| Ok(catalog::read(path, format, opts)?),
        |n, max| Ok((n, max)),
    )
}

/// [`prepare`] with the catalog read by `read` and the count and largest value of its
/// redshifts (z > 0) combined by `whole` (the identity in one process; a distributed run
/// reads each rank's rows and sums the counts and takes the largest z over the ranks), so
/// the checks are those of the whole catalog. The redshifts and latitudes returned are the
/// rows `read` gave.
pub fn prepare_with(
    a: &AllskyArgs,
    read: impl FnOnce(&std::path::Path, Format, &ReadOptions) -> anyhow::Result<catalog::Catalog>,
    whole: impl FnOnce(usize, f64) -> anyhow::Result<(usize, f64)>,
) -> anyhow::Result<(Vec<f64>, Vec<f64>, AllskyParams)> {
    super::simulate::check_sizes(1, a.shells)?;
    if !(a.p_radio.is_finite() && (0.0..=1.0).contains(&a.p_radio)) {
        anyhow::bail!("invalid --p-radio {}: a probability in [0, 1]", a.p_radio);
    }
    let format: Format = a.format.parse()?;
    let opts = ReadOptions {
        skip_bad: a.skip_bad,
        cosmology: Cosmology::default(),
        ..ReadOptions::default()
    };
    let cat = read(&a.like, format, &opts)?;
    let (zs, bs): (Vec<f64>, Vec<f64>) = cat
        .galaxies
        .iter()
        .filter_map(|g| g.z.filter(|z| *z > 0.0 && z.is_finite()).map(|z| (z, g.b)))
        .unzip();
    drop(cat);
    let (n, data_max) = whole(zs.len(), zs.iter().cloned().fold(0.0, f64::max))?;
    if n < 2 {
        anyhow::bail!(
            "{}: {} galaxies with a redshift (z > 0): --like needs a catalog with redshifts (at least 2)",
            a.like.display(),
            n
        );
    }
    let z_max = a.z_max.unwrap_or(data_max);
    let preset = a.network.preset()?;
    let limit = 0.5 * preset.side * preset.amplify / voronet::photometry::flux::C_KMS;
    if !(z_max.is_finite() && z_max > 0.0 && z_max <= limit) {
        anyhow::bail!(
            "invalid z_max {z_max}{}: must be in (0, {limit}], where c z reaches the network's half side {} km/s (enlarge --side)",
            if a.z_max.is_none() {
                " (the catalog's largest z)"
            } else {
                ""
            },
            0.5 * preset.side * preset.amplify
        );
    }
    let mut p = AllskyParams::paper(z_max, a.network.seed);
    p.shells = a.shells;
    p.strip_deg = a.strip;
    p.p_radio = a.p_radio;
    Ok((zs, bs, p))
}

/// Writes the files of `simulate allsky` into `dir`; returns their names and the JSON summary.
pub fn outputs(
    a: &AllskyArgs,
    r: &AllskyResult,
    net_s: f64,
    dir: &std::path::Path,
) -> anyhow::Result<(Vec<String>, serde_json::Value)> {
    let preset = a.network.preset()?;
    let network = a.network.describe(&preset);
    let outputs = voronet::paper::surveys::write_allsky(r, &like_name(a), dir, "", &network)?;
    let mut summary = voronet::paper::surveys::allsky_json(r);
    summary["network_s"] = net_s.into();
    summary["like"] = a.like.display().to_string().into();
    Ok((outputs, summary))
}

pub fn like_name(a: &AllskyArgs) -> String {
    a.like
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "catalog".into())
}

/// The closing line (or JSON) of `simulate allsky`.
pub fn report(
    a: &AllskyArgs,
    r: &AllskyResult,
    summary: &serde_json::Value,
    files: usize,
) -> anyhow::Result<()> {
    if a.json {
        println!("{}", serde_json::to_string_pretty(summary)?);
    } else {
        eprintln!(
            "{} galaxies like {} ({} without avoidance, {} radio); z_pos-max {:.4} (data {:.4}); wrote {} files to {}",
            r.mix_stats.n,
            like_name(a),
            r.noavoid_stats.n,
            r.radio_stats.map_or(0, |s| s.n),
            r.mix_stats.z_pos_max,
            r.like.z_pos_max,
            files,
            a.out.display()
        );
    }
    Ok(())
}

pub fn run(a: AllskyArgs, progress: bool) -> anyhow::Result<()> {
    #[cfg(feature = "mpi")]
    if let Some(m) = &a.per_rank {
        anyhow::bail!(
            "invalid --per-rank {}: per-rank catalogs are written by a distributed run (under mpirun); one process writes the catalogs whole",
            m.display()
        );
    }
    let t_start = std::time::Instant::now();
    let (zs, bs, p) = prepare(&a)?;
    let staged = super::common::StagedDir::new(&a.out)?;
    let dir = staged.path().to_path_buf();
    let pool = super::common::pool(a.network.threads)?;
    let (_, _seeds, t, net_s) = pool.install(|| a.network.build(progress))?;
    let r = pool.install(|| simulate(&t, [0.0; 3], &zs, &bs, &p))?;
    let (outputs, mut summary) = outputs(&a, &r, net_s, &dir)?;
    super::simulate::finish(staged, "simulate allsky", &mut summary, &outputs, t_start)?;
    report(&a, &r, &summary, outputs.len() + 1)
}
