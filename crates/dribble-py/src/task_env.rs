//! [`TaskEnv`]: `dribble_task::DribbleEnv` with the episode protocol the Python package
//! offers: a run seed whose episode `k` starts exactly as episode `k` of `dribble train
//! --seed`, fixed test configurations started as `dribble eval` starts them, the stamina
//! schedule decided per episode, and errors instead of panics for every misuse.

use dribble_task::seed::derive_seed;
use dribble_task::{
    ActionSet, ConfigError, DribbleAction, DribbleConfig, DribbleEnv, EpisodeSummary, Observation,
    Outcome, StartConfig,
};
use thiserror::Error;

/// Length of an observation (spec §5.1).
pub const OBS_LEN: usize = Observation::LEN;

/// Why a reset or a step was refused. The environment is unchanged by a refused call.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum EnvError {
    /// `step` before the first `reset`.
    #[error("cannot call step() before reset()")]
    NeedsReset,
    /// `step` after the episode ended.
    #[error("the episode has ended (terminated or truncated): call reset() before step()")]
    Ended,
    /// An action outside the task's action set (0..=4 for the study's five).
    #[error("action {action} is not one of the {count} actions 0..={} (Discrete({count}))", count - 1)]
    BadAction {
        /// The action given.
        action: i64,
        /// Actions of the task's set.
        count: usize,
    },
    /// A test-configuration index outside the set.
    #[error("config_index {index} is outside the {len} test configurations (0..{len})")]
    ConfigIndex {
        /// The index asked for.
        index: i64,
        /// Configurations in the set.
        len: usize,
    },
    /// The world failed (never on the embedded simulator).
    #[error("the simulator failed: {0}")]
    World(String),
}

/// Which episode a reset started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EpisodeKind {
    /// Episode `index` of the run (the random placement of `dribble train`).
    Run {
        /// Its index in the run, from 0.
        index: u64,
    },
    /// Test configuration `index` of the environment's test set.
    Config {
        /// Its index in the set.
        index: usize,
    },
}

/// What a reset reports besides the observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResetInfo {
    /// The episode started.
    pub kind: EpisodeKind,
    /// The start configuration (for a run episode, the one drawn for it).
    pub start: StartConfig,
    /// Whether both players were restored (stamina, effort, recovery, capacity) first.
    pub restored: bool,
    /// The dribbler's stamina at the start.
    pub dribbler_stamina: f64,
    /// The adversary's stamina at the start.
    pub adversary_stamina: f64,
}

impl ResetInfo {
    /// The seed of `dribble eval`'s greedy tie-break stream for this episode's start
    /// configuration: `derive_seed(noise_seed, TIE_BREAK, 0)`.
    #[must_use]
    pub fn tie_break_seed(&self) -> u64 {
        tie_break_seed(self.start.noise_seed)
    }
}

/// `dribble eval`'s tie-break seed of a configuration with this noise seed.
#[must_use]
pub fn tie_break_seed(noise_seed: u64) -> u64 {
    derive_seed(noise_seed, dribble_learn::seed::stream::TIE_BREAK, 0)
}

/// One macro-action's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOut {
    /// The observation at the next decision point (or the final one).
    pub obs: [f64; OBS_LEN],
    /// 0, or +1 / -1 at the end.
    pub reward: f64,
    /// The episode reached a terminal state.
    pub terminated: bool,
    /// The cycle limit cut the episode (with `timeout_mode = "Truncate"`).
    pub truncated: bool,
    /// Cycles the macro-action lasted (the τ of γ^τ).
    pub duration: u32,
    /// Cycles since the episode started.
    pub episode_cycles: u32,
    /// Decision points so far, this one included.
    pub decision_points: u32,
    /// The outcome, once the episode has ended.
    pub outcome: Option<Outcome>,
    /// The episode's bookkeeping, once it has ended.
    pub summary: Option<EpisodeSummary>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    NeedsReset,
    Running,
    Ended,
}

/// The dribbling task with the package's episode protocol.
///
/// * [`seed`](Self::seed)`(s)` starts run `s`; each [`reset_run`](Self::reset_run) then
///   starts the run's next episode `k` (0, 1, 2, …) at
///   `DribbleEnv::episode_start(s, k)`: the placement and noise streams of episode `k` of
///   `dribble train --seed s`.
/// * [`reset_config`](Self::reset_config)`(configs, i)` starts configuration `i` with its
///   own noise seed, as `dribble eval` does; the run's episode counter is not touched.
/// * Both players are restored before a run episode whose index is a multiple of the
///   task's `stamina_restore_period`, and before a configuration whose index is one;
///   otherwise their stamina carries over from whatever this environment played last. So
///   configurations `0, 1, …, n-1` played in order are exactly `dribble eval`'s episodes.
///
/// The wrapped environment runs with no restore schedule of its own: a restore is a fresh
/// copy of the environment as built (whose first episode restores both players).
#[derive(Debug, Clone)]
pub struct TaskEnv {
    config: DribbleConfig,
    fresh: DribbleEnv,
    inner: DribbleEnv,
    run_seed: u64,
    next_run_index: u64,
    phase: Phase,
    current: Option<ResetInfo>,
    last_action: Option<DribbleAction>,
    last_outcome: Option<Outcome>,
}

impl TaskEnv {
    /// A new environment for `config`; `record` keeps per-cycle frames (for rendering).
    /// The run seed is 0 until [`seed`](Self::seed).
    ///
    /// # Errors
    /// The configuration does not validate.
    pub fn new(config: DribbleConfig, record: bool) -> Result<Self, ConfigError> {
        config.validate()?;
        let mut inner = config.clone();
        // The restores are decided here (see the type's documentation): the wrapped
        // environment restores only at its first episode.
        inner.stamina_restore_period = u32::MAX;
        inner.record = config.record || record;
        let fresh = DribbleEnv::new(inner, 0)?;
        Ok(TaskEnv {
            config,
            inner: fresh.clone(),
            fresh,
            run_seed: 0,
            next_run_index: 0,
            phase: Phase::NeedsReset,
            current: None,
            last_action: None,
            last_outcome: None,
        })
    }

    /// The task (as given: its own `stamina_restore_period`).
    #[must_use]
    pub fn config(&self) -> &DribbleConfig {
        &self.config
    }

    /// The wrapped environment (its world, its record).
    #[must_use]
    pub fn inner(&self) -> &DribbleEnv {
        &self.inner
    }

    /// The current (or last) episode's start, if any.
    #[must_use]
    pub fn current(&self) -> Option<&ResetInfo> {
        self.current.as_ref()
    }

    /// The last macro-action stepped in this episode.
    #[must_use]
    pub fn last_action(&self) -> Option<DribbleAction> {
        self.last_action
    }

    /// The outcome once the episode has ended.
    #[must_use]
    pub fn last_outcome(&self) -> Option<Outcome> {
        self.last_outcome
    }

    /// The run seed.
    #[must_use]
    pub fn run_seed(&self) -> u64 {
        self.run_seed
    }

    /// Starts run `seed`: the next [`reset_run`](Self::reset_run) is its episode 0.
    pub fn seed(&mut self, seed: u64) {
        self.run_seed = seed;
        self.next_run_index = 0;
    }

    fn restores_at(&self, index: u64) -> bool {
        index.is_multiple_of(u64::from(self.config.stamina_restore_period))
    }

    /// Starts the run's next episode.
    ///
    /// # Errors
    /// The world failed.
    pub fn reset_run(&mut self) -> Result<([f64; OBS_LEN], ResetInfo), EnvError> {
        let index = self.next_run_index;
        let start = self.inner.episode_start(self.run_seed, index);
        let out = self.begin(start, EpisodeKind::Run { index }, self.restores_at(index))?;
        self.next_run_index = index.saturating_add(1);
        Ok(out)
    }

    /// Starts configuration `index` of `configs`.
    ///
    /// # Errors
    /// The index is outside `configs`, or the world failed.
    pub fn reset_config(
        &mut self,
        configs: &[StartConfig],
        index: i64,
    ) -> Result<([f64; OBS_LEN], ResetInfo), EnvError> {
        let bad = EnvError::ConfigIndex {
            index,
            len: configs.len(),
        };
        let i = usize::try_from(index).map_err(|_| bad.clone())?;
        let start = *configs.get(i).ok_or(bad)?;
        self.begin(
            start,
            EpisodeKind::Config { index: i },
            self.restores_at(i as u64),
        )
    }

    fn begin(
        &mut self,
        start: StartConfig,
        kind: EpisodeKind,
        restore: bool,
    ) -> Result<([f64; OBS_LEN], ResetInfo), EnvError> {
        if restore {
            self.inner = self.fresh.clone();
        }
        let (obs, _) = match self.inner.try_reset_to(&start) {
            Ok(r) => r,
            Err(e) => {
                self.phase = Phase::NeedsReset;
                return Err(EnvError::World(e.to_string()));
            }
        };
        let (d, a) = self.stamina();
        let info = ResetInfo {
            kind,
            start,
            restored: restore,
            dribbler_stamina: d,
            adversary_stamina: a,
        };
        self.phase = Phase::Running;
        self.current = Some(info);
        self.last_action = None;
        self.last_outcome = None;
        Ok((obs.to_array(), info))
    }

    /// Both players' stamina now (dribbler, adversary).
    #[must_use]
    pub fn stamina(&self) -> (f64, f64) {
        use soccer_sim::SoccerWorld;
        let (d, a) = self.inner.player_ids();
        let w = self.inner.world();
        let s = |id| SoccerWorld::player(w, id).map_or(f64::NAN, |p| p.stamina);
        (s(d), s(a))
    }

    /// Whether a step would be refused because the episode ended.
    #[must_use]
    pub fn ended(&self) -> bool {
        self.phase == Phase::Ended
    }

    /// Checks a step without running it.
    ///
    /// # Errors
    /// As [`step`](Self::step).
    pub fn check_step(&self, action: i64) -> Result<DribbleAction, EnvError> {
        match self.phase {
            Phase::NeedsReset => return Err(EnvError::NeedsReset),
            Phase::Ended => return Err(EnvError::Ended),
            Phase::Running => {}
        }
        check_action(action, self.actions())
    }

    /// The task's action set (the action space is `Discrete(actions().len())`).
    #[must_use]
    pub fn actions(&self) -> ActionSet {
        self.inner.config().actions
    }

    /// Runs one macro-action (0 HoldBall, 1 Dribble(30,5), 2 Dribble(330,5), 3 Dribble(0,5),
    /// 4 Dribble(0,10)).
    ///
    /// # Errors
    /// Before a reset, after the end, a bad action, or a failed world.
    pub fn step(&mut self, action: i64) -> Result<StepOut, EnvError> {
        let a = self.check_step(action)?;
        let st = match self.inner.try_step(a) {
            Ok(st) => st,
            Err(e) => {
                self.phase = Phase::NeedsReset;
                return Err(EnvError::World(e.to_string()));
            }
        };
        self.last_action = Some(a);
        if st.terminated || st.truncated {
            self.phase = Phase::Ended;
            self.last_outcome = st.info.outcome;
        }
        Ok(StepOut {
            obs: st.observation.to_array(),
            reward: st.reward,
            terminated: st.terminated,
            truncated: st.truncated,
            duration: st.duration_cycles,
            episode_cycles: st.info.episode_cycles,
            decision_points: st.info.decision_points,
            outcome: st.info.outcome,
            summary: st.info.summary,
        })
    }
}

/// The action of index `action` in `set`.
///
/// # Errors
/// [`EnvError::BadAction`] outside `0..set.len()`.
pub fn check_action(action: i64, set: ActionSet) -> Result<DribbleAction, EnvError> {
    usize::try_from(action)
        .ok()
        .and_then(|i| set.get(i))
        .ok_or(EnvError::BadAction {
            action,
            count: set.len(),
        })
}

/// An observation array as the task's [`Observation`].
///
/// # Errors
/// A message when `pos_y` (index 0) is not -1, 0 or 1 (other values are checked by the
/// tile coder: NaN and infinities are refused there).
pub fn observation_from(x: &[f64]) -> Result<Observation, String> {
    if x.len() != OBS_LEN {
        return Err(format!(
            "an observation has {OBS_LEN} values, got {}",
            x.len()
        ));
    }
    let pos_y = if x[0] == -1.0 {
        -1
    } else if x[0] == 0.0 {
        0
    } else if x[0] == 1.0 {
        1
    } else {
        return Err(format!(
            "observation[0] (pos_y) must be -1, 0 or 1, got {}",
            x[0]
        ));
    };
    Ok(Observation {
        pos_y,
        ang_dribbler: x[1],
        ang_dribbler_adversary: x[2],
        ang_ball_adversary: x[3],
        dist_ball_adversary: x[4],
        extras: Default::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use dribble_task::test_configs_v1;

    fn play(env: &mut TaskEnv, action: i64) -> StepOut {
        loop {
            let s = env.step(action).unwrap();
            if s.terminated || s.truncated {
                return s;
            }
        }
    }

    #[test]
    fn misuse_is_an_error_not_a_panic() {
        let mut env = TaskEnv::new(DribbleConfig::default(), false).unwrap();
        assert_eq!(env.step(0), Err(EnvError::NeedsReset));
        env.reset_run().unwrap();
        let bad = |action| EnvError::BadAction { action, count: 5 };
        assert_eq!(env.step(5), Err(bad(5)));
        assert_eq!(env.step(-1), Err(bad(-1)));
        assert_eq!(
            bad(5).to_string(),
            "action 5 is not one of the 5 actions 0..=4 (Discrete(5))"
        );
        // A larger action set takes its own indices.
        let mut long = TaskEnv::new(
            DribbleConfig {
                actions: ActionSet::Long,
                ..DribbleConfig::default()
            },
            false,
        )
        .unwrap();
        assert_eq!(long.actions().len(), 9);
        long.reset_run().unwrap();
        assert!(long.check_step(8).is_ok());
        assert_eq!(
            long.step(9),
            Err(EnvError::BadAction {
                action: 9,
                count: 9
            })
        );
        play(&mut env, 4);
        assert_eq!(env.step(0), Err(EnvError::Ended));
        let c = test_configs_v1();
        assert!(matches!(
            env.reset_config(&c, 10_000),
            Err(EnvError::ConfigIndex { index: 10_000, .. })
        ));
        assert!(env.reset_config(&c, -1).is_err());
    }

    #[test]
    fn run_episodes_follow_the_training_streams_and_schedule() {
        let mut env = TaskEnv::new(DribbleConfig::default(), false).unwrap();
        env.seed(9);
        let mut restored = Vec::new();
        for k in 0..7 {
            let (_, info) = env.reset_run().unwrap();
            assert_eq!(info.kind, EpisodeKind::Run { index: k });
            assert_eq!(info.start, env.inner().episode_start(9, k));
            restored.push(info.restored);
            play(&mut env, 0);
        }
        assert_eq!(restored, [true, false, false, false, false, true, false]);
        // Stamina carried over: episode 1 starts below the maximum after a dribbled one.
        env.seed(9);
        env.reset_run().unwrap();
        let full = env.stamina();
        play(&mut env, 4);
        let (_, info) = env.reset_run().unwrap();
        assert!(info.dribbler_stamina < full.0, "{info:?}");
    }

    #[test]
    fn configurations_in_order_are_dribble_evals_episodes() {
        // The same procedure as dribble_learn's evaluation, with a fixed policy.
        let configs = &test_configs_v1()[..12];
        let task = DribbleConfig::default();
        let mut reference = DribbleEnv::new(task.clone(), 0).unwrap();
        let mut env = TaskEnv::new(task, false).unwrap();
        for (i, c) in configs.iter().enumerate() {
            reference.reset_to(c);
            let (_, info) = env.reset_config(configs, i as i64).unwrap();
            assert_eq!(info.restored, i % 5 == 0);
            loop {
                let a = (i % 5) as i64;
                let want = reference.step(check_action(a, ActionSet::Study).unwrap());
                let got = env.step(a).unwrap();
                assert_eq!(got.obs, want.observation.to_array());
                assert_eq!(got.duration, want.duration_cycles);
                if got.terminated {
                    assert_eq!(
                        got.summary.map(|s| s.cycles),
                        want.info.summary.map(|s| s.cycles)
                    );
                    break;
                }
            }
        }
    }

    #[test]
    fn observation_arrays_are_checked() {
        assert!(observation_from(&[0.0, 1.0, 2.0, 3.0, 4.0]).is_ok());
        assert!(observation_from(&[0.5, 1.0, 2.0, 3.0, 4.0]).is_err());
        assert!(observation_from(&[f64::NAN, 1.0, 2.0, 3.0, 4.0]).is_err());
        assert!(observation_from(&[0.0, 1.0]).is_err());
    }
}
