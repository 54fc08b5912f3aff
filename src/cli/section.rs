//! `voronet section plane|slice|sphere`: analytic sections of the exact network.
//!
//! Units: distances are in the box's units. `--z Z` gives r = c z with c = 299,792.458 km/s
//! (box in km/s, as the paper preset), or r = c z / H0 in Mpc when `--h0` is given.

use super::common::{SeedArgs, progress_bar};
use std::path::PathBuf;
use voronet::lattice as ls;
use voronet::photometry::flux::C_KMS;
use voronet::presets::NetworkPreset;
use voronet::sections::{self, plane, slice::Slice, sphere};
use voronet::tessellate::{Domain, Options, Tessellation};

/// Adds the lattice agreement to the summary: the whole record under `lattice`, plus the
/// headline keys (face pixels within one spacing of the exact section; exact section within
/// the proven bound of a face pixel: 1/sqrt(2) spacing for the plane, sqrt(3) in 3D).
fn put_lattice(
    out: &mut serde_json::Value,
    ag: &ls::sections::Agreement,
    pixels: usize,
    t0: std::time::Instant,
) {
    let bound = if ag.section == "plane" {
        ls::sections::RADII[1]
    } else {
        ls::sections::RADII[3]
    };
    let frac = |v: &[[f64; 2]], d: f64| v.iter().find(|x| x[0] == d).map(|x| x[1]);
    out["lattice_pixels"] = pixels.into();
    out["lattice_face_pixels"] = ag.face_pixels.into();
    out["lattice_within_1px"] = frac(&ag.within, 1.0).into();
    out["exact_covered"] = frac(&ag.covered, bound).into();
    out["exact_covered_within_px"] = bound.into();
    out["lattice_s"] = t0.elapsed().as_secs_f64().into();
    out["lattice"] = serde_json::to_value(ag).unwrap_or_default();
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    Plane,
    Slice,
    Sphere,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Preset {
    /// N_s = 137,998 Poisson seeds in a walled cube of 1.2 x 131,908 km/s about the observer.
    Paper,
}

/// Arguments of `voronet section`.
#[derive(Debug, clap::Args)]
pub struct SectionArgs {
    /// Which section.
    #[arg(value_enum)]
    pub kind: Kind,
    #[command(flatten)]
    pub seeds: SeedArgs,
    /// The paper's network (overrides --seeds, --side, --periodic; --seed still applies).
    #[arg(long, value_enum, conflicts_with = "points")]
    pub preset: Option<Preset>,
    /// Plane: position z = centre + D.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub offset: f64,
    /// Plane: keep only the azimuth strips within --r-max (the paper's cut_middle).
    #[arg(long)]
    pub strips: bool,
    /// Sphere: radius in box units.
    #[arg(long, conflicts_with = "z", allow_hyphen_values = true)]
    pub radius: Option<f64>,
    /// Sphere: redshift; r = c z (km/s) or c z / H0 (Mpc with --h0).
    #[arg(long, allow_hyphen_values = true)]
    pub z: Option<f64>,
    /// H0 in km/s/Mpc for redshift to distance (r = c z / H0 in Mpc); default: r = c z in km/s.
    #[arg(long, allow_hyphen_values = true)]
    pub h0: Option<f64>,
    /// Slice: opening angle alpha in degrees (|latitude| <= alpha / 2).
    #[arg(long, default_value_t = 3.0, allow_hyphen_values = true)]
    pub alpha: f64,
    /// Slice / strips: width of each azimuth strip (deg); two strips centred on 0 and 180 deg.
    #[arg(long, default_value_t = 75.0, allow_hyphen_values = true)]
    pub strip_width: f64,
    /// Slice: minimum distance (box units).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub r_min: f64,
    /// Slice / strips: maximum distance (default: half the analysis cube, or the box).
    #[arg(long, allow_hyphen_values = true)]
    pub r_max: Option<f64>,
    /// Write the geometry (segments, slice boundary pieces, or arcs) to this CSV file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write a figure to STEM.png and STEM.svg.
    #[arg(long)]
    pub figure: Option<PathBuf>,
    /// Print one JSON summary object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Also compute the section by the lattice method (PIXELS^3 points over the analysis cube;
    /// the plane on a PIXELS^2 grid) and add the agreement to the summary (`lattice`); with
    /// --figure, also writes STEM_lattice.png/svg (lattice over exact).
    #[arg(long, value_name = "PIXELS")]
    pub lattice: Option<usize>,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = voronet::limits::parse_count)]
    pub threads: Option<usize>,
}

/// Flag checks before any work: finite angles and distances, ordered ranges, lattice size.
fn check_section(a: &SectionArgs) -> anyhow::Result<()> {
    use voronet::limits as l;
    l::finite("--offset", a.offset)?;
    if a.alpha != 0.0 || a.kind == Kind::Slice {
        let min = voronet::sections::slice::MIN_ALPHA_DEG;
        if !(a.alpha.is_finite() && a.alpha >= min && a.alpha < 180.0) {
            anyhow::bail!(
                "invalid --alpha {}: the opening angle must be at least {min} deg (thinner \
                 slices lose the face area to rounding) and below 180 deg",
                l::num(a.alpha)
            );
        }
    }
    if !(a.strip_width.is_finite() && a.strip_width > 0.0 && a.strip_width <= 180.0) {
        anyhow::bail!(
            "invalid --strip-width {}: must be in (0, 180] deg",
            l::num(a.strip_width)
        );
    }
    l::non_negative("--r-min", a.r_min)?;
    if let Some(r) = a.r_max {
        l::positive("--r-max", r)?;
        l::range("--r-min", a.r_min, "--r-max", r)?;
    }
    if let Some(r) = a.radius {
        l::positive("--radius", r)?;
    }
    if let Some(h) = a.h0 {
        l::within("--h0", h, 1.0, 10_000.0)?;
    }
    if let Some(z) = a.z {
        l::within("--z", z, 1e-9, 1_000.0)?;
    }
    if let Some(px) = a.lattice {
        let (dims, bytes, what) = match a.kind {
            Kind::Plane => (2, l::BYTES_PER_PLANE_POINT, "the plane's grid"),
            _ => (3, l::BYTES_PER_SECTION_POINT, "the analysis cube"),
        };
        l::lattice_pixels(
            "--lattice",
            px.min(i64::MAX as usize) as i64,
            dims,
            bytes,
            what,
        )?;
    }
    Ok(())
}

/// The box, the seeds, the observer, half the analysis cube and the distance unit.
type Network = (Domain, Vec<[f64; 3]>, [f64; 3], f64, String);

fn network(a: &SectionArgs) -> anyhow::Result<Network> {
    Ok(match a.preset {
        Some(Preset::Paper) => {
            let p = NetworkPreset::PAPER;
            let d = p.seeded_box()?;
            let s = voronet::seeds::poisson(p.seeds, &d, a.seeds.seed);
            (d, s, [0.0; 3], 0.5 * p.side, "km/s".into())
        }
        None => {
            let (d, s) = a.seeds.load()?;
            let c = [0, 1, 2].map(|i| 0.5 * (d.lo[i] + d.hi[i]));
            (d, s, c, 0.5 * a.seeds.side, "box units".into())
        }
    })
}

/// Runs the command in one output transaction: its outputs are committed together at the
/// end, or none are (`voronet::output`, docs/limits.md).
pub fn run(a: SectionArgs, progress: bool) -> anyhow::Result<()> {
    voronet::output::transaction(|| run_body(a, progress))
}

fn run_body(a: SectionArgs, progress: bool) -> anyhow::Result<()> {
    if let Some(p) = &a.csv {
        voronet::output::claim("--csv", p)?;
    }
    // The figure's stem keeps any dots (e.g. `sphere_z0.04`): PNG and SVG are appended
    // (plots::figure_path).
    let figure = a.figure.clone();
    if let Some(stem) = &figure {
        voronet::output::claim_figure("--figure", stem)?;
    }
    check_section(&a)?;
    let (domain, seeds, obs, half, unit) = network(&a)?;
    if a.kind == Kind::Plane {
        let z = obs[2] + a.offset;
        let (lo, hi) = (domain.lo[2], domain.hi[2]);
        let ok = if domain.periodic {
            z >= lo && z < hi
        } else {
            z > lo && z < hi
        };
        if !ok {
            let half_h = 0.5 * (hi - lo);
            anyhow::bail!(
                "invalid --offset {}: the plane z = {z} must lie strictly inside the box ({lo} < \
                 z < {hi}{}), i.e. |--offset| < {half_h}",
                voronet::limits::num(a.offset),
                if domain.periodic {
                    "; periodic: z = lo allowed"
                } else {
                    ", not on a wall"
                }
            );
        }
    }
    // The lattice's cube: the preset's analysis cube, else the whole (walled) box.
    let lattice = match a.lattice {
        Some(px) => {
            let cube = match a.preset {
                Some(Preset::Paper) => NetworkPreset::PAPER.analysis_box()?,
                None => domain,
            };
            let lat = voronet::lattice::Lattice::over(&cube, px)?;
            lat.check_inside(&domain)?;
            Some(lat)
        }
        None => None,
    };
    let lattice_stem = figure.as_ref().map(|f| {
        let png = voronet::plots::figure_path(f, "png");
        let s = png.to_string_lossy();
        PathBuf::from(format!("{}_lattice", &s[..s.len() - ".png".len()]))
    });
    if let (Some(_), Some(stem)) = (&lattice, &lattice_stem) {
        voronet::output::claim_figure("--figure (lattice overlay)", stem)?;
    }
    let radius = match (a.radius, a.z) {
        (Some(r), _) => Some(r),
        (None, Some(z)) => {
            if !(z.is_finite() && z > 0.0) {
                anyhow::bail!("invalid --z {z}: must be a positive redshift");
            }
            Some(match a.h0 {
                Some(h) if h.is_finite() && h > 0.0 => C_KMS * z / h,
                Some(h) => anyhow::bail!("invalid --h0 {h}: must be positive (km/s/Mpc)"),
                None => C_KMS * z,
            })
        }
        (None, None) => None,
    };
    let r_max = a.r_max.unwrap_or(half);
    // Distances must keep the section inside the network (checked here, before the
    // tessellation, naming the flag; the library checks the same).
    let inscribed = (0..3)
        .map(|c| (obs[c] - domain.lo[c]).min(domain.hi[c] - obs[c]))
        .fold(f64::INFINITY, f64::min);
    let num = voronet::limits::num;
    if a.kind == Kind::Sphere
        && let Some(r) = radius
        && r > inscribed
    {
        let given = match (a.radius, a.z) {
            (Some(r), _) => format!("--radius {}", num(r)),
            (None, Some(z)) => format!("--z {} (r = {} {unit})", num(z), num(r)),
            _ => format!("radius {}", num(r)),
        };
        anyhow::bail!(
            "invalid {given}: the sphere must stay inside the box, within {} {unit} of the \
             observer (its distance to the nearest wall)",
            num(inscribed)
        );
    }
    if (a.kind == Kind::Slice || a.strips) && r_max > inscribed {
        anyhow::bail!(
            "invalid --r-max {}: must be at most {} {unit}, the observer's distance to the nearest \
             wall",
            num(r_max),
            num(inscribed)
        );
    }
    let pool = super::common::pool(a.threads)?;
    let bar = progress_bar(progress, seeds.len() as u64, "cells");
    let cb = |n: usize| bar.set_position(n as u64);
    let t0 = std::time::Instant::now();
    let t = pool.install(|| {
        Tessellation::new(
            &domain,
            &seeds,
            &Options {
                progress: Some(&cb),
                ..Default::default()
            },
        )
    })?;
    let tess_s = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let w = a.strip_width.to_radians();
    let strips = vec![
        (-0.5 * w, 0.5 * w),
        (
            std::f64::consts::PI - 0.5 * w,
            std::f64::consts::PI + 0.5 * w,
        ),
    ];
    let params = serde_json::json!({
        "kind": format!("{:?}", a.kind).to_lowercase(),
        "network": match a.preset {
            Some(_) => serde_json::json!({"seeds": seeds.len(), "rng_seed": a.seeds.seed, "box": domain}),
            None => a.seeds.parameters(&domain, seeds.len()),
        },
        "preset": a.preset.map(|_| NetworkPreset::PAPER),
        "observer": obs, "offset": a.offset, "radius": radius, "z": a.z, "h0": a.h0,
        "alpha_deg": a.alpha, "strip_width_deg": a.strip_width, "r_min": a.r_min, "r_max": r_max,
        "unit": unit,
    });
    let header = [
        format!("voronet {} section", env!("CARGO_PKG_VERSION")),
        format!("parameters: {params}"),
    ];
    let ts = std::time::Instant::now();
    let mut out = serde_json::json!({
        "segments": null, "total_length": null, "section_cells": null, "mean_cell_area": null,
        "arcs": null, "total_arc_length": null, "face_area_in_slice": null,
    });
    match a.kind {
        Kind::Plane => {
            let z = obs[2] + a.offset;
            let s = pool.install(|| plane::plane_section(&t, z))?;
            let elapsed = ts.elapsed().as_secs_f64();
            let n = s.network().count();
            let area = s.total_area();
            out["segments"] = n.into();
            out["total_length"] = s.total_length().into();
            out["section_cells"] = s.cells.len().into();
            out["mean_cell_area"] = (area / s.cells.len() as f64).into();
            out["mean_sides"] =
                (s.cells.iter().map(|c| c.sides as f64).sum::<f64>() / s.cells.len() as f64).into();
            out["section_area"] = area.into();
            out["elapsed_s"] = elapsed.into();
            if let Some(p) = &a.csv {
                voronet::output::write_atomic(p, |w| {
                    for h in &header {
                        writeln!(w, "# {h}")?;
                    }
                    writeln!(w, "face,owner,neighbor,wall,x1,y1,x2,y2,length")?;
                    for sg in &s.segments {
                        let f = &t.faces[sg.face as usize];
                        let nb = match f.neighbor() {
                            voronet::tessellate::Neighbor::Cell(c) => c as i64,
                            voronet::tessellate::Neighbor::Wall { axis, high } => {
                                -(1 + 2 * axis as i64 + high as i64)
                            }
                        };
                        writeln!(
                            w,
                            "{},{},{nb},{},{:e},{:e},{:e},{:e},{:e}",
                            sg.face,
                            f.owner,
                            sg.wall,
                            sg.a[0],
                            sg.a[1],
                            sg.b[0],
                            sg.b[1],
                            sg.length()
                        )?;
                    }
                    Ok(())
                })?;
            }
            if let Some(stem) = &figure {
                let st: &[(f64, f64)] = if a.strips { &strips } else { &[] };
                let fig = voronet::plots::sections::plane_figure(
                    &s,
                    [obs[0], obs[1]],
                    st,
                    r_max,
                    &format!("Plane cut V_p(2,3) at z = {z} ({} seeds)", seeds.len()),
                    &unit,
                );
                let (w, h) = voronet::plots::sections::size_for(fig.window, 1000);
                voronet::plots::save(&fig, stem, w, h)?;
            }
            if let Some(lat) = &lattice {
                let t1 = std::time::Instant::now();
                let ns = ls::NearestSeed::new(&seeds, *lat)?;
                let side = lat.hi()[0] - lat.lo[0];
                let pl = pool.install(|| {
                    ls::sections::plane_lattice(&ns, z, [lat.lo[0], lat.lo[1]], side, lat.pixels)
                })?;
                let ag = pool.install(|| ls::sections::plane_agreement(&t, &s, &pl))?;
                put_lattice(&mut out, &ag, lat.pixels, t1);
                if let Some(stem) = &lattice_stem {
                    let c = [lat.lo[0] + 0.5 * side, lat.lo[1] + 0.5 * side];
                    let fig = voronet::plots::lattice::plane_overlay(
                        &s,
                        &pl,
                        c,
                        0.5 * side,
                        &format!(
                            "Plane z = {z}: lattice {} pixels vs exact ({} seeds)",
                            lat.pixels,
                            seeds.len()
                        ),
                        &unit,
                    );
                    let (w, h) = voronet::plots::sections::size_for(fig.window, 1000);
                    voronet::plots::save(&fig, stem, w, h)?;
                }
            }
        }
        Kind::Slice => {
            let sl = Slice {
                observer: obs,
                alpha: a.alpha.to_radians(),
                strips: strips.clone(),
                r_min: a.r_min,
                r_max,
            };
            let faces = pool.install(|| sections::slice::slice_section(&t, &sl))?;
            let elapsed = ts.elapsed().as_secs_f64();
            let area: f64 = faces.iter().map(|f| f.area).sum();
            out["face_area_in_slice"] = area.into();
            out["faces_in_slice"] = faces.len().into();
            out["slice_volume"] = sl.volume().into();
            out["area_per_volume"] = (area / sl.volume()).into();
            out["elapsed_s"] = elapsed.into();
            if let Some(p) = &a.csv {
                voronet::output::write_atomic(p, |w| {
                    for h in &header {
                        writeln!(w, "# {h}")?;
                    }
                    writeln!(
                        w,
                        "# pieces in global coordinates; conic/circle pieces sampled at 9 points, x;y;z separated by |"
                    )?;
                    writeln!(w, "face,face_area_in_slice,piece,kind,points")?;
                    for f in &faces {
                        for (k, p) in f.pieces.iter().enumerate() {
                            let pts: Vec<String> = p
                                .sample(8)
                                .iter()
                                .map(|q| {
                                    format!(
                                        "{:e};{:e};{:e}",
                                        q[0] + obs[0],
                                        q[1] + obs[1],
                                        q[2] + obs[2]
                                    )
                                })
                                .collect();
                            writeln!(
                                w,
                                "{},{:e},{k},{},{}",
                                f.face,
                                f.area,
                                p.kind(),
                                pts.join("|")
                            )?;
                        }
                    }
                    Ok(())
                })?;
            }
            if let Some(stem) = &figure {
                let fig = voronet::plots::sections::slice_figure(
                    &faces,
                    &sl,
                    &format!(
                        "Slice cut: two strips of {} deg, alpha = {} deg ({} seeds)",
                        a.strip_width,
                        a.alpha,
                        seeds.len()
                    ),
                    &unit,
                );
                let (w, h) = voronet::plots::sections::size_for(fig.window, 1000);
                voronet::plots::save(&fig, stem, w, h)?;
            }
            if let Some(lat) = &lattice {
                let t1 = std::time::Instant::now();
                let ns = ls::NearestSeed::new(&seeds, *lat)?;
                let reg = pool.install(|| ls::sections::slice_lattice(&ns, lat, &sl))?;
                let ag = pool.install(|| ls::sections::slice_agreement(&t, &faces, &sl, &reg));
                put_lattice(&mut out, &ag, lat.pixels, t1);
                if let Some(stem) = &lattice_stem {
                    let fig = voronet::plots::lattice::slice_overlay(
                        &faces,
                        &sl,
                        &reg,
                        None,
                        &format!(
                            "Slice: lattice {} pixels vs exact ({} seeds)",
                            lat.pixels,
                            seeds.len()
                        ),
                        &unit,
                    );
                    let (w, h) = voronet::plots::sections::size_for(fig.window, 1000);
                    voronet::plots::save(&fig, stem, w, h)?;
                }
            }
        }
        Kind::Sphere => {
            let Some(r) = radius else {
                anyhow::bail!("section sphere needs --radius R or --z Z");
            };
            let arcs = pool.install(|| sphere::sphere_section(&t, obs, r))?;
            let elapsed = ts.elapsed().as_secs_f64();
            let len: f64 = arcs.iter().map(|a| a.length()).sum();
            out["arcs"] = arcs.len().into();
            out["total_arc_length"] = len.into();
            out["radius"] = r.into();
            out["length_per_area"] = (len / (4.0 * std::f64::consts::PI * r * r)).into();
            out["elapsed_s"] = elapsed.into();
            if let Some(p) = &a.csv {
                voronet::output::write_atomic(p, |w| {
                    for h in &header {
                        writeln!(w, "# {h}")?;
                    }
                    writeln!(
                        w,
                        "face,ax,ay,az,bx,by,bz,lon_a,lat_a,lon_b,lat_b,rho,t0,t1,length,closed"
                    )?;
                    for arc in &arcs {
                        let ll = arc.lon_lat(1);
                        let (pa, pb) = (arc.a, arc.b);
                        writeln!(
                            w,
                            "{},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{},{},{:e},{},{},{:e},{}",
                            arc.face,
                            pa[0] + obs[0],
                            pa[1] + obs[1],
                            pa[2] + obs[2],
                            pb[0] + obs[0],
                            pb[1] + obs[1],
                            pb[2] + obs[2],
                            ll[0].0,
                            ll[0].1,
                            ll[1].0,
                            ll[1].1,
                            arc.rho,
                            arc.t0,
                            arc.t1,
                            arc.length(),
                            arc.closed
                        )?;
                    }
                    Ok(())
                })?;
            }
            if let Some(stem) = &figure {
                let title = match a.z {
                    Some(z) => format!(
                        "V_s(2,3) at z = {z} (r = {r:.0} {unit}), {} seeds",
                        seeds.len()
                    ),
                    None => format!("V_s(2,3) at r = {r} {unit}, {} seeds", seeds.len()),
                };
                let map = voronet::plots::sections::sphere_map(&arcs, &title, "", 1.0);
                voronet::plots::save(&map, stem, 1200, 700)?;
            }
            if let Some(lat) = &lattice {
                let t1 = std::time::Instant::now();
                let ns = ls::NearestSeed::new(&seeds, *lat)?;
                let reg = pool.install(|| ls::sections::shell_lattice(&ns, lat, obs, r))?;
                let ag = pool.install(|| ls::sections::shell_agreement(&t, &arcs, obs, r, &reg));
                put_lattice(&mut out, &ag, lat.pixels, t1);
                if let Some(stem) = &lattice_stem {
                    let map = voronet::plots::lattice::shell_overlay(
                        &arcs,
                        obs,
                        &reg,
                        &format!(
                            "Sphere r = {r:.0} {unit}: lattice {} pixels vs exact",
                            lat.pixels
                        ),
                        "",
                    );
                    voronet::plots::save(&map, stem, 1200, 700)?;
                }
            }
        }
    }
    out["tessellate_s"] = tess_s.into();
    out["threads"] = pool.current_num_threads().into();
    out["parameters"] = params;
    if a.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        eprintln!("{}", serde_json::to_string_pretty(&out)?);
    }
    Ok(())
}
