//! Catalog writers: CSV with a commented header carrying the run's parameters (read back by the
//! `csv` reader), and FITS binary tables (see [`super::fits`]). Every write is atomic.

use super::Catalog;
use crate::error::Result;
use std::path::Path;

/// The CSV columns, in order, with their units.
pub const CSV_COLUMNS: [(&str, &str); 14] = [
    ("id", ""),
    ("ra", "deg"),
    ("dec", "deg"),
    ("l", "deg"),
    ("b", "deg"),
    ("z", ""),
    ("mag", "mag"),
    ("flux", "L_sun/Mpc^2"),
    ("x_mpc", "Mpc"),
    ("y_mpc", "Mpc"),
    ("z_mpc", "Mpc"),
    ("weight", ""),
    ("tag", ""),
    ("flags", ""),
];

/// The run parameters every writer records: the catalog's own settings plus `extra`.
pub(crate) fn header_params(cat: &Catalog, extra: &[(String, String)]) -> Vec<(String, String)> {
    let mut p = vec![
        (
            "program".to_string(),
            format!("voronet {}", env!("CARGO_PKG_VERSION")),
        ),
        ("source".into(), cat.source.clone()),
        ("format".into(), cat.format.clone()),
        ("rows".into(), cat.galaxies.len().to_string()),
        ("h0_km_s_mpc".into(), cat.cosmology.h0_km_s_mpc.to_string()),
        ("c_km_s".into(), cat.cosmology.c_km_s.to_string()),
        ("distance_law".into(), "D = c z / H0 (Euclidean)".into()),
        (
            "observer_mpc".into(),
            format!(
                "{} {} {}",
                cat.observer[0], cat.observer[1], cat.observer[2]
            ),
        ),
        ("axes".into(), format!("{:?}", cat.axes).to_lowercase()),
        (
            "band".into(),
            cat.band.clone().unwrap_or_else(|| "none".into()),
        ),
        ("m_sun".into(), cat.m_sun.to_string()),
    ];
    p.extend(extra.iter().cloned());
    p
}

fn quote_csv(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) || s.trim() != s {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// Writes the catalog as CSV: `# key: value` header lines (run parameters and units), a header
/// row, then one row per galaxy. Floats are written in shortest round-trip form; unknown values
/// are empty cells.
pub fn write_csv(cat: &Catalog, path: &Path, extra: &[(String, String)]) -> Result<()> {
    let params = header_params(cat, extra);
    crate::output::write_atomic(path, |w| {
        for (k, v) in &params {
            writeln!(w, "# {k}: {}", v.replace(['\n', '\r'], " "))?;
        }
        let units: Vec<String> = CSV_COLUMNS
            .iter()
            .filter(|(_, u)| !u.is_empty())
            .map(|(c, u)| format!("{c} [{u}]"))
            .collect();
        writeln!(w, "# units: {}", units.join(", "))?;
        let names: Vec<&str> = CSV_COLUMNS.iter().map(|(c, _)| *c).collect();
        writeln!(w, "{}", names.join(","))?;
        for g in &cat.galaxies {
            let p = g.pos.map(|p| p.map(Some)).unwrap_or([None; 3]);
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                quote_csv(&g.id),
                g.ra,
                g.dec,
                g.l,
                g.b,
                opt(g.z),
                opt(g.mag),
                opt(g.flux),
                opt(p[0]),
                opt(p[1]),
                opt(p[2]),
                g.weight,
                g.tag,
                g.flags
            )?;
        }
        Ok(())
    })
}

/// Writes CSV or FITS by the file name (`.fits`/`.fit`/`.fts`, optionally `.gz`, -> FITS,
/// gzip-compressed with `.gz`; otherwise CSV).
///
/// ```
/// use voronet::{Format, ReadOptions};
/// use voronet::catalog::{readers, writers};
/// let text = "ra,dec,z\n10.5,-2.25,0.05\n200.0,45.0,0.1\n";
/// let c = readers::read_str(text, "inline.csv".as_ref(), Format::Csv, &ReadOptions::default())?;
/// let dir = std::env::temp_dir().join(format!("voronet-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("two.fits.gz");
/// writers::write_by_extension(&c, &path, &[("SEED".into(), "1".into())])?;
/// // A gzip stream (magic 1f 8b) holding a FITS binary table; reading it back returns the
/// // same positions bit for bit (64-bit float columns).
/// assert_eq!(&std::fs::read(&path).unwrap()[..2], &[0x1f, 0x8b]);
/// let back = readers::read(&path, Format::Fits, &ReadOptions::default())?;
/// assert_eq!(back.galaxies.len(), 2);
/// for (a, b) in c.galaxies.iter().zip(&back.galaxies) {
///     assert_eq!((a.ra, a.dec, a.z), (b.ra, b.dec, b.z));
/// }
/// std::fs::remove_dir_all(&dir).unwrap();
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn write_by_extension(cat: &Catalog, path: &Path, extra: &[(String, String)]) -> Result<()> {
    if super::fits::is_fits_path(path) {
        super::fits::write_fits(cat, path, extra)
    } else {
        write_csv(cat, path, extra)
    }
}
