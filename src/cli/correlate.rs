//! `voronet correlate` (xi(r) of a catalog, points file or the thick-face simulation) and
//! `voronet paircount` (raw counts of unordered pairs).

use std::path::{Path, PathBuf};
use voronet::correlation::input;
use voronet::correlation::survey::{Measurement, Measurement2, measure, measure_theta, measure2};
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
    /// Jackknife errors over K regions (catalogs: K equal-area sky regions, cells of RA x Dec
    /// holding equal numbers of randoms; xyz: equal-random slabs in x).
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub jackknife: Option<usize>,
    /// Jackknife regions from the randoms file's own region column (zcat randoms: the third
    /// column); each galaxy takes the region of its nearest random on the sky.
    #[arg(long, conflicts_with = "jackknife")]
    pub jackknife_column: bool,
    /// Hubble constant for catalog distances; 100 gives Mpc/h.
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true)]
    pub h0: f64,
    /// Omega_m of the flat Lambda-CDM comoving distances of catalog positions.
    #[arg(long, default_value_t = voronet::cosmology::OMEGA_M_FIDUCIAL, allow_hyphen_values = true)]
    pub omega_m: f64,
    /// Catalog distances by the paper's Hubble law D = c z / H0 instead of Lambda-CDM.
    #[arg(long, conflicts_with = "omega_m")]
    pub hubble_law: bool,
    /// Projected correlation function w_p(r_p): --bins/--rmin/--rmax are r_p bins, pi bins up
    /// to --pimax (line of sight: z axis for xyz, the pair's midpoint for catalogs).
    #[arg(long, conflicts_with_all = ["multipoles", "theta"])]
    pub wp: bool,
    #[arg(long, default_value_t = 40.0, allow_hyphen_values = true)]
    pub pimax: f64,
    /// Number of pi bins (default: unit width, pimax of them).
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub npibins: Option<usize>,
    /// Multipoles xi_0, xi_2 from xi(s, mu): --bins/--rmin/--rmax are s bins.
    #[arg(long, conflicts_with = "theta")]
    pub multipoles: bool,
    #[arg(long, default_value_t = 20, value_parser = voronet::limits::parse_count)]
    pub nmu: usize,
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub mu_max: f64,
    /// Angular w(theta) of a sky catalog (redshifts not needed): --rmin/--rmax in degrees.
    #[arg(long)]
    pub theta: bool,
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
    /// r (3D separation), rppi (r_p bins x pi bins, as Corrfunc DDrppi), smu (s bins x mu
    /// bins, DDsmu) or theta (angles between the points' directions from the origin, degrees,
    /// DDtheta).
    #[arg(long, default_value = "r")]
    pub mode: String,
    /// rppi: pi bins over [0, pimax) (pi < pimax, as Corrfunc).
    #[arg(long, allow_hyphen_values = true)]
    pub pimax: Option<f64>,
    /// rppi: number of pi bins (default: unit width, pimax of them).
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub npibins: Option<usize>,
    /// smu: number of mu bins over [0, mu_max).
    #[arg(long, default_value_t = 10, value_parser = voronet::limits::parse_count)]
    pub nmu: usize,
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub mu_max: f64,
    /// Line of sight of rppi and smu: z (the z axis, Corrfunc's theory codes) or midpoint
    /// (the direction of the pair's midpoint from the origin, Corrfunc's mocks).
    #[arg(long, default_value = "z")]
    pub los: String,
    #[arg(long, allow_hyphen_values = true)]
    pub periodic: Option<f64>,
    /// Cells of the pair counter are r_max/refine wide (0: automatic).
    #[arg(long, default_value_t = 0)]
    pub refine: usize,
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub threads: Option<usize>,
    /// Runs the counts K times in this process (the same thread pool and buffers; every run's
    /// counts must agree) and reports each run's time in `repeat_s`: `elapsed_s` stays the
    /// first (cold) run's, the later ones are warm counts (single-process runs only).
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    #[arg(long)]
    pub json: bool,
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
    let mode = Mode::of(&a)?;
    let pool = super::common::pool(a.threads)?;
    let cfg = Config {
        boundary: boundary(a.periodic),
        refine: a.refine,
    };
    let t0 = std::time::Instant::now();
    let input = pool.install(|| -> anyhow::Result<input::Input> {
        Ok(match &a.simulate {
            Some(sim) => input::simulated(sim, a.galaxies, a.seed)?,
            None => input::assemble(&input::InputSpec {
                data: a
                    .data
                    .as_ref()
                    .or(a.data_flag.as_ref())
                    .expect("clap requires data"),
                format: &a.format,
                randoms: a.randoms.as_deref(),
                randoms_format: a.randoms_format.as_deref(),
                random_z: &a.random_z,
                periodic: a.periodic,
                jackknife: a.jackknife,
                jackknife_column: a.jackknife_column,
                h0: a.h0,
                omega_m: a.omega_m,
                hubble_law: a.hubble_law,
                theta: matches!(mode, Mode::Theta),
                seed: a.seed,
            })?,
        })
    })?;
    let (label, nd, nr) = (
        input.label.clone(),
        input.d.len(),
        input.r.as_ref().map_or(0, |r| r.len()),
    );
    let ds = Sample {
        pos: &input.d,
        weights: input.dw.as_deref(),
        regions: input.regions.as_ref().map(|x| x.0.as_slice()),
    };
    let rs = input.r.as_ref().map(|r| Sample {
        pos: r,
        weights: input.rw.as_deref(),
        regions: input.regions.as_ref().map(|x| x.1.as_slice()),
    });
    let params = serde_json::json!({
        "data": label, "format": a.format, "randoms": a.randoms, "random_z": a.random_z,
        "estimator": a.estimator, "nbins": a.bins, "rmin": a.rmin, "rmax": a.rmax,
        "linear": a.linear, "periodic": a.periodic, "jackknife": a.jackknife,
        "jackknife_column": a.jackknife_column, "regions": input.regions.as_ref().map(|x| x.2),
        "h0": a.h0, "distance": if a.hubble_law { "hubble".to_string() } else { format!("flat lcdm omega_m {}", a.omega_m) },
        "mode": mode.name(), "seed": a.seed, "refine": a.refine, "galaxies": nd, "random_points": nr,
    });
    if let Mode::Bins2(b2) = &mode {
        let m = pool.install(|| measure2(est, &ds, rs.as_ref(), b2, &cfg))?;
        return write2(&a, b2, &m, params, pool.current_num_threads(), t0);
    }
    let m: Measurement = match &mode {
        Mode::Theta => {
            let rs = rs.ok_or_else(|| anyhow::anyhow!("--theta needs --randoms"))?;
            pool.install(|| measure_theta(est, &ds, &rs, &bins))?
        }
        _ => pool.install(|| measure(est, &ds, rs.as_ref(), &bins, &cfg))?,
    };
    let fit_min = a.fit_min.unwrap_or(bins.rmin());
    let fit_max = a.fit_max.unwrap_or(bins.rmax());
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
    let (lo, hi) = if matches!(mode, Mode::Theta) {
        ("theta_min", "theta_max")
    } else {
        ("rmin", "rmax")
    };
    if let Some(p) = &a.out {
        voronet::output::write_atomic(p, |w| {
            writeln!(w, "# voronet {} correlate", env!("CARGO_PKG_VERSION"))?;
            writeln!(w, "# parameters: {params}")?;
            writeln!(w, "{lo},{hi},r,dd,dr,rr,xi,xi_err_poisson,xi_err_jack")?;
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
            if matches!(mode, Mode::Theta) {
                "theta"
            } else {
                "r"
            },
            &[("data", &m.bins)],
            fit.as_ref(),
            &[],
        );
        voronet::plots::save(&plot, stem, 900, 650)?;
    }
    let out = serde_json::json!({
        "bins": m.bins.iter().map(|b| serde_json::json!({
            lo: b.rmin, hi: b.rmax, "r": b.r, "dd": b.dd, "dr": b.dr, "rr": b.rr,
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

/// What `correlate` measures.
enum Mode {
    R,
    Theta,
    Bins2(Box<Bins2>),
}

impl Mode {
    fn of(a: &CorrelateArgs) -> anyhow::Result<Mode> {
        let sky = a.format != "xyz" && a.simulate.is_none();
        let los = if sky { Los::Midpoint } else { Los::Z };
        Ok(if a.wp {
            let npi = match a.npibins {
                Some(n) => n,
                None => {
                    let n = a.pimax.round();
                    if !((1.0..=10_000.0).contains(&n) && (a.pimax - n).abs() < 1e-9) {
                        anyhow::bail!(
                            "invalid --pimax {}: unit-width pi bins need a whole number in \
                             1..=10000; give --npibins K for other widths",
                            a.pimax
                        );
                    }
                    n as usize
                }
            };
            voronet::limits::bins("--npibins", npi * a.bins, 1, a.jackknife)?;
            Mode::Bins2(Box::new(Bins2::rppi(bins_of(a)?, a.pimax, npi, los)?))
        } else if a.multipoles {
            voronet::limits::bins("--nmu", a.nmu * a.bins, 1, a.jackknife)?;
            Mode::Bins2(Box::new(Bins2::smu(bins_of(a)?, a.mu_max, a.nmu, los)?))
        } else if a.theta {
            if a.periodic.is_some() {
                anyhow::bail!("--theta counts angles on the sky: --periodic does not apply");
            }
            Mode::Theta
        } else {
            Mode::R
        })
    }
    fn name(&self) -> &'static str {
        match self {
            Mode::R => "r",
            Mode::Theta => "theta",
            Mode::Bins2(b) if b.kind == Kind::RpPi => "rppi",
            Mode::Bins2(_) => "smu",
        }
    }
}

/// Outputs of a w_p or multipoles measurement: JSON with every 2D bin's edges and counts, the
/// projected or multipole values, and CSV of the latter.
fn write2(
    a: &CorrelateArgs,
    b2: &Bins2,
    m: &Measurement2,
    params: serde_json::Value,
    threads: usize,
    t0: std::time::Instant,
) -> anyhow::Result<()> {
    let cells = bins2_json(b2, &m.dd, m.dr.as_ref(), m.rr.as_ref(), Some(&m.xi.xi));
    let (name, rows): (&str, Vec<serde_json::Value>) = match (&m.wp, &m.multipoles) {
        (Some(w), _) => ("wp", w.iter().map(|b| serde_json::json!({
            "rp_min": b.rp_min, "rp_max": b.rp_max, "rp": b.rp, "wp": b.wp, "wp_err": b.err(),
            "wp_err_poisson": b.wp_err_poisson, "wp_err_jack": b.wp_err_jack,
        })).collect()),
        (_, Some(ml)) => ("multipoles", ml.iter().map(|b| serde_json::json!({
            "s_min": b.s_min, "s_max": b.s_max, "s": b.s, "xi0": b.xi0, "xi2": b.xi2,
            "xi0_err_jack": b.xi0_err_jack, "xi2_err_jack": b.xi2_err_jack,
        })).collect()),
        _ => unreachable!("measure2 fills w_p or the multipoles"),
    };
    if let Some(p) = &a.out {
        voronet::output::write_atomic(p, |w| {
            writeln!(w, "# voronet {} correlate", env!("CARGO_PKG_VERSION"))?;
            writeln!(w, "# parameters: {params}")?;
            if let Some(v) = &m.wp {
                writeln!(w, "rp_min,rp_max,rp,wp,wp_err_poisson,wp_err_jack")?;
                for b in v {
                    writeln!(
                        w,
                        "{:e},{:e},{:e},{:e},{:e},{}",
                        b.rp_min,
                        b.rp_max,
                        b.rp,
                        b.wp,
                        b.wp_err_poisson,
                        b.wp_err_jack.map_or(String::new(), |x| format!("{x:e}"))
                    )?;
                }
            }
            if let Some(v) = &m.multipoles {
                writeln!(w, "s_min,s_max,s,xi0,xi2,xi0_err_jack,xi2_err_jack")?;
                for b in v {
                    let f = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x:e}"));
                    writeln!(
                        w,
                        "{:e},{:e},{:e},{:e},{:e},{},{}",
                        b.s_min,
                        b.s_max,
                        b.s,
                        b.xi0,
                        b.xi2,
                        f(b.xi0_err_jack),
                        f(b.xi2_err_jack)
                    )?;
                }
            }
            Ok(())
        })?;
    }
    let out = serde_json::json!({
        name: rows, "bins": cells, "pairs_per_s": m.pairs_per_s, "count_s": m.elapsed_s,
        "elapsed_s": t0.elapsed().as_secs_f64(), "threads": threads, "parameters": params,
    });
    if a.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        for r in &rows {
            eprintln!("{r}");
        }
    }
    Ok(())
}

/// Every 2D bin with its edges (`rp_min rp_max pi_min pi_max` or `s_min s_max mu_min mu_max`)
/// and counts.
fn bins2_json(
    b2: &Bins2,
    dd: &PairCounts,
    dr: Option<&PairCounts>,
    rr: Option<&PairCounts>,
    xi: Option<&[f64]>,
) -> Vec<serde_json::Value> {
    let (eo, ei) = (b2.outer.edges(), b2.inner.edges());
    let ni = b2.inner.len();
    let (o0, o1, i0, i1) = match b2.kind {
        Kind::RpPi => ("rp_min", "rp_max", "pi_min", "pi_max"),
        Kind::SMu => ("s_min", "s_max", "mu_min", "mu_max"),
    };
    (0..b2.len())
        .map(|k| {
            let (o, i) = (k / ni, k % ni);
            let mut v = serde_json::json!({
                o0: eo[o], o1: eo[o + 1], i0: ei[i], i1: ei[i + 1], "dd": dd.counts[k],
                "dd_weighted": dd.weighted[k],
            });
            if let Some(c) = dr {
                v["dr"] = c.counts[k].into();
            }
            if let Some(c) = rr {
                v["rr"] = c.counts[k].into();
            }
            if let Some(x) = xi {
                v["xi"] = x[k].into();
            }
            v
        })
        .collect()
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run_paircount(a: PaircountArgs, dist: Option<&super::common::Dist>) -> anyhow::Result<()> {
    let r = voronet::output::transaction(|| run_paircount_body(a, dist));
    #[cfg(feature = "mpi")]
    if let Some(comm) = dist {
        return Ok(comm.agree(r)?);
    }
    r
}

fn run_paircount_body(a: PaircountArgs, dist: Option<&super::common::Dist>) -> anyhow::Result<()> {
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
        if let Some(p) = a.periodic
            && a.mode == "r"
        {
            periodic_rmax(p, a.rmax)?;
        }
        l::size_in(
            "--repeat",
            a.repeat,
            1,
            1000,
            "runs of the counts in this process",
        )?;
        if a.repeat > 1 && dist.is_some() {
            anyhow::bail!("--repeat runs in a single process only: not under mpirun");
        }
    }
    let bins = if a.log {
        Bins::log(a.rmin, a.rmax, a.nbins)?
    } else {
        Bins::linear(a.rmin, a.rmax, a.nbins)?
    };
    let los = match a.los.as_str() {
        "z" => Los::Z,
        "midpoint" => Los::Midpoint,
        o => anyhow::bail!("invalid --los {o:?}: expected z or midpoint"),
    };
    let b2 = match a.mode.as_str() {
        "r" | "theta" => None,
        "rppi" => {
            let pimax = a
                .pimax
                .ok_or_else(|| anyhow::anyhow!("--mode rppi needs --pimax P"))?;
            let npi = match a.npibins {
                Some(n) => n,
                None if pimax.fract() == 0.0 && (1.0..=10_000.0).contains(&pimax) => pimax as usize,
                None => anyhow::bail!(
                    "invalid --pimax {pimax}: unit-width pi bins need a whole number in \
                     1..=10000; give --npibins K for other widths"
                ),
            };
            voronet::limits::bins("--npibins", npi * a.nbins, 1, None)?;
            Some(Bins2::rppi(bins.clone(), pimax, npi, los)?)
        }
        "smu" => {
            voronet::limits::bins("--nmu", a.nmu * a.nbins, 1, None)?;
            Some(Bins2::smu(bins.clone(), a.mu_max, a.nmu, los)?)
        }
        o => anyhow::bail!("invalid --mode {o:?}: expected r, rppi, smu or theta"),
    };
    if a.mode == "theta" && a.periodic.is_some() {
        anyhow::bail!("--mode theta counts angles between directions: --periodic does not apply");
    }
    let cfg = Config {
        boundary: boundary(a.periodic),
        refine: a.refine,
    };
    let pool = super::common::pool(a.threads)?;
    let theta = a.mode == "theta";
    // under mpirun, each rank reads its share of the files (partitioned: every step agreed,
    // so a bad line on any rank fails every rank with one process's error)
    #[cfg(feature = "mpi")]
    let shares = match dist {
        Some(comm) => {
            let load = |p: &Path| {
                voronet::distributed::input::read_pair_points(comm, p, a.periodic, theta)
            };
            let d = load(&a.data)?;
            let r = a.randoms.as_deref().map(load).transpose()?;
            Some((d, r))
        }
        None => None,
    };
    let load = |p: &Path| input::read_pair_points(p, a.periodic, theta);
    let (d, r) = match dist {
        None => (load(&a.data)?, a.randoms.as_deref().map(load).transpose()?),
        Some(_) => (Vec::new(), None),
    };
    #[cfg(feature = "mpi")]
    let (n_data, n_random) = match &shares {
        Some((d, r)) => (d.n as usize, r.as_ref().map(|r| r.n as usize)),
        None => (d.len(), r.as_ref().map(|r| r.len())),
    };
    #[cfg(not(feature = "mpi"))]
    let (n_data, n_random) = (d.len(), r.as_ref().map(|r| r.len()));
    let auto_in = |ws: &mut Workspace, s: &Sample| -> voronet::Result<PairCounts> {
        match (&b2, theta) {
            (Some(b), _) => ws.count_auto2(s, b, &cfg),
            (None, true) => ws.count_theta_auto(s, &bins),
            (None, false) => ws.count_auto(s, &bins, &cfg),
        }
    };
    let cross_in = |ws: &mut Workspace, x: &Sample, y: &Sample| -> voronet::Result<PairCounts> {
        match (&b2, theta) {
            (Some(b), _) => ws.count_cross2(x, y, b, &cfg),
            (None, true) => ws.count_theta_cross(x, y, &bins),
            (None, false) => ws.count_cross(x, y, &bins, &cfg),
        }
    };
    #[cfg(feature = "mpi")]
    let auto = |s: &Sample| auto_in(&mut Workspace::new(), s);
    #[cfg(feature = "mpi")]
    let cross = |x: &Sample, y: &Sample| cross_in(&mut Workspace::new(), x, y);
    let t0 = std::time::Instant::now();
    // each run's time (the first from t0; single-process runs)
    let mut repeat_s: Vec<f64> = Vec::new();
    #[cfg_attr(not(feature = "mpi"), allow(unused_mut))]
    let mut distributed = serde_json::Value::Null;
    let (dd, dr, rr) = match dist {
        #[cfg(feature = "mpi")]
        Some(comm) => {
            // the largest separation any bin counts, in the points' coordinates
            let reach = match (&b2, theta) {
                (_, true) => 2.0 * (0.5 * bins.rmax().min(180.0)).to_radians().sin(),
                (Some(b), false) if b.kind == Kind::RpPi => {
                    bins.rmax().hypot(a.pimax.unwrap_or(0.0))
                }
                _ => bins.rmax(),
            };
            let period = if theta { None } else { a.periodic };
            let (d, r) = shares
                .as_ref()
                .ok_or_else(|| anyhow::anyhow!("internal error: no shares read"))?;
            let got = voronet::distributed::paircount::paircount(
                comm,
                d,
                r.as_ref(),
                reach,
                period,
                &auto,
                &cross,
                &pool,
            )?;
            let Some(([dd, dr, rr], infos)) = got else {
                return Ok(());
            };
            distributed = serde_json::json!({"ranks": comm.size, "per_rank": infos});
            let dd = dd.ok_or_else(|| anyhow::anyhow!("no DD counts gathered"))?;
            (dd, dr, rr)
        }
        #[cfg(not(feature = "mpi"))]
        Some(d) => match *d {},
        None => {
            // (one workspace for DD, DR, RR and the repeats: each count reuses the buffers the
            // last one left)
            let mut ws = Workspace::new();
            let all = |ws: &mut Workspace| -> voronet::Result<_> {
                let dd = pool.install(|| auto_in(ws, &Sample::new(&d)))?;
                let (dr, rr) = match &r {
                    Some(r) => (
                        Some(pool.install(|| cross_in(ws, &Sample::new(&d), &Sample::new(r)))?),
                        Some(pool.install(|| auto_in(ws, &Sample::new(r)))?),
                    ),
                    None => (None, None),
                };
                Ok((dd, dr, rr))
            };
            let first = all(&mut ws)?;
            repeat_s.push(t0.elapsed().as_secs_f64());
            for _ in 1..a.repeat {
                let t = std::time::Instant::now();
                let again = all(&mut ws)?;
                repeat_s.push(t.elapsed().as_secs_f64());
                if again != first {
                    anyhow::bail!("internal error: a repeated count differs from the first");
                }
            }
            first
        }
    };
    let elapsed = repeat_s
        .first()
        .copied()
        .unwrap_or_else(|| t0.elapsed().as_secs_f64());
    let total =
        dd.total() + dr.as_ref().map_or(0, |c| c.total()) + rr.as_ref().map_or(0, |c| c.total());
    let e = bins.edges();
    let (lo, hi) = if theta {
        ("theta_min", "theta_max")
    } else {
        ("rmin", "rmax")
    };
    let rows: Vec<_> = match &b2 {
        Some(b) => bins2_json(b, &dd, dr.as_ref(), rr.as_ref(), None),
        None => (0..bins.len())
            .map(|k| {
                serde_json::json!({
                    lo: e[k], hi: e[k + 1], "dd": dd.counts[k],
                    "dr": dr.as_ref().map(|c| c.counts[k]), "rr": rr.as_ref().map(|c| c.counts[k]),
                })
            })
            .collect(),
    };
    if a.json {
        let mut out = serde_json::json!({
            "mode": a.mode, "bins": rows, "data_points": n_data, "random_points": n_random,
            "periodic": a.periodic, "pairs_per_s": total as f64 / elapsed.max(1e-12),
            "elapsed_s": elapsed, "distances_evaluated": dd.evaluated, "threads": pool.current_num_threads(),
        });
        if !distributed.is_null() {
            out["distributed"] = distributed;
        }
        if a.repeat > 1 {
            out["repeat_s"] = repeat_s.into();
        }
        println!("{}", serde_json::to_string(&out)?);
    } else {
        let mut keys: Vec<&str> = match b2.as_ref().map(|b| b.kind) {
            None => vec![lo, hi],
            Some(Kind::RpPi) => vec!["rp_min", "rp_max", "pi_min", "pi_max"],
            Some(Kind::SMu) => vec!["s_min", "s_max", "mu_min", "mu_max"],
        };
        keys.push("dd");
        if n_random.is_some() {
            keys.extend(["dr", "rr"]);
        }
        println!("# {}", keys.join(" "));
        for v in &rows {
            let line: Vec<String> = keys.iter().map(|k| v[*k].to_string()).collect();
            println!("{}", line.join(" "));
        }
    }
    Ok(())
}
