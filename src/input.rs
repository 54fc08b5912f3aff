//! Reading user text files: a UTF-8 byte-order mark is stripped, invalid UTF-8 is reported
//! with its file:line, and a missing or unreadable file names its path.

use crate::error::{Error, Result};
use std::path::Path;

/// The UTF-8 byte-order mark, stripped from the start of every text input.
pub const BOM: char = '\u{feff}';

/// `text` without a leading byte-order mark.
pub(crate) fn strip_bom(text: &str) -> &str {
    text.strip_prefix(BOM).unwrap_or(text)
}

/// Reads a text file as UTF-8 (BOM stripped). Invalid UTF-8 is an error at `path:line`.
pub fn read_text(path: &Path) -> Result<String> {
    text_of(read_bytes(path)?, path)
}

/// Reads a whole input file, refusing one larger than a quarter of the memory budget (its
/// parsed records take several times its size; docs/limits.md).
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    let limit = crate::limits::memory_budget() / 4;
    if let Ok(m) = std::fs::metadata(path)
        && m.is_file()
        && m.len() > limit
    {
        return Err(Error::Input(format!(
            "{}: {} bytes, more than a quarter of the memory budget of {} that reading it \
             needs (docs/limits.md)",
            path.display(),
            m.len(),
            crate::limits::budget_text()
        )));
    }
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// [`read_text`] on bytes already read from `path`.
pub(crate) fn text_of(bytes: Vec<u8>, path: &Path) -> Result<String> {
    match String::from_utf8(bytes) {
        Ok(mut s) => {
            if s.starts_with(BOM) {
                s.drain(..BOM.len_utf8());
            }
            Ok(s)
        }
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let b = e.as_bytes();
            let line = b[..at].iter().filter(|&&c| c == b'\n').count() + 1;
            let col = at
                - b[..at]
                    .iter()
                    .rposition(|&c| c == b'\n')
                    .map_or(0, |p| p + 1)
                + 1;
            Err(Error::Parse {
                path: path.to_path_buf(),
                line,
                message: format!(
                    "not valid UTF-8 (byte 0x{:02x} at column {col}); the file must be UTF-8 or ASCII text",
                    b[at]
                ),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bom_and_utf8_line() {
        let p = Path::new("f.txt");
        assert_eq!(text_of(b"\xef\xbb\xbfx y".to_vec(), p).unwrap(), "x y");
        let e = text_of(b"a\nb\n1 2 \xff\n".to_vec(), p)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("f.txt:3:") && e.contains("0xff") && e.contains("column 5"),
            "{e}"
        );
        assert_eq!(strip_bom("\u{feff}ra,dec"), "ra,dec");
    }
}
