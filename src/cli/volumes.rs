//! `voronet volumes` (cell-volume statistics and the Table 3 fits) and `voronet voids`
//! (probabilities of large voids).

use super::common::{SeedArgs, progress_bar};
use std::path::PathBuf;
use voronet::lattice::{Lattice, crosscheck::cells_inside};
use voronet::stats::tails::format_log10;
use voronet::stats::tails::{self as lv, ratio_probabilities};
use voronet::stats::{VolumeLaw, analyse};
use voronet::tessellate::{Options, Tessellation};
use voronet::volumes::{
    CellSelection, LatticeCells, cell_volumes, lattice_run, lattice_volumes, parse_cell_volumes,
};

/// Which cells' lattice volumes enter (`--lattice-cells`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LatticeCellsArg {
    /// Every cell seen on the lattice (count > 0), cut cells included: the paper's convention.
    Seen,
    /// Cells entirely inside the analysis cube (needs the exact tessellation too).
    Inside,
}

/// Arguments of `voronet volumes`.
#[derive(Debug, clap::Args)]
pub struct VolumesArgs {
    #[command(flatten)]
    pub seeds: SeedArgs,
    /// Read cell volumes from a CSV written by `voronet tessellate --cells` (column `volume`;
    /// every row is used) instead of tessellating.
    #[arg(long, conflicts_with_all = ["points", "periodic"])]
    pub cells: Option<PathBuf>,
    /// Number of histogram classes over [0, max V/<V>].
    #[arg(long, default_value_t = 40, value_parser = voronet::limits::parse_count)]
    pub nbin: usize,
    /// Walled box: keep interior cells (no wall face) whose seed is in the central cube of side
    /// side / amplify.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub amplify: f64,
    /// Walled box: use every cell, wall-clipped ones included (biased; for comparison).
    #[arg(long, conflicts_with = "periodic")]
    pub all_cells: bool,
    /// Write the histogram (edges, observed, expected counts of the four laws) to this CSV.
    #[arg(long)]
    pub histogram: Option<PathBuf>,
    /// Lattice volumes (the paper's pixel method) instead of exact ones: PIXELS^3 points over
    /// the analysis cube (side / amplify; walled box), volume = count x spacing^3.
    #[arg(long, value_name = "PIXELS", conflicts_with_all = ["cells", "periodic", "all_cells"], allow_negative_numbers = true)]
    pub lattice: Option<i64>,
    /// With --lattice: which cells enter.
    #[arg(long, value_enum, default_value_t = LatticeCellsArg::Seen)]
    pub lattice_cells: LatticeCellsArg,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub threads: Option<usize>,
}

/// `--lattice PIXELS` checked (2 up to the memory limit of the streamed z-planes) before any
/// heavy work.
fn check_lattice_pixels(p: i64) -> anyhow::Result<usize> {
    Ok(voronet::limits::lattice_pixels(
        "--lattice",
        p,
        2,
        voronet::limits::BYTES_PER_PLANE_POINT,
        "a z-plane of the streamed lattice",
    )?)
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run(a: VolumesArgs, progress: bool) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_body(a, progress))
}

fn run_body(a: VolumesArgs, progress: bool) -> anyhow::Result<()> {
    if let Some(p) = &a.histogram {
        voronet::output::claim("--histogram", p)?;
    }
    voronet::limits::bins("--nbin", a.nbin, 2, None)?;
    voronet::limits::amplify(a.amplify)?;
    let pixels = a.lattice.map(check_lattice_pixels).transpose()?;
    if pixels.is_none() && a.lattice_cells != LatticeCellsArg::Seen {
        anyhow::bail!("invalid --lattice-cells without --lattice PIXELS");
    }
    let mut lattice_info = serde_json::Value::Null;
    let (volumes, source, selection) = match &a.cells {
        Some(path) => {
            let text = voronet::input::read_text(path)?;
            let v = parse_cell_volumes(&text, path)?;
            (
                v,
                serde_json::json!({ "cells_file": path.display().to_string() }),
                "every row of the cells file".to_string(),
            )
        }
        None => {
            let (domain, seeds) = a.seeds.load()?;
            let selection = if a.all_cells {
                CellSelection::All
            } else {
                CellSelection::default_for(&domain, a.amplify)?
            };
            let pool = super::common::pool(a.threads)?;
            let params = a.seeds.parameters(&domain, seeds.len());
            let lattice = match (pixels, &selection) {
                (Some(p), CellSelection::Interior { analysis }) => {
                    let lat = Lattice::over(analysis, p)?;
                    lat.check_inside(&domain)?;
                    Some((lat, *analysis))
                }
                (Some(_), _) => anyhow::bail!("--lattice needs a walled box (no --periodic)"),
                (None, _) => None,
            };
            let need_exact = lattice.is_none() || a.lattice_cells == LatticeCellsArg::Inside;
            let t = if need_exact {
                let bar = progress_bar(progress, seeds.len() as u64, "cells");
                let cb = |n: usize| bar.set_position(n as u64);
                let opts = Options {
                    progress: Some(&cb),
                    ..Default::default()
                };
                let t = pool.install(|| Tessellation::new(&domain, &seeds, &opts))?;
                bar.finish_and_clear();
                Some(t)
            } else {
                None
            };
            match (lattice, t) {
                (None, Some(t)) => {
                    let v = cell_volumes(&t, &seeds, domain.periodic, &selection)?;
                    (v, params, selection.describe())
                }
                (Some((lat, analysis)), t) => {
                    let t0 = std::time::Instant::now();
                    let bar = progress_bar(progress, lat.pixels as u64, "z-planes");
                    let cb = |k: usize| bar.set_position(k as u64);
                    let run = pool.install(|| {
                        lattice_run(&domain, &analysis, &seeds, lat.pixels, Some(&cb))
                    })?;
                    bar.finish_and_clear();
                    let (which, mask) = match &t {
                        Some(t) => (
                            LatticeCells::Inside,
                            Some(cells_inside(t, lat.lo, lat.hi())),
                        ),
                        None => (LatticeCells::Seen, None),
                    };
                    let (_, v) = lattice_volumes(&run, mask.as_deref())?;
                    lattice_info = serde_json::json!({
                        "pixels": lat.pixels,
                        "spacing": lat.spacing,
                        "points": lat.len(),
                        "cells": which,
                        "cells_seen": run.counts.iter().filter(|&&c| c > 0).count(),
                        "cells_used": v.len(),
                        "ties": run.ties,
                        "elapsed_s": t0.elapsed().as_secs_f64(),
                    });
                    (v, params, which.describe(&lat))
                }
                (None, None) => unreachable!("the exact tessellation is built without --lattice"),
            }
        }
    };
    let st = analyse(&volumes, a.nbin)?;
    let header = [
        format!("voronet {} volumes", env!("CARGO_PKG_VERSION")),
        format!("source: {source}"),
        format!("selection: {selection}; nbin {}", a.nbin),
        format!("lattice: {lattice_info}"),
    ];
    if let Some(path) = &a.histogram {
        let laws = [
            st.kiang_free_chi2.law(),
            st.kiang_mle.law(),
            VolumeLaw::Kiang { d: 3.0 },
            VolumeLaw::FerencNeda { d: 3.0 },
        ];
        let exp: Vec<Vec<f64>> = laws.iter().map(|l| st.histogram.expected(l)).collect();
        let edges = st.histogram.edges();
        voronet::output::write_atomic(path, |w| {
            for h in &header {
                writeln!(w, "# {h}")?;
            }
            writeln!(
                w,
                "# expected counts: kiang_chi2 d={}, kiang_mle d={}, kiang d=3, fn d=3; the last class extends to infinity",
                st.kiang_free_chi2.d, st.kiang_mle.d
            )?;
            writeln!(
                w,
                "x_lo,x_hi,observed,density,expected_kiang_chi2,expected_kiang_mle,expected_kiang_d3,expected_fn_d3"
            )?;
            let dens = st.histogram.density();
            for (i, &c) in st.histogram.counts.iter().enumerate() {
                writeln!(
                    w,
                    "{:e},{:e},{c},{:e},{:e},{:e},{:e},{:e}",
                    edges[i],
                    edges[i + 1],
                    dens[i],
                    exp[0][i],
                    exp[1][i],
                    exp[2][i],
                    exp[3][i]
                )?;
            }
            Ok(())
        })?;
    }
    let out = serde_json::json!({
        "cells": st.cells,
        "nbin": st.nbin,
        "kiang_d_chi2": st.kiang_free_chi2.d,
        "kiang_d_chi2_sigma": st.kiang_free_chi2.sigma_d,
        "kiang_d_mle": st.kiang_mle.d,
        "kiang_d_mle_sigma": st.kiang_mle.sigma_d,
        "chi2_kiang_free": st.kiang_free_chi2.chi2.chi2,
        "chi2_kiang_mle": st.kiang_mle.chi2.chi2,
        "chi2_kiang_d3": st.kiang_d3.chi2,
        "chi2_fn_d3": st.fn_d3.chi2,
        "dof_kiang_free": st.kiang_free_chi2.chi2.dof,
        "dof_fixed": st.fn_d3.dof,
        "log10_p_kiang_free": st.kiang_free_chi2.chi2.log10_p_value,
        "log10_p_kiang_d3": st.kiang_d3.log10_p_value,
        "log10_p_fn_d3": st.fn_d3.log10_p_value,
        "mean": st.moments.mean,
        "variance": st.moments.variance,
        "variance_error": st.moments.variance_error,
        "shape_moments": st.moments.shape_moments,
        "selection": selection,
        "lattice": lattice_info,
        "parameters": source,
    });
    if a.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        eprintln!(
            "{} cells ({selection}); var(V/<V>) {:.5} +- {:.5}; Kiang d: chi2 fit {:.4} +- {:.4} (chi2 {:.1}/{}), MLE {:.4} +- {:.4}; chi2 Kiang d=3 {:.1}, FN d=3 {:.1} ({} dof)",
            st.cells,
            st.moments.variance,
            st.moments.variance_error,
            st.kiang_free_chi2.d,
            st.kiang_free_chi2.sigma_d,
            st.kiang_free_chi2.chi2.chi2,
            st.kiang_free_chi2.chi2.dof,
            st.kiang_mle.d,
            st.kiang_mle.sigma_d,
            st.kiang_d3.chi2,
            st.fn_d3.chi2,
            st.fn_d3.dof
        );
    }
    Ok(())
}

/// Arguments of `voronet voids`.
#[derive(Debug, clap::Args)]
pub struct VoidsArgs {
    /// Size ratio R of the void to the mean cell (read both as a volume and as a diameter ratio).
    #[arg(long, allow_hyphen_values = true)]
    pub ratio: f64,
    /// Kiang d (c_k = 2d); the paper uses 2.75.
    #[arg(long, default_value_t = 2.75, allow_hyphen_values = true)]
    pub kiang_d: f64,
    /// Survey volume, for the expected number of such voids (same units as --mean-volume).
    #[arg(long, requires = "mean_volume", allow_hyphen_values = true)]
    pub survey_volume: Option<f64>,
    /// Mean cell volume (same units as --survey-volume).
    #[arg(long, requires = "survey_volume", allow_hyphen_values = true)]
    pub mean_volume: Option<f64>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run_voids(a: VoidsArgs) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_voids_body(a))
}

fn run_voids_body(a: VoidsArgs) -> anyhow::Result<()> {
    {
        use voronet::limits as l;
        // R^3 must stay finite (the diameter reading), d such that Gamma(2d) is finite.
        l::within("--ratio", a.ratio, 1e-100, 1e100)?;
        if !(a.kiang_d.is_finite() && a.kiang_d > 0.0 && a.kiang_d <= 80.0) {
            anyhow::bail!(
                "invalid --kiang-d {}: must be in (0, 80] (c_k = 2d; Gamma(2d) overflows beyond)",
                l::num(a.kiang_d)
            );
        }
        if let Some(v) = a.survey_volume {
            l::positive("--survey-volume", v)?;
        }
        if let Some(v) = a.mean_volume {
            l::positive("--mean-volume", v)?;
        }
    }
    let p = ratio_probabilities(a.ratio, a.kiang_d)?;
    let (v, d) = (p.as_volume, p.as_diameter);
    let mut out = serde_json::json!({
        "ratio": a.ratio,
        "kiang_d": a.kiang_d,
        "fn_d": 3.0,
        "x_volume": v.x,
        "x_diameter": d.x,
        "pdf_fn": v.pdf_fn,
        "pdf_kiang": v.pdf_kiang,
        "sf_fn_volume": v.sf_fn,
        "sf_kiang_volume": v.sf_kiang,
        "sf_fn_diameter": d.sf_fn,
        "sf_kiang_diameter": d.sf_kiang,
        "log10_pdf_fn": v.log10_pdf_fn,
        "log10_pdf_kiang": v.log10_pdf_kiang,
        "log10_sf_fn_volume": v.log10_sf_fn,
        "log10_sf_kiang_volume": v.log10_sf_kiang,
        "log10_sf_fn_diameter": d.log10_sf_fn,
        "log10_sf_kiang_diameter": d.log10_sf_kiang,
        "note": "pdf_* are pdf values at x = ratio (what the paper quotes); sf_*_volume = P(X > ratio), sf_*_diameter = P(X > ratio^3)",
    });
    if let (Some(sv), Some(mv)) = (a.survey_volume, a.mean_volume) {
        let mut e = serde_json::Map::new();
        for (key, l10) in [
            ("fn_volume", v.log10_sf_fn),
            ("kiang_volume", v.log10_sf_kiang),
            ("fn_diameter", d.log10_sf_fn),
            ("kiang_diameter", d.log10_sf_kiang),
        ] {
            let (cells, le) = lv::expected_count(sv, mv, l10)?;
            e.insert("cells".into(), cells.into());
            e.insert(format!("expected_{key}"), 10f64.powf(le).into());
            e.insert(format!("log10_expected_{key}"), le.into());
        }
        out["survey"] = serde_json::Value::Object(e);
    }
    if a.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        println!(
            "ratio {} (FN d=3, Kiang d={}):\n  pdf at x = R (the paper's \"probability\"): FN {:.4e}, Kiang {:.4e}\n  P(X > R)   (R a volume ratio):   FN {}, Kiang {}\n  P(X > R^3) (R a diameter ratio): FN {}, Kiang {}",
            a.ratio,
            a.kiang_d,
            v.pdf_fn,
            v.pdf_kiang,
            format_log10(v.log10_sf_fn),
            format_log10(v.log10_sf_kiang),
            format_log10(d.log10_sf_fn),
            format_log10(d.log10_sf_kiang)
        );
    }
    Ok(())
}
