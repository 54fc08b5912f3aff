//! Catalogs and point sets from FITS binary tables: columns found by the same name lists as the
//! text readers, rows checked the same way.

use super::bintable::{Column, Table};
use crate::catalog::readers::{
    self, Bad, DEC_COLS, FLAGS_COLS, ID_COLS, MAG_COLS, Outcome, RA_COLS, ReadOptions, Row,
    TAG_COLS, WEIGHT_COLS, Z_COLS, bad,
};
use crate::catalog::{Axes, Catalog, ReadReport};
use crate::error::Result;
use std::path::Path;

/// Points and optional weights.
pub type Points = (Vec<[f64; 3]>, Option<Vec<f64>>);

/// Cartesian points of a FITS table: columns X_MPC, Y_MPC, Z_MPC (our writer's) or X, Y, Z,
/// weights from WEIGHT when present. A non-finite coordinate or weight is an error naming the
/// row (our writer stores NaN positions for galaxies without a distance: read such files as
/// sky catalogs, which leave those galaxies out).
pub fn read_points(path: &Path) -> Result<Points> {
    let t = Table::open(path)?;
    let cols = match (t.find(&["x_mpc"]), t.find(&["y_mpc"]), t.find(&["z_mpc"])) {
        (Some(x), Some(y), Some(z)) => [x, y, z],
        _ => match (t.find(&["x"]), t.find(&["y"]), t.find(&["z"])) {
            (Some(x), Some(y), Some(z)) => [x, y, z],
            _ => {
                let hint = if t.find(RA_COLS).is_some() {
                    " (it has RA/DEC: read it as a sky catalog, `--format fits`)"
                } else {
                    ""
                };
                return Err(t.err(format!(
                    "no Cartesian columns X_MPC, Y_MPC, Z_MPC or X, Y, Z{hint}; the table \
                     has: {}",
                    t.names().join(", ")
                )));
            }
        },
    };
    let xyz = [t.f64s(cols[0])?, t.f64s(cols[1])?, t.f64s(cols[2])?];
    let w = t.find(WEIGHT_COLS).map(|c| t.f64s(c)).transpose()?;
    let mut pts = Vec::with_capacity(t.rows);
    for r in 0..t.rows {
        let p = [xyz[0][r], xyz[1][r], xyz[2][r]];
        if let Some(k) = (0..3).find(|&k| !p[k].is_finite()) {
            return Err(t.err(format!(
                "row {}: {} = {} (a point needs finite coordinates)",
                r + 1,
                cols[k].name,
                p[k]
            )));
        }
        if let Some(w) = &w
            && !w[r].is_finite()
        {
            return Err(t.err(format!("row {}: weight = {}", r + 1, w[r])));
        }
        pts.push(p);
    }
    Ok((pts, w))
}

/// A finite coordinate of a row, or a malformed-row reason.
fn finite(v: f64, col: &Column) -> Result<f64, Bad> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(bad(
            "non-finite number",
            format!("column `{}` = {v}", col.name),
        ))
    }
}

/// Reads a FITS binary table as a sky catalog: RA, DEC (deg) required, Z optional (same names
/// and aliases as the CSV reader, case-insensitive), ID, MAG, WEIGHT, TAG, FLAGS optional; NaN,
/// null or absent Z and MAG mean unknown. Distances use the read options' cosmology (as every
/// format); OBS_X/Y/Z, AXES and BAND keywords, when present, set the observer, axes and band.
pub fn read_catalog(path: &Path, opts: &ReadOptions) -> Result<Catalog> {
    let t = Table::open(path)?;
    if t.find(RA_COLS).is_none() && t.find(&["x_mpc", "x"]).is_some() {
        return Err(t.err(format!(
            "no RA/DEC columns, only Cartesian ones (read them as points, `--format xyz`); the \
             table has: {}",
            t.names().join(", ")
        )));
    }
    let (ra_c, dec_c) = (t.column(RA_COLS)?, t.column(DEC_COLS)?);
    // Beside X and Y columns, Z is the Cartesian one: the redshift must then be REDSHIFT.
    let cartesian = t.find(&["x"]).is_some() && t.find(&["y"]).is_some();
    // Without a redshift column the catalog is angular (as a CSV without one): z unknown.
    let z_c = if cartesian {
        Some(t.column(&Z_COLS[1..]).map_err(|_| {
            t.err(format!(
                "no column `redshift`, and `Z` is the Cartesian z beside X and Y; the table \
                 has: {}",
                t.names().join(", ")
            ))
        })?)
    } else {
        t.find(Z_COLS)
    };
    let (ra, dec) = (t.f64s(ra_c)?, t.f64s(dec_c)?);
    let z = match z_c {
        Some(c) => t.f64s(c)?,
        None => vec![f64::NAN; t.rows],
    };
    let opt = |aliases: &[&str]| {
        t.find(aliases)
            .map(|c| t.f64s(c).map(|v| (c, v)))
            .transpose()
    };
    let (mag, weight) = (opt(MAG_COLS)?, opt(WEIGHT_COLS)?);
    let ints = |aliases: &[&str]| {
        t.find(aliases)
            .map(|c| t.i64s(c).map(|v| (c, v)))
            .transpose()
    };
    let (tag, flags) = (ints(TAG_COLS)?, ints(FLAGS_COLS)?);
    let id = t.find(ID_COLS).map(|c| t.strings(c)).transpose()?;

    let mut cat = Catalog::new(&t.path.display().to_string(), "fits");
    cat.cosmology = opts.cosmology;
    cat.m_sun = opts.m_sun;
    let kw = &t.keywords;
    cat.band = kw
        .string("BAND")
        .filter(|b| !b.is_empty() && *b != "none")
        .map(str::to_string);
    if let (Some(x), Some(y), Some(z)) = (kw.real("OBS_X"), kw.real("OBS_Y"), kw.real("OBS_Z")) {
        cat.observer = [x, y, z];
    }
    match kw.string("AXES").map(str::to_ascii_lowercase).as_deref() {
        Some("galactic") => cat.axes = Axes::Galactic,
        Some("equatorial") | None => {}
        Some(other) => {
            return Err(t.err(format!("AXES = '{other}': expected equatorial or galactic")));
        }
    }
    let mut report = ReadReport::default();
    for r in 0..t.rows {
        let parsed = (|| -> Result<Outcome, Bad> {
            let (ra, dec) = readers::position(finite(ra[r], ra_c)?, finite(dec[r], dec_c)?)?;
            let z = match (z[r], z_c) {
                (v, Some(c)) if !v.is_nan() => Some(readers::redshift(finite(v, c)?)?),
                _ => None,
            };
            let mag = match &mag {
                Some((_, m)) if m[r].is_nan() => None,
                Some((c, m)) => Some(readers::magnitude(finite(m[r], c)?)?),
                None => None,
            };
            let weight = match &weight {
                Some((c, w)) => finite(w[r], c)?,
                None => 1.0,
            };
            let flags = match &flags {
                Some((c, f)) => match f[r] {
                    None => 0,
                    Some(v) => u32::try_from(v).map_err(|_| {
                        bad("flags out of range", format!("column `{}` = {v}", c.name))
                    })?,
                },
                None => 0,
            };
            Ok(Outcome::Keep(Row {
                id: id
                    .as_ref()
                    .map_or_else(|| (r + 1).to_string(), |v| v[r].clone()),
                ra,
                dec,
                z,
                mag,
                weight,
                tag: tag.as_ref().and_then(|(_, v)| v[r]).unwrap_or(0),
                flags,
            }))
        })();
        report.lines += 1;
        readers::record(&mut cat, &mut report, parsed, opts.skip_bad, |b| {
            t.err(format!(
                "row {}: {}: {} (format fits; use --skip-bad to count and skip such rows)",
                r + 1,
                b.reason,
                b.detail
            ))
        })?;
    }
    report.rows = cat.galaxies.len();
    cat.report = report;
    Ok(cat)
}
