//! The exact dense table.
//!
//! Keys are split into a tiling number `t` (word 0) and a cell (the other words). A hash map with open addressing
//! and linear probing maps each cell to a slot that holds the cell and its record of `tilings` indices, one per
//! tiling (u32::MAX = unseen). All tilings of a cell share one slot, so the tiles of one input touch only as many
//! slots as it has distinct cells (at most `dims + 1` with uniform offsets, at most 2^dims in general, 2 per 1-D
//! group) instead of one random slot per tiling. Keys used through the raw-key methods are cells of a one-tiling
//! record.

use super::batch::{Batch, Cells, CHUNK};
use super::{Capacity, EMPTY, MAX_KEYS, MIN_BITS};
use crate::error::TileError;
use crate::hash::{hash_words, multiplier, MAX_KEY_WORDS};

/// How keys split into tiling number and cell, fixed by the first use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Shape {
    Unset,
    /// Raw keys (`get` / `get_or_insert`): the whole key is the cell, one index per record.
    Raw {
        width: usize,
    },
    /// Coder keys: word 0 is the tiling number in `0..tilings`, the rest is the cell.
    Tiled {
        tilings: usize,
        cell: usize,
    },
}

impl Shape {
    /// Words of a full key.
    pub(super) fn width(self) -> usize {
        match self {
            Shape::Unset => 0,
            Shape::Raw { width } => width,
            Shape::Tiled { cell, .. } => cell + 1,
        }
    }
}

#[derive(Debug, Clone)]
pub(crate) struct Dense {
    pub(super) capacity: Capacity,
    pub(super) shape: Shape,
    /// Record length (tilings, or 1 for raw keys).
    pub(super) rec_len: usize,
    /// Words per cell.
    cell: usize,
    /// Words per slot: the fill count (or `EMPTY` for a free slot), the cell, the record of `rec_len` indices,
    /// rounded up to a power of two (up to 16 words) or to whole 64-byte lines.
    pub(super) stride: usize,
    /// The map has `1 << bits` slots.
    bits: u32,
    /// Slot storage; slot 0 starts at word `off`, chosen so that slots are aligned to 64 bytes.
    pub(super) slots: Vec<u32>,
    off: usize,
    records: u32,
    /// One control byte per slot (then [`TAG_WINDOW`] bytes of [`TAG_PAD`]): [`TAG_EMPTY`] for a free slot, else
    /// 7 bits of the slot's cell hash. Only a hint for the fast path, which still compares every key in full; kept
    /// exact about which slots are free.
    tags: Vec<u8>,
    pub(super) len: u32,
}

/// Control byte of a free slot.
const TAG_EMPTY: u8 = 0x80;
/// Control bytes past the last slot: neither free nor equal to any tag.
const TAG_PAD: u8 = 0xFF;
/// Slots whose control bytes the fast path reads at once.
const TAG_WINDOW: usize = 16;
/// `0x01` in every byte of a word.
const BYTES_LO: u64 = u64::MAX / 0xFF;
/// `0x80` in every byte of a word.
const BYTES_HI: u64 = BYTES_LO * 0x80;

/// The control byte of a cell whose finalised hash is `f`: its low 7 bits (the home slot uses the top bits).
#[inline(always)]
fn tag_of(f: u64) -> u8 {
    (f & 0x7F) as u8
}

/// Bit 7 of every zero byte of `v` is set, and of no byte below the lowest zero byte (bytes above it may be
/// flagged wrongly): the classic zero-byte test. So the lowest flag is always exact.
#[inline(always)]
fn zero_bytes(v: u64) -> u64 {
    v.wrapping_sub(BYTES_LO) & !v & BYTES_HI
}

/// A fresh control-byte array for `slots` slots.
fn fresh_tags(slots: usize) -> Vec<u8> {
    let mut t = vec![TAG_EMPTY; slots + TAG_WINDOW];
    t[slots..].fill(TAG_PAD);
    t
}

/// What the control bytes say about a cell (see [`Dense::predict`]), as a bit set so that a batch of them is a
/// few masks: a slot with the cell's tag, before any free slot, probably holds the cell (the key is still
/// compared).
const CANDIDATE: u8 = 1;
/// A free slot before any slot with the cell's tag: the cell is absent for sure.
const ABSENT: u8 = 2;
/// The window says nothing: probe the slots.
const UNKNOWN: u8 = 4;

/// `SPREAD[b]` has bit `i` of `b` at bit `8 i`.
static SPREAD: [u64; 256] = {
    let mut t = [0u64; 256];
    let mut b = 0;
    while b < 256 {
        let mut i = 0;
        while i < 8 {
            t[b] |= ((b as u64 >> i) & 1) << (8 * i);
            i += 1;
        }
        b += 1;
    }
    t
};

/// A vector of `words + 16` words set to `fill`, plus the offset at which a 64-byte-aligned region of at least
/// `words + 1` words starts (the extra word lets the fixed-width key compare read one word past the last slot).
fn aligned_words(words: usize, fill: u32) -> (Vec<u32>, usize) {
    let v = vec![fill; words + 16];
    let misalign = (v.as_ptr() as usize / 4) % 16;
    (v, (16 - misalign) % 16)
}

/// Hash of a cell: [`key_hash`](crate::hash::key_hash) of the key with tiling number 0, i.e. cell word `i` is
/// multiplied by `m_{i+1}`.
#[inline]
pub(super) fn cell_hash(cell: &[u32]) -> u64 {
    cell.iter().enumerate().fold(hash_words([]), |h, (i, &w)| {
        h.wrapping_add(multiplier(i + 1).wrapping_mul(crate::hash::widen(w)))
    })
}

/// The misses of a chunk's lookup: none if every cell it read was `complete` (all its
/// tilings placed), else the `EMPTY` entries of `out`.
#[inline(always)]
fn misses(complete: bool, out: &[u32]) -> u32 {
    if complete {
        0
    } else {
        out.iter().map(|&o| u32::from(o == EMPTY)).sum()
    }
}

/// All ones if offset `o >= thr`, else 0. Offsets and thresholds are at most `MAX_TILINGS`, so `thr - 1 - o` does not
/// overflow and its sign says it: plain arithmetic, which vectorises where a compare-and-select may not.
#[inline(always)]
fn reaches(o: u32, thr: i32) -> u32 {
    ((thr - 1 - o as i32) >> 31) as u32
}

/// 32 zeros then 32 ones words: `RAMP[32 - k..64 - k]` has lanes `k..32` set.
static RAMP: [u32; 2 * CHUNK] = {
    let mut r = [0u32; 2 * CHUNK];
    let mut i = CHUNK;
    while i < 2 * CHUNK {
        r[i] = u32::MAX;
        i += 1;
    }
    r
};

/// `out[i] = if offsets[i] >= thr { upper[i] } else { lower[i] }`, branch-free (vectorised for whole chunks).
/// `identity`: the offsets are `t0, t0 + 1, …` (a displacement of 1), so that the lanes that move are a suffix.
#[inline(always)]
fn blend(
    out: &mut [u32],
    offsets: &[u32],
    thr: u32,
    t0: usize,
    identity: bool,
    lower: &[u32],
    upper: &[u32],
) {
    if let (Ok(o), Ok(col), Ok(r0), Ok(r1)) = (
        <&mut [u32; CHUNK]>::try_from(&mut *out),
        <&[u32; CHUNK]>::try_from(offsets),
        <&[u32; CHUNK]>::try_from(lower),
        <&[u32; CHUNK]>::try_from(upper),
    ) {
        let mut up = [0u32; CHUNK];
        if identity {
            let k = (thr as usize).saturating_sub(t0).min(CHUNK);
            up.copy_from_slice(&RAMP[CHUNK - k..2 * CHUNK - k]);
        } else {
            let thr = thr as i32;
            for (u, &c) in up.iter_mut().zip(col) {
                *u = reaches(c, thr);
            }
        }
        // Through memory, so that the blend stays bitwise (as a select of loads it would not vectorise).
        let up = std::hint::black_box(up);
        for i in 0..CHUNK {
            o[i] = r0[i] ^ ((r0[i] ^ r1[i]) & up[i]);
        }
    } else {
        for (((o, &off), &a), &b) in out.iter_mut().zip(offsets).zip(lower).zip(upper) {
            *o = if off >= thr { b } else { a };
        }
    }
}

impl Dense {
    pub(super) fn new(capacity: Capacity) -> Self {
        Self {
            capacity,
            shape: Shape::Unset,
            rec_len: 0,
            cell: 0,
            stride: 0,
            bits: 0,
            slots: Vec::new(),
            off: 0,
            records: 0,
            tags: Vec::new(),
            len: 0,
        }
    }

    pub(super) fn width(&self) -> usize {
        self.shape.width()
    }

    pub(super) fn fixed(&self) -> Option<u32> {
        match self.capacity {
            Capacity::Grow => None,
            Capacity::Fixed(n) => Some(n),
        }
    }

    pub(super) fn limit(&self) -> u32 {
        self.fixed().unwrap_or(MAX_KEYS).min(MAX_KEYS)
    }

    /// Adopts `shape` if unset; errors if another one is set.
    #[inline]
    pub(super) fn use_shape(&mut self, shape: Shape) -> Result<(), TileError> {
        if self.shape == shape {
            return Ok(());
        }
        self.adopt_shape(shape)
    }

    #[cold]
    fn adopt_shape(&mut self, shape: Shape) -> Result<(), TileError> {
        if self.shape != Shape::Unset {
            return Err(TileError::KeyWidthMismatch {
                table: self.width(),
                key: shape.width(),
            });
        }
        debug_assert!(self.len == 0 && shape.width() <= MAX_KEY_WORDS);
        let (rec_len, cell) = match shape {
            Shape::Unset => return Ok(()),
            Shape::Raw { width } => (1, width),
            Shape::Tiled { tilings, cell } => (tilings, cell),
        };
        self.shape = shape;
        self.rec_len = rec_len;
        self.cell = cell;
        let words = 1 + cell + rec_len;
        self.stride = if words <= 16 {
            words.next_power_of_two()
        } else {
            words.div_ceil(16) * 16
        };
        self.bits = MIN_BITS;
        (self.slots, self.off) = aligned_words(self.stride << self.bits, EMPTY);
        self.tags = fresh_tags(1 << self.bits);
        Ok(())
    }

    /// The slot words.
    #[inline(always)]
    fn region(&self) -> &[u32] {
        &self.slots[self.off..]
    }

    /// Word offset of the record (indices) within a slot.
    #[inline(always)]
    fn idx_off(&self) -> usize {
        1 + self.cell
    }

    #[inline(always)]
    fn mask(&self) -> usize {
        (1usize << self.bits) - 1
    }

    /// The home slot of hash `h`: the top `bits` bits of [`finalize`](crate::hash::finalize)`(h)`.
    #[inline(always)]
    fn home(&self, h: u64) -> usize {
        (crate::hash::finalize(h) >> (64 - self.bits)) as usize
    }

    /// Where the control bytes place the cell of hash `h`, without reading any slot: `(home, slot, guess)`. For
    /// [`CANDIDATE`], `slot` is the first slot from home carrying the cell's tag with no free slot before it; for
    /// [`ABSENT`], the first free slot (whose row is all `EMPTY`); for [`UNKNOWN`], `home`.
    #[inline(always)]
    fn predict(&self, h: u64) -> (usize, usize, u8) {
        let f = crate::hash::finalize(h);
        let home = (f >> (64 - self.bits)) as usize;
        let window: &[u8; TAG_WINDOW] = self.tags[home..home + TAG_WINDOW]
            .try_into()
            .expect("window");
        let [l0, l1, l2, l3, l4, l5, l6, l7, h0, h1, h2, h3, h4, h5, h6, h7] = *window;
        let lo = u64::from_le_bytes([l0, l1, l2, l3, l4, l5, l6, l7]);
        let hi = u64::from_le_bytes([h0, h1, h2, h3, h4, h5, h6, h7]);
        // The first byte that is the cell's tag or free (the lowest flag of either test is exact, so is the
        // lowest of both), then which of the two it is.
        let tag = BYTES_LO * u64::from(tag_of(f));
        let free = BYTES_LO * u64::from(TAG_EMPTY);
        let fl = zero_bytes(lo ^ tag) | zero_bytes(lo ^ free);
        let fh = zero_bytes(hi ^ tag) | zero_bytes(hi ^ free);
        let k = if fl != 0 {
            fl.trailing_zeros() as usize / 8
        } else {
            8 + fh.trailing_zeros() as usize / 8
        };
        match window.get(k) {
            Some(&TAG_EMPTY) => (home, home + k, ABSENT),
            Some(_) => (home, home + k, CANDIDATE),
            None => (home, home, UNKNOWN),
        }
    }

    /// `Ok(slot)` if the cell is known, else `Err(free slot)`.
    #[inline]
    pub(super) fn find_record(&self, h: u64, cell: &[u32], probes: &mut u64) -> Result<u32, usize> {
        if self.slots.is_empty() {
            return Err(0);
        }
        let slots = self.region();
        let mask = self.mask();
        let mut pos = self.home(h);
        loop {
            let s = pos * self.stride;
            if slots[s] == EMPTY {
                return Err(pos);
            }
            if &slots[s + 1..s + 1 + self.cell] == cell {
                return Ok(pos as u32);
            }
            *probes += 1;
            pos = (pos + 1) & mask;
        }
    }

    /// Adds a record for an unknown cell, growing the map to keep its load at most 3/4 (1/2 while it has fewer
    /// than 2^16 slots: short probe runs matter more than memory for small tables); returns its slot.
    pub(super) fn insert_record(&mut self, h: u64, cell: &[u32], probes: &mut u64) -> u32 {
        let needed = u64::from(self.records) + 1;
        let quarters = if self.bits < 16 { 2 } else { 3 };
        if needed * 4 > (quarters << self.bits) {
            self.grow();
        }
        let mask = self.mask();
        let mut pos = self.home(h);
        while self.slots[self.off + pos * self.stride] != EMPTY {
            *probes += 1;
            pos = (pos + 1) & mask;
        }
        let s = self.off + pos * self.stride;
        self.slots[s] = 0;
        self.slots[s + 1..s + 1 + cell.len()].copy_from_slice(cell);
        self.tags[pos] = tag_of(crate::hash::finalize(h));
        self.records += 1;
        pos as u32
    }

    fn grow(&mut self) {
        let bits = self.bits + 1;
        let (new, off) = aligned_words(self.stride << bits, EMPTY);
        let old = std::mem::replace(&mut self.slots, new);
        let old_off = std::mem::replace(&mut self.off, off);
        let old_words = self.stride << self.bits;
        self.bits = bits;
        self.tags = fresh_tags(1 << bits);
        let mask = self.mask();
        for slot in old[old_off..old_off + old_words].chunks_exact(self.stride) {
            if slot[0] == EMPTY {
                continue;
            }
            let h = cell_hash(&slot[1..1 + self.cell]);
            let mut pos = self.home(h);
            while self.slots[self.off + pos * self.stride] != EMPTY {
                pos = (pos + 1) & mask;
            }
            let s = self.off + pos * self.stride;
            self.slots[s..s + self.stride].copy_from_slice(slot);
            self.tags[pos] = tag_of(crate::hash::finalize(h));
        }
    }

    /// The index of tiling `t` in the record at `slot` (`EMPTY` if unseen).
    #[inline(always)]
    pub(super) fn index_at(&self, slot: u32, t: usize) -> u32 {
        self.region()[slot as usize * self.stride + self.idx_off() + t]
    }

    /// Gives tiling `t` of the record at `slot` the next index (it must be unseen, and capacity checked).
    #[inline]
    pub(super) fn assign(&mut self, slot: u32, t: usize) -> u32 {
        let idx = self.len;
        let s = self.off + slot as usize * self.stride;
        let e = &mut self.slots[s + 1 + self.cell + t];
        debug_assert_eq!(*e, EMPTY);
        *e = idx;
        self.slots[s] += 1;
        self.len += 1;
        idx
    }

    pub(super) fn get_raw(&self, key: &[u32], probes: &mut u64) -> Option<u32> {
        if self.shape != (Shape::Raw { width: key.len() }) {
            return None;
        }
        let slot = self.find_record(cell_hash(key), key, probes).ok()?;
        Some(self.index_at(slot, 0)).filter(|&i| i != EMPTY)
    }

    pub(super) fn get_or_insert(
        &mut self,
        key: &[u32],
        probes: &mut u64,
    ) -> Result<u32, TileError> {
        self.use_shape(Shape::Raw { width: key.len() })?;
        let h = cell_hash(key);
        if let Ok(slot) = self.find_record(h, key, probes) {
            return Ok(self.index_at(slot, 0));
        }
        if self.len >= self.limit() {
            return Err(TileError::TableFull {
                capacity: u64::from(self.limit()),
            });
        }
        let slot = self.insert_record(h, key, probes);
        Ok(self.assign(slot, 0))
    }

    /// Every key, `width()` words each, in index order: indices are given out as
    /// `0, 1, 2, …`, so key `i` goes to words `i · width ..`. `None` if some index below
    /// `len` has no key (never the case; the caller then sorts [`Self::entries`]).
    pub(super) fn keys_in_index_order(&self) -> Option<Vec<i32>> {
        let kw = self.width();
        let mut keys = vec![0i32; self.len as usize * kw];
        if self.slots.is_empty() || kw == 0 {
            return (self.len == 0).then_some(keys);
        }
        let words = self.stride << self.bits;
        let io = self.idx_off();
        let tiled = matches!(self.shape, Shape::Tiled { .. });
        let mut filled = 0usize;
        for slot in self.region()[..words].chunks_exact(self.stride) {
            if slot[0] == EMPTY {
                continue;
            }
            let cell = &slot[1..1 + self.cell];
            for (t, &idx) in slot[io..io + self.rec_len].iter().enumerate() {
                if idx == EMPTY {
                    continue;
                }
                let key = keys.get_mut(idx as usize * kw..(idx as usize + 1) * kw)?;
                let rest = if tiled {
                    key[0] = t as i32;
                    &mut key[1..]
                } else {
                    &mut key[..]
                };
                for (k, &w) in rest.iter_mut().zip(cell) {
                    *k = w as i32;
                }
                filled += 1;
            }
        }
        (filled == self.len as usize).then_some(keys)
    }

    /// Every key with its index (unordered).
    pub(super) fn entries(&self) -> Vec<(u32, Vec<i32>)> {
        let mut out = Vec::with_capacity(self.len as usize);
        if self.slots.is_empty() {
            return out;
        }
        let words = self.stride << self.bits;
        let io = self.idx_off();
        for slot in self.region()[..words].chunks_exact(self.stride) {
            if slot[0] == EMPTY {
                continue;
            }
            let cell = slot[1..1 + self.cell].iter().map(|&w| w as i32);
            for (t, &idx) in slot[io..io + self.rec_len].iter().enumerate() {
                if idx == EMPTY {
                    continue;
                }
                let key: Vec<i32> = match self.shape {
                    Shape::Tiled { .. } => std::iter::once(t as i32).chain(cell.clone()).collect(),
                    _ => cell.clone().collect(),
                };
                out.push((idx, key));
            }
        }
        out
    }

    /// Looks up the tiles of one group of a coder (general path: any key width, one tiling at a time); `out` gets
    /// an index or `EMPTY` per tiling. Returns the number of `EMPTY` entries.
    pub(super) fn lookup_batch(&self, batch: &Batch<'_>, out: &mut [u32], probes: &mut u64) -> u32 {
        self.lookup_batch_any(batch, out, probes)
    }

    /// Whether the slot at `pos` holds `cell`.
    #[inline(always)]
    fn holds<const C: usize>(&self, pos: usize, cell: &[u32; C]) -> bool {
        let s = pos * self.stride + 1;
        let stored: &[u32; C] = self.region()[s..s + C].try_into().expect("cell width");
        stored.iter().zip(cell).fold(0, |acc, (a, b)| acc | (a ^ b)) == 0
    }

    /// The slot to read `cell`'s indices from, given its home slot `home` and that slot's first word `head`: the
    /// cell's own slot, or the free slot that ends its probe run if it is absent (a free slot's row is all
    /// `EMPTY`), and whether it was found.
    #[inline(always)]
    fn resolve<const C: usize>(
        &self,
        home: usize,
        head: u32,
        cell: &[u32; C],
        probes: &mut u64,
    ) -> (usize, bool) {
        if head == EMPTY {
            return (home, false);
        }
        let mask = self.mask();
        let mut pos = home;
        loop {
            if self.holds(pos, cell) {
                return (pos, true);
            }
            *probes += 1;
            pos = (pos + 1) & mask;
            if self.region()[pos * self.stride] == EMPTY {
                return (pos, false);
            }
        }
    }

    /// Whether the record at `slot` has an index for every tiling.
    #[inline(always)]
    fn complete_at(&self, slot: usize) -> bool {
        self.region()[slot * self.stride] as usize == self.rec_len
    }

    /// The slot to read a cell's indices from and whether the cell is there, from its [`predict`](Self::predict)ion:
    /// a candidate is checked by comparing the full key; a wrong or missing guess falls back to probing the slots
    /// from home. Counts the probes (slots examined beyond home), whichever way the slot is found.
    #[inline(always)]
    fn confirm<const C: usize>(
        &self,
        (home, slot, guess): (usize, usize, u8),
        cell: &[u32; C],
        probes: &mut u64,
    ) -> (usize, bool) {
        match guess {
            CANDIDATE if self.holds(slot, cell) => {
                *probes += (slot - home) as u64;
                (slot, true)
            }
            ABSENT => {
                *probes += (slot - home) as u64;
                (slot, false)
            }
            _ => self.resolve(home, self.region()[home * self.stride], cell, probes),
        }
    }

    /// The coder's fast path: looks up the `out.len()` tilings of one group (cell width `C`, at most 6
    /// coordinates); `out` gets an index or `EMPTY` per tiling. Returns the number of `EMPTY` entries.
    ///
    /// Per chunk of up to 32 tilings, the cell of each tiling is named by the mask of the coordinates that moved
    /// up. For every distinct cell, the control bytes (a small array, usually cached) give the slot that holds it
    /// or the free slot that proves it absent; every tiling's index is read from that slot, and only then are the
    /// keys compared. So no load of the big slot array waits for another: the cache and TLB misses of one input
    /// overlap. A guess that the key comparison rejects (a tag shared by two cells) is redone by probing.
    #[inline(always)]
    pub(crate) fn lookup_cells<const C: usize>(
        &self,
        cells: &Cells<'_, C>,
        out: &mut [u32],
        probes: &mut u64,
    ) -> u32 {
        let n = out.len();
        debug_assert!(n == self.rec_len && C == self.cell && cells.dims <= 6);
        let mut misses = 0;
        for (c, out) in out.chunks_mut(CHUNK).enumerate() {
            let t0 = c * CHUNK;
            misses += match cells.dims {
                1 => self.chunk_1d(cells, t0, n, out, probes),
                _ if cells.nested => self.chunk_nested(cells, t0, out, probes),
                0..=4 => self.chunk_nd::<C, 16>(cells, t0, n, out, probes),
                _ => self.chunk_nd::<C, 64>(cells, t0, n, out, probes),
            };
        }
        misses
    }

    /// [`lookup_cells`](Self::lookup_cells) for one coordinate: two cells, the output a blend of two rows.
    #[inline(always)]
    fn chunk_1d<const C: usize>(
        &self,
        cells: &Cells<'_, C>,
        t0: usize,
        n: usize,
        out: &mut [u32],
        probes: &mut u64,
    ) -> u32 {
        let len = out.len();
        let stride = self.stride;
        let io = 1 + C;
        let region = self.region();
        let col = &cells.offsets[t0..t0 + len];
        let thr = cells.thr[0];
        // Offsets cover 0..n, so the upper cell is used unless the threshold is out of reach.
        let upper = (thr as usize) < n;
        let g0 = self.predict(cells.h);
        let g1 = self.predict(cells.hash(1));
        let row = |p: usize| &region[p * stride + io + t0..][..len];
        let identity = cells.identity;
        blend(out, col, thr, t0, identity, row(g0.1), row(g1.1));
        let (p0, found0) = self.confirm(g0, &cells.cell(0), probes);
        let (p1, found1) = if upper {
            self.confirm(g1, &cells.cell(1), probes)
        } else {
            (g1.1, true)
        };
        if p0 != g0.1 || p1 != g1.1 {
            blend(out, col, thr, t0, identity, row(p0), row(p1));
        }
        misses(
            found0 && found1 && self.complete_at(p0) && (!upper || self.complete_at(p1)),
            out,
        )
    }

    /// [`lookup_cells`](Self::lookup_cells) when every coordinate's offsets are `0, 1, 2, …`: coordinate `j` moves
    /// in the tilings `t >= thr[j]`, so, with the coordinates in increasing order of threshold, the chunk splits
    /// into at most `dims + 1` runs of consecutive tilings, the `k`-th run having moved the first `k`
    /// coordinates. Each run's cell is placed and confirmed as in [`chunk_nd`](Self::chunk_nd) (the same probes
    /// are counted) and its indices copied as one slice.
    #[inline(always)]
    fn chunk_nested<const C: usize>(
        &self,
        cells: &Cells<'_, C>,
        t0: usize,
        out: &mut [u32],
        probes: &mut u64,
    ) -> u32 {
        let end = t0 + out.len();
        let row_at = |p: usize| p * self.stride + 1 + C;
        let region = self.region();
        let dims = cells.dims.min(C);
        let mut order = [0usize; C];
        for (j, o) in order.iter_mut().enumerate() {
            *o = j;
        }
        let order = &mut order[..dims];
        order.sort_unstable_by_key(|&j| cells.thr[j]);
        let (mut bits, mut h, mut lo, mut complete) = (0usize, cells.h, t0, true);
        for k in 0..=dims {
            let hi = order
                .get(k)
                .map_or(end, |&j| (cells.thr[j] as usize).clamp(t0, end));
            if hi > lo {
                let (p, found) = self.confirm(self.predict(h), &cells.cell(bits), probes);
                complete &= found && self.complete_at(p);
                out[lo - t0..hi - t0].copy_from_slice(&region[row_at(p) + lo..row_at(p) + hi]);
                lo = hi;
            }
            if let Some(&j) = order.get(k) {
                bits |= 1 << j;
                h = h.wrapping_add(cells.dh[j % C]);
            }
        }
        misses(complete, out)
    }

    /// [`lookup_cells`](Self::lookup_cells) for 0 to 6 coordinates (`M` = 2^coordinates, rounded up to 16 or 64).
    #[inline(always)]
    fn chunk_nd<const C: usize, const M: usize>(
        &self,
        cells: &Cells<'_, C>,
        t0: usize,
        n: usize,
        out: &mut [u32],
        probes: &mut u64,
    ) -> u32 {
        let len = out.len();
        let stride = self.stride;
        let io = 1 + C;
        let region = self.region();
        // 1. The tilings of each cell as bit sets (splitting the chunk by each coordinate in turn) with the cells'
        // hashes, and each tiling's cell (the mask of its moved coordinates) as bytes.
        let mut sets = [0u32; M];
        let mut hashes = [0u64; M];
        let mut mask_words = [0u64; CHUNK / 8];
        sets[0] = u32::MAX >> (CHUNK - len);
        hashes[0] = cells.h;
        for j in 0..cells.dims {
            let b = cells.moved(j, t0, len, n);
            let dh = cells.dh[j % C];
            let bit = 1usize << j;
            for m in 0..bit {
                let s = sets[m & (M - 1)];
                sets[(m | bit) & (M - 1)] = s & b;
                sets[m & (M - 1)] = s & !b;
                hashes[(m | bit) & (M - 1)] = hashes[m & (M - 1)].wrapping_add(dh);
            }
            for (k, w) in mask_words.iter_mut().enumerate() {
                *w |= SPREAD[(b >> (8 * k)) as usize & 0xFF] << j;
            }
        }
        let mut masks = [0u8; CHUNK];
        for (m, w) in masks.chunks_exact_mut(8).zip(mask_words) {
            m.copy_from_slice(&w.to_le_bytes());
        }
        let present = sets
            .iter()
            .enumerate()
            .fold(0u64, |p, (m, &s)| p | (u64::from(s != 0) << m));
        // 2. Where every cell is, from the control bytes only.
        let mut slot = [0usize; M];
        let mut check = 0u64;
        let mut unknown = 0u64;
        let mut absent = 0u64;
        let mut bits = present;
        while bits != 0 {
            let m = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let (home, s, g) = self.predict(hashes[m]);
            slot[m] = s;
            *probes += (s - home) as u64;
            check |= u64::from(g == CANDIDATE) << m;
            absent |= u64::from(g == ABSENT) << m;
            unknown |= u64::from(g == UNKNOWN) << m;
        }
        let mut complete = absent == 0;
        // 3. Every tiling's index, read from its cell's slot (a free slot's row is all `EMPTY`).
        self.gather::<C, M>(out, &masks, &slot, present & !absent, t0);
        // 4. The keys of the candidates.
        let mut bits = check;
        while bits != 0 {
            let m = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let s = slot[m];
            if self.holds(s, &cells.cell(m)) {
                complete &= self.complete_at(s);
            } else {
                unknown |= 1 << m;
            }
        }
        // 5. Rare: the cells the control bytes did not place, by probing.
        if unknown != 0 {
            let mut bits = unknown;
            while bits != 0 {
                let m = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let home = self.home(hashes[m]);
                *probes -= (slot[m] - home) as u64;
                let (p, found) = self.resolve(home, region[home * stride], &cells.cell(m), probes);
                complete &= found && self.complete_at(p);
                let row = &region[p * stride + io + t0..][..len];
                let mut set = sets[m];
                while set != 0 {
                    let i = set.trailing_zeros() as usize;
                    set &= set - 1;
                    out[i] = row[i];
                }
            }
        }
        misses(complete, out)
    }

    /// `out[i]` = entry `t0 + i` of the row of the slot `slot[masks[i]]`, for the cells in `present`; `EMPTY` for
    /// the other cells of a whole chunk (the caller leaves out the absent ones, whose slot is free).
    #[inline(always)]
    fn gather<const C: usize, const M: usize>(
        &self,
        out: &mut [u32],
        masks: &[u8; CHUNK],
        slot: &[usize; M],
        present: u64,
        t0: usize,
    ) {
        let stride = self.stride;
        let io = 1 + C;
        let region = self.region();
        if let Ok(out) = <&mut [u32; CHUNK]>::try_from(&mut *out) {
            // A whole chunk: one bounds check per row, none per tiling, and no branch on the data.
            let mut rows: [&[u32; CHUNK]; M] = [&[EMPTY; CHUNK]; M];
            let mut bits = present;
            while bits != 0 {
                let m = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let r = slot[m] * stride + io + t0;
                rows[m] = region[r..r + CHUNK].try_into().expect("chunk");
            }
            for i in 0..CHUNK {
                out[i] = rows[masks[i] as usize & (M - 1)][i];
            }
        } else {
            for (i, (o, &m)) in out.iter_mut().zip(masks).enumerate() {
                *o = region[slot[m as usize & (M - 1)] * stride + io + t0 + i];
            }
        }
    }

    /// Any key width: one tiling at a time.
    fn lookup_batch_any(&self, batch: &Batch<'_>, out: &mut [u32], probes: &mut u64) -> u32 {
        let mut cell = [0u32; MAX_KEY_WORDS];
        let mut misses = 0;
        for (t, o) in out.iter_mut().enumerate() {
            let bits = batch.mask(t);
            batch.cell(bits, &mut cell);
            let rec = self.find_record(batch.cell_hash(bits), &cell[..self.cell], probes);
            *o = match rec {
                Ok(slot) => self.index_at(slot, t),
                Err(_) => EMPTY,
            };
            misses += u32::from(*o == EMPTY);
        }
        misses
    }

    /// Inserts the tiles of `batch` whose `out` entry is `EMPTY`, in tiling order (capacity already checked).
    pub(super) fn insert_batch(&mut self, batch: &Batch<'_>, out: &mut [u32], probes: &mut u64) {
        let mut cell = [0u32; MAX_KEY_WORDS];
        for (t, o) in out.iter_mut().enumerate() {
            if *o != EMPTY {
                continue;
            }
            let bits = batch.mask(t);
            batch.cell(bits, &mut cell);
            let cell = &cell[..self.cell];
            let h = batch.cell_hash(bits);
            let rec = match self.find_record(h, cell, probes) {
                Ok(r) => r,
                Err(_) => self.insert_record(h, cell, probes),
            };
            *o = self.assign(rec, t);
        }
    }
}
