//! The saved form of an [`IndexTable`].

use std::sync::atomic::AtomicU64;

use serde::{Deserialize, Serialize};

use super::dense::{cell_hash, Shape};
use super::{IndexTable, Inner, Scheme, EMPTY, FORMAT};
use crate::error::ConfigError;
use crate::hash::MAX_KEY_WORDS;

/// The serialised form of an [`IndexTable`]: fixed-width integers only.
#[derive(Serialize, Deserialize)]
pub(super) struct SavedTable {
    /// Format version, 1.
    format: u32,
    scheme: Scheme,
    /// Words per key (0 for a table that never stored a key).
    pub(super) key_width: u32,
    /// Dense table used by a coder: its number of tilings (key word 0 is the tiling number). 0 for a table of raw
    /// keys, a hashed table, or an unused one.
    tilings: u32,
    /// Keys, `key_width` words each: in index order for a dense table, in `slots` order for a hashed one.
    keys: Vec<i32>,
    /// Hashed table: the slot of each key. Empty for a dense table.
    pub(super) slots: Vec<u32>,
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
    use proptest::prelude::*;

    /// The keys the saved form writes (read from the slots in index order) and the sorted
    /// entries of `t`, which must agree; and the table read back holds the same entries.
    fn check_export(t: &IndexTable) -> Result<(), TestCaseError> {
        let want: Vec<i32> = t.entries().into_iter().flat_map(|e| e.1).collect();
        let Inner::Dense(d) = &t.inner else {
            return Err(TestCaseError::fail("a dense table"));
        };
        prop_assert_eq!(d.keys_in_index_order(), Some(want.clone()));
        let saved = SavedTable::from(t.clone());
        prop_assert_eq!(&saved.keys, &want);
        let back = IndexTable::try_from(saved).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(back.entries(), t.entries());
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        /// Tables filled by coders of every layout (joint, one group per input with group
        /// words, integers in the keys), with enough points to make the map grow.
        #[test]
        fn index_order_export_of_coder_tables_is_the_sorted_entries(
            dims in 1usize..=4,
            ints in 0u32..=2,
            log_n in 0u32..=5,
            per_variable in any::<bool>(),
            points in proptest::collection::vec(
                (proptest::collection::vec(-400i32..400, 4), proptest::collection::vec(-3i32..3, 2)),
                1..400,
            ),
        ) {
            let widths: Vec<f64> = (0..dims).map(|i| [0.5, 1.0, 2.0, 0.25][i]).collect();
            let layout = if per_variable { crate::Layout::PerVariable } else { crate::Layout::Joint };
            let coder = crate::TileCoder::builder(&widths, 1 << log_n)
                .ints(ints)
                .layout(layout)
                .build()
                .unwrap();
            let mut table = IndexTable::growable();
            let mut out = vec![0; coder.num_active()];
            for (x, k) in &points {
                let x: Vec<f64> = x[..dims].iter().map(|&v| f64::from(v) / 16.0).collect();
                coder.encode_into(&x, &k[..ints as usize], &mut table, &mut out).unwrap();
            }
            check_export(&table)?;
        }

        /// Tables of raw keys of any width, repeats included.
        #[test]
        fn index_order_export_of_raw_tables_is_the_sorted_entries(
            width in 1usize..=6,
            keys in proptest::collection::vec(proptest::collection::vec(-50i32..50, 6), 0..600),
        ) {
            let mut table = IndexTable::growable();
            for k in &keys {
                table.get_or_insert(&k[..width]).unwrap();
            }
            check_export(&table)?;
        }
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
}
