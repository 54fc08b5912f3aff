//! The Delaunay-dual engine against the clipping engine (the oracle): the same neighbour set
//! (faces by plane identity) for every cell, the same vertex and edge counts, volumes and face
//! areas within the sum of both engines' rigorous error bounds.

use super::*;
use crate::cell::volume_bound;
use crate::geometry::PlaneId;
use crate::tessellate::compute_cell_bounded;
use proptest::prelude::*;

/// Compares every cell; returns the counts and the largest volume and area differences as
/// fractions of their bounds.
fn compare(domain: &Domain, seeds: &[[f64; 3]]) -> (DualCounts, f64, f64) {
    let grid = domain.validated_grid(seeds).unwrap();
    let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
    let mut total = crate::numeric::exact_sum::ExactSum::default();
    let counts = for_each_cell(domain, seeds, true, |i, p, b, _, kind| {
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
