//! The distributed face sampler (docs/distributed.md, "simulate"): every rank holds the faces
//! of its certified cells, the shell areas and the tree of counts are summed over the ranks
//! in exact integers, each rank draws the points of its own pieces from streams keyed by
//! global ids, and rank 0 gathers them in the one-process order
//! ([`crate::sampling::AreaTable::sample`]), so the catalog does not depend on the rank count.

use super::codec::{Dec, Enc};
use super::comm::Comm;
use super::input::Part;
use super::tessellate::{Held, RankInfo, certify_held, face_starts};
use crate::error::{Error, Result};
use crate::sampling::draw::{KEY_LOW_BITS, Parts};
use crate::sampling::{FacePoint, Tag};
use crate::tessellate::{Domain, Neighbor, Tessellation};

/// The faces one rank holds of a distributed network.
pub struct Network {
    /// This rank's certified cells' owned faces (no cells, no references).
    pub(crate) part: Tessellation,
    /// (seed, the global id in the single-process face order of its first owned face) of
    /// this rank's cells, by seed (8 B per owned cell): each rank numbers its own points.
    starts: Vec<(u32, u32)>,
    /// The global seed count.
    pub(crate) seeds: usize,
    /// This rank's figures.
    pub info: RankInfo,
}

/// Tessellates the seeds whose parts the ranks pass (`part`: this rank's owned seeds,
/// validated, generated or read partitioned: no rank holds the global seed set) keeping each
/// rank's faces (nothing is assembled; the faces are numbered as one process numbers them by
/// prefix sums of face counts, [`face_starts`]). The rank's part of the network keeps the
/// seeds its faces' normals need only (owners and cell neighbours, from the seeds it held in
/// its last round). Collective.
pub fn network(
    comm: &Comm,
    domain: &Domain,
    part: &Part,
    halo: Option<usize>,
    pool: &rayon::ThreadPool,
    log: &dyn Fn(&str),
) -> Result<Network> {
    let (mut done, info, held) = certify_held(
        comm,
        domain,
        part,
        part.bytes(),
        true,
        true,
        halo,
        pool,
        log,
    )?;
    let first = face_starts(comm, domain, part.n, &mut done)?;
    let mut starts: Vec<(u32, u32)> = done.iter().map(|d| d.rec.id).zip(first).collect();
    starts.sort_unstable();
    // each cell's owned faces contiguous, cells in seed order
    done.sort_unstable_by_key(|d| d.rec.id);
    // the seeds of the faces: every owner and cell neighbour (a local step, agreed: a
    // failure fails every rank)
    let seeds = comm.agree((|| -> Result<Held> {
        let (gid, pts) = held.ok_or_else(|| Error::Internal("no held seeds kept".into()))?;
        let mut need: Vec<u32> = done
            .iter()
            .flat_map(|d| {
                std::iter::once(d.rec.id).chain(d.faces.iter().filter_map(|f| match f.neighbor {
                    Neighbor::Cell(j) => Some(j),
                    Neighbor::Wall { .. } => None,
                }))
            })
            .collect();
        need.sort_unstable();
        need.dedup();
        let pts = need
            .iter()
            .map(|g| {
                gid.binary_search(g)
                    .map(|k| pts[k])
                    .map_err(|_| Error::Internal(format!("seed {g} of a face is not held")))
            })
            .collect::<Result<Vec<[f64; 3]>>>()?;
        Ok((need, pts))
    })())?;
    let n = part.n;
    let part = comm.agree(Tessellation::from_owned_faces(
        domain,
        seeds.0,
        seeds.1,
        done.into_iter().flat_map(|d| {
            let id = d.rec.id;
            d.faces.into_iter().map(move |f| (id, f))
        }),
    ))?;
    Ok(Network {
        part,
        starts,
        seeds: n,
        info,
    })
}

/// [`Parts`] over the ranks of a communicator, for one distributed network.
pub(crate) struct RankParts<'a> {
    pub comm: &'a Comm,
    pub net: &'a Network,
}

impl Parts for RankParts<'_> {
    fn sum(&self, v: &mut [u64]) -> Result<()> {
        self.comm.sum_u64(v)
    }
    fn agree(&self, r: Result<()>) -> Result<()> {
        self.comm.agree(r)
    }
    fn gather(&self, pts: Vec<(Tag, FacePoint)>) -> Result<Option<Vec<FacePoint>>> {
        // each rank numbers its own points' faces (agreed: a failure fails every rank)
        let encoded = (|| -> Result<Enc> {
            let mut e = Enc::default();
            for (tag, p) in &pts {
                write_point(&mut e, tag, p, self.face_id(tag.2)?);
            }
            Ok(e)
        })();
        let e = self.comm.agree(encoded)?;
        drop(pts);
        let parts = self.comm.gather(&e.0)?;
        // rank 0 decodes alone: its outcome is agreed, so no rank is left in a later
        // collective when the decoding fails
        let r = parts.map(|p| self.decode(&p)).transpose();
        self.comm.agree(r)
    }
}

/// One point record as `gather` and `share` encode it: tag, position, image, offset, and the
/// global id of its face (numbered by the sending rank, which holds the face).
fn write_point(e: &mut Enc, &(shell, round, key, j): &Tag, p: &FacePoint, face: u32) {
    e.u64((shell as u64) << 32 | round as u64);
    e.u64(key);
    e.u64(j as u64);
    e.xyz(&p.pos);
    e.u64(p.image.iter().fold(0u64, |a, &x| a << 8 | x as u8 as u64));
    e.f64(p.offset);
    e.u64(face as u64);
}

/// The record of [`write_point`].
fn read_point(d: &mut Dec) -> Result<(Tag, FacePoint)> {
    let sr = d.u64()?;
    let key = d.u64()?;
    let j = d.u64()? as u32;
    let pos = d.xyz()?;
    let im = d.u64()?;
    let offset = d.f64()?;
    let (shell, round) = ((sr >> 32) as u32, sr as u32);
    let image = [
        (im >> 16) as u8 as i8,
        (im >> 8) as u8 as i8,
        im as u8 as i8,
    ];
    let face =
        u32::try_from(d.u64()?).map_err(|_| Error::Internal("a face id above 2^32".into()))?;
    let p = FacePoint {
        pos,
        face,
        image,
        shell,
        offset,
    };
    Ok(((shell, round, key, j), p))
}

impl RankParts<'_> {
    /// Rank 0: the gathered points in tag order (their faces numbered by their ranks as in
    /// one process).
    fn decode(&self, parts: &[Vec<u8>]) -> Result<Vec<FacePoint>> {
        super::fault::inject("gather", self.comm.rank)?;
        let mut all: Vec<(Tag, FacePoint)> = Vec::new();
        for b in parts {
            let mut d = Dec::new(b);
            while !d.done() {
                all.push(read_point(&mut d)?);
            }
        }
        all.sort_unstable_by_key(|x| x.0);
        Ok(all.into_iter().map(|x| x.1).collect())
    }
}

impl RankParts<'_> {
    /// The global face id of a point of this rank's part (piece key `key`).
    fn face_id(&self, key: u64) -> Result<u32> {
        let owner = u32::try_from(key >> KEY_LOW_BITS)
            .map_err(|_| Error::Internal(format!("piece key {key} out of range")))?;
        let index = ((key >> 5) & 0xffff) as u32;
        let s = &self.net.starts;
        let at = s
            .binary_search_by_key(&owner, |x| x.0)
            .map_err(|_| Error::Internal(format!("seed {owner} is not a cell of this rank")))?;
        Ok(s[at].1 + index)
    }

    /// The per-rank catalog: rank r receives the points of the shells [s_r, s_r+1) (the
    /// catalog is shell-major: these are the rows cum(s_r)..cum(s_r+1) of the one-process
    /// catalog), s_r the first shell whose cumulative count reaches r N / K; every rank sends
    /// each of its points to its shell's rank (one all-to-all), the receiver sorts them by
    /// tag. Returns this rank's first row and its points, faces numbered as in one process.
    /// Collective.
    fn share(
        &self,
        pts: Vec<(Tag, FacePoint)>,
        counts: &[usize],
    ) -> Result<(usize, Vec<FacePoint>)> {
        let (k, me) = (self.comm.size, self.comm.rank);
        let rank_of = shell_ranks(counts, k);
        let mut first = vec![0usize; k + 1];
        for (s, &n) in counts.iter().enumerate() {
            first[rank_of[s] + 1] += n;
        }
        for r in 0..k {
            first[r + 1] += first[r];
        }
        let encoded = (|| -> Result<Vec<Vec<u8>>> {
            let mut out: Vec<Enc> = (0..k).map(|_| Enc::default()).collect();
            for ((shell, round, key, j), p) in &pts {
                let to = *rank_of
                    .get(*shell as usize)
                    .ok_or_else(|| Error::Internal(format!("shell {shell} out of range")))?;
                write_point(
                    &mut out[to],
                    &(*shell, *round, *key, *j),
                    p,
                    self.face_id(*key)?,
                );
            }
            Ok(out.into_iter().map(|e| e.0).collect())
        })();
        let encoded = self.comm.agree(encoded)?;
        drop(pts);
        let got = self.comm.all_to_all(&encoded)?;
        drop(encoded);
        let mine = (|| -> Result<Vec<FacePoint>> {
            super::fault::inject("share", me)?;
            let mut all: Vec<(Tag, FacePoint)> = Vec::new();
            for b in &got {
                let mut d = Dec::new(b);
                while !d.done() {
                    all.push(read_point(&mut d)?);
                }
            }
            if all.len() != first[me + 1] - first[me] {
                return Err(Error::Internal(format!(
                    "rank {me} received {} catalog rows for rows {}..{}",
                    all.len(),
                    first[me],
                    first[me + 1]
                )));
            }
            all.sort_unstable_by_key(|x| x.0);
            Ok(all.into_iter().map(|x| x.1).collect())
        })();
        let mine = self.comm.agree(mine)?;
        Ok((first[me], mine))
    }
}

/// The rank of each shell in a per-rank catalog of `k` ranks: rank r takes the shells from
/// the first one whose cumulative count (the rows before it) reaches r N / k, so the ranks
/// hold contiguous runs of shells of about N / k rows each (a shell is never split).
pub fn shell_ranks(counts: &[usize], k: usize) -> Vec<usize> {
    let total: u128 = counts.iter().map(|&n| n as u128).sum();
    let mut before = 0u128;
    counts
        .iter()
        .map(|&n| {
            // the number of boundaries r >= 1 with r N / k <= rows before this shell
            let r = if total == 0 {
                0
            } else {
                ((before * k as u128) / total) as usize
            };
            before += n as u128;
            r.min(k.saturating_sub(1))
        })
        .collect()
}

/// The paper's simulated 2dFGRS on a distributed network, its catalog left in parts
/// (`simulate 2dfgrs --per-rank`): every rank gets the result for its run of catalog rows
/// (see [`crate::surveys::twodf`]'s `simulate_share`: the galaxies are this rank's rows, the
/// statistics those of the whole catalog) and its first row. No rank holds every galaxy.
/// Collective.
pub fn twodf_share(
    comm: &Comm,
    net: &Network,
    observer: [f64; 3],
    p: &crate::surveys::twodf::TwoDfParams,
) -> Result<(crate::surveys::twodf::TwoDfResult, usize)> {
    let parts = RankParts { comm, net };
    let share = |pts, counts: &[usize]| parts.share(pts, counts);
    crate::surveys::twodf::simulate_share(&net.part, net.seeds, observer, p, &parts, &share)
}

/// The all-sky simulation on a distributed network, its catalogs left in parts
/// (`simulate allsky --per-rank`): every rank gets the result for its runs of rows of the
/// three catalogs and their first rows (with and without avoidance, radio sub-sample). No rank
/// holds every galaxy. Collective.
pub fn allsky_share(
    comm: &Comm,
    net: &Network,
    observer: [f64; 3],
    like_z: &[f64],
    like_b: &[f64],
    p: &crate::surveys::allsky::AllskyParams,
) -> Result<(crate::surveys::allsky::AllskyResult, [usize; 3])> {
    let parts = RankParts { comm, net };
    let share = |pts, counts: &[usize]| parts.share(pts, counts);
    let (r, [mix, noavoid]) = crate::surveys::allsky::simulate_share(
        &net.part, net.seeds, observer, like_z, like_b, p, &parts, &share,
    )?;
    // the radio sources' serial numbers: those of the ranks before this one come first
    let mut e = Enc::default();
    e.u64(r.radio.len() as u64);
    let all = comm.all_gather(&e.0)?;
    let mut radio = 0usize;
    for b in &all[..comm.rank] {
        radio += Dec::new(b).u64()? as usize;
    }
    Ok((r, [mix, noavoid, radio]))
}

/// The paper's simulated 2dFGRS on a distributed network: rank 0 gets the result of
/// [`crate::surveys::twodf::simulate`] on the whole network, identical to it; the other ranks
/// get `None`. Collective.
pub fn twodf(
    comm: &Comm,
    net: &Network,
    observer: [f64; 3],
    p: &crate::surveys::twodf::TwoDfParams,
) -> Result<Option<crate::surveys::twodf::TwoDfResult>> {
    let parts = RankParts { comm, net };
    crate::surveys::twodf::simulate_parts(&net.part, net.seeds, observer, p, &parts)
}

/// The all-sky simulation ([`crate::surveys::allsky::simulate`]) on a distributed network:
/// rank 0 gets the one-process result, the other ranks `None`. Collective.
pub fn allsky(
    comm: &Comm,
    net: &Network,
    observer: [f64; 3],
    like_z: &[f64],
    like_b: &[f64],
    p: &crate::surveys::allsky::AllskyParams,
) -> Result<Option<crate::surveys::allsky::AllskyResult>> {
    let parts = RankParts { comm, net };
    crate::surveys::allsky::simulate_parts(
        &net.part, net.seeds, observer, like_z, like_b, p, &parts,
    )
}

/// The survey mock ([`crate::surveys::mock::simulate`]), its network tessellated over the
/// ranks: rank 0 gets the one-process result (with this rank's network figures), the other
/// ranks `None` and their figures. Collective.
pub fn survey(
    comm: &Comm,
    data_z: &[f64],
    footprint: &[(f64, f64)],
    params: &crate::surveys::mock::MockParams,
    halo: Option<usize>,
    pool: &rayon::ThreadPool,
    log: &dyn Fn(&str),
) -> Result<(Option<crate::surveys::mock::MockResult>, RankInfo)> {
    use crate::surveys::mock;
    let (zs, mask, domain, n) = comm.agree(mock::plan_box(data_z, footprint, params))?;
    let t0 = std::time::Instant::now();
    let part = super::input::poisson(comm, n, &domain, params.seed)?;
    let net = network(comm, &domain, &part, halo, pool, log)?;
    drop(part);
    let tessellate_s = t0.elapsed().as_secs_f64();
    let parts = RankParts { comm, net: &net };
    let r = mock::simulate_on_parts(&net.part, n, [0.0; 3], &zs, footprint, mask, params, &parts)?;
    let r = r.map(|mut r| {
        r.tessellate_s = tessellate_s;
        r
    });
    Ok((r, net.info.clone()))
}

/// The survey mock on a distributed network, its catalog left in parts
/// (`simulate survey --per-rank`): every rank gets the result for its run of catalog rows
/// (the rows of whole shells, each shell's redraw rounds in the one-process order; the
/// statistics are those of the whole catalog), its first row and its network figures. No rank
/// holds every galaxy. Collective.
pub fn survey_share(
    comm: &Comm,
    data_z: &[f64],
    footprint: &[(f64, f64)],
    params: &crate::surveys::mock::MockParams,
    halo: Option<usize>,
    pool: &rayon::ThreadPool,
    log: &dyn Fn(&str),
) -> Result<(crate::surveys::mock::MockResult, usize, RankInfo)> {
    use crate::surveys::mock;
    let (zs, mask, domain, n) = comm.agree(mock::plan_box(data_z, footprint, params))?;
    let t0 = std::time::Instant::now();
    let part = super::input::poisson(comm, n, &domain, params.seed)?;
    let net = network(comm, &domain, &part, halo, pool, log)?;
    drop(part);
    let tessellate_s = t0.elapsed().as_secs_f64();
    let parts = RankParts { comm, net: &net };
    let share = |pts, counts: &[usize]| parts.share(pts, counts);
    let (mut r, first) = mock::simulate_share(
        &net.part, n, [0.0; 3], &zs, footprint, mask, params, &parts, &share,
    )?;
    r.tessellate_s = tessellate_s;
    Ok((r, first, net.info.clone()))
}
