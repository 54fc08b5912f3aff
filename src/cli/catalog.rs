//! `voronet catalog info|map|cone|latitude|convert FILE --format F`: real catalogs read, summarised,
//! drawn and written.

use std::path::{Path, PathBuf};
use voronet::catalog::{self, Axes, Catalog, Cosmology, Format, ReadOptions, Summary};
use voronet::plots::{self, sky};

/// Arguments of `voronet catalog`.
#[derive(Debug, clap::Args)]
pub struct CatalogArgs {
    #[command(subcommand)]
    pub command: CatalogCommand,
}

/// The catalog subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum CatalogCommand {
    /// Counts, rejects by reason, ranges and N(z) quantiles.
    Info(InfoArgs),
    /// Hammer-Aitoff sky map in galactic coordinates (PNG + SVG).
    Map(MapArgs),
    /// Cone diagram: redshift against RA in a declination slice (PNG + SVG).
    Cone(ConeArgs),
    /// Counts versus galactic latitude in strips with the isotropic expectation, and the
    /// Zone-of-Avoidance deficit (PNG + SVG).
    Latitude(LatitudeArgs),
    /// Writes the catalog as CSV or FITS (by the output's extension).
    Convert(ConvertArgs),
}

/// How to read the input file (shared by every catalog subcommand).
#[derive(Debug, clap::Args)]
pub struct ReadArgs {
    /// The catalog file.
    pub file: PathBuf,
    /// Input format: 2dfgrs, rc3, 2mrs-ned, zcat, zcat-randoms, csv, fits.
    #[arg(long, short = 'f')]
    pub format: String,
    /// Count and skip malformed lines (by reason) instead of stopping at the first.
    #[arg(long)]
    pub skip_bad: bool,
    /// Hubble constant for distances D = c z / H0 [km/s/Mpc].
    #[arg(long, default_value_t = 62.3, allow_hyphen_values = true)]
    pub h0: f64,
    /// Absolute magnitude of the Sun in the catalog's band, for fluxes.
    #[arg(long, default_value_t = 5.33, allow_hyphen_values = true)]
    pub m_sun: f64,
    /// 2dFGRS: minimum redshift quality kept.
    #[arg(long, default_value_t = 3)]
    pub min_quality: i64,
    /// Keep only galaxies with z >= this.
    #[arg(long, allow_hyphen_values = true)]
    pub z_min: Option<f64>,
    /// Keep only galaxies with z <= this.
    #[arg(long, allow_hyphen_values = true)]
    pub z_max: Option<f64>,
    /// Print a JSON summary on standard output instead of text.
    #[arg(long)]
    pub json: bool,
}

impl ReadArgs {
    /// Flag checks before reading: finite H0 and M_sun, an ordered redshift range.
    fn check(&self) -> anyhow::Result<()> {
        use voronet::limits as l;
        l::within("--h0", self.h0, 1.0, 10_000.0)?;
        l::within("--m-sun", self.m_sun, -50.0, 50.0)?;
        for (f, v) in [("--z-min", self.z_min), ("--z-max", self.z_max)] {
            if let Some(v) = v {
                l::finite(f, v)?;
            }
        }
        if let (Some(lo), Some(hi)) = (self.z_min, self.z_max)
            && lo > hi
        {
            anyhow::bail!(
                "invalid range --z-min {} --z-max {}: --z-min must not exceed --z-max",
                l::num(lo),
                l::num(hi)
            );
        }
        Ok(())
    }

    /// [`ReadArgs::load`] for the commands that draw or write the galaxies: an empty catalog
    /// (no rows, or none left by --z-min/--z-max) is an error, not an empty figure or file.
    fn load_nonempty(&self) -> anyhow::Result<Catalog> {
        let cat = self.load()?;
        if cat.galaxies.is_empty() {
            let sel = if self.z_min.is_some() || self.z_max.is_some() {
                " within --z-min/--z-max"
            } else {
                ""
            };
            anyhow::bail!(
                "{}: no galaxies{sel} ({} data lines, {} rejected): nothing to draw or write",
                self.file.display(),
                cat.report.lines,
                cat.report.rejected()
            );
        }
        Ok(cat)
    }

    fn load(&self) -> anyhow::Result<Catalog> {
        self.check()?;
        let format: Format = self.format.parse()?;
        let opts = ReadOptions {
            skip_bad: self.skip_bad,
            cosmology: Cosmology::with_h0(self.h0)?,
            m_sun: self.m_sun,
            min_quality: self.min_quality,
        };
        let mut cat = catalog::read(&self.file, format, &opts)?;
        cat.select_z(self.z_min, self.z_max);
        Ok(cat)
    }

    fn label(&self) -> String {
        self.file
            .file_name()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| self.file.display().to_string())
    }
}

#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    #[command(flatten)]
    pub read: ReadArgs,
}

#[derive(Debug, clap::Args)]
pub struct MapArgs {
    #[command(flatten)]
    pub read: ReadArgs,
    /// Output stem: writes STEM.png and STEM.svg.
    #[arg(long, default_value = "out/catalog/map")]
    pub out: PathBuf,
    /// Map equatorial (RA, Dec) instead of galactic (l, b) coordinates.
    #[arg(long)]
    pub equatorial: bool,
    /// Figure title (default: from the file name).
    #[arg(long)]
    pub title: Option<String>,
}

#[derive(Debug, clap::Args)]
pub struct ConeArgs {
    #[command(flatten)]
    pub read: ReadArgs,
    /// Output stem: writes STEM.png and STEM.svg.
    #[arg(long, default_value = "out/catalog/cone")]
    pub out: PathBuf,
    /// Wedge start in RA [deg] (a wedge across RA = 0 has ra-min > ra-max).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub ra_min: f64,
    /// Wedge end in RA [deg]; ra-min = ra-max draws the full circle.
    #[arg(long, default_value_t = 360.0, allow_hyphen_values = true)]
    pub ra_max: f64,
    /// Declination slice [deg].
    #[arg(long, default_value_t = -90.0, allow_hyphen_values = true)]
    pub dec_min: f64,
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    pub dec_max: f64,
    /// Outer redshift of the diagram (default: the sample's 99th percentile).
    #[arg(long, allow_hyphen_values = true)]
    pub cone_z: Option<f64>,
    /// Figure title (default: from the file name).
    #[arg(long)]
    pub title: Option<String>,
}

#[derive(Debug, clap::Args)]
pub struct LatitudeArgs {
    #[command(flatten)]
    pub read: ReadArgs,
    /// Output stem: writes STEM.png and STEM.svg.
    #[arg(long, default_value = "out/catalog/latitude")]
    pub out: PathBuf,
    /// Strip width in latitude [deg] (must divide 180).
    #[arg(long, default_value_t = 6.0, allow_hyphen_values = true)]
    pub strip: f64,
    /// Half-width of the band whose deficit is measured [deg].
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    pub b_cut: f64,
    /// The isotropic expectation is normalised on |b| >= this [deg].
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    pub norm_b: f64,
    /// Figure title (default: from the file name).
    #[arg(long)]
    pub title: Option<String>,
}

#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    #[command(flatten)]
    pub read: ReadArgs,
    /// Output file: .fits/.fit/.fts (optionally .gz, then gzip-compressed) writes a FITS binary table, anything else CSV.
    #[arg(long)]
    pub out: PathBuf,
    /// Observer position for Cartesian positions, "x,y,z" in Mpc.
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    pub observer: String,
    /// Axes of the Cartesian positions: equatorial or galactic.
    #[arg(long, default_value = "equatorial")]
    pub axes: String,
}

/// Runs a catalog subcommand.
/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run(a: CatalogArgs) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_body(a))
}

fn run_body(a: CatalogArgs) -> anyhow::Result<()> {
    match a.command {
        CatalogCommand::Info(a) => info(a),
        CatalogCommand::Map(a) => map(a),
        CatalogCommand::Cone(a) => cone(a),
        CatalogCommand::Latitude(a) => latitude(a),
        CatalogCommand::Convert(a) => convert(a),
    }
}

fn prepare_out(stem: &Path) -> anyhow::Result<()> {
    voronet::output::claim_figure("--out", stem)?;
    Ok(())
}

fn print_json(v: &serde_json::Value) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

/// Ends a command: the JSON summary on stdout with `--json`, else `message` on stderr.
fn finish(json: bool, v: serde_json::Value, message: String) -> anyhow::Result<()> {
    if json {
        print_json(&v)
    } else {
        eprintln!("{message}");
        Ok(())
    }
}

fn reasons(m: &std::collections::BTreeMap<String, usize>) -> String {
    if m.is_empty() {
        return "none".into();
    }
    m.iter()
        .map(|(k, v)| format!("{v} {k}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.6}")).unwrap_or_else(|| "-".into())
}

fn info(a: InfoArgs) -> anyhow::Result<()> {
    let cat = a.read.load()?;
    let s = Summary::of(&cat);
    if a.read.json {
        return print_json(&serde_json::to_value(&s)?);
    }
    println!("{} ({})", s.source, s.format);
    println!(
        "data lines {}, rows {}, rejected {}",
        s.report.lines, s.rows, s.rejected
    );
    println!("  malformed (skipped): {}", reasons(&s.report.malformed));
    println!("  excluded: {}", reasons(&s.report.excluded));
    println!(
        "rows with z {}: z_min {}, z_median {}, z_mean {}, z_max {}",
        s.with_z,
        fmt_opt(s.z_min),
        fmt_opt(s.z_median),
        fmt_opt(s.z_mean),
        fmt_opt(s.z_max)
    );
    let q: Vec<String> = s
        .z_quantiles
        .iter()
        .map(|(p, z)| format!("{}%: {z:.5}", (p * 100.0).round()))
        .collect();
    println!(
        "N(z) quantiles: {}",
        if q.is_empty() {
            "none (no redshifts)".to_string()
        } else {
            q.join(", ")
        }
    );
    if let (Some(d0), Some(d1)) = (s.d_min_mpc, s.d_max_mpc) {
        println!(
            "D(z_min) .. D(z_max) = {d0:.2} .. {d1:.2} Mpc (D = c z / H0, H0 = {})",
            s.h0_km_s_mpc
        );
    }
    let r = |v: Option<(f64, f64)>| {
        v.map(|(a, b)| format!("{a:.4} .. {b:.4}"))
            .unwrap_or_else(|| "-".into())
    };
    println!(
        "RA {} deg, Dec {} deg, b {} deg, mag {}",
        r(s.ra_range),
        r(s.dec_range),
        r(s.b_range),
        r(s.mag_range)
    );
    Ok(())
}

fn map(a: MapArgs) -> anyhow::Result<()> {
    prepare_out(&a.out)?;
    let cat = a.read.load_nonempty()?;
    let title = a.title.clone().unwrap_or_else(|| {
        format!(
            "{}: {} galaxies, {} coordinates",
            a.read.label(),
            cat.galaxies.len(),
            if a.equatorial {
                "equatorial"
            } else {
                "galactic"
            }
        )
    });
    let m = sky::catalog_map(&cat, &title, !a.equatorial);
    let files = plots::save(&m, &a.out, 1100, 640)?;
    let v = serde_json::json!({
        "rows": cat.galaxies.len(),
        "rejected": cat.report.rejected(),
        "outputs": files,
    });
    let msg = format!(
        "mapped {} galaxies; wrote {}",
        cat.galaxies.len(),
        files[0].display()
    );
    finish(a.read.json, v, msg)
}

fn cone(a: ConeArgs) -> anyhow::Result<()> {
    {
        use voronet::limits as l;
        l::within("--ra-min", a.ra_min, 0.0, 360.0)?;
        l::within("--ra-max", a.ra_max, 0.0, 360.0)?;
        l::within("--dec-min", a.dec_min, -90.0, 90.0)?;
        l::within("--dec-max", a.dec_max, -90.0, 90.0)?;
        l::range("--dec-min", a.dec_min, "--dec-max", a.dec_max)?;
        if let Some(z) = a.cone_z {
            l::within("--cone-z", z, 1e-9, 20.0)?;
        }
    }
    prepare_out(&a.out)?;
    let cat = a.read.load_nonempty()?;
    let z_max = match a.cone_z {
        Some(z) => z,
        None => Summary::of(&cat)
            .z_quantiles
            .iter()
            .find(|(p, _)| (*p - 0.99).abs() < 1e-9)
            .map(|(_, z)| *z)
            .ok_or_else(|| anyhow::anyhow!("no redshifts to draw a cone diagram"))?,
    };
    let title = a
        .title
        .clone()
        .unwrap_or_else(|| format!("{}: cone diagram", a.read.label()));
    let c = sky::catalog_cone(
        &cat,
        &title,
        (a.ra_min, a.ra_max),
        (a.dec_min, a.dec_max),
        z_max,
    );
    let n = c.points[0].ra_z.len();
    let (w, h) = c.size_for_width(1000);
    let files = plots::save(&c, &a.out, w, h)?;
    let v = serde_json::json!({
        "rows": cat.galaxies.len(),
        "rejected": cat.report.rejected(),
        "in_cone": n,
        "z_max": z_max,
        "outputs": files,
    });
    let msg = format!(
        "{n} of {} galaxies in the cone; wrote {}",
        cat.galaxies.len(),
        files[0].display()
    );
    finish(a.read.json, v, msg)
}

fn latitude(a: LatitudeArgs) -> anyhow::Result<()> {
    {
        use voronet::limits as l;
        l::within("--strip", a.strip, 1e-300, 90.0)?;
        let max = l::MAX_STRIPS.min(l::max_units(l::BYTES_PER_STRIP));
        let n = 180.0 / a.strip;
        if n > max as f64 {
            anyhow::bail!(
                "invalid --strip {}: {} strips of 180 deg; at most {max} ({} bytes per strip \
                 within the memory budget of {}, and at most {}; docs/limits.md), i.e. \
                 --strip >= {}",
                l::num(a.strip),
                l::num(n.round()),
                l::BYTES_PER_STRIP,
                l::budget_text(),
                l::MAX_STRIPS,
                l::num(180.0 / max as f64)
            );
        }
        l::within("--b-cut", a.b_cut, 0.0, 90.0)?;
        l::within("--norm-b", a.norm_b, 0.0, 89.999)?;
    }
    prepare_out(&a.out)?;
    let cat = a.read.load_nonempty()?;
    let bs: Vec<f64> = cat.galaxies.iter().map(|g| g.b).collect();
    let h = catalog::LatitudeHistogram::new(&bs, a.strip, a.norm_b)?;
    let z = catalog::ZoneOfAvoidance::measure(&bs, a.b_cut, a.norm_b)?;
    let mut edges: Vec<f64> = (0..=8).map(|i| i as f64 * 2.5).collect();
    edges.retain(|e| *e <= a.norm_b);
    let profile = catalog::band_profile(&bs, &edges, a.norm_b)?;
    // The inner Galaxy (|l| < 30 deg), where surveys usually cut deeper in latitude.
    let inner_min_abs_b = cat
        .galaxies
        .iter()
        .filter(|g| !(30.0..=330.0).contains(&g.l))
        .map(|g| g.b.abs())
        .min_by(f64::total_cmp);
    let title = a.title.clone().unwrap_or_else(|| {
        format!(
            "{}: {} galaxies in {}° strips; |b| < {}°: {:.0} ± {:.0} % below isotropic",
            a.read.label(),
            bs.len(),
            a.strip,
            z.b_cut_deg,
            100.0 * z.deficit,
            100.0 * z.deficit_sigma
        )
    });
    let files = plots::save(
        &sky::catalog_latitude(&h, &title, a.b_cut),
        &a.out,
        1000,
        600,
    )?;
    let v = serde_json::json!({
        "rows": cat.galaxies.len(),
        "rejected": cat.report.rejected(),
        "histogram": h,
        "zone_of_avoidance": z,
        "band_profile": profile,
        "inner_galaxy_min_abs_b": inner_min_abs_b,
        "outputs": files,
    });
    if a.read.json {
        return print_json(&v);
    }
    println!(
        "|b| < {} deg: observed {}, isotropic expectation {:.1} (normalised on |b| >= {} deg): deficit {:.3} +- {:.3}",
        z.b_cut_deg, z.observed, z.expected, z.norm_abs_b, z.deficit, z.deficit_sigma
    );
    println!(
        "smallest |b|: {} deg overall, {} deg in the inner Galaxy (|l| < 30 deg)",
        fmt_opt(z.min_abs_b),
        fmt_opt(inner_min_abs_b)
    );
    println!("band of |b| [deg]   observed  isotropic  ratio");
    for r in &profile {
        println!(
            "{:>6} .. {:>5} {:>10} {:>10.1} {:>6.3}",
            r.abs_b_min, r.abs_b_max, r.observed, r.expected, r.ratio
        );
    }
    println!("strip [deg]      N   paper N_i   isotropic");
    for i in 0..h.counts.len() {
        println!(
            "{:>4} .. {:>4} {:>6} {:>11.1} {:>11.1}",
            h.edges[i],
            h.edges[i + 1],
            h.counts[i],
            h.expected_paper[i],
            h.expected_high_lat[i]
        );
    }
    eprintln!("wrote {}", files[0].display());
    Ok(())
}

fn parse_observer(s: &str) -> anyhow::Result<[f64; 3]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| voronet::Error::param("observer", s, "expected x,y,z in Mpc"))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        _ => {
            Err(voronet::Error::param("observer", s, "expected three finite numbers x,y,z").into())
        }
    }
}

fn convert(a: ConvertArgs) -> anyhow::Result<()> {
    let observer = parse_observer(&a.observer)?;
    let axes = match a.axes.to_ascii_lowercase().as_str() {
        "equatorial" => Axes::Equatorial,
        "galactic" => Axes::Galactic,
        other => {
            return Err(
                voronet::Error::param("axes", other, "expected equatorial or galactic").into(),
            );
        }
    };
    voronet::output::claim("--out", &a.out)?;
    let mut cat = a.read.load_nonempty()?;
    let cosmology = cat.cosmology;
    cat.set_geometry(cosmology, observer, axes);
    let extra = vec![
        ("command".to_string(), "voronet catalog convert".to_string()),
        ("input".to_string(), a.read.file.display().to_string()),
        ("rejected".to_string(), cat.report.rejected().to_string()),
        (
            "z_range_selected".to_string(),
            match (a.read.z_min, a.read.z_max) {
                (None, None) => "all".to_string(),
                (Some(lo), None) => format!("z >= {lo}"),
                (None, Some(hi)) => format!("z <= {hi}"),
                (Some(lo), Some(hi)) => format!("{lo} <= z <= {hi}"),
            },
        ),
    ];
    catalog::writers::write_by_extension(&cat, &a.out, &extra)?;
    let v = serde_json::json!({
        "rows": cat.galaxies.len(),
        "rejected": cat.report.rejected(),
        "output": a.out,
    });
    let msg = format!("wrote {} rows to {}", cat.galaxies.len(), a.out.display());
    finish(a.read.json, v, msg)
}
