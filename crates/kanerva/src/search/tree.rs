//! A k-d tree of 16-wide nodes: prototypes ordered by median splits into leaf blocks, then the blocks' bounding
//! boxes grouped sixteen to a node, level above level, so that one SIMD pass bounds sixteen children at once.

use super::blocks::Blocks;
use super::{Collector, Kernel, Query, LANES, PAD};

/// A stack entry's tag: the node's level above the leaf blocks in the top bits, its index below.
const LEVEL_SHIFT: u32 = 26;

/// Bounding boxes are tight (every face holds a prototype's coordinate), so the distance from a state to a box,
/// computed with the prototypes' own operations, never exceeds that of a prototype inside.
#[derive(Clone, Debug)]
pub(crate) struct Tree {
    dims: usize,
    /// Leaf blocks of at most [`LANES`] prototypes, in the k-d order of the median splits.
    blocks: Blocks,
    /// `levels[0]` holds, node after node, the boxes of up to [`LANES`] consecutive leaf blocks; `levels[l]` the
    /// boxes of up to [`LANES`] consecutive nodes of `levels[l − 1]`. The last level has a single node, the root.
    levels: Vec<Boxes>,
}

/// Nodes of [`LANES`] children's boxes: per node, for each dimension, the children's lower faces side by side,
/// then their upper faces; and the children's indices ([`PAD`] in a padding lane, whose box copies lane 0's).
#[derive(Clone, Debug, Default)]
struct Boxes {
    data: Vec<f32>,
    ids: Vec<u32>,
}

impl Boxes {
    fn len(&self) -> usize {
        self.ids.len() / LANES
    }

    /// Appends nodes over `children` (each child's `(lo, hi)` box), [`LANES`] to a node.
    fn push_nodes(&mut self, dims: usize, children: &[(Vec<f32>, Vec<f32>)]) {
        for (n, chunk) in children.chunks(LANES).enumerate() {
            for j in 0..dims {
                for side in 0..2 {
                    for l in 0..LANES {
                        let (lo, hi) = chunk.get(l).unwrap_or(&chunk[0]);
                        self.data.push(if side == 0 { lo[j] } else { hi[j] });
                    }
                }
            }
            for l in 0..LANES {
                self.ids.push(if l < chunk.len() {
                    (n * LANES + l) as u32
                } else {
                    PAD
                });
            }
        }
    }

    /// The box of node `n` (the union of its children's).
    fn node_box(&self, dims: usize, n: usize) -> (Vec<f32>, Vec<f32>) {
        let stride = 2 * dims * LANES;
        let data = &self.data[n * stride..(n + 1) * stride];
        let ids = &self.ids[n * LANES..(n + 1) * LANES];
        let mut lo = vec![f32::INFINITY; dims];
        let mut hi = vec![f32::NEG_INFINITY; dims];
        for j in 0..dims {
            for l in (0..LANES).filter(|&l| ids[l] != PAD) {
                lo[j] = lo[j].min(data[(2 * j) * LANES + l]);
                hi[j] = hi[j].max(data[(2 * j + 1) * LANES + l]);
            }
        }
        (lo, hi)
    }

    /// The lower bounds of the distance from the state to each of node `n`'s sixteen children's boxes, built
    /// dimension by dimension in four SSE registers as the prototype blocks are (periodic dimensions first).
    #[inline(always)]
    fn lower_bounds<K: Kernel>(&self, dims: usize, n: usize, query: Query<'_>) -> [f32; LANES] {
        let stride = 2 * dims * LANES;
        let data = &self.data[n * stride..(n + 1) * stride];
        let (mut a0, mut a1, mut a2, mut a3) = ([0.0f32; 4], [0.0f32; 4], [0.0f32; 4], [0.0f32; 4]);
        for (j, faces) in data.chunks_exact(2 * LANES).enumerate() {
            let (lo, hi) = faces.split_at(LANES);
            let q = query.q[j];
            if j < query.periodic {
                a0 = box_step::<K, true>(a0, &lo[0..4], &hi[0..4], q);
                a1 = box_step::<K, true>(a1, &lo[4..8], &hi[4..8], q);
                a2 = box_step::<K, true>(a2, &lo[8..12], &hi[8..12], q);
                a3 = box_step::<K, true>(a3, &lo[12..16], &hi[12..16], q);
            } else {
                a0 = box_step::<K, false>(a0, &lo[0..4], &hi[0..4], q);
                a1 = box_step::<K, false>(a1, &lo[4..8], &hi[4..8], q);
                a2 = box_step::<K, false>(a2, &lo[8..12], &hi[8..12], q);
                a3 = box_step::<K, false>(a3, &lo[12..16], &hi[12..16], q);
            }
        }
        let mut out = [0.0f32; LANES];
        out[0..4].copy_from_slice(&a0);
        out[4..8].copy_from_slice(&a1);
        out[8..12].copy_from_slice(&a2);
        out[12..16].copy_from_slice(&a3);
        out
    }
}

/// Four children's accumulated box distances, plus one dimension's term: 0 inside the interval `[lo, hi]`, else
/// the distance to its nearer end (along the circle if `CIRCULAR`), computed as the prototypes' distances are, so
/// that it never exceeds theirs.
#[inline(always)]
fn box_step<K: Kernel, const CIRCULAR: bool>(
    acc: [f32; 4],
    lo: &[f32],
    hi: &[f32],
    q: f32,
) -> [f32; 4] {
    let lo: &[f32; 4] = lo.try_into().expect("four lanes");
    let hi: &[f32; 4] = hi.try_into().expect("four lanes");
    let mut out = [0.0f32; 4];
    for l in 0..4 {
        let t = if CIRCULAR {
            // `min(diff(lo, q, 1), diff(hi, q, 1))`, the smallest of `a`, `c`, `1 − a` and `1 − c`, bit for bit:
            // `1 − x` rounds monotonically, so the smaller of `1 − a` and `1 − c` is `1 − max(a, c)`.
            let a = (lo[l] - q).abs();
            let c = (hi[l] - q).abs();
            let (near, far) = if a < c { (a, c) } else { (c, a) };
            let round = 1.0 - far;
            let nearer = if round < near { round } else { near };
            // `&`, not `&&`: both compares in one pass, no branch.
            let inside = (q >= lo[l]) & (q <= hi[l]);
            if inside {
                0.0
            } else {
                nearer
            }
        } else {
            // Below the interval `lo − q > 0` (and `q − hi < 0`), above it `q − hi > 0`, inside neither: each is
            // the `|p − q|` of the interval's nearer end, which rounds no higher than that of any point inside.
            let below = lo[l] - q;
            let above = q - hi[l];
            let t = if below > above { below } else { above };
            if t > 0.0 {
                t
            } else {
                0.0
            }
        };
        out[l] = K::acc(acc[l], K::term(t));
    }
    out
}

impl Tree {
    /// A tree over the prototypes `ids` (indices into the row-major `protos`, `dims` per prototype; at least
    /// one).
    pub(crate) fn build(protos: &[f32], dims: usize, ids: &[u32]) -> Self {
        let mut order = ids.to_vec();
        let mut leaves = Vec::new();
        split(protos, dims, &mut order, 0, &mut leaves);
        let mut blocks = Blocks::new(dims);
        let mut boxes = Vec::with_capacity(leaves.len());
        for r in &leaves {
            let group = &order[r.clone()];
            blocks.push_group(protos, group);
            boxes.push(bounding_box(protos, dims, group));
        }
        let mut levels = Vec::new();
        loop {
            let mut level = Boxes::default();
            level.push_nodes(dims, &boxes);
            let nodes = level.len();
            boxes = (0..nodes).map(|n| level.node_box(dims, n)).collect();
            levels.push(level);
            if nodes == 1 {
                break;
            }
        }
        Self {
            dims,
            blocks,
            levels,
        }
    }

    /// Offers every prototype the collector's bound does not rule out: nodes are visited depth first, each
    /// node's children nearest first, and a child whose box is beyond the bound is skipped.
    pub(crate) fn search<K: Kernel, C: Collector>(
        &self,
        query: Query<'_>,
        c: &mut C,
        stack: &mut Vec<(f32, u32)>,
    ) {
        let top = (self.levels.len() - 1) as u32;
        stack.clear();
        stack.push((0.0, top << LEVEL_SHIFT));
        let mut near: [(f32, u32); LANES] = [(0.0, 0); LANES];
        while let Some((lb, tag)) = stack.pop() {
            if lb > c.bound() {
                continue;
            }
            let level = (tag >> LEVEL_SHIFT) as usize;
            let n = (tag & ((1 << LEVEL_SHIFT) - 1)) as usize;
            let boxes = &self.levels[level];
            let lbs = boxes.lower_bounds::<K>(self.dims, n, query);
            let ids = &boxes.ids[n * LANES..(n + 1) * LANES];
            let bound = c.bound();
            // A plain loop, not the blocks' `lanes_within` bitmask, which measured slower here: 3.29 s of
            // CPU against 3.16 s for 20,000 episodes of kanerva_study.toml's training (medians of five
            // interleaved rounds).
            let mut m = 0;
            for l in 0..LANES {
                if lbs[l] <= bound && ids[l] != PAD {
                    near[m] = (lbs[l], ids[l]);
                    m += 1;
                }
            }
            let near = &mut near[..m];
            // Nearest first: insertion sort of at most sixteen.
            for i in 1..m {
                let mut at = i;
                while at > 0 && near[at].0 < near[at - 1].0 {
                    near.swap(at, at - 1);
                    at -= 1;
                }
            }
            if level == 0 {
                for &(lb, b) in near.iter() {
                    if lb <= c.bound() {
                        self.blocks.scan_block::<K, C>(b as usize, query, c);
                    }
                }
            } else {
                let below = ((level - 1) as u32) << LEVEL_SHIFT;
                for &(lb, child) in near.iter().rev() {
                    stack.push((lb, below | child));
                }
            }
        }
    }
}

/// Orders `idx` by median splits along the widest side, recording the ranges of at most [`LANES`] prototypes
/// (offset by `start` into the whole order) as leaves, left to right.
fn split(
    protos: &[f32],
    d: usize,
    idx: &mut [u32],
    start: usize,
    leaves: &mut Vec<std::ops::Range<usize>>,
) {
    let (lo, hi) = bounding_box(protos, d, idx);
    let (axis, extent) = (0..d)
        .map(|j| (j, hi[j] - lo[j]))
        .fold((0, -1.0f32), |best, c| if c.1 > best.1 { c } else { best });
    if idx.len() <= LANES || extent <= 0.0 {
        // Identical prototypes (no extent) still fill whole blocks.
        for s in (0..idx.len()).step_by(LANES) {
            leaves.push(start + s..start + (s + LANES).min(idx.len()));
        }
        return;
    }
    // Near the median, on a block boundary so that leaves waste few lanes: a selection puts the `mid` smallest by
    // `(coordinate, index)` on the left (each side's order is settled further down).
    let mid = (idx.len() / 2).div_ceil(LANES) * LANES;
    idx.select_nth_unstable_by(mid, |&a, &b| {
        protos[a as usize * d + axis]
            .total_cmp(&protos[b as usize * d + axis])
            .then(a.cmp(&b))
    });
    let (l, r) = idx.split_at_mut(mid);
    split(protos, d, l, start, leaves);
    split(protos, d, r, start + mid, leaves);
}

/// The tight bounding box of the prototypes `idx`.
fn bounding_box(protos: &[f32], d: usize, idx: &[u32]) -> (Vec<f32>, Vec<f32>) {
    let mut lo = vec![f32::INFINITY; d];
    let mut hi = vec![f32::NEG_INFINITY; d];
    for &i in idx {
        for j in 0..d {
            let x = protos[i as usize * d + j];
            lo[j] = lo[j].min(x);
            hi[j] = hi[j].max(x);
        }
    }
    (lo, hi)
}
