//! Distributed pair counts: the data points are split by the same bisection as the
//! tessellation, built from the ranks' shares of the files (no rank reads or holds a whole
//! file); each rank counts the pairs among its own points and between its own points and the
//! halo of points of higher ranks within the counting reach of its part (so each unordered
//! pair is counted on exactly one rank), D x R pairs against every other rank's randoms
//! within reach (each ordered pair on the rank of its data point). Integer counts are summed
//! exactly.

use super::codec::{Dec, Enc};
use super::comm::Comm;
use super::decompose::Tree;
use super::input::Share;
use crate::correlation::{PairCounts, Sample};
use crate::error::{Error, Result};

/// A lower bound of the distance from `q` to the box `[lo, hi)` (periodic: over the images
/// of `q`, the box clipped to [0, L]), squared.
pub fn box_distance2(q: &[f64; 3], lo: &[f64; 3], hi: &[f64; 3], period: Option<f64>) -> f64 {
    let mut s = 0.0;
    for c in 0..3 {
        let gap = |x: f64| (lo[c] - x).max(x - hi[c]).max(0.0);
        let g = match period {
            None => gap(q[c]),
            Some(l) => gap(q[c]).min(gap(q[c] + l)).min(gap(q[c] - l)),
        };
        s += g * g;
    }
    s
}

/// Per-rank figures of a pair count.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PairInfo {
    pub rank: usize,
    pub data: usize,
    pub data_halo: usize,
    pub randoms: usize,
    pub randoms_halo: usize,
    /// Bytes of the points this rank read (its shares of the files, 24 B per point).
    pub input_bytes: usize,
    /// Bytes of the points it counts (owned and halo, data and randoms, 24 B per point).
    pub held_bytes: usize,
}

fn add(acc: &mut Option<PairCounts>, c: PairCounts) -> Result<()> {
    match acc {
        None => *acc = Some(c),
        Some(a) => {
            if a.counts.len() != c.counts.len() {
                return Err(Error::Internal("pair counts of different bins".into()));
            }
            for b in 0..c.counts.len() {
                a.counts[b] += c.counts[b];
                a.weighted[b] += c.weighted[b];
            }
            a.evaluated += c.evaluated;
        }
    }
    Ok(())
}

fn encode(c: &PairCounts, e: &mut Enc) {
    e.u64(c.counts.len() as u64);
    c.counts.iter().for_each(|&x| e.u64(x));
    c.weighted.iter().for_each(|&x| e.f64(x));
    e.u64(c.evaluated);
}

fn decode_into(d: &mut Dec, like: &PairCounts) -> Result<PairCounts> {
    let n = d.u64()? as usize;
    if n != like.counts.len() {
        return Err(Error::Internal("pair counts of different bins".into()));
    }
    let mut c = like.clone();
    for b in 0..n {
        c.counts[b] = d.u64()?;
    }
    for b in 0..n {
        c.weighted[b] = d.f64()?;
    }
    c.evaluated = d.u64()?;
    Ok(c)
}

/// Counts DD (and DR, RR with randoms) over the ranks of `comm`; every rank passes its share
/// of the data and randoms as read (`input::read_pair_points`: consecutive ranges of the
/// files, no rank holding a whole file). The bisection of the data is built from the shares
/// (`Tree::build_distributed`: `Tree::build`'s tree of the whole data), and one all-to-all
/// sends each point to its owner and to the ranks whose part it lies within reach of: a data
/// point to the lower ranks (DD halo), a random to every other rank (DR halo; the higher
/// ranks' for RR). `reach` bounds the separation of any counted pair in the points'
/// coordinates; `period` is the periodic side, if any. `auto` and `cross` are the
/// single-process counters, run on `pool` (MPI is called from this thread only).
/// Rank 0 gets the sums (weighted sums added in rank order) and the per-rank figures.
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub fn paircount(
    comm: &Comm,
    data: &Share,
    randoms: Option<&Share>,
    reach: f64,
    period: Option<f64>,
    auto: &(dyn Fn(&Sample) -> Result<PairCounts> + Sync),
    cross: &(dyn Fn(&Sample, &Sample) -> Result<PairCounts> + Sync),
    pool: &rayon::ThreadPool,
) -> Result<Option<([Option<PairCounts>; 3], Vec<PairInfo>)>> {
    let (me, k) = (comm.rank, comm.size);
    let ids: Vec<u64> = (data.first..data.first + data.pts.len() as u64).collect();
    let tree = Tree::build_distributed(comm, &data.pts, &ids, k)?;
    drop(ids);
    let mut boxes = tree.boxes(k);
    if let Some(l) = period {
        for (lo, hi) in boxes.iter_mut() {
            for c in 0..3 {
                lo[c] = lo[c].max(0.0);
                hi[c] = hi[c].min(l);
            }
        }
    }
    // generous: rounding of the counters' separations is far below one part in 10^6
    let r2 = (reach * (1.0 + 1e-6)).powi(2);
    let near = |q: &[f64; 3], r: usize| box_distance2(q, &boxes[r].0, &boxes[r].1, period) <= r2;
    // each point of this share to its owner, and to the ranks it is a halo point of: data to
    // the lower ranks within reach, randoms to every other rank within reach; received points
    // in the files' order (the counts do not depend on it: integers)
    let send = |share: &Share, lower_only: bool| -> Result<Vec<[f64; 3]>> {
        let mut out: Vec<Enc> = (0..k).map(|_| Enc::default()).collect();
        for (j, q) in share.pts.iter().enumerate() {
            let owner = tree.rank_of(q);
            for (r, e) in out.iter_mut().enumerate() {
                if r == owner || ((!lower_only || r < owner) && near(q, r)) {
                    e.u64(share.first + j as u64);
                    e.xyz(q);
                }
            }
        }
        let out: Vec<Vec<u8>> = out.into_iter().map(|e| e.0).collect();
        let got = comm.all_to_all(&out)?;
        drop(out);
        comm.agree((|| -> Result<Vec<[f64; 3]>> {
            let mut v = Vec::new();
            for b in &got {
                let mut d = Dec::new(b);
                while !d.done() {
                    v.push((d.u64()?, d.xyz()?));
                }
            }
            v.sort_unstable_by_key(|x| x.0);
            Ok(v.into_iter().map(|x| x.1).collect())
        })())
    };
    // own points, and the others held here split by their owner above or below this rank
    let split = |pts: Vec<[f64; 3]>| {
        let (mut own, mut higher, mut lower) = (Vec::new(), Vec::new(), Vec::new());
        for q in pts {
            match tree.rank_of(&q).cmp(&me) {
                std::cmp::Ordering::Equal => own.push(q),
                std::cmp::Ordering::Greater => higher.push(q),
                std::cmp::Ordering::Less => lower.push(q),
            }
        }
        (own, higher, lower)
    };
    let (d_own, d_halo, d_stray) = split(send(data, true)?);
    let held = |r: &Option<(Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<[f64; 3]>)>| {
        r.as_ref()
            .map_or(0, |(a, b, c)| a.len() + b.len() + c.len())
    };
    let rand = match randoms {
        Some(r) => Some(split(send(r, false)?)),
        None => None,
    };
    let input_bytes = 24 * (data.pts.len() + randoms.map_or(0, |r| r.pts.len()));
    let held_bytes = 24 * (d_own.len() + d_halo.len() + held(&rand));
    let mut dd = None;
    let mut dr = None;
    let mut rr = None;
    let mut info = PairInfo {
        rank: me,
        data: d_own.len(),
        data_halo: d_halo.len(),
        randoms: 0,
        randoms_halo: 0,
        input_bytes,
        held_bytes,
    };
    // a point that fails the counters' checks sits in one rank's part: agreed before the
    // collective steps, so every rank fails with its message
    let auto = |s: &Sample| pool.install(|| auto(s));
    let cross = |x: &Sample, y: &Sample| pool.install(|| cross(x, y));
    let counted = (|| -> Result<()> {
        if !d_stray.is_empty() {
            return Err(Error::Internal(
                "a data point sent to a rank above its owner".into(),
            ));
        }
        add(&mut dd, auto(&Sample::new(&d_own))?)?;
        add(&mut dd, cross(&Sample::new(&d_own), &Sample::new(&d_halo))?)?;
        if let Some((r_own, r_higher, r_lower)) = &rand {
            add(&mut rr, auto(&Sample::new(r_own))?)?;
            add(&mut rr, cross(&Sample::new(r_own), &Sample::new(r_higher))?)?;
            add(&mut dr, cross(&Sample::new(&d_own), &Sample::new(r_own))?)?;
            add(
                &mut dr,
                cross(&Sample::new(&d_own), &Sample::new(r_higher))?,
            )?;
            add(&mut dr, cross(&Sample::new(&d_own), &Sample::new(r_lower))?)?;
            info.randoms = r_own.len();
            info.randoms_halo = r_higher.len() + r_lower.len();
        }
        Ok(())
    })();
    comm.agree(counted)?;
    let mut e = Enc::default();
    for c in [&dd, &dr, &rr] {
        match c {
            Some(c) => {
                e.u64(1);
                encode(c, &mut e);
            }
            None => e.u64(0),
        }
    }
    let bytes = serde_json::to_vec(&info).map_err(|x| Error::Internal(x.to_string()))?;
    let infos = comm.gather(&bytes)?;
    let parts = comm.gather(&e.0)?;
    let (Some(parts), Some(infos)) = (parts, infos) else {
        return Ok(None);
    };
    let mine = [dd, dr, rr];
    let mut sums: [Option<PairCounts>; 3] = [None, None, None];
    for p in &parts {
        let mut d = Dec::new(p);
        for (m, s) in sums.iter_mut().enumerate() {
            if d.u64()? == 1 {
                let like = mine[m]
                    .as_ref()
                    .ok_or_else(|| Error::Internal("ranks disagree on the counts".into()))?;
                add(s, decode_into(&mut d, like)?)?;
            }
        }
    }
    let infos = infos
        .iter()
        .map(|b| serde_json::from_slice(b).map_err(|x| Error::Internal(x.to_string())))
        .collect::<Result<Vec<PairInfo>>>()?;
    Ok(Some((sums, infos)))
}
