//! Paper section: the lattice ("pixel") method. The paper's "cut in the middle" (face pixels of
//! the middle z-plane inside two strips of 75 degrees, pixels = 600, N_s = 137,998) and the
//! convergence table of the cross-check against the exact engine.

use super::{PaperContext, Report};
use crate::error::Result;
use crate::lattice::{self, Lattice, NearestSeed, Rasteriser, crosscheck};
use crate::plots::{FONT, Plot};
use crate::presets::NetworkPreset;
use crate::seeds::poisson;
use crate::tessellate::{Options, Tessellation};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Two survey strips in the plane z = 0 seen from the box centre: azimuth centres (degrees,
/// from +x towards +y) and full angular length. The paper's figure uses two 75-degree strips.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Strips {
    pub centres_deg: [f64; 2],
    pub length_deg: f64,
}

impl Strips {
    /// The paper's two opposite 75-degree strips (2dFGRS-like), centred on +y and -y.
    pub const PAPER: Strips = Strips {
        centres_deg: [90.0, 270.0],
        length_deg: 75.0,
    };

    /// True when the direction (x, y) from the centre lies inside one of the strips.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let a = y.atan2(x).to_degrees().rem_euclid(360.0);
        self.centres_deg.iter().any(|c| {
            let d = (a - c + 180.0).rem_euclid(360.0) - 180.0;
            d.abs() <= 0.5 * self.length_deg
        })
    }
}

/// The middle z-plane of a lattice run with its face pixels: black inside the strips, light
/// grey outside (the paper shows the strips only), coordinates from the box centre.
pub struct MiddleCut {
    pub title: String,
    pub lattice: Lattice,
    pub face: Vec<bool>,
    pub strips: Strips,
    /// Axis unit, e.g. "km/s".
    pub unit: String,
}

impl MiddleCut {
    fn centre(&self) -> [f64; 2] {
        let h = self.lattice.hi();
        [
            0.5 * (self.lattice.lo[0] + h[0]),
            0.5 * (self.lattice.lo[1] + h[1]),
        ]
    }

    /// Runs of face pixels per row: (row, first, last, inside the strips).
    fn runs(&self) -> Vec<(usize, usize, usize, bool)> {
        let p = self.lattice.pixels;
        let c = self.centre();
        let mut out = Vec::new();
        for j in 0..p {
            let y = self.lattice.coord(1, j) - c[1];
            let mut i = 0;
            while i < p {
                if !self.face[j * p + i] {
                    i += 1;
                    continue;
                }
                let inside = self.strips.contains(self.lattice.coord(0, i) - c[0], y);
                let s = i;
                while i + 1 < p
                    && self.face[j * p + i + 1]
                    && self.strips.contains(self.lattice.coord(0, i + 1) - c[0], y) == inside
                {
                    i += 1;
                }
                out.push((j, s, i, inside));
                i += 1;
            }
        }
        out
    }
}

impl Plot for MiddleCut {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let l = &self.lattice;
        let c = self.centre();
        let half = 0.5 * (l.pixels - 1) as f64 * l.spacing;
        let e = half + 0.5 * l.spacing;
        let mut chart = ChartBuilder::on(root)
            .caption(self.title.as_str(), (FONT, 20))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d(-e..e, -e..e)
            .map_err(|er| er.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(format!("X [{}]", self.unit))
            .y_desc(format!("Y [{}]", self.unit))
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 17))
            .draw()
            .map_err(|er| er.to_string())?;
        let h = 0.5 * l.spacing;
        let grey = RGBColor(200, 200, 200);
        for inside in [false, true] {
            let col = if inside { BLACK } else { grey };
            chart
                .draw_series(self.runs().into_iter().filter(|r| r.3 == inside).map(
                    |(j, a, b, _)| {
                        let y = l.coord(1, j) - c[1];
                        Rectangle::new(
                            [
                                (l.coord(0, a) - c[0] - h, y - h),
                                (l.coord(0, b) - c[0] + h, y + h),
                            ],
                            col.filled(),
                        )
                    },
                ))
                .map_err(|er| er.to_string())?;
        }
        for cdeg in self.strips.centres_deg {
            for s in [-0.5, 0.5] {
                let a = (cdeg + s * self.strips.length_deg).to_radians();
                // boundary ray to the edge of the square
                let t = half / a.cos().abs().max(a.sin().abs());
                chart
                    .draw_series(LineSeries::new(
                        vec![(0.0, 0.0), (t * a.cos(), t * a.sin())],
                        RGBColor(220, 50, 32).stroke_width(2),
                    ))
                    .map_err(|er| er.to_string())?;
            }
        }
        Ok(())
    }
}

/// Labels the whole lattice with the rasteriser and returns the middle plane's face pixels
/// (and the run totals).
pub fn middle_plane_faces(
    raster: &Rasteriser,
    n_seeds: usize,
) -> Result<(Vec<bool>, lattice::LatticeRun)> {
    let mid = lattice::Labeller::lattice(raster).middle();
    let mut face = Vec::new();
    let run = lattice::stream(raster, n_seeds, None, |v| {
        if v.k == mid {
            face = v.face.to_vec();
        }
        Ok(())
    })?;
    Ok((face, run))
}

pub fn run(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    report.section("The lattice (\"pixel\") method and the cross-check of the exact engine");
    // 1. The cut in the middle at the paper's parameters.
    let preset = NetworkPreset {
        seeds: if ctx.quick { 20_000 } else { 137_998 },
        ..NetworkPreset::PAPER
    };
    let pixels = if ctx.quick { 120 } else { 600 };
    let seeded = preset.seeded_box()?;
    let analysis = preset.analysis_box()?;
    let seeds = poisson(preset.seeds, &seeded, ctx.seed.wrapping_add(301));
    let lat = Lattice::over(&analysis, pixels)?;
    let t0 = std::time::Instant::now();
    let nearest = NearestSeed::new(&seeds, lat)?;
    let raster = Rasteriser::new(&seeded, &seeds, lat, &nearest)?;
    let (face, run) = middle_plane_faces(&raster, seeds.len())?;
    let elapsed = t0.elapsed().as_secs_f64();
    let fig = MiddleCut {
        title: format!(
            "Cut in the middle: pixels = {pixels}, N_s = {}, amplify = {}",
            preset.seeds, preset.amplify
        ),
        lattice: lat,
        face,
        strips: Strips::PAPER,
        unit: "km/s".into(),
    };
    crate::plots::save(&fig, &ctx.path("lattice_cut_middle"), 900, 900)?;
    report.output("lattice_cut_middle.png");
    report.output("lattice_cut_middle.svg");
    report.para(&format!(
        "Paper figure \"cut in the middle\" (V_p(2,3) on the lattice): pixels = {pixels}{}, N_s = {}, \
         side = {} km/s, amplify = {}, seed {}. The rasteriser labelled {:.3e} points in {:.2} s \
         ({:.3e} points/s including building the exact cells); {} ties; {} face pixels \
         ({:.1}% of the points). Face pixels of the middle plane k = {} are drawn in black inside \
         the two 75-degree strips, grey elsewhere.",
        if ctx.quick {
            " (QUICK: the paper uses 600 and N_s = 137,998)"
        } else {
            ""
        },
        preset.seeds,
        preset.side,
        preset.amplify,
        ctx.seed,
        lat.len() as f64,
        elapsed,
        lat.len() as f64 / elapsed,
        run.ties,
        run.face_pixels,
        100.0 * run.face_pixels as f64 / lat.len() as f64,
        lat.middle()
    ));
    report.para("![cut in the middle](lattice_cut_middle.png)");

    // 2. Convergence of the lattice volumes to the exact ones (200 seeds).
    let small = NetworkPreset {
        seeds: 200,
        side: 1.0,
        amplify: 1.2,
    };
    let sd = small.seeded_box()?;
    let ad = small.analysis_box()?;
    let sseeds = poisson(small.seeds, &sd, ctx.seed.wrapping_add(302));
    let t = Tessellation::new(&sd, &sseeds, &Options::default())?;
    let levels: Vec<usize> = if ctx.quick {
        vec![24, 48, 96]
    } else {
        vec![50, 100, 200, 400]
    };
    let mut rows = Vec::new();
    let mut out = Vec::new();
    for &px in &levels {
        let l = crosscheck::level(&sd, &ad, &sseeds, &t, px)?;
        rows.push(vec![
            px.to_string(),
            l.cells_compared.to_string(),
            format!("{:.2e}", l.volume_rel_err_max),
            format!("{:.2e}", l.volume_rel_err_rms),
            format!("{:.3}", l.face_pixel_dist_max_over_spacing),
            format!("{:.3} / {:.3}", l.mean_faces_lattice, l.mean_faces_exact),
            format!(
                "{:.4} / {:.4}",
                l.var_norm_volume_lattice, l.var_norm_volume_exact
            ),
            format!("{} / {}", l.label_disagreements, l.ties_raster),
        ]);
        out.push(l);
    }
    let errs_rms: Vec<f64> = out.iter().map(|l| l.volume_rel_err_rms).collect();
    let errs_max: Vec<f64> = out.iter().map(|l| l.volume_rel_err_max).collect();
    let o_rms = crosscheck::order(&levels, &errs_rms);
    let o_max = crosscheck::order(&levels, &errs_max);
    report.para(&format!(
        "Cross-check on {} Poisson seeds (seed {}) in the amplified cube: for each lattice size, \
         the cells entirely inside the analysis cube compare their lattice volume (count x \
         spacing^3) with the exact volume. Convergence order (least-squares slope of the error \
         against pixels): rms {o_rms:.2}, max {o_max:.2}. Face pixels lie within the stated \
         multiple of the spacing of an exact face (bound: sqrt(3) = 1.732).",
        small.seeds, ctx.seed
    ));
    report.table(
        &[
            "pixels",
            "cells",
            "max rel. vol. error",
            "rms rel. vol. error",
            "max face-pixel distance / spacing",
            "mean faces lattice / exact",
            "var V/<V> lattice / exact",
            "label disagreements / ties",
        ],
        &rows,
    );
    report.numbers.insert(
        "lattice".into(),
        serde_json::json!({
            "cut_middle": { "pixels": pixels, "seeds": preset.seeds, "elapsed_s": elapsed,
                "points_per_s": lat.len() as f64 / elapsed, "ties": run.ties, "face_pixels": run.face_pixels,
                "raster": raster.stats() },
            "crosscheck": { "seeds": small.seeds, "levels": out, "order_rms": o_rms, "order_max": o_max },
        }),
    );
    Ok(())
}
