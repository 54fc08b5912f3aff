//! Flags shared by several commands: seeds and box, threads, progress bars.

use anyhow::Context;
use std::path::PathBuf;
use voronet::tessellate::Domain;

/// Seeds and box: Poisson seeds (`--seeds N --seed K`) or a points file, in [0, side]^3.
#[derive(Debug, Clone, clap::Args)]
pub struct SeedArgs {
    /// Number of Poisson seeds.
    #[arg(long, default_value_t = 1000, conflicts_with = "points")]
    pub seeds: usize,
    /// RNG seed for the Poisson seeds.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Read seeds from a file: lines `x y z` (whitespace or CSV; `#` comments).
    #[arg(long)]
    pub points: Option<PathBuf>,
    /// Side of the cube [0, side]^3.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub side: f64,
    /// Periodic box (in x, y and z) instead of walls.
    #[arg(long)]
    pub periodic: bool,
}

impl SeedArgs {
    /// The box and the seeds (validated later by the library).
    pub fn load(&self) -> anyhow::Result<(Domain, Vec<[f64; 3]>)> {
        let domain = self.domain()?;
        let seeds = match &self.points {
            Some(p) => {
                let text = voronet::input::read_text(p).context("reading the --points file")?;
                voronet::seeds::read_points(&text, p, &domain)?
            }
            None => voronet::seeds::try_poisson(self.poisson_count()?, &domain, self.seed)?,
        };
        domain.validate(&seeds)?;
        Ok((domain, seeds))
    }

    /// The Poisson seed count (`--seeds`), at least one.
    pub fn poisson_count(&self) -> anyhow::Result<usize> {
        if self.seeds == 0 {
            anyhow::bail!("invalid --seeds 0: at least one seed is needed");
        }
        Ok(self.seeds)
    }

    /// The box (`--side`, `--periodic`), checked.
    pub fn domain(&self) -> anyhow::Result<Domain> {
        voronet::limits::side("--side", self.side)?;
        Ok(Domain::cube(self.side, self.periodic)?)
    }

    /// The parameters as JSON (for manifests and summaries).
    pub fn parameters(&self, domain: &Domain, n: usize) -> serde_json::Value {
        serde_json::json!({
            "seeds": n,
            "rng_seed": if self.points.is_none() { Some(self.seed) } else { None },
            "points": self.points.as_ref().map(|p| p.display().to_string()),
            "side": self.side,
            "periodic": domain.periodic,
        })
    }

    /// Header lines echoing the parameters into output files.
    pub fn header_lines(&self, domain: &Domain, n: usize) -> Vec<String> {
        vec![
            format!("voronet {} tessellate", env!("CARGO_PKG_VERSION")),
            format!("parameters: {}", self.parameters(domain, n)),
        ]
    }
}

/// The MPI world of a distributed run (feature `mpi`; without it, a type with no value).
#[cfg(feature = "mpi")]
pub type Dist = voronet::distributed::Comm;
/// The MPI world of a distributed run (feature `mpi`; without it, a type with no value).
#[cfg(not(feature = "mpi"))]
#[derive(Debug)]
pub enum Dist {}

/// A rayon pool with `threads` workers (default: rayon's choice, which respects
/// RAYON_NUM_THREADS).
pub fn pool(threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = voronet::limits::threads(threads)? {
        b = b.num_threads(t);
    }
    Ok(b.build()?)
}

/// A progress bar on stderr, hidden when `show` is false.
pub fn progress_bar(show: bool, len: u64, what: &str) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {what} ({{eta}})"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// An output directory written all or nothing: files go to a hidden staging directory inside
/// it, and are renamed into place by [`StagedDir::commit`]; on an error (drop without commit)
/// the staging directory is removed, and so is the output directory if this run created it.
pub struct StagedDir {
    dir: PathBuf,
    tmp: PathBuf,
    created: bool,
    committed: bool,
}

impl StagedDir {
    /// Prepares `dir` (created if missing; an existing non-directory is an error).
    pub fn new(dir: &std::path::Path) -> anyhow::Result<StagedDir> {
        if dir.exists() && !dir.is_dir() {
            anyhow::bail!(
                "output directory {} exists and is not a directory",
                dir.display()
            );
        }
        let created = !dir.exists();
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("creating output directory {}: {e}", dir.display()))?;
        let tmp = dir.join(format!(".voronet-staging-{}", std::process::id()));
        if let Err(e) = std::fs::create_dir_all(&tmp) {
            if created {
                let _ = std::fs::remove_dir(dir);
            }
            anyhow::bail!("cannot write in output directory {}: {e}", dir.display());
        }
        Ok(StagedDir {
            dir: dir.to_path_buf(),
            tmp,
            created,
            committed: false,
        })
    }

    /// Where the run writes its files.
    pub fn path(&self) -> &std::path::Path {
        &self.tmp
    }

    /// Moves every staged file into the output directory.
    pub fn commit(mut self) -> anyhow::Result<()> {
        let entries: Vec<_> = std::fs::read_dir(&self.tmp)?.collect::<std::io::Result<Vec<_>>>()?;
        for e in entries {
            let to = self.dir.join(e.file_name());
            std::fs::rename(e.path(), &to)
                .map_err(|err| anyhow::anyhow!("moving {} into place: {err}", to.display()))?;
        }
        let _ = std::fs::remove_dir(&self.tmp);
        self.committed = true;
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
            if self.created {
                let _ = std::fs::remove_dir(&self.dir);
            }
        }
    }
}
