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
                lo[c] = lo[c].min(pts[i as usize][c]);
                hi[c] = hi[c].max(pts[i as usize][c]);
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])).then(b.cmp(&a)))
            .unwrap_or(0);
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
