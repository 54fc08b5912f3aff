//! Readers for the survey formats: 2dFGRS text, RC3 (VizieR VII/155 fixed width), 2MRS-NED
//! ('|' separated), the SDSS-like zcat and its randoms, plain CSV, and FITS binary tables
//! (decoded by [`super::fits`], mapped to rows here).
//!
//! A malformed line is an error naming file and line, unless `skip_bad` is set: then it is
//! counted by reason in [`ReadReport::malformed`]. Rows that are well formed but lack what the
//! catalog needs (a blank redshift, a low-quality 2dFGRS redshift, an RC3 galaxy without BT) are
//! never errors: they are counted in [`ReadReport::excluded`]. Nothing is dropped silently.

use super::{Catalog, FLAG_Z_FROM_21CM, ReadReport, coords};
use crate::error::{Error, Result};
use std::path::Path;

/// The input formats of `voronet catalog ... --format F`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// 2dFGRS final-release text catalogue, one source per line, whitespace separated.
    TwoDfGrs,
    /// RC3, VizieR VII/155 `rc3.dat` fixed-width records.
    Rc3,
    /// 2MRS galaxies with NED redshifts, '|' separated (`allgalaxies_indexed.txt`).
    TwoMrsNed,
    /// SDSS main-sample-like `zcat.dat`: `ra dec z weight isurvey`.
    Zcat,
    /// Its random catalogue: `ra dec jackknife_index`.
    ZcatRandoms,
    /// CSV with a header row naming columns (`ra`, `dec` required; `z`, `mag`, ... optional).
    Csv,
    /// FITS binary table with columns RA, DEC, Z (required) and ID, MAG, WEIGHT, TAG, FLAGS.
    Fits,
}

impl Format {
    /// All formats with their command-line names.
    pub const ALL: [(&'static str, Format); 7] = [
        ("2dfgrs", Format::TwoDfGrs),
        ("rc3", Format::Rc3),
        ("2mrs-ned", Format::TwoMrsNed),
        ("zcat", Format::Zcat),
        ("zcat-randoms", Format::ZcatRandoms),
        ("csv", Format::Csv),
        ("fits", Format::Fits),
    ];

    /// The command-line name of the format.
    pub fn name(self) -> &'static str {
        Format::ALL
            .iter()
            .find(|(_, f)| *f == self)
            .map(|(n, _)| *n)
            .unwrap_or("?")
    }

    /// The band of the magnitudes the format carries, if any.
    pub fn band(self) -> Option<&'static str> {
        match self {
            Format::TwoDfGrs => Some("bJ"),
            Format::Rc3 => Some("BT"),
            Format::Csv => Some("as in the file"),
            _ => None,
        }
    }
}

impl std::str::FromStr for Format {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Format::ALL
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(s))
            .map(|(_, f)| *f)
            .ok_or_else(|| {
                let names: Vec<_> = Format::ALL.iter().map(|(n, _)| *n).collect();
                Error::param("format", s, format!("expected one of {}", names.join(", ")))
            })
    }
}

/// Options of a read.
#[derive(Debug, Clone)]
pub struct ReadOptions {
    /// Count malformed lines by reason instead of failing on the first one.
    pub skip_bad: bool,
    /// Cosmology for distances (H0, c).
    pub cosmology: coords::Cosmology,
    /// Absolute magnitude of the Sun in the catalog's band, for fluxes.
    pub m_sun: f64,
    /// 2dFGRS: minimum redshift quality kept (the survey's "reliable" is >= 3).
    pub min_quality: i64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            skip_bad: false,
            cosmology: coords::Cosmology::default(),
            m_sun: 5.33,
            min_quality: 3,
        }
    }
}

/// Column names (case-insensitive, first match wins) of the CSV and FITS readers.
pub(super) const ID_COLS: &[&str] = &["id", "name"];
pub(super) const RA_COLS: &[&str] = &["ra", "ra_deg", "raj2000"];
pub(super) const DEC_COLS: &[&str] = &["dec", "dec_deg", "dej2000", "de"];
pub(super) const Z_COLS: &[&str] = &["z", "redshift"];
pub(super) const MAG_COLS: &[&str] = &["mag", "magnitude", "m"];
pub(super) const WEIGHT_COLS: &[&str] = &["weight", "w"];
pub(super) const TAG_COLS: &[&str] = &["tag"];
pub(super) const FLAGS_COLS: &[&str] = &["flags"];

/// Why a line is malformed: a short reason (the counting key) and the detail.
#[derive(Debug)]
pub(super) struct Bad {
    pub(super) reason: &'static str,
    pub(super) detail: String,
}

pub(super) fn bad(reason: &'static str, detail: impl Into<String>) -> Bad {
    Bad {
        reason,
        detail: detail.into(),
    }
}

/// A parsed row before it becomes a galaxy.
#[derive(Debug, Default)]
pub(super) struct Row {
    pub(super) id: String,
    pub(super) ra: f64,
    pub(super) dec: f64,
    pub(super) z: Option<f64>,
    pub(super) mag: Option<f64>,
    pub(super) weight: f64,
    pub(super) tag: i64,
    pub(super) flags: u32,
}

pub(super) enum Outcome {
    Keep(Row),
    Exclude(&'static str),
}

/// A number from a field: blank, unparsable and non-finite values are malformed.
fn num(field: &str, name: &str) -> Result<f64, Bad> {
    let t = field.trim();
    if t.is_empty() {
        return Err(bad("blank field", format!("`{name}` is blank")));
    }
    let v: f64 = t
        .parse()
        .map_err(|_| bad("not a number", format!("`{name}` = {t:?} is not a number")))?;
    if !v.is_finite() {
        return Err(bad("non-finite number", format!("`{name}` = {t:?}")));
    }
    Ok(v)
}

/// An optional number: blank is `None`, anything else must parse.
fn opt_num(field: &str, name: &str) -> Result<Option<f64>, Bad> {
    if field.trim().is_empty() {
        Ok(None)
    } else {
        num(field, name).map(Some)
    }
}

fn int(field: &str, name: &str) -> Result<i64, Bad> {
    let t = field.trim();
    t.parse().map_err(|_| {
        bad(
            "not an integer",
            format!("`{name}` = {t:?} is not an integer"),
        )
    })
}

/// Validates a position: RA in [0, 360] (360 wraps to 0), Dec in [-90, 90].
pub(super) fn position(ra: f64, dec: f64) -> Result<(f64, f64), Bad> {
    if !(0.0..=360.0).contains(&ra) {
        return Err(bad(
            "RA out of range",
            format!("RA = {ra} deg not in [0, 360]"),
        ));
    }
    if !(-90.0..=90.0).contains(&dec) {
        return Err(bad(
            "Dec out of range",
            format!("Dec = {dec} deg not in [-90, 90]"),
        ));
    }
    Ok((if ra == 360.0 { 0.0 } else { ra }, dec))
}

/// Validates a redshift: -0.01 <= z <= 20 (local blueshifts allowed, nothing unphysical).
pub(super) fn redshift(z: f64) -> Result<f64, Bad> {
    if !(-0.01..=20.0).contains(&z) {
        return Err(bad(
            "redshift out of range",
            format!("z = {z} not in [-0.01, 20]"),
        ));
    }
    Ok(z)
}

/// Validates an apparent magnitude: -5 <= m <= 40.
pub(super) fn magnitude(m: f64) -> Result<f64, Bad> {
    if !(-5.0..=40.0).contains(&m) {
        return Err(bad(
            "magnitude out of range",
            format!("m = {m} not in [-5, 40]"),
        ));
    }
    Ok(m)
}

/// Reads `path` in `format`.
pub fn read(path: &Path, format: Format, opts: &ReadOptions) -> Result<Catalog> {
    if format == Format::Fits {
        return super::fits::read_catalog(path, opts);
    }
    let bytes = crate::input::read_bytes(path)?;
    let text = String::from_utf8_lossy(&bytes);
    read_str(&text, path, format, opts)
}

/// Reads catalog text (as if from `path`, which only labels errors).
///
/// ```
/// use voronet::{Format, ReadOptions};
/// let text = "ra,dec,z\n10.5,-2.25,0.05\n200.0,45.0,0.1\n";
/// let path = std::path::Path::new("inline.csv");
/// let c = voronet::catalog::readers::read_str(text, path, Format::Csv, &ReadOptions::default())?;
/// assert_eq!(c.galaxies.len(), 2);
/// // Distances follow the paper's Hubble law D = c z / H0 with H0 = 62.3 km/s/Mpc:
/// // 299792.458 * 0.05 / 62.3 = 240.604 Mpc.
/// let p = c.galaxies[0].pos.unwrap();
/// let d = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
/// assert!((d - 299_792.458 * 0.05 / 62.3).abs() < 1e-9, "{d}");
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn read_str(text: &str, path: &Path, format: Format, opts: &ReadOptions) -> Result<Catalog> {
    let text = crate::input::strip_bom(text);
    let cat = read_part(text, path, format, opts, 0, None)?;
    if format == Format::Csv && !has_data_line(text) {
        return Err(no_csv_header(path));
    }
    Ok(cat)
}

/// Whether `text` holds a line that is not blank and not a comment (the first such line of a
/// CSV file is its header).
pub(crate) fn has_data_line(text: &str) -> bool {
    first_data_line(text).is_some()
}

/// The first line of `text` that is not blank and not a comment, with its index (0-based).
pub(crate) fn first_data_line(text: &str) -> Option<(usize, &str)> {
    text.lines()
        .map(|l| l.trim_end_matches('\r'))
        .enumerate()
        .find(|(_, l)| {
            let t = l.trim();
            !t.is_empty() && !t.starts_with('#')
        })
}

/// The error of a CSV file without a header row.
pub(crate) fn no_csv_header(path: &Path) -> Error {
    Error::Input(format!("{}: CSV has no header row", path.display()))
}

/// The rows of a part of a catalog text file (whole lines; a byte-order mark already
/// dropped): its lines are numbered after `line0` lines of the file before it, and a CSV part
/// after the file's header (`header`: the header line, when an earlier part holds it; else
/// the part's first data line is the header). The single-process reader is this on the whole
/// file ([`read_str`]); a distributed run reads each rank's byte range with it
/// (`distributed::input::read_catalog`). Errors name the file's line.
pub(crate) fn read_part(
    text: &str,
    path: &Path,
    format: Format,
    opts: &ReadOptions,
    line0: usize,
    header: Option<(usize, &str)>,
) -> Result<Catalog> {
    if format == Format::Fits {
        return Err(Error::Input(format!(
            "{}: FITS is binary: read it with `catalog::read`",
            path.display()
        )));
    }
    let mut cat = Catalog::new(&path.display().to_string(), format.name());
    cat.cosmology = opts.cosmology;
    cat.m_sun = opts.m_sun;
    cat.band = format.band().map(str::to_string);
    let mut report = ReadReport::default();
    let header_of = |lineno: usize, line: &str| {
        CsvColumns::from_header(line).map_err(|b| Error::Parse {
            path: path.into(),
            line: lineno,
            message: format!("{}: {}", b.reason, b.detail),
        })
    };
    let mut csv_cols: Option<CsvColumns> = match (format, header) {
        (Format::Csv, Some((lineno, line))) => Some(header_of(lineno, line)?),
        _ => None,
    };
    for (i, raw) in text.lines().enumerate() {
        let lineno = line0 + i + 1;
        let line = raw.trim_end_matches('\r');
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let parsed = match format {
            Format::Csv => match &csv_cols {
                None => {
                    csv_cols = Some(header_of(lineno, line)?);
                    continue;
                }
                Some(c) => c.parse(line),
            },
            Format::TwoDfGrs => parse_2dfgrs(line, opts.min_quality),
            Format::Rc3 => parse_rc3(line, opts.cosmology.c_km_s),
            Format::TwoMrsNed => parse_2mrs(line),
            Format::Zcat => parse_zcat(line, lineno),
            Format::ZcatRandoms => parse_randoms(line, lineno),
            Format::Fits => unreachable!("rejected above"),
        };
        report.lines += 1;
        record(&mut cat, &mut report, parsed, opts.skip_bad, |b| {
            Error::Parse {
                path: path.into(),
                line: lineno,
                message: format!(
                    "{}: {} (format {}; use --skip-bad to count and skip such lines)",
                    b.reason,
                    b.detail,
                    format.name()
                ),
            }
        })?;
    }
    report.rows = cat.galaxies.len();
    cat.report = report;
    Ok(cat)
}

/// Adds a parsed row to the catalog: kept, counted as excluded, or, if malformed, counted
/// under `skip_bad` or returned as the error `at` builds.
pub(super) fn record(
    cat: &mut Catalog,
    report: &mut ReadReport,
    parsed: Result<Outcome, Bad>,
    skip_bad: bool,
    at: impl FnOnce(&Bad) -> Error,
) -> Result<()> {
    match parsed {
        Ok(Outcome::Keep(r)) => {
            let mut g = cat.make_galaxy(r.id, r.ra, r.dec, r.z, r.mag);
            g.weight = r.weight;
            g.tag = r.tag;
            g.flags |= r.flags;
            cat.galaxies.push(g);
        }
        Ok(Outcome::Exclude(reason)) => {
            *report.excluded.entry(reason.to_string()).or_default() += 1;
        }
        Err(b) if skip_bad => {
            *report.malformed.entry(b.reason.to_string()).or_default() += 1;
        }
        Err(b) => return Err(at(&b)),
    }
    Ok(())
}

/// 2dFGRS final-release text layout (speccat.html, `best.observations.idz`), whitespace tokens:
/// 0 serial, 1 spectra, 2 name, 3 UKST, 4-6 RA B1950 h m s, 7-9 Dec B1950 d m s, 10-12 RA J2000,
/// 13-15 Dec J2000, 16 BJG, 17 BJSEL, 18 BJG_OLD, 19 BJSELOLD, 20 GALEXT, 21 SB_BJ, 22 SR_R,
/// 23 z, 24 z_helio, 25 obsrun, 26 quality, ... (more columns follow and are ignored).
/// Kept: J2000 position, BJSEL (extinction-corrected bJ), z_helio, quality (as `tag`).
fn parse_2dfgrs(line: &str, min_quality: i64) -> Result<Outcome, Bad> {
    let t: Vec<&str> = line.split_whitespace().collect();
    if t.len() < 27 {
        return Err(bad(
            "wrong field count",
            format!("{} fields, the 2dFGRS layout has at least 27", t.len()),
        ));
    }
    let ra = coords::sexagesimal(t[10], t[11], t[12])
        .ok_or_else(|| bad("bad sexagesimal", format!("RA J2000 {:?}", &t[10..13])))?
        * 15.0;
    let dec = coords::sexagesimal(t[13], t[14], t[15])
        .ok_or_else(|| bad("bad sexagesimal", format!("Dec J2000 {:?}", &t[13..16])))?;
    let (ra, dec) = position(ra, dec)?;
    let mag = magnitude(num(t[17], "BJSEL")?)?;
    let z = num(t[24], "z_helio")?;
    let quality = int(t[26], "quality")?;
    if quality < min_quality {
        return Ok(Outcome::Exclude("redshift quality below the minimum"));
    }
    if z <= -9.0 {
        return Ok(Outcome::Exclude("no redshift (z_helio <= -9)"));
    }
    Ok(Outcome::Keep(Row {
        id: t[2].to_string(),
        ra,
        dec,
        z: Some(redshift(z)?),
        mag: Some(mag),
        weight: 1.0,
        tag: quality,
        flags: 0,
    }))
}

/// Bytes `a..=b` (1-based, as in VizieR ReadMe files) of a fixed-width line; missing trailing
/// bytes read as blanks.
fn bytes(line: &str, a: usize, b: usize) -> Result<&str, Bad> {
    if line.len() < a {
        return Ok("");
    }
    line.get(a - 1..b.min(line.len())).ok_or_else(|| {
        bad(
            "non-ASCII bytes",
            format!("bytes {a}-{b} split a character"),
        )
    })
}

/// RC3 (VizieR VII/155 `rc3.dat`) bytes used: 1-2 RAh, 3-4 RAm, 5-8 RAs (J2000), 10 sign,
/// 11-12 DEd, 13-14 DEm, 15-16 DEs, 63-74 name, 75-89 altname, 106-116 PGC, 190-194 BT,
/// 334-338 V21 (21-cm heliocentric velocity, km/s), 343-347 cz (optical, km/s).
/// The paper's sample is "galaxies which have BT and redshift": others are excluded.
fn parse_rc3(line: &str, c_km_s: f64) -> Result<Outcome, Bad> {
    if line.len() < 16 {
        return Err(bad(
            "line too short",
            format!("{} bytes, the RC3 position ends at byte 16", line.len()),
        ));
    }
    let ra = coords::sexagesimal(bytes(line, 1, 2)?, bytes(line, 3, 4)?, bytes(line, 5, 8)?)
        .ok_or_else(|| bad("bad sexagesimal", format!("RA {:?}", bytes(line, 1, 8))))?
        * 15.0;
    let sign = bytes(line, 10, 10)?;
    if !matches!(sign, "+" | "-") {
        return Err(bad(
            "bad sexagesimal",
            format!("Dec sign {sign:?} at byte 10"),
        ));
    }
    let d = format!("{sign}{}", bytes(line, 11, 12)?.trim());
    let dec = coords::sexagesimal(&d, bytes(line, 13, 14)?, bytes(line, 15, 16)?)
        .ok_or_else(|| bad("bad sexagesimal", format!("Dec {:?}", bytes(line, 10, 16))))?;
    let (ra, dec) = position(ra, dec)?;
    let id = [(63, 74), (75, 89), (106, 116)]
        .iter()
        .map(|&(a, b)| bytes(line, a, b).map(str::trim))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .find(|s| !s.is_empty())
        .unwrap_or("")
        .to_string();
    let bt = opt_num(bytes(line, 190, 194)?, "BT")?;
    let cz = opt_num(bytes(line, 343, 347)?, "cz")?;
    let v21 = opt_num(bytes(line, 334, 338)?, "V21")?;
    let (v, flags) = match (cz, v21) {
        (Some(v), _) => (v, 0),
        (None, Some(v)) => (v, FLAG_Z_FROM_21CM),
        (None, None) => return Ok(Outcome::Exclude("no redshift (cz and V21 blank)")),
    };
    let Some(bt) = bt else {
        return Ok(Outcome::Exclude("no BT magnitude"));
    };
    Ok(Outcome::Keep(Row {
        id,
        ra,
        dec,
        z: Some(redshift(v / c_km_s)?),
        mag: Some(magnitude(bt)?),
        weight: 1.0,
        tag: 0,
        flags,
    }))
}

/// 2MRS-NED: `index | "RA Dec" (deg) | sep | NED name | RA hms | Dec dms | type | z | class`.
fn parse_2mrs(line: &str) -> Result<Outcome, Bad> {
    let f: Vec<&str> = line.split('|').collect();
    if f.len() != 9 {
        return Err(bad(
            "wrong field count",
            format!("{} '|'-separated fields, expected 9", f.len()),
        ));
    }
    let p: Vec<&str> = f[1].split_whitespace().collect();
    if p.len() != 2 {
        return Err(bad(
            "bad position field",
            format!("field 2 {:?} is not \"RA Dec\"", f[1].trim()),
        ));
    }
    let (ra, dec) = position(num(p[0], "RA")?, num(p[1], "Dec")?)?;
    if f[7].trim().is_empty() {
        return Ok(Outcome::Exclude("blank redshift"));
    }
    let z = redshift(num(f[7], "z")?)?;
    let name = f[3].trim();
    Ok(Outcome::Keep(Row {
        id: if name.is_empty() { f[0].trim() } else { name }.to_string(),
        ra,
        dec,
        z: Some(z),
        mag: None,
        weight: 1.0,
        tag: int(f[0], "index")?,
        flags: 0,
    }))
}

fn fields<const N: usize>(line: &str) -> Result<[&str; N], Bad> {
    let t: Vec<&str> = line.split_whitespace().collect();
    t.as_slice().try_into().map_err(|_| {
        bad(
            "wrong field count",
            format!("{} fields, expected {N}", t.len()),
        )
    })
}

/// zcat: `ra dec z weight isurvey` (deg, deg, redshift, weight, survey flag as `tag`).
fn parse_zcat(line: &str, lineno: usize) -> Result<Outcome, Bad> {
    let [ra, dec, z, w, s] = fields::<5>(line)?;
    let (ra, dec) = position(num(ra, "ra")?, num(dec, "dec")?)?;
    Ok(Outcome::Keep(Row {
        id: lineno.to_string(),
        ra,
        dec,
        z: Some(redshift(num(z, "z")?)?),
        mag: None,
        weight: num(w, "weight")?,
        tag: int(s, "isurvey")?,
        flags: 0,
    }))
}

/// zcat randoms: `ra dec jackknife_index` (no redshift).
fn parse_randoms(line: &str, lineno: usize) -> Result<Outcome, Bad> {
    let [ra, dec, j] = fields::<3>(line)?;
    let (ra, dec) = position(num(ra, "ra")?, num(dec, "dec")?)?;
    Ok(Outcome::Keep(Row {
        id: lineno.to_string(),
        ra,
        dec,
        z: None,
        mag: None,
        weight: 1.0,
        tag: int(j, "jackknife_index")?,
        flags: 0,
    }))
}

/// Splits one CSV record: commas separate fields, double quotes enclose fields that contain
/// commas or quotes (a doubled quote inside is a literal quote).
fn split_csv(line: &str) -> Result<Vec<String>, Bad> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (false, ',') => out.push(std::mem::take(&mut cur)),
            (false, '"') if cur.trim().is_empty() => {
                cur.clear();
                quoted = true;
            }
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            (true, '"') => quoted = false,
            _ => cur.push(c),
        }
    }
    if quoted {
        return Err(bad("unterminated quote", "a quoted CSV field never closes"));
    }
    out.push(cur);
    Ok(out)
}

/// Column positions of a CSV header (case-insensitive names; common aliases accepted).
#[derive(Debug)]
struct CsvColumns {
    n: usize,
    id: Option<usize>,
    ra: usize,
    dec: usize,
    z: Option<usize>,
    mag: Option<usize>,
    weight: Option<usize>,
    tag: Option<usize>,
    flags: Option<usize>,
}

impl CsvColumns {
    fn from_header(line: &str) -> Result<Self, Bad> {
        let names: Vec<String> = split_csv(line)?
            .into_iter()
            .map(|s| s.trim().to_ascii_lowercase())
            .collect();
        let find = |aliases: &[&str]| names.iter().position(|n| aliases.contains(&n.as_str()));
        let need = |aliases: &[&str]| {
            find(aliases).ok_or_else(|| {
                bad(
                    "missing column",
                    format!("CSV header lacks `{}` (has {names:?})", aliases[0]),
                )
            })
        };
        Ok(CsvColumns {
            n: names.len(),
            id: find(ID_COLS),
            ra: need(RA_COLS)?,
            dec: need(DEC_COLS)?,
            z: find(Z_COLS),
            mag: find(MAG_COLS),
            weight: find(WEIGHT_COLS),
            tag: find(TAG_COLS),
            flags: find(FLAGS_COLS),
        })
    }

    fn parse(&self, line: &str) -> Result<Outcome, Bad> {
        let f = split_csv(line)?;
        if f.len() != self.n {
            return Err(bad(
                "wrong field count",
                format!("{} fields, the header has {}", f.len(), self.n),
            ));
        }
        let (ra, dec) = position(num(&f[self.ra], "ra")?, num(&f[self.dec], "dec")?)?;
        let get = |c: Option<usize>, name: &str| match c {
            Some(i) => opt_num(&f[i], name),
            None => Ok(None),
        };
        let z = get(self.z, "z")?.map(redshift).transpose()?;
        let mag = get(self.mag, "mag")?.map(magnitude).transpose()?;
        Ok(Outcome::Keep(Row {
            id: self.id.map(|i| f[i].trim().to_string()).unwrap_or_default(),
            ra,
            dec,
            z,
            mag,
            weight: get(self.weight, "weight")?.unwrap_or(1.0),
            tag: match self.tag {
                Some(i) if !f[i].trim().is_empty() => int(&f[i], "tag")?,
                _ => 0,
            },
            flags: match self.flags {
                Some(i) if !f[i].trim().is_empty() => int(&f[i], "flags")? as u32,
                _ => 0,
            },
        }))
    }
}
