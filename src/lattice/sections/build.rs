//! The labelled lattices of the plane, slice and spherical-shell sections.

use super::*;

/// The face pixels of the plane z = z0 on a `pixels x pixels` grid of the square
/// [lo, lo + side]^2 (spacing side / (pixels - 1)).
#[derive(Debug, Clone)]
pub struct PlaneLattice {
    pub z: f64,
    pub lo: [f64; 2],
    pub spacing: f64,
    pub pixels: usize,
    /// Labels of the points in the plane, index j * pixels + i (x fastest).
    pub labels: Vec<u32>,
    /// Section face pixels: an in-plane 4-neighbour has another label.
    pub face: Vec<bool>,
    /// The paper's face pixels: one of the 6 neighbours (incl. z0 +- spacing) differs.
    pub face_paper: Vec<bool>,
    /// Points (of the three planes) equidistant from two nearest seeds.
    pub ties: u64,
}

impl PlaneLattice {
    /// The point (i, j) of the plane.
    pub fn point(&self, i: usize, j: usize) -> V3 {
        [
            self.lo[0] + i as f64 * self.spacing,
            self.lo[1] + j as f64 * self.spacing,
            self.z,
        ]
    }
}

/// Labels the plane z = z0 on a grid over [lo, lo + side]^2 and the planes z0 +- spacing (for
/// the paper's criterion), and flags the face pixels.
pub fn plane_lattice(
    ns: &NearestSeed,
    z0: f64,
    lo: [f64; 2],
    side: f64,
    pixels: usize,
) -> Result<PlaneLattice> {
    // Same parameter checks as the 3D lattice.
    let lat = crate::lattice::Lattice::new(pixels, [lo[0], lo[1], z0], side)?;
    let p = pixels;
    let d = lat.spacing;
    let mut planes = Vec::with_capacity(3);
    let mut ties = 0;
    for dz in [-1.0, 0.0, 1.0] {
        let z = z0 + dz * d;
        let pts: Vec<V3> = (0..p * p)
            .map(|n| [lo[0] + (n % p) as f64 * d, lo[1] + (n / p) as f64 * d, z])
            .collect();
        let (l, t) = ns.label_points(&pts);
        ties += t;
        planes.push(l);
    }
    let mut face = vec![false; p * p];
    let mut face_paper = vec![false; p * p];
    crate::lattice::face_pixels(p, None, &planes[1], None, &mut face);
    crate::lattice::face_pixels(
        p,
        Some(&planes[0]),
        &planes[1],
        Some(&planes[2]),
        &mut face_paper,
    );
    Ok(PlaneLattice {
        z: z0,
        lo,
        spacing: d,
        pixels: p,
        labels: planes.swap_remove(1),
        face,
        face_paper,
        ties,
    })
}

/// The face pixels of a region (slice, shell) of a 3D lattice: the lattice points inside it,
/// sorted by linear index (k * p + j) * p + i, their labels and face flags.
#[derive(Debug, Clone)]
pub struct RegionLattice {
    pub lattice: crate::lattice::Lattice,
    /// Linear indices of the points inside the region, increasing.
    pub index: Vec<u64>,
    pub labels: Vec<u32>,
    /// The paper's face pixels: one of the 6 lattice neighbours has another label.
    pub face: Vec<bool>,
    /// Points labelled (the region's points and their neighbours).
    pub labelled: u64,
    pub ties: u64,
    /// Index box [lo, hi] (inclusive) of the region's points and their neighbours, and the
    /// position in `index` of each of its points (u32::MAX outside the region), x fastest.
    box_lo: [usize; 3],
    box_hi: [usize; 3],
    pos: Vec<u32>,
}

impl RegionLattice {
    /// Lattice indices (i, j, k) of a linear index.
    pub fn ijk(&self, n: u64) -> [usize; 3] {
        let p = self.lattice.pixels as u64;
        [
            (n % p) as usize,
            ((n / p) % p) as usize,
            (n / (p * p)) as usize,
        ]
    }

    /// Position of the region's point number `m`.
    pub fn point(&self, m: usize) -> V3 {
        let [i, j, k] = self.ijk(self.index[m]);
        self.lattice.point(i, j, k)
    }

    /// Position in the region's list of the lattice point (i, j, k), if it is inside.
    pub fn find(&self, i: usize, j: usize, k: usize) -> Option<usize> {
        let (l, h) = (self.box_lo, self.box_hi);
        if i < l[0] || j < l[1] || k < l[2] || i > h[0] || j > h[1] || k > h[2] {
            return None;
        }
        let (nx, ny) = (h[0] - l[0] + 1, h[1] - l[1] + 1);
        let at = ((k - l[2]) * ny + (j - l[1])) * nx + (i - l[0]);
        let m = self.pos[at];
        (m != u32::MAX).then_some(m as usize)
    }

    /// Number of face pixels.
    pub fn face_pixels(&self) -> u64 {
        self.face.iter().filter(|&&f| f).count() as u64
    }
}

/// The lattice points within the box [lo, hi] that satisfy `inside`, labelled with their 6
/// neighbours (only those points are labelled), with the paper's face-pixel flags. Memory:
/// about 9 bytes per lattice point of the index box (dense maps) and 40 per labelled point.
pub(crate) fn region_lattice(
    ns: &NearestSeed,
    lattice: &crate::lattice::Lattice,
    lo: V3,
    hi: V3,
    inside: &(dyn Fn(V3) -> bool + Sync),
) -> Result<RegionLattice> {
    let p = lattice.pixels;
    let pu = p as u64;
    let empty = || {
        Error::Input("the region holds no lattice point: use more pixels or a larger region".into())
    };
    let ranges: Vec<(usize, usize)> = (0..3)
        .map(|a| lattice.index_range(a, lo[a], hi[a]))
        .collect::<Option<_>>()
        .ok_or_else(empty)?;
    // The dense box: the range widened by one point for the neighbours.
    let bl = [0, 1, 2].map(|a| ranges[a].0.saturating_sub(1));
    let bh = [0, 1, 2].map(|a| (ranges[a].1 + 1).min(p - 1));
    let (nx, ny, nz) = (bh[0] - bl[0] + 1, bh[1] - bl[1] + 1, bh[2] - bl[2] + 1);
    let slot = |i: usize, j: usize, k: usize| ((k - bl[2]) * ny + (j - bl[1])) * nx + (i - bl[0]);
    let ((i0, i1), (j0, j1), (k0, k1)) = (ranges[0], ranges[1], ranges[2]);
    let inside_flags: Vec<bool> = (0..nx * ny * nz)
        .into_par_iter()
        .map(|s| {
            let (i, j, k) = (bl[0] + s % nx, bl[1] + (s / nx) % ny, bl[2] + s / (nx * ny));
            (i0..=i1).contains(&i)
                && (j0..=j1).contains(&j)
                && (k0..=k1).contains(&k)
                && inside(lattice.point(i, j, k))
        })
        .collect();
    // Points needed: inside, or a 6-neighbour of an inside point (all within the box).
    let neighbours = |i: usize, j: usize, k: usize| {
        let mut v = [None; 6];
        if i > 0 {
            v[0] = Some((i - 1, j, k));
        }
        if i + 1 < p {
            v[1] = Some((i + 1, j, k));
        }
        if j > 0 {
            v[2] = Some((i, j - 1, k));
        }
        if j + 1 < p {
            v[3] = Some((i, j + 1, k));
        }
        if k > 0 {
            v[4] = Some((i, j, k - 1));
        }
        if k + 1 < p {
            v[5] = Some((i, j, k + 1));
        }
        v
    };
    let coords = |s: usize| (bl[0] + s % nx, bl[1] + (s / nx) % ny, bl[2] + s / (nx * ny));
    let needed: Vec<usize> = (0..nx * ny * nz)
        .into_par_iter()
        .filter(|&s| {
            let (i, j, k) = coords(s);
            inside_flags[s]
                || neighbours(i, j, k).into_iter().flatten().any(|(a, b, c)| {
                    (i0..=i1).contains(&a)
                        && (j0..=j1).contains(&b)
                        && (k0..=k1).contains(&c)
                        && inside_flags[slot(a, b, c)]
                })
        })
        .collect();
    let pts: Vec<V3> = needed
        .iter()
        .map(|&s| {
            let (i, j, k) = coords(s);
            lattice.point(i, j, k)
        })
        .collect();
    let (got, ties) = ns.label_points(&pts);
    let mut lab = vec![u32::MAX; nx * ny * nz];
    for (&s, &l) in needed.iter().zip(&got) {
        lab[s] = l;
    }
    let inside_slots: Vec<usize> = (0..nx * ny * nz).filter(|&s| inside_flags[s]).collect();
    if inside_slots.is_empty() {
        return Err(empty());
    }
    let mut pos = vec![u32::MAX; nx * ny * nz];
    for (m, &s) in inside_slots.iter().enumerate() {
        pos[s] = m as u32;
    }
    let (labels, face): (Vec<u32>, Vec<bool>) = inside_slots
        .par_iter()
        .map(|&s| {
            let (i, j, k) = coords(s);
            let l = lab[s];
            let f = neighbours(i, j, k)
                .into_iter()
                .flatten()
                .any(|(a, b, c)| lab[slot(a, b, c)] != l);
            (l, f)
        })
        .unzip();
    let index = inside_slots
        .iter()
        .map(|&s| {
            let (i, j, k) = coords(s);
            (k as u64 * pu + j as u64) * pu + i as u64
        })
        .collect();
    Ok(RegionLattice {
        lattice: *lattice,
        index,
        labels,
        face,
        labelled: needed.len() as u64,
        ties,
        box_lo: bl,
        box_hi: bh,
        pos,
    })
}

/// The lattice points of a slice (within the lattice cube), labelled.
pub fn slice_lattice(
    ns: &NearestSeed,
    lattice: &crate::lattice::Lattice,
    s: &Slice,
) -> Result<RegionLattice> {
    s.validate()?;
    let h = s.r_max * (0.5 * s.alpha).sin();
    let lo = [
        s.observer[0] - s.r_max,
        s.observer[1] - s.r_max,
        s.observer[2] - h,
    ];
    let hi = [
        s.observer[0] + s.r_max,
        s.observer[1] + s.r_max,
        s.observer[2] + h,
    ];
    region_lattice(ns, lattice, lo, hi, &|x| s.contains(x))
}

/// The lattice points of the spherical shell |r - R| <= spacing/2 about `observer`, labelled.
pub fn shell_lattice(
    ns: &NearestSeed,
    lattice: &crate::lattice::Lattice,
    observer: V3,
    r: f64,
) -> Result<RegionLattice> {
    let half = 0.5 * lattice.spacing;
    let lo = observer.map(|x| x - r - half);
    let hi = observer.map(|x| x + r + half);
    region_lattice(ns, lattice, lo, hi, &|x| in_shell(x, observer, r, half))
}
