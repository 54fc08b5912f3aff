//! The exact plane-side predicate against Shewchuk's adaptive insphere (the `robust` crate):
//! the vertex of the bisectors of seed s with a, b, c is cut by the bisector with e exactly when
//! e lies strictly inside the sphere through s, a, b, c.

use rand::{Rng, SeedableRng};
use voronet::geometry::{Frame, Plane, PlaneId, Vertex, exact_side, side};

fn coord(p: [f64; 3]) -> robust::Coord3D<f64> {
    robust::Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Sign of "e inside the circumsphere of s, a, b, c" by robust::insphere.
fn insphere_sign(s: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3], e: [f64; 3]) -> i8 {
    let o = robust::orient3d(coord(s), coord(a), coord(b), coord(c));
    let v = if o > 0.0 {
        robust::insphere(coord(s), coord(a), coord(b), coord(c), coord(e))
    } else {
        robust::insphere(coord(a), coord(s), coord(b), coord(c), coord(e))
    };
    (v > 0.0) as i8 - (v < 0.0) as i8
}

fn check(pts: &[[f64; 3]; 5]) -> Option<i8> {
    let frame = Frame {
        seeds: pts,
        lo: [-10.0; 3],
        hi: [10.0; 3],
        period: [20.0; 3],
    };
    let b = |j: u32| PlaneId::Bisector { j, shift: [0; 3] };
    if robust::orient3d(coord(pts[0]), coord(pts[1]), coord(pts[2]), coord(pts[3])) == 0.0 {
        return None; // coplanar: no vertex
    }
    let planes: Vec<Plane> = (1..5).map(|j| Plane::new(&frame, 0, b(j))).collect();
    let v = Vertex::from_planes(&frame, 0, &planes[0], &planes[1], &planes[2])?;
    let ids = [b(1), b(2), b(3)];
    let filtered = side(&frame, 0, &v, ids, &planes[3]);
    let exact = exact_side(&frame, 0, ids, b(4));
    let reference = insphere_sign(pts[0], pts[1], pts[2], pts[3], pts[4]);
    assert_eq!(exact, reference, "exact predicate vs insphere on {pts:?}");
    assert_eq!(
        filtered, reference,
        "filtered predicate vs insphere on {pts:?}"
    );
    Some(reference)
}

#[test]
fn random_configurations_agree_with_insphere() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    for _ in 0..20_000 {
        let pts: [[f64; 3]; 5] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random::<f64>()));
        check(&pts);
    }
}

#[test]
fn near_cospherical_configurations_agree_with_insphere() {
    // Five points computed on a sphere with trigonometry: co-spherical up to rounding, so the
    // float value is pure noise and only an exact evaluation can give the sign.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
    let mut signs = [0usize; 3];
    for _ in 0..5_000 {
        let c: [f64; 3] = std::array::from_fn(|_| rng.random::<f64>());
        let r = 0.1 + rng.random::<f64>();
        let pts: [[f64; 3]; 5] = std::array::from_fn(|_| {
            let z: f64 = 2.0 * rng.random::<f64>() - 1.0;
            let phi: f64 = 2.0 * std::f64::consts::PI * rng.random::<f64>();
            let q = (1.0 - z * z).sqrt();
            [
                c[0] + r * q * phi.cos(),
                c[1] + r * q * phi.sin(),
                c[2] + r * z,
            ]
        });
        if let Some(s) = check(&pts) {
            signs[(s + 1) as usize] += 1;
        }
    }
    // Both strict signs occur (the rounding pushes points either way).
    assert!(signs[0] > 100 && signs[2] > 100, "{signs:?}");
}

#[test]
fn exactly_cospherical_configurations_give_zero() {
    // Cube corners with dyadic coordinates are exactly co-spherical.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    for _ in 0..2_000 {
        let o: [f64; 3] = std::array::from_fn(|_| (rng.random::<f64>() * 64.0).floor() / 64.0);
        let h = ((rng.random::<f64>() * 32.0).floor() + 1.0) / 128.0;
        let mut corners: Vec<[f64; 3]> = (0..8)
            .map(|k| {
                [
                    o[0] + if k & 1 == 1 { h } else { -h },
                    o[1] + if k & 2 == 2 { h } else { -h },
                    o[2] + if k & 4 == 4 { h } else { -h },
                ]
            })
            .collect();
        // shuffle and take 5
        for i in (1..8).rev() {
            let j = rng.random_range(0..=i);
            corners.swap(i, j);
        }
        let pts = [corners[0], corners[1], corners[2], corners[3], corners[4]];
        if let Some(s) = check(&pts) {
            assert_eq!(s, 0, "cube corners are co-spherical: {pts:?}");
        }
    }
}
