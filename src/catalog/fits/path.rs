//! FITS file names: the extensions that mean FITS, and cfitsio's `file.fits[HDU]` syntax
//! (available without the `fits` feature, so a FITS name gets a clear error rather than CSV).

use std::path::{Path, PathBuf};

/// Which HDU of a file to read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum HduSelect {
    /// The first binary table.
    FirstTable,
    /// The HDU whose EXTNAME matches (case-insensitive).
    Name(String),
    /// The HDU of this number (0 = primary).
    Index(usize),
}

/// True for names ending in .fits, .fit or .fts, optionally followed by .gz and an `[HDU]`.
pub fn is_fits_path(path: &Path) -> bool {
    let (p, _) = split_spec(path);
    let name = p
        .file_name()
        .map(|s| s.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let name = name.strip_suffix(".gz").unwrap_or(&name);
    [".fits", ".fit", ".fts"].iter().any(|e| name.ends_with(e))
}

/// Splits `file.fits[NAME]` / `file.fits[2]` into the file and the HDU (only when the path as
/// given is not an existing file).
pub fn split_spec(path: &Path) -> (PathBuf, HduSelect) {
    let s = path.to_string_lossy();
    if !path.exists()
        && let Some(open) = s.rfind('[')
        && s.ends_with(']')
        && open > 0
    {
        let inner = s[open + 1..s.len() - 1].trim();
        let sel = match inner.parse::<usize>() {
            Ok(i) => HduSelect::Index(i),
            Err(_) => HduSelect::Name(inner.to_string()),
        };
        return (PathBuf::from(&s[..open]), sel);
    }
    (path.to_path_buf(), HduSelect::FirstTable)
}
