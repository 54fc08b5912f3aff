//! Figures of the lattice ("pixel") method over the exact sections: the plane, slice and shell
//! overlays ([`crate::lattice::sections`] computes the lattices).

use crate::lattice::sections::{PlaneLattice, RegionLattice};
use crate::sections::plane::PlaneSection;
use crate::sections::slice::{FaceInSlice, Slice};
use crate::sections::sphere::Arc;
use crate::sections::{V3, norm, sub};

const FACE_COLOR: plotters::style::RGBColor = plotters::style::RGBColor(0, 90, 200);

/// Overlay of the plane lattice on the exact plane cut, in the square of half-width `half`
/// about `centre`: in-plane face pixels (blue), the paper's extra 6-neighbour face pixels
/// (orange: faces nearly parallel to the plane) and the exact segments (black).
pub fn plane_overlay(
    section: &PlaneSection,
    lat: &PlaneLattice,
    centre: [f64; 2],
    half: f64,
    title: &str,
    unit: &str,
) -> super::sections::LinesPlot {
    use super::sections::{Dots, plane_figure};
    let mut fig = plane_figure(section, centre, &[], half, title, unit);
    let m = 1.05 * half;
    let (mut own, mut extra) = (Vec::new(), Vec::new());
    for (n, (&f, &fp)) in lat.face.iter().zip(&lat.face_paper).enumerate() {
        let x = lat.point(n % lat.pixels, n / lat.pixels);
        if (x[0] - centre[0]).abs() > m || (x[1] - centre[1]).abs() > m {
            continue;
        }
        if f {
            own.push((x[0], x[1]));
        } else if fp {
            extra.push((x[0], x[1]));
        }
    }
    let size = if 2.0 * half / lat.spacing < 150.0 {
        2
    } else {
        1
    };
    fig.dots = vec![
        Dots {
            label: "face pixels (in-plane 4-neighbours)".into(),
            points: own,
            color: FACE_COLOR,
            size,
        },
        Dots {
            label: "extra face pixels of the paper's 6-neighbour rule".into(),
            points: extra,
            color: plotters::style::RGBColor(240, 140, 0),
            size,
        },
    ];
    fig.line_label = "exact section V_p(2,3)".into();
    fig
}

/// Overlay of the slice lattice's face pixels (projected on X-Y) on the exact slice cut, in
/// the whole slice or in a zoom window ((x0, x1), (y0, y1)).
pub fn slice_overlay(
    faces: &[FaceInSlice],
    s: &Slice,
    reg: &RegionLattice,
    zoom: Option<((f64, f64), (f64, f64))>,
    title: &str,
    unit: &str,
) -> super::sections::LinesPlot {
    use super::sections::{Dots, slice_figure};
    let mut fig = slice_figure(faces, s, title, unit);
    if let Some(w) = zoom {
        fig.window = w;
    }
    let ((x0, x1), (y0, y1)) = fig.window;
    let points: Vec<(f64, f64)> = (0..reg.index.len())
        .filter(|&m| reg.face[m])
        .map(|m| {
            let x = reg.point(m);
            (x[0], x[1])
        })
        .filter(|q| q.0 >= x0 && q.0 <= x1 && q.1 >= y0 && q.1 <= y1)
        .collect();
    let size = if (x1 - x0) / reg.lattice.spacing < 150.0 {
        2
    } else {
        1
    };
    fig.dots = vec![Dots {
        label: "lattice face pixels in the slice (projected)".into(),
        points,
        color: FACE_COLOR,
        size,
    }];
    fig.line_label = "exact boundary of faces ∩ slice".into();
    fig
}

/// Hammer-Aitoff map of the shell lattice's face pixels (directions seen from the observer)
/// over the exact arcs of the sphere section.
pub fn shell_overlay(
    arcs: &[Arc],
    observer: V3,
    reg: &RegionLattice,
    title: &str,
    note: &str,
) -> super::sky::SkyMap {
    let mut map = super::sections::sphere_map(arcs, title, note, 1.0);
    map.curves_over_points = true;
    for c in &mut map.curves {
        c.color = plotters::style::RGBColor(0, 0, 0);
    }
    let lon_lat = (0..reg.index.len())
        .filter(|&m| reg.face[m])
        .map(|m| {
            let x = sub(reg.point(m), observer);
            (
                x[1].atan2(x[0]).to_degrees(),
                (x[2] / norm(x)).clamp(-1.0, 1.0).asin().to_degrees(),
            )
        })
        .collect();
    map.points.push(super::sky::SkyPoints {
        label: "lattice face pixels in the shell |r - R| <= spacing/2".into(),
        lon_lat,
        color: plotters::style::RGBColor(240, 120, 0),
        size: 1,
    });
    map
}
