//! Errors of the simulator: bad parameters and bad commands.

use thiserror::Error;

/// A server parameter that the physics cannot work with.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// A NaN or infinite value.
    #[error("server parameter `{name}` is not finite ({value})")]
    NonFinite {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value outside its range.
    #[error("server parameter `{name}` = {value} must be {expected}")]
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The range it must be in.
        expected: &'static str,
    },
    /// A lower bound above its upper bound.
    #[error("server parameter `{lo}` must not exceed `{hi}`")]
    Unordered {
        /// Name of the lower bound.
        lo: &'static str,
        /// Name of the upper bound.
        hi: &'static str,
    },
}

/// A command or trainer operation that was refused. The world is left unchanged.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CommandError {
    /// A NaN or infinite argument (never propagated into the state).
    #[error("{command}: argument `{argument}` is not finite ({value})")]
    NonFinite {
        /// The command (`dash`, `turn`, `kick`, `move_ball`, …).
        command: &'static str,
        /// The argument's name.
        argument: &'static str,
        /// The value given.
        value: f64,
    },
    /// A trainer value too large to be a position or velocity on any pitch.
    #[error("{command}: argument `{argument}` = {value} exceeds ±{limit}")]
    TooLarge {
        /// The operation.
        command: &'static str,
        /// The argument's name.
        argument: &'static str,
        /// The value given.
        value: f64,
        /// The largest magnitude accepted.
        limit: f64,
    },
    /// No player with this id in the world.
    #[error("no player with id {0}")]
    NoSuchPlayer(usize),
    /// The player already executed a main command (dash, turn, kick) this cycle; the server
    /// ignores every later one until the next step.
    #[error("player {0} already sent a main command this cycle (the server ignores a second one)")]
    AlreadyActed(usize),
    /// A player with this side and uniform number already exists.
    #[error("a player {side} {unum} already exists")]
    DuplicatePlayer {
        /// Side letter `l` or `r`.
        side: char,
        /// Uniform number.
        unum: u8,
    },
    /// A uniform number outside 1…11.
    #[error("uniform number {0} is outside 1..=11")]
    BadUniformNumber(u8),
}
