//! The tessellation: every cell built independently (in parallel, deterministic order) from its
//! neighbours, and the faces stored once, shared by their two cells.
//!
//! A face between cells `i < j` is owned by `i`; a wall face by its cell; in a periodic box a
//! face between a cell and its own image is owned with the positive shift. Faces are stored in
//! the owner's frame (global coordinates, for periodic boxes unwrapped around the owner's seed).

pub mod grid;
mod handles;
pub mod subset;
pub use handles::{CellId, CellView, FaceId, FaceView};

use crate::cell::{ConvexCell, Polyhedron};
use crate::error::{Error, Result};
use crate::geometry::{Frame, MAX_COORD, MAX_PERIODIC_ASPECT, MIN_SIDE, PlaneId};
use grid::{Candidate, Grid};
use rayon::prelude::*;

/// Most seeds a tessellation takes: seed ids are `u32`, with `u32::MAX` reserved.
pub const MAX_SEEDS: usize = u32::MAX as usize - 1;

/// The one check of a seed count (used by [`Domain::validate`], and by
/// [`crate::seeds::try_poisson`] for every command that generates seeds): at least one, at
/// most [`MAX_SEEDS`]. Here, not in `seeds`, so that `seeds` depends on `tessellate` only.
pub fn check_seed_count(n: usize) -> Result<()> {
    if n == 0 {
        return Err(Error::param("seeds", n, "at least one seed is needed"));
    }
    if n > MAX_SEEDS {
        return Err(Error::param(
            "seeds",
            n,
            format!("at most {MAX_SEEDS} seeds are supported (seed ids are 32-bit)"),
        ));
    }
    Ok(())
}

/// The box holding the seeds: walled (cells clipped by the walls) or periodic in x, y and z.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Domain {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub periodic: bool,
}

impl Domain {
    /// The cube [0, side]^3.
    pub fn cube(side: f64, periodic: bool) -> Result<Domain> {
        Domain::new([0.0; 3], [side; 3], periodic)
    }

    /// A box with finite `lo < hi` on every axis, inside the supported range (see
    /// [`Domain::check`]).
    pub fn new(lo: [f64; 3], hi: [f64; 3], periodic: bool) -> Result<Domain> {
        let d = Domain { lo, hi, periodic };
        d.check()?;
        Ok(d)
    }

    /// Checks that the box is inside the range the exact engine supports: on every axis finite
    /// bounds with lo < hi, |lo|, |hi| <= 2^128 (about 3.4e38) and hi - lo >= 2^-128 (about
    /// 2.9e-39); a periodic box also has its longest side at most 64 times its shortest. In
    /// this range no floating-point quantity of the engine overflows and the filters stay
    /// certified (derivation in docs/exactness.md, "Supported input range").
    pub fn check(&self) -> Result<()> {
        let (lo, hi) = (self.lo, self.hi);
        let axis = ["x", "y", "z"];
        for c in 0..3 {
            if !(lo[c].is_finite() && hi[c].is_finite() && lo[c] < hi[c]) {
                return Err(Error::param(
                    "box",
                    format!("[{}, {}] on axis {}", lo[c], hi[c], axis[c]),
                    "bounds must be finite with lo < hi",
                ));
            }
            let side = hi[c] - lo[c];
            if lo[c].abs() > MAX_COORD || hi[c].abs() > MAX_COORD || !(side >= MIN_SIDE) {
                return Err(Error::param(
                    "box",
                    format!("[{:e}, {:e}] on axis {}", lo[c], hi[c], axis[c]),
                    format!(
                        "outside the supported range: bounds within [-2^128, 2^128] \
                         (+-{MAX_COORD:.3e}) and sides at least 2^-128 ({MIN_SIDE:.3e}); \
                         rescale the input (docs/exactness.md)"
                    ),
                ));
            }
        }
        if self.periodic {
            let s = self.side();
            let (mn, mx) = (s[0].min(s[1]).min(s[2]), s[0].max(s[1]).max(s[2]));
            if mx > MAX_PERIODIC_ASPECT * mn {
                return Err(Error::param(
                    "box",
                    format!("sides {:e} x {:e} x {:e}", s[0], s[1], s[2]),
                    format!(
                        "a periodic box's longest side may be at most {MAX_PERIODIC_ASPECT} \
                         times its shortest (periodic image shifts are bounded)"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Side lengths.
    pub fn side(&self) -> [f64; 3] {
        [
            self.hi[0] - self.lo[0],
            self.hi[1] - self.lo[1],
            self.hi[2] - self.lo[2],
        ]
    }

    /// Volume of the box.
    pub fn volume(&self) -> f64 {
        let s = self.side();
        s[0] * s[1] * s[2]
    }

    fn frame<'a>(&self, seeds: &'a [[f64; 3]]) -> Frame<'a> {
        Frame {
            seeds,
            lo: self.lo,
            hi: self.hi,
            period: self.side(),
        }
    }

    /// Why point `p` is not a valid seed of this box (finite, inside the box, half-open
    /// [lo, hi) when periodic), or `None` if it is.
    pub fn point_problem(&self, p: &[f64; 3]) -> Option<String> {
        for c in 0..3 {
            let x = p[c];
            let inside = if self.periodic {
                x >= self.lo[c] && x < self.hi[c]
            } else {
                x >= self.lo[c] && x <= self.hi[c]
            };
            if !x.is_finite() || !inside {
                return Some(format!(
                    "coordinate {} = {x}, outside the box [{}, {}{}",
                    ["x", "y", "z"][c],
                    self.lo[c],
                    self.hi[c],
                    if self.periodic {
                        ") (periodic boxes are half-open)"
                    } else {
                        "]"
                    }
                ));
            }
        }
        None
    }

    /// Checks the box ([`Domain::check`]) and the seeds: at most [`MAX_SEEDS`],
    /// finite, inside the box (half-open [lo, hi) when periodic), no duplicates (the error
    /// names both indices: the duplicate with the smallest index).
    pub fn validate(&self, seeds: &[[f64; 3]]) -> Result<()> {
        // the block index only: no copy of the points is held while validating
        self.validated_index(seeds).map(|_| ())
    }

    /// As [`Domain::validate`], returning the seed grid it builds for the duplicate check (the
    /// engine's entry points use it for the neighbour search).
    pub fn validated_grid(&self, seeds: &[[f64; 3]]) -> Result<Grid> {
        let mut grid = self.validated_index(seeds)?;
        grid.fill_points(seeds);
        Ok(grid)
    }

    /// The checks of [`Domain::validate`], returning the grid's block index (no points).
    fn validated_index(&self, seeds: &[[f64; 3]]) -> Result<Grid> {
        self.check()?;
        if seeds.is_empty() {
            return Err(Error::Input("no seeds: at least one is needed".into()));
        }
        check_seed_count(seeds.len())?;
        for (i, p) in seeds.iter().enumerate() {
            if let Some(why) = self.point_problem(p) {
                return Err(Error::Input(format!("seed {i} has {why}")));
            }
        }
        let grid = Grid::index(self, seeds);
        if let Some((a, b)) = grid.duplicate(seeds) {
            let p = seeds[a as usize];
            return Err(Error::Input(format!(
                "duplicate seeds {a} and {b} at ({}, {}, {})",
                p[0], p[1], p[2]
            )));
        }
        Ok(grid)
    }
}

/// What lies on the other side of a face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
pub enum Neighbor {
    /// Another cell (or, periodic, an image of a cell) by seed index.
    Cell(u32),
    /// A wall of the box: axis 0..3, `high` for the upper wall.
    Wall { axis: u8, high: bool },
}

impl Neighbor {
    /// The neighbour as one integer (the faces CSV's `neighbor`): a cell id, or a wall as
    /// -(1 + 2 axis + high), i.e. -1..-6.
    pub fn code(self) -> i64 {
        match self {
            Neighbor::Cell(j) => j as i64,
            Neighbor::Wall { axis, high } => -(1 + 2 * axis as i64 + high as i64),
        }
    }

    /// The neighbour of a [`Neighbor::code`], or `None` for a value no neighbour has.
    pub fn from_code(k: i64) -> Option<Neighbor> {
        match k {
            0.. => u32::try_from(k).ok().map(Neighbor::Cell),
            -6..=-1 => Some(Neighbor::Wall {
                axis: ((-k - 1) / 2) as u8,
                high: (-k - 1) % 2 == 1,
            }),
            _ => None,
        }
    }
}

/// A face stored once: owner cell, neighbour, polygon and plane (in the owner's frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    pub owner: u32,
    pub neighbor: Neighbor,
    /// Periodic image of the neighbour seen from the owner (zero in walled boxes).
    pub shift: [i8; 3],
    /// Unit normal pointing out of the owner's cell.
    pub normal: [f64; 3],
    /// Plane offset: normal . x = offset for points x of the face.
    pub offset: f64,
    pub area: f64,
    vstart: u32,
    vlen: u32,
}

/// A reference from a cell to one of its faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaceRef {
    pub face: u32,
    /// True when the cell is not the owner (the polygon is seen from the other side).
    pub reversed: bool,
}

/// Per-cell results.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CellRecord {
    pub id: u32,
    pub volume: f64,
    /// Centroid in global coordinates (periodic: unwrapped around the seed).
    pub centroid: [f64; 3],
    /// Surface area.
    pub area: f64,
    pub faces: u32,
    pub vertices: u32,
    pub edges: u32,
    /// Number of neighbour seeds tried (clips attempted).
    pub clips: u32,
}

impl CellRecord {
    const EMPTY: CellRecord = CellRecord {
        id: u32::MAX,
        volume: 0.0,
        centroid: [0.0; 3],
        area: 0.0,
        faces: 0,
        vertices: 0,
        edges: 0,
        clips: 0,
    };
}

/// Summary statistics of a tessellation (deterministic for any thread count).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Summary {
    pub cells: usize,
    pub box_volume: f64,
    pub total_volume: f64,
    pub mean_faces: f64,
    pub var_faces: f64,
    pub mean_volume: f64,
    /// Variance of volume / mean volume.
    pub var_norm_volume: f64,
    /// Mean cell surface area.
    pub mean_area: f64,
    pub mean_vertices: f64,
    pub mean_clips: f64,
}

/// Options for a tessellation run.
#[derive(Clone, Copy, Default)]
pub struct Options<'a> {
    /// Called with the number of cells finished so far (from worker threads).
    pub progress: Option<&'a (dyn Fn(usize) + Sync)>,
}

/// The full tessellation with shared faces.
#[derive(Debug, Clone)]
pub struct Tessellation {
    pub domain: Domain,
    pub cells: Vec<CellRecord>,
    pub faces: Faces,
    /// Face polygons, in the per-chunk buffers the workers filled (no merge copy); `vbase[c]`
    /// is the global index of the first vertex of part `c` ([`Face`] keeps global indices).
    vparts: Vec<Vec<[f64; 3]>>,
    vbase: Vec<u32>,
    cell_face_start: Vec<u32>,
    cell_faces: Vec<FaceRef>,
    summary: Summary,
}

/// The faces of a tessellation, kept in the per-chunk buffers the workers filled (merging them
/// into one vector would copy every face and double the peak memory). Indexed by a global face
/// id (chunks in order); `iter`, `par_iter`, indexing and `len` behave as for a `Vec<Face>`.
#[derive(Debug, Clone, Default)]
pub struct Faces {
    parts: Vec<Vec<Face>>,
    /// Global id of the first face of each part, then the total.
    base: Vec<u32>,
}

impl Faces {
    fn new(parts: Vec<Vec<Face>>) -> Faces {
        let mut base = Vec::with_capacity(parts.len() + 1);
        let mut acc = 0u32;
        for p in &parts {
            base.push(acc);
            acc += p.len() as u32;
        }
        base.push(acc);
        Faces { parts, base }
    }

    /// Number of faces.
    pub fn len(&self) -> usize {
        self.base.last().copied().unwrap_or(0) as usize
    }

    /// True when there is no face.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Face `k`, or `None` past the end.
    pub fn get(&self, k: usize) -> Option<&Face> {
        if k >= self.len() {
            return None;
        }
        // the last part starting at or before k (empty parts share their base with the next)
        let c = self.base.partition_point(|&b| b as usize <= k) - 1;
        self.parts[c].get(k - self.base[c] as usize)
    }

    /// The faces in id order.
    pub fn iter(&self) -> std::iter::Flatten<std::slice::Iter<'_, Vec<Face>>> {
        self.parts.iter().flatten()
    }

    /// The faces in id order, in parallel (indexed: `enumerate` gives the face ids).
    pub fn par_iter(&self) -> impl IndexedParallelIterator<Item = &Face> + '_ {
        (0..self.len()).into_par_iter().map(move |k| &self[k])
    }

    /// Faces `start..start + len`, which must lie in one part (a cell's owned faces do).
    fn run(&self, start: u32, len: u32) -> &[Face] {
        if len == 0 {
            return &[];
        }
        let c = self.base.partition_point(|&b| b <= start) - 1;
        let at = (start - self.base[c]) as usize;
        &self.parts[c][at..at + len as usize]
    }

    fn bytes(&self) -> usize {
        self.parts
            .iter()
            .map(|p| p.capacity() * std::mem::size_of::<Face>())
            .sum::<usize>()
            + self.parts.capacity() * std::mem::size_of::<Vec<Face>>()
            + self.base.capacity() * 4
    }
}

impl std::ops::Index<usize> for Faces {
    type Output = Face;
    fn index(&self, k: usize) -> &Face {
        match self.get(k) {
            Some(f) => f,
            None => panic!("face {k} out of range ({} faces)", self.len()),
        }
    }
}

/// Equal when the faces are equal in id order (however the parts are split).
impl PartialEq for Faces {
    fn eq(&self, other: &Faces) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

impl<'a> IntoIterator for &'a Faces {
    type Item = &'a Face;
    type IntoIter = std::iter::Flatten<std::slice::Iter<'a, Vec<Face>>>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// Cells per parallel work unit (fixed, so results do not depend on the thread count).
const CHUNK: usize = 512;

struct Worker {
    cell: ConvexCell,
    cand: Vec<Candidate>,
    poly: Polyhedron,
    /// A cell's faces by [`PlaneId::sort_key`]: (key, face index).
    order: Vec<(u64, u32)>,
}

impl Worker {
    fn new() -> Self {
        Worker {
            cell: ConvexCell::new(),
            cand: Vec::with_capacity(256),
            poly: Polyhedron::default(),
            order: Vec::new(),
        }
    }
}

fn record(i: usize, seed: [f64; 3], p: &Polyhedron, clips: usize) -> CellRecord {
    CellRecord {
        id: i as u32,
        volume: p.volume,
        centroid: [
            seed[0] + p.centroid[0],
            seed[1] + p.centroid[1],
            seed[2] + p.centroid[2],
        ],
        area: p.area,
        faces: p.faces.len() as u32,
        vertices: p.vertices.len() as u32,
        edges: p.edges as u32,
        clips: clips as u32,
    }
}

/// Computes one cell on its own (for oracles, sections and tests).
pub fn compute_cell(domain: &Domain, seeds: &[[f64; 3]], grid: &Grid, i: usize) -> Polyhedron {
    let frame = domain.frame(seeds);
    let mut w = Worker::new();
    grid.build_cell(domain, &frame, i, &mut w.cell, &mut w.cand);
    w.cell.finish(&frame)
}

fn neighbor_of(id: PlaneId) -> (Neighbor, [i8; 3]) {
    match id {
        PlaneId::Bisector { j, shift } => (Neighbor::Cell(j), shift),
        PlaneId::Wall { axis, high } => (Neighbor::Wall { axis, high }, [0; 3]),
    }
}

/// The plane identity of a stored face, as seen from its owner.
fn face_key(f: &Face) -> PlaneId {
    match f.neighbor {
        Neighbor::Cell(j) => PlaneId::Bisector { j, shift: f.shift },
        Neighbor::Wall { axis, high } => PlaneId::Wall { axis, high },
    }
}

fn owns(i: u32, id: PlaneId) -> bool {
    match id {
        PlaneId::Wall { .. } => true,
        PlaneId::Bisector { j, shift } => {
            j > i || (j == i && shift.iter().find(|&&s| s != 0).is_some_and(|&s| s > 0))
        }
    }
}

/// Appends the face keys of cell `i` (seed `s`, polyhedron `p`) in key order to `refs`
/// (owned or not), and its owned faces to `faces` with their polygons (global coordinates) to
/// `vertices` (`vstart` relative to that buffer).
fn emit_faces(
    i: usize,
    s: [f64; 3],
    p: &Polyhedron,
    order: &mut Vec<(u64, u32)>,
    refs: &mut Vec<(bool, PlaneId)>,
    faces: &mut Vec<Face>,
    vertices: &mut Vec<[f64; 3]>,
) {
    order.clear();
    order.extend(
        p.faces
            .iter()
            .enumerate()
            .map(|(k, f)| (f.id.sort_key(), k as u32)),
    );
    // keys are distinct (a cell has one face per plane)
    order.sort_unstable();
    for &(_, k) in order.iter() {
        let k = k as usize;
        let f = &p.faces[k];
        let own = owns(i as u32, f.id);
        refs.push((own, f.id));
        if own {
            let (neighbor, shift) = neighbor_of(f.id);
            let vstart = vertices.len() as u32;
            for &v in p.polygon(k) {
                let q = p.vertices[v as usize];
                vertices.push([s[0] + q[0], s[1] + q[1], s[2] + q[2]]);
            }
            let x0 = vertices[vstart as usize];
            let offset = f.normal[0] * x0[0] + f.normal[1] * x0[1] + f.normal[2] * x0[2];
            faces.push(Face {
                owner: i as u32,
                neighbor,
                shift,
                normal: f.normal,
                offset,
                area: f.area,
                vstart,
                vlen: f.len,
            });
        }
    }
}

struct Chunk {
    cells: Vec<CellRecord>,
    faces: Vec<Face>,
    vertices: Vec<[f64; 3]>,
    /// Per cell: its face keys in polyhedron order, owned or not.
    refs: Vec<(bool, PlaneId)>,
    ref_start: Vec<u32>,
    sums: Sums,
}

/// Runs `f` over fixed chunks of `order` (seed ids in grid order, so that neighbouring cells
/// are computed together and their seeds stay in cache), in parallel, results in chunk order.
fn run_chunks<T: Send>(
    order: &[u32],
    opts: &Options,
    f: impl Fn(&[u32], &mut Worker) -> T + Sync + Send,
) -> Vec<T> {
    let done = std::sync::atomic::AtomicUsize::new(0);
    order
        .par_chunks(CHUNK)
        .map_init(Worker::new, |w, ids| {
            let out = f(ids, w);
            if let Some(p) = opts.progress {
                p(done.fetch_add(ids.len(), std::sync::atomic::Ordering::Relaxed) + ids.len());
            }
            out
        })
        .collect()
}

/// Running sums of per-cell quantities. Every mode sums cells in the same fixed chunks (grid
/// order) and combines the chunks in order, so summaries are bit-identical across modes and
/// thread counts.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: usize,
    v: f64,
    v2: f64,
    f: f64,
    f2: f64,
    a: f64,
    vert: f64,
    clips: f64,
}

impl Sums {
    fn add(&mut self, c: &CellRecord) {
        self.n += 1;
        self.v += c.volume;
        self.v2 += c.volume * c.volume;
        self.f += c.faces as f64;
        self.f2 += (c.faces as f64) * (c.faces as f64);
        self.a += c.area;
        self.vert += c.vertices as f64;
        self.clips += c.clips as f64;
    }

    fn merge(mut self, o: &Sums) -> Sums {
        self.n += o.n;
        self.v += o.v;
        self.v2 += o.v2;
        self.f += o.f;
        self.f2 += o.f2;
        self.a += o.a;
        self.vert += o.vert;
        self.clips += o.clips;
        self
    }

    fn summary(&self, domain: &Domain) -> Summary {
        let nf = self.n as f64;
        let mv = self.v / nf;
        let mf = self.f / nf;
        Summary {
            cells: self.n,
            box_volume: domain.volume(),
            total_volume: self.v,
            mean_faces: mf,
            var_faces: self.f2 / nf - mf * mf,
            mean_volume: mv,
            var_norm_volume: self.v2 / nf / (mv * mv) - 1.0,
            mean_area: self.a / nf,
            mean_vertices: self.vert / nf,
            mean_clips: self.clips / nf,
        }
    }
}

fn total(domain: &Domain, parts: impl Iterator<Item = Sums>) -> Summary {
    parts
        .fold(Sums::default(), |acc, s| acc.merge(&s))
        .summary(domain)
}

/// The summary of per-cell records given in grid order ([`Grid::order`]): summed in the same
/// chunks as every tessellation mode, so it is bit-identical to theirs.
pub fn summary_of_ordered(domain: &Domain, cells: &[CellRecord]) -> Summary {
    total(
        domain,
        cells.chunks(CHUNK).map(|ch| {
            let mut sums = Sums::default();
            ch.iter().for_each(|c| sums.add(c));
            sums
        }),
    )
}

/// Streaming summary: statistics only; neither faces nor per-cell records are kept, so memory
/// is the seeds and the grid (about 60 bytes per seed).
pub fn summary_only(domain: &Domain, seeds: &[[f64; 3]], opts: &Options) -> Result<Summary> {
    let grid = domain.validated_grid(seeds)?;
    let frame = domain.frame(seeds);
    let parts = run_chunks(grid.order(), opts, |ids, w| {
        let mut sums = Sums::default();
        for &i in ids {
            let i = i as usize;
            let clips = grid.build_cell(domain, &frame, i, &mut w.cell, &mut w.cand);
            w.cell.finish_into(&frame, &mut w.poly);
            sums.add(&record(i, seeds[i], &w.poly, clips));
        }
        sums
    });
    Ok(total(domain, parts.into_iter()))
}

/// Streaming mode: per-cell records and summary statistics, without keeping any face.
pub fn cell_statistics(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
) -> Result<(Vec<CellRecord>, Summary)> {
    let grid = domain.validated_grid(seeds)?;
    let frame = domain.frame(seeds);
    let chunks = run_chunks(grid.order(), opts, |ids, w| {
        let recs: Vec<CellRecord> = ids
            .iter()
            .map(|&i| {
                let i = i as usize;
                let clips = grid.build_cell(domain, &frame, i, &mut w.cell, &mut w.cand);
                w.cell.finish_into(&frame, &mut w.poly);
                record(i, seeds[i], &w.poly, clips)
            })
            .collect();
        let mut sums = Sums::default();
        recs.iter().for_each(|c| sums.add(c));
        (recs, sums)
    });
    let summary = total(domain, chunks.iter().map(|c| c.1));
    let mut cells = vec![CellRecord::EMPTY; seeds.len()];
    for (recs, _) in chunks {
        for c in recs {
            let id = c.id as usize;
            cells[id] = c;
        }
    }
    Ok((cells, summary))
}

impl Tessellation {
    /// Builds the full tessellation with shared faces.
    pub fn new(domain: &Domain, seeds: &[[f64; 3]], opts: &Options) -> Result<Tessellation> {
        let grid = domain.validated_grid(seeds)?;
        let frame = domain.frame(seeds);
        let chunks = run_chunks(grid.order(), opts, |ids, w| {
            // Reserved for a Poisson chunk (about 7.8 owned faces of 5 vertices and 15.5
            // references per cell), so growth rarely copies; shrunk to the length at the end.
            let n = ids.len();
            let mut ch = Chunk {
                cells: Vec::with_capacity(n),
                faces: Vec::with_capacity(n * 17 / 2),
                vertices: Vec::with_capacity(n * 42),
                refs: Vec::with_capacity(n * 17),
                ref_start: vec![0],
                sums: Sums::default(),
            };
            for &i in ids {
                let i = i as usize;
                let clips = grid.build_cell(domain, &frame, i, &mut w.cell, &mut w.cand);
                w.cell.finish_into(&frame, &mut w.poly);
                let p = &w.poly;
                let s = seeds[i];
                let rec = record(i, s, p, clips);
                ch.sums.add(&rec);
                ch.cells.push(rec);
                emit_faces(
                    i,
                    s,
                    p,
                    &mut w.order,
                    &mut ch.refs,
                    &mut ch.faces,
                    &mut ch.vertices,
                );
                ch.ref_start.push(ch.refs.len() as u32);
            }
            // The buffers are kept as the final storage: no growth slack.
            ch.faces.shrink_to_fit();
            ch.vertices.shrink_to_fit();
            ch
        });
        // The chunks' face and vertex buffers become the storage (no copy); per-cell tables are
        // indexed by seed id.
        let n = seeds.len();
        let summary = total(domain, chunks.iter().map(|c| c.sums));
        let mut cells = vec![CellRecord::EMPTY; n];
        // per cell: (first owned face, owned count) and (chunk, offset of its keys)
        let mut owned: Vec<(u32, u32)> = vec![(0, 0); n];
        let mut refs_at: Vec<(u32, u32)> = vec![(0, 0); n];
        let mut fparts = Vec::with_capacity(chunks.len());
        let mut vparts = Vec::with_capacity(chunks.len());
        let mut vbase = Vec::with_capacity(chunks.len() + 1);
        let mut keys = Vec::with_capacity(chunks.len());
        let (mut fi, mut vi) = (0u32, 0u32);
        for (ci, ch) in chunks.into_iter().enumerate() {
            // owned faces of each cell are contiguous and in key order
            for (c, rec) in ch.cells.iter().enumerate() {
                let id = rec.id as usize;
                let r = &ch.refs[ch.ref_start[c] as usize..ch.ref_start[c + 1] as usize];
                let k = r.iter().filter(|x| x.0).count() as u32;
                owned[id] = (fi, k);
                fi += k;
                refs_at[id] = (ci as u32, ch.ref_start[c]);
                cells[id] = *rec;
            }
            let mut faces = ch.faces;
            for f in &mut faces {
                f.vstart += vi;
            }
            vbase.push(vi);
            vi += ch.vertices.len() as u32;
            fparts.push(faces);
            vparts.push(ch.vertices);
            keys.push(ch.refs);
        }
        vbase.push(vi);
        let faces = Faces::new(fparts);
        // Resolve references, in seed-id order: each cell independently (in parallel, fixed
        // blocks of cells, each written into its own range of the final table, so the result
        // does not depend on threads).
        let mut cell_face_start = Vec::with_capacity(n + 1);
        cell_face_start.push(0u32);
        let mut acc = 0u32;
        for rec in &cells {
            acc += rec.faces;
            cell_face_start.push(acc);
        }
        let resolve = |i: usize, out: &mut [FaceRef]| -> Result<()> {
            let mut own_k = owned[i].0;
            let (ci, at) = refs_at[i];
            let at = at as usize;
            let mine = &keys[ci as usize][at..at + cells[i].faces as usize];
            for (slot, &(own, id)) in out.iter_mut().zip(mine) {
                if own {
                    *slot = FaceRef {
                        face: own_k,
                        reversed: false,
                    };
                    own_k += 1;
                } else {
                    let PlaneId::Bisector { j, shift } = id else {
                        unreachable!("walls are always owned")
                    };
                    let back = PlaneId::Bisector {
                        j: i as u32,
                        shift: [-shift[0], -shift[1], -shift[2]],
                    };
                    let (start, len) = owned[j as usize];
                    // the owned faces of a cell are contiguous in one part, in key order
                    let pos = faces
                        .run(start, len)
                        .binary_search_by(|f| face_key(f).cmp(&back));
                    match pos {
                        Ok(p) => {
                            *slot = FaceRef {
                                face: start + p as u32,
                                reversed: true,
                            }
                        }
                        Err(_) => {
                            return Err(Error::Input(format!(
                                "internal inconsistency: cell {i} has a face with cell {j} that cell {j} does not have"
                            )));
                        }
                    }
                }
            }
            Ok(())
        };
        const BLOCK: usize = 4096;
        let mut cell_faces = vec![
            FaceRef {
                face: 0,
                reversed: false
            };
            acc as usize
        ];
        let mut slices: Vec<(std::ops::Range<usize>, &mut [FaceRef])> =
            Vec::with_capacity(n.div_ceil(BLOCK));
        let mut rest: &mut [FaceRef] = &mut cell_faces;
        for b in 0..n.div_ceil(BLOCK) {
            let (lo, hi) = (b * BLOCK, ((b + 1) * BLOCK).min(n));
            let len = (cell_face_start[hi] - cell_face_start[lo]) as usize;
            let (head, tail) = rest.split_at_mut(len);
            slices.push((lo..hi, head));
            rest = tail;
        }
        slices
            .into_par_iter()
            .try_for_each(|(ids, out)| -> Result<()> {
                let mut at = 0;
                for i in ids {
                    let k = cells[i].faces as usize;
                    resolve(i, &mut out[at..at + k])?;
                    at += k;
                }
                Ok(())
            })?;
        drop(keys);
        Ok(Tessellation {
            domain: *domain,
            cells,
            faces,
            vparts,
            vbase,
            cell_face_start,
            cell_faces,
            summary,
        })
    }

    /// A part of a tessellation: the given owned faces only (owner ids global, each cell's
    /// owned faces contiguous and in key order, as in the full tessellation), no cells and no
    /// references; the summary is that of no cell. The distributed face sampler's view of
    /// the faces one rank holds.
    #[cfg(any(feature = "mpi", test))]
    pub(crate) fn from_owned_faces(
        domain: &Domain,
        owned: impl IntoIterator<Item = (u32, subset::SubsetFace)>,
    ) -> Tessellation {
        let (mut faces, mut vertices) = (Vec::new(), Vec::new());
        for (owner, f) in owned {
            faces.push(Face {
                owner,
                neighbor: f.neighbor,
                shift: f.shift,
                normal: f.normal,
                offset: f.offset,
                area: f.area,
                vstart: vertices.len() as u32,
                vlen: f.vertices.len() as u32,
            });
            vertices.extend_from_slice(&f.vertices);
        }
        let nv = vertices.len() as u32;
        Tessellation {
            domain: *domain,
            cells: Vec::new(),
            faces: Faces::new(vec![faces]),
            vparts: vec![vertices],
            vbase: vec![0, nv],
            cell_face_start: vec![0],
            cell_faces: Vec::new(),
            summary: total(domain, std::iter::empty()),
        }
    }

    /// Summary statistics.
    pub fn summary(&self) -> Summary {
        self.summary
    }

    /// The polygon of a face (owner's orientation: counter-clockwise seen from outside the owner).
    pub fn face_vertices(&self, f: &Face) -> &[[f64; 3]] {
        // the part holding global vertex index vstart (every polygon lies in one part)
        let c = self.vbase.partition_point(|&b| b <= f.vstart) - 1;
        let at = (f.vstart - self.vbase[c]) as usize;
        &self.vparts[c][at..at + f.vlen as usize]
    }

    /// The faces of cell `i`.
    pub fn cell_faces(&self, i: usize) -> &[FaceRef] {
        &self.cell_faces[self.cell_face_start[i] as usize..self.cell_face_start[i + 1] as usize]
    }

    /// Bytes held by the tessellation (cells, faces, vertices, references).
    pub fn bytes(&self) -> usize {
        self.cells.capacity() * std::mem::size_of::<CellRecord>()
            + self.faces.bytes()
            + self.vparts.iter().map(|p| p.capacity() * 24).sum::<usize>()
            + self.vparts.capacity() * std::mem::size_of::<Vec<[f64; 3]>>()
            + self.vbase.capacity() * 4
            + self.cell_face_start.capacity() * 4
            + self.cell_faces.capacity() * std::mem::size_of::<FaceRef>()
    }
}
