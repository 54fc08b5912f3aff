//! `voronet paper`: the paper's reproduction.

use std::path::PathBuf;

/// Arguments of `voronet paper`.
#[derive(Debug, clap::Args)]
pub struct PaperArgs {
    /// Output directory.
    #[arg(long, default_value = "out/paper")]
    pub out: PathBuf,
    /// Base RNG seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Reduced sizes for a fast smoke run.
    #[arg(long)]
    pub quick: bool,
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run(a: PaperArgs, progress: bool) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_body(a, progress))
}

fn run_body(a: PaperArgs, progress: bool) -> anyhow::Result<()> {
    let ctx = voronet::paper::PaperContext::new(a.out, a.seed, a.quick, progress);
    let report = voronet::paper::run(&ctx)?;
    eprintln!(
        "wrote {} files to {}",
        report.outputs.len(),
        ctx.out_dir.display()
    );
    Ok(())
}
