//! The agent: weights, episode state and the three entry points.

use rand::Rng;

use crate::config::{check_unit, max_of, ConfigError, Rule, SarsaConfig};
use crate::select::epsilon_greedy;
use crate::traces::Traces;

/// How an episode ended, in Gymnasium's two kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EpisodeEnd<'a> {
    /// A terminal state of the task: the target is the reward alone (no bootstrap).
    Terminated,
    /// A cut from outside the task (a time limit) in the state with these active features: the agent
    /// bootstraps from them with an action drawn by the ε-greedy rule, as in [`SarsaAgent::step`].
    Truncated(&'a [u32]),
}

/// A linear SMDP Sarsa(λ) agent over sparse binary features, after keepaway's `LinearSarsaAgent`.
///
/// A state is the list of its active feature indices (`&[u32]`); Q(s, a) is the sum of the weights
/// of `a` at those indices. The `A` weights of a feature sit side by side (weight `f · A + a`), and the
/// table grows, with zeros, to the largest index seen while learning.
///
/// Call [`start_episode`](Self::start_episode), then [`step`](Self::step) at every later decision
/// point, then [`end_episode`](Self::end_episode). Each call receives the generator that ε-greedy
/// selection draws from; the agent holds no randomness of its own.
///
/// ```
/// use rand::SeedableRng;
/// use sarsa::{EpisodeEnd, SarsaAgent, SarsaConfig};
/// let mut agent = SarsaAgent::new(SarsaConfig { alpha: 0.5, ..SarsaConfig::new(2) })?;
/// let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
/// let a = agent.start_episode(&[0, 1], &mut rng);
/// agent.end_episode(1.0, 1, EpisodeEnd::Terminated, &mut rng);
/// // One update removes the fraction α of the error: Q(s, a) went from 0 to 0.5.
/// assert_eq!(agent.q_values(&[0, 1])[a], 0.5);
/// # Ok::<(), sarsa::ConfigError>(())
/// ```
#[derive(Clone, Debug)]
pub struct SarsaAgent {
    pub(crate) config: SarsaConfig,
    /// `num_features · A` weights, the `A` of a feature side by side.
    pub(crate) weights: Vec<f64>,
    /// The effective trace cut-off: the configured one, raised when too many traces were live.
    pub(crate) trace_cutoff: f64,
    /// Whether λ-traces are kept (γ·λ at least the cut-off); otherwise one-step Sarsa.
    use_traces: bool,
    frozen: bool,
    in_episode: bool,
    last_features: Vec<u32>,
    last_action: usize,
    traces: Traces,
    /// Scratch: Q(s', ·).
    q: Vec<f64>,
    /// Scratch of the one-step update over at most [`STAMPED_FEATURES_MAX`] features:
    /// `stamps[f] == epoch` once feature `f` has moved in this update (a repeated index
    /// moves once).
    stamps: Vec<u32>,
    epoch: u32,
    /// Scratch of the one-step update over more features: the moved weights, all read
    /// before any is written.
    moved: Vec<f64>,
    /// While frozen: the partial sums of the last Q(s, ·) (see [`QMemo`]).
    memo: QMemo,
    /// True online traces: the value of the remembered (s, a) when the last update
    /// bootstrapped from it (`Q_old`).
    q_old: f64,
    /// True online traces: the weight slots of the remembered (s, a), each once.
    x_slots: Vec<usize>,
}

/// Features per block of [`QMemo`].
const MEMO_BLOCK: usize = 16;

/// [`QMemo`] sums a state of fewer features without itself: its bookkeeping costs more than
/// the few blocks it could share save (measured: 2 % more for a greedy test with 32
/// features, 3.5 % less with 160).
const MEMO_MIN_FEATURES: usize = 4 * MEMO_BLOCK;

/// The one-step update moves weights in place, with stamps (one `u32` per feature) marking
/// the tiles already moved, while there are at most this many features (256 KiB of stamps,
/// which stay in cache); beyond, it reads every old weight before writing any. Both move a
/// repeated index once. Measured: in place is 4 % faster for a task with 2,000 features
/// (the 1-D CMACs' training); stamps for 2^18 features made a step 1.5 times as slow.
const STAMPED_FEATURES_MAX: usize = 1 << 16;

/// A learning step sums Q(s, a) and Q(s', ·) in one loop, their chains of additions
/// overlapping, while there are at most this many weights (1 MiB of `f64`, in cache); with
/// more, each load may miss the cache and two plain loops keep more loads in flight.
/// Measured: one loop is 2.5 % faster for the 1-D CMACs' training (90 KB of weights), and
/// 20 % slower for 160 features drawn from 2^18 (a 10 MB table).
const FUSED_WEIGHTS_MAX: usize = 1 << 17;

/// For a frozen agent, whose weights do not change: the state whose Q-values were summed last and the
/// running sums after every [`MEMO_BLOCK`] of its features. Q(s, a) is summed in feature order, so a state
/// whose features begin with the same whole blocks has the same partial sums, bit for bit, and its sums start
/// from there (consecutive states of an episode often share their first tiles, e.g. the tiles of a variable that
/// did not change when each variable has its own group).
#[derive(Clone, Debug, Default)]
struct QMemo {
    features: Vec<u32>,
    /// `A` sums after 0, `MEMO_BLOCK`, `2 MEMO_BLOCK`, … features (as many blocks as `features` holds whole).
    sums: Vec<f64>,
}

impl QMemo {
    fn clear(&mut self) {
        self.features.clear();
        self.sums.clear();
    }

    /// Q(s, ·) into `out` (as [`accumulate`]), from the longest common run of whole blocks.
    fn q_values(&mut self, weights: &[f64], features: &[u32], out: &mut [f64]) {
        if features.len() < MEMO_MIN_FEATURES {
            self.clear();
            accumulate(weights, features, out);
            return;
        }
        let n = out.len();
        // Whole blocks equal to the last query's, as far as their sums are kept (the sums
        // after block b sit at (b + 1) n; the start, all zeros, at 0).
        let kept = (self.sums.len() / n.max(1)).saturating_sub(1);
        let blocks = features
            .chunks_exact(MEMO_BLOCK)
            .zip(self.features.chunks_exact(MEMO_BLOCK))
            .take(kept)
            .take_while(|(a, b)| a == b)
            .count();
        if self.sums.is_empty() {
            self.sums.resize(n, 0.0);
        }
        out.copy_from_slice(&self.sums[blocks * n..(blocks + 1) * n]);
        self.sums.truncate((blocks + 1) * n);
        self.features.truncate(blocks * MEMO_BLOCK);
        self.features
            .extend_from_slice(&features[blocks * MEMO_BLOCK..]);
        for block in features[blocks * MEMO_BLOCK..].chunks(MEMO_BLOCK) {
            accumulate_onto(weights, block, out);
            if block.len() == MEMO_BLOCK {
                self.sums.extend_from_slice(out);
            }
        }
    }
}

/// Q(s, ·) of an agent whose weights stay as they are while the cache lives, summed from the
/// longest run of whole blocks of features shared with the last query ([`SarsaAgent::q_cache`]).
#[derive(Clone, Debug)]
pub struct QCache<'a> {
    agent: &'a SarsaAgent,
    memo: QMemo,
}

impl QCache<'_> {
    /// Writes Q(s, ·) for the state with active `features` into `out`, as
    /// [`SarsaAgent::q_values_into`] does.
    ///
    /// # Panics
    /// If `out.len()` is not the number of actions.
    pub fn q_values_into(&mut self, features: &[u32], out: &mut [f64]) {
        let agent = self.agent;
        assert_eq!(out.len(), agent.num_actions(), "one output per action");
        self.memo.q_values(&agent.weights, features, out);
        agent.add_unseen(features, out);
    }
}

impl SarsaAgent {
    /// An agent with no feature seen yet (a feature's weights start at the configured initial weight).
    ///
    /// # Errors
    /// The first field of `config` that [`SarsaConfig::validate`] refuses.
    pub fn new(config: SarsaConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self::from_parts(config, Vec::new(), config.trace_cutoff))
    }

    /// Builds an agent from validated parts (`weights.len()` a multiple of `A`).
    pub(crate) fn from_parts(config: SarsaConfig, weights: Vec<f64>, trace_cutoff: f64) -> Self {
        debug_assert_eq!(weights.len() % config.num_actions as usize, 0);
        Self {
            use_traces: config.gamma * config.lambda >= config.trace_cutoff,
            config,
            weights,
            trace_cutoff,
            frozen: false,
            in_episode: false,
            last_features: Vec::new(),
            last_action: 0,
            traces: Traces::default(),
            q: vec![0.0; config.num_actions as usize],
            stamps: Vec::new(),
            epoch: 0,
            moved: Vec::new(),
            memo: QMemo::default(),
            q_old: 0.0,
            x_slots: Vec::new(),
        }
    }

    /// The configuration (with the current α and ε).
    #[must_use]
    pub fn config(&self) -> &SarsaConfig {
        &self.config
    }

    /// The number of actions `A`.
    #[must_use]
    pub fn num_actions(&self) -> usize {
        self.config.num_actions as usize
    }

    /// The size of the weight table in features: one more than the largest index seen while learning.
    #[must_use]
    pub fn num_features(&self) -> usize {
        self.weights.len() / self.num_actions()
    }

    /// All weights, feature-major: the weight of action `a` at feature `f` is `weights()[f · A + a]`.
    #[must_use]
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The trace cut-off in force: the configured one, or higher if `max_traces` was reached.
    #[must_use]
    pub fn trace_cutoff(&self) -> f64 {
        self.trace_cutoff
    }

    /// The number of live eligibility traces (always 0 for one-step Sarsa, which keeps none).
    #[must_use]
    pub fn live_traces(&self) -> usize {
        self.traces.len()
    }

    /// Whether an episode is running (between `start_episode` and `end_episode`).
    #[must_use]
    pub fn in_episode(&self) -> bool {
        self.in_episode
    }

    /// Sets the step size α for later updates (for a schedule, say).
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] if `alpha` is not in `[0, 1]`; the agent is then unchanged.
    pub fn set_alpha(&mut self, alpha: f64) -> Result<(), ConfigError> {
        check_unit("alpha", alpha)?;
        self.config.alpha = alpha;
        Ok(())
    }

    /// Sets the exploration rate ε for later selections.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] if `epsilon` is not in `[0, 1]`; the agent is then unchanged.
    pub fn set_epsilon(&mut self, epsilon: f64) -> Result<(), ConfigError> {
        check_unit("epsilon", epsilon)?;
        self.config.epsilon = epsilon;
        Ok(())
    }

    /// Sets the learning rule for later updates (to continue a run under another rule, say).
    /// Switching to or from [`Rule::TrueOnlineSarsa`] mid-episode restarts the traces from
    /// the current (s, a).
    pub fn set_rule(&mut self, rule: Rule) {
        let dutch = (rule == Rule::TrueOnlineSarsa) != (self.config.rule == Rule::TrueOnlineSarsa);
        self.config.rule = rule;
        if dutch && self.use_traces {
            self.restart_traces();
        }
    }

    /// Freezes (`true`) or thaws the agent. A frozen agent acts greedily (ε = 0, ties still broken at
    /// random from the generator passed in), makes no update (α = 0), keeps no traces and does not grow
    /// its table: the mode for evaluation. The configured α and ε are kept for when it thaws.
    ///
    /// Meant for use between episodes. Mid-episode, traces restart from the current (s, a).
    pub fn set_frozen(&mut self, frozen: bool) {
        self.frozen = frozen;
        self.memo.clear();
        if self.use_traces {
            self.restart_traces();
        }
    }

    /// Whether the agent is frozen (see [`set_frozen`](Self::set_frozen)).
    #[must_use]
    pub fn is_frozen(&self) -> bool {
        self.frozen
    }

    /// Q(s, ·) for the state with active `features` (indices beyond the table count as the initial
    /// weight, 0 by default).
    #[must_use]
    pub fn q_values(&self, features: &[u32]) -> Vec<f64> {
        let mut q = vec![0.0; self.num_actions()];
        self.q_values_into(features, &mut q);
        q
    }

    /// Writes Q(s, ·) for the state with active `features` into `out`.
    ///
    /// # Panics
    /// If `out.len()` is not the number of actions.
    pub fn q_values_into(&self, features: &[u32], out: &mut [f64]) {
        assert_eq!(out.len(), self.num_actions(), "one output per action");
        accumulate(&self.weights, features, out);
        self.add_unseen(features, out);
    }

    /// Sets every action's weight of each of `features` back to the initial weight, as if
    /// no update had reached them (a feature that now stands for other states: a moved
    /// prototype of an adaptive coder). Features beyond the table are already there; the
    /// traces of the features are dropped. Repeated indices are fine.
    ///
    /// ```
    /// use sarsa::{EpisodeEnd, SarsaAgent, SarsaConfig};
    /// use rand::SeedableRng;
    /// let mut agent = SarsaAgent::new(SarsaConfig::new(2))?;
    /// let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    /// agent.start_episode(&[0, 1], &mut rng);
    /// agent.end_episode(1.0, 1, EpisodeEnd::Terminated, &mut rng);
    /// assert!(agent.q_values(&[0]).iter().any(|&q| q != 0.0));
    /// agent.reset_features(&[0, 7]);
    /// assert_eq!(agent.q_values(&[0]), vec![0.0, 0.0]);
    /// assert!(agent.q_values(&[1]).iter().any(|&q| q != 0.0));
    /// # Ok::<(), sarsa::ConfigError>(())
    /// ```
    pub fn reset_features(&mut self, features: &[u32]) {
        let n = self.num_actions();
        let w0 = self.config.initial_weight;
        for &f in features {
            let start = f as usize * n;
            if let Some(w) = self.weights.get_mut(start..start + n) {
                w.fill(w0);
                for a in 0..n {
                    self.traces.remove(start + a);
                }
            }
        }
    }

    /// A cache of Q(s, ·) sums for a run of queries against this agent's current weights
    /// (a greedy test: consecutive states often share their first tiles). It borrows the
    /// agent, so the weights cannot change while it lives; its answers are
    /// [`q_values_into`](Self::q_values_into)'s, bit for bit.
    ///
    /// ```
    /// use sarsa::{SarsaAgent, SarsaConfig};
    /// use rand::SeedableRng;
    /// let mut agent = SarsaAgent::new(SarsaConfig::new(2))?;
    /// let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    /// let a = agent.start_episode(&[3, 1, 4], &mut rng);
    /// agent.end_episode(1.0, 1, sarsa::EpisodeEnd::Terminated, &mut rng);
    /// let mut cache = agent.q_cache();
    /// let mut q = [0.0; 2];
    /// cache.q_values_into(&[3, 1, 4], &mut q);
    /// assert_eq!(q.to_vec(), agent.q_values(&[3, 1, 4]));
    /// assert!(q[a] > 0.0);
    /// # Ok::<(), sarsa::ConfigError>(())
    /// ```
    #[must_use]
    pub fn q_cache(&self) -> QCache<'_> {
        QCache {
            agent: self,
            memo: QMemo::default(),
        }
    }

    /// Adds the initial weight of every feature beyond the table to `out` (nothing when the
    /// initial weight is 0, the default).
    fn add_unseen(&self, features: &[u32], out: &mut [f64]) {
        let w = self.config.initial_weight;
        if w == 0.0 {
            return;
        }
        let bound = self.num_features();
        let unseen = features.iter().filter(|&&f| f as usize >= bound).count();
        if unseen > 0 {
            for q in out.iter_mut() {
                *q += unseen as f64 * w;
            }
        }
    }

    /// Starts an episode in the state with active `features` and returns the first action.
    ///
    /// Clears all traces, selects `a` ε-greedily and traces the tiles of (s, a).
    ///
    /// # Panics
    /// If a feature index is not below `max_features`.
    pub fn start_episode<R: Rng + ?Sized>(&mut self, features: &[u32], rng: &mut R) -> usize {
        self.traces.clear();
        let action = self.select(features, rng);
        self.remember(features, action);
        if self.use_traces && !self.frozen {
            self.start_traces(action);
        }
        self.in_episode = true;
        action
    }

    /// A new decision point: the last action lasted `duration_cycles` cycles (τ) and earned the summed
    /// `reward`; the state now has active `features`. Returns the next action.
    ///
    /// With `δ = reward + γ^τ · Q(s', a') − Q(s, a)` (for [`Rule::Sarsa`]; the other rules put their
    /// value of `s'` in place of `Q(s', a')`), every traced weight moves by `(α / m) · δ · e`,
    /// `m` being the number of active features of `s`. Traces then decay by γ·λ, the other actions'
    /// traces at `s'` are cleared and those of (s', a') set to 1 (replacing traces).
    /// [`Rule::TrueOnlineSarsa`] keeps dutch traces instead (see [`Rule`]).
    ///
    /// # Panics
    /// Outside an episode, if `reward` is not finite, or if a feature index is not below
    /// `max_features`.
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        reward: f64,
        duration_cycles: u32,
        features: &[u32],
        rng: &mut R,
    ) -> usize {
        assert!(
            self.in_episode,
            "SarsaAgent::step called outside an episode"
        );
        assert!(reward.is_finite(), "non-finite reward {reward}");
        if self.frozen {
            let action = self.select(features, rng);
            self.remember(features, action);
            return action;
        }
        // Q(s, a) with the current weights and Q(s', ·) in one pass: their sums are
        // independent chains of additions, so they overlap (each in its own order).
        let q_last = self.select_after_last(features);
        let mut delta = reward - q_last;
        let action = epsilon_greedy(&self.q, self.config.epsilon, rng);
        let discount = self.discount(duration_cycles);
        let next = self.next_value(action);
        delta += discount * next;
        if self.true_online() {
            self.update_true_online(delta, q_last);
            self.q_old = next;
            self.traces
                .decay(discount * self.config.lambda, self.trace_cutoff);
            self.remember(features, action);
            self.add_dutch_trace(action);
            return action;
        }
        self.update(delta);
        if self.use_traces {
            if self.config.rule == Rule::QLearning && self.q[action] < max_of(&self.q) {
                // Watkins: an exploratory action cuts the traces.
                self.traces.clear();
            }
            self.traces
                .decay(self.config.gamma * self.config.lambda, self.trace_cutoff);
            let n = self.num_actions();
            for &f in features {
                for b in (0..n).filter(|&b| b != action) {
                    self.traces.remove(f as usize * n + b);
                }
            }
        }
        self.remember(features, action);
        if self.use_traces {
            self.trace_state(action);
        }
        action
    }

    /// Ends the episode: the last action lasted `duration_cycles` cycles and earned the summed
    /// `reward`, and the episode ended as `end` says.
    ///
    /// The target is `reward` for [`EpisodeEnd::Terminated`], and
    /// `reward + γ^τ · V(s_T)` for [`EpisodeEnd::Truncated`], with `a_T` drawn from `rng` by the
    /// ε-greedy rule and `V(s_T)` the [`Rule`]'s value (Sarsa: `Q(s_T, a_T)`). A frozen agent makes
    /// no update and no draw.
    ///
    /// # Panics
    /// Outside an episode, if `reward` is not finite, or if a feature index is not below
    /// `max_features`.
    pub fn end_episode<R: Rng + ?Sized>(
        &mut self,
        reward: f64,
        duration_cycles: u32,
        end: EpisodeEnd<'_>,
        rng: &mut R,
    ) {
        assert!(
            self.in_episode,
            "SarsaAgent::end_episode called outside an episode"
        );
        assert!(reward.is_finite(), "non-finite reward {reward}");
        if !self.frozen {
            let q_last = self.q_last();
            let mut delta = reward - q_last;
            if let EpisodeEnd::Truncated(features) = end {
                let action = self.select(features, rng);
                delta += self.discount(duration_cycles) * self.next_value(action);
            }
            if self.true_online() {
                self.update_true_online(delta, q_last);
            } else {
                self.update(delta);
            }
        }
        self.traces.clear();
        self.in_episode = false;
    }

    /// Grows the table for `features` (when learning), fills `self.q` and selects an action.
    fn select<R: Rng + ?Sized>(&mut self, features: &[u32], rng: &mut R) -> usize {
        if self.frozen {
            self.memo.q_values(&self.weights, features, &mut self.q);
            if self.config.initial_weight != 0.0 {
                let mut q = std::mem::take(&mut self.q);
                self.add_unseen(features, &mut q);
                self.q = q;
            }
        } else {
            self.ensure_features(features);
            accumulate(&self.weights, features, &mut self.q);
        }
        let epsilon = if self.frozen {
            0.0
        } else {
            self.config.epsilon
        };
        epsilon_greedy(&self.q, epsilon, rng)
    }

    /// For a learning agent: grows the table for `features`, fills `self.q` with Q(s', ·)
    /// for them and returns Q(s, a) of the remembered decision (as [`Self::q_last`]), each
    /// sum made in the order [`accumulate`] and [`Self::q_last`] make it.
    fn select_after_last(&mut self, features: &[u32]) -> f64 {
        self.ensure_features(features);
        let (w, last, a) = (&self.weights, &self.last_features[..], self.last_action);
        let q = &mut self.q;
        match q.len() {
            1 => accumulate_with_last::<1>(w, features, q, last, a),
            2 => accumulate_with_last::<2>(w, features, q, last, a),
            3 => accumulate_with_last::<3>(w, features, q, last, a),
            4 => accumulate_with_last::<4>(w, features, q, last, a),
            5 => accumulate_with_last::<5>(w, features, q, last, a),
            6 => accumulate_with_last::<6>(w, features, q, last, a),
            7 => accumulate_with_last::<7>(w, features, q, last, a),
            8 => accumulate_with_last::<8>(w, features, q, last, a),
            _ => {
                let q_last = self.q_last();
                accumulate(&self.weights, features, &mut self.q);
                q_last
            }
        }
    }

    fn remember(&mut self, features: &[u32], action: usize) {
        self.last_features.clear();
        self.last_features.extend_from_slice(features);
        self.last_action = action;
    }

    /// Q(s, a) of the remembered decision, with the current weights.
    fn q_last(&self) -> f64 {
        let n = self.num_actions();
        let mut q = 0.0;
        for &f in &self.last_features {
            if let Some(w) = self.weights.get(f as usize * n + self.last_action) {
                q += w;
            }
        }
        q
    }

    /// The rule's value of the state whose action values are in `self.q`, `action` being the
    /// next action.
    fn next_value(&self, action: usize) -> f64 {
        self.config
            .rule
            .target_value(&self.q, action, self.config.epsilon)
    }

    fn discount(&self, duration_cycles: u32) -> f64 {
        self.config
            .gamma
            .powi(i32::try_from(duration_cycles).unwrap_or(i32::MAX))
    }

    /// Moves every traced weight by `(α / m) · δ · e`, `m` the feature count of the remembered state.
    fn update(&mut self, delta: f64) {
        let m = self.last_features.len();
        if m == 0 {
            return;
        }
        let step = self.config.alpha / m as f64 * delta;
        if self.use_traces {
            for (slot, e) in self.traces.iter() {
                self.weights[slot] += step * e;
            }
        } else {
            // The implicit traces are the tiles of (s, a), each 1. A repeated index moves once,
            // as a single replacing trace would.
            let n = self.num_actions();
            let a = self.last_action;
            let slot = |f: u32| f as usize * n + a;
            let features = self.weights.len() / n;
            if features > STAMPED_FEATURES_MAX {
                // Stamps this many would miss the cache: read every old weight, then write.
                let w = &mut self.weights;
                self.moved.clear();
                self.moved
                    .extend(self.last_features.iter().map(|&f| w[slot(f)] + step * 1.0));
                for (&f, &v) in self.last_features.iter().zip(&self.moved) {
                    w[slot(f)] = v;
                }
            } else {
                // In place, the stamps marking the tiles already moved.
                if self.stamps.len() < features {
                    self.stamps.resize(features, 0);
                }
                self.epoch = self.epoch.wrapping_add(1);
                if self.epoch == 0 {
                    self.stamps.fill(0);
                    self.epoch = 1;
                }
                let epoch = self.epoch;
                for &f in &self.last_features {
                    let stamp = &mut self.stamps[f as usize];
                    if *stamp != epoch {
                        *stamp = epoch;
                        self.weights[slot(f)] += step * 1.0;
                    }
                }
            }
        }
        debug_assert!(
            self.weights.iter().all(|w| w.is_finite()),
            "a weight became non-finite"
        );
    }

    /// Whether the agent keeps true online (dutch) traces.
    fn true_online(&self) -> bool {
        self.use_traces && self.config.rule == Rule::TrueOnlineSarsa
    }

    /// Clears the traces and, mid-episode in a learning agent, traces the current (s, a)
    /// afresh, as at an episode's start.
    fn restart_traces(&mut self) {
        self.traces.clear();
        if self.in_episode && !self.frozen {
            self.ensure_features_of_last();
            self.start_traces(self.last_action);
        }
    }

    /// The traces of an episode's (or a thawed agent's) first decision, all others cleared.
    fn start_traces(&mut self, action: usize) {
        if self.config.rule == Rule::TrueOnlineSarsa {
            self.q_old = 0.0;
            self.add_dutch_trace(action);
        } else {
            self.trace_state(action);
        }
    }

    /// The step of one weight, `α / m`, for the remembered state's `m` features.
    fn weight_step(&self) -> f64 {
        self.config.alpha / self.last_features.len().max(1) as f64
    }

    /// The dutch-trace step for (remembered state, `action`), the traces already decayed:
    /// `e ← e + (1 − α' eᵀx) x`. Records the slots of `x`.
    fn add_dutch_trace(&mut self, action: usize) {
        let n = self.num_actions();
        self.x_slots.clear();
        self.x_slots
            .extend(self.last_features.iter().map(|&f| f as usize * n + action));
        self.x_slots.sort_unstable();
        self.x_slots.dedup();
        let overlap: f64 = self.x_slots.iter().map(|&slot| self.traces.get(slot)).sum();
        let add = 1.0 - self.weight_step() * overlap;
        for k in 0..self.x_slots.len() {
            self.put_trace(self.x_slots[k], add, true);
        }
    }

    /// True online Sarsa(λ)'s update, `q` being Q(s, a) with the current weights:
    /// `w ← w + α' (δ + Q − Q_old) e − α' (Q − Q_old) x`.
    fn update_true_online(&mut self, delta: f64, q: f64) {
        if self.last_features.is_empty() {
            return;
        }
        let step = self.weight_step();
        let correction = q - self.q_old;
        let traced = step * (delta + correction);
        for (slot, e) in self.traces.iter() {
            self.weights[slot] += traced * e;
        }
        for &slot in &self.x_slots {
            self.weights[slot] -= step * correction;
        }
        debug_assert!(
            self.weights.iter().all(|w| w.is_finite()),
            "a weight became non-finite"
        );
    }

    /// Sets the traces of (remembered state, `action`) to 1, raising the cut-off if there is no room.
    fn trace_state(&mut self, action: usize) {
        let n = self.num_actions();
        for k in 0..self.last_features.len() {
            let slot = self.last_features[k] as usize * n + action;
            self.put_trace(slot, 1.0, false);
        }
    }

    /// Sets the trace of `slot` to `value` (with `accumulate`, adds `value` to it), first raising
    /// the cut-off by 10 % at a time, dropping the traces below it, until there is room.
    fn put_trace(&mut self, slot: usize, value: f64, accumulate: bool) {
        let capacity = self.config.max_traces as usize;
        loop {
            let done = if accumulate {
                self.traces.add(slot, value, capacity)
            } else {
                self.traces.set(slot, value, capacity)
            };
            if done {
                return;
            }
            self.trace_cutoff *= 1.1;
            self.traces.drop_below(self.trace_cutoff);
        }
    }

    fn ensure_features_of_last(&mut self) {
        let features = std::mem::take(&mut self.last_features);
        self.ensure_features(&features);
        self.last_features = features;
    }

    fn ensure_features(&mut self, features: &[u32]) {
        if features.is_empty() {
            return;
        }
        // A fold (unlike `max`, which returns an option) the compiler turns into vector code.
        let max = features.iter().fold(0, |m, &f| m.max(f));
        assert!(
            max < self.config.max_features,
            "feature index {max} is not below max_features = {}",
            self.config.max_features
        );
        let needed = (max as usize + 1) * self.num_actions();
        if needed > self.weights.len() {
            self.weights.resize(needed, self.config.initial_weight);
        }
    }

    /// Test hook: keep the trace list even where one-step Sarsa would do.
    #[cfg(test)]
    pub(crate) fn force_traces(&mut self) {
        self.use_traces = true;
    }
}

/// `out[a] = Σ_f weights[f · A + a]` over `features`, skipping indices beyond the table.
fn accumulate(weights: &[f64], features: &[u32], out: &mut [f64]) {
    out.fill(0.0);
    accumulate_onto(weights, features, out);
}

/// Adds `Σ_f weights[f · A + a]` to `out[a]`, one feature after another (the same additions in the same
/// order whatever the action count); up to 8 actions the rows have a length known to the compiler, which
/// unrolls them.
fn accumulate_onto(weights: &[f64], features: &[u32], out: &mut [f64]) {
    match out.len() {
        1 => accumulate_n::<1>(weights, features, out),
        2 => accumulate_n::<2>(weights, features, out),
        3 => accumulate_n::<3>(weights, features, out),
        4 => accumulate_n::<4>(weights, features, out),
        5 => accumulate_n::<5>(weights, features, out),
        6 => accumulate_n::<6>(weights, features, out),
        7 => accumulate_n::<7>(weights, features, out),
        8 => accumulate_n::<8>(weights, features, out),
        _ => accumulate_any(weights, features, out),
    }
}

/// [`accumulate_onto`] for `N` actions.
#[inline]
fn accumulate_n<const N: usize>(weights: &[f64], features: &[u32], out: &mut [f64]) {
    let mut q: [f64; N] = out.try_into().expect("N sums");
    for &f in features {
        add_row(weights, &mut q, f);
    }
    out.copy_from_slice(&q);
}

/// Adds feature `f`'s row of `N` weights to `q`, nothing for an index beyond the table.
#[inline(always)]
fn add_row<const N: usize>(weights: &[f64], q: &mut [f64; N], f: u32) {
    let start = f as usize * N;
    if let Some(row) = weights.get(start..start + N) {
        let row: &[f64; N] = row.try_into().expect("a row of N weights");
        for (q, w) in q.iter_mut().zip(row) {
            *q += w;
        }
    }
}

/// `out = Σ_f weights[f · N + ·]` over `features` (as [`accumulate`]) and the returned
/// `Σ_g weights[g · N + a]` over `last` (as [`SarsaAgent::q_last`]), in one loop while the
/// weights are few ([`FUSED_WEIGHTS_MAX`]), one after the other beyond: each sum in the
/// same order either way.
#[inline]
fn accumulate_with_last<const N: usize>(
    weights: &[f64],
    features: &[u32],
    out: &mut [f64],
    last: &[u32],
    a: usize,
) -> f64 {
    let mut q = [0.0; N];
    let mut q_last = 0.0;
    let add_last = |q_last: &mut f64, g: u32| {
        if let Some(w) = weights.get(g as usize * N + a) {
            *q_last += w;
        }
    };
    if weights.len() <= FUSED_WEIGHTS_MAX {
        let common = features.len().min(last.len());
        for (&f, &g) in features[..common].iter().zip(&last[..common]) {
            add_row(weights, &mut q, f);
            add_last(&mut q_last, g);
        }
        for &f in &features[common..] {
            add_row(weights, &mut q, f);
        }
        for &g in &last[common..] {
            add_last(&mut q_last, g);
        }
    } else {
        for &g in last {
            add_last(&mut q_last, g);
        }
        for &f in features {
            add_row(weights, &mut q, f);
        }
    }
    out.copy_from_slice(&q);
    q_last
}

/// [`accumulate_onto`] for any number of actions.
fn accumulate_any(weights: &[f64], features: &[u32], out: &mut [f64]) {
    let n = out.len();
    for &f in features {
        let start = f as usize * n;
        if let Some(row) = weights.get(start..start + n) {
            for (q, w) in out.iter_mut().zip(row) {
                *q += w;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    /// A [`QCache`] answers as `q_values_into`, bit for bit, over queries that share prefixes of every
    /// length with the last one, features beyond the table and a non-zero initial weight.
    #[test]
    fn q_cache_answers_as_q_values_into() {
        use rand::Rng;
        let mut rng = Pcg64Mcg::seed_from_u64(17);
        for (n, w0) in [(1u32, 0.0), (5, 0.0), (5, 0.25), (9, -1.5)] {
            let config = SarsaConfig {
                initial_weight: w0,
                ..SarsaConfig::new(n)
            };
            let weights: Vec<f64> = (0..200 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let agent = SarsaAgent::from_parts(config, weights, config.trace_cutoff);
            let mut cache = agent.q_cache();
            let mut last: Vec<u32> = (0..100).map(|_| rng.random_range(0..210)).collect();
            for _ in 0..500 {
                let keep = rng.random_range(0..=last.len());
                let len = rng.random_range(keep.max(1)..=160);
                let mut f = last[..keep].to_vec();
                f.extend((keep..len).map(|_| rng.random_range(0..210u32)));
                let mut want = vec![0.0; n as usize];
                agent.q_values_into(&f, &mut want);
                let mut got = vec![0.0; n as usize];
                cache.q_values_into(&f, &mut got);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want));
                last = f;
            }
        }
    }

    /// The frozen agent's memo gives the bits of a fresh sum, for states that share prefixes of every
    /// length with the last one (and feature indices beyond the table).
    #[test]
    fn memo_sums_are_the_plain_sums_bit_for_bit() {
        use rand::Rng;
        let mut rng = Pcg64Mcg::seed_from_u64(16);
        for n in [1usize, 5, 9] {
            let weights: Vec<f64> = (0..200 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut memo = QMemo::default();
            let mut last: Vec<u32> = (0..100).map(|_| rng.random_range(0..210)).collect();
            for _ in 0..500 {
                let keep = rng.random_range(0..=last.len());
                let len = rng.random_range(keep.max(1)..=160);
                let mut f = last[..keep].to_vec();
                f.extend((keep..len).map(|_| rng.random_range(0..210u32)));
                let mut want = vec![0.0; n];
                accumulate(&weights, &f, &mut want);
                let mut got = vec![0.0; n];
                memo.q_values(&weights, &f, &mut got);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want));
                last = f;
            }
        }
    }

    fn agent(config: SarsaConfig) -> SarsaAgent {
        SarsaAgent::new(config).unwrap()
    }

    /// Runs a fixed random episode sequence and returns the actions chosen.
    fn drive(agent: &mut SarsaAgent, seed: u64, episodes: usize) -> Vec<usize> {
        let mut env = Pcg64Mcg::seed_from_u64(seed);
        let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0xE);
        let mut actions = Vec::new();
        let feats = |env: &mut Pcg64Mcg| -> Vec<u32> {
            (0..4).map(|_| env.random_range(0..12u32)).collect()
        };
        for _ in 0..episodes {
            let s = feats(&mut env);
            actions.push(agent.start_episode(&s, &mut rng));
            for _ in 0..env.random_range(0..6) {
                let s = feats(&mut env);
                let r = env.random_range(-2i32..3) as f64;
                actions.push(agent.step(r, env.random_range(1..4), &s, &mut rng));
            }
            let r = env.random_range(-2i32..3) as f64;
            if env.random_bool(0.5) {
                agent.end_episode(r, 2, EpisodeEnd::Terminated, &mut rng);
            } else {
                let s = feats(&mut env);
                agent.end_episode(r, 2, EpisodeEnd::Truncated(&s), &mut rng);
            }
        }
        actions
    }

    /// One-step Sarsa's steps, against a plain reference written from the definition: Q(s, a)
    /// and Q(s', ·) summed feature by feature in order, each distinct tile of (s, a) moved once
    /// by α/m · δ. States of different lengths with repeated indices, 1 to 9 actions (the
    /// unrolled sums and the general one), tables of few and of many features (both ways of
    /// the update); bit for bit.
    #[test]
    fn one_step_updates_match_a_plain_reference() {
        use rand::Rng;
        for n in 1..=9u32 {
            let config = SarsaConfig {
                alpha: 0.3,
                epsilon: 0.2,
                gamma: 0.9,
                initial_weight: 0.125,
                ..SarsaConfig::new(n)
            };
            let mut ag = agent(config);
            let mut env = Pcg64Mcg::seed_from_u64(u64::from(n));
            let mut rng = Pcg64Mcg::seed_from_u64(99);
            // Indices from 0..60, or (sparse) also beyond STAMPED_FEATURES_MAX: both paths.
            let sparse = n % 2 == 0;
            let feats = |env: &mut Pcg64Mcg| -> Vec<u32> {
                let len = env.random_range(1..40);
                (0..len)
                    .map(|_| {
                        let f = env.random_range(0..60u32);
                        if sparse && env.random_bool(0.5) {
                            f + STAMPED_FEATURES_MAX as u32
                        } else {
                            f
                        }
                    })
                    .collect()
            };
            let s = feats(&mut env);
            ag.start_episode(&s, &mut rng);
            for _ in 0..if sparse { 60 } else { 300 } {
                let s2 = feats(&mut env);
                let (r, tau) = (env.random_range(-2.0..2.0), env.random_range(1..4u32));
                let (last, a) = (ag.last_features.clone(), ag.last_action);
                let nu = n as usize;
                let mut w = ag.weights().to_vec();
                let needed = (*s2.iter().max().unwrap() as usize + 1) * nu;
                if w.len() < needed {
                    w.resize(needed, config.initial_weight);
                }
                let mut q_sa = 0.0;
                for &f in &last {
                    q_sa += w[f as usize * nu + a];
                }
                let mut q2 = vec![0.0; nu];
                for &f in &s2 {
                    for (b, q) in q2.iter_mut().enumerate() {
                        *q += w[f as usize * nu + b];
                    }
                }
                let mut twin = rng.clone();
                let a2 = epsilon_greedy(&q2, config.epsilon, &mut twin);
                let delta = r - q_sa + config.gamma.powi(tau as i32) * q2[a2];
                let step = config.alpha / last.len() as f64 * delta;
                let mut seen = std::collections::HashSet::new();
                for &f in &last {
                    if seen.insert(f) {
                        w[f as usize * nu + a] += step;
                    }
                }
                assert_eq!(ag.step(r, tau, &s2, &mut rng), a2);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(ag.weights()), bits(&w), "{n} actions");
            }
        }
    }

    #[test]
    fn one_step_fast_path_equals_trace_list() {
        // Repeated indices included (features drawn with replacement from 12).
        let config = SarsaConfig {
            alpha: 0.3,
            epsilon: 0.2,
            gamma: 0.9,
            ..SarsaConfig::new(3)
        };
        let mut fast = agent(config);
        let mut listed = agent(config);
        listed.force_traces();
        let a = drive(&mut fast, 5, 200);
        let b = drive(&mut listed, 5, 200);
        assert_eq!(a, b);
        assert_eq!(fast.weights(), listed.weights());
        assert!(fast.weights().iter().any(|&w| w != 0.0));
    }

    #[test]
    fn replacing_traces_by_hand() {
        // Two actions, gamma = 1, lambda = 0.5, alpha = 1, epsilon = 0; features distinct per state.
        let config = SarsaConfig {
            alpha: 1.0,
            epsilon: 0.0,
            lambda: 0.5,
            ..SarsaConfig::new(2)
        };
        let mut ag = agent(config);
        let mut rng = Pcg64Mcg::seed_from_u64(0);
        let a0 = ag.start_episode(&[0], &mut rng);
        let a1 = ag.step(0.0, 1, &[1], &mut rng); // all Q are 0: delta = 0
        assert_eq!(ag.live_traces(), 2); // (0, a0) at 0.5 and (1, a1) at 1
        ag.end_episode(1.0, 1, EpisodeEnd::Terminated, &mut rng);
        // delta = 1 - Q(1, a1) = 1; w(1, a1) += 1, w(0, a0) += 0.5.
        assert_eq!(ag.q_values(&[1])[a1], 1.0);
        assert_eq!(ag.q_values(&[0])[a0], 0.5);
        assert_eq!(ag.live_traces(), 0);
    }

    /// An agent under `rule` (α 0.5, λ 1) that chose action 1 at feature 0, then action 0
    /// there (the weights set to make each greedy in turn), and its generator.
    fn revisited(rule: Rule) -> (SarsaAgent, Pcg64Mcg) {
        let config = SarsaConfig {
            alpha: 0.5,
            epsilon: 0.0,
            lambda: 1.0,
            rule,
            ..SarsaConfig::new(2)
        };
        let mut ag = agent(config);
        ag.weights = vec![0.0, 1.0];
        let mut rng = Pcg64Mcg::seed_from_u64(0);
        assert_eq!(ag.start_episode(&[0], &mut rng), 1);
        ag.weights = vec![2.0, 1.0];
        assert_eq!(ag.step(0.0, 1, &[0], &mut rng), 0);
        (ag, rng)
    }

    #[test]
    fn other_actions_traces_are_cleared_on_revisit() {
        let (ag, _) = revisited(Rule::Sarsa);
        // The trace of (0, 1) was cleared, (0, 0) set to 1: a single live trace.
        assert_eq!(ag.live_traces(), 1);
    }

    #[test]
    fn dutch_traces_keep_the_other_actions_and_a_rule_switch_restarts_them() {
        let (mut ag, mut rng) = revisited(Rule::TrueOnlineSarsa);
        // Unlike replacing traces, (0, 1) keeps its trace beside the new (0, 0).
        assert_eq!(ag.live_traces(), 2);
        assert_eq!(ag.traces.get(1), 1.0);
        // e(0, 0) = 0 + (1 - α' · 0) = 1: it had no trace.
        assert_eq!(ag.traces.get(0), 1.0);
        // Back to replacing traces mid-episode: only the current (s, a) is traced.
        ag.set_rule(Rule::Sarsa);
        assert_eq!(ag.live_traces(), 1);
        assert_eq!(ag.traces.get(0), 1.0);
        // And a dutch step from there accumulates: e(0, 0) = 1 + (1 - 0.5 · 1) = 1.5.
        ag.set_rule(Rule::TrueOnlineSarsa);
        ag.weights = vec![2.0, 1.0];
        assert_eq!(ag.step(0.0, 1, &[0], &mut rng), 0);
        assert_eq!(ag.traces.get(0), 1.5);
    }

    #[test]
    fn max_traces_raises_the_cutoff() {
        let config = SarsaConfig {
            lambda: 0.9,
            max_traces: 8,
            ..SarsaConfig::new(2)
        };
        let mut ag = agent(config);
        let mut rng = Pcg64Mcg::seed_from_u64(0);
        ag.start_episode(&[0, 1, 2, 3], &mut rng);
        ag.step(0.0, 1, &[4, 5, 6, 7], &mut rng);
        assert_eq!(ag.live_traces(), 8);
        ag.step(0.0, 1, &[8, 9, 10, 11], &mut rng);
        assert!(ag.live_traces() <= 8);
        assert!(ag.trace_cutoff() > 0.81, "{}", ag.trace_cutoff());
    }

    #[test]
    fn frozen_agent_neither_learns_nor_grows() {
        let mut ag = agent(SarsaConfig::new(3));
        drive(&mut ag, 1, 20);
        let before = ag.weights().to_vec();
        ag.set_frozen(true);
        let mut rng = Pcg64Mcg::seed_from_u64(9);
        ag.start_episode(&[1_000], &mut rng);
        ag.step(-1.0, 1, &[2, 3], &mut rng);
        ag.end_episode(5.0, 1, EpisodeEnd::Truncated(&[2_000]), &mut rng);
        assert_eq!(ag.weights(), &before[..]);
    }

    #[test]
    fn smdp_discount_uses_duration() {
        let config = SarsaConfig {
            alpha: 1.0,
            epsilon: 0.0,
            gamma: 0.5,
            ..SarsaConfig::new(1)
        };
        let mut ag = agent(config);
        ag.weights = vec![0.0, 8.0];
        let mut rng = Pcg64Mcg::seed_from_u64(0);
        ag.start_episode(&[0], &mut rng);
        ag.step(1.0, 3, &[1], &mut rng);
        // delta = 1 + 0.5^3 · 8 - 0 = 2.
        assert_eq!(ag.weights()[0], 2.0);
    }

    #[test]
    #[should_panic(expected = "outside an episode")]
    fn step_outside_an_episode_panics() {
        let mut ag = agent(SarsaConfig::new(2));
        ag.step(0.0, 1, &[0], &mut Pcg64Mcg::seed_from_u64(0));
    }

    #[test]
    #[should_panic(expected = "not below max_features")]
    fn feature_beyond_max_panics() {
        let mut ag = agent(SarsaConfig {
            max_features: 10,
            ..SarsaConfig::new(2)
        });
        ag.start_episode(&[10], &mut Pcg64Mcg::seed_from_u64(0));
    }
}
