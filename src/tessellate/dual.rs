//! The Delaunay-dual engine (opt-in, issue 13 session 10): every cell from the dual of one
//! exact Delaunay triangulation ([`crate::delaunay`]), except the cells the dual does not
//! certify, which the clipping engine computes: walled cells with a wall face or a hull
//! neighbour and cells whose star is exactly co-spherical are clipped from the starting box by
//! exactly their Delaunay neighbours' bisectors (no neighbour search: a cell is the
//! intersection of its Delaunay neighbours' half-spaces); periodic cells whose star is not
//! certified inside the imaged region take the clipping engine's own neighbour search.
//! docs/engine.md and docs/exactness.md ("The Delaunay-dual engine").

use super::grid::Grid;
use super::{
    CellFn, CellRecord, Domain, Options, Summary, Tessellation, Worker, full_chunks,
    records_of_cells, summary_of_cells,
};
#[cfg(test)]
use crate::cell::Polyhedron;
use crate::cell::{ErrorBounds, face_area_bound};
pub use crate::delaunay::DelaunayStats;
use crate::delaunay::{CellKind, Delaunay};
use crate::error::Result;
use crate::geometry::{Frame, Plane};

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

/// The Delaunay-dual engine of one run: the validated seed grid (the fallback's neighbour
/// search and the cells' order), the frame and the triangulation, built once (serially); every
/// cell is then a read-only query ([`DualEngine::cell`]), so cells run in parallel, each worker
/// with its own scratch.
struct DualEngine<'a> {
    domain: &'a Domain,
    frame: Frame<'a>,
    grid: Grid,
    d: Delaunay,
}

impl<'a> DualEngine<'a> {
    fn new(domain: &'a Domain, seeds: &'a [[f64; 3]]) -> Result<DualEngine<'a>> {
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
        Ok(DualEngine {
            domain,
            frame,
            grid,
            d,
        })
    }

    /// Computes cell `i` into `w.poly` (counted in `w.kinds` by [`CellKind`]) and returns its
    /// clip count and kind; with `bounded`, also the rigorous error bounds of its vertices and
    /// face areas (docs/exactness.md).
    fn cell(
        &self,
        i: usize,
        w: &mut Worker,
        bounded: bool,
    ) -> Result<(usize, CellKind, Option<ErrorBounds>)> {
        let (d, frame) = (&self.d, &self.frame);
        let kind = d.cell(i, &mut w.dual, &mut w.poly)?;
        let mut bounds = None;
        let clips = match kind {
            CellKind::Dual => {
                w.kinds[0] += 1;
                if bounded {
                    let vertex = d.vertex_errors(i, &w.dual);
                    let p = &w.poly;
                    let area = (0..p.faces.len())
                        .map(|k| {
                            let f = &p.faces[k];
                            let pl = Plane::new(frame, i, f.id);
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
                w.kinds[1] += 1;
                if self.domain.periodic {
                    w.cell.reset_periodic(frame, i);
                } else {
                    w.cell.reset_walled(frame, i);
                }
                let mut clips = 0;
                for &nb in &w.dual.nbrs {
                    if !d.is_super(nb) {
                        w.cell.clip(frame, d.plane_id(i, nb));
                        clips += 1;
                    }
                }
                clips
            }
            CellKind::Search => {
                w.kinds[2] += 1;
                self.grid
                    .build_cell(self.domain, frame, i, &mut w.cell, &mut w.cand)
            }
        };
        if kind != CellKind::Dual {
            if bounded {
                let (p, b) = w.cell.finish_bounded(frame);
                w.poly = p;
                bounds = Some(b);
            } else {
                w.cell.finish_into(frame, &mut w.poly);
            }
        }
        Ok((clips, kind, bounds))
    }

    /// The per-cell interface of the parallel drivers.
    fn cell_fn(&self) -> impl CellFn + '_ {
        move |i, w| self.cell(i, w, false).map(|r| r.0)
    }

    /// The counts of a run whose workers computed `kinds`.
    fn counts(&self, kinds: [usize; 3]) -> DualCounts {
        DualCounts {
            dual: kinds[0],
            clipped: kinds[1],
            searched: kinds[2],
            delaunay: self.d.stats,
        }
    }
}

/// Calls `f(i, cell, bounds, clips, kind)` for every seed, in seed order (one thread), with its
/// cell computed by the Delaunay-dual engine; with `bounded`, also the rigorous error bounds of
/// its vertices and face areas (docs/exactness.md). For the tests against the clipping engine.
#[cfg(test)]
pub(crate) fn for_each_cell(
    domain: &Domain,
    seeds: &[[f64; 3]],
    bounded: bool,
    mut f: impl FnMut(usize, &Polyhedron, Option<&ErrorBounds>, usize, CellKind),
) -> Result<DualCounts> {
    let eng = DualEngine::new(domain, seeds)?;
    let mut w = Worker::new();
    for i in 0..seeds.len() {
        let (clips, kind, bounds) = eng.cell(i, &mut w, bounded)?;
        f(i, &w.poly, bounds.as_ref(), clips, kind);
    }
    Ok(eng.counts(w.kinds))
}

/// As [`super::cell_statistics`], with the Delaunay-dual engine: the triangulation built once
/// (serially), then the cells in parallel (rayon's current pool; fixed chunks of the grid
/// order, results identical for any thread count): per-cell records (seed order) and the
/// summary. The summary's sums are exact, so it equals the clipping engine's up to the last
/// bits of the cells' own measures (the same cells, the same faces, volumes and areas within
/// the bounds of docs/exactness.md), except `mean_clips`, which counts only the clips of the
/// cells the dual did not build.
pub fn delaunay_cell_statistics(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
) -> Result<(Vec<CellRecord>, Summary, DualCounts)> {
    let eng = DualEngine::new(domain, seeds)?;
    let (cells, sums, kinds) = records_of_cells(seeds, eng.grid.order(), opts, eng.cell_fn())?;
    Ok((cells, sums.summary(domain), eng.counts(kinds)))
}

/// As [`super::summary_only`], with the Delaunay-dual engine (nothing per cell is kept; the
/// cells in parallel as in [`delaunay_cell_statistics`]).
pub fn delaunay_summary(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
) -> Result<(Summary, DualCounts)> {
    let eng = DualEngine::new(domain, seeds)?;
    let (sums, kinds) = summary_of_cells(seeds, eng.grid.order(), opts, eng.cell_fn())?;
    Ok((sums.summary(domain), eng.counts(kinds)))
}

/// As [`Tessellation::new`] (faces stored once, shared by their two cells, in the same order:
/// cells in the same chunks of the grid order, a cell's owned faces in key order), with the
/// Delaunay-dual engine: the triangulation built once (serially), the cells in parallel, and
/// the triangulation freed before the face references are resolved.
pub fn delaunay_tessellation(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
) -> Result<(Tessellation, DualCounts)> {
    let eng = DualEngine::new(domain, seeds)?;
    let fc = full_chunks(seeds, eng.grid.order(), opts, eng.cell_fn())?;
    let counts = eng.counts(fc.kinds);
    // the triangulation and the grid's points are freed here, before the references
    let order = eng.grid.into_order();
    let t = Tessellation::assemble(domain, seeds, order, fc)?;
    Ok((t, counts))
}

#[cfg(test)]
mod tests;
