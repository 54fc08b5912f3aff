//! The distributed face sampler (docs/distributed.md, "simulate"): every rank holds the faces
//! of its certified cells, the shell areas and the tree of counts are summed over the ranks
//! in exact integers, each rank draws the points of its own pieces from streams keyed by
//! global ids, and rank 0 gathers them in the one-process order
//! ([`crate::sampling::AreaTable::sample`]), so the catalog does not depend on the rank count.

use super::codec::{Dec, Enc};
use super::comm::Comm;
use super::tessellate::{RankInfo, certify, face_starts};
use crate::error::{Error, Result};
use crate::sampling::draw::{KEY_LOW_BITS, Parts};
use crate::sampling::{FacePoint, Tag};
use crate::tessellate::{Domain, Tessellation};

/// The faces one rank holds of a distributed network.
pub struct Network {
    /// This rank's certified cells' owned faces (no cells, no references).
    pub(crate) part: Tessellation,
    /// Rank 0: the global id (single-process face order) of each seed's first owned face.
    starts: Option<Vec<u32>>,
    /// The global seed count.
    pub(crate) seeds: usize,
    /// This rank's figures.
    pub info: RankInfo,
}

/// Tessellates `seeds` over the ranks keeping each rank's faces (nothing is assembled; the
/// ranks share three integers per cell to number the faces as one process does). Collective.
pub fn network(
    comm: &Comm,
    domain: &Domain,
    seeds: &[[f64; 3]],
    halo: Option<usize>,
    pool: &rayon::ThreadPool,
    log: &dyn Fn(&str),
) -> Result<Network> {
    let (mut done, info) = certify(comm, domain, seeds, true, halo, pool, log)?;
    let starts = face_starts(comm, &done, seeds.len())?;
    let starts = (comm.rank == 0).then_some(starts);
    // each cell's owned faces contiguous, cells in seed order
    done.sort_unstable_by_key(|d| d.rec.id);
    let part = Tessellation::from_owned_faces(
        domain,
        seeds,
        done.into_iter().flat_map(|d| {
            let id = d.rec.id;
            d.faces.into_iter().map(move |f| (id, f))
        }),
    );
    Ok(Network {
        part,
        starts,
        seeds: seeds.len(),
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
        let mut e = Enc::default();
        for ((shell, round, key, j), p) in &pts {
            e.u64((*shell as u64) << 32 | *round as u64);
            e.u64(*key);
            e.u64(*j as u64);
            e.xyz(&p.pos);
            e.u64(p.image.iter().fold(0u64, |a, &x| a << 8 | x as u8 as u64));
            e.f64(p.offset);
        }
        drop(pts);
        let parts = self.comm.gather(&e.0)?;
        // rank 0 decodes alone: its outcome is agreed, so no rank is left in a later
        // collective when the decoding fails
        let r = parts.map(|p| self.decode(&p)).transpose();
        self.comm.agree(r)
    }
}

impl RankParts<'_> {
    /// Rank 0: the gathered points in tag order, their faces numbered as in one process.
    fn decode(&self, parts: &[Vec<u8>]) -> Result<Vec<FacePoint>> {
        super::fault::inject("gather", self.comm.rank)?;
        let starts = self
            .net
            .starts
            .as_ref()
            .ok_or_else(|| Error::Internal("rank 0 has no face numbering".into()))?;
        let mut all: Vec<(Tag, FacePoint)> = Vec::new();
        for b in parts {
            let mut d = Dec::new(b);
            while !d.done() {
                let sr = d.u64()?;
                let key = d.u64()?;
                let j = d.u64()? as u32;
                let pos = d.xyz()?;
                let im = d.u64()?;
                let offset = d.f64()?;
                let owner = (key >> KEY_LOW_BITS) as usize;
                let index = ((key >> 5) & 0xffff) as u32;
                let start = *starts
                    .get(owner)
                    .ok_or_else(|| Error::Internal(format!("owner {owner} out of range")))?;
                let (shell, round) = ((sr >> 32) as u32, sr as u32);
                all.push((
                    (shell, round, key, j),
                    FacePoint {
                        pos,
                        face: start + index,
                        image: [
                            (im >> 16) as u8 as i8,
                            (im >> 8) as u8 as i8,
                            im as u8 as i8,
                        ],
                        shell,
                        offset,
                    },
                ));
            }
        }
        all.sort_unstable_by_key(|x| x.0);
        Ok(all.into_iter().map(|x| x.1).collect())
    }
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
    let (zs, mask, domain, seeds) = comm.agree(mock::plan(data_z, footprint, params))?;
    let t0 = std::time::Instant::now();
    let net = network(comm, &domain, &seeds, halo, pool, log)?;
    let tessellate_s = t0.elapsed().as_secs_f64();
    let parts = RankParts { comm, net: &net };
    let r = mock::simulate_on_parts(
        &net.part,
        seeds.len(),
        [0.0; 3],
        &zs,
        footprint,
        mask,
        params,
        &parts,
    )?;
    let r = r.map(|mut r| {
        r.tessellate_s = tessellate_s;
        r
    });
    Ok((r, net.info.clone()))
}
