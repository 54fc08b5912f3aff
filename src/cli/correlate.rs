//! `voronet correlate` (xi(r) of a catalog, points file or the thick-face simulation) and
//! `voronet paircount` (raw counts of unordered pairs).

use std::path::{Path, PathBuf};
use voronet::catalog::{self, Cosmology, Format, ReadOptions, fits};
use voronet::correlation::randoms::{Footprint, Radial, sky, to_cartesian, uniform_box};
use voronet::correlation::survey::{Measurement, SkyPoints, measure, ra_regions};
use voronet::correlation::thick::{LocalParams, Method, local_analysis};
use voronet::correlation::*;

/// Arguments of `voronet correlate`.
#[derive(Debug, clap::Args)]
pub struct CorrelateArgs {
    /// Data file: `x y z [w]` points (format xyz) or a catalog (see --format). Not needed with
    /// --simulate. Files named *.fits, *.fit, *.fts (optionally .gz, optionally with an HDU
    /// `FILE.fits[NAME]`) are FITS tables: points from X_MPC,Y_MPC,Z_MPC or X,Y,Z columns
    /// with format xyz, sky catalogs (RA, DEC and, except for randoms, Z) with any catalog format.
    #[arg(required_unless_present_any = ["simulate", "data_flag"])]
    pub data: Option<PathBuf>,
    /// The data file as an option (as in paircount), instead of the positional argument.
    #[arg(long = "data", value_name = "FILE", conflicts_with = "data")]
    pub data_flag: Option<PathBuf>,
    /// Data format: xyz (Cartesian points), or a catalog format: zcat, csv, fits, 2dfgrs, rc3,
    /// 2mrs-ned (positions from RA, Dec and D = c z / H0).
    #[arg(long, short = 'f', default_value = "xyz")]
    pub format: String,
    /// Randoms: a file (format from --randoms-format) or a number N of randoms to generate
    /// (uniform in the data's bounding box for xyz; for catalogs uniform on the sky inside the
    /// data's RA/Dec range, redshifts following --random-z).
    #[arg(long)]
    pub randoms: Option<String>,
    /// Randoms file format (default: zcat-randoms for zcat data, else the data's format).
    #[arg(long)]
    pub randoms_format: Option<String>,
    /// Radial law of catalog randoms: nz (follow the data's N(z), standard) or z2 (the
    /// paper's p(z) ~ z^2 between the data's z limits).
    #[arg(long, default_value = "nz")]
    pub random_z: String,
    /// Estimator: natural (DD/RR - 1) or ls (Landy-Szalay).
    #[arg(long, default_value = "ls")]
    pub estimator: String,
    /// Number of bins.
    #[arg(long, default_value_t = 20, value_parser = voronet::limits::parse_count)]
    pub bins: usize,
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub rmin: f64,
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true)]
    pub rmax: f64,
    /// Linear bins (default logarithmic; linear allows --rmin 0).
    #[arg(long)]
    pub linear: bool,
    /// Periodic cube [0, L]^3 (minimum image); without randoms RR is then analytic.
    #[arg(long, allow_hyphen_values = true)]
    pub periodic: Option<f64>,
    /// Jackknife errors over K regions (equal-random slabs in RA for catalogs, in x for xyz).
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub jackknife: Option<usize>,
    /// Hubble constant for catalog distances; 100 gives Mpc/h (D = c z / 100).
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true)]
    pub h0: f64,
    /// Power-law fit range [Mpc or Mpc/h] (default: the whole bin range).
    #[arg(long, allow_hyphen_values = true)]
    pub fit_min: Option<f64>,
    #[arg(long, allow_hyphen_values = true)]
    pub fit_max: Option<f64>,
    /// Run the paper's local analysis instead of reading data: thick-exact (exact distance to
    /// the nearest face), thick-grid (exact distance at the 60^3 grid points) or thick-pixels
    /// (the paper's P(i,j,k): distance to the nearest face pixel of the 60^3 lattice).
    #[arg(long)]
    pub simulate: Option<String>,
    /// Galaxies of the simulation.
    #[arg(long, default_value_t = 20_000, value_parser = voronet::limits::parse_count)]
    pub galaxies: usize,
    /// RNG seed (randoms, simulation).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Cells of the pair counter are r_max/refine wide (0: automatic).
    #[arg(long, default_value_t = 0)]
    pub refine: usize,
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub threads: Option<usize>,
    /// Write the bins as CSV (header echoes the parameters).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write a log-log figure STEM.png / STEM.svg with errors and the fitted power law.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `voronet paircount`.
#[derive(Debug, clap::Args)]
pub struct PaircountArgs {
    /// Points file, whitespace-separated `x y z` lines, or a FITS table (*.fits, *.fit, *.fts,
    /// optionally .gz) with X_MPC,Y_MPC,Z_MPC or X,Y,Z columns.
    #[arg(long)]
    pub data: PathBuf,
    /// Second points file: adds DR (cross) and RR (its auto) counts.
    #[arg(long)]
    pub randoms: Option<PathBuf>,
    #[arg(long, allow_hyphen_values = true)]
    pub rmin: f64,
    #[arg(long, allow_hyphen_values = true)]
    pub rmax: f64,
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub nbins: usize,
    /// Logarithmic bins (default linear).
    #[arg(long)]
    pub log: bool,
    #[arg(long, allow_hyphen_values = true)]
    pub periodic: Option<f64>,
    /// Cells of the pair counter are r_max/refine wide (0: automatic).
    #[arg(long, default_value_t = 0)]
    pub refine: usize,
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub threads: Option<usize>,
    #[arg(long)]
    pub json: bool,
}

/// Points `x y z [w]` of a file: optional fourth column as weights.
/// Points and optional weights.
type Points = (Vec<[f64; 3]>, Option<Vec<f64>>);

fn read_xyz(path: &Path, periodic: Option<f64>) -> anyhow::Result<Points> {
    let (pts, w, lines) = if fits::is_fits_path(path) {
        let (p, w) = fits::read_points(path)?;
        let rows = (1..=p.len()).collect();
        (p, w, rows)
    } else {
        let text = voronet::input::read_text(path)?;
        voronet::seeds::parse_points_lines(&text, path, true)?
    };
    // With --periodic L every point must lie in [0, L]^3: named by file:line (FITS: row).
    if let Some(l) = periodic {
        for (p, &ln) in pts.iter().zip(&lines) {
            if let Some(d) = (0..3).find(|&d| !(p[d] >= 0.0 && p[d] <= l)) {
                let at = if fits::is_fits_path(path) {
                    format!("{} row {ln}", path.display())
                } else {
                    format!("{}:{ln}", path.display())
                };
                anyhow::bail!(
                    "{at}: point ({}, {}, {}) has {} = {} outside the periodic box [0, {}]^3 of \
                     --periodic {}",
                    p[0],
                    p[1],
                    p[2],
                    ["x", "y", "z"][d],
                    p[d],
                    l,
                    l
                );
            }
        }
    }
    Ok((pts, w))
}

fn read_sky(path: &Path, format: Format, h0: f64, need_z: bool) -> anyhow::Result<SkyPoints> {
    let opts = ReadOptions {
        cosmology: Cosmology::with_h0(h0)?,
        ..ReadOptions::default()
    };
    Ok(SkyPoints::of(&catalog::read(path, format, &opts)?, need_z))
}

/// The format of a catalog file: FITS when its name says so, else `given`.
fn catalog_format(path: &Path, given: Format) -> Format {
    if fits::is_fits_path(path) {
        Format::Fits
    } else {
        given
    }
}

fn bins_of(a: &CorrelateArgs) -> voronet::Result<Bins> {
    if a.linear {
        Bins::linear(a.rmin, a.rmax, a.bins)
    } else {
        Bins::log(a.rmin, a.rmax, a.bins)
    }
}

fn boundary(periodic: Option<f64>) -> Boundary {
    periodic.map_or(Boundary::Walled, Boundary::Periodic)
}

/// x-slab labels with equal numbers of randoms (xyz data).
fn x_regions(d: &[[f64; 3]], r: &[[f64; 3]], k: usize) -> voronet::Result<(Vec<u32>, Vec<u32>)> {
    let xd: Vec<f64> = d.iter().map(|p| p[0]).collect();
    let xr: Vec<f64> = r.iter().map(|p| p[0]).collect();
    ra_regions(&xd, &xr, k)
}

/// The count or file of `--randoms`: a count (`20000`, `1e6`) within the memory limit, else
/// an existing file.
enum RandomsSpec {
    Count(usize),
    File(PathBuf),
}

fn randoms_spec(s: &str) -> anyhow::Result<RandomsSpec> {
    match voronet::limits::parse_count(s) {
        Ok(n) => Ok(RandomsSpec::Count(voronet::limits::size_mem(
            "--randoms",
            n,
            1,
            voronet::limits::BYTES_PER_POINT,
            "random point",
            None,
        )?)),
        Err(why) => {
            let p = PathBuf::from(s);
            let base = fits::split_spec(&p).0;
            if base.exists() {
                Ok(RandomsSpec::File(p))
            } else {
                anyhow::bail!(
                    "invalid --randoms {s}: neither a count of randoms to generate ({why}) nor an existing file"
                )
            }
        }
    }
}

/// `--periodic L`: a positive side in the box range, and `--rmax <= L/2` (minimum image).
fn periodic_rmax(l: f64, rmax: f64) -> anyhow::Result<()> {
    use voronet::limits as lim;
    lim::side("--periodic", l)?;
    if rmax > 0.5 * l {
        anyhow::bail!(
            "invalid --rmax {} with --periodic {}: at most half the periodic side, {} (minimum \
             image)",
            lim::num(rmax),
            lim::num(l),
            lim::num(0.5 * l)
        );
    }
    Ok(())
}

/// Flag checks of `correlate` before any work: sizes, finite parameters, ranges, and flags
/// that the chosen mode would ignore.
fn check_correlate(a: &CorrelateArgs) -> anyhow::Result<()> {
    use voronet::limits as l;
    if let Some(k) = a.jackknife {
        l::size_in(
            "--jackknife",
            k,
            2,
            l::MAX_JACKKNIFE,
            "regions are jackknife resamplings",
        )?;
    }
    l::bins("--bins", a.bins, 1, a.jackknife)?;
    l::separations(a.rmin, a.rmax, !a.linear)?;
    l::size_in(
        "--refine",
        a.refine,
        0,
        8,
        "cells r_max/refine wide; 0 is automatic",
    )?;
    if let Some(p) = a.periodic {
        periodic_rmax(p, a.rmax)?;
    }
    l::within("--h0", a.h0, 1.0, 10_000.0)?;
    for (f, v) in [("--fit-min", a.fit_min), ("--fit-max", a.fit_max)] {
        if let Some(v) = v {
            l::non_negative(f, v)?;
        }
    }
    if let (Some(lo), Some(hi)) = (a.fit_min, a.fit_max) {
        l::range("--fit-min", lo, "--fit-max", hi)?;
    }
    if a.simulate.is_some() {
        l::size_mem(
            "--galaxies",
            a.galaxies,
            2,
            l::BYTES_PER_POINT,
            "galaxy",
            None,
        )?;
        if let Some(d) = a.data.as_ref().or(a.data_flag.as_ref()) {
            anyhow::bail!(
                "--simulate runs the thick-face simulation and reads no data: drop {} (or drop --simulate to measure that file)",
                d.display()
            );
        }
        for (flag, given) in [
            ("--randoms", a.randoms.is_some()),
            ("--randoms-format", a.randoms_format.is_some()),
            ("--jackknife", a.jackknife.is_some()),
            ("--periodic", a.periodic.is_some()),
        ] {
            if given {
                anyhow::bail!(
                    "{flag} does not apply to --simulate (the simulation draws its own Poisson \
                     sample of equal size in its walled box)"
                );
            }
        }
    }
    Ok(())
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run_correlate(a: CorrelateArgs) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_correlate_body(a))
}

fn run_correlate_body(a: CorrelateArgs) -> anyhow::Result<()> {
    if let Some(p) = &a.out {
        voronet::output::claim("--out", p)?;
    }
    if let Some(p) = &a.plot {
        voronet::output::claim_figure("--plot", p)?;
    }
    let est: Estimator = a.estimator.parse()?;
    check_correlate(&a)?;
    let bins = bins_of(&a)?;
    let pool = super::common::pool(a.threads)?;
    let cfg = Config {
        boundary: boundary(a.periodic),
        refine: a.refine,
    };
    let fit_min = a.fit_min.unwrap_or(bins.rmin());
    let fit_max = a.fit_max.unwrap_or(bins.rmax());
    let t0 = std::time::Instant::now();
    let (m, label, nd, nr): (Measurement, String, usize, usize) = if let Some(sim) = &a.simulate {
        let method = match sim.as_str() {
            "thick-exact" => Method::Exact,
            "thick-grid" => Method::Grid { pixels: 60 },
            "thick-pixels" => Method::Pixels { pixels: 60 },
            _ => anyhow::bail!(
                "invalid --simulate {sim:?}: expected thick-exact, thick-grid or thick-pixels"
            ),
        };
        let mut p = LocalParams::paper(method, a.seed);
        p.galaxies = a.galaxies;
        let res = pool.install(|| local_analysis(&p))?;
        // Re-measure with the requested bins/estimator on the simulated galaxies (walled box).
        let lo = res
            .galaxies
            .iter()
            .fold([f64::INFINITY; 3], |m, q| [0, 1, 2].map(|d| m[d].min(q[d])));
        let hi = res.galaxies.iter().fold([f64::NEG_INFINITY; 3], |m, q| {
            [0, 1, 2].map(|d| m[d].max(q[d]))
        });
        let r = uniform_box(res.galaxies.len(), lo, hi, a.seed.wrapping_add(7))?;
        let m = pool.install(|| {
            measure(
                est,
                &Sample::new(&res.galaxies),
                Some(&Sample::new(&r)),
                &bins,
                &cfg,
            )
        })?;
        (m, format!("simulation {sim}"), res.galaxies.len(), r.len())
    } else {
        let path = a.data.as_ref().or(a.data_flag.as_ref());
        let path = path.expect("clap requires data");
        let label = path.display().to_string();
        if a.format == "xyz" {
            let (d, dw) = read_xyz(path, a.periodic)?;
            let (r, rw) = match &a.randoms {
                None => (None, None),
                Some(s) => match randoms_spec(s)? {
                    RandomsSpec::Count(n) => {
                        let (lo, hi) = match a.periodic {
                            Some(l) => ([0.0; 3], [l; 3]),
                            None => (
                                d.iter().fold([f64::INFINITY; 3], |m, q| {
                                    [0, 1, 2].map(|k| m[k].min(q[k]))
                                }),
                                d.iter().fold([f64::NEG_INFINITY; 3], |m, q| {
                                    [0, 1, 2].map(|k| m[k].max(q[k]))
                                }),
                            ),
                        };
                        if let Some(d) = (0..3).find(|&k| lo[k] >= hi[k]) {
                            anyhow::bail!(
                                "invalid --randoms {s}: the data's bounding box is flat in {} \
                                 ({} = {} for every point), so uniform randoms have no volume \
                                 to fill: give a randoms file or --periodic L",
                                ["x", "y", "z"][d],
                                ["x", "y", "z"][d],
                                lo[d]
                            );
                        }
                        (Some(uniform_box(n, lo, hi, a.seed)?), None)
                    }
                    RandomsSpec::File(f) => {
                        let (r, w) = read_xyz(&f, a.periodic)?;
                        (Some(r), w)
                    }
                },
            };
            let regions = match (a.jackknife, &r) {
                (Some(k), Some(r)) => Some(x_regions(&d, r, k)?),
                (Some(_), None) => anyhow::bail!("--jackknife needs --randoms"),
                _ => None,
            };
            let ds = Sample {
                pos: &d,
                weights: dw.as_deref(),
                regions: regions.as_ref().map(|x| x.0.as_slice()),
            };
            let m = match &r {
                Some(r) => {
                    let rs = Sample {
                        pos: r,
                        weights: rw.as_deref(),
                        regions: regions.as_ref().map(|x| x.1.as_slice()),
                    };
                    pool.install(|| measure(est, &ds, Some(&rs), &bins, &cfg))?
                }
                None => pool.install(|| measure(est, &ds, None, &bins, &cfg))?,
            };
            let nr = r.as_ref().map_or(0, |r| r.len());
            (m, label, d.len(), nr)
        } else {
            let format = catalog_format(path, a.format.parse()?);
            let d = read_sky(path, format, a.h0, true)?;
            if d.pos.len() < 2 {
                anyhow::bail!(
                    "{}: {} galaxies with a redshift (z > 0): the data need at least 2 (a \
                     catalog without redshifts can serve only as --randoms)",
                    path.display(),
                    d.pos.len()
                );
            }
            let (dpos, dw, dra, dz) = (&d.pos, &d.w, &d.ra, &d.z);
            let per_z = Cosmology::with_h0(a.h0)?.distance_mpc(1.0);
            let radial = match a.random_z.as_str() {
                "nz" => Radial::nz_of(dz, 100)?,
                "z2" => {
                    let lo = dz.iter().cloned().fold(f64::INFINITY, f64::min);
                    let hi = dz.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                    Radial::Z2 {
                        z_min: lo,
                        z_max: hi,
                    }
                }
                o => anyhow::bail!("invalid --random-z {o:?}: expected nz or z2"),
            };
            let rs_spec = a
                .randoms
                .clone()
                .ok_or_else(|| anyhow::anyhow!("catalog data need --randoms FILE or N"))?;
            let (rpos, rra) = match randoms_spec(&rs_spec)? {
                RandomsSpec::Count(n) => {
                    let fp = Footprint {
                        ra_min: dra.iter().cloned().fold(f64::INFINITY, f64::min),
                        ra_max: dra.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                        dec_min: d.dec.iter().cloned().fold(f64::INFINITY, f64::min),
                        dec_max: d.dec.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                    };
                    let pts = sky(n, &fp, &radial, a.seed)?;
                    let ra = pts.iter().map(|p| p.0).collect();
                    (to_cartesian(&pts, per_z), ra)
                }
                RandomsSpec::File(_) => {
                    let rf: Format = match &a.randoms_format {
                        Some(f) => f.parse()?,
                        None if format == Format::Zcat => Format::ZcatRandoms,
                        None => format,
                    };
                    let rf = catalog_format(Path::new(&rs_spec), rf);
                    let r = read_sky(Path::new(&rs_spec), rf, a.h0, false)?;
                    // Randoms without redshifts get them from the radial law.
                    (r.place(&radial, per_z, a.seed)?, r.ra)
                }
            };
            let regions = a.jackknife.map(|k| ra_regions(dra, &rra, k)).transpose()?;
            let ds = Sample {
                pos: dpos,
                weights: Some(dw),
                regions: regions.as_ref().map(|x| x.0.as_slice()),
            };
            let rs = Sample {
                pos: &rpos,
                weights: None,
                regions: regions.as_ref().map(|x| x.1.as_slice()),
            };
            let m = pool.install(|| measure(est, &ds, Some(&rs), &bins, &cfg))?;
            (m, label, dpos.len(), rpos.len())
        }
    };
    let fit = match fit_power_law(&m.bins, fit_min, fit_max) {
        Ok(f) => Some(f),
        Err(e) if a.fit_min.is_some() || a.fit_max.is_some() => {
            anyhow::bail!("power-law fit over --fit-min {fit_min} --fit-max {fit_max}: {e}")
        }
        Err(e) => {
            eprintln!("voronet: note: no power-law fit over [{fit_min}, {fit_max}]: {e}");
            None
        }
    };
    let elapsed = t0.elapsed().as_secs_f64();
    let params = serde_json::json!({
        "data": label, "format": a.format, "randoms": a.randoms, "random_z": a.random_z,
        "estimator": a.estimator, "nbins": a.bins, "rmin": a.rmin, "rmax": a.rmax,
        "linear": a.linear, "periodic": a.periodic, "jackknife": a.jackknife, "h0": a.h0,
        "seed": a.seed, "refine": a.refine, "galaxies": nd, "random_points": nr,
    });
    if let Some(p) = &a.out {
        voronet::output::write_atomic(p, |w| {
            writeln!(w, "# voronet {} correlate", env!("CARGO_PKG_VERSION"))?;
            writeln!(w, "# parameters: {params}")?;
            writeln!(w, "rmin,rmax,r,dd,dr,rr,xi,xi_err_poisson,xi_err_jack")?;
            for b in &m.bins {
                writeln!(
                    w,
                    "{:e},{:e},{:e},{:e},{},{:e},{:e},{:e},{}",
                    b.rmin,
                    b.rmax,
                    b.r,
                    b.dd,
                    b.dr.map_or(String::new(), |x| format!("{x:e}")),
                    b.rr,
                    b.xi,
                    b.xi_err_poisson,
                    b.xi_err_jack.map_or(String::new(), |x| format!("{x:e}"))
                )?;
            }
            Ok(())
        })?;
    }
    if let Some(stem) = &a.plot {
        let plot = voronet::paper::correlation::xi_plot(
            &format!("xi(r): {label}"),
            "r",
            &[("data", &m.bins)],
            fit.as_ref(),
            &[],
        );
        voronet::plots::save(&plot, stem, 900, 650)?;
    }
    let out = serde_json::json!({
        "bins": m.bins.iter().map(|b| serde_json::json!({
            "rmin": b.rmin, "rmax": b.rmax, "r": b.r, "dd": b.dd, "dr": b.dr, "rr": b.rr,
            "xi": b.xi, "xi_err": b.err(), "xi_err_poisson": b.xi_err_poisson, "xi_err_jack": b.xi_err_jack,
        })).collect::<Vec<_>>(),
        "r0": fit.map(|f| f.r0), "r0_err": fit.map(|f| f.sigma_r0),
        "gamma": fit.map(|f| f.gamma), "gamma_err": fit.map(|f| f.sigma_gamma),
        "fit": fit,
        "pairs_per_s": m.pairs_per_s,
        "count_s": m.elapsed_s,
        "elapsed_s": elapsed,
        "threads": pool.current_num_threads(),
        "parameters": params,
    });
    if a.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        for b in &m.bins {
            eprintln!(
                "{:10.4} {:10.4}  xi = {:12.5e} +- {:10.3e}",
                b.rmin,
                b.rmax,
                b.xi,
                b.err()
            );
        }
        if let Some(f) = fit {
            eprintln!(
                "power law: r0 = {:.3} +- {:.3}, gamma = {:.3} +- {:.3}",
                f.r0, f.sigma_r0, f.gamma, f.sigma_gamma
            );
        }
        eprintln!("{:.3e} pairs/s, {:.3} s", m.pairs_per_s, elapsed);
    }
    Ok(())
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run_paircount(a: PaircountArgs) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_paircount_body(a))
}

fn run_paircount_body(a: PaircountArgs) -> anyhow::Result<()> {
    {
        use voronet::limits as l;
        l::bins("--nbins", a.nbins, 1, None)?;
        l::separations(a.rmin, a.rmax, a.log)?;
        l::size_in(
            "--refine",
            a.refine,
            0,
            8,
            "cells r_max/refine wide; 0 is automatic",
        )?;
        if let Some(p) = a.periodic {
            periodic_rmax(p, a.rmax)?;
        }
    }
    let bins = if a.log {
        Bins::log(a.rmin, a.rmax, a.nbins)?
    } else {
        Bins::linear(a.rmin, a.rmax, a.nbins)?
    };
    let cfg = Config {
        boundary: boundary(a.periodic),
        refine: a.refine,
    };
    let pool = super::common::pool(a.threads)?;
    let d = read_xyz(&a.data, a.periodic)?.0;
    let r = match &a.randoms {
        Some(p) => Some(read_xyz(p, a.periodic)?.0),
        None => None,
    };
    let t0 = std::time::Instant::now();
    let dd = pool.install(|| count_auto(&Sample::new(&d), &bins, &cfg))?;
    let (dr, rr) = match &r {
        Some(r) => (
            Some(pool.install(|| count_cross(&Sample::new(&d), &Sample::new(r), &bins, &cfg))?),
            Some(pool.install(|| count_auto(&Sample::new(r), &bins, &cfg))?),
        ),
        None => (None, None),
    };
    let elapsed = t0.elapsed().as_secs_f64();
    let total =
        dd.total() + dr.as_ref().map_or(0, |c| c.total()) + rr.as_ref().map_or(0, |c| c.total());
    let e = bins.edges();
    let rows: Vec<_> = (0..bins.len())
        .map(|k| {
            serde_json::json!({
                "rmin": e[k], "rmax": e[k + 1], "dd": dd.counts[k],
                "dr": dr.as_ref().map(|c| c.counts[k]), "rr": rr.as_ref().map(|c| c.counts[k]),
            })
        })
        .collect();
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&serde_json::json!({
                "bins": rows, "data_points": d.len(), "random_points": r.as_ref().map(|r| r.len()),
                "periodic": a.periodic, "pairs_per_s": total as f64 / elapsed.max(1e-12),
                "elapsed_s": elapsed, "distances_evaluated": dd.evaluated, "threads": pool.current_num_threads(),
            }))?
        );
    } else {
        println!("# rmin rmax dd{}", if r.is_some() { " dr rr" } else { "" });
        for k in 0..bins.len() {
            match (&dr, &rr) {
                (Some(x), Some(y)) => println!(
                    "{} {} {} {} {}",
                    e[k],
                    e[k + 1],
                    dd.counts[k],
                    x.counts[k],
                    y.counts[k]
                ),
                _ => println!("{} {} {}", e[k], e[k + 1], dd.counts[k]),
            }
        }
    }
    Ok(())
}
