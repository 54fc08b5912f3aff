//! Issue 14: every command survives hostile input. Each case runs the binary and checks the
//! exit code, the message (flag or file:line and the value typed) and the state of the output
//! paths (device untouched, read-only file untouched, no temporary file left, all or none).
//! The last test feeds random hostile flag values to every subcommand (proptest) under a 2 GB
//! address-space limit.
#![cfg(unix)]

use std::io::Read;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const FIX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures");

fn fixture(p: &str) -> String {
    format!("{FIX}/{p}")
}

/// A fresh, empty directory for one test, removed when the test ends (pass or fail).
struct TmpDir(PathBuf);

impl std::ops::Deref for TmpDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TmpDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TmpDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn tmp(tag: &str) -> TmpDir {
    let d = std::env::temp_dir().join(format!("voronet-hostile-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    TmpDir(d)
}

struct Run {
    /// Exit code (None: killed by a signal or by the timeout).
    code: Option<i32>,
    signal: Option<i32>,
    timed_out: bool,
    stdout: String,
    stderr: String,
}

impl std::fmt::Debug for Run {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "code {:?} signal {:?} timed out {}\nstderr: {}\nstdout: {}",
            self.code,
            self.signal,
            self.timed_out,
            self.stderr,
            &self.stdout[..self.stdout.len().min(400)]
        )
    }
}

#[derive(Default, Clone, Copy)]
struct Limits {
    /// RLIMIT_AS in bytes.
    address_space: Option<u64>,
    /// Run as this uid (and gid).
    uid: Option<u32>,
    timeout_s: Option<u64>,
}

/// A copy of the binary in a directory of mode 0755 under the system temp directory, made once
/// per test process. The directory is named for the build's binary path, so repeated runs of one
/// build reuse it instead of leaving a 100+ MB copy per run; the copy is written under a
/// process-unique name and renamed into place, which is atomic for concurrent test processes
/// (a running copy keeps its inode).
fn executable_for_others() -> std::path::PathBuf {
    use std::hash::{Hash, Hasher};
    static P: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    P.get_or_init(|| {
        let src = env!("CARGO_BIN_EXE_voronet");
        let mut h = std::collections::hash_map::DefaultHasher::new();
        src.hash(&mut h);
        let d = std::env::temp_dir().join(format!("voronet-hostile-bin-{:016x}", h.finish()));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o755)).unwrap();
        let part = d.join(format!("voronet.{}.part", std::process::id()));
        std::fs::copy(src, &part).unwrap();
        std::fs::set_permissions(&part, std::fs::Permissions::from_mode(0o755)).unwrap();
        let exe = d.join("voronet");
        std::fs::rename(&part, &exe).unwrap();
        exe
    })
    .clone()
}

fn run_in(dir: &Path, args: &[&str], lim: Limits) -> Run {
    let out = dir.join(format!(".stdout-{}", std::process::id()));
    let err = dir.join(format!(".stderr-{}", std::process::id()));
    // Another user runs a copy in a world-readable directory: the build directory itself may
    // sit in a folder only its owner can enter (a fresh `mktemp -d` clone).
    let exe = match lim.uid {
        Some(_) => executable_for_others(),
        None => std::path::PathBuf::from(env!("CARGO_BIN_EXE_voronet")),
    };
    let mut cmd = Command::new(exe);
    cmd.args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .env("RAYON_NUM_THREADS", "2");
    if let Some(a) = lim.address_space {
        // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
        unsafe {
            cmd.pre_exec(move || {
                let r = libc::rlimit {
                    rlim_cur: a as libc::rlim_t,
                    rlim_max: a as libc::rlim_t,
                };
                if libc::setrlimit(libc::RLIMIT_AS, &r) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
    }
    if let Some(u) = lim.uid {
        cmd.uid(u).gid(u);
    }
    // ETXTBSY: another test thread may fork while the binary's copy was still open for writing
    // (the descriptor lives in that child until it execs); the exec then succeeds a moment later.
    let mut tries = 0;
    let mut child = loop {
        match cmd.spawn() {
            Err(e) if e.raw_os_error() == Some(libc::ETXTBSY) && tries < 50 => {
                tries += 1;
                std::thread::sleep(Duration::from_millis(20));
            }
            r => break r.expect("spawn voronet"),
        }
    };
    let t0 = Instant::now();
    let limit = Duration::from_secs(lim.timeout_s.unwrap_or(120));
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > limit {
            timed_out = true;
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    use std::os::unix::process::ExitStatusExt;
    let read = |p: &Path| {
        let mut s = Vec::new();
        std::fs::File::open(p).unwrap().read_to_end(&mut s).unwrap();
        let _ = std::fs::remove_file(p);
        String::from_utf8_lossy(&s).into_owned()
    };
    Run {
        code: status.code(),
        signal: status.signal(),
        timed_out,
        stdout: read(&out),
        stderr: read(&err),
    }
}

fn run(dir: &Path, args: &[&str]) -> Run {
    run_in(dir, args, Limits::default())
}

/// Exit 1 with a message holding every needle; no panic.
#[track_caller]
fn fails(r: &Run, needles: &[&str]) {
    assert_eq!(r.code, Some(1), "{r:?}");
    assert!(!r.stderr.contains("panicked"), "{r:?}");
    for n in needles {
        assert!(r.stderr.contains(n), "message lacks {n:?}: {r:?}");
    }
}

#[track_caller]
fn succeeds(r: &Run) {
    assert_eq!(r.code, Some(0), "{r:?}");
}

/// Every file under `d` (recursively) whose name marks a temporary file of the output policy.
fn temp_files(d: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(p) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&p) else {
            continue;
        };
        for e in rd.flatten() {
            let path = e.path();
            if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
                stack.push(path.clone());
            }
            if e.file_name().to_string_lossy().contains(".tmp-") {
                out.push(path);
            }
        }
    }
    out
}

#[track_caller]
fn no_temp_files(d: &Path) {
    let t = temp_files(d);
    assert!(t.is_empty(), "temporary files left: {t:?}");
}

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

fn mkfifo(p: &Path) {
    let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0, "mkfifo");
}

/// A device that fails every write with ENOSPC: as root, a test-made copy of /dev/full
/// (char 1,7) inside `d` (so a bug could only replace the copy); otherwise /dev/full itself,
/// which an unprivileged process cannot replace.
fn full_device(d: &Path) -> PathBuf {
    if is_root() {
        let p = d.join("full");
        let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: valid path; makedev(1, 7) is /dev/full's device number.
        let rc = unsafe { libc::mknod(c.as_ptr(), libc::S_IFCHR | 0o666, libc::makedev(1, 7)) };
        assert_eq!(rc, 0, "mknod of a /dev/full copy");
        p
    } else {
        PathBuf::from("/dev/full")
    }
}

fn is_char_device(p: &Path) -> bool {
    std::fs::symlink_metadata(p)
        .map(|m| m.file_type().is_char_device())
        .unwrap_or(false)
}

// ---------------------------------------------------------------------------------------------
// Output files

#[test]
fn device_is_written_through_and_enospc_is_an_error() {
    let d = tmp("dev");
    let full = full_device(&d);
    let fs = full.to_str().unwrap();
    let r = run(&d, &["tessellate", "--seeds", "50", "--cells", fs]);
    fails(&r, &[fs, "No space left on device"]);
    assert!(is_char_device(&full), "the device was replaced");
    let r = run(&d, &["photometry", "synth", "--n", "100", "--out", fs]);
    fails(&r, &["No space left on device"]);
    assert!(is_char_device(&full));
    no_temp_files(&d);
}

#[test]
fn fifo_is_written_through_not_replaced() {
    let d = tmp("fifo");
    let fifo = d.join("pipe");
    mkfifo(&fifo);
    let f2 = fifo.clone();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::fs::File::open(&f2)
            .unwrap()
            .read_to_string(&mut s)
            .unwrap();
        s
    });
    let r = run(
        &d,
        &[
            "tessellate",
            "--seeds",
            "20",
            "--cells",
            fifo.to_str().unwrap(),
        ],
    );
    succeeds(&r);
    let text = reader.join().unwrap();
    assert!(text.starts_with("# voronet"), "{text}");
    assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), 21);
    let m = std::fs::symlink_metadata(&fifo).unwrap();
    assert!(m.file_type().is_fifo(), "the FIFO was replaced");
    no_temp_files(&d);
}

#[test]
fn symlink_is_resolved_and_mode_kept() {
    let d = tmp("link");
    let real = d.join("real.csv");
    std::fs::write(&real, "old\n").unwrap();
    std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o640)).unwrap();
    std::os::unix::fs::symlink("real.csv", d.join("link.csv")).unwrap();
    succeeds(&run(
        &d,
        &["tessellate", "--seeds", "30", "--cells", "link.csv"],
    ));
    let lm = std::fs::symlink_metadata(d.join("link.csv")).unwrap();
    assert!(lm.file_type().is_symlink(), "the link was replaced");
    let text = std::fs::read_to_string(&real).unwrap();
    assert!(text.contains("id,x,y,z,volume"), "{text}");
    let mode = std::fs::metadata(&real).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o640);
    no_temp_files(&d);
}

#[test]
fn read_only_file_is_refused_for_a_user_who_cannot_write_it() {
    let d = tmp("ro");
    std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o777)).unwrap();
    let ro = d.join("ro.csv");
    std::fs::write(&ro, "keep\n").unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o444)).unwrap();
    // As an unprivileged user (nobody when the tests run as root): refused, untouched.
    let lim = Limits {
        uid: is_root().then_some(65534),
        ..Limits::default()
    };
    let r = run_in(
        &d,
        &["tessellate", "--seeds", "30", "--cells", "ro.csv"],
        lim,
    );
    fails(&r, &["ro.csv", "not writable"]);
    assert_eq!(std::fs::read_to_string(&ro).unwrap(), "keep\n");
    let mode = std::fs::metadata(&ro).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o444);
    no_temp_files(&d);
    if is_root() {
        // Root may write it (as a shell append may): replaced, and the mode stays 0444.
        succeeds(&run(
            &d,
            &["tessellate", "--seeds", "30", "--cells", "ro.csv"],
        ));
        assert!(std::fs::read_to_string(&ro).unwrap().contains("volume"));
        let mode = std::fs::metadata(&ro).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o444);
    }
}

#[test]
fn same_file_twice_is_refused() {
    let d = tmp("same");
    let r = run(
        &d,
        &[
            "tessellate",
            "--seeds",
            "30",
            "--cells",
            "x.csv",
            "--faces",
            "x.csv",
        ],
    );
    fails(&r, &["--cells x.csv", "--faces x.csv", "same file"]);
    assert!(!d.join("x.csv").exists());
    let r = run(
        &d,
        &[
            "tessellate",
            "--seeds",
            "30",
            "--cells",
            "x.csv",
            "--faces",
            "./x.csv",
        ],
    );
    fails(&r, &["same file"]);
    std::fs::write(d.join("y.csv"), "old").unwrap();
    std::os::unix::fs::symlink("y.csv", d.join("ylink")).unwrap();
    let r = run(
        &d,
        &[
            "tessellate",
            "--seeds",
            "30",
            "--cells",
            "y.csv",
            "--faces",
            "ylink",
        ],
    );
    fails(&r, &["same file"]);
    assert_eq!(std::fs::read_to_string(d.join("y.csv")).unwrap(), "old");
    // A figure stem colliding with another output.
    let r = run(
        &d,
        &[
            "lattice",
            "--seeds",
            "20",
            "--pixels",
            "8",
            "--png",
            "v",
            "--volumes",
            "v.png",
        ],
    );
    fails(&r, &["--png", "--volumes", "same file"]);
    assert!(!d.join("v.png").exists() && !d.join("v.svg").exists());
    no_temp_files(&d);
}

#[test]
fn directories_are_refused_without_temp_files() {
    let d = tmp("dirs");
    std::fs::create_dir(d.join("sub")).unwrap();
    let r = run(&d, &["tessellate", "--seeds", "30", "--cells", "sub"]);
    fails(&r, &["sub", "is a directory"]);
    let r = run(&d, &["tessellate", "--seeds", "30", "--cells", "new/"]);
    fails(&r, &["new/", "directory"]);
    assert!(!d.join("new").exists());
    std::fs::write(d.join("file"), "x").unwrap();
    let r = run(
        &d,
        &["tessellate", "--seeds", "30", "--cells", "file/c.csv"],
    );
    fails(&r, &["file/c.csv", "not a directory"]);
    // Figure stems.
    let r = run(
        &d,
        &["lattice", "--seeds", "20", "--pixels", "8", "--png", "t2/"],
    );
    fails(&r, &["--png t2/", "not a directory"]);
    assert!(!d.join("t2").exists());
    let r = run(
        &d,
        &["lattice", "--seeds", "20", "--pixels", "8", "--png", "sub"],
    );
    fails(&r, &["--png sub", "not a directory"]);
    let r = run(
        &d,
        &[
            "lattice", "--seeds", "20", "--pixels", "8", "--png", "file/x",
        ],
    );
    fails(&r, &["file/x.png", "not a directory"]);
    assert_eq!(std::fs::read_dir(d.join("sub")).unwrap().count(), 0);
    no_temp_files(&d);
}

#[test]
fn outputs_are_all_or_none() {
    let d = tmp("all");
    let full = full_device(&d);
    // A failing device output: the regular output is not written (nor replaced).
    let r = run(
        &d,
        &[
            "tessellate",
            "--seeds",
            "30",
            "--cells",
            "ok.csv",
            "--faces",
            full.to_str().unwrap(),
        ],
    );
    fails(&r, &["No space left on device"]);
    assert!(!d.join("ok.csv").exists());
    std::fs::write(d.join("ok.csv"), "old").unwrap();
    let r = run(
        &d,
        &[
            "tessellate",
            "--seeds",
            "30",
            "--faces",
            "ok.csv",
            "--cells",
            full.to_str().unwrap(),
        ],
    );
    fails(&r, &["No space left on device"]);
    assert_eq!(std::fs::read_to_string(d.join("ok.csv")).unwrap(), "old");
    // catalog map: its SVG cannot be written (a directory): no PNG either.
    std::fs::create_dir(d.join("m.svg")).unwrap();
    let r = run(
        &d,
        &[
            "catalog",
            "map",
            &fixture("catalog/sky_sample.csv"),
            "--format",
            "csv",
            "--out",
            "m",
        ],
    );
    fails(&r, &["m.svg", "directory"]);
    assert!(!d.join("m.png").exists());
    // photometry test failing after its --out directory was made: no directory left.
    succeeds(&run(
        &d,
        &["photometry", "synth", "--n", "5", "--out", "s5.csv"],
    ));
    let r = run(
        &d,
        &[
            "photometry",
            "test",
            "--catalog",
            "s5.csv",
            "--out",
            "nd/sub",
        ],
    );
    fails(&r, &["empty"]);
    assert!(!d.join("nd").exists(), "an empty --out directory was left");
    // And a good run commits every output.
    succeeds(&run(
        &d,
        &[
            "tessellate",
            "--seeds",
            "30",
            "--cells",
            "c.csv",
            "--faces",
            "out/f.csv",
        ],
    ));
    assert!(d.join("c.csv").exists() && d.join("out/f.csv").exists());
    no_temp_files(&d);
}

// ---------------------------------------------------------------------------------------------
// Sizes and limits

#[test]
fn size_flags_have_limits_named_in_the_error() {
    let d = tmp("sizes");
    let pa = fixture("points_a.txt");
    let phot = fixture("photometry_sample.csv");
    let mrs = fixture("catalog/2mrs_sample.txt");
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            vec!["volumes", "--seeds", "50", "--nbin", "1000000000"],
            &["--nbin 1000000000", "between 2 and 65534"],
        ),
        (
            vec![
                "paircount",
                "--data",
                &pa,
                "--rmin",
                "0",
                "--rmax",
                "10",
                "--nbins",
                "18446744073709551615",
            ],
            &["--nbins 18446744073709551615", "between 1 and"],
        ),
        (
            vec!["correlate", &pa, "--randoms", "100", "--bins", "1000000000"],
            &["--bins 1000000000", "between 1 and"],
        ),
        (
            vec![
                "photometry",
                "mle",
                "--catalog",
                &phot,
                "--bins",
                "1000000000",
            ],
            &["--bins 1000000000", "between 1 and"],
        ),
        (
            vec![
                "catalog", "latitude", &mrs, "--format", "2mrs-ned", "--strip", "1e-9", "--out",
                "lat",
            ],
            &["--strip 1e-9", "at most"],
        ),
        (
            vec!["volumes", "--seeds", "50", "--lattice", "65536"],
            &["--lattice 65536", "between 2 and"],
        ),
        (
            vec!["lattice", "--seeds", "20", "--pixels", "65536"],
            &["--pixels 65536", "between 2 and"],
        ),
        (
            vec!["section", "slice", "--seeds", "50", "--lattice", "65536"],
            &["--lattice 65536", "between 2 and"],
        ),
        (
            vec!["photometry", "synth", "--n", "1e12", "--out", "s.csv"],
            &["--n 1000000000000", "between 1 and"],
        ),
        (
            vec!["correlate", &pa, "--randoms", "1000000000000"],
            &["--randoms 1000000000000", "between 1 and"],
        ),
        (
            vec![
                "correlate",
                "--simulate",
                "thick-exact",
                "--galaxies",
                "1e12",
            ],
            &["--galaxies 1000000000000", "between 2 and"],
        ),
        (
            vec![
                "photometry",
                "nz",
                "--mag-min",
                "15",
                "--mag-max",
                "16",
                "--steps",
                "1000000000",
            ],
            &["--steps 1000000000", "between 2 and"],
        ),
        (
            vec!["tessellate", "--seeds", "50", "--threads", "100000"],
            &["--threads 100000", "between 1 and 256"],
        ),
        (
            vec![
                "correlate",
                &pa,
                "--randoms",
                "100",
                "--jackknife",
                "1000",
                "--bins",
                "20000",
            ],
            &["--bins 20000", "--jackknife 1000"],
        ),
    ];
    for (args, needles) in &cases {
        let t0 = Instant::now();
        let r = run(&d, args);
        fails(&r, needles);
        assert!(t0.elapsed() < Duration::from_secs(20), "{args:?} was slow");
    }
    assert!(!d.join("s.csv").exists() && !d.join("lat.png").exists());
    no_temp_files(&d);
}

/// A FITS binary table header (primary HDU and BINTABLE of three D columns) for `rows` rows.
fn fits_header(rows: u64) -> Vec<u8> {
    fn block(cards: &[String]) -> Vec<u8> {
        let mut s: String = cards.iter().map(|c| format!("{c:<80}")).collect();
        s += &format!("{:<80}", "END");
        while !s.len().is_multiple_of(2880) {
            s.push(' ');
        }
        s.into_bytes()
    }
    let c = |k: &str, v: &str| format!("{k:<8}= {v:>20}");
    let mut out = block(&[
        c("SIMPLE", "T"),
        c("BITPIX", "8"),
        c("NAXIS", "0"),
        c("EXTEND", "T"),
    ]);
    out.extend(block(&[
        c("XTENSION", "'BINTABLE'"),
        c("BITPIX", "8"),
        c("NAXIS", "2"),
        c("NAXIS1", "24"),
        c("NAXIS2", &rows.to_string()),
        c("PCOUNT", "0"),
        c("GCOUNT", "1"),
        c("TFIELDS", "3"),
        c("TTYPE1", "'X'"),
        c("TFORM1", "'D'"),
        c("TTYPE2", "'Y'"),
        c("TFORM2", "'D'"),
        c("TTYPE3", "'Z'"),
        c("TFORM3", "'D'"),
    ]));
    out
}

#[test]
fn fits_gz_inflation_and_naxis2_are_bounded() {
    use std::io::Write;
    let d = tmp("fitsgz");
    // 10^6 rows (24 MB inflated, a few KB compressed): under a 512 MB address space the budget
    // is 256 MB, which holds at most 958,698 decoded rows.
    let rows = 1_000_000u64;
    let mut gz = flate2::write::GzEncoder::new(
        std::fs::File::create(d.join("big.fits.gz")).unwrap(),
        flate2::Compression::fast(),
    );
    gz.write_all(&fits_header(rows)).unwrap();
    let row: Vec<u8> = [1.0f64, 2.0, 3.0]
        .iter()
        .flat_map(|v| v.to_be_bytes())
        .collect();
    let chunk: Vec<u8> = row.repeat(10_000);
    for _ in 0..rows / 10_000 {
        gz.write_all(&chunk).unwrap();
    }
    gz.write_all(&vec![0u8; (2880 - (24 * rows as usize) % 2880) % 2880])
        .unwrap();
    gz.finish().unwrap();
    let lim = Limits {
        address_space: Some(512 << 20),
        ..Limits::default()
    };
    let args = [
        "paircount",
        "--data",
        "big.fits.gz",
        "--rmin",
        "0",
        "--rmax",
        "1",
        "--nbins",
        "2",
    ];
    let r = run_in(&d, &args, lim);
    fails(&r, &["big.fits.gz", "NAXIS2 = 1000000", "memory budget"]);
    // A gzip bomb: 100 MB of zeros, more than a quarter of the budget.
    let mut gz = flate2::write::GzEncoder::new(
        std::fs::File::create(d.join("bomb.fits.gz")).unwrap(),
        flate2::Compression::fast(),
    );
    let zeros = vec![0u8; 1 << 20];
    for _ in 0..100 {
        gz.write_all(&zeros).unwrap();
    }
    gz.finish().unwrap();
    let args = [
        "paircount",
        "--data",
        "bomb.fits.gz",
        "--rmin",
        "0",
        "--rmax",
        "1",
        "--nbins",
        "2",
    ];
    let r = run_in(&d, &args, lim);
    fails(&r, &["bomb.fits.gz", "inflates to more than"]);
    // Any input file beyond a quarter of the budget is refused before it is read (a sparse
    // 200 MB file: no disk is used).
    let f = std::fs::File::create(d.join("huge.txt")).unwrap();
    f.set_len(200 << 20).unwrap();
    for args in [
        vec!["tessellate", "--points", "huge.txt"],
        vec!["catalog", "info", "huge.txt", "--format", "zcat"],
        vec![
            "paircount",
            "--data",
            "huge.txt",
            "--rmin",
            "0",
            "--rmax",
            "1",
            "--nbins",
            "2",
        ],
    ] {
        let r = run_in(&d, &args, lim);
        fails(&r, &["huge.txt: 209715200 bytes", "memory budget"]);
    }
}

// ---------------------------------------------------------------------------------------------
// Silently wrong results

fn json(r: &Run) -> serde_json::Value {
    succeeds(r);
    serde_json::from_str(&r.stdout).unwrap_or_else(|e| panic!("{e}: {r:?}"))
}

#[test]
fn section_plane_on_a_wall_is_refused_and_inside_is_right() {
    let d = tmp("plane");
    let r = run(
        &d,
        &[
            "section",
            "plane",
            "--seeds",
            "300",
            "--offset=-0.5",
            "--json",
        ],
    );
    fails(&r, &["--offset -0.5", "strictly inside"]);
    let r = run(
        &d,
        &[
            "section", "plane", "--seeds", "300", "--offset", "0.5", "--json",
        ],
    );
    fails(&r, &["--offset 0.5"]);
    for off in ["-0.4999", "0", "0.4999"] {
        let v = json(&run(
            &d,
            &[
                "section", "plane", "--seeds", "300", "--offset", off, "--json",
            ],
        ));
        let area = v["section_area"].as_f64().unwrap();
        assert!((area - 1.0).abs() < 1e-9, "offset {off}: area {area}");
    }
    // Periodic: z = lo is the same plane as z = hi, and allowed.
    let v = json(&run(
        &d,
        &[
            "section",
            "plane",
            "--seeds",
            "300",
            "--periodic",
            "--offset=-0.5",
            "--json",
        ],
    ));
    assert!((v["section_area"].as_f64().unwrap() - 1.0).abs() < 1e-9);
}

#[test]
fn section_slice_tiny_alpha_is_refused_and_small_alpha_is_right() {
    let d = tmp("slice");
    for a in ["1e-9", "1e-20", "1e-100", "0.0009"] {
        let r = run(&d, &["section", "slice", "--seeds", "300", "--alpha", a]);
        fails(&r, &[&format!("--alpha {a}"), "at least 0.001"]);
    }
    let apv = |a: &str| {
        json(&run(
            &d,
            &["section", "slice", "--seeds", "300", "--alpha", a, "--json"],
        ))["area_per_volume"]
            .as_f64()
            .unwrap()
    };
    let (small, ref_) = (apv("0.001"), apv("0.1"));
    assert!((small - ref_).abs() < 1e-5 * ref_, "{small} vs {ref_}");
}

#[test]
fn points_files_decimal_commas_extra_fields_weights() {
    let d = tmp("points");
    let w = |name: &str, text: &[u8]| std::fs::write(d.join(name), text).unwrap();
    w("dc.txt", b"0,1 0,2 0,3\n0.5 0.5 0.5\n");
    w("ex.txt", b"0.5 0.5 0.5\n0.1 0.2 0.3 extra\n");
    w("wabc.txt", b"1 1 1 1\n2 2 2 abc\n3 3 3 1\n");
    w("wneg.txt", b"1 1 1 1\n2 2 2 -1\n3 3 3 1\n");
    w("wmix.txt", b"1 1 1 1\n2 2 2\n3 3 3 1\n");
    w("dup.txt", b"# c\n0.1 0.1 0.1\n0.5 0.5 0.5\n\n0.1 0.1 0.1\n");
    w("out.txt", b"0.1 0.1 0.1\n1.5 0.5 0.5\n");
    w("bad8.txt", b"0.1 0.2 0.3\n0.4 0.5 \xff\n");
    w("bom.txt", b"\xef\xbb\xbf0.1 0.2 0.3\n0.5 0.5 0.5\n");
    fails(
        &run(&d, &["tessellate", "--points", "dc.txt"]),
        &["dc.txt:1:", "decimal commas"],
    );
    fails(
        &run(&d, &["tessellate", "--points", "ex.txt"]),
        &["ex.txt:2:", "found 4", "extra"],
    );
    let corr = |f: &str| {
        run(
            &d,
            &[
                "correlate",
                f,
                "--randoms",
                "50",
                "--rmin",
                "0.1",
                "--rmax",
                "1",
                "--bins",
                "2",
            ],
        )
    };
    fails(&corr("wabc.txt"), &["wabc.txt:2:", "weight", "\"abc\""]);
    fails(&corr("wneg.txt"), &["wneg.txt:2:", "weight -1"]);
    fails(&corr("wmix.txt"), &["wmix.txt:2:", "weight column"]);
    fails(
        &run(&d, &["tessellate", "--points", "dup.txt"]),
        &["dup.txt:5:", "repeats line 2"],
    );
    fails(
        &run(&d, &["tessellate", "--points", "out.txt"]),
        &["out.txt:2:", "x = 1.5", "outside"],
    );
    fails(
        &run(&d, &["tessellate", "--points", "bad8.txt"]),
        &["bad8.txt:2:", "UTF-8", "0xff"],
    );
    let v = json(&run(&d, &["tessellate", "--points", "bom.txt", "--json"]));
    assert_eq!(v["cells"], 2);
}

#[test]
fn nan_and_absurd_parameters_are_refused() {
    let d = tmp("nan");
    let pa = fixture("points_a.txt");
    let zcat = fixture("catalog/zcat_sample.dat");
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            vec![
                "section",
                "plane",
                "--strips",
                "--seeds",
                "50",
                "--strip-width",
                "NaN",
            ],
            &["--strip-width NaN"],
        ),
        (
            vec!["section", "slice", "--seeds", "50", "--r-max", "-1"],
            &["--r-max -1"],
        ),
        (
            vec![
                "section", "sphere", "--seeds", "50", "--z", "0.1", "--h0", "1e-308",
            ],
            &["--h0 1e-308"],
        ),
        (
            vec!["photometry", "flux", "--mag", "15", "--msun", "NaN"],
            &["--msun NaN"],
        ),
        (
            vec!["photometry", "flux", "--mag", "15", "--h0", "1e-308"],
            &["--h0 1e-308"],
        ),
        (
            vec![
                "catalog", "convert", &zcat, "--format", "zcat", "--m-sun", "NaN", "--out", "c.csv",
            ],
            &["--m-sun NaN"],
        ),
        (
            vec![
                "catalog", "info", &zcat, "--format", "zcat", "--z-min", "NaN",
            ],
            &["--z-min NaN"],
        ),
        (
            vec![
                "photometry",
                "nz",
                "--mag-min",
                "15",
                "--mag-max",
                "16",
                "--z-min",
                "NaN",
            ],
            &["--z-min NaN"],
        ),
        (
            vec!["voids", "--ratio", "3", "--kiang-d", "1e308"],
            &["--kiang-d 1e308"],
        ),
        (
            vec!["photometry", "completeness", "--z", "1e308"],
            &["--z 1e308"],
        ),
        (
            vec!["photometry", "completeness", "--abs-min", "NaN"],
            &["--abs-min NaN"],
        ),
        (
            vec!["correlate", &pa, "--randoms", "100", "--h0", "1e-308"],
            &["--h0 1e-308"],
        ),
        (
            vec![
                "paircount",
                "--data",
                &pa,
                "--rmin",
                "0",
                "--rmax",
                "-1",
                "--nbins",
                "5",
            ],
            &["--rmax -1"],
        ),
        (
            vec!["volumes", "--seeds", "50", "--amplify", "NaN"],
            &["--amplify NaN"],
        ),
    ];
    for (args, needles) in &cases {
        fails(&run(&d, args), needles);
    }
    assert!(!d.join("c.csv").exists());
}

#[test]
fn reversed_ranges_empty_catalogs_and_ignored_data_are_refused() {
    let d = tmp("ranges");
    let zcat = fixture("catalog/zcat_sample.dat");
    let pa = fixture("points_a.txt");
    let cone = |extra: &[&str]| {
        let mut a = vec![
            "catalog", "cone", &zcat, "--format", "zcat", "--out", "cone",
        ];
        a.extend_from_slice(extra);
        run(&d, &a)
    };
    fails(
        &cone(&["--dec-min", "10", "--dec-max", "-10"]),
        &["--dec-min 10 --dec-max -10"],
    );
    fails(
        &cone(&["--dec-min", "100"]),
        &["--dec-min 100", "between -90 and 90"],
    );
    fails(
        &cone(&["--ra-min", "400"]),
        &["--ra-min 400", "between 0 and 360"],
    );
    assert!(!d.join("cone.png").exists());
    fails(
        &run(
            &d,
            &[
                "catalog", "info", &zcat, "--format", "zcat", "--z-min", "0.1", "--z-max", "0.01",
            ],
        ),
        &["--z-min 0.1 --z-max 0.01"],
    );
    fails(
        &run(
            &d,
            &[
                "correlate",
                &pa,
                "--randoms",
                "500",
                "--fit-min",
                "50",
                "--fit-max",
                "10",
            ],
        ),
        &["--fit-min 50 --fit-max 10"],
    );
    std::fs::write(d.join("empty.csv"), "ra,dec,z\n").unwrap();
    for sub in ["map", "convert"] {
        let out = if sub == "map" { "m" } else { "e.csv" };
        fails(
            &run(
                &d,
                &["catalog", sub, "empty.csv", "--format", "csv", "--out", out],
            ),
            &["empty.csv", "no galaxies"],
        );
    }
    // Galaxies exist but none pass --z-min.
    fails(
        &run(
            &d,
            &[
                "catalog",
                "map",
                &fixture("catalog/sky_sample.csv"),
                "--format",
                "csv",
                "--z-min",
                "15",
                "--out",
                "m",
            ],
        ),
        &["no galaxies within --z-min/--z-max"],
    );
    assert!(!d.join("m.png").exists() && !d.join("e.csv").exists());
    fails(
        &run(&d, &["correlate", "--simulate", "thick-exact", &pa]),
        &["--simulate", "reads no data", "points_a.txt"],
    );
    fails(
        &run(
            &d,
            &["correlate", "--simulate", "thick-exact", "--randoms", "100"],
        ),
        &["--randoms does not apply to --simulate"],
    );
}

#[test]
fn messages_name_the_flag_and_value() {
    let d = tmp("msgs");
    let pa = fixture("points_a.txt");
    // --randoms: a count in exponent notation works; a word that is no file says so.
    let v = json(&run(
        &d,
        &[
            "correlate",
            &pa,
            "--randoms",
            "2e3",
            "--rmin",
            "1",
            "--rmax",
            "20",
            "--bins",
            "3",
            "--json",
        ],
    ));
    assert_eq!(v["parameters"]["random_points"], 2000);
    fails(
        &run(&d, &["correlate", &pa, "--randoms", "1e6x"]),
        &["--randoms 1e6x", "neither a count", "nor an existing file"],
    );
    // Flat data box for generated randoms.
    std::fs::write(
        d.join("flat.txt"),
        "0.5 0.1 0.1\n0.5 0.2 0.3\n0.5 0.4 0.9\n",
    )
    .unwrap();
    fails(
        &run(
            &d,
            &[
                "correlate",
                "flat.txt",
                "--randoms",
                "100",
                "--rmin",
                "0.01",
                "--rmax",
                "0.5",
            ],
        ),
        &["--randoms 100", "flat in x"],
    );
    // No "file:0:" for a whole-file problem.
    std::fs::write(d.join("nocells.csv"), "# only a comment\n").unwrap();
    let r = run(&d, &["volumes", "--cells", "nocells.csv"]);
    fails(&r, &["nocells.csv: no header row"]);
    assert!(!r.stderr.contains(":0:"), "{r:?}");
    // BOM in a CSV catalog and in a photometry CSV.
    std::fs::write(d.join("bom.csv"), b"\xef\xbb\xbfra,dec,z\n10,10,0.01\n").unwrap();
    let r = run(
        &d,
        &["catalog", "info", "bom.csv", "--format", "csv", "--json"],
    );
    succeeds(&r);
    let mut p = b"\xef\xbb\xbf".to_vec();
    p.extend(std::fs::read(fixture("photometry_sample.csv")).unwrap());
    std::fs::write(d.join("bomp.csv"), p).unwrap();
    succeeds(&run(
        &d,
        &["photometry", "mle", "--catalog", "bomp.csv", "--json"],
    ));
}

#[test]
fn box_distances_and_bins_name_their_flags() {
    let d = tmp("boxes");
    let pa = fixture("points_a.txt");
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        // Extreme box sides used to abort (1e-308: 4.6e18-byte allocation) or fail the engine.
        (
            vec!["tessellate", "--seeds", "40", "--side", "1e-308"],
            &["--side 1e-308", "supported range [2^-128, 2^128]"],
        ),
        (
            vec!["tessellate", "--seeds", "40", "--side", "1e100"],
            &["--side 1e100"],
        ),
        // --amplify 1e308 gave no answer.
        (
            vec!["crosscheck", "--seeds", "20", "--amplify", "1e308"],
            &["--amplify 1e308", "between 1 and 100"],
        ),
        (
            vec!["section", "sphere", "--seeds", "60", "--z", "0.5"],
            &["--z 0.5", "inside the box"],
        ),
        (
            vec!["section", "sphere", "--seeds", "60", "--radius", "0.7"],
            &["--radius 0.7", "inside the box"],
        ),
        (
            vec!["section", "slice", "--seeds", "60", "--r-max", "3"],
            &["--r-max 3", "at most 0.5"],
        ),
        (
            vec!["correlate", &pa, "--randoms", "300", "--periodic", "50"],
            &["--rmax 100 with --periodic 50", "at most half"],
        ),
        (
            vec!["correlate", &pa, "--randoms", "300", "--rmin", "0"],
            &["--rmin 0", "logarithmic bins"],
        ),
        (
            vec!["correlate", &pa, "--randoms", "300", "--rmin", "1e-308"],
            &["--rmin 1e-308"],
        ),
        (
            vec![
                "paircount",
                "--data",
                &pa,
                "--rmin",
                "0",
                "--rmax",
                "5",
                "--nbins",
                "3",
                "--periodic",
                "50",
            ],
            &["points_a.txt:2:", "y = 55.977239", "--periodic 50"],
        ),
        (
            vec![
                "paircount",
                "--data",
                &pa,
                "--rmin",
                "0",
                "--rmax",
                "5",
                "--nbins",
                "65535",
            ],
            &["--nbins 65535", "between 1 and 65534"],
        ),
    ];
    for (args, needles) in &cases {
        fails(&run(&d, args), needles);
    }
    // Inside the limits the same commands work.
    let v = json(&run(
        &d,
        &["tessellate", "--seeds", "40", "--side", "1e-30", "--json"],
    ));
    assert_eq!(v["cells"], 40);
    let v = json(&run(
        &d,
        &[
            "paircount",
            "--data",
            &pa,
            "--rmin",
            "0",
            "--rmax",
            "5",
            "--nbins",
            "65534",
            "--json",
        ],
    ));
    assert_eq!(v["bins"].as_array().unwrap().len(), 65534);
}

// ---------------------------------------------------------------------------------------------
// Random hostile flag values for every subcommand

mod random_flags {
    use super::*;
    use proptest::prelude::*;

    /// Hostile values: non-numbers, infinities, zero, negatives, huge, tiny, and a few sane ones.
    const VALUES: &[&str] = &[
        "NaN",
        "inf",
        "-inf",
        "0",
        "-1",
        "-0.5",
        "1e308",
        "1e-308",
        "18446744073709551615",
        "1e12",
        "abc",
        "",
        "0.5",
        "3",
        "20",
        "1000000000",
    ];

    /// Subcommands with the flags whose values are drawn; `{}` placeholders get the values.
    fn templates() -> Vec<(Vec<String>, Vec<&'static str>)> {
        let pa = fixture("points_a.txt");
        let zcat = fixture("catalog/zcat_sample.dat");
        let sky = fixture("catalog/sky_sample.csv");
        let phot = fixture("photometry_sample.csv");
        let twomrs = fixture("catalog/2mrs_sample.txt");
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        vec![
            (
                s(&["tessellate", "--seeds", "40", "--json"]),
                vec!["--side", "--threads"],
            ),
            (
                s(&["section", "plane", "--seeds", "60", "--json"]),
                vec!["--offset", "--side", "--strip-width", "--r-max"],
            ),
            (
                s(&["section", "slice", "--seeds", "60", "--json"]),
                vec![
                    "--alpha",
                    "--r-min",
                    "--r-max",
                    "--strip-width",
                    "--lattice",
                ],
            ),
            (
                s(&["section", "sphere", "--seeds", "60", "--json"]),
                vec!["--radius", "--z", "--h0"],
            ),
            (
                s(&["volumes", "--seeds", "200", "--json"]),
                vec!["--nbin", "--amplify", "--lattice", "--side"],
            ),
            (
                s(&["voids", "--json"]),
                vec!["--ratio", "--kiang-d", "--survey-volume", "--mean-volume"],
            ),
            (
                s(&["lattice", "--seeds", "20", "--json"]),
                vec!["--pixels", "--side", "--amplify"],
            ),
            (
                s(&["crosscheck", "--seeds", "20", "--json"]),
                vec!["--pixels", "--amplify"],
            ),
            (
                s(&["paircount", "--data", &pa, "--json"]),
                vec!["--rmin", "--rmax", "--nbins", "--periodic", "--refine"],
            ),
            (
                s(&["correlate", &pa, "--randoms", "300", "--json"]),
                vec![
                    "--rmin",
                    "--rmax",
                    "--bins",
                    "--jackknife",
                    "--fit-min",
                    "--fit-max",
                    "--randoms",
                ],
            ),
            (
                s(&[
                    "correlate",
                    &sky,
                    "--format",
                    "csv",
                    "--randoms",
                    "300",
                    "--json",
                ]),
                vec!["--h0", "--bins", "--rmin", "--rmax"],
            ),
            (
                s(&["photometry", "flux", "--json"]),
                vec!["--mag", "--h0", "--msun", "--alpha", "--ml-c", "--ml-a"],
            ),
            (
                s(&["photometry", "zmax", "--json"]),
                vec!["--mag-min", "--mag-max", "--mstar", "--phi-star"],
            ),
            (
                s(&[
                    "photometry",
                    "nz",
                    "--mag-min",
                    "15",
                    "--mag-max",
                    "16",
                    "--json",
                ]),
                vec!["--z-min", "--z-max", "--steps", "--h"],
            ),
            (
                s(&["photometry", "mle", "--catalog", &phot, "--json"]),
                vec!["--z-min", "--z-max", "--bins", "--mag-min"],
            ),
            (
                s(&["photometry", "completeness", "--json"]),
                vec!["--mag-limit", "--abs-min", "--abs-max", "--z"],
            ),
            (
                s(&["photometry", "synth", "--out", "synth.csv"]),
                vec!["--n", "--mag-min", "--mag-max", "--z-min", "--z-max"],
            ),
            (
                s(&["catalog", "info", &zcat, "--format", "zcat", "--json"]),
                vec!["--z-min", "--z-max", "--h0", "--m-sun"],
            ),
            (
                s(&[
                    "catalog", "cone", &zcat, "--format", "zcat", "--out", "cone", "--json",
                ]),
                vec!["--ra-min", "--ra-max", "--dec-min", "--dec-max", "--cone-z"],
            ),
            (
                s(&[
                    "catalog", "latitude", &sky, "--format", "csv", "--out", "lat", "--json",
                ]),
                vec!["--strip", "--b-cut", "--norm-b"],
            ),
            (
                s(&[
                    "catalog", "convert", &sky, "--format", "csv", "--out", "conv.csv",
                ]),
                vec!["--h0", "--m-sun", "--z-min"],
            ),
            (
                s(&[
                    "catalog", "map", &sky, "--format", "csv", "--out", "map", "--json",
                ]),
                vec!["--h0", "--z-min", "--z-max", "--m-sun"],
            ),
            (
                s(&[
                    "correlate",
                    "--simulate",
                    "thick-exact",
                    "--galaxies",
                    "500",
                    "--bins",
                    "5",
                    "--json",
                ]),
                vec!["--galaxies", "--rmin", "--rmax", "--bins", "--fit-min"],
            ),
            (
                s(&["photometry", "test", "--catalog", &phot, "--out", "ptest"]),
                vec!["--h0", "--msun", "--alpha", "--mstar"],
            ),
            (
                s(&[
                    "simulate",
                    "2dfgrs",
                    "--seeds",
                    "1500",
                    "--galaxies",
                    "300",
                    "--json",
                    "--out",
                    "sim2df",
                ]),
                vec![
                    "--z-min",
                    "--z-max",
                    "--alpha",
                    "--strip-width",
                    "--mag-min",
                    "--band-max",
                    "--sigma",
                    "--shells",
                    "--galaxies",
                    "--side",
                ],
            ),
            (
                s(&[
                    "simulate", "allsky", "--seeds", "1500", "--format", "2mrs-ned", "--like",
                    &twomrs, "--json", "--out", "simall",
                ]),
                vec!["--z-max", "--shells", "--strip", "--p-radio", "--amplify"],
            ),
        ]
    }

    /// Tokens of a text that are NaN or infinite numbers.
    fn bad_numbers(text: &str) -> Vec<String> {
        text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '.'))
            .filter(|t| matches!(t.to_ascii_lowercase().as_str(), "nan" | "inf" | "-inf"))
            .map(str::to_string)
            .collect()
    }

    /// Output files written by a run (CSV and text outputs of the templates).
    fn written_text(dir: &Path) -> String {
        let mut s = String::new();
        for name in ["synth.csv", "conv.csv"] {
            if let Ok(t) = std::fs::read_to_string(dir.join(name)) {
                s += &t;
            }
            let _ = std::fs::remove_file(dir.join(name));
        }
        s
    }

    proptest! {
        // A fixed seed, so that CI runs are reproducible; VORONET_PROPTEST_SEED=N explores others.
        #![proptest_config(ProptestConfig {
            cases: 160,
            failure_persistence: None,
            rng_seed: proptest::test_runner::RngSeed::Fixed(
                std::env::var("VORONET_PROPTEST_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(14),
            ),
            ..ProptestConfig::default()
        })]

        #[test]
        fn no_panic_no_nan_bounded_memory(
            t in 0usize..26,
            picks in proptest::collection::vec((0usize..8, 0usize..VALUES.len()), 1..3),
        ) {
            let d = tmp("prop");
            let tpl = templates();
            let (base, flags) = &tpl[t % tpl.len()];
            let mut args: Vec<String> = base.clone();
            let mut used = Vec::new();
            for (f, v) in &picks {
                let flag = flags[f % flags.len()];
                if used.contains(&flag) {
                    continue;
                }
                used.push(flag);
                args.push(format!("{flag}={}", VALUES[*v]));
            }
            let argv: Vec<&str> = args.iter().map(String::as_str).collect();
            let r = run_in(&d, &argv, Limits {
                address_space: Some(2 << 30),
                timeout_s: Some(30),
                ..Limits::default()
            });
            prop_assert!(!r.timed_out, "no answer in 30 s: {:?}\n{:?}", argv, r);
            prop_assert!(r.signal.is_none(), "killed by signal (abort?): {:?}\n{:?}", argv, r);
            prop_assert!(matches!(r.code, Some(0..=2)), "{:?}\n{:?}", argv, r);
            prop_assert!(!r.stderr.contains("panicked"), "{:?}\n{:?}", argv, r);
            let files = written_text(&d);
            if r.code == Some(0) {
                let bad = bad_numbers(&r.stdout);
                prop_assert!(bad.is_empty(), "exit 0 with {:?} in stdout: {:?}\n{:?}", bad, argv, r);
                let bad = bad_numbers(&files);
                prop_assert!(bad.is_empty(), "exit 0 with {:?} in an output file: {:?}", bad, argv);
            }
            no_temp_files(&d);
            let _ = std::fs::remove_dir_all(&d);
        }
    }
}
