//! The paper's simulated 2dFGRS slices on the paper-preset network: Table 4 and the band count.
//!
//! Run with `cargo run --release --example simulate_2dfgrs`.

use voronet::presets::NetworkPreset;
use voronet::surveys::twodf::{TwoDfParams, simulate};
use voronet::tessellate::{Options, Tessellation};

fn main() -> voronet::Result<()> {
    let preset = NetworkPreset::PAPER;
    let domain = preset.seeded_box()?;
    let seeds = voronet::seeds::poisson(preset.seeds, &domain, 1);
    let t0 = std::time::Instant::now();
    let t = Tessellation::new(&domain, &seeds, &Options::default())?;
    let net_s = t0.elapsed().as_secs_f64();
    let mut params = TwoDfParams::paper(1)?;
    if let Some(s) = std::env::args().nth(1) {
        params.shells = s.parse().unwrap();
    }
    let r = simulate(&t, [0.0; 3], &params)?;
    // KS distance of the sample's z against the law (catalog band N(z) over [z_min, z_max]).
    let band = params
        .cosmo
        .band(params.catalog_mags.0, params.catalog_mags.1)?;
    let below = |z: f64| {
        voronet::photometry::nz::band_counts_below(&params.lf, &params.cosmo, &band, z).unwrap()
    };
    let (f0, f1) = (below(params.z_min), below(params.z_max));
    let mut zs: Vec<f64> = r.galaxies.iter().map(|g| g.z).collect();
    zs.sort_by(f64::total_cmp);
    let n = zs.len() as f64;
    let mut d = 0.0f64;
    for (i, &z) in zs.iter().enumerate() {
        let f = (below(z) - f0) / (f1 - f0);
        d = d
            .max((f - i as f64 / n).abs())
            .max((f - (i + 1) as f64 / n).abs());
    }
    println!("KS D = {d:.5} (5% critical {:.5})", 1.358 / n.sqrt());
    println!(
        "network {net_s:.2} s, areas {:.2} s, sampling {:.2} s, magnitudes {:.2} s",
        r.area_s, r.sample_s, r.magnitudes_s
    );
    println!("pieces {}, face area {:.4e}", r.pieces, r.face_area);
    println!("{:#?}", r.stats);
    println!(
        "band: {} galaxies, expected {:.1} +- {:.1}, formula {:.1}; theory z_pos-max {:.4} (band {:.4})",
        r.band_galaxies,
        r.band_expected,
        r.band_sd,
        r.band_expected_formula,
        r.theory_z_pos_max,
        r.theory_band_z_pos_max
    );
    println!("law mass without faces {:.2e}", r.law_mass_without_faces);
    Ok(())
}
