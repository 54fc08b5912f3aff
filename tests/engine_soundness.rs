//! Soundness of the exact engine on every finite input (issue 13, part 1): each reported failure
//! as a regression test, then property-based tests (proptest) over random and degenerate seed
//! sets in boxes of non-dyadic sides at scales 1e-6..1e9 with offset origins, walled and
//! periodic, checked against every invariant and a brute-force oracle.
//!
//! Tolerances. Combinatorics (faces, vertices, neighbour identities) are exact and compared
//! exactly. Vertex coordinates carry a rigorous error of at most 2^-36 (1.5e-11) of their
//! distance from the seed (`geometry::VERTEX_ACCURACY`), typically a few ulps, plus the rounding
//! of the translation to global coordinates (u |x|). Volumes are sums of tetrahedra over such
//! vertices: the SPEC's 1e-12 relative on the total, and 1e-10 relative per cell against the
//! oracle (a cell of two independently computed vertex sets: 2 x 3 x 1.5e-11 < 1e-10).

mod common;
use common::*;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use voronet::cell::{ConvexCell, Polyhedron};
use voronet::geometry::{self, Plane, PlaneId, Vertex};
use voronet::seeds;
use voronet::tessellate::{Domain, Neighbor, Options, Tessellation};

const U: f64 = f64::EPSILON / 2.0;

fn tess(d: &Domain, s: &[[f64; 3]]) -> Tessellation {
    Tessellation::new(d, s, &Options::default())
        .unwrap_or_else(|e| panic!("tessellation failed: {e} (domain {d:?}, {} seeds)", s.len()))
}

/// Brute force with periodic images up to `kmax` periods away (the engine's own cell can need
/// more than one period when there are very few seeds).
fn oracle_k(d: &Domain, s: &[[f64; 3]], i: usize, kmax: i8) -> Polyhedron {
    let f = frame(d, s);
    let mut c = ConvexCell::new();
    let ks: Vec<i8> = if d.periodic {
        (-kmax..=kmax).collect()
    } else {
        vec![0]
    };
    if d.periodic {
        c.reset_periodic(&f, i);
    } else {
        c.reset_walled(&f, i);
    }
    for j in 0..s.len() {
        for &a in &ks {
            for &b in &ks {
                for &e in &ks {
                    let shift = [a, b, e];
                    if j == i && shift == [0; 3] {
                        continue;
                    }
                    c.clip(&f, PlaneId::Bisector { j: j as u32, shift });
                }
            }
        }
    }
    c.finish(&f)
}

/// The oracle agrees cell by cell: identical neighbour identities and face/vertex counts
/// (exact), volumes to 1e-10 relative (see the module doc).
fn check_oracle(t: &Tessellation, s: &[[f64; 3]]) {
    let d = t.domain;
    for i in 0..s.len() {
        let o = oracle_k(&d, s, i, if s.len() <= 10 { 3 } else { 2 });
        let c = &t.cells[i];
        let mut a: Vec<PlaneId> = o.faces.iter().map(|f| f.id).collect();
        let mut b: Vec<PlaneId> = t
            .cell_faces(i)
            .iter()
            .map(|r| {
                let f = &t.faces[r.face as usize];
                let (nb, shift) = if r.reversed {
                    (Neighbor::Cell(f.owner), f.shift.map(|k| -k))
                } else {
                    (f.neighbor(), f.shift)
                };
                match nb {
                    Neighbor::Cell(j) => PlaneId::Bisector { j, shift },
                    Neighbor::Wall { axis, high } => PlaneId::Wall { axis, high },
                }
            })
            .collect();
        a.sort();
        b.sort();
        assert_eq!(
            a, b,
            "cell {i}: neighbours differ from the brute-force oracle"
        );
        assert_eq!(o.vertices.len() as u32, c.vertices, "cell {i} vertex count");
        assert!(
            (o.volume - c.volume).abs() <= 1e-10 * c.volume,
            "cell {i}: volume {} vs oracle {}",
            c.volume,
            o.volume
        );
    }
}

/// Every vertex of every face lies on the bisector of its two seeds: equidistant from the
/// cell's seed and the neighbour's image, to 1e-10 of the distance (2^-36 rigorous error of the
/// vertex, doubled) plus 16u of the coordinates' magnitude (translation to global coordinates).
fn check_equidistant(t: &Tessellation, s: &[[f64; 3]]) {
    let side = t.domain.side();
    let dist = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    for (fk, f) in t.faces.iter().enumerate() {
        let Neighbor::Cell(j) = f.neighbor() else {
            // wall faces: every vertex on the wall plane
            let Neighbor::Wall { axis, high } = f.neighbor() else {
                unreachable!()
            };
            let a = axis as usize;
            let w = if high { t.domain.hi[a] } else { t.domain.lo[a] };
            for v in t.face_vertices(fk) {
                let tol = 1e-10 * side[a] + 16.0 * U * w.abs().max(v[a].abs());
                assert!(
                    (v[a] - w).abs() <= tol,
                    "wall face vertex {v:?} off the wall {w}"
                );
            }
            continue;
        };
        let si = s[f.owner as usize];
        let sj: [f64; 3] = std::array::from_fn(|c| s[j as usize][c] + f.shift[c] as f64 * side[c]);
        for v in t.face_vertices(fk) {
            let (di, dj) = (dist(*v, si), dist(*v, sj));
            let mag = (0..3)
                .map(|c| v[c].abs().max(si[c].abs()).max(sj[c].abs()))
                .fold(0.0, f64::max);
            let tol = 1e-10 * di.max(dj) + 16.0 * U * mag;
            assert!(
                (di - dj).abs() <= tol,
                "face {}-{j}: vertex {v:?} at {di} and {dj} from the two seeds",
                f.owner
            );
        }
    }
}

/// Largest distance from the owner's seed to a vertex of face `f`.
fn face_radius(t: &Tessellation, s: &[[f64; 3]], k: usize) -> f64 {
    let so = s[t.faces[k].owner as usize];
    t.face_vertices(k)
        .iter()
        .map(|v| ((v[0] - so[0]).powi(2) + (v[1] - so[1]).powi(2) + (v[2] - so[2]).powi(2)).sqrt())
        .fold(0.0, f64::max)
}

/// Area tolerance of a face of radius `r` (largest vertex distance from the seed): the fan
/// formula's error is at most (vertex error) x (perimeter) <= 2^-36 r x 2 pi r < 1e-10 r^2.
fn area_tol(r: f64) -> f64 {
    1e-10 * r * r
}

/// The SPEC invariants for any input, near-degenerate included. Exact: every face referenced
/// by exactly its two cells (one for walls), Euler V - E + F = 2, at least three vertices per
/// face, positive cell volumes, the volume sum (1e-12 relative). Float, with the tolerances
/// the vertex accuracy gives: face areas positive and adding up to the cell's area within
/// `area_tol`, vertices on the face's plane to 1e-12 of the box scale plus 16u of their
/// magnitude. (Distinct exact vertices may round to one f64 triple in near-degenerate input,
/// docs/exactness.md: so repeated coordinates are allowed here, and `common` keeps the strict
/// check for the exactly representable configurations.)
fn check_invariants_any(t: &Tessellation, s: &[[f64; 3]]) {
    let d = t.domain;
    let bv = d.volume();
    let total: f64 = t.cells.iter().map(|c| c.volume).sum();
    assert!(
        ((total - bv) / bv).abs() < 1e-12,
        "volume sum {total} vs box {bv}"
    );
    let mut refs = vec![0u32; t.faces.len()];
    for c in &t.cells {
        let i = c.id as usize;
        assert!(c.volume > 0.0, "cell {i} volume {}", c.volume);
        assert_eq!(
            c.vertices as i64 - c.edges as i64 + c.faces as i64,
            2,
            "Euler of cell {i}"
        );
        assert_eq!(t.cell_faces(i).len(), c.faces as usize);
        let mut sum = 0.0;
        let mut tol = 1e-12 * c.area;
        for r in t.cell_faces(i) {
            let f = &t.faces[r.face as usize];
            refs[r.face as usize] += 1;
            if r.reversed {
                assert_eq!(f.neighbor(), Neighbor::Cell(i as u32));
            } else {
                assert_eq!(f.owner as usize, i);
            }
            sum += f.area;
            tol += area_tol(face_radius(t, s, r.face as usize));
        }
        assert!(
            (sum - c.area).abs() <= tol,
            "cell {i} area {} vs faces {sum}",
            c.area
        );
    }
    let side = d.side();
    let scale = side[0].max(side[1]).max(side[2]);
    for (k, f) in t.faces.iter().enumerate() {
        let want = match f.neighbor() {
            Neighbor::Wall { .. } => 1,
            Neighbor::Cell(_) => 2,
        };
        assert_eq!(refs[k], want, "face {k} referenced {} times", refs[k]);
        let vs = t.face_vertices(k);
        let (normal, offset) = (t.face_normal(k), t.face_offset(k));
        assert!(vs.len() >= 3, "face {k}");
        assert!(
            f.area > -area_tol(face_radius(t, s, k)),
            "face {k} area {}",
            f.area
        );
        for v in vs {
            let r = normal[0] * v[0] + normal[1] * v[1] + normal[2] * v[2] - offset;
            let mag = v[0].abs().max(v[1].abs()).max(v[2].abs());
            assert!(
                r.abs() <= 1e-12 * scale + 16.0 * U * mag,
                "face {k} vertex off plane by {r}"
            );
        }
    }
}

/// Both sides of every shared face agree: the neighbour's own cell (computed alone, in its
/// frame) has the face with the reverse identity, the same number of vertices, the same
/// polygon reversed and translated by the shift (each vertex to twice the vertex accuracy
/// 2^-36 r plus 16u of its magnitude) and the same area (twice `area_tol`).
fn check_faces_both_sides_any(t: &Tessellation, s: &[[f64; 3]]) {
    let d = t.domain;
    let side = d.side();
    let grid = voronet::tessellate::grid::Grid::new(&d, s);
    let polys: Vec<Polyhedron> = (0..s.len())
        .map(|i| voronet::tessellate::compute_cell(&d, s, &grid, i))
        .collect();
    for (fk, f) in t.faces.iter().enumerate() {
        let Neighbor::Cell(j) = f.neighbor() else {
            continue;
        };
        let pj = &polys[j as usize];
        let back = PlaneId::Bisector {
            j: f.owner,
            shift: f.shift.map(|k| -k),
        };
        let gk = pj
            .faces
            .iter()
            .position(|g| g.id == back)
            .unwrap_or_else(|| panic!("cell {j} lacks its face with {}", f.owner));
        let g = &pj.faces[gk];
        let r = face_radius(t, s, fk);
        assert!(
            (g.area - f.area).abs() <= 2.0 * area_tol(r),
            "areas {} vs {}",
            g.area,
            f.area
        );
        let mine = t.face_vertices(fk);
        assert_eq!(
            pj.polygon(gk).len(),
            mine.len(),
            "vertex counts of face {}-{j}",
            f.owner
        );
        let sj = s[j as usize];
        let theirs: Vec<[f64; 3]> = pj
            .polygon(gk)
            .iter()
            .map(|&v| {
                let q = pj.vertices[v as usize];
                std::array::from_fn(|c| sj[c] + q[c] + f.shift[c] as f64 * side[c])
            })
            .collect();
        let n = mine.len();
        let close = |a: [f64; 3], b: [f64; 3]| {
            (0..3).all(|c| {
                (a[c] - b[c]).abs() <= 2.0 * 1.5e-11 * r + 16.0 * U * a[c].abs().max(b[c].abs())
            })
        };
        // Same cyclic sequence, reversed orientation (coordinates may repeat, so try every start).
        let ok = (0..n).any(|st| (0..n).all(|m| close(mine[m], theirs[(st + n - m) % n])));
        assert!(ok, "face {}-{j}: polygons differ", f.owner);
    }
}

/// Random probes lie in (or on) the cell of their nearest seed, the nearest decided exactly
/// (`exact_cmp_dist2`: seeds one ulp apart have equal float distances).
fn check_probes_exact(t: &Tessellation, s: &[[f64; 3]], probes: usize, seed: u64) {
    let d = t.domain;
    let side = d.side();
    let scale = side[0].max(side[1]).max(side[2]);
    let mut r = rng(seed);
    let range: &[i8] = if d.periodic { &[-1, 0, 1] } else { &[0] };
    for _ in 0..probes {
        let x: [f64; 3] = std::array::from_fn(|c| d.lo[c] + r.random::<f64>() * side[c]);
        // Nearest over images: image coordinates are rounded, so compare the probe shifted
        // into each seed's frame instead (exact inputs).
        let mut best: Option<(usize, [i8; 3], [f64; 3])> = None;
        for (j, sj) in s.iter().enumerate() {
            for &a in range {
                for &b in range {
                    for &e in range {
                        let sh = [a, b, e];
                        let p: [f64; 3] = std::array::from_fn(|c| x[c] - sh[c] as f64 * side[c]);
                        let better = match best {
                            None => true,
                            Some((k, _, pk)) => {
                                // compare |p - s_j| with |pk - s_k|: both exact f64 inputs
                                let dj: f64 = (0..3).map(|c| (p[c] - sj[c]).powi(2)).sum();
                                let dk: f64 = (0..3).map(|c| (pk[c] - s[k][c]).powi(2)).sum();
                                if p == pk {
                                    geometry::exact_cmp_dist2(p, *sj, s[k]).is_lt()
                                } else {
                                    dj < dk * (1.0 - 1e-9)
                                }
                            }
                        };
                        if better {
                            best = Some((j, sh, p));
                        }
                    }
                }
            }
        }
        let (j, _, p) = best.unwrap();
        for rf in t.cell_faces(j) {
            let f = &t.faces[rf.face as usize];
            let (normal, offset) = (
                t.face_normal(rf.face as usize),
                t.face_offset(rf.face as usize),
            );
            let (n, off) = if rf.reversed {
                let o = offset
                    - (0..3)
                        .map(|c| normal[c] * f.shift[c] as f64 * side[c])
                        .sum::<f64>();
                (normal.map(|v| -v), -o)
            } else {
                (normal, offset)
            };
            let v = n[0] * p[0] + n[1] * p[1] + n[2] * p[2] - off;
            let mag = p[0].abs().max(p[1].abs()).max(p[2].abs());
            assert!(
                v <= 1e-9 * scale + 16.0 * U * mag,
                "probe {x:?} outside the cell of its nearest seed {j} by {v}"
            );
        }
    }
}

/// All checks: the invariants, both sides of every face, equidistance, probes, and (small sets)
/// the brute-force oracle.
fn check_all(d: &Domain, s: &[[f64; 3]]) -> Tessellation {
    let t = tess(d, s);
    check_invariants_any(&t, s);
    check_faces_both_sides_any(&t, s);
    check_equidistant(&t, s);
    check_probes_exact(&t, s, 40, 5);
    if s.len() <= 40 {
        check_oracle(&t, s);
    }
    t
}

// ------------------------------------------------------------------------------------------
// Regression tests: each failure of issue 13, part 1.

/// The 4x4x4 lattice (i/16, j/16, k/16) in the walled box of side 0.3 aborted in the exact
/// fallback (the period entered the integer rows at a finer scale than the one collected).
/// A product lattice is exactly a box partition: cells are boxes with sides the gaps between
/// midpoints (3/32, 1/16, 1/16, 0.3 - 7/32), so each volume is a product of three of them.
#[test]
fn lattice_in_non_dyadic_box() {
    let d = Domain::cube(0.3, false).unwrap();
    let mut s = Vec::new();
    for k in 1..=4 {
        for j in 1..=4 {
            for i in 1..=4 {
                s.push([i as f64 / 16.0, j as f64 / 16.0, k as f64 / 16.0]);
            }
        }
    }
    let t = check_all(&d, &s);
    let w = [3.0 / 32.0, 1.0 / 16.0, 1.0 / 16.0, 0.3 - 7.0 / 32.0];
    for (n, c) in t.cells.iter().enumerate() {
        let (i, j, k) = (n % 4, (n / 4) % 4, n / 16);
        let want = w[i] * w[j] * w[k];
        assert_eq!((c.faces, c.vertices), (6, 8), "cell {n} is a box");
        assert!(
            (c.volume - want).abs() <= 1e-14 * want,
            "cell {n}: {} vs {want}",
            c.volume
        );
    }
}

/// Two points in side 0.3 aborted the same way. They are mirror images under y <-> z, which
/// maps the box to itself, so their cells are mirror images: equal halves of the box.
#[test]
fn two_points_in_non_dyadic_box() {
    let d = Domain::cube(0.3, false).unwrap();
    let a = 0.2833333333333333;
    let s = [[a, 0.25, a], [a, a, 0.25]];
    let t = check_all(&d, &s);
    for c in &t.cells {
        assert_eq!(c.faces, 5, "a triangular prism");
        assert!((c.volume - 0.0135).abs() <= 1e-14, "{}", c.volume);
    }
}

/// 9^3 and 10^3 centred grids in sides 0.3 and 1e-15 aborted too. Product lattices: every cell
/// a box; interior gaps are side/n up to rounding of the points (a few ulps).
#[test]
fn centred_grids_in_non_dyadic_boxes() {
    for (n, side) in [(9, 0.3), (10, 0.3), (9, 1e-15), (10, 1e-15)] {
        let d = Domain::cube(side, false).unwrap();
        let h = side / n as f64;
        let mut s = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    s.push([
                        (i as f64 + 0.5) * h,
                        (j as f64 + 0.5) * h,
                        (k as f64 + 0.5) * h,
                    ]);
                }
            }
        }
        let t = tess(&d, &s);
        check_invariants(&t, &s);
        for c in &t.cells {
            assert_eq!(
                (c.faces, c.vertices),
                (6, 8),
                "n {n} side {side} cell {}",
                c.id
            );
            assert!(
                (c.volume - h * h * h).abs() <= 1e-13 * h * h * h,
                "n {n} side {side} cell {}: {} vs {}",
                c.id,
                c.volume,
                h * h * h
            );
        }
    }
}

/// Two seeds one ulp apart plus a third gave NaN and negative volumes with exit 0: the
/// vertices of the two nearly parallel bisectors of the third seed were computed in floating
/// point from a W that rounding had destroyed. Now such vertices come from the exact
/// determinants. Check: the union of the twins' cells is the cell of either twin in the
/// two-seed diagram with the third seed (the twins differ by 7e-18, far below the 1e-12
/// tolerance), and every invariant holds.
#[test]
fn seeds_one_ulp_apart() {
    let d = Domain::cube(1.0, false).unwrap();
    let s: [[f64; 3]; 3] = [
        [
            0.057000929535789946,
            0.9750995631442353,
            0.02286556325272071,
        ],
        [0.05700092953578995, 0.9750995631442353, 0.02286556325272071],
        [0.3157931058464441, 0.48121838623686386, 0.7046691341409093],
    ];
    assert_eq!(
        s[1][0],
        f64::from_bits(s[0][0].to_bits() + 1),
        "one ulp apart"
    );
    let t = check_all(&d, &s);
    for c in &t.cells {
        assert!(
            c.volume.is_finite() && c.volume > 0.0,
            "cell {}: {}",
            c.id,
            c.volume
        );
        assert!(c.area.is_finite());
    }
    let pair = tess(&d, &[s[0], s[2]]);
    let union = t.cells[0].volume + t.cells[1].volume;
    assert!(
        (union - pair.cells[0].volume).abs() <= 1e-12,
        "{union} vs {}",
        pair.cells[0].volume
    );
    assert!((t.cells[2].volume - pair.cells[1].volume).abs() <= 1e-12);
    // The twins' common face is the plane x = midpoint, across the whole cell.
    let mid = 0.5 * (s[0][0] + s[1][0]);
    let f = t
        .faces
        .iter()
        .position(|f| f.owner == 0 && f.neighbor() == Neighbor::Cell(1))
        .expect("the twins share a face");
    for v in t.face_vertices(f) {
        assert!((v[0] - mid).abs() <= 4.0 * U * mid, "{v:?}");
    }
}

/// Five seeds in a periodic cube of side 2^20: seed 0 near the high x wall, seed 1 near the low
/// one, so their bisector is an image plane (shift +1) whose float coefficients carry an error
/// of u |p + kL| ~ 1e-10, far above the 8u the old distance shortcut allowed; seeds 2..4 make a
/// cone whose apex lies 2.6e-11 beyond the exact image plane but inside the float one. The old
/// engine skipped the apex (certainly inside by the shortcut) and looped forever in `finish`.
/// The exact result has a tiny triangular face cutting the apex.
#[test]
fn periodic_image_plane_near_a_vertex() {
    let l = (1u64 << 20) as f64;
    let s0 = [l - 0.75, 1.0, 1.0];
    let xp = 0.75 + 0.55 * 2f64.powi(-32);
    let rho = (0.5f64 + 9e-11).sqrt();
    let mut s = vec![s0, [xp, 1.0, 1.0]];
    for k in 0..3 {
        let th = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
        s.push([s0[0] + 0.5, 1.0 + rho * th.cos(), 1.0 + rho * th.sin()]);
    }
    let d = Domain::cube(l, true).unwrap();
    let f = frame(&d, &s);
    // The configuration does what it claims: exact plane distance < apex distance < the old
    // shortcut's float distance (1 - 8u) rhs / |n|.
    let b = |j: u32, shift: [i8; 3]| PlaneId::Bisector { j, shift };
    let image = Plane::new(&f, 0, b(1, [1, 0, 0]));
    // the old engine's coefficients: the image coordinate rounded first, then the difference
    let old_n = (xp + l) - s0[0];
    let old_shortcut = 0.5 * old_n * (1.0 - 8.0 * U);
    let exact = 0.5 * (xp + 0.75); // d = xp + L - (L - 0.75), computed exactly
    let cone: Vec<Plane> = (2..5).map(|j| Plane::new(&f, 0, b(j, [0; 3]))).collect();
    let apex = Vertex::from_planes(&f, 0, &cone[0], &cone[1], &cone[2])
        .unwrap()
        .position();
    assert!(
        apex[0] > exact + 1e-11 && apex[0] < old_shortcut - 1e-11,
        "{apex:?}"
    );
    assert!(image.distance_lower_bound() <= exact);
    let t = check_all(&d, &s);
    let tiny = t
        .cell_faces(0)
        .iter()
        .map(|r| r.face as usize)
        .find(|&k| t.faces[k].neighbor() == Neighbor::Cell(1) && t.faces[k].shift == [1, 0, 0])
        .expect("cell 0 has the face with the image of seed 1");
    let (tiny_id, tiny) = (tiny, &t.faces[tiny]);
    assert_eq!(
        t.face_vertices(tiny_id).len(),
        3,
        "the apex is cut by a triangle"
    );
    assert!(tiny.area > 0.0 && tiny.area < 1e-18, "area {}", tiny.area);
}

/// Boxes outside the supported range (side 1e200 gave NaN volumes, 1e70 ran away with 10 GB,
/// 1e100 took 4.3 GB, 1e-160 and 1e-308 aborted) are refused with an error stating the range;
/// also when the Domain is built as a literal, bypassing `Domain::new`.
#[test]
fn out_of_range_boxes_are_refused() {
    for side in [1e200, 1e100, 1e70, 1e39, 1e-39, 1e-160, 1e-308] {
        let e = Domain::cube(side, false).unwrap_err().to_string();
        assert!(
            e.contains("supported range") && e.contains("2^128"),
            "{side}: {e}"
        );
        let d = Domain {
            lo: [0.0; 3],
            hi: [side; 3],
            periodic: false,
        };
        let e = Tessellation::new(&d, &[[0.5 * side; 3]], &Options::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("supported range"), "{side}: {e}");
    }
    assert!(Domain::new([-4e38, 0.0, 0.0], [1.0; 3], false).is_err());
    // periodic aspect ratio
    let e = Domain::new([0.0; 3], [1.0, 1.0, 65.0], true)
        .unwrap_err()
        .to_string();
    assert!(e.contains("64"), "{e}");
    assert!(Domain::new([0.0; 3], [1.0, 1.0, 64.0], true).is_ok());
}

/// The edges of the supported range work: 300 Poisson seeds in boxes of side 2^127 at the
/// origin, side 2^-127, and boxes of sides 2^117 and 3 x 2^117 at +-2^127, walled and periodic.
#[test]
fn edges_of_the_supported_range() {
    let big = 2f64.powi(127);
    let small = 2f64.powi(-127);
    for periodic in [false, true] {
        for (lo, side) in [
            (0.0, big),
            (0.0, small),
            (big, big / 1024.0),
            (-big, 3.0 * big / 1024.0),
        ] {
            let d = Domain::new([lo; 3], [lo + side; 3], periodic).unwrap();
            let s = seeds::poisson(300, &d, 3);
            let t = tess(&d, &s);
            check_invariants(&t, &s);
            check_equidistant(&t, &s);
            assert!(t.summary().var_norm_volume.is_finite());
        }
    }
}

/// Seed counts beyond the u32 ids are refused by the one check every generator uses, and an
/// allocation that fails is an error, not an abort.
#[test]
fn seed_count_limits() {
    let d = Domain::cube(1.0, false).unwrap();
    for n in [usize::MAX, 1_000_000_000_000, seeds::MAX_SEEDS + 1] {
        let e = seeds::try_poisson(n, &d, 1).unwrap_err().to_string();
        assert!(e.contains("at most 4294967294 seeds"), "{n}: {e}");
    }
    assert!(seeds::try_poisson(0, &d, 1).is_err());
    assert_eq!(
        seeds::try_poisson(10, &d, 1).unwrap(),
        seeds::poisson(10, &d, 1)
    );
}

/// More than 65,535 planes in one cell (the old u16 indices wrapped) and a plane x plane
/// scratch table that would need (2 x 70,000)^2 x 4 bytes: 70,000 bisectors with seeds ever
/// nearer along +x, each cutting off the previous face, so the cell stays a box with few
/// vertices while its plane list grows. Exact answer: the box x <= (s + p_last) / 2.
#[test]
fn seventy_thousand_planes_in_one_cell() {
    let n = 70_000;
    let mut s = vec![[0.25, 0.5, 0.5]];
    for k in 0..n {
        s.push([0.25 + 0.5 * (1.0 - k as f64 / n as f64), 0.5, 0.5]);
    }
    let d = Domain::cube(1.0, false).unwrap();
    let f = frame(&d, &s);
    let mut c = ConvexCell::new();
    c.reset_walled(&f, 0);
    for j in 1..=n {
        let r = c.clip(
            &f,
            PlaneId::Bisector {
                j: j as u32,
                shift: [0; 3],
            },
        );
        assert_eq!(r, voronet::cell::Clip::Cut, "clip {j}");
    }
    let p = c.finish(&f);
    assert_eq!((p.faces.len(), p.vertices.len()), (6, 8));
    let want = 0.5 * (0.25 + s[n][0]);
    assert!((p.volume - want).abs() <= 1e-15, "{} vs {want}", p.volume);
    assert!(p.faces.iter().any(|g| g.id
        == PlaneId::Bisector {
            j: n as u32,
            shift: [0; 3]
        }));
}

/// Integer points with a^2 + b^2 + c^2 = `n`.
fn sphere_points(n: i64) -> Vec<[i64; 3]> {
    let r = (n as f64).sqrt() as i64 + 1;
    let mut v = Vec::new();
    for a in -r..=r {
        for b in -r..=r {
            let c2 = n - a * a - b * b;
            if c2 < 0 {
                continue;
            }
            let c = (c2 as f64).sqrt().round() as i64;
            if c * c == c2 {
                v.push([a, b, c]);
                if c != 0 {
                    v.push([a, b, -c]);
                }
            }
        }
    }
    v
}

/// A centre seed among 1,000+ exactly co-spherical seeds (integer points on a sphere, scaled by
/// a power of two): every sphere point is a face of the centre cell (they are in convex
/// position), so its plane list passes the stamp table's limit and uses the sorted edges.
#[test]
fn centre_of_a_thousand_cospherical_seeds() {
    let pts = sphere_points(5 * 11 * 13 * 17); // 12155 = a^2 + b^2 + c^2 in 1152 ways
    assert_eq!(pts.len(), 1152);
    let k = 2f64.powi(-9);
    let mut s = vec![[0.5, 0.5, 0.5]];
    for p in &pts {
        s.push([
            0.5 + k * p[0] as f64,
            0.5 + k * p[1] as f64,
            0.5 + k * p[2] as f64,
        ]);
    }
    let d = Domain::cube(1.0, false).unwrap();
    let t = tess(&d, &s);
    check_invariants(&t, &s);
    assert_eq!(t.cells[0].faces as usize, pts.len());
    let o = oracle_k(&d, &s, 0, 0);
    assert_eq!(o.faces.len(), pts.len());
    assert!((o.volume - t.cells[0].volume).abs() <= 1e-10 * o.volume);
}

/// A point outside the box in a points file is reported with file and line.
#[test]
fn out_of_box_point_names_file_and_line() {
    let d = Domain::cube(1.0, false).unwrap();
    let text = "# x y z\n0.1 0.2 0.3\n\n0.5 1.5 0.5\n";
    let e = seeds::read_points(text, std::path::Path::new("pts.txt"), &d)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("pts.txt:4:") && e.contains("y = 1.5"), "{e}");
}

/// A NaN error bound is never read as certain: the side test then decides exactly.
#[test]
fn nan_bounds_are_undecided() {
    let s = [
        [0.5, 0.5, 0.5],
        [0.75, 0.5, 0.5],
        [0.5, 0.75, 0.5],
        [0.5, 0.5, 0.75],
        [0.6, 0.6, 0.6],
    ];
    let d = Domain::cube(1.0, false).unwrap();
    let f = frame(&d, &s);
    let b = |j: u32| PlaneId::Bisector { j, shift: [0; 3] };
    let planes: Vec<Plane> = (1..5).map(|j| Plane::new(&f, 0, b(j))).collect();
    let v = Vertex::from_planes(&f, 0, &planes[0], &planes[1], &planes[2]).unwrap();
    let ids = [b(1), b(2), b(3)];
    let exact = geometry::exact_side(&f, 0, ids, b(4));
    // vertex (0.125, 0.125, 0.125) against the bisector with (0.1, 0.1, 0.1): outside
    assert_eq!(exact, 1);
    for bad in [
        Vertex {
            h: v.h,
            p: [f64::NAN; 4],
        },
        Vertex {
            h: [v.h[0], v.h[1], f64::NAN, v.h[3]],
            p: v.p,
        },
    ] {
        let (t, bound) = bad.side_filter(&planes[3], f.underflow_slack());
        assert!(!(t > bound) && !(t < -bound), "NaN is undecided");
        assert_eq!(geometry::side(&f, 0, &bad, ids, &planes[3]), exact);
    }
}

/// The CLI refuses huge seed counts and out-of-range sides with a clear error and exit code 1
/// (no abort, no panic) in every command that generates seeds.
#[test]
fn cli_limits_are_clear_errors() {
    let exe = env!("CARGO_BIN_EXE_voronet");
    let run = |args: &[&str]| {
        let o = std::process::Command::new(exe).args(args).output().unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    for cmd in [
        &["tessellate"][..],
        &["section", "plane"],
        &["volumes"],
        &["lattice"],
        &["crosscheck"],
    ] {
        let mut a = cmd.to_vec();
        a.extend(["--seeds", "1000000000000"]);
        let (code, err) = run(&a);
        assert_eq!(code, Some(1), "{a:?}: {err}");
        assert!(err.contains("at most 4294967294 seeds"), "{a:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    for cmd in [&["tessellate"][..], &["section", "plane"], &["volumes"]] {
        let mut a = cmd.to_vec();
        a.extend(["--seeds", "18446744073709551615"]);
        let (code, err) = run(&a);
        assert_eq!(code, Some(1), "{a:?}: {err}");
        assert!(err.contains("at most 4294967294 seeds"), "{a:?}: {err}");
    }
    for side in ["1e200", "1e-308"] {
        let (code, err) = run(&["tessellate", "--seeds", "10", "--side", side]);
        assert_eq!(code, Some(1), "{err}");
        assert!(
            err.contains("supported range") && err.contains("2^128"),
            "{err}"
        );
    }
}

// ------------------------------------------------------------------------------------------
// Property-based tests.

/// A box: side 10^e x f (f non-dyadic in [0.3, 0.9]), e in -6..=9, origin offset by up to 1000
/// sides; periodic boxes with per-axis ratios up to 1.5.
fn make_box(e: i32, f: f64, offset: f64, ratios: [f64; 3], periodic: bool) -> Domain {
    let side = 10f64.powi(e) * f;
    let lo = [offset * side; 3];
    let hi: [f64; 3] = std::array::from_fn(|c| lo[c] + side * ratios[c]);
    Domain::new(lo, hi, periodic).unwrap()
}

fn rng(seed: u64) -> rand_pcg::Pcg64 {
    rand_pcg::Pcg64::seed_from_u64(seed)
}

fn wrap(d: &Domain, mut p: [f64; 3]) -> [f64; 3] {
    let side = d.side();
    for c in 0..3 {
        let t = (p[c] - d.lo[c]).rem_euclid(side[c]);
        p[c] = d.lo[c] + t;
        if !(p[c] >= d.lo[c] && p[c] < d.hi[c]) {
            p[c] = d.lo[c];
        }
    }
    p
}

fn dedup(mut s: Vec<[f64; 3]>) -> Vec<[f64; 3]> {
    let mut seen = std::collections::HashSet::new();
    s.retain(|p| seen.insert(p.map(f64::to_bits)));
    s
}

/// Lattice (cubic, BCC or FCC) with m cells per side of the box, non-dyadic spacing, shifted by
/// a fraction of a cell and (walled) rotated about the box centre; points outside dropped.
fn lattice_set(
    d: &Domain,
    kind: usize,
    m: usize,
    shift: [f64; 3],
    rot: [f64; 3],
    seed: u64,
) -> Vec<[f64; 3]> {
    let kinds = [
        seeds::Lattice::Cubic,
        seeds::Lattice::Bcc,
        seeds::Lattice::Fcc,
    ];
    let side = d.side();
    let base = seeds::lattice(kinds[kind], m, 1.0);
    let (a, b, c) = (rot[0], rot[1], rot[2]);
    let rm = [
        [
            a.cos() * b.cos(),
            a.cos() * b.sin() * c.sin() - a.sin() * c.cos(),
            a.cos() * b.sin() * c.cos() + a.sin() * c.sin(),
        ],
        [
            a.sin() * b.cos(),
            a.sin() * b.sin() * c.sin() + a.cos() * c.cos(),
            a.sin() * b.sin() * c.cos() - a.cos() * c.sin(),
        ],
        [-b.sin(), b.cos() * c.sin(), b.cos() * c.cos()],
    ];
    let mut out = Vec::new();
    for p in base {
        let q: [f64; 3] = std::array::from_fn(|k| p[k] + shift[k] / m as f64 - 0.5);
        let r: [f64; 3] = if d.periodic {
            q
        } else {
            std::array::from_fn(|i| rm[i][0] * q[0] + rm[i][1] * q[1] + rm[i][2] * q[2])
        };
        let x: [f64; 3] = std::array::from_fn(|k| d.lo[k] + (r[k] + 0.5) * side[k]);
        if d.periodic {
            out.push(wrap(d, x));
        } else if d.point_problem(&x).is_none() {
            out.push(x);
        }
    }
    if out.is_empty() {
        out.push(seeds::poisson(1, d, seed)[0]);
    }
    dedup(out)
}

/// Exactly co-spherical seeds: integer points on a sphere, scaled by a power of two about a
/// centre rounded to that power (all exact floats), plus the centre and a few random seeds.
fn cospherical_set(d: &Domain, n: i64, extra: usize, seed: u64) -> Vec<[f64; 3]> {
    let side = d.side();
    let smin = side[0].min(side[1]).min(side[2]);
    let pts = sphere_points(n);
    let k = 2f64.powi((0.3 * smin / (n as f64).sqrt()).log2().floor() as i32);
    let centre: [f64; 3] = std::array::from_fn(|c| ((d.lo[c] + 0.5 * side[c]) / k).round() * k);
    let mut s = vec![centre];
    for p in pts {
        s.push(std::array::from_fn(|c| centre[c] + k * p[c] as f64));
    }
    s.extend(seeds::poisson(extra, d, seed));
    dedup(
        s.into_iter()
            .map(|p| if d.periodic { wrap(d, p) } else { p })
            .collect(),
    )
}

/// Walled: seeds with coordinates snapped to the walls (corners, edges, faces) and random ones.
fn wall_set(d: &Domain, n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut r = rng(seed);
    let mut s = seeds::poisson(n, d, seed);
    for p in s.iter_mut() {
        for c in 0..3 {
            match r.random_range(0..3) {
                0 => p[c] = d.lo[c],
                1 => p[c] = d.hi[c],
                _ => {}
            }
        }
    }
    dedup(s)
}

/// Periodic: pairs across the box's boundaries and a third seed almost on the bisector of one
/// with the other's image (relative offset 10^-e, e in 6..15), plus random seeds.
fn image_bisector_set(d: &Domain, pairs: usize, extra: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut r = rng(seed);
    let side = d.side();
    let mut s = seeds::poisson(extra, d, seed ^ 1);
    for _ in 0..pairs {
        let axis = r.random_range(0..3);
        let mut a: [f64; 3] = std::array::from_fn(|c| d.lo[c] + r.random::<f64>() * side[c]);
        let mut b: [f64; 3] = std::array::from_fn(|c| d.lo[c] + r.random::<f64>() * side[c]);
        a[axis] = d.hi[axis] - r.random::<f64>() * 0.05 * side[axis];
        b[axis] = d.lo[axis] + r.random::<f64>() * 0.05 * side[axis];
        let a = wrap(d, a);
        // b's image on the other side of the high wall, and a point near the middle of a and it
        let mut bi = b;
        bi[axis] += side[axis];
        let eps = 10f64.powi(-r.random_range(6..15));
        let m: [f64; 3] = std::array::from_fn(|c| {
            0.5 * (a[c] + bi[c])
                + (r.random::<f64>() - 0.5) * 0.2 * side[c] * if c == axis { eps } else { 1.0 }
        });
        s.push(a);
        s.push(b);
        s.push(wrap(d, m));
    }
    dedup(s)
}

/// 12 cases per property (the whole file runs in about 7 s at opt-level 2), from a fixed RNG
/// seed so that CI is reproducible; `PROPTEST_CASES` and `VORONET_PROPTEST_SEED` explore more.
fn config() -> ProptestConfig {
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    ProptestConfig {
        cases: env("PROPTEST_CASES").unwrap_or(12) as u32,
        rng_seed: proptest::test_runner::RngSeed::Fixed(env("VORONET_PROPTEST_SEED").unwrap_or(13)),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn scale() -> impl Strategy<Value = (i32, f64, f64)> {
    (
        -6i32..=9,
        0.3f64..0.9,
        prop_oneof![Just(0.0), -1000.0f64..1000.0],
    )
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_sets((e, f, off) in scale(), periodic in any::<bool>(), n in 1usize..40,
                   ratios in [1.0f64..1.5, 1.0f64..1.5, 1.0f64..1.5], seed in any::<u64>()) {
        let d = make_box(e, f, off, ratios, periodic);
        let s = dedup(seeds::poisson(n, &d, seed));
        check_all(&d, &s);
    }

    #[test]
    fn lattices((e, f, off) in scale(), periodic in any::<bool>(), kind in 0usize..3, m in 2usize..4,
                shift in [0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0],
                rot in [0.0f64..6.3, 0.0f64..6.3, 0.0f64..6.3], rotate in any::<bool>(),
                shifted in any::<bool>(), seed in any::<u64>()) {
        let d = make_box(e, f, off, [1.0; 3], periodic);
        let rot = if rotate { rot } else { [0.0; 3] };
        let shift = if shifted { shift } else { [0.0; 3] };
        let s = lattice_set(&d, kind, m, shift, rot, seed);
        let t = check_all(&d, &s);
        if periodic && !rotate && shift == [0.0; 3] {
            // an unshifted lattice commensurate with the periodic box: congruent cells
            let v = d.volume() / s.len() as f64;
            for c in &t.cells {
                prop_assert!((c.volume - v).abs() <= 1e-10 * v, "{} vs {v}", c.volume);
            }
        }
    }

    #[test]
    fn cospherical((e, f, off) in scale(), periodic in any::<bool>(),
                   n in prop_oneof![Just(3i64), Just(9), Just(27), Just(50), Just(75)],
                   extra in 0usize..6, seed in any::<u64>()) {
        let d = make_box(e, f, off, [1.0; 3], periodic);
        let s = cospherical_set(&d, n, extra, seed);
        let t = check_all(&d, &s);
        if extra == 0 {
            // the centre's cell has one face per sphere point (they are in convex position)
            prop_assert_eq!(t.cells[0].faces as usize, s.len() - 1);
        }
    }

    #[test]
    fn seeds_on_walls((e, f, off) in scale(), n in 1usize..30, seed in any::<u64>()) {
        let d = make_box(e, f, off, [1.0; 3], false);
        let s = wall_set(&d, n, seed);
        check_all(&d, &s);
    }

    #[test]
    fn pairs_near_image_bisectors((e, f, off) in scale(), pairs in 1usize..4, extra in 0usize..12,
                                  ratios in [1.0f64..1.5, 1.0f64..1.5, 1.0f64..1.5], seed in any::<u64>()) {
        let d = make_box(e, f, off, ratios, true);
        let s = image_bisector_set(&d, pairs, extra, seed);
        check_all(&d, &s);
    }
}
