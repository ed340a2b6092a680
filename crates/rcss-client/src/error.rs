//! The crate's error types: one per layer (parsing, encoding, parameter mapping, server
//! mode checks, and the UDP clients).

use std::time::Duration;

use thiserror::Error;

use crate::protocol::{ServerErrorCode, Side};

/// Why a datagram could not be read as a server message. Returned for any input, never a
/// panic: the parser is total over arbitrary bytes.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum ParseError {
    /// Nothing but white space and NULs.
    #[error("empty message")]
    Empty,
    /// The datagram is longer than [`crate::message::MAX_MESSAGE_LEN`] bytes.
    #[error("message of {len} bytes is longer than the limit of {max}")]
    TooLong {
        /// Length of the datagram.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// The bytes are not UTF-8.
    #[error("message is not valid UTF-8 (first bad byte at {offset})")]
    InvalidUtf8 {
        /// Offset of the first invalid byte.
        offset: usize,
    },
    /// The message does not start with `(`.
    #[error("message is not a parenthesised list (byte {offset})")]
    NotAList {
        /// Offset of the first non-blank byte.
        offset: usize,
    },
    /// A `(` without its `)`, or a `)` without its `(`.
    #[error("unbalanced parentheses at byte {offset}")]
    Unbalanced {
        /// Where the imbalance was found.
        offset: usize,
    },
    /// A `"` without its closing quote.
    #[error("unterminated string starting at byte {offset}")]
    UnterminatedString {
        /// Offset of the opening quote.
        offset: usize,
    },
    /// Lists nested deeper than [`crate::sexp::MAX_DEPTH`].
    #[error("lists nested deeper than {max} levels")]
    TooDeep {
        /// The nesting limit.
        max: usize,
    },
    /// Text after the closing parenthesis of the message.
    #[error("unexpected text after the message at byte {offset}")]
    TrailingData {
        /// Offset of the extra text.
        offset: usize,
    },
    /// A well-formed list whose head is not a message this crate knows.
    #[error("unknown message kind `{kind}`")]
    UnknownKind {
        /// The head atom (at most 64 characters of it).
        kind: String,
    },
    /// A known message kind whose content does not have the expected form.
    #[error("malformed `{kind}` message: {reason}")]
    Malformed {
        /// The message kind (`fullstate`, `sense_body`, …).
        kind: &'static str,
        /// What was wrong.
        reason: String,
    },
}

/// A command that cannot be written in the protocol.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum EncodeError {
    /// A NaN or infinite argument.
    #[error("`{command}`: argument `{argument}` is not finite ({value})")]
    NonFinite {
        /// The command.
        command: &'static str,
        /// The argument.
        argument: &'static str,
        /// The value given.
        value: f64,
    },
    /// A text argument (team name, say message, play mode) that the server cannot read:
    /// empty, too long, or with characters outside its alphabet.
    #[error("`{command}`: text `{text}` is not allowed ({reason})")]
    InvalidText {
        /// The command.
        command: &'static str,
        /// The text given (at most 64 characters of it).
        text: String,
        /// Why it was refused.
        reason: &'static str,
    },
}

/// A parameter message whose values cannot be mapped onto soccer-sim's structs.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ParamMapError {
    /// The server printed a non-numeric value for a numeric parameter.
    #[error("server parameter `{name}` is not a number (`{text}`)")]
    NotANumber {
        /// Parameter name.
        name: &'static str,
        /// The text found.
        text: String,
    },
    /// The mapped values fail soccer-sim's own validation.
    #[error("the reported parameters are not usable: {0}")]
    Invalid(#[from] soccer_sim::ParamError),
}

/// One requirement of this crate's clients that the server's `server_param` does not meet.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModeProblem {
    /// `synch_mode` is 0: the server runs on wall-clock time and sends no `(think)`.
    NotSynchMode,
    /// `coach` is 0: the trainer cannot move objects or change the play mode.
    CoachOff,
    /// `fullstate_l` or `fullstate_r` is 0: that side's players get no exact state.
    FullstateOff {
        /// The side.
        side: Side,
    },
    /// The parameter is not in the message at all.
    Missing {
        /// Parameter name.
        name: &'static str,
    },
}

impl std::fmt::Display for ModeProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModeProblem::NotSynchMode => {
                write!(
                    f,
                    "synch_mode is off (start the server with server::synch_mode=true)"
                )
            }
            ModeProblem::CoachOff => {
                write!(
                    f,
                    "coach mode is off (start the server with server::coach=true)"
                )
            }
            ModeProblem::FullstateOff { side } => {
                let l = side.letter();
                write!(
                    f,
                    "fullstate_{l} is off (start the server with server::fullstate_{l}=true)"
                )
            }
            ModeProblem::Missing { name } => write!(f, "server_param has no `{name}`"),
        }
    }
}

/// The server is not configured the way the clients need (see [`crate::Requirements`]).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("the server's configuration does not fit: {}", list(.problems))]
pub struct ServerModeError {
    /// Every unmet requirement, in the order synch mode, coach, fullstate l, fullstate r.
    pub problems: Vec<ModeProblem>,
}

fn list(problems: &[ModeProblem]) -> String {
    problems
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// What went wrong while talking to the server.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ClientError {
    /// The host name did not resolve to an address.
    #[error("cannot resolve server address `{host}:{port}`")]
    Resolve {
        /// Host given.
        host: String,
        /// Port given.
        port: u16,
    },
    /// A socket operation failed.
    #[error("UDP {context}: {source}")]
    Io {
        /// What was being done.
        context: &'static str,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The server's port refused our datagrams (ICMP port unreachable): no server runs
    /// there any more.
    #[error("the server is gone (its port refuses datagrams) while {waiting_for}")]
    ServerGone {
        /// What the client was doing.
        waiting_for: &'static str,
    },
    /// Nothing arrived in time. In synch mode the server itself steps after about 1.25 s
    /// when a client misses a cycle, so a timeout above that means the server is gone or
    /// stuck.
    #[error("no answer from the server within {after:?} while waiting for {waiting_for}")]
    Timeout {
        /// What the client was waiting for.
        waiting_for: &'static str,
        /// How long it waited.
        after: Duration,
    },
    /// The server answered a command (an init, or a trainer command) with `(error …)`.
    #[error("the server refused `{command}`: {code}")]
    Refused {
        /// The command as sent.
        command: String,
        /// The server's error code.
        code: ServerErrorCode,
    },
    /// A datagram from the server could not be parsed.
    #[error("cannot parse a server message ({source}): {excerpt}")]
    Parse {
        /// The first 120 characters of the message.
        excerpt: String,
        /// Why it failed.
        #[source]
        source: ParseError,
    },
    /// A command could not be encoded.
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// The server's `server_param` shows a configuration the client cannot work with.
    #[error(transparent)]
    ServerMode(#[from] ServerModeError),
    /// The server's parameters cannot be mapped onto soccer-sim's.
    #[error(transparent)]
    Params(#[from] ParamMapError),
    /// A message arrived that makes no sense at this point of the protocol.
    #[error("unexpected message while waiting for {waiting_for}: {excerpt}")]
    Unexpected {
        /// What the client was waiting for.
        waiting_for: &'static str,
        /// The first 120 characters of the message.
        excerpt: String,
    },
    /// Sensory messages of several cycles arrived without a `(think)`: the server is not
    /// in synch mode.
    #[error("the server sent cycles {first} to {last} without a (think): it is not in synch mode")]
    NoThink {
        /// First cycle seen.
        first: u32,
        /// Latest cycle seen.
        last: u32,
    },
    /// A cycle's messages lack the exact state the client needs (fullstate or see_global).
    #[error("cycle {time} ended without a `{missing}` message (is fullstate / eye on?)")]
    MissingState {
        /// The cycle.
        time: u32,
        /// The missing message kind.
        missing: &'static str,
    },
    /// The clients of a [`crate::Session`] are at different cycles.
    #[error("clients out of step: left at {left}, right at {right}, trainer at {trainer}")]
    OutOfStep {
        /// Left player's cycle.
        left: u32,
        /// Right player's cycle.
        right: u32,
        /// Trainer's cycle.
        trainer: u32,
    },
}

impl ClientError {
    /// True for [`ClientError::Timeout`] and [`ClientError::ServerGone`]: the server stopped
    /// answering.
    #[must_use]
    pub fn is_server_gone(&self) -> bool {
        matches!(
            self,
            ClientError::Timeout { .. } | ClientError::ServerGone { .. }
        )
    }
}

/// The first `n` characters of `s` (for error messages).
pub(crate) fn excerpt(s: &str, n: usize) -> String {
    let mut out: String = s.chars().take(n).collect();
    if s.chars().nth(n).is_some() {
        out.push('…');
    }
    out
}
