//! Paper section: the analytic sections of the paper's network (figures cut_middle,
//! voro_fetta_tutte, aitof_sphere at z = 0.04 and aitof_sphere_2 at z = 0.09), with timings
//! and the stereological checks against the isotropic Poisson-Voronoi expectations.

use super::{PaperContext, Report};
use crate::error::Result;
use crate::photometry::flux::C_KMS;
use crate::plots;
use crate::sections::{figures, plane, slice::Slice, sphere};

pub fn run(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    report.section("Analytic sections: plane V_p(2,3), slice, sphere V_s(2,3)");
    let net = ctx.paper_network()?;
    let (preset, domain, seeds, t) = (net.preset, net.domain, &net.seeds, &net.tessellation);
    let n = seeds.len();
    let tess_s = net.elapsed_s;
    let obs = [0.0; 3];
    let half = 0.5 * preset.side;
    let w = 75f64.to_radians();
    let pi = std::f64::consts::PI;
    let strips = vec![(-0.5 * w, 0.5 * w), (pi - 0.5 * w, pi + 0.5 * w)];
    let params = format!(
        "N_s = {n}, side = {} km/s, amplify = {}",
        preset.side, preset.amplify
    );
    // Density and the isotropic expectations (docs/sections.md).
    let lambda = n as f64 / domain.volume();
    let g53 = 0.902_745_292_950_933_6f64;
    let g43 = 0.892_979_511_569_249_2f64;
    let sv = (32.0 * pi / 3.0).cbrt() * g53 * lambda.cbrt();
    let lv = 16.0 / 15.0 * 0.75f64.cbrt() * pi.powf(5.0 / 3.0) * g43 * lambda.powf(2.0 / 3.0);
    let mut rows = Vec::new();

    // Plane cut.
    let ts = std::time::Instant::now();
    let ps = plane::plane_section(t, 0.0)?;
    let plane_s = ts.elapsed().as_secs_f64();
    // Stereology inside the analysis cube (away from the walls): length and cells per area.
    let inner = |p: [f64; 2]| p[0].abs() < half && p[1].abs() < half;
    let len_in: f64 = ps
        .network()
        .filter(|s| inner(s.a) && inner(s.b))
        .map(|s| s.length())
        .sum();
    let area_in = preset.side * preset.side;
    let cells_in = ps
        .cells
        .iter()
        .filter(|c| {
            let p = t.cells[c.cell as usize].centroid;
            inner([p[0], p[1]])
        })
        .count();
    let fig = figures::plane_figure(
        &ps,
        [0.0, 0.0],
        &strips,
        half,
        &format!("V_p(2,3): plane Z = 0, two 75° strips; {params}"),
        "km/s",
    );
    let (fw, fh) = figures::size_for(fig.window, 1000);
    plots::save(&fig, &ctx.path("sections_cut_middle"), fw, fh)?;
    rows.push(vec![
        "plane Z = 0".into(),
        format!("{:.3}", plane_s),
        format!(
            "{} segments, {} cells, length {:.4e} km/s",
            ps.network().count(),
            ps.cells.len(),
            ps.total_length()
        ),
        format!(
            "L_A / (pi/4 S_V) = {:.4}; N_A / (L_V/4) = {:.4} (analysis square)",
            len_in / area_in / (pi / 4.0 * sv),
            cells_in as f64 / area_in / (lv / 4.0)
        ),
    ]);

    // Slice cut.
    let sl = Slice {
        observer: obs,
        alpha: 3f64.to_radians(),
        strips: strips.clone(),
        r_min: 0.0,
        r_max: half,
    };
    let ts = std::time::Instant::now();
    let faces = crate::sections::slice::slice_section(t, &sl)?;
    let slice_s = ts.elapsed().as_secs_f64();
    let area: f64 = faces.iter().map(|f| f.area).sum();
    let fig = figures::slice_figure(
        &faces,
        &sl,
        &format!("Slice: two strips 75° x 3°; {params}"),
        "km/s",
    );
    plots::save(&fig, &ctx.path("sections_voro_fetta_tutte"), fw, fh)?;
    rows.push(vec![
        "slice alpha = 3°, 2 x 75°, r <= 65,954 km/s".into(),
        format!("{:.3}", slice_s),
        format!("{} faces, area {:.4e} (km/s)^2", faces.len(), area),
        format!("area / (S_V V) = {:.4}", area / (sv * sl.volume())),
    ]);

    // Spheres at z = 0.04 and 0.09 (r = c z in km/s).
    let mut sphere_numbers = Vec::new();
    for (z, key) in [
        (0.04, "sections_aitof_sphere"),
        (0.09, "sections_aitof_sphere_2"),
    ] {
        let r = C_KMS * z;
        let ts = std::time::Instant::now();
        let arcs = sphere::sphere_section(t, obs, r)?;
        let sphere_s = ts.elapsed().as_secs_f64();
        let len: f64 = arcs.iter().map(|a| a.length()).sum();
        let map = figures::sphere_map(
            &arcs,
            &format!("V_s(2,3) at z = {z} (r = c z = {r:.0} km/s); {params}"),
            &format!("{} arcs, exact endpoints.", arcs.len()),
            1.0,
        );
        plots::save(&map, &ctx.path(key), 1200, 700)?;
        let ratio = len / (4.0 * pi * r * r) / (pi / 4.0 * sv);
        rows.push(vec![
            format!("sphere z = {z}"),
            format!("{:.3}", sphere_s),
            format!("{} arcs, length {:.4e} km/s", arcs.len(), len),
            format!("L_A / (pi/4 S_V) = {ratio:.4}"),
        ]);
        sphere_numbers.push(serde_json::json!({"z": z, "radius": r, "arcs": arcs.len(),
            "total_arc_length": len, "elapsed_s": sphere_s, "ratio_to_theory": ratio}));
    }
    report.para(&format!(
        "Network: {params} (walled seeded cube {:.0} km/s, observer at the centre), seed {}, \
         tessellated in {tess_s:.2} s. Each section is computed face by face in closed form \
         (slice conic arcs by adaptive Gauss-Kronrod on the analytic curve). The ratios compare \
         with the isotropic Poisson-Voronoi expectations at the seed density (S_V, L_V of \
         Meijering 1953; stereology L_A = pi/4 S_V, N_A = L_V/4); one realisation, so they \
         scatter by about a percent.",
        domain.side()[0],
        ctx.seed
    ));
    report.table(&["section", "time (s)", "result", "check"], &rows);
    for (f, cap) in [
        ("sections_cut_middle", "plane cut (cut_middle)"),
        ("sections_voro_fetta_tutte", "slice cut (voro_fetta_tutte)"),
        ("sections_aitof_sphere", "sphere z = 0.04 (aitof_sphere)"),
        (
            "sections_aitof_sphere_2",
            "sphere z = 0.09 (aitof_sphere_2)",
        ),
    ] {
        report.output(&format!("{f}.png"));
        report.output(&format!("{f}.svg"));
        report.para(&format!("![{cap}]({f}.png)"));
    }
    report.numbers.insert(
        "sections".into(),
        serde_json::json!({
            "seeds": n, "tessellate_s": tess_s,
            "plane": {"segments": ps.network().count(), "section_cells": ps.cells.len(),
                "total_length": ps.total_length(), "elapsed_s": plane_s,
                "length_ratio": len_in / area_in / (pi / 4.0 * sv),
                "cells_ratio": cells_in as f64 / area_in / (lv / 4.0)},
            "slice": {"faces": faces.len(), "face_area_in_slice": area, "elapsed_s": slice_s,
                "ratio_to_theory": area / (sv * sl.volume())},
            "spheres": sphere_numbers,
        }),
    );
    Ok(())
}
