//! The real catalogs in `../shared/data/` (2MRS with NED redshifts; the SDSS-like zcat and its
//! randoms): read in full, with the counts stated in `../shared/data/README.md`, and the Zone of
//! Avoidance measured on 2MRS. Each test skips, saying so, when the data are absent.

use std::path::{Path, PathBuf};
use voronet::catalog::{self, Format, ReadOptions, Summary, ZoneOfAvoidance};

fn data(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data")
        .join(rel);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("skipped: {} absent", p.display());
        None
    }
}

#[test]
fn twomrs_ned_counts_and_zone_of_avoidance() {
    let Some(p) = data("2mrs-ned/allgalaxies_indexed.txt") else {
        return;
    };
    // Strict mode: the file has no malformed line.
    let c = catalog::read(&p, Format::TwoMrsNed, &ReadOptions::default()).unwrap();
    let s = Summary::of(&c);
    // README: 11,475 rows with a parseable redshift. Its "11,690 rows" counts the index up to
    // 11,690; the file has 11,691 data lines (the last without a final newline).
    assert_eq!(s.rows, 11_475);
    assert_eq!(c.report.lines, 11_691);
    assert_eq!(c.report.excluded.get("blank redshift"), Some(&216));
    assert!(c.report.malformed.is_empty());
    // README: median z = 0.0207 (three digits, so +-5e-5).
    assert!(
        (s.z_median.unwrap() - 0.0207).abs() < 5e-5,
        "{:?}",
        s.z_median
    );
    // The Zone of Avoidance: measured deficit 0.526 +- 0.016 at |b| < 10 deg against the
    // isotropic law normalised on |b| >= 20 deg. Asserting > 0.40 (8 sigma below the measured
    // value) checks a deficit exists without pinning the estimate.
    let bs: Vec<f64> = c.galaxies.iter().map(|g| g.b).collect();
    let z = ZoneOfAvoidance::measure(&bs, 10.0, 20.0).unwrap();
    assert!(z.deficit > 0.40 && z.deficit_sigma < 0.03, "{z:?}");
    // The deficit is a sharp survey edge, not a gradual one: no galaxy at |b| < 5 deg (the
    // 2MRS selection, Huchra et al. 2012: |b| > 5 deg, 8 deg towards the bulge), while the band
    // 5 <= |b| < 10 deg holds 0.951 of its isotropic share (measured; asserted within 0.2).
    assert_eq!(bs.iter().filter(|b| b.abs() < 5.0).count(), 0);
    let p = catalog::band_profile(&bs, &[5.0, 10.0], 20.0).unwrap();
    assert!((p[0].ratio - 1.0).abs() < 0.2, "{p:?}");
}

#[test]
fn zcat_and_randoms_counts() {
    let (Some(z), Some(r)) = (
        data("sdss-main-zcat/zcat.dat"),
        data("sdss-main-zcat/randoms.1E5.555.ijack"),
    ) else {
        return;
    };
    let c = catalog::read(&z, Format::Zcat, &ReadOptions::default()).unwrap();
    let s = Summary::of(&c);
    // README: 99,511 galaxies with 0.020 < z < 0.165, Dec -11..70.
    assert_eq!((s.rows, s.rejected), (99_511, 0));
    assert!(
        s.z_min.unwrap() > 0.020 && s.z_max.unwrap() < 0.165,
        "{s:?}"
    );
    let (d0, d1) = s.dec_range.unwrap();
    assert!(d0 > -11.5 && d1 < 70.5, "dec {d0} .. {d1}");
    let r = catalog::read(&r, Format::ZcatRandoms, &ReadOptions::default()).unwrap();
    // README: 100,484 random points, no redshifts.
    assert_eq!(r.galaxies.len(), 100_484);
    assert!(r.galaxies.iter().all(|g| g.z.is_none()));
}
