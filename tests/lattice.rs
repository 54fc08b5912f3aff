//! The lattice ("pixel") method: both labellers against brute force, exact ties, lattice volumes,
//! convergence to the exact engine, face pixels, the label file, and the CLI's bad input.

use std::process::Command;
use voronet::lattice::{
    self, Lattice, NearestSeed, Rasteriser, crosscheck,
    format::{LabelFile, LabelWriter},
    label_all, naive_nearest,
};
use voronet::presets::NetworkPreset;
use voronet::seeds::poisson;
use voronet::tessellate::{Domain, Options, Tessellation};

fn net(seeds: usize, amplify: f64) -> (Domain, Domain, Vec<[f64; 3]>) {
    let p = NetworkPreset {
        seeds,
        side: 1.0,
        amplify,
    };
    let sd = p.seeded_box().unwrap();
    let s = poisson(seeds, &sd, 7);
    (sd, p.analysis_box().unwrap(), s)
}

#[test]
fn both_labellers_match_brute_force_on_poisson_seeds() {
    let (sd, ad, seeds) = net(60, 1.2);
    let lat = Lattice::over(&ad, 23).unwrap();
    let near = NearestSeed::new(&seeds, lat).unwrap();
    let ras = Rasteriser::new(&sd, &seeds, lat, &near).unwrap();
    let (a, ta) = label_all(&near);
    let (b, tb) = label_all(&ras);
    // Poisson seeds in general position: no lattice point is equidistant from two seeds.
    assert_eq!((ta, tb), (0, 0));
    assert_eq!(a, b, "rasteriser and nearest-seed labels differ");
    let p = lat.pixels;
    for (at, &l) in a.iter().enumerate() {
        let x = lat.point(at % p, (at / p) % p, at / (p * p));
        assert_eq!(naive_nearest(&seeds, &x).id, l, "point {at}");
    }
    let st = ras.stats();
    assert_eq!((st.overlaps, st.fallbacks), (0, 0), "{st:?}");
}

#[test]
fn exact_ties_go_to_the_lowest_index_and_are_counted() {
    // 8 seeds at the centres of the octants of [0,1]^3 (amplify 1): lattice points with a
    // coordinate 0.5 (pixels 5: spacing 0.25) are equidistant from 2, 4 or 8 seeds, exactly in
    // binary floating point: 125 - 4^3 = 61 tied points.
    let d = Domain::cube(1.0, false).unwrap();
    let mut seeds = Vec::new();
    for z in [0.75, 0.25] {
        for y in [0.25, 0.75] {
            for x in [0.75, 0.25] {
                seeds.push([x, y, z]);
            }
        }
    }
    let lat = Lattice::over(&d, 5).unwrap();
    let near = NearestSeed::new(&seeds, lat).unwrap();
    let ras = Rasteriser::new(&d, &seeds, lat, &near).unwrap();
    let (a, ta) = label_all(&near);
    let (b, tb) = label_all(&ras);
    assert_eq!((ta, tb), (61, 61));
    assert_eq!(a, b);
    for (at, &l) in a.iter().enumerate() {
        let x = lat.point(at % 5, (at / 5) % 5, at / 25);
        let n = naive_nearest(&seeds, &x);
        assert_eq!(n.id, l, "point {x:?}");
        // the centre is equidistant from all 8 seeds
        if x == [0.5; 3] {
            assert_eq!((l, n.ties), (0, 7));
        }
    }
}

#[test]
fn lattice_volumes_sum_to_the_lattice_cube_and_files_round_trip() {
    let (sd, ad, seeds) = net(40, 1.2);
    let lat = Lattice::over(&ad, 17).unwrap();
    let near = NearestSeed::new(&seeds, lat).unwrap();
    let ras = Rasteriser::new(&sd, &seeds, lat, &near).unwrap();
    let mut bytes: Vec<u8> = Vec::new();
    let mut w = LabelWriter::new(&mut bytes, &lat, seeds.len()).unwrap();
    let run = lattice::stream(&ras, seeds.len(), None, |v| {
        w.plane(v).map_err(|e| voronet::Error::io("mem", e))
    })
    .unwrap();
    w.finish(&run).unwrap();
    // Every point counted once: sum of counts is pixels^3 exactly (integers), so the lattice
    // volume is pixels^3 spacing^3 = side^3 (p/(p-1))^3 up to the float sum.
    assert_eq!(run.counts.iter().sum::<u64>(), 17u64.pow(3));
    let vs: f64 = run.volumes().iter().sum();
    let expect = 17f64.powi(3) * lat.spacing.powi(3);
    assert!((vs / expect - 1.0).abs() < 1e-13, "{vs} vs {expect}");
    let path = std::env::temp_dir().join(format!("voronet-lattice-{}.vnl", std::process::id()));
    std::fs::write(&path, &bytes).unwrap();
    let mut f = LabelFile::open(&path).unwrap();
    assert_eq!((f.lattice, f.seeds), (lat, seeds.len()));
    let (all, _) = label_all(&ras);
    let (labels, face) = f.plane(9).unwrap();
    assert_eq!(labels, all[9 * 289..10 * 289]);
    let nface = face.iter().filter(|x| **x).count() as u64;
    assert!(nface > 0 && nface < 289);
    let (counts, fcounts, ties, fp) = f.totals().unwrap();
    assert_eq!(
        (counts, fcounts, ties, fp),
        (
            run.counts.clone(),
            run.face_counts.clone(),
            run.ties,
            run.face_pixels
        )
    );
    // A truncated file is refused with its path and the reason.
    std::fs::write(&path, &bytes[..bytes.len() - 1]).unwrap();
    let e = LabelFile::open(&path).unwrap_err().to_string();
    assert!(e.contains("voronet-lattice") && e.contains("bytes"), "{e}");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn convergence_to_the_exact_engine_and_face_pixels() {
    let (sd, ad, seeds) = net(200, 1.2);
    let t = Tessellation::new(&sd, &seeds, &Options::default()).unwrap();
    // The exact clipped volumes tile the analysis cube (reference of the paper convention).
    let vin: f64 = (0..seeds.len())
        .map(|c| crosscheck::volume_in_box(&t, seeds[c], c, ad.lo, ad.hi))
        .sum();
    assert!((vin - 1.0).abs() < 1e-12, "{vin}");
    let px = [24, 48, 96];
    let levels: Vec<_> = px
        .iter()
        .map(|&p| crosscheck::level(&sd, &ad, &seeds, &t, p).unwrap())
        .collect();
    for l in &levels {
        assert_eq!(l.label_disagreements, 0);
        assert_eq!(l.ties_raster, l.ties_nearest);
        // A face pixel's 6-neighbour, one spacing away, lies in another cell: the segment
        // between them crosses a face, so the distance is <= spacing (< sqrt(3) spacing).
        assert!(
            l.face_pixel_dist_max <= l.spacing * (1.0 + 1e-9),
            "{} > {}",
            l.face_pixel_dist_max,
            l.spacing
        );
        assert!(l.face_pixel_dist_max <= 3f64.sqrt() * l.spacing);
        let p = l.pixels as f64;
        assert!((l.volume_sum_rel_excess - ((p / (p - 1.0)).powi(3) - 1.0)).abs() < 1e-12);
    }
    let all: Vec<f64> = levels
        .iter()
        .map(|l| l.volume_err_all_rms_over_mean)
        .collect();
    let rms: Vec<f64> = levels.iter().map(|l| l.volume_rel_err_rms).collect();
    let o_all = crosscheck::order(&px, &all);
    let o_int = crosscheck::order(&px, &rms);
    // Paper convention (all cells, exact volume inside the cube): the boundary planes carry
    // half-voxels outside the cube, a first-order error (measured 1.04 at 25..200).
    assert!((0.8..=1.2).contains(&o_all), "order (all cells) {o_all}");
    // Interior cells: face planes of generic orientation cancel to first order (measured
    // 1.8-2.5 at 25..200 over three seeds); clearly better than first order.
    assert!(o_int > 1.3, "order (interior cells) {o_int}");
    // Statistics of the interior cells converge to the exact ones.
    let f = levels.last().unwrap();
    assert!((f.var_norm_volume_lattice / f.var_norm_volume_exact - 1.0).abs() < 0.03);
    assert!(f.mean_faces_lattice <= f.mean_faces_exact + 0.5);
}

fn voronet() -> Command {
    Command::new(env!("CARGO_BIN_EXE_voronet"))
}

/// Runs a command that must succeed and print one JSON object.
fn run_json(cmd: &mut Command) -> serde_json::Value {
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn cli_crosscheck_json_and_bad_input() {
    let v = run_json(voronet().args(["crosscheck", "--seeds", "30", "--pixels", "8,16", "--json"]));
    for k in [
        "pixels",
        "seeds",
        "volume_rel_err_max",
        "volume_rel_err_rms",
        "order",
        "face_pixel_dist_max",
        "face_pixels",
        "elapsed_s",
    ] {
        assert!(v.get(k).is_some(), "missing key {k}");
    }
    assert_eq!(v["pixels"], serde_json::json!([8, 16]));
    assert_eq!(v["seeds"], 30);
    let dir = std::env::temp_dir().join(format!("voronet-latcli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let vol = dir.join("v.csv");
    let bad: [(&[&str], &str); 5] = [
        (&["lattice", "--pixels", "1"], "--pixels 1"),
        (
            &["lattice", "--pixels", "10", "--amplify", "0.9"],
            "amplify",
        ),
        (&["lattice", "--pixels", "10", "--seeds", "0"], "--seeds 0"),
        (
            &["crosscheck", "--pixels", "8", "--seeds", "-4"],
            "--seeds -4",
        ),
        (
            &[
                "lattice",
                "--pixels",
                "10",
                "--seeds",
                "20",
                "--labels",
                concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml/x.vnl"),
            ],
            "Cargo.toml/x.vnl",
        ),
    ];
    for (args, needle) in bad {
        let mut cmd = voronet();
        cmd.args(args);
        if args[0] == "lattice" {
            cmd.arg("--volumes").arg(&vol);
        }
        let out = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!vol.exists(), "{args:?} left a partial output");
    }
    // A small good run writes the per-cell volumes.
    let v = run_json(
        voronet()
            .args([
                "lattice", "--pixels", "12", "--seeds", "20", "--side", "2", "--json",
            ])
            .arg("--volumes")
            .arg(&vol),
    );
    assert_eq!(v["points"], 1728);
    let text = std::fs::read_to_string(&vol).unwrap();
    let total: u64 = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("id"))
        .map(|l| l.split(',').nth(4).unwrap().parse::<u64>().unwrap())
        .sum();
    assert_eq!(total, 1728);
    std::fs::remove_dir_all(&dir).unwrap();
}
