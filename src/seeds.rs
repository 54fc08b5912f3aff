//! Seed sets: the Poisson generator (uniform, reproducible from a `u64` seed), regular
//! lattices (for degenerate-input tests and cross-checks), and the parser of point files.

use crate::error::{Error, Result};
use crate::tessellate::Domain;
use rand::{Rng, SeedableRng};
use std::path::Path;

pub use crate::tessellate::{MAX_SEEDS, check_seed_count};

/// As [`poisson`], for a user-given count: checks it ([`check_seed_count`]) and reports a
/// failed allocation of the points (24 bytes each) as an error instead of aborting.
///
/// ```
/// use voronet::Domain;
/// let d = Domain::new([-1.0, 0.0, 2.5], [1.0, 0.3, 3.0], false)?;
/// let p = voronet::seeds::try_poisson(1000, &d, 1)?;
/// assert_eq!(p.len(), 1000);
/// assert!(p.iter().all(|x| (0..3).all(|c| x[c] >= d.lo[c] && x[c] < d.hi[c])));
/// // The same seed gives the same points; a count beyond the engine's range is an error.
/// assert_eq!(p, voronet::seeds::try_poisson(1000, &d, 1)?);
/// assert!(voronet::seeds::try_poisson(usize::MAX, &d, 1).is_err());
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn try_poisson(n: usize, domain: &Domain, seed: u64) -> Result<Vec<[f64; 3]>> {
    check_seed_count(n)?;
    domain.check()?;
    let mut probe: Vec<[f64; 3]> = Vec::new();
    probe.try_reserve_exact(n).map_err(|_| {
        Error::param(
            "seeds",
            n,
            format!(
                "cannot allocate {:.3e} bytes for the points (24 bytes per seed)",
                n as f64 * 24.0
            ),
        )
    })?;
    drop(probe);
    Ok(poisson(n, domain, seed))
}

/// `n` uniform points in the box, from the PCG64 stream of `seed` (same seed, same points).
/// For a count given by a user, use [`try_poisson`].
pub fn poisson(n: usize, domain: &Domain, seed: u64) -> Vec<[f64; 3]> {
    poisson_range(0..n, domain, seed)
}

/// The generator's steps (`u64` draws) per point of [`poisson`]: three coordinates, each one
/// `random::<f64>()`, which takes one `next_u64` (its top 53 bits) in rand 0.9, and PCG64's
/// `next_u64` is one step of its LCG.
const STEPS_PER_POINT: u128 = 3;

/// The points of index `range` of [`poisson`]`(n, domain, seed)` for any `n >= range.end`,
/// without generating the others: the stream is advanced (`Pcg64::advance`, O(log) steps)
/// past the `range.start` points before it, so the concatenation of the ranges of a split of
/// `0..n` is `poisson(n, ...)` exactly (the distributed `tessellate --seeds N`: rank r
/// generates `[r N / K, (r + 1) N / K)`).
pub(crate) fn poisson_range(
    range: std::ops::Range<usize>,
    domain: &Domain,
    seed: u64,
) -> Vec<[f64; 3]> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    rng.advance(STEPS_PER_POINT * range.start as u128);
    let side = domain.side();
    range
        .map(|_| {
            let mut p = [0.0; 3];
            for c in 0..3 {
                // u in [0, 1); the product stays below hi except by rounding, which we clamp.
                let u: f64 = rng.random();
                let x = domain.lo[c] + u * side[c];
                p[c] = if x < domain.hi[c] { x } else { domain.lo[c] };
            }
            p
        })
        .collect()
}

/// Regular lattices with `n` unit cells per side of the box [0, side)^3 (points at cell centres
/// for `Cubic`, plus body centres for `Bcc`, plus face centres for `Fcc`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lattice {
    Cubic,
    Bcc,
    Fcc,
}

/// The points of a lattice; offsets are chosen so that all points lie strictly inside the box.
///
/// ```
/// use voronet::seeds::{Lattice, lattice};
/// use voronet::{Domain, Options, Tessellation};
/// // 4^3 unit cells of an FCC lattice in a periodic box of side 2: every Voronoi cell is a
/// // rhombic dodecahedron, 12 faces and a quarter of the unit cell's volume. (The coordinates
/// // are dyadic, so the lattice is exact; with a side such as 0.3 the rounded coordinates are
/// // a slightly perturbed lattice, whose exact cells have extra faces of area ~1e-17:
/// // docs/exactness.md, "Near-degenerate input is not degenerate".)
/// let pts = lattice(Lattice::Fcc, 4, 2.0);
/// assert_eq!(pts.len(), 4 * 64);
/// let t = Tessellation::new(&Domain::cube(2.0, true)?, &pts, &Options::default())?;
/// let a3 = 0.5f64.powi(3);
/// for c in &t.cells {
///     assert_eq!(c.faces, 12);
///     // the volume is summed in floating point: a few ulps
///     assert!((c.volume / (a3 / 4.0) - 1.0).abs() < 1e-14, "{}", c.volume);
/// }
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn lattice(kind: Lattice, n: usize, side: f64) -> Vec<[f64; 3]> {
    let a = side / n as f64;
    let basis: &[[f64; 3]] = match kind {
        Lattice::Cubic => &[[0.5, 0.5, 0.5]],
        Lattice::Bcc => &[[0.25, 0.25, 0.25], [0.75, 0.75, 0.75]],
        Lattice::Fcc => &[
            [0.25, 0.25, 0.25],
            [0.75, 0.75, 0.25],
            [0.75, 0.25, 0.75],
            [0.25, 0.75, 0.75],
        ],
    };
    let mut pts = Vec::with_capacity(n * n * n * basis.len());
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                for b in basis {
                    pts.push([
                        (i as f64 + b[0]) * a,
                        (j as f64 + b[1]) * a,
                        (k as f64 + b[2]) * a,
                    ]);
                }
            }
        }
    }
    pts
}

/// Parses points as [`parse_points`] and checks each against the box as it is read, so that a
/// point outside the box is reported with its file and line.
///
/// ```
/// use voronet::Domain;
/// use voronet::seeds::read_points;
/// let d = Domain::cube(1.0, false)?;
/// let text = "# x y z\n0.1 0.2 0.3\n0.5,0.5,0.5\n";
/// let p = read_points(text, "seeds.txt".as_ref(), &d)?;
/// assert_eq!(p, vec![[0.1, 0.2, 0.3], [0.5, 0.5, 0.5]]);
/// // A point outside the box is an error that names the file and line.
/// let e = read_points("0.1 0.2 0.3\n\n1.5 0.2 0.3\n", "seeds.txt".as_ref(), &d).unwrap_err();
/// assert!(e.to_string().contains("seeds.txt:3"), "{e}");
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn read_points(text: &str, path: &Path, domain: &Domain) -> Result<Vec<[f64; 3]>> {
    let (pts, _, lines) = parse_points_lines(text, path, false)?;
    check_points_in_box(&pts, &lines, path, domain.lo, domain.hi)?;
    check_seed_points(domain, &pts, &lines, path, 0)?;
    Ok(pts)
}

/// The last check of [`read_points`]: every point a valid seed of `domain` (periodic boxes
/// are half-open); `first` is the seed index of `pts[0]` in the file.
pub(crate) fn check_seed_points(
    domain: &Domain,
    pts: &[[f64; 3]],
    lines: &[usize],
    path: &Path,
    first: usize,
) -> Result<()> {
    for (i, (p, &ln)) in pts.iter().zip(lines).enumerate() {
        if let Some(why) = domain.point_problem(p) {
            return Err(Error::Parse {
                path: path.to_path_buf(),
                line: ln,
                message: format!("seed {} has {why}", first + i),
            });
        }
    }
    Ok(())
}

/// Parses points `x y z` (whitespace- or comma-separated, one per line). Blank lines and lines
/// starting with `#` are skipped; a header line of non-numbers is allowed as the first data line.
/// Errors name the file, the line and the offending value.
pub fn parse_points(text: &str, path: &Path) -> Result<Vec<[f64; 3]>> {
    Ok(parse_points_weighted(text, path, false)?.0)
}

/// Points and their optional weights.
pub type WeightedPoints = (Vec<[f64; 3]>, Option<Vec<f64>>);

/// Points `x y z` and, when `weights` is set, an optional fourth column `w` (on every line or
/// on none; finite and >= 0). Fields are separated by commas (CSV) or by whitespace, not both
/// kinds mixed on one line, so a decimal comma (`0,5 0,2 0,1`) is an error, not (0, 5, 0); a
/// line with more fields than `x y z [w]` is an error; a leading UTF-8 BOM is ignored.
/// Errors name `file:line` and the field.
pub fn parse_points_weighted(text: &str, path: &Path, weights: bool) -> Result<WeightedPoints> {
    let (p, w, _) = parse_points_lines(text, path, weights)?;
    Ok((p, w))
}

/// [`parse_points_weighted`] with the 1-based line of every point (for `file:line` errors).
#[allow(clippy::type_complexity)]
pub fn parse_points_lines(
    text: &str,
    path: &Path,
    weights: bool,
) -> Result<(Vec<[f64; 3]>, Option<Vec<f64>>, Vec<usize>)> {
    let text = crate::input::strip_bom(text);
    let (pts, w, lines) = parse_points_part(text, path, weights, 0, true, None)?;
    if pts.is_empty() {
        return Err(Error::Input(format!(
            "{}: no points in the file",
            path.display()
        )));
    }
    Ok((pts, w, lines))
}

/// The parser of [`parse_points_lines`] on a part of a file that starts at a line start:
/// `line0` lines precede `text` in the file (its lines are numbered from `line0 + 1`),
/// `header` says whether no non-blank, non-comment line precedes it (so that its first such
/// line may be a header), and `weighted` is the file's first point before the part, as its
/// line and whether it has a weight (every later point must agree; `None` when no point
/// precedes the part). An empty part is no error here (the caller counts the points of every
/// part).
#[allow(clippy::type_complexity)]
pub(crate) fn parse_points_part(
    text: &str,
    path: &Path,
    weights: bool,
    line0: usize,
    header: bool,
    weighted: Option<(usize, bool)>,
) -> Result<(Vec<[f64; 3]>, Option<Vec<f64>>, Vec<usize>)> {
    let mut lines = Vec::new();
    let mut pts = Vec::new();
    let mut ws: Vec<f64> = Vec::new();
    // Line of the first point and whether it had a weight (all lines must agree).
    let mut weighted = weighted;
    let mut first = header;
    for (ln, line) in text.lines().enumerate() {
        let ln = ln + line0;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let err = |message: String| Error::Parse {
            path: path.to_path_buf(),
            line: ln + 1,
            message,
        };
        let fields = fields_of(t);
        if first && is_header(&fields) {
            first = false;
            continue; // header
        }
        first = false;
        let max = if weights { 4 } else { 3 };
        if fields.len() < 3 || fields.len() > max {
            let mut m = format!(
                "expected {} fields `x y z{}`, found {} field(s): {t:?}",
                if weights { "3 or 4" } else { "3" },
                if weights { " [w]" } else { "" },
                fields.len()
            );
            if t.contains(',') && t.contains(|c: char| c.is_whitespace()) {
                m += " (decimal commas? numbers use '.', fields are separated by commas or by spaces)";
            }
            return Err(err(m));
        }
        let mut p = [0.0; 3];
        for c in 0..3 {
            let v: f64 = fields[c].parse().map_err(|_| {
                let mut m = format!(
                    "coordinate {} is not a number: {:?}",
                    ["x", "y", "z"][c],
                    fields[c]
                );
                if fields[c].contains(char::is_whitespace) {
                    m += " (decimal commas? numbers use '.', fields are separated by commas or by spaces)";
                }
                err(m)
            })?;
            if !v.is_finite() {
                return Err(err(format!(
                    "coordinate {} is not finite: {}",
                    ["x", "y", "z"][c],
                    fields[c]
                )));
            }
            p[c] = v;
        }
        let has_w = fields.len() == 4;
        match weighted {
            None => weighted = Some((ln + 1, has_w)),
            Some((l0, w0)) if w0 != has_w => {
                return Err(err(format!(
                    "{} fields where line {l0} has {}: a weight column is on every line or on none",
                    fields.len(),
                    if w0 { 4 } else { 3 }
                )));
            }
            _ => {}
        }
        if has_w {
            let w: f64 = fields[3]
                .parse()
                .map_err(|_| err(format!("weight is not a number: {:?}", fields[3])))?;
            if !(w.is_finite() && w >= 0.0) {
                return Err(err(format!(
                    "weight {} must be a finite number >= 0",
                    fields[3]
                )));
            }
            ws.push(w);
        }
        pts.push(p);
        lines.push(ln + 1);
    }
    let w = matches!(weighted, Some((_, true))).then_some(ws);
    Ok((pts, w, lines))
}

/// The fields of a trimmed, non-blank, non-comment line of a points file: separated by commas
/// when it holds one, else by whitespace.
fn fields_of(t: &str) -> Vec<&str> {
    if t.contains(',') {
        t.split(',').map(str::trim).collect()
    } else {
        t.split_whitespace().collect()
    }
}

/// A header line: no field is a number.
fn is_header(fields: &[&str]) -> bool {
    fields.iter().all(|f| f.parse::<f64>().is_err())
}

/// The first data line of a part of a points file (as [`parse_points_part`] sees it: not
/// blank, not a comment, not the header when `header` allows one), as its 1-based line in
/// the file (`line0` lines before the part) and whether it has 4 fields (a weight). The
/// first point of the part when the line is valid; when it is not, the part's parse fails at
/// or before it, whatever the earlier parts hold.
#[cfg_attr(not(feature = "mpi"), allow(dead_code))]
pub(crate) fn first_data_line(text: &str, line0: usize, header: bool) -> Option<(usize, bool)> {
    let mut first = header;
    for (ln, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let fields = fields_of(t);
        if first && is_header(&fields) {
            first = false;
            continue;
        }
        return Some((ln + line0 + 1, fields.len() == 4));
    }
    None
}

/// Checks points read from `path` (at `lines`) against the box `[lo, hi]^3`: a point outside
/// or two identical points are errors naming `file:line` (the engine's own checks name 0-based
/// seed indices).
pub fn check_points_in_box(
    pts: &[[f64; 3]],
    lines: &[usize],
    path: &Path,
    lo: [f64; 3],
    hi: [f64; 3],
) -> Result<()> {
    check_points_box(pts, lines, path, lo, hi)?;
    check_points_distinct(pts, lines, path)
}

/// The first check of [`check_points_in_box`]: every point inside `[lo, hi]^3` (the first
/// outside one is the error).
pub(crate) fn check_points_box(
    pts: &[[f64; 3]],
    lines: &[usize],
    path: &Path,
    lo: [f64; 3],
    hi: [f64; 3],
) -> Result<()> {
    for (p, &ln) in pts.iter().zip(lines) {
        for d in 0..3 {
            if p[d] < lo[d] || p[d] > hi[d] {
                return Err(Error::Parse {
                    path: path.to_path_buf(),
                    line: ln,
                    message: format!(
                        "point ({}, {}, {}) has {} = {} outside the box [{}, {}]",
                        p[0],
                        p[1],
                        p[2],
                        ["x", "y", "z"][d],
                        p[d],
                        lo[d],
                        hi[d]
                    ),
                });
            }
        }
    }
    Ok(())
}

/// The first duplicate of [`check_points_in_box`]'s second check, as (earlier, later) index:
/// the points sorted (stably) by coordinates in total order, the first adjacent equal pair.
pub(crate) fn first_duplicate(pts: &[[f64; 3]]) -> Option<(usize, usize)> {
    let mut order: Vec<usize> = (0..pts.len()).collect();
    let key = |i: &usize| pts[*i];
    order.sort_by(|a, b| {
        let (p, q) = (key(a), key(b));
        p[0].total_cmp(&q[0])
            .then(p[1].total_cmp(&q[1]))
            .then(p[2].total_cmp(&q[2]))
    });
    order.windows(2).find_map(|w| {
        let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
        (pts[a] == pts[b]).then_some((a, b))
    })
}

/// The second check of [`check_points_in_box`]: no two identical points.
pub(crate) fn check_points_distinct(pts: &[[f64; 3]], lines: &[usize], path: &Path) -> Result<()> {
    match first_duplicate(pts) {
        Some((a, b)) => Err(duplicate_error(path, &pts[b], lines[b], lines[a])),
        None => Ok(()),
    }
}

/// The error of a point at line `line` repeating the one at line `first`.
pub(crate) fn duplicate_error(path: &Path, p: &[f64; 3], line: usize, first: usize) -> Error {
    Error::Parse {
        path: path.to_path_buf(),
        line,
        message: format!(
            "point ({}, {}, {}) repeats line {first}: seeds must be distinct",
            p[0], p[1], p[2]
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ranges of a split of `0..n`, concatenated, are `poisson(n)` bit for bit: empty
    /// ranges, ranges starting at 0 and ending at n, splits of the distributed mode
    /// (`r n / k`) and uneven ones. A wrong count of generator steps per point (or an advance
    /// by points instead of steps) shifts every range after the first and fails.
    #[test]
    fn concatenated_ranges_are_the_whole_stream() {
        let walled = Domain::new([-1.0, 0.0, 2.5], [1.0, 0.3, 3.0], false).unwrap();
        let periodic = Domain::cube(2.0, true).unwrap();
        for (d, seed) in [(&walled, 1u64), (&periodic, 0x9e37_79b9_7f4a_7c15)] {
            let n = 1001;
            let whole = poisson(n, d, seed);
            let mut splits: Vec<Vec<usize>> = (1..=7)
                .map(|k| (0..=k).map(|r| n * r / k).collect())
                .collect();
            splits.push(vec![0, 0, 0, 1, 1, 500, 500, 999, 1001, 1001]);
            splits.push(vec![0, 1001]);
            splits.push((0..=n).collect());
            for cuts in &splits {
                let mut got: Vec<[f64; 3]> = Vec::new();
                for w in cuts.windows(2) {
                    let part = poisson_range(w[0]..w[1], d, seed);
                    assert_eq!(part.len(), w[1] - w[0]);
                    got.extend(part);
                }
                let bits = |v: &[[f64; 3]]| -> Vec<[u64; 3]> {
                    v.iter().map(|p| p.map(f64::to_bits)).collect()
                };
                assert_eq!(bits(&got), bits(&whole), "split {cuts:?}");
            }
            // a range far into the stream: the last points of a longer set
            let longer = poisson(5000, d, seed);
            assert_eq!(poisson_range(4990..5000, d, seed), longer[4990..].to_vec());
            assert!(poisson_range(7..7, d, seed).is_empty());
        }
    }

    /// A file cut into parts at every pair of line starts and parsed part by part, each with
    /// its line offset, the header rule and the first point's weight state from the earlier
    /// parts (`first_data_line`, as the distributed reader carries it), gives the points and
    /// lines of the whole file's parse, and the first error of the parts in file order is
    /// the whole parse's error, message included (a missing weight is named against the
    /// file's first point, line 3, whichever part it is in).
    #[test]
    fn parts_parse_as_the_whole_file() {
        let good = "# c\nx y z w\n0.1 0.2 0.3 1\n\n0.4,0.5,0.6,2\n# d\n0.7 0.8 0.9 0.5\n1 1 1 0\n";
        let bad = good.replace("0.7 0.8 0.9 0.5", "0.7 0.8 0.9");
        let path = Path::new("p.txt");
        for text in [good.to_string(), bad] {
            let whole = parse_points_part(&text, path, true, 0, true, None);
            let starts: Vec<usize> = std::iter::once(0)
                .chain(text.match_indices('\n').map(|(i, _)| i + 1))
                .collect();
            for (x, &a) in starts.iter().enumerate() {
                for &b in &starts[x..] {
                    let parts = [&text[..a], &text[a..b], &text[b..]];
                    let (mut line0, mut data_before, mut state) = (0, false, None);
                    let mut got: Result<(Vec<[f64; 3]>, Vec<usize>)> = Ok((vec![], vec![]));
                    for part in parts {
                        let r = parse_points_part(part, path, true, line0, !data_before, state);
                        if let Ok((all, lines)) = &mut got {
                            match r {
                                Ok((p, _, l)) => {
                                    all.extend(p);
                                    lines.extend(l);
                                }
                                Err(e) => got = Err(e),
                            }
                        }
                        if state.is_none() {
                            state = first_data_line(part, line0, !data_before);
                        }
                        data_before |= part.lines().any(|l| {
                            let t = l.trim();
                            !t.is_empty() && !t.starts_with('#')
                        });
                        line0 += part.matches('\n').count();
                    }
                    match (&whole, &got) {
                        (Ok((p, _, l)), Ok((q, m))) => {
                            assert_eq!((p, l), (q, m), "cut at {a}, {b}");
                        }
                        (Err(e), Err(f)) => assert_eq!(e.to_string(), f.to_string()),
                        _ => panic!("cut at {a}, {b}: {whole:?} against {got:?}"),
                    }
                }
            }
            if let Err(e) = &whole {
                assert!(e.to_string().contains("where line 3 has 4"), "{e}");
            }
        }
    }
}
