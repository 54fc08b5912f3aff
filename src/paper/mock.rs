//! Paper section `mock`: the model against a real redshift survey. Mocks of the SDSS zcat on
//! the faces of Poisson-Voronoi networks (the survey's footprint from its randoms, its N(z) and
//! total; [`crate::surveys::mock`]) for a few (cell diameter, sigma), and the Landy-Szalay
//! xi(s) of each beside the data's, with jackknife errors, power-law fits and chi^2 over
//! 1-50 Mpc/h: the comparison the paper could only make by eye.

use super::catalog::data_dir;
use super::{PaperContext, Report};
use crate::catalog::{self, Cosmology, Format, ReadOptions};
use crate::correlation::survey::SkyPoints;
use crate::error::Result;
use crate::plots;
use crate::surveys::mock::{self, Comparison, DataPoints, MockParams, XiConfig, XiRow};

/// The models of the full run: (cell diameter, sigma) in Mpc/h. D = 27 Mpc/h is the paper's
/// 2700 km/s mean void diameter, 15 and 40 bracket it; sigma = 0.5 Mpc/h is the paper's
/// 0.8 Mpc (h = 0.623), 2 Mpc/h a thick face; thin faces are the model's limit. D = 60 (thin)
/// is the cell size whose xi matches the data's amplitude at 1-20 Mpc/h (docs/survey_mock.md).
pub const MODELS: [(f64, Option<f64>); 6] = [
    (27.0, None),
    (27.0, Some(0.5)),
    (27.0, Some(2.0)),
    (15.0, Some(2.0)),
    (40.0, Some(2.0)),
    (60.0, None),
];

/// The quick run's models and redshift cut (a nearby sub-sample, so that the network is small).
pub const QUICK_MODELS: [(f64, Option<f64>); 2] = [(27.0, None), (27.0, Some(2.0))];
pub const QUICK_Z_MAX: f64 = 0.07;

fn cell(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.digits$}"))
}

/// Runs the section.
pub fn run(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    report.section("The model against a real survey: Voronoi-face mocks of the SDSS zcat");
    let files = data_dir().map(|d| {
        (
            d.join("sdss-main-zcat/zcat.dat"),
            d.join("sdss-main-zcat/randoms.1E5.555.ijack"),
        )
    });
    let Some((zf, rf)) = files.filter(|(a, b)| a.is_file() && b.is_file()) else {
        report.para(
            "skipped: this section needs `sdss-main-zcat/zcat.dat` (ra dec z weight isurvey, an SDSS \
             main-galaxy-sample redshift catalog, 0.02 < z < 0.165) and its randoms \
             `sdss-main-zcat/randoms.1E5.555.ijack` (ra dec jackknife_index) in the data directory \
             (VORONET_DATA or ../shared/data). Both are published with the SDSS clustering code of \
             J. Tinker (github.com/jltinker/clustering_code); the galaxies are the SDSS main sample \
             of the Sloan Digital Sky Survey's data releases (www.sdss.org, e.g. DR7 through the \
             NYU Value-Added Galaxy Catalog).",
        );
        report.numbers.insert(
            "mock_sdss".into(),
            serde_json::json!({"skipped": "data absent", "needs": ["sdss-main-zcat/zcat.dat", "sdss-main-zcat/randoms.1E5.555.ijack"]}),
        );
        return Ok(());
    };
    let opts = ReadOptions {
        cosmology: Cosmology::with_h0(100.0)?,
        ..ReadOptions::default()
    };
    let data = catalog::read(&zf, Format::Zcat, &opts)?;
    let rand = catalog::read(&rf, Format::ZcatRandoms, &opts)?;
    let mut d = SkyPoints::of(&data, true);
    let n_all = d.pos.len();
    let mut dirs: Vec<(f64, f64)> = rand.galaxies.iter().map(|g| (g.ra, g.dec)).collect();
    let n_rand_all = dirs.len();
    let mut base = MockParams::new(ctx.seed.wrapping_add(500));
    let models: &[(f64, Option<f64>)] = if ctx.quick {
        // The galaxies with z <= 0.07 (a network of 27,000 seeds instead of 148,000), half the
        // randoms (a random half) and a coarser mask to keep about 27 randoms per pixel.
        let keep: Vec<usize> = (0..d.z.len()).filter(|&i| d.z[i] <= QUICK_Z_MAX).collect();
        d = SkyPoints {
            pos: keep.iter().map(|&i| d.pos[i]).collect(),
            w: keep.iter().map(|&i| d.w[i]).collect(),
            ra: keep.iter().map(|&i| d.ra[i]).collect(),
            dec: keep.iter().map(|&i| d.dec[i]).collect(),
            z: keep.iter().map(|&i| d.z[i]).collect(),
            tag: keep.iter().map(|&i| d.tag[i]).collect(),
        };
        let mut rng = crate::rng::stream(ctx.seed, 21);
        use rand::Rng;
        dirs.retain(|_| rng.random::<f64>() < 0.5);
        base.mask_rows = 57;
        &QUICK_MODELS
    } else {
        &MODELS
    };
    let cfg = XiConfig::default();
    let dp = DataPoints {
        pos: &d.pos,
        ra: &d.ra,
        z: &d.z,
        weights: Some(&d.w),
    };
    let t0 = std::time::Instant::now();
    let c: Comparison = mock::compare(&dp, &dirs, models, &base, &cfg, &[], true, |_| {})?;
    let elapsed = t0.elapsed().as_secs_f64();
    let fp_mask = mock::footprint_mask(&dirs, &base)?;
    report.para(&format!(
        "Data: zcat.dat, {} galaxies{} (redshift space, D = c z / 100 km/s/Mpc in Mpc/h); footprint: the {} \
         randoms' directions{} as an equal-area mask of {} x {} pixels ({:.2} deg^2, a pixel in when it holds a \
         random; sky fraction {:.4}). Each mock: Poisson seeds with mean cell volume pi D^3 / 6 in a walled cube \
         about the observer reaching r_max + 3 D; galaxies on the faces inside the mask, shell counts (dz = 0.001) \
         a multinomial draw of the data's; thick faces by a Gaussian offset sigma along the normal. The same \
         randoms (the directions with redshifts from the data's N(z)) serve for all samples. Landy-Szalay in {} \
         log bins over {}-{} Mpc/h, jackknife over {} RA slabs of equal randoms; power law fitted over {}-{} \
         Mpc/h; chi^2 of each mock's xi against the data's over {}-{} Mpc/h with the data's jackknife errors \
         (chi2_both: the mock's errors added in quadrature). Took {:.1} s on {} threads.",
        d.pos.len(),
        if ctx.quick {
            format!(" (QUICK: those with z <= {QUICK_Z_MAX} of {n_all})")
        } else {
            String::new()
        },
        dirs.len(),
        if ctx.quick {
            format!(" (QUICK: a random half of {n_rand_all})")
        } else {
            String::new()
        },
        fp_mask.rows,
        fp_mask.cols,
        41_252.96 / (fp_mask.rows * fp_mask.cols) as f64,
        fp_mask.sky_fraction(),
        cfg.nbins,
        cfg.rmin,
        cfg.rmax,
        cfg.jackknife,
        cfg.fit_min,
        cfg.fit_max,
        cfg.chi2_min,
        cfg.chi2_max,
        elapsed,
        rayon::current_num_threads()
    ));
    let rows: Vec<Vec<String>> = c
        .rows
        .iter()
        .map(|r| {
            vec![
                r.label.clone(),
                r.galaxies.to_string(),
                r.fit.map_or("no fit".into(), |f| {
                    format!("{:.2} ± {:.2}", f.r0, f.sigma_r0)
                }),
                r.fit.map_or("no fit".into(), |f| {
                    format!("{:.2} ± {:.2}", f.gamma, f.sigma_gamma)
                }),
                r.chi2
                    .map_or("-".into(), |x| format!("{:.0} / {}", x.chi2, x.bins)),
                cell(r.chi2.map(|x| x.chi2_both), 0),
                cell(r.mock.map(|m| m.z_median), 4),
                format!("{:.1}", r.simulate_s),
            ]
        })
        .collect();
    report.table(
        &[
            "sample",
            "galaxies",
            "s_0 [Mpc/h]",
            "gamma",
            "chi^2 / bins (data errors)",
            "chi^2 (both errors)",
            "z median",
            "mock s",
        ],
        &rows,
    );
    // xi at a few scales, data and mocks.
    let picks = [1.26, 3.16, 10.0, 31.6];
    let mut xrows = Vec::new();
    for r in &c.rows {
        let mut row = vec![r.label.clone()];
        for &s in &picks {
            let b = r
                .bins
                .iter()
                .min_by(|a, b| (a.r / s).ln().abs().total_cmp(&(b.r / s).ln().abs()));
            row.push(b.map_or("-".into(), |b| format!("{:.3} ± {:.3}", b.xi, b.err())));
        }
        xrows.push(row);
    }
    report.para("xi(s) at s close to 1.3, 3.2, 10 and 32 Mpc/h (bin centres), jackknife errors:");
    report.table(
        &["sample", "s ~ 1.3", "s ~ 3.2", "s ~ 10", "s ~ 32"],
        &xrows,
    );
    let fig = plots::mock::comparison_plot(
        &c,
        "SDSS zcat and Voronoi-face mocks: redshift-space xi_LS(s)",
    );
    plots::save(&fig, &ctx.path("mock_sdss_xi"), 1000, 720)?;
    plots::mock::write_comparison_csv(
        &c,
        &ctx.path("mock_sdss_xi.csv"),
        &[
            format!("voronet {} paper section mock", env!("CARGO_PKG_VERSION")),
            format!(
                "seed {}, quick {}, mock parameters {}",
                ctx.seed,
                ctx.quick,
                serde_json::to_string(&base).expect("params serialise")
            ),
        ],
    )?;
    for f in ["mock_sdss_xi.png", "mock_sdss_xi.svg", "mock_sdss_xi.csv"] {
        report.output(f);
    }
    report.para("![mock sdss](mock_sdss_xi.png)");
    report.para(&verdict(&c));
    report.numbers.insert(
        "mock_sdss".into(),
        serde_json::json!({
            "quick": ctx.quick, "galaxies": d.pos.len(), "randoms": c.randoms,
            "sky_fraction": fp_mask.sky_fraction(), "cfg": c.cfg,
            "rows": c.rows.iter().map(|r| serde_json::json!({
                "label": r.label, "cell_diameter": r.cell_diameter, "sigma": r.sigma,
                "galaxies": r.galaxies, "fit": r.fit, "chi2": r.chi2, "mock": r.mock,
                "law_mass_dropped": r.law_mass_dropped, "simulate_s": r.simulate_s,
                "count_s": r.count_s, "bins": r.bins,
            })).collect::<Vec<_>>(),
            "elapsed_s": elapsed,
        }),
    );
    Ok(())
}

/// What the numbers say, written from them: the best mock, and where the mocks miss the data.
fn verdict(c: &Comparison) -> String {
    let data = &c.rows[0];
    let mocks: Vec<&XiRow> = c.rows[1..]
        .iter()
        .filter(|r| r.cell_diameter.is_some())
        .collect();
    let best = mocks
        .iter()
        .copied()
        .filter_map(|r| r.chi2.map(|x| (r, x)))
        .min_by(|a, b| a.1.chi2.total_cmp(&b.1.chi2));
    let Some((best, bx)) = best else {
        return "No mock could be compared.".into();
    };
    // The ratio of the mocks' xi to the data's in the chi^2 range.
    let ratios: Vec<String> = mocks
        .iter()
        .map(|r| {
            let q: Vec<f64> = r
                .bins
                .iter()
                .zip(&data.bins)
                .filter(|(_, d)| d.r >= c.cfg.chi2_min && d.r <= c.cfg.chi2_max && d.xi > 0.0)
                .map(|(m, d)| m.xi / d.xi)
                .collect();
            let lo = q.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            format!("{}: {lo:.2}-{hi:.2}", r.label)
        })
        .collect();
    format!(
        "Best mock by chi^2: {} (chi^2 = {:.0} over {} bins, {:.1} per bin). Ratio xi_mock / xi_data over \
         {}-{} Mpc/h, per mock: {}. A chi^2 per bin far above 1 is a failure of the model at the data's \
         precision, not a fit: the mocks have no free amplitude, no peculiar velocities (the data are in \
         redshift space, with fingers of god at small s) and galaxies only on faces, with none preferring \
         the network's edges and vertices.",
        best.label,
        bx.chi2,
        bx.bins,
        bx.chi2 / bx.bins as f64,
        c.cfg.chi2_min,
        c.cfg.chi2_max,
        ratios.join("; ")
    )
}
