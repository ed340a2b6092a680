//! [`IndexTable`]: maps the exact key of a tile to a weight index, and never lets two keys share one.

use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, TileError};
use crate::hash::{
    hash_words, multiplier, unh_hash_words, unh_random_table, MAX_KEY_WORDS, UNH_INCREMENT,
};

/// Slot marker of an empty slot of the exact table.
const EMPTY: u32 = u32::MAX;
/// Most keys an exact table can hold (indices `0..MAX_KEYS`; `u32::MAX` marks "empty").
pub const MAX_KEYS: u32 = u32::MAX - 1;
/// Log2 of the number of slots of a new exact table.
const MIN_BITS: u32 = 4;
/// Version of the saved format.
const FORMAT: u32 = 1;

/// How many keys an exact table may hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Capacity {
    /// No limit but memory (and [`MAX_KEYS`]): the table and the weights grow as new tiles are seen.
    Grow,
    /// At most this many keys. A call that would add a key beyond it fails with [`TileError::TableFull`] and adds
    /// none: nothing is ever merged or hashed modulo the size.
    Fixed(u32),
}

/// What a hashed ([`Scheme::Unh`]) table does when a new key's slot holds another key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum OnCollision {
    /// Return [`TileError::HashCollision`]: a key lives in its home slot or not at all.
    Refuse,
    /// Probe on with Sutton's odd step `1 + 2 · h'` (`h'` = the UNH hash modulo `(2^31 − 1) / 4`), comparing full
    /// keys, until the key or a free slot is found; [`TileError::TableFull`] after `memory_size` probes. With a
    /// power-of-two `memory_size` the step visits every slot.
    Probe,
}

/// Configuration of a Miller–Glanz / UNH hashed table (tiles v2's `collision_table`, with full keys).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct UnhConfig {
    /// Number of slots, which is also the number of weights: indices are in `0..memory_size`. Default `1 << 20`
    /// (keepaway's `RL_MEMORY_SIZE`).
    pub memory_size: u32,
    /// Seed of the random table ([`unh_random_table`](crate::hash::unh_random_table)). Default 0.
    pub seed: u64,
    /// Policy for a new key whose slot is taken. Default [`OnCollision::Probe`].
    pub on_collision: OnCollision,
}

impl Default for UnhConfig {
    fn default() -> Self {
        Self {
            memory_size: 1 << 20,
            seed: 0,
            on_collision: OnCollision::Probe,
        }
    }
}

/// How an [`IndexTable`] turns keys into indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Scheme {
    /// Exact, dense: a new key gets the next index (0, 1, 2, … in first-seen order), like tiles3's `IHT`.
    Dense(Capacity),
    /// Miller–Glanz / UNH hashing: the index is the key's slot in a table of `memory_size` slots, as in Sutton's
    /// tiles v2 and keepaway, but full keys are stored and compared, so a collision is detected and handled by
    /// the [`OnCollision`] policy instead of silently sharing a weight.
    Unh(UnhConfig),
}

/// Counters of an [`IndexTable`], the analogue of tiles v2's `calls` / `collisions`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TableStats {
    /// Keys stored.
    pub keys: u32,
    /// Most keys the table may hold (`None` for [`Capacity::Grow`]).
    pub capacity: Option<u32>,
    /// Keys looked up, read-only lookups included.
    pub lookups: u64,
    /// Slots examined beyond each key's home slot. These are probing steps, never shared weights: every key has
    /// its own index.
    pub probes: u64,
    /// New keys refused ([`TileError::TableFull`] or [`TileError::HashCollision`]).
    pub refused: u64,
}

/// A map from the exact key of a tile to its weight index. Two different keys never get the same index.
///
/// The dense scheme stores, per cell (a tile's coordinates, group and integers), one slot holding the cell and a
/// record of `tilings` indices, so that all tilings of an input that share a cell cost one probe. Memory is one
/// slot of `1 + cell words + tilings` words (rounded up to whole 64-byte lines) per map entry, the map being kept
/// at most 3/4 full (1/2 while small): about 190 bytes per cell for 32 tilings.
///
/// Keys are fixed-width lists of 32-bit words; the table adopts the width of the first key it sees and refuses
/// other widths with [`TileError::KeyWidthMismatch`]. A [`TileCoder`](crate::TileCoder) produces keys of
/// [`key_width`](crate::TileCoder::key_width) words and writes indices through the table; the raw-key methods
/// ([`get`](Self::get), [`get_or_insert`](Self::get_or_insert)) serve other uses and tests.
///
/// # Saving
/// The table implements `Serialize` / `Deserialize`. The saved form holds the scheme, the key width, the keys (in
/// index order for [`Scheme::Dense`], with their slots for [`Scheme::Unh`]) and the counters, all in fixed-width
/// integers (`u32`, `i32`, `u64`): it does not depend on the platform's `usize`, on hash-map iteration order or on
/// the in-memory hash. Loading checks the data and rebuilds the slots, so `load(save(t))` gives every key the
/// index it had.
///
/// # Example
/// ```
/// use tilecoding::{Capacity, IndexTable, TileError};
/// let mut table = IndexTable::new(Capacity::Fixed(2));
/// assert_eq!(table.get_or_insert(&[0, 7])?, 0);
/// assert_eq!(table.get_or_insert(&[1, 7])?, 1);
/// assert_eq!(table.get_or_insert(&[0, 7])?, 0);
/// assert_eq!(table.get_or_insert(&[2, 7]), Err(TileError::TableFull { capacity: 2 }));
/// assert_eq!(table.get(&[2, 7]), None);
/// # Ok::<(), TileError>(())
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(into = "SavedTable", try_from = "SavedTable")]
pub struct IndexTable {
    inner: Inner,
    lookups: AtomicU64,
    probes: AtomicU64,
    refused: u64,
}

#[derive(Clone, Debug)]
enum Inner {
    Dense(Dense),
    Unh(Unh),
}

impl Clone for IndexTable {
    fn clone(&self) -> Self {
        Self {
            inner: self.inner.clone(),
            lookups: AtomicU64::new(self.lookups.load(Ordering::Relaxed)),
            probes: AtomicU64::new(self.probes.load(Ordering::Relaxed)),
            refused: self.refused,
        }
    }
}

impl Default for IndexTable {
    /// A growable exact table.
    fn default() -> Self {
        Self::new(Capacity::Grow)
    }
}

/// # Construction
impl IndexTable {
    /// An exact, dense table with the given capacity policy. Memory is taken as keys arrive, whatever the policy.
    #[must_use]
    pub fn new(capacity: Capacity) -> Self {
        Self::from_inner(Inner::Dense(Dense::new(capacity)))
    }

    /// An exact, dense table that refuses a key beyond `capacity` keys ([`Capacity::Fixed`]).
    #[must_use]
    pub fn with_capacity(capacity: u32) -> Self {
        Self::new(Capacity::Fixed(capacity))
    }

    /// An exact, dense table without a limit ([`Capacity::Grow`]).
    #[must_use]
    pub fn growable() -> Self {
        Self::new(Capacity::Grow)
    }

    /// A Miller–Glanz / UNH hashed table of `config.memory_size` slots, with full-key collision detection.
    ///
    /// # Errors
    /// [`ConfigError::ZeroSize`] if `memory_size` is 0.
    pub fn unh(config: UnhConfig) -> Result<Self, ConfigError> {
        if config.memory_size == 0 {
            return Err(ConfigError::ZeroSize);
        }
        Ok(Self::from_inner(Inner::Unh(Unh::new(config))))
    }

    /// A table of the given scheme.
    ///
    /// # Errors
    /// As [`unh`](Self::unh).
    pub fn with_scheme(scheme: Scheme) -> Result<Self, ConfigError> {
        match scheme {
            Scheme::Dense(c) => Ok(Self::new(c)),
            Scheme::Unh(u) => Self::unh(u),
        }
    }

    fn from_inner(inner: Inner) -> Self {
        Self {
            inner,
            lookups: AtomicU64::new(0),
            probes: AtomicU64::new(0),
            refused: 0,
        }
    }
}

/// # Queries
impl IndexTable {
    /// The scheme the table was built with.
    #[must_use]
    pub fn scheme(&self) -> Scheme {
        match &self.inner {
            Inner::Dense(d) => Scheme::Dense(d.capacity),
            Inner::Unh(u) => Scheme::Unh(u.config),
        }
    }

    /// Number of keys stored.
    #[must_use]
    pub fn len(&self) -> u32 {
        match &self.inner {
            Inner::Dense(d) => d.len,
            Inner::Unh(u) => u.len,
        }
    }

    /// Whether no key is stored.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of weights a learner needs so that every index the table can return is in range: the number of
    /// keys for a dense table (indices are `0..len`), `memory_size` for a hashed one.
    #[must_use]
    pub fn index_bound(&self) -> u32 {
        match &self.inner {
            Inner::Dense(d) => d.len,
            Inner::Unh(u) => u.config.memory_size,
        }
    }

    /// Words per key, once the first key has been stored (`None` before).
    #[must_use]
    pub fn key_width(&self) -> Option<usize> {
        let w = match &self.inner {
            Inner::Dense(d) => d.width(),
            Inner::Unh(u) => u.key_width,
        };
        (w > 0).then_some(w)
    }

    /// The counters.
    #[must_use]
    pub fn stats(&self) -> TableStats {
        let (keys, capacity) = match &self.inner {
            Inner::Dense(d) => (d.len, d.fixed()),
            Inner::Unh(u) => (u.len, Some(u.config.memory_size)),
        };
        TableStats {
            keys,
            capacity,
            lookups: self.lookups.load(Ordering::Relaxed),
            probes: self.probes.load(Ordering::Relaxed),
            refused: self.refused,
        }
    }

    /// Sets the lookup, probe and refusal counters to zero (the keys stay).
    pub fn reset_stats(&mut self) {
        *self.lookups.get_mut() = 0;
        *self.probes.get_mut() = 0;
        self.refused = 0;
    }

    /// Removes every key and frees the memory; the scheme stays, the key width is forgotten.
    pub fn clear(&mut self) {
        match &mut self.inner {
            Inner::Dense(d) => *d = Dense::new(d.capacity),
            Inner::Unh(u) => *u = Unh::new(u.config),
        }
    }

    /// The index of raw key `key`, or `None` if it was never inserted (nothing is inserted).
    ///
    /// The raw-key methods serve tables used without a [`TileCoder`](crate::TileCoder): a dense table that a coder
    /// filled splits its keys into tiling number and cell, and answers through the coder's methods (here it
    /// returns `None`).
    #[must_use]
    pub fn get(&self, key: &[i32]) -> Option<u32> {
        let words = to_words(key)?;
        let words = &words[..key.len()];
        let mut probes = 0;
        let found = match &self.inner {
            Inner::Dense(d) => d.get_raw(words, &mut probes),
            Inner::Unh(u) => {
                if u.key_width != key.len() {
                    return None;
                }
                u.find(words, &mut probes).ok()
            }
        };
        self.count_shared(1, probes);
        found
    }

    /// The index of `key`, inserting it if it is new.
    ///
    /// # Errors
    /// [`TileError::TableFull`], [`TileError::HashCollision`] (hashed table with [`OnCollision::Refuse`]),
    /// [`TileError::KeyWidthMismatch`] (a key of another width than the stored ones, or longer than
    /// [`MAX_KEY_WORDS`]).
    pub fn get_or_insert(&mut self, key: &[i32]) -> Result<u32, TileError> {
        let words = to_words(key).ok_or(TileError::KeyWidthMismatch {
            table: MAX_KEY_WORDS,
            key: key.len(),
        })?;
        let words = &words[..key.len()];
        *self.lookups.get_mut() += 1;
        let mut probes = 0;
        let result = match &mut self.inner {
            Inner::Dense(d) => d.get_or_insert(words, &mut probes),
            Inner::Unh(u) => u.get_or_insert(words, &mut probes, None),
        };
        *self.probes.get_mut() += probes;
        if matches!(
            result,
            Err(TileError::TableFull { .. } | TileError::HashCollision { .. })
        ) {
            self.refused += 1;
        }
        result
    }

    /// Every stored key with its index, in increasing index order.
    #[must_use]
    pub fn entries(&self) -> Vec<(u32, Vec<i32>)> {
        let mut out: Vec<(u32, Vec<i32>)> = match &self.inner {
            Inner::Dense(d) => d.entries(),
            Inner::Unh(u) => u
                .occupied()
                .map(|(i, k)| (i, k.iter().map(|&w| w as i32).collect()))
                .collect(),
        };
        out.sort_unstable_by_key(|e| e.0);
        out
    }

    #[inline]
    fn count_shared(&self, lookups: u64, probes: u64) {
        self.lookups.fetch_add(lookups, Ordering::Relaxed);
        if probes > 0 {
            self.probes.fetch_add(probes, Ordering::Relaxed);
        }
    }
}

fn to_words(key: &[i32]) -> Option<[u32; MAX_KEY_WORDS]> {
    if key.len() > MAX_KEY_WORDS {
        return None;
    }
    let mut words = [0u32; MAX_KEY_WORDS];
    for (w, &k) in words.iter_mut().zip(key) {
        *w = k as u32;
    }
    Some(words)
}

// ---------------------------------------------------------------------------------------------------------------
// The coder's batched path.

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

/// A [`Batch`] whose slices have been converted to arrays of the key width `K`, so that the per-tiling work is
/// straight-line code on registers.
struct FixedBatch<'a, const K: usize> {
    base: &'a [u32; K],
    h_base: u64,
    offsets: &'a [u32],
    thr: &'a [u32; K],
    dw: &'a [u32; K],
    dh: &'a [u64; K],
    /// The key word of the only coordinate, if there is exactly one (a 1-D group): then masks are 0 or one bit and
    /// the lookup takes a shorter path.
    single: Option<usize>,
}

impl<'a, const K: usize> FixedBatch<'a, K> {
    #[inline(always)]
    fn new(b: &Batch<'a>) -> Self {
        let thr: &[u32; K] = b.thr.try_into().expect("key width");
        let mut coords = (1..K).filter(|&w| thr[w] != u32::MAX);
        let single = match (coords.next(), coords.next()) {
            (Some(w), None) => Some(w),
            _ => None,
        };
        Self {
            base: b.base.try_into().expect("key width"),
            h_base: b.h_base,
            offsets: b.offsets,
            thr,
            dw: b.dw.try_into().expect("key width"),
            dh: b.dh.try_into().expect("key width"),
            single,
        }
    }

    /// For the tilings `t0..t0 + masks.len()`: bit `w - 1` of a mask is set if key word `w` of that tiling is
    /// its base word plus `dw[w]`. Column-wise, so that it runs on vector instructions.
    #[inline(always)]
    fn masks(&self, t0: usize, masks: &mut [u8]) {
        let n = self.offsets.len() / K;
        for w in 1..K {
            let thr = self.thr[w];
            if thr == u32::MAX {
                continue;
            }
            let col = &self.offsets[w * n + t0..w * n + t0 + masks.len()];
            for (m, &o) in masks.iter_mut().zip(col) {
                *m |= u8::from(o >= thr) << (w - 1);
            }
        }
    }

    #[inline(always)]
    fn cell_hash(&self, bits: u8) -> u64 {
        let mut h = self.h_base;
        for w in 1..K {
            let m = u64::from((bits >> (w - 1)) & 1).wrapping_neg();
            h = h.wrapping_add(self.dh[w] & m);
        }
        h
    }

    /// The cell (key words 1..K) in the first `K - 1` entries; the last entry is 0.
    #[inline(always)]
    fn cell(&self, bits: u8) -> [u32; K] {
        let mut cell = [0u32; K];
        for w in 1..K {
            let m = u32::from((bits >> (w - 1)) & 1).wrapping_neg();
            cell[w - 1] = self.base[w].wrapping_add(self.dw[w] & m);
        }
        cell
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

    /// As [`FixedBatch::masks`], for one tiling.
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
const CHUNK: usize = 32;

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
                let mut key = [0u32; MAX_KEY_WORDS];
                let kw = batch.base.len();
                let mut misses = 0;
                for (t, o) in out.iter_mut().enumerate() {
                    batch.key(t, &mut key);
                    *o = u.find(&key[..kw], &mut probes).unwrap_or(EMPTY);
                    misses += u32::from(*o == EMPTY);
                }
                misses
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
                let mut key = [0u32; MAX_KEY_WORDS];
                let kw = batch.base.len();
                let mut misses = 0;
                for (t, o) in out.iter_mut().enumerate() {
                    batch.key(t, &mut key);
                    *o = u.find(&key[..kw], &mut probes).unwrap_or(EMPTY);
                    misses += u32::from(*o == EMPTY);
                }
                misses
            }
        };
        *self.lookups.get_mut() += out.len() as u64;
        *self.probes.get_mut() += probes;
        Ok(misses)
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

    /// Inserts the keys of `batch` whose entry in `out` is `u32::MAX` (unseen), after [`reserve_new`]. For a hashed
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
    slots: Vec<u32>,
}

// ---------------------------------------------------------------------------------------------------------------
// Exact dense table.
//
// Keys are split into a tiling number `t` (word 0) and a cell (the other words). A hash map with open addressing
// and linear probing maps each cell to a slot that holds the cell and its record of `tilings` indices, one per
// tiling (u32::MAX = unseen). All tilings of a cell share one slot, so the tiles of one input touch only as many
// slots as it has distinct cells (at most `dims + 1` with uniform offsets, at most 2^dims in general, 2 per 1-D
// group) instead of one random slot per tiling. Keys used through the raw-key methods are cells of a one-tiling
// record.

/// How keys split into tiling number and cell, fixed by the first use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shape {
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
    fn width(self) -> usize {
        match self {
            Shape::Unset => 0,
            Shape::Raw { width } => width,
            Shape::Tiled { cell, .. } => cell + 1,
        }
    }
}

#[derive(Debug, Clone)]
struct Dense {
    capacity: Capacity,
    shape: Shape,
    /// Record length (tilings, or 1 for raw keys).
    rec_len: usize,
    /// Words per cell.
    cell: usize,
    /// Words per slot: the fill count (or `EMPTY` for a free slot), the cell, the record of `rec_len` indices,
    /// rounded up to a power of two (up to 16 words) or to whole 64-byte lines.
    stride: usize,
    /// The map has `1 << bits` slots.
    bits: u32,
    /// Slot storage; slot 0 starts at word `off`, chosen so that slots are aligned to 64 bytes.
    slots: Vec<u32>,
    off: usize,
    records: u32,
    /// `rec_len` times `EMPTY`: the row of an unknown cell.
    empty_row: Vec<u32>,
    len: u32,
}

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
fn cell_hash(cell: &[u32]) -> u64 {
    cell.iter().enumerate().fold(hash_words([]), |h, (i, &w)| {
        h.wrapping_add(multiplier(i + 1).wrapping_mul(crate::hash::widen(w)))
    })
}

/// Marks "no record" in the per-call record lists.
const NO_RECORD: u32 = u32::MAX;

impl Dense {
    fn new(capacity: Capacity) -> Self {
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
            empty_row: Vec::new(),
            len: 0,
        }
    }

    fn width(&self) -> usize {
        self.shape.width()
    }

    fn fixed(&self) -> Option<u32> {
        match self.capacity {
            Capacity::Grow => None,
            Capacity::Fixed(n) => Some(n),
        }
    }

    fn limit(&self) -> u32 {
        self.fixed().unwrap_or(MAX_KEYS).min(MAX_KEYS)
    }

    /// Adopts `shape` if unset; errors if another one is set.
    #[inline]
    fn use_shape(&mut self, shape: Shape) -> Result<(), TileError> {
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
        self.empty_row = vec![EMPTY; rec_len];
        self.cell = cell;
        let words = 1 + cell + rec_len;
        self.stride = if words <= 16 {
            words.next_power_of_two()
        } else {
            words.div_ceil(16) * 16
        };
        self.bits = MIN_BITS;
        (self.slots, self.off) = aligned_words(self.stride << self.bits, EMPTY);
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

    /// `Ok(slot)` if the cell is known, else `Err(free slot)`.
    #[inline]
    fn find_record(&self, h: u64, cell: &[u32], probes: &mut u64) -> Result<u32, usize> {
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
    fn insert_record(&mut self, h: u64, cell: &[u32], probes: &mut u64) -> u32 {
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
        let mask = self.mask();
        for slot in old[old_off..old_off + old_words].chunks_exact(self.stride) {
            if slot[0] == EMPTY {
                continue;
            }
            let mut pos = self.home(cell_hash(&slot[1..1 + self.cell]));
            while self.slots[self.off + pos * self.stride] != EMPTY {
                pos = (pos + 1) & mask;
            }
            let s = self.off + pos * self.stride;
            self.slots[s..s + self.stride].copy_from_slice(slot);
        }
    }

    /// The index of tiling `t` in the record at `slot` (`EMPTY` if unseen).
    #[inline(always)]
    fn index_at(&self, slot: u32, t: usize) -> u32 {
        self.region()[slot as usize * self.stride + self.idx_off() + t]
    }

    /// Gives tiling `t` of the record at `slot` the next index (it must be unseen, and capacity checked).
    #[inline]
    fn assign(&mut self, slot: u32, t: usize) -> u32 {
        let idx = self.len;
        let s = self.off + slot as usize * self.stride;
        let e = &mut self.slots[s + 1 + self.cell + t];
        debug_assert_eq!(*e, EMPTY);
        *e = idx;
        self.slots[s] += 1;
        self.len += 1;
        idx
    }

    /// Whether every tiling of the record at `slot` has an index.
    #[inline(always)]
    fn is_complete(&self, slot: u32) -> bool {
        slot != NO_RECORD && self.region()[slot as usize * self.stride] as usize == self.rec_len
    }

    fn get_raw(&self, key: &[u32], probes: &mut u64) -> Option<u32> {
        if self.shape != (Shape::Raw { width: key.len() }) {
            return None;
        }
        let slot = self.find_record(cell_hash(key), key, probes).ok()?;
        Some(self.index_at(slot, 0)).filter(|&i| i != EMPTY)
    }

    fn get_or_insert(&mut self, key: &[u32], probes: &mut u64) -> Result<u32, TileError> {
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

    /// Every key with its index (unordered).
    fn entries(&self) -> Vec<(u32, Vec<i32>)> {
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

    /// Looks up the tiles of one group of a coder; `out` gets an index or `EMPTY` per tiling. Returns the number of
    /// `EMPTY` entries.
    #[inline]
    fn lookup_batch(&self, batch: &Batch<'_>, out: &mut [u32], probes: &mut u64) -> u32 {
        match self.cell + 1 {
            1 => self.lookup_batch_k(&FixedBatch::<1>::new(batch), out, probes),
            2 => self.lookup_batch_k(&FixedBatch::<2>::new(batch), out, probes),
            3 => self.lookup_batch_k(&FixedBatch::<3>::new(batch), out, probes),
            4 => self.lookup_batch_k(&FixedBatch::<4>::new(batch), out, probes),
            5 => self.lookup_batch_k(&FixedBatch::<5>::new(batch), out, probes),
            6 => self.lookup_batch_k(&FixedBatch::<6>::new(batch), out, probes),
            7 => self.lookup_batch_k(&FixedBatch::<7>::new(batch), out, probes),
            8 => self.lookup_batch_k(&FixedBatch::<8>::new(batch), out, probes),
            _ => self.lookup_batch_any(batch, out, probes),
        }
    }

    /// For key width `K <= 8`, per chunk of tilings: the cell of each tiling is named by a bit mask of which
    /// coordinates moved up by one; the distinct masks are resolved to records (their home slots computed and
    /// loaded first, so that cache misses overlap), then every tiling's index is read from its record.
    #[inline(always)]
    fn lookup_batch_k<const K: usize>(
        &self,
        batch: &FixedBatch<'_, K>,
        out: &mut [u32],
        probes: &mut u64,
    ) -> u32 {
        let stride = self.stride;
        let mask = self.mask();
        let shift = 64 - self.bits;
        let slots = self.region();
        let io = self.idx_off();
        let mut misses = 0;
        let mut distinct = [0u8; CHUNK];
        let mut record = [NO_RECORD; CHUNK];
        let mut home = [0u32; CHUNK];
        let mut first = [0u32; CHUNK];
        for (c, out) in out.chunks_mut(CHUNK).enumerate() {
            let t0 = c * CHUNK;
            // 1. masks (bit w - 1 for key word w; word 0 never moves, so masks are below 2^7) and the set of
            // distinct ones.
            let mut masks = [0u8; CHUNK];
            let mut nd = 0;
            if let Some(w) = batch.single {
                // One coordinate: the cell of tiling t moves up iff its offset reaches the threshold. Offsets
                // cover 0..tilings, so both cells occur unless the threshold is out of reach.
                let n = batch.offsets.len() / K;
                distinct[0] = 0;
                nd = 1;
                if (batch.thr[w] as usize) < n {
                    distinct[1] = 1 << (w - 1);
                    nd = 2;
                }
            } else if K <= 7 {
                batch.masks(t0, &mut masks[..out.len()]);
                let mut present = masks[..out.len()]
                    .iter()
                    .fold(0u64, |p, &m| p | (1u64 << (m & 63)));
                while present != 0 {
                    distinct[nd] = present.trailing_zeros() as u8;
                    present &= present - 1;
                    nd += 1;
                }
            } else {
                batch.masks(t0, &mut masks[..out.len()]);
                let mut present = masks[..out.len()]
                    .iter()
                    .fold(0u128, |p, &m| p | (1u128 << (m & 127)));
                while present != 0 {
                    distinct[nd] = present.trailing_zeros() as u8;
                    present &= present - 1;
                    nd += 1;
                }
            }
            // 2. home slots of the distinct cells, first word loaded.
            for j in 0..nd {
                let pos = (crate::hash::finalize(batch.cell_hash(distinct[j])) >> shift) as usize;
                home[j] = pos as u32;
                first[j] = slots[pos * stride];
            }
            // 3. resolve the cells to records.
            for j in 0..nd {
                let cell = batch.cell(distinct[j]);
                let mut pos = home[j] as usize;
                let mut rec = first[j];
                record[j] = loop {
                    if rec == EMPTY {
                        break NO_RECORD;
                    }
                    let s = pos * stride + 1;
                    let stored: &[u32; K] = slots[s..s + K].try_into().expect("key width");
                    // K - 1 cell words; the K-th stored word is padding (or the next slot's record id) and ignored.
                    if stored
                        .iter()
                        .zip(&cell)
                        .take(K - 1)
                        .fold(0, |acc, (a, b)| acc | (a ^ b))
                        == 0
                    {
                        break pos as u32;
                    }
                    *probes += 1;
                    pos = (pos + 1) & mask;
                    rec = slots[pos * stride];
                };
            }
            // 4. read the indices from the records' rows (an all-unseen row for an unknown cell).
            let len = out.len();
            let row = |rec: u32| -> &[u32] {
                if rec == NO_RECORD {
                    &self.empty_row[t0..t0 + len]
                } else {
                    &slots[rec as usize * stride + io + t0..][..len]
                }
            };
            if let Some(w) = batch.single {
                let n = batch.offsets.len() / K;
                let (thr, r0, r1) = (batch.thr[w], row(record[0]), row(record[nd - 1]));
                let col = &batch.offsets[w * n + t0..w * n + t0 + len];
                if let (Ok(o), Ok(col), Ok(r0), Ok(r1)) = (
                    <&mut [u32; CHUNK]>::try_from(&mut *out),
                    <&[u32; CHUNK]>::try_from(col),
                    <&[u32; CHUNK]>::try_from(r0),
                    <&[u32; CHUNK]>::try_from(r1),
                ) {
                    // Fixed length: branch-free and vectorised.
                    // Offsets and thresholds are at most MAX_TILINGS, so a signed compare is exact (and SSE2 has
                    // one).
                    // The mask goes through memory so that the blend stays bitwise (as a select of loads it
                    // would not vectorise).
                    let thr = thr as i32;
                    let mut up = [0u32; CHUNK];
                    for (u, &c) in up.iter_mut().zip(col) {
                        *u = -i32::from(c as i32 >= thr) as u32;
                    }
                    let up = std::hint::black_box(up);
                    for i in 0..CHUNK {
                        o[i] = r0[i] ^ ((r0[i] ^ r1[i]) & up[i]);
                    }
                } else {
                    for (((o, &off), &a), &b) in out.iter_mut().zip(col).zip(r0).zip(r1) {
                        *o = if off >= thr { b } else { a };
                    }
                }
            } else if nd <= 2 {
                // A blend of two rows.
                let (m0, r0, r1) = (distinct[0], row(record[0]), row(record[nd - 1]));
                if let (Ok(o), Ok(r0), Ok(r1)) = (
                    <&mut [u32; CHUNK]>::try_from(&mut *out),
                    <&[u32; CHUNK]>::try_from(r0),
                    <&[u32; CHUNK]>::try_from(r1),
                ) {
                    // Fixed length: branch-free and vectorised.
                    for i in 0..CHUNK {
                        let pick0 = u32::from(masks[i] == m0).wrapping_neg();
                        o[i] = (r0[i] & pick0) | (r1[i] & !pick0);
                    }
                } else {
                    for (((o, &mk), &a), &b) in out.iter_mut().zip(&masks).zip(r0).zip(r1) {
                        *o = if mk == m0 { a } else { b };
                    }
                }
            } else {
                let mut slot_of = [0u8; 128];
                for j in 0..nd {
                    slot_of[distinct[j] as usize] = j as u8;
                }
                for (i, (o, &mk)) in out.iter_mut().zip(&masks).enumerate() {
                    *o = row(record[slot_of[mk as usize] as usize])[i];
                }
            }
            if !record[..nd].iter().all(|&r| self.is_complete(r)) {
                misses += out.iter().map(|&o| u32::from(o == EMPTY)).sum::<u32>();
            }
        }
        misses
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
    fn insert_batch(&mut self, batch: &Batch<'_>, out: &mut [u32], probes: &mut u64) {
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

// ---------------------------------------------------------------------------------------------------------------
// UNH hashed table: the slot is the index; each slot holds an occupied flag then the key words.

#[derive(Clone, Debug)]
struct Unh {
    config: UnhConfig,
    random: Vec<u32>,
    key_width: usize,
    stride: usize,
    /// `memory_size * stride` words once the width is known.
    slots: Vec<u32>,
    len: u32,
}

/// Modulus of Sutton's probe step hash: `(2^31 − 1) / 4`.
const STEP_MODULUS: u64 = ((1u64 << 31) - 1) / 4;

impl Unh {
    fn new(config: UnhConfig) -> Self {
        Self {
            config,
            random: unh_random_table(config.seed),
            key_width: 0,
            stride: 0,
            slots: Vec::new(),
            len: 0,
        }
    }

    fn set_width(&mut self, width: usize) {
        debug_assert!(self.len == 0 && width <= MAX_KEY_WORDS);
        self.key_width = width;
        self.stride = width + 1;
        self.slots = vec![0; self.stride * self.config.memory_size as usize];
    }

    #[inline]
    fn slot(&self, pos: u32) -> &[u32] {
        let s = pos as usize * self.stride;
        &self.slots[s..s + self.stride]
    }

    fn home(&self, key: &[u32]) -> u32 {
        unh_hash_words(
            &self.random,
            key.iter().copied(),
            u64::from(self.config.memory_size),
            UNH_INCREMENT,
        ) as u32
    }

    fn step(&self, key: &[u32]) -> u64 {
        1 + 2 * unh_hash_words(
            &self.random,
            key.iter().copied(),
            STEP_MODULUS,
            UNH_INCREMENT,
        )
    }

    /// `Ok(slot)` if present; `Err(Some(free slot))` if absent with a place to go; `Err(None)` if absent and its
    /// slot (Refuse) or every probed slot (Probe) is taken.
    fn search(&self, key: &[u32], probes: &mut u64) -> Result<u32, Option<u32>> {
        if self.slots.is_empty() {
            return Err(None);
        }
        let m = u64::from(self.config.memory_size);
        let mut pos = self.home(key);
        let s = self.slot(pos);
        if s[0] == 0 {
            return Err(Some(pos));
        }
        if &s[1..] == key {
            return Ok(pos);
        }
        if self.config.on_collision == OnCollision::Refuse {
            return Err(None);
        }
        let step = self.step(key) % m;
        for _ in 1..m {
            *probes += 1;
            pos = ((u64::from(pos) + step) % m) as u32;
            let s = self.slot(pos);
            if s[0] == 0 {
                return Err(Some(pos));
            }
            if &s[1..] == key {
                return Ok(pos);
            }
        }
        Err(None)
    }

    fn find(&self, key: &[u32], probes: &mut u64) -> Result<u32, ()> {
        self.search(key, probes).map_err(|_| ())
    }

    fn get_or_insert(
        &mut self,
        key: &[u32],
        probes: &mut u64,
        claimed: Option<&mut ClaimLog>,
    ) -> Result<u32, TileError> {
        if self.key_width != key.len() {
            if self.key_width != 0 {
                return Err(TileError::KeyWidthMismatch {
                    table: self.key_width,
                    key: key.len(),
                });
            }
            self.set_width(key.len());
        }
        match self.search(key, probes) {
            Ok(pos) => Ok(pos),
            Err(Some(pos)) => {
                let s = pos as usize * self.stride;
                self.slots[s] = 1;
                self.slots[s + 1..s + self.stride].copy_from_slice(key);
                self.len += 1;
                if let Some(c) = claimed {
                    c.slots.push(pos);
                }
                Ok(pos)
            }
            Err(None) => match self.config.on_collision {
                OnCollision::Refuse if self.len < self.config.memory_size => {
                    Err(TileError::HashCollision {
                        index: self.home(key),
                    })
                }
                _ => Err(TileError::TableFull {
                    capacity: u64::from(self.config.memory_size),
                }),
            },
        }
    }

    fn release(&mut self, pos: u32) {
        let s = pos as usize * self.stride;
        if self.slots[s] != 0 {
            self.slots[s] = 0;
            self.len -= 1;
        }
    }

    fn occupied(&self) -> impl Iterator<Item = (u32, &[u32])> {
        self.slots
            .chunks_exact(self.stride.max(1))
            .enumerate()
            .filter(|(_, s)| s[0] != 0)
            .map(|(i, s)| (i as u32, &s[1..]))
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Saved form.

/// The serialised form of an [`IndexTable`]: fixed-width integers only.
#[derive(Serialize, Deserialize)]
struct SavedTable {
    /// Format version, 1.
    format: u32,
    scheme: Scheme,
    /// Words per key (0 for a table that never stored a key).
    key_width: u32,
    /// Dense table used by a coder: its number of tilings (key word 0 is the tiling number). 0 for a table of raw
    /// keys, a hashed table, or an unused one.
    tilings: u32,
    /// Keys, `key_width` words each: in index order for a dense table, in `slots` order for a hashed one.
    keys: Vec<i32>,
    /// Hashed table: the slot of each key. Empty for a dense table.
    slots: Vec<u32>,
    lookups: u64,
    probes: u64,
    refused: u64,
}

impl From<IndexTable> for SavedTable {
    fn from(t: IndexTable) -> Self {
        let entries = t.entries();
        let key_width = t.key_width().unwrap_or(0) as u32;
        let (slots, tilings) = match &t.inner {
            Inner::Dense(d) => match d.shape {
                Shape::Tiled { tilings, .. } => (Vec::new(), tilings as u32),
                _ => (Vec::new(), 0),
            },
            Inner::Unh(_) => (entries.iter().map(|e| e.0).collect(), 0),
        };
        SavedTable {
            format: FORMAT,
            scheme: t.scheme(),
            key_width,
            tilings,
            keys: entries.into_iter().flat_map(|e| e.1).collect(),
            slots,
            lookups: t.lookups.into_inner(),
            probes: t.probes.into_inner(),
            refused: t.refused,
        }
    }
}

impl TryFrom<SavedTable> for IndexTable {
    type Error = ConfigError;

    fn try_from(s: SavedTable) -> Result<Self, ConfigError> {
        if s.format != FORMAT {
            return Err(ConfigError::Corrupt("unknown format version"));
        }
        let kw = s.key_width as usize;
        if kw > MAX_KEY_WORDS || (kw == 0 && !s.keys.is_empty()) {
            return Err(ConfigError::Corrupt("bad key width"));
        }
        if kw > 0 && s.keys.len() % kw != 0 {
            return Err(ConfigError::Corrupt(
                "key data is not a whole number of keys",
            ));
        }
        let n = s.keys.len().checked_div(kw).unwrap_or(0);
        let mut table = Self::with_scheme(s.scheme)?;
        let mut probes = 0;
        match &mut table.inner {
            Inner::Dense(d) => {
                if !s.slots.is_empty() {
                    return Err(ConfigError::Corrupt("slots given for a dense table"));
                }
                if n as u64 > u64::from(d.limit()) {
                    return Err(ConfigError::Corrupt("more keys than the capacity"));
                }
                let tilings = s.tilings as usize;
                if kw > 0 {
                    let shape = if tilings == 0 {
                        Shape::Raw { width: kw }
                    } else {
                        Shape::Tiled {
                            tilings,
                            cell: kw - 1,
                        }
                    };
                    d.use_shape(shape)
                        .map_err(|_| ConfigError::Corrupt("bad key shape"))?;
                } else if tilings > 0 {
                    return Err(ConfigError::Corrupt("tilings without keys"));
                }
                for key in s.keys.chunks_exact(kw.max(1)) {
                    let words: Vec<u32> = key.iter().map(|&w| w as u32).collect();
                    let (t, cell) = if tilings == 0 {
                        (0, &words[..])
                    } else {
                        (words[0] as usize, &words[1..])
                    };
                    if t >= d.rec_len {
                        return Err(ConfigError::Corrupt("tiling number out of range"));
                    }
                    let h = cell_hash(cell);
                    let rec = match d.find_record(h, cell, &mut probes) {
                        Ok(r) => r,
                        Err(_) => d.insert_record(h, cell, &mut probes),
                    };
                    if d.index_at(rec, t) != EMPTY {
                        return Err(ConfigError::Corrupt("duplicate key"));
                    }
                    d.assign(rec, t);
                }
            }
            Inner::Unh(u) => {
                if s.slots.len() != n {
                    return Err(ConfigError::Corrupt("one slot per key expected"));
                }
                if kw > 0 {
                    u.set_width(kw);
                }
                for (&pos, key) in s.slots.iter().zip(s.keys.chunks_exact(kw.max(1))) {
                    if pos >= u.config.memory_size || u.slot(pos)[0] != 0 {
                        return Err(ConfigError::Corrupt("slot out of range or repeated"));
                    }
                    let st = pos as usize * u.stride;
                    u.slots[st] = 1;
                    for (w, &k) in u.slots[st + 1..st + u.stride].iter_mut().zip(key) {
                        *w = k as u32;
                    }
                    u.len += 1;
                }
                // Every key must be found where it was saved, else the file and the seed disagree.
                for (&pos, key) in s.slots.iter().zip(s.keys.chunks_exact(kw.max(1))) {
                    let words: Vec<u32> = key.iter().map(|&w| w as u32).collect();
                    if u.search(&words, &mut probes) != Ok(pos) {
                        return Err(ConfigError::Corrupt("key not reachable from its hash"));
                    }
                }
            }
        }
        table.lookups = AtomicU64::new(s.lookups);
        table.probes = AtomicU64::new(s.probes);
        table.refused = s.refused;
        Ok(table)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_indices_are_first_seen_order_and_survive_growth() {
        let mut t = IndexTable::growable();
        for i in 0..1000 {
            assert_eq!(t.get_or_insert(&[i, -i, 3]).unwrap(), i as u32);
        }
        for i in 0..1000 {
            assert_eq!(t.get(&[i, -i, 3]), Some(i as u32));
        }
        assert_eq!(t.get(&[1000, -1000, 3]), None);
        assert_eq!(t.len(), 1000);
        assert_eq!(
            t.get_or_insert(&[1, 2]),
            Err(TileError::KeyWidthMismatch { table: 3, key: 2 })
        );
    }

    #[test]
    fn fixed_table_refuses() {
        let mut t = IndexTable::with_capacity(3);
        for i in 0..3 {
            t.get_or_insert(&[i]).unwrap();
        }
        assert_eq!(
            t.get_or_insert(&[9]),
            Err(TileError::TableFull { capacity: 3 })
        );
        assert_eq!(t.get_or_insert(&[2]), Ok(2));
        assert_eq!(t.stats().refused, 1);
        assert_eq!(t.stats().capacity, Some(3));
    }

    #[test]
    fn unh_refuse_detects_every_collision() {
        let cfg = UnhConfig {
            memory_size: 8,
            seed: 3,
            on_collision: OnCollision::Refuse,
        };
        let mut t = IndexTable::unh(cfg).unwrap();
        let mut seen = std::collections::HashMap::new();
        for i in 0..50 {
            match t.get_or_insert(&[i, 1]) {
                Ok(slot) => {
                    assert!(slot < 8);
                    assert!(seen.insert(slot, i).is_none(), "two keys share slot {slot}");
                }
                Err(TileError::HashCollision { index }) => assert!(seen.contains_key(&index)),
                Err(TileError::TableFull { .. }) => assert_eq!(t.len(), 8),
                Err(e) => panic!("{e}"),
            }
        }
        for (&slot, &i) in &seen {
            assert_eq!(t.get(&[i, 1]), Some(slot));
        }
    }

    #[test]
    fn unh_probe_fills_a_power_of_two_table() {
        let cfg = UnhConfig {
            memory_size: 16,
            seed: 0,
            on_collision: OnCollision::Probe,
        };
        let mut t = IndexTable::unh(cfg).unwrap();
        let mut slots: Vec<u32> = (0..16).map(|i| t.get_or_insert(&[i]).unwrap()).collect();
        assert_eq!(
            t.get_or_insert(&[99]),
            Err(TileError::TableFull { capacity: 16 })
        );
        slots.sort_unstable();
        assert_eq!(slots, (0..16).collect::<Vec<_>>());
        // the multiple-of-2048 aliasing of the UNH hash is caught by the full key
        let mut t = IndexTable::unh(UnhConfig {
            memory_size: 64,
            ..cfg
        })
        .unwrap();
        let a = t.get_or_insert(&[5, 0]).unwrap();
        let b = t.get_or_insert(&[5 + 2048, 0]).unwrap();
        assert_ne!(a, b);
        assert!(t.stats().probes > 0);
    }

    #[test]
    fn saved_form_round_trips() {
        let mut t = IndexTable::with_capacity(100);
        for i in 0..40 {
            t.get_or_insert(&[i % 7, i, -3]).unwrap();
        }
        let json = serde_json::to_string(&t).unwrap();
        let back: IndexTable = serde_json::from_str(&json).unwrap();
        assert_eq!(back.entries(), t.entries());
        assert_eq!(back.stats(), t.stats());
        assert!(
            serde_json::from_str::<IndexTable>(&json.replace("\"format\":1", "\"format\":2"))
                .is_err()
        );
    }
}
