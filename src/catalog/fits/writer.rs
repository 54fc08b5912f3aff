//! A small FITS binary-table writer, so writing FITS needs no C library. A test reads its output
//! back with cfitsio (the `fitsio` crate, a dev-dependency) to prove real readers accept it.
//!
//! Layout: an empty primary HDU, then one BINTABLE extension `CATALOG` with columns ID (nA),
//! RA, DEC, GLON, GLAT, Z, MAG, FLUX, X_MPC, Y_MPC, Z_MPC, WEIGHT (D: f64, NaN where unknown),
//! TAG (K: i64) and FLAGS (J: i32). Run parameters go into header keywords and COMMENT cards.

use super::header::{BLOCK, Header, ascii};
use crate::catalog::Catalog;
use crate::catalog::writers::header_params;
use crate::error::Result;
use std::path::Path;

enum Col {
    Str(usize),
    F64,
    I64,
    I32,
}

impl Col {
    fn tform(&self) -> String {
        match self {
            Col::Str(n) => format!("{n}A"),
            Col::F64 => "D".into(),
            Col::I64 => "K".into(),
            Col::I32 => "J".into(),
        }
    }
    fn width(&self) -> usize {
        match self {
            Col::Str(n) => *n,
            Col::F64 | Col::I64 => 8,
            Col::I32 => 4,
        }
    }
}

/// Writes the catalog as a FITS file with one binary table, atomically.
pub fn write_fits(cat: &Catalog, path: &Path, extra: &[(String, String)]) -> Result<()> {
    let id_len = cat
        .galaxies
        .iter()
        .map(|g| g.id.len())
        .max()
        .unwrap_or(1)
        .clamp(1, 256);
    let cols: [(&str, Col, &str); 14] = [
        ("ID", Col::Str(id_len), ""),
        ("RA", Col::F64, "deg"),
        ("DEC", Col::F64, "deg"),
        ("GLON", Col::F64, "deg"),
        ("GLAT", Col::F64, "deg"),
        ("Z", Col::F64, ""),
        ("MAG", Col::F64, "mag"),
        ("FLUX", Col::F64, "solLum/Mpc**2"),
        ("X_MPC", Col::F64, "Mpc"),
        ("Y_MPC", Col::F64, "Mpc"),
        ("Z_MPC", Col::F64, "Mpc"),
        ("WEIGHT", Col::F64, ""),
        ("TAG", Col::I64, ""),
        ("FLAGS", Col::I32, ""),
    ];
    let row_bytes: usize = cols.iter().map(|c| c.1.width()).sum();

    let mut primary = Header::default();
    primary.logical("SIMPLE", true, "conforms to FITS standard");
    primary.int("BITPIX", 8, "");
    primary.int("NAXIS", 0, "no primary data");
    primary.logical("EXTEND", true, "a binary table extension follows");
    primary.string(
        "CREATOR",
        &format!("voronet {}", env!("CARGO_PKG_VERSION")),
        "",
    );

    let mut h = Header::default();
    h.string("XTENSION", "BINTABLE", "binary table extension");
    h.int("BITPIX", 8, "");
    h.int("NAXIS", 2, "");
    h.int("NAXIS1", row_bytes as i64, "bytes per row");
    h.int("NAXIS2", cat.galaxies.len() as i64, "rows");
    h.int("PCOUNT", 0, "");
    h.int("GCOUNT", 1, "");
    h.int("TFIELDS", cols.len() as i64, "");
    for (i, (name, col, unit)) in cols.iter().enumerate() {
        let n = i + 1;
        h.string(&format!("TTYPE{n}"), name, "");
        h.string(&format!("TFORM{n}"), &col.tform(), "");
        if !unit.is_empty() {
            h.string(&format!("TUNIT{n}"), unit, "");
        }
    }
    h.string("EXTNAME", "CATALOG", "");
    h.real(
        "H0",
        cat.cosmology.h0_km_s_mpc,
        "Hubble constant [km/s/Mpc]",
    );
    h.real("C_KMS", cat.cosmology.c_km_s, "speed of light [km/s]");
    h.real("MSUN", cat.m_sun, "absolute magnitude of the Sun in BAND");
    h.string("BAND", cat.band.as_deref().unwrap_or("none"), "band of MAG");
    for (k, v) in ["OBS_X", "OBS_Y", "OBS_Z"].iter().zip(cat.observer) {
        h.real(k, v, "observer position [Mpc]");
    }
    h.string(
        "AXES",
        &format!("{:?}", cat.axes).to_lowercase(),
        "axes of X,Y,Z_MPC",
    );
    h.comment("Run parameters (key: value):");
    for (k, v) in header_params(cat, extra) {
        h.comment(&format!("{k}: {v}"));
    }
    h.comment("Distances D = c z / H0 (Euclidean); NaN marks unknown values.");

    let primary = primary.finish();
    let header = h.finish();
    // `name.fits.gz`: the same bytes, gzip-compressed (cfitsio and astropy read it directly).
    let gz = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
    let body = |w: &mut dyn std::io::Write| -> std::io::Result<()> {
        w.write_all(&primary)?;
        w.write_all(&header)?;
        let mut row = Vec::with_capacity(row_bytes);
        let nan = f64::NAN;
        for g in &cat.galaxies {
            row.clear();
            let mut id: Vec<u8> = ascii(&g.id).into_bytes();
            id.resize(id_len, b' ');
            row.extend_from_slice(&id);
            let p = g.pos.unwrap_or([nan; 3]);
            for v in [
                g.ra,
                g.dec,
                g.l,
                g.b,
                g.z.unwrap_or(nan),
                g.mag.unwrap_or(nan),
                g.flux.unwrap_or(nan),
                p[0],
                p[1],
                p[2],
                g.weight,
            ] {
                row.extend_from_slice(&v.to_be_bytes());
            }
            row.extend_from_slice(&g.tag.to_be_bytes());
            row.extend_from_slice(&(g.flags as i32).to_be_bytes());
            w.write_all(&row)?;
        }
        let data = row_bytes * cat.galaxies.len();
        let pad = (BLOCK - data % BLOCK) % BLOCK;
        w.write_all(&vec![0u8; pad])
    };
    crate::output::write_atomic(path, |out| {
        if gz {
            let mut enc = flate2::write::GzEncoder::new(out, flate2::Compression::default());
            body(&mut enc)?;
            enc.finish()?;
            Ok(())
        } else {
            body(out)
        }
    })
}
