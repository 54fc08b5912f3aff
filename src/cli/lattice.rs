//! `voronet lattice` (the paper's pixel method: labels, lattice volumes, face pixels, the middle
//! cut) and `voronet crosscheck` (lattice against exact engine, with convergence orders).

use super::common::progress_bar;
use anyhow::Context;
use std::path::PathBuf;
use voronet::lattice::{
    self, Labeller, Lattice, NearestSeed, Rasteriser, crosscheck, format::LabelWriter,
};
use voronet::output::{claim, write_atomic};
use voronet::paper::lattice::{MiddleCut, Strips};
use voronet::presets::NetworkPreset;
use voronet::tessellate::{Domain, Options, Tessellation};

/// The paper's network parameters: N_s Poisson seeds (or a points file) in a walled cube
/// `amplify` times the analysis cube of side `side`, both centred on the origin.
#[derive(Debug, Clone, clap::Args)]
pub struct NetworkArgs {
    /// Number of Poisson seeds N_s.
    #[arg(long, conflicts_with = "points", allow_negative_numbers = true)]
    pub seeds: Option<i64>,
    /// RNG seed of the Poisson seeds.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Seeds from a file (`x y z` lines), which must lie in the seeded cube.
    #[arg(long)]
    pub points: Option<PathBuf>,
    /// Side of the analysis cube (km/s for the paper's preset).
    #[arg(long, allow_hyphen_values = true)]
    pub side: Option<f64>,
    /// Ratio of the seeded cube's side to the analysis cube's side (>= 1).
    #[arg(long, default_value_t = 1.2, allow_hyphen_values = true)]
    pub amplify: f64,
}

impl NetworkArgs {
    /// The preset with defaults filled in (`default_seeds`, `default_side`), validated.
    fn preset(&self, default_seeds: usize, default_side: f64) -> anyhow::Result<NetworkPreset> {
        let seeds = match self.seeds {
            Some(n) if n <= 0 => {
                anyhow::bail!("invalid --seeds {n}: at least one seed is needed")
            }
            Some(n) => n as usize,
            None => default_seeds,
        };
        if let Some(s) = self.side {
            voronet::limits::side("--side", s)?;
        }
        voronet::limits::amplify(self.amplify)?;
        let p = NetworkPreset {
            seeds,
            side: self.side.unwrap_or(default_side),
            amplify: self.amplify,
        };
        p.validate()
            .map_err(|e| anyhow::anyhow!("{e}"))
            .with_context(|| "checking --seeds/--side/--amplify")?;
        Ok(p)
    }

    /// Seeded box, analysis box and seeds.
    fn load(&self, p: &NetworkPreset) -> anyhow::Result<(Domain, Domain, Vec<[f64; 3]>)> {
        let seeded = p.seeded_box()?;
        let analysis = p.analysis_box()?;
        let seeds = match &self.points {
            Some(f) => {
                let text = voronet::input::read_text(f).context("reading the --points file")?;
                voronet::seeds::read_points(&text, f, &seeded)?
            }
            None => voronet::seeds::try_poisson(p.seeds, &seeded, self.seed)?,
        };
        seeded.validate(&seeds)?;
        Ok((seeded, analysis, seeds))
    }

    fn parameters(&self, p: &NetworkPreset, n: usize) -> serde_json::Value {
        serde_json::json!({
            "seeds": n,
            "rng_seed": if self.points.is_none() { Some(self.seed) } else { None },
            "points": self.points.as_ref().map(|f| f.display().to_string()),
            "side": p.side,
            "amplify": p.amplify,
        })
    }
}

fn check_pixels(p: i64) -> anyhow::Result<usize> {
    if p < 2 {
        anyhow::bail!("invalid --pixels {p}: at least 2 are needed (spacing = side/(pixels-1))");
    }
    Ok(voronet::limits::lattice_pixels(
        "--pixels",
        p,
        2,
        voronet::limits::BYTES_PER_PLANE_POINT,
        "a z-plane of the streamed lattice",
    )?)
}

/// Which labeller `voronet lattice` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Exact cells scanned onto the lattice (fast).
    Raster,
    /// Nearest seed by kd-tree for every point (the paper's definition).
    Nearest,
}

/// Arguments of `voronet lattice`.
#[derive(Debug, clap::Args)]
pub struct LatticeArgs {
    #[command(flatten)]
    pub net: NetworkArgs,
    /// Lattice points per axis (the paper: 400, 500, 600).
    #[arg(long, default_value_t = 600, allow_negative_numbers = true)]
    pub pixels: i64,
    /// Labeller.
    #[arg(long, value_enum, default_value_t = Method::Raster)]
    pub method: Method,
    /// Binary label file (labels, face-pixel bitmaps, per-cell counts; docs/lattice.md).
    #[arg(long)]
    pub labels: Option<PathBuf>,
    /// Per-cell CSV: id, seed, lattice points, lattice volume, face pixels.
    #[arg(long)]
    pub volumes: Option<PathBuf>,
    /// Every lattice point as CSV (i, j, k, x, y, z, label, face); small runs only (pixels <= 128).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// The paper's "cut in the middle": PNG and SVG of the middle z-plane's face pixels (stem).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Print one JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub threads: Option<usize>,
}

/// Arguments of `voronet crosscheck`.
#[derive(Debug, clap::Args)]
pub struct CrosscheckArgs {
    #[command(flatten)]
    pub net: NetworkArgs,
    /// Lattice sizes to compare (comma-separated; doubling gives the convergence order).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "25,50,100",
        allow_negative_numbers = true
    )]
    pub pixels: Vec<i64>,
    /// Print one JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub threads: Option<usize>,
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run_lattice(a: LatticeArgs, progress: bool) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_lattice_body(a, progress))
}

fn run_lattice_body(a: LatticeArgs, progress: bool) -> anyhow::Result<()> {
    let pixels = check_pixels(a.pixels)?;
    let preset = a
        .net
        .preset(NetworkPreset::PAPER.seeds, NetworkPreset::PAPER.side)?;
    if a.csv.is_some() && pixels > 128 {
        anyhow::bail!("invalid --csv with --pixels {pixels}: CSV output is for pixels <= 128");
    }
    for (flag, p) in [
        ("--labels", &a.labels),
        ("--volumes", &a.volumes),
        ("--csv", &a.csv),
    ] {
        if let Some(p) = p {
            claim(flag, p)?;
        }
    }
    if let Some(stem) = &a.png {
        voronet::output::claim_figure("--png", stem)?;
    }
    let (seeded, analysis, seeds) = a.net.load(&preset)?;
    let pool = super::common::pool(a.threads)?;
    let lat = Lattice::over(&analysis, pixels)?;
    lat.check_inside(&seeded)?;
    let t0 = std::time::Instant::now();
    let nearest = NearestSeed::new(&seeds, lat)?;
    let raster = match a.method {
        Method::Raster => Some(pool.install(|| Rasteriser::new(&seeded, &seeds, lat, &nearest))?),
        Method::Nearest => None,
    };
    let setup_s = t0.elapsed().as_secs_f64();
    let labeller: &dyn Labeller = match &raster {
        Some(r) => r,
        None => &nearest,
    };
    let bar = progress_bar(progress, pixels as u64, "z-planes");
    let cb = |k: usize| bar.set_position(k as u64);
    let params = serde_json::json!({
        "network": a.net.parameters(&preset, seeds.len()),
        "pixels": pixels, "spacing": lat.spacing, "lo": lat.lo,
        "method": format!("{:?}", a.method).to_lowercase(),
    });
    let mid = lat.middle();
    let mut mid_face: Vec<bool> = Vec::new();
    let mut csv_rows: Vec<String> = Vec::new();
    let t1 = std::time::Instant::now();
    let mut body = |v: &lattice::PlaneView, w: Option<&mut LabelWriter>| -> std::io::Result<()> {
        if v.k == mid {
            mid_face = v.face.to_vec();
        }
        if a.csv.is_some() {
            for (at, (&l, &f)) in v.labels.iter().zip(v.face).enumerate() {
                let (i, j) = (at % pixels, at / pixels);
                let x = lat.point(i, j, v.k);
                csv_rows.push(format!(
                    "{i},{j},{},{:e},{:e},{:e},{l},{}",
                    v.k, x[0], x[1], x[2], f as u8
                ));
            }
        }
        if let Some(w) = w {
            w.plane(v)?;
        }
        Ok(())
    };
    let run = pool.install(|| -> anyhow::Result<lattice::LatticeRun> {
        match &a.labels {
            Some(path) => {
                let mut run = None;
                write_atomic(path, |f| {
                    let mut w = LabelWriter::new(f, &lat, seeds.len())?;
                    let r = lattice::stream(labeller, seeds.len(), Some(&cb), |v| {
                        body(v, Some(&mut w)).map_err(|e| voronet::Error::io(path, e))
                    })
                    .map_err(std::io::Error::other)?;
                    w.finish(&r)?;
                    run = Some(r);
                    Ok(())
                })?;
                run.context("label file written without a run")
            }
            None => Ok(lattice::stream(labeller, seeds.len(), Some(&cb), |v| {
                body(v, None).map_err(|e| voronet::Error::io("csv", e))
            })?),
        }
    })?;
    let label_s = t1.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let header = [
        format!("# voronet {} lattice", env!("CARGO_PKG_VERSION")),
        format!("# parameters: {params}"),
    ];
    if let Some(path) = &a.volumes {
        write_atomic(path, |w| {
            for h in &header {
                writeln!(w, "{h}")?;
            }
            writeln!(w, "id,x,y,z,points,lattice_volume,face_pixels")?;
            for (i, s) in seeds.iter().enumerate() {
                writeln!(
                    w,
                    "{i},{:e},{:e},{:e},{},{:e},{}",
                    s[0],
                    s[1],
                    s[2],
                    run.counts[i],
                    run.volume(i),
                    run.face_counts[i]
                )?;
            }
            Ok(())
        })?;
    }
    if let Some(path) = &a.csv {
        write_atomic(path, |w| {
            for h in &header {
                writeln!(w, "{h}")?;
            }
            writeln!(w, "i,j,k,x,y,z,label,face")?;
            for r in &csv_rows {
                writeln!(w, "{r}")?;
            }
            Ok(())
        })?;
    }
    if let Some(stem) = &a.png {
        let fig = MiddleCut {
            title: format!(
                "Cut in the middle (k = {mid}): pixels = {pixels}, N_s = {}, amplify = {}",
                seeds.len(),
                preset.amplify
            ),
            lattice: lat,
            face: mid_face,
            strips: Strips::PAPER,
            unit: "km/s".into(),
        };
        voronet::plots::save(&fig, stem, 900, 900)?;
    }
    let points = lat.len() as f64;
    let out = serde_json::json!({
        "pixels": pixels,
        "seeds": seeds.len(),
        "points": lat.len(),
        "spacing": lat.spacing,
        "method": params["method"],
        "ties": run.ties,
        "face_pixels": run.face_pixels,
        "lattice_volume_sum": run.counts.iter().sum::<u64>() as f64 * lat.voxel_volume(),
        "setup_s": setup_s,
        "label_s": label_s,
        "points_per_s": points / label_s,
        "raster": raster.as_ref().map(|r| r.stats()),
        "raster_bytes": raster.as_ref().map(|r| r.bytes()),
        "threads": pool.current_num_threads(),
        "elapsed_s": t0.elapsed().as_secs_f64(),
        "parameters": params,
    });
    if a.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        eprintln!(
            "{} points labelled ({}) in {:.2} s ({:.3e} points/s; setup {:.2} s); {} ties; {} face pixels",
            lat.len(),
            params["method"],
            label_s,
            points / label_s,
            setup_s,
            run.ties,
            run.face_pixels
        );
    }
    Ok(())
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run_crosscheck(a: CrosscheckArgs) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_crosscheck_body(a))
}

fn run_crosscheck_body(a: CrosscheckArgs) -> anyhow::Result<()> {
    let levels: Vec<usize> = a
        .pixels
        .iter()
        .map(|&p| check_pixels(p))
        .collect::<anyhow::Result<_>>()?;
    if levels.is_empty() {
        anyhow::bail!("invalid --pixels: give at least one lattice size");
    }
    let preset = a.net.preset(200, 1.0)?;
    let (seeded, analysis, seeds) = a.net.load(&preset)?;
    let pool = super::common::pool(a.threads)?;
    let t0 = std::time::Instant::now();
    let t = pool.install(|| Tessellation::new(&seeded, &seeds, &Options::default()))?;
    let mut out = Vec::new();
    for &p in &levels {
        out.push(pool.install(|| crosscheck::level(&seeded, &analysis, &seeds, &t, p))?);
    }
    let col = |f: &dyn Fn(&crosscheck::Level) -> f64| out.iter().map(f).collect::<Vec<f64>>();
    let rms = col(&|l| l.volume_rel_err_rms);
    let max = col(&|l| l.volume_rel_err_max);
    let order = crosscheck::order(&levels, &rms);
    let order_max = crosscheck::order(&levels, &max);
    let order_all = crosscheck::order(&levels, &col(&|l| l.volume_err_all_rms_over_mean));
    let js = serde_json::json!({
        "pixels": levels,
        "seeds": seeds.len(),
        "volume_rel_err_max": max,
        "volume_rel_err_rms": rms,
        "order": order,
        "order_max": order_max,
        "order_all_cells": order_all,
        "face_pixel_dist_max": col(&|l| l.face_pixel_dist_max),
        "face_pixel_dist_max_over_spacing": col(&|l| l.face_pixel_dist_max_over_spacing),
        "face_pixels": out.iter().map(|l| l.face_pixels).collect::<Vec<_>>(),
        "label_disagreements": out.iter().map(|l| l.label_disagreements).collect::<Vec<_>>(),
        "ties": out.iter().map(|l| l.ties_raster).collect::<Vec<_>>(),
        "levels": out,
        "elapsed_s": t0.elapsed().as_secs_f64(),
        "threads": pool.current_num_threads(),
        "parameters": a.net.parameters(&preset, seeds.len()),
    });
    if a.json {
        println!("{}", serde_json::to_string(&js)?);
    } else {
        for l in &out {
            eprintln!(
                "pixels {:>5}: vol. rel. err max {:.3e} rms {:.3e} ({} cells); face-pixel dist max {:.3} spacing; \
                 faces {:.3}/{:.3}; var {:.4}/{:.4}; disagreements {}, ties {}; nearest {:.2} s, raster {:.2} s",
                l.pixels,
                l.volume_rel_err_max,
                l.volume_rel_err_rms,
                l.cells_compared,
                l.face_pixel_dist_max_over_spacing,
                l.mean_faces_lattice,
                l.mean_faces_exact,
                l.var_norm_volume_lattice,
                l.var_norm_volume_exact,
                l.label_disagreements,
                l.ties_raster,
                l.nearest_s,
                l.raster_s
            );
        }
        eprintln!(
            "convergence order (interior cells): rms {order:.3}, max {order_max:.3}; \
             all cells in the cube (paper convention): rms {order_all:.3}"
        );
    }
    Ok(())
}
