//! The agent's configuration and its validation.

use serde::{Deserialize, Serialize};

/// Parameters of a [`SarsaAgent`](crate::SarsaAgent).
///
/// [`SarsaConfig::new`] gives keepaway's `LinearSarsaAgent` defaults (α = 0.125, ε = 0.01, γ = 1,
/// λ = 0, trace cut-off 0.01, at most 100,000 live traces). Change single fields with struct update
/// syntax; [`SarsaAgent::new`](crate::SarsaAgent::new) checks them all:
///
/// ```
/// use sarsa::SarsaConfig;
/// let config = SarsaConfig { alpha: 0.5, epsilon: 0.0, ..SarsaConfig::new(3) };
/// assert_eq!(config.num_actions, 3);
/// assert_eq!(config.gamma, 1.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SarsaConfig {
    /// Number of actions `A`, at least 1. Actions are the indices `0..A`. No default: [`SarsaConfig::new`]
    /// takes it.
    pub num_actions: u32,
    /// Step size α in `[0, 1]`: the fraction of the TD error removed from Q(s, a) by one update when
    /// the active features of `s` are distinct. Every traced weight moves by `(α / m) · δ · e`, where
    /// `m` is the number of active features of the state being updated. Default 0.125.
    pub alpha: f64,
    /// Exploration rate ε in `[0, 1]`: the probability of a uniformly random action (which may be the
    /// greedy one). Default 0.01.
    pub epsilon: f64,
    /// Discount γ per cycle, in `[0, 1]`. A step that lasted τ cycles discounts by γ^τ. Default 1.
    pub gamma: f64,
    /// Trace decay λ in `[0, 1]`. With the default 0 (or whenever γ·λ is below the cut-off) the agent is
    /// one-step Sarsa and keeps no trace list. Default 0.
    pub lambda: f64,
    /// Replacing traces smaller than this are dropped, in `(0, 1]`. Default 0.01, as in keepaway.
    pub trace_cutoff: f64,
    /// Most live traces, at least 1. When a new trace would exceed it the cut-off is raised by 10 %
    /// until enough traces fall below it, as in keepaway (the raised cut-off stays). Default 100,000.
    pub max_traces: u32,
    /// Feature indices must be below this, at least 1. The weight table grows to the largest index
    /// seen, so this bounds memory at `max_features · A · 8` bytes. Default 2^22 (4,194,304).
    pub max_features: u32,
}

impl SarsaConfig {
    /// Keepaway's defaults for `num_actions` actions (see the type's documentation).
    #[must_use]
    pub fn new(num_actions: u32) -> Self {
        Self {
            num_actions,
            alpha: 0.125,
            epsilon: 0.01,
            gamma: 1.0,
            lambda: 0.0,
            trace_cutoff: 0.01,
            max_traces: 100_000,
            max_features: 1 << 22,
        }
    }

    /// Checks every field against the range in its documentation.
    ///
    /// # Errors
    /// [`ConfigError::NoActions`], [`ConfigError::OutOfRange`] or [`ConfigError::Zero`] for the first
    /// field that is wrong.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.num_actions == 0 {
            return Err(ConfigError::NoActions);
        }
        check_unit("alpha", self.alpha)?;
        check_unit("epsilon", self.epsilon)?;
        check_unit("gamma", self.gamma)?;
        check_unit("lambda", self.lambda)?;
        check_unit("trace_cutoff", self.trace_cutoff)?;
        if self.trace_cutoff == 0.0 {
            return Err(ConfigError::OutOfRange {
                name: "trace_cutoff",
                value: 0.0,
                range: "(0, 1]",
            });
        }
        if self.max_traces == 0 {
            return Err(ConfigError::Zero { name: "max_traces" });
        }
        if self.max_features == 0 {
            return Err(ConfigError::Zero {
                name: "max_features",
            });
        }
        // `max_features · A` weights must be addressable.
        if (self.max_features as u64)
            .checked_mul(self.num_actions as u64)
            .is_none_or(|n| n > isize::MAX as u64 / 8)
        {
            return Err(ConfigError::TooLarge);
        }
        Ok(())
    }
}

pub(crate) fn check_unit(name: &'static str, value: f64) -> Result<(), ConfigError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value,
            range: "[0, 1]",
        })
    }
}

/// Why a [`SarsaConfig`] was refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// `num_actions` was 0.
    #[error("num_actions must be at least 1")]
    NoActions,
    /// A real parameter was NaN or outside its range.
    #[error("{name} = {value} is outside {range}")]
    OutOfRange {
        /// The field's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, as text.
        range: &'static str,
    },
    /// A count that must be at least 1 was 0.
    #[error("{name} must be at least 1")]
    Zero {
        /// The field's name.
        name: &'static str,
    },
    /// `max_features · num_actions` weights would not fit in memory's address space.
    #[error("max_features * num_actions weights cannot be addressed")]
    TooLarge,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(SarsaConfig::new(5).validate(), Ok(()));
    }

    #[test]
    fn bad_fields_are_named() {
        let base = SarsaConfig::new(5);
        let cases: &[(SarsaConfig, &str)] = &[
            (
                SarsaConfig {
                    num_actions: 0,
                    ..base
                },
                "num_actions must be at least 1",
            ),
            (
                SarsaConfig {
                    alpha: -0.1,
                    ..base
                },
                "alpha = -0.1 is outside [0, 1]",
            ),
            (
                SarsaConfig {
                    alpha: f64::NAN,
                    ..base
                },
                "alpha = NaN is outside [0, 1]",
            ),
            (
                SarsaConfig {
                    epsilon: 1.5,
                    ..base
                },
                "epsilon = 1.5 is outside [0, 1]",
            ),
            (
                SarsaConfig {
                    gamma: f64::INFINITY,
                    ..base
                },
                "gamma = inf is outside [0, 1]",
            ),
            (
                SarsaConfig {
                    lambda: 2.0,
                    ..base
                },
                "lambda = 2 is outside [0, 1]",
            ),
            (
                SarsaConfig {
                    trace_cutoff: 0.0,
                    ..base
                },
                "trace_cutoff = 0 is outside (0, 1]",
            ),
            (
                SarsaConfig {
                    max_traces: 0,
                    ..base
                },
                "max_traces must be at least 1",
            ),
            (
                SarsaConfig {
                    max_features: 0,
                    ..base
                },
                "max_features must be at least 1",
            ),
        ];
        for (config, message) in cases {
            assert_eq!(config.validate().unwrap_err().to_string(), *message);
        }
    }
}
