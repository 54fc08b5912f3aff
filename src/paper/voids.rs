//! Paper section: the statistics of the volumes (Table 3, figures gamma_kiang_6, gamma_rumeni,
//! confronto) and the Eridanus supervoid probabilities, from exact cells of the paper preset and
//! from its lattice volumes (the paper's method).

use super::{PaperContext, Report};
use crate::error::Result;
use crate::lattice::crosscheck::cells_inside;
use crate::plots::{self, PALETTE, Series, Style, XyPlot};
use crate::stats::tails::format_log10;
use crate::stats::tails::{
    PAPER_H, TailValues, eridanus_ratios, expected_count, ratio_probabilities,
};
use crate::stats::{VolumeLaw, VolumeStatistics, analyse};
use crate::volumes::{CellSelection, LatticeCells, cell_volumes, lattice_run, lattice_volumes};

/// Step histogram (as a density) with law curves, for gamma_kiang_6 and gamma_rumeni.
fn histogram_figure(
    ctx: &PaperContext,
    report: &mut Report,
    st: &VolumeStatistics,
    stem: &str,
    title: &str,
    laws: &[(VolumeLaw, String, Style)],
) -> Result<()> {
    let h = &st.histogram;
    let dens = h.density();
    let edges = h.edges();
    let mut pts: Vec<(f64, f64)> = edges.iter().zip(&dens).map(|(e, d)| (*e, *d)).collect();
    pts.push((edges[edges.len() - 1], 0.0));
    let mut fig = XyPlot::new(title, "normalised volume x = V / <V>", "frequency density");
    fig.series.push(Series::new(
        &format!("{} exact cells, NBIN = {}", st.cells, st.nbin),
        pts,
        Style::Step,
        PALETTE[0],
    ));
    let xmax = edges[edges.len() - 1];
    for (i, (law, label, style)) in laws.iter().enumerate() {
        fig.series.push(Series::new(
            label,
            (0..=400).map(|j| {
                let x = xmax * j as f64 / 400.0;
                (x, law.pdf(x))
            }),
            *style,
            PALETTE[1 + i],
        ));
    }
    plots::save(&fig, &ctx.path(stem), 900, 600)?;
    report.output(&format!("{stem}.png"));
    report.output(&format!("{stem}.svg"));
    report.para(&format!("![{stem}]({stem}.png)"));
    Ok(())
}

/// Lattice points per axis for the full run's lattice column: the paper used 400-600 (500 for
/// Table 3); 400 keeps this section well under a minute on 2 cores (docs/voids.md).
pub const LATTICE_PIXELS: usize = 400;

pub fn run(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    report.section("The statistics of the volumes (Table 3) and the Eridanus supervoid");
    let net = ctx.paper_network()?;
    let (preset, domain, seeds, t) = (net.preset, net.domain, &net.seeds, &net.tessellation);
    let n = seeds.len();
    let selection = CellSelection::Interior {
        analysis: preset.analysis_box()?,
    };
    let vols = cell_volumes(t, seeds, false, &selection)?;
    let st = analyse(&vols, 40)?;
    let (kc, km) = (&st.kiang_free_chi2, &st.kiang_mle);
    // Lattice volumes on the same seeds (docs/voids.md: why this pixel count).
    let pixels = if ctx.quick { 60 } else { LATTICE_PIXELS };
    let analysis = preset.analysis_box()?;
    let t0 = std::time::Instant::now();
    let run = lattice_run(&domain, &analysis, seeds, pixels, None)?;
    let lattice_s = t0.elapsed().as_secs_f64();
    let lat = run.lattice;
    let (_, seen) = lattice_volumes(&run, None)?;
    let sl = analyse(&seen, 40)?;
    let mask = cells_inside(t, lat.lo, lat.hi());
    let (ids_in, lat_in) = lattice_volumes(&run, Some(&mask))?;
    let exact_in: Vec<f64> = ids_in.iter().map(|&i| t.cells[i].volume).collect();
    let (sli, sei) = (analyse(&lat_in, 40)?, analyse(&exact_in, 40)?);
    let rel: Vec<f64> = ids_in
        .iter()
        .zip(&lat_in)
        .map(|(&i, v)| v / t.cells[i].volume - 1.0)
        .collect();
    let rel_rms = (rel.iter().map(|e| e * e).sum::<f64>() / rel.len() as f64).sqrt();
    report.para(&format!(
        "Exact cells of the paper preset (N_s = {n} Poisson seeds in the walled cube of side {:.0} km/s, \
         seed {}); selection: {} ({} cells). x = V / <V> over the selected cells, NBIN = 40 classes of \
         [0, max x]; chi^2 is Pearson's with expected counts integrated over each class, classes merged \
         until each holds >= 5 cells (docs/voids.md). Sample variance of x: {:.4} +- {:.4} \
         (Poisson-Voronoi literature 0.1790). The paper's volumes came from the lattice method \
         (pixels = 500) on its own sample, so its chi^2 values are not expected to equal ours (chi^2 of a \
         misfitting law grows with the number of cells).",
        domain.side()[0],
        ctx.seed,
        selection.describe(),
        st.cells,
        st.moments.variance,
        st.moments.variance_error
    ));
    let chi = |c: &crate::stats::ChiSquare| {
        format!(
            "{:.1} ({} dof, p = {})",
            c.chi2,
            c.dof,
            format_log10(c.log10_p_value)
        )
    };
    let fitted = |f: &crate::stats::KiangFit| {
        format!("d = {:.4} +- {:.4} (c_k = {:.3})", f.d, f.sigma_d, f.shape)
    };
    let row = |a: &str, b: [String; 6], d: &str, e: &str| {
        let mut r = vec![a.to_string()];
        r.extend(b);
        r.extend([d.to_string(), e.to_string()]);
        r
    };
    let (ic, im) = (&sli.kiang_free_chi2, &sli.kiang_mle);
    let (lc, lm) = (&sl.kiang_free_chi2, &sl.kiang_mle);
    let fixed = || "fixed".to_string();
    let rows = vec![
        row(
            "H(x; d), d = 3 (c_k = 6)",
            [
                fixed(),
                chi(&st.kiang_d3),
                fixed(),
                chi(&sl.kiang_d3),
                fixed(),
                chi(&sli.kiang_d3),
            ],
            "d = 3",
            "1778",
        ),
        row(
            "H(x; d), d free, min chi^2",
            [
                fitted(kc),
                chi(&kc.chi2),
                fitted(lc),
                chi(&lc.chi2),
                fitted(ic),
                chi(&ic.chi2),
            ],
            "d = 2.75 (c_k = 5.5), free",
            "414",
        ),
        row(
            "H(x; d), d free, max likelihood",
            [
                fitted(km),
                chi(&km.chi2),
                fitted(lm),
                chi(&lm.chi2),
                fitted(im),
                chi(&im.chi2),
            ],
            "-",
            "-",
        ),
        row(
            "H(x; d), d = 2.75 (the paper's value)",
            [
                fixed(),
                chi(&st.kiang_d275),
                fixed(),
                chi(&sl.kiang_d275),
                fixed(),
                chi(&sli.kiang_d275),
            ],
            "d = 2.75",
            "414",
        ),
        row(
            "FN(x; d), d = 3",
            [
                "none".into(),
                chi(&st.fn_d3),
                "none".into(),
                chi(&sl.fn_d3),
                "none".into(),
                chi(&sli.fn_d3),
            ],
            "d = 3",
            "565",
        ),
    ];
    report.table(
        &[
            "PDF",
            "parameter (exact cells)",
            "chi^2 exact cells",
            "parameter (lattice, all cells seen)",
            "chi^2 lattice, all seen",
            "parameter (lattice, cells inside)",
            "chi^2 lattice, inside",
            "paper parameter",
            "chi^2 paper (lattice, pixels = 500)",
        ],
        &rows,
    );
    report.para(&format!(
        "Lattice columns, same seeds: \"all cells seen\" = {} ({} cells; var(x) = {:.4} +- {:.4}; {:.1} s \
         for labelling {:.3e} points{}). The cells cut by the cube's faces enter with their part inside \
         and add many small volumes (see the chi^2 values). \"cells inside\" = the {} cells lying \
         entirely inside the cube, whose lattice and exact volumes give var(x) {:.4} / {:.4}, \
         Kiang d (MLE) {:.4} / {:.4} (+- {:.4}), chi^2 Kiang d free {:.1} / {:.1}; rms relative \
         volume error {:.2e}.",
        LatticeCells::Seen.describe(&lat),
        sl.cells,
        sl.moments.variance,
        sl.moments.variance_error,
        lattice_s,
        lat.len() as f64,
        if ctx.quick {
            format!(" (QUICK lattice; the full run uses {LATTICE_PIXELS})")
        } else {
            String::new()
        },
        sli.cells,
        sli.moments.variance,
        sei.moments.variance,
        sli.kiang_mle.d,
        sei.kiang_mle.d,
        sei.kiang_mle.sigma_d,
        sli.kiang_free_chi2.chi2.chi2,
        sei.kiang_free_chi2.chi2.chi2,
        rel_rms
    ));
    let mut order = [
        ("Kiang d free", kc.chi2.chi2),
        ("Kiang d = 3", st.kiang_d3.chi2),
        ("FN d = 3", st.fn_d3.chi2),
    ];
    order.sort_by(|a, b| a.1.total_cmp(&b.1));
    report.para(&format!(
        "Measured chi^2 ordering (best first): {} < {} < {}. The paper's: Kiang d free (414) < FN d = 3 (565) < Kiang d = 3 (1778).",
        order[0].0, order[1].0, order[2].0
    ));
    histogram_figure(
        ctx,
        report,
        &st,
        "gamma_kiang_6",
        "Normalised volumes with the Kiang gamma variate H(x; d)",
        &[
            (
                VolumeLaw::Kiang { d: 3.0 },
                format!("H(x; d=3), chi2 = {:.0}", st.kiang_d3.chi2),
                Style::Line,
            ),
            (
                kc.law(),
                format!("H(x; d={:.3}) fitted, chi2 = {:.0}", kc.d, kc.chi2.chi2),
                Style::Dashed,
            ),
        ],
    )?;
    histogram_figure(
        ctx,
        report,
        &st,
        "gamma_rumeni",
        "Normalised volumes with Ferenc & Neda FN(x; d)",
        &[(
            VolumeLaw::FerencNeda { d: 3.0 },
            format!("FN(x; d=3), chi2 = {:.0}", st.fn_d3.chi2),
            Style::Line,
        )],
    )?;
    // confronto: the two PDFs on a logarithmic scale (log10 pdf on a linear axis: the shared
    // log-axis labels are unreadable over 22 decades), out to the Eridanus diameter ratio.
    let mut fig = XyPlot::new(
        "Kiang H(x; 2.75) and Ferenc-Neda FN(x; 3) at large volumes",
        "normalised volume x = V / <V>",
        "log10 pdf",
    );
    let xs = |j: usize| 0.05 + 11.95 * j as f64 / 600.0;
    for (i, (law, style)) in [
        (VolumeLaw::Kiang { d: 2.75 }, Style::Line),
        (VolumeLaw::FerencNeda { d: 3.0 }, Style::Dashed),
    ]
    .iter()
    .enumerate()
    {
        fig.series.push(Series::new(
            &law.label(),
            (0..=600).map(|j| (xs(j), law.log10_pdf(xs(j)))),
            *style,
            PALETTE[1 + i],
        ));
    }
    fig.vlines.push((3.0, "x = 3".into()));
    fig.vlines.push((300.0 / 27.0, "x = 300/27".into()));
    fig.y_range = Some((-22.0, 0.5));
    plots::save(&fig, &ctx.path("confronto"), 900, 600)?;
    report.output("confronto.png");
    report.output("confronto.svg");
    report.para("![confronto](confronto.png)");

    // Large voids.
    let (r_paper, r_h) = eridanus_ratios(PAPER_H);
    let p3 = ratio_probabilities(3.0, 2.75)?;
    let pe = ratio_probabilities(r_paper, 2.75)?;
    let ph = ratio_probabilities(r_h, 2.75)?;
    let f = |l: f64| format_log10(l);
    let sf_row = |label: String, t: &TailValues| {
        vec![
            label,
            format!("{} / {}", f(t.log10_sf_fn), f(t.log10_sf_kiang)),
            "-".to_string(),
        ]
    };
    let rows = vec![
        vec![
            "FN(3; 3), pdf value".into(),
            f(p3.as_volume.log10_pdf_fn),
            "3.2e-3".into(),
        ],
        vec![
            "H(3; 2.75), pdf value".into(),
            f(p3.as_volume.log10_pdf_kiang),
            "2.1e-3".into(),
        ],
        vec![
            "FN(300/27; 3), pdf value".into(),
            f(pe.as_volume.log10_pdf_fn),
            "1.47e-18".into(),
        ],
        vec![
            "H(300/27; 2.75), pdf value".into(),
            f(pe.as_volume.log10_pdf_kiang),
            "~0".into(),
        ],
        sf_row(
            "P(X > 3), FN / Kiang 2.75 (volume 3x the mean)".into(),
            &p3.as_volume,
        ),
        sf_row(
            "P(X > 27), FN / Kiang (diameter 3x the mean)".into(),
            &p3.as_diameter,
        ),
        sf_row(
            format!("P(X > {r_paper:.4}), 300/27 read as a volume ratio"),
            &pe.as_volume,
        ),
        sf_row(
            format!(
                "P(X > {:.1}), 300/27 as a diameter ratio (x = (300/27)^3)",
                pe.as_diameter.x
            ),
            &pe.as_diameter,
        ),
        sf_row(
            format!("P(X > {r_h:.4}), 300 Mpc / (27/h Mpc), h = {PAPER_H}, as a volume ratio"),
            &ph.as_volume,
        ),
        sf_row(
            format!(
                "P(X > {:.1}), 300 h / 27 as a diameter ratio",
                ph.as_diameter.x
            ),
            &ph.as_diameter,
        ),
    ];
    report.para(
        "Large voids. The paper's \"probabilities\" are pdf values at x = the ratio (reproduced, labelled as \
         pdf values); the probability of a void at least that large is the survival function P(X > x). \
         300/27 = 11.11 is a ratio of diameters (the paper drops h: 300 Mpc against 27/h Mpc is 300 h / 27 = 6.92 \
         at h = 0.623), so the normalised volume is its cube, 1372 (the paper writes 1.37e3 but evaluates the pdf at 11.11).",
    );
    report.table(&["quantity", "voronet", "paper"], &rows);
    // Expected number in the paper's analysis cube (side 131,908 km/s / H0) of such voids.
    let h0 = 100.0 * PAPER_H;
    let side_mpc = preset.side / h0;
    let survey = side_mpc.powi(3);
    let mean_cell = preset.mean_cell_volume() / h0.powi(3);
    let (cells, le_paper) = expected_count(survey, mean_cell, pe.as_diameter.log10_sf_fn)?;
    let mean_diam = (6.0 * mean_cell / std::f64::consts::PI).cbrt();
    let r_cell = 300.0 / mean_diam;
    let pc = ratio_probabilities(r_cell, 2.75)?;
    let (_, le_cell) = expected_count(survey, mean_cell, pc.as_diameter.log10_sf_fn)?;
    let (_, le_cell_k) = expected_count(survey, mean_cell, pc.as_diameter.log10_sf_kiang)?;
    report.para(&format!(
        "Expected number of Eridanus-size voids in the paper's analysis cube ({side_mpc:.0} Mpc)^3 = {survey:.3e} Mpc^3 \
         holding {cells:.0} cells of the preset's mean volume {mean_cell:.4e} Mpc^3 (equal-volume sphere diameter \
         {mean_diam:.1} Mpc): with the paper's ratio 300/27 as diameters, FN gives {} voids; with the preset's own mean \
         diameter (ratio {r_cell:.3}, x = {:.1}) FN gives {} and Kiang d = 2.75 gives {}.",
        f(le_paper),
        pc.as_diameter.x,
        f(le_cell),
        f(le_cell_k)
    ));
    report.numbers.insert(
        "voids".into(),
        serde_json::json!({
            "seeds": n, "selection": selection.describe(), "statistics": st,
            "lattice": { "pixels": pixels, "spacing": lat.spacing, "elapsed_s": lattice_s, "ties": run.ties,
                "selection": LatticeCells::Seen.describe(&lat), "statistics": sl,
                "inside_cube": { "cells": sli.cells, "statistics_lattice": sli, "statistics_exact": sei,
                    "volume_rel_err_rms": rel_rms } },
            "ratio_3": p3, "eridanus_paper_ratio": pe, "eridanus_h_ratio": ph,
            "eridanus_preset_ratio": pc,
            "expected_in_analysis_cube": { "survey_mpc3": survey, "mean_cell_mpc3": mean_cell, "cells": cells,
                "log10_fn_paper_ratio": le_paper, "log10_fn_preset_ratio": le_cell, "log10_kiang_preset_ratio": le_cell_k },
            "paper": { "chi2_kiang_d3": 1778, "chi2_kiang_d275": 414, "chi2_fn_d3": 565, "pdf_fn_3": 3.2e-3, "pdf_kiang_275_3": 2.1e-3, "pdf_fn_eridanus": 1.47e-18 },
        }),
    );
    // Table 3 as CSV.
    let csv = ctx.path("table3_volumes.csv");
    crate::output::write_atomic(&csv, |w| {
        writeln!(
            w,
            "# voronet paper: Table 3; exact: {} ({} cells); lattice: {} ({} cells); seed {}; NBIN 40",
            selection.describe(),
            st.cells,
            LatticeCells::Seen.describe(&lat),
            sl.cells,
            ctx.seed
        )?;
        writeln!(
            w,
            "pdf,d,sigma_d,chi2,dof,log10_p,lattice_d,lattice_sigma_d,lattice_chi2,lattice_dof,lattice_log10_p,chi2_paper"
        )?;
        let cols = |s: &VolumeStatistics, which: usize| {
            let (d, sd, c) = match which {
                0 => (3.0, 0.0, &s.kiang_d3),
                1 => (
                    s.kiang_free_chi2.d,
                    s.kiang_free_chi2.sigma_d,
                    &s.kiang_free_chi2.chi2,
                ),
                2 => (s.kiang_mle.d, s.kiang_mle.sigma_d, &s.kiang_mle.chi2),
                3 => (2.75, 0.0, &s.kiang_d275),
                _ => (3.0, 0.0, &s.fn_d3),
            };
            format!("{d},{sd},{},{},{}", c.chi2, c.dof, c.log10_p_value)
        };
        for (k, (name, paper)) in [
            ("kiang_d3", "1778"),
            ("kiang_free_chi2", ""),
            ("kiang_free_mle", ""),
            ("kiang_d2.75", "414"),
            ("fn_d3", "565"),
        ]
        .iter()
        .enumerate()
        {
            writeln!(w, "{name},{},{},{paper}", cols(&st, k), cols(&sl, k))?;
        }
        Ok(())
    })?;
    report.output("table3_volumes.csv");
    Ok(())
}
