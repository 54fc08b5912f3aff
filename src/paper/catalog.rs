//! Paper section `catalog`: the all-sky real catalog beside the paper's RC3 discussion. The
//! paper's RC3 file is not shipped; the 2MRS-NED catalog in `../shared/data/` (all-sky, with a
//! real Zone of Avoidance) takes its place through the same code path: its latitude histogram
//! against the paper's N_i = M dOmega_i (Fig. "teta"), the measured deficit near the galactic
//! plane, its Hammer-Aitoff map (as Fig. rc3_all) and the redshift summary of Table 5.

use super::{PaperContext, Report};
use crate::catalog::{self, Format, ReadOptions, Summary, ZoneOfAvoidance};
use crate::error::Result;
use crate::plots::{self, sky};
use std::path::PathBuf;

/// Where the shared real data live: `$VORONET_DATA`, else `../shared/data` (relative to the
/// working directory, i.e. beside the repository).
pub fn data_dir() -> Option<PathBuf> {
    let p = std::env::var_os("VORONET_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("../shared/data"));
    p.is_dir().then_some(p)
}

/// The paper's RC3 column of Table 5 ("Real and simulated data without the Zone of Avoidance").
const PAPER_RC3: [(&str, f64); 5] = [
    ("elements", crate::surveys::allsky::PAPER_RC3[0]),
    ("z_min", crate::surveys::allsky::PAPER_RC3[1]),
    ("z_pos-max", crate::surveys::allsky::PAPER_RC3[2]),
    ("z_ave", crate::surveys::allsky::PAPER_RC3[3]),
    ("z_max", crate::surveys::allsky::PAPER_RC3[4]),
];

pub use crate::catalog::stats::{Z_POS_MAX_BIN, z_pos_max};

/// Runs the section.
pub fn run(ctx: &PaperContext, report: &mut Report) -> Result<()> {
    report.section("Real all-sky catalog beside the paper's RC3 (2MRS with NED redshifts)");
    let file = data_dir().map(|d| d.join("2mrs-ned/allgalaxies_indexed.txt"));
    let Some(file) = file.filter(|f| f.is_file()) else {
        report.para(
            "skipped: data absent (set VORONET_DATA or place the shared data in ../shared/data).",
        );
        report.numbers.insert(
            "catalog".into(),
            serde_json::json!({"skipped": "data absent"}),
        );
        return Ok(());
    };
    let cat = catalog::read(&file, Format::TwoMrsNed, &ReadOptions::default())?;
    let s = Summary::of(&cat);
    let bs: Vec<f64> = cat.galaxies.iter().map(|g| g.b).collect();
    let zs: Vec<f64> = cat.galaxies.iter().filter_map(|g| g.z).collect();
    let hist = catalog::LatitudeHistogram::new(&bs, 6.0, 20.0)?;
    let zoa = ZoneOfAvoidance::measure(&bs, 10.0, 20.0)?;
    let profile = catalog::band_profile(&bs, &[0.0, 5.0, 10.0, 15.0, 20.0], 20.0)?;

    let title = format!(
        "2MRS-NED: {} galaxies in 6° strips; |b| < 10°: {:.0} ± {:.0} % below isotropic",
        bs.len(),
        100.0 * zoa.deficit,
        100.0 * zoa.deficit_sigma
    );
    let fig = sky::catalog_latitude(&hist, &title, 10.0);
    for f in plots::save(&fig, &ctx.path("catalog_2mrs_latitude"), 1000, 600)? {
        report.output(&f.file_name().unwrap_or_default().to_string_lossy());
    }
    if !ctx.quick {
        let m = sky::catalog_map(
            &cat,
            &format!(
                "2MRS-NED: {} galaxies with redshift, galactic coordinates",
                bs.len()
            ),
            true,
        );
        for f in plots::save(&m, &ctx.path("catalog_2mrs_map"), 1100, 640)? {
            report.output(&f.file_name().unwrap_or_default().to_string_lossy());
        }
    }

    report.para(&format!(
        "The paper's RC3 file (VizieR VII/155) is not shipped; the `rc3` reader is tested on \
         fixtures. The all-sky stand-in is `{}`: {} data lines, {} galaxies kept, {} rejected \
         ({}). Figures: `catalog_2mrs_latitude.png` (as Fig. teta){}.",
        file.display(),
        cat.report.lines,
        s.rows,
        s.rejected,
        cat.report
            .excluded
            .iter()
            .chain(&cat.report.malformed)
            .map(|(k, v)| format!("{v} {k}"))
            .collect::<Vec<_>>()
            .join(", "),
        if ctx.quick {
            ""
        } else {
            " and `catalog_2mrs_map.png` (as Fig. rc3_all)"
        }
    ));
    let zpm = z_pos_max(&zs, Z_POS_MAX_BIN);
    let ours = [Some(s.rows as f64), s.z_min, zpm, s.z_mean, s.z_max];
    let rows: Vec<Vec<String>> = PAPER_RC3
        .iter()
        .zip(ours)
        .map(|((name, paper), v)| {
            let f = |x: f64| {
                if *name == "elements" {
                    format!("{x:.0}")
                } else {
                    format!("{x:.3e}")
                }
            };
            vec![
                name.to_string(),
                f(*paper),
                v.map(f).unwrap_or_else(|| "-".into()),
            ]
        })
        .collect();
    report.para(&format!(
        "Redshift summary beside the paper's Table 5 RC3 column (z_pos-max: centre of the fullest \
         bin of width {Z_POS_MAX_BIN} in z; z_ave: mean). 2MRS is a different, Ks-selected \
         catalog, so the numbers are a comparison of samples, not a reproduction:"
    ));
    report.table(&["quantity", "RC3 (paper)", "2MRS-NED (ours)"], &rows);
    report.para(&format!(
        "Zone of Avoidance, measured: {} galaxies at |b| < 10° against an isotropic expectation \
         of {:.1} (normalised on |b| ≥ 20°): deficit {:.3} ± {:.3}. The paper's normalisation \
         M = max(F_i)/max(ΔΩ_i) = {:.1} sets the curve by the fullest strip, so its N_i lies \
         above most strips; the high-latitude normalisation is the unbiased isotropic law. The \
         deficit is a sharp edge: the smallest |b| is {:.2}°, i.e. the file follows the 2MRS \
         latitude cut rather than a gradual extinction. Bands of |b|:",
        zoa.observed,
        zoa.expected,
        zoa.deficit,
        zoa.deficit_sigma,
        hist.paper_m,
        zoa.min_abs_b.unwrap_or(f64::NAN)
    ));
    let band_rows: Vec<Vec<String>> = profile
        .iter()
        .map(|r| {
            vec![
                format!("{} – {}", r.abs_b_min, r.abs_b_max),
                r.observed.to_string(),
                format!("{:.1}", r.expected),
                format!("{:.3}", r.ratio),
            ]
        })
        .collect();
    report.table(
        &["\\|b\\| [deg]", "observed", "isotropic", "ratio"],
        &band_rows,
    );
    report.numbers.insert(
        "catalog".into(),
        serde_json::json!({
            "file": file.display().to_string(),
            "summary": s,
            "z_pos_max": zpm,
            "z_pos_max_bin": Z_POS_MAX_BIN,
            "zone_of_avoidance": zoa,
            "band_profile": profile,
            "latitude_histogram": hist,
            "paper_rc3": PAPER_RC3.iter().map(|(k, v)| (k.to_string(), *v)).collect::<std::collections::BTreeMap<_, _>>(),
        }),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_pos_max_picks_fullest_bin() {
        // Bins of 0.002: [0, 0.002) has 1, [0.002, 0.004) has 3 -> centre 0.003.
        let zs = [0.001, 0.0025, 0.003, 0.0035, 0.0071];
        assert!((z_pos_max(&zs, 0.002).unwrap() - 0.003).abs() < 1e-15);
        assert_eq!(z_pos_max(&[], 0.002), None);
    }

    #[test]
    fn section_runs_or_skips() {
        let dir = std::env::temp_dir().join(format!("voronet-paper-cat-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ctx = PaperContext::new(dir.clone(), 1, true, false);
        let mut r = Report::default();
        // Tests run in the crate root, so ../shared/data is the shared folder when present.
        run(&ctx, &mut r).unwrap();
        if data_dir().is_some() {
            assert!(dir.join("catalog_2mrs_latitude.png").exists());
            assert!(r.markdown.contains("deficit"));
        } else {
            assert!(r.markdown.contains("skipped: data absent"));
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
