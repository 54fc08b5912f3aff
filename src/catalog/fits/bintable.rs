//! A FITS binary-table reader (FITS Standard 4.0), hand-written so the library needs no C
//! library: HDUs walked by their data sizes, one BINTABLE decoded from its big-endian rows.
//!
//! Supported TFORM codes: L, X, B, I, J, K, A, E, D (and C, M, P, Q parsed for the row layout;
//! their values cannot be read). TSCALn/TZEROn are applied to numeric columns (physical =
//! TZERO + TSCAL x stored, cfitsio's formula), TNULLn marks integer nulls. The heap of
//! variable-length arrays is skipped. Gzip-compressed files (`.fits.gz`) are decompressed in
//! memory. A path may name its HDU in cfitsio's way: `file.fits[CATALOG]` (EXTNAME,
//! case-insensitive) or `file.fits[2]` (HDU number, 0 = primary); otherwise the first binary
//! table is read.

use super::header::{BLOCK, CARD, Keywords, Value, parse_value};
use super::path::{HduSelect, split_spec};
use crate::error::{Error, Result};
use std::io::Read;
use std::path::{Path, PathBuf};

/// A binary-table column type (the TFORM letter).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// L: logical, one byte 'T', 'F' or 0 (null).
    Logical,
    /// X: bits, packed most significant first.
    Bit,
    /// B: unsigned byte.
    Byte,
    /// I: 16-bit integer.
    Short,
    /// J: 32-bit integer.
    Int,
    /// K: 64-bit integer.
    Long,
    /// A: character.
    Char,
    /// E: 32-bit IEEE float.
    Float,
    /// D: 64-bit IEEE float.
    Double,
    /// C: complex of two E.
    Complex,
    /// M: complex of two D.
    DoubleComplex,
    /// P: variable-length array descriptor (two 32-bit integers into the heap).
    VarP,
    /// Q: variable-length array descriptor (two 64-bit integers into the heap).
    VarQ,
}

impl Kind {
    fn of(code: char) -> Option<Kind> {
        Some(match code {
            'L' => Kind::Logical,
            'X' => Kind::Bit,
            'B' => Kind::Byte,
            'I' => Kind::Short,
            'J' => Kind::Int,
            'K' => Kind::Long,
            'A' => Kind::Char,
            'E' => Kind::Float,
            'D' => Kind::Double,
            'C' => Kind::Complex,
            'M' => Kind::DoubleComplex,
            'P' => Kind::VarP,
            'Q' => Kind::VarQ,
            _ => return None,
        })
    }

    /// Bytes in the row for `repeat` elements.
    fn width(self, repeat: usize) -> Option<usize> {
        let per = match self {
            Kind::Bit => return Some(repeat.div_ceil(8)),
            Kind::Logical | Kind::Byte | Kind::Char => 1,
            Kind::Short => 2,
            Kind::Int | Kind::Float => 4,
            Kind::Long | Kind::Double | Kind::Complex | Kind::VarP => 8,
            Kind::DoubleComplex | Kind::VarQ => 16,
        };
        repeat.checked_mul(per)
    }

    fn is_integer(self) -> bool {
        matches!(self, Kind::Byte | Kind::Short | Kind::Int | Kind::Long)
    }
}

/// One column of a binary table.
#[derive(Debug, Clone)]
pub struct Column {
    /// Column number n of TTYPEn/TFORMn (1-based).
    pub number: usize,
    /// TTYPEn (trailing blanks removed), empty when absent.
    pub name: String,
    /// TFORMn as written.
    pub tform: String,
    pub kind: Kind,
    /// Elements per row (bits for X, characters for A).
    pub repeat: usize,
    /// Byte offset in the row and byte width.
    pub offset: usize,
    pub width: usize,
    /// TSCALn, TZEROn (1 and 0 when absent).
    pub scale: f64,
    pub zero: f64,
    /// TNULLn (integer columns only).
    pub null: Option<i64>,
    pub unit: Option<String>,
}

impl Column {
    fn label(&self) -> String {
        format!(
            "column {} `{}` (TFORM{} = '{}')",
            self.number, self.name, self.number, self.tform
        )
    }

    fn scaled(&self) -> bool {
        self.scale != 1.0 || self.zero != 0.0
    }
}

/// A stored number before scaling.
enum Raw {
    I(i64),
    F(f64),
}

/// A binary table read from a file: its header, columns and the raw rows.
#[derive(Debug, Clone)]
pub struct Table {
    /// The file (without an `[HDU]` suffix).
    pub path: PathBuf,
    /// HDU number (0 = primary) and EXTNAME.
    pub hdu: usize,
    pub extname: Option<String>,
    pub rows: usize,
    /// NAXIS1.
    pub row_bytes: usize,
    pub columns: Vec<Column>,
    pub keywords: Keywords,
    bytes: Vec<u8>,
    data_start: usize,
}

/// One HDU's header and the extent of its data.
struct Hdu {
    keywords: Keywords,
    data_start: usize,
    data_len: usize,
}

/// " `NAME`" for an EXTNAME, nothing without one.
fn named(extname: Option<&str>) -> String {
    extname.map(|n| format!(" `{n}`")).unwrap_or_default()
}

/// "file: HDU k `NAME`", the prefix of errors about one HDU.
fn hdu_label(path: &Path, index: usize, extname: Option<&str>) -> String {
    format!("{}: HDU {index}{}", path.display(), named(extname))
}

/// The file's bytes, gunzipped when they start with the gzip magic number.
fn load(path: &Path) -> Result<Vec<u8>> {
    let bytes = crate::input::read_bytes(path)?;
    if bytes.starts_with(&[0x1f, 0x8b]) {
        // Bounded inflation: a small .gz may expand to many GB (a "zip bomb" or a huge
        // NAXIS2); at most a quarter of the memory budget is inflated, the rest is left for the
        // decoded table.
        let limit = crate::limits::memory_budget() / 4;
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(bytes.as_slice())
            .take(limit + 1)
            .read_to_end(&mut out)
            .map_err(|e| Error::Input(format!("{}: gzip: {e}", path.display())))?;
        if out.len() as u64 > limit {
            return Err(Error::Input(format!(
                "{}: inflates to more than {limit} bytes, a quarter of the memory budget of {} \
                 (docs/limits.md): decompress it yourself or read a smaller table",
                path.display(),
                crate::limits::budget_text()
            )));
        }
        return Ok(out);
    }
    Ok(bytes)
}

/// Reads the header starting at byte `start` and sizes the data that follows.
fn read_hdu(bytes: &[u8], start: usize, index: usize, path: &Path) -> Result<Hdu> {
    let at = |msg: String| Error::Input(format!("{}: HDU {index}: {msg}", path.display()));
    let mut keywords = Keywords::default();
    let mut pos = start;
    loop {
        if pos + CARD > bytes.len() {
            return Err(at(format!(
                "no END card before the end of the file (byte {}): truncated, or not FITS",
                bytes.len()
            )));
        }
        let card = String::from_utf8_lossy(&bytes[pos..pos + CARD]).into_owned();
        let n = (pos - start) / CARD + 1;
        pos += CARD;
        let key = card.get(..8).unwrap_or("").trim_end().to_string();
        if n == 1 {
            let ok = if index == 0 {
                key == "SIMPLE"
            } else {
                key == "XTENSION"
            };
            if !ok {
                let first: String = card.chars().take(30).collect();
                return Err(at(if index == 0 {
                    format!("not a FITS file: the first card is {first:?}, not `SIMPLE = T`")
                } else {
                    format!("extension header starts with {first:?}, not XTENSION")
                }));
            }
        }
        if key == "END" {
            break;
        }
        if card.get(8..10) != Some("= ") {
            continue;
        }
        let value = parse_value(card.get(10..).unwrap_or(""))
            .map_err(|e| at(format!("card {n} ({key}): {e}")))?;
        keywords.0.push((key, value));
    }
    if index == 0 && keywords.get("SIMPLE") != Some(&Value::Logical(true)) {
        return Err(at(
            "SIMPLE is not T: the file does not conform to FITS".into()
        ));
    }
    let need = |k: &str| {
        keywords
            .int(k)
            .ok_or_else(|| at(format!("mandatory keyword {k} missing or not an integer")))
    };
    let bitpix = need("BITPIX")?;
    if ![8, 16, 32, 64, -32, -64].contains(&bitpix) {
        return Err(at(format!(
            "BITPIX = {bitpix} is not one of 8, 16, 32, 64, -32, -64"
        )));
    }
    let naxis = need("NAXIS")?;
    if !(0..=999).contains(&naxis) {
        return Err(at(format!("NAXIS = {naxis} not in 0..=999")));
    }
    let mut axes = Vec::new();
    for k in 1..=naxis {
        let v = need(&format!("NAXIS{k}"))?;
        if v < 0 {
            return Err(at(format!("NAXIS{k} = {v} is negative")));
        }
        axes.push(v as u64);
    }
    let (pcount, gcount) = if index == 0 {
        (
            keywords.int("PCOUNT").unwrap_or(0),
            keywords.int("GCOUNT").unwrap_or(1),
        )
    } else {
        (need("PCOUNT")?, need("GCOUNT")?)
    };
    if pcount < 0 || gcount < 0 {
        return Err(at(format!(
            "PCOUNT = {pcount}, GCOUNT = {gcount}: negative"
        )));
    }
    // Random groups (primary, NAXIS1 = 0, GROUPS = T) leave NAXIS1 out of the product.
    let groups = index == 0
        && axes.first() == Some(&0)
        && keywords.get("GROUPS") == Some(&Value::Logical(true));
    let overflow = || at("data size overflows".into());
    let data_len = if naxis == 0 {
        0
    } else {
        let elems = axes[usize::from(groups)..]
            .iter()
            .try_fold(1u64, |a, &n| a.checked_mul(n))
            .ok_or_else(overflow)?;
        (pcount as u64)
            .checked_add(elems)
            .and_then(|e| e.checked_mul(gcount as u64))
            .and_then(|e| e.checked_mul(bitpix.unsigned_abs() / 8))
            .ok_or_else(overflow)?
    };
    let data_start = pos.div_ceil(BLOCK) * BLOCK;
    let data_len = usize::try_from(data_len).map_err(|_| overflow())?;
    if data_start
        .checked_add(data_len)
        .is_none_or(|end| end > bytes.len())
    {
        return Err(at(format!(
            "truncated: the data need {data_len} bytes from byte {data_start}, the file has {}",
            bytes.len()
        )));
    }
    Ok(Hdu {
        keywords,
        data_start,
        data_len,
    })
}

impl Table {
    /// Reads the table a path names (`file.fits`, `file.fits[NAME]`, `file.fits[2]`).
    pub fn open(path: &Path) -> Result<Table> {
        let (file, sel) = split_spec(path);
        Table::from_bytes(load(&file)?, &file, &sel)
    }

    /// Finds and decodes the selected table in a file's bytes (`path` labels errors).
    pub fn from_bytes(bytes: Vec<u8>, path: &Path, sel: &HduSelect) -> Result<Table> {
        let mut start = 0;
        let mut seen = Vec::new();
        let mut index = 0;
        loop {
            let hdu = read_hdu(&bytes, start, index, path)?;
            let kind = if index == 0 {
                "primary".to_string()
            } else {
                hdu.keywords.string("XTENSION").unwrap_or("?").to_string()
            };
            let name = hdu.keywords.string("EXTNAME").map(str::to_string);
            let wanted = match sel {
                HduSelect::FirstTable => kind == "BINTABLE",
                HduSelect::Name(n) => name.as_deref().is_some_and(|e| e.eq_ignore_ascii_case(n)),
                HduSelect::Index(i) => *i == index,
            };
            if wanted {
                if kind != "BINTABLE" {
                    return Err(Error::Input(format!(
                        "{} is {kind}, not a binary table (BINTABLE)",
                        hdu_label(path, index, name.as_deref())
                    )));
                }
                return Table::decode(bytes, path, index, hdu);
            }
            seen.push(format!("{index} {kind}{}", named(name.as_deref())));
            start = hdu.data_start + hdu.data_len.div_ceil(BLOCK) * BLOCK;
            // Another HDU follows only if an XTENSION card starts the next block.
            if bytes.len() < start + CARD || &bytes[start..start + 8] != b"XTENSION" {
                let what = match sel {
                    HduSelect::FirstTable => "no binary table (BINTABLE)".to_string(),
                    HduSelect::Name(n) => format!("no HDU with EXTNAME `{n}`"),
                    HduSelect::Index(i) => format!("no HDU {i}"),
                };
                return Err(Error::Input(format!(
                    "{}: {what}; the HDUs are: {}",
                    path.display(),
                    seen.join(", ")
                )));
            }
            index += 1;
        }
    }

    fn decode(bytes: Vec<u8>, path: &Path, index: usize, hdu: Hdu) -> Result<Table> {
        let kw = hdu.keywords;
        let extname = kw.string("EXTNAME").map(str::to_string);
        let at = |msg: String| {
            Error::Input(format!(
                "{}: {msg}",
                hdu_label(path, index, extname.as_deref())
            ))
        };
        let need = |k: &str| {
            kw.int(k)
                .ok_or_else(|| at(format!("mandatory keyword {k} missing or not an integer")))
        };
        if need("BITPIX")? != 8 || need("NAXIS")? != 2 || need("GCOUNT")? != 1 {
            return Err(at(
                "a binary table needs BITPIX = 8, NAXIS = 2, GCOUNT = 1".into()
            ));
        }
        let naxis1 = need("NAXIS1")?;
        let naxis2 = need("NAXIS2")?;
        if naxis1 < 0 || naxis2 < 0 {
            return Err(at(format!(
                "NAXIS1 = {naxis1}, NAXIS2 = {naxis2}: must not be negative"
            )));
        }
        // The decoded rows (catalog records) cost about NAXIS1 + BYTES_PER_FITS_ROW bytes each.
        let per_row = (naxis1 as u64).saturating_add(crate::limits::BYTES_PER_FITS_ROW);
        let max_rows = crate::limits::memory_budget() / per_row;
        if naxis2 as u64 > max_rows {
            return Err(at(format!(
                "NAXIS2 = {naxis2} rows of {naxis1} bytes: at most {max_rows} rows fit the memory \
                 budget of {} ({} bytes per decoded row beyond its width; docs/limits.md)",
                crate::limits::budget_text(),
                crate::limits::BYTES_PER_FITS_ROW
            )));
        }
        let row_bytes = naxis1 as usize;
        let rows = naxis2 as usize;
        let tfields = need("TFIELDS")?;
        if !(0..=999).contains(&tfields) {
            return Err(at(format!("TFIELDS = {tfields} not in 0..=999")));
        }
        let mut columns = Vec::new();
        let mut offset = 0usize;
        for n in 1..=tfields as usize {
            let key = |k: &str| format!("{k}{n}");
            let tform = kw
                .string(&key("TFORM"))
                .ok_or_else(|| at(format!("TFORM{n} missing or not a string")))?
                .trim()
                .to_string();
            let digits = tform.bytes().take_while(u8::is_ascii_digit).count();
            let repeat = if digits == 0 {
                1
            } else {
                tform[..digits]
                    .parse::<usize>()
                    .map_err(|_| at(format!("TFORM{n} = '{tform}': bad repeat count")))?
            };
            let kind = tform[digits..]
                .chars()
                .next()
                .and_then(Kind::of)
                .ok_or_else(|| {
                    at(format!(
                        "TFORM{n} = '{tform}': unknown type (expected rT with T one of \
                         L X B I J K A E D C M P Q)"
                    ))
                })?;
            let width = kind
                .width(repeat)
                .ok_or_else(|| at(format!("TFORM{n} = '{tform}': width overflows")))?;
            let real = |k: &str, default: f64| match kw.get(&key(k)) {
                None => Ok(default),
                Some(Value::Real(v)) if v.is_finite() => Ok(*v),
                Some(Value::Int(v)) => Ok(*v as f64),
                Some(v) => Err(at(format!("{k}{n} = {v:?} is not a number"))),
            };
            let null = match kw.get(&key("TNULL")) {
                None => None,
                Some(Value::Int(v)) => Some(*v),
                Some(v) => return Err(at(format!("TNULL{n} = {v:?} is not an integer"))),
            };
            columns.push(Column {
                number: n,
                name: kw.string(&key("TTYPE")).unwrap_or("").trim().to_string(),
                tform,
                kind,
                repeat,
                offset,
                width,
                scale: real("TSCAL", 1.0)?,
                zero: real("TZERO", 0.0)?,
                null,
                unit: kw.string(&key("TUNIT")).map(str::to_string),
            });
            offset = offset
                .checked_add(width)
                .ok_or_else(|| at("row width overflows".into()))?;
        }
        if offset != row_bytes {
            return Err(at(format!(
                "the TFORMs make rows of {offset} bytes, NAXIS1 = {row_bytes}"
            )));
        }
        Ok(Table {
            path: path.to_path_buf(),
            hdu: index,
            extname,
            rows,
            row_bytes,
            columns,
            keywords: kw,
            bytes,
            data_start: hdu.data_start,
        })
    }

    /// "file: HDU k `NAME`", the prefix of errors about this table.
    pub fn location(&self) -> String {
        hdu_label(&self.path, self.hdu, self.extname.as_deref())
    }

    pub(super) fn err(&self, msg: String) -> Error {
        Error::Input(format!("{}: {msg}", self.location()))
    }

    /// The column names, in order.
    pub fn names(&self) -> Vec<&str> {
        self.columns.iter().map(|c| c.name.as_str()).collect()
    }

    /// The first column whose name (case-insensitive) is one of `aliases`, in alias order.
    pub fn find(&self, aliases: &[&str]) -> Option<&Column> {
        aliases
            .iter()
            .find_map(|a| self.columns.iter().find(|c| c.name.eq_ignore_ascii_case(a)))
    }

    /// Like [`Table::find`], but a missing column is an error naming it and listing the
    /// table's columns.
    pub fn column(&self, aliases: &[&str]) -> Result<&Column> {
        self.find(aliases).ok_or_else(|| {
            let also = if aliases.len() > 1 {
                format!(" (or {})", aliases[1..].join(", "))
            } else {
                String::new()
            };
            self.err(format!(
                "no column `{}`{also}; the table has: {}",
                aliases[0],
                self.names().join(", ")
            ))
        })
    }

    fn cell(&self, c: &Column, row: usize) -> &[u8] {
        let s = self.data_start + row * self.row_bytes + c.offset;
        &self.bytes[s..s + c.width]
    }

    /// Checks that a column holds one number per row.
    fn scalar(&self, c: &Column) -> Result<()> {
        let what = match c.kind {
            Kind::VarP | Kind::VarQ => {
                Some("a variable-length array (P/Q, heap data), which this reader does not read")
            }
            Kind::Char => Some("text, not a number"),
            Kind::Logical => Some("logical, not a number"),
            Kind::Bit => Some("a bit field, not a number"),
            Kind::Complex | Kind::DoubleComplex => Some("complex, not a real number"),
            _ => None,
        };
        if let Some(w) = what {
            return Err(self.err(format!("{} is {w}", c.label())));
        }
        if c.repeat != 1 {
            return Err(self.err(format!(
                "{} has {} elements per row; a scalar column is needed",
                c.label(),
                c.repeat
            )));
        }
        Ok(())
    }

    fn raw(&self, c: &Column, row: usize) -> Raw {
        let b = self.cell(c, row);
        match c.kind {
            Kind::Byte => Raw::I(b[0] as i64),
            Kind::Short => Raw::I(i16::from_be_bytes([b[0], b[1]]) as i64),
            Kind::Int => Raw::I(i32::from_be_bytes(b[..4].try_into().unwrap()) as i64),
            Kind::Long => Raw::I(i64::from_be_bytes(b[..8].try_into().unwrap())),
            Kind::Float => Raw::F(f32::from_be_bytes(b[..4].try_into().unwrap()) as f64),
            Kind::Double => Raw::F(f64::from_be_bytes(b[..8].try_into().unwrap())),
            _ => unreachable!("scalar() admits numeric kinds only"),
        }
    }

    /// Physical values of a numeric scalar column (B, I, J, K, E, D): TZERO + TSCAL x stored
    /// (stored as is when TSCAL = 1, TZERO = 0), NaN for TNULL integers and float nulls.
    pub fn f64s(&self, c: &Column) -> Result<Vec<f64>> {
        self.scalar(c)?;
        Ok((0..self.rows)
            .map(|r| {
                let v = match self.raw(c, r) {
                    Raw::I(i) if Some(i) == c.null => return f64::NAN,
                    Raw::I(i) => i as f64,
                    Raw::F(x) => x,
                };
                if c.scaled() { c.zero + c.scale * v } else { v }
            })
            .collect())
    }

    /// Integer values of a column: integers (exact with TSCAL = 1 and an integral TZERO, such
    /// as the unsigned offsets 2^15, 2^31, 2^63), integral reals, logicals (T 1, F 0) or bit
    /// fields of at most 63 bits (first bit most significant); `None` for nulls.
    pub fn i64s(&self, c: &Column) -> Result<Vec<Option<i64>>> {
        if c.kind == Kind::Logical && c.repeat == 1 {
            return Ok((0..self.rows)
                .map(|r| match self.cell(c, r)[0] {
                    b'T' => Some(1),
                    b'F' => Some(0),
                    _ => None,
                })
                .collect());
        }
        if c.kind == Kind::Bit && (1..=63).contains(&c.repeat) {
            return Ok((0..self.rows)
                .map(|r| {
                    let b = self.cell(c, r);
                    let mut v = 0u64;
                    for k in 0..c.repeat {
                        v = (v << 1) | ((b[k / 8] >> (7 - k % 8)) & 1) as u64;
                    }
                    Some(v as i64)
                })
                .collect());
        }
        self.scalar(c)?;
        let exact = c.kind.is_integer() && c.scale == 1.0 && c.zero.fract() == 0.0;
        (0..self.rows)
            .map(|r| {
                let v = match self.raw(c, r) {
                    Raw::I(i) if Some(i) == c.null => return Ok(None),
                    Raw::I(i) if exact => {
                        let v = i as i128 + c.zero as i128;
                        return i64::try_from(v).map(Some).map_err(|_| {
                            self.err(format!("{}, row {}: {v} exceeds 64 bits", c.label(), r + 1))
                        });
                    }
                    Raw::I(i) => c.zero + c.scale * i as f64,
                    Raw::F(x) if x.is_nan() => return Ok(None),
                    Raw::F(x) if c.scaled() => c.zero + c.scale * x,
                    Raw::F(x) => x,
                };
                if v.fract() != 0.0 || !(-9.2e18..=9.2e18).contains(&v) {
                    return Err(self.err(format!(
                        "{}, row {}: {v} is not an integer",
                        c.label(),
                        r + 1
                    )));
                }
                Ok(Some(v as i64))
            })
            .collect()
    }

    /// Text of a column: A (up to the first NUL, trailing blanks removed), or a numeric scalar
    /// formatted (integers as integers, reals in shortest round-trip form; empty for nulls).
    pub fn strings(&self, c: &Column) -> Result<Vec<String>> {
        if c.kind == Kind::Char {
            return Ok((0..self.rows)
                .map(|r| {
                    let b = self.cell(c, r);
                    let end = b.iter().position(|&x| x == 0).unwrap_or(b.len());
                    String::from_utf8_lossy(&b[..end]).trim_end().to_string()
                })
                .collect());
        }
        self.scalar(c)?;
        if c.kind.is_integer() && !c.scaled() {
            return Ok(self
                .i64s(c)?
                .into_iter()
                .map(|v| v.map(|i| i.to_string()).unwrap_or_default())
                .collect());
        }
        Ok(self
            .f64s(c)?
            .into_iter()
            .map(|v| {
                if v.is_nan() {
                    String::new()
                } else {
                    v.to_string()
                }
            })
            .collect())
    }
}
