//! Paper section "Photometric test on the catalog": Figs. maximum_flux, maximum_flux_2,
//! maximum_flux_all and zeta_max_flux, the flux, z_pos-max, MLE and completeness numbers beside
//! the paper's. Without the real 2dFGRS the catalog is our synthetic flux-limited one (said in
//! every title); [`photometric_figures`] takes any rows, so the real file goes the same way
//! (`voronet photometry test --catalog parent.txt --format 2dfgrs`).

use super::{PaperContext, Report};
use crate::error::{Error, Result};
use crate::photometry::mle::{mle_ratio, zcrit_mle, zcrit_mle_paper};
use crate::photometry::nztest::Row;
use crate::photometry::nztest::{BandSpec, BandTest, band_test};
use crate::photometry::synthetic::{SyntheticSpec, flux_limited_catalog, single_flux_redshifts};
use crate::photometry::zmax::{zpos_max_band, zpos_max_single};
use crate::photometry::{Completeness, Lf, PhotometricSetup, nz};
use crate::plots::{PALETTE, Series, Style, XyPlot, save};
use serde_json::json;
use std::path::Path;

/// One of the paper's three N(z) figures: its band, our binning, and the paper's numbers.
struct PaperBand {
    stem: &'static str,
    mag_min: f64,
    mag_max: f64,
    z_hi: f64,
    bins: usize,
    observed_max: f64,
    /// The paper's MLE z_pos-max (not quoted for the total band).
    mle: Option<f64>,
    chi2_schechter: f64,
    chi2_ml: f64,
}

const BANDS: [PaperBand; 3] = [
    PaperBand {
        stem: "maximum_flux",
        mag_min: 15.27,
        mag_max: 15.65,
        z_hi: 0.1,
        bins: 33,
        observed_max: 0.03,
        mle: Some(0.033),
        chi2_schechter: 550.0,
        chi2_ml: 503.0,
    },
    PaperBand {
        stem: "maximum_flux_2",
        mag_min: 15.02,
        mag_max: 15.31,
        z_hi: 0.1,
        bins: 33,
        observed_max: 0.02,
        mle: Some(0.031),
        chi2_schechter: 256.0,
        chi2_ml: 224.0,
    },
    PaperBand {
        stem: "maximum_flux_all",
        mag_min: 13.34,
        mag_max: 16.94,
        z_hi: 0.2,
        bins: 50,
        observed_max: 0.029,
        mle: None,
        chi2_schechter: 3314.0,
        chi2_ml: 3506.0,
    },
];

/// The paper's quoted fluxes [L_sun/Mpc^2] of the band edges (figure captions).
const PAPER_FLUX: [(f64, f64); 6] = [
    (15.65, 59253.0),
    (15.27, 83868.0),
    (15.31, 80527.0),
    (15.02, 105142.0),
    (16.94, 17950.0),
    (13.34, 493844.0),
];

/// What [`photometric_figures`] measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FigureSummary {
    pub bands: Vec<BandTest>,
    /// (bJ bin centre, n, corrected MLE z_pos-max, paper-formula MLE z_pos-max) per bin.
    pub zeta: Vec<(f64, usize, f64, f64)>,
}

/// Draws the four figures and writes their CSV tables into `dir` from catalog `rows`;
/// `source` names the catalog in titles. Returns the measured numbers.
pub fn photometric_figures(
    rows: &[Row],
    source: &str,
    cosmo: &PhotometricSetup,
    dir: &Path,
    written: &mut Vec<String>,
) -> Result<FigureSummary> {
    let (s, m) = Lf::paper_presets(cosmo)?;
    let comp = Completeness::paper_2dfgrs(cosmo);
    let z_complete = comp.z_complete(cosmo);
    let mut bands = Vec::new();
    for b in &BANDS {
        let (stem, lo, hi) = (b.stem, b.mag_min, b.mag_max);
        let spec = BandSpec {
            mag_min: lo,
            mag_max: hi,
            z_lo: 0.001,
            z_hi: b.z_hi,
            bins: b.bins,
        };
        let t = band_test(rows, &[s, m], cosmo, &spec, &comp)?;
        let centers = t.hist.centers();
        let obs: Vec<(f64, f64, f64)> = centers
            .iter()
            .zip(&t.hist.counts)
            .map(|(&z, &n)| (z, n as f64, (n as f64).sqrt()))
            .collect();
        let mut p = XyPlot::new(
            &format!(
                "{source}: {lo} <= bJ <= {hi} (chi2 Schechter {:.0}, M-L {:.0}, {} dof)",
                t.laws[0].chi2.chi2, t.laws[1].chi2.chi2, t.laws[0].chi2.dof
            ),
            "z (heliocentric)",
            "galaxies per bin",
        );
        p.series.push(Series {
            label: format!("observed, n = {} (sqrt N errors)", t.n),
            points: obs.clone(),
            style: Style::ErrorBars,
            color: PALETTE[5],
        });
        for (law, style, color, name) in [
            (&t.laws[0], Style::Line, PALETTE[0], "Schechter"),
            (&t.laws[1], Style::Dashed, PALETTE[1], "M-L"),
        ] {
            p.series.push(Series::new(
                name,
                centers.iter().copied().zip(law.expected.iter().copied()),
                style,
                color,
            ));
        }
        p.vlines
            .push((z_complete, format!("complete for z <= {z_complete:.4}")));
        for f in save(&p, &dir.join(stem), 900, 600)? {
            written.push(file_name(&f));
        }
        let csv = dir.join(format!("{stem}.csv"));
        crate::output::write_atomic(&csv, |w| {
            writeln!(
                w,
                "# {source}, {lo} <= bJ <= {hi}; expected counts scaled to n"
            )?;
            writeln!(w, "z_lo,z_hi,observed,error,expected_schechter,expected_ml")?;
            for (i, o) in obs.iter().enumerate() {
                writeln!(
                    w,
                    "{},{},{},{},{},{}",
                    t.hist.edges[i],
                    t.hist.edges[i + 1],
                    o.1,
                    o.2,
                    t.laws[0].expected[i],
                    t.laws[1].expected[i]
                )?;
            }
            Ok(())
        })?;
        written.push(file_name(&csv));
        bands.push(t);
    }
    let laws = Laws {
        cosmo,
        schechter: &s,
        ml: &m,
    };
    let zeta = zeta_max_flux(rows, source, &laws, z_complete, dir, written)?;
    Ok(FigureSummary { bands, zeta })
}

/// The cosmology and the two luminosity functions a figure compares.
struct Laws<'a> {
    cosmo: &'a PhotometricSetup,
    schechter: &'a Lf,
    ml: &'a Lf,
}

fn zeta_max_flux(
    rows: &[Row],
    source: &str,
    laws: &Laws,
    z_complete: f64,
    dir: &Path,
    written: &mut Vec<String>,
) -> Result<Vec<(f64, usize, f64, f64)>> {
    let (cosmo, s, m) = (laws.cosmo, laws.schechter, laws.ml);
    // bJ bins of 0.2 mag over the paper's total band; bins with < 10 galaxies are skipped.
    let (lo, hi, w) = (13.34f64, 16.94f64, 0.2f64);
    let nb = ((hi - lo) / w).round() as usize;
    let fac = s.zpos_factor()?;
    let mut pts = Vec::new();
    for i in 0..nb {
        let (a, b) = (lo + w * i as f64, lo + w * (i + 1) as f64);
        let zs: Vec<f64> = rows
            .iter()
            .filter(|r| r.mag.is_some_and(|mm| mm >= a && mm < b) && r.z >= 0.001 && r.z <= 0.3)
            .map(|r| r.z)
            .collect();
        if zs.len() >= 10 {
            pts.push((
                0.5 * (a + b),
                zs.len(),
                zcrit_mle(s, &zs)? * fac,
                zcrit_mle_paper(s, &zs)? * fac,
            ));
        }
    }
    if pts.is_empty() {
        return Err(Error::Input(
            "no magnitude bin of 13.34..16.94 has 10 galaxies".into(),
        ));
    }
    let curve = |lf: &Lf| -> Result<Vec<(f64, f64)>> {
        (0..=72)
            .map(|i| {
                let mm = lo + (hi - lo) * i as f64 / 72.0;
                Ok((mm, zpos_max_single(lf, cosmo, cosmo.flux(mm)?)?))
            })
            .collect()
    };
    let mut p = XyPlot::new(
        &format!("{source}: z_pos-max versus bJ"),
        "bJ [mag]",
        "z_pos-max",
    );
    let top = pts.iter().map(|q| q.3).fold(curve(s)?[72].1, f64::max);
    p.y_range = Some((0.0, 1.4 * top));
    p.series.push(Series::new(
        "MLE (corrected), Schechter",
        pts.iter().map(|q| (q.0, q.2)),
        Style::Points,
        PALETTE[5],
    ));
    p.series.push(Series::new(
        "MLE (paper's formula)",
        pts.iter().map(|q| (q.0, q.3)),
        Style::Points,
        PALETTE[4],
    ));
    p.series.push(Series::new(
        "Schechter, eq. zmax_sch",
        curve(s)?,
        Style::Line,
        PALETTE[0],
    ));
    p.series.push(Series::new(
        "M-L, eq. zmax_mia",
        curve(m)?,
        Style::Dashed,
        PALETTE[1],
    ));
    p.series.push(Series::new(
        &format!("complete for z <= {z_complete:.4}"),
        [(lo, z_complete), (hi, z_complete)],
        Style::Line,
        PALETTE[2],
    ));
    for f in save(&p, &dir.join("zeta_max_flux"), 900, 600)? {
        written.push(file_name(&f));
    }
    let csv = dir.join("zeta_max_flux.csv");
    crate::output::write_atomic(&csv, |w| {
        writeln!(w, "# {source}; theory at the bin-centre flux")?;
        writeln!(
            w,
            "bj,n,z_pos_max_mle,z_pos_max_mle_paper,z_pos_max_schechter,z_pos_max_ml"
        )?;
        for q in &pts {
            let f = cosmo.flux(q.0).map_err(std::io::Error::other)?;
            let zs = zpos_max_single(s, cosmo, f).map_err(std::io::Error::other)?;
            let zm = zpos_max_single(m, cosmo, f).map_err(std::io::Error::other)?;
            writeln!(w, "{},{},{},{},{zs},{zm}", q.0, q.1, q.2, q.3)?;
        }
        Ok(())
    })?;
    written.push(file_name(&csv));
    Ok(pts)
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn f(v: f64, d: usize) -> String {
    format!("{v:.d$}")
}

/// The paper section.
pub fn run(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    let cosmo = PhotometricSetup::default();
    let (s, m) = Lf::paper_presets(&cosmo)?;
    report.section("Photometry: N(z) in flux bands, z_pos-max, MLE, Malmquist bias");
    let n_cat = if ctx.quick { 6_000 } else { 30_000 };
    report.para(&format!(
        "H0 = {} km/s/Mpc, h = {}, M_sun = {} (b_J). The real 2dFGRS is not shipped: the catalog \
         below is a synthetic flux-limited one of {n_cat} galaxies with 13.34 <= bJ <= 16.94 and \
         0.001 <= z <= 0.3, drawn exactly from the Schechter law (Madgwick et al. 2002) in a \
         homogeneous universe (seed {}). The same code reads the real file: `voronet photometry \
         test --catalog FILE --format 2dfgrs`.",
        cosmo.h0, cosmo.h, cosmo.msun, ctx.seed
    ));
    // Fluxes.
    let mut rows = Vec::new();
    for &(mag, paper) in &PAPER_FLUX {
        let ours = cosmo.flux(mag)?;
        rows.push(vec![
            f(mag, 2),
            f(ours, 1),
            f(paper, 0),
            format!("{:+.3} %", (ours / paper - 1.0) * 100.0),
        ]);
    }
    report.table(
        &["bJ", "f ours [L_sun/Mpc^2]", "f paper", "ours/paper - 1"],
        &rows,
    );
    report.para(
        "f = 10^(0.4 (M_sun + 25 - m)) / (4 pi) reproduces 15.65 -> 59253 to 0.02 %; the other \
         caption fluxes differ by up to 0.7 % and the 15.02-15.31 caption (80527-105142) does \
         not belong to that band (SPEC section 9).",
    );
    // Synthetic catalog and the three band figures.
    let spec = SyntheticSpec {
        lf: s,
        cosmo,
        mag_min: 13.34,
        mag_max: 16.94,
        z_min: 0.001,
        z_max: 0.3,
        n: n_cat,
        seed: ctx.seed ^ 0x5_0707,
    };
    let cat: Vec<Row> = flux_limited_catalog(&spec)?
        .iter()
        .map(|g| Row {
            z: g.z,
            mag: Some(g.mag),
        })
        .collect();
    let mut written = Vec::new();
    let summary = photometric_figures(
        &cat,
        "synthetic 2dFGRS-like",
        &cosmo,
        &ctx.out_dir,
        &mut written,
    )?;
    for w in written {
        report.output(&w);
    }
    let mut rows = Vec::new();
    for (t, b) in summary.bands.iter().zip(&BANDS) {
        let (sl, ml) = (&t.laws[0], &t.laws[1]);
        rows.push(vec![
            format!("{}-{}", b.mag_min, b.mag_max),
            t.n.to_string(),
            format!("{} / {}", f(t.z_pos_max_observed, 4), f(b.observed_max, 3)),
            format!(
                "{} / {}",
                f(sl.z_pos_max_theory, 4),
                f(ml.z_pos_max_theory, 4)
            ),
            format!(
                "{} / {}",
                f(sl.z_pos_max_mle, 4),
                b.mle.map(|v| f(v, 3)).unwrap_or_else(|| "-".into())
            ),
            f(sl.z_pos_max_mle_paper, 4),
            format!(
                "{} ({} dof) / {}",
                f(sl.chi2.chi2, 1),
                sl.chi2.dof,
                f(b.chi2_schechter, 0)
            ),
            format!(
                "{} ({} dof) / {}",
                f(ml.chi2.chi2, 1),
                ml.chi2.dof,
                f(b.chi2_ml, 0)
            ),
        ]);
    }
    report.table(
        &[
            "bJ band",
            "n",
            "observed max ours / paper",
            "theory max Schechter / M-L",
            "MLE z_pos-max ours / paper",
            "paper's MLE formula on our sample",
            "chi2 Schechter ours / paper",
            "chi2 M-L ours / paper",
        ],
        &rows,
    );
    report.para(
        "The paper's chi^2 values come from the real 2dFGRS (clustered, with Malmquist bias and \
         magnitude errors) and cannot be reproduced from a homogeneous synthetic sample: here \
         the Schechter curve is the truth, so its reduced chi^2 should be ~1 and the M-L curve \
         shows how far the two laws' shapes differ at this sample size.",
    );
    // MLE: synthetic single-flux samples with known z_crit.
    let n_mle = if ctx.quick { 4_000 } else { 40_000 };
    let flux = cosmo.flux(15.65)?;
    let mut rows = Vec::new();
    for lf in [s, m] {
        let truth = nz::z_crit(&lf, &cosmo, flux)?;
        let zs = single_flux_redshifts(&lf, &cosmo, flux, n_mle, ctx.seed ^ 0xA11)?;
        let ours = zcrit_mle(&lf, &zs)?;
        let paper = zcrit_mle_paper(&lf, &zs)?;
        rows.push(vec![
            lf.key().to_string(),
            f(truth, 5),
            f(ours, 5),
            format!("{:+.2} %", (ours / truth - 1.0) * 100.0),
            f(paper, 5),
            format!("{:+.2} %", (paper / truth - 1.0) * 100.0),
            f(mle_ratio(&lf)?, 6),
        ]);
    }
    report.para(&format!(
        "MLE of z_crit on {n_mle} redshifts drawn from the single-flux model at f(15.65) (known \
         z_crit). The corrected estimator uses the normalised p(z | z_crit); the paper's drops \
         its z_crit dependence and is biased by the constant ratio in the last column."
    ));
    report.table(
        &[
            "law",
            "true z_crit",
            "corrected MLE",
            "bias",
            "paper's MLE",
            "bias",
            "ratio corrected/paper",
        ],
        &rows,
    );
    // Completeness.
    let comp = Completeness::paper_2dfgrs(&cosmo);
    report.para(&format!(
        "Malmquist bias: m_L = 19.61 and M_max - 5 log10 h = {} (M_max = {:.3} at h = {}) give \
         completeness up to z = {:.5} (paper: z <= 0.0442); M_min ({:.3}) only scales eps(z) \
         below 100 % and does not move the boundary.",
        crate::photometry::malmquist::ABS_MAX_H_PAPER,
        comp.abs_max,
        cosmo.h,
        comp.z_complete(&cosmo),
        comp.abs_min
    ));
    let band1 = cosmo.band(15.27, 15.65)?;
    report.numbers.insert(
        "photometry".into(),
        json!({
            "flux_15_65": cosmo.flux(15.65)?,
            "z_pos_max_band1_schechter": zpos_max_band(&s, &cosmo, &band1)?,
            "z_pos_max_band1_ml": zpos_max_band(&m, &cosmo, &band1)?,
            "mle_ratio_schechter": mle_ratio(&s)?,
            "mle_ratio_ml": mle_ratio(&m)?,
            "z_complete": comp.z_complete(&cosmo),
            "bands": summary.bands.iter().map(|t| json!({
                "mag_min": t.spec.mag_min, "mag_max": t.spec.mag_max, "n": t.n,
                "z_pos_max_observed": t.z_pos_max_observed,
                "chi2_schechter": t.laws[0].chi2.chi2, "chi2_ml": t.laws[1].chi2.chi2,
                "dof": t.laws[0].chi2.dof,
                "z_pos_max_mle_schechter": t.laws[0].z_pos_max_mle,
                "z_pos_max_mle_schechter_paper": t.laws[0].z_pos_max_mle_paper,
            })).collect::<Vec<_>>(),
        }),
    );
    Ok(())
}
