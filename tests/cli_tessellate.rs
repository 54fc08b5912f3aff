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
/// 1e-12 relative; `mean_clips` differs (the dual cells make no clip).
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
}

/// A CSV's data rows (comment lines and the header skipped), each split at commas, every field
/// but the polygon parsed as a number.
fn csv_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap().to_string();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), header.split(',').count(), "{l}");
            f.iter()
                .filter(|x| !x.contains(';'))
                .map(|x| x.parse::<f64>().unwrap_or_else(|_| panic!("{x} in {l}")))
                .collect()
        })
        .collect()
}

/// `--engine delaunay` in full mode (faces stored) and streaming, on 1, 2 and 3 threads: the
/// cells and faces CSVs and the summary are byte-identical for any thread count, and against
/// the clipping engine the CSVs parse with the same rows: the same cell ids with the same
/// face, vertex and edge counts, the same faces in the same order (owner, neighbour, shift,
/// vertex count), volumes and areas to 1e-9 relative (the per-cell agreement within rigorous
/// bounds is the library's test, `tessellate::dual`).
#[test]
fn delaunay_engine_full_mode_and_threads() {
    let dir = tmpdir("dual");
    for periodic in [false, true] {
        let run =
            |engine: &str, threads: usize, stream: bool| -> (serde_json::Value, Vec<u8>, Vec<u8>) {
                let tag = format!("{engine}-{threads}-{stream}-{periodic}");
                let (cells, faces) = (
                    dir.join(format!("cells-{tag}.csv")),
                    dir.join(format!("faces-{tag}.csv")),
                );
                let mut c = voronet();
                c.args([
                    "tessellate",
                    "--seeds",
                    "40000",
                    "--seed",
                    "8",
                    "--side",
                    "0.3",
                ])
                .args(["--json", "--engine", engine])
                .args(["--threads", &threads.to_string()])
                .arg("--cells")
                .arg(&cells);
                if stream {
                    c.arg("--stream");
                } else {
                    c.arg("--faces").arg(&faces);
                }
                if periodic {
                    c.arg("--periodic");
                }
                let out = c.output().unwrap();
                assert!(
                    out.status.success(),
                    "{tag}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
                for k in ["elapsed_s", "cells_per_s", "threads"] {
                    v.as_object_mut().unwrap().remove(k);
                }
                let f = if stream {
                    Vec::new()
                } else {
                    std::fs::read(&faces).unwrap()
                };
                (v, std::fs::read(&cells).unwrap(), f)
            };
        let full = run("delaunay", 1, false);
        assert_eq!(
            full,
            run("delaunay", 2, false),
            "periodic {periodic}: 2 threads"
        );
        assert_eq!(
            full,
            run("delaunay", 3, false),
            "periodic {periodic}: 3 threads"
        );
        let stream = run("delaunay", 1, true);
        assert_eq!(
            stream,
            run("delaunay", 2, true),
            "periodic {periodic}: stream"
        );
        // streaming and full mode: the same records
        assert_eq!(stream.1, full.1);
        // 40,000 seeds: 27 grid blocks per axis, so the dual triangulates 8 chunks (2 per
        // axis, about 5,000 seeds each) with their halos
        assert!(full.0["faces_stored"].as_u64().unwrap() > 40000 * 7);
        let clip = run("clip", 2, false);
        for key in [
            "cells",
            "faces_stored",
            "mean_faces",
            "var_faces",
            "mean_vertices",
        ] {
            assert_eq!(full.0[key], clip.0[key], "{key}");
        }
        let tag = |e: &str, t: usize, s: bool| format!("{e}-{t}-{s}-{periodic}");
        let (cd, cc) = (
            csv_rows(&dir.join(format!("cells-{}.csv", tag("delaunay", 1, false)))),
            csv_rows(&dir.join(format!("cells-{}.csv", tag("clip", 2, false)))),
        );
        assert_eq!(cd.len(), 40000);
        assert_eq!(cd.len(), cc.len());
        // id,x,y,z,volume,cx,cy,cz,area,faces,vertices,edges
        for (a, b) in cd.iter().zip(&cc) {
            assert_eq!(a[..4], b[..4]);
            assert_eq!(a[9..], b[9..]);
            for k in [4, 8] {
                assert!((a[k] / b[k] - 1.0).abs() < 1e-9, "{a:?} vs {b:?}");
            }
        }
        let (fd, fc) = (
            csv_rows(&dir.join(format!("faces-{}.csv", tag("delaunay", 1, false)))),
            csv_rows(&dir.join(format!("faces-{}.csv", tag("clip", 2, false)))),
        );
        assert_eq!(fd.len(), fc.len());
        // face,owner,neighbor,sx,sy,sz,area,nx,ny,nz,offset,nverts: the dual stores the faces
        // chunk by chunk, so the same faces by (owner, neighbour, shift), in another order
        let by_plane = |mut v: Vec<Vec<f64>>| {
            v.sort_by(|a, b| a[1..6].partial_cmp(&b[1..6]).unwrap());
            v
        };
        let (fd, fc) = (by_plane(fd), by_plane(fc));
        for (a, b) in fd.iter().zip(&fc) {
            assert_eq!(a[1..6], b[1..6]);
            assert_eq!(a[7..10], b[7..10], "the same plane: the same normal");
            assert_eq!(a[11], b[11]);
            assert!((a[6] - b[6]).abs() <= 1e-9 * b[6] + 1e-15, "{a:?} vs {b:?}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
