//! Paper section `correlation` ("The correlation function for galaxies"): the local analysis on
//! thick faces (figure "correlation", exact distances and the paper's grid P(i,j,k)), and the
//! extended Landy-Szalay analysis on the real SDSS-like zcat with its own randoms.

use super::catalog::data_dir;
use super::{PaperContext, Report};
use crate::catalog::{self, Cosmology, Format, ReadOptions};
use crate::correlation::Sample;
use crate::correlation::estimators::{Estimator, XiBin};
use crate::correlation::fit::{PowerLaw, fit_power_law};
use crate::correlation::pairs::{Bins, Config};
use crate::correlation::randoms::Radial;
use crate::correlation::survey::{SkyPoints, measure, ra_regions};
use crate::correlation::thick::{LocalParams, Method, local_analysis};
use crate::error::Result;
use crate::plots::{self, PALETTE, Series, Style, XyPlot};

/// The paper's simulated fit (figure "correlation"): gamma = 2.04, r_G = 5.08 Mpc.
pub const PAPER_GAMMA: f64 = 2.04;
pub const PAPER_R_G: f64 = 5.08;
/// The observed law quoted by the paper (Zehavi et al. 2004): gamma = 1.8, r_G = 5.77/h Mpc,
/// i.e. 5.77/0.623 = 9.26 Mpc with the paper's h = 0.623.
pub const OBS_GAMMA: f64 = 1.8;
pub const OBS_R_G_H: f64 = 5.77;
pub const PAPER_H: f64 = 0.623;

/// A log-log plot of xi with error bars (bins with xi > 0), the fitted power law, and
/// reference laws `(label, r0, gamma)`.
pub fn xi_plot(
    title: &str,
    r_unit: &str,
    sets: &[(&str, &[XiBin])],
    fit: Option<&PowerLaw>,
    refs: &[(&str, f64, f64)],
) -> XyPlot {
    let mut p = XyPlot::new(title, &format!("r [{r_unit}]"), "xi(r)");
    p.log_x = true;
    p.log_y = true;
    let mut lo = f64::INFINITY;
    let mut hi: f64 = 0.0;
    for (k, (label, bins)) in sets.iter().enumerate() {
        let pts: Vec<(f64, f64, f64)> = bins
            .iter()
            .filter(|b| b.xi > 0.0 && b.r > 0.0)
            .map(|b| (b.r, b.xi, b.err().min(0.999 * b.xi)))
            .collect();
        for b in bins.iter().filter(|b| b.r > 0.0) {
            lo = lo.min(b.r);
            hi = hi.max(b.r);
        }
        p.series.push(Series {
            label: label.to_string(),
            points: pts,
            style: Style::ErrorBars,
            color: PALETTE[k % PALETTE.len()],
        });
    }
    // y range from the plotted points (log axis: at most 4 decades below the maximum).
    let ys: Vec<f64> = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q.1))
        .collect();
    let ymax = ys.iter().cloned().fold(0.0, f64::max);
    let ymin = ys.iter().cloned().fold(f64::INFINITY, f64::min);
    if ymax > 0.0 {
        p.y_range = Some(((0.5 * ymin).max(1e-4 * ymax), 3.0 * ymax));
    }
    // Power laws drawn only where they lie inside the y range (from where they enter at the
    // top to where they leave at the bottom), not pinned to the frame.
    let yr = p.y_range;
    let curve = |r0: f64, g: f64| -> Vec<(f64, f64)> {
        let (mut a, mut b) = (lo, hi);
        if let Some((y0, y1)) = yr
            && g > 0.0
        {
            a = a.max(r0 * y1.powf(-1.0 / g));
            b = b.min(r0 * y0.powf(-1.0 / g));
        }
        if b.partial_cmp(&a) != Some(std::cmp::Ordering::Greater) {
            return Vec::new();
        }
        (0..=40)
            .map(|i| a * (b / a).powf(i as f64 / 40.0))
            .map(|r| (r, (r / r0).powf(-g)))
            .collect()
    };
    if let Some(f) = fit {
        p.series.push(Series::new(
            &format!("fit: r0 = {:.2}, gamma = {:.2}", f.r0, f.gamma),
            curve(f.r0, f.gamma),
            Style::Line,
            PALETTE[3],
        ));
    }
    for (k, (label, r0, g)) in refs.iter().enumerate() {
        p.series.push(Series::new(
            label,
            curve(*r0, *g),
            Style::Dashed,
            PALETTE[(4 + k) % PALETTE.len()],
        ));
    }
    p
}

fn f3(x: f64) -> String {
    format!("{x:.3}")
}

fn fit_cells(f: Option<&PowerLaw>) -> (String, String) {
    match f {
        Some(f) => (
            format!("{:.3} ± {:.3}", f.gamma, f.sigma_gamma),
            format!("{:.3} ± {:.3}", f.r0, f.sigma_r0),
        ),
        None => ("no fit".into(), "no fit".into()),
    }
}

fn local(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    report.section("Correlation function: the local analysis on thick faces");
    let mut rows = Vec::new();
    let mut sets = Vec::new();
    let mut numbers = serde_json::Map::new();
    let mut exact_fit = None;
    for (name, method) in [
        ("exact distance (ours)", Method::Exact),
        (
            "grid P(i,j,k), pixels 60",
            Method::Grid {
                pixels: crate::presets::THICK_FACE_PIXELS,
            },
        ),
        (
            "paper's P(i,j,k): nearest face pixel, pixels 60",
            Method::Pixels {
                pixels: crate::presets::THICK_FACE_PIXELS,
            },
        ),
    ] {
        let mut p = LocalParams::paper(method, ctx.seed);
        if ctx.quick {
            p.galaxies = 4000;
        }
        let t0 = std::time::Instant::now();
        let r = local_analysis(&p)?;
        let dt = t0.elapsed().as_secs_f64();
        let (g, r0) = fit_cells(r.fit.as_ref());
        rows.push(vec![
            name.to_string(),
            r.galaxies.len().to_string(),
            g,
            r0,
            format!("{dt:.2}"),
        ]);
        if method == Method::Exact {
            exact_fit = r.fit;
        }
        numbers.insert(
            match method {
                Method::Exact => "exact".into(),
                Method::Grid { .. } => "grid".into(),
                Method::Pixels { .. } => "pixels".into(),
            },
            serde_json::json!({
                "params": p, "centre": r.centre, "centre_distance": r.centre_distance,
                "faces": r.faces, "acceptance": r.acceptance, "bins": r.bins, "fit": r.fit,
                "elapsed_s": dt,
            }),
        );
        if method == Method::Exact {
            report.para(&format!(
                "Network: {} Poisson seeds (seed {}) in a walled cube of side {:.2} x {} Mpc, {} interior faces; \
                 face point nearest the centre at ({:.2}, {:.2}, {:.2}) Mpc, {:.2} Mpc from it. Galaxies in the \
                 {:.2} Mpc cube around it, drawn with p(x) ~ exp(-x^2 / (2 sigma^2)), sigma = {} Mpc; xi = DD/RR - 1 \
                 against {} uniform randoms per galaxy (the paper's Poisson sample of equal size), Poisson errors \
                 (1+xi) sqrt(1/DD + 1/RR), fit over {}-{} Mpc. Exact sampler acceptance {:.3}.",
                p.preset.seeds, ctx.seed, p.preset.side, p.preset.amplify, r.faces,
                r.centre[0], r.centre[1], r.centre[2], r.centre_distance, p.sub_side, p.sigma,
                p.randoms_per_galaxy, p.fit_min, p.fit_max, r.acceptance
            ));
        }
        sets.push((name, r.bins));
    }
    rows.push(vec![
        "paper (simulation)".into(),
        "".into(),
        f3(PAPER_GAMMA),
        format!("{PAPER_R_G} Mpc"),
        "".into(),
    ]);
    rows.push(vec![
        "observed (Zehavi et al. 2004, quoted by the paper)".into(),
        "118149".into(),
        f3(OBS_GAMMA),
        format!(
            "{OBS_R_G_H}/h Mpc = {:.2} Mpc (h = {PAPER_H})",
            OBS_R_G_H / PAPER_H
        ),
        "".into(),
    ]);
    report.table(
        &["method", "galaxies", "gamma", "r_G [Mpc]", "time [s]"],
        &rows,
    );
    report.para(
        "The grid version evaluates P(i,j,k) at the 60^3 grid points with the exact point-to-face distance; \
         the paper's version (\"in each lattice point we search for the nearest element belonging to a Voronoi \
         face\") labels the same grid by nearest seed (the lattice method), marks the face pixels (a 6-neighbour \
         with another label) and uses the distance to the nearest face pixel. Both then draw galaxies voxel by \
         voxel with probability proportional to P, uniformly inside the voxel (spacing 96.24/59 = 1.63 Mpc): \
         below ~2 Mpc their xi is smoothed by the voxel size, and the face pixels, up to one spacing from the \
         exact face, thicken the faces further.",
    );
    let refs = [
        ("paper: gamma 2.04, r_G 5.08 Mpc", PAPER_R_G, PAPER_GAMMA),
        (
            "observed: gamma 1.8, r_G 5.77/h Mpc",
            OBS_R_G_H / PAPER_H,
            OBS_GAMMA,
        ),
    ];
    let fig = xi_plot(
        "Local correlation function on thick faces (12 seeds, sigma 0.8 Mpc)",
        "Mpc",
        &sets
            .iter()
            .map(|(n, b)| (*n, b.as_slice()))
            .collect::<Vec<_>>(),
        exact_fit.as_ref(),
        &refs,
    );
    plots::save(&fig, &ctx.path("correlation"), 900, 650)?;
    report.output("correlation.png");
    report.output("correlation.svg");
    report.para("![correlation](correlation.png)");
    report.numbers.insert(
        "correlation_local".into(),
        serde_json::Value::Object(numbers),
    );
    Ok(())
}

/// Literature redshift-space values (s_0 in Mpc/h, gamma): Zehavi et al. 2002 (SDSS EDR, ApJ
/// 571, 172: flux-limited redshift-space correlation length ~8 Mpc/h) and Tucker et al. 1997
/// (LCRS, MNRAS 285, L5: s_0 = 6.28 +- 0.27, gamma = 1.52 +- 0.03 over 2-16.4 Mpc/h).
/// Tucker et al. 1997 LCRS redshift-space correlation length (Mpc/h) and slope.
#[allow(clippy::approx_constant)] // a measured length, not tau
const TUCKER_S0: f64 = 6.28;
const TUCKER_GAMMA: f64 = 1.52;
const LIT: [(&str, f64, Option<f64>); 2] = [
    ("Zehavi et al. 2002, SDSS flux-limited, xi(s)", 8.0, None),
    (
        "Tucker et al. 1997, LCRS, xi(s), 2-16.4 Mpc/h",
        TUCKER_S0,
        Some(TUCKER_GAMMA),
    ),
];

fn extended(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    report.section("Correlation function: extended Landy-Szalay analysis on the SDSS zcat");
    let files = data_dir().map(|d| {
        (
            d.join("sdss-main-zcat/zcat.dat"),
            d.join("sdss-main-zcat/randoms.1E5.555.ijack"),
        )
    });
    let Some((zf, rf)) = files.filter(|(a, b)| a.is_file() && b.is_file()) else {
        report.para(
            "skipped: data absent (set VORONET_DATA or place the shared data in ../shared/data).",
        );
        report.numbers.insert(
            "correlation_sdss".into(),
            serde_json::json!({"skipped": "data absent"}),
        );
        return Ok(());
    };
    // Distances in Mpc/h: D = c z / (100 km/s/Mpc), Euclidean (the catalog module's law).
    let opts = ReadOptions {
        cosmology: Cosmology::with_h0(100.0)?,
        ..ReadOptions::default()
    };
    let mut d = SkyPoints::of(&catalog::read(&zf, Format::Zcat, &opts)?, true);
    let mut r = SkyPoints::of(&catalog::read(&rf, Format::ZcatRandoms, &opts)?, false);
    let (nd_all, nr_all) = (d.pos.len(), r.ra.len());
    if ctx.quick {
        // A random eighth of each (1/64 of the pairs). Not every 8th line: the file order
        // groups neighbours, and a stride thins close pairs preferentially.
        let mut rng = crate::rng::stream(ctx.seed, 20);
        d = d.thinned(0.125, &mut rng);
        r = r.thinned(0.125, &mut rng);
    }
    let radial = Radial::nz_of(&d.z, 145)?; // bins of 0.001 over 0.020-0.165
    let rpos = r.place(&radial, &opts.cosmology, ctx.seed)?;
    let k = 20;
    let (ld, lr) = ra_regions(&d.ra, &r.ra, k)?;
    let ds = Sample {
        pos: &d.pos,
        weights: Some(&d.w),
        regions: Some(&ld),
    };
    let rs = Sample {
        pos: &rpos,
        weights: None,
        regions: Some(&lr),
    };
    let bins = Bins::log(1.0, 200.0, 30)?;
    let m = measure(
        Estimator::LandySzalay,
        &ds,
        Some(&rs),
        &bins,
        &Config::default(),
    )?;
    let small = fit_power_law(&m.bins, 1.0, 10.0).ok();
    let mid = fit_power_law(&m.bins, 2.0, 16.4).ok();
    report.para(&format!(
        "zcat.dat: {} galaxies (0.020 < z < 0.165) with their weights; randoms.1E5.555.ijack: {} directions{}. \
         Redshift space, D = c z / 100 km/s/Mpc in Mpc/h (Euclidean, the catalog module's law); random \
         redshifts drawn from the data's N(z) (bins of 0.001). Landy-Szalay in 30 log bins over 1-200 Mpc/h; \
         jackknife over {k} RA slabs holding equal numbers of randoms. Counting took {:.1} s ({:.2e} pairs/s, {} threads).",
        d.pos.len(), rpos.len(),
        if ctx.quick { format!(" (QUICK: a random eighth of {nd_all} and {nr_all})") } else { String::new() },
        m.elapsed_s, m.pairs_per_s, rayon::current_num_threads()
    ));
    let mut rows = Vec::new();
    for (name, f) in [
        ("ours, fit 1-10 Mpc/h", small.as_ref()),
        ("ours, fit 2-16.4 Mpc/h", mid.as_ref()),
    ] {
        let (g, r0) = fit_cells(f);
        rows.push(vec![name.to_string(), r0, g]);
    }
    for (name, s0, g) in LIT {
        rows.push(vec![
            name.to_string(),
            format!("{s0}"),
            g.map_or("-".into(), |g| format!("{g}")),
        ]);
    }
    report.table(&["sample", "s_0 [Mpc/h]", "gamma"], &rows);
    let large: Vec<&XiBin> = m.bins.iter().filter(|b| b.r >= 40.0).collect();
    let lrows: Vec<Vec<String>> = large
        .iter()
        .map(|b| {
            vec![
                format!("{:.1}", b.r),
                format!("{:.4}", b.xi),
                format!("{:.4}", b.err()),
            ]
        })
        .collect();
    report.para("Large scales (40-200 Mpc/h), jackknife errors:");
    report.table(&["s [Mpc/h]", "xi_LS", "error"], &lrows);
    let fig = xi_plot(
        "SDSS zcat: redshift-space xi_LS(s), jackknife errors",
        "Mpc/h",
        &[("zcat, Landy-Szalay", &m.bins)],
        small.as_ref(),
        &[("Tucker et al. 1997 (LCRS)", TUCKER_S0, TUCKER_GAMMA)],
    );
    plots::save(&fig, &ctx.path("correlation_sdss"), 900, 650)?;
    let mut lf = XyPlot::new(
        "SDSS zcat: xi_LS(s) at large scales, jackknife errors",
        "s [Mpc/h]",
        "s^2 xi(s) [(Mpc/h)^2]",
    );
    lf.series.push(Series {
        label: "zcat, Landy-Szalay".into(),
        points: large
            .iter()
            .map(|b| (b.r, b.r * b.r * b.xi, b.r * b.r * b.err()))
            .collect(),
        style: Style::ErrorBars,
        color: PALETTE[0],
    });
    lf.series.push(Series::new(
        "zero",
        [(40.0, 0.0), (200.0, 0.0)],
        Style::Dashed,
        PALETTE[5],
    ));
    plots::save(&lf, &ctx.path("correlation_sdss_large"), 900, 650)?;
    for f in [
        "correlation_sdss.png",
        "correlation_sdss.svg",
        "correlation_sdss_large.png",
        "correlation_sdss_large.svg",
    ] {
        report.output(f);
    }
    report.para("![sdss](correlation_sdss.png)\n\n![sdss large](correlation_sdss_large.png)");
    report.para(
        "The same Landy-Szalay analysis on the simulated 2dFGRS slices (with the paper's z^2 randoms and \
         N(z) randoms) is in the section on the simulated surveys (`correlation_due`).",
    );
    report.numbers.insert(
        "correlation_sdss".into(),
        serde_json::json!({
            "galaxies": d.pos.len(), "randoms": rpos.len(), "jackknife_regions": k,
            "bins": m.bins, "fit_1_10": small, "fit_2_16": mid,
            "count_s": m.elapsed_s, "pairs_per_s": m.pairs_per_s, "quick": ctx.quick,
        }),
    );
    Ok(())
}

/// The part of segment a-b inside the cube [lo, hi]^3 ([`crate::sections::segment_in_box`]).
pub fn clip_to_cube(a: [f64; 3], b: [f64; 3], lo: f64, hi: f64) -> Option<[[f64; 3]; 2]> {
    crate::sections::segment_in_box(a, b, [lo; 3], [hi; 3]).map(|(p, q)| [p, q])
}

/// The paper's figures of the local network: the 3D view of its edges (spigoli3d_sb) and the
/// cut z = 0 of the probability P = exp(-x^2 / (2 sigma^2)) of a galaxy at distance x from
/// the nearest face (probability2d), on the network of the local analysis.
fn network_views(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    use crate::plots::maps::{Edges3d, Heatmap};
    use crate::tessellate::Neighbor;
    use rayon::prelude::*;
    let p = LocalParams::paper(Method::Exact, ctx.seed);
    let (_, t, net) = crate::correlation::thick::local_network(&p.preset, p.seed)?;
    let half = 0.5 * p.preset.side;
    let mut segments = Vec::new();
    let mut interior_faces = 0;
    for (k, _) in t
        .faces
        .iter()
        .enumerate()
        .filter(|(_, f)| matches!(f.neighbor(), Neighbor::Cell(_)))
    {
        interior_faces += 1;
        let v = t.face_vertices(k);
        for k in 0..v.len() {
            if let Some(s) = clip_to_cube(v[k], v[(k + 1) % v.len()], -half, half) {
                segments.push(s);
            }
        }
    }
    let params = format!(
        "N_s = {}, side = {} Mpc (amplify {}; seeds in the {:.2} Mpc cube), seed {}",
        p.preset.seeds,
        p.preset.side,
        p.preset.amplify,
        p.preset.side * p.preset.amplify,
        ctx.seed
    );
    let fig = Edges3d {
        title: "Edges of the Poisson-Voronoi network (exact faces, clipped to the cube)".into(),
        unit: "Mpc".into(),
        lo: [-half; 3],
        hi: [half; 3],
        segments,
        note: format!("{params}; edges of the interior faces"),
    };
    plots::save(&fig, &ctx.path("correlation_edges3d"), 900, 850)?;

    let n = if ctx.quick { 120 } else { 400 };
    let step = p.preset.side / n as f64;
    let two_s2 = 2.0 * p.sigma * p.sigma;
    let values: Vec<f64> = (0..n * n)
        .into_par_iter()
        .map(|m| {
            let (i, j) = (m % n, m / n);
            let q = [
                -half + (i as f64 + 0.5) * step,
                -half + (j as f64 + 0.5) * step,
                0.0,
            ];
            net.nearest_face(q)
                .map_or(0.0, |(x, _)| (-x * x / two_s2).exp())
        })
        .collect();
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let above_half = values.iter().filter(|&&v| v > 0.5).count() as f64 / values.len() as f64;
    let map = Heatmap {
        title: format!(
            "Cut z = 0 of P = exp(-x^2 / 2 sigma^2), sigma = {} Mpc",
            p.sigma
        ),
        note: format!("{params}; x = exact distance to the nearest face, {n} x {n} samples"),
        x_label: "X [Mpc]".into(),
        y_label: "Y [Mpc]".into(),
        bar_label: "P".into(),
        x: (-half, half),
        y: (-half, half),
        nx: n,
        ny: n,
        values,
        range: (0.0, 1.0),
    };
    plots::save(&map, &ctx.path("correlation_probability_cut"), 1000, 850)?;
    for f in [
        "correlation_edges3d.png",
        "correlation_edges3d.svg",
        "correlation_probability_cut.png",
        "correlation_probability_cut.svg",
    ] {
        report.output(f);
    }
    report.para(&format!(
        "The local network itself (the paper's figures spigoli3d_sb and probability2d): the edges of \
         its {} exact interior faces clipped to the analysis cube, and P on the plane z = 0 sampled at \
         {n} x {n} points with the exact distance to the nearest face (the paper's grid has 60 per side). \
         Mean P on the plane {mean:.3}; fraction with P > 1/2 (within sigma sqrt(2 ln 2) = {:.3} Mpc of a \
         face) {above_half:.3}.\n\n![edges](correlation_edges3d.png)\n\n![P cut](correlation_probability_cut.png)",
        interior_faces,
        p.sigma * (2.0 * std::f64::consts::LN_2).sqrt()
    ));
    report.numbers.insert(
        "correlation_probability_cut".into(),
        serde_json::json!({"samples_per_side": n, "mean_p": mean, "fraction_above_half": above_half,
            "sigma_mpc": p.sigma, "seed": ctx.seed}),
    );
    Ok(())
}

/// Runs the section.
/// Table rows "lo-hi", value, error with `e` decimals for the edges and `v` for the values.
fn value_rows(
    it: impl Iterator<Item = (f64, f64, f64, f64)>,
    e: usize,
    v: usize,
) -> Vec<Vec<String>> {
    it.map(|(lo, hi, x, err)| {
        vec![
            format!("{lo:.e$}-{hi:.e$}"),
            format!("{x:.v$}"),
            format!("{err:.v$}"),
        ]
    })
    .collect()
}

/// Fits xi(r) = (r / r0)^-gamma to w_p(r_p) through w_p = r_p (r0/r_p)^gamma A(gamma),
/// A = Gamma(1/2) Gamma((gamma - 1)/2) / Gamma(gamma/2) (Davis & Peebles 1983), by a grid in
/// gamma (step 0.001) with the weighted linear fit of log w_p for log r0 at each gamma.
fn fit_wp(rows: &[crate::correlation::estimators::WpBin], lo: f64, hi: f64) -> Option<(f64, f64)> {
    use statrs::function::gamma::gamma;
    let use_: Vec<_> = rows
        .iter()
        .filter(|b| b.rp >= lo && b.rp <= hi && b.wp > 0.0 && b.err() > 0.0)
        .collect();
    if use_.len() < 3 {
        return None;
    }
    let mut best: Option<(f64, f64, f64)> = None;
    for k in 1101..=2500 {
        let g = k as f64 * 1e-3;
        let a = gamma(0.5) * gamma(0.5 * (g - 1.0)) / gamma(0.5 * g);
        // log w = log(a r_p) + g (log r0 - log r_p): one parameter, log r0.
        let (mut sw, mut swy) = (0.0, 0.0);
        for b in &use_ {
            let s = b.err() / (b.wp * std::f64::consts::LN_10);
            let w = 1.0 / (s * s);
            let y = (b.wp.log10() - (a * b.rp).log10()) / g + b.rp.log10();
            sw += w * g * g;
            swy += w * g * g * y;
        }
        let l0 = swy / sw;
        let chi2: f64 = use_
            .iter()
            .map(|b| {
                let s = b.err() / (b.wp * std::f64::consts::LN_10);
                let m = (a * b.rp).log10() + g * (l0 - b.rp.log10());
                ((b.wp.log10() - m) / s).powi(2)
            })
            .sum();
        if best.is_none_or(|x| chi2 < x.2) {
            best = Some((10f64.powf(l0), g, chi2));
        }
    }
    best.map(|(r0, g, _)| (r0, g))
}

/// Zehavi et al. 2011 (ApJ 736, 59), Table 7: r_p [Mpc/h], then w_p and its error [Mpc/h] of
/// the luminosity-bin samples -22 < M_r < -21 and -21 < M_r < -20 (the rows with r_p <= 30;
/// the table also has 42.3). Retrieved from LSSTDESC/descqa,
/// `descqa/data/tpcf/Zehavi_2011_ApJ_736_59_Table7.txt` (its header: the journal's
/// supplementary table apj391584t7_ascii.txt, doi 10.1088/0004-637X/736/1/59).
/// The numbers are kept as printed there (their precision varies).
const ZEHAVI_2011_WP: [[&str; 5]; 12] = [
    ["0.17", "536.1", "25.4", "297.9", "9.9"],
    ["0.27", "359.0", "12.4", "231.5", "7.8"],
    ["0.42", "238.6", "6.5", "166.4", "6.6"],
    ["0.67", "148.7", "4.8", "117.2", "5.4"],
    ["1.1", "99.1", "3.2", "79.3", "4.3"],
    ["1.7", "65.6", "2.2", "55.8", "3.6"],
    ["2.7", "47.2", "2.0", "40.4", "3.3"],
    ["4.2", "34.0", "1.8", "29.3", "3.1"],
    ["6.7", "23.6", "1.5", "20.9", "2.7"],
    ["10.6", "14.9", "1.3", "13.9", "2.0"],
    ["16.9", "8.30", "0.92", "7.87", "1.32"],
    ["26.8", "4.08", "0.72", "4.59", "1.09"],
];

/// A number of [`ZEHAVI_2011_WP`] (all are valid decimals; NaN would show a typo).
fn num(s: &str) -> f64 {
    s.parse().unwrap_or(f64::NAN)
}

/// w_p at r_p by linear interpolation of log w_p in log r_p between the bin centres around
/// it (`None` outside the centres or where a neighbour is not positive).
fn wp_at(rows: &[crate::correlation::estimators::WpBin], rp: f64) -> Option<f64> {
    let k = rows
        .windows(2)
        .position(|w| w[0].rp <= rp && rp <= w[1].rp)?;
    let (a, b) = (&rows[k], &rows[k + 1]);
    if !(a.wp > 0.0 && b.wp > 0.0) {
        return None;
    }
    let t = (rp / a.rp).ln() / (b.rp / a.rp).ln();
    Some((a.wp.ln() + t * (b.wp / a.wp).ln()).exp())
}

/// w_p(r_p) and the multipoles xi_0, xi_2 of the SDSS zcat, in flat Lambda-CDM comoving
/// distances (Omega_m = 0.3, Mpc/h), Landy-Szalay, jackknife over the randoms' own regions.
pub fn projected(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    use crate::correlation::modes::{Bins2, Los};
    use crate::correlation::survey::{measure2, regions_from_randoms};
    report.section("Correlation function: w_p(r_p), xi_0 and xi_2 of the SDSS zcat");
    let files = data_dir().map(|d| {
        (
            d.join("sdss-main-zcat/zcat.dat"),
            d.join("sdss-main-zcat/randoms.1E5.555.ijack"),
        )
    });
    let Some((zf, rf)) = files.filter(|(a, b)| a.is_file() && b.is_file()) else {
        report.para("skipped: data absent.");
        report.numbers.insert(
            "correlation_sdss_wp".into(),
            serde_json::json!({"skipped": "data absent"}),
        );
        return Ok(());
    };
    let opts = ReadOptions {
        cosmology: Cosmology::flat_lcdm(100.0, crate::cosmology::OMEGA_M_FIDUCIAL)?,
        ..ReadOptions::default()
    };
    let d = SkyPoints::of(&catalog::read(&zf, Format::Zcat, &opts)?, true);
    let r = SkyPoints::of(&catalog::read(&rf, Format::ZcatRandoms, &opts)?, false);
    let (d, r) = if ctx.quick {
        let mut rng = crate::rng::stream(ctx.seed, 22);
        (d.thinned(0.125, &mut rng), r.thinned(0.125, &mut rng))
    } else {
        (d, r)
    };
    let radial = Radial::nz_of(&d.z, 145)?;
    let rpos = r.place(&radial, &opts.cosmology, ctx.seed)?;
    let (ld, lr, k) = regions_from_randoms(&d.directions(), &r.directions(), &r.tag)?;
    let ds = Sample {
        pos: &d.pos,
        weights: Some(&d.w),
        regions: Some(&ld),
    };
    let rs = Sample {
        pos: &rpos,
        weights: None,
        regions: Some(&lr),
    };
    let cfg = Config::default();
    let b_wp = Bins2::rppi(Bins::log(0.1, 30.0, 12)?, 40.0, 40, Los::Midpoint)?;
    let mw = measure2(Estimator::LandySzalay, &ds, Some(&rs), &b_wp, &cfg)?;
    let b_mu = Bins2::smu(Bins::log(1.0, 50.0, 12)?, 1.0, 20, Los::Midpoint)?;
    let mm = measure2(Estimator::LandySzalay, &ds, Some(&rs), &b_mu, &cfg)?;
    let wp = mw.wp.clone().unwrap_or_default();
    let ml = mm.multipoles.clone().unwrap_or_default();
    let fit = fit_wp(&wp, 0.3, 20.0);
    report.para(&format!(
        "{} galaxies, {} randoms{}; distances: flat Lambda-CDM comoving, Omega_m = 0.3, Mpc/h \
             (the Hubble law c z / H0 overstates them by 3.8% at z = 0.165); line of sight: the \
             pair's midpoint (Corrfunc's DDrppi_mocks convention); Landy-Szalay; jackknife over the \
             {k} regions of the randoms file's own index (each galaxy in the region of its nearest \
             random). w_p = 2 sum xi(r_p, pi) dpi over 40 unit pi bins to pi_max = 40 Mpc/h. \
             Counting: w_p {:.1} s, s-mu {:.1} s ({} threads).",
        d.pos.len(),
        rpos.len(),
        if ctx.quick { " (QUICK: a random eighth of each)" } else { "" },
        mw.elapsed_s,
        mm.elapsed_s,
        rayon::current_num_threads()
    ));
    let rows = value_rows(wp.iter().map(|b| (b.rp_min, b.rp_max, b.wp, b.err())), 3, 2);
    report.table(&["r_p [Mpc/h]", "w_p [Mpc/h]", "jackknife error"], &rows);
    if let Some((r0, g)) = fit {
        report.para(&format!(
            "Power-law fit of w_p over 0.3-20 Mpc/h (real-space xi = (r/r0)^-gamma, \
             Davis & Peebles 1983): r0 = {r0:.2} Mpc/h, gamma = {g:.3} (diagonal jackknife \
             errors; no covariance)."
        ));
    }
    let zrows: Vec<Vec<String>> = ZEHAVI_2011_WP
        .iter()
        .map(|&[rp, a, ea, b, eb]| {
            vec![
                rp.to_string(),
                wp_at(&wp, num(rp)).map_or("-".into(), |x| format!("{x:.1}")),
                format!("{b} +- {eb}"),
                format!("{a} +- {ea}"),
            ]
        })
        .collect();
    report.para(
        "Published SDSS main-sample values beside ours: Zehavi et al. 2011 (ApJ 736, 59), \
         Table 7, w_p of the DR7 volume-limited luminosity-bin samples -22 < M_r < -21 and \
         -21 < M_r < -20 (real-space-projected, Mpc/h), at their r_p; ours is the w_p above \
         interpolated in log w_p - log r_p between bin centres. Not a like-for-like test: the \
         zcat is flux-limited (it mixes luminosities), and the table's pi_max is 60 Mpc/h (as used with it by LSSTDESC/descqa) against \
         our 40.",
    );
    report.table(
        &[
            "r_p [Mpc/h]",
            "w_p zcat (ours)",
            "Z11 -21<M_r<-20",
            "Z11 -22<M_r<-21",
        ],
        &zrows,
    );
    let mrows: Vec<Vec<String>> = ml
        .iter()
        .map(|b| {
            let f = |x: Option<f64>| x.map_or("-".into(), |x| format!("{x:.4}"));
            vec![
                format!("{:.2}-{:.2}", b.s_min, b.s_max),
                format!("{:.4}", b.xi0),
                f(b.xi0_err_jack),
                format!("{:.4}", b.xi2),
                f(b.xi2_err_jack),
            ]
        })
        .collect();
    report.table(&["s [Mpc/h]", "xi_0", "error", "xi_2", "error"], &mrows);
    report.numbers.insert(
        "correlation_sdss_wp".into(),
        serde_json::json!({
            "galaxies": d.pos.len(), "randoms": rpos.len(), "jackknife_regions": k,
            "wp": wp, "zehavi_2011_table7": ZEHAVI_2011_WP.iter().map(|&[rp, a, ea, b, eb]| serde_json::json!({"rp": num(rp), "mr_22_21": [num(a), num(ea)], "mr_21_20": [num(b), num(eb)], "ours": wp_at(&wp, num(rp))})).collect::<Vec<_>>(), "multipoles": ml, "wp_fit_r0": fit.map(|f| f.0), "wp_fit_gamma": fit.map(|f| f.1),
            "count_wp_s": mw.elapsed_s, "count_smu_s": mm.elapsed_s, "quick": ctx.quick,
        }),
    );
    Ok(())
}

/// 2MRS w(theta): the galaxies outside the zone of avoidance (|b| > 8 deg within 30 deg of
/// the galactic centre, |b| > 5 deg elsewhere, the 2MRS mask of Huchra et al. 2012) against
/// uniform randoms under the same mask; Landy-Szalay, equal-area jackknife regions.
pub fn angular_2mrs(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    use crate::catalog::coords::equatorial_to_galactic;
    use crate::correlation::modes::directions;
    use crate::correlation::survey::{measure_theta, sky_regions};
    use rand::Rng;
    report.section("Correlation function: angular w(theta) of 2MRS");
    let Some(f) = data_dir()
        .map(|d| d.join("2mrs-ned/allgalaxies_indexed.txt"))
        .filter(|f| f.is_file())
    else {
        report.para("skipped: data absent.");
        report.numbers.insert(
            "correlation_2mrs_theta".into(),
            serde_json::json!({"skipped": "data absent"}),
        );
        return Ok(());
    };
    let outside = |ra: f64, dec: f64| {
        let (l, b) = equatorial_to_galactic(ra, dec);
        let lim = if !(30.0..=330.0).contains(&l) {
            8.0
        } else {
            5.0
        };
        b.abs() > lim
    };
    let cat = catalog::read(&f, Format::TwoMrsNed, &ReadOptions::default())?;
    let d = SkyPoints::of(&cat, false);
    let keep: Vec<usize> = (0..d.ra.len())
        .filter(|&i| outside(d.ra[i], d.dec[i]))
        .collect();
    let (dra, ddec): (Vec<f64>, Vec<f64>) = keep.iter().map(|&i| (d.ra[i], d.dec[i])).unzip();
    let nr = if ctx.quick { 20_000 } else { 100_000 };
    let mut rng = crate::rng::stream(ctx.seed, 23);
    let (mut rra, mut rdec) = (Vec::with_capacity(nr), Vec::with_capacity(nr));
    while rra.len() < nr {
        let ra = 360.0 * rng.random::<f64>();
        let dec = (2.0 * rng.random::<f64>() - 1.0).asin().to_degrees();
        if outside(ra, dec) {
            rra.push(ra);
            rdec.push(dec);
        }
    }
    let k = 16;
    let (ld, lr) = sky_regions((&dra, &ddec), (&rra, &rdec), k)?;
    let (du, ru) = (directions(&dra, &ddec), directions(&rra, &rdec));
    let ds = Sample {
        pos: &du,
        weights: None,
        regions: Some(&ld),
    };
    let rs = Sample {
        pos: &ru,
        weights: None,
        regions: Some(&lr),
    };
    let bins = Bins::log(0.5, 30.0, 12)?;
    let m = measure_theta(Estimator::LandySzalay, &ds, &rs, &bins)?;
    let fit = fit_power_law(&m.bins, 0.5, 10.0).ok();
    report.para(&format!(
        "{} of {} galaxies outside the zone of avoidance, {} uniform randoms under the same \
             mask; Landy-Szalay over 12 log bins 0.5-30 deg; jackknife over {k} equal-area regions \
             (RA x Dec cells of equal random counts). Counting {:.2} s.",
        du.len(),
        d.ra.len(),
        ru.len(),
        m.elapsed_s
    ));
    let rows = value_rows(m.bins.iter().map(|b| (b.rmin, b.rmax, b.xi, b.err())), 2, 4);
    report.table(&["theta [deg]", "w(theta)", "jackknife error"], &rows);
    if let Some(f) = &fit {
        report.para(&format!(
            "Power-law fit over 0.5-10 deg: w = (theta/theta_0)^-(gamma) with theta_0 = \
             {:.3} ± {:.3} deg, slope {:.3} ± {:.3} (diagonal errors).",
            f.r0, f.sigma_r0, f.gamma, f.sigma_gamma
        ));
    }
    report.numbers.insert(
        "correlation_2mrs_theta".into(),
        serde_json::json!({
            "galaxies": du.len(), "randoms": ru.len(), "jackknife_regions": k,
            "bins": m.bins, "fit": fit, "count_s": m.elapsed_s, "quick": ctx.quick,
        }),
    );
    Ok(())
}

pub fn run(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    local(ctx, report)?;
    network_views(ctx, report)?;
    extended(ctx, report)?;
    projected(ctx, report)?;
    angular_2mrs(ctx, report)
}

#[cfg(test)]
mod tests {
    use super::clip_to_cube;

    /// The quoted Zehavi et al. table parses (a typo would give NaN) and its r_p increase; the
    /// interpolation is exact at bin centres and linear in log w_p - log r_p between them (a
    /// power law w_p = 100 (r_p / 1)^-0.8 is reproduced to 1e-12), and absent outside.
    #[test]
    fn zehavi_table_and_log_interpolation() {
        use super::{ZEHAVI_2011_WP, num, wp_at};
        use crate::correlation::estimators::WpBin;
        let rp: Vec<f64> = ZEHAVI_2011_WP.iter().map(|r| num(r[0])).collect();
        assert!(ZEHAVI_2011_WP.iter().flatten().all(|x| num(x).is_finite()));
        assert!(rp.windows(2).all(|w| w[0] < w[1]));
        let law = |r: f64| 100.0 * r.powf(-0.8);
        let rows: Vec<WpBin> = [0.5, 1.0, 2.0, 4.0]
            .iter()
            .map(|&r| WpBin {
                rp_min: r / 1.2,
                rp_max: r * 1.2,
                rp: r,
                wp: law(r),
                wp_err_poisson: 1.0,
                wp_err_jack: None,
            })
            .collect();
        for r in [0.5, 0.7, 1.0, 1.9, 3.3, 4.0] {
            let got = wp_at(&rows, r).unwrap();
            assert!((got / law(r) - 1.0).abs() < 1e-12, "r_p {r}: {got}");
        }
        assert_eq!(wp_at(&rows, 0.4), None);
        assert_eq!(wp_at(&rows, 4.5), None);
    }

    #[test]
    fn segments_are_clipped_to_the_cube() {
        // Crossing the whole cube along x: cut at the two walls.
        let s = clip_to_cube([-2.0, 0.5, 0.0], [2.0, 0.5, 0.0], -1.0, 1.0).unwrap();
        assert_eq!(s, [[-1.0, 0.5, 0.0], [1.0, 0.5, 0.0]]);
        // Inside: unchanged; outside (parallel to a wall, beyond it): none.
        let a = [0.1, 0.2, 0.3];
        let b = [-0.4, 0.5, -0.6];
        assert_eq!(clip_to_cube(a, b, -1.0, 1.0), Some([a, b]));
        assert_eq!(
            clip_to_cube([2.0, 0.0, 0.0], [2.0, 1.0, 0.0], -1.0, 1.0),
            None
        );
        // A diagonal entering through a corner region: the clipped ends lie on the walls.
        let s = clip_to_cube([-3.0, -3.0, 0.0], [1.0, 1.0, 0.0], -1.0, 1.0).unwrap();
        assert_eq!(s, [[-1.0, -1.0, 0.0], [1.0, 1.0, 0.0]]);
        // Missing the cube (passes beside a corner): none.
        assert_eq!(
            clip_to_cube([0.0, 3.0, 0.0], [3.0, 0.0, 0.0], -1.0, 1.0),
            None
        );
    }
}
