//! Domain decomposition: recursive bisection of the points by count. Each node splits its
//! points on the longest axis of their bounding box at the point of rank `n k / K` in the
//! order (coordinate, global index), `k` of the node's `K` ranks going below; a point belongs
//! below when its coordinate is strictly less than the split value. The tree depends only on
//! the points and the number of ranks (every rank computes the same one), and it assigns any
//! point of space (data or randoms) to exactly one rank. Ties (lattices) may leave parts
//! unequal; an empty part is allowed.

/// The bisection tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    nodes: Vec<Node>,
}

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Leaf(usize),
    Split {
        axis: usize,
        value: f64,
        low: usize,
        high: usize,
    },
}

impl Tree {
    /// Splits `points` among `ranks` parts.
    pub fn build(points: &[[f64; 3]], ranks: usize) -> Tree {
        let mut t = Tree { nodes: Vec::new() };
        let mut ids: Vec<u32> = (0..points.len() as u32).collect();
        t.node(points, &mut ids, 0, ranks.max(1));
        t
    }

    fn node(&mut self, pts: &[[f64; 3]], ids: &mut [u32], r0: usize, k: usize) -> usize {
        let me = self.nodes.len();
        self.nodes.push(Node::Leaf(r0));
        if k == 1 || ids.is_empty() {
            return me;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &i in ids.iter() {
            for c in 0..3 {
                lo[c] = total_min(lo[c], pts[i as usize][c]);
                hi[c] = total_max(hi[c], pts[i as usize][c]);
            }
        }
        let axis = longest(&lo, &hi);
        let kl = k / 2;
        let m = (ids.len() * kl / k).min(ids.len() - 1);
        let key = |i: &u32| (pts[*i as usize][axis], *i);
        ids.select_nth_unstable_by(m, |a, b| {
            let (x, y) = (key(a), key(b));
            x.0.total_cmp(&y.0).then(x.1.cmp(&y.1))
        });
        let value = pts[ids[m] as usize][axis];
        // points strictly below the split value go low (ties all go high)
        let mut below: Vec<u32> = ids
            .iter()
            .copied()
            .filter(|&i| pts[i as usize][axis] < value)
            .collect();
        let mut above: Vec<u32> = ids
            .iter()
            .copied()
            .filter(|&i| pts[i as usize][axis] >= value)
            .collect();
        let low = self.node(pts, &mut below, r0, kl);
        let high = self.node(pts, &mut above, r0 + kl, k - kl);
        self.nodes[me] = Node::Split {
            axis,
            value,
            low,
            high,
        };
        me
    }

    /// The tree [`Tree::build`] makes of every rank's points, built from distributed data:
    /// this rank passes its points `pts` and their global indices `ids` (every point of the
    /// set on exactly one rank, indices below 2^32). Level by level, the counts and bounding
    /// boxes of the level's nodes are reduced over the ranks (integer sums and maxima of the
    /// coordinates' total-order keys), and each node's split point, the point of rank m in
    /// the order (coordinate, global index), is selected exactly by a radix search on that
    /// 96-bit key: 12 rounds of 256-bucket histograms summed over the ranks. Deterministic,
    /// the same tree as `Tree::build` of the whole set, on every rank. Collective.
    pub fn build_distributed(
        comm: &super::Comm,
        pts: &[[f64; 3]],
        ids: &[u64],
        ranks: usize,
    ) -> crate::error::Result<Tree> {
        use crate::error::Error;
        let bad = ids.iter().any(|&i| i > u32::MAX as u64) || ids.len() != pts.len();
        let mut flag = [bad as u64];
        comm.max_u64(&mut flag)?;
        if flag[0] != 0 {
            return Err(Error::Internal(
                "a distributed bisection over more than 2^32 points or unmatched ids".into(),
            ));
        }
        struct Pending {
            slot: usize,
            r0: usize,
            k: usize,
            members: Vec<u32>,
        }
        // nodes in breadth-first order; renumbered depth-first (as `build`) at the end
        let mut nodes = vec![Node::Leaf(0)];
        let mut level = vec![Pending {
            slot: 0,
            r0: 0,
            k: ranks.max(1),
            members: (0..pts.len() as u32).collect(),
        }];
        while !level.is_empty() {
            let mut cnt: Vec<u64> = level.iter().map(|n| n.members.len() as u64).collect();
            // per node: max of key(hi[c]) and of !key(lo[c]) (0 is neutral: no point)
            let mut bx = vec![0u64; 6 * level.len()];
            for (j, n) in level.iter().enumerate() {
                for &i in &n.members {
                    for c in 0..3 {
                        let u = ordered(pts[i as usize][c]);
                        bx[6 * j + c] = bx[6 * j + c].max(u);
                        bx[6 * j + 3 + c] = bx[6 * j + 3 + c].max(!u);
                    }
                }
            }
            comm.sum_u64(&mut cnt)?;
            comm.max_u64(&mut bx)?;
            // the splitting nodes: (level index, axis, rank m of the split point)
            let mut splits = Vec::new();
            for (j, n) in level.iter().enumerate() {
                nodes[n.slot] = Node::Leaf(n.r0);
                if n.k == 1 || cnt[j] == 0 {
                    continue;
                }
                let hi = [0, 1, 2].map(|c| unordered(bx[6 * j + c]));
                let lo = [0, 1, 2].map(|c| unordered(!bx[6 * j + 3 + c]));
                let axis = longest(&lo, &hi);
                let n_all = cnt[j] as u128;
                let m = (n_all * (n.k / 2) as u128 / n.k as u128).min(n_all - 1) as u64;
                splits.push((j, axis, m));
            }
            let key = |i: u32, axis: usize| -> u128 {
                ((ordered(pts[i as usize][axis]) as u128) << 32) | ids[i as usize] as u128
            };
            let mut prefix = vec![0u128; splits.len()];
            let mut want: Vec<u64> = splits.iter().map(|s| s.2).collect();
            let mut cand: Vec<Vec<u32>> =
                splits.iter().map(|s| level[s.0].members.clone()).collect();
            for round in 0..12 {
                let shift = 96 - 8 * (round + 1);
                let mut hist = vec![0u64; 256 * splits.len()];
                for (s, &(_, axis, _)) in splits.iter().enumerate() {
                    for &i in &cand[s] {
                        hist[256 * s + ((key(i, axis) >> shift) & 255) as usize] += 1;
                    }
                }
                comm.sum_u64(&mut hist)?;
                for (s, &(_, axis, _)) in splits.iter().enumerate() {
                    let h = &hist[256 * s..256 * (s + 1)];
                    let mut b = 0usize;
                    while b < 255 && want[s] >= h[b] {
                        want[s] -= h[b];
                        b += 1;
                    }
                    prefix[s] |= (b as u128) << shift;
                    cand[s].retain(|&i| ((key(i, axis) >> shift) & 255) as usize == b);
                }
            }
            let mut next = Vec::new();
            for (s, &(j, axis, _)) in splits.iter().enumerate() {
                let value = unordered((prefix[s] >> 32) as u64);
                let n = &level[j];
                let (below, above): (Vec<u32>, Vec<u32>) = n
                    .members
                    .iter()
                    .partition(|&&i| pts[i as usize][axis] < value);
                let kl = n.k / 2;
                let (low, high) = (nodes.len(), nodes.len() + 1);
                nodes.push(Node::Leaf(n.r0));
                nodes.push(Node::Leaf(n.r0 + kl));
                nodes[n.slot] = Node::Split {
                    axis,
                    value,
                    low,
                    high,
                };
                next.push(Pending {
                    slot: low,
                    r0: n.r0,
                    k: kl,
                    members: below,
                });
                next.push(Pending {
                    slot: high,
                    r0: n.r0 + kl,
                    k: n.k - kl,
                    members: above,
                });
            }
            level = next;
        }
        // depth-first numbering, as `build` numbers its nodes
        fn dfs(from: &[Node], at: usize, out: &mut Vec<Node>) -> usize {
            let me = out.len();
            out.push(from[at].clone());
            if let Node::Split {
                axis,
                value,
                low,
                high,
            } = from[at]
            {
                let low = dfs(from, low, out);
                let high = dfs(from, high, out);
                out[me] = Node::Split {
                    axis,
                    value,
                    low,
                    high,
                };
            }
            me
        }
        let mut out = Vec::with_capacity(nodes.len());
        dfs(&nodes, 0, &mut out);
        Ok(Tree { nodes: out })
    }

    /// The rank owning point `p` (any point of space; NaN coordinates go high).
    pub fn rank_of(&self, p: &[f64; 3]) -> usize {
        let mut at = 0;
        loop {
            match self.nodes[at] {
                Node::Leaf(r) => return r,
                Node::Split {
                    axis,
                    value,
                    low,
                    high,
                } => at = if p[axis] < value { low } else { high },
            }
        }
    }

    /// The box of each rank's part of space, as (lo, hi) with infinite outer faces: a point
    /// is in part r iff lo <= p < hi on every axis.
    pub fn boxes(&self, ranks: usize) -> Vec<([f64; 3], [f64; 3])> {
        let mut out = vec![([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]); ranks.max(1)];
        let mut stack = vec![(0usize, [f64::NEG_INFINITY; 3], [f64::INFINITY; 3])];
        while let Some((at, lo, hi)) = stack.pop() {
            match self.nodes[at] {
                Node::Leaf(r) => out[r] = (lo, hi),
                Node::Split {
                    axis,
                    value,
                    low,
                    high,
                } => {
                    let (mut h1, mut l2) = (hi, lo);
                    h1[axis] = value;
                    l2[axis] = value;
                    stack.push((low, lo, h1));
                    stack.push((high, l2, hi));
                }
            }
        }
        out
    }
}

/// The smaller of two values in `total_cmp`'s order (so -0 < +0, unlike `f64::min`).
fn total_min(a: f64, b: f64) -> f64 {
    if b.total_cmp(&a).is_lt() { b } else { a }
}

/// The larger of two values in `total_cmp`'s order.
fn total_max(a: f64, b: f64) -> f64 {
    if b.total_cmp(&a).is_gt() { b } else { a }
}

/// The axis of the box's longest extent (ties: the lowest axis).
fn longest(lo: &[f64; 3], hi: &[f64; 3]) -> usize {
    (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])).then(b.cmp(&a)))
        .unwrap_or(0)
}

/// The key of `x` whose unsigned order is `total_cmp`'s order.
fn ordered(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | (1 << 63) }
}

/// The inverse of [`ordered`].
fn unordered(u: u64) -> f64 {
    f64::from_bits(if u >> 63 == 1 { u & !(1 << 63) } else { !u })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordered_keys_follow_total_order() {
        let xs = [-2.5, -1e-300, -0.0, 0.0, 5e-324, 1.0, 3.5e300];
        for w in xs.windows(2) {
            assert!(ordered(w[0]) < ordered(w[1]), "{w:?}");
        }
        for x in xs {
            assert_eq!(unordered(ordered(x)).to_bits(), x.to_bits());
        }
        assert_eq!(total_min(0.0, -0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(total_max(-0.0, 0.0).to_bits(), 0.0f64.to_bits());
    }
}
