//! `voronet photometry`: fluxes, z_pos-max, N(z) tables, MLEs and completeness.

use serde_json::{Value, json};
use std::path::PathBuf;
use voronet::catalog::photometric::{Format, read_catalog};
use voronet::paper::photometry::photometric_figures;
use voronet::photometry::malmquist::{ABS_MAX_H_PAPER, ABS_MIN_H_PAPER, M_LIMIT_2DFGRS};
use voronet::photometry::synthetic::{SyntheticSpec, flux_limited_catalog};
use voronet::photometry::{
    Completeness, Lf, MassLuminosity, PhotometricSetup, Schechter, mle, nz, nztest, zmax,
};

/// Arguments of `voronet photometry`.
#[derive(Debug, clap::Args)]
pub struct PhotometryArgs {
    #[command(subcommand)]
    pub cmd: Sub,
    #[command(flatten)]
    pub common: Common,
}

/// Flags shared by every subcommand.
#[derive(Debug, clap::Args)]
pub struct Common {
    /// Hubble constant [km/s/Mpc] (default 62.3, or 100 h when only --h is given).
    #[arg(long, global = true, allow_hyphen_values = true)]
    pub h0: Option<f64>,
    /// h of the LF tables (M - 5 log10 h, h^3 Mpc^-3); default H0 / 100.
    #[arg(long, global = true, allow_hyphen_values = true)]
    pub h: Option<f64>,
    /// Absolute magnitude of the Sun in the band [mag].
    #[arg(
        long,
        global = true,
        default_value_t = 5.33,
        allow_hyphen_values = true
    )]
    pub msun: f64,
    /// Restrict to one luminosity function (default: both).
    #[arg(long, global = true, value_enum)]
    pub lf: Option<LfKind>,
    /// Schechter M* - 5 log10 h [mag] (Madgwick et al. 2002).
    #[arg(long, global = true, default_value_t = -19.79, allow_hyphen_values = true)]
    pub mstar: f64,
    /// Schechter faint-end slope alpha.
    #[arg(long, global = true, default_value_t = -1.19, allow_hyphen_values = true)]
    pub alpha: f64,
    /// Schechter Phi* [h^3 Mpc^-3].
    #[arg(
        long,
        global = true,
        default_value_t = 1.59e-2,
        allow_hyphen_values = true
    )]
    pub phi_star: f64,
    /// M-L M* - 5 log10 h [mag] (Zaninetti 2008, the paper's Table 2).
    #[arg(long, global = true, default_value_t = -19.0, allow_hyphen_values = true)]
    pub ml_mstar: f64,
    /// M-L dimensionality c.
    #[arg(long, global = true, default_value_t = 0.1, allow_hyphen_values = true)]
    pub ml_c: f64,
    /// M-L exponent a.
    #[arg(long, global = true, default_value_t = 1.3, allow_hyphen_values = true)]
    pub ml_a: f64,
    /// M-L Psi* [h^3 Mpc^-3].
    #[arg(long, global = true, default_value_t = 0.4, allow_hyphen_values = true)]
    pub psi_star: f64,
    /// Print JSON instead of text.
    #[arg(long, global = true)]
    pub json: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LfKind {
    Schechter,
    Ml,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CatalogFormat {
    Csv,
    #[value(name = "2dfgrs")]
    TwoDf,
}

impl From<CatalogFormat> for Format {
    fn from(f: CatalogFormat) -> Self {
        match f {
            CatalogFormat::Csv => Format::Csv,
            CatalogFormat::TwoDf => Format::TwoDf,
        }
    }
}

/// The subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum Sub {
    /// Flux of an apparent magnitude, with z_crit and the single-flux z_pos-max.
    Flux {
        #[arg(long, allow_hyphen_values = true)]
        mag: f64,
    },
    /// z_pos-max of the band's N(z) for both laws.
    Zmax(BandArgs),
    /// Table of N(z) = dN/(dOmega dz) [sr^-1] for the band (closed form).
    Nz {
        #[command(flatten)]
        band: BandArgs,
        #[arg(long, default_value_t = 0.005, allow_hyphen_values = true)]
        z_min: f64,
        #[arg(long, default_value_t = 0.15, allow_hyphen_values = true)]
        z_max: f64,
        #[arg(long, default_value_t = 30, value_parser = voronet::limits::parse_count)]
        steps: usize,
    },
    /// Maximum-likelihood z_crit and z_pos-max from a catalog's redshifts.
    Mle {
        /// Catalog file (CSV with a `z` column and optionally `mag`, or 2dFGRS text).
        #[arg(long)]
        catalog: PathBuf,
        #[arg(long, value_enum, default_value = "csv")]
        format: CatalogFormat,
        /// Select this magnitude band (needs magnitudes).
        #[arg(long, requires = "mag_max", allow_hyphen_values = true)]
        mag_min: Option<f64>,
        #[arg(long, requires = "mag_min", allow_hyphen_values = true)]
        mag_max: Option<f64>,
        #[arg(long, default_value_t = 0.001, allow_hyphen_values = true)]
        z_min: f64,
        #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
        z_max: f64,
        /// Bins over [z-min, z-max] for the observed maximum.
        #[arg(long, default_value_t = 60, value_parser = voronet::limits::parse_count)]
        bins: usize,
    },
    /// The photometric test on a catalog: the paper's Figs. maximum_flux, maximum_flux_2,
    /// maximum_flux_all and zeta_max_flux (PNG, SVG, CSV) into --out.
    Test {
        #[arg(long)]
        catalog: PathBuf,
        #[arg(long, value_enum, default_value = "csv")]
        format: CatalogFormat,
        #[arg(long, default_value = "out/photometry")]
        out: PathBuf,
    },
    /// Write a synthetic flux-limited catalog (CSV `z,mag,abs_mag`) drawn from --lf
    /// (default Schechter).
    Synth {
        #[arg(long, default_value_t = 20_000, value_parser = voronet::limits::parse_count)]
        n: usize,
        #[arg(long, default_value_t = 13.34, allow_hyphen_values = true)]
        mag_min: f64,
        #[arg(long, default_value_t = 16.94, allow_hyphen_values = true)]
        mag_max: f64,
        #[arg(long, default_value_t = 0.001, allow_hyphen_values = true)]
        z_min: f64,
        #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
        z_max: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        out: PathBuf,
    },
    /// Completeness boundary (Malmquist bias) of a catalog limited at --mag-limit.
    Completeness {
        #[arg(long, default_value_t = M_LIMIT_2DFGRS, allow_hyphen_values = true)]
        mag_limit: f64,
        /// Bright end of the LF range, M_min - 5 log10 h [mag].
        #[arg(long, default_value_t = ABS_MIN_H_PAPER, allow_hyphen_values = true)]
        abs_min: f64,
        /// Faint end of the LF range, M_max - 5 log10 h [mag].
        #[arg(long, default_value_t = ABS_MAX_H_PAPER, allow_hyphen_values = true)]
        abs_max: f64,
        /// Also report eps(z) at these redshifts.
        #[arg(long, allow_hyphen_values = true)]
        z: Vec<f64>,
    },
}

/// A magnitude band.
#[derive(Debug, clap::Args)]
pub struct BandArgs {
    #[arg(long, allow_hyphen_values = true)]
    pub mag_min: f64,
    #[arg(long, allow_hyphen_values = true)]
    pub mag_max: f64,
}

impl Common {
    fn cosmology(&self) -> voronet::Result<PhotometricSetup> {
        let (h0, h) = match (self.h0, self.h) {
            (Some(h0), Some(h)) => (h0, h),
            (Some(h0), None) => (h0, h0 / 100.0),
            (None, Some(h)) => (100.0 * h, h),
            (None, None) => (62.3, 0.623),
        };
        PhotometricSetup::new(h0, h, self.msun)
    }

    fn laws(&self, cosmo: &PhotometricSetup) -> voronet::Result<Vec<Lf>> {
        let s = Lf::Schechter(Schechter::from_h_units(
            self.mstar,
            self.alpha,
            self.phi_star,
            cosmo.h,
        )?);
        let m = Lf::Ml(MassLuminosity::from_h_units(
            self.ml_mstar,
            self.ml_c,
            self.ml_a,
            self.psi_star,
            cosmo.h,
        )?);
        Ok(match self.lf {
            Some(LfKind::Schechter) => vec![s],
            Some(LfKind::Ml) => vec![m],
            None => vec![s, m],
        })
    }
}

fn print(json_out: bool, v: &Value, text: String) {
    if json_out {
        println!("{}", serde_json::to_string_pretty(v).expect("json"));
    } else {
        print!("{text}");
    }
}

/// A magnitude band `--mag-min <= --mag-max` of finite magnitudes.
fn check_band(lo: f64, hi: f64) -> anyhow::Result<()> {
    use voronet::limits as l;
    l::within("--mag-min", lo, -50.0, 50.0)?;
    l::within("--mag-max", hi, -50.0, 50.0)?;
    if lo > hi {
        anyhow::bail!(
            "invalid range --mag-min {} --mag-max {}: --mag-min must not exceed --mag-max (the \
             band would be empty)",
            l::num(lo),
            l::num(hi)
        );
    }
    Ok(())
}

/// A redshift range `0 < --z-min < --z-max <= 20`.
fn check_z_range(lo: f64, hi: f64) -> anyhow::Result<()> {
    use voronet::limits as l;
    l::within("--z-min", lo, 0.0, 20.0)?;
    l::within("--z-max", hi, 0.0, 20.0)?;
    if lo <= 0.0 {
        anyhow::bail!("invalid --z-min {}: must be positive", l::num(lo));
    }
    l::range("--z-min", lo, "--z-max", hi)?;
    Ok(())
}

/// Flag checks before any work: every parameter finite and in its physical range, named by
/// its flag (the library's messages name its own variables).
fn check_photometry(a: &PhotometryArgs) -> anyhow::Result<()> {
    use voronet::limits as l;
    let c = &a.common;
    if let Some(h0) = c.h0 {
        l::within("--h0", h0, 1.0, 10_000.0)?;
    }
    if let Some(h) = c.h {
        l::within("--h", h, 0.01, 100.0)?;
    }
    l::within("--msun", c.msun, -50.0, 50.0)?;
    l::within("--mstar", c.mstar, -50.0, 50.0)?;
    l::within("--alpha", c.alpha, -10.0, 10.0)?;
    l::positive("--phi-star", c.phi_star)?;
    l::within("--ml-mstar", c.ml_mstar, -50.0, 50.0)?;
    l::within("--ml-c", c.ml_c, 1e-6, 100.0)?;
    l::within("--ml-a", c.ml_a, 1e-3, 100.0)?;
    l::positive("--psi-star", c.psi_star)?;
    match &a.cmd {
        Sub::Flux { mag } => {
            l::within("--mag", *mag, -50.0, 50.0)?;
        }
        Sub::Zmax(b) => check_band(b.mag_min, b.mag_max)?,
        Sub::Nz {
            band,
            z_min,
            z_max,
            steps,
        } => {
            check_band(band.mag_min, band.mag_max)?;
            check_z_range(*z_min, *z_max)?;
            l::size_mem("--steps", *steps, 2, l::BYTES_PER_NZ_STEP, "N(z) row", None)?;
        }
        Sub::Mle {
            mag_min,
            mag_max,
            z_min,
            z_max,
            bins,
            ..
        } => {
            if let (Some(lo), Some(hi)) = (mag_min, mag_max) {
                check_band(*lo, *hi)?;
            }
            l::finite("--z-min", *z_min)?;
            l::within("--z-max", *z_max, 0.0, 20.0)?;
            l::range("--z-min", *z_min, "--z-max", *z_max)?;
            l::bins("--bins", *bins, 1, None)?;
        }
        Sub::Synth {
            n,
            mag_min,
            mag_max,
            z_min,
            z_max,
            ..
        } => {
            l::size_mem("--n", *n, 1, l::BYTES_PER_SYNTH_GALAXY, "galaxy", None)?;
            check_band(*mag_min, *mag_max)?;
            check_z_range(*z_min, *z_max)?;
        }
        Sub::Completeness {
            mag_limit,
            abs_min,
            abs_max,
            z,
        } => {
            l::within("--mag-limit", *mag_limit, -50.0, 50.0)?;
            l::within("--abs-min", *abs_min, -50.0, 50.0)?;
            l::within("--abs-max", *abs_max, -50.0, 50.0)?;
            if abs_min >= abs_max {
                anyhow::bail!(
                    "invalid range --abs-min {} --abs-max {}: the bright end M_min must be below \
                     the faint end M_max",
                    l::num(*abs_min),
                    l::num(*abs_max)
                );
            }
            for &zi in z {
                l::within("--z", zi, 1e-9, 20.0)?;
            }
        }
        Sub::Test { .. } => {}
    }
    Ok(())
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run(a: PhotometryArgs) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_body(a))
}

fn run_body(a: PhotometryArgs) -> anyhow::Result<()> {
    check_photometry(&a)?;
    let c = &a.common;
    let cosmo = c.cosmology()?;
    let laws = c.laws(&cosmo)?;
    match a.cmd {
        Sub::Flux { mag } => {
            let f = cosmo.flux(mag)?;
            let mut v = json!({ "mag": mag, "flux": f });
            let mut t = format!("m = {mag} mag -> flux = {f:.6} L_sun/Mpc^2\n");
            for lf in &laws {
                let zc = nz::z_crit(lf, &cosmo, f)?;
                let zp = zmax::zpos_max_single(lf, &cosmo, f)?;
                v[format!("z_crit_{}", lf.key())] = json!(zc);
                v[format!("z_pos_max_{}", lf.key())] = json!(zp);
                t += &format!("{:>9}: z_crit = {zc:.6}, z_pos-max = {zp:.6}\n", lf.key());
            }
            print(c.json, &v, t);
        }
        Sub::Zmax(b) => {
            let band = cosmo.band(b.mag_min, b.mag_max)?;
            let mut v = json!({ "flux_min": band.f_min, "flux_max": band.f_max });
            let mut t = format!(
                "{} <= m <= {}: {:.3} <= f <= {:.3} L_sun/Mpc^2\n",
                b.mag_min, b.mag_max, band.f_min, band.f_max
            );
            for lf in &laws {
                let zc = nz::z_crit(lf, &cosmo, band.f_min)?;
                let zp = zmax::zpos_max_band(lf, &cosmo, &band)?;
                v[format!("z_crit_{}", lf.key())] = json!(zc);
                v[format!("z_pos_max_{}", lf.key())] = json!(zp);
                t += &format!(
                    "{:>9}: z_crit(f_min) = {zc:.6}, z_pos-max of N(z) = {zp:.6}\n",
                    lf.key()
                );
            }
            print(c.json, &v, t);
        }
        Sub::Nz {
            band: b,
            z_min,
            z_max,
            steps,
        } => {
            let band = cosmo.band(b.mag_min, b.mag_max)?;
            let mut rows = Vec::new();
            let mut t = format!(
                "# N(z) = dN/(dOmega dz) [sr^-1], {} <= m <= {} ({:.3} <= f <= {:.3})\n# z",
                b.mag_min, b.mag_max, band.f_min, band.f_max
            );
            for lf in &laws {
                t += &format!(" n_{}", lf.key());
            }
            t.push('\n');
            for i in 0..steps {
                let z = z_min + (z_max - z_min) * i as f64 / (steps - 1) as f64;
                let mut row = json!({ "z": z });
                t += &format!("{z:.6}");
                for lf in &laws {
                    let n = nz::band_nz(lf, &cosmo, &band, z)?;
                    row[format!("n_{}", lf.key())] = json!(n);
                    t += &format!(" {n:.6e}");
                }
                t.push('\n');
                rows.push(row);
            }
            let v = json!({ "flux_min": band.f_min, "flux_max": band.f_max, "rows": rows });
            print(c.json, &v, t);
        }
        Sub::Mle {
            catalog,
            format,
            mag_min,
            mag_max,
            z_min,
            z_max,
            bins,
        } => {
            let cat = read_catalog(&catalog, format.into())?;
            let mut zs = Vec::new();
            for r in &cat.rows {
                if let (Some(lo), Some(hi)) = (mag_min, mag_max) {
                    let m = r.mag.ok_or_else(|| {
                        anyhow::anyhow!("--mag-min/--mag-max need a `mag` column in the catalog")
                    })?;
                    if m < lo || m > hi {
                        continue;
                    }
                }
                if r.z >= z_min && r.z <= z_max {
                    zs.push(r.z);
                }
            }
            if zs.is_empty() {
                anyhow::bail!("no galaxy of {} passes the selection", catalog.display());
            }
            let hist = nztest::Histogram::new(&zs, z_min, z_max, bins)?;
            let mut v = json!({ "n": zs.len(), "z_pos_max_observed": hist.peak() });
            let mut t = format!(
                "n = {} galaxies; observed maximum (bin centre) z = {:.4}\n",
                zs.len(),
                hist.peak()
            );
            if let (Some(lo), Some(hi)) = (mag_min, mag_max) {
                let band = cosmo.band(lo, hi)?;
                v["flux_min"] = json!(band.f_min);
                v["flux_max"] = json!(band.f_max);
            }
            for lf in &laws {
                let k = lf.key();
                let fac = lf.zpos_factor()?;
                let zc = mle::zcrit_mle(lf, &zs)?;
                let zp = mle::zcrit_mle_paper(lf, &zs)?;
                v[format!("z_crit_{k}")] = json!(zc);
                v[format!("z_pos_max_{k}")] = json!(zc * fac);
                v[format!("z_crit_{k}_paper")] = json!(zp);
                v[format!("z_pos_max_{k}_paper")] = json!(zp * fac);
                t += &format!(
                    "{k:>9}: z_crit = {zc:.5}, z_pos-max = {:.5} (paper's formula: {zp:.5}, {:.5}; ratio {:.6})\n",
                    zc * fac,
                    zp * fac,
                    zc / zp
                );
                // With a band of finite width: the band model's own MLE (L* free).
                if let (Some(lo), Some(hi)) = (mag_min, mag_max) {
                    let band = cosmo.band(lo, hi)?;
                    if band.f_max > band.f_min {
                        let (zb, zmb) = mle::band_mle(lf, &cosmo, &band, &zs, (z_min, z_max))?;
                        v[format!("z_crit_{k}_band")] = json!(zb);
                        v[format!("z_pos_max_{k}_band")] = json!(zmb);
                        t += &format!(
                            "{:>9}  band model: z_crit(f_min) = {zb:.5}, z_pos-max of N(z) = {zmb:.5}\n",
                            ""
                        );
                    }
                }
            }
            print(c.json, &v, t);
        }
        Sub::Test {
            catalog,
            format,
            out,
        } => {
            let cat = read_catalog(&catalog, format.into())?;
            voronet::output::create_dir(&out)?;
            let mut written = Vec::new();
            let name = catalog.display().to_string();
            let sum = photometric_figures(&cat.rows, &name, &cosmo, &out, &mut written)?;
            let bands: Vec<Value> = sum
                .bands
                .iter()
                .map(|t| {
                    let mut b = json!({ "mag_min": t.spec.mag_min, "mag_max": t.spec.mag_max,
                        "flux_min": t.flux.f_min, "flux_max": t.flux.f_max, "n": t.n,
                        "z_pos_max_observed": t.z_pos_max_observed, "z_complete": t.z_complete });
                    for l in &t.laws {
                        b[format!("z_pos_max_{}", l.law)] = json!(l.z_pos_max_theory);
                        b[format!("chi2_{}", l.law)] = json!(l.chi2.chi2);
                        b[format!("dof_{}", l.law)] = json!(l.chi2.dof);
                        b[format!("chi2_reduced_{}", l.law)] = json!(l.chi2.reduced);
                        b[format!("z_pos_max_mle_{}", l.law)] = json!(l.z_pos_max_mle);
                        b[format!("z_pos_max_mle_{}_paper", l.law)] = json!(l.z_pos_max_mle_paper);
                    }
                    b
                })
                .collect();
            let mut t = format!(
                "{}: {} rows ({} without a reliable redshift skipped)\n",
                name,
                cat.rows.len(),
                cat.unreliable
            );
            for b in &bands {
                t += &format!("{b}\n");
            }
            t += &format!("wrote {} files to {}\n", written.len(), out.display());
            let v = json!({ "n": cat.rows.len(), "bands": bands, "outputs": written });
            print(c.json, &v, t);
        }
        Sub::Synth {
            n,
            mag_min,
            mag_max,
            z_min,
            z_max,
            seed,
            out,
        } => {
            let spec = SyntheticSpec {
                lf: laws[0],
                cosmo,
                mag_min,
                mag_max,
                z_min,
                z_max,
                n,
                seed,
            };
            voronet::output::claim("--out", &out)?;
            let cat = flux_limited_catalog(&spec)?;
            voronet::output::write_atomic(&out, |w| {
                writeln!(
                    w,
                    "# synthetic flux-limited catalog: law {}, {mag_min} <= m <= {mag_max}, \
                     {z_min} <= z <= {z_max}, H0 = {}, h = {}, M_sun = {}, seed {seed}",
                    laws[0].key(),
                    cosmo.h0,
                    cosmo.h,
                    cosmo.msun
                )?;
                writeln!(w, "z,mag,abs_mag")?;
                for g in &cat {
                    writeln!(w, "{:.8},{:.6},{:.6}", g.z, g.mag, g.abs_mag)?;
                }
                Ok(())
            })?;
            let v = json!({ "n": cat.len(), "out": out.display().to_string() });
            print(
                c.json,
                &v,
                format!("wrote {} galaxies to {}\n", cat.len(), out.display()),
            );
        }
        Sub::Completeness {
            mag_limit,
            abs_min,
            abs_max,
            z,
        } => {
            let s = 5.0 * cosmo.h.log10();
            let comp = Completeness::new(mag_limit, abs_min + s, abs_max + s)?;
            let zc = comp.z_complete(&cosmo);
            let mut eps = Vec::new();
            let mut t = format!(
                "m_L = {mag_limit}, M in [{:.3}, {:.3}] mag: complete for z <= {zc:.5}\n",
                comp.abs_min, comp.abs_max
            );
            for &zi in &z {
                let e = comp.eps(&cosmo, zi)?;
                let ml = comp.abs_limit(&cosmo, zi)?;
                eps.push(json!({ "z": zi, "abs_limit": ml, "eps": e }));
                t += &format!("z = {zi}: M_L = {ml:.3}, eps = {e:.2} %\n");
            }
            let v = json!({ "z_complete": zc, "mag_limit": mag_limit,
                "abs_min": comp.abs_min, "abs_max": comp.abs_max, "eps": eps });
            print(c.json, &v, t);
        }
    }
    Ok(())
}
