//! Nearest-prototype search: the distance kernels, the plain reference scan and the fast indexes.
//!
//! Every method computes each distance it needs with the same `f32` operations in the same order (dimension 0
//! first), and prunes only with lower bounds that are themselves computed with those operations, so a pruned
//! prototype could never have been chosen: the fast answers equal the plain scan's bit for bit, ties included
//! (pinned by a proptest over random coders and points). A k-nearest search may also start from an upper bound
//! (the distance of the farthest of any `k` placed prototypes, computed with the same operations), which every
//! one of the `k` nearest is within.

use serde::{Deserialize, Serialize};

pub(crate) mod blocks;
pub(crate) mod tree;
pub(crate) mod window;

/// Prototypes per block of the struct-of-arrays layout: one block stores, for each dimension in turn, the
/// coordinates of `LANES` prototypes side by side, so one pass over a block computes `LANES` distances in SIMD
/// registers.
pub(crate) const LANES: usize = 16;

/// Marks a padding lane of a block (no prototype).
pub(crate) const PAD: u32 = u32::MAX;

/// The distance between a state and a prototype in the unit cube, dimension by dimension (along the circle for a
/// periodic dimension). Named `"linf"`, `"l1"` and `"l2"` in text formats (serde).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Norm {
    /// Chebyshev: the largest per-dimension distance. With a radius, the active prototypes are those whose every
    /// coordinate is within the radius of the state's (a hypercube around the state), as in Kanerva coding
    /// with binary features; the default.
    #[default]
    LInf,
    /// Manhattan: the sum of the per-dimension distances.
    L1,
    /// Euclidean: the square root of the sum of squares (compared as squares, never rooted).
    L2,
}

/// How a norm combines per-dimension distances: `acc(…acc(acc(0, term(d0)), term(d1))…, term(dn))`.
pub(crate) trait Kernel {
    fn term(diff: f32) -> f32;
    fn acc(acc: f32, term: f32) -> f32;
}

pub(crate) struct KLInf;
pub(crate) struct KL1;
pub(crate) struct KL2;

impl Kernel for KLInf {
    #[inline(always)]
    fn term(diff: f32) -> f32 {
        diff
    }
    #[inline(always)]
    fn acc(acc: f32, term: f32) -> f32 {
        // No NaN reaches here, so a plain compare (one `maxps`) instead of `f32::max`'s NaN handling.
        if term > acc {
            term
        } else {
            acc
        }
    }
}

impl Kernel for KL1 {
    #[inline(always)]
    fn term(diff: f32) -> f32 {
        diff
    }
    #[inline(always)]
    fn acc(acc: f32, term: f32) -> f32 {
        acc + term
    }
}

impl Kernel for KL2 {
    #[inline(always)]
    fn term(diff: f32) -> f32 {
        diff * diff
    }
    #[inline(always)]
    fn acc(acc: f32, term: f32) -> f32 {
        acc + term
    }
}

/// The lanes of four groups of four distances (lane `4g + l` in `groups[g][l]`) that are within `bound`, as a
/// 16-bit mask: written so that each group is one compare and one `movmskps` where the target has them, for a
/// loop over the set bits instead of sixteen unpredictable branches.
#[inline(always)]
pub(crate) fn lanes_within(groups: &[[f32; 4]; 4], bound: f32) -> u32 {
    let group = |a: &[f32; 4]| {
        u32::from(a[0] <= bound)
            | (u32::from(a[1] <= bound) << 1)
            | (u32::from(a[2] <= bound) << 2)
            | (u32::from(a[3] <= bound) << 3)
    };
    group(&groups[0])
        | (group(&groups[1]) << 4)
        | (group(&groups[2]) << 8)
        | (group(&groups[3]) << 12)
}

/// The distance between unit coordinates `p` and `q` along one dimension, `min(|p − q|, wrap − |p − q|)`: with
/// `wrap` = 1 the distance along the circle of a periodic dimension, with `wrap` = ∞ (where `∞ − d = ∞`) exactly
/// `|p − q|`. One branch-free formula for both kinds keeps the SIMD kernels free of branches.
#[inline(always)]
pub(crate) fn diff(p: f32, q: f32, wrap: f32) -> f32 {
    let d = (p - q).abs();
    let e = wrap - d;
    if e < d {
        e
    } else {
        d
    }
}

/// The `wrap` of [`diff`] for a dimension.
pub(crate) fn wrap_of(periodic: bool) -> f32 {
    if periodic {
        1.0
    } else {
        f32::INFINITY
    }
}

/// A state in unit coordinates, with the `wrap` of each dimension ([`diff`]).
///
/// The searches see the dimensions in the coder's internal order: the periodic ones first (`periodic` of them),
/// then the others, each group in the caller's order; distances are accumulated in that order everywhere.
#[derive(Clone, Copy)]
pub(crate) struct Query<'a> {
    pub(crate) q: &'a [f32],
    pub(crate) wrap: &'a [f32],
    pub(crate) periodic: usize,
}

/// The reference distance of one prototype (its coordinates in `p`, one per dimension).
#[inline(always)]
pub(crate) fn distance<K: Kernel>(p: &[f32], query: Query<'_>) -> f32 {
    let mut acc = 0.0f32;
    for ((&pj, &qj), &w) in p.iter().zip(query.q).zip(query.wrap) {
        acc = K::acc(acc, K::term(diff(pj, qj, w)));
    }
    acc
}

/// Where a search sends the prototypes it does not rule out.
///
/// A search skips a prototype whose distance (or lower bound) is **above** [`bound`](Self::bound) and offers every
/// other one; equal distances are offered, so a collector can break ties.
pub(crate) trait Collector {
    /// Distances above this cannot be collected.
    fn bound(&self) -> f32;
    /// A prototype at `dist <= bound()`.
    fn offer(&mut self, dist: f32, index: u32);
}

/// Every prototype within a fixed bound, and the nearest distance among them.
pub(crate) struct Within<'a> {
    pub(crate) bound: f32,
    pub(crate) out: &'a mut Vec<u32>,
    /// The smallest distance offered (∞ before any).
    pub(crate) nearest: f32,
}

impl<'a> Within<'a> {
    pub(crate) fn new(bound: f32, out: &'a mut Vec<u32>) -> Self {
        Self {
            bound,
            out,
            nearest: f32::INFINITY,
        }
    }
}

impl Collector for Within<'_> {
    #[inline(always)]
    fn bound(&self) -> f32 {
        self.bound
    }
    #[inline(always)]
    fn offer(&mut self, dist: f32, index: u32) {
        if dist < self.nearest {
            self.nearest = dist;
        }
        self.out.push(index);
    }
}

/// The `k` nearest prototypes (optionally only among those within a cap), ordered by `(distance, index)`: ties
/// go to the lower index.
///
/// For `k` up to [`SORTED_K`] the candidates are kept sorted, at most `k` of them: each offer is placed by
/// insertion and, once `k` are held, drops the farthest, so the bound is the `k`-th best distance from the `k`-th
/// offer on and prunes as much as it can. For a larger `k` they are kept unsorted: the first `k` set the bound to
/// the farthest of them; from then on, whenever `2k` have gathered, a selection keeps the `k` best and the bound
/// drops to the `k`-th best distance (each offer O(1) amortised, whatever `k`).
pub(crate) struct Nearest<'a> {
    k: usize,
    /// Sorted insertion into `held` (`k <= SORTED_K`), or batched selection in `best`.
    sorted: bool,
    /// Batched selection: the buffer's length that triggers it.
    limit: usize,
    bound: f32,
    /// Sorted insertion: the best `len` candidates so far, ascending, in place (no calls to the allocator or
    /// `memmove` in the search's inner loop), each as its [`key`].
    held: [u64; SORTED_K],
    len: usize,
    /// Batched selection: candidates, each within the bound at the time it was offered; every one of the `k`
    /// best is among them. Both ways, the answer ends here.
    best: &'a mut Vec<(f32, u32)>,
}

/// The largest `k` whose candidates [`Nearest`] keeps sorted by insertion.
pub(crate) const SORTED_K: usize = 64;

/// `(distance, index)` order: the nearer first, ties to the lower index.
#[inline(always)]
fn by_key(a: &(f32, u32), b: &(f32, u32)) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
}

/// A candidate as one integer in `(distance, index)` order: the bits of a distance that is not negative (every
/// distance is a sum or maximum of absolute differences, never `-0.0` or NaN) order as the distance does, so
/// the distance's bits above the index compare as the pair does, in one comparison.
#[inline(always)]
fn key(dist: f32, index: u32) -> u64 {
    debug_assert!(dist.is_sign_positive() && !dist.is_nan(), "{dist}");
    (u64::from(dist.to_bits()) << 32) | u64::from(index)
}

/// The `(distance, index)` of a [`key`].
#[inline(always)]
fn unkey(key: u64) -> (f32, u32) {
    (f32::from_bits((key >> 32) as u32), key as u32)
}

impl<'a> Nearest<'a> {
    /// The `k` nearest of all prototypes.
    pub(crate) fn new(k: usize, best: &'a mut Vec<(f32, u32)>) -> Self {
        Self::within(k, f32::INFINITY, best)
    }

    /// The `k` nearest among the prototypes at distance `<= cap`.
    pub(crate) fn within(k: usize, cap: f32, best: &'a mut Vec<(f32, u32)>) -> Self {
        best.clear();
        Self {
            k,
            sorted: k <= SORTED_K,
            limit: k,
            bound: cap,
            held: [0; SORTED_K],
            len: 0,
            best,
        }
    }

    #[inline(never)]
    fn select(&mut self) {
        let k = self.k;
        self.limit = (2 * k).max(k + 16);
        if self.best.len() > k {
            self.best.select_nth_unstable_by(k - 1, by_key);
            self.best.truncate(k);
            // After the selection, entry `k − 1` is the `k`-th best; no entry before it is farther.
            let kth = self.best[k - 1].0;
            if kth < self.bound {
                self.bound = kth;
            }
        } else if self.best.len() == k {
            let far = self
                .best
                .iter()
                .map(|&(d, _)| d)
                .fold(0.0f32, |a, d| if d > a { d } else { a });
            if far < self.bound {
                self.bound = far;
            }
        }
    }

    /// Sorted insertion of one candidate within the bound.
    #[inline(always)]
    fn insert(&mut self, entry: u64) {
        let k = self.k;
        let mut at = self.len;
        if at == k {
            // Full: the entry must beat the farthest, which it then replaces.
            if entry >= self.held[k - 1] {
                return;
            }
            at -= 1;
        } else {
            self.len += 1;
        }
        // Shift the farther ones up by one, from the end.
        while at > 0 && entry < self.held[at - 1] {
            self.held[at] = self.held[at - 1];
            at -= 1;
        }
        self.held[at] = entry;
        if self.len == k {
            let kth = unkey(self.held[k - 1]).0;
            if kth < self.bound {
                self.bound = kth;
            }
        }
    }

    /// The `k` best (or all, if fewer were offered) into the buffer, in no particular order; the nearest
    /// distance, or `None` if nothing was offered.
    pub(crate) fn finish(mut self) -> Option<f32> {
        if self.sorted {
            self.best
                .extend(self.held[..self.len].iter().map(|&h| unkey(h)));
            return self.best.first().map(|&(d, _)| d);
        }
        self.select();
        self.best.iter().map(|&(d, _)| d).min_by(f32::total_cmp)
    }
}

impl Collector for Nearest<'_> {
    #[inline(always)]
    fn bound(&self) -> f32 {
        self.bound
    }

    #[inline(always)]
    fn offer(&mut self, dist: f32, index: u32) {
        if self.sorted {
            self.insert(key(dist, index));
            return;
        }
        // A distance equal to the bound may still win its tie by index: kept, and settled by the selection.
        self.best.push((dist, index));
        if self.best.len() >= self.limit {
            self.select();
        }
    }
}

/// The plain reference: every placed prototype's distance, in index order, from the row-major coordinates
/// `protos` (`dims` per prototype; `placed[i]` false for a free slot, which is skipped).
pub(crate) fn scan_plain<K: Kernel, C: Collector>(
    protos: &[f32],
    placed: &[bool],
    dims: usize,
    query: Query<'_>,
    c: &mut C,
) {
    for (i, p) in protos.chunks_exact(dims).enumerate() {
        if !placed[i] {
            continue;
        }
        let d = distance::<K>(p, query);
        if d <= c.bound() {
            c.offer(d, i as u32);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_diff() {
        let (circle, line) = (wrap_of(true), wrap_of(false));
        assert_eq!(diff(0.9, 0.1, circle), 1.0 - (0.9f32 - 0.1));
        assert_eq!(diff(0.9, 0.1, line), 0.9f32 - 0.1);
        assert_eq!(diff(0.25, 0.75, circle), 0.5);
        assert_eq!(diff(0.1, 0.9, circle), diff(0.9, 0.1, circle));
        assert_eq!(diff(1.0, 0.0, line), 1.0);
        // The linear kernel of the blocks computes `|p − q|` directly: it must be what `diff` gives.
        for (p, q) in [
            (0.3f32, 0.7f32),
            (1.0, 0.0),
            (0.0, 0.0),
            (0.123_456_7, 0.987_654_3),
        ] {
            assert_eq!(diff(p, q, line), (p - q).abs());
        }
        assert_eq!(diff(1.0, 0.0, circle), 0.0);
    }

    #[test]
    fn lanes_within_marks_each_lane_at_or_below_the_bound() {
        let groups = [
            [0.1f32, 0.5, 0.3, 0.9],
            [0.3, 0.3, 0.0, 1.0],
            [f32::INFINITY, 0.29, 0.31, 0.3],
            [0.7, 0.2, 0.4, 0.3],
        ];
        for bound in [0.0f32, 0.29, 0.3, 0.5, 1.0, f32::INFINITY, -1.0] {
            let mut want = 0u32;
            for l in 0..LANES {
                if groups[l / 4][l % 4] <= bound {
                    want |= 1 << l;
                }
            }
            assert_eq!(lanes_within(&groups, bound), want, "bound {bound}");
        }
        assert_eq!(lanes_within(&groups, 0.3), 0b1010_1010_0111_0101);
    }

    #[test]
    fn nearest_keeps_k_best_with_ties_to_lower_index() {
        let offers = [
            (0.5, 7),
            (0.2, 9),
            (0.5, 3),
            (0.9, 1),
            (0.2, 2),
            (0.5, 1),
            (0.5, 4),
        ];
        let run = |k: usize, cap: f32, repeat: usize| {
            let mut buf = Vec::new();
            let mut n = Nearest::within(k, cap, &mut buf);
            // Enough offers to trigger several selections (the same keys again are farther copies).
            for r in 0..repeat {
                for (d, i) in offers {
                    let d = d + r as f32;
                    if d <= n.bound() {
                        n.offer(d, i + 100 * r as u32);
                    }
                }
            }
            let nearest = n.finish();
            buf.sort_by(by_key);
            (buf, nearest)
        };
        assert_eq!(
            run(3, f32::INFINITY, 1),
            (vec![(0.2, 2), (0.2, 9), (0.5, 1)], Some(0.2))
        );
        assert_eq!(
            run(3, f32::INFINITY, 10),
            (vec![(0.2, 2), (0.2, 9), (0.5, 1)], Some(0.2))
        );
        // A cap leaves fewer than k.
        assert_eq!(run(4, 0.3, 10), (vec![(0.2, 2), (0.2, 9)], Some(0.2)));
        assert_eq!(run(4, 0.1, 10), (vec![], None));
        // Many candidates with k = 1: the single nearest, ties to the lower index.
        assert_eq!(run(1, f32::INFINITY, 40), (vec![(0.2, 2)], Some(0.2)));
        // Above SORTED_K the batched selection: the same answers as sorted insertion.
        let k = SORTED_K + 5;
        let (big, nearest) = run(k, f32::INFINITY, 40);
        assert_eq!(nearest, Some(0.2));
        assert_eq!(big.len(), k);
        let mut all: Vec<(f32, u32)> = (0..40)
            .flat_map(|r| offers.map(|(d, i)| (d + r as f32, i + 100 * r as u32)))
            .collect();
        all.sort_by(by_key);
        all.truncate(k);
        assert_eq!(big, all);
    }

    #[test]
    fn norms() {
        let p = [0.1f32, 0.5, 0.9];
        let q = Query {
            q: &[0.2, 0.5, 0.1],
            wrap: &[wrap_of(false), wrap_of(false), wrap_of(true)],
            periodic: 0,
        };
        let dims = [0.1f32 - 0.2, 0.0, 1.0 - (0.9f32 - 0.1)].map(f32::abs);
        assert_eq!(distance::<KLInf>(&p, q), dims[0].max(dims[2]));
        assert_eq!(distance::<KL1>(&p, q), dims[0] + dims[1] + dims[2]);
        assert_eq!(
            distance::<KL2>(&p, q),
            dims[0] * dims[0] + dims[1] * dims[1] + dims[2] * dims[2]
        );
    }
}
