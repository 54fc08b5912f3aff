//! The compact binary label file of `voronet lattice` (layout in docs/lattice.md): a 64-byte
//! header, then per z-plane the labels (u32 LE, x fastest) and the face-pixel bitmap, then the
//! per-cell point and face-pixel counts. Planes are fixed-size, so plane k is read by seeking.

use super::{Lattice, LatticeRun, PlaneView};
use crate::error::{Error, Result};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// File signature (first 8 bytes) and trailer signature (last 8 bytes).
pub const MAGIC: &[u8; 8] = b"VORONETL";
pub const END_MAGIC: &[u8; 8] = b"VORONETE";
pub const VERSION: u32 = 1;
pub const HEADER_BYTES: u64 = 64;

/// Bytes of one plane record: labels then the bitmap.
pub(crate) fn plane_bytes(pixels: usize) -> u64 {
    let n = (pixels * pixels) as u64;
    4 * n + n.div_ceil(8)
}

/// Streams a label file: header at creation, planes in order, totals at the end.
pub struct LabelWriter<'w> {
    w: &'w mut dyn Write,
    pixels: usize,
    seeds: usize,
    next: usize,
    buf: Vec<u8>,
}

impl<'w> LabelWriter<'w> {
    /// Writes the header for `lattice` labelled by `seeds` seeds.
    pub fn new(w: &'w mut dyn Write, lattice: &Lattice, seeds: usize) -> std::io::Result<Self> {
        let mut h = Vec::with_capacity(HEADER_BYTES as usize);
        h.extend_from_slice(MAGIC);
        h.extend_from_slice(&VERSION.to_le_bytes());
        h.extend_from_slice(&(lattice.pixels as u32).to_le_bytes());
        h.extend_from_slice(&(seeds as u32).to_le_bytes());
        h.extend_from_slice(&1u32.to_le_bytes()); // flags: bit 0 = face bitmaps present
        for c in 0..3 {
            h.extend_from_slice(&lattice.lo[c].to_le_bytes());
        }
        h.extend_from_slice(&lattice.spacing.to_le_bytes());
        h.extend_from_slice(&0u64.to_le_bytes());
        w.write_all(&h)?;
        Ok(LabelWriter {
            w,
            pixels: lattice.pixels,
            seeds,
            next: 0,
            buf: Vec::new(),
        })
    }

    /// Appends the next plane (planes must come in order k = 0, 1, ...).
    pub fn plane(&mut self, v: &PlaneView) -> std::io::Result<()> {
        if v.k != self.next || v.labels.len() != self.pixels * self.pixels {
            return Err(std::io::Error::other(format!(
                "label file: plane {} given, plane {} expected",
                v.k, self.next
            )));
        }
        self.buf.clear();
        for &l in v.labels {
            self.buf.extend_from_slice(&l.to_le_bytes());
        }
        let mut bits = vec![0u8; v.face.len().div_ceil(8)];
        for (i, &f) in v.face.iter().enumerate() {
            bits[i / 8] |= (f as u8) << (i % 8);
        }
        self.buf.extend_from_slice(&bits);
        self.w.write_all(&self.buf)?;
        self.next += 1;
        Ok(())
    }

    /// Writes the per-cell totals and the trailer.
    pub fn finish(self, run: &LatticeRun) -> std::io::Result<()> {
        if self.next != self.pixels || run.counts.len() != self.seeds {
            return Err(std::io::Error::other(format!(
                "label file: {} of {} planes written",
                self.next, self.pixels
            )));
        }
        let mut t = Vec::with_capacity(16 * self.seeds + 24);
        for &c in run.counts.iter().chain(&run.face_counts) {
            t.extend_from_slice(&c.to_le_bytes());
        }
        t.extend_from_slice(&run.ties.to_le_bytes());
        t.extend_from_slice(&run.face_pixels.to_le_bytes());
        t.extend_from_slice(END_MAGIC);
        self.w.write_all(&t)
    }
}

/// A label file opened for reading.
#[derive(Debug)]
pub struct LabelFile {
    pub path: PathBuf,
    pub lattice: Lattice,
    pub seeds: usize,
    file: std::fs::File,
}

fn bad(path: &Path, what: impl Into<String>) -> Error {
    Error::Input(format!(
        "{}: not a voronet label file: {}",
        path.display(),
        what.into()
    ))
}

impl LabelFile {
    /// Opens and checks a label file (signature, version, size).
    pub fn open(path: &Path) -> Result<LabelFile> {
        let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let mut h = [0u8; HEADER_BYTES as usize];
        file.read_exact(&mut h)
            .map_err(|_| bad(path, "shorter than the header"))?;
        if &h[0..8] != MAGIC {
            return Err(bad(path, "wrong signature"));
        }
        let u = |o: usize| u32::from_le_bytes([h[o], h[o + 1], h[o + 2], h[o + 3]]);
        let f = |o: usize| f64::from_le_bytes(h[o..o + 8].try_into().unwrap_or([0; 8]));
        if u(8) != VERSION {
            return Err(bad(path, format!("version {} (expected {VERSION})", u(8))));
        }
        let pixels = u(12) as usize;
        let seeds = u(16) as usize;
        let lattice = Lattice {
            pixels,
            lo: [f(24), f(32), f(40)],
            spacing: f(48),
        };
        let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
        let expect = HEADER_BYTES + pixels as u64 * plane_bytes(pixels) + 16 * seeds as u64 + 24;
        if pixels < 2 || len != expect {
            return Err(bad(
                path,
                format!("{len} bytes, expected {expect} for pixels = {pixels}, seeds = {seeds}"),
            ));
        }
        Ok(LabelFile {
            path: path.to_path_buf(),
            lattice,
            seeds,
            file,
        })
    }

    /// Labels and face flags of z-plane `k`.
    pub fn plane(&mut self, k: usize) -> Result<(Vec<u32>, Vec<bool>)> {
        let p = self.lattice.pixels;
        if k >= p {
            return Err(Error::param("plane", k, format!("must be below {p}")));
        }
        let mut buf = vec![0u8; plane_bytes(p) as usize];
        self.file
            .seek(SeekFrom::Start(HEADER_BYTES + k as u64 * plane_bytes(p)))
            .and_then(|_| self.file.read_exact(&mut buf))
            .map_err(|e| Error::io(&self.path, e))?;
        let n = p * p;
        let labels = buf[..4 * n]
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        let bits = &buf[4 * n..];
        let face = (0..n).map(|i| bits[i / 8] >> (i % 8) & 1 == 1).collect();
        Ok((labels, face))
    }

    /// Per-cell point counts, face-pixel counts, ties and face pixels from the trailer.
    pub fn totals(&mut self) -> Result<(Vec<u64>, Vec<u64>, u64, u64)> {
        let p = self.lattice.pixels;
        let n = self.seeds;
        let mut buf = vec![0u8; 16 * n + 24];
        self.file
            .seek(SeekFrom::Start(HEADER_BYTES + p as u64 * plane_bytes(p)))
            .and_then(|_| self.file.read_exact(&mut buf))
            .map_err(|e| Error::io(&self.path, e))?;
        if &buf[16 * n + 16..] != END_MAGIC {
            return Err(bad(&self.path, "missing trailer signature"));
        }
        let words: Vec<u64> = buf[..16 * n + 16]
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect();
        Ok((
            words[..n].to_vec(),
            words[n..2 * n].to_vec(),
            words[2 * n],
            words[2 * n + 1],
        ))
    }
}
