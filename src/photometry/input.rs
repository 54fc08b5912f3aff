//! Small readers for the photometric test's inputs: plain CSV with a `z` column (and
//! optionally `mag`), and the 2dFGRS spectroscopic catalogue text layout.
//!
//! 2dFGRS layout assumed (final data release ASCII catalogues, one source per line, fields
//! separated by blanks; R.A. and Dec. are three blank-separated fields each): serial, spectra,
//! name, UKST, ra(3), dec(3), ra2000(3), dec2000(3), BJG, BJSEL, BJG_OLD, BJSELOLD, GALEXT,
//! SB_BJ, SR_R, z, z_helio, obsrun, quality, ... We keep BJSEL (the selection magnitude) and
//! z_helio, for quality >= 3 (reliable redshifts). Lines starting with `#` are comments.

use crate::error::{Error, Result};
use std::path::Path;

/// One catalog entry: redshift and, when known, apparent magnitude.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Row {
    pub z: f64,
    pub mag: Option<f64>,
}

/// Rows read, and how many sources were left out (and why) by a reader's own selection.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Catalog {
    pub rows: Vec<Row>,
    /// Sources without a reliable redshift (2dFGRS quality < 3 or z_helio <= 0).
    pub unreliable: usize,
}

/// The input formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Csv,
    TwoDf,
}

/// Reads a catalog file in the given format.
pub fn read_catalog(path: &Path, format: Format) -> Result<Catalog> {
    let text = crate::input::read_text(path)?;
    match format {
        Format::Csv => parse_csv(&text, path),
        Format::TwoDf => parse_2dfgrs(&text, path),
    }
}

fn parse_err(path: &Path, line: usize, message: String) -> Error {
    Error::Parse {
        path: path.to_path_buf(),
        line,
        message,
    }
}

fn number(path: &Path, line: usize, what: &str, s: &str) -> Result<f64> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| parse_err(path, line, format!("{what} `{s}` is not a number")))
}

/// CSV with a header naming a `z` column and optionally `mag` (any order, other columns
/// ignored, `#` comment lines and blank lines skipped). A row with z <= 0 is an error.
pub(crate) fn parse_csv(text: &str, path: &Path) -> Result<Catalog> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hline, header) = lines
        .next()
        .ok_or_else(|| Error::Input(format!("{}: no header line", path.display())))?;
    let names: Vec<String> = header.split(',').map(|s| s.trim().to_lowercase()).collect();
    let col = |n: &str| names.iter().position(|c| c == n);
    let iz = col("z").ok_or_else(|| {
        parse_err(
            path,
            hline,
            format!("the header `{header}` has no `z` column"),
        )
    })?;
    let im = col("mag");
    let mut rows = Vec::new();
    for (ln, l) in lines {
        let f: Vec<&str> = l.split(',').collect();
        if f.len() != names.len() {
            return Err(parse_err(
                path,
                ln,
                format!("{} fields, the header has {}", f.len(), names.len()),
            ));
        }
        let z = number(path, ln, "z", f[iz])?;
        if z <= 0.0 {
            return Err(parse_err(path, ln, format!("z = {z} must be > 0")));
        }
        let mag = im.map(|i| number(path, ln, "mag", f[i])).transpose()?;
        rows.push(Row { z, mag });
    }
    if rows.is_empty() {
        return Err(Error::Input(format!("{}: no data rows", path.display())));
    }
    Ok(Catalog {
        rows,
        unreliable: 0,
    })
}

const TWODF_BJSEL: usize = 17;
const TWODF_ZHELIO: usize = 24;
const TWODF_QUALITY: usize = 26;

/// The 2dFGRS text layout (see the module doc).
pub(crate) fn parse_2dfgrs(text: &str, path: &Path) -> Result<Catalog> {
    let mut rows = Vec::new();
    let mut unreliable = 0;
    for (i, l) in text.lines().enumerate() {
        let ln = i + 1;
        let l = l.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() <= TWODF_QUALITY {
            return Err(parse_err(
                path,
                ln,
                format!(
                    "{} fields, the 2dFGRS layout needs at least {}",
                    f.len(),
                    TWODF_QUALITY + 1
                ),
            ));
        }
        let mag = number(path, ln, "BJSEL", f[TWODF_BJSEL])?;
        let z = number(path, ln, "z_helio", f[TWODF_ZHELIO])?;
        let q = number(path, ln, "quality", f[TWODF_QUALITY])?;
        if q < 3.0 || z <= 0.0 {
            unreliable += 1;
            continue;
        }
        rows.push(Row { z, mag: Some(mag) });
    }
    if rows.is_empty() {
        return Err(Error::Input(format!(
            "{}: no source with a reliable redshift",
            path.display()
        )));
    }
    Ok(Catalog { rows, unreliable })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_columns_in_any_order_and_errors_with_line_numbers() {
        let p = Path::new("mem.csv");
        let c = parse_csv("# comment\nmag,z\n15.3,0.031\n\n15.5,0.02\n", p).unwrap();
        assert_eq!(c.rows.len(), 2);
        assert_eq!(
            c.rows[1],
            Row {
                z: 0.02,
                mag: Some(15.5)
            }
        );
        let no_mag = parse_csv("z\n0.1\n", p).unwrap();
        assert_eq!(no_mag.rows[0].mag, None);
        let e = parse_csv("z,mag\n0.1,15\n0.2,x\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("mem.csv:3"), "{e}");
        assert!(parse_csv("z\n-0.1\n", p).is_err());
        assert!(parse_csv("mag\n15\n", p).is_err());
        assert!(parse_csv("z,mag\n0.1\n", p).is_err());
    }
}
