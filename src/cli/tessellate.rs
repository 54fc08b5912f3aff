//! `voronet tessellate`: the exact Voronoi tessellation of Poisson or given seeds.

use super::common::{SeedArgs, progress_bar};
use std::path::PathBuf;
use voronet::tessellate::{self, Options, Tessellation};

/// Arguments of `voronet tessellate`.
#[derive(Debug, clap::Args)]
pub struct TessellateArgs {
    #[command(flatten)]
    pub seeds: SeedArgs,
    /// Write per-cell results (id, volume, centroid, area, faces, ...) to this CSV file.
    #[arg(long)]
    pub cells: Option<PathBuf>,
    /// Write every face once (owner, neighbour, area, plane, polygon) to this CSV file.
    #[arg(long)]
    pub faces: Option<PathBuf>,
    /// Streaming mode: no faces kept in memory (incompatible with --faces); without --cells,
    /// not even per-cell records.
    #[arg(long, conflicts_with = "faces")]
    pub stream: bool,
    /// Print one JSON summary object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores; RAYON_NUM_THREADS is respected).
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub threads: Option<usize>,
    /// The cell engine: `clip` (default) or `delaunay` (opt-in: the dual of an exact Delaunay
    /// triangulation per chunk of the box, the chunks on --threads; every mode; docs/engine.md).
    #[arg(long, value_enum, default_value_t = Engine::Clip)]
    pub engine: Engine,
    /// Distributed runs (under mpirun): the first halo width in grid blocks of about two
    /// seeds (default 3); widened automatically until every cell is certified.
    #[cfg(feature = "mpi")]
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub halo: Option<usize>,
    /// Distributed runs: every rank writes its own cells and faces (`--cells a.csv` becomes
    /// `a.rank<R>.csv` per rank R) and rank 0 writes this JSON manifest of the parts, instead
    /// of rank 0 assembling one file.
    #[cfg(feature = "mpi")]
    #[arg(long, value_name = "MANIFEST")]
    pub per_rank: Option<std::path::PathBuf>,
}

/// The cell engine of `voronet tessellate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Engine {
    /// The clipping engine (every mode, every thread count).
    Clip,
    /// The Delaunay-dual engine (the same cells and faces; the box triangulated by chunks, in parallel).
    Delaunay,
}

impl From<Engine> for tessellate::Engine {
    fn from(e: Engine) -> tessellate::Engine {
        match e {
            Engine::Clip => tessellate::Engine::Clip,
            Engine::Delaunay => tessellate::Engine::Delaunay,
        }
    }
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run(
    a: TessellateArgs,
    progress: bool,
    dist: Option<&super::common::Dist>,
) -> anyhow::Result<()> {
    if a.engine == Engine::Delaunay && dist.is_some() {
        anyhow::bail!(
            "--engine delaunay runs in one process; distributed runs use the clipping engine"
        );
    }
    #[cfg(feature = "mpi")]
    if let Some(comm) = dist {
        return super::distributed::tessellate(a, progress, comm);
    }
    #[cfg(feature = "mpi")]
    if let Some(m) = &a.per_rank {
        anyhow::bail!(
            "invalid --per-rank {}: per-rank files are written by a distributed run (under mpirun); one process writes --cells and --faces whole",
            m.display()
        );
    }
    #[cfg(not(feature = "mpi"))]
    if let Some(d) = dist {
        match *d {}
    }
    voronet::output::transaction(|| run_body(a, progress))
}

fn run_body(a: TessellateArgs, progress: bool) -> anyhow::Result<()> {
    for (flag, p) in [("--cells", &a.cells), ("--faces", &a.faces)] {
        if let Some(p) = p {
            voronet::output::claim(flag, p)?;
        }
    }
    let (domain, seeds) = a.seeds.load()?;
    let pool = super::common::pool(a.threads)?;
    let threads = pool.current_num_threads();
    let bar = progress_bar(progress, seeds.len() as u64, "cells");
    let cb = |n: usize| bar.set_position(n as u64);
    let opts = Options {
        progress: Some(&cb),
        engine: a.engine.into(),
    };
    let t0 = std::time::Instant::now();
    let (cells, summary, tess) = if a.stream && a.cells.is_none() {
        let summary = pool.install(|| tessellate::summary_only(&domain, &seeds, &opts))?;
        (Vec::new(), summary, None)
    } else if a.stream {
        let (cells, summary) =
            pool.install(|| tessellate::cell_statistics(&domain, &seeds, &opts))?;
        (cells, summary, None)
    } else {
        let t = pool.install(|| Tessellation::new(&domain, &seeds, &opts))?;
        let s = t.summary();
        (Vec::new(), s, Some(t))
    };
    let elapsed = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let cells: &[tessellate::CellRecord] = match &tess {
        Some(t) => &t.cells,
        None => &cells,
    };
    let header = a.seeds.header_lines(&domain, seeds.len());
    if let Some(path) = &a.cells {
        write_cells(path, &header, cells, &seeds)?;
    }
    if let (Some(path), Some(t)) = (&a.faces, &tess) {
        write_faces(
            path,
            &header,
            t.faces.iter().enumerate().map(|(k, f)| FaceRow {
                id: k,
                owner: f.owner,
                neighbor: f.neighbor(),
                shift: f.shift,
                area: f.area,
                normal: t.face_normal(k),
                offset: t.face_offset(k),
                vertices: t.face_vertices(k).iter(),
            }),
        )?;
    }
    let bytes = tess
        .as_ref()
        .map(|t| t.bytes())
        .unwrap_or(std::mem::size_of_val(cells));
    let faces_stored = tess.as_ref().map(|t| t.faces.len());
    let out = summary_json(
        &a,
        &domain,
        seeds.len(),
        &summary,
        faces_stored,
        bytes,
        elapsed,
        threads,
    );
    report(&a, &out, &summary, elapsed, threads)
}

/// A face row of the faces CSV (`V`: the polygon's vertices in order).
pub(super) struct FaceRow<V> {
    /// The face id (single-process face order).
    pub id: usize,
    pub owner: u32,
    pub neighbor: tessellate::Neighbor,
    pub shift: [i8; 3],
    pub area: f64,
    pub normal: [f64; 3],
    pub offset: f64,
    pub vertices: V,
}

/// Writes the cells CSV (records in seed order).
pub(super) fn write_cells(
    path: &std::path::Path,
    header: &[String],
    cells: &[tessellate::CellRecord],
    seeds: &[[f64; 3]],
) -> anyhow::Result<()> {
    write_cell_rows(
        path,
        header,
        cells.iter().map(|c| (c, seeds[c.id as usize])),
    )
}

/// Writes the cells CSV from (cell, its seed) rows, in the rows' order.
pub(super) fn write_cell_rows<'a>(
    path: &std::path::Path,
    header: &[String],
    rows: impl Iterator<Item = (&'a tessellate::CellRecord, [f64; 3])>,
) -> anyhow::Result<()> {
    voronet::output::write_atomic(path, |w| {
        for h in header {
            writeln!(w, "# {h}")?;
        }
        writeln!(w, "id,x,y,z,volume,cx,cy,cz,area,faces,vertices,edges")?;
        for (c, s) in rows {
            writeln!(
                w,
                "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{}",
                c.id,
                s[0],
                s[1],
                s[2],
                c.volume,
                c.centroid[0],
                c.centroid[1],
                c.centroid[2],
                c.area,
                c.faces,
                c.vertices,
                c.edges
            )?;
        }
        Ok(())
    })?;
    Ok(())
}

/// Writes the faces CSV (faces in face-id order).
pub(super) fn write_faces<'a, V: ExactSizeIterator<Item = &'a [f64; 3]>>(
    path: &std::path::Path,
    header: &[String],
    faces: impl Iterator<Item = FaceRow<V>>,
) -> anyhow::Result<()> {
    voronet::output::write_atomic(path, |w| {
        for h in header {
            writeln!(w, "# {h}")?;
        }
        writeln!(
            w,
            "# neighbor: cell id, or wall as -1..-6 = -(1 + 2*axis + high); vertices as x;y;z separated by |"
        )?;
        writeln!(
            w,
            "face,owner,neighbor,sx,sy,sz,area,nx,ny,nz,offset,nverts,vertices"
        )?;
        for f in faces {
            let nb = f.neighbor.code();
            let vs = f.vertices;
            write!(
                w,
                "{},{},{nb},{},{},{},{:e},{:e},{:e},{:e},{:e},{},",
                f.id,
                f.owner,
                f.shift[0],
                f.shift[1],
                f.shift[2],
                f.area,
                f.normal[0],
                f.normal[1],
                f.normal[2],
                f.offset,
                vs.len()
            )?;
            for (m, v) in vs.enumerate() {
                write!(
                    w,
                    "{}{:e};{:e};{:e}",
                    if m > 0 { "|" } else { "" },
                    v[0],
                    v[1],
                    v[2]
                )?;
            }
            writeln!(w)?;
        }
        Ok(())
    })?;
    Ok(())
}

/// The `--json` summary object.
#[allow(clippy::too_many_arguments)]
pub(super) fn summary_json(
    a: &TessellateArgs,
    domain: &tessellate::Domain,
    n: usize,
    summary: &tessellate::Summary,
    faces_stored: Option<usize>,
    bytes: usize,
    elapsed: f64,
    threads: usize,
) -> serde_json::Value {
    serde_json::json!({
        "cells": summary.cells,
        "box_volume": summary.box_volume,
        "total_volume": summary.total_volume,
        "mean_faces": summary.mean_faces,
        "var_faces": summary.var_faces,
        "mean_volume": summary.mean_volume,
        "var_norm_volume": summary.var_norm_volume,
        "mean_area": summary.mean_area,
        "mean_vertices": summary.mean_vertices,
        "mean_clips": summary.mean_clips,
        "faces_stored": faces_stored,
        "bytes": bytes,
        "bytes_per_cell": bytes as f64 / summary.cells as f64,
        "elapsed_s": elapsed,
        "cells_per_s": summary.cells as f64 / elapsed,
        "threads": threads,
        "periodic": domain.periodic,
        "stream": a.stream,
        "parameters": a.seeds.parameters(domain, n),
    })
}

/// Prints the summary: the JSON object with `--json`, else one line on stderr.
pub(super) fn report(
    a: &TessellateArgs,
    out: &serde_json::Value,
    summary: &tessellate::Summary,
    elapsed: f64,
    threads: usize,
) -> anyhow::Result<()> {
    if a.json {
        println!("{}", serde_json::to_string(out)?);
    } else {
        eprintln!(
            "{} cells in {:.3} s ({:.0} cells/s, {} threads); volume {:.15e} of {:.15e}; mean faces {:.4}",
            summary.cells,
            elapsed,
            summary.cells as f64 / elapsed,
            threads,
            summary.total_volume,
            summary.box_volume,
            summary.mean_faces
        );
    }
    Ok(())
}
