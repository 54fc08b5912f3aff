//! The thick-face network of the paper's local analysis: the interior face polygons of a
//! walled tessellation grouped by cell, for exact point-to-nearest-face distances (the x of
//! the [`super::Thickness`] profile), and the preset network it is built on.

use crate::error::{Error, Result};
use crate::presets::NetworkPreset;
use crate::seeds::poisson;
use crate::tessellate::{Neighbor, Options, Tessellation};
use crate::vec3::{cross, dot, sub};

fn axpy(p: [f64; 3], t: f64, d: [f64; 3]) -> [f64; 3] {
    [p[0] + t * d[0], p[1] + t * d[1], p[2] + t * d[2]]
}
fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = sub(a, b);
    dot(d, d)
}

/// The point of the convex polygon `verts` (planar, unit normal `n`, either orientation)
/// nearest to `p`.
pub fn closest_point_on_polygon(p: [f64; 3], verts: &[[f64; 3]], n: [f64; 3]) -> [f64; 3] {
    let q = axpy(p, -dot(sub(p, verts[0]), n), n);
    let m = verts.len();
    let mut sign = 0.0f64;
    let mut inside = true;
    for k in 0..m {
        let (a, b) = (verts[k], verts[(k + 1) % m]);
        let s = dot(cross(sub(b, a), sub(q, a)), n);
        if s != 0.0 {
            if sign == 0.0 {
                sign = s.signum();
            } else if s.signum() != sign {
                inside = false;
                break;
            }
        }
    }
    if inside {
        return q;
    }
    let mut best = verts[0];
    let mut bd = f64::INFINITY;
    for k in 0..m {
        let (a, b) = (verts[k], verts[(k + 1) % m]);
        let ab = sub(b, a);
        let t = (dot(sub(p, a), ab) / dot(ab, ab)).clamp(0.0, 1.0);
        let c = axpy(a, t, ab);
        let d = dist2(p, c);
        if d < bd {
            bd = d;
            best = c;
        }
    }
    best
}

/// A face polygon and its unit normal.
type FacePolygon = (Vec<[f64; 3]>, [f64; 3]);

/// The interior faces (no walls) of a walled tessellation, grouped by cell, for exact
/// point-to-nearest-face distances.
pub struct FaceNetwork {
    seeds: Vec<[f64; 3]>,
    /// Per cell: (polygon, unit normal) of each non-wall face.
    cell_faces: Vec<Vec<FacePolygon>>,
}

impl FaceNetwork {
    /// From a walled tessellation of `seeds`.
    pub fn new(t: &Tessellation, seeds: &[[f64; 3]]) -> Result<FaceNetwork> {
        if t.domain.periodic {
            return Err(Error::param(
                "domain",
                "periodic",
                "thick faces need a walled box",
            ));
        }
        let cell_faces = (0..seeds.len())
            .map(|i| {
                t.cell_faces(i)
                    .iter()
                    .map(|r| r.face as usize)
                    .filter(|&k| matches!(t.faces[k].neighbor(), Neighbor::Cell(_)))
                    .map(|k| (t.face_vertices(k).to_vec(), t.face_normal(k)))
                    .collect()
            })
            .collect();
        Ok(FaceNetwork {
            seeds: seeds.to_vec(),
            cell_faces,
        })
    }

    /// The cell holding p (its nearest seed; a linear scan, meant for the few-seed local box).
    pub fn cell_of(&self, p: [f64; 3]) -> usize {
        let mut best = 0;
        let mut bd = f64::INFINITY;
        for (i, s) in self.seeds.iter().enumerate() {
            let d = dist2(p, *s);
            if d < bd {
                bd = d;
                best = i;
            }
        }
        best
    }

    /// Distance from p to the nearest face and the nearest face point. The nearest point of
    /// the face network lies on the boundary of p's own cell (any path to another face crosses
    /// it, and the box is convex so walls are never crossed). `None` for a one-cell network.
    pub fn nearest_face(&self, p: [f64; 3]) -> Option<(f64, [f64; 3])> {
        let c = self.cell_of(p);
        let mut best: Option<(f64, [f64; 3])> = None;
        for (poly, n) in &self.cell_faces[c] {
            let q = closest_point_on_polygon(p, poly, *n);
            let d = dist2(p, q);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, q));
            }
        }
        best.map(|(d, q)| (d.sqrt(), q))
    }
}

/// The network of the local analysis: `preset.seeds` Poisson seeds (RNG seed `seed`) in the
/// preset's seeded (walled) box, its exact tessellation and its face network.
pub fn local_network(
    preset: &NetworkPreset,
    seed: u64,
) -> Result<(Vec<[f64; 3]>, Tessellation, FaceNetwork)> {
    let domain = preset.seeded_box()?;
    let seeds = poisson(preset.seeds, &domain, seed);
    let t = Tessellation::new(&domain, &seeds, &Options::default())?;
    let net = FaceNetwork::new(&t, &seeds)?;
    Ok((seeds, t, net))
}
