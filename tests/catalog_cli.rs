//! `voronet catalog ...` end to end on the fixtures: the `--json` keys the issue names, the
//! file:line error of a malformed line, `--skip-bad` counts, and the figure and table outputs.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/catalog")
        .join(name)
        .display()
        .to_string()
}

fn voronet(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_voronet"))
        .args(args)
        .output()
        .expect("voronet runs")
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voronet-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn info_json_has_the_issue_keys_and_counts() {
    let f = fixture("2mrs_sample.txt");
    let out = voronet(&[
        "catalog",
        "info",
        &f,
        "--format",
        "2mrs-ned",
        "--skip-bad",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // 4 rows kept; 1 blank redshift excluded + 4 malformed skipped = 5 rejected.
    assert_eq!(v["rows"], 4);
    assert_eq!(v["rejected"], 5);
    // z of the kept rows: -0.0005, 0.0015, 0.02, 0.069 -> median (0.0015 + 0.02) / 2.
    assert_eq!(v["z_min"], -0.0005);
    assert_eq!(v["z_max"], 0.069);
    assert!((v["z_median"].as_f64().unwrap() - 0.01075).abs() < 1e-15);
    assert_eq!(v["report"]["malformed"]["wrong field count"], 1);
}

#[test]
fn malformed_line_fails_with_file_and_line() {
    let f = fixture("zcat_sample.dat");
    let out = voronet(&["catalog", "info", &f, "--format", "zcat"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("zcat_sample.dat:4:") && err.contains("--skip-bad"),
        "{err}"
    );
    let out = voronet(&["catalog", "info", &f, "--format", "nope"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("expected one of"));
}

#[test]
fn map_cone_latitude_and_convert_write_their_files() {
    let d = tmpdir("figs");
    let f = fixture("2mrs_sample.txt");
    let stem = |s: &str| d.join(s).display().to_string();
    for (cmd, extra) in [
        ("map", vec![]),
        ("cone", vec!["--cone-z", "0.07"]),
        ("latitude", vec!["--strip", "30"]),
    ] {
        let mut args = vec!["catalog", cmd, &f, "--format", "2mrs-ned", "--skip-bad"];
        let s = stem(cmd);
        args.extend(["--out", s.as_str(), "--json"]);
        args.extend(extra.iter().copied());
        let out = voronet(&args);
        assert!(
            out.status.success(),
            "{cmd}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        for ext in ["png", "svg"] {
            assert!(d.join(format!("{cmd}.{ext}")).exists(), "{cmd}.{ext}");
        }
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["rows"], 4, "{cmd}");
    }
    for ext in ["csv", "fits"] {
        let o = stem(&format!("t.{ext}"));
        let out = voronet(&[
            "catalog",
            "convert",
            &f,
            "-f",
            "2mrs-ned",
            "--skip-bad",
            "--out",
            &o,
            "--observer",
            "1,-2,3",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(std::fs::metadata(&o).unwrap().len() > 0);
    }
    let csv = std::fs::read_to_string(d.join("t.csv")).unwrap();
    assert!(csv.contains("# observer_mpc: 1 -2 3") && csv.contains("# rejected: 5"));
    std::fs::remove_dir_all(&d).unwrap();
}
