//! The Delaunay-dual engine against the clipping engine (the oracle): the same neighbour set
//! (faces by plane identity) for every cell, the same vertex and edge counts, volumes and face
//! areas within the sum of both engines' rigorous error bounds.

use super::*;
use crate::cell::volume_bound;
use crate::geometry::PlaneId;
use crate::tessellate::{Tessellation, compute_cell_bounded};
use proptest::prelude::*;

/// The chunk sizes the tests run: the engine's, and small chunks (about 60 seeds: most cells
/// near a chunk's inner side, many searched) so that every set is cut into several chunks.
const TARGETS: [f64; 2] = [CHUNK_SEEDS, 60.0];

/// Compares every cell, for each chunk size of [`TARGETS`]; returns the counts (of the engine's
/// chunk size) and the largest volume and area differences as fractions of their bounds.
fn compare(domain: &Domain, seeds: &[[f64; 3]]) -> (DualCounts, f64, f64) {
    let mut out = None;
    for t in TARGETS {
        let r = compare_in(domain, seeds, t);
        small_chunks_have_halos(seeds.len(), t, &r.0);
        out.get_or_insert(r);
    }
    out.unwrap()
}

fn compare_in(domain: &Domain, seeds: &[[f64; 3]], target: f64) -> (DualCounts, f64, f64) {
    let grid = domain.validated_grid(seeds).unwrap();
    let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
    let mut total = crate::numeric::exact_sum::ExactSum::default();
    let counts = for_each_cell(domain, seeds, target, true, |i, p, b, _, kind| {
        let b = b.expect("bounded");
        let (q, qb) = compute_cell_bounded(domain, seeds, &grid, i);
        let ids = |p: &Polyhedron| {
            let mut v: Vec<PlaneId> = p.faces.iter().map(|f| f.id).collect();
            v.sort();
            v
        };
        assert_eq!(ids(p), ids(&q), "cell {i} ({kind:?}): neighbours");
        assert_eq!(
            p.vertices.len(),
            q.vertices.len(),
            "cell {i} ({kind:?}): vertices"
        );
        assert_eq!(p.edges, q.edges, "cell {i} ({kind:?}): edges");
        assert_eq!(p.euler(), 2, "cell {i}");
        let vb = volume_bound(p, &b.vertex) + volume_bound(&q, &qb.vertex);
        let dv = (p.volume - q.volume).abs();
        assert!(
            dv <= vb,
            "cell {i} ({kind:?}): volume {} vs {} (bound {vb})",
            p.volume,
            q.volume
        );
        worst_v = worst_v.max(dv / vb);
        for (k, f) in p.faces.iter().enumerate() {
            let kq = q.faces.iter().position(|g| g.id == f.id).unwrap();
            let ab = b.area[k] + qb.area[kq];
            let da = (f.area - q.faces[kq].area).abs();
            assert!(
                da <= ab,
                "cell {i} face {:?}: area {} vs {} (bound {ab})",
                f.id,
                f.area,
                q.faces[kq].area
            );
            worst_a = worst_a.max(da / ab);
        }
        total.add(p.volume).unwrap();
    })
    .unwrap();
    // the cells tile the box: the exact sum of the volumes is the box volume within the sum of
    // the cells' volume bounds, which the per-cell checks make at most ~1e-12 relative here
    let tv = total.value();
    assert!(
        (tv / domain.volume() - 1.0).abs() < 1e-12,
        "total volume {tv}"
    );
    (counts, worst_v, worst_a)
}

#[test]
fn poisson_sets_match_the_clipping_engine() {
    for (n, lo, side, periodic, seed) in [
        (2000usize, [0.0; 3], [1.0; 3], false, 1u64),
        (2000, [0.0; 3], [1.0; 3], true, 2),
        (1500, [-2.0, 1.0, 0.5], [3.0, 4.0, 2.5], false, 3),
        (1500, [-2.0, 1.0, 0.5], [3.0, 4.0, 2.5], true, 4),
        (
            800,
            [1000.3; 3],
            [1000.3 + 0.3, 1000.3 + 0.7, 1000.3 + 0.45],
            true,
            5,
        ),
        (800, [1e-6; 3], [1.3e-6; 3], false, 6),
    ] {
        let hi = [0, 1, 2].map(|c| {
            if lo[c] < side[c] {
                side[c]
            } else {
                lo[c] + side[c]
            }
        });
        let d = Domain::new(lo, hi, periodic).unwrap();
        let seeds = crate::seeds::poisson(n, &d, seed);
        let (c, wv, wa) = compare(&d, &seeds);
        assert_eq!(c.dual + c.clipped + c.searched, n);
        // the dual path is the common one: most cells away from walls and the margin
        assert!(c.dual > n / 3, "{c:?}");
        eprintln!("n {n} periodic {periodic}: {c:?}, worst volume {wv:.3}, area {wa:.3} of bound");
    }
}

#[test]
fn lattices_and_cospherical_sets_fall_back_with_the_oracle_topology() {
    use crate::seeds::{Lattice, lattice};
    // (kind, cells per side, side, periodic, dual cells expected): cubic lattices are product
    // lattices, so every cube's 8 corners are exactly co-spherical whatever the spacing (no
    // cell from the dual); FCC of dyadic spacing is exactly co-spherical (the rhombic
    // dodecahedra's 6-cell vertices: none from the dual); BCC's truncated octahedra are simple
    // (every vertex of degree 4: every cell from the dual, periodic); FCC of spacing 0.7/3 is
    // only near-degenerate (docs/exactness.md): any split, the same topology as the oracle
    for (kind, m, side, periodic, want) in [
        (Lattice::Cubic, 6, 1.0, false, Some(0)),
        (Lattice::Cubic, 5, 0.3, true, Some(0)),
        (Lattice::Bcc, 4, 1.0, true, Some(128)),
        (Lattice::Fcc, 4, 2.0, true, Some(0)),
        (Lattice::Fcc, 3, 0.7, false, None),
    ] {
        let d = Domain::cube(side, periodic).unwrap();
        let seeds = lattice(kind, m, side);
        let (c, _, _) = compare(&d, &seeds);
        if let Some(w) = want {
            assert_eq!(c.dual, w, "{kind:?}: {c:?}");
        }
    }
    // a centre seed with the 8 cube corners and 6 face centres around it (co-spherical)
    let mut seeds = vec![[0.5, 0.5, 0.5]];
    for x in [0.25, 0.75] {
        for y in [0.25, 0.75] {
            for z in [0.25, 0.75] {
                seeds.push([x, y, z]);
            }
        }
    }
    let d = Domain::cube(1.0, false).unwrap();
    compare(&d, &seeds);
    let d = Domain::cube(1.0, true).unwrap();
    compare(&d, &seeds);
}

#[test]
fn tiny_sets_match() {
    for n in 1..6 {
        for periodic in [false, true] {
            let d = Domain::new([0.1; 3], [0.4, 0.5, 0.6], periodic).unwrap();
            let seeds = crate::seeds::poisson(n, &d, 11 + n as u64);
            compare(&d, &seeds);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn random_small_sets_match(
        n in 1usize..60,
        seed in 0u64..1_000_000,
        periodic in any::<bool>(),
        scale in prop::sample::select(vec![1e-6, 0.3, 1.0, 7.7, 1e9]),
        off in -1000.0f64..1000.0,
        round in any::<bool>(),
    ) {
        let lo = [off * scale; 3];
        let hi = [lo[0] + scale, lo[1] + 0.7 * scale, lo[2] + 1.3 * scale];
        let d = Domain::new(lo, hi, periodic).unwrap();
        let mut seeds = crate::seeds::poisson(n, &d, seed);
        if round {
            // snap to a coarse grid of the box: many exactly co-spherical quadruples
            for p in &mut seeds {
                for c in 0..3 {
                    let t = ((p[c] - lo[c]) / (hi[c] - lo[c]) * 4.0).floor() / 4.0;
                    p[c] = lo[c] + t * (hi[c] - lo[c]);
                }
            }
            seeds.sort_by(|a, b| a.partial_cmp(b).unwrap());
            seeds.dedup();
        }
        if d.validate(&seeds).is_ok() {
            compare(&d, &seeds);
        }
    }
}

/// The summary matches the clipping engine's: same cells, same faces count, volumes within
/// the bounds (the exact sums of both are compared at 1e-12 relative, far above the per-cell
/// bounds of about 1e-15 of a volume times 2000 cells).
#[test]
fn summary_matches_the_clipping_engine() {
    for periodic in [false, true] {
        let d = Domain::new([0.5, -1.0, 2.0], [1.8, 0.1, 3.3], periodic).unwrap();
        let seeds = crate::seeds::poisson(3000, &d, 21);
        let a = crate::tessellate::summary_only(&d, &seeds, &Options::default()).unwrap();
        let (b, c) = delaunay_summary(&d, &seeds, &Options::default()).unwrap();
        assert!(c.dual > 1000, "{c:?}");
        assert_eq!(a.cells, b.cells);
        assert_eq!(a.mean_faces, b.mean_faces);
        assert_eq!(a.var_faces, b.var_faces);
        assert_eq!(a.mean_vertices, b.mean_vertices);
        assert!((a.total_volume / b.total_volume - 1.0).abs() < 1e-12);
        assert!((a.var_norm_volume / b.var_norm_volume - 1.0).abs() < 1e-10);
        assert!((a.mean_area / b.mean_area - 1.0).abs() < 1e-12);
        let (cells, s, _) = delaunay_cell_statistics(&d, &seeds, &Options::default()).unwrap();
        assert_eq!(s, b);
        assert_eq!(cells.len(), 3000);
        assert!(cells.iter().enumerate().all(|(i, c)| c.id as usize == i));
    }
}

/// The planes of cell `i`'s faces as seen from `i`, in the order of its references.
fn seen(t: &Tessellation, i: usize) -> Vec<(PlaneId, bool)> {
    t.cell_faces(i)
        .iter()
        .map(|r| {
            let f = &t.faces[r.face as usize];
            let id = if r.reversed {
                let s = f.shift;
                PlaneId::Bisector {
                    j: f.owner,
                    shift: [-s[0], -s[1], -s[2]],
                }
            } else {
                f.plane_id()
            };
            (id, r.reversed)
        })
        .collect()
}

/// [`compare_full_in`] for each chunk size of [`TARGETS`].
fn compare_full(domain: &Domain, seeds: &[[f64; 3]]) -> DualCounts {
    let mut out = None;
    for t in TARGETS {
        let c = compare_full_in(domain, seeds, t);
        small_chunks_have_halos(seeds.len(), t, &c);
        out.get_or_insert(c);
    }
    out.unwrap()
}

/// With small chunks, a set of 500 seeds or more is cut into several chunks: their halos
/// make at least 1.5 triangulated points per seed (a chunk of about 60 seeds has a halo of
/// 1.5 spacings on each inner side).
fn small_chunks_have_halos(n: usize, target: f64, c: &DualCounts) {
    if target < CHUNK_SEEDS && n >= 500 {
        assert!(2 * c.delaunay.points >= 3 * n, "{n} seeds: {c:?}");
    }
}

/// The dual full mode against the clipping engine's: the same faces by plane identity (the
/// dual stores them chunk by chunk, the clipping engine in its grid-order chunks, so face ids
/// differ; each face is found by its owner and plane): owner, neighbour and shift of every
/// face, every cell's references (the same planes in the same key order, the same
/// orientation), face, vertex and edge counts equal; volumes, face areas and polygon
/// vertices within the sum of both engines' rigorous bounds; and the stored faces and records
/// equal the dual's own cells (computed one by one) bit for bit.
fn compare_full_in(domain: &Domain, seeds: &[[f64; 3]], target: f64) -> DualCounts {
    use std::collections::HashMap;
    let o = Options::default();
    let a = Tessellation::new(domain, seeds, &o).unwrap();
    let (b, counts) = tessellation_in(domain, seeds, &o, target).unwrap();
    let grid = domain.validated_grid(seeds).unwrap();
    let n = seeds.len();
    // per cell: the sum of both volume bounds; per (cell, face plane): the sum of both area
    // bounds and both polygons (global coordinates) with their vertex bounds
    let mut vbound = vec![0.0; n];
    type Poly = Vec<([f64; 3], f64)>;
    let mut faces: HashMap<(usize, PlaneId), (f64, Poly, Poly)> = HashMap::new();
    let global = |i: usize, p: &Polyhedron, k: usize, e: &[f64]| -> Poly {
        p.polygon(k)
            .iter()
            .map(|&v| {
                let x = p.vertices[v as usize];
                let g: [f64; 3] = std::array::from_fn(|c| seeds[i][c] + x[c]);
                // the local bound plus the rounding of the move to global coordinates, at
                // most u |s + x| per coordinate (bounded by 2u |g|)
                let l1: f64 = g.iter().map(|c| c.abs()).sum();
                (g, e[v as usize] + f64::EPSILON * l1)
            })
            .collect()
    };
    let c1 = for_each_cell(domain, seeds, target, true, |i, p, pb, _, kind| {
        let pb = pb.expect("bounded");
        let (q, qb) = compute_cell_bounded(domain, seeds, &grid, i);
        vbound[i] = volume_bound(p, &pb.vertex) + volume_bound(&q, &qb.vertex);
        let r = &b.cells[i];
        assert_eq!(
            r.volume.to_bits(),
            p.volume.to_bits(),
            "cell {i} ({kind:?})"
        );
        assert_eq!(r.area.to_bits(), p.area.to_bits(), "cell {i} ({kind:?})");
        for (k, f) in p.faces.iter().enumerate() {
            let kq = q.faces.iter().position(|g| g.id == f.id).unwrap();
            faces.insert(
                (i, f.id),
                (
                    pb.area[k] + qb.area[kq],
                    global(i, p, k, &pb.vertex),
                    global(i, &q, kq, &qb.vertex),
                ),
            );
        }
    })
    .unwrap();
    assert_eq!(
        c1, counts,
        "the parallel run computes the cells the same way"
    );
    assert_eq!(a.cells.len(), n);
    assert_eq!(b.cells.len(), n);
    for i in 0..n {
        let (x, y) = (&a.cells[i], &b.cells[i]);
        assert_eq!(
            (x.id, x.faces, x.vertices, x.edges),
            (y.id, y.faces, y.vertices, y.edges),
            "cell {i}"
        );
        assert!(
            (x.volume - y.volume).abs() <= vbound[i],
            "cell {i}: volume {} vs {} (bound {})",
            x.volume,
            y.volume,
            vbound[i]
        );
        assert_eq!(seen(&a, i), seen(&b, i), "cell {i}: references");
    }
    assert_eq!(a.faces.len(), b.faces.len());
    let by_plane: HashMap<(u32, PlaneId), usize> = (0..a.faces.len())
        .map(|k| ((a.faces[k].owner, a.faces[k].plane_id()), k))
        .collect();
    for k in 0..b.faces.len() {
        let fb = &b.faces[k];
        let ka = by_plane[&(fb.owner, fb.plane_id())];
        let fa = &a.faces[ka];
        assert_eq!(
            (fa.owner, fa.neighbor(), fa.shift),
            (fb.owner, fb.neighbor(), fb.shift),
            "face {k}"
        );
        let (ab, pp, qp) = &faces[&(fb.owner as usize, fb.plane_id())];
        assert!(
            (fa.area - fb.area).abs() <= *ab,
            "face {k}: area {} vs {} (bound {ab})",
            fa.area,
            fb.area
        );
        // the stored polygons are the engines' own, bit for bit
        let (sa, sb) = (a.face_vertices(ka).to_vec(), b.face_vertices(k).to_vec());
        assert_eq!(sb, pp.iter().map(|v| v.0).collect::<Vec<_>>(), "face {k}");
        assert_eq!(sa, qp.iter().map(|v| v.0).collect::<Vec<_>>(), "face {k}");
        assert_eq!(
            b.face_normal(k),
            a.face_normal(ka),
            "face {k}: the same plane"
        );
        // the same polygon up to the starting vertex, vertex by vertex within both bounds
        let m = pp.len();
        assert_eq!(m, qp.len(), "face {k}");
        let l1 = |x: [f64; 3], y: [f64; 3]| (0..3).map(|c| (x[c] - y[c]).abs()).sum::<f64>();
        assert!(
            (0..m).any(|r| (0..m).all(|t| {
                let (x, y) = (pp[t], qp[(t + r) % m]);
                l1(x.0, y.0) <= x.1 + y.1
            })),
            "face {k}: polygons {pp:?} vs {qp:?}"
        );
    }
    let (sa, sb) = (a.summary(), b.summary());
    assert_eq!(
        (sa.cells, sa.mean_faces, sa.var_faces, sa.mean_vertices),
        (sb.cells, sb.mean_faces, sb.var_faces, sb.mean_vertices)
    );
    // tiled: the exact total volume is the box's within the sum of the cells' bounds
    let tv: f64 = vbound.iter().sum();
    assert!(
        (sb.total_volume - domain.volume()).abs() <= tv + 4.0 * f64::EPSILON * domain.volume(),
        "total {} of {}",
        sb.total_volume,
        domain.volume()
    );
    counts
}

#[test]
fn full_mode_matches_the_clipping_engine() {
    use crate::seeds::{Lattice, lattice};
    // walled and periodic, non-dyadic sides, offset origins
    for (n, lo, hi, periodic, seed) in [
        (1200usize, [0.0; 3], [1.0; 3], false, 31u64),
        (1200, [0.0; 3], [1.0; 3], true, 32),
        (900, [-2.0, 1.0, 0.5], [1.0, 5.0, 3.0], false, 33),
        (900, [-2.0, 1.0, 0.5], [1.0, 5.0, 3.0], true, 34),
        (600, [1000.3; 3], [1000.6, 1001.0, 1000.75], true, 35),
        (600, [1e-6; 3], [1.3e-6; 3], false, 36),
    ] {
        let d = Domain::new(lo, hi, periodic).unwrap();
        let seeds = crate::seeds::poisson(n, &d, seed);
        let c = compare_full(&d, &seeds);
        assert_eq!(c.dual + c.clipped + c.searched, n);
        assert!(c.dual > n / 3, "{c:?}");
    }
    // lattices (co-spherical: clipped from their Delaunay neighbours; BCC from the dual)
    for (kind, m, side, periodic) in [
        (Lattice::Cubic, 5, 0.3, true),
        (Lattice::Cubic, 4, 0.3, false),
        (Lattice::Bcc, 3, 0.7, true),
        (Lattice::Fcc, 3, 0.7, false),
    ] {
        let d = Domain::cube(side, periodic).unwrap();
        compare_full(&d, &lattice(kind, m, side));
    }
    // 1-5 seeds
    for n in 1..6 {
        for periodic in [false, true] {
            let d = Domain::new([0.1; 3], [0.4, 0.5, 0.6], periodic).unwrap();
            compare_full(&d, &crate::seeds::poisson(n, &d, 40 + n as u64));
        }
    }
}

/// Every output of the dual engine is the same for 1, 2 and 3 threads, bit for bit: the full
/// tessellation (its whole `Debug` form: every float printed round-trip, so equal strings are
/// equal bits), the streaming records and summary, and the counts; for Poisson sets (offset
/// box of non-dyadic sides), a lattice, a clustered set and 1-5 seeds, walled and periodic,
/// with the engine's chunks and with small ones (many chunks).
#[test]
fn any_thread_count_gives_the_same_bits() {
    use crate::seeds::{Lattice, lattice};
    for periodic in [false, true] {
        let d = Domain::new([0.5, -1.0, 2.0], [1.8, 0.1, 3.3], periodic).unwrap();
        let poisson = crate::seeds::poisson(5000, &d, 51);
        // clustered: 40 tight clumps of 25 seeds in the same box
        let centres = crate::seeds::poisson(40, &d, 52);
        let jitter = crate::seeds::poisson(1000, &d, 53);
        let clustered: Vec<[f64; 3]> = jitter
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let c = centres[k % 40];
                std::array::from_fn(|q| {
                    let t = c[q] + 0.05 * (p[q] - d.lo[q]) / (d.hi[q] - d.lo[q]);
                    if t < d.hi[q] { t } else { c[q] }
                })
            })
            .collect();
        let cube = Domain::cube(0.3, periodic).unwrap();
        let mut cases = vec![
            (d, poisson, CHUNK_SEEDS),
            (d, poisson_again(&d), 300.0),
            (d, clustered, 100.0),
            (cube, lattice(Lattice::Cubic, 6, 0.3), 40.0),
        ];
        for n in 1..6 {
            let t = Domain::new([0.1; 3], [0.4, 0.5, 0.6], periodic).unwrap();
            cases.push((t, crate::seeds::poisson(n, &t, 54 + n as u64), 1.0));
        }
        for (d, seeds, target) in &cases {
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                pool.install(|| {
                    let o = Options::default();
                    let (t, c) = tessellation_in(d, seeds, &o, *target).unwrap();
                    let (cells, s, c2) = statistics_in(d, seeds, &o, *target).unwrap();
                    let (s2, c3) = summary_in(d, seeds, &o, *target).unwrap();
                    assert_eq!((c, c), (c2, c3));
                    assert_eq!(format!("{s:?}"), format!("{s2:?}"));
                    assert_eq!(format!("{:?}", t.cells), format!("{cells:?}"));
                    (format!("{t:?}"), format!("{s:?}"), c)
                })
            };
            let one = run(1);
            if seeds.len() == 5000 {
                assert!(one.2.dual > 2500, "{:?}", one.2);
            }
            let n = seeds.len();
            assert_eq!(one, run(2), "periodic {periodic}, {n} seeds: 2 threads");
            assert_eq!(one, run(3), "periodic {periodic}, {n} seeds: 3 threads");
        }
    }
}

/// 5000 Poisson seeds of another draw (for the small-chunk case).
fn poisson_again(d: &Domain) -> Vec<[f64; 3]> {
    crate::seeds::poisson(5000, d, 55)
}

/// `Options::engine` routes the three entry points of the clipping engine to the dual.
#[test]
fn the_engine_option_selects_the_dual() {
    let d = Domain::cube(0.3, true).unwrap();
    let seeds = crate::seeds::poisson(800, &d, 61);
    let o = Options {
        engine: crate::tessellate::Engine::Delaunay,
        ..Default::default()
    };
    let (t, _) = delaunay_tessellation(&d, &seeds, &Options::default()).unwrap();
    let t2 = Tessellation::new(&d, &seeds, &o).unwrap();
    assert_eq!(format!("{t:?}"), format!("{t2:?}"));
    let (cells, s, _) = delaunay_cell_statistics(&d, &seeds, &Options::default()).unwrap();
    let (cells2, s2) = crate::tessellate::cell_statistics(&d, &seeds, &o).unwrap();
    assert_eq!(format!("{cells:?} {s:?}"), format!("{cells2:?} {s2:?}"));
    let s3 = crate::tessellate::summary_only(&d, &seeds, &o).unwrap();
    assert_eq!(format!("{s:?}"), format!("{s3:?}"));
    // the dual cells make no clip: mean_clips is below the clipping engine's
    let sc = crate::tessellate::summary_only(&d, &seeds, &Options::default()).unwrap();
    assert!(
        s3.mean_clips < sc.mean_clips / 2.0,
        "{} vs {}",
        s3.mean_clips,
        sc.mean_clips
    );
}
