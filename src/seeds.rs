//! Seed sets: the Poisson generator (uniform, reproducible from a `u64` seed), regular
//! lattices (for degenerate-input tests and cross-checks), and the parser of point files.

use crate::error::{Error, Result};
use crate::tessellate::Domain;
use rand::{Rng, SeedableRng};
use std::path::Path;

/// Most seeds a tessellation takes: seed ids are `u32`, with `u32::MAX` reserved.
pub const MAX_SEEDS: usize = u32::MAX as usize - 1;

/// The one check of a seed count (used by [`try_poisson`] for every command that generates
/// seeds, and by [`Domain::validate`]): at least one, at most [`MAX_SEEDS`].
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

/// As [`poisson`], for a user-given count: checks it ([`check_seed_count`]) and reports a
/// failed allocation of the points (24 bytes each) as an error instead of aborting.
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
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let side = domain.side();
    (0..n)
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
pub fn read_points(text: &str, path: &Path, domain: &Domain) -> Result<Vec<[f64; 3]>> {
    parse_points_with(text, path, Some(domain))
}

/// Parses points `x y z` (whitespace- or comma-separated, one per line). Blank lines and lines
/// starting with `#` are skipped; a header line of non-numbers is allowed as the first data line.
/// Errors name the file, the line and the offending value.
pub fn parse_points(text: &str, path: &Path) -> Result<Vec<[f64; 3]>> {
    parse_points_with(text, path, None)
}

fn parse_points_with(text: &str, path: &Path, domain: Option<&Domain>) -> Result<Vec<[f64; 3]>> {
    let mut pts = Vec::new();
    let mut first = true;
    for (ln, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = t
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        let err = |message: String| Error::Parse {
            path: path.to_path_buf(),
            line: ln + 1,
            message,
        };
        if first && fields.iter().all(|f| f.parse::<f64>().is_err()) {
            first = false;
            continue; // header
        }
        first = false;
        if fields.len() < 3 {
            return Err(err(format!(
                "expected 3 coordinates `x y z`, found {} field(s): {t:?}",
                fields.len()
            )));
        }
        let mut p = [0.0; 3];
        for c in 0..3 {
            let v: f64 = fields[c].parse().map_err(|_| {
                err(format!(
                    "coordinate {} is not a number: {:?}",
                    ["x", "y", "z"][c],
                    fields[c]
                ))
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
        if let Some(why) = domain.and_then(|d| d.point_problem(&p)) {
            return Err(err(format!("seed {} has {why}", pts.len())));
        }
        pts.push(p);
    }
    if pts.is_empty() {
        return Err(Error::Parse {
            path: path.to_path_buf(),
            line: 0,
            message: "no points in file".into(),
        });
    }
    Ok(pts)
}
