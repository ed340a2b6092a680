//! The UNH hashed table: the slot is the index; each slot holds an occupied flag then the key words.

use super::batch::ClaimLog;
use super::{OnCollision, UnhConfig};
use crate::error::TileError;
use crate::hash::{unh_hash_words, unh_random_table, MAX_KEY_WORDS, UNH_INCREMENT};

#[derive(Clone, Debug)]
pub(super) struct Unh {
    pub(super) config: UnhConfig,
    random: Vec<u32>,
    pub(super) key_width: usize,
    pub(super) stride: usize,
    /// `memory_size * stride` words once the width is known.
    pub(super) slots: Vec<u32>,
    pub(super) len: u32,
}

/// Modulus of Sutton's probe step hash: `(2^31 − 1) / 4`.
const STEP_MODULUS: u64 = ((1u64 << 31) - 1) / 4;

impl Unh {
    pub(super) fn new(config: UnhConfig) -> Self {
        Self {
            config,
            random: unh_random_table(config.seed),
            key_width: 0,
            stride: 0,
            slots: Vec::new(),
            len: 0,
        }
    }

    pub(super) fn set_width(&mut self, width: usize) {
        debug_assert!(self.len == 0 && width <= MAX_KEY_WORDS);
        self.key_width = width;
        self.stride = width + 1;
        self.slots = vec![0; self.stride * self.config.memory_size as usize];
    }

    #[inline]
    pub(super) fn slot(&self, pos: u32) -> &[u32] {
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
    pub(super) fn search(&self, key: &[u32], probes: &mut u64) -> Result<u32, Option<u32>> {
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

    pub(super) fn find(&self, key: &[u32], probes: &mut u64) -> Result<u32, ()> {
        self.search(key, probes).map_err(|_| ())
    }

    pub(super) fn get_or_insert(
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

    pub(super) fn release(&mut self, pos: u32) {
        let s = pos as usize * self.stride;
        if self.slots[s] != 0 {
            self.slots[s] = 0;
            self.len -= 1;
        }
    }

    pub(super) fn occupied(&self) -> impl Iterator<Item = (u32, &[u32])> {
        self.slots
            .chunks_exact(self.stride.max(1))
            .enumerate()
            .filter(|(_, s)| s[0] != 0)
            .map(|(i, s)| (i as u32, &s[1..]))
    }
}
