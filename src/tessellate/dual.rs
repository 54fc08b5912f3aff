//! The Delaunay-dual engine (opt-in, issue 13 sessions 10-12): every cell from the dual of an
//! exact Delaunay triangulation ([`crate::delaunay`]), triangulated by chunks: the box is cut
//! into boxes of grid blocks (a layout fixed by the seeds and the box), each chunk is
//! triangulated with its halo (the seeds and periodic images within a margin), its own cells
//! are computed and its triangulation freed; the chunks run in parallel. The cells the dual
//! does not certify are computed by the clipping engine: walled cells with a wall face (or, in
//! a box of one chunk, a hull neighbour) and cells whose star is exactly co-spherical are
//! clipped from the starting box by exactly their Delaunay neighbours' bisectors (no neighbour
//! search: a cell is the intersection of its Delaunay neighbours' half-spaces, and a certified
//! star's neighbours are the true ones); cells whose star is not certified inside the chunk's
//! halo (periodic: the imaged region; walled: its inner sides) take the clipping engine's own
//! neighbour search. docs/engine.md ("Session 12") and docs/exactness.md ("The Delaunay-dual
//! engine").

use super::grid::{Grid, SEEDS_PER_BLOCK};
use super::{
    CellRecord, Domain, Options, Summary, Tessellation, Units, Worker, full_chunks,
    records_of_cells, summary_of_cells,
};
#[cfg(test)]
use crate::cell::Polyhedron;
use crate::cell::{ErrorBounds, face_area_bound};
pub use crate::delaunay::DelaunayStats;
use crate::delaunay::{CellKind, Delaunay, Point, Region};
use crate::error::{Error, Result};
use crate::geometry::{Frame, Plane, PlaneId};

/// The halo of a chunk: the seeds (and periodic images) within this many mean seed spacings
/// of the chunk are triangulated with it (a cell is built from the dual only when every
/// circumsphere of its star lies inside that region; the others use the neighbour search, so
/// the margin is a speed parameter, not a correctness one; docs/engine.md, "Session 12").
const MARGIN_SPACINGS: f64 = 1.5;

/// The chunks' target size in seeds: the box is cut into about n / CHUNK_SEEDS boxes of grid
/// blocks (a layout fixed by the seeds and the box), each triangulated on its own with its
/// halo, its cells computed and its triangulation freed (docs/engine.md, "Session 12").
const CHUNK_SEEDS: f64 = 8192.0;

/// How the cells of a Delaunay-dual run were computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DualCounts {
    /// Cells built from the dual.
    pub dual: usize,
    /// Cells clipped from the box by their Delaunay neighbours (walls, hull, co-spherical).
    pub clipped: usize,
    /// Cells computed by the clipping engine's neighbour search (star not certified inside
    /// its chunk's halo).
    pub searched: usize,
    /// The chunks' triangulations, summed (points with their halos, tetrahedra, perturbed
    /// tests).
    pub delaunay: DelaunayStats,
}

/// One chunk's triangulation: its seeds and halo (local seed `k` is global seed `global[k]`,
/// ascending), freed when the chunk's cells are done.
pub(crate) struct ChunkTri {
    d: Delaunay,
    global: Vec<u32>,
}

impl ChunkTri {
    /// The global identity of a plane of the local triangulation.
    #[inline]
    fn global_id(&self, id: PlaneId) -> PlaneId {
        match id {
            PlaneId::Bisector { j, shift } => PlaneId::Bisector {
                j: self.global[j as usize],
                shift,
            },
            w => w,
        }
    }
}

/// The layout of a run: chunks of grid blocks (per axis the blocks `[b0, b1)`), their cells
/// one chunk after the other (`order`, cut at `bounds`; within a chunk in grid order).
struct Layout {
    order: Vec<u32>,
    bounds: Vec<usize>,
    blocks: Vec<[[usize; 2]; 3]>,
}

impl Layout {
    /// About n / `target` chunks shaped like the grid (per axis the blocks split evenly).
    fn new(grid: &Grid, target: f64) -> Layout {
        let dims = grid.dims;
        let edge = (target / SEEDS_PER_BLOCK).cbrt().max(1.0);
        let nch = dims.map(|d| ((d as f64 / edge).round() as usize).clamp(1, d));
        let cut = |c: usize, q: usize| dims[c] * q / nch[c];
        let mut order = Vec::with_capacity(grid.order().len());
        let mut bounds = vec![0];
        let mut blocks = Vec::new();
        for qz in 0..nch[2] {
            for qy in 0..nch[1] {
                for qx in 0..nch[0] {
                    let q = [qx, qy, qz];
                    let b: [[usize; 2]; 3] =
                        std::array::from_fn(|c| [cut(c, q[c]), cut(c, q[c] + 1)]);
                    for z in b[2][0]..b[2][1] {
                        for y in b[1][0]..b[1][1] {
                            for x in b[0][0]..b[0][1] {
                                order.extend_from_slice(grid.block_seeds([x, y, z]));
                            }
                        }
                    }
                    bounds.push(order.len());
                    blocks.push(b);
                }
            }
        }
        Layout {
            order,
            bounds,
            blocks,
        }
    }
}

/// The Delaunay-dual engine of one run: the validated seed grid (the chunks, the fallback's
/// neighbour search), the frame and the chunk layout. Each chunk is triangulated with its
/// halo by the worker that computes its cells ([`DualEngine::begin`]); every cell is then a
/// read-only query of that triangulation ([`DualEngine::cell`]).
struct DualEngine<'a> {
    domain: &'a Domain,
    seeds: &'a [[f64; 3]],
    frame: Frame<'a>,
    grid: Grid,
    margin: f64,
    layout: Layout,
    stats: std::sync::Mutex<DelaunayStats>,
}

impl<'a> DualEngine<'a> {
    fn new(domain: &'a Domain, seeds: &'a [[f64; 3]], target: f64) -> Result<DualEngine<'a>> {
        let grid = domain.validated_grid(seeds)?;
        let frame = domain.frame(seeds);
        let side = domain.side();
        let spacing = (domain.volume() / seeds.len().max(1) as f64).cbrt();
        let mut margin = MARGIN_SPACINGS * spacing;
        if domain.periodic {
            // images of at most one period
            margin = margin.min(side[0].min(side[1]).min(side[2]));
        }
        let layout = Layout::new(&grid, target);
        Ok(DualEngine {
            domain,
            seeds,
            frame,
            grid,
            margin,
            layout,
            stats: Default::default(),
        })
    }

    fn units(&self) -> Units<'_> {
        Units {
            order: &self.layout.order,
            bounds: self.layout.bounds.clone(),
        }
    }

    /// Triangulates chunk `k` with its halo: every seed (and, periodic, every image of one
    /// period) whose computed coordinates lie within the margin of the chunk's blocks,
    /// gathered from the blocks around the chunk.
    fn chunk(&self, k: usize) -> Result<ChunkTri> {
        let (domain, grid) = (self.domain, &self.grid);
        let b = self.layout.blocks[k];
        let (lo, hi, dims, periodic) = (domain.lo, domain.hi, grid.dims, domain.periodic);
        let period = domain.side();
        let m = self.margin;
        let mut region = Region {
            lo: [0.0; 3],
            hi: [0.0; 3],
            inner: [[false; 2]; 3],
        };
        let mut range = [[0i64; 2]; 3];
        for c in 0..3 {
            let (b0, b1) = (b[c][0], b[c][1]);
            let edge = |q: usize| {
                if q == 0 {
                    lo[c]
                } else if q == dims[c] {
                    hi[c]
                } else {
                    lo[c] + q as f64 * grid.block[c]
                }
            };
            region.lo[c] = edge(b0) - m;
            region.hi[c] = edge(b1) + m;
            region.inner[c] = [b0 > 0, b1 < dims[c]];
            // the blocks that may hold a point of the region: one more on each side for the
            // rounding of the block of a point
            let h = (m / grid.block[c]).ceil() as i64 + 1;
            let d = dims[c] as i64;
            let (mut r0, mut r1) = (b0 as i64 - h, b1 as i64 + h);
            if periodic {
                r0 = r0.max(-d);
                r1 = r1.min(2 * d);
            } else {
                r0 = r0.max(0);
                r1 = r1.min(d);
            }
            range[c] = [r0, r1];
        }
        let mut cands: Vec<(u32, [i8; 3])> = Vec::new();
        for z in range[2][0]..range[2][1] {
            for y in range[1][0]..range[1][1] {
                for x in range[0][0]..range[0][1] {
                    let q = [x, y, z];
                    let bb: [usize; 3] =
                        std::array::from_fn(|c| q[c].rem_euclid(dims[c] as i64) as usize);
                    let shift: [i8; 3] =
                        std::array::from_fn(|c| q[c].div_euclid(dims[c] as i64) as i8);
                    let own =
                        shift == [0; 3] && (0..3).all(|c| bb[c] >= b[c][0] && bb[c] < b[c][1]);
                    for &j in grid.block_seeds(bb) {
                        let p = self.seeds[j as usize];
                        let inside = (0..3).all(|c| {
                            let x = p[c] + shift[c] as f64 * period[c];
                            x >= region.lo[c] && x <= region.hi[c]
                        });
                        if inside {
                            cands.push((j, shift));
                        } else if own {
                            return Err(Error::Internal(format!(
                                "Delaunay chunks: seed {j} outside its chunk's region"
                            )));
                        }
                    }
                }
            }
        }
        // local seeds in ascending global order; each seed's own point first, then its
        // images in shift order (as the single triangulation lists them)
        cands.sort_unstable_by_key(|&(j, s)| (j, s != [0; 3], s));
        let mut global: Vec<u32> = Vec::new();
        let mut pts = Vec::with_capacity(cands.len());
        for &(j, shift) in &cands {
            if global.last() != Some(&j) {
                global.push(j);
            }
            pts.push(Point {
                j: (global.len() - 1) as u32,
                shift,
            });
        }
        drop(cands);
        let local: Vec<[f64; 3]> = global.iter().map(|&j| self.seeds[j as usize]).collect();
        let d = Delaunay::build_points(local, pts, lo, hi, periodic, region)?;
        {
            let mut s = self.stats.lock().unwrap_or_else(|e| e.into_inner());
            s.points += d.stats.points;
            s.tetrahedra += d.stats.tetrahedra;
            s.perturbed += d.stats.perturbed;
        }
        Ok(ChunkTri { d, global })
    }

    /// The per-unit set-up of the parallel drivers: chunk `k` triangulated into the worker
    /// (the previous chunk's triangulation freed first).
    fn begin(&self, k: usize, w: &mut Worker) -> Result<()> {
        w.tri = None;
        w.tri = Some(Box::new(self.chunk(k)?));
        Ok(())
    }

    /// Computes cell `i` (of the worker's chunk) into `w.poly` (counted in `w.kinds` by
    /// [`CellKind`]) and returns its clip count and kind; with `bounded`, also the rigorous
    /// error bounds of its vertices and face areas (docs/exactness.md).
    fn cell(
        &self,
        i: usize,
        w: &mut Worker,
        bounded: bool,
    ) -> Result<(usize, CellKind, Option<ErrorBounds>)> {
        let tri = w
            .tri
            .take()
            .ok_or_else(|| Error::Internal("Delaunay chunks: no triangulation".into()))?;
        let r = self.cell_in(&tri, i, w, bounded);
        w.tri = Some(tri);
        r
    }

    fn cell_in(
        &self,
        tri: &ChunkTri,
        i: usize,
        w: &mut Worker,
        bounded: bool,
    ) -> Result<(usize, CellKind, Option<ErrorBounds>)> {
        let (d, frame) = (&tri.d, &self.frame);
        let il = tri
            .global
            .binary_search(&(i as u32))
            .map_err(|_| Error::Internal(format!("Delaunay chunks: seed {i} not in its chunk")))?;
        let kind = d.cell(il, &mut w.dual, &mut w.poly)?;
        let mut bounds = None;
        let clips = match kind {
            CellKind::Dual => {
                w.kinds[0] += 1;
                for f in &mut w.poly.faces {
                    f.id = tri.global_id(f.id);
                }
                if bounded {
                    let vertex = d.vertex_errors(il, &w.dual);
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
                        w.cell.clip(frame, tri.global_id(d.plane_id(il, nb)));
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
    fn cell_fn(&self) -> impl super::CellFn + '_ {
        move |i, w| self.cell(i, w, false).map(|r| r.0)
    }

    /// The per-unit interface of the parallel drivers.
    fn begin_fn(&self) -> impl super::BeginFn + '_ {
        move |k, w| self.begin(k, w)
    }

    /// The counts of a run whose workers computed `kinds`.
    fn counts(&self, kinds: [usize; 3]) -> DualCounts {
        DualCounts {
            dual: kinds[0],
            clipped: kinds[1],
            searched: kinds[2],
            delaunay: *self.stats.lock().unwrap_or_else(|e| e.into_inner()),
        }
    }
}

/// Calls `f(i, cell, bounds, clips, kind)` for every seed, chunk by chunk (one thread), with
/// its cell computed by the Delaunay-dual engine with chunks of about `target` seeds; with
/// `bounded`, also the rigorous error bounds of its vertices and face areas
/// (docs/exactness.md). For the tests against the clipping engine.
#[cfg(test)]
pub(crate) fn for_each_cell(
    domain: &Domain,
    seeds: &[[f64; 3]],
    target: f64,
    bounded: bool,
    mut f: impl FnMut(usize, &Polyhedron, Option<&ErrorBounds>, usize, CellKind),
) -> Result<DualCounts> {
    let eng = DualEngine::new(domain, seeds, target)?;
    let mut w = Worker::new();
    let units = eng.units();
    for k in 0..units.len() {
        eng.begin(k, &mut w)?;
        for &i in units.get(k) {
            let i = i as usize;
            let (clips, kind, bounds) = eng.cell(i, &mut w, bounded)?;
            f(i, &w.poly, bounds.as_ref(), clips, kind);
        }
    }
    Ok(eng.counts(w.kinds))
}

/// As [`super::cell_statistics`], with the Delaunay-dual engine: the box cut into chunks of
/// grid blocks, each triangulated with its halo and its cells computed by one worker, the
/// chunks in parallel (rayon's current pool; the layout depends on the seeds and the box
/// only, so the results are identical for any thread count): per-cell records (seed order)
/// and the summary. The summary's sums are exact, so it equals the clipping engine's up to
/// the last bits of the cells' own measures (the same cells, the same faces, volumes and
/// areas within the bounds of docs/exactness.md), except `mean_clips`, which counts only the
/// clips of the cells the dual did not build.
pub fn delaunay_cell_statistics(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
) -> Result<(Vec<CellRecord>, Summary, DualCounts)> {
    statistics_in(domain, seeds, opts, CHUNK_SEEDS)
}

fn statistics_in(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
    target: f64,
) -> Result<(Vec<CellRecord>, Summary, DualCounts)> {
    let eng = DualEngine::new(domain, seeds, target)?;
    let (cells, sums, kinds) =
        records_of_cells(seeds, &eng.units(), opts, eng.begin_fn(), eng.cell_fn())?;
    Ok((cells, sums.summary(domain), eng.counts(kinds)))
}

/// As [`super::summary_only`], with the Delaunay-dual engine (nothing per cell is kept; the
/// chunks in parallel as in [`delaunay_cell_statistics`]).
pub fn delaunay_summary(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
) -> Result<(Summary, DualCounts)> {
    summary_in(domain, seeds, opts, CHUNK_SEEDS)
}

fn summary_in(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
    target: f64,
) -> Result<(Summary, DualCounts)> {
    let eng = DualEngine::new(domain, seeds, target)?;
    let (sums, kinds) = summary_of_cells(seeds, &eng.units(), opts, eng.begin_fn(), eng.cell_fn())?;
    Ok((sums.summary(domain), eng.counts(kinds)))
}

/// As [`Tessellation::new`] (faces stored once, shared by their two cells), with the
/// Delaunay-dual engine: the chunks in parallel as in [`delaunay_cell_statistics`], each
/// chunk's faces stored in its own buffers (a cell's owned faces in key order), so the faces
/// are those of the clipping engine (the same plane identities) in the chunks' order.
pub fn delaunay_tessellation(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
) -> Result<(Tessellation, DualCounts)> {
    tessellation_in(domain, seeds, opts, CHUNK_SEEDS)
}

fn tessellation_in(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
    target: f64,
) -> Result<(Tessellation, DualCounts)> {
    let eng = DualEngine::new(domain, seeds, target)?;
    let fc = full_chunks(seeds, &eng.units(), opts, eng.begin_fn(), eng.cell_fn())?;
    let counts = eng.counts(fc.kinds);
    // the grid's points are freed here, before the references
    let DualEngine { layout, .. } = eng;
    let t = Tessellation::assemble(domain, seeds, layout.order, fc)?;
    Ok((t, counts))
}

#[cfg(test)]
mod tests;
