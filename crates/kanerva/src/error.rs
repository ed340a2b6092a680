//! [`KanervaError`]: every way building, encoding, adapting or loading a coder can fail.

use thiserror::Error;

/// Why a [`KanervaCoder`](crate::KanervaCoder) could not be built, could not encode a state, or could not be
/// loaded.
///
/// Every variant is returned, never panicked on: whatever values a caller passes, the coder returns `Ok` or one of
/// these, and a failed call changes nothing.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum KanervaError {
    /// The coder was given no dimensions.
    #[error("a Kanerva coder needs at least one dimension")]
    NoDimensions,
    /// Dimension `index` has a bound or period that is NaN or infinite, an empty or reversed range (`hi <= lo`,
    /// i.e. a scale that is not positive), or a period that is not positive.
    #[error("dimension {index}: {reason}")]
    BadDimension {
        /// Position of the dimension.
        index: usize,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// Zero prototypes were requested, or more than [`MAX_PROTOTYPES`](crate::MAX_PROTOTYPES).
    #[error("{requested} prototypes: must be between 1 and {max}")]
    PrototypeCount {
        /// The requested number.
        requested: usize,
        /// The largest accepted number.
        max: usize,
    },
    /// `k` nearest prototypes were asked for, with `k` zero or above the number of prototypes.
    #[error("k = {k} nearest prototypes: must be between 1 and the {prototypes} prototypes")]
    BadK {
        /// The requested `k`.
        k: usize,
        /// The number of prototypes.
        prototypes: usize,
    },
    /// The activation radius is NaN, infinite, zero or negative (or too small to tell apart from zero in the
    /// coder's `f32` unit-cube distances).
    #[error("activation radius {radius} must be finite and positive")]
    BadRadius {
        /// The given radius.
        radius: f64,
    },
    /// State component `index` is NaN or infinite.
    #[error("state component {index} is not finite")]
    NonFinite {
        /// Position of the offending value in the state slice.
        index: usize,
    },
    /// The state has `found` components; the coder has `expected` dimensions.
    #[error("expected a state of {expected} components, found {found}")]
    DimensionMismatch {
        /// Number of dimensions of the coder.
        expected: usize,
        /// Length of the slice that was passed.
        found: usize,
    },
    /// A prototype index passed to [`KanervaCoder::record_visits`](crate::KanervaCoder::record_visits) is not
    /// below the number of prototypes.
    #[error("prototype index {index} out of range ({prototypes} prototypes)")]
    BadIndex {
        /// The offending index.
        index: u32,
        /// The number of prototypes.
        prototypes: usize,
    },
    /// An [`AdaptConfig`](crate::AdaptConfig) field is out of range.
    #[error("adapt configuration: {0}")]
    BadAdaptConfig(&'static str),
    /// A name that is not one of a [`Norm`](crate::Norm)'s or [`Search`](crate::Search)'s (`str::parse`).
    #[error("unknown {kind} {name:?}: expected {choices}")]
    UnknownName {
        /// What was being named: `"norm"` or `"search"`.
        kind: &'static str,
        /// The name given.
        name: String,
        /// Every accepted name, quoted.
        choices: String,
    },
    /// Saved coder data is inconsistent (wrong number of coordinates, a coordinate outside the unit cube, …).
    #[error("corrupt saved coder: {0}")]
    Corrupt(&'static str),
}
