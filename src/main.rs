//! Thin binary over the voronet library.
mod cli;

fn main() -> std::process::ExitCode {
    // Rust ignores SIGPIPE, so printing into a closed pipe (`voronet ... | head`) would panic;
    // the default action ends the process quietly instead, as for other Unix tools.
    #[cfg(unix)]
    // SAFETY: setting a signal disposition to SIG_DFL before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // A fixed mmap threshold (glibc): allocations of 1 MiB or more are mapped and returned to
    // the system when freed. The Delaunay-dual engine allocates and frees a triangulation per
    // chunk (about 10 MB each); with glibc's default, adaptive threshold those come from the
    // heap after the first free and the heap keeps the freed space, fragmented: measured, the
    // streaming peak at 200,000 seeds was 50.4 MB against 32.1 MB with this setting
    // (docs/engine.md, "Session 12"). Outputs do not depend on it.
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: a malloc tuning parameter, set before any thread is started or memory is held.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 1 << 20);
    }
    match cli::main() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("voronet: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
