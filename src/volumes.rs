//! Cell volumes for the void statistics ([`crate::stats`]), exact or from the paper's lattice
//! method: which cells enter is an explicit choice, because wall-clipped cells (and cells cut by
//! the lattice cube) are not Poisson-Voronoi cells.

use crate::error::{Error, Result};
use crate::lattice::{self, Lattice, LatticeRun, NearestSeed, Rasteriser};
use crate::tessellate::{Domain, Neighbor, Tessellation};

/// Which cells of a tessellation enter the volume statistics.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum CellSelection {
    /// Periodic box: every cell (none is clipped). Requires a periodic tessellation.
    Periodic,
    /// Walled box: cells whose seed lies in `analysis` and that have no wall face.
    Interior { analysis: Domain },
    /// Every cell, wall-clipped ones included (biased small; for comparison only).
    All,
}

impl CellSelection {
    /// The natural choice for a box: all cells if periodic, else interior cells with seeds in
    /// the central cube of side (box side / amplify).
    pub fn default_for(domain: &Domain, amplify: f64) -> Result<CellSelection> {
        if domain.periodic {
            return Ok(CellSelection::Periodic);
        }
        if !(amplify.is_finite() && amplify >= 1.0) {
            return Err(Error::param("amplify", amplify, "must be >= 1"));
        }
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for c in 0..3 {
            let mid = 0.5 * (domain.lo[c] + domain.hi[c]);
            let half = 0.5 * (domain.hi[c] - domain.lo[c]) / amplify;
            lo[c] = mid - half;
            hi[c] = mid + half;
        }
        Ok(CellSelection::Interior {
            analysis: Domain::new(lo, hi, false)?,
        })
    }

    /// A one-line description for reports and JSON.
    pub fn describe(&self) -> String {
        match self {
            CellSelection::Periodic => "periodic box: all cells".into(),
            CellSelection::Interior { analysis } => format!(
                "interior cells: no wall face, seed in [{}, {}] x [{}, {}] x [{}, {}]",
                analysis.lo[0],
                analysis.hi[0],
                analysis.lo[1],
                analysis.hi[1],
                analysis.lo[2],
                analysis.hi[2]
            ),
            CellSelection::All => "all cells, wall-clipped included".into(),
        }
    }
}

/// Volumes of the selected cells, in cell order.
///
/// ```
/// use voronet::volumes::{CellSelection, cell_volumes};
/// use voronet::{Domain, Options, Tessellation};
/// let d = Domain::cube(1.0, true)?;
/// let seeds = voronet::seeds::try_poisson(500, &d, 2)?;
/// let t = Tessellation::new(&d, &seeds, &Options::default())?;
/// // Periodic: every cell enters, and the volumes tile the box.
/// let v = cell_volumes(&t, &seeds, true, &CellSelection::Periodic)?;
/// assert_eq!(v.len(), 500);
/// assert!((v.iter().sum::<f64>() - 1.0).abs() < 1e-12);
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn cell_volumes(
    t: &Tessellation,
    seeds: &[[f64; 3]],
    periodic: bool,
    selection: &CellSelection,
) -> Result<Vec<f64>> {
    if seeds.len() != t.cells.len() {
        return Err(Error::Input(format!(
            "{} seeds for {} cells",
            seeds.len(),
            t.cells.len()
        )));
    }
    let vols: Vec<f64> = match selection {
        CellSelection::Periodic => {
            if !periodic {
                return Err(Error::Input(
                    "cell selection `periodic` needs a periodic tessellation".into(),
                ));
            }
            t.cells.iter().map(|c| c.volume).collect()
        }
        CellSelection::All => t.cells.iter().map(|c| c.volume).collect(),
        CellSelection::Interior { analysis } => {
            if periodic {
                return Err(Error::Input(
                    "cell selection `interior` needs a walled tessellation (use `periodic`)".into(),
                ));
            }
            t.cells
                .iter()
                .filter(|c| {
                    let i = c.id as usize;
                    let p = seeds[i];
                    (0..3).all(|k| p[k] >= analysis.lo[k] && p[k] < analysis.hi[k])
                        && t.cell_faces(i).iter().all(|r| {
                            !matches!(t.faces[r.face as usize].neighbor(), Neighbor::Wall { .. })
                        })
                })
                .map(|c| c.volume)
                .collect()
        }
    };
    if vols.len() < 2 {
        return Err(Error::Input(format!(
            "{} cells selected ({}): at least 2 are needed",
            vols.len(),
            selection.describe()
        )));
    }
    Ok(vols)
}

/// The `volume` column of a cells CSV (as written by `voronet tessellate --cells`: `#` header
/// lines, then a header row naming the columns, then one row per cell). `path` names the file
/// in errors (`path:line: message`).
pub fn parse_cell_volumes(text: &str, path: &std::path::Path) -> Result<Vec<f64>> {
    let err = |line: usize, message: String| Error::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut column: Option<(usize, usize)> = None; // (volume index, number of columns)
    let mut vols = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        match column {
            None => {
                let i = fields.iter().position(|f| *f == "volume").ok_or_else(|| {
                    err(k + 1, format!("header row `{line}` has no `volume` column"))
                })?;
                column = Some((i, fields.len()));
            }
            Some((i, ncol)) => {
                if fields.len() != ncol {
                    return Err(err(
                        k + 1,
                        format!("{} fields, the header has {ncol}", fields.len()),
                    ));
                }
                let v: f64 = fields[i]
                    .parse()
                    .map_err(|_| err(k + 1, format!("volume `{}` is not a number", fields[i])))?;
                if !(v.is_finite() && v > 0.0) {
                    return Err(err(
                        k + 1,
                        format!("volume {v} must be positive and finite"),
                    ));
                }
                vols.push(v);
            }
        }
    }
    if column.is_none() {
        return Err(Error::Input(format!(
            "{}: no header row with a `volume` column",
            path.display()
        )));
    }
    if vols.len() < 2 {
        return Err(Error::Input(format!(
            "{}: {} cell rows, at least 2 are needed",
            path.display(),
            vols.len()
        )));
    }
    Ok(vols)
}

/// Which cells' lattice volumes enter the statistics (cells with no lattice point never do).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum LatticeCells {
    /// The paper's convention: every cell seen on the lattice (count > 0), including cells cut
    /// by the faces of the analysis cube, which enter with their part inside (biased small).
    Seen,
    /// Cells lying entirely inside the lattice cube (every exact face vertex inside; needs the
    /// exact tessellation): the same cells are then comparable with their exact volumes.
    Inside,
}

impl LatticeCells {
    /// A one-line description for reports and JSON.
    pub fn describe(&self, lattice: &Lattice) -> String {
        let (lo, hi) = (lattice.lo, lattice.hi());
        let cube = format!(
            "[{}, {}] x [{}, {}] x [{}, {}]",
            lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
        );
        match self {
            LatticeCells::Seen => format!(
                "lattice volumes of every cell seen on the {}^3 lattice over {cube} (count > 0; \
                 cells cut by the cube's faces enter with their part inside: the paper's convention)",
                lattice.pixels
            ),
            LatticeCells::Inside => format!(
                "lattice volumes ({}^3 lattice) of the cells lying entirely inside {cube}",
                lattice.pixels
            ),
        }
    }
}

/// Labels the paper's lattice of `pixels^3` points over the cubic `analysis` box (inside the
/// walled `seeded` box) with the rasteriser: per-cell point counts and volumes (count x
/// spacing^3). `progress` gets z-planes done.
///
/// ```
/// use voronet::Domain;
/// use voronet::volumes::lattice_run;
/// let seeded = Domain::cube(1.0, false)?;
/// let analysis = Domain::new([0.1; 3], [0.9; 3], false)?;
/// let seeds = voronet::seeds::try_poisson(50, &seeded, 4)?;
/// let run = lattice_run(&seeded, &analysis, &seeds, 40, None)?;
/// // Every one of the 40^3 lattice points is labelled by exactly one seed.
/// assert_eq!(run.counts.iter().sum::<u64>(), 40u64.pow(3));
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn lattice_run(
    seeded: &Domain,
    analysis: &Domain,
    seeds: &[[f64; 3]],
    pixels: usize,
    progress: Option<&(dyn Fn(usize) + Sync)>,
) -> Result<LatticeRun> {
    let lat = Lattice::over(analysis, pixels)?;
    lat.check_inside(seeded)?;
    let nearest = NearestSeed::new(seeds, lat)?;
    let raster = Rasteriser::new(seeded, seeds, lat, &nearest)?;
    lattice::stream(&raster, seeds.len(), progress, |_| Ok(()))
}

/// The lattice volumes entering the statistics, as (cell ids, volumes) in cell order: cells
/// with a non-zero count, restricted to `inside[i]` when a mask is given ([`LatticeCells::Inside`],
/// e.g. from `lattice::crosscheck::cells_inside`).
pub fn lattice_volumes(
    run: &LatticeRun,
    inside: Option<&[bool]>,
) -> Result<(Vec<usize>, Vec<f64>)> {
    if let Some(m) = inside
        && m.len() != run.counts.len()
    {
        return Err(Error::Input(format!(
            "inside-cube mask of {} cells for a lattice run of {} cells",
            m.len(),
            run.counts.len()
        )));
    }
    let ids: Vec<usize> = (0..run.counts.len())
        .filter(|&i| run.counts[i] > 0 && inside.is_none_or(|m| m[i]))
        .collect();
    if ids.len() < 2 {
        return Err(Error::Input(format!(
            "{} cells with lattice volumes selected on the {}^3 lattice: at least 2 are needed",
            ids.len(),
            run.lattice.pixels
        )));
    }
    let vols = ids.iter().map(|&i| run.volume(i)).collect();
    Ok((ids, vols))
}
