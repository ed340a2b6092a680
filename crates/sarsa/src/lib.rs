//! Linear SMDP Sarsa(λ) over sparse binary features, after the keepaway agent of Stone, Sutton and
//! Kuhlmann (`LinearSarsaAgent`).
//!
//! A state is the list of its active feature indices, `&[u32]`, however they were made (tile coding,
//! one-hot, hashing); the crate knows nothing else about them. Q(s, a) is the sum of the weights of
//! action `a` at the active features. A [`SarsaAgent`] holds the weights of its `A` actions side by
//! side per feature, in a table that grows with zeros as new indices appear.
//!
//! * **Selection**: ε-greedy, ties among greedy actions broken uniformly at random, from a generator
//!   that the caller passes to every call ([`epsilon_greedy`]). Same seed, same binary, same
//!   platform: the same actions and weights, bit for bit.
//! * **Update**: `δ = r + γ^τ · Q(s', a') − Q(s, a)` for a step that lasted τ cycles and earned the
//!   summed reward `r`; every traced weight moves by `(α / m) · δ · e`, with `m` the number of active
//!   features of `s`, so α is the fraction of the error removed from Q(s, a) when they are distinct.
//! * **Targets**: Sarsa's `Q(s', a')` by default; Q-learning's `max Q(s', ·)` or expected Sarsa's
//!   ε-greedy expectation as options ([`Rule`]). New weights start at
//!   [`SarsaConfig::initial_weight`] (0 by default; above 0 for optimistic initialisation).
//! * **Traces**: one-step Sarsa by default (λ = 0, no trace list at all); optional replacing traces
//!   with a cut-off, as in keepaway, or dutch traces: true online Sarsa(λ)
//!   ([`Rule::TrueOnlineSarsa`]), whose weights are the online λ-return algorithm's at every step.
//! * **Episodes**: [`SarsaAgent::start_episode`], [`SarsaAgent::step`], then
//!   [`SarsaAgent::end_episode`] with Gymnasium's two endings, [`EpisodeEnd::Terminated`] (the target
//!   is the reward) or [`EpisodeEnd::Truncated`] (bootstrap from the last state).
//! * **Evaluation**: [`SarsaAgent::set_frozen`] (α = 0, ε = 0).
//! * **Persistence**: [`SarsaAgent::save`] and [`SarsaAgent::load`], an atomically written file with
//!   a magic number, format version, configuration and checksum (see [`persist`]).
//!
//! # Example
//!
//! A corridor of five cells, one feature per cell, two actions (left, right); reaching the right end
//! pays 1.
//!
//! ```
//! use rand::SeedableRng;
//! use sarsa::{EpisodeEnd, SarsaAgent, SarsaConfig};
//!
//! let config = SarsaConfig { alpha: 0.5, epsilon: 0.1, gamma: 0.9, ..SarsaConfig::new(2) };
//! let mut agent = SarsaAgent::new(config)?;
//! let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(42);
//! for _ in 0..200 {
//!     let mut cell = 0u32;
//!     let mut action = agent.start_episode(&[cell], &mut rng);
//!     loop {
//!         cell = if action == 1 { cell + 1 } else { cell.saturating_sub(1) };
//!         if cell == 4 {
//!             agent.end_episode(1.0, 1, EpisodeEnd::Terminated, &mut rng);
//!             break;
//!         }
//!         action = agent.step(0.0, 1, &[cell], &mut rng);
//!     }
//! }
//! // Learned: right is better than left in every cell.
//! for cell in 0..4 {
//!     let q = agent.q_values(&[cell]);
//!     assert!(q[1] > q[0], "cell {cell}: {q:?}");
//! }
//! # Ok::<(), sarsa::ConfigError>(())
//! ```
//!
//! # Determinism
//!
//! The agent owns no generator. Pass a portable, seeded one (for example `rand_pcg::Pcg64Mcg`); each
//! selection draws a fixed, documented sequence from it ([`epsilon_greedy`]). Arithmetic is plain
//! `f64` in a fixed order (no `mul_add`), so results are identical for the same binary and platform.
//!
//! # References
//!
//! * R. S. Sutton and A. G. Barto, *Reinforcement Learning: An Introduction*, 2nd ed., 2018: §10.1
//!   (episodic semi-gradient Sarsa, Mountain Car), §12.7 (Sarsa(λ)) and §12.8 (true online Sarsa(λ)).
//! * H. van Seijen, A. R. Mahmood, P. M. Pilarski, M. C. Machado and R. S. Sutton, "True online
//!   temporal-difference learning", *Journal of Machine Learning Research* 17(145), 2016.
//! * P. Stone, R. S. Sutton and G. Kuhlmann, "Reinforcement learning for RoboCup soccer keepaway",
//!   *Adaptive Behavior* 13(3), 2005.

mod agent;
mod config;
pub mod persist;
mod select;
mod traces;

pub use agent::{EpisodeEnd, QCache, SarsaAgent};
pub use config::{ConfigError, Rule, SarsaConfig};
pub use persist::{PersistError, SavedAgent};
pub use select::{epsilon_greedy, greedy};
