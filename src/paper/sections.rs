//! Paper section: the analytic sections of the paper's network (figures cut_middle,
//! voro_fetta_tutte, aitof_sphere at z = 0.04 and aitof_sphere_2 at z = 0.09), with timings
//! and the stereological checks against the isotropic Poisson-Voronoi expectations; then the
//! lattice versions of the plane, slice and z = 0.04 sphere, overlaid and compared.

use super::{PaperContext, Report};
use crate::error::Result;
use crate::photometry::flux::C_KMS;
use crate::plots;
use crate::plots::sections as figures;
use crate::sections::{plane, slice::Slice, sphere};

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
    let sv = crate::stats::poisson_voronoi::face_area_per_volume(lambda);
    let lv = crate::stats::poisson_voronoi::edge_length_per_volume(lambda);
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
    let mut arcs_04 = Vec::new();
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
        if z == 0.04 {
            arcs_04 = arcs;
        }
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
    let exact = ExactSections {
        plane: &ps,
        slice_faces: &faces,
        slice: &sl,
        arcs: &arcs_04,
    };
    let lattice = lattice_crosscheck(ctx, report, &net, &exact, &params)?;
    report.numbers.insert(
        "sections".into(),
        serde_json::json!({
            "lattice": lattice,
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

/// The lattice ("pixel") versions of the plane cut, the slice and the sphere at z = 0.04 at the
/// paper's resolution (pixels = 600 over the analysis cube; 150 when quick), overlaid on the
/// exact sections, with the agreement table (docs/sections.md, "Lattice cross-check").
/// The exact sections the lattice is compared with.
struct ExactSections<'a> {
    plane: &'a plane::PlaneSection,
    slice_faces: &'a [crate::sections::slice::FaceInSlice],
    slice: &'a Slice,
    arcs: &'a [sphere::Arc],
}

fn lattice_crosscheck(
    ctx: &PaperContext,
    report: &mut Report,
    net: &super::PaperNetwork,
    exact: &ExactSections,
    params: &str,
) -> Result<serde_json::Value> {
    let (ps, faces, sl, arcs) = (exact.plane, exact.slice_faces, exact.slice, exact.arcs);
    use crate::lattice::{Lattice, NearestSeed, sections as ls};
    let pixels = if ctx.quick { 150 } else { 600 };
    let t = &net.tessellation;
    let analysis = net.preset.analysis_box()?;
    let lat = Lattice::over(&analysis, pixels)?;
    lat.check_inside(&net.domain)?;
    let half = 0.5 * net.preset.side;
    let r = C_KMS * 0.04;
    let t0 = std::time::Instant::now();
    let ns = NearestSeed::new(&net.seeds, lat)?;
    let tree_s = t0.elapsed().as_secs_f64();
    let secs = |t0: std::time::Instant| t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    let pl = ls::plane_lattice(&ns, 0.0, [-half, -half], net.preset.side, pixels)?;
    let plane_a = ls::plane_agreement(t, ps, &pl)?;
    let plane_s = secs(t0);
    let t0 = std::time::Instant::now();
    let sreg = ls::slice_lattice(&ns, &lat, sl)?;
    let slice_a = ls::slice_agreement(t, faces, sl, &sreg);
    let slice_s = secs(t0);
    let t0 = std::time::Instant::now();
    let hreg = ls::shell_lattice(&ns, &lat, [0.0; 3], r)?;
    let shell_a = ls::shell_agreement(t, arcs, [0.0; 3], r, &hreg);
    let shell_s = secs(t0);
    let spacing = lat.spacing;
    let zoom = 12_000.0;
    let fig = plots::lattice::plane_overlay(
        ps,
        &pl,
        [0.0, 0.0],
        zoom,
        &format!(
            "Plane Z = 0: lattice ({pixels} pixels, spacing {spacing:.0} km/s) vs exact; {params}"
        ),
        "km/s",
    );
    let (fw, fh) = figures::size_for(fig.window, 1000);
    plots::save(&fig, &ctx.path("sections_lattice_plane"), fw, fh)?;
    for (zoom, key) in [
        (None, "sections_lattice_slice"),
        (
            Some(((0.45 * half, 0.65 * half), (-0.1 * half, 0.1 * half))),
            "sections_lattice_slice_zoom",
        ),
    ] {
        let fig = plots::lattice::slice_overlay(
            faces,
            sl,
            &sreg,
            zoom,
            &format!("Slice 2 x 75° x 3°: lattice ({pixels} pixels) vs exact; {params}"),
            "km/s",
        );
        let (fw, fh) = figures::size_for(fig.window, 1000);
        plots::save(&fig, &ctx.path(key), fw, fh)?;
    }
    let map = plots::lattice::shell_overlay(
        arcs,
        [0.0; 3],
        &hreg,
        &format!(
            "Sphere z = 0.04 (r = {r:.0} km/s): lattice ({pixels} pixels) vs exact arcs; {params}"
        ),
        &format!(
            "{} arcs (black), {} face pixels (orange).",
            arcs.len(),
            shell_a.face_pixels
        ),
    );
    plots::save(&map, &ctx.path("sections_lattice_sphere"), 1200, 700)?;
    let pct = |v: &[[f64; 2]], d: f64| {
        v.iter()
            .find(|x| (x[0] - d).abs() < 1e-12)
            .map_or("-".into(), |x| format!("{:.2}%", 100.0 * x[1]))
    };
    let rows: Vec<Vec<String>> = [
        (&plane_a, plane_s),
        (&slice_a, slice_s),
        (&shell_a, shell_s),
    ]
    .iter()
    .map(|(a, s)| {
        vec![
            a.section.to_string(),
            format!("{:.2}", s),
            format!("{}", a.labelled),
            format!("{}", a.face_pixels),
            format!("{:.4}", a.density_ratio),
            format!("{:.3}", a.dist_max),
            pct(&a.within, 1.0),
            pct(&a.covered, std::f64::consts::FRAC_1_SQRT_2),
            pct(&a.covered, ls::RADII[3]),
            format!("{}", a.label_disagreements),
        ]
    })
    .collect();
    report.para(&format!(
        "Lattice cross-check (issue 4 item 4) at pixels = {pixels} over the analysis cube (spacing \
         {spacing:.1} km/s; kd-tree built in {tree_s:.2} s): the plane Z = 0 on a {pixels} x {pixels} \
         grid (face pixel: an in-plane neighbour has another label), the lattice points of the \
         slice, and those of the shell |r - R| <= spacing/2 at z = 0.04 (face pixel: one of the 6 \
         neighbours has another label). Columns: labelled points, face pixels, face pixels over \
         their first-order expectation (2 |n|_inf x length / spacing, or x area / spacing^2), \
         largest distance of a face pixel to the exact section of its cell (spacings; proven <= 1 \
         for plane and slice), face pixels within one spacing, exact section within 1/sqrt(2) and \
         sqrt(3) spacings of a face pixel (proven 100% at 1/sqrt(2) for the plane and at sqrt(3) \
         for the slice, where the sample's lattice cube lies in the slice), and lattice points \
         outside the exact cell of their label. The paper's 6-neighbour rule on the plane gives {} \
         face pixels, {:.1}% of them within one spacing of the section (the rest belong to faces \
         nearly parallel to the plane). Theory: docs/sections.md.",
        plane_a.paper_face_pixels.unwrap_or(0),
        100.0 * plane_a.paper_within_1.unwrap_or(0.0)
    ));
    report.table(
        &[
            "section",
            "time (s)",
            "labelled",
            "face pixels",
            "count / expected",
            "max dist",
            "within 1",
            "covered 1/sqrt2",
            "covered sqrt3",
            "label errors",
        ],
        &rows,
    );
    for (f, cap) in [
        (
            "sections_lattice_plane",
            "plane cut, lattice vs exact (zoom)",
        ),
        ("sections_lattice_slice", "slice, lattice vs exact"),
        (
            "sections_lattice_slice_zoom",
            "slice, lattice vs exact (zoom)",
        ),
        (
            "sections_lattice_sphere",
            "sphere z = 0.04, lattice vs exact",
        ),
    ] {
        report.output(&format!("{f}.png"));
        report.output(&format!("{f}.svg"));
        report.para(&format!("![{cap}]({f}.png)"));
    }
    Ok(serde_json::json!({
        "pixels": pixels, "spacing": spacing, "tree_s": tree_s,
        "plane": plane_a, "plane_s": plane_s,
        "slice": slice_a, "slice_s": slice_s,
        "sphere_z0.04": shell_a, "sphere_s": shell_s,
    }))
}
