//! The two error types: [`TileError`] for encoding and table use, [`ConfigError`] for construction and loading.

use thiserror::Error;

/// Why an input could not be encoded, or why the table could not give an index.
///
/// Every variant is returned, never panicked on: whatever values a caller passes, encoding returns `Ok` or one of
/// these.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum TileError {
    /// Continuous input `index` was NaN or infinite.
    #[error("input {index} is not finite")]
    NonFinite {
        /// Position of the offending value in the continuous input slice.
        index: usize,
    },
    /// Continuous input `index` is finite but, divided by its tile width, too large for 32-bit tile coordinates
    /// (`|x / width|` must stay below 2^30 tiles).
    #[error("input {index} is out of the representable range")]
    OutOfRange {
        /// Position of the offending value in the continuous input slice.
        index: usize,
    },
    /// `expected` continuous inputs were configured but `found` were given.
    #[error("expected {expected} continuous inputs, found {found}")]
    DimensionMismatch {
        /// Number of continuous inputs the coder was built for.
        expected: usize,
        /// Length of the slice that was passed.
        found: usize,
    },
    /// `expected` integer inputs were configured but `found` were given.
    #[error("expected {expected} integer inputs, found {found}")]
    IntCountMismatch {
        /// Number of integer inputs the coder was built for.
        expected: usize,
        /// Length of the slice that was passed.
        found: usize,
    },
    /// The output slice does not have one entry per active tile.
    #[error("output buffer holds {found} entries, {expected} active tiles")]
    OutputLength {
        /// Number of active tiles ([`TileCoder::num_active`](crate::TileCoder::num_active)).
        expected: usize,
        /// Length of the slice that was passed.
        found: usize,
    },
    /// The table already stores keys of `table` words, and a key of `key` words was offered.
    ///
    /// One table serves one key width: use one table per [`TileCoder`](crate::TileCoder) (or per key shape).
    #[error("table keys have {table} words, this key has {key}")]
    KeyWidthMismatch {
        /// Key width the table was first used with.
        table: usize,
        /// Width of the offered key.
        key: usize,
    },
    /// The table already holds `capacity` keys (or, for a hashed table, every probe was taken) and cannot take a
    /// new one. Nothing was inserted by the failing call.
    #[error("index table is full ({capacity} keys)")]
    TableFull {
        /// The table's capacity in keys.
        capacity: u64,
    },
    /// A hashed table with [`OnCollision::Refuse`](crate::OnCollision::Refuse) found a different key in the slot of
    /// a new key. Nothing was inserted by the failing call.
    #[error("hash collision at index {index}, refused")]
    HashCollision {
        /// The slot (weight index) both keys hash to.
        index: u32,
    },
}

/// Why a [`TileCoder`](crate::TileCoder) or an [`IndexTable`](crate::IndexTable) could not be built or loaded.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The coder has neither continuous nor integer inputs.
    #[error("a tile coder needs at least one input")]
    NoInputs,
    /// Tile width `index` is not a finite positive number.
    #[error("tile width {index} is not finite and positive")]
    BadWidth {
        /// Position of the width.
        index: usize,
    },
    /// The number of tilings is 0 or above [`MAX_TILINGS`](crate::MAX_TILINGS).
    #[error("{tilings} tilings: must be between 1 and {max}")]
    Tilings {
        /// The requested number.
        tilings: u32,
        /// The largest accepted number.
        max: u32,
    },
    /// An explicit displacement vector does not have one entry per continuous input.
    #[error("displacement vector has {found} entries, {expected} continuous inputs")]
    DisplacementLength {
        /// Number of continuous inputs.
        expected: usize,
        /// Length of the given vector.
        found: usize,
    },
    /// A wrap was requested for input `index`, which does not exist, or with a period of zero tiles.
    #[error("bad wrap for input {index}: period must be at least one tile, input must exist")]
    BadWrap {
        /// The input the wrap was given for.
        index: usize,
    },
    /// Group `group` names an input that does not exist, names one twice, or names none.
    #[error("group {group} is empty, repeats an input or names a missing one")]
    BadGroup {
        /// Position of the group in the layout.
        group: usize,
    },
    /// Group `group` needs keys of `width` words; at most [`MAX_KEY_WORDS`](crate::MAX_KEY_WORDS) are supported.
    #[error("group {group} needs {width}-word keys, at most {max} are supported")]
    KeyTooWide {
        /// Position of the group in the layout.
        group: usize,
        /// Words its keys would need.
        width: usize,
        /// The limit.
        max: usize,
    },
    /// A hashed table was asked for zero slots, or a fixed capacity of zero keys.
    #[error("table size must be at least one")]
    ZeroSize,
    /// Saved table or coder data is inconsistent.
    #[error("corrupt saved data: {0}")]
    Corrupt(&'static str),
}
