//! Output edge helpers: atomic file writes (temporary file, then rename) and run manifests.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes a file atomically: the content goes to a temporary sibling, which is renamed over
/// `path` only when `fill` succeeded, so a failed run never leaves a partial file behind.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // Missing output directories are created (as `out/...` paths in the README expect).
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(path, e))?;
    let name = path
        .file_name()
        .ok_or_else(|| Error::Input(format!("output path {} has no file name", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        Ok(())
    })();
    match result {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e)),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(Error::io(path, e))
        }
    }
}

/// Checks before heavy work that a file can be created at `path` (its directory exists and is
/// writable; missing directories are created), so bad output paths fail fast. Leaves no file
/// behind.
pub fn check_writable(path: &Path) -> Result<()> {
    let probe = path.with_extension("probe-writable");
    let r = write_atomic(&probe, |_| Ok(()));
    let _ = std::fs::remove_file(&probe);
    r.map_err(|e| match e {
        Error::Io { err, .. } => Error::io(path, err),
        other => other,
    })
}

/// A run manifest: the command, its parameters, the crate version, and the outputs written.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Manifest {
    pub program: String,
    pub version: String,
    pub command: String,
    pub parameters: serde_json::Value,
    pub outputs: Vec<String>,
    pub started_utc_unix_s: u64,
    pub elapsed_s: f64,
}

impl Manifest {
    /// Starts a manifest for `command` with its parameters as JSON.
    pub fn new(command: &str, parameters: serde_json::Value) -> Self {
        let started = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        Manifest {
            program: "voronet".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            command: command.into(),
            parameters,
            outputs: Vec::new(),
            started_utc_unix_s: started,
            elapsed_s: 0.0,
        }
    }

    /// Writes the manifest as pretty JSON, atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).expect("manifest serialises");
        write_atomic(path, |w| w.write_all(text.as_bytes()))
    }
}
