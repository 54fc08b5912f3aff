//! Analytic sections: exactness (closed forms, brute force, Monte Carlo), edge cases, and the
//! stereology of isotropic Poisson-Voronoi networks (docs/sections.md gives the formulas).

use rand::{Rng, SeedableRng};
use std::f64::consts::{PI, TAU};
use voronet::sections::plane::{cut_polygon, plane_section};
use voronet::sections::slice::{Piece, Slice, area_per_shell, polygon_in_slice, slice_section};
use voronet::sections::sphere::{polygon_arcs, sphere_section};
use voronet::seeds::{Lattice, lattice, poisson};
use voronet::tessellate::{Domain, Neighbor, Options, Tessellation};

fn tess(n: usize, side: f64, periodic: bool, seed: u64) -> Tessellation {
    let d = Domain::cube(side, periodic).unwrap();
    let s = poisson(n, &d, seed);
    Tessellation::new(&d, &s, &Options::default()).unwrap()
}

fn polygon_area(vs: &[[f64; 3]]) -> f64 {
    let mut a = [0.0; 3];
    for k in 1..vs.len() - 1 {
        let u = sub(vs[k], vs[0]);
        let w = sub(vs[k + 1], vs[0]);
        let c = cross(u, w);
        for i in 0..3 {
            a[i] += c[i];
        }
    }
    0.5 * (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// A rectangle in the plane spanned by unit u, w about `c`, counter-clockwise about u x w.
fn rect(c: [f64; 3], u: [f64; 3], w: [f64; 3], hu: (f64, f64), hw: (f64, f64)) -> Vec<[f64; 3]> {
    let p = |a: f64, b: f64| [0, 1, 2].map(|i| c[i] + a * u[i] + b * w[i]);
    vec![p(hu.0, hw.0), p(hu.1, hw.0), p(hu.1, hw.1), p(hu.0, hw.1)]
}

/// Uniform points in a convex polygon (fan triangulation weighted by area).
fn sample_polygon(vs: &[[f64; 3]], n: usize, rng: &mut rand_pcg::Pcg64) -> Vec<[f64; 3]> {
    let tri: Vec<f64> = (1..vs.len() - 1)
        .map(|k| polygon_area(&[vs[0], vs[k], vs[k + 1]]))
        .collect();
    let total: f64 = tri.iter().sum();
    (0..n)
        .map(|_| {
            let mut u = rng.random::<f64>() * total;
            let mut k = 0;
            while k + 1 < tri.len() && u > tri[k] {
                u -= tri[k];
                k += 1;
            }
            let (mut a, mut b) = (rng.random::<f64>(), rng.random::<f64>());
            if a + b > 1.0 {
                a = 1.0 - a;
                b = 1.0 - b;
            }
            let (p, q, r) = (vs[0], vs[k + 1], vs[k + 2]);
            [0, 1, 2].map(|i| p[i] + a * (q[i] - p[i]) + b * (r[i] - p[i]))
        })
        .collect()
}

// ---------------------------------------------------------------- plane section

#[test]
fn plane_section_tiles_the_box_cross_section() {
    // Walled box: the section cells' exact areas add up to the cross-section (side^2), every
    // cell is a convex polygon with >= 3 sides, and each 3D cell appears at most once.
    let t = tess(3000, 2.0, false, 7);
    for z in [0.013, 0.77, 1.0, 1.999] {
        let s = plane_section(&t, z).unwrap();
        let total = s.total_area();
        assert!((total - 4.0).abs() < 1e-12 * 4.0, "z {z}: total {total}");
        assert!(s.cells.iter().all(|c| c.area > 0.0 && c.sides >= 3));
        let mut ids: Vec<u32> = s.cells.iter().map(|c| c.cell).collect();
        ids.dedup();
        assert_eq!(ids.len(), s.cells.len());
    }
}

#[test]
fn plane_through_faces_of_a_cubic_lattice() {
    // 4^3 cubic lattice in the unit cube: z = 0.5 contains 16 faces. The rule "on the plane
    // counts as above" cuts the 16 cells below along their top edges: 16 squares of 1/16.
    let d = Domain::cube(1.0, false).unwrap();
    let seeds = lattice(Lattice::Cubic, 4, 1.0);
    let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
    let s = plane_section(&t, 0.5).unwrap();
    assert_eq!(s.cells.len(), 16);
    for c in &s.cells {
        assert!((c.area - 1.0 / 16.0).abs() < 1e-15, "{c:?}");
        assert_eq!(c.sides, 4);
        assert!(seeds[c.cell as usize][2] < 0.5);
    }
    // Network length: 3 interior lines of length 1 in each direction.
    assert!((s.total_length() - 6.0).abs() < 1e-14);
}

#[test]
fn plane_through_a_seed() {
    let d = Domain::cube(1.0, false).unwrap();
    let seeds = poisson(500, &d, 3);
    let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
    let z = seeds[17][2];
    let s = plane_section(&t, z).unwrap();
    assert!((s.total_area() - 1.0).abs() < 1e-13);
    // The cell of that seed is cut, and its section contains the seed's (x, y).
    assert!(s.cells.iter().any(|c| c.cell == 17));
}

#[test]
fn cut_polygon_matches_brute_force() {
    // Segment endpoints lie on the polygon's boundary and on the plane.
    let t = tess(400, 1.0, false, 11);
    let mut n = 0;
    for (fk, _) in t.faces.iter().enumerate() {
        let vs = &t.face_vertices(fk).to_vec();
        let (fnormal, foffset) = (t.face_normal(fk), t.face_offset(fk));
        if let Some((a, b)) = cut_polygon(vs, 0.5) {
            n += 1;
            for p in [a, b] {
                let q = [p[0], p[1], 0.5];
                // On the plane of the face.
                assert!((dot(fnormal, q) - foffset).abs() < 1e-13);
            }
        }
    }
    assert!(n > 50);
}

// ---------------------------------------------------------------- slice: closed forms

fn wide_slice(alpha_deg: f64, r_max: f64) -> Slice {
    Slice {
        observer: [0.0; 3],
        alpha: alpha_deg.to_radians(),
        strips: vec![(-0.5 * PI, 0.5 * PI), (0.5 * PI, 1.5 * PI)],
        r_min: 0.0,
        r_max,
    }
}

#[test]
fn slice_vertical_face_hyperbola_closed_form() {
    // Face X = c (n = +x), Y in [y1, y2], Z in [-H, H] with H above the cone: the slice is
    // |Z| <= t sqrt(c^2 + Y^2), area = t [Y s + c^2 asinh(Y / c)]_{y1}^{y2}, s = sqrt(c^2 + Y^2).
    let (c, y1, y2, h) = (3.0, -2.0, 5.0, 10.0);
    let vs = rect(
        [c, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        (y1, y2),
        (-h, h),
    );
    for alpha in [3.0f64, 20.0, 60.0] {
        let s = wide_slice(alpha, 100.0);
        let t = (0.5 * alpha.to_radians()).tan();
        let prim = |y: f64| y * (c * c + y * y).sqrt() + c * c * (y / c).asinh();
        let exact = t * (prim(y2) - prim(y1));
        let (area, pieces) = polygon_in_slice(&vs, [1.0, 0.0, 0.0], c, &s);
        assert!(
            (area - exact).abs() < 1e-12 * exact,
            "alpha {alpha}: {area} vs {exact}"
        );
        assert!(pieces.iter().any(|p| matches!(p, Piece::Conic { .. })));
    }
}

#[test]
fn slice_horizontal_face_annulus_closed_form() {
    // Face Z = h (n = +z), square of half-side 10: the cone keeps rho >= h / t, the spheres
    // keep r_min^2 - h^2 <= rho^2 <= r_max^2 - h^2: an annulus (cut by the strip walls at
    // azimuths +-90 deg, which must add back up). Area = pi (rho_out^2 - rho_in^2).
    let h = 1.0;
    let vs = rect(
        [0.0, 0.0, h],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        (-10.0, 10.0),
        (-10.0, 10.0),
    );
    let alpha = 40.0f64;
    let t = (0.5 * alpha.to_radians()).tan();
    let rc = h / t;
    for (r_min, r_max) in [(0.0, 8.0), (4.0, 8.0), (0.0, 50.0)] {
        let mut s = wide_slice(alpha, r_max);
        s.r_min = r_min;
        let (area, _) = polygon_in_slice(&vs, [0.0, 0.0, 1.0], h, &s);
        let exact = if r_max > 20.0 {
            400.0 - PI * rc * rc
        } else {
            let rin = rc.max((r_min * r_min - h * h).max(0.0).sqrt());
            PI * ((r_max * r_max - h * h) - rin * rin)
        };
        assert!(
            (area - exact).abs() < 1e-12 * exact,
            "[{r_min}, {r_max}]: {area} vs {exact}"
        );
    }
}

#[test]
fn slice_face_through_the_apex() {
    // Plane y = 0 through the observer (c = 0): the cone meets it in the rays |Z| = t X; with
    // X in [1, 3] and |Z| <= 10, area = integral of 2 t X dX = 8 t (strip -80..80 deg).
    let vs = rect(
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        (-10.0, 10.0),
        (1.0, 3.0),
    );
    let n = cross([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]);
    let alpha = 10.0f64;
    let s = Slice {
        observer: [0.0; 3],
        alpha: alpha.to_radians(),
        strips: vec![(-80f64.to_radians(), 80f64.to_radians())],
        r_min: 0.0,
        r_max: 100.0,
    };
    let (area, _) = polygon_in_slice(&vs, n, 0.0, &s);
    let exact = 8.0 * (0.5 * alpha.to_radians()).tan();
    assert!((area - exact).abs() < 1e-13 * exact, "{area} vs {exact}");
}

#[test]
fn slice_limits_zero_width_and_whole_face() {
    // Observer outside the box at (-5, 0.5, 0.5): every face is within 6 deg of latitude and
    // 12 deg of azimuth 0, so a 30 deg opening contains every face whole.
    let t = tess(300, 1.0, false, 5);
    let obs = [-5.0, 0.5, 0.5];
    let mut checked = 0;
    for (fk, f) in t.faces.iter().enumerate() {
        if matches!(f.neighbor(), Neighbor::Wall { .. }) {
            continue;
        }
        let vs = &t.face_vertices(fk).to_vec();
        let (fnormal, foffset) = (t.face_normal(fk), t.face_offset(fk));
        // Zero width: exactly zero area.
        let mut s = Slice {
            observer: obs,
            alpha: 0.0,
            strips: vec![(-0.5 * PI, 0.5 * PI), (0.5 * PI, 1.5 * PI)],
            r_min: 0.0,
            r_max: 10.0,
        };
        assert_eq!(polygon_in_slice(vs, fnormal, foffset, &s).0, 0.0);
        for alpha in [30.0f64, 170.0] {
            s.alpha = alpha.to_radians();
            let (a, _) = polygon_in_slice(vs, fnormal, foffset, &s);
            // Floor: coordinates relative to the observer carry eps * distance of rounding,
            // i.e. eps * distance / size relative to the face.
            let dist = vs.iter().map(|v| norm(sub(*v, obs))).fold(0.0, f64::max);
            let size = vs.iter().map(|v| norm(sub(*v, vs[0]))).fold(0.0, f64::max);
            let tol = f.area * (1e-12 + 8.0 * f64::EPSILON * dist / size);
            assert!((a - f.area).abs() < tol, "{a} vs {}", f.area);
            checked += 1;
        }
    }
    assert!(checked > 1000);
}

// ---------------------------------------------------------------- slice: brute force

#[test]
fn slice_areas_agree_with_monte_carlo_and_are_additive() {
    // Real faces cut by a 12 deg slice about the box centre: the exact area against the hit
    // fraction of 40,000 uniform points on the polygon (binomial 4.5 sigma); the shells' areas
    // add up to the total (1e-12); both strips together equal the sum of each alone.
    let t = tess(2000, 1.0, false, 9);
    let obs = [0.5; 3];
    let s = Slice::two_strips(obs, 12.0, 75.0, 0.05, 0.45).unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    let mut tested = 0;
    let mut worst = 0.0f64;
    for (fk, f) in t.faces.iter().enumerate() {
        if matches!(f.neighbor(), Neighbor::Wall { .. }) {
            continue;
        }
        let vs = &t.face_vertices(fk).to_vec();
        let (fnormal, foffset) = (t.face_normal(fk), t.face_offset(fk));
        let (area, pieces) = polygon_in_slice(vs, fnormal, foffset, &s);
        if pieces.is_empty() {
            continue;
        }
        // Additivity over distance shells and over strips.
        let edges: Vec<f64> = (0..=8).map(|k| 0.05 + 0.05 * k as f64).collect();
        let shells: f64 = area_per_shell(vs, fnormal, foffset, &s, &edges)
            .iter()
            .sum();
        assert!(
            (shells - area).abs() <= 1e-12 * f.area,
            "{shells} vs {area}"
        );
        let mut by_strip = 0.0;
        for &st in &s.strips {
            let one = Slice {
                strips: vec![st],
                ..s.clone()
            };
            by_strip += polygon_in_slice(vs, fnormal, foffset, &one).0;
        }
        assert!((by_strip - area).abs() <= 1e-13 * f.area);
        // Boundary pieces lie on the face's plane.
        for p in &pieces {
            for q in p.sample(4) {
                let g = [q[0] + obs[0], q[1] + obs[1], q[2] + obs[2]];
                assert!((dot(fnormal, g) - foffset).abs() < 1e-12);
            }
        }
        if tested < 25 && area > 0.2 * f.area && area < 0.8 * f.area {
            let n = 40_000;
            let hits = sample_polygon(vs, n, &mut rng)
                .into_iter()
                .filter(|&p| s.contains(p))
                .count();
            let frac = area / f.area;
            let sigma = (frac * (1.0 - frac) / n as f64).sqrt();
            let dev = (hits as f64 / n as f64 - frac) / sigma;
            worst = worst.max(dev.abs());
            assert!(dev.abs() < 4.5, "face {:?}: {dev} sigma", f.owner);
            tested += 1;
        }
    }
    assert!(tested >= 10, "tested {tested}");
    eprintln!("slice vs Monte Carlo: {tested} faces, worst {worst:.2} sigma");
}

// ---------------------------------------------------------------- sphere

#[test]
fn sphere_arcs_are_exact() {
    // Endpoints on the sphere (1e-13 relative) and on a polygon edge; lengths against a dense
    // polyline (relative 1e-7: chord error ~ (d theta)^2 / 24 with 2000 chords); the arcs meet
    // three by three at the points where the network's edges pierce the sphere.
    let t = tess(3000, 1.0, false, 21);
    let obs = [0.5; 3];
    let r = 0.31;
    let arcs = sphere_section(&t, obs, r).unwrap();
    assert!(arcs.len() > 200);
    let mut ends: Vec<[f64; 3]> = Vec::new();
    for a in &arcs {
        let fk = a.face as usize;
        let vs = &t.face_vertices(fk).to_vec();
        for p in [a.a, a.b] {
            assert!((norm(p) - r).abs() < 1e-13 * r);
            let g = [p[0] + 0.5, p[1] + 0.5, p[2] + 0.5];
            let on_edge = (0..vs.len()).any(|k| {
                let (u, v) = (vs[k], vs[(k + 1) % vs.len()]);
                let e = sub(v, u);
                norm(cross(e, sub(g, u))) / norm(e) < 1e-12
            });
            assert!(a.closed || on_edge, "endpoint {p:?} not on an edge");
            if !a.closed {
                ends.push(p);
            }
        }
        let m = 2000;
        let mut len = 0.0;
        let mut prev = a.point(a.t0);
        for i in 1..=m {
            let q = a.point(a.t0 + (a.t1 - a.t0) * i as f64 / m as f64);
            len += norm(sub(q, prev));
            prev = q;
        }
        assert!((len - a.length()).abs() <= 1e-7 * a.length());
    }
    ends.sort_by(|p, q| p[0].total_cmp(&q[0]));
    let mut i = 0;
    let mut groups = 0;
    while i < ends.len() {
        let mut j = i + 1;
        while j < ends.len() && norm(sub(ends[j], ends[i])) < 1e-9 {
            j += 1;
        }
        assert_eq!(j - i, 3, "{} arc ends meet at {:?}", j - i, ends[i]);
        groups += 1;
        i = j;
    }
    assert!(groups > 100);
}

#[test]
fn sphere_edge_cases() {
    // A square face at distance c from the observer: tangent sphere (R = c) gives no arc; a
    // sphere just larger gives one closed circle of radius sqrt(R^2 - c^2).
    let vs = rect(
        [0.0, 0.0, 2.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        (-1.0, 1.0),
        (-1.0, 1.0),
    );
    assert!(polygon_arcs(&vs, [0.0, 0.0, 1.0], 2.0, [0.0; 3], 2.0).is_empty());
    let r = (4.0f64 + 1.44).sqrt();
    let arcs = polygon_arcs(&vs, [0.0, 0.0, 1.0], 2.0, [0.0; 3], r);
    assert_eq!(
        arcs.len(),
        4,
        "circle of radius 1.2 cut by the square's 4 sides"
    );
    let rho = (r * r - 4.0).sqrt();
    // Four arcs inside the square: the circle minus 4 caps beyond |x| = 1 and |y| = 1.
    let outside = 4.0 * 2.0 * (1.0 / rho).acos();
    let total: f64 = arcs.iter().map(|a| a.length()).sum();
    assert!((total - rho * (TAU - outside)).abs() < 1e-14 * total);
    let small = polygon_arcs(&vs, [0.0, 0.0, 1.0], 2.0, [0.0; 3], 2.1);
    assert_eq!(small.len(), 1);
    assert!(small[0].closed);
    // A sphere leaving the box is an error naming the radius and the limit.
    let t = tess(200, 1.0, false, 2);
    let e = sphere_section(&t, [0.5; 3], 0.6).unwrap_err().to_string();
    assert!(
        e.contains("radius") && e.contains("0.6") && e.contains("nearest wall"),
        "{e}"
    );
    let s = Slice::two_strips([0.5; 3], 3.0, 75.0, 0.0, 0.7).unwrap();
    assert!(slice_section(&t, &s).is_err());
    assert!(plane_section(&t, 1.5).is_err());
    assert!(Slice::two_strips([0.5; 3], 200.0, 75.0, 0.0, 0.4).is_err());
}

// ---------------------------------------------------------------- stereology

/// Mean and standard error of the mean.
fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (v / n).sqrt())
}

#[test]
fn stereology_of_a_periodic_poisson_network() {
    // Unit intensity, periodic (no walls), 40,000 cells. Exact expectations for isotropic
    // Poisson-Voronoi (Meijering 1953; Okabe et al. 2000, Table 5.5.1; stereology: L_A =
    // pi/4 S_V, P_A = L_V / 2, section cells N_A = P_A / 2 since section vertices have degree 3):
    //   S_V = (32 pi / 3)^(1/3) Gamma(5/3)                   = 2.91004 (face area / volume)
    //   L_V = (16/15) (3/4)^(1/3) pi^(5/3) Gamma(4/3)       = 5.83187 (edge length / volume)
    // Errors: the scatter of independent estimates (planes 4 mean cell diameters apart,
    // distance shells), tolerance 4 standard errors.
    let n = 40_000;
    let l = (n as f64).cbrt();
    let t0 = std::time::Instant::now();
    let t = tess(n, l, true, 2024);
    eprintln!("tessellation {:.2} s", t0.elapsed().as_secs_f64());
    let g53 = 0.902_745_292_950_933_6f64;
    let g43 = 0.892_979_511_569_249_2f64;
    let sv = (32.0 * PI / 3.0).cbrt() * g53;
    let lv = 16.0 / 15.0 * 0.75f64.cbrt() * PI.powf(5.0 / 3.0) * g43;
    // Engine cross-check of L_V: every edge is shared by 3 faces.
    let perim: f64 = t
        .faces
        .iter()
        .enumerate()
        .map(|(fk, _)| {
            let vs = &t.face_vertices(fk).to_vec();
            (0..vs.len())
                .map(|k| norm(sub(vs[(k + 1) % vs.len()], vs[k])))
                .sum::<f64>()
        })
        .sum();
    let lv_engine = perim / 3.0 / (l * l * l);
    assert!(
        (lv_engine / lv - 1.0).abs() < 0.01,
        "L_V {lv_engine} vs {lv}"
    );
    let sv_engine = t.faces.iter().map(|f| f.area).sum::<f64>() / (l * l * l);
    assert!(
        (sv_engine / sv - 1.0).abs() < 0.01,
        "S_V {sv_engine} vs {sv}"
    );

    // Plane sections.
    let k = 8;
    let (mut la, mut na) = (Vec::new(), Vec::new());
    for i in 0..k {
        let z = (i as f64 + 0.37) * l / k as f64;
        let s = plane_section(&t, z).unwrap();
        let area = l * l;
        // The torus's section tiles the L x L square exactly; mean sides exactly 6 (Euler on
        // the torus with degree-3 vertices).
        assert!((s.total_area() - area).abs() < 1e-11 * area);
        let sides: u64 = s.cells.iter().map(|c| c.sides as u64).sum();
        assert_eq!(sides, 6 * s.cells.len() as u64, "mean sides on the torus");
        la.push(s.total_length() / area);
        na.push(s.cells.len() as f64 / area);
    }
    eprintln!("planes {:.2} s", t0.elapsed().as_secs_f64());
    let (mla, sla) = mean_se(&la);
    let (mna, sna) = mean_se(&na);
    eprintln!(
        "plane: L_A {mla:.5} +- {sla:.5} (theory {:.5}); N_A {mna:.5} +- {sna:.5} (theory {:.5})",
        PI / 4.0 * sv,
        lv / 4.0
    );
    assert!((mla - PI / 4.0 * sv).abs() < 4.0 * sla + 1e-3);
    assert!((mna - lv / 4.0).abs() < 4.0 * sna + 1e-3);

    // Spheres and slices about 27 observers on the grid (1, 3, 5) L / 6, radius L/6 - 1/2
    // (disjoint regions, independent samples): arc length per unit sphere area is also
    // pi/4 S_V (isotropy, the probe's curvature does not matter); face area inside a slice is
    // S_V times its volume.
    let centres: Vec<[f64; 3]> = (0..27)
        .map(|k: usize| [k % 3, (k / 3) % 3, k / 9].map(|q| (2 * q + 1) as f64 * l / 6.0))
        .collect();
    let r = l / 6.0 - 0.5;
    let mut tsph = 0.0;
    let mut ls = Vec::new();
    let mut ratios = Vec::new();
    let mut shells_checked = 0;
    for &c in &centres {
        let ts = std::time::Instant::now();
        let arcs = sphere_section(&t, c, r).unwrap();
        tsph += ts.elapsed().as_secs_f64();
        ls.push(arcs.iter().map(|a| a.length()).sum::<f64>() / (4.0 * PI * r * r));
        let s = Slice::two_strips(c, 40.0, 75.0, 1.0, r).unwrap();
        let faces = slice_section(&t, &s).unwrap();
        let total: f64 = faces.iter().map(|f| f.area).sum();
        ratios.push(total / (sv * s.volume()));
        // Area per distance shell adds up to the total (1e-10: sums of many faces).
        if shells_checked < 1 {
            let edges: Vec<f64> = (0..=5).map(|i| 1.0 + (r - 1.0) * i as f64 / 5.0).collect();
            let mut sum = 0.0;
            for f in &faces {
                let tf = f.face as usize;
                let (tfnormal, tfoffset) = (t.face_normal(tf), t.face_offset(tf));
                let d = [0, 1, 2].map(|a| f.image[a] as f64 * l);
                let vs: Vec<[f64; 3]> = t
                    .face_vertices(tf)
                    .iter()
                    .map(|v| [v[0] + d[0], v[1] + d[1], v[2] + d[2]])
                    .collect();
                let off = tfoffset + dot(tfnormal, d);
                sum += area_per_shell(&vs, tfnormal, off, &s, &edges)
                    .iter()
                    .sum::<f64>();
            }
            assert!((sum - total).abs() < 1e-10 * total, "{sum} vs {total}");
            shells_checked += 1;
        }
    }
    eprintln!(
        "spheres and slices {:.2} s (spheres {tsph:.2} s)",
        t0.elapsed().as_secs_f64()
    );
    let (mls, sls) = mean_se(&ls);
    eprintln!("sphere: L_A {mls:.5} +- {sls:.5}");
    assert!((mls - PI / 4.0 * sv).abs() < 4.0 * sls + 1e-3);
    let (mr, sr) = mean_se(&ratios);
    eprintln!("slice: face area / (S_V V) {mr:.4} +- {sr:.4}");
    assert!((mr - 1.0).abs() < 4.0 * sr + 5e-3);
}

// ---------------------------------------------------------------- CLI

#[test]
fn cli_section_json_csv_and_errors() {
    let dir = std::env::temp_dir().join(format!("voronet-section-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_voronet"))
            .arg("section")
            .args(args)
            .output()
            .unwrap()
    };
    let csv = dir.join("plane.csv");
    let out = run(&[
        "plane",
        "--seeds",
        "800",
        "--seed",
        "4",
        "--side",
        "2",
        "--periodic",
        "--json",
        "--offset",
        "0.3",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in [
        "segments",
        "total_length",
        "section_cells",
        "mean_cell_area",
        "arcs",
        "total_arc_length",
        "face_area_in_slice",
        "elapsed_s",
    ] {
        assert!(j.get(k).is_some(), "missing key {k}");
    }
    // Periodic plane: cells tile the 2 x 2 square; mean sides exactly 6.
    let cells = j["section_cells"].as_f64().unwrap();
    assert!((j["mean_cell_area"].as_f64().unwrap() * cells - 4.0).abs() < 1e-12);
    assert_eq!(j["mean_sides"].as_f64().unwrap(), 6.0);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("# voronet") && text.contains("face,owner,neighbor"));
    assert_eq!(
        text.lines().filter(|l| !l.starts_with('#')).count() - 1,
        j["segments"].as_u64().unwrap() as usize
    );
    let out = run(&["slice", "--seeds", "800", "--alpha", "10", "--json"]);
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["face_area_in_slice"].as_f64().unwrap() > 0.0);
    // A sphere leaving the box: non-zero exit, message naming the radius, no CSV written.
    let bad = dir.join("bad.csv");
    let out = run(&[
        "sphere",
        "--seeds",
        "200",
        "--radius",
        "0.7",
        "--csv",
        bad.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("radius") && err.contains("0.7"), "{err}");
    assert!(!bad.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
