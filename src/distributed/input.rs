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

/// This rank's part of a text points file, parsed: its points (the file's points
/// `first..first + pts.len()`), their lines, and the file's point count `n`.
pub(crate) struct TextPart {
    pub pts: Vec<[f64; 3]>,
    pub lines: Vec<usize>,
    pub first: u64,
    pub n: u64,
}

/// Reads and parses this rank's byte range of the text points file `path` with the
/// single-process parser (`seeds::parse_points_part`; with `weights`, a fourth column is
/// allowed, on every line or on none, and dropped), each step agreed so that every rank fails
/// with the error one process reports, the first in the file: the range read, UTF-8, the
/// parse (line numbers after the earlier parts' lines; a header only if no earlier part has a
/// data line; the weight column compared with the file's first point, found by an
/// all-gather of every part's first data line), no point in the whole file. `ctx` maps the
/// errors of the reading itself (the file, its encoding). Collective.
pub(crate) fn read_text_part(
    comm: &Comm,
    path: &Path,
    ctx: &dyn Fn(Error) -> Error,
    weights: bool,
) -> Result<TextPart> {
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
    // the file's first point before this part (its line, whether it has a weight): the first
    // data line of the earliest part holding one (if that line is not a valid point, that
    // part fails at or before it, earlier in the file than anything here)
    let weighted = if weights {
        let mut e = Enc::default();
        if let Some((line, w)) = crate::seeds::first_data_line(text, line0, !data_before) {
            e.u64(line as u64);
            e.u64(w as u64);
        }
        let firsts = comm.all_gather(&e.0)?;
        match firsts[..comm.rank].iter().find(|b| !b.is_empty()) {
            Some(b) => {
                let mut d = Dec::new(b);
                Some((d.u64()? as usize, d.u64()? != 0))
            }
            None => None,
        }
    } else {
        None
    };
    let (pts, _, lines) = comm.agree(crate::seeds::parse_points_part(
        text,
        path,
        weights,
        line0,
        !data_before,
        weighted,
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
    Ok(TextPart {
        pts,
        lines,
        first,
        n,
    })
}

/// Reads the seeds of the points file `path` over the ranks (the partitioned form of
/// `voronet::seeds::read_points` followed by `Domain::validate`): the same checks in the same
/// order, each agreed by every rank, so that every rank fails with the error one process
/// reports (the lowest rank's, which is the first in the file). Errors of the reading itself
/// (the file, its encoding) are prefixed by `context`, as the single-process command does.
/// Collective.
pub fn read_points(comm: &Comm, path: &Path, domain: &Domain, context: &str) -> Result<Part> {
    let ctx = |e: Error| Error::Flag(format!("{context}: {e}"));
    let TextPart {
        pts,
        lines,
        first,
        n,
    } = read_text_part(comm, path, &ctx, false)?;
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
    let mine = to_owners(comm, pts, ids, Some(lines))?;
    // duplicates: points equal by `==` have one owner. One process reports the first
    // adjacent pair equal by `==` of every point sorted stably in total order; a rank sees
    // the candidates among its own points, in that order: a bitwise-equal pair is adjacent
    // in the whole order too (every copy is here), a pair differing in the signs of zeros is
    // adjacent only if no point of any rank lies between them (counted collectively)
    let pts: Vec<[f64; 3]> = mine.iter().map(|x| x.2).collect();
    let cands = duplicate_candidates(&pts);
    let mut e = Enc::default();
    for &(a, b, lower) in cands.iter().filter(|c| bits(&pts[c.0]) != bits(&pts[c.1])) {
        let upper = if lower == a { b } else { a };
        e.xyz(&pts[lower]);
        e.xyz(&pts[upper]);
    }
    let mut intervals = Vec::new();
    for buf in comm.all_gather(&e.0)? {
        let mut d = Dec::new(&buf);
        while !d.done() {
            intervals.push((d.xyz()?, d.xyz()?));
        }
    }
    let mut between: Vec<u64> = intervals
        .iter()
        .map(|(lo, hi)| {
            pts.iter()
                .filter(|z| lex(z, lo).is_gt() && lex(z, hi).is_lt())
                .count() as u64
        })
        .collect();
    comm.sum_u64(&mut between)?;
    let adjacent = |p: &[f64; 3], q: &[f64; 3]| -> bool {
        bits(p) == bits(q)
            || intervals
                .iter()
                .zip(&between)
                .any(|((lo, hi), &n)| n == 0 && bits(lo) == bits(p) && bits(hi) == bits(q))
    };
    let mut e = Enc::default();
    if let Some(&(a, b, lower)) = cands.iter().find(|&&(a, b, lower)| {
        let upper = if lower == a { b } else { a };
        adjacent(&pts[lower], &pts[upper])
    }) {
        e.xyz(&pts[lower]);
        e.xyz(&pts[b]);
        e.u64(mine[b].1);
        e.u64(mine[a].1);
    }
    let mut worst: Option<([f64; 3], [f64; 3], u64, u64)> = None;
    for b in comm.all_gather(&e.0)?.iter().filter(|b| !b.is_empty()) {
        let mut d = Dec::new(b);
        let x = (d.xyz()?, d.xyz()?, d.u64()?, d.u64()?);
        if worst.as_ref().is_none_or(|w| lex(&x.0, &w.0).is_lt()) {
            worst = Some(x);
        }
    }
    if let Some((_, p, line, first_line)) = worst {
        return Err(crate::seeds::duplicate_error(
            path,
            &p,
            line as usize,
            first_line as usize,
        ));
    }
    comm.agree(seed_problem)?;
    let ids = mine.iter().map(|x| x.0 as u32).collect::<Vec<u32>>();
    drop(mine);
    // the engine's own check, which one process runs next (`Domain::validate`): duplicates by
    // `==` whatever the signs of their zeros (the sort above can separate -0 and +0)
    engine_duplicate(comm, &ids, &pts)?;
    Ok(Part {
        n: n as usize,
        ids,
        pts,
    })
}

/// The Poisson seeds of `voronet::seeds::try_poisson(n, domain, seed)` followed by
/// `Domain::validate`, generated over the ranks: rank r generates the index range
/// `[r n / K, (r + 1) n / K)` of the single-process stream only (`seeds::poisson_range`), the
/// bisection is built from the distributed points and each seed goes to its owner, as for a
/// points file ([`read_points`]); the engine's checks (a seed outside the box, duplicates) are
/// made on the parts, each agreed, with the error one process reports. No rank generates or
/// holds the whole seed set. Collective.
pub fn poisson(comm: &Comm, n: usize, domain: &Domain, seed: u64) -> Result<Part> {
    // the same outcome on every rank (no rank's data involved)
    crate::seeds::check_seed_count(n)?;
    domain.check()?;
    if n == 0 {
        return Err(Error::Input("no seeds: at least one is needed".into()));
    }
    let cut = |r: usize| (n as u128 * r as u128 / comm.size as u128) as usize;
    let (start, end) = (cut(comm.rank), cut(comm.rank + 1));
    let pts = comm.agree((|| -> Result<Vec<[f64; 3]>> {
        let mut probe: Vec<[f64; 3]> = Vec::new();
        probe.try_reserve_exact(end - start).map_err(|_| {
            Error::param(
                "seeds",
                n,
                format!(
                    "cannot allocate {:.3e} bytes for rank {} of {}'s points (24 bytes per seed)",
                    (end - start) as f64 * 24.0,
                    comm.rank,
                    comm.size
                ),
            )
        })?;
        drop(probe);
        Ok(crate::seeds::poisson_range(start..end, domain, seed))
    })())?;
    // `Domain::validate`'s first check, by global index: the lowest failing rank holds the
    // lowest index (the ranges are in index order)
    comm.agree(
        pts.iter()
            .enumerate()
            .find_map(|(i, p)| {
                domain
                    .point_problem(p)
                    .map(|why| Error::Input(format!("seed {} has {why}", start + i)))
            })
            .map_or(Ok(()), Err),
    )?;
    let ids: Vec<u64> = (start as u64..end as u64).collect();
    let mine = to_owners(comm, pts, ids, None)?;
    let ids: Vec<u32> = mine.iter().map(|x| x.0 as u32).collect();
    let pts: Vec<[f64; 3]> = mine.iter().map(|x| x.2).collect();
    drop(mine);
    engine_duplicate(comm, &ids, &pts)?;
    Ok(Part { n, ids, pts })
}

/// One rank's share of a `paircount` file as read: the file's points
/// `first..first + pts.len()` of `n` (a consecutive range; the points go to their owners in
/// [`super::paircount::paircount`]).
pub struct Share {
    pub n: u64,
    pub first: u64,
    pub pts: Vec<[f64; 3]>,
}

/// The partitioned form of `voronet::correlation::input::read_pair_points`: a text file is
/// read by byte ranges ([`read_text_part`], weights allowed and dropped, as one process
/// does); a FITS table is read whole by every rank, which keeps the rows
/// `[r n / K, (r + 1) n / K)` (not partitioned: a limit, docs/distributed.md). Then the
/// periodic box check (`file:line`, or `file row N`) and, for angular counts, the directions
/// (`point i` by its index in the file), each agreed, so every rank fails with the error of
/// one process. Collective.
pub fn read_pair_points(
    comm: &Comm,
    path: &Path,
    periodic: Option<f64>,
    directions: bool,
) -> Result<Share> {
    let TextPart {
        mut pts,
        lines,
        first,
        n,
    } = if crate::catalog::fits::is_fits_path(path) {
        let (all, _) = comm.agree(crate::catalog::fits::read_points(path))?;
        let n = all.len() as u64;
        let cut = |r: usize| (n as u128 * r as u128 / comm.size as u128) as usize;
        let (a, b) = (cut(comm.rank), cut(comm.rank + 1));
        TextPart {
            pts: all[a..b].to_vec(),
            lines: (a + 1..=b).collect(),
            first: a as u64,
            n,
        }
    } else {
        read_text_part(comm, path, &|e| e, true)?
    };
    if let Some(l) = periodic {
        comm.agree(crate::correlation::input::check_periodic(
            &pts, &lines, path, l,
        ))?;
    }
    drop(lines);
    if directions {
        comm.agree(crate::correlation::input::pair_directions(
            &mut pts,
            path,
            first as usize,
        ))?;
    }
    Ok(Share { n, first, pts })
}

/// Sends this rank's seeds (points `pts`, global indices `ids`, and their file lines when
/// read from a file) to their owners by the bisection of every rank's points
/// (`Tree::build_distributed`: `Tree::build`'s tree of the whole set); returns this rank's
/// owned seeds as (global index, line (0 without lines), point), by global index. One
/// all-to-all of 32 B per seed (40 B with lines). Collective.
fn to_owners(
    comm: &Comm,
    pts: Vec<[f64; 3]>,
    ids: Vec<u64>,
    lines: Option<Vec<usize>>,
) -> Result<Vec<(u64, u64, [f64; 3])>> {
    let tree = Tree::build_distributed(comm, &pts, &ids, comm.size)?;
    let with_lines = lines.is_some();
    let mut out: Vec<Enc> = (0..comm.size).map(|_| Enc::default()).collect();
    for (k, (p, &i)) in pts.iter().zip(&ids).enumerate() {
        let e = &mut out[tree.rank_of(p)];
        e.u64(i);
        if let Some(l) = &lines {
            e.u64(l[k] as u64);
        }
        e.xyz(p);
    }
    drop((pts, ids, lines));
    let out: Vec<Vec<u8>> = out.into_iter().map(|e| e.0).collect();
    let got = comm.all_to_all(&out)?;
    drop(out);
    comm.agree((|| -> Result<Vec<(u64, u64, [f64; 3])>> {
        let mut v = Vec::new();
        // each buffer freed once decoded
        for b in got {
            let mut d = Dec::new(&b);
            while !d.done() {
                let i = d.u64()?;
                let line = if with_lines { d.u64()? } else { 0 };
                v.push((i, line, d.xyz()?));
            }
        }
        v.sort_unstable_by_key(|x| x.0);
        Ok(v)
    })())
}

/// The engine's duplicate check (`Domain::validate`: `Grid::duplicate`, by `==`) on the
/// owners' seeds (global ids `ids`, increasing): points equal by `==` have one owner (the
/// bisection compares by `<`, so -0 and +0 go the same way), each owner finds its pair of
/// smallest ids, and the error is that of the smallest pair over the ranks, as one process
/// reports it. Collective.
fn engine_duplicate(comm: &Comm, ids: &[u32], pts: &[[f64; 3]]) -> Result<()> {
    let mut e = Enc::default();
    if let Some((a, b)) = numeric_duplicate(ids, pts) {
        e.u64(ids[a] as u64);
        e.u64(ids[b] as u64);
        e.xyz(&pts[a]);
    }
    let mut least: Option<(u64, u64, [f64; 3])> = None;
    for b in comm.all_gather(&e.0)?.iter().filter(|b| !b.is_empty()) {
        let mut d = Dec::new(b);
        let x = (d.u64()?, d.u64()?, d.xyz()?);
        if least.as_ref().is_none_or(|l| (x.0, x.1) < (l.0, l.1)) {
            least = Some(x);
        }
    }
    match least {
        Some((a, b, p)) => Err(Error::Input(format!(
            "duplicate seeds {a} and {b} at ({}, {}, {})",
            p[0], p[1], p[2]
        ))),
        None => Ok(()),
    }
}

/// As `Grid::duplicate` on a rank's seeds (global ids `ids`, increasing): the positions of the
/// duplicate pair (by `==`) of smallest ids, the two smallest ids of that point.
fn numeric_duplicate(ids: &[u32], pts: &[[f64; 3]]) -> Option<(usize, usize)> {
    let mut at: Vec<usize> = (0..pts.len()).collect();
    // `+ 0.0` maps -0.0 to +0.0, so that equal points are adjacent
    let key = |k: usize| pts[k].map(|x| x + 0.0);
    at.sort_unstable_by(|&a, &b| {
        let (p, q) = (key(a), key(b));
        p[0].total_cmp(&q[0])
            .then(p[1].total_cmp(&q[1]))
            .then(p[2].total_cmp(&q[2]))
            .then(ids[a].cmp(&ids[b]))
    });
    at.windows(2)
        .filter(|w| pts[w[0]] == pts[w[1]])
        .map(|w| (w[0], w[1]))
        .min_by_key(|&(a, b)| (ids[a], ids[b]))
}

/// The order of `seeds::check_points_in_box`'s sort: coordinates in total order.
fn lex(p: &[f64; 3], q: &[f64; 3]) -> std::cmp::Ordering {
    p[0].total_cmp(&q[0])
        .then(p[1].total_cmp(&q[1]))
        .then(p[2].total_cmp(&q[2]))
}

fn bits(p: &[f64; 3]) -> [u64; 3] {
    p.map(f64::to_bits)
}

/// The adjacent pairs equal by `==` of `pts` (global index order) sorted stably by [`lex`],
/// in that order, as (earlier index, later index, the pair's lower one in the sort), up to
/// and including the first bitwise-equal pair (no later pair can be the first one).
fn duplicate_candidates(pts: &[[f64; 3]]) -> Vec<(usize, usize, usize)> {
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_by(|&a, &b| lex(&pts[a], &pts[b]));
    let mut out = Vec::new();
    for w in order.windows(2) {
        if pts[w[0]] == pts[w[1]] {
            out.push((w[0].min(w[1]), w[0].max(w[1]), w[0]));
            if bits(&pts[w[0]]) == bits(&pts[w[1]]) {
                break;
            }
        }
    }
    out
}

/// This rank's rows of a catalog (the partitioned form of `voronet::catalog::read`): a text
/// catalog is read by the byte ranges of [`read_points`] (cut at line starts: a `\n` ends any
/// UTF-8 sequence, so the lossy decoding of the parts is that of the file), each part parsed
/// by the single-process reader (`catalog::readers::read_part`) with its lines numbered after
/// the earlier parts' and, for CSV, the file's header (the first data line of the earliest
/// part holding one, all-gathered); the parse is agreed, so every rank fails with the error one
/// process reports (the lowest failing rank's, the first in the file). The rows of rank r are
/// the file's rows of its byte range, in the file's order; the ranks' rows in rank order are
/// the one-process catalog's. A FITS table is read whole by every rank, which keeps its row
/// range [r n / K, (r + 1) n / K) (not partitioned: a limit, docs/distributed.md). The
/// report (`lines`, `rows`, skipped and excluded counts) is the rank's part's. Collective.
pub fn read_catalog(
    comm: &Comm,
    path: &Path,
    format: crate::catalog::Format,
    opts: &crate::catalog::ReadOptions,
) -> Result<crate::catalog::Catalog> {
    use crate::catalog::{Format, readers};
    if format == Format::Fits {
        let mut cat = comm.agree(crate::catalog::read(path, format, opts))?;
        let n = cat.galaxies.len();
        let cut = |r: usize| (n as u128 * r as u128 / comm.size as u128) as usize;
        let (a, b) = (cut(comm.rank), cut(comm.rank + 1));
        cat.galaxies.truncate(b);
        cat.galaxies.drain(..a);
        cat.report.rows = cat.galaxies.len();
        return Ok(cat);
    }
    let bytes = comm.agree(read_range(path, comm))?;
    let newlines = bytes.iter().filter(|&&b| b == b'\n').count() as u64;
    let counts = all_u64(comm, newlines)?;
    let line0 = counts[..comm.rank].iter().sum::<u64>() as usize;
    let whole = String::from_utf8_lossy(&bytes);
    let text = if comm.rank == 0 {
        crate::input::strip_bom(&whole)
    } else {
        &whole[..]
    };
    // every part's first data line (its line number in the file and its text)
    let mut e = Enc::default();
    if let Some((i, l)) = readers::first_data_line(text) {
        e.u64((line0 + i + 1) as u64);
        e.0.extend_from_slice(l.as_bytes());
    }
    let firsts = comm.all_gather(&e.0)?;
    let any = firsts.iter().any(|b| !b.is_empty());
    let header = match firsts[..comm.rank].iter().find(|b| !b.is_empty()) {
        Some(b) => {
            let line = Dec::new(b).u64()? as usize;
            let t = std::str::from_utf8(&b[8..])
                .map_err(|_| Error::Internal("a gathered header is not UTF-8".into()))?;
            Some((line, t.to_string()))
        }
        None => None,
    };
    let cat = comm.agree(readers::read_part(
        text,
        path,
        format,
        opts,
        line0,
        header.as_ref().map(|(l, t)| (*l, t.as_str())),
    ))?;
    if format == Format::Csv && !any {
        return Err(readers::no_csv_header(path));
    }
    Ok(cat)
}
