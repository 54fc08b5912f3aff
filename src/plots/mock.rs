//! The survey mock's comparison (xi(s) of the data against mocks of several cell sizes): its
//! figure and its CSV table ([`crate::surveys::mock::compare`] computes it).

use super::{PALETTE, Series, Style, XyPlot};
use crate::error::Result;
use crate::surveys::mock::{Comparison, NULL_LABEL};
use std::path::Path;

/// The comparison's table as CSV: one row per sample (fit and chi^2), then one row per sample
/// and bin; labels are quoted (they hold commas). `header` lines are written as `# ` comments first.
pub fn write_comparison_csv(c: &Comparison, path: &Path, header: &[String]) -> Result<()> {
    crate::output::write_atomic(path, |w| {
        for h in header {
            writeln!(w, "# {}", h.replace(['\n', '\r'], " "))?;
        }
        writeln!(
            w,
            "# xi: Landy-Szalay, {} log bins {}-{} Mpc/h, {} jackknife RA slabs, {} randoms; fit over {}-{} Mpc/h; chi2 over {}-{} Mpc/h with the data's jackknife errors (chi2_both: mock's added in quadrature)",
            c.cfg.nbins,
            c.cfg.rmin,
            c.cfg.rmax,
            c.cfg.jackknife,
            c.randoms,
            c.cfg.fit_min,
            c.cfg.fit_max,
            c.cfg.chi2_min,
            c.cfg.chi2_max
        )?;
        writeln!(
            w,
            "kind,label,cell_diameter,sigma,galaxies,s0,s0_err,gamma,gamma_err,chi2,chi2_both,chi2_bins,s,xi,xi_err_jack"
        )?;
        let o = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
        for r in &c.rows {
            writeln!(
                w,
                "summary,\"{}\",{},{},{},{},{},{},{},{},{},{},,,",
                r.label,
                o(r.cell_diameter),
                o(r.sigma),
                r.galaxies,
                o(r.fit.map(|f| f.r0)),
                o(r.fit.map(|f| f.sigma_r0)),
                o(r.fit.map(|f| f.gamma)),
                o(r.fit.map(|f| f.sigma_gamma)),
                o(r.chi2.map(|x| x.chi2)),
                o(r.chi2.map(|x| x.chi2_both)),
                r.chi2.map_or(String::new(), |x| x.bins.to_string()),
            )?;
        }
        for r in &c.rows {
            for b in &r.bins {
                writeln!(
                    w,
                    "bin,\"{}\",{},{},{},,,,,,,,{},{},{}",
                    r.label,
                    o(r.cell_diameter),
                    o(r.sigma),
                    r.galaxies,
                    b.r,
                    b.xi,
                    o(b.xi_err_jack)
                )?;
            }
        }
        Ok(())
    })
}

/// The figure's colours: the shared palette, then two more (up to 8 samples without repeats).
const COLORS: [plotters::style::RGBColor; 8] = [
    PALETTE[0],
    PALETTE[1],
    PALETTE[2],
    PALETTE[3],
    PALETTE[4],
    PALETTE[5],
    plotters::style::RGBColor(0, 170, 190),
    plotters::style::RGBColor(230, 90, 170),
];

/// Lower end of the figure's xi axis: bins below it (or negative) are not drawn.
pub const Y_FLOOR: f64 = 2e-3;

/// The figure: xi(s) of the data with jackknife error bars, each mock's xi (points joined by
/// lines), and each sample's fitted power law (dashed, over its fit range); log-log, bins with
/// xi >= [`Y_FLOOR`] only (the CSV has them all).
pub fn comparison_plot(c: &Comparison, title: &str) -> XyPlot {
    let mut p = XyPlot::new(
        title,
        "s [Mpc/h]",
        "xi(s)  (bins with xi < 0.002 not drawn)",
    );
    p.log_x = true;
    p.log_y = true;
    let mut ymax: f64 = 0.0;
    for (k, r) in c.rows.iter().enumerate() {
        let color = if r.label == NULL_LABEL {
            plotters::style::RGBColor(150, 100, 40)
        } else {
            COLORS[k % COLORS.len()]
        };
        let fit = r
            .fit
            .map(|f| format!(": s0 = {:.2}, gamma = {:.2}", f.r0, f.gamma))
            .unwrap_or_default();
        let chi = r
            .chi2
            .map(|x| format!(", chi2 = {:.0} / {}", x.chi2, x.bins))
            .unwrap_or_default();
        let label = format!("{}{fit}{chi}", r.label);
        ymax = r.bins.iter().map(|b| b.xi).fold(ymax, f64::max);
        if k == 0 {
            p.series.push(Series {
                label: format!("{label} (jackknife errors)"),
                points: r
                    .bins
                    .iter()
                    .filter(|b| b.xi >= Y_FLOOR && b.r > 0.0)
                    .map(|b| (b.r, b.xi, b.err().min(0.999 * b.xi)))
                    .collect(),
                style: Style::ErrorBars,
                color,
            });
        } else {
            // Runs of consecutive bins with xi above the axis' floor, each a line (a log axis
            // has no xi <= 0); the null sample as points only.
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for b in &r.bins {
                if b.xi >= Y_FLOOR && b.r > 0.0 {
                    runs.last_mut().expect("one run").push((b.r, b.xi));
                } else if !runs.last().expect("one run").is_empty() {
                    runs.push(Vec::new());
                }
            }
            let mut first = true;
            for run in runs.into_iter().filter(|r| !r.is_empty()) {
                p.series.push(Series::new(
                    if first { &label } else { "" },
                    run.iter().copied(),
                    if run.len() > 1 && r.label != NULL_LABEL {
                        Style::Line
                    } else {
                        Style::Points
                    },
                    color,
                ));
                p.series
                    .push(Series::new("", run.iter().copied(), Style::Points, color));
                first = false;
            }
        }
        if let Some(f) = r.fit {
            let (a, b) = (c.cfg.fit_min, c.cfg.fit_max);
            p.series.push(Series::new(
                "",
                (0..=20).map(|i| {
                    let s = a * (b / a).powf(i as f64 / 20.0);
                    (s, f.at(s))
                }),
                Style::Dashed,
                color,
            ));
        }
    }
    // Room above the curves for the legend (upper right).
    if ymax > 0.0 {
        p.y_range = Some((Y_FLOOR, 40.0 * ymax));
    }
    p.x_range = Some((0.8 * c.cfg.rmin, 1.25 * c.cfg.rmax));
    p
}
