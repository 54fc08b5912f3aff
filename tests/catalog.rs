//! Catalog readers and writers on the small fixtures in `fixtures/catalog/` (invented rows, made
//! by `fixtures/catalog/make_fixtures.py`): values, exclusions, malformed lines with their line
//! numbers, `skip_bad` counts by reason, CSV round trip and FITS read back by cfitsio.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use voronet::Error;
use voronet::catalog::{self, Catalog, FLAG_NO_DISTANCE, FLAG_Z_FROM_21CM, Format, ReadOptions};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/catalog")
        .join(name)
}

fn read(name: &str, format: Format, skip_bad: bool) -> voronet::Result<Catalog> {
    let opts = ReadOptions {
        skip_bad,
        ..ReadOptions::default()
    };
    catalog::read(&fixture(name), format, &opts)
}

/// The first malformed line must stop a default read with its file and line number.
fn assert_parse_error(name: &str, format: Format, line: usize, reason: &str) {
    match read(name, format, false) {
        Err(Error::Parse {
            path,
            line: l,
            message,
        }) => {
            assert!(path.ends_with(name), "path {}", path.display());
            assert_eq!(l, line, "{name}: {message}");
            assert!(message.contains(reason), "{name}: {message}");
        }
        other => panic!("{name}: expected a parse error at line {line}, got {other:?}"),
    }
}

fn counts(pairs: &[(&str, usize)]) -> BTreeMap<String, usize> {
    pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect()
}

/// Values parsed from decimal text are compared to 1e-12 (the parse is exact to rounding);
/// values from sexagesimal text to 1e-9 deg (three divisions and a sum).
fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn reads_2dfgrs_text() {
    assert_parse_error(
        "2dfgrs_sample.txt",
        Format::TwoDfGrs,
        8,
        "wrong field count",
    );
    let c = read("2dfgrs_sample.txt", Format::TwoDfGrs, true).unwrap();
    assert_eq!(c.galaxies.len(), 3);
    assert_eq!(
        c.report.lines, 8,
        "comment and blank lines are not data lines"
    );
    assert_eq!(
        c.report.excluded,
        counts(&[
            ("no redshift (z_helio <= -9)", 1),
            ("redshift quality below the minimum", 1)
        ])
    );
    assert_eq!(
        c.report.malformed,
        counts(&[
            ("bad sexagesimal", 1),
            ("not a number", 1),
            ("wrong field count", 1)
        ])
    );
    let g = &c.galaxies[0];
    assert_eq!(g.id, "TGS101Z001");
    // RA 00 15 06.78 = 3.77825 deg; Dec -27 13 31.2 = -27.2253333... deg (J2000 columns).
    assert!(close(g.ra, 3.77825, 1e-9) && close(g.dec, -27.225_333_333_333_33, 1e-9));
    assert_eq!((g.mag, g.z, g.tag), (Some(18.42), Some(0.120512), 4));
    assert_eq!(c.band.as_deref(), Some("bJ"));
    // "-00 05 00.0": the minus sign on zero degrees is kept.
    assert!(close(c.galaxies[1].dec, -5.0 / 60.0, 1e-12));
    // Extreme RA 23 59 59.99 stays below 360.
    assert!(close(c.galaxies[2].ra, 359.999_958_333_333_3, 1e-9));
    // A lower quality threshold keeps the quality-2 row.
    let opts = ReadOptions {
        skip_bad: true,
        min_quality: 1,
        ..ReadOptions::default()
    };
    let c2 = catalog::read(&fixture("2dfgrs_sample.txt"), Format::TwoDfGrs, &opts).unwrap();
    assert_eq!(c2.galaxies.len(), 4);
}

#[test]
fn reads_rc3_fixed_width() {
    assert_parse_error("rc3_sample.dat", Format::Rc3, 6, "line too short");
    let c = read("rc3_sample.dat", Format::Rc3, true).unwrap();
    assert_eq!(c.galaxies.len(), 3);
    assert_eq!(
        c.report.excluded,
        counts(&[
            ("no BT magnitude", 1),
            ("no redshift (cz and V21 blank)", 1)
        ])
    );
    assert_eq!(
        c.report.malformed,
        counts(&[
            ("bad sexagesimal", 1),
            ("line too short", 1),
            ("not a number", 1)
        ])
    );
    let c_kms = 299_792.458;
    let g = &c.galaxies[0];
    assert_eq!(g.id, "TEST 0001");
    // 12 30 49.4 -> 187.7058333 deg; +12 23 28 -> 12.3911111 deg; z = 1282 / c.
    assert!(close(g.ra, 187.705_833_333_333_35, 1e-9) && close(g.dec, 12.391_111_111_111_11, 1e-9));
    assert_eq!(g.mag, Some(9.59));
    assert!(close(g.z.unwrap(), 1282.0 / c_kms, 1e-15));
    assert_eq!(g.flags & FLAG_Z_FROM_21CM, 0);
    // No name: the alternative name is the id; V21 used when cz is blank, and flagged.
    let g = &c.galaxies[1];
    assert_eq!(g.id, "ALT 0002");
    assert!(close(g.dec, -0.5, 1e-12));
    assert!(close(g.z.unwrap(), 4512.0 / c_kms, 1e-15));
    assert_ne!(g.flags & FLAG_Z_FROM_21CM, 0);
    // Blank Dec seconds read as 0; cz preferred over V21.
    let g = &c.galaxies[2];
    assert!(close(g.dec, -(89.0 + 59.0 / 60.0), 1e-9));
    assert!(close(g.z.unwrap(), 15000.0 / c_kms, 1e-15));
}

#[test]
fn reads_2mrs_ned() {
    assert_parse_error("2mrs_sample.txt", Format::TwoMrsNed, 6, "wrong field count");
    let c = read("2mrs_sample.txt", Format::TwoMrsNed, true).unwrap();
    assert_eq!(c.galaxies.len(), 4);
    assert_eq!(c.report.excluded, counts(&[("blank redshift", 1)]));
    assert_eq!(
        c.report.malformed,
        counts(&[
            ("Dec out of range", 1),
            ("bad position field", 1),
            ("not a number", 1),
            ("wrong field count", 1)
        ])
    );
    assert_eq!(c.report.rejected(), 5);
    let g = &c.galaxies[0];
    assert_eq!(
        (g.id.as_str(), g.ra, g.dec, g.z),
        ("TEST GAL 1", 10.0, 41.0, Some(0.0015))
    );
    assert!(g.mag.is_none() && g.flux.is_none());
    // D = c z / H0 with H0 = 62.3: |pos| = 299792.458 * 0.0015 / 62.3 Mpc, to 1e-9 Mpc.
    let p = g.pos.unwrap();
    let d = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    assert!(close(d, 299_792.458 * 0.0015 / 62.3, 1e-9));
    // Dec = -90 exactly, blueshifted: kept on the sky, no distance, flagged.
    let g = &c.galaxies[1];
    assert!(
        close(g.b, -27.128_251_180_856_22, 1e-9),
        "b of the south celestial pole"
    );
    assert!(g.pos.is_none() && g.flags & FLAG_NO_DISTANCE != 0);
    // RA = 360 wraps to 0; a blank name falls back to the index.
    let g = &c.galaxies[3];
    assert_eq!((g.id.as_str(), g.ra), ("4", 0.0));
}

#[test]
fn reads_zcat_and_randoms() {
    assert_parse_error("zcat_sample.dat", Format::Zcat, 4, "wrong field count");
    let c = read("zcat_sample.dat", Format::Zcat, true).unwrap();
    assert_eq!(c.galaxies.len(), 3);
    assert_eq!(
        c.report.malformed,
        counts(&[
            ("RA out of range", 1),
            ("non-finite number", 1),
            ("not an integer", 1),
            ("wrong field count", 1)
        ])
    );
    let g = &c.galaxies[1];
    assert_eq!(
        (g.ra, g.dec, g.z, g.weight, g.tag),
        (0.0, 70.0, Some(0.020001), 0.5, 2)
    );
    assert_parse_error(
        "randoms_sample.ijack",
        Format::ZcatRandoms,
        3,
        "wrong field count",
    );
    let r = read("randoms_sample.ijack", Format::ZcatRandoms, true).unwrap();
    assert_eq!(r.galaxies.len(), 2);
    assert_eq!(
        r.report.malformed,
        counts(&[("not an integer", 1), ("wrong field count", 1)])
    );
    assert_eq!((r.galaxies[0].tag, r.galaxies[0].z), (60, None));
}

#[test]
fn reads_csv_with_quotes_blanks_and_crlf() {
    assert_parse_error("catalog_sample.csv", Format::Csv, 6, "wrong field count");
    let c = read("catalog_sample.csv", Format::Csv, true).unwrap();
    assert_eq!(c.galaxies.len(), 3);
    assert_eq!(
        c.report.malformed,
        counts(&[
            ("Dec out of range", 1),
            ("non-finite number", 1),
            ("wrong field count", 1)
        ])
    );
    let g = &c.galaxies[0];
    assert_eq!(g.id, "GAL, one");
    assert_eq!(
        (g.ra, g.dec, g.z, g.mag),
        (10.5, -20.25, Some(0.05), Some(15.65))
    );
    // f = 10^(0.4 (5.33 + 25 - 15.65)) / (4 pi) = 59263.887 L_sun/Mpc^2 (the paper quotes
    // 59253 for bJ = 15.65, 0.02 % lower); 1e-9 relative is float rounding.
    assert!(close(
        g.flux.unwrap(),
        59_263.887_462_861_27,
        59_263.9 * 1e-9
    ));
    // Blank z and mag are unknown, not zero; a blank weight is 1.
    assert_eq!(
        (c.galaxies[1].z, c.galaxies[1].mag, c.galaxies[1].weight),
        (None, None, 2.0)
    );
    assert_eq!(c.galaxies[2].weight, 1.0);
    // A header without ra is refused with the line number.
    let bad = catalog::readers::read_str(
        "name,dec,z\nx,1,0.1\n",
        Path::new("mem.csv"),
        Format::Csv,
        &ReadOptions::default(),
    );
    assert!(matches!(bad, Err(Error::Parse { line: 1, .. })), "{bad:?}");
}

#[test]
fn unknown_format_and_missing_file_are_errors() {
    assert!("votable".parse::<Format>().is_err());
    assert_eq!("2MRS-NED".parse::<Format>().unwrap(), Format::TwoMrsNed);
    let e = catalog::read(
        Path::new("/nonexistent/x.txt"),
        Format::Zcat,
        &ReadOptions::default(),
    );
    assert!(matches!(e, Err(Error::Io { .. })));
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voronet-cat-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn csv_writer_round_trips_exactly() {
    let mut c = read("2mrs_sample.txt", Format::TwoMrsNed, true).unwrap();
    c.set_geometry(c.cosmology, [100.0, -50.0, 25.0], catalog::Axes::Galactic);
    let d = tmpdir("csv");
    let p = d.join("out.csv");
    let extra = vec![("note".to_string(), "round-trip test".to_string())];
    catalog::writers::write_csv(&c, &p, &extra).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains("# h0_km_s_mpc: 62.3") && text.contains("# note: round-trip test"));
    assert!(text.contains("# observer_mpc: 100 -50 25") && text.contains("# axes: galactic"));
    let mut back = catalog::read(&p, Format::Csv, &ReadOptions::default()).unwrap();
    back.set_geometry(c.cosmology, c.observer, c.axes);
    // Shortest round-trip floats: every field comes back bit-identical.
    assert_eq!(back.galaxies.len(), c.galaxies.len());
    for (a, b) in c.galaxies.iter().zip(&back.galaxies) {
        assert_eq!(a.id, b.id);
        assert_eq!((a.ra, a.dec, a.l, a.b, a.z), (b.ra, b.dec, b.l, b.b, b.z));
        assert_eq!(
            (a.pos, a.weight, a.tag, a.flags),
            (b.pos, b.weight, b.tag, b.flags)
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn fits_table_is_read_back_by_cfitsio() {
    let c = read("rc3_sample.dat", Format::Rc3, true).unwrap();
    let d = tmpdir("fits");
    let p = d.join("out.fits");
    let extra = vec![("command".to_string(), "test".to_string())];
    catalog::fits::write_fits(&c, &p, &extra).unwrap();
    let len = std::fs::metadata(&p).unwrap().len();
    assert_eq!(len % 2880, 0, "FITS files are whole 2880-byte blocks");
    let mut f = fitsio::FitsFile::open(&p).unwrap();
    let hdu = f.hdu("CATALOG").unwrap();
    let n: i64 = hdu.read_key(&mut f, "NAXIS2").unwrap();
    assert_eq!(n, 3);
    let h0: f64 = hdu.read_key(&mut f, "H0").unwrap();
    assert_eq!(h0, 62.3);
    let band: String = hdu.read_key(&mut f, "BAND").unwrap();
    assert_eq!(band, "BT");
    let ids: Vec<String> = hdu.read_col(&mut f, "ID").unwrap();
    assert_eq!(ids, vec!["TEST 0001", "ALT 0002", "TEST 0003"]);
    let ra: Vec<f64> = hdu.read_col(&mut f, "RA").unwrap();
    let z: Vec<f64> = hdu.read_col(&mut f, "Z").unwrap();
    let mag: Vec<f64> = hdu.read_col(&mut f, "MAG").unwrap();
    let flags: Vec<i32> = hdu.read_col(&mut f, "FLAGS").unwrap();
    for (i, g) in c.galaxies.iter().enumerate() {
        // Big-endian IEEE doubles: bit-identical after the round trip.
        assert_eq!(ra[i], g.ra);
        assert_eq!(Some(z[i]), g.z);
        assert_eq!(Some(mag[i]), g.mag);
        assert_eq!(flags[i] as u32, g.flags);
    }
    let xs: Vec<f64> = hdu.read_col(&mut f, "X_MPC").unwrap();
    assert_eq!(xs[0], c.galaxies[0].pos.unwrap()[0]);
    drop(f);
    // An empty catalog is still a valid FITS file with a zero-row table.
    let mut empty = c.clone();
    empty.galaxies.clear();
    let p2 = d.join("empty.fits");
    catalog::fits::write_fits(&empty, &p2, &[]).unwrap();
    let mut f = fitsio::FitsFile::open(&p2).unwrap();
    let hdu = f.hdu(1).unwrap();
    let n: i64 = hdu.read_key(&mut f, "NAXIS2").unwrap();
    assert_eq!(n, 0);
    drop(f);
    std::fs::remove_dir_all(&d).unwrap();
}
