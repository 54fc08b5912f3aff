//! Shared test helpers: invariant checks, a brute-force oracle, probes.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use voronet::cell::{ConvexCell, Polyhedron};
use voronet::geometry::{Frame, PlaneId};
use voronet::tessellate::{Domain, Neighbor, Options, Tessellation};

pub fn frame<'a>(d: &Domain, seeds: &'a [[f64; 3]]) -> Frame<'a> {
    Frame {
        seeds,
        lo: d.lo,
        hi: d.hi,
        period: d.side(),
    }
}

/// Brute force: the cell of seed i clipped by every other seed (and, periodic, by every image
/// within one period), in index order.
pub fn oracle_cell(d: &Domain, seeds: &[[f64; 3]], i: usize) -> Polyhedron {
    let f = frame(d, seeds);
    let mut c = ConvexCell::new();
    if d.periodic {
        c.reset_periodic(&f, i);
    } else {
        c.reset_walled(&f, i);
    }
    let shifts: Vec<[i8; 3]> = if d.periodic {
        let mut v = Vec::new();
        for x in -1..=1 {
            for y in -1..=1 {
                for z in -1..=1 {
                    v.push([x, y, z]);
                }
            }
        }
        v
    } else {
        vec![[0; 3]]
    };
    for j in 0..seeds.len() {
        for &s in &shifts {
            if j == i && s == [0; 3] {
                continue;
            }
            c.clip(
                &f,
                PlaneId::Bisector {
                    j: j as u32,
                    shift: s,
                },
            );
        }
    }
    c.finish(&f)
}

/// Checks every invariant of a tessellation; returns the largest face mismatch seen.
pub fn check_invariants(t: &Tessellation, seeds: &[[f64; 3]]) {
    let d = t.domain;
    let bv = d.volume();
    let total: f64 = t.cells.iter().map(|c| c.volume).sum();
    assert!(
        ((total - bv) / bv).abs() < 1e-12,
        "volume sum {total} vs box {bv}"
    );
    for c in &t.cells {
        assert!(c.volume > 0.0, "cell {} volume {}", c.id, c.volume);
        assert_eq!(
            c.vertices as i64 - c.edges as i64 + c.faces as i64,
            2,
            "Euler of cell {}",
            c.id
        );
        assert_eq!(t.cell_faces(c.id as usize).len(), c.faces as usize);
        // Face areas of the cell add up to its surface area.
        let s: f64 = t
            .cell_faces(c.id as usize)
            .iter()
            .map(|r| t.faces[r.face as usize].area)
            .sum();
        assert!(
            (s - c.area).abs() <= 1e-12 * c.area.max(1e-300),
            "cell {} area {} vs faces {}",
            c.id,
            c.area,
            s
        );
    }
    // Every interior face is referenced by exactly its two cells.
    let mut refs = vec![0u32; t.faces.len()];
    for i in 0..t.cells.len() {
        for r in t.cell_faces(i) {
            refs[r.face as usize] += 1;
            let f = &t.faces[r.face as usize];
            if r.reversed {
                assert_eq!(f.neighbor(), Neighbor::Cell(i as u32));
            } else {
                assert_eq!(f.owner as usize, i);
            }
        }
    }
    for (k, f) in t.faces.iter().enumerate() {
        let want = match f.neighbor() {
            Neighbor::Wall { .. } => 1,
            Neighbor::Cell(_) => 2,
        };
        assert_eq!(refs[k], want, "face {k} referenced {} times", refs[k]);
        assert!(f.area > 0.0, "face {k} has area {}", f.area);
        let vs = t.face_vertices(k);
        let (normal, offset) = (t.face_normal(k), t.face_offset(k));
        assert!(vs.len() >= 3);
        // No duplicate vertices in a polygon.
        for a in 0..vs.len() {
            for b in a + 1..vs.len() {
                assert!(vs[a] != vs[b], "face {k} repeats a vertex");
            }
        }
        // The vertices lie on the face's plane.
        let scale = d.side()[0].max(d.side()[1]).max(d.side()[2]);
        for v in vs {
            let r = normal[0] * v[0] + normal[1] * v[1] + normal[2] * v[2] - offset;
            assert!(r.abs() < 1e-12 * scale, "face {k} vertex off plane by {r}");
        }
    }
    let _ = seeds;
}

/// Checks that every shared face is identical from both sides: the neighbour's own polygon,
/// translated by the shift and reversed, equals the stored one, and the two areas agree. The
/// tolerances are derived, not chosen (docs/exactness.md, "Error bounds of the output"): each
/// cell's face area is within its rigorous bound `ErrorBounds::area` of the exact area, so the
/// two areas differ by at most the sum of the two bounds; each vertex is within its bound
/// `ErrorBounds::vertex` (L1, local frame) of the exact vertex, plus the roundings of the
/// conversion to global coordinates (s + x, and for the neighbour + shift x side).
pub fn check_faces_both_sides(t: &Tessellation, seeds: &[[f64; 3]]) {
    const U: f64 = voronet::geometry::U;
    let d = t.domain;
    let side = d.side();
    let grid = voronet::tessellate::grid::Grid::new(&d, seeds);
    let cells: Vec<_> = (0..seeds.len())
        .map(|i| voronet::tessellate::compute_cell_bounded(&d, seeds, &grid, i))
        .collect();
    let face_of = |p: &Polyhedron, id: PlaneId, who: u32| {
        p.faces
            .iter()
            .position(|g| g.id == id)
            .unwrap_or_else(|| panic!("cell {who} lacks its face {id:?}"))
    };
    for (fk, f) in t.faces.iter().enumerate() {
        let Neighbor::Cell(j) = f.neighbor() else {
            continue;
        };
        let (pi, bi) = &cells[f.owner as usize];
        let (pj, bj) = &cells[j as usize];
        let ki = face_of(pi, PlaneId::Bisector { j, shift: f.shift }, f.owner);
        let kj = face_of(
            pj,
            PlaneId::Bisector {
                j: f.owner,
                shift: [-f.shift[0], -f.shift[1], -f.shift[2]],
            },
            j,
        );
        // the stored face is the owner's own face, bit for bit
        assert_eq!(f.area, pi.faces[ki].area, "face {fk}: stored area");
        let (ai, aj) = (bi.area[ki], bj.area[kj]);
        assert!(
            ai.is_finite() && aj.is_finite(),
            "face {}-{j}: no finite area bound ({ai}, {aj})",
            f.owner
        );
        let g = &pj.faces[kj];
        assert!(
            (g.area - f.area).abs() <= ai + aj,
            "face {}-{j}: areas {} vs {} differ by {:e}, above the derived bound {:e}",
            f.owner,
            g.area,
            f.area,
            (g.area - f.area).abs(),
            ai + aj
        );
        let mine = t.face_vertices(fk);
        let (poly_i, poly_j) = (pi.polygon(ki), pj.polygon(kj));
        assert_eq!(
            poly_j.len(),
            mine.len(),
            "vertex counts of face {}-{j}",
            f.owner
        );
        assert_eq!(poly_i.len(), mine.len(), "stored polygon of face {fk}");
        let (si, sj) = (seeds[f.owner as usize], seeds[j as usize]);
        for (m, &v) in poly_i.iter().enumerate() {
            let q = pi.vertices[v as usize];
            let x: [f64; 3] = std::array::from_fn(|c| si[c] + q[c]);
            assert_eq!(mine[m], x, "face {fk}: stored vertex {m}");
        }
        // vertex m of the owner against vertex k of the neighbour, in global coordinates
        let close = |m: usize, k: usize| {
            let (vi, vj) = (poly_i[m] as usize, poly_j[k] as usize);
            let (qi, qj) = (pi.vertices[vi], pj.vertices[vj]);
            let e = bi.vertex[vi] + bj.vertex[vj];
            (0..3).all(|c| {
                let a = si[c] + qi[c];
                let hj = sj[c] + qj[c];
                let kl = f.shift[c] as f64 * side[c];
                let b = hj + kl;
                let round = U * (a.abs() + hj.abs() + kl.abs() + b.abs()) * (1.0 + 4.0 * U);
                (a - b).abs() <= (e + round) * (1.0 + 4.0 * U)
            })
        };
        let n = mine.len();
        // Same cyclic sequence, reversed orientation (try every start).
        let ok = (0..n).any(|st| (0..n).all(|m| close(m, (st + n - m) % n)));
        assert!(
            ok,
            "face {}-{j}: polygons differ beyond the derived vertex bounds",
            f.owner
        );
    }
}

/// Random probe points: each lies inside (or on) the cell of its nearest seed.
pub fn check_probes(t: &Tessellation, seeds: &[[f64; 3]], probes: usize, rng_seed: u64) {
    let d = t.domain;
    let side = d.side();
    let scale = side[0].max(side[1]).max(side[2]);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(rng_seed);
    for _ in 0..probes {
        let x: [f64; 3] = std::array::from_fn(|c| d.lo[c] + rng.random::<f64>() * side[c]);
        // nearest seed (over images when periodic), brute force
        let mut best = (f64::INFINITY, 0usize, [0i8; 3]);
        for (j, s) in seeds.iter().enumerate() {
            let range: &[i8] = if d.periodic { &[-1, 0, 1] } else { &[0] };
            for &a in range {
                for &b in range {
                    for &cc in range {
                        let sh = [a, b, cc];
                        let d2: f64 = (0..3)
                            .map(|c| (s[c] + sh[c] as f64 * side[c] - x[c]).powi(2))
                            .sum();
                        if d2 < best.0 {
                            best = (d2, j, sh);
                        }
                    }
                }
            }
        }
        let (_, j, sh) = best;
        // the probe, moved into the frame of seed j's unshifted cell
        let p: [f64; 3] = std::array::from_fn(|c| x[c] - sh[c] as f64 * side[c]);
        for r in t.cell_faces(j) {
            let f = &t.faces[r.face as usize];
            let (normal, offset) = (
                t.face_normal(r.face as usize),
                t.face_offset(r.face as usize),
            );
            let (n, off) = if r.reversed {
                // the owner's frame differs from j's by the shift
                let o = offset
                    - (0..3)
                        .map(|c| normal[c] * f.shift[c] as f64 * side[c])
                        .sum::<f64>();
                ([-normal[0], -normal[1], -normal[2]], -o)
            } else {
                (normal, offset)
            };
            let v = n[0] * p[0] + n[1] * p[1] + n[2] * p[2] - off;
            assert!(
                v <= 1e-12 * scale,
                "probe {x:?} outside the cell of its nearest seed {j} by {v}"
            );
        }
    }
}

pub fn build(d: &Domain, seeds: &[[f64; 3]]) -> Tessellation {
    Tessellation::new(d, seeds, &Options::default()).expect("valid input")
}
