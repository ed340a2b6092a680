//! The agent's configuration and its validation.

use serde::{Deserialize, Serialize};

/// The learning rule: the bootstrap target of an update (what the value of the next state is
/// taken to be) and, for true online Sarsa, how the traces are kept.
///
/// With `q = Q(s', ·)` and the next action `a'` (drawn ε-greedily in every case, so the
/// behaviour is the same):
///
/// | rule | target value of `s'` |
/// |---|---|
/// | [`Rule::Sarsa`] (default) | `q[a']` (on-policy) |
/// | [`Rule::QLearning`] | `max q` (off-policy, the greedy policy's value) |
/// | [`Rule::ExpectedSarsa`] | `(1 − ε) · max q + ε · mean q`, the expectation of `q[a']` under ε-greedy |
/// | [`Rule::TrueOnlineSarsa`] | `q[a']`, as Sarsa |
///
/// With λ > 0, Q-learning is Watkins's Q(λ): the traces are cleared after an exploratory
/// (non-greedy) action. Expected Sarsa keeps Sarsa's traces: replacing, as keepaway's
/// `LinearSarsaAgent` (see [`SarsaAgent::step`](crate::SarsaAgent::step)).
///
/// True online Sarsa(λ) (van Seijen, Mahmood, Pilarski, Machado & Sutton, "True online
/// temporal-difference learning", JMLR 2016; Sutton & Barto 2018, §12.8) keeps dutch traces
/// instead. With `x` the active features of (s, a) (a repeated index counts once), `α' = α / m`
/// the step of one weight and a decision of τ cycles:
///
/// ```text
/// e ← γ^τ λ e + (1 − α' γ^τ λ eᵀx) x          (when (s, a) is chosen)
/// w ← w + α' (δ + Q − Q_old) e − α' (Q − Q_old) x
/// ```
///
/// where `Q` is Q(s, a) with the current weights and `Q_old` its value when the update one
/// decision before bootstrapped from it. Its weights are those of the online λ-return
/// algorithm (the forward view) at every step, for a constant `α'`. With λ = 0 (or γλ below
/// the trace cut-off) it is one-step Sarsa.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// Sarsa: the value of the action actually taken next.
    #[default]
    Sarsa,
    /// Q-learning: the value of the greedy action.
    QLearning,
    /// Expected Sarsa: the ε-greedy expectation.
    ExpectedSarsa,
    /// True online Sarsa(λ): Sarsa's target, dutch traces.
    TrueOnlineSarsa,
}

impl Rule {
    /// The value of the next state under this rule, from its action values `q`, the next
    /// action `next` and the exploration rate `epsilon`.
    ///
    /// ```
    /// use sarsa::Rule;
    /// let q = [1.0, 3.0, 2.0];
    /// assert_eq!(Rule::Sarsa.target_value(&q, 2, 0.1), 2.0);
    /// assert_eq!(Rule::TrueOnlineSarsa.target_value(&q, 2, 0.1), 2.0);
    /// assert_eq!(Rule::QLearning.target_value(&q, 2, 0.1), 3.0);
    /// assert!((Rule::ExpectedSarsa.target_value(&q, 2, 0.1) - (0.9 * 3.0 + 0.1 * 2.0)).abs() < 1e-12);
    /// ```
    ///
    /// # Panics
    /// If `q` is empty or `next` is not an index of it.
    #[must_use]
    pub fn target_value(self, q: &[f64], next: usize, epsilon: f64) -> f64 {
        match self {
            Rule::Sarsa | Rule::TrueOnlineSarsa => q[next],
            Rule::QLearning => max_of(q),
            Rule::ExpectedSarsa => {
                let mean = q.iter().sum::<f64>() / q.len() as f64;
                (1.0 - epsilon) * max_of(q) + epsilon * mean
            }
        }
    }
}

/// The largest of `q` (which is not empty).
pub(crate) fn max_of(q: &[f64]) -> f64 {
    q.iter().copied().fold(q[0], f64::max)
}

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
    /// The learning rule ([`Rule`]). Default [`Rule::Sarsa`].
    #[serde(default)]
    pub rule: Rule,
    /// The weight a feature starts with when the table grows to it, and the weight of an index
    /// beyond the table in a read-only lookup (finite). Default 0. With `m` active features per
    /// state, `q0 / m` starts every unseen Q(s, a) at `q0`: optimistic initialisation when `q0`
    /// is above the values the task can pay.
    #[serde(default)]
    pub initial_weight: f64,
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
            rule: Rule::Sarsa,
            initial_weight: 0.0,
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
        if !self.initial_weight.is_finite() {
            return Err(ConfigError::OutOfRange {
                name: "initial_weight",
                value: self.initial_weight,
                range: "the finite numbers",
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
            (
                SarsaConfig {
                    initial_weight: f64::NAN,
                    ..base
                },
                "initial_weight = NaN is outside the finite numbers",
            ),
        ];
        for (config, message) in cases {
            assert_eq!(config.validate().unwrap_err().to_string(), *message);
        }
    }
}
