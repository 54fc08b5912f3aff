//! Thin binary over the voronet library.
mod cli;

fn main() -> std::process::ExitCode {
    match cli::main() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("voronet: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
