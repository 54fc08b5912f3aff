//! The convex cell: a polyhedron around a seed, clipped by half-spaces.
//!
//! The cell is stored in its dual form (as in Ray, Sokolov, Lefebvre & Levy 2018): a list of
//! planes and a list of vertices, each vertex the triangle of the three planes that meet there,
//! oriented consistently. Clipping by a plane removes the vertices strictly outside it (decided
//! exactly, see [`crate::geometry`]) and fans new vertices from the boundary cycle of the removed
//! region to the new plane. Vertices *on* the plane are kept, so a plane that only touches the
//! cell adds nothing. A vertex where more than three planes meet is represented by several
//! coincident triangles; [`ConvexCell::finish`] merges them (coincidence decided exactly) and
//! drops faces left with fewer than three distinct vertices, so the output polyhedron has no
//! zero-area faces and no duplicate vertices.

use crate::geometry::{self, Frame, Plane, PlaneId, Vertex};
use crate::vec3::{cross, dot};

/// One vertex of the dual form: three plane indices (oriented) and its coordinates.
#[derive(Clone, Copy, Debug)]
struct Tri {
    p: [u32; 3],
    v: Vertex,
    /// A rigorous upper bound of the exact distance from the seed ([`Vertex::distance_bound`]):
    /// a plane farther than this cannot cut this vertex (the pre-test of `clip`), and twice the
    /// largest one is the security radius of the neighbour search. Never NaN.
    rmax: f64,
}

/// A convex cell that can still be clipped.
#[derive(Clone, Debug, Default)]
pub struct ConvexCell {
    seed: usize,
    /// The frame's [`Frame::underflow_slack`] (set by `reset`).
    eta: f64,
    planes: Vec<Plane>,
    tris: Vec<Tri>,
    /// Largest `rmax` of the vertices (valid when `!r_dirty`).
    rb: f64,
    r_dirty: bool,
    // scratch buffers
    outs: Vec<u32>,
    bnd: Vec<(u32, u32)>,
    edges: Vec<(u32, u32)>,
    sorted: Vec<(u32, u32)>,
    new_tris: Vec<Tri>,
    holes: Vec<u32>,
    fin: FinishScratch,
    stamp: Vec<u32>,
    stamp_np: usize,
    generation: u32,
    /// The periodic starting cell of the last frame (see `reset_periodic`).
    pstart: Option<PeriodicStart>,
}

/// The periodic starting cube in the local frame: its planes and corners depend on the period
/// and the frame's underflow slack only, not on the seed (the image offsets are +-L exactly,
/// `p - s = 0` exactly for the seed's own image), so one computation serves every cell of a
/// frame; only the plane identities carry the seed.
#[derive(Clone, Debug)]
struct PeriodicStart {
    period: [f64; 3],
    eta: f64,
    planes: Vec<Plane>,
    tris: Vec<Tri>,
}

/// What a clip did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clip {
    /// The plane does not cut the cell (it may touch it).
    Missed,
    /// The plane cut the cell and now bounds it.
    Cut,
}

/// A face of a finished cell: the plane's identity, its polygon (indices into the cell's vertex
/// list, counter-clockwise seen from outside) and its area.
#[derive(Clone, Debug, PartialEq)]
pub struct CellFace {
    pub id: PlaneId,
    /// Range of the polygon in [`Polyhedron::face_verts`].
    pub start: u32,
    pub len: u32,
    pub area: f64,
    /// Unit outward normal.
    pub normal: [f64; 3],
}

/// A finished cell: vertices (local frame, seed at the origin), faces, measures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polyhedron {
    pub vertices: Vec<[f64; 3]>,
    pub faces: Vec<CellFace>,
    /// Polygons of all faces, concatenated (indices into `vertices`).
    pub face_verts: Vec<u32>,
    pub volume: f64,
    /// Centroid in the local frame.
    pub centroid: [f64; 3],
    pub area: f64,
    pub edges: usize,
}

impl Polyhedron {
    /// The polygon of face `k` (vertex indices, counter-clockwise seen from outside).
    pub fn polygon(&self, k: usize) -> &[u32] {
        let f = &self.faces[k];
        &self.face_verts[f.start as usize..(f.start + f.len) as usize]
    }

    /// Euler characteristic V - E + F (2 for every valid cell).
    pub fn euler(&self) -> i64 {
        self.vertices.len() as i64 - self.edges as i64 + self.faces.len() as i64
    }
}

const BOX_PLANES: usize = 6;
/// Cells with at most this many planes find the boundary of the removed region with a
/// plane x plane stamp table (at most 256 KB); larger cells (e.g. a seed at the centre of
/// thousands of co-spherical seeds) sort the removed edges instead, so memory stays linear.
const STAMP_MAX: usize = 256;

impl ConvexCell {
    /// An empty cell (use [`ConvexCell::reset`] before clipping).
    pub fn new() -> Self {
        Self::default()
    }

    /// Restarts the cell as the axis-aligned box bounded by `ids`, which must be, in order, the
    /// planes -x, +x, -y, +y, -z, +z (walls, or bisectors with the seed's own periodic images).
    pub fn reset(&mut self, frame: &Frame, seed: usize, ids: [PlaneId; BOX_PLANES]) {
        self.seed = seed;
        self.eta = frame.underflow_slack();
        self.planes.clear();
        self.tris.clear();
        for id in ids {
            self.planes.push(Plane::new(frame, seed, id));
        }
        for corner in 0..8u32 {
            let px = corner & 1;
            let py = 2 + ((corner >> 1) & 1);
            let pz = 4 + ((corner >> 2) & 1);
            // det of the outward normals at this corner is the product of the signs.
            let positive = ((px & 1) ^ (py & 1) ^ (pz & 1)) == 1;
            let p = if positive { [px, py, pz] } else { [px, pz, py] };
            let (v, rmax) = self
                .vertex(frame, p)
                .expect("box corners are proper vertices");
            self.tris.push(Tri { p, v, rmax });
        }
        self.r_dirty = true;
    }

    /// The box cell for a walled box: bit for bit what [`ConvexCell::reset`] builds from the
    /// six walls (the unit test `walled_start_matches_the_general_reset` checks it), with the
    /// corners from [`Vertex::box_corner`] instead of the general vertex construction.
    pub fn reset_walled(&mut self, frame: &Frame, seed: usize) {
        self.seed = seed;
        self.eta = frame.underflow_slack();
        self.planes.clear();
        self.tris.clear();
        for id in 0..BOX_PLANES as u8 {
            let wall = PlaneId::Wall {
                axis: id / 2,
                high: id % 2 == 1,
            };
            self.planes.push(Plane::new(frame, seed, wall));
        }
        for corner in 0..8u32 {
            let px = corner & 1;
            let py = 2 + ((corner >> 1) & 1);
            let pz = 4 + ((corner >> 2) & 1);
            // the same orientation as `reset`
            let positive = ((px & 1) ^ (py & 1) ^ (pz & 1)) == 1;
            let p = if positive { [px, py, pz] } else { [px, pz, py] };
            let pl = |k: u32| &self.planes[k as usize];
            let (v, rmax) = Vertex::box_corner(frame, seed, p.map(pl), self.eta)
                .expect("box corners are proper vertices");
            self.tris.push(Tri { p, v, rmax });
        }
        self.r_dirty = true;
    }

    /// The periodic domain around the seed: bounded by the bisectors with its own six images.
    ///
    /// The cube's planes and corners are computed once per frame and reused (bit for bit what
    /// `reset` computes: the unit test `periodic_start_is_reused_bit_for_bit` checks it).
    pub fn reset_periodic(&mut self, frame: &Frame, seed: usize) {
        let j = seed as u32;
        let eta = frame.underflow_slack();
        if let Some(c) = &self.pstart
            && c.period == frame.period
            && c.eta.to_bits() == eta.to_bits()
        {
            self.seed = seed;
            self.eta = eta;
            self.planes.clear();
            self.planes.extend(c.planes.iter().map(|pl| {
                let mut pl = *pl;
                if let PlaneId::Bisector { shift, .. } = pl.id {
                    pl.id = PlaneId::Bisector { j, shift };
                }
                pl
            }));
            self.tris.clear();
            self.tris.extend_from_slice(&c.tris);
            self.r_dirty = true;
            return;
        }
        let b = |a: usize, s: i8| {
            let mut shift = [0i8; 3];
            shift[a] = s;
            PlaneId::Bisector { j, shift }
        };
        self.reset(
            frame,
            seed,
            [b(0, -1), b(0, 1), b(1, -1), b(1, 1), b(2, -1), b(2, 1)],
        );
        self.pstart = Some(PeriodicStart {
            period: frame.period,
            eta,
            planes: self.planes.clone(),
            tris: self.tris.clone(),
        });
    }

    fn vertex(&self, frame: &Frame, p: [u32; 3]) -> Option<(Vertex, f64)> {
        let pl = |k: usize| &self.planes[p[k] as usize];
        Vertex::from_planes_bounded(frame, self.seed, pl(0), pl(1), pl(2), self.eta)
    }

    /// Squared distance from the seed to the farthest vertex, as computed in floating point
    /// (an estimate; the neighbour search uses [`ConvexCell::radius_bound`]).
    pub fn max_radius2(&mut self) -> f64 {
        let mut r2: f64 = 0.0;
        for t in &self.tris {
            let [x, y, z] = t.v.position();
            r2 = r2.max(x * x + y * y + z * z);
        }
        r2
    }

    /// A rigorous upper bound of the exact distance from the seed to the farthest vertex of the
    /// cell (`+inf` if some vertex has no finite bound; never NaN). A seed whose exact distance
    /// is at least twice this cannot cut the cell.
    pub fn radius_bound(&mut self) -> f64 {
        if self.r_dirty {
            let mut r: f64 = 0.0;
            for t in &self.tris {
                // rmax is never NaN by construction (`Vertex::distance_bound` maps NaN to
                // +inf), so `max` drops nothing
                debug_assert!(!t.rmax.is_nan());
                r = r.max(t.rmax);
            }
            self.rb = r;
            self.r_dirty = false;
        }
        self.rb
    }

    /// Number of (dual) vertices, counting coincident ones separately.
    pub fn raw_vertices(&self) -> usize {
        self.tris.len()
    }

    /// Clips the cell by the half-space of plane `id`, deciding every vertex exactly.
    pub fn clip(&mut self, frame: &Frame, id: PlaneId) -> Clip {
        let q = Plane::new(frame, self.seed, id);
        self.clip_plane(frame, q)
    }

    fn clip_plane(&mut self, frame: &Frame, q: Plane) -> Clip {
        let seed = self.seed;
        let eta = self.eta;
        // A rigorous lower bound of the exact plane's distance from the seed: a vertex whose
        // rigorous distance bound is smaller is certainly strictly inside (docs/exactness.md).
        let dist = q.distance_lower_bound();
        // Indices of the vertices strictly outside, ascending (most planes miss: nothing is
        // written then).
        self.outs.clear();
        let mut unsure = false;
        for (k, t) in self.tris.iter().enumerate() {
            if t.rmax < dist {
                continue;
            }
            let (v, b) = t.v.side_filter(&q, eta);
            if v > b {
                self.outs.push(k as u32);
            } else if !(v < -b) {
                // undecided unless certainly outside or certainly inside (a NaN is undecided)
                unsure = true;
            }
        }
        if unsure {
            self.outs.clear();
            for (k, t) in self.tris.iter().enumerate() {
                if t.rmax < dist {
                    continue;
                }
                let (v, b) = t.v.side_filter(&q, eta);
                let o = if v > b {
                    true
                } else if v < -b {
                    false
                } else {
                    let p = t.p;
                    let ids = [
                        self.planes[p[0] as usize].id,
                        self.planes[p[1] as usize].id,
                        self.planes[p[2] as usize].id,
                    ];
                    geometry::exact_side(frame, seed, ids, q.id) > 0
                };
                if o {
                    self.outs.push(k as u32);
                }
            }
        }
        if self.outs.is_empty() {
            return Clip::Missed;
        }
        // Boundary of the removed region: directed edges of removed triangles whose reverse
        // belongs to a kept triangle. They form one simple cycle (see module docs).
        self.bnd.clear();
        let np = self.planes.len() + 1;
        if np <= STAMP_MAX {
            // Directed edges of removed triangles are stamped in a plane x plane table
            // (generation counter, so it is never cleared); an edge is on the boundary when its
            // reverse is not. The edges are read from the triangles (no list of them).
            if self.stamp_np < np {
                self.stamp_np = (2 * np).clamp(64, STAMP_MAX);
                self.stamp = vec![0; self.stamp_np * self.stamp_np];
                self.generation = 0;
            }
            self.generation = self.generation.wrapping_add(1);
            if self.generation == 0 {
                self.stamp.fill(0);
                self.generation = 1;
            }
            let (g, w) = (self.generation, self.stamp_np);
            for &k in &self.outs {
                let [a, b, c] = self.tris[k as usize].p;
                let (a, b, c) = (a as usize, b as usize, c as usize);
                self.stamp[a * w + b] = g;
                self.stamp[b * w + c] = g;
                self.stamp[c * w + a] = g;
            }
            for &k in &self.outs {
                let p = self.tris[k as usize].p;
                for e in 0..3 {
                    let (a, b) = (p[e], p[(e + 1) % 3]);
                    if self.stamp[b as usize * w + a as usize] != g {
                        self.bnd.push((a, b));
                    }
                }
            }
        } else {
            self.edges.clear();
            for &k in &self.outs {
                let t = &self.tris[k as usize];
                for e in 0..3 {
                    self.edges.push((t.p[e], t.p[(e + 1) % 3]));
                }
            }
            self.sorted.clear();
            self.sorted.extend_from_slice(&self.edges);
            self.sorted.sort_unstable();
            for &(a, b) in &self.edges {
                if self.sorted.binary_search(&(b, a)).is_err() {
                    self.bnd.push((a, b));
                }
            }
        }
        let qi = self.planes.len() as u32;
        self.planes.push(q);
        self.new_tris.clear();
        for k in 0..self.bnd.len() {
            let (a, b) = self.bnd[k];
            let p = [a, b, qi];
            let (v, rmax) = self
                .vertex(frame, p)
                .expect("an edge with one endpoint strictly outside meets the plane in one point");
            self.new_tris.push(Tri { p, v, rmax });
        }
        // The new triangles take the places of removed ones (no shifting of the kept ones);
        // leftover holes are filled from the end, highest first, so the element moved into a
        // hole is always a kept one.
        let mut fresh = self.new_tris.iter();
        self.holes.clear();
        for &k in &self.outs {
            match fresh.next() {
                Some(t) => self.tris[k as usize] = *t,
                None => self.holes.push(k),
            }
        }
        self.tris.extend(fresh);
        for &h in self.holes.iter().rev() {
            self.tris.swap_remove(h as usize);
        }
        self.r_dirty = true;
        Clip::Cut
    }

    /// Finishes the cell: merges coincident vertices, drops degenerate faces, and computes the
    /// polygon of every face and the measures.
    pub fn finish(&mut self, frame: &Frame) -> Polyhedron {
        let mut p = Polyhedron::default();
        self.finish_into(frame, &mut p);
        p
    }

    /// As [`ConvexCell::finish`], with rigorous error bounds of every vertex position and
    /// every face area (not computed by the fast path: for tests and checks).
    pub fn finish_bounded(&mut self, frame: &Frame) -> (Polyhedron, ErrorBounds) {
        let p = self.finish(frame);
        // right after finish_into: the vertex class of each root triangle (the triangle whose
        // position the vertex took)
        let mut vertex = vec![f64::INFINITY; p.vertices.len()];
        for (t, &c) in self.fin.class.iter().enumerate() {
            if c != u32::MAX {
                vertex[c as usize] = self.tris[t].v.position_error(self.eta);
            }
        }
        let area = p
            .faces
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let pl = self
                    .planes
                    .iter()
                    .find(|pl| pl.id == f.id)
                    .expect("a face's plane is a plane of the cell");
                face_area_bound(&p.vertices, p.polygon(k), &vertex, &pl.n, &pl.m, f.normal)
            })
            .collect();
        (p, ErrorBounds { vertex, area })
    }

    /// As [`ConvexCell::finish`], reusing the buffers of `out` (no allocation in steady state).
    pub fn finish_into(&mut self, frame: &Frame, out: &mut Polyhedron) {
        let nt = self.tris.len();
        let np = self.planes.len();
        let sc = &mut self.fin;
        // Ring entries per plane: for triangle t = (a, b, c) and each rotation, plane a sees the
        // directed link edge b -> c.
        sc.count.clear();
        sc.count.resize(np + 1, 0);
        for t in &self.tris {
            for &a in &t.p {
                sc.count[a as usize + 1] += 1;
            }
        }
        for i in 0..np {
            sc.count[i + 1] += sc.count[i];
        }
        sc.fill.clear();
        sc.fill.extend_from_slice(&sc.count);
        sc.ring.clear();
        sc.ring.resize(3 * nt, (0, 0, 0));
        for (ti, t) in self.tris.iter().enumerate() {
            for r in 0..3 {
                let (a, b, c) = (t.p[r], t.p[(r + 1) % 3], t.p[(r + 2) % 3]);
                sc.ring[sc.fill[a as usize] as usize] = (b, c, ti as u32);
                sc.fill[a as usize] += 1;
            }
        }
        // Union-find of coincident triangles.
        sc.parent.clear();
        sc.parent.extend(0..nt as u32);
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        // Ordered rings (triangle sequences) per plane, flat: (plane, start, len).
        sc.seq.clear();
        sc.rings.clear();
        sc.at.resize(sc.at.len().max(np), 0);
        for a in 0..np {
            let (lo, hi) = (sc.count[a] as usize, sc.count[a + 1] as usize);
            if lo == hi {
                continue;
            }
            let entries = &sc.ring[lo..hi];
            // the entry starting at each plane b of this ring (the ring is closed: every c
            // is the b of exactly one entry, so a stale slot is never read)
            for (k, e) in entries.iter().enumerate() {
                sc.at[e.0 as usize] = k as u32;
            }
            let start = sc.seq.len();
            let (b0, mut c, _) = entries[0];
            sc.seq.push(entries[0]);
            while c != b0 {
                let e = entries[sc.at[c as usize] as usize];
                sc.seq.push(e);
                c = e.1;
            }
            let len = sc.seq.len() - start;
            debug_assert_eq!(len, entries.len());
            // Consecutive ring entries (b, c, t1), (c, d, t2) are the triangles t1 = (a, b, c),
            // t2 = (a, c, d): they share the edge (a, c) and coincide iff t1 lies on d. The pair
            // is also consecutive around plane c: test it once, from the lower plane.
            for k in 0..len {
                let (_, shared, t1) = sc.seq[start + k];
                let (_, d, t2) = sc.seq[start + (k + 1) % len];
                if (shared as usize) < a {
                    continue;
                }
                let tt1 = &self.tris[t1 as usize];
                let q = &self.planes[d as usize];
                // the float filter first; the plane identities only when it cannot decide
                let (v, b) = tt1.v.side_filter(q, self.eta);
                let on = !(v > b || v < -b) && {
                    let ids = [
                        self.planes[tt1.p[0] as usize].id,
                        self.planes[tt1.p[1] as usize].id,
                        self.planes[tt1.p[2] as usize].id,
                    ];
                    geometry::exact_side(frame, self.seed, ids, q.id) == 0
                };
                if on {
                    let (r1, r2) = (find(&mut sc.parent, t1), find(&mut sc.parent, t2));
                    if r1 != r2 {
                        let (lo, hi) = if r1 < r2 { (r1, r2) } else { (r2, r1) };
                        sc.parent[hi as usize] = lo;
                    }
                }
            }
            sc.rings.push((a as u32, start as u32, len as u32));
        }
        // Vertex classes, numbered in order of first appearance.
        sc.class.clear();
        sc.class.resize(nt, u32::MAX);
        out.vertices.clear();
        out.faces.clear();
        out.face_verts.clear();
        let mut acc = Measures::default();
        for ri in 0..sc.rings.len() {
            let (a, start, len) = sc.rings[ri];
            let fstart = out.face_verts.len();
            for k in 0..len as usize {
                let t = sc.seq[start as usize + k].2;
                let r = find(&mut sc.parent, t) as usize;
                if sc.class[r] == u32::MAX {
                    sc.class[r] = out.vertices.len() as u32;
                    out.vertices.push(self.tris[r].v.position());
                }
                let c = sc.class[r];
                if out.face_verts.len() == fstart || out.face_verts.last() != Some(&c) {
                    out.face_verts.push(c);
                }
            }
            while out.face_verts.len() > fstart + 1
                && out.face_verts[fstart] == *out.face_verts.last().unwrap()
            {
                out.face_verts.pop();
            }
            if out.face_verts.len() - fstart < 3 {
                out.face_verts.truncate(fstart);
                continue;
            }
            acc.push_face(out, fstart, &self.planes[a as usize]);
        }
        acc.finish(out);
    }
}

/// The running measures of a polyhedron whose faces are added one by one ([`Measures::push_face`]):
/// the one computation of face areas, volume and centroid, shared by [`ConvexCell::finish_into`]
/// and the Delaunay dual (`crate::delaunay`).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Measures {
    edges: usize,
    volume: f64,
    area: f64,
    cen: [f64; 3],
}

impl Measures {
    /// Adds the face whose polygon (at least three vertex indices, counter-clockwise seen from
    /// outside) is `out.face_verts[fstart..]`, on plane `pl`: its area vector and its volume by
    /// a fan from the first vertex (tetrahedra with the seed at the origin).
    #[inline]
    pub(crate) fn push_face(&mut self, out: &mut Polyhedron, fstart: usize, pl: &Plane) {
        let poly = &out.face_verts[fstart..];
        let v0 = out.vertices[poly[0] as usize];
        let mut av = [0.0; 3];
        for k in 1..poly.len() - 1 {
            let v1 = out.vertices[poly[k] as usize];
            let v2 = out.vertices[poly[k + 1] as usize];
            let e1 = [v1[0] - v0[0], v1[1] - v0[1], v1[2] - v0[2]];
            let e2 = [v2[0] - v0[0], v2[1] - v0[1], v2[2] - v0[2]];
            let cr = cross(e1, e2);
            av = [av[0] + cr[0], av[1] + cr[1], av[2] + cr[2]];
            let tv = dot(v0, cross(v1, v2)) / 6.0;
            self.volume += tv;
            for c in 0..3 {
                self.cen[c] += tv * (v0[c] + v1[c] + v2[c]) / 4.0;
            }
        }
        let normal = geometry::unit_normal(&pl.n);
        let area = 0.5 * dot(av, normal);
        self.area += area;
        self.edges += poly.len();
        out.faces.push(CellFace {
            id: pl.id,
            start: fstart as u32,
            len: poly.len() as u32,
            area,
            normal,
        });
    }

    /// Writes the volume, centroid, area and edge count into `out`.
    #[inline]
    pub(crate) fn finish(self, out: &mut Polyhedron) {
        let volume = self.volume;
        let cen = self.cen;
        out.centroid = if volume > 0.0 {
            [cen[0] / volume, cen[1] / volume, cen[2] / volume]
        } else {
            [0.0; 3]
        };
        out.volume = volume;
        out.area = self.area;
        out.edges = self.edges / 2;
    }
}

/// Rigorous error bounds of a finished cell ([`ConvexCell::finish_bounded`]), derived in
/// docs/exactness.md ("Error bounds of the output").
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ErrorBounds {
    /// Per vertex of the [`Polyhedron`]: a bound of the L1 distance between its computed
    /// position (local frame) and the exact Voronoi vertex ([`Vertex::position_error`]).
    pub vertex: Vec<f64>,
    /// Per face: a bound of |area - exact area|, from the vertex bounds, the rounding of the
    /// area computation of [`ConvexCell::finish_into`] and the error of the float normal.
    pub area: Vec<f64>,
}

/// 2^-1074, the smallest subnormal: the absolute error of a product that underflows is at
/// most half of it.
const SUBNORMAL: f64 = 4.940656458412465e-324;

/// A rigorous bound of |area~ - exact area| for a face computed as in
/// [`ConvexCell::finish_into`]: polygon `poly` over `verts` (local frame, each within
/// `err[k]` in L1 of its exact vertex), float plane normal `n` with |n~_c - d_c| <= u m_c
/// for the exact normal d, and `unit` = [`geometry::unit_normal`] of `n`. Derivation in
/// docs/exactness.md ("Error bounds of the output"); `+inf` when no finite bound is certain.
pub(crate) fn face_area_bound(
    verts: &[[f64; 3]],
    poly: &[u32],
    err: &[f64],
    n: &[f64; 3],
    m: &[f64; 3],
    unit: [f64; 3],
) -> f64 {
    const U: f64 = geometry::U;
    let len = poly.len();
    let v = |k: usize| verts[poly[k % len] as usize];
    let e = |k: usize| err[poly[k % len] as usize];
    let v0 = v(0);
    // the fan exactly as finish_into evaluates it, and the magnitudes of its products
    let (mut av, mut mag) = ([0.0f64; 3], [0.0f64; 3]);
    for k in 1..len - 1 {
        let (v1, v2) = (v(k), v(k + 1));
        let e1 = [v1[0] - v0[0], v1[1] - v0[1], v1[2] - v0[2]];
        let e2 = [v2[0] - v0[0], v2[1] - v0[1], v2[2] - v0[2]];
        let cr = cross(e1, e2);
        av = [av[0] + cr[0], av[1] + cr[1], av[2] + cr[2]];
        for c in 0..3 {
            let (a, b) = ((c + 1) % 3, (c + 2) % 3);
            mag[c] += (e1[a] * e2[b]).abs() + (e1[b] * e2[a]).abs();
        }
    }
    let g = (len as f64 + 8.0) * U;
    let dot_abs = |x: [f64; 3]| {
        x[0].abs() * unit[0].abs() + x[1].abs() * unit[1].abs() + x[2].abs() * unit[2].abs()
    };
    // (a) the fan's roundings (differences, products, sums), seen through the normal
    let e_fan = 0.5 * g * dot_abs(mag);
    // (b) the dot product with the normal (3 products, 2 sums; halving is exact)
    let e_dot = 0.5 * 4.0 * U * dot_abs(av);
    // (c) the vertex errors: |A(v) - A(x)| <= 1/2 sum e_k |v_{k+1} - v_{k-1}| + 3/2 sum e_k e_{k+1}
    let mut ve = 0.0;
    for k in 0..len {
        let (a, b) = (v(k + 1), v(k + len - 1));
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        ve += 0.5 * e(k) * d * (1.0 + 4.0 * U) + 1.5 * e(k) * e(k + 1);
    }
    let nn2 = unit[0] * unit[0] + unit[1] * unit[1] + unit[2] * unit[2];
    let e_vert = ve * nn2.sqrt() * (1.0 + 4.0 * U);
    // (d) the normal: area = A . n* exactly, and A . n~ - area = area (n* . n~ - 1) with
    // |n* . n~ - 1| <= | |n~|^2 - 1 | / 2 + |n~ - n*|^2 / 2
    let dlen = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let dn = U * (1.0 + 4.0 * U) * (m[0] + m[1] + m[2]);
    // below 2^-500 the squares of the normal may underflow: no bound is claimed
    if !(dlen > 3.0 * dn && dlen > 3.054936363499605e-151) {
        return f64::INFINITY;
    }
    let eps = 2.0 * dn * (1.0 + 4.0 * U) / (dlen * (1.0 - 4.0 * U) - dn) + 8.0 * U;
    let area_up =
        (0.5 * (av[0].abs() + av[1].abs() + av[2].abs() + g * (mag[0] + mag[1] + mag[2])) + ve)
            * (1.0 + 4.0 * U);
    let e_norm = area_up * (0.5 * ((nn2 - 1.0).abs() + 4.0 * U * nn2) + 0.5 * eps * eps);
    // products that underflow: at most 6 per fan triangle and 3 in the dot product, each off
    // by at most 2^-1075 absolute
    let e_tiny = (6 * len + 8) as f64 * SUBNORMAL;
    let b = (e_fan + e_dot + e_vert + e_norm + e_tiny) * (1.0 + 16.0 * U);
    if b.is_nan() { f64::INFINITY } else { b }
}

/// A rigorous bound of |volume~ - exact volume| for a polyhedron measured by [`Measures`]
/// (the fan of tetrahedra (seed, v_0, v_k, v_k+1) of every face), each vertex within `err[k]`
/// (L1, hence Euclidean) of its exact position, the exact polygons having the same vertex
/// sequence (docs/exactness.md, "The Delaunay-dual engine"). Per fan tetrahedron:
/// |det(v) - det(x)| <= prod (|v_k| + e_k) - prod |v_k| (multilinearity), the evaluation
/// dot(v_0, v_1 x v_2) / 6 errs by at most 6u |v_0|_1 |v_1|_1 |v_2|_1 / 6 (five roundings on
/// the permanent, which the product of L1 norms bounds, and the division), and the sum of N
/// terms by (N - 1) u sum |t_k|; everything times 1 + 16u for its own evaluation. `+inf` for
/// NaN.
#[cfg(test)]
pub(crate) fn volume_bound(p: &Polyhedron, err: &[f64]) -> f64 {
    const U: f64 = geometry::U;
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() * (1.0 + 4.0 * U);
    let l1 = |v: [f64; 3]| v[0].abs() + v[1].abs() + v[2].abs();
    let (mut b, mut sum_abs, mut count) = (0.0, 0.0, 0usize);
    for k in 0..p.faces.len() {
        let poly = p.polygon(k);
        let x0 = p.vertices[poly[0] as usize];
        let e0 = err[poly[0] as usize];
        for q in 1..poly.len() - 1 {
            let (x1, x2) = (
                p.vertices[poly[q] as usize],
                p.vertices[poly[q + 1] as usize],
            );
            let (e1, e2) = (err[poly[q] as usize], err[poly[q + 1] as usize]);
            let (r0, r1, r2) = (norm(x0), norm(x1), norm(x2));
            let vert = ((r0 + e0) * (r1 + e1) * (r2 + e2) - r0 * r1 * r2) * (1.0 + 8.0 * U);
            let round = U * l1(x0) * l1(x1) * l1(x2);
            b += vert / 6.0 + round;
            sum_abs += (dot(x0, cross(x1, x2)) / 6.0).abs();
            count += 1;
        }
    }
    let b = (b + count as f64 * U * sum_abs * (1.0 + 4.0 * U)) * (1.0 + 16.0 * U);
    if b.is_nan() { f64::INFINITY } else { b }
}

/// Reusable buffers of [`ConvexCell::finish_into`].
#[derive(Clone, Debug, Default)]
struct FinishScratch {
    count: Vec<u32>,
    fill: Vec<u32>,
    ring: Vec<(u32, u32, u32)>,
    parent: Vec<u32>,
    /// Ring entries (b, c, triangle) of each plane, in ring order.
    seq: Vec<(u32, u32, u32)>,
    rings: Vec<(u32, u32, u32)>,
    /// Per plane: index (within the current ring) of the entry starting at it.
    at: Vec<u32>,
    class: Vec<u32>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(seeds: &[[f64; 3]]) -> Frame<'_> {
        Frame {
            seeds,
            lo: [0.0; 3],
            hi: [1.0; 3],
            period: [1.0; 3],
        }
    }

    #[test]
    fn box_cell_is_the_unit_cube() {
        let seeds = [[0.25, 0.5, 0.75]];
        let f = frame(&seeds);
        let mut c = ConvexCell::new();
        c.reset_walled(&f, 0);
        let p = c.finish(&f);
        assert_eq!(p.faces.len(), 6);
        assert_eq!(p.vertices.len(), 8);
        assert_eq!(p.euler(), 2);
        assert!((p.volume - 1.0).abs() < 1e-15, "volume {}", p.volume);
        assert!((p.area - 6.0).abs() < 1e-14);
        // centroid of the cube relative to the seed
        assert!((p.centroid[0] - 0.25).abs() < 1e-15 && (p.centroid[2] + 0.25).abs() < 1e-15);
    }

    #[test]
    fn periodic_start_is_reused_bit_for_bit() {
        // The cached periodic cube must be exactly what `reset` computes for every seed: a
        // non-dyadic period, an offset origin, seeds on walls, corners and in between.
        let lo = [-1234.5, 0.1, 7.0e5];
        let period = [0.3, 0.7, 0.45];
        let seeds: Vec<[f64; 3]> = (0..9)
            .map(|k| {
                let t = [0.0, 0.999, 0.5, 0.123, 1.0 / 3.0, 0.75, 0.01, 0.9, 0.2][k];
                [0, 1, 2].map(|c| lo[c] + period[c] * ((t + 0.37 * c as f64) % 1.0))
            })
            .collect();
        let f = Frame {
            seeds: &seeds,
            lo,
            hi: [0, 1, 2].map(|c| lo[c] + period[c]),
            period,
        };
        let mut cached = ConvexCell::new();
        for i in 0..seeds.len() {
            cached.reset_periodic(&f, i);
            let mut fresh = ConvexCell::new();
            let j = i as u32;
            let b = |a: usize, s: i8| {
                let mut shift = [0i8; 3];
                shift[a] = s;
                PlaneId::Bisector { j, shift }
            };
            fresh.reset(
                &f,
                i,
                [b(0, -1), b(0, 1), b(1, -1), b(1, 1), b(2, -1), b(2, 1)],
            );
            assert_same_start(&cached, &fresh, i);
        }
    }

    /// Two started cells of seed `i` are the same bit for bit: seed, eta, planes, triangles.
    fn assert_same_start(x: &ConvexCell, y: &ConvexCell, i: usize) {
        assert_eq!(x.seed, i);
        assert_eq!(x.eta.to_bits(), y.eta.to_bits());
        assert_eq!(x.planes.len(), y.planes.len());
        for (a, b) in x.planes.iter().zip(&y.planes) {
            assert_eq!(a.id, b.id, "seed {i}");
            let bits = |p: &Plane| {
                [p.n[0], p.n[1], p.n[2], p.rhs, p.m[0], p.m[1], p.m[2], p.mr].map(f64::to_bits)
            };
            assert_eq!(bits(a), bits(b), "seed {i}: plane {:?}", a.id);
        }
        assert_eq!(x.tris.len(), y.tris.len());
        for (a, b) in x.tris.iter().zip(&y.tris) {
            assert_eq!(a.p, b.p);
            assert_eq!(a.v.h.map(f64::to_bits), b.v.h.map(f64::to_bits), "seed {i}");
            assert_eq!(a.v.p.map(f64::to_bits), b.v.p.map(f64::to_bits), "seed {i}");
            assert_eq!(a.rmax.to_bits(), b.rmax.to_bits(), "seed {i}");
        }
    }

    #[test]
    fn walled_start_matches_the_general_reset() {
        // The walled start (corners without determinants) is bit for bit the general
        // construction from the six walls: non-dyadic sides, an offset origin, seeds inside,
        // on walls (rhs 0: the general path), on edges and corners, one ulp from a wall.
        let lo = [-1234.5, 0.1, 7.0e5];
        let hi = [-1234.2, 0.8, 7.0e5 + 0.45];
        let mut seeds: Vec<[f64; 3]> = (0..40)
            .map(|k| {
                let t = (k as f64 * 0.6180339887498949) % 1.0;
                [0, 1, 2].map(|c| lo[c] + (hi[c] - lo[c]) * ((t + 0.37 * c as f64) % 1.0))
            })
            .collect();
        seeds.extend([
            lo,
            hi,
            [lo[0], 0.5, hi[2]],
            [lo[0], hi[1], 7.0e5 + 0.2],
            [f64::from_bits(lo[0].to_bits() - 1), 0.3, 7.0e5 + 0.1],
            [-1234.3, f64::from_bits(hi[1].to_bits() - 1), 7.0e5 + 0.3],
        ]);
        let f = Frame {
            seeds: &seeds,
            lo,
            hi,
            period: [0, 1, 2].map(|c| hi[c] - lo[c]),
        };
        let w = |axis: u8, high: bool| PlaneId::Wall { axis, high };
        let mut fast = ConvexCell::new();
        for i in 0..seeds.len() {
            fast.reset_walled(&f, i);
            let mut general = ConvexCell::new();
            general.reset(
                &f,
                i,
                [
                    w(0, false),
                    w(0, true),
                    w(1, false),
                    w(1, true),
                    w(2, false),
                    w(2, true),
                ],
            );
            assert_same_start(&fast, &general, i);
        }
    }

    #[test]
    fn two_seeds_split_the_cube_in_half() {
        let seeds = [[0.25, 0.5, 0.5], [0.75, 0.5, 0.5]];
        let f = frame(&seeds);
        let mut c = ConvexCell::new();
        c.reset_walled(&f, 0);
        assert_eq!(
            c.clip(
                &f,
                PlaneId::Bisector {
                    j: 1,
                    shift: [0; 3]
                }
            ),
            Clip::Cut
        );
        let p = c.finish(&f);
        assert_eq!(p.faces.len(), 6);
        assert!((p.volume - 0.5).abs() < 1e-15);
        assert_eq!(p.euler(), 2);
    }

    #[test]
    fn plane_through_an_edge_adds_no_face() {
        // The cell of (0.5,0.5,0.5) cut by the bisectors with (1.5,0.5,0.5) and (0.5,1.5,0.5) is
        // the unit cube; the bisector with (1.5,1.5,0.5) passes exactly through its edge
        // x = y = 1 (four co-circular seeds): it must touch and cut nothing.
        let seeds = [
            [0.5, 0.5, 0.5],
            [1.5, 0.5, 0.5],
            [0.5, 1.5, 0.5],
            [1.5, 1.5, 0.5],
        ];
        let f = Frame {
            seeds: &seeds,
            lo: [0.0; 3],
            hi: [2.0, 2.0, 1.0],
            period: [2.0, 2.0, 1.0],
        };
        let mut c = ConvexCell::new();
        c.reset_walled(&f, 0);
        assert_eq!(
            c.clip(
                &f,
                PlaneId::Bisector {
                    j: 1,
                    shift: [0; 3]
                }
            ),
            Clip::Cut
        );
        assert_eq!(
            c.clip(
                &f,
                PlaneId::Bisector {
                    j: 2,
                    shift: [0; 3]
                }
            ),
            Clip::Cut
        );
        assert_eq!(
            c.clip(
                &f,
                PlaneId::Bisector {
                    j: 3,
                    shift: [0; 3]
                }
            ),
            Clip::Missed
        );
        let p = c.finish(&f);
        assert_eq!(p.faces.len(), 6);
        assert_eq!(p.vertices.len(), 8);
        assert!((p.volume - 1.0).abs() < 1e-15);
    }

    #[test]
    fn octahedron_with_degenerate_vertices() {
        // Centre seed with the 8 cube corners at (+-1,+-1,+-1): the cell is the octahedron
        // |x|+|y|+|z| <= 1.5, whose 6 vertices are each shared by 4 faces. Volume 4/3 * 1.5^3.
        let mut seeds = vec![[0.0, 0.0, 0.0]];
        for k in 0..8 {
            seeds.push([
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            ]);
        }
        let f = Frame {
            seeds: &seeds,
            lo: [-4.0; 3],
            hi: [4.0; 3],
            period: [8.0; 3],
        };
        let mut c = ConvexCell::new();
        c.reset_walled(&f, 0);
        for j in 1..9 {
            c.clip(&f, PlaneId::Bisector { j, shift: [0; 3] });
        }
        let p = c.finish(&f);
        assert_eq!(p.faces.len(), 8, "faces");
        assert_eq!(p.vertices.len(), 6, "merged vertices");
        assert_eq!(p.edges, 12);
        assert_eq!(p.euler(), 2);
        let exact = 4.0 / 3.0 * 1.5f64.powi(3);
        assert!(
            (p.volume - exact).abs() < 1e-14 * exact,
            "{} vs {}",
            p.volume,
            exact
        );
        for k in 0..p.faces.len() {
            assert_eq!(p.polygon(k).len(), 3);
        }
    }
}
