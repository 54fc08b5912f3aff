//! Readers for the photometric test's inputs (`voronet photometry`, the N(z) test of
//! [`crate::photometry::nztest`]): plain CSV with a `z` column (and
//! optionally `mag`), and the 2dFGRS spectroscopic catalogue text layout, read by the catalog
//! reader (`catalog::readers`: BJSEL as the magnitude, z_helio, quality >= 3 for reliable
//! redshifts). Lines starting with `#` are comments.

use crate::error::{Error, Result};
pub use crate::photometry::nztest::Row;
use std::path::Path;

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

/// The 2dFGRS text layout, read by the catalog reader (`catalog::readers`, the one parser of
/// the layout): sources of quality >= 3 with z_helio > 0 are kept; the others are counted
/// as unreliable.
pub(crate) fn parse_2dfgrs(text: &str, path: &Path) -> Result<Catalog> {
    let opts = super::ReadOptions::default(); // min_quality 3
    debug_assert_eq!(opts.min_quality, 3);
    let c = super::readers::read_str(text, path, super::Format::TwoDfGrs, &opts)?;
    let mut unreliable = c.report.excluded.values().sum::<usize>();
    let mut rows = Vec::with_capacity(c.galaxies.len());
    for g in &c.galaxies {
        match g.z {
            Some(z) if z > 0.0 => rows.push(Row { z, mag: g.mag }),
            _ => unreliable += 1,
        }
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
