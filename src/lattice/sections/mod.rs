//! Lattice ("pixel") versions of the analytic sections (issue 4 item 4; SPEC sections 2-3), and
//! their agreement with the exact ones of [`crate::sections`].
//!
//! - Plane z = z0: a 2D grid of points in the plane, each labelled by its nearest seed. A face
//!   pixel of the section has an in-plane 4-neighbour with another label; the paper's
//!   criterion (6 neighbours, with the planes z0 +- spacing) is also kept, as in its cut_middle.
//! - Slice and spherical shell: the points of the 3D lattice inside
//!   [`Slice::contains`] or [`in_shell`] (half a spacing about the sphere), labelled with their
//!   6 neighbours by [`NearestSeed::label_points`]; face pixels by the paper's 6-neighbour rule.
//!
//! The comparison ([`Agreement`]) measures the distance of every face pixel to the exact
//! section of its own cell, the exact section's coverage by face pixels, the face-pixel count
//! against its first-order expectation, and the labels against the exact cells. Theory and
//! measured numbers: docs/sections.md, "Lattice cross-check".
//!
//! [`build`] makes the labelled lattices of the three sections; [`agreement`] compares them with
//! the exact sections.

use super::NearestSeed;
use super::crosscheck::distance_to_cell_faces;
use crate::error::{Error, Result};
use crate::sections::plane::PlaneSection;
use crate::sections::slice::{FaceInSlice, Slice};
use crate::sections::sphere::{Arc, in_shell};
use crate::sections::{FaceImage, V3, add, dot, norm, plane_basis, scale, sub, with_face};
use crate::tessellate::{Neighbor, Tessellation};
use rayon::prelude::*;
use std::f64::consts::{FRAC_1_SQRT_2, TAU};

mod agreement;
mod build;

pub use agreement::{Agreement, plane_agreement, shell_agreement, slice_agreement};
pub use build::{PlaneLattice, RegionLattice, plane_lattice, shell_lattice, slice_lattice};

const SQRT_3: f64 = 1.732_050_807_568_877_2;

/// Distances, in lattice spacings, at which the agreement fractions are reported: 1/sqrt(2)
/// bounds the plane section's distance to its face pixels, 1 the face pixels' distance to a
/// face, sqrt(3) (a lattice cube's diagonal) a face's distance to its face pixels in 3D
/// (docs/sections.md, "Lattice cross-check").
pub const RADII: [f64; 4] = [0.5, FRAC_1_SQRT_2, 1.0, SQRT_3];

/// Largest absolute component (the sup norm): a plane of unit normal `n` crosses a lattice
/// segment of length `delta` along axis a from points within `delta |n_a|` of it, so its face
/// pixels form a band of half-width `delta * sup(n)`.
pub(crate) fn sup_norm(n: &[f64]) -> f64 {
    n.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// How far `x` lies outside the exact cell `c` (the largest signed distance beyond its face
/// planes; <= 0 inside).
pub fn outside_cell(t: &Tessellation, c: usize, x: &V3) -> f64 {
    t.cell_faces(c)
        .iter()
        .map(|r| {
            let k = r.face as usize;
            let s = dot(t.face_normal(k), *x) - t.face_offset(k);
            if r.reversed { -s } else { s }
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Points farther than the rounding tolerance outside their label's exact cell (must be 0:
/// the label is the nearest seed, the cell is the set of points nearest to it).
fn label_disagreements(t: &Tessellation, points: &[V3], labels: &[u32]) -> u64 {
    points
        .par_iter()
        .zip(labels)
        .filter(|(x, l)| {
            // |n . x - offset| carries a few eps of |x| (and of the face's offset).
            let tol = 1e-9 * (norm(**x) + 1.0);
            outside_cell(t, **l as usize, x) > tol
        })
        .count() as u64
}
