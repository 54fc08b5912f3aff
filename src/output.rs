//! Output edge: the one place where files are written, and run manifests.
//!
//! # The output policy
//!
//! Every file a command writes goes through this module ([`write_atomic`], [`OutputSet`]):
//!
//! - A **regular or new file** is written to a temporary sibling (`.NAME.tmp-PID-K`, created
//!   exclusively) and renamed over the path, so a failed run never leaves a partial file. An
//!   existing file keeps its mode (and, when the process may, its owner); a file the user could
//!   not write (`access(2)` says no, e.g. `chmod 444` for an ordinary user) is refused, not
//!   replaced.
//! - A **symlink** is resolved: its target is the file written (a dangling link creates its
//!   target); the link itself stays.
//! - A **device or FIFO** (`/dev/null`, `/dev/full`, `/dev/stdout`, a named pipe) is never
//!   replaced: the content is written through it, and every write error is reported
//!   (`/dev/full` gives "No space left on device" and a non-zero exit).
//! - A **directory**, a path ending in `/`, or a path under a parent that is a file is an error
//!   naming the path, before any work and without temporary files.
//! - Two outputs of one command that are the same file (same path, another spelling, a symlink
//!   or hard link to it) are refused.
//! - **All or none**: inside a [`transaction`] (every CLI command runs in one) the outputs are
//!   staged and committed together at the end: first the devices and FIFOs are written through
//!   (the writes that can fail), then the temporary files are renamed. On any error no output is
//!   touched, every temporary file is removed and the directories the command created (an
//!   `--out` directory) are removed again when empty.
//!
//! Content for a device is staged in an unlinked temporary file in the system temporary
//! directory (`TMPDIR`), so it costs disk, not memory.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{Seek, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// How an output path is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// A regular file that exists (replaced through a temporary file and a rename).
    Existing,
    /// A file that does not exist yet (created through a temporary file and a rename).
    New,
    /// A character or block device, or a FIFO: written through, never replaced.
    Device,
}

/// An output path resolved under the policy: the file actually written and how.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The path as the user gave it (for messages).
    pub given: PathBuf,
    /// The file written: symlinks resolved (for devices, the path as given, opened through).
    pub target: PathBuf,
    /// What the target is.
    pub kind: OutputKind,
    /// Key identifying the file: (device, inode) of an existing file, else its absolute path.
    key: FileKey,
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum FileKey {
    Inode(u64, u64),
    Path(PathBuf),
}

fn input_err(msg: String) -> Error {
    Error::Output(msg)
}

/// A path's text ends in `/` (or is `.`/`..`): it names a directory, not a file.
fn names_directory(path: &Path) -> bool {
    let s = path.as_os_str().as_encoded_bytes();
    s.is_empty()
        || s.ends_with(b"/")
        || matches!(
            path.components().next_back(),
            Some(Component::CurDir | Component::ParentDir | Component::RootDir) | None
        )
}

/// Lexically absolute form of a path (`.` removed, `..` applied), for paths not yet on disk.
fn absolute_lexical(path: &Path) -> PathBuf {
    let base = if path.is_absolute() {
        PathBuf::new()
    } else {
        std::env::current_dir().unwrap_or_default()
    };
    let mut out = PathBuf::new();
    for c in base.join(path).components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// Key of a file that does not exist yet: its canonical parent (when it exists) and name.
fn new_file_key(path: &Path) -> FileKey {
    let abs = absolute_lexical(path);
    if let (Some(dir), Some(name)) = (abs.parent(), abs.file_name())
        && let Ok(d) = std::fs::canonicalize(dir)
    {
        return FileKey::Path(d.join(name));
    }
    FileKey::Path(abs)
}

#[cfg(unix)]
fn inode_key(m: &std::fs::Metadata) -> FileKey {
    use std::os::unix::fs::MetadataExt;
    FileKey::Inode(m.dev(), m.ino())
}

#[cfg(not(unix))]
fn inode_key(_m: &std::fs::Metadata) -> FileKey {
    FileKey::Path(PathBuf::new())
}

#[cfg(unix)]
fn is_device(ft: &std::fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    ft.is_char_device() || ft.is_block_device() || ft.is_fifo()
}

#[cfg(not(unix))]
fn is_device(_ft: &std::fs::FileType) -> bool {
    false
}

#[cfg(unix)]
fn is_socket(ft: &std::fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    ft.is_socket()
}

#[cfg(not(unix))]
fn is_socket(_ft: &std::fs::FileType) -> bool {
    false
}

/// `access(path, W_OK)`: whether the real user may write the file (root may write anything).
#[cfg(unix)]
fn user_may_write(path: &Path) -> bool {
    use std::os::unix::ffi::OsStrExt;
    let Ok(c) = std::ffi::CString::new(path.as_os_str().as_bytes()) else {
        return false;
    };
    // SAFETY: `c` is a valid NUL-terminated string for the duration of the call.
    unsafe { libc::access(c.as_ptr(), libc::W_OK) == 0 }
}

#[cfg(not(unix))]
fn user_may_write(path: &Path) -> bool {
    std::fs::metadata(path)
        .map(|m| !m.permissions().readonly())
        .unwrap_or(true)
}

/// Follows a chain of symlinks that ends at a missing file (a dangling link): the path to
/// create.
fn follow_dangling(path: &Path) -> Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let t = std::fs::read_link(&p).map_err(|e| Error::io(&p, e))?;
                p = if t.is_absolute() {
                    t
                } else {
                    p.parent().unwrap_or(Path::new("")).join(t)
                };
            }
            _ => return Ok(p),
        }
    }
    Err(input_err(format!(
        "output {}: too many levels of symbolic links",
        path.display()
    )))
}

/// Resolves an output path under the policy (no file is created): refuses directories, paths
/// ending in `/`, parents that are files, sockets and files the user could not write.
pub fn resolve(path: &Path) -> Result<Resolved> {
    if names_directory(path) {
        return Err(input_err(format!(
            "output path `{}` names a directory: give a file name",
            path.display()
        )));
    }
    let given = path.to_path_buf();
    let (target, kind, meta) = match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => {
            return Err(input_err(format!(
                "output path {} is a directory: give a file name",
                path.display()
            )));
        }
        Ok(m) if is_device(&m.file_type()) => (given.clone(), OutputKind::Device, Some(m)),
        Ok(m) if is_socket(&m.file_type()) => {
            return Err(input_err(format!(
                "output path {} is a socket: cannot write a file there",
                path.display()
            )));
        }
        Ok(m) => {
            let t = std::fs::canonicalize(path).map_err(|e| Error::io(path, e))?;
            (t, OutputKind::Existing, Some(m))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            (follow_dangling(path)?, OutputKind::New, None)
        }
        Err(e) if e.raw_os_error() == Some(20) => {
            // ENOTDIR: some parent component is a file.
            return Err(input_err(format!(
                "output path {}: a parent of it is a file, not a directory",
                path.display()
            )));
        }
        Err(e) => return Err(Error::io(path, e)),
    };
    if kind != OutputKind::New && !user_may_write(&target) {
        return Err(input_err(format!(
            "output file {} is not writable by this user: refusing to replace it",
            path.display()
        )));
    }
    if kind == OutputKind::New {
        // The parents must be directories (or missing: they are created).
        let abs = absolute_lexical(&target);
        let mut anc = abs.parent();
        while let Some(a) = anc {
            match std::fs::metadata(a) {
                Ok(m) if m.is_dir() => break,
                Ok(_) => {
                    return Err(input_err(format!(
                        "output path {}: its parent {} is a file, not a directory",
                        path.display(),
                        a.display()
                    )));
                }
                Err(_) => anc = a.parent(),
            }
        }
    }
    let key = match &meta {
        Some(m) => inode_key(m),
        None => new_file_key(&target),
    };
    Ok(Resolved {
        given,
        target,
        kind,
        key,
    })
}

/// One staged output.
#[derive(Debug)]
enum Staged {
    /// A temporary file beside the target, renamed at commit.
    Rename { tmp: PathBuf },
    /// Content for a device, in an unlinked temporary file, written through at commit.
    Through { content: File },
}

#[derive(Debug)]
struct Entry {
    out: Resolved,
    staged: Staged,
}

#[derive(Debug)]
struct Claim {
    key: FileKey,
    flag: Option<String>,
    given: PathBuf,
}

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A command's outputs, committed together ([`OutputSet::commit`]) or not at all (dropping
/// the set without committing removes its temporary files and the directories it created).
#[derive(Debug, Default)]
pub struct OutputSet {
    entries: Vec<Entry>,
    claims: Vec<Claim>,
    created_dirs: Vec<PathBuf>,
}

fn describe(flag: &Option<String>, p: &Path) -> String {
    match flag {
        Some(f) => format!("{f} {}", p.display()),
        None => p.display().to_string(),
    }
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Creates the missing directories above `target`, remembering them (removed again if the
    /// set is not committed).
    fn create_parents(&mut self, target: &Path) -> Result<()> {
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => return Ok(()),
        };
        self.create_dir(&dir)
    }

    /// Creates a directory and its missing parents, remembering those it created (removed
    /// again, when empty, if the set is not committed).
    pub fn create_dir(&mut self, dir: &Path) -> Result<()> {
        let mut missing = Vec::new();
        let mut d = Some(dir);
        while let Some(p) = d.filter(|p| !p.as_os_str().is_empty()) {
            match std::fs::metadata(p) {
                Ok(m) if m.is_dir() => break,
                Ok(_) => {
                    return Err(input_err(format!(
                        "cannot create directory {}: {} is a file, not a directory",
                        dir.display(),
                        p.display()
                    )));
                }
                Err(_) => {
                    missing.push(p.to_path_buf());
                    d = p.parent();
                }
            }
        }
        for p in missing.into_iter().rev() {
            match std::fs::create_dir(&p) {
                Ok(()) => self.created_dirs.push(p),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && p.is_dir() => {}
                Err(e) => return Err(Error::io(&p, e)),
            }
        }
        Ok(())
    }

    /// Checks that `path` can be written under the policy and reserves it for this command
    /// under `flag` (e.g. `--cells`): a second output that is the same file is refused here,
    /// before any heavy work. Missing directories are created (and removed again on failure).
    pub fn claim(&mut self, flag: Option<&str>, path: &Path) -> Result<Resolved> {
        let r = resolve(path)?;
        let flag = flag.map(str::to_string);
        if let Some(c) = self.claims.iter().find(|c| c.key == r.key) {
            let same = c.flag == flag && c.given == r.given;
            if !same {
                return Err(input_err(format!(
                    "outputs {} and {} are the same file: give distinct paths",
                    describe(&c.flag, &c.given),
                    describe(&flag, &r.given)
                )));
            }
            return Ok(r);
        }
        if r.kind != OutputKind::Device {
            self.create_parents(&r.target)?;
            let dir = match r.target.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            if !user_may_write(&dir) {
                return Err(input_err(format!(
                    "cannot write {}: directory {} is not writable by this user",
                    path.display(),
                    dir.display()
                )));
            }
        }
        self.claims.push(Claim {
            key: r.key.clone(),
            flag,
            given: r.given.clone(),
        });
        Ok(r)
    }

    /// Starts staging `path`: resolves it, refuses a second output to the same file, creates
    /// the temporary file. Returns the entry's index and a writer.
    fn begin(&mut self, path: &Path) -> Result<(Resolved, Staged, File)> {
        let r = resolve(path)?;
        if let Some(e) = self.entries.iter().find(|e| e.out.key == r.key) {
            return Err(input_err(format!(
                "outputs {} and {} are the same file: give distinct paths",
                e.out.given.display(),
                r.given.display()
            )));
        }
        match r.kind {
            OutputKind::Device => {
                let (file, tmp) = create_tmp(&std::env::temp_dir(), "device")
                    .map_err(|e| Error::io(std::env::temp_dir(), e))?;
                // Unlinked at once: the content lives as long as the handle.
                let _ = std::fs::remove_file(&tmp);
                let copy = file.try_clone().map_err(|e| Error::io(&tmp, e))?;
                Ok((r, Staged::Through { content: copy }, file))
            }
            OutputKind::Existing | OutputKind::New => {
                self.create_parents(&r.target)?;
                let dir = match r.target.parent() {
                    Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                    _ => PathBuf::from("."),
                };
                let name = r
                    .target
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let (file, tmp) = create_tmp(&dir, &name).map_err(|e| {
                    input_err(format!(
                        "cannot write {}: creating a temporary file in {}: {e}",
                        path.display(),
                        dir.display()
                    ))
                })?;
                if r.kind == OutputKind::Existing
                    && let Err(e) = copy_mode_owner(&r.target, &file)
                {
                    let _ = std::fs::remove_file(&tmp);
                    return Err(Error::io(path, e));
                }
                Ok((r, Staged::Rename { tmp }, file))
            }
        }
    }

    /// Stages one output: `fill` writes its content (buffered). The file is not touched until
    /// [`OutputSet::commit`].
    pub fn write<F>(&mut self, path: &Path, fill: F) -> Result<()>
    where
        F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
    {
        let (r, staged, file) = self.begin(path)?;
        match fill_file(file, fill, &staged) {
            Ok(()) => {
                self.entries.push(Entry { out: r, staged });
                Ok(())
            }
            Err(e) => {
                discard(&staged);
                Err(Error::io(path, e))
            }
        }
    }

    /// The paths staged so far, as given.
    pub fn staged(&self) -> Vec<PathBuf> {
        self.entries.iter().map(|e| e.out.given.clone()).collect()
    }

    /// Commits every staged output: devices and FIFOs are written through first (any write
    /// error aborts the whole set), then the temporary files are renamed over their targets.
    /// Returns the paths written.
    pub fn commit(mut self) -> Result<Vec<PathBuf>> {
        let entries = std::mem::take(&mut self.entries);
        // 1. Write-through outputs: the step that can fail (ENOSPC, EPIPE, EIO).
        let mut failed = None;
        for e in &entries {
            if let Staged::Through { content } = &e.staged
                && let Err(err) = write_through(content, &e.out.target)
            {
                failed = Some(Error::io(&e.out.given, err));
                break;
            }
        }
        if let Some(err) = failed {
            for e in &entries {
                discard(&e.staged);
            }
            return Err(err);
        }
        // 2. Renames (same directory, same file system).
        let mut written = Vec::with_capacity(entries.len());
        let mut result = Ok(());
        for e in &entries {
            if let Staged::Rename { tmp } = &e.staged {
                if result.is_err() {
                    let _ = std::fs::remove_file(tmp);
                    continue;
                }
                if let Err(err) = std::fs::rename(tmp, &e.out.target) {
                    let _ = std::fs::remove_file(tmp);
                    result = Err(Error::io(&e.out.given, err));
                    continue;
                }
            }
            written.push(e.out.given.clone());
        }
        if result.is_ok() {
            // Created directories are kept (they hold the outputs now).
            self.created_dirs.clear();
        }
        result.map(|()| written)
    }
}

impl Drop for OutputSet {
    /// Not committed: removes the temporary files and the (empty) directories the set created.
    fn drop(&mut self) {
        for e in self.entries.drain(..) {
            discard(&e.staged);
        }
        for d in self.created_dirs.drain(..).rev() {
            let _ = std::fs::remove_dir(d);
        }
    }
}

fn discard(staged: &Staged) {
    if let Staged::Rename { tmp } = staged {
        let _ = std::fs::remove_file(tmp);
    }
}

fn create_tmp(dir: &Path, name: &str) -> std::io::Result<(File, PathBuf)> {
    loop {
        let k = TMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.tmp-{}-{k}", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .read(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((f, tmp)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

#[cfg(unix)]
fn copy_mode_owner(original: &Path, tmp: &File) -> std::io::Result<()> {
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(original)?;
    // The owner can only be kept by a privileged process; an ordinary user's file is theirs.
    let _ = std::os::unix::fs::fchown(tmp, Some(m.uid()), Some(m.gid()));
    tmp.set_permissions(m.permissions())
}

#[cfg(not(unix))]
fn copy_mode_owner(original: &Path, tmp: &File) -> std::io::Result<()> {
    tmp.set_permissions(std::fs::metadata(original)?.permissions())
}

fn fill_file<F>(file: File, fill: F, staged: &Staged) -> std::io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let mut w = std::io::BufWriter::new(file);
    fill(&mut w)?;
    w.flush()?;
    let f = w.into_inner().map_err(|e| e.into_error())?;
    if let Staged::Rename { .. } = staged {
        f.sync_all()?;
    }
    Ok(())
}

fn write_through(content: &File, target: &Path) -> std::io::Result<()> {
    let mut src = content.try_clone()?;
    src.rewind()?;
    // No truncation, no creation: the device or FIFO is opened as it is.
    let mut dst = std::fs::OpenOptions::new().write(true).open(target)?;
    std::io::copy(&mut src, &mut dst)?;
    dst.flush()
}

/// The command-wide set of [`transaction`] (shared by all threads: writes from rayon workers
/// join it too).
static AMBIENT: Mutex<Option<(OutputSet, usize)>> = Mutex::new(None);

fn ambient() -> std::sync::MutexGuard<'static, Option<(OutputSet, usize)>> {
    AMBIENT.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs `f` with every [`write_atomic`], [`check_writable`] and [`claim`] staged in one
/// [`OutputSet`], committed when `f` succeeds and discarded when it fails (all or none).
/// Nested calls join the outer transaction.
pub fn transaction<T, E, F>(f: F) -> std::result::Result<T, E>
where
    F: FnOnce() -> std::result::Result<T, E>,
    E: From<Error>,
{
    {
        let mut g = ambient();
        match g.as_mut() {
            Some((_, depth)) => *depth += 1,
            None => *g = Some((OutputSet::new(), 1)),
        }
    }
    let r = f();
    let set = {
        let mut g = ambient();
        match g.as_mut() {
            Some((_, depth)) if *depth > 1 => {
                *depth -= 1;
                None
            }
            _ => g.take().map(|(s, _)| s),
        }
    };
    match (r, set) {
        (Ok(v), Some(set)) => {
            set.commit()?;
            Ok(v)
        }
        (r, _) => r, // on error the set is dropped: temporaries and new directories removed
    }
}

/// Writes a file under the output policy: the content goes to a temporary sibling, renamed
/// over `path` only when `fill` succeeded, so a failed run never leaves a partial file behind;
/// devices and FIFOs are written through; symlinks are followed. Inside a [`transaction`] the
/// file is only staged, and committed with the command's other outputs.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    // Stage under the lock, fill without it (fill may be long), then record.
    let begun = {
        let mut g = ambient();
        match g.as_mut() {
            Some((set, _)) => Some(set.begin(path)?),
            None => None,
        }
    };
    match begun {
        Some((r, staged, file)) => match fill_file(file, fill, &staged) {
            Ok(()) => {
                let mut g = ambient();
                match g.as_mut() {
                    Some((set, _)) => {
                        set.entries.push(Entry { out: r, staged });
                        Ok(())
                    }
                    None => {
                        discard(&staged);
                        Err(Error::Internal(format!(
                            "the output transaction ended while {} was written",
                            path.display()
                        )))
                    }
                }
            }
            Err(e) => {
                discard(&staged);
                Err(Error::io(path, e))
            }
        },
        None => {
            let mut set = OutputSet::new();
            set.write(path, fill)?;
            set.commit().map(|_| ())
        }
    }
}

/// Checks before heavy work that `path` can be written under the policy (see the module
/// docs); missing directories are created. Leaves no file behind. Inside a [`transaction`]
/// the path is also reserved, so the same file given twice is refused early (see [`claim`]).
pub fn check_writable(path: &Path) -> Result<()> {
    claim_inner(None, path)
}

/// [`check_writable`] for the output of flag `flag` (e.g. `--cells`): inside a
/// [`transaction`], a second output that is the same file is refused, naming both flags.
pub fn claim(flag: &str, path: &Path) -> Result<()> {
    claim_inner(Some(flag), path)
}

fn claim_inner(flag: Option<&str>, path: &Path) -> Result<()> {
    let mut g = ambient();
    match g.as_mut() {
        Some((set, _)) => set.claim(flag, path).map(|_| ()),
        None => {
            let mut set = OutputSet::new();
            let r = set.claim(flag, path).map(|_| ());
            // Keep the directories created (as before: `out/...` paths are prepared early).
            set.created_dirs.clear();
            r
        }
    }
}

/// Creates an output directory (and missing parents) for a command's outputs; inside a
/// [`transaction`] the directories created are removed again if the command fails.
pub fn create_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(input_err(format!(
            "output directory {} is a file, not a directory",
            dir.display()
        )));
    }
    let mut g = ambient();
    match g.as_mut() {
        Some((set, _)) => set.create_dir(dir),
        None => {
            let mut set = OutputSet::new();
            let r = set.create_dir(dir);
            set.created_dirs.clear();
            r
        }
    }
}

/// The file `<stem>.<ext>`: the extension is appended (a stem such as `sphere_z0.04` keeps its
/// dot), except that a stem already ending in `.png` or `.svg` has that suffix replaced.
pub fn figure_path(stem: &Path, ext: &str) -> PathBuf {
    let base = match stem.extension().and_then(|e| e.to_str()) {
        Some("png" | "svg") => stem.with_extension(""),
        _ => stem.to_path_buf(),
    };
    let mut s = base.into_os_string();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Checks a figure stem (`--png`, `--figure`, `--plot`): it must name a file (not end in `/`,
/// not be a directory); both `<stem>.png` and `<stem>.svg` are claimed under `flag`.
pub fn claim_figure(flag: &str, stem: &Path) -> Result<()> {
    if names_directory(stem) || stem.is_dir() {
        return Err(input_err(format!(
            "invalid {flag} {}: a figure stem names a file (PNG and SVG are written as \
             <stem>.png and <stem>.svg), not a directory",
            stem.display()
        )));
    }
    claim(flag, &figure_path(stem, "png"))?;
    claim(flag, &figure_path(stem, "svg"))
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

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("voronet-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn leftovers(d: &Path) -> Vec<String> {
        std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect()
    }

    #[test]
    fn set_is_all_or_none() {
        let d = dir("all");
        let a = d.join("a.txt");
        let b = d.join("sub/b.txt");
        {
            let mut s = OutputSet::new();
            s.write(&a, |w| w.write_all(b"a")).unwrap();
            s.write(&b, |w| w.write_all(b"b")).unwrap();
            // Dropped without commit.
        }
        assert!(!a.exists() && !b.exists());
        assert!(!d.join("sub").exists(), "created directory removed");
        assert!(leftovers(&d).is_empty());
        let mut s = OutputSet::new();
        s.write(&a, |w| w.write_all(b"a")).unwrap();
        s.write(&b, |w| w.write_all(b"b")).unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "b");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn failed_fill_leaves_nothing() {
        let d = dir("fail");
        let a = d.join("a.txt");
        std::fs::write(&a, "old").unwrap();
        let r = write_atomic(&a, |w| {
            w.write_all(b"new")?;
            Err(std::io::Error::other("boom"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old");
        assert!(leftovers(&d).is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn same_file_twice_is_refused() {
        let d = dir("same");
        let a = d.join("a.txt");
        let mut s = OutputSet::new();
        s.write(&a, |w| w.write_all(b"1")).unwrap();
        let other = d.join(".").join("a.txt");
        let e = s.write(&other, |w| w.write_all(b"2")).unwrap_err();
        assert!(e.to_string().contains("same file"), "{e}");
        let mut s = OutputSet::new();
        s.claim(Some("--cells"), &a).unwrap();
        let e = s.claim(Some("--faces"), &a).unwrap_err().to_string();
        assert!(e.contains("--cells") && e.contains("--faces"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn mode_kept_symlink_followed() {
        use std::os::unix::fs::PermissionsExt;
        let d = dir("mode");
        let a = d.join("a.txt");
        std::fs::write(&a, "old").unwrap();
        std::fs::set_permissions(&a, std::fs::Permissions::from_mode(0o600)).unwrap();
        let link = d.join("link.txt");
        std::os::unix::fs::symlink("a.txt", &link).unwrap();
        write_atomic(&link, |w| w.write_all(b"new")).unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new");
        let mode = std::fs::metadata(&a).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        // A dangling link creates its target.
        let dl = d.join("dangling");
        std::os::unix::fs::symlink("made.txt", &dl).unwrap();
        write_atomic(&dl, |w| w.write_all(b"x")).unwrap();
        assert_eq!(std::fs::read_to_string(d.join("made.txt")).unwrap(), "x");
        assert!(leftovers(&d).is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn directories_refused() {
        let d = dir("dirs");
        for p in [d.clone(), d.join("x/"), PathBuf::from(".")] {
            let e = resolve(&p).unwrap_err().to_string();
            assert!(e.contains("directory"), "{e}");
            assert!(write_atomic(&p, |w| w.write_all(b"x")).is_err());
        }
        std::fs::write(d.join("file"), "").unwrap();
        let e = resolve(&d.join("file/sub.txt")).unwrap_err().to_string();
        assert!(e.contains("not a directory"), "{e}");
        let e = resolve(&d.join("file/deeper/sub.txt"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a directory"), "{e}");
        assert!(leftovers(&d).is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }
}
