//! Cut a Voronoi network with the plane Z = 0.5 and draw the section (the paper's V_p(2,3)) as
//! SVG and PNG, with axes, units and a legend.
//!
//! Run with `cargo run --release --example plane_section_svg [OUT_STEM]`
//! (default `out/examples/plane_section`, writing `.svg` and `.png`).

use std::path::PathBuf;
use voronet::{Domain, Options, Tessellation};

fn main() -> voronet::Result<()> {
    let stem = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/examples/plane_section".into()),
    );
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| voronet::Error::Input(format!("cannot create {}: {e}", dir.display())))?;
    }
    // 400 seeds in a walled unit cube.
    let domain = Domain::cube(1.0, false)?;
    let seeds = voronet::seeds::try_poisson(400, &domain, 3)?;
    let t = Tessellation::new(&domain, &seeds, &Options::default())?;
    let cut = voronet::plane_section(&t, 0.5)?;
    println!(
        "plane Z = 0.5: {} segments, {} section cells, length {:.4}, cell area {:.6} (the square is 1)",
        cut.segments.len(),
        cut.cells.len(),
        cut.total_length(),
        cut.total_area()
    );
    let fig = voronet::plots::sections::plane_figure(
        &cut,
        [0.5, 0.5],
        &[],
        0.5,
        "Plane section Z = 0.5 of 400 Poisson-Voronoi cells (walled unit cube)",
        "box units",
    );
    let (w, h) = voronet::plots::sections::size_for(fig.window, 900);
    for path in voronet::plots::save(&fig, &stem, w, h)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}
