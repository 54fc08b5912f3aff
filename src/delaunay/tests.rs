//! The triangulation against Shewchuk's predicates (the `robust` crate) and its own
//! invariants.

use super::*;
use rand::{Rng, SeedableRng};

fn random_points(n: usize, seed: u64, lo: f64, side: f64) -> Vec<[f64; 3]> {
    let mut r = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| [0, 1, 2].map(|_| lo + side * r.random::<f64>()))
        .collect()
}

fn coord(d: &Delaunay, p: u32) -> robust::Coord3D<f64> {
    let q = d.geo.pts[p as usize];
    let s = d.geo.ext[q.j as usize];
    assert_eq!(q.shift, [0; 3], "walled points only");
    robust::Coord3D {
        x: s[0],
        y: s[1],
        z: s[2],
    }
}

fn sgn(x: f64) -> i8 {
    (x > 0.0) as i8 - (x < 0.0) as i8
}

/// The sign conventions: `orient` is det(b - a, c - a, d - a), the opposite of
/// `robust::orient3d` (positive when d lies below the plane of a, b, c seen counter-clockwise
/// from above); `insphere` is +1 inside whatever the orientation, i.e. the sign of
/// `robust::insphere` times that of `robust::orient3d`. Checked on random tetrahedra, on
/// near-degenerate ones (a point at 1e-15 of a face's plane, where the float value is noise)
/// and on exactly co-spherical dyadic points (sign 0 for both).
#[test]
fn predicates_match_robust() {
    let mut pts = random_points(60, 3, 0.1, 0.7);
    // a point within ~1e-15 of the plane of points 0, 1, 2 (inside their triangle)
    let (a, b, c) = (pts[0], pts[1], pts[2]);
    let mid = [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0 + 1e-15);
    pts.push(mid);
    // dyadic cube corners and face centres of one sphere (exactly co-spherical)
    for p in [
        [0.25, 0.25, 0.25],
        [0.75, 0.25, 0.25],
        [0.25, 0.75, 0.25],
        [0.25, 0.25, 0.75],
        [0.75, 0.75, 0.75],
        [0.75, 0.75, 0.25],
    ] {
        pts.push(p);
    }
    let d = Delaunay::build(&pts, [0.0; 3], [1.0; 3], false, 0.0).unwrap();
    let fr = d.geo.frame();
    let id = |j: usize| d.point_of(j);
    let mut r = rand_pcg::Pcg64::seed_from_u64(9);
    let mut checked = [0usize; 3];
    let mut tuples: Vec<[usize; 5]> = (0..3000)
        .map(|_| [0; 5].map(|_| r.random_range(0..pts.len())))
        .collect();
    tuples.push([0, 1, 2, 60, 3]); // the near-coplanar one
    let n = pts.len();
    tuples.push([n - 6, n - 5, n - 4, n - 3, n - 2]); // co-spherical
    tuples.push([n - 6, n - 5, n - 4, n - 3, n - 1]);
    for t in tuples {
        let mut u = t;
        u.sort_unstable();
        if u.windows(2).any(|w| w[0] == w[1]) {
            continue;
        }
        let tet = [id(t[0]), id(t[1]), id(t[2]), id(t[3])];
        let ro = robust::orient3d(
            coord(&d, tet[0]),
            coord(&d, tet[1]),
            coord(&d, tet[2]),
            coord(&d, tet[3]),
        );
        let o = d.geo.orient(&fr, tet);
        assert_eq!(o, -sgn(ro), "orient {t:?}");
        checked[0] += 1;
        if o == 0 {
            continue;
        }
        let pos = if o > 0 {
            tet
        } else {
            [tet[1], tet[0], tet[2], tet[3]]
        };
        let cc = d.geo.circumcentre(&fr, pos).unwrap();
        let e = id(t[4]);
        let ri = robust::insphere(
            coord(&d, tet[0]),
            coord(&d, tet[1]),
            coord(&d, tet[2]),
            coord(&d, tet[3]),
            coord(&d, e),
        );
        let s = d.geo.insphere(&fr, &pos, &cc, e);
        assert_eq!(s, sgn(ri) * sgn(ro), "insphere {t:?}");
        checked[1 + (s == 0) as usize] += 1;
    }
    assert!(checked[0] > 2500 && checked[1] > 2500, "{checked:?}");
    assert!(
        checked[2] >= 2,
        "the co-spherical tuples give 0: {checked:?}"
    );
}

/// Every live tetrahedron positively oriented (exact), adjacency symmetric, locally
/// Delaunay under the perturbation (no neighbour's apex in conflict) and never containing a
/// neighbour's apex strictly; the tetrahedra's volumes sum to the enclosing tetrahedron's.
fn check_triangulation(d: &Delaunay) {
    let fr = d.geo.frame();
    let mut vol = 0.0;
    let mut live = 0;
    let mut perturbed = 0;
    for t in 0..d.tets.len() {
        let v = d.tets[t].v;
        if v[0] == NONE {
            continue;
        }
        live += 1;
        assert_eq!(d.geo.orient(&fr, v), 1, "tet {t} {v:?}");
        let x = |p: u32| {
            let q = d.geo.pts[p as usize];
            let s = d.geo.ext[q.j as usize];
            [0, 1, 2].map(|c| s[c] + q.shift[c] as f64 * d.geo.period[c])
        };
        let (a, b, c, e) = (x(v[0]), x(v[1]), x(v[2]), x(v[3]));
        let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        vol += crate::vec3::dot(sub(b, a), crate::vec3::cross(sub(c, a), sub(e, a))) / 6.0;
        for k in 0..4 {
            let u = d.tets[t].n[k];
            if u == NONE {
                continue;
            }
            let q = d.tets[u as usize]
                .n
                .iter()
                .position(|&y| y == t as u32)
                .expect("symmetric");
            let apex = d.tets[u as usize].v[q];
            assert!(!v.contains(&apex));
            let shared = v
                .iter()
                .filter(|w| d.tets[u as usize].v.contains(w))
                .count();
            assert_eq!(shared, 3);
            assert!(
                d.geo.insphere(&fr, &v, &d.cc[t].0, apex) <= 0,
                "tet {t}: apex inside"
            );
            let q = d.geo.plane(&fr, v[0], apex);
            let c = d
                .geo
                .conflict(&fr, &v, &d.cc[t].0, apex, &q, &mut perturbed)
                .unwrap();
            assert!(!c, "tet {t}: apex in conflict");
        }
    }
    assert_eq!(live, d.stats.tetrahedra);
    let s = enclosing_of(d);
    let (a, b, c, e) = (s[0], s[1], s[2], s[3]);
    let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let want = crate::vec3::dot(sub(b, a), crate::vec3::cross(sub(c, a), sub(e, a))).abs() / 6.0;
    // ~7 n tetrahedra, each volume rounded a few times: 1e-9 relative is generous
    assert!((vol / want - 1.0).abs() < 1e-9, "{vol} vs {want}");
}

fn enclosing_of(d: &Delaunay) -> [[f64; 3]; 4] {
    let n = d.geo.ext.len();
    [0, 1, 2, 3].map(|k| d.geo.ext[n - 4 + k])
}

#[test]
fn random_sets_are_valid_triangulations() {
    for (seed, n, lo, side, periodic) in [
        (1u64, 500usize, 0.0, 1.0, false),
        (2, 400, -3.7, 0.3, false),
        (3, 300, 1000.1, 7.3, true),
        (4, 50, 0.0, 1.0, true),
    ] {
        let pts = random_points(n, seed, lo, side);
        let (l, h) = ([lo; 3], [lo + side; 3]);
        let margin = if periodic { side / 4.0 } else { 0.0 };
        let d = Delaunay::build(&pts, l, h, periodic, margin).unwrap();
        assert!(d.stats.points >= n);
        check_triangulation(&d);
    }
}

/// A cubic lattice: every insphere of adjacent cube tetrahedra is 0 (8 corners of each cube
/// co-spherical), so the perturbation decides and every interior tetrahedron is flagged.
#[test]
fn lattices_are_perturbed_and_flagged() {
    let pts = crate::seeds::lattice(crate::seeds::Lattice::Cubic, 5, 1.0);
    let d = Delaunay::build(&pts, [0.0; 3], [1.0; 3], false, 0.0).unwrap();
    check_triangulation(&d);
    assert!(d.stats.perturbed > 0);
    let mut flagged = 0;
    for t in 0..d.tets.len() {
        if d.tets[t].v[0] != NONE && d.flags[t] & SUPER == 0 {
            assert!(
                d.flags[t] & COSPHERICAL != 0,
                "tet {t} of the lattice not flagged"
            );
            flagged += 1;
        }
    }
    // 4^3 cubes of at least 5 tetrahedra each
    assert!(flagged >= 5 * 64, "{flagged}");
}

#[test]
fn even_rest_is_even() {
    for a in 0..4 {
        for b in 0..4 {
            if a == b {
                continue;
            }
            let (x, y) = even_rest(a, b);
            let p = [a, b, x, y];
            let inv: usize = (0..4)
                .map(|i| (i + 1..4).filter(|&j| p[i] > p[j]).count())
                .sum();
            assert_eq!(inv % 2, 0, "{p:?}");
        }
    }
}

/// The float filter of the orientation never disagrees with the exact predicate (bisector
/// planes, then big integers): periodic images at offset 1000.3 (inexact image coordinates),
/// points snapped to a 4^3 grid (many exact zeros, which the filter must leave undecided),
/// near-degenerate points (1e-14 off a grid plane) and the far enclosing vertices. It must
/// also decide the generic cases (more than 90 % of the random tuples), or it would be no
/// filter.
#[test]
fn orient_filter_agrees_with_exact() {
    let (lo, side) = ([1000.3, -2.0, 0.5], [0.3, 0.7, 0.45]);
    let hi = [0, 1, 2].map(|c| lo[c] + side[c]);
    let mut r = rand_pcg::Pcg64::seed_from_u64(17);
    let mut pts: Vec<[f64; 3]> = Vec::new();
    let mut snapped = Vec::new();
    for k in 0..240 {
        let p = [0, 1, 2].map(|c| {
            let u: f64 = r.random();
            match k % 3 {
                0 => lo[c] + side[c] * u,
                1 => lo[c] + side[c] * ((u * 4.0).floor() + 0.5) / 4.0,
                _ => lo[c] + side[c] * ((u * 4.0).floor() + 0.5) / 4.0 + 1e-14 * u,
            }
        });
        if !pts.contains(&p) {
            pts.push(p);
            snapped.push(k % 3 == 1);
        }
    }
    let d = Delaunay::build(&pts, lo, hi, true, 0.15).unwrap();
    let fr = d.geo.frame();
    let np = d.geo.pts.len() as u32;
    // the snapped points and their images (point ids), for many exactly coplanar tuples
    let grid: Vec<u32> = (4..np)
        .filter(|&q| snapped[d.geo.pts[q as usize].j as usize])
        .collect();
    let (mut decided, mut total, mut zeros) = (0usize, 0usize, 0usize);
    for k in 0..20000 {
        let t = [0; 4].map(|_| {
            if k % 2 == 0 {
                grid[r.random_range(0..grid.len())]
            } else {
                r.random_range(0..np)
            }
        });
        let mut u = t;
        u.sort_unstable();
        if u.windows(2).any(|w| w[0] == w[1]) {
            continue;
        }
        let o = d.geo.orient_exact(&fr, t);
        total += 1;
        zeros += (o == 0) as usize;
        if let Some(f) = d.geo.orient_filter(t) {
            assert_eq!(f, o, "orient {t:?}");
            decided += 1;
        }
    }
    assert!(total > 18000, "{total}");
    assert!(decided * 10 > total * 9, "{decided} of {total}");
    assert!(zeros > 50, "the snapped points give exact zeros: {zeros}");
}

/// The sphere filter (`Sphere::test`, the float conflict test on cached global
/// circumcentres) never disagrees with the exact insphere (`Geo::insphere`: the bisector side
/// test, then big integers) and never decides an exact zero: for boxes at scales 1e-6 to 1e9
/// with offset origins, walled and periodic (inexact image coordinates), 5-tuples of corners of
/// boxes of a 4^3 rectilinear grid (exactly co-spherical: the corners of any box lie on one
/// sphere), 4 such corners with the fifth nudged by 1e-14 of its magnitude (near co-spherical: the
/// float value is noise there), mixed and random points. It must also decide more than 90 % of
/// the random tuples, or it would be no filter.
#[test]
fn sphere_filter_agrees_with_exact() {
    for (case, (lo, side, periodic)) in [
        ([1000.3, -2.0, 0.5], [0.3, 0.7, 0.45], true),
        ([1.0e-6, 2.0e-6, 1.3e-6], [3.0e-7, 3.0e-7, 4.1e-7], false),
        ([1.0e9, -3.3e9, 7.0e8], [1.0e9, 1.3e9, 0.9e9], true),
        ([-0.37, 0.0, 12.5], [1.0, 1.0, 1.0], false),
    ]
    .into_iter()
    .enumerate()
    {
        let hi = [0, 1, 2].map(|c| lo[c] + side[c]);
        let mut r = rand_pcg::Pcg64::seed_from_u64(23 + case as u64);
        let g = |c: usize, i: usize| lo[c] + side[c] * (i as f64 + 0.5) / 4.0;
        let at = |i: usize| (i & 3, (i >> 2) & 3, i >> 4);
        // 0..64 the grid, 64..128 the grid nudged, then random points
        let mut pts: Vec<[f64; 3]> = (0..64)
            .map(|i| {
                let (x, y, z) = at(i);
                [g(0, x), g(1, y), g(2, z)]
            })
            .collect();
        for i in 0..64 {
            let p = pts[i];
            // 1e-14 of the magnitude (tens of ulps), never zero
            pts.push([0, 1, 2].map(|c| {
                let sign = if r.random::<bool>() { 1.0 } else { -1.0 };
                p[c] + sign * (p[c].abs() + side[c]) * 1e-14 * (0.5 + 0.5 * r.random::<f64>())
            }));
        }
        for _ in 0..150 {
            pts.push([0, 1, 2].map(|c| lo[c] + side[c] * r.random::<f64>()));
        }
        let margin = if periodic { 0.2 * side[0] } else { 0.0 };
        let d = Delaunay::build(&pts, lo, hi, periodic, margin).unwrap();
        let fr = d.geo.frame();
        let np = d.geo.pts.len() as u32;
        let (mut decided, mut total, mut zeros, mut random) = (0usize, 0usize, 0usize, 0usize);
        let mut random_decided = 0usize;
        for k in 0..12000 {
            let mut t = [0u32; 5];
            match k % 4 {
                0 | 1 => {
                    // five corners of a random box of the grid, in random order
                    let two = |r: &mut rand_pcg::Pcg64| {
                        let a = r.random_range(0..4usize);
                        (a, (a + 1 + r.random_range(0..3usize)) % 4)
                    };
                    let (xs, ys, zs) = (two(&mut r), two(&mut r), two(&mut r));
                    let mut corners: Vec<usize> = (0..8)
                        .map(|b| {
                            let x = if b & 1 == 0 { xs.0 } else { xs.1 };
                            let y = if b & 2 == 0 { ys.0 } else { ys.1 };
                            let z = if b & 4 == 0 { zs.0 } else { zs.1 };
                            x | (y << 2) | (z << 4)
                        })
                        .collect();
                    for q in 0..5 {
                        let w = r.random_range(q..8);
                        corners.swap(q, w);
                        t[q] = d.point_of(corners[q]);
                    }
                    if k % 4 == 1 {
                        t[4] = d.point_of(64 + corners[4]);
                    }
                }
                2 => {
                    for q in &mut t {
                        *q = d.point_of(r.random_range(0..128));
                    }
                }
                _ => {
                    for q in &mut t {
                        *q = r.random_range(4..np);
                    }
                }
            }
            let mut u = t;
            u.sort_unstable();
            if u.windows(2).any(|w| w[0] == w[1]) {
                continue;
            }
            let o = d.geo.orient(&fr, [t[0], t[1], t[2], t[3]]);
            if o == 0 {
                continue;
            }
            if o < 0 {
                t.swap(0, 1);
            }
            let tet = [t[0], t[1], t[2], t[3]];
            let cc = d.geo.circumcentre(&fr, tet).unwrap();
            // the sphere the insertion caches (`Geo::new_sphere`: bounded permanents)
            let sph = d.geo.tet_sphere(&fr, tet).unwrap();
            let exact = d.geo.insphere(&fr, &tet, &cc, t[4]);
            total += 1;
            zeros += (exact == 0) as usize;
            random += (k % 4 == 3) as usize;
            if let Some(inside) = sph.test(&d.geo.query(t[4])) {
                assert_eq!(
                    if inside { 1 } else { -1 },
                    exact,
                    "case {case}: sphere filter on {t:?}"
                );
                decided += 1;
                random_decided += (k % 4 == 3) as usize;
            }
        }
        assert!(total > 8000, "case {case}: {total}");
        assert!(
            random_decided * 10 > random * 9,
            "case {case}: {random_decided} of {random} random tuples decided"
        );
        // a quarter of the tuples are corners of one box (less the coplanar ones)
        assert!(
            zeros > 1000,
            "case {case}: exactly co-spherical tuples: {zeros}"
        );
        assert!(decided + zeros <= total, "case {case}");
    }
}

/// The lazy circumcentre's bounds (`Vertex::permanent_bounds`, docs/exactness.md, "The lazy
/// circumcentre"): for the bisector planes of the first point of every live tetrahedron of a
/// periodic set at offset 1000.3 (images: shifted planes) and of a walled set at scale 1e-6,
/// the bound of P_X, P_Y, P_Z is at least each computed permanent and the bound of P_W at
/// least P_W (the premises of the position error then hold with the bounds in place of the
/// permanents), and for at least 95 % of the tetrahedra neither 3 B_X nor B_W is more than
/// 64 times what it replaces in the position error (P_X + P_Y + P_Z, P_W), else the sphere
/// filter built on them would lose its power (a single P_Y may be far smaller than B_X when
/// the three normals have small y components; flat tetrahedra make every bound loose: 98.8 %
/// of the 6,973 tetrahedra of the first set are within 64x). The filter's power itself is
/// asserted by `sphere_filter_agrees_with_exact` (more than 90 % of random tuples decided).
#[test]
fn permanent_bounds_dominate_the_permanents() {
    for (lo, side, periodic) in [(1000.3, 0.7, true), (1.0e-6, 3.0e-7, false)] {
        let pts = random_points(400, 31, lo, side);
        let d = Delaunay::build(&pts, [lo; 3], [lo + side; 3], periodic, 0.2 * side).unwrap();
        let fr = d.geo.frame();
        let (mut checked, mut shifted, mut tight) = (0, 0, 0);
        for t in 0..d.tets.len() {
            let v = d.tets[t].v;
            if v[0] == NONE || v.iter().any(|&w| d.is_super(w)) {
                continue;
            }
            let pl = [1, 2, 3].map(|k| d.geo.plane(&fr, v[0], v[k]));
            let p = Vertex::permanents(&pl[0], &pl[1], &pl[2]);
            let (bx, bw) = Vertex::permanent_bounds(&pl[0], &pl[1], &pl[2]);
            for c in 0..3 {
                assert!(bx >= p[c], "tet {t}: P_{c} {} > bound {bx}", p[c]);
            }
            assert!(bw >= p[3], "tet {t}: P_W {} > bound {bw}", p[3]);
            // what the position error uses: 3 B_X for P_X + P_Y + P_Z, B_W for P_W
            tight += (3.0 * bx <= 64.0 * (p[0] + p[1] + p[2]) && bw <= 64.0 * p[3]) as usize;
            checked += 1;
            shifted += pl
                .iter()
                .any(|q| matches!(q.id, PlaneId::Bisector { shift, .. } if shift != [0; 3]))
                as usize;
        }
        assert!(checked > 1000, "{checked}");
        assert!(!periodic || shifted > 100, "{shifted}");
        assert!(
            tight * 100 >= checked * 95,
            "{tight} of {checked} within 64x"
        );
    }
}
