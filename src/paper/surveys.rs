//! Paper section: the simulated surveys (galaxies on the faces). The 2dFGRS slices (Table 4,
//! Figs. `voro_2df_cones`, `voro_2df_cones_sel`, and its lattice version) and the all-sky
//! simulation of a real all-sky catalog (Table 5, Figs. `mix_rc3`, `noavoid_rc3`, `rc3_radio`,
//! the latitude histogram). The writers here are shared with `voronet simulate`.

use super::{PaperContext, Report};
use crate::catalog::{Axes, writers};
use crate::error::Result;
use crate::plots::{self, PALETTE, sky};
use crate::surveys::allsky;
use crate::surveys::twodf::{self, TwoDfResult};
use crate::surveys::{SimGalaxy, ZStats, to_catalog};
use std::path::Path;

/// A cone diagram of simulated galaxies (all, or the listed ones): RA = azimuth of the box
/// axes, radius z, the full disc (the two slices face each other across the observer).
pub fn cone(
    gals: &[SimGalaxy],
    only: Option<&[usize]>,
    title: &str,
    note: &str,
    z_max: f64,
) -> sky::ConeDiagram {
    let pts: Vec<(f64, f64)> = match only {
        Some(idx) => idx.iter().map(|&i| (gals[i].lon, gals[i].z)).collect(),
        None => gals.iter().map(|g| (g.lon, g.z)).collect(),
    };
    let size = if pts.len() > 20_000 { 1 } else { 2 };
    sky::ConeDiagram {
        title: title.into(),
        ra_min: 0.0,
        ra_max: 360.0,
        z_max,
        points: vec![sky::ConePoints {
            label: format!("{} galaxies", pts.len()),
            ra_z: pts,
            color: PALETTE[0],
            size,
        }],
        note: note.into(),
    }
}

fn fmt_z(z: f64) -> String {
    if z == 0.0 {
        "0".into()
    } else if z.abs() < 0.01 {
        format!("{z:.2e}")
    } else {
        format!("{z:.3}")
    }
}

/// Rows of a Table 4/5-style comparison: elements, z_min, z_pos-max, z_ave, z_max, each
/// column a ZStats (or the paper's values).
pub fn z_table_rows(columns: &[[f64; 5]]) -> Vec<Vec<String>> {
    let names = ["elements", "z_min", "z_pos-max", "z_ave", "z_max"];
    (0..5)
        .map(|r| {
            let mut row = vec![names[r].to_string()];
            for c in columns {
                row.push(if r == 0 {
                    format!("{:.0}", c[0])
                } else {
                    fmt_z(c[r])
                });
            }
            row
        })
        .collect()
}

/// The five numbers of a ZStats in table order.
pub fn z_column(s: &ZStats) -> [f64; 5] {
    [s.n as f64, s.z_min, s.z_pos_max, s.z_ave, s.z_max]
}

/// Writes a table as CSV (header row, then rows).
pub fn write_table_csv(
    path: &Path,
    header: &[&str],
    rows: &[Vec<String>],
    comments: &[String],
) -> Result<()> {
    crate::output::write_atomic(path, |w| {
        for c in comments {
            writeln!(w, "# {c}")?;
        }
        writeln!(w, "{}", header.join(","))?;
        for r in rows {
            writeln!(w, "{}", r.join(","))?;
        }
        Ok(())
    })
}

/// The run parameters of a 2dFGRS simulation, for file headers.
pub fn twodf_header(r: &TwoDfResult, network: &str) -> Vec<(String, String)> {
    let p = &r.params;
    vec![
        (
            "simulation".into(),
            "2dFGRS slices on the faces of the network".into(),
        ),
        ("network".into(), network.into()),
        ("seed".into(), p.seed.to_string()),
        (
            "slices".into(),
            format!(
                "two, {} deg long x {} deg wide, centred on RA 0 and 180 deg (box axes as equatorial)",
                p.strip_width_deg, p.alpha_deg
            ),
        ),
        ("z_range".into(), format!("{} {}", p.z_min, p.z_max)),
        (
            "catalog_mags".into(),
            format!("{} {}", p.catalog_mags.0, p.catalog_mags.1),
        ),
        (
            "band_mags".into(),
            format!("{} {}", p.band_mags.0, p.band_mags.1),
        ),
        ("lf".into(), format!("{:?}", p.lf)),
        ("cosmology".into(), format!("{:?}", p.cosmo)),
        ("shells".into(), p.shells.to_string()),
        (
            "thickness_sigma".into(),
            p.thickness.map_or("none".into(), |t| t.sigma.to_string()),
        ),
        ("distance_unit".into(), p.scale.unit.into()),
    ]
}

/// The JSON summary of a 2dFGRS simulation (the CLI's `--json` keys).
pub fn twodf_json(r: &TwoDfResult) -> serde_json::Value {
    serde_json::json!({
        "galaxies": r.stats.n,
        "z_min": r.stats.z_min,
        "z_pos_max": r.stats.z_pos_max,
        "z_ave": r.stats.z_ave,
        "z_median": r.stats.z_median,
        "z_max": r.stats.z_max,
        "band_galaxies": r.band_galaxies,
        "band_expected": r.band_expected,
        "band_sd": r.band_sd,
        "band_expected_formula": r.band_expected_formula,
        "band_stats": r.band_stats,
        "theory_z_pos_max": r.theory_z_pos_max,
        "theory_band_z_pos_max": r.theory_band_z_pos_max,
        "law_mass_without_faces": r.law_mass_without_faces,
        "face_area": r.face_area,
        "pieces": r.pieces,
        "area_s": r.area_s,
        "sample_s": r.sample_s,
        "magnitudes_s": r.magnitudes_s,
        "params": r.params,
    })
}

/// Table 4 beside the paper's: rows of (2dFGRS, paper simulation, ours).
pub fn table4_rows(r: &TwoDfResult) -> Vec<Vec<String>> {
    z_table_rows(&[
        twodf::PAPER_2DFGRS,
        twodf::PAPER_SIMULATION,
        z_column(&r.stats),
    ])
}

/// Writes the 2dFGRS simulation's files into `dir` with names prefixed by `prefix`: the
/// catalog (CSV and FITS), the two cone diagrams (all galaxies; the band), Table 4 (CSV).
/// Returns the file names written (relative to `dir`).
pub fn write_twodf(
    r: &TwoDfResult,
    dir: &Path,
    prefix: &str,
    network: &str,
) -> Result<Vec<String>> {
    let p = &r.params;
    let mut out = Vec::new();
    let header = twodf_header(r, network);
    let cat = to_catalog(
        &r.galaxies,
        "voronet simulate 2dfgrs",
        Axes::Equatorial,
        p.cosmo.h0,
        Some("bJ"),
        p.cosmo.msun,
    )?;
    for ext in ["csv", "fits"] {
        let name = format!("{prefix}catalog.{ext}");
        writers::write_by_extension(&cat, &dir.join(&name), &header)?;
        out.push(name);
    }
    let note = format!(
        "Two slices {} x {} deg, {} <= z <= {}; Schechter N(z) of {} <= bJ <= {}; seed {}.",
        p.strip_width_deg,
        p.alpha_deg,
        p.z_min,
        p.z_max,
        p.catalog_mags.0,
        p.catalog_mags.1,
        p.seed
    );
    save_cone(
        &mut out,
        &dir.join(format!("{prefix}voro_2df_cones")),
        &cone(
            &r.galaxies,
            None,
            &format!(
                "voro_2df_cones: {} simulated galaxies on the faces (maximum of N(z) at z = {:.3})",
                r.stats.n, r.stats.z_pos_max
            ),
            &note,
            p.z_max,
        ),
    )?;
    let band_note = format!(
        "{} <= bJ <= {}: N_SC = {} (expected {:.0} +- {:.0}; the paper's formula gives {:.0} for N_C = {}).",
        p.band_mags.0,
        p.band_mags.1,
        r.band_galaxies,
        r.band_expected,
        r.band_sd,
        r.band_expected_formula,
        p.galaxies
    );
    save_cone(
        &mut out,
        &dir.join(format!("{prefix}voro_2df_cones_sel")),
        &cone(
            &r.galaxies,
            Some(&r.band),
            &format!(
                "voro_2df_cones_sel: {} <= bJ <= {} ({} galaxies, maximum of N(z) at z = {:.3})",
                p.band_mags.0,
                p.band_mags.1,
                r.band_galaxies,
                r.band_stats.map_or(f64::NAN, |s| s.z_pos_max)
            ),
            &band_note,
            p.z_max,
        ),
    )?;
    out.extend(write_twodf_table4(r, dir, prefix, network)?);
    Ok(out)
}

/// This process's part of the 2dFGRS simulation's catalog (CSV, the one-process catalog's
/// header and row format): `r.galaxies` are the catalog's rows `first..` (ids from
/// `first + 1`); `part` is (rank, ranks), written in a `# part:` header line beside the
/// one-process header lines (whose `# rows:` counts this file's rows).
pub fn write_twodf_part(
    r: &TwoDfResult,
    first: usize,
    part: (usize, usize),
    path: &Path,
    network: &str,
) -> Result<()> {
    let p = &r.params;
    let cat = crate::surveys::to_catalog_from(
        &r.galaxies,
        first,
        "voronet simulate 2dfgrs",
        Axes::Equatorial,
        p.cosmo.h0,
        Some("bJ"),
        p.cosmo.msun,
    )?;
    let mut header = twodf_header(r, network);
    header.push((
        "part".into(),
        format!(
            "rank {} of {}: rows {} to {} of the {} of the catalog (id = row)",
            part.0,
            part.1,
            first + 1,
            first + r.galaxies.len(),
            r.stats.n
        ),
    ));
    writers::write_csv(&cat, path, &header)
}

/// Table 4 of the 2dFGRS simulation (`{prefix}table4.csv` in `dir`); returns its name.
pub fn write_twodf_table4(
    r: &TwoDfResult,
    dir: &Path,
    prefix: &str,
    network: &str,
) -> Result<Vec<String>> {
    let header = twodf_header(r, network);
    let mut out = Vec::new();
    save_table(
        &mut out,
        dir,
        format!("{prefix}table4.csv"),
        &[
            "quantity",
            "2dFGRS (paper)",
            "simulation (paper)",
            "simulation (voronet)",
        ],
        &table4_rows(r),
        &header
            .iter()
            .map(|(k, v)| format!("{k}: {v}"))
            .collect::<Vec<_>>(),
    )?;
    Ok(out)
}

/// Table 4 with the lattice version beside the exact one.
pub fn table4_lattice_rows(r: &TwoDfResult, lat: &twodf::TwoDfLattice) -> Vec<Vec<String>> {
    z_table_rows(&[
        twodf::PAPER_SIMULATION,
        z_column(&r.stats),
        z_column(&lat.summary.stats),
    ])
}

/// Writes the lattice version's cone diagram and Table 4 (exact and lattice columns).
pub fn write_twodf_lattice(
    lat: &twodf::TwoDfLattice,
    r: &TwoDfResult,
    dir: &Path,
    prefix: &str,
) -> Result<Vec<String>> {
    let p = &r.params;
    let s = &lat.summary;
    let mut out = Vec::new();
    save_cone(
        &mut out,
        &dir.join(format!("{prefix}voro_2df_cones_lattice")),
        &cone(
            &lat.galaxies,
            None,
            &format!(
                "voro_2df_cones, lattice version: {} galaxies on face pixels ({} pixels, spacing {:.0} {})",
                s.stats.n, s.pixels, s.spacing, p.scale.unit
            ),
            &format!(
                "{} face pixels in the slices; {:.1}% of the galaxies on a pixel already taken.",
                s.face_pixels,
                100.0 * s.repeated
            ),
            p.z_max,
        ),
    )?;
    save_table(
        &mut out,
        dir,
        format!("{prefix}table4_lattice.csv"),
        &[
            "quantity",
            "simulation (paper, pixels)",
            "exact faces (voronet)",
            "face pixels (voronet)",
        ],
        &table4_lattice_rows(r, lat),
        &[format!(
            "lattice: {} pixels, spacing {} {}",
            s.pixels, s.spacing, p.scale.unit
        )],
    )?;
    Ok(out)
}

/// Saves a figure (PNG and SVG) into `dir` and records the file names in `out`.
fn save_plot<P: plots::Plot>(
    out: &mut Vec<String>,
    plot: &P,
    stem: &Path,
    w: u32,
    h: u32,
) -> Result<()> {
    for f in plots::save(plot, stem, w, h)? {
        out.push(file_name(&f));
    }
    Ok(())
}

/// Saves a cone diagram 1000 pixels wide (its height follows from the opening angle).
fn save_cone(out: &mut Vec<String>, stem: &Path, c: &sky::ConeDiagram) -> Result<()> {
    let (w, h) = c.size_for_width(1000);
    save_plot(out, c, stem, w, h)
}

/// Writes a CSV table into `dir` and records its name in `out`.
fn save_table(
    out: &mut Vec<String>,
    dir: &Path,
    name: String,
    header: &[&str],
    rows: &[Vec<String>],
    comments: &[String],
) -> Result<()> {
    write_table_csv(&dir.join(&name), header, rows, comments)?;
    out.push(name);
    Ok(())
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The paper section.
pub fn run(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    report.section("Simulated surveys: galaxies on the faces (Tables 4 and 5)");
    let net = ctx.paper_network()?;
    let t = &net.tessellation;
    let mut p = twodf::TwoDfParams::paper(ctx.seed)?;
    if ctx.quick {
        p.galaxies = 10_000;
    }
    let ts = std::time::Instant::now();
    let r = twodf::simulate(t, [0.0; 3], &p)?;
    let sim_s = ts.elapsed().as_secs_f64();
    let network = format!(
        "N_s = {}, side = {} km/s, amplify = {} (walled), observer at the centre",
        net.seeds.len(),
        net.preset.side,
        net.preset.amplify
    );
    for f in write_twodf(&r, &ctx.out_dir, "", &network)? {
        report.output(&f);
    }
    report.para(&format!(
        "**2dFGRS slices** (Figs. `voro_2df_cones`, `voro_2df_cones_sel`): {} galaxies drawn on \
         the faces inside two slices {} deg long and {} deg wide about the observer, {} <= z <= {}, \
         shell by shell ({} shells of dz = {}) following the closed-form Schechter N(z) of \
         {} <= bJ <= {} (Table 1 parameters, M_sun = 5.33, h = 0.623); each galaxy's bJ is drawn \
         from the LF conditional on its z. Network: {network}. Simulation {:.2} s (face areas \
         {:.2} s, sampling {:.2} s, magnitudes {:.2} s) after the network ({:.2} s).",
        r.stats.n,
        p.strip_width_deg,
        p.alpha_deg,
        p.z_min,
        p.z_max,
        p.shells,
        (p.z_max - p.z_min) / p.shells as f64,
        p.catalog_mags.0,
        p.catalog_mags.1,
        sim_s,
        r.area_s,
        r.sample_s,
        r.magnitudes_s,
        net.elapsed_s
    ));
    report.para("Table 4 (`zvalori`): real and simulated data of the 75° x 3° slices.");
    report.table(
        &[
            "",
            "2dFGRS (paper)",
            "simulation (paper)",
            "simulation (voronet)",
        ],
        &table4_rows(&r),
    );
    report.para(&format!(
        "z_pos-max is the centre of the fullest bin of width {} in z; the theoretical maximum \
         of N(z) for {} <= bJ <= {} is z = {:.4} (the paper's caption: 0.043). The band \
         {} <= bJ <= {} holds N_SC = {} galaxies against {:.1} +- {:.1} expected from the drawn \
         shell counts, and the paper's formula N_SC = N_C x (integral over the band) / (integral \
         over the catalog's range) gives {:.1} for N_C = {} (the paper: {} for N_C = {}); its \
         theoretical maximum is at z = {:.4} (the paper: 0.029). {:.2e} of the law's mass lies in \
         shells without faces in the slices and was renormalised away.",
        crate::catalog::stats::Z_POS_MAX_BIN,
        p.catalog_mags.0,
        p.catalog_mags.1,
        r.theory_z_pos_max,
        p.band_mags.0,
        p.band_mags.1,
        r.band_galaxies,
        r.band_expected,
        r.band_sd,
        r.band_expected_formula,
        p.galaxies,
        twodf::PAPER_BAND.0,
        twodf::PAPER_BAND.1,
        r.theory_band_z_pos_max,
        r.law_mass_without_faces
    ));
    report.para(
        "![voro_2df_cones](voro_2df_cones.png)\n\n![voro_2df_cones_sel](voro_2df_cones_sel.png)",
    );
    let lattice = twodf_lattice_part(ctx, report, &net, &r)?;
    let xi = twodf_xi_part(ctx, report, &r)?;
    let observer = observer_part(ctx, report, &p, &r)?;
    let allsky = allsky_part(ctx, report, &net)?;
    report.numbers.insert(
        "surveys".into(),
        serde_json::json!({
            "twodf": twodf_json(&r),
            "twodf_total_s": sim_s,
            "twodf_lattice": lattice,
            "twodf_xi": xi,
            "observer_tessellation": observer,
            "allsky": allsky,
        }),
    );
    Ok(())
}

fn twodf_lattice_part(
    ctx: &PaperContext,
    report: &mut Report,
    net: &super::PaperNetwork,
    r: &TwoDfResult,
) -> Result<serde_json::Value> {
    let pixels = if ctx.quick { 150 } else { 600 };
    let ts = std::time::Instant::now();
    let lat = twodf::simulate_lattice(&net.seeds, &net.preset.analysis_box()?, r, pixels)?;
    let lat_s = ts.elapsed().as_secs_f64();
    for f in write_twodf_lattice(&lat, r, &ctx.out_dir, "")? {
        report.output(&f);
    }
    let s = &lat.summary;
    report.para(&format!(
        "**Lattice version** (the paper's method): the {pixels}^3 lattice over the analysis cube (spacing {:.0} km/s) labelled by nearest seed, the face pixels of the slices (a 6-neighbour with another label: {} of the {} lattice points inside the slices), selected shell by shell with the same N(z) ({:.2} s). Table 4, exact faces and face pixels:",
        s.spacing, s.face_pixels, s.points, lat_s
    ));
    report.table(
        &[
            "",
            "simulation (paper, pixels)",
            "exact faces (voronet)",
            "face pixels (voronet)",
        ],
        &table4_lattice_rows(r, &lat),
    );
    report.para(&format!(
        "The difference is the lattice's: (1) near the observer the slices are thinner than one spacing (at r < {:.0} km/s, i.e. z < {:.3}, half a spacing exceeds the slice's half height r sin(1.5°)), so the slices hold almost no lattice point there and the pixel z_min is {:.3} against {:.4} on the exact faces; the paper's pixel simulation has 0.011; (2) the face pixels form a layer about {:.2} pixels per spacing^2 of exact face area, so where N(z) asks for more galaxies than a shell has face pixels they repeat ({:.0}% of the galaxies sit on a pixel already taken); (3) pixel positions are quantised to the lattice, which moves the mean distance by {:+.0} km/s. z_pos-max and z_ave agree within the histogram bin.",
        0.5 * s.spacing / (1.5f64).to_radians().sin(),
        0.5 * s.spacing / (1.5f64).to_radians().sin() / crate::photometry::flux::C_KMS,
        s.stats.z_min,
        r.stats.z_min,
        s.pixels_per_area,
        100.0 * s.repeated,
        s.mean_r_difference
    ));
    report.para("![lattice cones](voro_2df_cones_lattice.png)");
    let mut v = serde_json::to_value(s).unwrap_or_default();
    v["elapsed_s"] = lat_s.into();
    Ok(v)
}

fn twodf_xi_part(
    ctx: &PaperContext,
    report: &mut Report,
    r: &TwoDfResult,
) -> Result<serde_json::Value> {
    use crate::correlation::estimators::Estimator;
    use crate::correlation::pairs::{Bins, Config, Sample};
    use crate::correlation::survey::measure;
    let p = &r.params;
    // Mpc/h: km/s / (100 km/s/Mpc).
    let to_mpch = |v: [f64; 3]| v.map(|c| c / 100.0);
    let data: Vec<[f64; 3]> = r.galaxies.iter().map(|g| to_mpch(g.pos)).collect();
    let zs: Vec<f64> = r.galaxies.iter().map(|g| g.z).collect();
    let nr = data.len();
    let bins = Bins::log(40.0, 200.0, 12)?;
    let ds = Sample::new(&data);
    let mut sets = Vec::new();
    let mut out = serde_json::Map::new();
    let ts = std::time::Instant::now();
    for (law, name, key) in [
        (
            twodf::RandomLaw::Volume,
            "randoms ∝ z^2 (the paper's)",
            "volume",
        ),
        (
            twodf::RandomLaw::DataNz,
            "randoms with the data's N(z)",
            "data_nz",
        ),
    ] {
        let rnd: Vec<[f64; 3]> = twodf::slice_randoms(&r.slice, nr, law, &zs, p.scale, ctx.seed)?
            .into_iter()
            .map(to_mpch)
            .collect();
        let m = measure(
            Estimator::LandySzalay,
            &ds,
            Some(&Sample::new(&rnd)),
            &bins,
            &Config::default(),
        )?;
        out.insert(
            key.into(),
            serde_json::to_value(&m.bins).unwrap_or_default(),
        );
        sets.push((name, m.bins));
    }
    let xi_s = ts.elapsed().as_secs_f64();
    // Linear xi (it changes sign with N(z) randoms) against log s.
    let mut fig = plots::XyPlot::new(
        "correlation_due: Landy-Szalay xi(s) of the simulated 2dFGRS slices, 40-200 Mpc/h",
        "s [Mpc/h]",
        "xi_LS(s)",
    );
    fig.log_x = true;
    for (k, (name, b)) in sets.iter().enumerate() {
        fig.series.push(plots::Series {
            label: name.to_string(),
            points: b.iter().map(|x| (x.r, x.xi, x.xi_err_poisson)).collect(),
            style: plots::Style::ErrorBars,
            color: PALETTE[k],
        });
    }
    fig.series.push(plots::Series::new(
        "xi = 0",
        [(40.0, 0.0), (200.0, 0.0)],
        plots::Style::Dashed,
        PALETTE[5],
    ));
    for f in plots::save(&fig, &ctx.path("correlation_due"), 900, 650)? {
        report.output(&file_name(&f));
    }
    let rows: Vec<Vec<String>> = (0..sets[0].1.len())
        .map(|i| {
            let (a, b) = (&sets[0].1[i], &sets[1].1[i]);
            vec![
                format!("{:.1}", a.r),
                format!("{:.4} ± {:.4}", a.xi, a.xi_err_poisson),
                format!("{:.4} ± {:.4}", b.xi, b.xi_err_poisson),
            ]
        })
        .collect();
    report.para(&format!(
        "**Extended correlation analysis of the simulated slices** (Fig. `correlation_due`): Landy-Szalay xi(s) of the {} simulated galaxies (positions in Mpc/h, D = c z / 100) against {nr} randoms in the slices' geometry, either uniform in volume (the paper's z^2 law) or with the galaxies' own N(z), 12 log bins over 40-200 Mpc/h, Poisson errors ({:.1} s). The z^2 randoms ignore the flux limit, so xi rises with the N(z) mismatch; with N(z) randoms xi is the network's own large-scale signal.",
        data.len(),
        xi_s
    ));
    report.table(
        &["s [Mpc/h]", "xi_LS, z^2 randoms", "xi_LS, N(z) randoms"],
        &rows,
    );
    report.para("![correlation_due](correlation_due.png)");
    out.insert("elapsed_s".into(), xi_s.into());
    Ok(serde_json::Value::Object(out))
}

/// The distance range (km/s) of the observer's tessellation: where the simulated slices and
/// the SDSS zcat are both dense (z from 0.03 to 0.08).
const OBSERVER_CZ: (f64, f64) = (9_000.0, 24_000.0);

/// One row of the observer's-tessellation table.
fn observer_row(
    label: &str,
    pos: &[[f64; 3]],
    inside: &dyn Fn([f64; 2]) -> bool,
) -> Result<(Vec<String>, serde_json::Value)> {
    use crate::surveys::observer::{project_on_slice_plane, projected_cells};
    let pc = projected_cells(&project_on_slice_plane(pos, [0.0; 3]), inside)?;
    Ok((
        vec![
            label.to_string(),
            pos.len().to_string(),
            pc.cells.len().to_string(),
            format!("{:.4}", pc.var_norm_area),
        ],
        serde_json::json!({"label": label, "sites": pos.len(), "cells": pc.cells.len(),
            "mean_area": pc.mean_area, "var_norm_area": pc.var_norm_area}),
    ))
}

/// The observer's tessellation (spade's 2D Voronoi diagram of the slice's galaxies projected on
/// its plane): cell-area variance of the simulated slices, of Poisson points in the same
/// slices, and of the SDSS zcat's equatorial slice when the data are present.
fn observer_part(
    ctx: &PaperContext,
    report: &mut Report,
    p: &twodf::TwoDfParams,
    r: &TwoDfResult,
) -> Result<serde_json::Value> {
    use crate::surveys::observer::POISSON_VAR_NORM_AREA_2D;
    let (c0, c1) = OBSERVER_CZ;
    let half = 0.5 * p.strip_width_deg - 1.0;
    // The footprint: the distance range, and 1 deg inside either strip's edges (azimuths 0 and
    // 180 deg, the paper's two slices).
    let twodf_inside = move |q: [f64; 2]| {
        let d = q[0].hypot(q[1]);
        let az = q[1].atan2(q[0]).to_degrees().abs();
        d >= c0 && d <= c1 && (az <= half || az >= 180.0 - half)
    };
    let sim: Vec<[f64; 3]> = r.galaxies.iter().map(|g| g.pos).collect();
    let mut rows = Vec::new();
    let mut json = Vec::new();
    let (row, j) = observer_row(
        "simulated 2dFGRS slices (galaxies on the faces)",
        &sim,
        &twodf_inside,
    )?;
    rows.push(row);
    json.push(j);
    let zs: Vec<f64> = r.galaxies.iter().map(|g| g.z).collect();
    let slice = twodf::slices(p, [0.0; 3])?;
    let poisson = twodf::slice_randoms(
        &slice,
        sim.len(),
        twodf::RandomLaw::DataNz,
        &zs,
        p.scale,
        ctx.seed ^ 0x0b5e_47e5,
    )?;
    let (row, j) = observer_row(
        "Poisson points in the same slices, same N(z)",
        &poisson,
        &twodf_inside,
    )?;
    rows.push(row);
    json.push(j);
    let zcat = super::catalog::data_dir()
        .map(|d| d.join("sdss-main-zcat/zcat.dat"))
        .filter(|f| f.is_file());
    if let Some(f) = zcat {
        // Equatorial slice |Dec| <= 1.5 deg, RA 110-260 deg, distances r = c z (km/s).
        let opts = crate::catalog::ReadOptions {
            cosmology: crate::catalog::Cosmology::with_h0(1.0)?,
            ..crate::catalog::ReadOptions::default()
        };
        let c = crate::catalog::read(&f, crate::catalog::Format::Zcat, &opts)?;
        let pos: Vec<[f64; 3]> = c
            .galaxies
            .iter()
            .filter(|g| g.dec.abs() <= 1.5 && g.ra >= 110.0 && g.ra <= 260.0)
            .filter_map(|g| g.pos)
            .collect();
        let zcat_inside = move |q: [f64; 2]| {
            let d = q[0].hypot(q[1]);
            let ra = q[1].atan2(q[0]).to_degrees().rem_euclid(360.0);
            d >= c0 && d <= c1 && (111.0..=259.0).contains(&ra)
        };
        let (row, j) = observer_row(
            "SDSS zcat, -1.5 <= Dec <= 1.5 deg, RA 110-260 deg",
            &pos,
            &zcat_inside,
        )?;
        rows.push(row);
        json.push(j);
    }
    report.para(&format!(
        "**The observer's tessellation** (`surveys::observer`, spade's Delaunay dual): the 2D \
         Voronoi diagram of each slice's galaxies projected on its plane; cells counted when \
         their whole polygon lies at {c0}-{c1} km/s and 1 deg inside the slice's edges. \
         Poisson points in the plane give Var(A/<A>) = {POISSON_VAR_NORM_AREA_2D} (the 2D \
         Poisson-Voronoi law); projected slices broaden it (the density grows with distance), \
         and galaxies on the faces of the network broaden it further."
    ));
    report.table(
        &["sample", "galaxies", "cells counted", "Var(A/<A>)"],
        &rows,
    );
    Ok(serde_json::Value::Array(json))
}

fn allsky_part(
    ctx: &PaperContext,
    report: &mut Report,
    net: &super::PaperNetwork,
) -> Result<serde_json::Value> {
    use crate::catalog::{self, Format, ReadOptions};
    let file = super::catalog::data_dir().map(|d| d.join("2mrs-ned/allgalaxies_indexed.txt"));
    let Some(file) = file.filter(|f| f.is_file()) else {
        report.para(
            "**All-sky simulation**: skipped, it follows a real all-sky catalog: the 2MRS with NED redshifts (`2mrs-ned/allgalaxies_indexed.txt` under `$VORONET_DATA` or `../shared/data`; the 2MASS Redshift Survey, Huchra et al. 2012, with NED redshifts), or RC3 (VizieR VII/155) with `voronet simulate allsky --like FILE --format rc3`.",
        );
        return Ok(serde_json::json!({"skipped": "data absent"}));
    };
    let cat = catalog::read(&file, Format::TwoMrsNed, &ReadOptions::default())?;
    let (zs, bs): (Vec<f64>, Vec<f64>) = cat
        .galaxies
        .iter()
        .filter_map(|g| g.z.filter(|z| *z > 0.0).map(|z| (z, g.b)))
        .unzip();
    let z_max = zs.iter().cloned().fold(0.0, f64::max);
    let p = allsky::AllskyParams::paper(z_max, ctx.seed);
    let ts = std::time::Instant::now();
    let r = allsky::simulate(&net.tessellation, [0.0; 3], &zs, &bs, &p)?;
    let sim_s = ts.elapsed().as_secs_f64();
    let network = format!(
        "N_s = {}, side = {} km/s, amplify = {}",
        net.seeds.len(),
        net.preset.side,
        net.preset.amplify
    );
    for f in write_allsky(&r, "2MRS", &ctx.out_dir, "", &network)? {
        report.output(&f);
    }
    report.para(&format!(
        "**All-sky simulation** (the paper's RC3 runs; RC3 itself is not shipped, so the 2MRS with NED redshifts stands in): {} face points selected shell by shell ({} shells over 0 < z <= {:.4}) to follow the 2MRS z distribution, and by latitude (6° strips, acceptance ∝ F_i / dOmega_i) to follow its latitude distribution, so the Zone of Avoidance comes out of the selection (`mix_rc3`); the version without avoidance draws sum N_i = {} galaxies isotropically, N_i = M dOmega_i with M = {:.0} (`noavoid_rc3`); the radio sub-sample keeps each of those with p_rs = {} ({} sources, `rc3_radio`). {:.2} s. {:.2e} of the 2MRS galaxies lie in shells without faces (the 208 km/s about the observer) and were left out.",
        r.mix_stats.n,
        p.shells,
        p.z_max,
        r.noavoid_stats.n,
        r.latitudes.m,
        p.p_radio,
        r.radio.len(),
        sim_s,
        r.law_mass_without_faces
    ));
    report.para("Table 5 (`rc3catalog`) beside the paper's:");
    let hdr = table5_header("2MRS");
    let hdr: Vec<&str> = hdr.iter().map(String::as_str).collect();
    report.table(&hdr, &table5_rows(&r));
    report.para(&format!(
        "The paper's simulation column contradicts its own recipe: a sample selected to follow RC3's z distribution must have RC3's z_pos-max (5.6e-3) and z_ave (1.52e-2), yet the paper reports 8.9e-2 and 7.96e-2, and z_max 0.14 above RC3's 0.094; the numbers look like a sample uniform in volume up to z ~ 0.14 (whose z_ave would be 0.75 x 0.14 = 0.105, and whose z_pos-max is at the top of the range). Ours follow the recipe: z_pos-max {:.4} and z_ave {:.4} against the 2MRS {:.4} and {:.4}.",
        r.mix_stats.z_pos_max, r.mix_stats.z_ave, r.like.z_pos_max, r.like.z_ave
    ));
    report.para("![mix_rc3](mix_rc3.png)\n\n![noavoid_rc3](noavoid_rc3.png)\n\n![rc3_radio](rc3_radio.png)\n\n![latitudes](allsky_latitude.png)");
    let mut v = allsky_json(&r);
    v["elapsed_s"] = sim_s.into();
    Ok(v)
}

/// The JSON summary of an all-sky simulation (the CLI's `--json` keys).
pub fn allsky_json(r: &allsky::AllskyResult) -> serde_json::Value {
    serde_json::json!({
        "galaxies": r.mix_stats.n,
        "z_min": r.mix_stats.z_min,
        "z_pos_max": r.mix_stats.z_pos_max,
        "z_ave": r.mix_stats.z_ave,
        "z_median": r.mix_stats.z_median,
        "z_max": r.mix_stats.z_max,
        "noavoid_galaxies": r.noavoid_stats.n,
        "noavoid_stats": r.noavoid_stats,
        "radio": r.radio_stats.map_or(0, |s| s.n),
        "radio_stats": r.radio_stats,
        "like_galaxies": r.like.n,
        "like_z_median": r.like.z_median,
        "like_stats": r.like,
        "paper_m": r.latitudes.m,
        "law_mass_without_faces": r.law_mass_without_faces,
        "face_area": r.face_area,
        "area_s": r.area_s,
        "sample_s": r.sample_s,
        "params": r.params,
    })
}

/// Table 5 beside the paper's: RC3 and the paper's simulation without the Zone of Avoidance,
/// then the catalog used and our three samples.
pub fn table5_rows(r: &allsky::AllskyResult) -> Vec<Vec<String>> {
    let mut cols = vec![
        allsky::PAPER_RC3,
        allsky::PAPER_NOAVOID,
        z_column(&r.like),
        z_column(&r.mix_stats),
        z_column(&r.noavoid_stats),
    ];
    if let Some(s) = &r.radio_stats {
        cols.push(z_column(s));
    }
    z_table_rows(&cols)
}

/// Column names of [`table5_rows`].
pub fn table5_header(like: &str) -> Vec<String> {
    vec![
        "".into(),
        "RC3 (paper)".into(),
        "simulation without ZoA (paper)".into(),
        format!("{like} (data)"),
        "simulation with ZoA (voronet)".into(),
        "without ZoA (voronet)".into(),
        "radio sub-sample (voronet)".into(),
    ]
}

fn sky_map(
    gals: &[SimGalaxy],
    only: Option<&[usize]>,
    title: &str,
    note: &str,
    color: usize,
) -> sky::SkyMap {
    let mut m = sky::SkyMap::galactic(title);
    let pts: Vec<(f64, f64)> = match only {
        Some(idx) => idx.iter().map(|&i| (gals[i].lon, gals[i].lat)).collect(),
        None => gals.iter().map(|g| (g.lon, g.lat)).collect(),
    };
    m.points.push(sky::SkyPoints {
        label: format!("{} simulated galaxies", pts.len()),
        lon_lat: pts,
        color: PALETTE[color % PALETTE.len()],
        size: 2,
    });
    m.note = note.into();
    m
}

/// The header lines of the all-sky simulation's files.
fn allsky_header(r: &allsky::AllskyResult, like: &str, network: &str) -> Vec<(String, String)> {
    let p = &r.params;
    vec![
        (
            "simulation".into(),
            format!("all-sky catalog like {like} on the faces of the network"),
        ),
        ("network".into(), network.into()),
        ("seed".into(), p.seed.to_string()),
        ("z_max".into(), p.z_max.to_string()),
        ("shells".into(), p.shells.to_string()),
        ("strip_deg".into(), p.strip_deg.to_string()),
        ("p_radio".into(), p.p_radio.to_string()),
        (
            "axes".into(),
            "box axes read as galactic (l from +X to +Y, b to +Z)".into(),
        ),
        ("distance_unit".into(), p.scale.unit.into()),
    ]
}

/// Writes the all-sky simulation's files: catalogs (with and without avoidance, CSV and FITS;
/// the radio sub-sample as CSV), the maps `mix_rc3`, `noavoid_rc3`, `rc3_radio`, the latitude
/// histogram (figure and CSV) and Table 5 (CSV).
pub fn write_allsky(
    r: &allsky::AllskyResult,
    like: &str,
    dir: &Path,
    prefix: &str,
    network: &str,
) -> Result<Vec<String>> {
    let p = &r.params;
    let mut out = Vec::new();
    let header = allsky_header(r, like, network);
    let h0 = crate::photometry::flux::H0_PAPER;
    let radio: Vec<SimGalaxy> = r.radio.iter().map(|&i| r.noavoid[i]).collect();
    for (gals, stem, what) in [
        (&r.mix, "allsky_catalog", "with the Zone of Avoidance"),
        (
            &r.noavoid,
            "allsky_noavoid",
            "without the Zone of Avoidance",
        ),
        (
            &radio,
            "allsky_radio",
            "radio sub-sample of the version without avoidance",
        ),
    ] {
        let cat = to_catalog(
            gals,
            &format!("voronet simulate allsky ({what})"),
            Axes::Galactic,
            h0,
            None,
            5.33,
        )?;
        let exts: &[&str] = if stem == "allsky_radio" {
            &["csv"]
        } else {
            &["csv", "fits"]
        };
        for ext in exts {
            let name = format!("{prefix}{stem}.{ext}");
            writers::write_by_extension(&cat, &dir.join(&name), &header)?;
            out.push(name);
        }
    }
    let note = format!(
        "Galactic coordinates (the box axes); 0 < z <= {}; seed {}.",
        p.z_max, p.seed
    );
    for (m, stem) in [
        (
            sky_map(
                &r.mix,
                None,
                &format!(
                    "mix_rc3: {} galaxies on the faces following {like} in z and in latitude",
                    r.mix.len()
                ),
                &note,
                0,
            ),
            "mix_rc3",
        ),
        (
            sky_map(
                &r.noavoid,
                None,
                &format!(
                    "noavoid_rc3: {} galaxies, 6° strips filled with N_i = M dOmega_i (no Zone of Avoidance)",
                    r.noavoid.len()
                ),
                &note,
                1,
            ),
            "noavoid_rc3",
        ),
        (
            sky_map(
                &r.noavoid,
                Some(&r.radio),
                &format!(
                    "rc3_radio: {} radio sources (p_rs = {})",
                    r.radio.len(),
                    p.p_radio
                ),
                &note,
                2,
            ),
            "rc3_radio",
        ),
    ] {
        save_plot(
            &mut out,
            &m,
            &dir.join(format!("{prefix}{stem}")),
            1100,
            640,
        )?;
    }
    out.extend(write_allsky_tables(r, like, dir, prefix, network)?);
    Ok(out)
}

/// The all-sky simulation's files that need only its counts and statistics: the latitude
/// figure and table, Table 5 (written by rank 0 of a per-rank run too).
pub fn write_allsky_tables(
    r: &allsky::AllskyResult,
    like: &str,
    dir: &Path,
    prefix: &str,
    network: &str,
) -> Result<Vec<String>> {
    let p = &r.params;
    let header = allsky_header(r, like, network);
    let mut out = Vec::new();
    let l = &r.latitudes;
    let mix: Vec<f64> = l.mix.iter().map(|&c| c as f64).collect();
    let ni: Vec<f64> = l.n_i.iter().map(|&c| c as f64).collect();
    let na: Vec<f64> = l.noavoid.iter().map(|&c| c as f64).collect();
    let fig = sky::latitude_plot(
        &format!(
            "Galaxies per {}° latitude strip: {like} and the simulations",
            p.strip_deg
        ),
        &l.edges,
        &l.like,
        &[
            ("simulation with the Zone of Avoidance", &mix),
            (&format!("N_i = M dOmega_i, M = {:.0}", l.m), &ni),
            ("simulation without avoidance", &na),
        ],
        &[],
    );
    save_plot(
        &mut out,
        &fig,
        &dir.join(format!("{prefix}allsky_latitude")),
        1000,
        600,
    )?;
    let rows: Vec<Vec<String>> = (0..l.like.len())
        .map(|i| {
            vec![
                l.edges[i].to_string(),
                l.edges[i + 1].to_string(),
                l.solid_angle[i].to_string(),
                l.like[i].to_string(),
                l.mix[i].to_string(),
                l.n_i[i].to_string(),
                l.noavoid[i].to_string(),
                l.weight[i].to_string(),
            ]
        })
        .collect();
    save_table(
        &mut out,
        dir,
        format!("{prefix}allsky_latitude.csv"),
        &[
            "b_lo_deg",
            "b_hi_deg",
            "solid_angle_sr",
            "data",
            "simulation_with_zoa",
            "n_i",
            "simulation_without_zoa",
            "selection_weight",
        ],
        &rows,
        &[format!("like: {like}"), format!("M = {}", l.m)],
    )?;
    let name = format!("{prefix}table5.csv");
    let hdr = table5_header(like);
    let hdr: Vec<&str> = hdr.iter().map(String::as_str).collect();
    let mut hdr = hdr;
    hdr[0] = "quantity";
    write_table_csv(
        &dir.join(&name),
        &hdr,
        &table5_rows(r),
        &header
            .iter()
            .map(|(k, v)| format!("{k}: {v}"))
            .collect::<Vec<_>>(),
    )?;
    out.push(name);
    Ok(out)
}

/// This process's parts of the all-sky simulation's three catalogs (CSV, the one-process
/// header and row format) in `dir`: `{stem}.rank{R}.csv` for `allsky_catalog`, `allsky_noavoid`
/// and `allsky_radio`; `first` are the first rows of its runs of the three catalogs (ids from
/// `first + 1`), `part` (rank, ranks). Returns the file names and each file's row count.
pub fn write_allsky_parts(
    r: &allsky::AllskyResult,
    first: [usize; 3],
    part: (usize, usize),
    like: &str,
    dir: &Path,
    network: &str,
) -> Result<Vec<(String, usize)>> {
    let h0 = crate::photometry::flux::H0_PAPER;
    let radio: Vec<SimGalaxy> = r.radio.iter().map(|&i| r.noavoid[i]).collect();
    let totals = [
        r.mix_stats.n,
        r.noavoid_stats.n,
        r.radio_stats.map_or(0, |s| s.n),
    ];
    let mut out = Vec::new();
    for (c, (gals, stem, what)) in [
        (&r.mix, "allsky_catalog", "with the Zone of Avoidance"),
        (
            &r.noavoid,
            "allsky_noavoid",
            "without the Zone of Avoidance",
        ),
        (
            &radio,
            "allsky_radio",
            "radio sub-sample of the version without avoidance",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let cat = crate::surveys::to_catalog_from(
            gals,
            first[c],
            &format!("voronet simulate allsky ({what})"),
            Axes::Galactic,
            h0,
            None,
            5.33,
        )?;
        let mut header = allsky_header(r, like, network);
        header.push((
            "part".into(),
            format!(
                "rank {} of {}: rows {} to {} of the {} of the catalog (id = row)",
                part.0,
                part.1,
                first[c] + 1,
                first[c] + gals.len(),
                totals[c]
            ),
        ));
        let name = format!("{stem}.rank{}.csv", part.0);
        writers::write_csv(&cat, &dir.join(&name), &header)?;
        out.push((name, gals.len()));
    }
    Ok(out)
}
