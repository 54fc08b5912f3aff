//! Nearest-seed labelling with a kd-tree (kiddo), the paper's definition of the lattice cells:
//! L_kmn belongs to V_i when |x_kmn - x_i| <= |x_kmn - x_j| for all j.

use super::{Labeller, Lattice, cmp_dist2, dist2};
use crate::error::{Error, Result};
use crate::geometry::U;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::cmp::Ordering;
use std::num::NonZero;

const TWO: NonZero<usize> = NonZero::new(2).unwrap();

/// Result of one nearest-seed query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Nearest {
    /// The nearest seed (the lowest index among exactly equidistant nearest seeds).
    pub id: u32,
    /// How many other seeds are exactly as near (0 for an ordinary point).
    pub ties: u32,
}

/// A kd-tree over the seeds answering exact nearest-seed queries.
pub struct NearestSeed<'a> {
    seeds: &'a [[f64; 3]],
    tree: ImmutableKdTree<f64, 3>,
    lattice: Lattice,
}

impl<'a> NearestSeed<'a> {
    /// Builds the tree over `seeds` (at least one) for labelling `lattice`.
    pub fn new(seeds: &'a [[f64; 3]], lattice: Lattice) -> Result<Self> {
        if seeds.is_empty() {
            return Err(Error::Input("no seeds: at least one is needed".into()));
        }
        if seeds.len() >= u32::MAX as usize {
            return Err(Error::Input(format!(
                "{} seeds exceed the u32 label range",
                seeds.len()
            )));
        }
        let tree = ImmutableKdTree::new_from_slice(seeds)
            .map_err(|e| Error::Internal(format!("building the kd-tree of seeds: {e:?}")))?;
        Ok(NearestSeed {
            seeds,
            tree,
            lattice,
        })
    }

    /// The exact nearest seed of any point `x`. The two nearest by the tree are checked with
    /// the exact comparison; if they may tie, every seed within the rounding margin is compared
    /// exactly and the lowest index among the nearest wins.
    pub fn label(&self, x: &[f64; 3]) -> Nearest {
        let s = self.seeds;
        if s.len() == 1 {
            return Nearest { id: 0, ties: 0 };
        }
        let two = self
            .tree
            .query(x)
            .nearest_n::<SquaredEuclidean<f64>>(TWO)
            .execute();
        let (a, b) = (two[0].item, two[1].item);
        let (da, db) = (dist2(x, &s[a as usize]), dist2(x, &s[b as usize]));
        // Certainly distinct and correctly ordered: the common case.
        if (db - da) > 8.0 * U * (da + db) {
            return Nearest { id: a, ties: 0 };
        }
        // Possibly tied: all seeds within the margin, decided exactly.
        let r = da.max(db) * (1.0 + 64.0 * U);
        let near = self
            .tree
            .query(x)
            .within::<SquaredEuclidean<f64>>(r)
            .unsorted()
            .execute();
        let mut best = a;
        let mut dbest = da;
        for c in near.iter().map(|n| n.item) {
            let dc = dist2(x, &s[c as usize]);
            match cmp_dist2(x, &s[c as usize], dc, &s[best as usize], dbest) {
                Ordering::Less => {
                    best = c;
                    dbest = dc;
                }
                Ordering::Equal if c < best => {
                    best = c;
                    dbest = dc;
                }
                _ => {}
            }
        }
        let ties = near
            .iter()
            .filter(|n| n.item != best)
            .filter(|n| {
                let c = n.item as usize;
                cmp_dist2(x, &s[c], dist2(x, &s[c]), &s[best as usize], dbest) == Ordering::Equal
            })
            .count() as u32;
        Nearest { id: best, ties }
    }

    /// Labels arbitrary points (e.g. the lattice points of a slice or a sphere); returns the
    /// labels and the number of tied points.
    pub fn label_points(&self, points: &[[f64; 3]]) -> (Vec<u32>, u64) {
        use rayon::prelude::*;
        let r: Vec<Nearest> = points.par_iter().map(|x| self.label(x)).collect();
        let ties = r.iter().filter(|n| n.ties > 0).count() as u64;
        (r.into_iter().map(|n| n.id).collect(), ties)
    }
}

impl Labeller for NearestSeed<'_> {
    fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    fn label_plane(&self, k: usize, out: &mut [u32]) -> u64 {
        let l = &self.lattice;
        let p = l.pixels;
        let mut ties = 0;
        for j in 0..p {
            for i in 0..p {
                let n = self.label(&l.point(i, j, k));
                ties += (n.ties > 0) as u64;
                out[j * p + i] = n.id;
            }
        }
        ties
    }
}

/// The naive nearest-seed scan (every seed tried, exact tie rule): the yardstick for the tree.
pub fn naive_nearest(seeds: &[[f64; 3]], x: &[f64; 3]) -> Nearest {
    let mut best = 0u32;
    let mut dbest = dist2(x, &seeds[0]);
    let mut ties = 0;
    for (c, p) in seeds.iter().enumerate().skip(1) {
        let dc = dist2(x, p);
        match cmp_dist2(x, p, dc, &seeds[best as usize], dbest) {
            Ordering::Less => {
                best = c as u32;
                dbest = dc;
                ties = 0;
            }
            Ordering::Equal => ties += 1,
            Ordering::Greater => {}
        }
    }
    Nearest { id: best, ties }
}
