//! The observer's tessellation (spade's 2D Voronoi) and the exact engine agree where they must:
//! seeds in one plane z = z0 make every 3D cell a prism over the 2D Voronoi cell, so a plane
//! section at any height is the 2D diagram. spade is the oracle for sections through coplanar
//! seeds.

use rand::{Rng, SeedableRng};
use voronet::surveys::observer::{polygon_area, voronoi_cells};
use voronet::{Domain, Options, Tessellation, plane_section};

fn coplanar_case(n: usize, seed: u64, side: f64, z0: f64, cut: f64) {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let xy: Vec<[f64; 2]> = (0..n)
        .map(|_| [side * rng.random::<f64>(), side * rng.random::<f64>()])
        .collect();
    let seeds: Vec<[f64; 3]> = xy.iter().map(|p| [p[0], p[1], z0]).collect();
    let d = Domain::cube(side, false).unwrap();
    let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
    let ps = plane_section(&t, cut).unwrap();
    let polys = voronoi_cells(&xy).unwrap();
    let mut compared = 0;
    for c in &ps.cells {
        let Some(poly) = &polys[c.cell as usize] else {
            continue;
        };
        // Only 2D cells that do not reach the square's walls (the section clips at the walls).
        let margin = 1e-9 * side;
        if !poly
            .iter()
            .all(|v| v.iter().all(|&x| x > margin && x < side - margin))
        {
            continue;
        }
        let a2 = polygon_area(poly);
        // Both areas come from float vertices of the same diagram: agreement to ~1e-12 of the
        // cell's size squared; 1e-9 relative leaves room for slivers.
        assert!(
            (c.area - a2).abs() <= 1e-9 * a2,
            "cell {}: section area {} vs spade {a2}",
            c.cell,
            c.area
        );
        assert_eq!(c.sides as usize, poly.len(), "sides of cell {}", c.cell);
        compared += 1;
    }
    // Most cells are interior: at least half of them were compared.
    assert!(compared * 2 >= n, "only {compared} of {n} cells compared");
    // Every site's 3D cell is a prism: its volume is the 2D area (clipped to the square) times
    // the box height, and the section areas tile the square.
    assert!((ps.total_area() - side * side).abs() < 1e-12 * side * side);
}

#[test]
fn sections_through_coplanar_seeds_are_the_2d_voronoi_diagram() {
    // Unit box, seeds at mid-height, cut below them.
    coplanar_case(300, 1, 1.0, 0.5, 0.3);
    // Non-dyadic side and scale, seeds on a non-dyadic height, cut above them.
    coplanar_case(500, 2, 0.3, 0.1, 0.27);
    coplanar_case(200, 3, 7.3e5, 1.1e5, 6.0e5);
}

#[test]
fn duplicate_or_non_finite_sites_are_errors() {
    let e = voronoi_cells(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 0.0]]).unwrap_err();
    assert!(e.to_string().contains("coincide"), "{e}");
    let e = voronoi_cells(&[[0.0, f64::NAN]]).unwrap_err();
    assert!(e.to_string().contains("finite"), "{e}");
}
