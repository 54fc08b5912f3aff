//! The Delaunay-dual engine (opt-in, issue 13 session 10): every cell from the dual of one
//! exact Delaunay triangulation ([`crate::delaunay`]), except the cells the dual does not
//! certify, which the clipping engine computes: walled cells with a wall face or a hull
//! neighbour and cells whose star is exactly co-spherical are clipped from the starting box by
//! exactly their Delaunay neighbours' bisectors (no neighbour search: a cell is the
//! intersection of its Delaunay neighbours' half-spaces); periodic cells whose star is not
//! certified inside the imaged region take the clipping engine's own neighbour search.
//! docs/engine.md and docs/exactness.md ("The Delaunay-dual engine").

use super::{CellRecord, Domain, Options, Summary, Sums, Worker, record};
use crate::cell::{ErrorBounds, Polyhedron, face_area_bound};
pub use crate::delaunay::DelaunayStats;
use crate::delaunay::{CellKind, CellScratch, Delaunay};
use crate::error::Result;
use crate::geometry::Plane;

/// Periodic boxes: the images within this many mean seed spacings of the box are
/// triangulated (a cell is built from the dual only when every circumsphere of its star lies
/// inside that region; the others use the neighbour search, so the margin is a speed
/// parameter, not a correctness one).
const MARGIN_SPACINGS: f64 = 1.5;

/// How the cells of a Delaunay-dual run were computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DualCounts {
    /// Cells built from the dual.
    pub dual: usize,
    /// Cells clipped from the box by their Delaunay neighbours (walls, hull, co-spherical).
    pub clipped: usize,
    /// Cells computed by the clipping engine's neighbour search (periodic, uncertified star).
    pub searched: usize,
    pub delaunay: DelaunayStats,
}

/// Calls `f(i, cell, bounds, clips, kind)` for every seed, in seed order, with its cell
/// computed by the Delaunay-dual engine; with `bounded`, also the rigorous error bounds of its
/// vertices and face areas (docs/exactness.md).
pub(crate) fn for_each_cell(
    domain: &Domain,
    seeds: &[[f64; 3]],
    bounded: bool,
    mut f: impl FnMut(usize, &Polyhedron, Option<&ErrorBounds>, usize, CellKind),
) -> Result<DualCounts> {
    let grid = domain.validated_grid(seeds)?;
    let frame = domain.frame(seeds);
    let margin = if domain.periodic {
        let side = domain.side();
        let spacing = (domain.volume() / seeds.len().max(1) as f64).cbrt();
        (MARGIN_SPACINGS * spacing).min(side[0].min(side[1]).min(side[2]))
    } else {
        0.0
    };
    let d = Delaunay::build(seeds, domain.lo, domain.hi, domain.periodic, margin)?;
    let mut counts = DualCounts {
        delaunay: d.stats,
        ..Default::default()
    };
    let mut sc = CellScratch::default();
    let mut w = Worker::new();
    for i in 0..seeds.len() {
        let kind = d.cell(i, &mut sc, &mut w.poly)?;
        let mut bounds = None;
        let clips = match kind {
            CellKind::Dual => {
                counts.dual += 1;
                if bounded {
                    let vertex = d.vertex_errors(i, &sc);
                    let p = &w.poly;
                    let area = (0..p.faces.len())
                        .map(|k| {
                            let f = &p.faces[k];
                            let pl = Plane::new(&frame, i, f.id);
                            face_area_bound(
                                &p.vertices,
                                p.polygon(k),
                                &vertex,
                                &pl.n,
                                &pl.m,
                                f.normal,
                            )
                        })
                        .collect();
                    bounds = Some(ErrorBounds { vertex, area });
                }
                0
            }
            CellKind::Clip => {
                counts.clipped += 1;
                if domain.periodic {
                    w.cell.reset_periodic(&frame, i);
                } else {
                    w.cell.reset_walled(&frame, i);
                }
                let mut clips = 0;
                for &nb in &sc.nbrs {
                    if !d.is_super(nb) {
                        w.cell.clip(&frame, d.plane_id(i, nb));
                        clips += 1;
                    }
                }
                clips
            }
            CellKind::Search => {
                counts.searched += 1;
                grid.build_cell(domain, &frame, i, &mut w.cell, &mut w.cand)
            }
        };
        if kind != CellKind::Dual {
            if bounded {
                let (p, b) = w.cell.finish_bounded(&frame);
                w.poly = p;
                bounds = Some(b);
            } else {
                w.cell.finish_into(&frame, &mut w.poly);
            }
        }
        f(i, &w.poly, bounds.as_ref(), clips, kind);
    }
    Ok(counts)
}

/// As [`super::cell_statistics`], with the Delaunay-dual engine (one thread; opt-in, first
/// step): per-cell records (seed order) and the summary. The summary's sums are exact, so
/// it equals the clipping engine's up to the last bits of the cells' own measures (the same
/// cells, the same faces, volumes and areas within the bounds of docs/exactness.md), except
/// `mean_clips`, which counts only the clips of the cells the dual did not build.
pub fn delaunay_cell_statistics(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
) -> Result<(Vec<CellRecord>, Summary, DualCounts)> {
    let mut cells = Vec::with_capacity(seeds.len());
    let mut sums = Sums::default();
    let counts = for_each_cell(domain, seeds, false, |i, p, _, clips, _| {
        let r = record(i, seeds[i], p, clips);
        sums.add(&r);
        cells.push(r);
        if let Some(pr) = opts.progress
            && (i + 1) % 4096 == 0
        {
            pr(i + 1);
        }
    })?;
    Ok((cells, sums.summary(domain), counts))
}

/// As [`super::summary_only`], with the Delaunay-dual engine (nothing per cell is kept).
pub fn delaunay_summary(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
) -> Result<(Summary, DualCounts)> {
    let mut sums = Sums::default();
    let counts = for_each_cell(domain, seeds, false, |i, p, _, clips, _| {
        sums.add(&record(i, seeds[i], p, clips));
        if let Some(pr) = opts.progress
            && (i + 1) % 4096 == 0
        {
            pr(i + 1);
        }
    })?;
    Ok((sums.summary(domain), counts))
}

#[cfg(test)]
mod tests;
