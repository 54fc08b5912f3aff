//! A chosen subset of cells computed from a subset of the seeds: the hook of the distributed
//! mode (`crate::distributed`, docs/distributed.md).
//!
//! The grid must have the single-process geometry (`Grid::with_dims`, or `Grid::windowed` to a
//! window of the blocks, with the dims of `Grid::dims_for` for the *global* seed count), and the seeds must be indexed in an order
//! that preserves the global index order. A cell is then bit-identical to the single-process
//! one whenever every block of the Chebyshev shells it searched (`last_shell` around its
//! block) holds exactly the seeds it holds in the global grid: the search visits the same
//! blocks in the same order, gathers the same candidates in the same order (same keys, seed
//! indices mapped monotonically), so every sort, batch split, clip and stopping decision is the
//! same. The caller checks that condition.

use super::grid::Grid;
use super::{
    CellRecord, Domain, Neighbor, Worker, emit_faces, face_normal_of, plane_offset, record,
};
use rayon::prelude::*;

/// One owned face of a computed cell, with its polygon (global coordinates, owner's frame).
#[derive(Debug, Clone, PartialEq)]
pub struct SubsetFace {
    pub neighbor: Neighbor,
    pub shift: [i8; 3],
    pub normal: [f64; 3],
    pub offset: f64,
    pub area: f64,
    pub vertices: Vec<[f64; 3]>,
}

/// A computed cell: its record (ids are indices into the given seeds), the last Chebyshev
/// shell of blocks its neighbour search visited, and (if asked) its owned faces in the order
/// of the single-process tessellation.
#[derive(Debug, Clone, PartialEq)]
pub struct SubsetCell {
    pub record: CellRecord,
    pub last_shell: i64,
    pub home: [usize; 3],
    pub faces: Vec<SubsetFace>,
}

/// Cells per parallel work unit (each cell is independent, so any split gives the same cells).
const UNIT: usize = 256;

/// Computes the cells `ids` (indices into `seeds`) with `grid` (which must bucket exactly
/// `seeds`), in parallel; the result is in the order of `ids`.
pub fn compute(
    domain: &Domain,
    seeds: &[[f64; 3]],
    grid: &Grid,
    ids: &[u32],
    with_faces: bool,
) -> Vec<SubsetCell> {
    let frame = domain.frame(seeds);
    ids.par_chunks(UNIT)
        .map_init(Worker::new, |w, part| {
            let mut out = Vec::with_capacity(part.len());
            let (mut others, mut faces, mut vertices, mut indices) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for &i in part {
                let i = i as usize;
                let mut last_shell = 0;
                let clips = grid.build_cell_traced(
                    domain,
                    &frame,
                    i,
                    &mut w.cell,
                    &mut w.cand,
                    &mut last_shell,
                );
                w.cell.finish_into(&frame, &mut w.poly);
                let rec = record(i, seeds[i], &w.poly, clips);
                let mut owned = Vec::new();
                if with_faces {
                    others.clear();
                    faces.clear();
                    vertices.clear();
                    indices.clear();
                    emit_faces(
                        i,
                        seeds[i],
                        &w.poly,
                        &mut w.order,
                        &mut w.vmap,
                        &mut others,
                        &mut faces,
                        &mut vertices,
                        &mut indices,
                    );
                    owned = faces
                        .iter()
                        .enumerate()
                        .map(|(k, f)| {
                            let end = faces
                                .get(k + 1)
                                .map_or(indices.len(), |g| g.istart as usize);
                            let vs: Vec<[f64; 3]> = indices[f.istart as usize..end]
                                .iter()
                                .map(|&v| vertices[v as usize])
                                .collect();
                            let normal = face_normal_of(&frame, i, f.plane_id());
                            SubsetFace {
                                neighbor: f.neighbor(),
                                shift: f.shift,
                                normal,
                                offset: plane_offset(normal, vs[0]),
                                area: f.area,
                                vertices: vs,
                            }
                        })
                        .collect();
                }
                out.push(SubsetCell {
                    record: rec,
                    last_shell,
                    home: grid.block_of(&seeds[i]),
                    faces: owned,
                });
            }
            out
        })
        .collect::<Vec<Vec<SubsetCell>>>()
        .into_iter()
        .flatten() // moves the cells (`concat` would clone every face polygon)
        .collect()
}
