//! Size limits of every size flag, derived from memory, and the checks of user parameters
//! (flag, value typed, allowed range) that run before any heavy work. See docs/limits.md.
//!
//! The **memory budget** is half the smaller of the physical memory and the process's
//! address-space and data-segment limits (`ulimit -v`, `ulimit -d`), at least 64 MiB. A size
//! flag whose memory grows with its value is limited to `budget / bytes-per-unit`, where
//! bytes-per-unit is the measured or counted cost of one unit (a bin, a galaxy, a lattice
//! plane point, ...). So a run that passes the checks fits in memory, and a run under
//! `ulimit -v 2000000` gets a clear error instead of an allocation abort.

use crate::error::{Error, Result};

/// Lower bound of the budget, so that tiny limits still allow small runs.
pub const MIN_BUDGET: u64 = 64 << 20;

/// Histogram classes (`--bins`, `--nbins`, `--nbin`): at most this many. The pair counter's
/// lookup table holds u16 bin indices (65,534 is its own limit); beyond this no separation or
/// volume resolution is meaningful, and each pair-counting worker keeps one histogram
/// (counts, weights, jackknife sums) per chunk.
pub const MAX_BINS: usize = 65_534;

/// Histogram classes times jackknife regions: each chunk histogram holds `bins x regions`
/// f64 sums (80 MB at this product).
pub const MAX_BINS_X_REGIONS: usize = 10_000_000;

/// Jackknife regions (`--jackknife`).
pub const MAX_JACKKNIFE: usize = 10_000;

/// Worker threads (`--threads`): at most this many (each costs a stack of 2 MiB and its
/// buffers; more workers than cores only cost memory).
pub const MAX_THREADS: usize = 256;

/// Bytes of one point of a pair-counting sample (position, weight, region, cell index, sort
/// order): `--randoms N`, `--galaxies`.
pub const BYTES_PER_POINT: u64 = 96;

/// Bytes of one synthetic galaxy (`photometry synth --n`): three f64 and the output row.
pub const BYTES_PER_SYNTH_GALAXY: u64 = 64;

/// Bytes of one N(z) row (`photometry nz --steps`): a JSON object and a text line.
pub const BYTES_PER_NZ_STEP: u64 = 512;

/// Bytes per lattice point of one z-plane for the streamed lattice (`lattice --pixels`,
/// `volumes --lattice`, `crosscheck --pixels`): `SLAB + 2 = 18` planes of u32 labels, face
/// flags and the label file's plane buffer.
pub const BYTES_PER_PLANE_POINT: u64 = 96;

/// Bytes per lattice point of the whole cube for the lattice sections
/// (`section ... --lattice`): dense index maps over the section's box (at most the cube).
pub const BYTES_PER_SECTION_POINT: u64 = 12;

/// Bytes of one latitude strip (`catalog latitude --strip`): edges, counts, solid angles,
/// the paper's N_i and the isotropic expectation, the text row and the figure's bar.
pub const BYTES_PER_STRIP: u64 = 256;

/// Latitude strips: at most this many (a strip of 0.001 deg), whatever the memory.
pub const MAX_STRIPS: u64 = 180_000;

/// Bytes of one decoded FITS table row beyond its own width (the catalog record built from
/// it): `NAXIS2` times (NAXIS1 + this) must fit the budget.
pub const BYTES_PER_FITS_ROW: u64 = 256;

/// Box sides (`--side`) from `MIN_SIDE` to `MAX_SIDE`: the exact engine's supported range
/// (`geometry::MIN_SIDE`, `geometry::MAX_COORD`: 2^-128 to 2^128, derived in
/// docs/exactness.md from the largest float quantities of the filters), checked before any
/// work.
pub const MIN_SIDE: f64 = crate::geometry::MIN_SIDE;
pub const MAX_SIDE: f64 = crate::geometry::MAX_COORD;

/// `--side` in `[MIN_SIDE, MAX_SIDE]`.
pub fn side(flag: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && (MIN_SIDE..=MAX_SIDE).contains(&v)) {
        return Err(flag_err(
            flag,
            num(v),
            "a box side must lie in the engine's supported range [2^-128, 2^128] \
             (docs/exactness.md, docs/limits.md)"
                .to_string(),
        ));
    }
    Ok(v)
}

/// `--amplify` (seeded cube side / analysis cube side): at most this. The analysis cube holds
/// 1/amplify^3 of the seeds, one in a million at 100; beyond it the seeded box only grows the
/// work (and the box side towards the engine's range).
pub const MAX_AMPLIFY: f64 = 100.0;

/// `--amplify` in `[1, MAX_AMPLIFY]`.
pub fn amplify(v: f64) -> Result<f64> {
    if !(v.is_finite() && (1.0..=MAX_AMPLIFY).contains(&v)) {
        return Err(flag_err(
            "--amplify",
            num(v),
            format!(
                "must be between 1 and {MAX_AMPLIFY} (seeded cube side / analysis cube side; \
                 docs/limits.md)"
            ),
        ));
    }
    Ok(v)
}

/// The memory budget in bytes (computed once).
pub(crate) fn memory_budget() -> u64 {
    static B: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *B.get_or_init(|| {
        let mut m = physical_memory().unwrap_or(8 << 30);
        for l in address_limits() {
            m = m.min(l);
        }
        (m / 2).max(MIN_BUDGET)
    })
}

#[cfg(unix)]
fn physical_memory() -> Option<u64> {
    // SAFETY: sysconf has no preconditions.
    let (pages, size) = unsafe {
        (
            libc::sysconf(libc::_SC_PHYS_PAGES),
            libc::sysconf(libc::_SC_PAGESIZE),
        )
    };
    (pages > 0 && size > 0).then(|| pages as u64 * size as u64)
}

#[cfg(not(unix))]
fn physical_memory() -> Option<u64> {
    None
}

#[cfg(unix)]
fn address_limits() -> Vec<u64> {
    let mut out = Vec::new();
    for res in [libc::RLIMIT_AS, libc::RLIMIT_DATA] {
        let mut r = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: `r` is a valid rlimit struct for getrlimit to fill.
        if unsafe { libc::getrlimit(res, &mut r) } == 0 && r.rlim_cur != libc::RLIM_INFINITY {
            #[allow(clippy::unnecessary_cast)] // rlim_t is not u64 on every platform
            out.push(r.rlim_cur as u64);
        }
    }
    out
}

#[cfg(not(unix))]
fn address_limits() -> Vec<u64> {
    Vec::new()
}

/// The budget as text, e.g. "11.6 GiB".
pub fn budget_text() -> String {
    format!("{:.1} GiB", memory_budget() as f64 / (1u64 << 30) as f64)
}

/// The largest value of a size whose every unit costs `bytes_per_unit`.
pub fn max_units(bytes_per_unit: u64) -> u64 {
    memory_budget() / bytes_per_unit.max(1)
}

fn flag_err(flag: &str, value: impl std::fmt::Display, reason: String) -> Error {
    Error::Flag(format!("invalid {flag} {value}: {reason}"))
}

/// A number as a user would type it: `1e-308`, not 308 zeros.
pub fn num(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A size flag in `min..=max` (fixed bounds).
pub fn size_in(flag: &str, value: usize, min: usize, max: usize, why: &str) -> Result<usize> {
    if value < min || value > max {
        return Err(flag_err(
            flag,
            value,
            format!("must be between {min} and {max} ({why}; docs/limits.md)"),
        ));
    }
    Ok(value)
}

/// A size flag whose units each cost `bytes_per_unit` of memory: in `min..=budget/bytes`
/// (and at most `cap`).
pub fn size_mem(
    flag: &str,
    value: usize,
    min: usize,
    bytes_per_unit: u64,
    what: &str,
    cap: Option<usize>,
) -> Result<usize> {
    let mut max = max_units(bytes_per_unit).min(usize::MAX as u64) as usize;
    if let Some(c) = cap {
        max = max.min(c);
    }
    if value < min || value > max {
        return Err(flag_err(
            flag,
            value,
            format!(
                "must be between {min} and {max} ({bytes_per_unit} bytes per {what} within the \
                 memory budget of {}, half the smaller of the physical memory and the \
                 address-space limit; docs/limits.md)",
                budget_text()
            ),
        ));
    }
    Ok(value)
}

/// Memory of one cell of a network with its faces (docs/engine.md: about 1.7 KB stored, with
/// the merge's working copy).
pub const BYTES_PER_CELL_WITH_FACES: u64 = 4096;
/// Memory per simulated galaxy: the face point, the galaxy, its catalog record and the
/// writers' buffers.
pub const BYTES_PER_SIM_GALAXY: u64 = 1024;

/// The seeds of a network to be built with its faces (`voronet simulate --seeds`, and the
/// Python module's `simulate_*`), within the memory budget.
pub fn network_seeds(seeds: usize) -> Result<usize> {
    size_mem(
        "--seeds",
        seeds,
        1,
        BYTES_PER_CELL_WITH_FACES,
        "cell with its faces",
        None,
    )
}

/// The sizes of a simulation (`voronet simulate`, and the Python module's `simulate_*`): the
/// number of galaxies and of shells, each within the memory budget and its own cap; errors
/// name the CLI's flags.
pub fn simulation(galaxies: usize, shells: usize) -> Result<()> {
    size_mem(
        "--galaxies",
        galaxies,
        1,
        BYTES_PER_SIM_GALAXY,
        "galaxy",
        Some(crate::surveys::twodf::MAX_GALAXIES),
    )?;
    size_in(
        "--shells",
        shells,
        1,
        crate::sampling::MAX_SHELLS,
        "the law is followed per shell; finer shells than 10^5 resolve nothing",
    )?;
    Ok(())
}

/// A lattice of `pixels` points per axis whose memory is `bytes_per_point x pixels^dims`.
pub fn lattice_pixels(
    flag: &str,
    pixels: i64,
    dims: u32,
    bytes_per_point: u64,
    what: &str,
) -> Result<usize> {
    let budget = memory_budget() as f64;
    let max = ((budget / bytes_per_point as f64)
        .powf(1.0 / dims as f64)
        .floor() as i64)
        .clamp(2, 65_536);
    if pixels < 2 || pixels > max {
        return Err(flag_err(
            flag,
            pixels,
            format!(
                "must be between 2 and {max} pixels (points per axis; {bytes_per_point} bytes per point \
                 of {what} within the memory budget of {}; docs/limits.md)",
                budget_text()
            ),
        ));
    }
    Ok(pixels as usize)
}

/// Library-side size check (the CLI names the flag first): `n` units of `bytes_per_unit`
/// within the memory budget, else a parameter error naming `name`.
pub fn units(name: &'static str, n: usize, bytes_per_unit: u64) -> Result<()> {
    let max = max_units(bytes_per_unit);
    if n as u64 > max {
        return Err(Error::param(
            name,
            n,
            format!(
                "at most {max} ({bytes_per_unit} bytes each within the memory budget of {}; \
                 docs/limits.md)",
                budget_text()
            ),
        ));
    }
    Ok(())
}

/// Library-side histogram size check: at most [`MAX_BINS`] classes.
pub fn classes(name: &'static str, n: usize) -> Result<()> {
    if n > MAX_BINS {
        return Err(Error::param(
            name,
            n,
            format!("at most {MAX_BINS} classes (docs/limits.md)"),
        ));
    }
    Ok(())
}

/// Worker threads: `1..=min(MAX_THREADS, budget / 8 MiB)`.
pub fn threads(value: Option<usize>) -> Result<Option<usize>> {
    match value {
        None => Ok(None),
        Some(t) => {
            let max = (MAX_THREADS as u64).min((memory_budget() >> 23).max(1)) as usize;
            size_in(
                "--threads",
                t,
                1,
                max,
                "each worker costs a 2 MiB stack and its buffers; more than the cores gain nothing",
            )
            .map(Some)
        }
    }
}

/// Histogram classes with jackknife regions: `1..=MAX_BINS` (at least `min`) and
/// `bins x regions <= MAX_BINS_X_REGIONS`.
pub fn bins(flag: &str, value: usize, min: usize, regions: Option<usize>) -> Result<usize> {
    size_in(
        flag,
        value,
        min,
        MAX_BINS,
        "classes finer than this resolve nothing and cost memory per worker",
    )?;
    if let Some(k) = regions
        && value.saturating_mul(k.max(1)) > MAX_BINS_X_REGIONS
    {
        return Err(flag_err(
            flag,
            value,
            format!(
                "with --jackknife {k}, bins x regions must be at most {MAX_BINS_X_REGIONS} \
                 (each chunk histogram holds one f64 per bin and region; docs/limits.md)"
            ),
        ));
    }
    Ok(value)
}

/// A finite number.
pub fn finite(flag: &str, v: f64) -> Result<f64> {
    if !v.is_finite() {
        return Err(flag_err(flag, num(v), "must be a finite number".into()));
    }
    Ok(v)
}

/// A positive finite number.
pub fn positive(flag: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v > 0.0) {
        return Err(flag_err(
            flag,
            num(v),
            "must be a positive finite number".into(),
        ));
    }
    Ok(v)
}

/// A non-negative finite number.
pub fn non_negative(flag: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v >= 0.0) {
        return Err(flag_err(
            flag,
            num(v),
            "must be a non-negative finite number".into(),
        ));
    }
    Ok(v)
}

/// A finite number in `[lo, hi]`.
pub fn within(flag: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    if !(v.is_finite() && v >= lo && v <= hi) {
        return Err(flag_err(
            flag,
            num(v),
            format!("must be between {} and {}", num(lo), num(hi)),
        ));
    }
    Ok(v)
}

/// A separation range for pair-count bins: `--rmin < --rmax`, both within 1e-100..1e100 (their
/// squares are compared), and `--rmin > 0` for logarithmic bins.
pub fn separations(rmin: f64, rmax: f64, log: bool) -> Result<()> {
    non_negative("--rmin", rmin)?;
    within("--rmax", rmax, 1e-100, 1e100)?;
    if log && rmin == 0.0 {
        return Err(flag_err(
            "--rmin",
            0,
            "logarithmic bins need --rmin > 0 (or linear bins from 0)".into(),
        ));
    }
    if rmin != 0.0 {
        within("--rmin", rmin, 1e-100, 1e100)?;
    }
    range("--rmin", rmin, "--rmax", rmax)
}

/// A range `lo < hi` given by two flags.
pub fn range(flag_lo: &str, lo: f64, flag_hi: &str, hi: f64) -> Result<()> {
    finite(flag_lo, lo)?;
    finite(flag_hi, hi)?;
    if lo >= hi {
        return Err(Error::Flag(format!(
            "invalid range {flag_lo} {} {flag_hi} {}: {flag_lo} must be below {flag_hi}",
            num(lo),
            num(hi)
        )));
    }
    Ok(())
}

/// Parses a count typed as an integer or in exponent notation (`20000`, `1e6`, `2.5e3`):
/// an exact non-negative integer.
pub fn parse_count(s: &str) -> std::result::Result<usize, String> {
    let t = s.trim();
    if let Ok(n) = t.parse::<usize>() {
        return Ok(n);
    }
    if t.starts_with('-') {
        return Err(format!(
            "{s:?} is negative: a count is a non-negative integer"
        ));
    }
    if t.bytes().any(|b| b == b'e' || b == b'E')
        && let Ok(x) = t.parse::<f64>()
    {
        if !x.is_finite() || x.fract() != 0.0 || x < 0.0 {
            return Err(format!("{s:?} is not a whole number"));
        }
        if x >= usize::MAX as f64 {
            return Err(format!("{s:?} is too large"));
        }
        return Ok(x as usize);
    }
    if t.parse::<u128>().is_ok() {
        return Err(format!("{s:?} is too large"));
    }
    Err(format!(
        "{s:?} is not a count (a non-negative integer such as 20000 or 1e6)"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_parse() {
        assert_eq!(parse_count("20000"), Ok(20000));
        assert_eq!(parse_count("1e6"), Ok(1_000_000));
        assert_eq!(parse_count("2.5E3"), Ok(2500));
        assert!(parse_count("1.5").is_err());
        assert!(parse_count("2.5e0").is_err());
        assert!(parse_count("-3").unwrap_err().contains("negative"));
        assert!(
            parse_count("18446744073709551616")
                .unwrap_err()
                .contains("large")
        );
        assert!(parse_count("1e300").unwrap_err().contains("large"));
        assert!(parse_count("nan").is_err());
        assert!(parse_count("abc").is_err());
    }

    #[test]
    fn budget_and_checks() {
        assert!(memory_budget() >= MIN_BUDGET);
        let e = size_mem("--n", usize::MAX, 1, 64, "galaxy", None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--n") && e.contains(&usize::MAX.to_string()),
            "{e}"
        );
        assert!(size_mem("--n", 1000, 1, 64, "galaxy", None).is_ok());
        let e = bins("--bins", 1_000_000_000, 1, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--bins 1000000000") && e.contains("65534"),
            "{e}"
        );
        assert!(bins("--bins", 20_000, 1, Some(1000)).is_err());
        assert!(threads(Some(100_000)).is_err());
        assert!(threads(Some(0)).is_err());
        assert_eq!(threads(Some(2)).unwrap(), Some(2));
        assert!(lattice_pixels("--lattice", 65_536, 3, 12, "the cube").is_err());
        assert!(lattice_pixels("--lattice", 50, 3, 12, "the cube").is_ok());
        assert!(range("--a", 1.0, "--b", 0.5).is_err());
        assert!(range("--a", f64::NAN, "--b", 0.5).is_err());
        assert!(positive("--x", 0.0).is_err());
        assert!(units("n", usize::MAX, 1).is_err());
        assert!(classes("nbins", MAX_BINS + 1).is_err());
        assert!(classes("nbins", MAX_BINS).is_ok());
    }

    /// The library refuses huge sizes before allocating (no abort on user input).
    #[test]
    fn library_constructors_check_sizes_first() {
        use crate::correlation::Bins;
        let e = Bins::linear(0.0, 1.0, 1_000_000_000)
            .unwrap_err()
            .to_string();
        assert!(e.contains("nbins") && e.contains("1000000000"), "{e}");
        let e = crate::correlation::randoms::uniform_box(usize::MAX, [0.0; 3], [1.0; 3], 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains(&usize::MAX.to_string()), "{e}");
        assert!(crate::photometry::nztest::Histogram::new(&[0.1], 0.0, 1.0, 1 << 40).is_err());
        assert!(crate::stats::fit::Histogram::new(&[0.5, 1.0], 1 << 40).is_err());
        assert!(crate::catalog::LatitudeHistogram::new(&[0.0], 1e-9, 20.0).is_err());
    }
}
