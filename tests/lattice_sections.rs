//! Lattice ("pixel") sections against the exact ones (issue 4 item 4): labels are the exact
//! cells, face pixels and exact sections lie within the proven distance bounds of each other,
//! the face-pixel count converges to its first-order expectation, and the region labeller
//! reproduces the full 3D lattice. Bounds and their proofs: docs/sections.md, "Lattice
//! cross-check".

use voronet::lattice::sections::{self as ls, Agreement, RADII};
use voronet::lattice::{Lattice, NearestSeed, naive_nearest, stream};
use voronet::presets::NetworkPreset;
use voronet::sections::{plane, slice, sphere};
use voronet::seeds::poisson;
use voronet::tessellate::{Domain, Options, Tessellation};

/// Poisson seeds in the walled cube 1.2 x the unit analysis cube (the paper's construction).
fn net(seeds: usize, seed: u64) -> (Domain, Vec<[f64; 3]>, Tessellation) {
    let p = NetworkPreset {
        seeds,
        side: 1.0,
        amplify: 1.2,
    };
    let sd = p.seeded_box().unwrap();
    let s = poisson(seeds, &sd, seed);
    let t = Tessellation::new(&sd, &s, &Options::default()).unwrap();
    (p.analysis_box().unwrap(), s, t)
}

fn at(v: &[[f64; 2]], d: f64) -> f64 {
    v.iter().find(|x| x[0] == d).expect("radius listed")[1]
}

const Z0: f64 = 0.0123;

fn plane_run(ad: &Domain, ns: &NearestSeed, t: &Tessellation, px: usize) -> Agreement {
    let ps = plane::plane_section(t, Z0).unwrap();
    let pl = ls::plane_lattice(ns, Z0, [ad.lo[0], ad.lo[1]], 1.0, px).unwrap();
    ls::plane_agreement(t, &ps, &pl).unwrap()
}

#[test]
fn plane_labels_are_the_nearest_seeds_and_the_exact_cells() {
    let (ad, seeds, t) = net(300, 3);
    let ns = NearestSeed::new(&seeds, Lattice::over(&ad, 2).unwrap()).unwrap();
    let pl = ls::plane_lattice(&ns, Z0, [ad.lo[0], ad.lo[1]], 1.0, 60).unwrap();
    // Poisson seeds: no grid point is equidistant from two seeds.
    assert_eq!(pl.ties, 0);
    let mut checked = 0;
    for j in 0..60 {
        for i in 0..60 {
            let x = pl.point(i, j);
            let l = pl.labels[j * 60 + i] as usize;
            assert_eq!(naive_nearest(&seeds, &x).id as usize, l, "point ({i}, {j})");
            // The exact cell of the label holds the point; the next seed's cell does not
            // (so the check can fail: a wrong label is seen outside its cell).
            assert!(
                ls::outside_cell(&t, l, &x) <= 1e-12,
                "({i}, {j}) outside cell {l}"
            );
            let other = (l + 1) % seeds.len();
            assert!(
                ls::outside_cell(&t, other, &x) > 0.0,
                "({i}, {j}) inside cell {other}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 3600);
    let a = plane_run(&ad, &ns, &t, 60);
    assert_eq!((a.label_disagreements, a.ties), (0, 0), "{a:?}");
    // A lattice plane and a section at different heights are refused.
    let other = plane::plane_section(&t, Z0 + 0.1).unwrap();
    let e = ls::plane_agreement(&t, &other, &pl)
        .unwrap_err()
        .to_string();
    assert!(e.contains("section's plane"), "{e}");
}

#[test]
fn plane_face_pixels_and_section_lie_within_the_proven_bounds() {
    let (ad, seeds, t) = net(300, 3);
    let ns = NearestSeed::new(&seeds, Lattice::over(&ad, 2).unwrap()).unwrap();
    let runs: Vec<Agreement> = [40, 80, 160]
        .iter()
        .map(|&px| plane_run(&ad, &ns, &t, px))
        .collect();
    for a in &runs {
        assert!(a.face_pixels > 300 && a.samples > 1000, "{a:?}");
        // A face pixel's 4-neighbour with another label lies one spacing away: the segment
        // to it leaves the pixel's section cell, so the cell's boundary is within 1 spacing.
        assert!(
            a.dist_max <= 1.0 + 1e-9,
            "face pixel {} spacings away",
            a.dist_max
        );
        assert_eq!(at(&a.within, 1.0), 1.0);
        // Every point of the section curve: the 4 corners of its grid square do not share a
        // label (section cells are convex), so 3 or 4 corners are face pixels and the point
        // lies within 1/sqrt(2) spacing of one of them.
        assert!(
            a.covered_max <= RADII[1] + 1e-9,
            "curve {} spacings from a face pixel",
            a.covered_max
        );
        // The paper's 6-neighbour rule adds face pixels of faces nearly parallel to the plane.
        assert!(a.paper_face_pixels.unwrap() >= a.face_pixels);
    }
    // First-order count: a segment of unit normal m has 2 |m|_inf L / spacing face pixels; the
    // deficit comes from the section's vertices (overlapping bands), O(1/pixels).
    let def: Vec<f64> = runs.iter().map(|a| 1.0 - a.density_ratio).collect();
    assert!(
        def[0] > def[1] && def[1] > def[2] && def[2] > 0.0,
        "deficits {def:?}"
    );
    assert!(
        def[0] / def[2] > 2.5,
        "not first order: deficits {def:?} at 40, 160 pixels"
    );
    assert!(def[2] < 0.06, "160 pixels: ratio {}", runs[2].density_ratio);
    // The face pixels spread uniformly over the band |s| < |m|_inf spacing: the fraction
    // within half a spacing tends to the orientation prediction (measured 0.018 off at 100
    // pixels on this network; the tolerance allows twice the 160-pixel residual of 1/pixels).
    let a = &runs[2];
    let (w, p) = (
        at(&a.within, 0.5),
        at(a.within_predicted.as_ref().unwrap(), 0.5),
    );
    assert!((w - p).abs() < 0.04, "within 0.5: {w} vs predicted {p}");
}

#[test]
fn slice_lattice_agrees_with_the_exact_faces_in_the_slice() {
    let (ad, seeds, t) = net(400, 3);
    let ns = NearestSeed::new(&seeds, Lattice::over(&ad, 2).unwrap()).unwrap();
    let sl = slice::Slice::two_strips([0.0; 3], 20.0, 75.0, 0.0, 0.45).unwrap();
    let faces = slice::slice_section(&t, &sl).unwrap();
    let runs: Vec<Agreement> = [50, 100]
        .iter()
        .map(|&px| {
            let lat = Lattice::over(&ad, px).unwrap();
            let reg = ls::slice_lattice(&ns, &lat, &sl).unwrap();
            // Every point listed is in the slice.
            assert!((0..reg.index.len()).all(|m| sl.contains(reg.point(m))));
            ls::slice_agreement(&t, &faces, &sl, &reg)
        })
        .collect();
    for a in &runs {
        assert_eq!((a.label_disagreements, a.ties), (0, 0), "{a:?}");
        assert!(a.face_pixels > 1000 && a.samples > 500, "{a:?}");
        // The 6-neighbour with another label is one spacing away: a face within 1 spacing.
        assert!(
            a.dist_max <= 1.0 + 1e-9,
            "face pixel {} spacings away",
            a.dist_max
        );
        // A face point whose lattice cube lies in the slice: the cube's corners do not share
        // a label (convex cells), so a corner is a face pixel, within the cube's diagonal.
        assert!(
            a.covered_max <= RADII[3] + 1e-9,
            "face {} spacings from a face pixel",
            a.covered_max
        );
    }
    // 2 |n|_inf A / spacing^2 face pixels per face, to first order; the deficit (band
    // overlaps along the faces' edges, the thin slice's boundary) is O(1/pixels).
    let def: Vec<f64> = runs.iter().map(|a| 1.0 - a.density_ratio).collect();
    assert!(def[0] > def[1] && def[1] > 0.0, "deficits {def:?}");
    assert!(def[1] < 0.12, "100 pixels: ratio {}", runs[1].density_ratio);
}

#[test]
fn shell_lattice_agrees_with_the_exact_arcs() {
    let (ad, seeds, t) = net(400, 3);
    let ns = NearestSeed::new(&seeds, Lattice::over(&ad, 2).unwrap()).unwrap();
    let r = 0.3;
    let arcs = sphere::sphere_section(&t, [0.0; 3], r).unwrap();
    let runs: Vec<Agreement> = [50, 100]
        .iter()
        .map(|&px| {
            let lat = Lattice::over(&ad, px).unwrap();
            let reg = ls::shell_lattice(&ns, &lat, [0.0; 3], r).unwrap();
            let half = 0.5 * lat.spacing;
            assert!((0..reg.index.len()).all(|m| sphere::in_shell(
                reg.point(m),
                [0.0; 3],
                r,
                half
            )));
            ls::shell_agreement(&t, &arcs, [0.0; 3], r, &reg)
        })
        .collect();
    for a in &runs {
        assert_eq!((a.label_disagreements, a.ties), (0, 0), "{a:?}");
        assert!(a.face_pixels > 1000, "{a:?}");
        // Face area in the shell is (t1 - t0) R spacing per arc, hence 2 |n|_inf (t1 - t0)
        // R / spacing face pixels; measured 0.87 and 0.90 here (deficit O(1/pixels)).
        assert!(a.density_ratio > 0.8 && a.density_ratio < 1.02, "{a:?}");
    }
    assert!(runs[1].density_ratio > runs[0].density_ratio, "{runs:?}");
}

#[test]
fn region_face_pixels_equal_those_of_the_full_lattice() {
    // The region labeller labels only the region's points and their neighbours; its face
    // pixels must be those of the whole lattice (stream) at the same points.
    let (ad, seeds, _) = net(200, 5);
    let lat = Lattice::over(&ad, 41).unwrap();
    let ns = NearestSeed::new(&seeds, lat).unwrap();
    let mut full = vec![false; 41 * 41 * 41];
    let mut labels = vec![0u32; 41 * 41 * 41];
    stream(&ns, seeds.len(), None, |v| {
        let n = 41 * 41;
        full[v.k * n..(v.k + 1) * n].copy_from_slice(v.face);
        labels[v.k * n..(v.k + 1) * n].copy_from_slice(v.labels);
        Ok(())
    })
    .unwrap();
    let sl = slice::Slice::two_strips([0.0; 3], 30.0, 75.0, 0.05, 0.49).unwrap();
    let shell = ls::shell_lattice(&ns, &lat, [0.0; 3], 0.31).unwrap();
    let slc = ls::slice_lattice(&ns, &lat, &sl).unwrap();
    for reg in [&shell, &slc] {
        assert!(reg.index.len() > 500, "{} points", reg.index.len());
        for (m, &n) in reg.index.iter().enumerate() {
            assert_eq!(reg.face[m], full[n as usize], "point {n}");
            assert_eq!(reg.labels[m], labels[n as usize], "point {n}");
        }
        assert!(reg.face_pixels() > 100);
    }
}

#[test]
fn cli_section_lattice_summary_and_errors() {
    let exe = env!("CARGO_BIN_EXE_voronet");
    let run = |args: &[&str]| std::process::Command::new(exe).args(args).output().unwrap();
    let base = ["--seeds", "150", "--seed", "4", "--side", "1", "--json"];
    for (kind, bound) in [
        (vec!["plane"], RADII[1]),
        (vec!["slice", "--alpha", "30"], RADII[3]),
        (vec!["sphere", "--radius", "0.3"], RADII[3]),
    ] {
        let mut args = vec!["section"];
        args.extend(&kind);
        args.extend(base);
        args.extend(["--lattice", "40"]);
        let o = run(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["lattice_pixels"], 40);
        assert!(v["lattice_face_pixels"].as_u64().unwrap() > 100, "{v}");
        assert_eq!(v["exact_covered_within_px"].as_f64(), Some(bound));
        assert_eq!(v["lattice"]["label_disagreements"], 0, "{kind:?}");
        if kind[0] != "sphere" {
            // Proven bounds (see the tests above): both fractions are exactly 1.
            assert_eq!(v["lattice_within_1px"].as_f64(), Some(1.0), "{kind:?}");
            assert_eq!(v["exact_covered"].as_f64(), Some(1.0), "{kind:?}");
        }
    }
    let mut args = vec!["section", "plane"];
    args.extend(base);
    args.extend(["--lattice", "1"]);
    let o = run(&args);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("pixels") && err.contains('1'), "{err}");
    assert!(o.stdout.is_empty());
}
