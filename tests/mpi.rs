//! Distributed runs (feature `mpi`): `mpirun -np 2|3 voronet ...` against one process, byte
//! for byte (cells, faces, the statistics JSON without its timing and memory fields, pair
//! counts), walled and periodic, Poisson, lattices with exact ties, a clustered input and a
//! decomposition where one rank holds most points; and the failure cases (every rank exits
//! non-zero, no output left). Needs Open MPI's `mpirun` (`.ci/apt-packages`).
#![cfg(feature = "mpi")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_voronet");

/// A fresh directory for one test, removed when dropped.
struct Tmp(PathBuf);
impl Tmp {
    fn new(name: &str) -> Tmp {
        let d = std::env::temp_dir().join(format!("voronet-mpi-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Tmp(d)
    }
    fn p(&self, f: &str) -> PathBuf {
        self.0.join(f)
    }
}
impl Drop for Tmp {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// One process, without any MPI launcher.
fn single(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

/// `np` ranks under mpirun.
fn ranks(np: usize, args: &[&str]) -> Output {
    Command::new("mpirun")
        .args([
            "--allow-run-as-root",
            "--oversubscribe",
            "-np",
            &np.to_string(),
            BIN,
        ])
        .args(args)
        .env("OMPI_MCA_rmaps_base_oversubscribe", "1")
        .output()
        .expect("mpirun (Open MPI) must be installed: .ci/apt-packages")
}

fn ok(o: &Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what} failed: {}\n{}",
        String::from_utf8_lossy(&o.stderr),
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// The JSON object without the fields that measure the run rather than the result (wall
/// times, memory, work counters, the per-rank report), as the raw text of every other
/// top-level field (so numbers compare as printed, digit for digit).
fn results_of(json: &str, drop: &[&str]) -> Vec<(String, String)> {
    let s = json.trim().as_bytes();
    assert!(
        s.first() == Some(&b'{') && s.last() == Some(&b'}'),
        "{json}"
    );
    // split the top level at commas outside strings, arrays and objects
    let (mut fields, mut depth, mut in_str, mut esc, mut start) = (Vec::new(), 0, false, false, 1);
    for (i, &c) in s.iter().enumerate().take(s.len() - 1).skip(1) {
        if in_str {
            match (esc, c) {
                (true, _) => esc = false,
                (false, b'\\') => esc = true,
                (false, b'"') => in_str = false,
                _ => {}
            }
            continue;
        }
        match c {
            b'"' => in_str = true,
            b'{' | b'[' => depth += 1,
            b'}' | b']' => depth -= 1,
            b',' if depth == 0 => {
                fields.push(&json.trim()[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    fields.push(&json.trim()[start..s.len() - 1]);
    let mut out: Vec<(String, String)> = fields
        .iter()
        .map(|f| {
            let (k, v) = f.split_once(':').expect("key: value");
            (k.trim_matches('"').to_string(), v.to_string())
        })
        .filter(|(k, _)| !drop.contains(&k.as_str()))
        .collect();
    out.sort();
    assert!(out.len() >= 5, "{json}");
    out
}

const TIMING: [&str; 6] = [
    "elapsed_s",
    "cells_per_s",
    "bytes",
    "bytes_per_cell",
    "distributed",
    "threads",
];

fn write_points(path: &Path, pts: &[[f64; 3]]) {
    let s: String = pts
        .iter()
        .map(|p| format!("{:e} {:e} {:e}\n", p[0], p[1], p[2]))
        .collect();
    std::fs::write(path, s).unwrap();
}

/// Runs tessellate on one process and on 2 and 3 ranks, comparing cells, faces and the
/// summary; returns the 3-rank JSON.
fn same_tessellation(name: &str, seed_args: &[&str]) -> serde_json::Value {
    let t = Tmp::new(name);
    let run = |np: usize| -> (String, String, String) {
        let (c, f) = (t.p(&format!("c{np}.csv")), t.p(&format!("f{np}.csv")));
        let mut args: Vec<&str> = vec!["tessellate", "--json", "--threads", "1"];
        args.extend_from_slice(seed_args);
        let (cs, fs) = (
            c.to_str().unwrap().to_string(),
            f.to_str().unwrap().to_string(),
        );
        args.extend_from_slice(&["--cells", &cs, "--faces", &fs]);
        let o = if np == 1 {
            single(&args)
        } else {
            ranks(np, &args)
        };
        let json = ok(&o, &format!("{name} on {np}"));
        (
            json,
            std::fs::read_to_string(&c).unwrap(),
            std::fs::read_to_string(&f).unwrap(),
        )
    };
    let one = run(1);
    let mut last = serde_json::Value::Null;
    for np in [2, 3] {
        let many = run(np);
        assert!(one.1 == many.1, "{name}: cells CSV differs on {np} ranks");
        assert!(one.2 == many.2, "{name}: faces CSV differs on {np} ranks");
        assert_eq!(
            results_of(&one.0, &TIMING),
            results_of(&many.0, &TIMING),
            "{name}: summary differs on {np} ranks"
        );
        last = serde_json::from_str(&many.0).unwrap();
    }
    // per-rank files (`--per-rank`): the union of the parts is the one-process file, face ids
    // included (numbered by prefix sums of the ranks' face counts)
    let rows = |text: &str| -> Vec<String> {
        let mut v: Vec<String> = text
            .lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .map(str::to_string)
            .collect();
        v.sort_by_key(|l| l.split(',').next().unwrap().parse::<u64>().unwrap());
        v
    };
    let (one_cells, one_faces) = (rows(&one.1), rows(&one.2));
    for np in [2, 3] {
        let (c, f, m) = (
            t.p(&format!("pc{np}.csv")),
            t.p(&format!("pf{np}.csv")),
            t.p(&format!("pm{np}.json")),
        );
        let mut args: Vec<&str> = vec!["tessellate", "--json", "--threads", "1"];
        args.extend_from_slice(seed_args);
        let (cs, fs, ms) = (
            c.to_str().unwrap().to_string(),
            f.to_str().unwrap().to_string(),
            m.to_str().unwrap().to_string(),
        );
        args.extend_from_slice(&["--cells", &cs, "--faces", &fs, "--per-rank", &ms]);
        let json = ok(&ranks(np, &args), &format!("{name} --per-rank on {np}"));
        let part = |x: &str, r: usize| t.p(&format!("p{x}{np}.rank{r}.csv"));
        let (mut cells, mut faces) = (Vec::new(), Vec::new());
        for r in 0..np {
            cells.extend(rows(&std::fs::read_to_string(part("c", r)).unwrap()));
            faces.extend(rows(&std::fs::read_to_string(part("f", r)).unwrap()));
        }
        let id = |l: &String| l.split(',').next().unwrap().parse::<u64>().unwrap();
        cells.sort_by_key(id);
        faces.sort_by_key(id);
        assert!(
            one_cells == cells,
            "{name}: per-rank cells differ on {np} ranks"
        );
        assert!(
            one_faces == faces,
            "{name}: per-rank faces differ on {np} ranks"
        );
        assert_eq!(
            results_of(&one.0, &TIMING),
            results_of(&json, &TIMING),
            "{name}: per-rank summary differs on {np} ranks"
        );
    }
    // the streaming mode (cells without faces) agrees as well
    let c1 = t.p("s1.csv");
    let c3 = t.p("s3.csv");
    let mut a1: Vec<&str> = vec!["tessellate", "--stream", "--json"];
    a1.extend_from_slice(seed_args);
    let mut a3 = a1.clone();
    let (s1, s3) = (
        c1.to_str().unwrap().to_string(),
        c3.to_str().unwrap().to_string(),
    );
    a1.extend_from_slice(&["--cells", &s1]);
    a3.extend_from_slice(&["--cells", &s3]);
    let j1 = ok(&single(&a1), "stream on 1");
    let j3 = ok(&ranks(3, &a3), "stream on 3");
    assert_eq!(results_of(&j1, &TIMING), results_of(&j3, &TIMING));
    assert!(std::fs::read(&c1).unwrap() == std::fs::read(&c3).unwrap());
    last
}

/// `--seeds N`, generated partitioned (each rank its index range of the one-process stream,
/// then sent to its owner): cells, faces and summary identical to one process at 2 and 3
/// ranks, walled and periodic; each rank owns what `Tree::build` of the whole set gives it and
/// holds its part only (28 B per owned seed).
#[test]
fn poisson_walled_and_periodic() {
    use voronet::distributed::decompose::Tree;
    for (name, seed, periodic) in [
        ("poisson-walled", 5u64, false),
        ("poisson-periodic", 6, true),
    ] {
        let s = seed.to_string();
        let mut args = vec!["--seeds", "400", "--seed", s.as_str()];
        if periodic {
            args.push("--periodic");
        }
        let j = same_tessellation(name, &args);
        let d = voronet::tessellate::Domain::cube(1.0, periodic).unwrap();
        let pts = voronet::seeds::poisson(400, &d, seed);
        let tree = Tree::build(&pts, 3);
        let mut want = vec![0u64; 3];
        pts.iter().for_each(|p| want[tree.rank_of(p)] += 1);
        let per = j["distributed"]["per_rank"].as_array().unwrap();
        let got: Vec<u64> = per.iter().map(|r| r["owned"].as_u64().unwrap()).collect();
        assert_eq!(
            got, want,
            "{name}: the distributed bisection is Tree::build's"
        );
        for r in per {
            assert_eq!(
                r["input_bytes"].as_u64().unwrap(),
                28 * r["owned"].as_u64().unwrap(),
                "{name}: a rank holds its own part of the input only: {r}"
            );
        }
    }
}

/// The simple cubic lattice: every Voronoi vertex is shared by 8 cells and every candidate
/// distance is tied with 5 others, so the result depends on the exact clip order.
#[test]
fn cubic_lattice_with_ties() {
    let t = Tmp::new("lattice");
    let n = 6;
    let mut pts = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                pts.push([i, j, k].map(|x| (x as f64 + 0.5) / n as f64));
            }
        }
    }
    let f = t.p("lattice.txt");
    write_points(&f, &pts);
    let fs = f.to_str().unwrap().to_string();
    same_tessellation("lattice-walled", &["--points", &fs]);
    same_tessellation("lattice-periodic", &["--points", &fs, "--periodic"]);
}

/// 90 % of the seeds in a ball of radius 0.08 (a block there holds tens of seeds) and the
/// rest uniform: the sparse cells are large and their searches reach past the first halo,
/// so the run needs wider exchanges.
#[test]
fn clustered_needs_wider_halos() {
    let t = Tmp::new("clustered");
    let mut pts = Vec::new();
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut u = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    while pts.len() < 360 {
        let p = [u() * 2.0 - 1.0, u() * 2.0 - 1.0, u() * 2.0 - 1.0];
        if p.iter().map(|c| c * c).sum::<f64>() <= 1.0 {
            pts.push(p.map(|c| 0.3 + 0.08 * c));
        }
    }
    while pts.len() < 400 {
        pts.push([u(), u(), u()]);
    }
    let f = t.p("clustered.txt");
    write_points(&f, &pts);
    let fs = f.to_str().unwrap().to_string();
    for periodic in [false, true] {
        let mut args = vec!["--points", fs.as_str(), "--halo", "1"];
        if periodic {
            args.push("--periodic");
        }
        let j = same_tessellation(
            if periodic {
                "clustered-p"
            } else {
                "clustered-w"
            },
            &args,
        );
        let per = j["distributed"]["per_rank"].as_array().unwrap();
        let rounds = per
            .iter()
            .map(|r| r["rounds"].as_u64().unwrap())
            .max()
            .unwrap();
        let recomputed: u64 = per.iter().map(|r| r["recomputed"].as_u64().unwrap()).sum();
        assert!(
            rounds >= 2 && recomputed > 0,
            "a halo of 1 block cannot certify every cell: {per:?}"
        );
        let owned: u64 = per.iter().map(|r| r["owned"].as_u64().unwrap()).sum();
        assert_eq!(owned, 400, "every cell owned by exactly one rank");
    }
}

/// A lattice whose split value is tied: 10 seeds at x = 0.05 and 190 at x = 0.95 (x is the
/// longest extent), so the bisection puts 190 of 200 points on one side.
#[test]
fn one_rank_holds_most_points() {
    let t = Tmp::new("skewed");
    let mut pts = Vec::new();
    for j in 0..10 {
        pts.push([0.05, 0.3 + 0.04 * j as f64, 0.5]);
    }
    for j in 0..19 {
        for k in 0..10 {
            pts.push([0.95, 0.3 + 0.02 * j as f64, 0.3 + 0.04 * k as f64]);
        }
    }
    let f = t.p("skewed.txt");
    write_points(&f, &pts);
    let fs = f.to_str().unwrap().to_string();
    let j = same_tessellation("skewed-w", &["--points", &fs]);
    let per = j["distributed"]["per_rank"].as_array().unwrap();
    let most = per
        .iter()
        .map(|r| r["owned"].as_u64().unwrap())
        .max()
        .unwrap();
    assert!(
        most >= 95,
        "the tied split leaves one part with most points: {per:?}"
    );
    same_tessellation("skewed-p", &["--points", &fs, "--periodic"]);
}

const PAIR_TIMING: [&str; 5] = [
    "elapsed_s",
    "pairs_per_s",
    "distances_evaluated",
    "threads",
    "distributed",
];

fn poisson_file(t: &Tmp, name: &str, n: usize, mut x: u64) -> String {
    let mut u = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let pts: Vec<[f64; 3]> = (0..n).map(|_| [u(), u(), u()]).collect();
    let f = t.p(name);
    write_points(&f, &pts);
    f.to_str().unwrap().to_string()
}

/// A weighted points file in the reader's syntax (a comment, a header `x y z w`, CRLF and
/// comma-separated lines, blank lines, coordinates of varying length, a weight on every
/// line), so that the ranks' byte ranges fall inside lines; its points and its lines.
fn weighted_points_file(
    t: &Tmp,
    name: &str,
    n: usize,
    mut x: u64,
) -> (String, Vec<[f64; 3]>, Vec<String>) {
    let mut u = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut lines = vec!["# weighted points".to_string(), "x y z w".to_string()];
    let mut pts = Vec::new();
    for i in 0..n {
        let (p, w) = ([u(), u(), u()], u());
        lines.push(match i % 5 {
            0 => format!("{},{},{},{w}\r", p[0], p[1], p[2]),
            2 => format!("  {} {:e}   {} {:.3}", p[0], p[1], p[2], w),
            _ => format!("{:e} {:e} {:e} {w}", p[0], p[1], p[2]),
        });
        if i % 89 == 0 {
            lines.push(String::new());
        }
        pts.push(p);
    }
    let f = t.p(name);
    std::fs::write(&f, lines.join("\n") + "\n").unwrap();
    (f.to_str().unwrap().to_string(), pts, lines)
}

/// A FITS file of one BINTABLE with double columns x, y, z.
fn points_fits(path: &Path, pts: &[[f64; 3]]) {
    use voronet::catalog::fits::Header;
    let mut p = Header::default();
    p.logical("SIMPLE", true, "");
    p.int("BITPIX", 8, "");
    p.int("NAXIS", 0, "");
    p.logical("EXTEND", true, "");
    let mut out = p.finish();
    let mut h = Header::default();
    h.string("XTENSION", "BINTABLE", "");
    h.int("BITPIX", 8, "");
    h.int("NAXIS", 2, "");
    h.int("NAXIS1", 24, "");
    h.int("NAXIS2", pts.len() as i64, "");
    h.int("PCOUNT", 0, "");
    h.int("GCOUNT", 1, "");
    h.int("TFIELDS", 3, "");
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        h.string(&format!("TTYPE{}", i + 1), name, "");
        h.string(&format!("TFORM{}", i + 1), "D", "");
    }
    h.string("EXTNAME", "T", "");
    out.extend(h.finish());
    out.extend(
        pts.iter()
            .flat_map(|p| p.iter().flat_map(|v| v.to_be_bytes())),
    );
    out.resize(out.len().div_ceil(2880) * 2880, 0);
    std::fs::write(path, out).unwrap();
}

/// `paircount` under mpirun reads its files partitioned (each rank its byte range of a text
/// file; a FITS table's row range) and sends the points to their owners and halos: the
/// table and the JSON (DD, DR, RR, every mode, walled and periodic) are one process's, at 2
/// and 3 ranks, for a weighted data file (the weights parsed and dropped, as one process
/// does) and for the same points in FITS; every point is read by exactly one rank (the
/// ranks' `input_bytes`, 24 B per point read, sum to the files' points once, not K times).
#[test]
fn pair_counts_match_one_process() {
    let t = Tmp::new("pairs");
    let (d, dpts, _) = weighted_points_file(&t, "d.txt", 700, 11);
    let r = poisson_file(&t, "r.txt", 900, 12);
    let dfits = t.p("d.fits");
    points_fits(&dfits, &dpts);
    let dfits = dfits.to_str().unwrap().to_string();
    let cases: Vec<Vec<&str>> = vec![
        vec!["--rmin", "0.01", "--rmax", "0.25", "--nbins", "9"],
        vec![
            "--rmin",
            "0.01",
            "--rmax",
            "0.3",
            "--nbins",
            "6",
            "--log",
            "--periodic",
            "1",
        ],
        vec![
            "--rmin",
            "0.01",
            "--rmax",
            "0.2",
            "--nbins",
            "5",
            "--mode",
            "rppi",
            "--pimax",
            "0.1",
            "--npibins",
            "4",
        ],
        vec![
            "--rmin",
            "0.02",
            "--rmax",
            "0.2",
            "--nbins",
            "4",
            "--mode",
            "smu",
            "--nmu",
            "3",
            "--periodic",
            "1",
        ],
        vec![
            "--rmin", "1", "--rmax", "12", "--nbins", "4", "--mode", "theta",
        ],
    ];
    for extra in cases {
        let mut args = vec!["paircount", "--data", d.as_str(), "--randoms", r.as_str()];
        args.extend_from_slice(&extra);
        let table1 = ok(&single(&args), "paircount on 1");
        let mut js = args.clone();
        js.push("--json");
        let json1 = ok(&single(&js), "paircount --json on 1");
        // the counts are not trivially zero
        let v: serde_json::Value = serde_json::from_str(&json1).unwrap();
        let dd: u64 = v["bins"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b["dd"].as_u64().unwrap())
            .sum();
        assert!(dd > 1000, "{extra:?}: {dd} pairs");
        for np in [2, 3] {
            assert_eq!(
                table1,
                ok(&ranks(np, &args), "paircount"),
                "{extra:?} on {np} ranks"
            );
            let json = ok(&ranks(np, &js), "paircount --json");
            assert_eq!(
                results_of(&json1, &PAIR_TIMING),
                results_of(&json, &PAIR_TIMING),
                "{extra:?} on {np} ranks"
            );
            let j: serde_json::Value = serde_json::from_str(&json).unwrap();
            let per = j["distributed"]["per_rank"].as_array().unwrap();
            let read: u64 = per.iter().map(|r| r["input_bytes"].as_u64().unwrap()).sum();
            assert_eq!(read, 24 * (700 + 900), "every point read once: {per:?}");
            let owned: u64 = per.iter().map(|r| r["data"].as_u64().unwrap()).sum();
            assert_eq!(owned, 700, "every data point owned once: {per:?}");
            // the same points from a FITS table: the same counts
            let mut fa: Vec<&str> = js.clone();
            fa[2] = dfits.as_str();
            let fj = ok(&ranks(np, &fa), "paircount FITS --json");
            assert_eq!(
                results_of(&json1, &PAIR_TIMING),
                results_of(&fj, &PAIR_TIMING),
                "{extra:?}, FITS data, on {np} ranks"
            );
        }
    }
}

/// A bad line in a rank's part of a `paircount` file, past rank 0's part: every rank fails
/// with one process's message (its `file:line`, or the point's index), at 2 and 3 ranks, in
/// the single-process order of checks, and nothing is printed.
#[test]
fn a_bad_line_in_a_paircount_file_fails_every_rank_with_one_process_error() {
    let t = Tmp::new("pairbad");
    let (_, _, lines) = weighted_points_file(&t, "base.txt", 2000, 21);
    let r = poisson_file(&t, "r.txt", 300, 22);
    let at = |frac: f64| ((lines.len() as f64 * frac) as usize).max(3);
    let variant = |name: &str, edits: &[(usize, String)]| -> String {
        let mut l = lines.clone();
        for (i, s) in edits {
            l[*i] = s.clone();
        }
        let f = t.p(name);
        std::fs::write(&f, l.join("\n") + "\n").unwrap();
        f.to_str().unwrap().to_string()
    };
    let base = ["--rmin", "0.01", "--rmax", "0.1", "--nbins", "3"];
    let cases: Vec<(String, Vec<&str>, &str)> = vec![
        // a line without the weight column, late in the file: named against the file's first
        // point (line 3, in rank 0's part)
        (
            variant("noweight.txt", &[(at(0.9), "0.5 0.25 0.75".into())]),
            vec![],
            "a weight column is on every line or on none",
        ),
        // an unparsable weight in the middle rank's part, a missing weight later
        (
            variant(
                "badweight.txt",
                &[
                    (at(0.5), "0.5 0.25 0.75 heavy".into()),
                    (at(0.8), "0.5 0.25 0.75".into()),
                ],
            ),
            vec![],
            "weight is not a number",
        ),
        // two points outside the periodic box past rank 0's part: the first is named
        (
            variant(
                "box.txt",
                &[
                    (at(0.7), "0.5 1.5 0.75 1".into()),
                    (at(0.95), "-0.5 0.5 0.75 1".into()),
                ],
            ),
            vec!["--periodic", "1"],
            "outside the periodic box",
        ),
        // angular counts: a point at the origin in the last part (named by its index)
        (
            variant("origin.txt", &[(at(0.85), "0 0 0 1".into())]),
            vec!["--mode", "theta", "--rmin", "1", "--rmax", "10"],
            "is at the origin and has no direction",
        ),
    ];
    for (file, extra, what) in &cases {
        let mut args = vec![
            "paircount",
            "--data",
            file.as_str(),
            "--randoms",
            r.as_str(),
        ];
        if extra.first() == Some(&"--mode") {
            args.extend_from_slice(&["--nbins", "3"]);
        } else {
            args.extend_from_slice(&base);
        }
        args.extend_from_slice(extra);
        let one = single_error(&args);
        assert!(one.contains(what), "{file}: {one}");
        assert!(one.contains(&format!("{file}")), "names the file: {one}");
        for np in [2, 3] {
            fails_everywhere(np, &args, &one);
            let err = String::from_utf8_lossy(&ranks_with_status(np, &args).stderr).into_owned();
            assert_eq!(err.matches(one.as_str()).count(), np, "every rank: {err}");
        }
    }
    // the randoms file is read partitioned too: a bad line in its last part
    let mut rl: Vec<String> = std::fs::read_to_string(&r)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    let k = rl.len() * 9 / 10;
    rl[k] = "0.1 0.2".into();
    let rb = t.p("rbad.txt");
    std::fs::write(&rb, rl.join("\n") + "\n").unwrap();
    let rbs = rb.to_str().unwrap().to_string();
    let (good, _, _) = weighted_points_file(&t, "good.txt", 300, 23);
    let mut args = vec![
        "paircount",
        "--data",
        good.as_str(),
        "--randoms",
        rbs.as_str(),
    ];
    args.extend_from_slice(&base);
    let one = single_error(&args);
    assert!(one.contains(&format!("{rbs}:{}", k + 1)), "{one}");
    for np in [2, 3] {
        fails_everywhere(np, &args, &one);
    }
}

/// `np` ranks under mpirun, each reporting its own exit status on stderr (mpirun stops the
/// other ranks as soon as one exits non-zero, so its own status says nothing about them).
fn ranks_with_status(np: usize, args: &[&str]) -> Output {
    Command::new("mpirun")
        .args([
            "--allow-run-as-root",
            "--oversubscribe",
            "-np",
            &np.to_string(),
        ])
        .args([
            "sh",
            "-c",
            "\"$0\" \"$@\"; echo \"rank exit status $?\" >&2",
            BIN,
        ])
        .args(args)
        .output()
        .expect("mpirun (Open MPI) must be installed: .ci/apt-packages")
}

/// Every rank exits non-zero with the error, mpirun itself fails, and nothing is printed on
/// stdout (the caller checks that no output file is left).
fn fails_everywhere(np: usize, args: &[&str], needle: &str) {
    let o = ranks(np, args);
    assert!(!o.status.success(), "the run should fail");
    assert!(o.stdout.is_empty(), "no JSON on a failed run");
    let o = ranks_with_status(np, args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        err.matches("rank exit status 1").count(),
        np,
        "every rank exits 1:\n{err}"
    );
    assert_eq!(
        err.matches("voronet: error:").count(),
        np,
        "every rank reports it:\n{err}"
    );
    assert!(err.contains(needle), "{err}");
    assert!(o.stdout.is_empty(), "no JSON on a failed run");
}

/// A fault injected on one rank (`VORONET_FAULT=STEP:RANK`, src/distributed/fault.rs) in a
/// local step between collectives: every rank exits 1 with the failing rank's message, within
/// a time limit (a rank left waiting in a collective would hang the run: `timeout` kills it
/// and the test fails), and no output is left.
fn fault_fails_everywhere(np: usize, fault: &str, args: &[&str], needle: &str) {
    let o = Command::new("timeout")
        .args([
            "120",
            "mpirun",
            "--allow-run-as-root",
            "--oversubscribe",
            "-np",
        ])
        .arg(np.to_string())
        .args([
            "sh",
            "-c",
            "\"$0\" \"$@\"; echo \"rank exit status $?\" >&2",
            BIN,
        ])
        .args(args)
        .env("VORONET_FAULT", fault)
        .output()
        .expect("timeout and mpirun");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_ne!(o.status.code(), Some(124), "{fault}: the run hung:\n{err}");
    assert_eq!(
        err.matches("rank exit status 1").count(),
        np,
        "{fault}: every rank exits 1:\n{err}"
    );
    assert_eq!(
        err.matches(needle).count(),
        np,
        "{fault}: every rank says it:\n{err}"
    );
    assert!(o.stdout.is_empty(), "no JSON on a failed run");
}

#[test]
fn a_fault_between_collectives_fails_every_rank() {
    let t = Tmp::new("fault");
    let cells = t.p("cells.csv");
    // rank 1's cells of the first round fail: the others are about to count the cells left
    fault_fails_everywhere(
        3,
        "certify:1",
        &[
            "tessellate",
            "--seeds",
            "3000",
            "--cells",
            cells.to_str().unwrap(),
            "--json",
        ],
        "rank 1 of 3 failed: internal error (please report): fault injected at step certify",
    );
    assert!(!cells.exists(), "no cells file left");
    // rank 0 fails to decode the gathered sample of the first all-sky catalog: the others are
    // about to draw the second one
    let like = t.p("like.csv");
    let mut u = uniform(7);
    let mut text = String::from("ra,dec,z\n");
    for _ in 0..300 {
        let (ra, s, z) = (360.0 * u(), 2.0 * u() - 1.0, 0.005 + 0.03 * u());
        text.push_str(&format!("{ra:.5},{:.5},{z:.6}\n", s.asin().to_degrees()));
    }
    std::fs::write(&like, text).unwrap();
    let out = t.p("out");
    fault_fails_everywhere(
        3,
        "gather:0",
        &[
            "simulate",
            "allsky",
            "--seeds",
            "3000",
            "--like",
            like.to_str().unwrap(),
            "--format",
            "csv",
            "--shells",
            "10",
            "--out",
            out.to_str().unwrap(),
        ],
        "rank 0 of 3 failed: internal error (please report): fault injected at step gather",
    );
    assert!(!out.exists(), "no output directory left");
}

#[test]
fn failures_fail_every_rank_and_leave_no_output() {
    let t = Tmp::new("fail");
    let cells = t.p("cells.csv");
    let cs = cells.to_str().unwrap().to_string();
    // unwritable output (a path below a regular file), with a writable one beside it
    let blocker = t.p("file");
    std::fs::write(&blocker, "x").unwrap();
    let bad = blocker.join("faces.csv");
    let bs = bad.to_str().unwrap().to_string();
    fails_everywhere(
        3,
        &[
            "tessellate",
            "--seeds",
            "200",
            "--json",
            "--cells",
            &cs,
            "--faces",
            &bs,
        ],
        "rank 0 of 3 failed",
    );
    assert!(!cells.exists(), "no partial output");
    // bad input: a duplicate seed
    let pts = t.p("dup.txt");
    std::fs::write(&pts, "0.1 0.2 0.3\n0.5 0.5 0.5\n0.1 0.2 0.3\n").unwrap();
    let ps = pts.to_str().unwrap().to_string();
    fails_everywhere(
        2,
        &["tessellate", "--points", &ps, "--cells", &cs],
        "repeats line 1",
    );
    assert!(!cells.exists());
    // a point outside the periodic box (found when the file is read, so on every rank)
    let d = t.p("d.txt");
    std::fs::write(&d, "0.1 0.1 0.1\n0.2 0.2 0.2\n0.9 0.9 0.9\n0.8 0.8 1.5\n").unwrap();
    let ds = d.to_str().unwrap().to_string();
    let args = [
        "paircount",
        "--data",
        &ds,
        "--rmin",
        "0.01",
        "--rmax",
        "0.2",
        "--nbins",
        "2",
        "--periodic",
        "1",
    ];
    let one = single(&args);
    assert!(!one.status.success());
    fails_everywhere(2, &args, "periodic box");
}

/// A points file in the reader's full syntax, for the partitioned reader: comment and blank
/// lines, a header, CRLF and comma-separated lines, coordinates of varying length (so the
/// ranks' byte ranges fall inside lines).
fn mixed_points_file(t: &Tmp, name: &str, n: usize, mut x: u64) -> (PathBuf, Vec<String>) {
    let mut u = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut lines = vec!["# a comment".to_string(), "x y z".to_string()];
    for i in 0..n {
        let p = [u(), u(), u()];
        lines.push(match i % 7 {
            0 => format!("{},{},{}\r", p[0], p[1], p[2]),
            3 => format!("  {:.6} {:.9}   {}", p[0], p[1], p[2]),
            _ => format!("{:e} {:e} {:e}", p[0], p[1], p[2]),
        });
        if i % 97 == 0 {
            lines.push(String::new());
            lines.push("# another comment".into());
        }
    }
    let f = t.p(name);
    std::fs::write(&f, lines.join("\n") + "\n").unwrap();
    (f, lines)
}

/// The partitioned reader: each rank reads its byte range, the bisection is built from the
/// distributed points, the seeds go to their owners. The cells, faces and statistics are
/// those of one process (walled and periodic, 2 and 3 ranks; the lattice, clustered and tied
/// inputs above go through the same reader), each rank owns what `Tree::build` of the whole
/// file gives it, and holds its part only (28 B per owned seed: id and coordinates).
#[test]
fn partitioned_input_matches_one_process_and_the_replicated_bisection() {
    use voronet::distributed::decompose::Tree;
    let t = Tmp::new("partitioned");
    let n = 1500;
    let (f, _) = mixed_points_file(&t, "mixed.txt", n, 77);
    let fs = f.to_str().unwrap().to_string();
    let text = std::fs::read_to_string(&f).unwrap();
    let pts = voronet::seeds::parse_points(&text, &f).unwrap();
    assert_eq!(pts.len(), n);
    for periodic in [false, true] {
        let mut args = vec!["--points", fs.as_str()];
        if periodic {
            args.push("--periodic");
        }
        same_tessellation(if periodic { "mixed-p" } else { "mixed-w" }, &args);
        for np in [2, 3] {
            let mut a = vec!["tessellate", "--stream", "--json"];
            a.extend_from_slice(&args);
            let j: serde_json::Value = serde_json::from_str(&ok(&ranks(np, &a), "owners")).unwrap();
            let tree = Tree::build(&pts, np);
            let mut want = vec![0u64; np];
            pts.iter().for_each(|p| want[tree.rank_of(p)] += 1);
            let per = j["distributed"]["per_rank"].as_array().unwrap();
            let got: Vec<u64> = per.iter().map(|r| r["owned"].as_u64().unwrap()).collect();
            assert_eq!(got, want, "the distributed bisection is Tree::build's");
            for r in per {
                assert_eq!(
                    r["input_bytes"].as_u64().unwrap(),
                    28 * r["owned"].as_u64().unwrap(),
                    "a rank holds its own part of the input only: {r}"
                );
            }
        }
    }
}

/// The last line of the single process's error (`voronet: error: ...`), without the prefix.
fn single_error(args: &[&str]) -> String {
    let o = single(args);
    assert!(!o.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&o.stderr);
    let line = err
        .lines()
        .find_map(|l| l.strip_prefix("voronet: error: "))
        .unwrap_or_else(|| panic!("no error line: {err}"));
    line.to_string()
}

/// A bad line in one rank's part of a `--points` file: every rank fails with the message of
/// one process (the same `file:line`, the line numbers coming from the other ranks' line
/// counts), in the single-process order of checks (an unparsable line before a point outside
/// the box, before a duplicate, before a point on a periodic box's upper face), and no output
/// is left.
#[test]
fn a_bad_line_in_one_ranks_part_names_its_file_line_on_every_rank() {
    let t = Tmp::new("badline");
    let n = 3000;
    let (_, lines) = mixed_points_file(&t, "base.txt", n, 5);
    let cells = t.p("cells.csv");
    let cs = cells.to_str().unwrap().to_string();
    let at = |frac: f64| ((lines.len() as f64 * frac) as usize).max(3);
    let variant = |name: &str, edits: &[(usize, String)]| -> String {
        let mut l = lines.clone();
        for (i, s) in edits {
            l[*i] = s.clone();
        }
        let f = t.p(name);
        std::fs::write(&f, l.join("\n") + "\n").unwrap();
        f.to_str().unwrap().to_string()
    };
    let a_point = |i: usize| lines[i].trim().trim_end_matches('\r').to_string();
    // the data lines are from index 2 on; find one that holds a point
    let pt = |i: usize| {
        (i..)
            .find(|&j| lines[j].contains(|c: char| c.is_ascii_digit()))
            .unwrap()
    };
    let cases: Vec<(String, Vec<&str>, &str)> = vec![
        // an unparsable line late in the file (the last rank's part), with a point outside
        // the box earlier: the parse error comes first, as in one process
        (
            variant(
                "parse.txt",
                &[
                    (at(0.85), "0.5 abc 0.25".into()),
                    (at(0.2), "0.5 1.5 0.25".into()),
                ],
            ),
            vec![],
            "is not a number",
        ),
        // a point outside the box in the middle rank's part (3 ranks), a duplicate earlier
        (
            variant(
                "box.txt",
                &[
                    (at(0.5), "0.5 1.5 0.25".into()),
                    (at(0.9), a_point(pt(at(0.1)))),
                ],
            ),
            vec![],
            "outside the box",
        ),
        // two duplicated points: one process names the smaller point's second line
        (
            variant(
                "dup.txt",
                &[
                    (at(0.3), "0.75 0.5 0.5".into()),
                    (at(0.95), "0.75 0.5 0.5".into()),
                    (at(0.6), "0.25 0.5 0.5".into()),
                    (at(0.7), "0.25 0.5 0.5".into()),
                ],
            ),
            vec![],
            "repeats line",
        ),
        // a point on the upper face of the periodic box, late in the file
        (
            variant("face.txt", &[(at(0.8), "0.5 1 0.25".into())]),
            vec!["--periodic"],
            "periodic boxes are half-open",
        ),
        // a second header-like line is not a header
        (
            variant("header.txt", &[(at(0.7), "x y z".into())]),
            vec![],
            "is not a number",
        ),
        // a duplicate differing in the sign of a zero, adjacent in the sorted order: found
        // by the reader's check (by line)
        (
            variant(
                "zeros.txt",
                &[
                    (at(0.3), "-0 0.5 0.5".into()),
                    (at(0.9), "0 0.5 0.5".into()),
                ],
            ),
            vec![],
            "repeats line",
        ),
        // the same pair with a point between them in that order (+0 < 0.5 in y): missed by
        // the reader's check, found by the engine's (by seed index), as in one process
        (
            variant(
                "zeros2.txt",
                &[
                    (at(0.3), "-0 0.5 0.5".into()),
                    (at(0.6), "0 0.1 0.1".into()),
                    (at(0.9), "0 0.5 0.5".into()),
                ],
            ),
            vec![],
            "duplicate seeds",
        ),
    ];
    let mut utf = std::fs::read(t.p("base.txt")).unwrap();
    let k = utf.len() * 4 / 5;
    utf.insert(k, 0xff);
    let uf = t.p("utf.txt");
    std::fs::write(&uf, &utf).unwrap();
    let us = uf.to_str().unwrap().to_string();
    let mut cases = cases;
    cases.push((us, vec![], "not valid UTF-8"));
    for (file, extra, what) in &cases {
        let mut args = vec!["tessellate", "--points", file.as_str(), "--cells", &cs];
        args.extend_from_slice(extra);
        let one = single_error(&args);
        assert!(one.contains(what), "{file}: {one}");
        if *what != "duplicate seeds" {
            assert!(one.contains(&format!("{}:", file)), "names the file: {one}");
        }
        assert!(!cells.exists());
        for np in [2, 3] {
            fails_everywhere(np, &args, &one);
            let err = String::from_utf8_lossy(&ranks_with_status(np, &args).stderr).into_owned();
            assert_eq!(err.matches(one.as_str()).count(), np, "every rank: {err}");
            assert!(!cells.exists(), "no output left");
        }
    }
}

/// The bisection: the boxes partition space, each point's rank is the box holding it, and
/// with distinct coordinates every part holds its share within 3 points.
#[test]
fn bisection_boxes_partition_space_and_balance_counts() {
    use voronet::distributed::decompose::Tree;
    let d = voronet::tessellate::Domain::cube(1.0, false).unwrap();
    let pts = voronet::seeds::poisson(1000, &d, 3);
    for k in 1..=5 {
        let t = Tree::build(&pts, k);
        let boxes = t.boxes(k);
        let mut count = vec![0usize; k];
        for p in &pts {
            let r = t.rank_of(p);
            count[r] += 1;
            let inside: Vec<usize> = (0..k)
                .filter(|&q| (0..3).all(|c| boxes[q].0[c] <= p[c] && p[c] < boxes[q].1[c]))
                .collect();
            assert_eq!(inside, vec![r], "the boxes partition space");
        }
        for &c in &count {
            assert!((c as f64 - 1000.0 / k as f64).abs() <= 3.0, "{count:?}");
        }
    }
}

/// The pair-count halo test: the distance to a part's box, through the periodic wrap.
#[test]
fn box_distance_wraps_periodic_images() {
    use voronet::distributed::paircount::box_distance2;
    let (lo, hi) = ([0.0, 0.0, 0.0], [0.5, 1.0, 1.0]);
    // 0.9 is 0.1 from the box through the wrap, 0.4 without it (rounding: 1e-15)
    assert!((box_distance2(&[0.9, 0.5, 0.5], &lo, &hi, Some(1.0)) - 0.01).abs() < 1e-15);
    assert!((box_distance2(&[0.9, 0.5, 0.5], &lo, &hi, None) - 0.16).abs() < 1e-15);
    assert_eq!(box_distance2(&[0.2, 0.5, 0.5], &lo, &hi, None), 0.0);
}

/// Every file of a `simulate 2dfgrs` output directory but the run manifest (which holds the
/// timings), by name.
fn outputs_of(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_name() != "manifest.json")
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn simulate_2dfgrs_catalog_does_not_depend_on_the_rank_count() {
    let t = Tmp::new("simulate");
    // thin faces, and thick faces (the Gaussian offsets come from the same per-piece streams)
    for extra in [vec![], vec!["--sigma", "150"]] {
        let run = |np: usize, name: &str| -> PathBuf {
            let out = t.p(name);
            let mut args = vec![
                "simulate",
                "2dfgrs",
                "--seeds",
                "12000",
                "--galaxies",
                "2500",
                "--shells",
                "30",
                "--threads",
                "1",
                "--out",
                out.to_str().unwrap(),
            ];
            args.extend_from_slice(&extra);
            let o = if np == 0 {
                single(&args)
            } else {
                ranks(np, &args)
            };
            ok(&o, &format!("simulate 2dfgrs on {np} ranks"));
            out
        };
        let one = outputs_of(&run(0, "one"));
        let names: Vec<&str> = one.iter().map(|x| x.0.as_str()).collect();
        assert!(
            names.contains(&"catalog.csv") && names.contains(&"table4.csv"),
            "{names:?}"
        );
        // the catalog holds the 2500 galaxies (one line each beside its header)
        let csv = String::from_utf8(one.iter().find(|x| x.0 == "catalog.csv").unwrap().1.clone())
            .unwrap();
        let rows = csv.lines().filter(|l| !l.starts_with('#')).count();
        assert!((2500..=2501).contains(&rows), "{rows} rows");
        for np in [1, 2, 3] {
            let got = outputs_of(&run(np, &format!("np{np}")));
            assert_eq!(got.len(), one.len(), "{extra:?}: files on {np} ranks");
            for (a, b) in one.iter().zip(&got) {
                assert_eq!(a.0, b.0);
                assert!(a.1 == b.1, "{extra:?}: {} differs on {np} ranks", a.0);
            }
        }
    }
}

#[test]
fn simulate_fails_on_every_rank_and_leaves_no_output() {
    let t = Tmp::new("simfail");
    let out = t.p("out");
    let os = out.to_str().unwrap().to_string();
    // the slices reach beyond the network: refused before the network is built
    fails_everywhere(
        3,
        &[
            "simulate", "2dfgrs", "--seeds", "3000", "--z-max", "0.9", "--out", &os,
        ],
        "invalid --z-max",
    );
    assert!(!out.exists(), "no output directory left");
    // more galaxies than the memory budget allows
    fails_everywhere(
        2,
        &[
            "simulate",
            "2dfgrs",
            "--seeds",
            "3000",
            "--galaxies",
            "1000000000000",
            "--out",
            &os,
        ],
        "galaxies",
    );
    assert!(!out.exists());
    // an output directory that cannot be created (below a regular file): rank 0 fails
    let blocker = t.p("file");
    std::fs::write(&blocker, "x").unwrap();
    let bad = blocker.join("out");
    fails_everywhere(
        3,
        &[
            "simulate",
            "2dfgrs",
            "--seeds",
            "3000",
            "--out",
            bad.to_str().unwrap(),
        ],
        "rank 0 of 3 failed",
    );
    // a command that does not run distributed
    fails_everywhere(2, &["volumes", "--seeds", "100"], "run distributed");
    // an all-sky --like catalog without redshifts: every rank reads it and fails alike
    let noz = t.p("noz.csv");
    std::fs::write(&noz, "ra,dec\n10,20\n30,-40\n").unwrap();
    fails_everywhere(
        3,
        &[
            "simulate",
            "allsky",
            "--seeds",
            "3000",
            "--like",
            noz.to_str().unwrap(),
            "--format",
            "csv",
            "--out",
            &os,
        ],
        "redshift",
    );
    assert!(!out.exists());
    // the survey mock's comparison does not run distributed, and says so
    let (zcat, randoms) = survey_files(&t);
    let survey = |out: &str, cell: &str, extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = [
            "simulate",
            "survey",
            "--like",
            &zcat,
            "--format",
            "zcat",
            "--footprint",
            &randoms,
            "--cell-diameter",
            cell,
            "--mask-rows",
            "30",
            "--out",
            out,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let args = survey(&os, "20", &["--compare"]);
    let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    fails_everywhere(2, &refs, "--compare does not run distributed");
    assert!(!out.exists());
    // a mock whose network is too large (cells of 0.5 Mpc/h): refused on every rank
    let args = survey(&os, "0.5", &[]);
    let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    fails_everywhere(3, &refs, "seeds");
    assert!(!out.exists());
    // an output directory rank 0 cannot create: every rank fails, nothing written
    let args = survey(bad.to_str().unwrap(), "20", &[]);
    let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    fails_everywhere(3, &refs, "rank 0 of 3 failed");
    assert!(!blocker.join("out").exists());
}

/// A deterministic uniform stream on [0, 1) (xorshift64).
fn uniform(mut x: u64) -> impl FnMut() -> f64 {
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A zcat catalog of 3000 galaxies (0.01 <= z <= 0.03, uniform in volume) on the cap
/// Dec >= 25 deg, and 12,000 randoms on the same cap (the footprint): the synthetic survey
/// of tests/surveys_mock.rs.
fn survey_files(t: &Tmp) -> (String, String) {
    let mut u = uniform(0x5eed_0f5a_11e7);
    let s0 = 25f64.to_radians().sin();
    let mut cap = || {
        let s = s0 + (1.0 - s0) * u();
        (360.0 * u(), s.asin().to_degrees(), u())
    };
    let (a, b) = (0.01f64.powi(3), 0.03f64.powi(3));
    let mut data = String::new();
    for _ in 0..3000 {
        let (ra, dec, v) = cap();
        let z = (a + (b - a) * v).cbrt();
        data.push_str(&format!("{ra:.6} {dec:.6} {z:.6} 1 1\n"));
    }
    let mut rand = String::new();
    for k in 0..12_000 {
        let (ra, dec, _) = cap();
        rand.push_str(&format!("{ra:.5} {dec:.5} {}\n", k % 10));
    }
    let (d, r) = (t.p("zcat.dat"), t.p("randoms.ijack"));
    std::fs::write(&d, data).unwrap();
    std::fs::write(&r, rand).unwrap();
    (d.display().to_string(), r.display().to_string())
}

/// Runs `args` (with `--out DIR` appended) in one process and on 1, 2, 3 ranks and checks
/// every output file but the manifest byte for byte; returns the one-process files.
fn same_outputs(t: &Tmp, name: &str, args: &[&str]) -> Vec<(String, Vec<u8>)> {
    let run = |np: usize| -> Vec<(String, Vec<u8>)> {
        let out = t.p(&format!("{name}-{np}"));
        let mut a = args.to_vec();
        a.extend(["--out", out.to_str().unwrap()]);
        let o = if np == 0 { single(&a) } else { ranks(np, &a) };
        ok(&o, &format!("{name} on {np} ranks"));
        outputs_of(&out)
    };
    let one = run(0);
    for np in [1, 2, 3] {
        let got = run(np);
        let names = |v: &[(String, Vec<u8>)]| v.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
        assert_eq!(names(&got), names(&one), "{name}: files on {np} ranks");
        for (a, b) in one.iter().zip(&got) {
            assert!(a.1 == b.1, "{name}: {} differs on {np} ranks", a.0);
        }
    }
    one
}

/// The data rows of a CSV file (comment lines and the column row dropped).
fn data_rows(file: &[u8]) -> usize {
    String::from_utf8_lossy(file)
        .lines()
        .filter(|l| !l.starts_with('#'))
        .count()
        .saturating_sub(1)
}

#[test]
fn simulate_allsky_catalogs_do_not_depend_on_the_rank_count() {
    let t = Tmp::new("allsky");
    // an all-sky catalog of 1500 galaxies, isotropic, 0.005 <= z <= 0.035
    let mut u = uniform(0xa11_5c1e);
    let mut like = String::from("ra,dec,z\n");
    for _ in 0..1500 {
        let (ra, s, z) = (360.0 * u(), 2.0 * u() - 1.0, 0.005 + 0.03 * u().cbrt());
        like.push_str(&format!("{ra:.5},{:.5},{z:.6}\n", s.asin().to_degrees()));
    }
    let f = t.p("like.csv");
    std::fs::write(&f, like).unwrap();
    let one = same_outputs(
        &t,
        "allsky",
        &[
            "simulate",
            "allsky",
            "--seeds",
            "6000",
            "--like",
            f.to_str().unwrap(),
            "--format",
            "csv",
            "--shells",
            "20",
            "--threads",
            "1",
        ],
    );
    // both catalogs (with and without avoidance) and the radio sub-sample are compared, and
    // the catalog follows the like catalog's count
    let file = |n: &str| {
        &one.iter()
            .find(|x| x.0 == n)
            .unwrap_or_else(|| panic!("{n}"))
            .1
    };
    assert_eq!(data_rows(file("allsky_catalog.csv")), 1500);
    assert!(data_rows(file("allsky_noavoid.csv")) > 0);
    assert!(data_rows(file("allsky_radio.csv")) > 0);
}

#[test]
fn simulate_survey_mock_does_not_depend_on_the_rank_count() {
    let t = Tmp::new("survey");
    let (zcat, randoms) = survey_files(&t);
    // thin faces, and thick faces whose galaxies leaving the footprint are redrawn in rounds
    // (sigma 1.5 Mpc/h: three redraw rounds here)
    for (name, extra) in [("thin", vec![]), ("thick", vec!["--sigma", "1.5"])] {
        let mut args = vec![
            "simulate",
            "survey",
            "--like",
            &zcat,
            "--format",
            "zcat",
            "--footprint",
            &randoms,
            "--cell-diameter",
            "20",
            "--mask-rows",
            "30",
            "--threads",
            "1",
        ];
        args.extend_from_slice(&extra);
        let one = same_outputs(&t, name, &args);
        let csv = &one.iter().find(|x| x.0 == "survey_mock.csv").unwrap().1;
        assert_eq!(data_rows(csv), 3000, "{name}: the data's total");
        assert!(one.iter().any(|x| x.0 == "survey_mock.fits"));
    }
    // the redraw rounds are exercised (the JSON reports them; identical on 3 ranks)
    let out = t.p("thick-json");
    let mut args = vec![
        "simulate",
        "survey",
        "--like",
        &zcat,
        "--format",
        "zcat",
        "--footprint",
        &randoms,
        "--cell-diameter",
        "20",
        "--mask-rows",
        "30",
        "--sigma",
        "1.5",
        "--json",
        "--out",
    ];
    args.push(out.to_str().unwrap());
    let j: serde_json::Value = serde_json::from_str(&ok(&ranks(3, &args), "thick json")).unwrap();
    assert!(j["redraw_rounds"].as_u64().unwrap() >= 1, "{j}");
    assert_eq!(j["galaxies"], 3000);
    assert_eq!(j["distributed"]["ranks"], 3);
}

/// The data rows of CSV files (comment lines dropped), header of the first checked equal in
/// every file, rows pooled and sorted by their first column (the cell or face id).
fn union_of(files: &[PathBuf]) -> (String, Vec<String>) {
    let mut header = None;
    let mut rows = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(f).unwrap();
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let h = lines.next().unwrap().to_string();
        assert_eq!(header.get_or_insert_with(|| h.clone()), &h, "{f:?}");
        rows.extend(lines.map(str::to_string));
    }
    let id = |l: &String| l.split(',').next().unwrap().parse::<u64>().unwrap();
    rows.sort_by_key(id);
    (header.unwrap(), rows)
}

#[test]
fn per_rank_files_union_to_the_single_process_output() {
    let t = Tmp::new("perrank");
    for (name, extra) in [("walled", vec![]), ("periodic", vec!["--periodic"])] {
        let c1 = t.p(&format!("{name}-c.csv"));
        let f1 = t.p(&format!("{name}-f.csv"));
        let mut args = vec!["tessellate", "--seeds", "4000", "--json", "--threads", "1"];
        args.extend_from_slice(&extra);
        let mut one = args.clone();
        let (c1s, f1s) = (c1.to_str().unwrap(), f1.to_str().unwrap());
        one.extend_from_slice(&["--cells", c1s, "--faces", f1s]);
        let json1 = ok(&single(&one), "tessellate on one process");
        let (hc, cells) = union_of(&[c1.clone()]);
        let (hf, faces) = union_of(&[f1.clone()]);
        assert_eq!(cells.len(), 4000);
        assert!(faces.len() > 4000 * 7, "{} faces", faces.len());
        for np in [2, 3] {
            let c = t.p(&format!("{name}-{np}-c.csv"));
            let f = t.p(&format!("{name}-{np}-f.csv"));
            let m = t.p(&format!("{name}-{np}.json"));
            let mut many = args.clone();
            let (cs, fs, ms) = (
                c.to_str().unwrap(),
                f.to_str().unwrap(),
                m.to_str().unwrap(),
            );
            many.extend_from_slice(&["--cells", cs, "--faces", fs, "--per-rank", ms]);
            let json = ok(&ranks(np, &many), "tessellate --per-rank");
            assert!(!c.exists() && !f.exists(), "no assembled file");
            let part = |p: &Path, r: usize| {
                let stem = p.file_stem().unwrap().to_str().unwrap();
                p.with_file_name(format!("{stem}.rank{r}.csv"))
            };
            let (hc2, cells2) = union_of(&(0..np).map(|r| part(&c, r)).collect::<Vec<_>>());
            let (hf2, faces2) = union_of(&(0..np).map(|r| part(&f, r)).collect::<Vec<_>>());
            assert_eq!((&hc, &hf), (&hc2, &hf2), "{name} on {np}: headers");
            assert!(cells == cells2, "{name} on {np}: cells differ");
            assert!(faces == faces2, "{name} on {np}: faces differ");
            assert_eq!(
                results_of(&json1, &TIMING),
                results_of(&json, &TIMING),
                "{name} on {np}: summary"
            );
            // the manifest lists every part with its row counts
            let man: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
            let parts = man["parts"].as_array().unwrap();
            assert_eq!(parts.len(), np);
            let rows: u64 = parts.iter().map(|p| p["cell_rows"].as_u64().unwrap()).sum();
            let frows: u64 = parts.iter().map(|p| p["face_rows"].as_u64().unwrap()).sum();
            assert_eq!((rows as usize, frows as usize), (cells.len(), faces.len()));
        }
    }
    // without mpirun the flag is refused, not ignored
    let o = single(&["tessellate", "--seeds", "50", "--per-rank", "x.json"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("invalid --per-rank"));
    // one rank's part cannot be written (a directory stands at its name): every rank fails
    // and no part and no manifest is left
    let c = t.p("bad-c.csv");
    let m = t.p("bad.json");
    std::fs::create_dir_all(t.p("bad-c.rank1.csv")).unwrap();
    let (cs, ms) = (c.to_str().unwrap(), m.to_str().unwrap());
    fails_everywhere(
        3,
        &[
            "tessellate",
            "--seeds",
            "500",
            "--cells",
            cs,
            "--per-rank",
            ms,
        ],
        "rank 1 of 3 failed",
    );
    assert!(!m.exists() && !t.p("bad-c.rank0.csv").exists() && !t.p("bad-c.rank2.csv").exists());
}

/// The comment lines and the data lines (column header first) of a CSV file.
fn csv_parts(text: &str) -> (Vec<&str>, Vec<&str>) {
    text.lines().partition(|l| l.starts_with('#'))
}

#[test]
fn simulate_2dfgrs_per_rank_parts_concatenate_to_the_one_process_catalog() {
    let t = Tmp::new("simperrank");
    // the fields that measure the run (times, the per-rank report) or say what per-rank
    // runs do not write
    const RUN: [&str; 7] = [
        "area_s",
        "sample_s",
        "magnitudes_s",
        "network_s",
        "total_s",
        "distributed",
        "not_written",
    ];
    // thin faces, and thick faces (points leave their shell's radial range)
    for (name, extra) in [("thin", vec![]), ("thick", vec!["--sigma", "150"])] {
        let args = |out: &Path| -> Vec<String> {
            let mut v: Vec<String> = [
                "simulate",
                "2dfgrs",
                "--seeds",
                "12000",
                "--galaxies",
                "2500",
                "--shells",
                "30",
                "--threads",
                "1",
                "--json",
                "--out",
            ]
            .map(String::from)
            .to_vec();
            v.push(out.to_str().unwrap().into());
            v.extend(extra.iter().map(|s| s.to_string()));
            v
        };
        let one_dir = t.p(&format!("{name}-one"));
        let a1 = args(&one_dir);
        let json1 = ok(
            &single(&a1.iter().map(String::as_str).collect::<Vec<_>>()),
            "simulate 2dfgrs on one process",
        );
        let cat1 = std::fs::read_to_string(one_dir.join("catalog.csv")).unwrap();
        let (head1, rows1) = csv_parts(&cat1);
        assert_eq!(
            rows1.len(),
            2501,
            "{name}: the header row and 2500 galaxies"
        );
        let table1 = std::fs::read(one_dir.join("table4.csv")).unwrap();
        for np in [2, 3] {
            let dir = t.p(&format!("{name}-{np}"));
            let man = t.p(&format!("{name}-{np}.json"));
            let mut a = args(&dir);
            a.extend(["--per-rank".to_string(), man.to_str().unwrap().to_string()]);
            let json = ok(
                &ranks(np, &a.iter().map(String::as_str).collect::<Vec<_>>()),
                "simulate 2dfgrs --per-rank",
            );
            // every statistic of the summary as one process prints it (floats printed in
            // shortest round-trip form: equal values are equal digits)
            let fields = |j: &str| -> serde_json::Map<String, serde_json::Value> {
                let mut v: serde_json::Map<String, serde_json::Value> =
                    serde_json::from_str(j).unwrap();
                v.retain(|k, _| !RUN.contains(&k.as_str()));
                v
            };
            assert_eq!(fields(&json1), fields(&json), "{name} on {np}: summary");
            assert!(fields(&json).len() >= 15);
            let m: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&man).unwrap()).unwrap();
            let parts = m["parts"].as_array().unwrap();
            assert_eq!(parts.len(), np);
            // the parts, concatenated in the manifest's order (each without its repeated
            // header), are the one-process catalog row for row; each part's header lines
            // are the one-process file's
            let mut rows: Vec<String> = vec![rows1[0].to_string()];
            let mut at = 0u64;
            for (r, p) in parts.iter().enumerate() {
                assert_eq!(p["rank"].as_u64(), Some(r as u64));
                assert_eq!(
                    p["first_row"].as_u64(),
                    Some(at),
                    "{name} on {np}: rank {r}"
                );
                let text =
                    std::fs::read_to_string(dir.join(p["catalog"].as_str().unwrap())).unwrap();
                let (head, data) = csv_parts(&text);
                // each part's header lines are the one-process file's, its own row count
                // and a line naming the part
                let rows_p = p["rows"].as_u64().unwrap();
                let mut want = head1.clone();
                let k = want.iter().position(|l| l.starts_with("# rows: ")).unwrap();
                let own = format!("# rows: {rows_p}");
                want[k] = &own;
                let units = want.len() - 1;
                let tag = format!(
                    "# part: rank {r} of {np}: rows {} to {} of the 2500 of the catalog (id = row)",
                    at + 1,
                    at + rows_p
                );
                want.insert(units, &tag);
                assert_eq!(head, want, "{name} on {np}: rank {r}'s header lines");
                assert_eq!(
                    data[0], rows1[0],
                    "{name} on {np}: rank {r}'s column header"
                );
                assert_eq!(data.len() as u64 - 1, p["rows"].as_u64().unwrap());
                at += p["rows"].as_u64().unwrap();
                rows.extend(data[1..].iter().map(|s| s.to_string()));
            }
            assert_eq!(at, 2500);
            assert_eq!(m["rows"].as_u64(), Some(2500));
            assert!(
                rows == rows1,
                "{name} on {np}: the parts differ from catalog.csv"
            );
            // the parts split the catalog: no rank holds it all
            assert!(parts.iter().all(|p| p["rows"].as_u64().unwrap() < 2500));
            assert!(
                std::fs::read(dir.join("table4.csv")).unwrap() == table1,
                "{name} on {np}: table4.csv differs"
            );
            // what needs every galaxy is not written, and says so
            let mut names: Vec<String> = std::fs::read_dir(&dir)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            let mut want: Vec<String> = (0..np).map(|r| format!("catalog.rank{r}.csv")).collect();
            want.extend(["manifest.json".into(), "table4.csv".into()]);
            assert_eq!(names, want, "{name} on {np}: files");
            assert!(m["not_written"].as_str().unwrap().contains("catalog.fits"));
        }
    }
    // without mpirun the flag is refused, not ignored
    let o = single(&[
        "simulate",
        "2dfgrs",
        "--seeds",
        "500",
        "--per-rank",
        "x.json",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("invalid --per-rank"));
    // one rank's part cannot be written (a directory stands at its name): every rank fails,
    // no part, no table and no manifest is left
    let dir = t.p("bad");
    let man = t.p("bad.json");
    std::fs::create_dir_all(dir.join("catalog.rank1.csv")).unwrap();
    let (ds, ms) = (dir.to_str().unwrap(), man.to_str().unwrap());
    fails_everywhere(
        3,
        &[
            "simulate",
            "2dfgrs",
            "--seeds",
            "6000",
            "--galaxies",
            "500",
            "--shells",
            "20",
            "--threads",
            "1",
            "--out",
            ds,
            "--per-rank",
            ms,
        ],
        "rank 1 of 3 failed",
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("catalog.rank1.csv")],
        "{left:?}"
    );
    assert!(!man.exists());
}

/// The parts `files` (with their first rows and row counts, in the manifest's order) of a
/// per-rank catalog concatenate to the one-process catalog `one` row for row; each part's
/// header lines are the one-process lines, with its own row count and a `# part:` line.
fn parts_concatenate(one: &Path, files: &[(PathBuf, u64, u64)], what: &str) {
    let np = files.len();
    let text1 = std::fs::read_to_string(one).unwrap();
    let (head1, rows1) = csv_parts(&text1);
    let total = rows1.len() as u64 - 1;
    let mut rows: Vec<String> = vec![rows1[0].to_string()];
    let mut at = 0u64;
    for (r, (f, first, n)) in files.iter().enumerate() {
        assert_eq!(*first, at, "{what}: rank {r}'s first row");
        let text = std::fs::read_to_string(f).unwrap();
        let (head, data) = csv_parts(&text);
        let mut want = head1.clone();
        let k = want.iter().position(|l| l.starts_with("# rows: ")).unwrap();
        let own = format!("# rows: {n}");
        want[k] = &own;
        let units = want.len() - 1;
        let tag = format!(
            "# part: rank {r} of {np}: rows {} to {} of the {total} of the catalog (id = row)",
            at + 1,
            at + n
        );
        want.insert(units, &tag);
        assert_eq!(head, want, "{what}: rank {r}'s header lines");
        assert_eq!(data[0], rows1[0], "{what}: rank {r}'s column header");
        assert_eq!(data.len() as u64 - 1, *n, "{what}: rank {r}'s rows");
        at += n;
        rows.extend(data[1..].iter().map(|s| s.to_string()));
    }
    assert_eq!(at, total, "{what}: rows");
    assert!(
        rows == rows1,
        "{what}: the parts differ from the one-process catalog"
    );
}

#[test]
fn simulate_allsky_per_rank_parts_concatenate_to_the_one_process_catalogs() {
    let t = Tmp::new("allskyperrank");
    let mut u = uniform(0xa11_5c1e);
    let mut like = String::from("ra,dec,z\n");
    for _ in 0..1500 {
        let (ra, s, z) = (360.0 * u(), 2.0 * u() - 1.0, 0.005 + 0.03 * u().cbrt());
        like.push_str(&format!("{ra:.5},{:.5},{z:.6}\n", s.asin().to_degrees()));
    }
    let f = t.p("like.csv");
    std::fs::write(&f, like).unwrap();
    let args = |out: &Path| -> Vec<String> {
        let mut v: Vec<String> = [
            "simulate",
            "allsky",
            "--seeds",
            "6000",
            "--format",
            "csv",
            "--shells",
            "20",
            "--threads",
            "1",
            "--json",
            "--like",
        ]
        .map(String::from)
        .to_vec();
        v.push(f.to_str().unwrap().into());
        v.push("--out".into());
        v.push(out.to_str().unwrap().into());
        v
    };
    const RUN: [&str; 6] = [
        "area_s",
        "sample_s",
        "network_s",
        "total_s",
        "distributed",
        "not_written",
    ];
    let fields = |j: &str| -> serde_json::Map<String, serde_json::Value> {
        let mut v: serde_json::Map<String, serde_json::Value> = serde_json::from_str(j).unwrap();
        v.retain(|k, _| !RUN.contains(&k.as_str()));
        v
    };
    let one = t.p("one");
    let a1 = args(&one);
    let json1 = ok(
        &single(&a1.iter().map(String::as_str).collect::<Vec<_>>()),
        "simulate allsky on one process",
    );
    let stems = ["allsky_catalog", "allsky_noavoid", "allsky_radio"];
    for np in [2, 3] {
        let dir = t.p(&format!("np{np}"));
        let man = t.p(&format!("np{np}.json"));
        let mut a = args(&dir);
        a.extend(["--per-rank".to_string(), man.to_str().unwrap().to_string()]);
        let json = ok(
            &ranks(np, &a.iter().map(String::as_str).collect::<Vec<_>>()),
            "simulate allsky --per-rank",
        );
        assert_eq!(fields(&json1), fields(&json), "on {np}: summary");
        assert!(fields(&json).len() >= 15);
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&man).unwrap()).unwrap();
        let parts = m["parts"].as_array().unwrap();
        assert_eq!(parts.len(), np);
        for (c, stem) in stems.iter().enumerate() {
            let files: Vec<(PathBuf, u64, u64)> = parts
                .iter()
                .map(|p| {
                    let e = &p["catalogs"][c];
                    (
                        dir.join(e["catalog"].as_str().unwrap()),
                        e["first_row"].as_u64().unwrap(),
                        e["rows"].as_u64().unwrap(),
                    )
                })
                .collect();
            assert!(files[0].0.ends_with(format!("{stem}.rank0.csv")));
            // the parts split each catalog: no rank holds it all
            let total: u64 = files.iter().map(|f| f.2).sum();
            assert!(
                total > 0 && files.iter().all(|f| f.2 < total),
                "{stem} on {np}"
            );
            parts_concatenate(
                &one.join(format!("{stem}.csv")),
                &files,
                &format!("{stem} on {np}"),
            );
        }
        // the tables that need only counts and statistics are the one-process files
        for f in [
            "allsky_latitude.csv",
            "table5.csv",
            "allsky_latitude.png",
            "allsky_latitude.svg",
        ] {
            assert!(
                std::fs::read(one.join(f)).unwrap() == std::fs::read(dir.join(f)).unwrap(),
                "{f} on {np}"
            );
        }
        // the FITS catalogs and the sky maps are not written
        for f in [
            "allsky_catalog.fits",
            "mix_rc3.png",
            "noavoid_rc3.png",
            "rc3_radio.png",
        ] {
            assert!(one.join(f).exists() && !dir.join(f).exists(), "{f} on {np}");
        }
        assert!(m["not_written"].as_str().unwrap().contains("mix_rc3"));
    }
    // one rank's part cannot be written: every rank fails, nothing is left
    let dir = t.p("bad");
    let man = t.p("bad.json");
    std::fs::create_dir_all(dir.join("allsky_radio.rank2.csv")).unwrap();
    let mut a = args(&dir);
    a.extend(["--per-rank".to_string(), man.to_str().unwrap().to_string()]);
    fails_everywhere(
        3,
        &a.iter().map(String::as_str).collect::<Vec<_>>(),
        "rank 2 of 3 failed",
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("allsky_radio.rank2.csv")],
        "{left:?}"
    );
    assert!(!man.exists());
}

#[test]
fn simulate_survey_per_rank_parts_concatenate_to_the_one_process_catalog() {
    let t = Tmp::new("surveyperrank");
    let (zcat, randoms) = survey_files(&t);
    let args = |out: &Path, extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = [
            "simulate",
            "survey",
            "--like",
            &zcat,
            "--format",
            "zcat",
            "--footprint",
            &randoms,
            "--cell-diameter",
            "20",
            "--mask-rows",
            "30",
            "--threads",
            "1",
            "--json",
            "--out",
        ]
        .map(String::from)
        .to_vec();
        v.push(out.to_str().unwrap().into());
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    // the timings, the file list and the ranks' figures are the run's own
    const RUN: [&str; 8] = [
        "tessellate_s",
        "area_s",
        "sample_s",
        "elapsed_s",
        "outputs",
        "distributed",
        "not_written",
        "threads",
    ];
    let fields = |j: &str| -> serde_json::Map<String, serde_json::Value> {
        let mut v: serde_json::Map<String, serde_json::Value> = serde_json::from_str(j).unwrap();
        v.retain(|k, _| !RUN.contains(&k.as_str()));
        v
    };
    // thin faces, and thick faces (sigma 1.5 Mpc/h) whose galaxies leaving the footprint are
    // redrawn in rounds: a shell's rows are its rounds in order, so the parts must keep them
    for (name, extra) in [("thin", vec![]), ("thick", vec!["--sigma", "1.5"])] {
        let one = t.p(&format!("{name}-one"));
        let json1 = ok(
            &single(
                &args(&one, &extra)
                    .iter()
                    .map(String::as_str)
                    .collect::<Vec<_>>(),
            ),
            "simulate survey on one process",
        );
        let j1: serde_json::Value = serde_json::from_str(&json1).unwrap();
        assert_eq!(j1["galaxies"], 3000, "{name}: the data's total");
        if name == "thick" {
            assert!(j1["redraw_rounds"].as_u64().unwrap() >= 1, "{j1}");
        }
        for np in [2, 3] {
            let dir = t.p(&format!("{name}-np{np}"));
            let man = t.p(&format!("{name}-np{np}.json"));
            let mut a = args(&dir, &extra);
            a.extend(["--per-rank".to_string(), man.to_str().unwrap().to_string()]);
            let json = ok(
                &ranks(np, &a.iter().map(String::as_str).collect::<Vec<_>>()),
                "simulate survey --per-rank",
            );
            assert_eq!(fields(&json1), fields(&json), "{name} on {np}: summary");
            assert!(fields(&json).len() >= 20);
            let m: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&man).unwrap()).unwrap();
            let parts = m["parts"].as_array().unwrap();
            assert_eq!(parts.len(), np);
            assert_eq!(m["rows"], 3000);
            let files: Vec<(PathBuf, u64, u64)> = parts
                .iter()
                .map(|p| {
                    (
                        dir.join(p["catalog"].as_str().unwrap()),
                        p["first_row"].as_u64().unwrap(),
                        p["rows"].as_u64().unwrap(),
                    )
                })
                .collect();
            assert!(files[0].0.ends_with("survey_mock.rank0.csv"));
            // the parts split the catalog: no rank holds it all
            assert!(
                files.iter().all(|f| f.2 < 3000),
                "{name} on {np}: {files:?}"
            );
            parts_concatenate(
                &one.join("survey_mock.csv"),
                &files,
                &format!("{name} on {np}"),
            );
            // the FITS catalog is not written; the directory holds the parts and the manifest
            assert!(one.join("survey_mock.fits").exists());
            let mut left: Vec<String> = std::fs::read_dir(&dir)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            left.sort();
            let mut want: Vec<String> = (0..np)
                .map(|r| format!("survey_mock.rank{r}.csv"))
                .collect();
            want.push("manifest.json".into());
            want.sort();
            assert_eq!(left, want, "{name} on {np}");
            assert!(
                m["not_written"]
                    .as_str()
                    .unwrap()
                    .contains("survey_mock.fits")
            );
        }
    }
    // one rank's part cannot be written: every rank fails, nothing is left
    let dir = t.p("bad");
    let man = t.p("bad.json");
    std::fs::create_dir_all(dir.join("survey_mock.rank1.csv")).unwrap();
    let mut a = args(&dir, &[]);
    a.extend(["--per-rank".to_string(), man.to_str().unwrap().to_string()]);
    fails_everywhere(
        3,
        &a.iter().map(String::as_str).collect::<Vec<_>>(),
        "rank 1 of 3 failed",
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("survey_mock.rank1.csv")],
        "{left:?}"
    );
    assert!(!man.exists());
    // without mpirun --per-rank is refused
    let one = t.p("alone");
    let mut a = args(&one, &[]);
    a.extend(["--per-rank".to_string(), man.to_str().unwrap().to_string()]);
    let o = single(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--per-rank"));
    assert!(!man.exists());
}

/// Every rank of a distributed simulation's `--json` summary holds 28 B per owned seed of
/// its network's input (index and point: the seeds generated by index range, sent to their
/// owners), and the owned seeds are the network's `seeds`: no rank generated or holds the
/// global seed set (replicated, each rank held 24 B per global seed besides its part).
fn seeds_held_per_rank(json: &str, seeds: u64, np: usize, what: &str) {
    let j: serde_json::Value = serde_json::from_str(json).unwrap();
    let per = j["distributed"]["per_rank"].as_array().unwrap();
    assert_eq!(per.len(), np, "{what}");
    let mut owned = 0;
    for r in per {
        let o = r["owned"].as_u64().unwrap();
        assert!(o < seeds, "{what}: a rank owns {o} of {seeds} seeds");
        assert_eq!(r["input_bytes"].as_u64().unwrap(), 28 * o, "{what}: {r}");
        owned += o;
    }
    assert_eq!(owned, seeds, "{what}");
}

#[test]
fn simulations_generate_their_network_seeds_per_rank() {
    let t = Tmp::new("simseeds");
    for np in [2, 3] {
        // simulate 2dfgrs, gathered and per rank
        for per_rank in [false, true] {
            let out = t.p(&format!("2df-{np}-{per_rank}"));
            let m = t.p(&format!("2df-{np}-{per_rank}.json"));
            let mut args = vec![
                "simulate",
                "2dfgrs",
                "--seeds",
                "12000",
                "--galaxies",
                "500",
                "--shells",
                "10",
                "--threads",
                "1",
                "--json",
                "--out",
                out.to_str().unwrap(),
            ];
            if per_rank {
                args.extend(["--per-rank", m.to_str().unwrap()]);
            }
            let what = format!("2dfgrs on {np} ranks, per rank {per_rank}");
            seeds_held_per_rank(&ok(&ranks(np, &args), &what), 12_000, np, &what);
        }
    }
    // simulate survey: the mock's network (its seed count from the cell diameter)
    let (zcat, randoms) = survey_files(&t);
    let out = t.p("survey");
    let args = [
        "simulate",
        "survey",
        "--like",
        &zcat,
        "--format",
        "zcat",
        "--footprint",
        &randoms,
        "--cell-diameter",
        "20",
        "--mask-rows",
        "30",
        "--threads",
        "1",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ];
    let got = ok(&ranks(3, &args), "survey on 3 ranks");
    let j: serde_json::Value = serde_json::from_str(&got).unwrap();
    let seeds = j["seeds"].as_u64().unwrap();
    assert!(seeds > 1000, "{seeds}");
    seeds_held_per_rank(&got, seeds, 3, "survey on 3 ranks");
}

/// `simulate 2dfgrs --lattice` needs every seed (it labels a lattice by its nearest seed):
/// under mpirun rank 0 generates them for it alone, after the distributed network and
/// sampler, and every output is the one-process one.
#[test]
fn simulate_2dfgrs_lattice_runs_distributed() {
    let t = Tmp::new("simlattice");
    same_outputs(
        &t,
        "lattice",
        &[
            "simulate",
            "2dfgrs",
            "--seeds",
            "6000",
            "--galaxies",
            "500",
            "--shells",
            "10",
            "--lattice",
            "64",
            "--threads",
            "1",
        ],
    );
}

/// `simulate allsky --like` read partitioned: each rank parses its byte range of the catalog
/// (a comment and blank lines before the CSV header, which only rank 0's part holds; CRLF
/// lines; a galaxy without a redshift), the statistics of the catalog are reduced over the
/// ranks, and every output is the one-process one at 1, 2 and 3 ranks; the ranks' rows
/// (`like_rows`) add up to the catalog's galaxies with a redshift, none holding them all. A
/// bad line in the last rank's part fails every rank with the one-process `file:line` error
/// and leaves no output.
#[test]
fn simulate_allsky_reads_its_like_catalog_partitioned() {
    let t = Tmp::new("allskylike");
    let mut u = uniform(0x11e_ca7a);
    let mut like = String::from("# an all-sky catalog\n\nra,dec,z\r\n");
    for k in 0..1500 {
        let (ra, s, z) = (360.0 * u(), 2.0 * u() - 1.0, 0.005 + 0.03 * u().cbrt());
        let dec = s.asin().to_degrees();
        if k == 700 {
            like.push_str(&format!("{ra:.5},{dec:.5},\n"));
        } else if k % 3 == 0 {
            like.push_str(&format!("{ra:.5},{dec:.5},{z:.6}\r\n"));
        } else {
            like.push_str(&format!("{ra:.7},{dec:.3},{z:.8}\n"));
        }
    }
    let f = t.p("like.csv");
    std::fs::write(&f, &like).unwrap();
    let args = |f: &Path| -> Vec<String> {
        [
            "simulate",
            "allsky",
            "--seeds",
            "6000",
            "--like",
            f.to_str().unwrap(),
            "--format",
            "csv",
            "--shells",
            "20",
            "--threads",
            "1",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let a = args(&f);
    let a: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
    let one = same_outputs(&t, "like", &a);
    let file = |n: &str| &one.iter().find(|x| x.0 == n).unwrap().1;
    assert_eq!(data_rows(file("allsky_catalog.csv")), 1499);
    for np in [2, 3] {
        let out = t.p(&format!("json-{np}"));
        let mut b = a.clone();
        b.extend(["--json", "--out", out.to_str().unwrap()]);
        let j: serde_json::Value =
            serde_json::from_str(&ok(&ranks(np, &b), "allsky --json")).unwrap();
        let rows: Vec<u64> = j["distributed"]["like_rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .collect();
        assert_eq!(rows.len(), np);
        assert_eq!(rows.iter().sum::<u64>(), 1499, "{rows:?}");
        assert!(rows.iter().all(|&r| r > 0 && r < 1499), "{rows:?}");
    }
    // a bad line in the last part (a latitude beyond 90 deg), after one in no part
    let mut lines: Vec<&str> = like.split_inclusive('\n').collect();
    let at = lines.len() - 40;
    lines[at] = "10.0,95.0,0.01\n";
    let bad = t.p("bad.csv");
    std::fs::write(&bad, lines.concat()).unwrap();
    let out = t.p("bad-out");
    let mut b = args(&bad);
    b.extend(["--out".to_string(), out.display().to_string()]);
    let b: Vec<&str> = b.iter().map(|s| s.as_str()).collect();
    let msg = single_error(&b);
    assert!(
        msg.contains(&format!("bad.csv:{}", at + 1)) && msg.contains("Dec"),
        "{msg}"
    );
    for np in [2, 3] {
        fails_everywhere(np, &b, &msg);
        assert!(!out.exists(), "no output left");
    }
}
