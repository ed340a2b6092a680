//! The two hash functions, both fixed and documented so that results do not depend on the platform, the Rust
//! version or a process-wide random seed.
//!
//! * [`key_hash`]: the hash of the exact [`IndexTable`](crate::IndexTable) (capacity policy `Grow` / `Fixed`).
//!   It only places keys in the table's slots; indices are dense and do not depend on it, and saved tables store
//!   keys in index order, so a saved file does not depend on it either.
//! * [`unh_hash`]: the Miller–Glanz / UNH random-table hash used by Sutton's tiles v2, whose value *is* the weight
//!   index of a [`Scheme::Unh`](crate::Scheme::Unh) table. Its random table comes from [`unh_random_table`].

use rand::RngCore;
use rand_pcg::Pcg32;

/// The largest number of 32-bit words in one key (tiling number, group number, coordinates, integers).
pub const MAX_KEY_WORDS: usize = 16;

/// One step of SplitMix64 (Steele, Lea & Flood 2014): returns the new state and the output.
const fn splitmix64(state: u64) -> (u64, u64) {
    let state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (state, z ^ (z >> 31))
}

/// `[seed, m_0, m_1, …, m_15]`: the successive SplitMix64 outputs from state 0, each multiplier forced odd.
const fn constants() -> [u64; MAX_KEY_WORDS + 1] {
    let mut out = [0u64; MAX_KEY_WORDS + 1];
    let mut state = 0u64;
    let mut i = 0;
    while i < out.len() {
        let (s, z) = splitmix64(state);
        state = s;
        out[i] = if i == 0 { z } else { z | 1 };
        i += 1;
    }
    out
}

const CONSTANTS: [u64; MAX_KEY_WORDS + 1] = constants();

/// Additive constant of [`key_hash`].
pub(crate) const HASH_SEED: u64 = CONSTANTS[0];

/// Multiplier of key word `i` in [`key_hash`].
#[inline(always)]
pub(crate) fn multiplier(i: usize) -> u64 {
    CONSTANTS[1 + i]
}

/// A key word as the hash sees it: the word read as `i32`, sign-extended to 64 bits.
#[inline(always)]
pub(crate) fn widen(word: u32) -> u64 {
    word as i32 as i64 as u64
}

/// Hash of the exact index table: multilinear hashing (Lemire & Kaser 2016) over the key words.
///
/// `h = s + Σ_i m_i · w_i  (mod 2^64)`, where `w_i` is key word `i` read as a signed 32-bit integer and
/// sign-extended to 64 bits, `s` is the first output of SplitMix64 started from state 0 and `m_i` is its
/// `(i + 2)`-th output with the low bit set. The tiling number (word 0) is not hashed by the table: all tilings of
/// a cell share one map slot and one record of indices, so the table hashes `h` with word 0 set to 0. A table of
/// `2^b` slots uses the top `b` bits of [`finalize`]`(h)` as the home slot and probes linearly from there.
///
/// Being linear, the hash of every tiling of an input is obtained from one base value by adding a few
/// precomputed terms, which is what makes encoding cheap. The function is part of the crate's stable behaviour:
/// it only changes with a major version.
///
/// # Panics
/// If `key` has more than [`MAX_KEY_WORDS`] words.
#[must_use]
pub fn key_hash(key: &[i32]) -> u64 {
    assert!(key.len() <= MAX_KEY_WORDS, "key longer than MAX_KEY_WORDS");
    hash_words(bytemuck_words(key))
}

/// MurmurHash3's 64-bit finaliser (`fmix64`), applied to a [`key_hash`] value before taking a slot from its top
/// bits, so that keys differing by small steps in one word do not land in neighbouring slots.
#[inline(always)]
#[must_use]
pub fn finalize(h: u64) -> u64 {
    let h = (h ^ (h >> 33)).wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    let h = (h ^ (h >> 33)).wrapping_mul(0xC4CE_B9FE_1A85_EC53);
    h ^ (h >> 33)
}

/// Same as [`key_hash`] over the stored (bit-identical `u32`) form of the words.
#[inline]
pub(crate) fn hash_words<I: IntoIterator<Item = u32>>(words: I) -> u64 {
    words.into_iter().enumerate().fold(HASH_SEED, |h, (i, w)| {
        h.wrapping_add(multiplier(i).wrapping_mul(widen(w)))
    })
}

fn bytemuck_words(key: &[i32]) -> impl Iterator<Item = u32> + '_ {
    key.iter().map(|&w| w as u32)
}

/// Number of entries of the UNH random table.
pub const UNH_TABLE_LEN: usize = 2048;

/// Increment of the UNH index hash (Sutton's tiles v2 passes 449 for the index, 457 for its check value).
pub const UNH_INCREMENT: i64 = 449;

/// PCG stream used for the UNH random table (the default increment of O'Neill's reference PCG32).
pub const UNH_STREAM: u64 = 0x0a02_bdbf_7bb3_c0a7;

/// The UNH random table for `seed`: 2048 words, each one `next_u32()` of `Pcg32::new(seed, UNH_STREAM)`
/// (PCG-XSH-RR 64/32, O'Neill 2014, as implemented by `rand_pcg` 0.9).
///
/// The original code filled its table from libc `rand()` (four low bytes per entry), which is not portable; this
/// one depends on the seed only.
#[must_use]
pub fn unh_random_table(seed: u64) -> Vec<u32> {
    let mut rng = Pcg32::new(seed, UNH_STREAM);
    (0..UNH_TABLE_LEN).map(|_| rng.next_u32()).collect()
}

/// The Miller–Glanz / UNH hash: `( Σ_k R[(key_k + increment · k) mod 2048] ) mod modulus`, floor modulo, summed
/// in 64 bits, with `R` a table from [`unh_random_table`] and `key_k` the key words read as signed integers.
///
/// As in the original, each word enters only modulo 2048, so keys that differ by multiples of 2048 in one word
/// hash alike; a table using it stores full keys and detects that.
///
/// # Panics
/// If `random_table` has fewer than 2048 entries or `modulus` is zero.
#[must_use]
pub fn unh_hash(random_table: &[u32], key: &[i32], modulus: u64, increment: i64) -> u64 {
    unh_hash_words(random_table, bytemuck_words(key), modulus, increment)
}

#[inline]
pub(crate) fn unh_hash_words<I: IntoIterator<Item = u32>>(
    random_table: &[u32],
    words: I,
    modulus: u64,
    increment: i64,
) -> u64 {
    let r = &random_table[..UNH_TABLE_LEN];
    let sum = words.into_iter().enumerate().fold(0u64, |sum, (k, w)| {
        let pos = (w as i32 as i64).wrapping_add(increment.wrapping_mul(k as i64))
            & (UNH_TABLE_LEN as i64 - 1);
        sum + u64::from(r[pos as usize])
    });
    sum % modulus
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_are_odd_and_distinct() {
        let mut seen = std::collections::BTreeSet::new();
        for i in 0..MAX_KEY_WORDS {
            assert_eq!(multiplier(i) & 1, 1);
            assert!(seen.insert(multiplier(i)));
        }
        // First SplitMix64 output from state 0, a published test value.
        assert_eq!(HASH_SEED, 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn key_hash_is_linear_in_each_word() {
        let a = key_hash(&[3, -1, 7]);
        let b = key_hash(&[3, 0, 7]);
        assert_eq!(b.wrapping_sub(a), multiplier(1));
        assert_eq!(key_hash(&[]), HASH_SEED);
    }

    #[test]
    fn unh_hash_wraps_words_modulo_2048() {
        let r = unh_random_table(0);
        assert_eq!(r.len(), UNH_TABLE_LEN);
        assert_eq!(r, unh_random_table(0));
        assert_ne!(r, unh_random_table(1));
        let m = 1 << 20;
        assert_eq!(
            unh_hash(&r, &[5, 2048 + 9], m, 449),
            unh_hash(&r, &[5, 9], m, 449)
        );
        assert_eq!(unh_hash(&r, &[-1], m, 449), u64::from(r[2047]) % m);
    }
}
