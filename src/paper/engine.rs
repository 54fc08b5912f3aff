//! Paper section: the exact Voronoi network at the paper's size, and the Poisson-Voronoi
//! literature statistics reproduced by a periodic run.

use super::{PaperContext, Report};
use crate::error::Result;
use crate::plots::{self, PALETTE, Series, Style, XyPlot};
use crate::seeds::poisson;
use crate::tessellate::{self, Domain, Neighbor, Options, Summary};

fn face_histogram(faces: impl Iterator<Item = u32>) -> Vec<f64> {
    let mut h = vec![0.0; 41];
    let mut n = 0.0;
    for f in faces {
        h[(f as usize).min(40)] += 1.0;
        n += 1.0;
    }
    h.iter().map(|x| x / n).collect()
}

pub fn run(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    report.section("The exact Voronoi network (engine)");
    let net = ctx.paper_network()?;
    let (preset, domain, seeds, t) = (net.preset, net.domain, &net.seeds, &net.tessellation);
    let n = seeds.len();
    let elapsed = net.elapsed_s;
    let s = t.summary();
    // Cells entirely inside the analysis cube and not touching a wall.
    let half = 0.5 * preset.side;
    let interior: Vec<_> = t
        .cells
        .iter()
        .filter(|c| {
            let p = seeds[c.id as usize];
            p.iter().all(|x| x.abs() < half)
                && t.cell_faces(c.id as usize)
                    .iter()
                    .all(|r| !matches!(t.faces[r.face as usize].neighbor(), Neighbor::Wall { .. }))
        })
        .copied()
        .collect();
    let mv = interior.iter().map(|c| c.volume).sum::<f64>() / interior.len() as f64;
    let var_int = interior
        .iter()
        .map(|c| (c.volume / mv - 1.0).powi(2))
        .sum::<f64>()
        / interior.len() as f64;
    let mf_int = interior.iter().map(|c| c.faces as f64).sum::<f64>() / interior.len() as f64;

    // Periodic run at unit density for the literature comparison.
    let np = if ctx.quick { 50_000 } else { 500_000 };
    let pd = Domain::cube((np as f64).cbrt(), true)?;
    let pseeds = poisson(np, &pd, ctx.seed.wrapping_add(1));
    let tp = std::time::Instant::now();
    let (pcells, ps): (_, Summary) =
        tessellate::cell_statistics(&pd, &pseeds, &Options::default())?;
    let p_elapsed = tp.elapsed().as_secs_f64();
    use crate::stats::poisson_voronoi as pv;
    let lit_faces = pv::mean_faces();
    let lit_vertices = pv::mean_vertices();
    let lit_area = pv::mean_cell_area(1.0);
    let threads = rayon::current_num_threads();

    report.para(&format!(
        "Preset: N_s = {} seeds in a walled cube of side {:.1} km/s (amplify {} x {} km/s), seed {}. \
         Tessellated exactly in {:.3} s on {} threads ({:.0} cells/s), faces stored once: {} faces, {:.0} bytes per cell.",
        n,
        domain.side()[0],
        preset.amplify,
        preset.side,
        ctx.seed,
        elapsed,
        threads,
        n as f64 / elapsed,
        t.faces.len(),
        t.bytes() as f64 / n as f64
    ));
    let rel = (s.total_volume - s.box_volume) / s.box_volume;
    let rows = vec![
        vec![
            "sum of cell volumes / box volume - 1".into(),
            format!("{rel:.2e}"),
            "0 (must be < 1e-12)".into(),
        ],
        vec![
            "mean faces, all cells (walls distort)".into(),
            format!("{:.4}", s.mean_faces),
            "-".into(),
        ],
        vec![
            format!("mean faces, {} interior cells", interior.len()),
            format!("{mf_int:.4}"),
            format!("{lit_faces:.4} (Meijering 1953)"),
        ],
        vec![
            "var of V/<V>, interior cells".into(),
            format!("{var_int:.4}"),
            "0.1790 (Kumar et al. 1992)".into(),
        ],
        vec![
            format!(
                "periodic run: {np} cells, {:.0} cells/s",
                np as f64 / p_elapsed
            ),
            String::new(),
            String::new(),
        ],
        vec![
            "mean faces".into(),
            format!("{:.4}", ps.mean_faces),
            format!("{lit_faces:.4} = 2 + 48 pi^2/35"),
        ],
        vec![
            "mean vertices".into(),
            format!("{:.4}", ps.mean_vertices),
            format!("{lit_vertices:.4} = 96 pi^2/35"),
        ],
        vec![
            "var of faces".into(),
            format!("{:.3}", ps.var_faces),
            "-".into(),
        ],
        vec![
            "var of V/<V>".into(),
            format!("{:.4}", ps.var_norm_volume),
            "0.1790".into(),
        ],
        vec![
            "mean surface area (unit density)".into(),
            format!("{:.4}", ps.mean_area),
            format!("{lit_area:.4} (Meijering 1953)"),
        ],
    ];
    report.table(&["quantity", "voronet", "reference"], &rows);
    report.numbers.insert(
        "engine".into(),
        serde_json::json!({
            "paper_preset": { "seeds": n, "elapsed_s": elapsed, "cells_per_s": n as f64 / elapsed, "summary": s,
                "interior_cells": interior.len(), "interior_mean_faces": mf_int, "interior_var_norm_volume": var_int,
                "bytes_per_cell": t.bytes() as f64 / n as f64 },
            "periodic": { "cells": np, "elapsed_s": p_elapsed, "summary": ps },
        }),
    );
    // Table as CSV.
    let csv = ctx.path("engine_statistics.csv");
    crate::output::write_atomic(&csv, |w| {
        writeln!(w, "# voronet paper: engine statistics; seed {}", ctx.seed)?;
        writeln!(
            w,
            "run,cells,mean_faces,var_faces,mean_vertices,var_norm_volume,mean_area,elapsed_s"
        )?;
        for (name, c, s, e) in [
            ("paper_preset", n, s, elapsed),
            ("periodic_unit_density", np, ps, p_elapsed),
        ] {
            writeln!(
                w,
                "{name},{c},{},{},{},{},{},{e}",
                s.mean_faces, s.var_faces, s.mean_vertices, s.var_norm_volume, s.mean_area
            )?;
        }
        Ok(())
    })?;
    report.output("engine_statistics.csv");
    // Figure: distribution of the number of faces.
    let hp = face_histogram(pcells.iter().map(|c| c.faces));
    let hi = face_histogram(interior.iter().map(|c| c.faces));
    let mut fig = XyPlot::new(
        "Faces per Poisson-Voronoi cell",
        "number of faces F",
        "fraction of cells",
    );
    fig.series.push(Series::new(
        &format!("periodic, {np} cells"),
        (0..41).map(|f| (f as f64, hp[f])),
        Style::Line,
        PALETTE[0],
    ));
    fig.series.push(Series::new(
        &format!("paper preset, {} interior cells", interior.len()),
        (0..41).map(|f| (f as f64, hi[f])),
        Style::Points,
        PALETTE[1],
    ));
    fig.vlines
        .push((lit_faces, format!("mean {lit_faces:.3} (Meijering)")));
    fig.x_range = Some((3.0, 35.0));
    plots::save(&fig, &ctx.path("engine_faces"), 900, 600)?;
    report.output("engine_faces.png");
    report.output("engine_faces.svg");
    report.para("![faces per cell](engine_faces.png)");
    Ok(())
}
