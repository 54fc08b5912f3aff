//! Galaxies on the faces: the sampler's exactness (points on their faces, inside the region,
//! per-face counts by exact area), the radial law (KS), the band count, thread independence,
//! the all-sky selection, and the CLI's bad-input errors.

use statrs::distribution::{ChiSquared, ContinuousCDF};
use voronet::photometry::nz::band_counts_below;
use voronet::presets::NetworkPreset;
use voronet::sampling::{AreaTable, Region, Shell, Slice, Thickness};
use voronet::surveys::{allsky, twodf};
use voronet::tessellate::{Domain, Options, Tessellation};

fn network(seeds: usize, seed: u64) -> (Vec<[f64; 3]>, Tessellation) {
    let p = NetworkPreset {
        seeds,
        ..NetworkPreset::PAPER
    };
    let d = p.seeded_box().unwrap();
    let s = voronet::seeds::poisson(seeds, &d, seed);
    let t = Tessellation::new(&d, &s, &Options::default()).unwrap();
    (s, t)
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Signed distance of p from the polygon's inside, measured in its plane: <= 0 inside.
fn outside_polygon(vs: voronet::Polygon<'_>, n: [f64; 3], p: [f64; 3]) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for k in 0..vs.len() {
        let (a, b) = (vs[k], vs[(k + 1) % vs.len()]);
        let e = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        // Inward normal of the edge for a polygon counter-clockwise about n: n x e.
        let inw = [
            n[1] * e[2] - n[2] * e[1],
            n[2] * e[0] - n[0] * e[2],
            n[0] * e[1] - n[1] * e[0],
        ];
        let l = dot(inw, inw).sqrt();
        let d = -dot(inw, [p[0] - a[0], p[1] - a[1], p[2] - a[2]]) / l;
        worst = worst.max(d);
    }
    worst
}

#[test]
fn points_lie_on_their_faces_inside_the_region() {
    // A non-dyadic box side with an offset origin, periodic, and three kinds of region.
    let side = 3.7;
    let lo = [10.3, -2.1, 5.0];
    let d = Domain::new(lo, [lo[0] + side, lo[1] + side, lo[2] + side], true).unwrap();
    let seeds = voronet::seeds::poisson(3000, &d, 11);
    let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
    let obs = [lo[0] + 1.9, lo[1] + 1.7, lo[2] + 1.8];
    let slice = Slice::two_strips(obs, 20.0, 60.0, 0.1, 1.5).unwrap();
    let regions = [
        (Region::Network, vec![]),
        (
            Region::Slice(slice.clone()),
            (0..=6)
                .map(|k| 0.1 + 1.4 * k as f64 / 6.0)
                .collect::<Vec<f64>>(),
        ),
        (
            Region::Sky {
                shell: Shell {
                    observer: obs,
                    r_min: 0.3,
                    r_max: 1.6,
                },
                mask: None,
            },
            (0..=5).map(|k| 0.3 + 0.26 * k as f64).collect(),
        ),
    ];
    for (region, edges) in regions {
        let table = AreaTable::new(&t, region.clone(), &edges).unwrap();
        let counts: Vec<usize> = table
            .shell_area
            .iter()
            .map(|&a| if a > 0.0 { 400 } else { 0 })
            .collect();
        let pts = table.sample(&t, &counts, &|_, _| 1.0, None, 5).unwrap();
        assert_eq!(pts.len(), counts.iter().sum::<usize>());
        for q in &pts {
            let k = q.face as usize;
            let (normal, offset) = (t.face_normal(k), t.face_offset(k));
            let shift = [0, 1, 2].map(|c| q.image[c] as f64 * side);
            let local = [0, 1, 2].map(|c| q.pos[c] - shift[c]);
            // On the face's plane to 1e-9 of the box side (rounding of the fan, ~1e-15).
            assert!((dot(normal, local) - offset).abs() < 1e-9 * side);
            // Inside the polygon (to the same tolerance).
            assert!(outside_polygon(t.face_vertices(k), normal, local) < 1e-9 * side);
            // Inside the region and the shell it was drawn for.
            if let Some(o) = region.observer() {
                let x = [0, 1, 2].map(|c| q.pos[c] - o[c]);
                let r = dot(x, x).sqrt();
                let k = q.shell as usize;
                assert!(r >= edges[k] && r <= edges[k + 1], "{r} not in shell {k}");
                if let Region::Slice(s) = &region {
                    assert!(s.contains(q.pos));
                }
            }
        }
    }
}

#[test]
fn face_counts_follow_the_exact_areas() {
    // One spherical shell, 300,000 points: per-piece counts against N area / total by a
    // chi-square test at significance 1e-3 (pieces with >= 20 expected, the rest pooled).
    let d = Domain::cube(1.0, false).unwrap();
    let seeds = voronet::seeds::poisson(400, &d, 3);
    let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
    let region = Region::Sky {
        shell: Shell {
            observer: [0.5; 3],
            r_min: 0.1,
            r_max: 0.45,
        },
        mask: None,
    };
    let table = AreaTable::new(&t, region, &[0.1, 0.45]).unwrap();
    let n = 300_000;
    let pts = table.sample(&t, &[n], &|_, _| 1.0, None, 9).unwrap();
    let mut count = std::collections::HashMap::new();
    for q in &pts {
        *count.entry((q.face, q.image)).or_insert(0usize) += 1;
    }
    let total = table.total_area();
    let (mut chi2, mut dof, mut pool_e, mut pool_o) = (0.0, 0usize, 0.0, 0.0);
    for p in &table.pieces {
        let e = n as f64 * p.area / total;
        let o = *count.get(&(p.face, p.image)).unwrap_or(&0) as f64;
        if e >= 20.0 {
            chi2 += (o - e) * (o - e) / e;
            dof += 1;
        } else {
            pool_e += e;
            pool_o += o;
        }
    }
    if pool_e > 0.0 {
        chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        dof += 1;
    }
    dof -= 1;
    assert!(dof > 100, "{dof} cells");
    let crit = ChiSquared::new(dof as f64).unwrap().inverse_cdf(0.999);
    assert!(
        chi2 < crit,
        "chi2 = {chi2} on {dof} dof, 0.999 quantile {crit}"
    );
    // And a wrong weighting (uniform per piece) is rejected by the same test: its chi2 is far
    // above the quantile, so the test can fail.
    let m = table.pieces.len() as f64;
    let wrong: f64 = table
        .pieces
        .iter()
        .map(|p| {
            let e = n as f64 / m;
            let o = *count.get(&(p.face, p.image)).unwrap_or(&0) as f64;
            (o - e) * (o - e) / e
        })
        .sum();
    assert!(wrong > 10.0 * crit);
}

#[test]
fn shell_areas_add_up_to_the_face_areas() {
    // Every face entirely inside the ball: its shell areas sum to its own area (closed form
    // pieces only: 1e-12 relative).
    let d = Domain::cube(2.0, false).unwrap();
    let seeds = voronet::seeds::poisson(300, &d, 4);
    let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
    let o = [1.0; 3];
    let edges: Vec<f64> = (0..=20).map(|k| 0.05 * k as f64).collect();
    let region = Region::Sky {
        shell: Shell {
            observer: o,
            r_min: 0.0,
            r_max: 1.0,
        },
        mask: None,
    };
    let table = AreaTable::new(&t, region, &edges).unwrap();
    let mut per_face = std::collections::HashMap::new();
    for p in &table.pieces {
        *per_face.entry(p.face).or_insert(0.0) += p.area;
    }
    let mut checked = 0;
    for (k, f) in t.faces.iter().enumerate() {
        let far = t
            .face_vertices(k)
            .iter()
            .map(|v| {
                dot(
                    [v[0] - 1.0, v[1] - 1.0, v[2] - 1.0],
                    [v[0] - 1.0, v[1] - 1.0, v[2] - 1.0],
                )
                .sqrt()
            })
            .fold(0.0, f64::max);
        if far < 0.999 && !matches!(f.neighbor(), voronet::tessellate::Neighbor::Wall { .. }) {
            let a = per_face[&(k as u32)];
            assert!(
                (a - f.area).abs() < 1e-12 * f.area.max(1e-3),
                "{a} vs {}",
                f.area
            );
            checked += 1;
        }
    }
    assert!(checked > 300, "{checked}");
}

/// The paper's 2dFGRS simulation on a smaller network (20,000 seeds in the paper's box).
fn small_twodf(
    seed: u64,
    galaxies: usize,
) -> (Tessellation, twodf::TwoDfParams, twodf::TwoDfResult) {
    let (_, t) = network(20_000, seed);
    let mut p = twodf::TwoDfParams::paper(seed).unwrap();
    p.galaxies = galaxies;
    let r = twodf::simulate(&t, [0.0; 3], &p).unwrap();
    (t, p, r)
}

#[test]
fn twodf_nz_follows_the_law_and_the_band_count_the_formula() {
    let (_, p, r) = small_twodf(2, 30_000);
    assert_eq!(r.stats.n, 30_000);
    // KS distance against the law restricted to the shells that hold faces (on this small
    // network a few shells next to the observer hold none; their mass is exactly what the
    // result reports as dropped). Critical value at significance 1e-3: 1.949 / sqrt(n).
    let band = p.cosmo.band(p.catalog_mags.0, p.catalog_mags.1).unwrap();
    let below = |z: f64| band_counts_below(&p.lf, &p.cosmo, &band, z).unwrap();
    let mut zs: Vec<f64> = r.galaxies.iter().map(|g| g.z).collect();
    zs.sort_by(f64::total_cmp);
    let edges = voronet::surveys::z_edges(p.z_min, p.z_max, p.shells).unwrap();
    let mass = |k: usize| below(edges[k + 1]) - below(edges[k]);
    let total = below(p.z_max) - below(p.z_min);
    let dropped: f64 = r.shells_without_faces.iter().map(|&k| mass(k)).sum();
    assert!((dropped / total - r.law_mass_without_faces).abs() < 1e-9);
    // No galaxy in a dropped shell.
    for &k in &r.shells_without_faces {
        assert!(!zs.iter().any(|&z| z > edges[k] && z < edges[k + 1]));
    }
    let cdf = |z: f64| {
        let gone: f64 = r
            .shells_without_faces
            .iter()
            .filter(|&&k| edges[k + 1] <= z)
            .map(|&k| mass(k))
            .sum();
        (below(z) - below(p.z_min) - gone) / (total - dropped)
    };
    let n = zs.len() as f64;
    let mut dks = 0.0f64;
    for (i, &z) in zs.iter().enumerate() {
        let f = cdf(z);
        dks = dks
            .max((f - i as f64 / n).abs())
            .max((f - (i + 1) as f64 / n).abs());
    }
    assert!(dks < 1.949 / n.sqrt(), "KS D = {dks}");
    // The band count: binomial about the expectation from the drawn shell counts (4 sd).
    assert!(
        (r.band_galaxies as f64 - r.band_expected).abs() < 4.0 * r.band_sd,
        "{} vs {} +- {}",
        r.band_galaxies,
        r.band_expected,
        r.band_sd
    );
    // The expectation from the drawn shell counts and the paper's N_SC formula agree to the
    // multinomial fluctuation of the shell counts: sd = sqrt(N Var(q)) with q(z) the band's
    // share of N(z) (Var(q) < 0.003 here), about 0.9% of the expectation; 3% is > 3 sd.
    assert!((r.band_expected / r.band_expected_formula - 1.0).abs() < 0.03);
    // Table 4's paper simulation: z_ave 0.058 and z_pos-max 0.042 (their N(z) is the same law).
    assert!((r.stats.z_ave - 0.058).abs() < 0.002, "{}", r.stats.z_ave);
    // The fullest 0.002 bin moves with the faces of this one small network: over the
    // sampling seeds 1-10 on this network (same law, seed 2's network) it was 0.041 (4
    // times), 0.045 (2), 0.047 and 0.051 (3), about the law's 0.043 (measured 2026-12-15,
    // after the sampler's draw order changed, docs/surveys.md); 0.010 covers that spread.
    assert!(
        (r.stats.z_pos_max - 0.042).abs() < 0.010,
        "{}",
        r.stats.z_pos_max
    );
    // Redshift, position and magnitude are consistent: z = |x| / c, bJ inside the catalog range.
    for g in &r.galaxies {
        let rr = dot(g.pos, g.pos).sqrt();
        assert!((g.z * voronet::photometry::flux::C_KMS - rr).abs() < 1e-9 * rr);
        assert!(g.mag >= p.catalog_mags.0 && g.mag <= p.catalog_mags.1);
    }
}

#[test]
fn the_output_does_not_depend_on_the_thread_count() {
    let (_, t) = network(20_000, 5);
    let mut p = twodf::TwoDfParams::paper(5).unwrap();
    p.galaxies = 5000;
    p.thickness = Some(Thickness::new(300.0).unwrap());
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| twodf::simulate(&t, [0.0; 3], &p).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.galaxies, b.galaxies);
    assert_eq!(a.band, b.band);
    // A different seed gives a different catalog.
    let mut q = p.clone();
    q.seed = 6;
    let c = twodf::simulate(&t, [0.0; 3], &q).unwrap();
    assert_ne!(a.galaxies, c.galaxies);
}

#[test]
fn thick_faces_have_the_gaussian_profile() {
    // Offsets along the normal: mean 0 and standard deviation sigma (4 standard errors).
    let (_, t) = network(20_000, 7);
    let mut p = twodf::TwoDfParams::paper(7).unwrap();
    p.galaxies = 20_000;
    let sigma = 250.0;
    p.thickness = Some(Thickness::new(sigma).unwrap());
    let r = twodf::simulate(&t, [0.0; 3], &p).unwrap();
    let offs: Vec<f64> = r
        .galaxies
        .iter()
        .map(|g| {
            let k = g.face as usize;
            dot(t.face_normal(k), g.pos) - t.face_offset(k)
        })
        .collect();
    let n = offs.len() as f64;
    let mean = offs.iter().sum::<f64>() / n;
    let sd = (offs.iter().map(|o| (o - mean) * (o - mean)).sum::<f64>() / n).sqrt();
    assert!(mean.abs() < 4.0 * sigma / n.sqrt(), "{mean}");
    assert!((sd / sigma - 1.0).abs() < 4.0 / (2.0 * n).sqrt(), "{sd}");
    assert!(Thickness::new(0.0).is_err() && Thickness::new(f64::NAN).is_err());
    assert!((Thickness::new(2.0).unwrap().weight(2.0) - (-0.5f64).exp()).abs() < 1e-15);
}

#[test]
fn allsky_selection_reproduces_a_zone_of_avoidance() {
    // A synthetic all-sky catalog with no galaxy at |b| < 12 deg (two 6-deg strips empty):
    // the selection probability there is 0, so the simulation has none there either, while the
    // version without avoidance fills them.
    let (_, t) = network(20_000, 8);
    let mut zs = Vec::new();
    let mut bs = Vec::new();
    for i in 0..4000 {
        let u = (i as f64 + 0.5) / 4000.0;
        zs.push(0.02 + 0.03 * u);
        // Latitudes |b| in [12, 90), alternating hemispheres, isotropic in sin(b).
        let s = (12f64.to_radians().sin()
            + (1.0 - 12f64.to_radians().sin()) * ((i * 7919) % 4000) as f64 / 4000.0)
            .asin();
        bs.push(if i % 2 == 0 {
            s.to_degrees()
        } else {
            -s.to_degrees()
        });
    }
    let p = allsky::AllskyParams::paper(0.06, 3);
    let r = allsky::simulate(&t, [0.0; 3], &zs, &bs, &p).unwrap();
    assert_eq!(r.mix.len(), 4000);
    assert!(r.mix.iter().all(|g| g.lat.abs() >= 12.0 - 1e-9));
    let near: usize = r.noavoid.iter().filter(|g| g.lat.abs() < 12.0).count();
    // Expected N_i over the two strips: M dOmega; the realised count within 30%.
    let e: f64 = r.latitudes.n_i[13..17].iter().sum::<usize>() as f64;
    assert!((near as f64 / e - 1.0).abs() < 0.3, "{near} vs {e}");
    assert_eq!(r.noavoid.len(), r.latitudes.n_i.iter().sum::<usize>());
    // The radio sub-sample: binomial(N, 0.09), 4 sd.
    let n = r.noavoid.len() as f64;
    assert!((r.radio.len() as f64 - 0.09 * n).abs() < 4.0 * (n * 0.09 * 0.91).sqrt());
    // Its z distribution follows the catalog's: medians within 0.002.
    assert!((r.mix_stats.z_median - r.like.z_median).abs() < 0.002);
}

fn voronet() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_voronet"))
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("voronet-surveys-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn cli_bad_input_fails_cleanly_without_output() {
    let small = ["--seeds", "3000", "--quiet"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        // A band outside the catalog's flux limits.
        (
            vec!["simulate", "2dfgrs", "--band-min", "12", "--band-max", "15"],
            "band",
        ),
        // Slices beyond the network.
        (vec!["simulate", "2dfgrs", "--z-max", "0.5"], "--z-max 0.5"),
        // A z range with no faces (within 60 km/s of the observer).
        (
            vec![
                "simulate", "2dfgrs", "--z-min", "0.0001", "--z-max", "0.0002", "--shells", "2",
            ],
            "no face",
        ),
    ];
    for (args, needle) in cases {
        let out = tmpdir("bad");
        let o = voronet()
            .args(&args)
            .args(small)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} left {}", out.display());
    }
    // An all-sky --like file without redshifts.
    let dir = tmpdir("noz");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("noz.csv");
    std::fs::write(&f, "ra,dec\n10,20\n30,-40\n").unwrap();
    let out = dir.join("out");
    let o = voronet()
        .args(["simulate", "allsky", "--format", "csv", "--like"])
        .arg(&f)
        .args(small)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("noz.csv") && err.contains("redshift"), "{err}");
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn cli_writes_the_catalog_figures_and_table() {
    let out = tmpdir("ok");
    let o = voronet()
        .args([
            "simulate",
            "2dfgrs",
            "--seeds",
            "5000",
            "--galaxies",
            "3000",
            "--json",
            "--quiet",
            "--seed",
            "4",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in [
        "galaxies",
        "z_min",
        "z_pos_max",
        "z_ave",
        "z_max",
        "band_galaxies",
        "band_expected",
    ] {
        assert!(v[k].is_number(), "{k}");
    }
    assert_eq!(v["galaxies"], 3000);
    for f in [
        "catalog.csv",
        "catalog.fits",
        "table4.csv",
        "voro_2df_cones.png",
        "voro_2df_cones_sel.svg",
        "manifest.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // The catalog reads back with the same number of rows and the run's seed in its header.
    let text = std::fs::read_to_string(out.join("catalog.csv")).unwrap();
    assert!(text.contains("# seed: 4"));
    assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), 3001);
    // No staging directory left behind.
    assert!(
        std::fs::read_dir(&out).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with('.'))
    );
    std::fs::remove_dir_all(&out).unwrap();
}
