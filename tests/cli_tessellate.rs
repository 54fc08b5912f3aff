//! The `voronet tessellate` command: JSON summary, CSV outputs, bad input.

use std::process::Command;

fn voronet() -> Command {
    Command::new(env!("CARGO_BIN_EXE_voronet"))
}

fn tmpdir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("voronet-cli-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn json_summary_and_csv_outputs() {
    let dir = tmpdir("ok");
    let cells = dir.join("cells.csv");
    let faces = dir.join("faces.csv");
    let out = voronet()
        .args([
            "tessellate",
            "--seeds",
            "500",
            "--seed",
            "3",
            "--side",
            "2",
            "--json",
            "--threads",
            "2",
        ])
        .arg("--cells")
        .arg(&cells)
        .arg("--faces")
        .arg(&faces)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "cells",
        "box_volume",
        "total_volume",
        "mean_faces",
        "var_faces",
        "mean_volume",
        "var_norm_volume",
        "mean_area",
        "elapsed_s",
        "cells_per_s",
        "threads",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["cells"], 500);
    assert_eq!(v["threads"], 2);
    let bv = v["box_volume"].as_f64().unwrap();
    assert_eq!(bv, 8.0);
    assert!((v["total_volume"].as_f64().unwrap() - bv).abs() < 1e-12 * bv);
    let text = std::fs::read_to_string(&cells).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(header.contains(&"id") && header.contains(&"volume") && header.contains(&"faces"));
    let vi = header.iter().position(|h| *h == "volume").unwrap();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 500);
    assert_eq!(rows[0][0], "0");
    let sum: f64 = rows.iter().map(|r| r[vi].parse::<f64>().unwrap()).sum();
    assert!(
        (sum - 8.0).abs() < 1e-11,
        "cell volumes in the CSV sum to {sum}"
    );
    assert!(
        text.starts_with("# voronet"),
        "parameters are echoed in the header"
    );
    let ftext = std::fs::read_to_string(&faces).unwrap();
    assert!(ftext.lines().any(|l| l.starts_with("face,owner,neighbor")));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn fails_with(args: &[&str], points: Option<&str>, want: &[&str]) {
    let dir = tmpdir(&format!("bad{}", want[0].len()));
    let cells = dir.join("cells.csv");
    let mut cmd = voronet();
    cmd.arg("tessellate").args(args).arg("--cells").arg(&cells);
    if let Some(text) = points {
        let p = dir.join("pts.txt");
        std::fs::write(&p, text).unwrap();
        cmd.arg("--points").arg(&p);
    }
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "should fail: {args:?}");
    for w in want {
        assert!(err.contains(w), "stderr {err:?} lacks {w:?}");
    }
    assert!(!cells.exists(), "no output file is left behind");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert!(
        leftovers.iter().all(|n| n.to_string_lossy() == "pts.txt"),
        "left behind: {leftovers:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_fails_cleanly() {
    fails_with(
        &[],
        Some("0.1 0.2 0.3\n0.4 nan 0.5\n"),
        &["pts.txt:2:", "not finite", "nan"],
    );
    fails_with(
        &[],
        Some("0.1 0.2 0.3\n0.4 0.5\n"),
        &["pts.txt:2:", "found 2 field"],
    );
    fails_with(
        &[],
        Some("0.1 0.2 0.3\n0.4 x 0.5\n"),
        &["pts.txt:2:", "\"x\""],
    );
    fails_with(&[], Some("# only a comment\n"), &["no points"]);
    fails_with(
        &[],
        Some("0.1 0.2 0.3\n0.4 1.5 0.5\n"),
        // Named by file:line (issue 14), not by the 0-based seed index.
        &["pts.txt:2:", "y = 1.5", "outside the box"],
    );
    fails_with(
        &[],
        Some("0.1 0.2 0.3\n0.4 inf 0.5\n"),
        &["pts.txt:2:", "inf"],
    );
    fails_with(
        &[],
        Some("0.1,0.2,0.3\n0.1,0.2,0.3\n"),
        &["pts.txt:2:", "repeats line 1"],
    );
    fails_with(&["--seeds", "0"], None, &["--seeds 0"]);
    fails_with(&["--side=-1"], None, &["--side -1"]);
}

#[test]
fn unwritable_output_fails_before_work() {
    let out = voronet()
        .args([
            "tessellate",
            "--seeds",
            "10",
            "--cells",
            concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml/cells.csv"),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    // A regular file cannot hold a directory: the error names the path asked for.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("Cargo.toml/cells.csv") && !err.contains("probe"),
        "{err}"
    );
}

/// `--engine delaunay` (opt-in, streaming) gives the clipping engine's summary: the same cells,
/// the same face and vertex counts (integer sums, exact), volumes and areas summed exactly from
/// per-cell values that agree within their rigorous bounds (about 1e-15 relative here), so
/// 1e-12 relative; `mean_clips` differs (the dual cells make no clip). Without --stream the
/// flag is refused.
#[test]
fn delaunay_engine_summary_matches_the_clipping_engine() {
    for periodic in [false, true] {
        let run = |engine: &str| -> serde_json::Value {
            let mut c = voronet();
            c.args([
                "tessellate",
                "--seeds",
                "3000",
                "--seed",
                "5",
                "--side",
                "0.3",
                "--stream",
                "--json",
                "--threads",
                "1",
                "--engine",
                engine,
            ]);
            if periodic {
                c.arg("--periodic");
            }
            let out = c.output().unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            serde_json::from_slice(&out.stdout).unwrap()
        };
        let (a, b) = (run("clip"), run("delaunay"));
        for key in [
            "cells",
            "mean_faces",
            "var_faces",
            "mean_vertices",
            "box_volume",
        ] {
            assert_eq!(a[key], b[key], "{key} (periodic {periodic})");
        }
        for key in [
            "total_volume",
            "var_norm_volume",
            "mean_area",
            "mean_volume",
        ] {
            let (x, y) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
            assert!((x / y - 1.0).abs() < 1e-12, "{key}: {x} vs {y}");
        }
    }
    let out = voronet()
        .args(["tessellate", "--seeds", "10", "--engine", "delaunay"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--stream"));
}
