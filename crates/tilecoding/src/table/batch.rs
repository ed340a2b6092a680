//! The coder's batched path: the keys of one group's tilings for one input, described implicitly, and the
//! table operations on them.

use super::dense::{Dense, Shape};
use super::unh::Unh;
use super::{IndexTable, Inner, EMPTY};
use crate::error::TileError;
use crate::hash::MAX_KEY_WORDS;

/// The keys of one group's tilings for one input, described implicitly (see `TileCoder`). Every slice has one
/// entry per key word (`offsets` one column of `tilings` entries per word). Word `w` of the key of tiling `t` is
/// `base[w] + dw[w]` if `offsets[w * tilings + t] >= thr[w]`, else `base[w]`, except word 0, which is `t`. Words that
/// are not coordinates have `thr = u32::MAX` (never reached) and `dw = 0`. The hash is
/// `h_base + m_0 · t + Σ_w dh[w]` over the words whose condition holds (`dh[w] = m_w · dw[w]`).
pub(crate) struct Batch<'a> {
    pub base: &'a [u32],
    pub h_base: u64,
    pub offsets: &'a [u32],
    pub thr: &'a [u32],
    pub dw: &'a [u32],
    pub dh: &'a [u64],
}

/// One group's cells for one input, in the form the dense table's fast path reads ([`Dense::lookup_cells`]):
/// cell width `C` (the key width minus the tiling word) as arrays indexed by cell word, so that the per-cell work
/// is straight-line code on registers.
///
/// `base` is the cell of a tiling none of whose coordinates moved up. Coordinate `j` (`j < dims`) is cell word
/// `first + j`; in tiling `t` it moves up by `dw[first + j]` if `offsets[j * tilings + t] >= thr[j]`. A cell is
/// named by the bit mask of the coordinates that moved; `sel[w]` is the bit of word `w` (0 for a word that is not
/// a coordinate). The cell hash ([`cell_hash`](super::dense::cell_hash)) of `base` is `h`; moving coordinate `j` adds `dh[j]` to it.
pub(crate) struct Cells<'a, const C: usize> {
    pub base: [u32; C],
    pub h: u64,
    pub dims: usize,
    pub sel: [u32; C],
    pub dw: [u32; C],
    pub dh: [u64; C],
    /// Threshold of each coordinate.
    pub thr: [u32; C],
    /// `dims` columns of `tilings` offsets.
    pub offsets: &'a [u32],
    /// Bit sets of the tilings that move, per coordinate, chunk and threshold (see the coder's `GroupPlan`), or
    /// empty.
    pub moved: &'a [u32],
    /// Whether the offsets of the first coordinate are `0, 1, 2, …` (a displacement of 1).
    pub identity: bool,
    /// Whether the offsets of every coordinate are `0, 1, 2, …` (see [`Dense::chunk_nested`]).
    pub nested: bool,
}

impl<const C: usize> Cells<'_, C> {
    /// The tilings `t0..t0 + len` (a chunk) in which coordinate `j` moves, as bits `t - t0`.
    #[inline(always)]
    pub(super) fn moved(&self, j: usize, t0: usize, len: usize, n: usize) -> u32 {
        let thr = self.thr[j];
        if !self.moved.is_empty() {
            let chunks = n.div_ceil(CHUNK);
            return self.moved[(j * chunks + t0 / CHUNK) * (n + 1) + thr as usize];
        }
        self.offsets[j * n + t0..j * n + t0 + len]
            .iter()
            .enumerate()
            .fold(0, |b, (i, &o)| b | (u32::from(o >= thr) << i))
    }

    /// The cell whose moved coordinates are the set bits of `bits`.
    #[inline(always)]
    pub(super) fn cell(&self, bits: usize) -> [u32; C] {
        let mut cell = self.base;
        for ((c, &sel), &dw) in cell.iter_mut().zip(&self.sel).zip(&self.dw) {
            let m = u32::from(bits as u32 & sel != 0).wrapping_neg();
            *c = c.wrapping_add(dw & m);
        }
        cell
    }

    /// The hash of [`cell`](Self::cell)`(bits)`.
    #[inline(always)]
    pub(super) fn hash(&self, bits: usize) -> u64 {
        let mut h = self.h;
        for j in 0..self.dims.min(C) {
            let m = ((bits as u64 >> j) & 1).wrapping_neg();
            h = h.wrapping_add(self.dh[j] & m);
        }
        h
    }
}

impl Batch<'_> {
    /// The dense-table shape of a coder's keys with `tilings` tilings.
    fn shape(&self, tilings: usize) -> Shape {
        Shape::Tiled {
            tilings,
            cell: self.base.len() - 1,
        }
    }

    /// Offset of key word `w` in tiling `t`.
    #[inline]
    fn offset(&self, w: usize, t: usize) -> u32 {
        let n = self.offsets.len() / self.base.len();
        self.offsets[w * n + t]
    }

    /// Bit `w - 1` is set if key word `w` of tiling `t` is its base word plus `dw[w]`.
    #[inline]
    pub(crate) fn mask(&self, t: usize) -> u32 {
        (1..self.base.len()).fold(0, |bits, w| {
            bits | (u32::from(self.offset(w, t) >= self.thr[w]) << (w - 1))
        })
    }

    #[inline]
    pub(crate) fn cell_hash(&self, bits: u32) -> u64 {
        (1..self.base.len()).fold(self.h_base, |h, w| {
            h.wrapping_add(self.dh[w] & u64::from((bits >> (w - 1)) & 1).wrapping_neg())
        })
    }

    /// Writes the cell (key words 1..) into the first `key width - 1` words of `buf`.
    #[inline]
    pub(crate) fn cell(&self, bits: u32, buf: &mut [u32; MAX_KEY_WORDS]) {
        for w in 1..self.base.len() {
            let m = ((bits >> (w - 1)) & 1).wrapping_neg();
            buf[w - 1] = self.base[w].wrapping_add(self.dw[w] & m);
        }
    }

    /// The full key of tiling `t`.
    #[inline]
    pub(crate) fn key(&self, t: usize, buf: &mut [u32; MAX_KEY_WORDS]) {
        let bits = self.mask(t);
        let kw = self.base.len();
        for (w, (b, (&base, &dw))) in buf[..kw]
            .iter_mut()
            .zip(self.base.iter().zip(self.dw))
            .enumerate()
            .skip(1)
        {
            let m = ((bits >> (w - 1)) & 1).wrapping_neg();
            *b = base.wrapping_add(dw & m);
        }
        buf[0] = t as u32;
    }
}

/// Tilings handled per pass of the batched lookup (bounded so the scratch arrays stay on the stack).
pub(super) const CHUNK: usize = 32;

/// The batch's indices in the UNH table `u` (`EMPTY` for a key it does not hold), and how
/// many it does not hold.
fn unh_lookup(u: &Unh, batch: &Batch<'_>, out: &mut [u32], probes: &mut u64) -> u32 {
    let mut key = [0u32; MAX_KEY_WORDS];
    let kw = batch.base.len();
    let mut misses = 0;
    for (t, o) in out.iter_mut().enumerate() {
        batch.key(t, &mut key);
        *o = u.find(&key[..kw], probes).unwrap_or(EMPTY);
        misses += u32::from(*o == EMPTY);
    }
    misses
}

impl IndexTable {
    /// Looks up every tiling of `batch`; writes its index, or `u32::MAX` for an unseen key, into `out` and returns
    /// the number of unseen keys. Nothing is inserted.
    pub(crate) fn lookup_batch(
        &self,
        batch: &Batch<'_>,
        out: &mut [u32],
    ) -> Result<u32, TileError> {
        let mut probes = 0;
        let misses = match &self.inner {
            Inner::Dense(d) => {
                let shape = batch.shape(out.len());
                if d.shape != shape {
                    if d.shape == Shape::Unset {
                        out.iter_mut().for_each(|o| *o = EMPTY);
                        return Ok(out.len() as u32);
                    }
                    return Err(TileError::KeyWidthMismatch {
                        table: d.width(),
                        key: shape.width(),
                    });
                }
                d.lookup_batch(batch, out, &mut probes)
            }
            Inner::Unh(u) => {
                if u.key_width != batch.base.len() {
                    if u.key_width == 0 {
                        out.iter_mut().for_each(|o| *o = EMPTY);
                        return Ok(out.len() as u32);
                    }
                    return Err(TileError::KeyWidthMismatch {
                        table: u.key_width,
                        key: batch.base.len(),
                    });
                }
                unh_lookup(u, batch, out, &mut probes)
            }
        };
        self.count_shared(out.len() as u64, probes);
        Ok(misses)
    }

    /// Mutable twin of [`lookup_batch`](Self::lookup_batch) (counts without atomics).
    pub(crate) fn lookup_batch_mut(
        &mut self,
        batch: &Batch<'_>,
        out: &mut [u32],
    ) -> Result<u32, TileError> {
        let mut probes = 0;
        let misses = match &mut self.inner {
            Inner::Dense(d) => {
                d.use_shape(batch.shape(out.len()))?;
                d.lookup_batch(batch, out, &mut probes)
            }
            Inner::Unh(u) => {
                if u.key_width != batch.base.len() {
                    if u.key_width != 0 {
                        return Err(TileError::KeyWidthMismatch {
                            table: u.key_width,
                            key: batch.base.len(),
                        });
                    }
                    u.set_width(batch.base.len());
                }
                unh_lookup(u, batch, out, &mut probes)
            }
        };
        *self.lookups.get_mut() += out.len() as u64;
        *self.probes.get_mut() += probes;
        Ok(misses)
    }

    /// The dense table behind `self` if it holds coder keys of `tilings` tilings and `cell` cell words, for the
    /// coder's fast path ([`Dense::lookup_cells`]); `None` otherwise (another scheme, shape or an unused table: the
    /// general path then decides).
    #[inline]
    pub(crate) fn dense_for(&self, tilings: usize, cell: usize) -> Option<&Dense> {
        match &self.inner {
            Inner::Dense(d) if d.shape == (Shape::Tiled { tilings, cell }) => Some(d),
            _ => None,
        }
    }

    /// Counts `lookups` lookups and `probes` probes made through [`dense_for`](Self::dense_for).
    #[inline]
    pub(crate) fn count_lookups(&self, lookups: u64, probes: u64) {
        self.count_shared(lookups, probes);
    }

    /// Mutable twin of [`count_lookups`](Self::count_lookups) (without atomics).
    #[inline]
    pub(crate) fn count_lookups_mut(&mut self, lookups: u64, probes: u64) {
        *self.lookups.get_mut() += lookups;
        *self.probes.get_mut() += probes;
    }

    /// Prepares the insertion of `new_keys` keys by one call: fails (inserting nothing) if a dense table cannot
    /// take them all, else makes room.
    pub(crate) fn reserve_new(&mut self, new_keys: u32) -> Result<(), TileError> {
        if let Inner::Dense(d) = &mut self.inner {
            let limit = d.limit();
            if u64::from(d.len) + u64::from(new_keys) > u64::from(limit) {
                self.refused += 1;
                return Err(TileError::TableFull {
                    capacity: u64::from(limit),
                });
            }
        }
        Ok(())
    }

    /// Inserts the keys of `batch` whose entry in `out` is `u32::MAX` (unseen), after [`Self::reserve_new`]. For a hashed
    /// table, every slot claimed is pushed onto `claimed` so that the caller can undo the call with
    /// [`rollback`](Self::rollback).
    pub(crate) fn insert_batch(
        &mut self,
        batch: &Batch<'_>,
        out: &mut [u32],
        claimed: &mut ClaimLog,
    ) -> Result<(), TileError> {
        let mut key = [0u32; MAX_KEY_WORDS];
        let kw = batch.base.len();
        let mut probes = 0;
        let mut result = Ok(());
        match &mut self.inner {
            Inner::Dense(d) => d.insert_batch(batch, out, &mut probes),
            Inner::Unh(u) => {
                for (t, o) in out.iter_mut().enumerate() {
                    if *o == EMPTY {
                        batch.key(t, &mut key);
                        match u.get_or_insert(&key[..kw], &mut probes, Some(claimed)) {
                            Ok(i) => *o = i,
                            Err(e) => {
                                self.refused += 1;
                                result = Err(e);
                                break;
                            }
                        }
                    }
                }
            }
        }
        *self.probes.get_mut() += probes;
        result
    }

    /// Frees the slots a failed call claimed in a hashed table (no effect on a dense one, which never inserts
    /// part of a call).
    pub(crate) fn rollback(&mut self, claimed: &mut ClaimLog) {
        if let Inner::Unh(u) = &mut self.inner {
            for &slot in claimed.slots.iter().rev() {
                u.release(slot);
            }
        }
        claimed.slots.clear();
    }
}

/// Slots claimed by one call in a hashed table, so that a refused call can be undone.
#[derive(Default)]
pub(crate) struct ClaimLog {
    pub(super) slots: Vec<u32>,
}
