//! The distributed tessellation (docs/distributed.md): decomposition by point counts, halos
//! of whole grid blocks exchanged between ranks, cells certified by the blocks their search
//! visited, wider halos until every owned cell is certified, results gathered on rank 0 in
//! the single-process order.

use super::codec::{Dec, Enc};
use super::comm::Comm;
use super::fault;
use super::input::Part;
use crate::error::{Error, Result};
use crate::tessellate::grid::Grid;
use crate::tessellate::subset::{self, SubsetCell, SubsetFace};
use crate::tessellate::{CellRecord, Domain, Neighbor, Summary, Sums};

/// Default halo width in grid blocks (a block holds about two seeds): measured on Poisson
/// seeds, a cell's search ends after shell 2 or 3 of blocks around its own
/// (docs/distributed.md), so nearly every cell is certified in the first round.
pub const DEFAULT_HALO: i64 = 3;

/// What rank 0 receives: every cell (in seed order), the owned faces in the single-process
/// face order (owner, face) if asked, every seed (in seed order) if asked, and the summary.
pub struct Assembled {
    pub cells: Vec<CellRecord>,
    pub faces: Option<Vec<(u32, SubsetFace)>>,
    pub seeds: Option<Vec<[f64; 3]>>,
    pub summary: Summary,
}

/// Per-rank figures of a run.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RankInfo {
    pub rank: usize,
    pub owned: usize,
    /// Seeds received from other ranks in the last round.
    pub halo: usize,
    /// Final halo width in blocks.
    pub halo_blocks: i64,
    pub rounds: usize,
    /// Cells recomputed after a first uncertified attempt.
    pub recomputed: usize,
    /// Bytes held by the rank's seed input (its part of the seeds, ids and points: every
    /// input is partitioned) while its cells are computed.
    pub input_bytes: usize,
    /// Bytes held by the rank's seed input, its local seeds, grid and results at the end of
    /// its last round.
    pub bytes: usize,
    pub compute_s: f64,
}

/// Per axis, the inclusive range of block coordinates (unwrapped, periodic ones may leave
/// [0, dims)) whose blocks a rank holds completely.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Range {
    lo: [i64; 3],
    hi: [i64; 3],
}

impl Range {
    fn empty() -> Range {
        Range {
            lo: [1; 3],
            hi: [0; 3],
        }
    }
    fn is_empty(&self) -> bool {
        (0..3).any(|c| self.lo[c] > self.hi[c])
    }
    /// Widened by `h` blocks (clamped to the grid when walled).
    fn widen(&self, h: i64, dims: [usize; 3], periodic: bool) -> Range {
        if self.is_empty() {
            return *self;
        }
        let mut r = *self;
        for c in 0..3 {
            r.lo[c] -= h;
            r.hi[c] += h;
            if !periodic {
                r.lo[c] = r.lo[c].max(0);
                r.hi[c] = r.hi[c].min(dims[c] as i64 - 1);
            }
        }
        r
    }
    fn full(&self, c: usize, dims: [usize; 3], periodic: bool) -> bool {
        let n = dims[c] as i64;
        if periodic {
            self.hi[c] - self.lo[c] + 1 >= n
        } else {
            self.lo[c] <= 0 && self.hi[c] >= n - 1
        }
    }
    /// Whether block `t` (in [0, dims)) is held.
    fn holds(&self, t: [usize; 3], dims: [usize; 3], periodic: bool) -> bool {
        !self.is_empty()
            && (0..3).all(|c| {
                let (t, n) = (t[c] as i64, dims[c] as i64);
                if self.full(c, dims, periodic) {
                    true
                } else if periodic {
                    (t - self.lo[c]).rem_euclid(n) <= self.hi[c] - self.lo[c]
                } else {
                    self.lo[c] <= t && t <= self.hi[c]
                }
            })
    }
    /// The halo width beyond `own` (the owned blocks' range) that holds every block within
    /// Chebyshev distance `shell` of `home`, when this range does not; 0 when it does.
    fn missing(
        &self,
        own: &Range,
        home: [usize; 3],
        shell: i64,
        dims: [usize; 3],
        periodic: bool,
    ) -> i64 {
        let mut need = 0;
        for c in 0..3 {
            if self.full(c, dims, periodic) {
                continue;
            }
            let (mut a, mut b) = (home[c] as i64 - shell, home[c] as i64 + shell);
            if !periodic {
                a = a.max(0);
                b = b.min(dims[c] as i64 - 1);
            }
            if a < self.lo[c] || b > self.hi[c] {
                need = need.max(own.lo[c] - a).max(b - own.hi[c]);
            }
        }
        need
    }
    /// The held blocks as a grid window ([`Grid::windowed`]): per axis the first block (in
    /// [0, dims)) and the count (the whole axis when the range covers it).
    fn window(&self, dims: [usize; 3], periodic: bool) -> ([usize; 3], [usize; 3]) {
        let (mut lo, mut len) = ([0; 3], dims);
        for c in 0..3 {
            if self.is_empty() {
                len[c] = 0;
            } else if !self.full(c, dims, periodic) {
                lo[c] = self.lo[c].rem_euclid(dims[c] as i64) as usize;
                len[c] = (self.hi[c] - self.lo[c] + 1) as usize;
            }
        }
        (lo, len)
    }
    fn encode(&self, e: &mut Enc) {
        (0..3).for_each(|c| e.i64(self.lo[c]));
        (0..3).for_each(|c| e.i64(self.hi[c]));
    }
    fn decode(d: &mut Dec) -> Result<Range> {
        Ok(Range {
            lo: [d.i64()?, d.i64()?, d.i64()?],
            hi: [d.i64()?, d.i64()?, d.i64()?],
        })
    }
}

/// A certified cell, with global ids: its grid block (flat, single-process numbering), the
/// record, its owned faces, and whether every seed of its block is owned by this rank (then
/// no other rank has a cell in the block: the face numbering counts the block as a whole).
pub(crate) struct Done {
    pub(crate) block: u64,
    pub(crate) rec: CellRecord,
    pub(crate) faces: Vec<SubsetFace>,
    pub(crate) alone: bool,
}

fn encode_done(d: &Done, e: &mut Enc) {
    let r = &d.rec;
    e.u64(d.block);
    e.u64(r.id as u64);
    e.f64(r.volume);
    e.xyz(&r.centroid);
    e.f64(r.area);
    e.u64(r.faces as u64);
    e.u64(r.vertices as u64);
    e.u64(r.edges as u64);
    e.u64(r.clips as u64);
    e.u64(d.faces.len() as u64);
    for f in &d.faces {
        e.i64(f.neighbor.code());
        f.shift.iter().for_each(|&s| e.i64(s as i64));
        e.xyz(&f.normal);
        e.f64(f.offset);
        e.f64(f.area);
        e.u64(f.vertices.len() as u64);
        f.vertices.iter().for_each(|v| e.xyz(v));
    }
}

fn decode_done(d: &mut Dec) -> Result<Done> {
    let block = d.u64()?;
    let small = |x: u64| -> Result<u32> {
        u32::try_from(x).map_err(|_| Error::Internal(format!("count {x} out of range")))
    };
    let rec = CellRecord {
        id: small(d.u64()?)?,
        volume: d.f64()?,
        centroid: d.xyz()?,
        area: d.f64()?,
        faces: small(d.u64()?)?,
        vertices: small(d.u64()?)?,
        edges: small(d.u64()?)?,
        clips: small(d.u64()?)?,
    };
    let nf = d.u64()?;
    let mut faces = Vec::new();
    for _ in 0..nf {
        let k = d.i64()?;
        let neighbor = Neighbor::from_code(k)
            .ok_or_else(|| Error::Internal(format!("neighbour code {k} out of range")))?;
        let mut shift = [0i8; 3];
        for s in &mut shift {
            *s = i8::try_from(d.i64()?)
                .map_err(|_| Error::Internal("periodic shift out of range".into()))?;
        }
        let normal = d.xyz()?;
        let offset = d.f64()?;
        let area = d.f64()?;
        let nv = d.u64()?;
        let mut vertices = Vec::new();
        for _ in 0..nv {
            vertices.push(d.xyz()?);
        }
        faces.push(SubsetFace {
            neighbor,
            shift,
            normal,
            offset,
            area,
            vertices,
        });
    }
    // `alone` serves the per-rank face numbering, not the assembly on rank 0
    Ok(Done {
        block,
        rec,
        faces,
        alone: false,
    })
}

/// Tessellates the seeds whose parts the ranks of `comm` pass (`part`: this rank's owned
/// seeds, validated; `input_bytes`: what the rank holds of the input meanwhile); `halo` is
/// the first halo width in blocks; `pool` runs the cells; with `with_seeds`, rank 0 also
/// receives every seed (for the cells file). Rank 0 gets the assembled result and every
/// rank's figures; the other ranks get `None`. Collective: every rank must call it.
#[allow(clippy::too_many_arguments)]
pub fn tessellate(
    comm: &Comm,
    domain: &Domain,
    part: &Part,
    input_bytes: usize,
    with_faces: bool,
    with_seeds: bool,
    halo: Option<usize>,
    pool: &rayon::ThreadPool,
    log: &dyn Fn(&str),
) -> Result<Option<(Assembled, Vec<RankInfo>)>> {
    let (done, info) = certify_part(comm, domain, part, input_bytes, with_faces, halo, pool, log)?;
    assemble(comm, domain, part, with_faces, with_seeds, done, &info)
}

/// Every owned cell of this rank's part, certified (global ids), and the rank's figures.
/// Collective.
#[allow(clippy::too_many_arguments)]
pub(crate) fn certify_part(
    comm: &Comm,
    domain: &Domain,
    part: &Part,
    input_bytes: usize,
    with_faces: bool,
    halo: Option<usize>,
    pool: &rayon::ThreadPool,
    log: &dyn Fn(&str),
) -> Result<(Vec<Done>, RankInfo)> {
    let (done, info, _) = certify_held(
        comm,
        domain,
        part,
        input_bytes,
        with_faces,
        false,
        halo,
        pool,
        log,
    )?;
    Ok((done, info))
}

/// The seeds a rank held (owned and received) in its last round: global ids, increasing,
/// and points.
pub(crate) type Held = (Vec<u32>, Vec<[f64; 3]>);

/// [`certify_part`], and with `keep` the seeds held in the last round ([`Held`]): the held
/// range only widens from round to round (the halo width never falls), so they include every
/// seed any certified cell's computation read, its faces' neighbours among them. Collective.
#[allow(clippy::too_many_arguments)]
pub(crate) fn certify_held(
    comm: &Comm,
    domain: &Domain,
    part: &Part,
    input_bytes: usize,
    with_faces: bool,
    keep: bool,
    halo: Option<usize>,
    pool: &rayon::ThreadPool,
    log: &dyn Fn(&str),
) -> Result<(Vec<Done>, RankInfo, Option<Held>)> {
    let t0 = std::time::Instant::now();
    let (me, k) = (comm.rank, comm.size);
    let periodic = domain.periodic;
    let dims = Grid::dims_for(domain, part.n);
    // the grid's geometry only (an empty window: no block table)
    let geometry = Grid::windowed(domain, &[], dims, [0; 3], [0; 3])?;
    let flat = |b: [usize; 3]| ((b[2] * dims[1] + b[1]) * dims[0] + b[0]) as u64;
    // owned seeds in global index order, with their blocks
    let owned: &[u32] = &part.ids;
    let blocks: Vec<[usize; 3]> = part.pts.iter().map(|p| geometry.block_of(p)).collect();
    let mut own = Range::empty();
    for (n, b) in blocks.iter().enumerate() {
        for c in 0..3 {
            let t = b[c] as i64;
            if n == 0 {
                own.lo[c] = t;
                own.hi[c] = t;
            } else {
                own.lo[c] = own.lo[c].min(t);
                own.hi[c] = own.hi[c].max(t);
            }
        }
    }
    let max_dim = *dims.iter().max().unwrap_or(&1) as i64;
    let mut h = halo.map_or(DEFAULT_HALO, |h| (h as i64).min(max_dim));
    // pending: indices into `owned`, in grid order (neighbouring cells computed together keep
    // their seeds in cache: in seed order the cells run 2x slower)
    let mut pending: Vec<usize> = (0..owned.len()).collect();
    pending.sort_unstable_by_key(|&n| (flat(blocks[n]), owned[n]));
    // the owned seeds per block (a block whose every seed is owned here is the rank's alone)
    let mut own_count: std::collections::HashMap<u64, usize> = std::collections::HashMap::new();
    for b in &blocks {
        *own_count.entry(flat(*b)).or_default() += 1;
    }
    let mut done: Vec<Done> = Vec::with_capacity(owned.len());
    let (mut rounds, mut recomputed) = (0usize, 0usize);
    let (mut halo_n, mut bytes);
    let mut held: Option<Held> = None;
    loop {
        rounds += 1;
        // the previous round's seeds freed before this round's arrive
        drop(held.take());
        let mine = own.widen(h, dims, periodic);
        let mut e = Enc::default();
        mine.encode(&mut e);
        let ranges = comm
            .all_gather(&e.0)?
            .iter()
            .map(|b| Range::decode(&mut Dec::new(b)))
            .collect::<Result<Vec<Range>>>()?;
        // send every owned seed in another rank's held blocks to it
        let mut out: Vec<Enc> = (0..k).map(|_| Enc::default()).collect();
        for (n, &i) in owned.iter().enumerate() {
            for (r, range) in ranges.iter().enumerate() {
                if r != me && range.holds(blocks[n], dims, periodic) {
                    out[r].u64(i as u64);
                    out[r].xyz(&part.pts[n]);
                }
            }
        }
        let out: Vec<Vec<u8>> = out.into_iter().map(|e| e.0).collect();
        let got = comm.all_to_all(&out)?;
        drop(out);
        // this rank's own step (decoding what it received, its cells, their certificates):
        // agreed, so a failure here fails every rank before the next collective
        let step = (|| -> Result<(usize, usize, Vec<usize>, i64, Option<Held>)> {
            fault::inject("certify", me)?;
            // local seeds: owned and received, in global index order
            let mut local: Vec<(u32, [f64; 3])> = owned
                .iter()
                .copied()
                .zip(part.pts.iter().copied())
                .collect();
            for buf in &got {
                let mut d = Dec::new(buf);
                while !d.done() {
                    let i = u32::try_from(d.u64()?)
                        .map_err(|_| Error::Internal("seed id out of range".into()))?;
                    local.push((i, d.xyz()?));
                }
            }
            let halo_n = local.len() - owned.len();
            local.sort_unstable_by_key(|x| x.0);
            let gid: Vec<u32> = local.iter().map(|x| x.0).collect();
            let pts: Vec<[f64; 3]> = local.iter().map(|x| x.1).collect();
            drop(local);
            // the block table of the held blocks only (`Grid::windowed`: the cells are those
            // of the whole grid of the same seeds)
            let (lo, len) = mine.window(dims, periodic);
            let grid = Grid::windowed(domain, &pts, dims, lo, len)?;
            let ids: Vec<u32> = pending
                .iter()
                .map(|&n| gid.binary_search(&owned[n]).map(|p| p as u32))
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| Error::Internal("an owned seed is missing locally".into()))?;
            // the cells in parallel on this rank's threads; MPI is called from this thread only
            let cells: Vec<SubsetCell> =
                pool.install(|| subset::compute(domain, &pts, &grid, &ids, with_faces));
            let mut still = Vec::new();
            let mut need = 0i64;
            for (c, &n) in cells.into_iter().zip(pending.iter()) {
                let miss = mine.missing(&own, c.home, c.last_shell, dims, periodic);
                if miss > 0 {
                    still.push(n);
                    need = need.max(miss);
                    continue;
                }
                let mut rec = c.record;
                rec.id = gid[rec.id as usize];
                let faces = c
                    .faces
                    .into_iter()
                    .map(|mut f| {
                        if let Neighbor::Cell(j) = f.neighbor {
                            f.neighbor = Neighbor::Cell(gid[j as usize]);
                        }
                        f
                    })
                    .collect();
                // the home block is in the owned range, so the rank holds all its seeds
                let alone = own_count.get(&flat(c.home)) == Some(&grid.block_len(c.home));
                done.push(Done {
                    block: flat(c.home),
                    rec,
                    faces,
                    alone,
                });
            }
            let bytes = pts.len() * 28 + grid.bytes();
            drop(grid);
            Ok((halo_n, bytes, still, need, keep.then_some((gid, pts))))
        })();
        drop(got);
        let (halo_now, held_bytes, still, need, now_held) = comm.agree(step)?;
        held = now_held;
        halo_n = halo_now;
        bytes = input_bytes
            + held_bytes
            + done
                .iter()
                .map(|d| {
                    std::mem::size_of::<Done>()
                        + d.faces
                            .iter()
                            .map(|f| std::mem::size_of::<SubsetFace>() + 24 * f.vertices.len())
                            .sum::<usize>()
                })
                .sum::<usize>();
        if rounds > 1 {
            recomputed += pending.len();
        }
        pending = still;
        let mut e = Enc::default();
        e.u64(pending.len() as u64);
        let left: u64 = comm
            .all_gather(&e.0)?
            .iter()
            .map(|b| Dec::new(b).u64())
            .sum::<Result<u64>>()?;
        log(&format!(
            "round {rounds}: halo {h} blocks on rank 0, {left} cells left to certify"
        ));
        if left == 0 {
            break;
        }
        if !pending.is_empty() {
            h = need.max(h + 1).min(max_dim);
        }
    }
    let info = RankInfo {
        rank: me,
        owned: owned.len(),
        halo: halo_n,
        halo_blocks: h,
        rounds,
        recomputed,
        input_bytes,
        bytes,
        compute_s: t0.elapsed().as_secs_f64(),
    };
    Ok((done, info, held))
}

/// The summary of every rank's certified cells: each rank sums its own cells exactly
/// ([`Sums`]), the limbs are summed over the ranks (integers: exact, in any order), and the
/// result is the single-process summary, bit for bit, on every rank. No cell record leaves its
/// rank. Collective.
pub(crate) fn reduce_summary(
    comm: &Comm,
    domain: &Domain,
    done: &[Done],
    seeds: usize,
) -> Result<Summary> {
    let mut sums = Sums::default();
    done.iter().for_each(|d| sums.add(&d.rec));
    let mut l = sums.limbs();
    comm.sum_u64(&mut l)?;
    let summary = Sums::from_limbs(&l)?.summary(domain);
    if summary.cells != seeds {
        return Err(Error::Internal(format!(
            "{} cells summed for {seeds} seeds",
            summary.cells
        )));
    }
    Ok(summary)
}

/// Gathers the certified cells (and with `with_seeds` the seeds) on rank 0 in the
/// single-process order; the summary is reduced rank by rank ([`reduce_summary`]), and with
/// neither faces nor seeds asked (streaming without a cells file) no cell is gathered.
/// Collective.
fn assemble(
    comm: &Comm,
    domain: &Domain,
    part: &Part,
    with_faces: bool,
    with_seeds: bool,
    done: Vec<Done>,
    info: &RankInfo,
) -> Result<Option<(Assembled, Vec<RankInfo>)>> {
    let n = part.n;
    let seeds = if with_seeds {
        let mut e = Enc::default();
        for (&i, p) in part.ids.iter().zip(&part.pts) {
            e.u64(i as u64);
            e.xyz(p);
        }
        match comm.gather(&e.0)? {
            None => None,
            Some(parts) => {
                let mut all = vec![None; n];
                for b in &parts {
                    let mut d = Dec::new(b);
                    while !d.done() {
                        let (i, p) = (d.u64()? as usize, d.xyz()?);
                        let s = all
                            .get_mut(i)
                            .ok_or_else(|| Error::Internal(format!("seed {i} out of range")))?;
                        if s.replace(p).is_some() {
                            return Err(Error::Internal(format!("seed {i} gathered twice")));
                        }
                    }
                }
                Some(
                    all.into_iter()
                        .enumerate()
                        .map(|(i, s)| {
                            s.ok_or_else(|| Error::Internal(format!("seed {i} not gathered")))
                        })
                        .collect::<Result<Vec<[f64; 3]>>>()?,
                )
            }
        }
    } else {
        None
    };
    let mut e = Enc::default();
    e.0.extend_from_slice(&serde_json::to_vec(info).map_err(|x| Error::Internal(x.to_string()))?);
    let infos = comm.gather(&e.0)?;
    let summary = reduce_summary(comm, domain, &done, n)?;
    if !with_faces && !with_seeds {
        drop(done);
        let Some(infos) = infos else {
            return Ok(None);
        };
        let infos = infos
            .iter()
            .map(|b| serde_json::from_slice(b).map_err(|x| Error::Internal(x.to_string())))
            .collect::<Result<Vec<RankInfo>>>()?;
        return Ok(Some((
            Assembled {
                cells: Vec::new(),
                faces: None,
                seeds,
                summary,
            },
            infos,
        )));
    }
    let mut e = Enc::default();
    for d in &done {
        encode_done(d, &mut e);
    }
    drop(done);
    let parts = comm.gather(&e.0)?;
    let (Some(parts), Some(infos)) = (parts, infos) else {
        return Ok(None);
    };
    let infos = infos
        .iter()
        .map(|b| serde_json::from_slice(b).map_err(|x| Error::Internal(x.to_string())))
        .collect::<Result<Vec<RankInfo>>>()?;
    let mut all: Vec<Done> = Vec::with_capacity(n);
    for p in &parts {
        let mut d = Dec::new(p);
        while !d.done() {
            all.push(decode_done(&mut d)?);
        }
    }
    drop(parts);
    if all.len() != n {
        return Err(Error::Internal(format!(
            "{} cells gathered for {n} seeds",
            all.len()
        )));
    }
    // the single-process order: grid blocks, then seed index within a block
    all.sort_unstable_by_key(|d| (d.block, d.rec.id));
    let mut cells = vec![None; n];
    let mut faces = with_faces.then(Vec::new);
    for d in all {
        let id = d.rec.id;
        if let Some(f) = faces.as_mut() {
            f.extend(d.faces.into_iter().map(|x| (id, x)));
        }
        if cells[id as usize].replace(d.rec).is_some() {
            return Err(Error::Internal(format!("cell {id} computed twice")));
        }
    }
    let cells = cells
        .into_iter()
        .enumerate()
        .map(|(i, c)| c.ok_or_else(|| Error::Internal(format!("cell {i} not computed"))))
        .collect::<Result<Vec<CellRecord>>>()?;
    Ok(Some((
        Assembled {
            cells,
            faces,
            seeds,
            summary,
        },
        infos,
    )))
}

/// The global id of the first owned face of each of this rank's cells, in the single-process
/// face order (cells by flat block, then seed index; each cell's owned faces contiguous), by
/// prefix sums of face counts: `done` is sorted here by (block, seed) and the result is
/// aligned with it. The flat block numbers [0, B) are cut into K equal intervals, interval j
/// numbered by rank j: every rank sends rank j, for each of its blocks in interval j, one
/// entry (block, seed, faces): the block's total when the rank is alone in the block (it
/// owns every seed there), else one entry per cell. Rank j orders what it received by
/// (block, seed) (exact: a block with entries from several ranks has one entry per cell),
/// sums the face counts in that order, and the interval totals' exclusive prefix (one
/// all-gather of one integer per rank) places each interval; each entry's start goes back to
/// its sender. A rank sends and receives about its blocks' and shared cells' worth of
/// entries (24 B each; the starts 8 B): nothing grows with the global seed count. Collective.
pub(crate) fn face_starts(
    comm: &Comm,
    domain: &Domain,
    seeds: usize,
    done: &mut [Done],
) -> Result<Vec<u32>> {
    let k = comm.size;
    let dims = Grid::dims_for(domain, seeds);
    let blocks = (dims[0] * dims[1] * dims[2]) as u128;
    let interval = |b: u64| ((b as u128 * k as u128) / blocks) as usize;
    done.sort_unstable_by_key(|d| (d.block, d.rec.id));
    // this rank's entries in send order (by block, so by destination): (first cell, cells)
    let mut entries: Vec<(usize, usize)> = Vec::new();
    let mut out: Vec<Enc> = (0..k).map(|_| Enc::default()).collect();
    let mut at = 0;
    while at < done.len() {
        let d = &done[at];
        let mut end = at + 1;
        if d.alone {
            while end < done.len() && done[end].block == d.block {
                end += 1;
            }
        }
        let faces: usize = done[at..end].iter().map(|c| c.faces.len()).sum();
        let e = &mut out[interval(d.block).min(k - 1)];
        e.u64(d.block);
        e.u64(d.rec.id as u64);
        e.u64(faces as u64);
        entries.push((at, end - at));
        at = end;
    }
    let out: Vec<Vec<u8>> = out.into_iter().map(|e| e.0).collect();
    let got = comm.all_to_all(&out)?;
    drop(out);
    // rank j's interval: its entries in (block, seed) order, the running sums
    let me = comm.rank;
    let numbered = (|| -> Result<(Vec<Vec<u64>>, u64)> {
        let mut all: Vec<(u64, u64, u64, usize, usize)> = Vec::new();
        for (r, b) in got.iter().enumerate() {
            let mut d = Dec::new(b);
            let mut n = 0;
            while !d.done() {
                let (block, id, faces) = (d.u64()?, d.u64()?, d.u64()?);
                if block as u128 >= blocks || interval(block) != me {
                    return Err(Error::Internal(format!(
                        "block {block} numbered outside its interval"
                    )));
                }
                all.push((block, id, faces, r, n));
                n += 1;
            }
        }
        all.sort_unstable();
        let mut back: Vec<Vec<u64>> = got.iter().map(|b| vec![0; b.len() / 24]).collect();
        let mut sum = 0u64;
        for w in all.windows(2) {
            if (w[0].0, w[0].1) == (w[1].0, w[1].1) {
                return Err(Error::Internal(format!("cell {} numbered twice", w[0].1)));
            }
        }
        for (_, _, faces, r, n) in all {
            back[r][n] = sum;
            sum += faces;
        }
        Ok((back, sum))
    })();
    drop(got);
    let (mut back, total) = comm.agree(numbered)?;
    let mut e = Enc::default();
    e.u64(total);
    let totals = comm.all_gather(&e.0)?;
    let mut base = 0u64;
    for b in &totals[..me] {
        base += Dec::new(b).u64()?;
    }
    let back: Vec<Vec<u8>> = back
        .iter_mut()
        .map(|v| {
            let mut e = Enc::default();
            v.iter().for_each(|&s| e.u64(base + s));
            e.0
        })
        .collect();
    let got = comm.all_to_all(&back)?;
    drop(back);
    let starts = (|| -> Result<Vec<u32>> {
        let mut starts = vec![0u32; done.len()];
        let mut it = entries.iter();
        for b in &got {
            let mut d = Dec::new(b);
            while !d.done() {
                let s = d.u64()?;
                let &(first, cells) = it
                    .next()
                    .ok_or_else(|| Error::Internal("more face starts than entries".into()))?;
                let mut s = s;
                for (c, d) in done[first..first + cells].iter().enumerate() {
                    let end = s + d.faces.len() as u64;
                    if end > u32::MAX as u64 + 1 {
                        return Err(Error::Input("more than 2^32 faces".into()));
                    }
                    starts[first + c] = s as u32;
                    s = end;
                }
            }
        }
        if it.next().is_some() {
            return Err(Error::Internal("fewer face starts than entries".into()));
        }
        Ok(starts)
    })();
    comm.agree(starts)
}

/// One rank's share of a tessellation written as per-rank files: its cells (seed order), its
/// cells' owned faces with their global ids (increasing: the single-process face order), and
/// on rank 0 the summary and every rank's figures.
pub struct Share {
    pub cells: Vec<CellRecord>,
    pub faces: Vec<(u32, u32, SubsetFace)>,
    pub summary: Option<Summary>,
    pub infos: Option<Vec<RankInfo>>,
}

/// Tessellates the ranks' parts over the ranks (as [`tessellate`]) without assembling the
/// cells and faces: each rank keeps its own (its part's seeds, in the same order as its
/// cells), numbered as one process numbers them; the summary is reduced rank by rank
/// ([`reduce_summary`]: no cell record is gathered). Collective.
#[allow(clippy::too_many_arguments)]
pub fn tessellate_share(
    comm: &Comm,
    domain: &Domain,
    part: &Part,
    input_bytes: usize,
    with_faces: bool,
    halo: Option<usize>,
    pool: &rayon::ThreadPool,
    log: &dyn Fn(&str),
) -> Result<Share> {
    let n = part.n;
    let (mut done, info) =
        certify_part(comm, domain, part, input_bytes, with_faces, halo, pool, log)?;
    let starts = if with_faces {
        Some(face_starts(comm, domain, n, &mut done)?)
    } else {
        None
    };
    let summary = reduce_summary(comm, domain, &done, n)?;
    let mut e = Enc::default();
    e.0.extend_from_slice(&serde_json::to_vec(&info).map_err(|x| Error::Internal(x.to_string()))?);
    let infos = comm.gather(&e.0)?;
    let summary = infos.is_some().then_some(summary);
    let infos = infos
        .map(|v| {
            v.iter()
                .map(|b| serde_json::from_slice(b).map_err(|x| Error::Internal(x.to_string())))
                .collect::<Result<Vec<RankInfo>>>()
        })
        .transpose()?;
    // faces in the single-process order restricted to this rank: cells by (block, seed),
    // the order `face_starts` left `done` in
    let mut faces = Vec::new();
    if let Some(starts) = &starts {
        for (d, &s) in done.iter_mut().zip(starts) {
            let id = d.rec.id;
            for (j, f) in std::mem::take(&mut d.faces).into_iter().enumerate() {
                faces.push((s + j as u32, id, f));
            }
        }
    }
    let mut cells: Vec<CellRecord> = done.into_iter().map(|d| d.rec).collect();
    cells.sort_unstable_by_key(|c| c.id);
    Ok(Share {
        cells,
        faces,
        summary,
        infos,
    })
}
