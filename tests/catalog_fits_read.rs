//! The FITS binary-table reader (`voronet::catalog::fits`): exact round trip of our own
//! writer's tables, tables written by cfitsio (the `fitsio` dev-dependency: other column types,
//! order and case, TSCAL/TZERO/TNULL, images before the table) compared value by value with
//! cfitsio's own reading, the error cases, and `voronet correlate`/`paircount` giving the same
//! bins on FITS input as on the same catalog in CSV or text.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use voronet::Error;
use voronet::catalog::fits::Header;
use voronet::catalog::fits::{Kind, Table, read_points};
use voronet::catalog::{
    self, Axes, Catalog, Cosmology, FLAG_NO_DISTANCE, FLAG_Z_FROM_21CM, Format, ReadOptions,
};

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voronet-fitsin-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Writes `FILE.gz` beside `file`, gzip-compressed.
fn gzip(file: &Path) -> PathBuf {
    let gz = PathBuf::from(format!("{}.gz", file.display()));
    let mut enc = flate2::write::GzEncoder::new(
        std::fs::File::create(&gz).unwrap(),
        flate2::Compression::fast(),
    );
    enc.write_all(&std::fs::read(file).unwrap()).unwrap();
    enc.finish().unwrap();
    gz
}

/// Reads with Format::Fits and returns the error text (panics if the read succeeds).
fn fits_error(path: &Path) -> String {
    match catalog::read(path, Format::Fits, &ReadOptions::default()) {
        Err(e) => e.to_string(),
        Ok(c) => panic!(
            "{}: expected an error, read {} rows",
            path.display(),
            c.galaxies.len()
        ),
    }
}

/// Every field of a galaxy as bits, so that -0.0, NaN and the last ulp all count.
type GalaxyBits = (
    String,
    [u64; 4],
    Option<u64>,
    Option<u64>,
    Option<u64>,
    Option<[u64; 3]>,
    u64,
    i64,
    u32,
);

fn bits(g: &catalog::Galaxy) -> GalaxyBits {
    (
        g.id.clone(),
        [g.ra, g.dec, g.l, g.b].map(f64::to_bits),
        g.z.map(f64::to_bits),
        g.mag.map(f64::to_bits),
        g.flux.map(f64::to_bits),
        g.pos.map(|p| p.map(f64::to_bits)),
        g.weight.to_bits(),
        g.tag,
        g.flags,
    )
}

/// 300 galaxies covering the sky and the writer's special cases: unknown z and magnitude
/// (NaN in the file), blueshifts (no position), -0.0 magnitudes, RA 0 and the poles, large
/// and negative tags, the 21-cm flag; non-default H0, M_sun, observer, galactic axes, band.
fn sample_catalog() -> Catalog {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(42);
    let mut c = Catalog::new("round-trip sample", "csv");
    c.cosmology = Cosmology::with_h0(70.0).unwrap();
    c.m_sun = 5.48;
    c.band = Some("bJ".into());
    c.observer = [100.0, -50.0, 25.5];
    c.axes = Axes::Galactic;
    for i in 0..300usize {
        let ra = match i {
            0 => 0.0,
            1 => 359.99999999999994,
            _ => rng.random_range(0.0..360.0),
        };
        let dec = match i {
            2 => 90.0,
            3 => -90.0,
            _ => rng.random_range(-1.0f64..1.0).asin().to_degrees(),
        };
        let z = match i % 17 {
            0 => None,
            5 => Some(-0.001),
            _ => Some(rng.random_range(0.0001..0.3)),
        };
        let mag = match i % 7 {
            0 => None,
            3 => Some(-0.0),
            _ => Some(rng.random_range(10.0..22.0)),
        };
        let id = if i == 4 {
            String::new()
        } else {
            format!("G{i:04} it's #{}", i * 7919)
        };
        let mut g = c.make_galaxy(id, ra, dec, z, mag);
        g.weight = rng.random_range(0.1..3.0);
        g.tag = (i as i64 - 150) * 61_000_000_000_007;
        if i % 5 == 0 {
            g.flags |= FLAG_Z_FROM_21CM;
        }
        c.galaxies.push(g);
    }
    c
}

#[test]
fn own_writer_round_trips_bit_for_bit() {
    let c = sample_catalog();
    let d = tmpdir("roundtrip");
    let p = d.join("cat.fits");
    catalog::fits::write_fits(&c, &p, &[("command".into(), "test".into())]).unwrap();
    let opts = ReadOptions {
        cosmology: c.cosmology,
        m_sun: c.m_sun,
        ..ReadOptions::default()
    };
    // Gzip-compressed copy (the reader gunzips in memory), and the writer's own `.fits.gz`
    // (chosen by the name), which must gunzip to the very same bytes.
    let gz = gzip(&p);
    let own_gz = d.join("own.fits.gz");
    catalog::writers::write_by_extension(&c, &own_gz, &[("command".into(), "test".into())])
        .unwrap();
    let mut plain = Vec::new();
    std::io::Read::read_to_end(
        &mut flate2::read::GzDecoder::new(std::fs::File::open(&own_gz).unwrap()),
        &mut plain,
    )
    .unwrap();
    assert_eq!(
        plain,
        std::fs::read(&p).unwrap(),
        "own .fits.gz gunzips to the .fits bytes"
    );
    for path in [&p, &gz, &own_gz] {
        let back = catalog::read(path, Format::Fits, &opts).unwrap();
        assert_eq!(back.format, "fits");
        assert_eq!(back.band.as_deref(), Some("bJ"));
        assert_eq!(back.observer, c.observer);
        assert_eq!(back.axes, Axes::Galactic);
        assert_eq!((back.report.lines, back.report.rows), (300, 300));
        assert_eq!(back.report.rejected(), 0);
        assert_eq!(back.galaxies.len(), c.galaxies.len());
        for (a, b) in c.galaxies.iter().zip(&back.galaxies) {
            assert_eq!(bits(a), bits(b), "galaxy {:?}", a.id);
        }
    }
    // The sample really exercises the special cases.
    let no_dist = c
        .galaxies
        .iter()
        .filter(|g| g.flags & FLAG_NO_DISTANCE != 0);
    assert_eq!(no_dist.count(), 18);
    assert_eq!(c.galaxies.iter().filter(|g| g.z.is_none()).count(), 18);
    // The table API sees the writer's layout: 14 columns, ID width = longest ID.
    let t = Table::open(&p).unwrap();
    assert_eq!(
        (t.hdu, t.extname.as_deref(), t.rows),
        (1, Some("CATALOG"), 300)
    );
    assert_eq!(t.names()[..3], ["ID", "RA", "DEC"]);
    assert_eq!(t.keywords.real("H0"), Some(70.0));
    let id = t.column(&["id"]).unwrap();
    let longest = c.galaxies.iter().map(|g| g.id.len()).max().unwrap();
    assert_eq!(
        (id.kind, id.repeat, id.width),
        (Kind::Char, longest, longest)
    );
    // Cartesian points of the same file: X_MPC etc., rows without a distance refused by row.
    let err = read_points(&p).unwrap_err().to_string();
    assert!(err.contains("HDU 1 `CATALOG`: row 1: X_MPC = NaN"), "{err}");
    let mut with_pos = c.clone();
    with_pos.galaxies.retain(|g| g.pos.is_some());
    let p2 = d.join("pos.fits");
    catalog::fits::write_fits(&with_pos, &p2, &[]).unwrap();
    let (pts, w) = read_points(&p2).unwrap();
    assert_eq!(pts.len(), 264);
    for (g, (q, w)) in with_pos.galaxies.iter().zip(pts.iter().zip(w.unwrap())) {
        assert_eq!(g.pos.unwrap().map(f64::to_bits), q.map(f64::to_bits));
        assert_eq!(g.weight.to_bits(), w.to_bits());
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// cfitsio calls the fitsio crate does not wrap: logical and bit columns.
fn write_logicals(f: &mut fitsio::FitsFile, col: i32, v: &[u8]) {
    let mut status = 0;
    let mut v: Vec<i8> = v.iter().map(|&b| b as i8).collect();
    unsafe {
        fitsio::sys::ffpcll(
            f.as_raw(),
            col,
            1,
            1,
            v.len() as i64,
            v.as_mut_ptr(),
            &mut status,
        );
    }
    assert_eq!(status, 0, "ffpcll");
}

fn write_bits(f: &mut fitsio::FitsFile, col: i32, row: i64, bits: &[u8]) {
    let mut status = 0;
    let mut v: Vec<i8> = bits.iter().map(|&b| b as i8).collect();
    unsafe {
        fitsio::sys::ffpclx(
            f.as_raw(),
            col,
            row,
            1,
            v.len() as _,
            v.as_mut_ptr(),
            &mut status,
        );
    }
    assert_eq!(status, 0, "ffpclx");
}

#[test]
fn reads_a_table_written_by_cfitsio() {
    use fitsio::images::{ImageDescription, ImageType};
    use fitsio::tables::{ColumnDataType, ColumnDescription};
    let d = tmpdir("cfitsio");
    let p = d.join("cf.fits");
    let n = 6;
    let names = ["alpha", "beta", "gamma", "delta", "epsilon", "zeta"];
    let ra: [f64; 6] = [0.0, 10.5, 123.456789012345, 200.25, 359.875, 45.0];
    let dec: [f32; 6] = [-89.5, -30.125, 0.0, 12.345678, 60.0, 89.999];
    let zraw: [i32; 6] = [0, 1000, -20000, 123456, 2, 45678];
    let magraw: [i16; 6] = [0, 250, -32768, -1000, 1500, 20000];
    let wraw: [u8; 6] = [4, 2, 6, 1, 255, 3];
    let tags: [u32; 6] = [
        0,
        1,
        2_147_483_647,
        2_147_483_648,
        4_000_000_000,
        4_294_967_295,
    ];
    {
        // Primary: a 7 x 10 16-bit image; then an image extension; then a table without RA.
        let prim = ImageDescription {
            data_type: ImageType::Short,
            dimensions: &[10, 7],
        };
        let mut f = fitsio::FitsFile::create(&p)
            .with_custom_primary(&prim)
            .open()
            .unwrap();
        let ph = f.primary_hdu().unwrap();
        ph.write_image(&mut f, &(0..70).map(|i| i as i16).collect::<Vec<_>>())
            .unwrap();
        let img = ImageDescription {
            data_type: ImageType::Float,
            dimensions: &[5, 33],
        };
        let ih = f.create_image("SKY_IMAGE", &img).unwrap();
        ih.write_image(&mut f, &vec![1.5f32; 165]).unwrap();
        let other = [ColumnDescription::new("A")
            .with_type(ColumnDataType::Int)
            .create()
            .unwrap()];
        let oh = f.create_table("OTHER", &other).unwrap();
        oh.write_col(&mut f, "A", &[1i32, 2, 3]).unwrap();
        // The galaxies: mixed case, other order, other types, a vector, logicals, bits.
        let col = |name: &str, t: ColumnDataType| {
            ColumnDescription::new(name).with_type(t).create().unwrap()
        };
        let cols = [
            col("Tag", ColumnDataType::UnsignedLong),
            col("dec", ColumnDataType::Float),
            ColumnDescription::new("NAME")
                .with_type(ColumnDataType::String)
                .that_repeats(12)
                .create()
                .unwrap(),
            col("good", ColumnDataType::Logical),
            col("Ra", ColumnDataType::Double),
            ColumnDescription::new("bits")
                .with_type(ColumnDataType::Bit)
                .that_repeats(12)
                .create()
                .unwrap(),
            col("Mag", ColumnDataType::Short),
            col("REDSHIFT", ColumnDataType::Int),
            ColumnDescription::new("vec")
                .with_type(ColumnDataType::Double)
                .that_repeats(3)
                .create()
                .unwrap(),
            col("W", ColumnDataType::Byte),
        ];
        let th = f.create_table("galaxies", &cols).unwrap();
        th.write_col(&mut f, "Tag", &tags).unwrap();
        th.write_col(&mut f, "dec", &dec).unwrap();
        let ids: Vec<String> = names.iter().map(|s| s.to_string()).collect();
        th.write_col(&mut f, "NAME", &ids).unwrap();
        th.write_col(&mut f, "Ra", &ra).unwrap();
        th.write_col(&mut f, "Mag", &magraw).unwrap();
        th.write_col(&mut f, "REDSHIFT", &zraw).unwrap();
        th.write_col(
            &mut f,
            "vec",
            &(0..3 * n).map(|i| i as f64).collect::<Vec<_>>(),
        )
        .unwrap();
        th.write_col(&mut f, "W", &wraw).unwrap();
        write_logicals(&mut f, 4, &[1, 0, 1, 1, 0, 1]);
        write_bits(&mut f, 6, 2, &[1, 0, 1, 0, 0, 0, 0, 0, 0, 0, 1, 1]);
        // Scaling keywords after the raw values, so cfitsio stores the integers as given.
        th.write_key(&mut f, "TZERO8", 0.05).unwrap();
        th.write_key(&mut f, "TSCAL8", 1e-6).unwrap();
        th.write_key(&mut f, "TZERO7", 15.0).unwrap();
        th.write_key(&mut f, "TSCAL7", 0.001).unwrap();
        th.write_key(&mut f, "TNULL7", -32768i64).unwrap();
        th.write_key(&mut f, "TSCAL10", 0.25).unwrap();
    }
    // cfitsio itself is the reference for the physical values.
    let mut f = fitsio::FitsFile::open(&p).unwrap();
    let h = f.hdu("galaxies").unwrap();
    let cf = |f: &mut fitsio::FitsFile, c: &str| -> Vec<f64> { h.read_col(f, c).unwrap() };
    let (cf_ra, cf_dec, cf_z, cf_mag, cf_w) = (
        cf(&mut f, "Ra"),
        cf(&mut f, "dec"),
        cf(&mut f, "REDSHIFT"),
        cf(&mut f, "Mag"),
        cf(&mut f, "W"),
    );
    let cf_tag: Vec<u32> = h.read_col(&mut f, "Tag").unwrap();
    drop(f);
    assert_eq!(
        cf_tag, tags,
        "cfitsio stores unsigned 32-bit as J with TZERO = 2^31"
    );

    // The first binary table is OTHER, which has no RA.
    let err = fits_error(&p);
    assert!(
        err.contains("HDU 2 `OTHER`: no column `ra` (or ra_deg, raj2000); the table has: A"),
        "{err}"
    );
    // By EXTNAME (any case) or by number.
    let opts = ReadOptions::default();
    let spec = PathBuf::from(format!("{}[GALAXIES]", p.display()));
    let cat = catalog::read(&spec, Format::Fits, &opts).unwrap();
    let by_number = PathBuf::from(format!("{}[3]", p.display()));
    let cat4 = catalog::read(&by_number, Format::Fits, &opts).unwrap();
    assert_eq!(cat.galaxies, cat4.galaxies);
    assert_eq!(cat.galaxies.len(), n);
    for (i, g) in cat.galaxies.iter().enumerate() {
        assert_eq!(g.id, names[i]);
        assert_eq!(g.ra.to_bits(), ra[i].to_bits());
        assert_eq!(g.dec.to_bits(), (dec[i] as f64).to_bits());
        assert_eq!(g.ra.to_bits(), cf_ra[i].to_bits());
        assert_eq!(g.dec.to_bits(), cf_dec[i].to_bits());
        // Scaled columns: our value = cfitsio's, bit for bit (the same formula).
        let z = 0.05 + 1e-6 * zraw[i] as f64;
        assert_eq!(g.z.unwrap().to_bits(), z.to_bits());
        assert_eq!(g.z.unwrap().to_bits(), cf_z[i].to_bits());
        assert_eq!(g.weight.to_bits(), cf_w[i].to_bits());
        assert_eq!(g.weight, wraw[i] as f64 / 4.0);
        assert_eq!(g.tag, tags[i] as i64);
        if i == 2 {
            assert_eq!(g.mag, None, "TNULL7 marks row 3 as null");
        } else {
            assert_eq!(g.mag.unwrap().to_bits(), cf_mag[i].to_bits());
            assert_eq!(
                g.mag.unwrap().to_bits(),
                (15.0 + 0.001 * magraw[i] as f64).to_bits()
            );
        }
    }
    // The generic column API on the other types.
    let t = Table::open(&spec).unwrap();
    let good = t.column(&["GOOD"]).unwrap();
    assert_eq!(good.kind, Kind::Logical);
    let g: Vec<Option<i64>> = t.i64s(good).unwrap();
    assert_eq!(g, [1, 0, 1, 1, 0, 1].map(Some));
    let b = t.i64s(t.column(&["bits"]).unwrap()).unwrap();
    assert_eq!(b, [0, 0b1010_0000_0011, 0, 0, 0, 0].map(Some));
    let vec = t.column(&["vec"]).unwrap();
    let err = t.f64s(vec).unwrap_err().to_string();
    assert!(
        err.contains("`vec` (TFORM9 = '3D') has 3 elements per row"),
        "{err}"
    );
    let err = t
        .f64s(t.column(&["name"]).unwrap())
        .unwrap_err()
        .to_string();
    assert!(err.contains("`NAME` (TFORM3 = '12A') is text"), "{err}");
    // An image is not a table; a missing EXTNAME lists the HDUs (fitsio names its primary).
    let img = PathBuf::from(format!("{}[sky_image]", p.display()));
    let err = fits_error(&img);
    assert!(
        err.contains("HDU 1 `SKY_IMAGE` is IMAGE, not a binary table"),
        "{err}"
    );
    let err = fits_error(&PathBuf::from(format!("{}[nope]", p.display())));
    assert!(
        err.contains(
            "no HDU with EXTNAME `nope`; the HDUs are: 0 primary `_PRIMARY`, 1 IMAGE `SKY_IMAGE`, \
             2 BINTABLE `OTHER`, 3 BINTABLE `galaxies`"
        ),
        "{err}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// An empty primary HDU, written by hand with the writer's card builder.
fn primary() -> Vec<u8> {
    let mut p = Header::default();
    p.logical("SIMPLE", true, "");
    p.int("BITPIX", 8, "");
    p.int("NAXIS", 0, "");
    p.logical("EXTEND", true, "");
    p.finish()
}

/// A BINTABLE extension `name` with the given (TTYPE, TFORM) columns, `data` (rows of
/// `naxis1` bytes), a `heap` after them (PCOUNT) and `extra` (keyword, value) cards.
fn bintable(
    name: &str,
    cols: &[(&str, &str)],
    naxis1: usize,
    data: &[u8],
    heap: &[u8],
    extra: &[(&str, &str)],
) -> Vec<u8> {
    let mut h = Header::default();
    h.string("XTENSION", "BINTABLE", "");
    h.int("BITPIX", 8, "");
    h.int("NAXIS", 2, "");
    h.int("NAXIS1", naxis1 as i64, "");
    h.int("NAXIS2", (data.len() / naxis1.max(1)) as i64, "");
    h.int("PCOUNT", heap.len() as i64, "");
    h.int("GCOUNT", 1, "");
    h.int("TFIELDS", cols.len() as i64, "");
    for (i, (name, form)) in cols.iter().enumerate() {
        h.string(&format!("TTYPE{}", i + 1), name, "");
        h.string(&format!("TFORM{}", i + 1), form, "");
    }
    h.string("EXTNAME", name, "");
    for (k, v) in extra {
        h.value(k, v, "");
    }
    let mut out = h.finish();
    out.extend_from_slice(data);
    out.extend_from_slice(heap);
    out.resize(out.len().div_ceil(2880) * 2880, 0);
    out
}

/// A file with one hand-written table `T` after an empty primary.
fn hand_fits(cols: &[(&str, &str)], naxis1: usize, data: &[u8], extra: &[(&str, &str)]) -> Vec<u8> {
    let mut out = primary();
    out.extend(bintable("T", cols, naxis1, data, &[], extra));
    out
}

fn doubles(rows: &[&[f64]]) -> Vec<u8> {
    rows.iter()
        .flat_map(|r| r.iter().flat_map(|v| v.to_be_bytes()))
        .collect()
}

#[test]
fn bad_files_fail_with_path_hdu_column_and_row() {
    let d = tmpdir("errors");
    let write = |name: &str, bytes: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let radecz = [("RA", "D"), ("DEC", "D"), ("Z", "D")];
    let good = doubles(&[&[10.0, 20.0, 0.1], &[30.0, -40.0, 0.2]]);
    let ok = hand_fits(&radecz, 24, &good, &[]);
    let p = write("ok.fits", &ok);
    let cat = catalog::read(&p, Format::Fits, &ReadOptions::default()).unwrap();
    assert_eq!(cat.galaxies.len(), 2);
    assert_eq!(
        cat.galaxies[1].id, "2",
        "without an ID column the row number is the id"
    );
    assert_eq!((cat.galaxies[1].ra, cat.galaxies[1].z), (30.0, Some(0.2)));

    // Truncated data, truncated header, missing END, not FITS at all.
    let e = fits_error(&write("trunc.fits", &ok[..2880 * 2 + 30]));
    assert!(
        e.contains(
            "trunc.fits: HDU 1: truncated: the data need 48 bytes from byte 5760, the file has 5790"
        ),
        "{e}"
    );
    let e = fits_error(&write("trunc_h.fits", &ok[..2880 + 800]));
    assert!(
        e.contains("trunc_h.fits: HDU 1: no END card before the end of the file (byte 3680)"),
        "{e}"
    );
    let mut no_end = ok.clone();
    let end = (2880..2880 * 2)
        .step_by(80)
        .find(|&i| &no_end[i..i + 8] == b"END     ")
        .unwrap();
    no_end[end..end + 3].copy_from_slice(b"   ");
    let e = fits_error(&write("noend.fits", &no_end));
    assert!(e.contains("noend.fits: HDU 1: no END card"), "{e}");
    let e = fits_error(&fixture("fixtures/catalog/sky_sample.csv"));
    assert!(
        e.contains("sky_sample.csv: HDU 0: not a FITS file: the first card is"),
        "{e}"
    );

    // A missing required column is named, with the columns the table has.
    let e = fits_error(&write(
        "nodec.fits",
        &hand_fits(&[radecz[0], radecz[2]], 16, &doubles(&[&[1.0, 0.1]]), &[]),
    ));
    assert!(
        e.contains(
            "nodec.fits: HDU 1 `T`: no column `dec` (or dec_deg, dej2000, de); the table has: RA, Z"
        ),
        "{e}"
    );
    // Without a redshift column the catalog is angular (as a CSV without `z`): z unknown.
    let angular = write(
        "noz.fits",
        &hand_fits(
            &radecz[..2],
            16,
            &doubles(&[&[1.0, 2.0], &[3.0, -4.0]]),
            &[],
        ),
    );
    let c = catalog::read(&angular, Format::Fits, &ReadOptions::default()).unwrap();
    assert_eq!(c.galaxies.len(), 2);
    assert!(c.galaxies.iter().all(|g| g.z.is_none()));
    assert_eq!((c.galaxies[1].ra, c.galaxies[1].dec), (3.0, -4.0));
    // Cartesian-only tables point to `--format xyz` for correlate.
    let xyz = [("X", "E"), ("Y", "E"), ("Z", "E")];
    let e = fits_error(&write("xyz.fits", &hand_fits(&xyz, 12, &[0; 12], &[])));
    assert!(e.contains("no RA/DEC columns, only Cartesian ones"), "{e}");

    // Beside X and Y, `Z` is Cartesian, never taken for the redshift.
    let both = [
        ("RA", "D"),
        ("DEC", "D"),
        ("X", "D"),
        ("Y", "D"),
        ("Z", "D"),
    ];
    let row = doubles(&[&[1.0, 2.0, 3.0, 4.0, 5.0]]);
    let e = fits_error(&write("both.fits", &hand_fits(&both, 40, &row, &[])));
    assert!(
        e.contains("no column `redshift`, and `Z` is the Cartesian z beside X and Y"),
        "{e}"
    );
    let mut with_z = both.to_vec();
    with_z.push(("REDSHIFT", "D"));
    let row = doubles(&[&[1.0, 2.0, 3.0, 4.0, 5.0, 0.04]]);
    let p = write("both_z.fits", &hand_fits(&with_z, 48, &row, &[]));
    let c = catalog::read(&p, Format::Fits, &ReadOptions::default()).unwrap();
    assert_eq!(c.galaxies[0].z, Some(0.04));

    // Wrong types: text, variable-length arrays, a TFORM the standard does not have, and
    // TFORMs that disagree with NAXIS1.
    let e = fits_error(&write(
        "text.fits",
        &hand_fits(
            &[("RA", "8A"), ("DEC", "D"), ("Z", "D")],
            24,
            &[b' '; 24],
            &[],
        ),
    ));
    assert!(
        e.contains("column 1 `RA` (TFORM1 = '8A') is text, not a number"),
        "{e}"
    );
    let e = fits_error(&write(
        "varlen.fits",
        &hand_fits(
            &[("RA", "D"), ("DEC", "1PD(3)"), ("Z", "D")],
            24,
            &[0; 24],
            &[],
        ),
    ));
    assert!(
        e.contains("column 2 `DEC` (TFORM2 = '1PD(3)') is a variable-length array"),
        "{e}"
    );
    let e = fits_error(&write(
        "badform.fits",
        &hand_fits(&[("RA", "D"), ("DEC", "D"), ("Z", "3Y")], 24, &[0; 24], &[]),
    ));
    assert!(e.contains("TFORM3 = '3Y': unknown type"), "{e}");
    let e = fits_error(&write(
        "naxis1.fits",
        &hand_fits(&radecz, 25, &[0; 25], &[]),
    ));
    assert!(
        e.contains("the TFORMs make rows of 24 bytes, NAXIS1 = 25"),
        "{e}"
    );

    // NaN coordinates: an error naming the row and the column; counted under skip_bad.
    let nan = doubles(&[&[10.0, 20.0, 0.1], &[f64::NAN, 5.0, 0.2], &[1.0, 91.0, 0.3]]);
    let p = write("nan.fits", &hand_fits(&radecz, 24, &nan, &[]));
    let e = fits_error(&p);
    assert!(
        e.contains("nan.fits: HDU 1 `T`: row 2: non-finite number: column `RA` = NaN (format fits; use --skip-bad"),
        "{e}"
    );
    assert!(matches!(
        catalog::read(&p, Format::Fits, &ReadOptions::default()),
        Err(Error::Input(_))
    ));
    let skip = ReadOptions {
        skip_bad: true,
        ..ReadOptions::default()
    };
    let c = catalog::read(&p, Format::Fits, &skip).unwrap();
    assert_eq!((c.report.lines, c.report.rows), (3, 1));
    assert_eq!(c.report.malformed["non-finite number"], 1);
    assert_eq!(c.report.malformed["Dec out of range"], 1);
    let xyzd = [("X", "D"), ("Y", "D"), ("Z", "D")];
    let e = read_points(&write("nanxyz.fits", &hand_fits(&xyzd, 24, &nan, &[])))
        .unwrap_err()
        .to_string();
    assert!(e.contains("nanxyz.fits: HDU 1 `T`: row 2: X = NaN"), "{e}");
    // Header keywords with a bad value.
    let e = fits_error(&write(
        "axes.fits",
        &hand_fits(&radecz, 24, &good, &[("AXES", "'sideways'")]),
    ));
    assert!(
        e.contains("AXES = 'sideways': expected equatorial or galactic"),
        "{e}"
    );

    // A table with a heap (a variable-length column) before the one asked for: its data
    // are skipped by NAXIS1 x NAXIS2 + PCOUNT; the heap is never read.
    let mut row = 10.0f64.to_be_bytes().to_vec();
    row.extend([2i32, 0].iter().flat_map(|v| v.to_be_bytes())); // 2 elements at heap offset 0
    let heap: Vec<u8> = [1.5f32, 2.5].iter().flat_map(|v| v.to_be_bytes()).collect();
    let mut two = primary();
    two.extend(bintable(
        "VAR",
        &[("RA", "D"), ("V", "1PE(2)")],
        16,
        &row,
        &heap,
        &[],
    ));
    two.extend(bintable("SKY", &radecz, 24, &good, &[], &[]));
    let p = write("heap.fits", &two);
    let t = Table::open(&p).unwrap();
    assert_eq!((t.hdu, t.extname.as_deref()), (1, Some("VAR")));
    assert_eq!(t.f64s(t.column(&["ra"]).unwrap()).unwrap(), [10.0]);
    assert_eq!(t.column(&["v"]).unwrap().kind, Kind::VarP);
    let sky = PathBuf::from(format!("{}[sky]", p.display()));
    let c = catalog::read(&sky, Format::Fits, &ReadOptions::default()).unwrap();
    assert_eq!(
        c.galaxies.iter().map(|g| g.dec).collect::<Vec<_>>(),
        [20.0, -40.0]
    );

    // Unknown (NaN) redshift in a sky table: kept without a position, like a blank CSV z.
    let p = write(
        "noz_row.fits",
        &hand_fits(&radecz, 24, &doubles(&[&[10.0, 20.0, f64::NAN]]), &[]),
    );
    let c = catalog::read(&p, Format::Fits, &ReadOptions::default()).unwrap();
    assert_eq!((c.galaxies[0].z, c.galaxies[0].pos), (None, None));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Runs the program, which must succeed; returns its standard output.
fn run_ok(args: &[&str]) -> Vec<u8> {
    let out = Command::new(env!("CARGO_BIN_EXE_voronet"))
        .args(args)
        .output()
        .expect("voronet runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// The `--json` output of a successful run.
fn voronet(args: &[&str]) -> serde_json::Value {
    serde_json::from_slice(&run_ok(args)).unwrap()
}

#[test]
fn correlate_and_paircount_on_fits_equal_csv_and_text() {
    let d = tmpdir("cli");
    let csv = fixture("fixtures/catalog/sky_sample.csv");
    let csv = csv.to_str().unwrap();
    let fits = d.join("sky.fits");
    let fits = fits.to_str().unwrap();
    run_ok(&["catalog", "convert", csv, "--format", "csv", "--out", fits]);
    let gz = gzip(Path::new(fits));
    let gz = gz.to_str().unwrap();

    // Randoms as files: directions only, in CSV and FITS.
    let mut r = Catalog::new("randoms", "csv");
    {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let (s0, s1) = (-10f64.to_radians().sin(), 10f64.to_radians().sin());
        for i in 0..3000 {
            let ra = rng.random_range(150.0..200.0);
            let dec = rng.random_range(s0..s1).asin().to_degrees();
            r.galaxies
                .push(r.make_galaxy(i.to_string(), ra, dec, None, None));
        }
    }
    let (rcsv, rfits) = (d.join("r.csv"), d.join("r.fits"));
    catalog::writers::write_csv(&r, &rcsv, &[]).unwrap();
    catalog::fits::write_fits(&r, &rfits, &[]).unwrap();
    let (rcsv, rfits) = (rcsv.to_str().unwrap(), rfits.to_str().unwrap());

    let common = ["--rmin", "1", "--rmax", "40", "--bins", "8", "--json"];
    let run = |data: &str, fmt: &str, randoms: &str| {
        let mut a = vec!["correlate", data, "--format", fmt, "--randoms", randoms];
        a.extend(common);
        voronet(&a)
    };
    let a = run(csv, "csv", "3000");
    let dd: f64 = a["bins"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["dd"].as_f64().unwrap())
        .sum();
    assert!(
        dd > 1000.0,
        "the sample has pairs below 40 Mpc/h: dd = {dd}"
    );
    assert_eq!(a["parameters"]["galaxies"], 600);
    for (data, fmt) in [(fits, "fits"), (gz, "fits"), (fits, "csv")] {
        // `--format csv` with a .fits name: the name decides (FITS).
        let b = run(data, fmt, "3000");
        assert_eq!(a["bins"], b["bins"], "{data} --format {fmt}");
    }
    let a = run(csv, "csv", rcsv);
    // (The data as `--data FILE`, the spelling, here.)
    let mut args = vec![
        "correlate",
        "--data",
        fits,
        "--format",
        "fits",
        "--randoms",
        rfits,
    ];
    args.extend(common);
    let b = voronet(&args);
    assert_eq!(a["bins"], b["bins"], "randoms from files");
    assert!(a["bins"][0]["dr"].as_f64().unwrap() > 0.0);

    // Points: the fixtures' text files against the same values in FITS X, Y, Z columns.
    let pts_fits = |name: &str| {
        let text = std::fs::read_to_string(fixture(&format!("fixtures/{name}.txt"))).unwrap();
        let pts = voronet::seeds::parse_points(&text, Path::new(name)).unwrap();
        let data: Vec<u8> = pts
            .iter()
            .flat_map(|p| p.iter().flat_map(|v| v.to_be_bytes()))
            .collect();
        let p = d.join(format!("{name}.fits"));
        std::fs::write(
            &p,
            hand_fits(&[("x", "D"), ("y", "D"), ("z", "D")], 24, &data, &[]),
        )
        .unwrap();
        p.to_str().unwrap().to_string()
    };
    let (fa, fb) = (pts_fits("points_a"), pts_fits("points_b"));
    let ta = fixture("fixtures/points_a.txt");
    let tb = fixture("fixtures/points_b.txt");
    let (ta, tb) = (ta.to_str().unwrap(), tb.to_str().unwrap());
    let pc = |x: &str, y: &str| {
        voronet(&[
            "paircount",
            "--data",
            x,
            "--randoms",
            y,
            "--rmin",
            "0",
            "--rmax",
            "20",
            "--nbins",
            "10",
            "--periodic",
            "100",
            "--json",
        ])
    };
    let (a, b) = (pc(ta, tb), pc(&fa, &fb));
    assert_eq!(a["bins"], b["bins"], "paircount");
    assert_eq!(b["data_points"], 500);
    let xi = |x: &str, y: &str| {
        voronet(&[
            "correlate",
            x,
            "--randoms",
            y,
            "--rmin",
            "1",
            "--rmax",
            "30",
            "--bins",
            "6",
            "--json",
        ])
    };
    assert_eq!(xi(ta, tb)["bins"], xi(&fa, &fb)["bins"], "correlate xyz");
    std::fs::remove_dir_all(&d).unwrap();
}
