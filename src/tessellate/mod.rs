//! The tessellation: every cell built independently (in parallel, deterministic order) from its
//! neighbours, and the faces stored once, shared by their two cells.
//!
//! A face between cells `i < j` is owned by `i`; a wall face by its cell; in a periodic box a
//! face between a cell and its own image is owned with the positive shift. Faces are stored in
//! the owner's frame (global coordinates, for periodic boxes unwrapped around the owner's seed).

pub mod dual;
pub mod grid;
mod handles;
pub mod subset;
pub use handles::{CellId, CellView, FaceId, FaceView};

use crate::cell::{ConvexCell, Polyhedron};
use crate::error::{Error, Result};
use crate::geometry::{Frame, MAX_COORD, MAX_PERIODIC_ASPECT, MIN_SIDE, PlaneId};
use crate::numeric::exact_sum::ExactSum;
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
    ///
    /// ```
    /// use voronet::Domain;
    /// // Any finite box with lo < hi, offset and non-dyadic sides included.
    /// let d = Domain::new([-1.5, 1e6, 0.1], [-1.2, 1e6 + 0.7, 0.55], true)?;
    /// assert!((d.volume() - 0.3 * 0.7 * 0.45).abs() < 1e-9);
    /// assert!(Domain::new([0.0; 3], [1.0, 0.0, 1.0], false).is_err()); // an empty axis
    /// assert!(Domain::new([0.0; 3], [1e70; 3], false).is_err()); // beyond the supported 2^128
    /// // A periodic box's sides may differ by at most a factor 64.
    /// assert!(Domain::new([0.0; 3], [1.0, 1.0, 100.0], true).is_err());
    /// # Ok::<(), voronet::Error>(())
    /// ```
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

/// A face stored once: owner cell, neighbour, area (24 bytes). The polygon
/// ([`Tessellation::face_vertices`]), the unit normal ([`Tessellation::face_normal`]) and the
/// plane offset ([`Tessellation::face_offset`]) are read through the tessellation: polygons
/// are index lists into each owner cell's vertices (every Voronoi vertex of a cell stored once,
/// shared by its faces), and the normal is recomputed from the seeds, bit for bit as the
/// engine computed it.
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    pub owner: u32,
    /// Periodic image of the neighbour seen from the owner (zero in walled boxes).
    pub shift: [i8; 3],
    /// Neighbour: a wall when `wall != 0` (then `nb` is 2 axis + high), else cell `nb`.
    wall: u8,
    nb: u32,
    /// First polygon index of the face in its part's index list (the polygon ends where the
    /// next face of the part starts).
    istart: u32,
    pub area: f64,
}

const _: () = assert!(std::mem::size_of::<Face>() == 24);

impl Face {
    /// What lies on the other side of the face, seen from its owner.
    pub fn neighbor(&self) -> Neighbor {
        if self.wall != 0 {
            Neighbor::Wall {
                axis: (self.nb >> 1) as u8,
                high: self.nb & 1 == 1,
            }
        } else {
            Neighbor::Cell(self.nb)
        }
    }

    /// The plane identity of the face, as seen from its owner.
    fn plane_id(&self) -> PlaneId {
        match self.neighbor() {
            Neighbor::Cell(j) => PlaneId::Bisector {
                j,
                shift: self.shift,
            },
            Neighbor::Wall { axis, high } => PlaneId::Wall { axis, high },
        }
    }
}

/// The polygon indices of one part (a chunk of cells): 16-bit when the part has at most
/// 65,536 vertices (every Poisson chunk), else 32-bit.
#[derive(Debug, Clone)]
enum Indices {
    Narrow(Vec<u16>),
    Wide(Vec<u32>),
}

impl Indices {
    fn from_wide(v: Vec<u32>, vertices: usize) -> Indices {
        if vertices <= 1 << 16 {
            Indices::Narrow(v.into_iter().map(|x| x as u16).collect())
        } else {
            let mut v = v;
            v.shrink_to_fit();
            Indices::Wide(v)
        }
    }

    fn len(&self) -> usize {
        match self {
            Indices::Narrow(v) => v.len(),
            Indices::Wide(v) => v.len(),
        }
    }

    fn bytes(&self) -> usize {
        match self {
            Indices::Narrow(v) => v.capacity() * 2,
            Indices::Wide(v) => v.capacity() * 4,
        }
    }

    fn slice(&self, a: usize, b: usize) -> IndexSlice<'_> {
        match self {
            Indices::Narrow(v) => IndexSlice::Narrow(&v[a..b]),
            Indices::Wide(v) => IndexSlice::Wide(&v[a..b]),
        }
    }
}

#[derive(Debug, Clone, Copy)]
enum IndexSlice<'t> {
    Narrow(&'t [u16]),
    Wide(&'t [u32]),
}

/// The vertices and polygon index lists of one part.
#[derive(Debug, Clone)]
struct PolyPart {
    vertices: Vec<[f64; 3]>,
    indices: Indices,
}

/// A face polygon (counter-clockwise seen from outside the owner), read from the owner cell's
/// shared vertices: `len`, `get`, indexing (`p[k]`), iteration by reference (double-ended:
/// `.rev()` gives the neighbour's orientation), `to_vec`.
///
/// ```
/// use voronet::{Domain, Neighbor, Options, Tessellation};
/// let d = Domain::cube(1.0, false)?;
/// let seeds = [[0.25, 0.5, 0.5], [0.75, 0.5, 0.5]];
/// let t = Tessellation::new(&d, &seeds, &Options::default())?;
/// // the face between the two cells: the square x = 0.5, seen from cell 0 (normal +x)
/// let r = t.cell_faces(0).iter().find(|r| t.faces[r.face as usize].neighbor() == Neighbor::Cell(1));
/// let k = r.unwrap().face as usize;
/// let p = t.face_vertices(k);
/// assert_eq!(p.len(), 4);
/// assert!(p.iter().all(|v| v[0] == 0.5));
/// assert_eq!(t.face_normal(k), [1.0, 0.0, 0.0]);
/// assert_eq!(t.face_offset(k), 0.5);
/// assert_eq!(p.iter().next_back(), p.get(3));
/// assert_eq!(p[0], p.to_vec()[0]);
/// # Ok::<(), voronet::Error>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Polygon<'t> {
    vertices: &'t [[f64; 3]],
    indices: IndexSlice<'t>,
}

impl<'t> Polygon<'t> {
    /// Number of vertices.
    pub fn len(&self) -> usize {
        match self.indices {
            IndexSlice::Narrow(v) => v.len(),
            IndexSlice::Wide(v) => v.len(),
        }
    }

    /// True for an empty polygon (a stored face has at least three vertices).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Vertex `k`, or `None` past the end.
    pub fn get(&self, k: usize) -> Option<&'t [f64; 3]> {
        let v = match self.indices {
            IndexSlice::Narrow(v) => *v.get(k)? as usize,
            IndexSlice::Wide(v) => *v.get(k)? as usize,
        };
        Some(&self.vertices[v])
    }

    /// The vertices in order.
    pub fn iter(&self) -> PolygonIter<'t> {
        PolygonIter {
            p: *self,
            front: 0,
            back: self.len(),
        }
    }

    /// The vertices, copied.
    pub fn to_vec(&self) -> Vec<[f64; 3]> {
        self.iter().copied().collect()
    }
}

impl std::ops::Index<usize> for Polygon<'_> {
    type Output = [f64; 3];
    fn index(&self, k: usize) -> &[f64; 3] {
        match self.get(k) {
            Some(v) => v,
            None => panic!("vertex {k} out of range ({} vertices)", self.len()),
        }
    }
}

impl<'t> IntoIterator for Polygon<'t> {
    type Item = &'t [f64; 3];
    type IntoIter = PolygonIter<'t>;
    fn into_iter(self) -> PolygonIter<'t> {
        self.iter()
    }
}

/// The vertices of a [`Polygon`] in order.
#[derive(Debug, Clone)]
pub struct PolygonIter<'t> {
    p: Polygon<'t>,
    front: usize,
    back: usize,
}

impl<'t> Iterator for PolygonIter<'t> {
    type Item = &'t [f64; 3];
    fn next(&mut self) -> Option<&'t [f64; 3]> {
        if self.front == self.back {
            return None;
        }
        self.front += 1;
        self.p.get(self.front - 1)
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.back - self.front;
        (n, Some(n))
    }
}

impl<'t> DoubleEndedIterator for PolygonIter<'t> {
    fn next_back(&mut self) -> Option<&'t [f64; 3]> {
        if self.front == self.back {
            return None;
        }
        self.back -= 1;
        self.p.get(self.back)
    }
}

impl ExactSizeIterator for PolygonIter<'_> {}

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
    /// The cell engine of [`Tessellation::new`], [`summary_only`] and [`cell_statistics`].
    pub engine: Engine,
}

/// How the cells are computed. Both engines give the same cells (the same faces by plane
/// identity, vertex and edge counts; volumes and areas within their rigorous error bounds,
/// docs/exactness.md), results identical for any thread count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Engine {
    /// Each cell clipped from its neighbour search (the default).
    #[default]
    Clip,
    /// The dual of exact Delaunay triangulations of chunks of the box (each chunk with its
    /// halo, the chunks in parallel), with the clipping engine as the fallback of the cells
    /// it does not certify ([`dual`]; docs/engine.md, "Session 10" to "Session 12").
    Delaunay,
}

/// The full tessellation with shared faces.
#[derive(Debug, Clone)]
pub struct Tessellation {
    pub domain: Domain,
    pub cells: Vec<CellRecord>,
    pub faces: Faces,
    /// Face polygons of each part of `faces` (same chunks), in the buffers the workers filled
    /// (no merge copy).
    polys: Vec<PolyPart>,
    /// The seeds (face normals are recomputed from them).
    seeds: Vec<[f64; 3]>,
    /// A part's seeds' global ids, increasing (`seeds[k]` is seed `seed_ids[k]`); empty in a
    /// whole tessellation (`seeds[i]` is seed `i`).
    seed_ids: Vec<u32>,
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
        let (c, at) = self.locate(k);
        self.parts[c].get(at)
    }

    /// The part holding face `k` (< len) and its position there.
    fn locate(&self, k: usize) -> (usize, usize) {
        let c = self.base.partition_point(|&b| b as usize <= k) - 1;
        (c, k - self.base[c] as usize)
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
    /// Scratch of [`emit_faces`]: stored index of each vertex of the cell.
    vmap: Vec<u32>,
    /// The records of the chunk being computed (full mode).
    recs: Vec<CellRecord>,
    /// Scratch of the Delaunay-dual engine's cells (sized to the triangulation on first use).
    dual: crate::delaunay::CellScratch,
    /// The Delaunay-dual engine's triangulation of the unit being computed (by chunks).
    tri: Option<Box<dual::ChunkTri>>,
    /// Cells computed by this worker, by [`dual::DualCounts`] kind (dual, clipped, searched).
    kinds: [usize; 3],
}

impl Worker {
    fn new() -> Self {
        Worker {
            cell: ConvexCell::new(),
            cand: Vec::with_capacity(256),
            poly: Polyhedron::default(),
            order: Vec::new(),
            vmap: Vec::new(),
            recs: Vec::new(),
            dual: Default::default(),
            tri: None,
            kinds: [0; 3],
        }
    }
}

/// The workers of one parallel run, reused across rayon's splits (a split's worker is taken
/// here and put back when the split ends), so a run allocates one worker per thread, not one
/// per split: the Delaunay-dual engine's scratch is sized to the whole triangulation.
type Pool = std::sync::Mutex<Vec<Worker>>;

/// A worker taken from a [`Pool`], put back on drop.
struct Pooled<'p> {
    w: Option<Worker>,
    pool: &'p Pool,
}

impl<'p> Pooled<'p> {
    fn take(pool: &'p Pool) -> Pooled<'p> {
        let w = pool.lock().unwrap_or_else(|e| e.into_inner()).pop();
        Pooled {
            w: Some(w.unwrap_or_else(Worker::new)),
            pool,
        }
    }
}

impl Drop for Pooled<'_> {
    fn drop(&mut self) {
        if let Some(w) = self.w.take() {
            self.pool.lock().unwrap_or_else(|e| e.into_inner()).push(w);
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

/// As [`compute_cell`], with rigorous error bounds of its vertices and face areas
/// ([`ConvexCell::finish_bounded`]).
pub fn compute_cell_bounded(
    domain: &Domain,
    seeds: &[[f64; 3]],
    grid: &Grid,
    i: usize,
) -> (Polyhedron, crate::cell::ErrorBounds) {
    let frame = domain.frame(seeds);
    let mut w = Worker::new();
    grid.build_cell(domain, &frame, i, &mut w.cell, &mut w.cand);
    w.cell.finish_bounded(&frame)
}

fn owns(i: u32, id: PlaneId) -> bool {
    match id {
        PlaneId::Wall { .. } => true,
        PlaneId::Bisector { j, shift } => {
            j > i || (j == i && shift.iter().find(|&&s| s != 0).is_some_and(|&s| s > 0))
        }
    }
}

/// The unit outward normal of face `id` of cell `i`: the plane's float normal of the engine
/// ([`crate::geometry::Plane::new`]) normalised as [`ConvexCell::finish_into`] does, so bit
/// for bit the normal the cell computed.
fn face_normal_of(frame: &Frame, i: usize, id: PlaneId) -> [f64; 3] {
    crate::geometry::unit_normal(&crate::geometry::Plane::new(frame, i, id).n)
}

/// The plane offset of a face: normal . x0 for its first vertex x0 (global coordinates).
fn plane_offset(normal: [f64; 3], x0: [f64; 3]) -> f64 {
    normal[0] * x0[0] + normal[1] * x0[1] + normal[2] * x0[2]
}

/// Appends the keys of the faces of cell `i` (seed `s`, polyhedron `p`) that it does not own
/// to `others` (in key order; the owned ones are the faces themselves), and its owned faces to `faces` with their polygons as indices (relative to
/// the buffer) to `indices` into `vertices`, where each vertex of the cell used by an owned
/// face is stored once (global coordinates); `vmap` is scratch.
#[allow(clippy::too_many_arguments)]
fn emit_faces(
    i: usize,
    s: [f64; 3],
    p: &Polyhedron,
    order: &mut Vec<(u64, u32)>,
    vmap: &mut Vec<u32>,
    others: &mut Vec<PlaneId>,
    faces: &mut Vec<Face>,
    vertices: &mut Vec<[f64; 3]>,
    indices: &mut Vec<u32>,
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
    vmap.clear();
    vmap.resize(p.vertices.len(), u32::MAX);
    for &(_, k) in order.iter() {
        let k = k as usize;
        let f = &p.faces[k];
        if !owns(i as u32, f.id) {
            others.push(f.id);
        } else {
            let (wall, nb, shift) = match f.id {
                PlaneId::Bisector { j, shift } => (0, j, shift),
                PlaneId::Wall { axis, high } => (1, 2 * axis as u32 + high as u32, [0; 3]),
            };
            faces.push(Face {
                owner: i as u32,
                shift,
                wall,
                nb,
                istart: indices.len() as u32,
                area: f.area,
            });
            for &v in p.polygon(k) {
                let m = &mut vmap[v as usize];
                if *m == u32::MAX {
                    *m = vertices.len() as u32;
                    let q = p.vertices[v as usize];
                    vertices.push([s[0] + q[0], s[1] + q[1], s[2] + q[2]]);
                }
                indices.push(*m);
            }
        }
    }
}

/// A finished chunk of the full mode: its storage (faces and polygons) and, per cell in chunk
/// order, the keys of the faces it does not own (`other_start`: offsets into `others`).
struct Built {
    faces: Vec<Face>,
    poly: PolyPart,
    others: Vec<PlaneId>,
    other_start: Vec<u32>,
}

/// The work units of a parallel run: `order` (seed ids) cut at `bounds` (increasing offsets
/// from 0 to `order.len()`), a layout fixed by the seeds and the box (never by the thread
/// count), so results are identical for any thread count.
struct Units<'a> {
    order: &'a [u32],
    bounds: Vec<usize>,
}

impl<'a> Units<'a> {
    /// The clipping engine's units: fixed chunks of [`CHUNK`] cells of `order` (the grid
    /// order, so that neighbouring cells are computed together and their seeds stay in cache).
    fn fixed(order: &'a [u32]) -> Units<'a> {
        let n = order.len();
        let bounds = (0..=n.div_ceil(CHUNK))
            .map(|k| (k * CHUNK).min(n))
            .collect();
        Units { order, bounds }
    }

    fn len(&self) -> usize {
        self.bounds.len() - 1
    }

    fn get(&self, k: usize) -> &'a [u32] {
        &self.order[self.bounds[k]..self.bounds[k + 1]]
    }
}

/// What a worker does before the cells of a unit (the Delaunay-dual engine triangulates the
/// unit's chunk; nothing for the clipping engine).
trait BeginFn: Fn(usize, &mut Worker) -> Result<()> + Sync + Send {}
impl<F: Fn(usize, &mut Worker) -> Result<()> + Sync + Send> BeginFn for F {}

/// The clipping engine's [`BeginFn`]: nothing.
fn no_begin(_: usize, _: &mut Worker) -> Result<()> {
    Ok(())
}

/// Runs `f` over the units (`f(unit index, ids, worker)`), in parallel, results in unit order,
/// and the sum of the workers' [`Worker::kinds`]. The workers (and their scratch) are freed on
/// return.
fn run_chunks<T: Send>(
    units: &Units,
    opts: &Options,
    f: impl Fn(usize, &[u32], &mut Worker) -> T + Sync + Send,
) -> (Vec<T>, [usize; 3]) {
    let done = std::sync::atomic::AtomicUsize::new(0);
    let pool = Pool::default();
    let out = (0..units.len())
        .into_par_iter()
        .map_init(
            || Pooled::take(&pool),
            |g, k| {
                let ids = units.get(k);
                let out = f(k, ids, g.w.get_or_insert_with(Worker::new));
                if let Some(p) = opts.progress {
                    p(done.fetch_add(ids.len(), std::sync::atomic::Ordering::Relaxed) + ids.len());
                }
                out
            },
        )
        .collect();
    let mut kinds = [0; 3];
    for w in pool.into_inner().unwrap_or_else(|e| e.into_inner()) {
        (0..3).for_each(|k| kinds[k] += w.kinds[k]);
    }
    (out, kinds)
}

/// Computes cell `i` into `w.poly` and returns its clip count: the one interface of both
/// engines to the parallel drivers ([`summary_of_cells`], [`records_of_cells`],
/// [`full_chunks`]).
trait CellFn: Fn(usize, &mut Worker) -> Result<usize> + Sync + Send {}
impl<F: Fn(usize, &mut Worker) -> Result<usize> + Sync + Send> CellFn for F {}

/// The clipping engine's cell: the neighbour search, then the finished polyhedron.
fn clip_cell<'a>(domain: &'a Domain, frame: &'a Frame<'a>, grid: &'a Grid) -> impl CellFn + 'a {
    move |i, w| {
        let clips = grid.build_cell(domain, frame, i, &mut w.cell, &mut w.cand);
        w.cell.finish_into(frame, &mut w.poly);
        Ok(clips)
    }
}

/// Exact sums of per-cell quantities, independent of the order of the cells: the integer
/// quantities (faces, faces^2, vertices, clips) as integers, the float ones (volume, volume^2,
/// area) as [`ExactSum`]s, rounded once in [`Sums::summary`]. So every mode, thread count,
/// chunking and rank decomposition gives the same summary, bit for bit, and the sums of ranks
/// reduce exactly as integers ([`Sums::limbs`]). The square v^2 is added as hi + lo with
/// hi = v v and lo = fma(v, v, -hi), exact (the two-product) whenever v v does not underflow
/// (v^2 >= 2^-969, i.e. v >= 2^-484.5; below, lo rounds to a multiple of 2^-1074).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sums {
    n: u128,
    f: u128,
    f2: u128,
    vert: u128,
    clips: u128,
    /// Values refused by an exact sum (non-finite): the float figures are then NaN.
    bad: u128,
    v: ExactSum,
    v2: ExactSum,
    a: ExactSum,
}

/// The integers of [`Sums`] as 32-bit limbs (4 each) before the exact sums' limbs.
const SUMS_INTS: usize = 6;

impl Sums {
    /// Adds one cell.
    #[inline]
    pub fn add(&mut self, c: &CellRecord) {
        self.n += 1;
        let f = c.faces as u128;
        self.f += f;
        self.f2 += f * f;
        self.vert += c.vertices as u128;
        self.clips += c.clips as u128;
        let hi = c.volume * c.volume;
        let lo = c.volume.mul_add(c.volume, -hi);
        let ok = self.v.add(c.volume).is_ok()
            & self.v2.add(hi).is_ok()
            & self.v2.add(lo).is_ok()
            & self.a.add(c.area).is_ok();
        self.bad += !ok as u128;
    }

    /// Adds the sums of other cells (exact: any grouping gives the same sums).
    pub fn merge(&mut self, o: &Sums) {
        self.n += o.n;
        self.f += o.f;
        self.f2 += o.f2;
        self.vert += o.vert;
        self.clips += o.clips;
        self.bad += o.bad;
        self.v.merge(&o.v);
        self.v2.merge(&o.v2);
        self.a.merge(&o.a);
    }

    /// The sums as integers below 2^32: the element-wise sum of the limbs of fewer than 2^32
    /// [`Sums`] (e.g. over MPI ranks, in any order) is the limbs of their merge
    /// ([`Sums::from_limbs`]).
    pub fn limbs(&self) -> Vec<u64> {
        let mut l = Vec::with_capacity(4 * SUMS_INTS + 3 * ExactSum::LIMBS);
        for x in [self.n, self.f, self.f2, self.vert, self.clips, self.bad] {
            (0..4).for_each(|k| l.push(((x >> (32 * k)) & 0xffff_ffff) as u64));
        }
        for e in [&self.v, &self.v2, &self.a] {
            l.extend(e.limbs());
        }
        l
    }

    /// The sums of limbs added element-wise over [`Sums::limbs`]; a vector of another length,
    /// or integers that do not fit, are an error.
    pub fn from_limbs(l: &[u64]) -> Result<Sums> {
        let k = 4 * SUMS_INTS;
        if l.len() != k + 3 * ExactSum::LIMBS {
            return Err(Error::Internal(format!(
                "summary limbs: {} values, want {}",
                l.len(),
                k + 3 * ExactSum::LIMBS
            )));
        }
        let mut ints = [0u128; SUMS_INTS];
        for (j, x) in ints.iter_mut().enumerate() {
            let mut v = 0u128;
            for q in (0..4).rev() {
                let d = l[4 * j + q] as u128;
                v = v
                    .checked_mul(1 << 32)
                    .and_then(|v| v.checked_add(d))
                    .ok_or_else(|| Error::Internal("summary limbs overflow".into()))?;
            }
            // a limb sum may exceed 2^32: the value is sum d_q 2^(32 q), checked above
            *x = v;
        }
        let e = |m: usize| ExactSum::from_limbs(&l[k + m * ExactSum::LIMBS..][..ExactSum::LIMBS]);
        Ok(Sums {
            n: ints[0],
            f: ints[1],
            f2: ints[2],
            vert: ints[3],
            clips: ints[4],
            bad: ints[5],
            v: e(0)?,
            v2: e(1)?,
            a: e(2)?,
        })
    }

    /// The summary: each sum rounded once to f64, then the means and variances.
    pub fn summary(&self, domain: &Domain) -> Summary {
        let nf = self.n as f64;
        let fl = |e: &ExactSum| if self.bad > 0 { f64::NAN } else { e.value() };
        let (v, v2, a) = (fl(&self.v), fl(&self.v2), fl(&self.a));
        let mv = v / nf;
        let mf = self.f as f64 / nf;
        Summary {
            cells: self.n as usize,
            box_volume: domain.volume(),
            total_volume: v,
            mean_faces: mf,
            var_faces: self.f2 as f64 / nf - mf * mf,
            mean_volume: mv,
            var_norm_volume: v2 / nf / (mv * mv) - 1.0,
            mean_area: a / nf,
            mean_vertices: self.vert as f64 / nf,
            mean_clips: self.clips as f64 / nf,
        }
    }
}

/// Merges a chunk's sums into the shared ones (any order: the sums are exact).
fn merge_into(all: &std::sync::Mutex<Sums>, s: &Sums) {
    all.lock().unwrap_or_else(|e| e.into_inner()).merge(s);
}

/// The summary of per-cell records, in any order (the sums are exact, so it is bit-identical
/// to every tessellation mode's).
pub fn summary_of(domain: &Domain, cells: &[CellRecord]) -> Summary {
    let mut sums = Sums::default();
    cells.iter().for_each(|c| sums.add(c));
    sums.summary(domain)
}

/// Streaming summary: statistics only; neither faces nor per-cell records are kept, so memory
/// is the seeds and the grid (about 60 bytes per seed; the Delaunay-dual engine
/// ([`Options::engine`]) also holds one chunk's triangulation per thread, about 1.3 KB per
/// triangulated point of a chunk of about 8,192 seeds and its halo).
pub fn summary_only(domain: &Domain, seeds: &[[f64; 3]], opts: &Options) -> Result<Summary> {
    if opts.engine == Engine::Delaunay {
        return dual::delaunay_summary(domain, seeds, opts).map(|r| r.0);
    }
    let grid = domain.validated_grid(seeds)?;
    let frame = domain.frame(seeds);
    let units = Units::fixed(grid.order());
    let (sums, _) = summary_of_cells(
        seeds,
        &units,
        opts,
        no_begin,
        clip_cell(domain, &frame, &grid),
    )?;
    Ok(sums.summary(domain))
}

/// The exact sums of the cells of `order` computed by `cell`, in parallel chunks.
fn summary_of_cells(
    seeds: &[[f64; 3]],
    units: &Units,
    opts: &Options,
    begin: impl BeginFn,
    cell: impl CellFn,
) -> Result<(Sums, [usize; 3])> {
    let all = std::sync::Mutex::new(Sums::default());
    let (done, kinds) = run_chunks(units, opts, |k, ids, w| -> Result<()> {
        begin(k, w)?;
        let mut sums = Sums::default();
        for &i in ids {
            let i = i as usize;
            let clips = cell(i, w)?;
            sums.add(&record(i, seeds[i], &w.poly, clips));
        }
        merge_into(&all, &sums);
        Ok(())
    });
    done.into_iter().collect::<Result<()>>()?;
    Ok((all.into_inner().unwrap_or_else(|e| e.into_inner()), kinds))
}

/// Streaming mode: per-cell records and summary statistics, without keeping any face.
pub fn cell_statistics(
    domain: &Domain,
    seeds: &[[f64; 3]],
    opts: &Options,
) -> Result<(Vec<CellRecord>, Summary)> {
    if opts.engine == Engine::Delaunay {
        return dual::delaunay_cell_statistics(domain, seeds, opts).map(|r| (r.0, r.1));
    }
    let grid = domain.validated_grid(seeds)?;
    let frame = domain.frame(seeds);
    let (cells, sums, _) = records_of_cells(
        seeds,
        &Units::fixed(grid.order()),
        opts,
        no_begin,
        clip_cell(domain, &frame, &grid),
    )?;
    Ok((cells, sums.summary(domain)))
}

/// The records (in seed order) and exact sums of the cells of `order` computed by `cell`.
fn records_of_cells(
    seeds: &[[f64; 3]],
    units: &Units,
    opts: &Options,
    begin: impl BeginFn,
    cell: impl CellFn,
) -> Result<(Vec<CellRecord>, Sums, [usize; 3])> {
    let all = std::sync::Mutex::new(Sums::default());
    let (chunks, kinds) = run_chunks(units, opts, |k, ids, w| -> Result<Vec<CellRecord>> {
        begin(k, w)?;
        let mut recs = Vec::with_capacity(ids.len());
        for &i in ids {
            let i = i as usize;
            let clips = cell(i, w)?;
            recs.push(record(i, seeds[i], &w.poly, clips));
        }
        let mut sums = Sums::default();
        recs.iter().for_each(|c| sums.add(c));
        merge_into(&all, &sums);
        Ok(recs)
    });
    let mut cells = vec![CellRecord::EMPTY; seeds.len()];
    for recs in chunks {
        for c in recs? {
            let id = c.id as usize;
            cells[id] = c;
        }
    }
    Ok((
        cells,
        all.into_inner().unwrap_or_else(|e| e.into_inner()),
        kinds,
    ))
}

/// The result of the first phase of the full mode ([`full_chunks`]).
struct FullChunks {
    /// The records, in seed order.
    cells: Vec<CellRecord>,
    /// The chunks' storage, in chunk order.
    chunks: Vec<Built>,
    sums: Sums,
    /// The workers' [`Worker::kinds`].
    kinds: [usize; 3],
}

/// The first phase of the full mode: every cell of `order` by `cell`, its faces emitted into
/// its chunk's storage ([`emit_faces`]). The workers are freed on return.
fn full_chunks(
    seeds: &[[f64; 3]],
    units: &Units,
    opts: &Options,
    begin: impl BeginFn,
    cell: impl CellFn,
) -> Result<FullChunks> {
    let n = seeds.len();
    // Records are written by seed id at the end of each chunk (the grid order is a
    // permutation, so each slot once), from the worker's reused buffer: no per-chunk copy
    // of them stays allocated.
    let cells = std::sync::Mutex::new(vec![CellRecord::EMPTY; n]);
    let all = std::sync::Mutex::new(Sums::default());
    // A unit's cells are stored in parts of at most CHUNK cells (the clipping engine's units
    // are one part each; the dual's chunks several), so each part's polygons keep 16-bit
    // vertex indices (`Indices`) as in the clipping engine.
    let (chunks, kinds) = run_chunks(units, opts, |k, ids, w| -> Result<Vec<Built>> {
        begin(k, w)?;
        let mut parts = Vec::with_capacity(ids.len().div_ceil(CHUNK));
        let mut sums = Sums::default();
        w.recs.clear();
        for ids in ids.chunks(CHUNK) {
            // Reserved for a Poisson chunk (about 7.8 owned faces, 20.4 stored vertices, 40.7
            // polygon indices and 7.8 faces owned by the neighbour per cell), so growth rarely
            // copies; the stored buffers are shrunk to their length at the end.
            let m = ids.len();
            let mut faces = Vec::with_capacity(m * 17 / 2);
            let mut vertices = Vec::with_capacity(m * 22);
            let mut indices = Vec::with_capacity(m * 44);
            let mut others = Vec::with_capacity(m * 17 / 2);
            let mut other_start = Vec::with_capacity(m + 1);
            other_start.push(0u32);
            for &i in ids {
                let i = i as usize;
                let clips = cell(i, w)?;
                let p = &w.poly;
                let s = seeds[i];
                let rec = record(i, s, p, clips);
                sums.add(&rec);
                w.recs.push(rec);
                emit_faces(
                    i,
                    s,
                    p,
                    &mut w.order,
                    &mut w.vmap,
                    &mut others,
                    &mut faces,
                    &mut vertices,
                    &mut indices,
                );
                other_start.push(others.len() as u32);
            }
            // The buffers are kept as the final storage: no growth slack.
            faces.shrink_to_fit();
            vertices.shrink_to_fit();
            let nv = vertices.len();
            parts.push(Built {
                faces,
                poly: PolyPart {
                    vertices,
                    indices: Indices::from_wide(indices, nv),
                },
                others,
                other_start,
            });
        }
        {
            let mut all = cells.lock().unwrap_or_else(|e| e.into_inner());
            for r in &w.recs {
                all[r.id as usize] = *r;
            }
        }
        merge_into(&all, &sums);
        Ok(parts)
    });
    let mut parts = Vec::with_capacity(chunks.len());
    for c in chunks {
        parts.extend(c?);
    }
    let chunks = parts;
    let cells = cells.into_inner().unwrap_or_else(|e| e.into_inner());
    let sums = all.into_inner().unwrap_or_else(|e| e.into_inner());
    Ok(FullChunks {
        cells,
        chunks,
        sums,
        kinds,
    })
}

impl Tessellation {
    /// Builds the full tessellation with shared faces.
    ///
    /// ```
    /// use voronet::{Domain, Options, Tessellation};
    /// // Poisson seeds in a walled box with an offset origin and non-dyadic sides.
    /// let d = Domain::new([10.0, -3.0, 0.5], [10.3, -2.3, 0.95], false)?;
    /// let seeds = voronet::seeds::try_poisson(500, &d, 3)?;
    /// let t = Tessellation::new(&d, &seeds, &Options::default())?;
    /// assert_eq!(t.cells.len(), 500);
    /// // The cells tile the box (to rounding).
    /// let s = t.summary();
    /// assert!((s.total_volume / d.volume() - 1.0).abs() < 1e-12);
    /// // Each face is stored once and reached from both of its cells through the handles: the
    /// // faces a cell reaches are exactly as many as its record counts (walls included).
    /// let seen: usize = t.iter_cells().map(|c| c.faces().count()).sum();
    /// let per_cell: u32 = t.cells.iter().map(|c| c.faces).sum();
    /// assert_eq!(seen, per_cell as usize);
    /// // Euler: V - E + F = 2 for every cell.
    /// for c in &t.cells {
    ///     assert_eq!(c.vertices as i64 - c.edges as i64 + c.faces as i64, 2);
    /// }
    /// // A seed outside the box, or two equal seeds, are errors.
    /// assert!(Tessellation::new(&d, &[[0.0; 3]], &Options::default()).is_err());
    /// assert!(Tessellation::new(&d, &[seeds[0], seeds[0]], &Options::default()).is_err());
    /// # Ok::<(), voronet::Error>(())
    /// ```
    pub fn new(domain: &Domain, seeds: &[[f64; 3]], opts: &Options) -> Result<Tessellation> {
        if opts.engine == Engine::Delaunay {
            return dual::delaunay_tessellation(domain, seeds, opts).map(|r| r.0);
        }
        let grid = domain.validated_grid(seeds)?;
        let frame = domain.frame(seeds);
        let units = Units::fixed(grid.order());
        let fc = full_chunks(
            seeds,
            &units,
            opts,
            no_begin,
            clip_cell(domain, &frame, &grid),
        )?;
        // The seed ids in chunk order; the grid's copy of the points is freed here.
        let order = grid.into_order();
        Tessellation::assemble(domain, seeds, order, fc)
    }

    /// The second phase of the full mode: the chunks' face and vertex buffers become the
    /// storage (no copy), and every cell's face references are resolved (`order`: the seed ids
    /// in chunk order, the chunks' cells one after the other).
    fn assemble(
        domain: &Domain,
        seeds: &[[f64; 3]],
        order: Vec<u32>,
        fc: FullChunks,
    ) -> Result<Tessellation> {
        let FullChunks {
            cells,
            chunks,
            sums,
            ..
        } = fc;
        let n = seeds.len();
        let summary = sums.summary(domain);
        // per cell: (first owned face, owned count) and (chunk, offset of its other keys)
        let mut owned: Vec<(u32, u32)> = vec![(0, 0); n];
        let mut refs_at: Vec<(u32, u32)> = vec![(0, 0); n];
        let mut fparts = Vec::with_capacity(chunks.len());
        let mut polys = Vec::with_capacity(chunks.len());
        let mut keys = Vec::with_capacity(chunks.len());
        let mut fi = 0u32;
        let mut at = 0usize;
        for (ci, ch) in chunks.into_iter().enumerate() {
            // owned faces of each cell are contiguous and in key order
            for f in &ch.faces {
                let o = &mut owned[f.owner as usize];
                if o.1 == 0 {
                    o.0 = fi;
                }
                o.1 += 1;
                fi += 1;
            }
            let m = ch.other_start.len() - 1;
            let ids = &order[at..at + m];
            at += m;
            for (k, &id) in ids.iter().enumerate() {
                refs_at[id as usize] = (ci as u32, ch.other_start[k]);
            }
            fparts.push(ch.faces);
            polys.push(ch.poly);
            keys.push(ch.others);
        }
        drop(order);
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
            // the cell's faces in key order: its owned faces (stored in key order) merged with
            // the keys of the others (in key order)
            let (start, len) = owned[i];
            let mine = faces.run(start, len);
            let (ci, at) = refs_at[i];
            let at = at as usize;
            let theirs = &keys[ci as usize][at..at + out.len() - len as usize];
            let (mut a, mut b) = (0usize, 0usize);
            for slot in out.iter_mut() {
                let own = b == theirs.len()
                    || (a < mine.len() && mine[a].plane_id().sort_key() < theirs[b].sort_key());
                if own {
                    *slot = FaceRef {
                        face: start + a as u32,
                        reversed: false,
                    };
                    a += 1;
                } else {
                    let PlaneId::Bisector { j, shift } = theirs[b] else {
                        unreachable!("walls are always owned")
                    };
                    b += 1;
                    let back = PlaneId::Bisector {
                        j: i as u32,
                        shift: [-shift[0], -shift[1], -shift[2]],
                    };
                    let (start, len) = owned[j as usize];
                    // the owned faces of a cell are contiguous in one part, in key order
                    let pos = faces
                        .run(start, len)
                        .binary_search_by(|f| f.plane_id().cmp(&back));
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
            polys,
            seeds: seeds.to_vec(),
            seed_ids: Vec::new(),
            cell_face_start,
            cell_faces,
            summary,
        })
    }

    /// A part of a tessellation: the given owned faces only (owner ids global, each cell's
    /// owned faces contiguous and in key order, as in the full tessellation), no cells and no
    /// references; the summary is that of no cell. The distributed face sampler's view of
    /// the faces one rank holds. `seeds` are the seeds the faces' normals need, by global id
    /// (`ids` increasing): every owner and every cell neighbour, and no others are needed
    /// (a missing one is an internal error), so a part holds no global seed table.
    #[cfg(any(feature = "mpi", test))]
    pub(crate) fn from_owned_faces(
        domain: &Domain,
        ids: Vec<u32>,
        seeds: Vec<[f64; 3]>,
        owned: impl IntoIterator<Item = (u32, subset::SubsetFace)>,
    ) -> Result<Tessellation> {
        if ids.len() != seeds.len() || ids.windows(2).any(|w| w[0] >= w[1]) {
            return Err(Error::Internal(
                "a part's seed ids are not increasing, one per seed".into(),
            ));
        }
        let (mut faces, mut vertices, mut indices) = (Vec::new(), Vec::new(), Vec::new());
        for (owner, f) in owned {
            let (wall, nb) = match f.neighbor {
                Neighbor::Cell(j) => (0, j),
                Neighbor::Wall { axis, high } => (1, 2 * axis as u32 + high as u32),
            };
            for s in std::iter::once(owner).chain((wall == 0).then_some(nb)) {
                if ids.binary_search(&s).is_err() {
                    return Err(Error::Internal(format!(
                        "seed {s} of a face of cell {owner} is not in the part's seeds"
                    )));
                }
            }
            faces.push(Face {
                owner,
                shift: f.shift,
                wall,
                nb,
                istart: indices.len() as u32,
                area: f.area,
            });
            // the part's faces keep their own vertices (a part is a sampler's view, not
            // storage): the polygon reads back the same vertices in the same order
            for v in f.vertices {
                indices.push(vertices.len() as u32);
                vertices.push(v);
            }
        }
        let indices = Indices::from_wide(indices, vertices.len());
        Ok(Tessellation {
            domain: *domain,
            cells: Vec::new(),
            faces: Faces::new(vec![faces]),
            polys: vec![PolyPart { vertices, indices }],
            seeds,
            seed_ids: ids,
            cell_face_start: vec![0],
            cell_faces: Vec::new(),
            summary: Sums::default().summary(domain),
        })
    }

    /// Summary statistics.
    pub fn summary(&self) -> Summary {
        self.summary
    }

    /// The polygon of face `k` (owner's orientation: counter-clockwise seen from outside the
    /// owner), read from the owner cell's vertices. Panics if `k` is not a face id.
    pub fn face_vertices(&self, k: usize) -> Polygon<'_> {
        let (c, at) = self.faces.locate(k);
        let part = &self.faces.parts[c];
        let poly = &self.polys[c];
        let a = part[at].istart as usize;
        let b = part
            .get(at + 1)
            .map_or(poly.indices.len(), |f| f.istart as usize);
        Polygon {
            vertices: &poly.vertices,
            indices: poly.indices.slice(a, b),
        }
    }

    /// The unit normal of face `k` pointing out of its owner (recomputed from the seeds, bit
    /// for bit as the engine computed it). Panics if `k` is not a face id.
    pub fn face_normal(&self, k: usize) -> [f64; 3] {
        let f = &self.faces[k];
        let (mut owner, mut id) = (f.owner as usize, f.plane_id());
        if !self.seed_ids.is_empty() {
            // a part: its seeds by global id (every owner and neighbour checked present)
            let at = |g: u32| self.seed_ids.binary_search(&g).expect("a part's face seed");
            owner = at(f.owner);
            if let PlaneId::Bisector { j, shift } = id {
                id = PlaneId::Bisector {
                    j: at(j) as u32,
                    shift,
                };
            }
        }
        face_normal_of(&self.domain.frame(&self.seeds), owner, id)
    }

    /// The plane offset of face `k`: normal . x = offset on the face (x its first vertex,
    /// normal [`Tessellation::face_normal`]). Panics if `k` is not a face id.
    pub fn face_offset(&self, k: usize) -> f64 {
        let x0 = self.face_vertices(k)[0];
        plane_offset(self.face_normal(k), x0)
    }

    /// The seeds the tessellation was built from (of a part: the seeds its faces need, in
    /// increasing global id).
    pub fn seeds(&self) -> &[[f64; 3]] {
        &self.seeds
    }

    /// The faces of cell `i`.
    pub fn cell_faces(&self, i: usize) -> &[FaceRef] {
        &self.cell_faces[self.cell_face_start[i] as usize..self.cell_face_start[i + 1] as usize]
    }

    /// Bytes held by the tessellation (cells, faces, vertices, polygon indices, references,
    /// seeds).
    pub fn bytes(&self) -> usize {
        self.cells.capacity() * std::mem::size_of::<CellRecord>()
            + self.faces.bytes()
            + self
                .polys
                .iter()
                .map(|p| p.vertices.capacity() * 24 + p.indices.bytes())
                .sum::<usize>()
            + self.polys.capacity() * std::mem::size_of::<PolyPart>()
            + self.seeds.capacity() * 24
            + self.seed_ids.capacity() * 4
            + self.cell_face_start.capacity() * 4
            + self.cell_faces.capacity() * std::mem::size_of::<FaceRef>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The float fields of a summary as bits (bit-identity, not `==`).
    fn bits(s: &Summary) -> [u64; 10] {
        [
            s.cells as u64,
            s.box_volume.to_bits(),
            s.total_volume.to_bits(),
            s.mean_faces.to_bits(),
            s.var_faces.to_bits(),
            s.mean_volume.to_bits(),
            s.var_norm_volume.to_bits(),
            s.mean_area.to_bits(),
            s.mean_vertices.to_bits(),
            s.mean_clips.to_bits(),
        ]
    }

    /// A positive normal f64 as m 2^e (m < 2^53).
    fn split(x: f64) -> (u128, i32) {
        let b = x.to_bits();
        assert!(
            x > 0.0 && (b >> 52) & 0x7ff != 0,
            "{x} is not positive normal"
        );
        (
            (b & ((1 << 52) - 1) | 1 << 52) as u128,
            ((b >> 52) & 0x7ff) as i32 - 1075,
        )
    }

    /// Exact reference for a sum of terms m 2^e >= 0 (m < 2^106), independent of `ExactSum`:
    /// a 256-bit integer (two u128) of units 2^-BASE, rounded once to f64 (the top 128 bits with
    /// the rest as a sticky bit, converted by `as`, which rounds to nearest even, and scaled
    /// exactly by a power of two).
    fn reference(terms: impl Iterator<Item = (u128, i32)>) -> f64 {
        const BASE: i32 = 160;
        let (mut hi, mut lo) = (0u128, 0u128);
        for (m, e) in terms {
            // every term and the sum's carries must fit the 256 bits
            assert!(e + BASE >= 0 && e + BASE + 106 + 16 < 256, "term 2^{e}");
            let s = (e + BASE) as u32;
            let (h, l) = match s {
                0 => (0, m),
                1..=127 => (m >> (128 - s), m << s),
                _ => (m << (s - 128), 0),
            };
            let (nl, c) = lo.overflowing_add(l);
            lo = nl;
            hi += h + c as u128;
        }
        if hi == 0 {
            return lo as f64 * 2f64.powi(-BASE);
        }
        let k = hi.leading_zeros();
        let (top, rest) = if k == 0 {
            (hi, lo)
        } else {
            (hi << k | lo >> (128 - k), lo << k)
        };
        (top | (rest != 0) as u128) as f64 * 2f64.powi(128 - k as i32 - BASE)
    }

    #[test]
    fn the_summary_is_exact_and_the_same_for_any_order_and_grouping() {
        use rand::seq::SliceRandom;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        for periodic in [false, true] {
            let (d, s, t) = poisson(2000, periodic, 21);
            let want = bits(&t.summary());
            // the other modes sum the same cells in other buffers
            let o = Options::default();
            assert_eq!(bits(&summary_only(&d, &s, &o).unwrap()), want);
            assert_eq!(bits(&cell_statistics(&d, &s, &o).unwrap().1), want);
            // the exact sums rounded once, against the 256-bit reference
            let n = t.cells.len() as f64;
            let tv = reference(t.cells.iter().map(|c| split(c.volume)));
            let v2 = reference(t.cells.iter().map(|c| {
                let (m, e) = split(c.volume);
                (m * m, 2 * e)
            }));
            let ta = reference(t.cells.iter().map(|c| split(c.area)));
            let mv = tv / n;
            let got = t.summary();
            assert_eq!(got.total_volume.to_bits(), tv.to_bits());
            assert_eq!(
                got.var_norm_volume.to_bits(),
                (v2 / n / (mv * mv) - 1.0).to_bits()
            );
            assert_eq!(got.mean_area.to_bits(), (ta / n).to_bits());
            // the box is tiled: the exact total is the box volume to the cells' rounding
            assert!(
                (got.total_volume - 1.0).abs() < 1e-12,
                "{}",
                got.total_volume
            );
            for _ in 0..4 {
                let mut recs = t.cells.clone();
                recs.shuffle(&mut rng);
                assert_eq!(bits(&summary_of(&d, &recs)), want);
                // random groups (as ranks or chunks), merged in reverse, and their limbs
                // summed element-wise (as an MPI all-reduce)
                let mut groups = Vec::new();
                let mut at = 0;
                while at < recs.len() {
                    let g = rng.random_range(1..700).min(recs.len() - at);
                    let mut sums = Sums::default();
                    recs[at..at + g].iter().for_each(|c| sums.add(c));
                    groups.push(sums);
                    at += g;
                }
                let mut merged = Sums::default();
                groups.iter().rev().for_each(|g| merged.merge(g));
                assert_eq!(bits(&merged.summary(&d)), want);
                let mut l = vec![0u64; Sums::default().limbs().len()];
                for g in &groups {
                    l.iter_mut().zip(g.limbs()).for_each(|(x, y)| *x += y);
                }
                assert_eq!(bits(&Sums::from_limbs(&l).unwrap().summary(&d)), want);
            }
            assert!(Sums::from_limbs(&[0; 3]).is_err());
        }
    }

    fn poisson(n: usize, periodic: bool, seed: u64) -> (Domain, Vec<[f64; 3]>, Tessellation) {
        let d = Domain::cube(1.0, periodic).unwrap();
        let s = crate::seeds::poisson(n, &d, seed);
        let t = Tessellation::new(&d, &s, &Options::default()).unwrap();
        (d, s, t)
    }

    #[test]
    fn stored_faces_are_the_cells_own_faces_bit_for_bit() {
        // Normal, offset, area and polygon of every stored face equal the owner's finished
        // cell (computed on its own): the shared vertices and the recomputed normals lose
        // nothing.
        for periodic in [false, true] {
            let (d, s, t) = poisson(700, periodic, 9);
            let grid = d.validated_grid(&s).unwrap();
            let mut seen = 0;
            for i in 0..s.len() {
                let p = compute_cell(&d, &s, &grid, i);
                for r in t.cell_faces(i).iter().filter(|r| !r.reversed) {
                    let k = r.face as usize;
                    let f = &t.faces[k];
                    let g = p.faces.iter().position(|g| g.id == f.plane_id()).unwrap();
                    assert_eq!(t.face_normal(k), p.faces[g].normal, "face {k}");
                    assert_eq!(f.area, p.faces[g].area, "face {k}");
                    let want: Vec<[f64; 3]> = p
                        .polygon(g)
                        .iter()
                        .map(|&v| std::array::from_fn(|c| s[i][c] + p.vertices[v as usize][c]))
                        .collect();
                    assert_eq!(t.face_vertices(k).to_vec(), want, "face {k}");
                    assert_eq!(t.face_offset(k), plane_offset(p.faces[g].normal, want[0]));
                    seen += 1;
                }
            }
            assert_eq!(seen, t.faces.len());
        }
    }

    #[test]
    fn wide_indices_read_the_same_polygons() {
        // Parts with more than 65,536 vertices keep 32-bit indices: the same polygons.
        let (_, _, t) = poisson(1500, true, 4);
        assert!(t.polys.len() >= 3);
        assert!(
            t.polys
                .iter()
                .all(|p| matches!(p.indices, Indices::Narrow(_)))
        );
        let mut w = t.clone();
        for p in &mut w.polys {
            let Indices::Narrow(v) = &p.indices else {
                unreachable!()
            };
            p.indices = Indices::Wide(v.iter().map(|&x| x as u32).collect());
        }
        for k in 0..t.faces.len() {
            let (a, b) = (t.face_vertices(k), w.face_vertices(k));
            assert_eq!(a.len(), b.len());
            assert!(a.iter().eq(b.iter()));
            assert!(a.iter().rev().eq(b.iter().rev()));
        }
        assert!(matches!(
            Indices::from_wide(vec![0, 65_535], 1 << 16),
            Indices::Narrow(_)
        ));
        assert!(matches!(
            Indices::from_wide(vec![0, 65_536], (1 << 16) + 1),
            Indices::Wide(_)
        ));
    }

    #[test]
    fn a_cells_vertices_are_stored_once() {
        // Each vertex of a cell appears once in its part however many owned faces share it:
        // the stored count is the number of distinct polygon vertices, below the sum of the
        // polygon lengths (about 20.4 against 40.7 per Poisson cell).
        let (_, _, t) = poisson(2000, true, 2);
        let stored: usize = t.polys.iter().map(|p| p.vertices.len()).sum();
        let refs: usize = t.polys.iter().map(|p| p.indices.len()).sum();
        let mut distinct = 0;
        for i in 0..t.cells.len() {
            let mut v: Vec<[u64; 3]> = t
                .cell_faces(i)
                .iter()
                .filter(|r| !r.reversed)
                .flat_map(|r| {
                    t.face_vertices(r.face as usize)
                        .iter()
                        .map(|x| x.map(f64::to_bits))
                })
                .collect();
            v.sort_unstable();
            v.dedup();
            distinct += v.len();
        }
        assert_eq!(stored, distinct);
        assert!(
            2 * stored < refs + refs / 10,
            "{stored} stored for {refs} references"
        );
    }
}
