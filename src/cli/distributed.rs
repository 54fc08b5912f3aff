//! The distributed forms of `tessellate` and `paircount` (feature `mpi`, under mpirun;
//! docs/distributed.md). Every step that can fail is agreed by all ranks before the next
//! collective step, so a failure on one rank fails every rank (non-zero exit, the failing
//! rank's message); only rank 0 writes, inside one output transaction, so a failed run leaves
//! no output.

use super::tessellate::{
    FaceRow, TessellateArgs, report, summary_json, write_cell_rows, write_faces,
};
use voronet::distributed::Comm;
use voronet::distributed::tessellate as dt;

pub fn tessellate(a: TessellateArgs, progress: bool, comm: &Comm) -> anyhow::Result<()> {
    let r = voronet::output::transaction(|| tessellate_body(&a, progress, comm));
    let out = comm.agree(r)?;
    if let Some((out, summary, elapsed, threads)) = out {
        report(&a, &out, &summary, elapsed, threads)?;
    }
    Ok(())
}

type Report = (serde_json::Value, voronet::tessellate::Summary, f64, usize);

fn tessellate_body(
    a: &TessellateArgs,
    progress: bool,
    comm: &Comm,
) -> anyhow::Result<Option<Report>> {
    if let Some(manifest) = &a.per_rank {
        return tessellate_per_rank(a, progress, comm, manifest);
    }
    let root = comm.rank == 0;
    comm.agree((|| -> anyhow::Result<()> {
        if root {
            for (flag, p) in [("--cells", &a.cells), ("--faces", &a.faces)] {
                if let Some(p) = p {
                    voronet::output::claim(flag, p)?;
                }
            }
        }
        Ok(())
    })())?;
    let (domain, part, input_bytes, pool) = load_agreed(comm, a)?;
    let n = part.n;
    let threads = pool.current_num_threads();
    let log = rank0_log(progress && root);
    let t0 = std::time::Instant::now();
    let got = dt::tessellate(
        comm,
        &domain,
        &part,
        input_bytes,
        !a.stream,
        a.cells.is_some(),
        a.halo,
        &pool,
        &log,
    );
    drop(part);
    let got = comm.agree(got)?;
    let elapsed = t0.elapsed().as_secs_f64();
    let Some((asm, infos)) = got else {
        return Ok(None);
    };
    let header = a.seeds.header_lines(&domain, n);
    if let (Some(path), Some(seeds)) = (&a.cells, &asm.seeds) {
        write_cell_rows(path, &header, asm.cells.iter().zip(seeds.iter().copied()))?;
    }
    if let (Some(path), Some(faces)) = (&a.faces, &asm.faces) {
        write_faces(
            path,
            &header,
            faces.iter().enumerate().map(|(id, (owner, f))| FaceRow {
                id,
                owner: *owner,
                neighbor: f.neighbor,
                shift: f.shift,
                area: f.area,
                normal: f.normal,
                offset: f.offset,
                vertices: f.vertices.iter(),
            }),
        )?;
    }
    let bytes = infos.iter().map(|i| i.bytes).max().unwrap_or(0);
    let faces_stored = asm.faces.as_ref().map(|f| f.len());
    let mut out = summary_json(
        a,
        &domain,
        n,
        &asm.summary,
        faces_stored,
        bytes,
        elapsed,
        threads,
    );
    out["distributed"] = serde_json::json!({
        "ranks": comm.size,
        "bytes": "the largest rank's seeds, grid and results",
        "per_rank": infos,
    });
    Ok(Some((out, asm.summary, elapsed, threads)))
}

/// This rank's part of the seeds, the bytes of input it holds, and the thread pool, agreed by
/// every rank (a failure on one fails all). A `--points` file is read partitioned (each rank
/// its byte range: `voronet::distributed::input`); Poisson seeds are generated partitioned
/// (each rank its index range of the single-process stream), and in both cases each seed is
/// sent to the rank owning it.
fn load_agreed(
    comm: &Comm,
    a: &TessellateArgs,
) -> anyhow::Result<(
    voronet::Domain,
    voronet::distributed::input::Part,
    usize,
    rayon::ThreadPool,
)> {
    use voronet::distributed::input;
    let part = match &a.seeds.points {
        Some(p) => {
            let domain = comm.agree(a.seeds.domain())?;
            let part = input::read_points(comm, p, &domain, "reading the --points file")?;
            (domain, part)
        }
        None => {
            let domain = comm.agree(a.seeds.domain())?;
            let n = comm.agree(a.seeds.poisson_count())?;
            let part = input::poisson(comm, n, &domain, a.seeds.seed)?;
            (domain, part)
        }
    };
    let (domain, part) = part;
    let input_bytes = part.bytes();
    let pool = comm.agree(super::common::pool(a.threads))?;
    Ok((domain, part, input_bytes, pool))
}

/// Progress lines, printed by rank 0 only (`show`: progress asked and this is rank 0).
fn rank0_log(show: bool) -> impl Fn(&str) {
    move |m: &str| {
        if show {
            eprintln!("{m}");
        }
    }
}

/// The part of output `p` that rank `r` writes: `cells.csv` becomes `cells.rank<r>.csv`.
pub fn part_path(p: &std::path::Path, r: usize) -> std::path::PathBuf {
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match p.extension() {
        Some(e) => format!("{stem}.rank{r}.{}", e.to_string_lossy()),
        None => format!("{stem}.rank{r}"),
    };
    p.with_file_name(name)
}

/// `tessellate --per-rank MANIFEST`: each rank writes its own cells (seed order) and faces
/// (their single-process ids, in that order), rank 0 the manifest; every rank's files are
/// staged and committed only after every rank has written its own.
fn tessellate_per_rank(
    a: &TessellateArgs,
    progress: bool,
    comm: &Comm,
    manifest: &std::path::Path,
) -> anyhow::Result<Option<Report>> {
    let root = comm.rank == 0;
    let cells_path = a.cells.as_ref().map(|p| part_path(p, comm.rank));
    let faces_path = a.faces.as_ref().map(|p| part_path(p, comm.rank));
    comm.agree((|| -> anyhow::Result<()> {
        for (flag, p) in [("--cells", &cells_path), ("--faces", &faces_path)] {
            if let Some(p) = p {
                voronet::output::claim(flag, p)?;
            }
        }
        if root {
            voronet::output::claim("--per-rank", manifest)?;
        }
        Ok(())
    })())?;
    let (domain, part, input_bytes, pool) = load_agreed(comm, a)?;
    let n = part.n;
    let threads = pool.current_num_threads();
    let log = rank0_log(progress && root);
    let t0 = std::time::Instant::now();
    let got = dt::tessellate_share(
        comm,
        &domain,
        &part,
        input_bytes,
        !a.stream,
        a.halo,
        &pool,
        &log,
    );
    let share = comm.agree(got)?;
    let elapsed = t0.elapsed().as_secs_f64();
    let name = |p: &Option<std::path::PathBuf>| p.as_ref().map(|p| p.display().to_string());
    let mine = serde_json::json!({
        "rank": comm.rank,
        "cells": name(&cells_path),
        "cell_rows": share.cells.len(),
        "faces": name(&faces_path),
        "face_rows": a.faces.as_ref().map(|_| share.faces.len()),
    });
    let parts = comm.agree(comm.gather(&serde_json::to_vec(&mine)?))?;
    let header = a.seeds.header_lines(&domain, n);
    let wrote = (|| -> anyhow::Result<Option<Report>> {
        if let Some(p) = &cells_path {
            // the rank's cells and its part's seeds, both in seed order
            if share.cells.len() != part.ids.len()
                || share.cells.iter().zip(&part.ids).any(|(c, &i)| c.id != i)
            {
                anyhow::bail!("internal error: a rank's cells are not its seeds' cells");
            }
            write_cell_rows(p, &header, share.cells.iter().zip(part.pts.iter().copied()))?;
        }
        if let Some(p) = &faces_path {
            write_faces(
                p,
                &header,
                share.faces.iter().map(|(id, owner, f)| FaceRow {
                    id: *id as usize,
                    owner: *owner,
                    neighbor: f.neighbor,
                    shift: f.shift,
                    area: f.area,
                    normal: f.normal,
                    offset: f.offset,
                    vertices: f.vertices.iter(),
                }),
            )?;
        }
        let (Some(parts), Some(summary), Some(infos)) = (parts, share.summary, share.infos) else {
            return Ok(None);
        };
        let parts = parts
            .iter()
            .map(|b| serde_json::from_slice(b))
            .collect::<Result<Vec<serde_json::Value>, _>>()?;
        let bytes = infos.iter().map(|i| i.bytes).max().unwrap_or(0);
        let faces_stored = (!a.stream).then(|| {
            parts
                .iter()
                .map(|p| p["face_rows"].as_u64().unwrap_or(0) as usize)
                .sum()
        });
        let mut out = summary_json(
            a,
            &domain,
            n,
            &summary,
            faces_stored,
            bytes,
            elapsed,
            threads,
        );
        out["distributed"] = serde_json::json!({
            "ranks": comm.size,
            "bytes": "the largest rank's seeds, grid and results",
            "per_rank": infos,
        });
        let m = serde_json::json!({
            "voronet": env!("CARGO_PKG_VERSION"),
            "command": "tessellate",
            "ranks": comm.size,
            "parts": parts,
            "union": "the rows of the parts' cells files sorted by id are the single-process cells file's rows; the rows of the parts' faces files sorted by face id are the single-process faces file's rows (every part repeats the header)",
            "summary": out,
        });
        let text = serde_json::to_string_pretty(&m)?;
        voronet::output::write_atomic(manifest, |w| writeln!(w, "{text}"))?;
        Ok(Some((out, summary, elapsed, threads)))
    })();
    // nothing is committed unless every rank has written its part
    Ok(comm.agree(wrote)?)
}

/// `simulate 2dfgrs` over the ranks: the network distributed (each rank keeps its cells'
/// faces), the face sampler distributed (the catalog is that of one process, for any rank
/// count), rank 0 gathers the galaxies, draws the magnitudes and writes every file.
pub fn simulate_twodf(
    a: super::simulate::TwoDfArgs,
    progress: bool,
    comm: &Comm,
) -> anyhow::Result<()> {
    if let Some(m) = &a.per_rank {
        let m = m.clone();
        let r = voronet::output::transaction(|| simulate_twodf_per_rank(&a, progress, comm, &m));
        if let Some((r, summary, files)) = comm.agree(r)? {
            super::simulate::twodf_report(&a, &r, &summary, files)?;
        }
        return Ok(());
    }
    // The files are staged in the output directory and renamed at the end (`StagedDir`, as
    // in one process); a failure on any rank drops the staging directory.
    let out = comm.agree(simulate_twodf_body(&a, progress, comm))?;
    if let Some((r, summary, files)) = out {
        super::simulate::twodf_report(&a, &r, &summary, files)?;
    }
    Ok(())
}

type TwoDfDone = (
    voronet::surveys::twodf::TwoDfResult,
    serde_json::Value,
    usize,
);

fn simulate_twodf_body(
    a: &super::simulate::TwoDfArgs,
    progress: bool,
    comm: &Comm,
) -> anyhow::Result<Option<TwoDfDone>> {
    use voronet::distributed::simulate as ds;
    let t_start = std::time::Instant::now();
    let root = comm.rank == 0;
    let p = comm.agree(super::simulate::twodf_params(a))?;
    let staged = comm.agree(if root {
        super::common::StagedDir::new(&a.out).map(Some)
    } else {
        Ok(None)
    })?;
    let pool = sampler_pool(comm, a.network.threads)?;
    let (net, net_s) = network_of(comm, &a.network, progress)?;
    let r = comm.agree(ds::twodf(comm, &net, [0.0; 3], &p))?;
    let info = serde_json::to_vec(&net.info)?;
    let infos = comm.agree(comm.gather(&info))?;
    let (Some(r), Some(infos), Some(staged)) = (r, infos, staged) else {
        return Ok(None);
    };
    let infos = infos
        .iter()
        .map(|b| serde_json::from_slice(b))
        .collect::<Result<Vec<serde_json::Value>, _>>()?;
    // the lattice version labels a lattice from every seed, on rank 0 alone (after the last
    // collective: its outcome is in the command's final agreement); without it no rank holds
    // the global seed set
    let seeds = match a.lattice {
        Some(_) => a.network.seeds()?.2,
        None => Vec::new(),
    };
    let (outputs, mut summary) =
        super::simulate::twodf_outputs(a, &r, &seeds, net_s, staged.path(), &pool)?;
    summary["distributed"] = serde_json::json!({
        "ranks": comm.size,
        "per_rank": infos,
    });
    super::simulate::finish(staged, "simulate 2dfgrs", &mut summary, &outputs, t_start)?;
    Ok(Some((r, summary, outputs.len() + 1)))
}

/// The outputs of `simulate 2dfgrs` that need every galaxy on one rank, not written with
/// `--per-rank`.
const TWODF_NOT_PER_RANK: &str = "catalog.fits (one FITS table of every row), voro_2df_cones and voro_2df_cones_sel (figures drawing every galaxy): they need every galaxy on one rank";

/// `simulate 2dfgrs --per-rank MANIFEST`: the network and the sampler distributed as
/// without it, but no rank gathers the galaxies: the catalog's rows are dealt to the ranks
/// by whole shells (`voronet::distributed::simulate::twodf_share`), each rank draws its rows'
/// magnitudes and writes `OUT/catalog.rank<R>.csv`; the statistics (Table 4, the band, the
/// summary) are reduced exactly over the ranks; rank 0 writes `OUT/table4.csv`,
/// `OUT/manifest.json` and the parts manifest. Every file is staged in the command's output
/// transaction and committed only after every rank has written its own (so a rank that
/// cannot write fails every rank and leaves no part and no manifest: [`per_rank_run`]).
fn simulate_twodf_per_rank(
    a: &super::simulate::TwoDfArgs,
    progress: bool,
    comm: &Comm,
    manifest: &std::path::Path,
) -> anyhow::Result<Option<TwoDfDone>> {
    use voronet::distributed::simulate as ds;
    let t_start = std::time::Instant::now();
    let p = comm.agree(super::simulate::twodf_params(a).and_then(|p| {
        if let Some(px) = a.lattice {
            anyhow::bail!(
                "--lattice {px} does not run with --per-rank: the lattice version compares \
                 with every galaxy of the exact catalog on one rank"
            );
        }
        Ok(p)
    }))?;
    let part_name = format!("catalog.rank{}.csv", comm.rank);
    let part = a.out.join(&part_name);
    let frame = PerRank {
        command: "simulate 2dfgrs",
        dir: &a.out,
        manifest,
        rank_files: vec![part.clone()],
        root_files: vec![a.out.join("table4.csv"), a.out.join("manifest.json")],
        union: "the data rows of the parts' catalog files (every part repeats the header lines), in the order of the parts, are the rows of the single-process catalog.csv; the first column (id, the row's serial number in the whole catalog) is the sort key",
        not_written: TWODF_NOT_PER_RANK,
    };
    per_rank_run(
        comm,
        &frame,
        || {
            let (net, net_s) = network_of(comm, &a.network, progress)?;
            let (r, first) = comm.agree(ds::twodf_share(comm, &net, [0.0; 3], &p))?;
            let infos = gather_infos(comm, &net.info)?;
            let mine = serde_json::json!({
                "rank": comm.rank,
                "catalog": part_name,
                "first_row": first,
                "rows": r.galaxies.len(),
            });
            let network = a.network.describe(&a.network.preset()?);
            Ok(((r, first, infos, net_s, network), mine))
        },
        |(r, first, _, _, network)| {
            voronet::paper::surveys::write_twodf_part(
                r,
                *first,
                (comm.rank, comm.size),
                &part,
                network,
            )?;
            Ok(())
        },
        |(r, _, infos, net_s, network), parts| {
            let mut outputs =
                voronet::paper::surveys::write_twodf_table4(&r, &a.out, "", &network)?;
            outputs.extend(
                parts
                    .iter()
                    .filter_map(|p| p["catalog"].as_str().map(String::from)),
            );
            let mut summary = voronet::paper::surveys::twodf_json(&r);
            summary["network_s"] = net_s.into();
            summary["distributed"] = serde_json::json!({ "ranks": comm.size, "per_rank": infos });
            summary["not_written"] = TWODF_NOT_PER_RANK.into();
            summary["total_s"] = t_start.elapsed().as_secs_f64().into();
            let mut run = voronet::output::Manifest::new("simulate 2dfgrs", summary.clone());
            run.outputs = outputs.clone();
            run.elapsed_s = t_start.elapsed().as_secs_f64();
            run.write(&a.out.join("manifest.json"))?;
            let rows = r.stats.n.into();
            let files = outputs.len() + 2;
            Ok(((r, summary.clone(), files), rows, summary))
        },
    )
}

/// The files and texts of a `--per-rank` simulation's frame ([`per_rank_run`]).
struct PerRank<'a> {
    command: &'a str,
    dir: &'a std::path::Path,
    manifest: &'a std::path::Path,
    /// This rank's part files.
    rank_files: Vec<std::path::PathBuf>,
    /// The files rank 0 writes besides the parts manifest.
    root_files: Vec<std::path::PathBuf>,
    union: &'a str,
    not_written: &'a str,
}

/// The frame every `simulate ... --per-rank` shares: the output paths claimed (agreed), the
/// distributed computation `run` (its result and this rank's entry of the parts manifest),
/// the entries gathered on rank 0; then every rank writes its part (`write_part`) and rank 0
/// its own files (`root`: the report, the manifest's `rows` and `summary`) and the parts
/// manifest; nothing is committed unless every rank has written (the final agreement).
fn per_rank_run<R, T>(
    comm: &Comm,
    frame: &PerRank,
    run: impl FnOnce() -> anyhow::Result<(R, serde_json::Value)>,
    write_part: impl FnOnce(&R) -> anyhow::Result<()>,
    root: impl FnOnce(
        R,
        &[serde_json::Value],
    ) -> anyhow::Result<(T, serde_json::Value, serde_json::Value)>,
) -> anyhow::Result<Option<T>> {
    comm.agree((|| -> anyhow::Result<()> {
        for f in &frame.rank_files {
            voronet::output::claim("--per-rank", f)?;
        }
        if comm.rank == 0 {
            for f in &frame.root_files {
                voronet::output::claim("--per-rank", f)?;
            }
            voronet::output::claim("--per-rank", frame.manifest)?;
        }
        Ok(())
    })())?;
    let (r, mine) = run()?;
    let parts = comm.agree(comm.gather(&serde_json::to_vec(&mine)?))?;
    let wrote = (|| -> anyhow::Result<Option<T>> {
        write_part(&r)?;
        let Some(parts) = parts else {
            return Ok(None);
        };
        let parts = parts
            .iter()
            .map(|b| serde_json::from_slice(b))
            .collect::<Result<Vec<serde_json::Value>, _>>()?;
        let (done, rows, summary) = root(r, &parts)?;
        let m = serde_json::json!({
            "voronet": env!("CARGO_PKG_VERSION"),
            "command": frame.command,
            "ranks": comm.size,
            "directory": frame.dir.display().to_string(),
            "parts": parts,
            "rows": rows,
            "union": frame.union,
            "not_written": frame.not_written,
            "summary": summary,
        });
        let text = serde_json::to_string_pretty(&m)?;
        voronet::output::write_atomic(frame.manifest, |w| writeln!(w, "{text}"))?;
        Ok(Some(done))
    })();
    // nothing is committed unless every rank has written its part
    Ok(comm.agree(wrote)?)
}

/// The network of a distributed simulation and its time: the Poisson seeds generated
/// partitioned (rank r its index range of the single-process stream, each seed sent to its
/// owner: `voronet::distributed::input::poisson`, as `tessellate --seeds N`), tessellated over
/// the ranks, each keeping its cells' faces. No rank holds the global seed set.
fn network_of(
    comm: &Comm,
    a: &super::simulate::NetworkArgs,
    progress: bool,
) -> anyhow::Result<(voronet::distributed::simulate::Network, f64)> {
    let pool = sampler_pool(comm, a.threads)?;
    let (p, domain) = comm.agree(a.seeded_box())?;
    let log = rank0_log(progress && comm.rank == 0);
    let t0 = std::time::Instant::now();
    let part = voronet::distributed::input::poisson(comm, p.seeds, &domain, a.seed)?;
    let net = comm.agree(voronet::distributed::simulate::network(
        comm, &domain, &part, a.halo, &pool, &log,
    ))?;
    Ok((net, t0.elapsed().as_secs_f64()))
}

/// The thread pool of a distributed simulation, agreed by every rank; the global pool is
/// built with the same thread count, since the sampler runs on it (its collectives are
/// called from the main thread only, never from inside `pool.install`).
fn sampler_pool(comm: &Comm, threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    let pool = comm.agree(super::common::pool(threads))?;
    let threads = pool.current_num_threads();
    let global = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    comm.agree(global.or_else(|e| {
        if rayon::current_num_threads() == threads {
            Ok(())
        } else {
            Err(anyhow::anyhow!("building the thread pool: {e}"))
        }
    }))?;
    Ok(pool)
}

/// The output directory of a distributed simulation, staged on rank 0 (`None` elsewhere),
/// agreed by every rank.
fn staged_on_root(
    comm: &Comm,
    out: &std::path::Path,
) -> anyhow::Result<Option<super::common::StagedDir>> {
    Ok(comm.agree(if comm.rank == 0 {
        super::common::StagedDir::new(out).map(Some)
    } else {
        Ok(None)
    })?)
}

/// Every rank's network figures on rank 0, as JSON (`None` elsewhere).
fn gather_infos(
    comm: &Comm,
    info: &voronet::distributed::tessellate::RankInfo,
) -> anyhow::Result<Option<Vec<serde_json::Value>>> {
    let infos = comm.agree(comm.gather(&serde_json::to_vec(info)?))?;
    Ok(match infos {
        Some(v) => Some(
            v.iter()
                .map(|b| serde_json::from_slice(b))
                .collect::<Result<Vec<serde_json::Value>, _>>()?,
        ),
        None => None,
    })
}

/// `simulate allsky` over the ranks: the network distributed, the face sampler distributed
/// (the catalogs are those of one process, for any rank count); each rank reads its part of
/// the `--like` catalog ([`allsky_inputs`]), rank 0 gathers the galaxies and writes every
/// file.
pub fn simulate_allsky(
    a: super::simulate_allsky::AllskyArgs,
    progress: bool,
    comm: &Comm,
) -> anyhow::Result<()> {
    if let Some(m) = &a.per_rank {
        let m = m.clone();
        let r = voronet::output::transaction(|| simulate_allsky_per_rank(&a, progress, comm, &m));
        if let Some((r, summary, files)) = comm.agree(r)? {
            super::simulate_allsky::report(&a, &r, &summary, files)?;
        }
        return Ok(());
    }
    let out = comm.agree(simulate_allsky_body(&a, progress, comm))?;
    if let Some((r, summary, files)) = out {
        super::simulate_allsky::report(&a, &r, &summary, files)?;
    }
    Ok(())
}

type AllskyDone = (
    voronet::surveys::allsky::AllskyResult,
    serde_json::Value,
    usize,
);

fn simulate_allsky_body(
    a: &super::simulate_allsky::AllskyArgs,
    progress: bool,
    comm: &Comm,
) -> anyhow::Result<Option<AllskyDone>> {
    use voronet::distributed::simulate as ds;
    let t_start = std::time::Instant::now();
    let (zs, bs, p) = allsky_inputs(comm, a)?;
    let staged = staged_on_root(comm, &a.out)?;
    let (net, net_s) = network_of(comm, &a.network, progress)?;
    let r = comm.agree(ds::allsky(comm, &net, [0.0; 3], &zs, &bs, &p))?;
    let infos = gather_infos(comm, &net.info)?;
    let like_rows = like_rows(comm, zs.len())?;
    let (Some(r), Some(infos), Some(staged)) = (r, infos, staged) else {
        return Ok(None);
    };
    let (outputs, mut summary) = super::simulate_allsky::outputs(a, &r, net_s, staged.path())?;
    summary["distributed"] = serde_json::json!({
        "ranks": comm.size,
        "per_rank": infos,
        "like_rows": like_rows,
    });
    super::simulate::finish(staged, "simulate allsky", &mut summary, &outputs, t_start)?;
    Ok(Some((r, summary, outputs.len() + 1)))
}

/// The checked inputs of a distributed `simulate allsky`: the `--like` catalog read
/// partitioned (each rank its byte range's rows: `voronet::distributed::input::read_catalog`),
/// the count of its redshifts summed and their largest taken over the ranks, so every check is
/// the one-process one; the redshifts and latitudes returned are this rank's rows'. Agreed.
fn allsky_inputs(
    comm: &Comm,
    a: &super::simulate_allsky::AllskyArgs,
) -> anyhow::Result<(Vec<f64>, Vec<f64>, voronet::surveys::allsky::AllskyParams)> {
    let r = super::simulate_allsky::prepare_with(
        a,
        |path, format, opts| {
            Ok(voronet::distributed::input::read_catalog(
                comm, path, format, opts,
            )?)
        },
        |n, max| {
            // the redshifts are positive: their bits order as they do
            let (mut n, mut max) = ([n as u64], [max.to_bits()]);
            comm.sum_u64(&mut n)?;
            comm.max_u64(&mut max)?;
            Ok((n[0] as usize, f64::from_bits(max[0])))
        },
    );
    Ok(comm.agree(r)?)
}

/// The `--like` galaxies with a redshift (z > 0) each rank read, in rank order (every rank
/// gets them; collective).
fn like_rows(comm: &Comm, n: usize) -> anyhow::Result<Vec<u64>> {
    let all = comm.all_gather(&(n as u64).to_le_bytes())?;
    Ok(all
        .iter()
        .map(|b| b.as_slice().try_into().map(u64::from_le_bytes))
        .collect::<Result<Vec<u64>, _>>()?)
}

/// The outputs of `simulate allsky` that need every galaxy on one rank, not written with
/// `--per-rank`.
const ALLSKY_NOT_PER_RANK: &str = "allsky_catalog.fits and allsky_noavoid.fits (one FITS table of every row), the sky maps mix_rc3, noavoid_rc3 and rc3_radio (they draw every galaxy): they need every galaxy on one rank";

/// `simulate allsky --per-rank MANIFEST`: as `simulate 2dfgrs --per-rank` (see
/// [`simulate_twodf_per_rank`]), for the three catalogs (with and without avoidance, the
/// radio sub-sample); rank 0 writes the latitude figure and table, Table 5, the run manifest
/// and the parts manifest.
fn simulate_allsky_per_rank(
    a: &super::simulate_allsky::AllskyArgs,
    progress: bool,
    comm: &Comm,
    manifest: &std::path::Path,
) -> anyhow::Result<Option<AllskyDone>> {
    use voronet::distributed::simulate as ds;
    let t_start = std::time::Instant::now();
    let (zs, bs, p) = allsky_inputs(comm, a)?;
    let stems = ["allsky_catalog", "allsky_noavoid", "allsky_radio"];
    let frame = PerRank {
        command: "simulate allsky",
        dir: &a.out,
        manifest,
        rank_files: stems
            .iter()
            .map(|stem| a.out.join(format!("{stem}.rank{}.csv", comm.rank)))
            .collect(),
        root_files: ["allsky_latitude.csv", "table5.csv", "manifest.json"]
            .iter()
            .map(|f| a.out.join(f))
            .collect(),
        union: "for each catalog, the data rows of its parts (every part repeats the header lines), in the order of the parts, are the rows of the single-process <catalog>.csv; the first column (id, the row's serial number in the whole catalog) is the sort key",
        not_written: ALLSKY_NOT_PER_RANK,
    };
    per_rank_run(
        comm,
        &frame,
        || {
            let (net, net_s) = network_of(comm, &a.network, progress)?;
            let (r, first) = comm.agree(ds::allsky_share(comm, &net, [0.0; 3], &zs, &bs, &p))?;
            let infos = gather_infos(comm, &net.info)?;
            let like_rows = like_rows(comm, zs.len())?;
            let rows = [r.mix.len(), r.noavoid.len(), r.radio.len()];
            let mine = serde_json::json!({
                "rank": comm.rank,
                "catalogs": stems.iter().enumerate().map(|(c, stem)| serde_json::json!({
                    "catalog": format!("{stem}.rank{}.csv", comm.rank),
                    "first_row": first[c],
                    "rows": rows[c],
                })).collect::<Vec<_>>(),
            });
            let network = a.network.describe(&a.network.preset()?);
            let like = super::simulate_allsky::like_name(a);
            Ok(((r, first, (infos, like_rows), net_s, network, like), mine))
        },
        |(r, first, _, _, network, like)| {
            voronet::paper::surveys::write_allsky_parts(
                r,
                *first,
                (comm.rank, comm.size),
                like,
                &a.out,
                network,
            )?;
            Ok(())
        },
        |(r, _, infos, net_s, network, like), parts| {
            let mut outputs =
                voronet::paper::surveys::write_allsky_tables(&r, &like, &a.out, "", &network)?;
            for p in parts {
                for c in p["catalogs"].as_array().into_iter().flatten() {
                    outputs.extend(c["catalog"].as_str().map(String::from));
                }
            }
            let mut summary = voronet::paper::surveys::allsky_json(&r);
            summary["network_s"] = net_s.into();
            summary["like"] = a.like.display().to_string().into();
            let (infos, like_rows) = infos;
            summary["distributed"] = serde_json::json!({
                "ranks": comm.size,
                "per_rank": infos,
                "like_rows": like_rows,
            });
            summary["not_written"] = ALLSKY_NOT_PER_RANK.into();
            summary["total_s"] = t_start.elapsed().as_secs_f64().into();
            let mut run = voronet::output::Manifest::new("simulate allsky", summary.clone());
            run.outputs = outputs.clone();
            run.elapsed_s = t_start.elapsed().as_secs_f64();
            run.write(&a.out.join("manifest.json"))?;
            let rows = serde_json::json!({
                "allsky_catalog": r.mix_stats.n,
                "allsky_noavoid": r.noavoid_stats.n,
                "allsky_radio": r.radio_stats.map_or(0, |s| s.n),
            });
            let files = outputs.len() + 2;
            Ok(((r, summary.clone(), files), rows, summary))
        },
    )
}

/// `simulate survey` over the ranks (without `--compare`): the mock's network and its face
/// sampler distributed (the catalog is that of one process, for any rank count); every rank
/// reads `--like` and `--footprint`, rank 0 gathers the galaxies and writes the files (in one
/// output transaction, committed only when every rank has succeeded).
pub fn simulate_survey(
    a: super::simulate_survey::SurveyArgs,
    progress: bool,
    comm: &Comm,
) -> anyhow::Result<()> {
    if let Some(m) = &a.per_rank {
        let m = m.clone();
        let r = voronet::output::transaction(|| simulate_survey_per_rank(&a, progress, comm, &m));
        if let Some((mock, out)) = comm.agree(r)? {
            super::simulate_survey::print_summary(&a, &mock, None, &out)?;
        }
        return Ok(());
    }
    let r = voronet::output::transaction(|| simulate_survey_body(&a, progress, comm));
    comm.agree(r)?;
    Ok(())
}

/// The output of `simulate survey` that needs every galaxy on one rank, not written with
/// `--per-rank`.
const SURVEY_NOT_PER_RANK: &str =
    "survey_mock.fits (one FITS table of every row): it needs every galaxy on one rank";

/// `simulate survey --per-rank MANIFEST`: as `simulate 2dfgrs --per-rank` (see
/// [`simulate_twodf_per_rank`]): the catalog's rows (every redraw round's kept points) are
/// dealt to the ranks by whole shells, rank R writes `OUT/survey_mock.rank<R>.csv`, the
/// statistics are reduced exactly, rank 0 writes the run manifest and the parts manifest;
/// everything committed only when every rank has written its part. Rank 0 gets its result
/// and the summary.
fn simulate_survey_per_rank(
    a: &super::simulate_survey::SurveyArgs,
    progress: bool,
    comm: &Comm,
    manifest: &std::path::Path,
) -> anyhow::Result<Option<(voronet::surveys::mock::MockResult, serde_json::Value)>> {
    use anyhow::Context;
    let t0 = std::time::Instant::now();
    if a.compare {
        anyhow::bail!(
            "simulate survey --compare does not run distributed (its mocks of several cell \
             sizes and pair counts run in one process): run it without mpirun, or without \
             --compare"
        );
    }
    let inp = comm.agree(super::simulate_survey::prepare_inputs(a))?;
    let part_name = format!("survey_mock.rank{}.csv", comm.rank);
    let frame = PerRank {
        command: "simulate survey",
        dir: &a.out,
        manifest,
        rank_files: vec![a.out.join(&part_name)],
        root_files: vec![a.out.join("manifest.json")],
        union: "the data rows of the parts' catalog files (every part repeats the header lines), in the order of the parts, are the rows of the single-process survey_mock.csv; the first column (id, the row's serial number in the whole catalog) is the sort key",
        not_written: SURVEY_NOT_PER_RANK,
    };
    let parameters = super::simulate_survey::parameters(a, &inp);
    per_rank_run(
        comm,
        &frame,
        || {
            let pool = sampler_pool(comm, a.threads)?;
            let log = rank0_log(progress && comm.rank == 0);
            let got = voronet::distributed::simulate::survey_share(
                comm,
                &inp.zs,
                &inp.dirs,
                &inp.params,
                a.halo,
                &pool,
                &log,
            )
            .with_context(|| format!("--footprint {}", a.footprint.display()));
            let (m, first, info) = comm.agree(got)?;
            let infos = gather_infos(comm, &info)?;
            let mine = serde_json::json!({
                "rank": comm.rank,
                "catalog": part_name,
                "first_row": first,
                "rows": m.galaxies.len(),
            });
            Ok(((m, first, infos, pool.current_num_threads()), mine))
        },
        |(m, first, _, _)| {
            let cat = voronet::surveys::to_catalog_from(
                &m.galaxies,
                *first,
                &format!("voronet simulate survey (like {})", a.like.display()),
                voronet::catalog::Axes::Equatorial,
                100.0,
                None,
                inp.data.m_sun,
            )?;
            let mut header = super::simulate_survey::header(m, &parameters);
            header.push((
                "part".into(),
                format!(
                    "rank {} of {}: rows {} to {} of the {} of the catalog (id = row)",
                    comm.rank,
                    comm.size,
                    first + 1,
                    first + m.galaxies.len(),
                    m.stats.galaxies
                ),
            ));
            voronet::catalog::writers::write_csv(&cat, &a.out.join(&part_name), &header)?;
            Ok(())
        },
        |(m, _, infos, threads), parts| {
            let outputs: Vec<String> = parts
                .iter()
                .filter_map(|p| p["catalog"].as_str().map(String::from))
                .collect();
            let d = serde_json::json!({ "ranks": comm.size, "per_rank": infos });
            let mut out = super::simulate_survey::finish_with(
                a,
                &inp,
                &m,
                None,
                threads,
                t0,
                Some(d),
                &parameters,
                outputs,
            )?;
            out["not_written"] = SURVEY_NOT_PER_RANK.into();
            let rows = m.stats.galaxies.into();
            Ok(((m, out.clone()), rows, out))
        },
    )
}

fn simulate_survey_body(
    a: &super::simulate_survey::SurveyArgs,
    progress: bool,
    comm: &Comm,
) -> anyhow::Result<()> {
    use anyhow::Context;
    let t0 = std::time::Instant::now();
    if a.compare && comm.size > 1 {
        anyhow::bail!(
            "simulate survey --compare does not run distributed (its mocks of several cell \
             sizes and pair counts run in one process): run it without mpirun, or without \
             --compare"
        );
    }
    let root = comm.rank == 0;
    let inp = comm.agree(if root {
        super::simulate_survey::prepare(a)
    } else {
        // only rank 0 writes: the other ranks read the inputs without claiming the outputs
        super::simulate_survey::prepare_inputs(a)
    })?;
    let pool = sampler_pool(comm, a.threads)?;
    let log = rank0_log(progress && root);
    let got = voronet::distributed::simulate::survey(
        comm,
        &inp.zs,
        &inp.dirs,
        &inp.params,
        a.halo,
        &pool,
        &log,
    )
    .with_context(|| format!("--footprint {}", a.footprint.display()));
    let (m, info) = comm.agree(got)?;
    let infos = gather_infos(comm, &info)?;
    let done = match (m, infos) {
        (Some(m), Some(infos)) => {
            let d = serde_json::json!({ "ranks": comm.size, "per_rank": infos });
            super::simulate_survey::finish(
                a,
                &inp,
                &m,
                None,
                pool.current_num_threads(),
                t0,
                Some(d),
            )
        }
        _ => Ok(()),
    };
    // nothing is committed unless rank 0 has written every file
    Ok(comm.agree(done)?)
}
