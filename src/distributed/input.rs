//! Partitioned input (docs/distributed.md, "Partitioned input"): each rank reads its byte
//! range of a points file, cut at line boundaries, parses and checks it with the
//! single-process reader's functions (errors name `file:line`, line numbers from a prefix sum
//! of the ranks' line counts, in the single-process reader's order of checks), the bisection
//! is built from the distributed points (`Tree::build_distributed`), and each seed is sent to
//! the rank owning it. No rank reads or holds the whole seed set.

use super::codec::{Dec, Enc};
use super::comm::Comm;
use super::decompose::Tree;
use crate::error::{Error, Result};
use crate::tessellate::Domain;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// One rank's part of a seed set: the global seed count and the seeds this rank owns (the
/// bisection's part), by global index (the file's order), increasing.
pub struct Part {
    pub n: usize,
    pub ids: Vec<u32>,
    pub pts: Vec<[f64; 3]>,
}

impl Part {
    /// The part of rank `comm.rank` of a seed set every rank holds whole (the replicated
    /// input: generated seeds, the simulations).
    pub fn replicated(comm: &Comm, seeds: &[[f64; 3]]) -> Part {
        let tree = Tree::build(seeds, comm.size);
        let ids: Vec<u32> = (0..seeds.len() as u32)
            .filter(|&i| tree.rank_of(&seeds[i as usize]) == comm.rank)
            .collect();
        let pts = ids.iter().map(|&i| seeds[i as usize]).collect();
        Part {
            n: seeds.len(),
            ids,
            pts,
        }
    }

    /// Bytes held by the part's seeds (ids and coordinates).
    pub fn bytes(&self) -> usize {
        self.ids.len() * 4 + self.pts.len() * 24
    }
}

/// The first byte of rank `r`'s part of a file of `len` bytes over `k` ranks: rank 0 starts
/// at 0; rank r at the first line start at or after `len r / k` (the byte after a `\n`).
fn line_start(f: &mut std::fs::File, len: u64, r: usize, k: usize) -> std::io::Result<u64> {
    if r == 0 {
        return Ok(0);
    }
    let nominal = (len as u128 * r as u128 / k as u128) as u64;
    if nominal == 0 {
        return Ok(0);
    }
    if nominal >= len {
        return Ok(len);
    }
    // the line holding byte `nominal - 1` ends at its `\n`
    f.seek(SeekFrom::Start(nominal - 1))?;
    let mut at = nominal - 1;
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let got = f.read(&mut buf)?;
        if got == 0 {
            return Ok(len);
        }
        if let Some(p) = buf[..got].iter().position(|&b| b == b'\n') {
            return Ok(at + p as u64 + 1);
        }
        at += got as u64;
    }
}

/// This rank's byte range of the file, read.
fn read_range(path: &Path, comm: &Comm) -> Result<Vec<u8>> {
    let io = |e| Error::io(path, e);
    let mut f = std::fs::File::open(path).map_err(io)?;
    let len = f.metadata().map_err(io)?.len();
    let start = line_start(&mut f, len, comm.rank, comm.size).map_err(io)?;
    let end = if comm.rank + 1 == comm.size {
        len
    } else {
        line_start(&mut f, len, comm.rank + 1, comm.size).map_err(io)?
    };
    let n = end.saturating_sub(start);
    let limit = crate::limits::memory_budget() / 4;
    if n > limit {
        return Err(Error::Input(format!(
            "{}: bytes {start} to {end} ({n} bytes, rank {} of {}'s part), more than a quarter \
             of the memory budget of {} that reading it needs (docs/limits.md): use more ranks",
            path.display(),
            comm.rank,
            comm.size,
            crate::limits::budget_text()
        )));
    }
    f.seek(SeekFrom::Start(start)).map_err(io)?;
    let mut bytes = Vec::new();
    bytes.try_reserve_exact(n as usize).map_err(|_| {
        Error::Input(format!(
            "cannot allocate {n} bytes to read {}",
            path.display()
        ))
    })?;
    f.take(n).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 != n {
        return Err(Error::Input(format!(
            "{}: changed while it was read ({} of the {n} bytes of bytes {start} to {end})",
            path.display(),
            bytes.len()
        )));
    }
    Ok(bytes)
}

/// Every rank's value of `x`, in rank order.
fn all_u64(comm: &Comm, x: u64) -> Result<Vec<u64>> {
    let mut e = Enc::default();
    e.u64(x);
    comm.all_gather(&e.0)?
        .iter()
        .map(|b| Dec::new(b).u64())
        .collect()
}

/// Shifts the line of a `file:line` error by `by` lines.
fn shifted(e: Error, by: usize) -> Error {
    match e {
        Error::Parse {
            path,
            line,
            message,
        } => Error::Parse {
            path,
            line: line + by,
            message,
        },
        e => e,
    }
}

/// Reads the seeds of the points file `path` over the ranks (the partitioned form of
/// `voronet::seeds::read_points` followed by `Domain::validate`): the same checks in the same
/// order, each agreed by every rank, so that every rank fails with the error one process
/// reports (the lowest rank's, which is the first in the file). Errors of the reading itself
/// (the file, its encoding) are prefixed by `context`, as the single-process command does.
/// Collective.
pub fn read_points(comm: &Comm, path: &Path, domain: &Domain, context: &str) -> Result<Part> {
    let ctx = |e: Error| Error::Flag(format!("{context}: {e}"));
    let bytes = comm.agree(read_range(path, comm).map_err(ctx))?;
    // line numbers: the `\n` of the parts before this one
    let newlines = bytes.iter().filter(|&&b| b == b'\n').count() as u64;
    let counts = all_u64(comm, newlines)?;
    let line0 = counts[..comm.rank].iter().sum::<u64>() as usize;
    // rank 0's part starts the file (a byte-order mark is dropped as one process drops it);
    // the others start at a line start, where a `\n` never cuts a UTF-8 sequence
    let whole = comm.agree(if comm.rank == 0 {
        crate::input::text_of(bytes, path).map_err(ctx)
    } else {
        String::from_utf8(bytes).map_err(|e| match crate::input::text_of(e.into_bytes(), path) {
            Err(e) => ctx(shifted(e, line0)),
            Ok(_) => Error::Internal("a UTF-8 error vanished".into()),
        })
    })?;
    let text = if comm.rank == 0 {
        crate::input::strip_bom(&whole)
    } else {
        &whole[..]
    };
    // the first non-blank, non-comment line of the file may be a header
    let data = text.lines().any(|l| {
        let t = l.trim();
        !t.is_empty() && !t.starts_with('#')
    });
    let data_before = all_u64(comm, data as u64)?[..comm.rank]
        .iter()
        .any(|&d| d != 0);
    let (pts, _, lines) = comm.agree(crate::seeds::parse_points_part(
        text,
        path,
        false,
        line0,
        !data_before,
    ))?;
    drop(whole);
    let sizes = all_u64(comm, pts.len() as u64)?;
    let first = sizes[..comm.rank].iter().sum::<u64>();
    let n = sizes.iter().sum::<u64>();
    if n == 0 {
        return Err(Error::Input(format!(
            "{}: no points in the file",
            path.display()
        )));
    }
    if n > crate::seeds::MAX_SEEDS as u64 {
        crate::seeds::check_seed_count(n as usize)?;
        return Err(Error::Input(format!("{n} seeds: too many")));
    }
    comm.agree(crate::seeds::check_points_box(
        &pts, &lines, path, domain.lo, domain.hi,
    ))?;
    // checked after the duplicates, as one process does
    let seed_problem = crate::seeds::check_seed_points(domain, &pts, &lines, path, first as usize);
    let ids: Vec<u64> = (first..first + pts.len() as u64).collect();
    let tree = Tree::build_distributed(comm, &pts, &ids, comm.size)?;
    // every seed to its owner: (global index, line, point)
    let mut out: Vec<Enc> = (0..comm.size).map(|_| Enc::default()).collect();
    for ((p, &i), &ln) in pts.iter().zip(&ids).zip(&lines) {
        let e = &mut out[tree.rank_of(p)];
        e.u64(i);
        e.u64(ln as u64);
        e.xyz(p);
    }
    drop((pts, ids, lines));
    let out: Vec<Vec<u8>> = out.into_iter().map(|e| e.0).collect();
    let got = comm.all_to_all(&out)?;
    drop(out);
    let mine = comm.agree((|| -> Result<Vec<(u64, u64, [f64; 3])>> {
        let mut v = Vec::new();
        for b in &got {
            let mut d = Dec::new(b);
            while !d.done() {
                v.push((d.u64()?, d.u64()?, d.xyz()?));
            }
        }
        v.sort_unstable_by_key(|x| x.0);
        Ok(v)
    })())?;
    drop(got);
    // duplicates: equal points have one owner; one process reports the first adjacent equal
    // pair of the points sorted by coordinates, so the smallest such point of every rank's
    let pts: Vec<[f64; 3]> = mine.iter().map(|x| x.2).collect();
    let mut e = Enc::default();
    if let Some((a, b)) = crate::seeds::first_duplicate(&pts) {
        e.xyz(&pts[b]);
        e.u64(mine[b].1);
        e.u64(mine[a].1);
    }
    let dups = comm.all_gather(&e.0)?;
    let mut worst: Option<([f64; 3], u64, u64)> = None;
    for b in dups.iter().filter(|b| !b.is_empty()) {
        let mut d = Dec::new(b);
        let x = (d.xyz()?, d.u64()?, d.u64()?);
        let before = |p: &[f64; 3], q: &[f64; 3]| {
            p[0].total_cmp(&q[0])
                .then(p[1].total_cmp(&q[1]))
                .then(p[2].total_cmp(&q[2]))
                .is_lt()
        };
        if worst.as_ref().is_none_or(|w| before(&x.0, &w.0)) {
            worst = Some(x);
        }
    }
    if let Some((p, line, first_line)) = worst {
        return Err(crate::seeds::duplicate_error(
            path,
            &p,
            line as usize,
            first_line as usize,
        ));
    }
    comm.agree(seed_problem)?;
    let ids = mine.iter().map(|x| x.0 as u32).collect::<Vec<u32>>();
    Ok(Part {
        n: n as usize,
        ids,
        pts,
    })
}
