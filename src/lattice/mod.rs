//! The paper's lattice ("pixel") method (section "The adopted algorithm"; SPEC section 2):
//! `pixels^3` points over the analysis cube, each labelled by its nearest seed; a cell's lattice
//! volume is its point count times spacing^3; a point is a face pixel when one of its 6
//! neighbours carries another label.
//!
//! Two labellers implement [`Labeller`]: [`NearestSeed`] (a kd-tree nearest-seed search, the
//! paper's definition) and [`Rasteriser`] (the exact cells scanned row by row, much faster).
//! Both give identical labels: equidistant points are decided by an exact comparison of squared
//! distances and go to the lowest seed index; they are counted and reported as ties.
//! [`stream`] runs a labeller plane by plane in bounded memory. See docs/lattice.md.

pub mod crosscheck;
pub mod format;
mod nearest;
mod raster;
pub mod sections;

pub use nearest::{Nearest, NearestSeed, naive_nearest};
pub use raster::{RasterStats, Rasteriser};

use crate::error::{Error, Result};
use crate::geometry::{U, exact_cmp_dist2};
use crate::tessellate::Domain;
use rayon::prelude::*;
use std::cmp::Ordering;

/// The label of a point not (yet) assigned to any seed.
pub const UNLABELLED: u32 = u32::MAX;

/// A cubic lattice of `pixels^3` points `lo + (i, j, k) * spacing`, i, j, k in 0..pixels.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Lattice {
    pub pixels: usize,
    pub lo: [f64; 3],
    pub spacing: f64,
}

impl Lattice {
    /// The paper's lattice over a cube of side `side` from `lo`: spacing = side / (pixels - 1).
    pub fn new(pixels: usize, lo: [f64; 3], side: f64) -> Result<Lattice> {
        if pixels < 2 {
            return Err(Error::param(
                "pixels",
                pixels,
                "must be at least 2 (spacing = side/(pixels-1))",
            ));
        }
        if pixels > 65_536 {
            return Err(Error::param("pixels", pixels, "must be at most 65536"));
        }
        if !(side.is_finite() && side > 0.0) || lo.iter().any(|x| !x.is_finite()) {
            return Err(Error::param(
                "side",
                side,
                "the lattice cube needs a positive finite side and a finite corner",
            ));
        }
        Ok(Lattice {
            pixels,
            lo,
            spacing: side / (pixels - 1) as f64,
        })
    }

    /// The lattice over a cubic analysis box.
    pub fn over(analysis: &Domain, pixels: usize) -> Result<Lattice> {
        let s = analysis.side();
        if s[0] != s[1] || s[0] != s[2] {
            return Err(Error::param(
                "box",
                format!("{s:?}"),
                "the lattice method needs a cubic analysis box",
            ));
        }
        Lattice::new(pixels, analysis.lo, s[0])
    }

    /// Coordinate of index `i` on `axis` (the one formula both labellers use).
    #[inline]
    pub fn coord(&self, axis: usize, i: usize) -> f64 {
        self.lo[axis] + i as f64 * self.spacing
    }

    /// Position of lattice point (i, j, k).
    #[inline]
    pub fn point(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        [self.coord(0, i), self.coord(1, j), self.coord(2, k)]
    }

    /// Upper corner of the lattice cube (the last point).
    pub fn hi(&self) -> [f64; 3] {
        let p = self.pixels - 1;
        [self.coord(0, p), self.coord(1, p), self.coord(2, p)]
    }

    /// Number of points, pixels^3.
    pub fn len(&self) -> u64 {
        (self.pixels as u64).pow(3)
    }

    /// Never empty (pixels >= 2); present for API symmetry with `len`.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Points per z-plane, pixels^2 (x fastest, then y).
    pub fn plane_len(&self) -> usize {
        self.pixels * self.pixels
    }

    /// Volume represented by one point, spacing^3.
    pub fn voxel_volume(&self) -> f64 {
        self.spacing.powi(3)
    }

    /// The middle z-plane, k = floor((pixels - 1) / 2) (the paper's k = pixels/2, 1-based).
    pub fn middle(&self) -> usize {
        (self.pixels - 1) / 2
    }

    /// Indices on `axis` whose coordinate lies in [a, b], widened by 1e-7 spacing for rounding
    /// (clamped to the lattice); `None` when the range holds no lattice index.
    pub fn index_range(&self, axis: usize, a: f64, b: f64) -> Option<(usize, usize)> {
        const TOL: f64 = 1e-7;
        let t0 = ((a - self.lo[axis]) / self.spacing - TOL).ceil();
        let t1 = ((b - self.lo[axis]) / self.spacing + TOL).floor();
        let last = (self.pixels - 1) as f64;
        let (t0, t1) = (t0.max(0.0), t1.min(last));
        if t0.is_nan() || t1.is_nan() || t0 > t1 {
            return None;
        }
        Some((t0 as usize, t1 as usize))
    }

    /// Checks that the lattice cube lies inside the seeded box (walled: the labels of the
    /// lattice are then those of the exact cells, whose walls never cut a lattice point).
    pub fn check_inside(&self, seeded: &Domain) -> Result<()> {
        if seeded.periodic {
            return Err(Error::param(
                "periodic",
                true,
                "the lattice method uses the paper's walled seeded cube (amplify >= 1)",
            ));
        }
        let hi = self.hi();
        for (c, &h) in hi.iter().enumerate() {
            if self.lo[c] < seeded.lo[c] || h > seeded.hi[c] {
                return Err(Error::param(
                    "lattice",
                    format!("[{}, {h}] on axis {c}", self.lo[c]),
                    format!(
                        "must lie inside the seeded box [{}, {}]",
                        seeded.lo[c], seeded.hi[c]
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Squared distance in floating point (fixed evaluation order).
#[inline]
pub(crate) fn dist2(x: &[f64; 3], a: &[f64; 3]) -> f64 {
    let d = [x[0] - a[0], x[1] - a[1], x[2] - a[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// Exact comparison of |x - a|^2 with |x - b|^2 given their float values `da`, `db`: the float
/// result is used when |da - db| > 8u (da + db) (each value is within 6u of exact: 3
/// subtractions, 3 squares, 2 additions of non-negative terms), otherwise exact arithmetic.
#[inline]
pub(crate) fn cmp_dist2(x: &[f64; 3], a: &[f64; 3], da: f64, b: &[f64; 3], db: f64) -> Ordering {
    if (da - db).abs() > 8.0 * U * (da + db) {
        da.total_cmp(&db)
    } else {
        exact_cmp_dist2(*x, *a, *b)
    }
}

/// A way of labelling whole z-planes of a lattice by nearest seed.
pub trait Labeller: Sync {
    /// The lattice being labelled.
    fn lattice(&self) -> &Lattice;
    /// Labels z-plane `k` into `out` (`pixels^2` entries, x fastest); returns the number of
    /// points equidistant (exactly) from two or more nearest seeds.
    fn label_plane(&self, k: usize, out: &mut [u32]) -> u64;
}

/// Face pixels of one z-plane: a point is a face pixel when one of its 6 lattice neighbours
/// (x, y in this plane; `below`/`above` planes k-1, k+1, absent at the lattice's ends) has
/// another label.
pub fn face_pixels(
    pixels: usize,
    below: Option<&[u32]>,
    here: &[u32],
    above: Option<&[u32]>,
    out: &mut [bool],
) {
    let p = pixels;
    for j in 0..p {
        for i in 0..p {
            let at = j * p + i;
            let l = here[at];
            let mut f = (i > 0 && here[at - 1] != l)
                || (i + 1 < p && here[at + 1] != l)
                || (j > 0 && here[at - p] != l)
                || (j + 1 < p && here[at + p] != l);
            if let Some(b) = below {
                f |= b[at] != l;
            }
            if let Some(a) = above {
                f |= a[at] != l;
            }
            out[at] = f;
        }
    }
}

/// One z-plane handed to a [`stream`] sink: labels and face-pixel flags (x fastest).
pub struct PlaneView<'a> {
    pub k: usize,
    pub labels: &'a [u32],
    pub face: &'a [bool],
}

/// Totals of a lattice run: per-cell point and face-pixel counts, ties.
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeRun {
    pub lattice: Lattice,
    /// Lattice points per seed (the cell's lattice volume is `counts[i] * spacing^3`).
    pub counts: Vec<u64>,
    /// Face pixels per seed.
    pub face_counts: Vec<u64>,
    /// Points equidistant from two or more nearest seeds (labelled with the lowest index).
    pub ties: u64,
    pub face_pixels: u64,
}

impl LatticeRun {
    /// Lattice volume of cell `i`: count * spacing^3.
    pub fn volume(&self, i: usize) -> f64 {
        self.counts[i] as f64 * self.lattice.voxel_volume()
    }

    /// All lattice volumes.
    pub fn volumes(&self) -> Vec<f64> {
        (0..self.counts.len()).map(|i| self.volume(i)).collect()
    }
}

/// z-planes labelled together (in parallel, one plane per task): bounds memory to
/// `(SLAB + 2) * pixels^2 * 4` bytes of labels.
pub const SLAB: usize = 16;

/// Runs `labeller` over the whole lattice plane by plane, in bounded memory, handing every
/// plane (in order k = 0, 1, ...) with its face pixels to `sink`, and counting points and face
/// pixels per seed. `n_seeds` sizes the per-cell tables; `progress` gets planes done.
///
/// ```
/// use voronet::Domain;
/// use voronet::lattice::{Lattice, NearestSeed, Rasteriser, stream};
/// // Two seeds whose bisector is the plane x = 1/2; on a 10^3 lattice of spacing 1/9 no point
/// // lies on it, so each cell gets the 5 planes x = 0..4/9 (resp. 5/9..1): 500 points, and the
/// // face pixels are the two planes next to the bisector, 100 per cell. Both labellers agree.
/// let seeds = [[0.25, 0.5, 0.5], [0.75, 0.5, 0.5]];
/// let domain = Domain::cube(1.0, false)?;
/// let lattice = Lattice::over(&domain, 10)?;
/// let nearest = NearestSeed::new(&seeds, lattice)?;
/// let raster = Rasteriser::new(&domain, &seeds, lattice, &nearest)?;
/// for run in [stream(&nearest, 2, None, |_| Ok(()))?, stream(&raster, 2, None, |_| Ok(()))?] {
///     assert_eq!(run.counts, [500, 500]);
///     assert_eq!(run.face_counts, [100, 100]);
///     assert_eq!(run.ties, 0);
///     assert!((run.volume(0) - 500.0 / 729.0).abs() < 1e-15); // 500 spacing^3
/// }
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn stream<L: Labeller + ?Sized>(
    labeller: &L,
    n_seeds: usize,
    progress: Option<&(dyn Fn(usize) + Sync)>,
    mut sink: impl FnMut(&PlaneView) -> Result<()>,
) -> Result<LatticeRun> {
    let lat = *labeller.lattice();
    let p = lat.pixels;
    let plane = lat.plane_len();
    let mut run = LatticeRun {
        lattice: lat,
        counts: vec![0; n_seeds],
        face_counts: vec![0; n_seeds],
        ties: 0,
        face_pixels: 0,
    };
    // window[0] is plane `first`; planes are labelled SLAB at a time.
    let mut window: std::collections::VecDeque<Vec<u32>> = std::collections::VecDeque::new();
    let mut first = 0usize;
    let mut next = 0usize;
    let mut emit = 0usize;
    let mut face = vec![false; plane];
    let mut spare: Vec<Vec<u32>> = Vec::new();
    while emit < p {
        if next < p && next <= emit + 1 {
            let n = SLAB.min(p - next);
            let mut bufs: Vec<Vec<u32>> = (0..n)
                .map(|_| spare.pop().unwrap_or_else(|| vec![UNLABELLED; plane]))
                .collect();
            let ties: u64 = bufs
                .par_iter_mut()
                .enumerate()
                .map(|(d, b)| labeller.label_plane(next + d, b))
                .sum();
            run.ties += ties;
            window.extend(bufs);
            next += n;
            continue;
        }
        let here = &window[emit - first];
        for &l in here.iter() {
            if l == UNLABELLED || l as usize >= n_seeds {
                return Err(Error::Internal(format!(
                    "lattice plane {emit}: label {l} is not a seed index below {n_seeds}"
                )));
            }
        }
        let below = (emit > 0).then(|| window[emit - 1 - first].as_slice());
        let above = (emit + 1 < p).then(|| window[emit + 1 - first].as_slice());
        face_pixels(p, below, here, above, &mut face);
        for (&l, &f) in here.iter().zip(&face) {
            run.counts[l as usize] += 1;
            if f {
                run.face_counts[l as usize] += 1;
                run.face_pixels += 1;
            }
        }
        sink(&PlaneView {
            k: emit,
            labels: here,
            face: &face,
        })?;
        emit += 1;
        if let Some(cb) = progress {
            cb(emit);
        }
        while first + 1 < emit {
            if let Some(b) = window.pop_front() {
                spare.push(b);
            }
            first += 1;
        }
    }
    Ok(run)
}

/// Labels the whole lattice into one array (index `(k * pixels + j) * pixels + i`), for small
/// lattices; returns labels and ties.
pub fn label_all<L: Labeller + ?Sized>(labeller: &L) -> (Vec<u32>, u64) {
    let lat = labeller.lattice();
    let plane = lat.plane_len();
    let mut labels = vec![UNLABELLED; plane * lat.pixels];
    let ties = labels
        .par_chunks_mut(plane)
        .enumerate()
        .map(|(k, b)| labeller.label_plane(k, b))
        .sum();
    (labels, ties)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_geometry() {
        let l = Lattice::new(5, [-2.0; 3], 4.0).unwrap();
        assert_eq!(l.spacing, 1.0);
        assert_eq!(l.point(4, 0, 2), [2.0, -2.0, 0.0]);
        assert_eq!(l.middle(), 2);
        assert_eq!(l.index_range(0, -0.5, 0.5), Some((2, 2)));
        assert_eq!(l.index_range(0, -1.0, 1.0), Some((1, 3)));
        assert_eq!(l.index_range(0, 0.2, 0.8), None);
        assert_eq!(l.index_range(0, 3.5, 9.0), None);
        assert!(Lattice::new(1, [0.0; 3], 1.0).is_err());
    }

    #[test]
    fn face_pixels_of_two_halves() {
        // 3x3 plane split at x: labels 0 | 0 | 1 -> columns 1 and 2 are face pixels.
        let here = [0, 0, 1, 0, 0, 1, 0, 0, 1];
        let mut out = [false; 9];
        face_pixels(3, None, &here, None, &mut out);
        assert_eq!(
            out,
            [false, true, true, false, true, true, false, true, true]
        );
    }
}
