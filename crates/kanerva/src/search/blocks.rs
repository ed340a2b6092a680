//! The struct-of-arrays block layout shared by every fast index, and its scan.

use std::ops::Range;

use super::{diff, lanes_within, Collector, Kernel, Query, LANES, PAD};

/// Prototypes in blocks of [`LANES`]: block `b` holds, for dimension 0, then 1, …, the coordinates of its
/// `LANES` prototypes side by side, and `ids[b · LANES + l]` names the prototype in lane `l` ([`PAD`] for a
/// padding lane, whose coordinates copy lane 0 so that they stay finite).
#[derive(Clone, Debug, Default)]
pub(crate) struct Blocks {
    dims: usize,
    data: Vec<f32>,
    ids: Vec<u32>,
}

// The kernel below is written for four groups of four lanes.
const _: [(); 16] = [(); LANES];

/// Four lanes' accumulated distances, plus one dimension's term for coordinates `c` against `q` (along the
/// circle if `CIRCULAR`). Passed by value so that the accumulators stay in registers.
#[inline(always)]
fn step<K: Kernel, const CIRCULAR: bool>(acc: [f32; 4], c: &[f32], q: f32) -> [f32; 4] {
    let c: &[f32; 4] = c.try_into().expect("four lanes");
    let mut out = [0.0f32; 4];
    for l in 0..4 {
        let d = if CIRCULAR {
            diff(c[l], q, 1.0)
        } else {
            (c[l] - q).abs()
        };
        out[l] = K::acc(acc[l], K::term(d));
    }
    out
}

impl Blocks {
    /// An empty layout for prototypes of `dims` coordinates.
    pub(crate) fn new(dims: usize) -> Self {
        Self {
            dims,
            data: Vec::new(),
            ids: Vec::new(),
        }
    }

    /// Appends the prototypes `group` (indices into the row-major `protos`) in that order, starting a new block
    /// and padding the last one. Returns the range of blocks they occupy.
    pub(crate) fn push_group(&mut self, protos: &[f32], group: &[u32]) -> Range<usize> {
        let d = self.dims;
        let first = self.num_blocks();
        for chunk in group.chunks(LANES) {
            let lane = |l: usize| chunk.get(l).copied();
            for j in 0..d {
                for l in 0..LANES {
                    let i = lane(l).unwrap_or(chunk[0]) as usize;
                    self.data.push(protos[i * d + j]);
                }
            }
            for l in 0..LANES {
                self.ids.push(lane(l).unwrap_or(PAD));
            }
        }
        first..self.num_blocks()
    }

    /// Appends prototype `id` (an index into the row-major `protos`) into the last block's first padding lane,
    /// or into a new block.
    pub(crate) fn push_one(&mut self, protos: &[f32], id: u32) {
        let d = self.dims;
        let nb = self.num_blocks();
        let lane = if nb == 0 {
            None
        } else {
            self.ids(nb - 1).iter().position(|&x| x == PAD)
        };
        let (b, l) = match lane {
            Some(l) => (nb - 1, l),
            None => {
                self.push_group(protos, &[id]);
                return;
            }
        };
        for j in 0..d {
            self.data[(b * d + j) * LANES + l] = protos[id as usize * d + j];
        }
        self.ids[b * LANES + l] = id;
    }

    /// Removes every prototype.
    pub(crate) fn clear(&mut self) {
        self.data.clear();
        self.ids.clear();
    }

    pub(crate) fn num_blocks(&self) -> usize {
        self.ids.len() / LANES
    }

    /// The prototype ids of block `b` (with [`PAD`] in padding lanes).
    pub(crate) fn ids(&self, b: usize) -> &[u32] {
        &self.ids[b * LANES..(b + 1) * LANES]
    }

    /// Coordinate `j` of the `LANES` prototypes of block `b`.
    pub(crate) fn column(&self, b: usize, j: usize) -> &[f32; LANES] {
        let at = (b * self.dims + j) * LANES;
        self.data[at..at + LANES]
            .try_into()
            .expect("a column has LANES entries")
    }

    /// Scans blocks `range` in order, offering every prototype within the collector's bound.
    #[inline]
    pub(crate) fn scan<K: Kernel, C: Collector>(
        &self,
        range: Range<usize>,
        query: Query<'_>,
        c: &mut C,
    ) {
        for b in range {
            self.scan_block::<K, C>(b, query, c);
        }
    }

    /// Scans block `b`: the `LANES` distances are built dimension by dimension in SIMD registers; unless the
    /// nearest of them is beyond the bound, every lane within it is offered.
    ///
    /// (Abandoning a block once all its lanes are out of reach was measured too: with a few dimensions its
    /// unpredictable branch cost more than the dimensions it saved.)
    #[inline(always)]
    pub(crate) fn scan_block<K: Kernel, C: Collector>(
        &self,
        b: usize,
        query: Query<'_>,
        c: &mut C,
    ) {
        let stride = self.dims * LANES;
        let data = &self.data[b * stride..(b + 1) * stride];
        // Groups of four lanes, each one SSE register, as named 4-wide arrays passed by value: the form in which
        // the compiler keeps them in registers and maps each operation to one instruction.
        let (mut a0, mut a1, mut a2, mut a3) = ([0.0f32; 4], [0.0f32; 4], [0.0f32; 4], [0.0f32; 4]);
        // Periodic dimensions (first) take the distance along the circle; the others `|p − q|`, which is what
        // `diff` gives them too (`∞ − d = ∞`), without the two extra operations.
        let (circular, linear) = data.split_at(query.periodic * LANES);
        for (j, col) in circular.chunks_exact(LANES).enumerate() {
            let qj = query.q[j];
            a0 = step::<K, true>(a0, &col[0..4], qj);
            a1 = step::<K, true>(a1, &col[4..8], qj);
            a2 = step::<K, true>(a2, &col[8..12], qj);
            a3 = step::<K, true>(a3, &col[12..16], qj);
        }
        for (j, col) in linear.chunks_exact(LANES).enumerate() {
            let qj = query.q[query.periodic + j];
            a0 = step::<K, false>(a0, &col[0..4], qj);
            a1 = step::<K, false>(a1, &col[4..8], qj);
            a2 = step::<K, false>(a2, &col[8..12], qj);
            a3 = step::<K, false>(a3, &col[12..16], qj);
        }
        // Most blocks have no lane within the bound and stop here.
        let acc = [a0, a1, a2, a3];
        let mut mask = lanes_within(&acc, c.bound());
        if mask == 0 {
            return;
        }
        let ids = self.ids(b);
        // Lane by lane in order, as a plain scan offers them; a lane outside the mask is beyond the bound, which
        // only shrinks as lanes are offered.
        while mask != 0 {
            let l = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let d = acc[l / 4][l % 4];
            // A k-nearest collector's bound may shrink as lanes are offered.
            if d <= c.bound() && ids[l] != PAD {
                c.offer(d, ids[l]);
            }
        }
    }
}
