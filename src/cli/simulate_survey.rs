//! `voronet simulate survey`: a mock of a real redshift survey (galaxies on the faces of the
//! network seen through the survey's footprint, with its N(z) and total), and with `--compare`
//! the Landy-Szalay comparison of the mocks' xi(s) with the data's.

use anyhow::Context;
use std::path::{Path, PathBuf};
use voronet::catalog::{self, Axes, Cosmology, Format, ReadOptions, fits};
use voronet::sampling::Thickness;
use voronet::surveys::mock::{self, DataPoints, MockParams, XiConfig};

/// Arguments of `voronet simulate survey`.
#[derive(Debug, clap::Args)]
pub struct SurveyArgs {
    /// The real catalog whose N(z) and total the mock follows (redshifts required).
    #[arg(long)]
    pub like: PathBuf,
    /// Its format: zcat, csv, fits, 2dfgrs, rc3, 2mrs-ned (FITS when the name says so).
    #[arg(long, short = 'f')]
    pub format: String,
    /// Randoms of the survey: their directions give the footprint (an equal-area sky mask).
    #[arg(long)]
    pub footprint: PathBuf,
    /// Footprint file format (default: zcat-randoms for zcat data, else the data's format).
    #[arg(long)]
    pub footprint_format: Option<String>,
    /// Output directory: survey_mock.csv, survey_mock.fits, manifest.json (and with
    /// --compare survey_xi.csv, survey_xi.png, survey_xi.svg).
    #[arg(long)]
    pub out: PathBuf,
    /// RNG seed (network, counts, points; mock k of --compare uses seed + k).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object with the mock's numbers.
    #[arg(long)]
    pub json: bool,
    /// Mean cell diameter of the network in Mpc/h (default: the paper's 2700 km/s mean void
    /// diameter, 27 Mpc/h).
    #[arg(long, default_value_t = mock::PAPER_CELL_DIAMETER)]
    pub cell_diameter: f64,
    /// Face thickness sigma in Mpc/h (Gaussian offset along the face normal); thin without.
    #[arg(long)]
    pub sigma: Option<f64>,
    /// Shell width in z of the N(z) law.
    #[arg(long, default_value_t = 0.001)]
    pub shell_dz: f64,
    /// Rows of the equal-area footprint mask (columns round(pi x rows); 114 gives 1.01 deg^2).
    #[arg(long, default_value_t = 114)]
    pub mask_rows: usize,
    /// Randoms a mask pixel must hold to be in the footprint.
    #[arg(long, default_value_t = 1)]
    pub mask_min_randoms: usize,
    /// Keep the mask's edge pixels whole (default: thinned by the randoms' completeness).
    #[arg(long)]
    pub no_edge_completeness: bool,
    /// Run the xi comparison of the data with mocks (this one and --models).
    #[arg(long)]
    pub compare: bool,
    /// Models of the comparison besides this one: D:SIGMA pairs in Mpc/h (SIGMA `thin` for
    /// thin faces), comma-separated.
    #[arg(long, default_value = "27:thin,27:0.5,27:2,15:2,40:2,60:thin")]
    pub models: String,
    /// Jackknife regions of the comparison (RA slabs of equal randoms).
    #[arg(long, default_value_t = 20)]
    pub jackknife: usize,
    #[arg(long)]
    pub threads: Option<usize>,
    /// Distributed runs (under mpirun): the first halo width in grid blocks of about two
    /// seeds (default 3); widened automatically until every cell is certified.
    #[cfg(feature = "mpi")]
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub halo: Option<usize>,
    /// Distributed runs (under mpirun): no rank gathers the galaxies; every rank R writes its
    /// run of catalog rows (whole shells) to `OUT/survey_mock.rank<R>.csv`, rank 0 the run
    /// manifest and this JSON manifest of the parts (survey_mock.fits, one table of every row,
    /// is not written).
    #[cfg(feature = "mpi")]
    #[arg(long, value_name = "MANIFEST")]
    pub per_rank: Option<PathBuf>,
}

/// `D:S` pairs: `27:thin,15:2`.
pub fn parse_models(s: &str) -> anyhow::Result<Vec<(f64, Option<f64>)>> {
    let mut out = Vec::new();
    for item in s.split(',').map(str::trim).filter(|x| !x.is_empty()) {
        let (d, sg) = item
            .split_once(':')
            .ok_or_else(|| anyhow::anyhow!("invalid --models item {item:?}: expected D:SIGMA"))?;
        let d: f64 = d
            .trim()
            .parse()
            .with_context(|| format!("invalid cell diameter in --models item {item:?}"))?;
        let sg = match sg.trim() {
            "thin" | "none" | "0" => None,
            x => Some(
                x.parse::<f64>()
                    .with_context(|| format!("invalid sigma in --models item {item:?}"))?,
            ),
        };
        out.push((d, sg));
    }
    Ok(out)
}

fn format_of(path: &Path, given: Format) -> Format {
    if fits::is_fits_path(path) {
        Format::Fits
    } else {
        given
    }
}

/// The checked inputs of `simulate survey` before the network is built.
pub struct Inputs {
    /// The formats of `--like` and `--footprint`.
    pub format: Format,
    pub footprint_format: Format,
    /// The `--like` catalog and its redshifts.
    pub data: catalog::Catalog,
    pub zs: Vec<f64>,
    /// The footprint's directions (RA, Dec in degrees).
    pub dirs: Vec<(f64, f64)>,
    pub params: MockParams,
    /// The models of `--compare` (empty without it).
    pub models: Vec<(f64, Option<f64>)>,
}

/// Claims the output names, parses the flags and reads `--like` and `--footprint`.
pub fn prepare(a: &SurveyArgs) -> anyhow::Result<Inputs> {
    let names = ["survey_mock.csv", "survey_mock.fits", "manifest.json"];
    for n in names {
        voronet::output::check_writable(&a.out.join(n))?;
    }
    prepare_inputs(a)
}

/// [`prepare`] without claiming the outputs (the ranks that write nothing).
pub fn prepare_inputs(a: &SurveyArgs) -> anyhow::Result<Inputs> {
    let thickness = a.sigma.map(Thickness::new).transpose()?;
    let models = if a.compare {
        parse_models(&a.models)?
    } else {
        Vec::new()
    };
    let opts = read_options()?;
    let format = format_of(&a.like, a.format.parse()?);
    let data = catalog::read(&a.like, format, &opts)
        .with_context(|| format!("reading --like {}", a.like.display()))?;
    let zs: Vec<f64> = data.galaxies.iter().filter_map(|g| g.z).collect();
    mock::valid_redshifts(&zs).with_context(|| {
        format!(
            "--like {}: a mock needs the data's redshifts (a catalog without them can serve \
             only as --footprint)",
            a.like.display()
        )
    })?;
    let ff: Format = match &a.footprint_format {
        Some(f) => f.parse()?,
        None if format == Format::Zcat => Format::ZcatRandoms,
        None => format,
    };
    let ff = format_of(&a.footprint, ff);
    let fp = catalog::read(&a.footprint, ff, &opts)
        .with_context(|| format!("reading --footprint {}", a.footprint.display()))?;
    let dirs: Vec<(f64, f64)> = fp.galaxies.iter().map(|g| (g.ra, g.dec)).collect();
    let params = MockParams {
        cell_diameter: a.cell_diameter,
        thickness,
        shell_dz: a.shell_dz,
        mask_rows: a.mask_rows,
        mask_min_randoms: a.mask_min_randoms,
        edge_completeness: !a.no_edge_completeness,
        ..MockParams::new(a.seed)
    };
    Ok(Inputs {
        format,
        footprint_format: ff,
        data,
        zs,
        dirs,
        params,
        models,
    })
}

fn read_options() -> anyhow::Result<ReadOptions> {
    Ok(ReadOptions {
        cosmology: Cosmology::with_h0(100.0)?,
        ..ReadOptions::default()
    })
}

/// `simulate survey` in one process; every file is written in one output transaction
/// (none is left when a later step fails).
pub fn run(a: SurveyArgs, progress: bool) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_body(a, progress))
}

fn run_body(a: SurveyArgs, progress: bool) -> anyhow::Result<()> {
    #[cfg(feature = "mpi")]
    if let Some(m) = &a.per_rank {
        anyhow::bail!(
            "invalid --per-rank {}: per-rank catalogs are written by a distributed run (under mpirun); one process writes the catalog whole",
            m.display()
        );
    }
    let t0 = std::time::Instant::now();
    let inp = prepare(&a)?;
    let pool = super::common::pool(a.threads)?;
    let bar = super::common::progress_bar(progress, 0, "");
    bar.set_message("mock");
    let m = pool
        .install(|| mock::simulate(&inp.zs, &inp.dirs, &inp.params))
        .with_context(|| format!("--footprint {}", a.footprint.display()))?;
    let cfg = XiConfig {
        jackknife: a.jackknife,
        ..XiConfig::default()
    };
    let comparison = if a.compare {
        for n in ["survey_xi.csv", "survey_xi.png"] {
            voronet::output::check_writable(&a.out.join(n))?;
        }
        let mut all = vec![(a.cell_diameter, a.sigma)];
        for x in inp.models.iter().copied() {
            if !all.contains(&x) {
                all.push(x);
            }
        }
        let d = voronet::correlation::survey::SkyPoints::of(&inp.data, true);
        let dp = DataPoints {
            pos: &d.pos,
            ra: &d.ra,
            z: &d.z,
            weights: Some(&d.w),
        };
        let c = pool.install(|| {
            mock::compare(&dp, &inp.dirs, &all, &inp.params, &cfg, &[&m], true, |s| {
                if progress {
                    eprintln!("{s}");
                }
            })
        })?;
        Some(c)
    } else {
        None
    };
    finish(
        &a,
        &inp,
        &m,
        comparison.as_ref(),
        pool.current_num_threads(),
        t0,
        None,
    )
}

/// Writes the mock's files (and the comparison's) into `--out` and prints the summary
/// (`distributed`: the ranks' figures, added to the JSON).
pub fn finish(
    a: &SurveyArgs,
    inp: &Inputs,
    m: &mock::MockResult,
    comparison: Option<&mock::Comparison>,
    threads: usize,
    t0: std::time::Instant,
    distributed: Option<serde_json::Value>,
) -> anyhow::Result<()> {
    let parameters = parameters(a, inp);
    let cat = voronet::surveys::to_catalog(
        &m.galaxies,
        &format!("voronet simulate survey (like {})", a.like.display()),
        Axes::Equatorial,
        100.0,
        None,
        inp.data.m_sun,
    )?;
    let extra = header(m, &parameters);
    let mut outputs = Vec::new();
    for n in ["survey_mock.csv", "survey_mock.fits"] {
        catalog::writers::write_by_extension(&cat, &a.out.join(n), &extra)?;
        outputs.push(n.to_string());
    }
    let out = finish_with(
        a,
        inp,
        m,
        comparison,
        threads,
        t0,
        distributed,
        &parameters,
        outputs,
    )?;
    print_summary(a, m, comparison, &out)
}

/// The `parameters` object of the manifest, the catalog's header and the JSON summary.
pub fn parameters(a: &SurveyArgs, inp: &Inputs) -> serde_json::Value {
    let (format, ff, params) = (inp.format, inp.footprint_format, &inp.params);
    serde_json::json!({
        "like": a.like.display().to_string(), "format": format.name(),
        "footprint": a.footprint.display().to_string(), "footprint_format": ff.name(),
        "seed": a.seed, "cell_diameter_mpc_h": a.cell_diameter, "sigma_mpc_h": a.sigma,
        "shell_dz": a.shell_dz, "mask_rows": a.mask_rows, "mask_cols": params.mask_cols(),
        "mask_min_randoms": a.mask_min_randoms, "edge_completeness": params.edge_completeness, "margin_cells": params.margin_cells,
        "pilot_tries": params.pilot_tries, "distances": "D = c z / (100 km/s/Mpc), Mpc/h",
        "compare": a.compare, "models": if a.compare { Some(&a.models) } else { None },
        "jackknife": a.jackknife,
    })
}

/// The header lines of the catalog (`survey_mock.csv`, `.fits` and the per-rank parts).
pub fn header(m: &mock::MockResult, parameters: &serde_json::Value) -> Vec<(String, String)> {
    vec![
        (
            "command".to_string(),
            format!("voronet {} simulate survey", env!("CARGO_PKG_VERSION")),
        ),
        ("parameters".to_string(), parameters.to_string()),
        (
            "mock".to_string(),
            serde_json::to_string(&m.stats).expect("stats serialise"),
        ),
        (
            "network".to_string(),
            format!(
                "{} Poisson seeds in the walled cube [-{h}, {h}]^3 Mpc/h about the observer; tag = face index",
                m.seeds,
                h = m.half_side
            ),
        ),
    ]
}

/// [`finish`] after the catalog files (`outputs`): the comparison's files, the run manifest
/// and the summary.
#[allow(clippy::too_many_arguments)]
pub fn finish_with(
    a: &SurveyArgs,
    inp: &Inputs,
    m: &mock::MockResult,
    comparison: Option<&mock::Comparison>,
    threads: usize,
    t0: std::time::Instant,
    distributed: Option<serde_json::Value>,
    parameters: &serde_json::Value,
    mut outputs: Vec<String>,
) -> anyhow::Result<serde_json::Value> {
    let dirs = &inp.dirs;
    if let Some(c) = comparison {
        voronet::plots::mock::write_comparison_csv(
            c,
            &a.out.join("survey_xi.csv"),
            &[
                format!(
                    "voronet {} simulate survey --compare",
                    env!("CARGO_PKG_VERSION")
                ),
                format!("parameters: {parameters}"),
            ],
        )?;
        let fig = voronet::plots::mock::comparison_plot(
            c,
            &format!(
                "xi(s): {} and Voronoi-face mocks",
                a.like
                    .file_name()
                    .map_or("data".into(), |f| f.to_string_lossy())
            ),
        );
        voronet::plots::save(&fig, &a.out.join("survey_xi"), 1000, 720)?;
        outputs.extend(["survey_xi.csv", "survey_xi.png", "survey_xi.svg"].map(String::from));
    }
    let elapsed = t0.elapsed().as_secs_f64();
    let mut manifest = voronet::output::Manifest::new("simulate survey", parameters.clone());
    manifest.outputs = outputs.clone();
    manifest.elapsed_s = elapsed;
    manifest.write(&a.out.join("manifest.json"))?;
    outputs.push("manifest.json".into());
    let rows = comparison.map(|c| {
        c.rows
            .iter()
            .map(|r| {
                serde_json::json!({
                    "label": r.label, "cell_diameter": r.cell_diameter, "sigma": r.sigma,
                    "galaxies": r.galaxies, "s0": r.fit.map(|f| f.r0), "s0_err": r.fit.map(|f| f.sigma_r0),
                    "gamma": r.fit.map(|f| f.gamma), "gamma_err": r.fit.map(|f| f.sigma_gamma),
                    "chi2": r.chi2.map(|x| x.chi2), "chi2_both": r.chi2.map(|x| x.chi2_both),
                    "chi2_bins": r.chi2.map(|x| x.bins), "simulate_s": r.simulate_s, "count_s": r.count_s,
                    "tessellate_area_sample_s": r.stages_s,
                })
            })
            .collect::<Vec<_>>()
    });
    let mut out = serde_json::json!({
            "galaxies": m.stats.galaxies, "z_median": m.stats.z_median,
            "like_galaxies": m.stats.like_galaxies, "like_z_median": m.stats.like_z_median,
            "sky_fraction": m.stats.sky_fraction,
            "z_min": m.z_stats.z_min, "z_max": m.z_stats.z_max, "z_ave": m.z_stats.z_ave,
            "shells": m.counts.len(), "dropped_shells": m.dropped_shells,
            "law_mass_dropped": m.law_mass_dropped, "mask_edge_fraction": m.mask_edge_fraction,
            "footprint_directions": dirs.len(), "footprint_directions_in_mask": m.footprint_directions,
            "seeds": m.seeds, "half_side": m.half_side, "face_area": m.face_area, "pieces": m.pieces,
            "redraw_rounds": m.redraw_rounds, "redrawn": m.redrawn,
            "tessellate_s": m.tessellate_s, "area_s": m.area_s, "sample_s": m.sample_s,
            "comparison": rows, "outputs": outputs, "elapsed_s": elapsed,
            "threads": threads, "parameters": parameters,
    });
    if let Some(d) = distributed {
        out["distributed"] = d;
    }
    Ok(out)
}

/// Prints the summary `out` of [`finish_with`]: the JSON object with `--json`, else lines on
/// stderr.
pub fn print_summary(
    a: &SurveyArgs,
    m: &mock::MockResult,
    comparison: Option<&mock::Comparison>,
    out: &serde_json::Value,
) -> anyhow::Result<()> {
    if a.json {
        println!("{}", serde_json::to_string(out)?);
    } else {
        let elapsed = out["elapsed_s"].as_f64().unwrap_or(0.0);
        let outputs: Vec<&str> = out["outputs"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|x| x.as_str())
            .collect();
        eprintln!(
            "{} mock galaxies (data: {}), z median {:.4} (data {:.4}), sky fraction {:.4}, {} seeds, {:.1} s",
            m.stats.galaxies,
            m.stats.like_galaxies,
            m.stats.z_median,
            m.stats.like_z_median,
            m.stats.sky_fraction,
            m.seeds,
            elapsed
        );
        if let Some(c) = comparison {
            for r in &c.rows {
                eprintln!(
                    "{:45} s0 = {:>7} gamma = {:>6} chi2 = {}",
                    r.label,
                    r.fit.map_or("-".into(), |f| format!("{:.2}", f.r0)),
                    r.fit.map_or("-".into(), |f| format!("{:.2}", f.gamma)),
                    r.chi2
                        .map_or("-".into(), |x| format!("{:.1} / {} bins", x.chi2, x.bins))
                );
            }
        }
        eprintln!("wrote {} into {}", outputs.join(", "), a.out.display());
    }
    Ok(())
}
