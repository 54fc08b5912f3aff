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
    match cli::main() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("voronet: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
