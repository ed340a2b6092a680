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
/// slot of `1 + cell words + tilings` words (rounded up to whole 64-byte lines) plus one control byte per map
/// entry, the map being kept at most 3/4 full (1/2 while small): about 190 bytes per cell for 32 tilings. The
/// control bytes (7 bits of each slot's hash, or "free") let a lookup find the slot of every cell of an input, or
/// know it absent, before it reads any slot; the full key is then still compared.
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

/// One group's cells for one input, in the form the dense table's fast path reads ([`Dense::lookup_cells`]):
/// cell width `C` (the key width minus the tiling word) as arrays indexed by cell word, so that the per-cell work
/// is straight-line code on registers.
///
/// `base` is the cell of a tiling none of whose coordinates moved up. Coordinate `j` (`j < dims`) is cell word
/// `first + j`; in tiling `t` it moves up by `dw[first + j]` if `offsets[j * tilings + t] >= thr[j]`. A cell is
/// named by the bit mask of the coordinates that moved; `sel[w]` is the bit of word `w` (0 for a word that is not
/// a coordinate). The cell hash ([`cell_hash`]) of `base` is `h`; moving coordinate `j` adds `dh[j]` to it.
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
    fn moved(&self, j: usize, t0: usize, len: usize, n: usize) -> u32 {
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
    fn cell(&self, bits: usize) -> [u32; C] {
        let mut cell = self.base;
        for ((c, &sel), &dw) in cell.iter_mut().zip(&self.sel).zip(&self.dw) {
            let m = u32::from(bits as u32 & sel != 0).wrapping_neg();
            *c = c.wrapping_add(dw & m);
        }
        cell
    }

    /// The hash of [`cell`](Self::cell)`(bits)`.
    #[inline(always)]
    fn hash(&self, bits: usize) -> u64 {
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
pub(crate) struct Dense {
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
    /// One control byte per slot (then [`TAG_WINDOW`] bytes of [`TAG_PAD`]): [`TAG_EMPTY`] for a free slot, else
    /// 7 bits of the slot's cell hash. Only a hint for the fast path, which still compares every key in full; kept
    /// exact about which slots are free.
    tags: Vec<u8>,
    len: u32,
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
fn cell_hash(cell: &[u32]) -> u64 {
    cell.iter().enumerate().fold(hash_words([]), |h, (i, &w)| {
        h.wrapping_add(multiplier(i + 1).wrapping_mul(crate::hash::widen(w)))
    })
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
            tags: Vec::new(),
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

    /// Every key, `width()` words each, in index order: indices are given out as
    /// `0, 1, 2, …`, so key `i` goes to words `i · width ..`. `None` if some index below
    /// `len` has no key (never the case; the caller then sorts [`Self::entries`]).
    fn keys_in_index_order(&self) -> Option<Vec<i32>> {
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

    /// Looks up the tiles of one group of a coder (general path: any key width, one tiling at a time); `out` gets
    /// an index or `EMPTY` per tiling. Returns the number of `EMPTY` entries.
    fn lookup_batch(&self, batch: &Batch<'_>, out: &mut [u32], probes: &mut u64) -> u32 {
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
        if found0 && found1 && self.complete_at(p0) && (!upper || self.complete_at(p1)) {
            0
        } else {
            out.iter().map(|&o| u32::from(o == EMPTY)).sum()
        }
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
        if complete {
            0
        } else {
            out.iter().map(|&o| u32::from(o == EMPTY)).sum()
        }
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
        if complete {
            0
        } else {
            out.iter().map(|&o| u32::from(o == EMPTY)).sum()
        }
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
        let key_width = t.key_width().unwrap_or(0) as u32;
        let (keys, slots, tilings) = match &t.inner {
            Inner::Dense(d) => {
                let tilings = match d.shape {
                    Shape::Tiled { tilings, .. } => tilings as u32,
                    _ => 0,
                };
                // The keys in index order straight from the slots (the same list as the
                // sorted entries, without a vector per key).
                let keys = d
                    .keys_in_index_order()
                    .unwrap_or_else(|| t.entries().into_iter().flat_map(|e| e.1).collect());
                (keys, Vec::new(), tilings)
            }
            Inner::Unh(_) => {
                let entries = t.entries();
                let slots = entries.iter().map(|e| e.0).collect();
                (entries.into_iter().flat_map(|e| e.1).collect(), slots, 0)
            }
        };
        SavedTable {
            format: FORMAT,
            scheme: t.scheme(),
            key_width,
            tilings,
            keys,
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
        if kw > 0 && !s.keys.len().is_multiple_of(kw) {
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
                    let mut buf = [0u32; MAX_KEY_WORDS];
                    for (b, &w) in buf.iter_mut().zip(key) {
                        *b = w as u32;
                    }
                    let words = &buf[..key.len()];
                    let (t, cell) = if tilings == 0 {
                        (0, words)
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

    /// The saved keys (read from the slots in index order) are the keys of the sorted
    /// entries, for a coder's tiled table and a table of raw keys.
    #[test]
    fn saved_keys_are_the_entries_in_index_order() {
        let coder = crate::TileCoder::builder(&[0.5, 0.25, 1.0], 16)
            .ints(1)
            .build()
            .unwrap();
        let mut tiled = IndexTable::growable();
        let mut out = vec![0; coder.num_active()];
        for i in 0..300 {
            let x = f64::from(i);
            coder
                .encode_into(
                    &[x.sin() * 3.0, x.cos(), x * 0.01],
                    &[i % 3],
                    &mut tiled,
                    &mut out,
                )
                .unwrap();
        }
        let mut raw = IndexTable::growable();
        for i in 0..500 {
            raw.get_or_insert(&[i % 11, i * 7, -i]).unwrap();
        }
        for t in [&tiled, &raw] {
            let want: Vec<i32> = t.entries().into_iter().flat_map(|e| e.1).collect();
            let Inner::Dense(d) = &t.inner else {
                panic!("a dense table")
            };
            assert_eq!(d.keys_in_index_order(), Some(want.clone()));
            assert_eq!(SavedTable::from(t.clone()).keys, want);
        }
        assert_eq!(IndexTable::growable().entries(), Vec::new());
        let Inner::Dense(d) = &IndexTable::growable().inner else {
            panic!("a dense table")
        };
        assert_eq!(d.keys_in_index_order(), Some(Vec::new()));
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
