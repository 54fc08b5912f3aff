//! The exact engine: invariants, oracle, degenerate inputs, thread-count invariance.

mod common;
use common::*;
use voronet::seeds::{Lattice, lattice, poisson};
use voronet::tessellate::{self, Domain, Options, Tessellation};

#[test]
fn poisson_walled_invariants() {
    let d = Domain::cube(1.0, false).unwrap();
    let s = poisson(3000, &d, 7);
    let t = build(&d, &s);
    check_invariants(&t, &s);
    check_faces_both_sides(&t, &s);
    check_probes(&t, &s, 300, 11);
}

#[test]
fn poisson_periodic_invariants() {
    let d = Domain::new([-2.0, 1.0, 0.5], [3.0, 4.0, 2.5], true).unwrap();
    let s = poisson(2000, &d, 8);
    let t = build(&d, &s);
    check_invariants(&t, &s);
    check_faces_both_sides(&t, &s);
    check_probes(&t, &s, 300, 12);
}

#[test]
fn oracle_agrees_cell_by_cell() {
    for periodic in [false, true] {
        let d = Domain::cube(2.0, periodic).unwrap();
        let s = poisson(80, &d, 3);
        let t = build(&d, &s);
        for i in 0..s.len() {
            let o = oracle_cell(&d, &s, i);
            let c = &t.cells[i];
            assert!(
                (o.volume - c.volume).abs() < 1e-12 * c.volume,
                "cell {i}: {} vs {}",
                o.volume,
                c.volume
            );
            assert_eq!(o.faces.len() as u32, c.faces, "cell {i} face count");
            assert_eq!(o.vertices.len() as u32, c.vertices, "cell {i} vertex count");
            // Same set of neighbours (exact identities).
            let mut a: Vec<_> = o.faces.iter().map(|f| f.id).collect();
            let p = tessellate::compute_cell(&d, &s, &tessellate::grid::Grid::new(&d, &s), i);
            let mut b: Vec<_> = p.faces.iter().map(|f| f.id).collect();
            a.sort();
            b.sort();
            assert_eq!(a, b, "cell {i} neighbours (periodic {periodic})");
        }
    }
}

#[test]
fn cubic_lattice_cells_are_cubes() {
    for periodic in [false, true] {
        let d = Domain::cube(1.0, periodic).unwrap();
        let s = lattice(Lattice::Cubic, 10, 1.0);
        let t = build(&d, &s);
        check_invariants(&t, &s);
        for c in &t.cells {
            assert_eq!(c.faces, 6, "cell {} (periodic {periodic})", c.id);
            assert_eq!(c.vertices, 8);
            assert!(
                (c.volume - 1e-3).abs() < 1e-12 * 1e-3,
                "cell {} volume {}",
                c.id,
                c.volume
            );
        }
    }
}

#[test]
fn bcc_lattice_cells_are_truncated_octahedra() {
    // BCC with lattice constant a: Voronoi cell is a truncated octahedron with 8 hexagons and
    // 6 squares, 24 vertices, 36 edges, volume a^3/2, area (6 + 12 sqrt 3) (a / (2 sqrt 2))^2.
    let n = 4;
    let d = Domain::cube(1.0, true).unwrap();
    let s = lattice(Lattice::Bcc, n, 1.0);
    let t = build(&d, &s);
    check_invariants(&t, &s);
    let a = 1.0 / n as f64;
    let edge = a / (2.0 * 2f64.sqrt());
    let area = (6.0 + 12.0 * 3f64.sqrt()) * edge * edge;
    for c in &t.cells {
        assert_eq!(
            (c.faces, c.vertices, c.edges),
            (14, 24, 36),
            "cell {}",
            c.id
        );
        assert!((c.volume - a * a * a / 2.0).abs() < 1e-12 * c.volume);
        assert!(
            (c.area - area).abs() < 1e-12 * area,
            "area {} vs {}",
            c.area,
            area
        );
        let mut sizes: Vec<usize> = t
            .cell_faces(c.id as usize)
            .iter()
            .map(|r| t.face_vertices(r.face as usize).len())
            .collect();
        sizes.sort();
        assert_eq!(sizes, [4, 4, 4, 4, 4, 4, 6, 6, 6, 6, 6, 6, 6, 6]);
    }
}

#[test]
fn fcc_lattice_cells_are_rhombic_dodecahedra() {
    // FCC: rhombic dodecahedron, 12 rhombi, 14 vertices (6 of degree 4: degenerate points where
    // six seeds are equidistant), 24 edges, volume a^3/4.
    let n = 3;
    let d = Domain::cube(1.5, true).unwrap();
    let s = lattice(Lattice::Fcc, n, 1.5);
    let t = build(&d, &s);
    check_invariants(&t, &s);
    check_faces_both_sides(&t, &s);
    let a = 0.5;
    for c in &t.cells {
        assert_eq!(
            (c.faces, c.vertices, c.edges),
            (12, 14, 24),
            "cell {}",
            c.id
        );
        assert!((c.volume - a * a * a / 4.0).abs() < 1e-12 * c.volume);
        for r in t.cell_faces(c.id as usize) {
            assert_eq!(t.face_vertices(r.face as usize).len(), 4);
        }
    }
}

#[test]
fn seeds_on_walls_and_corners() {
    let d = Domain::cube(1.0, false).unwrap();
    let mut s = vec![
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 1.0],
        [1.0, 0.0, 0.0],
        [0.0, 0.5, 0.5],
        [0.5, 0.5, 1.0],
        [0.5, 0.0, 0.5],
    ];
    s.extend(poisson(200, &d, 5));
    let t = build(&d, &s);
    check_invariants(&t, &s);
    check_faces_both_sides(&t, &s);
    check_probes(&t, &s, 200, 3);
}

#[test]
fn one_two_and_four_seeds() {
    for periodic in [false, true] {
        let d = Domain::cube(1.0, periodic).unwrap();
        // one seed: the whole box, 6 faces
        let t = build(&d, &[[0.3, 0.6, 0.2]]);
        check_invariants(&t, &[[0.3, 0.6, 0.2]]);
        assert_eq!(t.cells[0].faces, 6);
        assert!((t.cells[0].volume - 1.0).abs() < 1e-15);
        // two seeds split along x: each half (periodic: two bisectors, each cell a slab)
        let s2 = [[0.25, 0.5, 0.5], [0.75, 0.5, 0.5]];
        let t = build(&d, &s2);
        check_invariants(&t, &s2);
        for c in &t.cells {
            assert!((c.volume - 0.5).abs() < 1e-15, "{}", c.volume);
            assert_eq!(c.faces, 6);
        }
        // four seeds on a regular tetrahedron's vertices (dyadic, so exactly symmetric: the
        // Voronoi vertices fall exactly on box corners, each shared by six planes)
        let s4 = [
            [0.25, 0.25, 0.25],
            [0.75, 0.75, 0.25],
            [0.75, 0.25, 0.75],
            [0.25, 0.75, 0.75],
        ];
        let t = build(&d, &s4);
        check_invariants(&t, &s4);
        check_probes(&t, &s4, 200, 9);
        for c in &t.cells {
            assert!(
                (c.volume - 0.25).abs() < 1e-14,
                "symmetric cells have equal volume: {}",
                c.volume
            );
        }
    }
}

#[test]
fn cospherical_sets() {
    // 8 cube corners around a centre seed (all 8 co-spherical): the centre cell is the
    // octahedron |x|+|y|+|z| <= 3/2 * a with degenerate 4-face vertices; plus the 6 face
    // centres at distance 1 (co-spherical with each other) which truncate it to a cube-octahedron
    // mix. Volumes must add up and the degenerate vertices merge.
    let d = Domain::cube(4.0, false).unwrap();
    let mut s = vec![[2.0, 2.0, 2.0]];
    for k in 0..8 {
        s.push([
            if k & 1 == 0 { 1.0 } else { 3.0 },
            if k & 2 == 0 { 1.0 } else { 3.0 },
            if k & 4 == 0 { 1.0 } else { 3.0 },
        ]);
    }
    let t = build(&d, &s);
    check_invariants(&t, &s);
    check_faces_both_sides(&t, &s);
    assert_eq!(t.cells[0].faces, 8);
    assert_eq!(t.cells[0].vertices, 6);
    assert!((t.cells[0].volume - 4.0 / 3.0 * 1.5f64.powi(3)).abs() < 1e-13);
    // Points on a sphere (co-spherical) plus the centre.
    let mut s = vec![[2.0, 2.0, 2.0]];
    for k in 0..40 {
        let phi = std::f64::consts::PI * (3.0 - 5f64.sqrt()) * k as f64;
        let z = 1.0 - 2.0 * (k as f64 + 0.5) / 40.0;
        let r = (1.0 - z * z).sqrt();
        s.push([2.0 + r * phi.cos(), 2.0 + r * phi.sin(), 2.0 + z]);
    }
    let t = build(&d, &s);
    check_invariants(&t, &s);
    check_faces_both_sides(&t, &s);
}

#[test]
fn duplicate_seeds_are_rejected_naming_both() {
    let d = Domain::cube(1.0, false).unwrap();
    let s = [[0.1, 0.2, 0.3], [0.5, 0.5, 0.5], [0.1, 0.2, 0.3]];
    let e = Tessellation::new(&d, &s, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("duplicate seeds 0 and 2"), "{e}");
}

#[test]
fn duplicates_are_found_in_crowded_blocks_and_with_signed_zeros() {
    // The duplicate check sorts each grid block: 2,000 seeds crowded into a corner share few
    // blocks; the duplicate with the smallest index (10, repeated at 2,001) is the one named.
    let d = Domain::cube(1.0, false).unwrap();
    let mut s: Vec<[f64; 3]> = poisson(2000, &d, 5)
        .into_iter()
        .map(|p| [p[0] * 1e-3, p[1] * 1e-3, p[2] * 1e-3])
        .collect();
    s.push(s[500]);
    s.push(s[10]);
    let e = Tessellation::new(&d, &s, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("duplicate seeds 10 and 2001"), "{e}");
    // -0.0 and +0.0 are the same point; a seed between them in a signed order (x = -0.0,
    // larger y) must not hide the pair (a sort by total_cmp alone would).
    let d = Domain::new([-1.0; 3], [1.0; 3], false).unwrap();
    let s = [[0.0, 0.0, 0.0], [-0.0, 0.5, 0.0], [-0.0, 0.0, 0.0]];
    let e = Tessellation::new(&d, &s, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("duplicate seeds 0 and 2"), "{e}");
}

#[test]
fn face_store_indexes_like_a_vector() {
    // Faces live in per-chunk parts: indexing, iteration, the parallel iterator and the
    // references of every cell must all agree on the global face ids.
    use rayon::prelude::*;
    let d = Domain::cube(1.0, true).unwrap();
    let s = poisson(3000, &d, 7);
    let t = build(&d, &s);
    let n = t.faces.len();
    assert!(n > 3000 * 7, "{n} faces");
    assert_eq!(t.faces.iter().count(), n);
    assert!(t.faces.get(n).is_none());
    for (k, f) in t.faces.iter().enumerate() {
        assert!(std::ptr::eq(f, &t.faces[k]), "face {k}");
    }
    let par: Vec<usize> = t
        .faces
        .par_iter()
        .enumerate()
        .map(|(k, f)| {
            assert!(std::ptr::eq(f, &t.faces[k]));
            k
        })
        .collect();
    assert_eq!(par, (0..n).collect::<Vec<_>>());
    // every face is referenced exactly once as owner and, unless a wall, once reversed
    let mut seen = vec![(0u32, 0u32); n];
    for i in 0..s.len() {
        for r in t.cell_faces(i) {
            let e = &mut seen[r.face as usize];
            if r.reversed {
                e.1 += 1
            } else {
                e.0 += 1
            }
            if !r.reversed {
                assert_eq!(t.faces[r.face as usize].owner as usize, i);
            }
        }
    }
    for (k, f) in t.faces.iter().enumerate() {
        let walls = matches!(f.neighbor(), voronet::tessellate::Neighbor::Wall { .. });
        assert_eq!(seen[k], (1, if walls { 0 } else { 1 }), "face {k}");
        assert!(t.face_vertices(k).len() >= 3);
    }
}

#[test]
fn bad_seeds_are_rejected() {
    let d = Domain::cube(1.0, false).unwrap();
    let e = Tessellation::new(&d, &[[0.1, f64::NAN, 0.3]], &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("seed 0") && e.contains("NaN"), "{e}");
    let e = Tessellation::new(&d, &[[0.1, 0.2, 1.5]], &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("seed 0") && e.contains("1.5"), "{e}");
    let p = Domain::cube(1.0, true).unwrap();
    let e = Tessellation::new(&p, &[[1.0, 0.2, 0.5]], &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("half-open"), "{e}");
    assert!(Tessellation::new(&d, &[], &Options::default()).is_err());
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let d = Domain::cube(1.0, true).unwrap();
    let s = poisson(5000, &d, 99);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| Tessellation::new(&d, &s, &Options::default()).unwrap())
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.cells, b.cells, "cell records bit-identical");
    assert_eq!(a.faces, b.faces, "faces bit-identical");
    assert_eq!(a.summary(), b.summary());
    let (_, s1) = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| tessellate::cell_statistics(&d, &s, &Options::default()).unwrap());
    assert_eq!(s1, a.summary(), "streaming mode gives the same statistics");
    let s2 = tessellate::summary_only(&d, &s, &Options::default()).unwrap();
    assert_eq!(
        s2,
        a.summary(),
        "summary-only mode gives the same statistics"
    );
}
