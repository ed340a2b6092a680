//! [`VecCore`]: N [`TaskEnv`]s stepped in one call, optionally over a rayon pool, with
//! Gymnasium 1.x's next-step autoreset.

use std::sync::Arc;

use dribble_task::{DribbleConfig, StartConfig};
use rayon::prelude::*;
use thiserror::Error;

use crate::task_env::{check_action, EnvError, ResetInfo, StepOut, TaskEnv, OBS_LEN};

/// Why a vector reset or step was refused (nothing was stepped).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum VecError {
    /// A batch of the wrong length.
    #[error("expected {expected} {what}, got {found}")]
    Length {
        /// What the batch holds.
        what: &'static str,
        /// The number of environments.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// Environment `env` refused.
    #[error("environment {env}: {source}")]
    Env {
        /// Its index.
        env: usize,
        /// Why.
        source: EnvError,
    },
    /// The thread pool could not be started.
    #[error("cannot start {0} worker threads")]
    Threads(usize),
}

/// One environment's part of a vector step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VecItem {
    /// The step, or for an environment that was reset in this call, its first observation
    /// with reward 0, `terminated = truncated = false` and duration 0.
    pub step: StepOut,
    /// The environment was reset in this call (its previous step ended an episode).
    pub reset: Option<ResetInfo>,
}

/// N environments with next-step autoreset: the step after the one that ended an
/// episode resets that environment (starting its run's next episode) and ignores its
/// action.
#[derive(Debug)]
pub struct VecCore {
    envs: Vec<TaskEnv>,
    autoreset: Vec<bool>,
    pool: Option<Arc<rayon::ThreadPool>>,
}

impl VecCore {
    /// `n` environments of `config`, stepped over `threads` threads (1: in the calling
    /// thread); `record` keeps per-cycle frames (for rendering).
    ///
    /// # Errors
    /// The configuration does not validate, `n` or `threads` is 0, or the threads cannot
    /// be started.
    pub fn new(
        config: &DribbleConfig,
        n: usize,
        threads: usize,
        record: bool,
    ) -> Result<Self, Box<dyn std::error::Error + Send + Sync>> {
        if n == 0 {
            return Err("num_envs must be at least 1".into());
        }
        if threads == 0 {
            return Err("threads must be at least 1".into());
        }
        let env = TaskEnv::new(config.clone(), record)?;
        let pool = if threads > 1 {
            Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|_| VecError::Threads(threads))?,
            ))
        } else {
            None
        };
        Ok(VecCore {
            envs: vec![env; n],
            autoreset: vec![false; n],
            pool,
        })
    }

    /// Number of environments.
    #[must_use]
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false (at least one environment).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Worker threads (1 without a pool).
    #[must_use]
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// Environment `i`.
    #[must_use]
    pub fn env(&self, i: usize) -> Option<&TaskEnv> {
        self.envs.get(i)
    }

    fn run<T: Send>(&mut self, f: impl Fn(usize, &mut TaskEnv, &mut bool) -> T + Sync) -> Vec<T> {
        let work = |(i, (e, a)): (usize, (&mut TaskEnv, &mut bool))| f(i, e, a);
        match &self.pool {
            Some(pool) if self.envs.len() > 1 => pool.install(|| {
                self.envs
                    .par_iter_mut()
                    .zip(self.autoreset.par_iter_mut())
                    .enumerate()
                    .map(work)
                    .collect()
            }),
            _ => self
                .envs
                .iter_mut()
                .zip(self.autoreset.iter_mut())
                .enumerate()
                .map(work)
                .collect(),
        }
    }

    /// Resets every environment: environment `i` first takes run seed `seeds[i]` when
    /// given, then starts configuration `config_indices[i]` of `configs` when given, else
    /// its run's next episode.
    ///
    /// # Errors
    /// A batch of the wrong length or a configuration index outside `configs` (checked
    /// before anything is reset).
    pub fn reset(
        &mut self,
        seeds: Option<&[u64]>,
        config_indices: Option<&[Option<i64>]>,
        configs: &[StartConfig],
    ) -> Result<Vec<([f64; OBS_LEN], ResetInfo)>, VecError> {
        let n = self.len();
        for (what, len) in [
            ("seeds", seeds.map(<[u64]>::len)),
            ("config indices", config_indices.map(<[Option<i64>]>::len)),
        ] {
            if let Some(found) = len.filter(|&l| l != n) {
                return Err(VecError::Length {
                    what,
                    expected: n,
                    found,
                });
            }
        }
        for (env, i) in config_indices.unwrap_or(&[]).iter().enumerate() {
            if let Some(&i) = i.as_ref() {
                if usize::try_from(i).map_or(true, |i| i >= configs.len()) {
                    return Err(VecError::Env {
                        env,
                        source: EnvError::ConfigIndex {
                            index: i,
                            len: configs.len(),
                        },
                    });
                }
            }
        }
        let out = self.run(|i, env, auto| {
            *auto = false;
            if let Some(s) = seeds {
                env.seed(s[i]);
            }
            match config_indices.and_then(|c| c[i]) {
                Some(c) => env.reset_config(configs, c),
                None => env.reset_run(),
            }
            .map_err(|source| VecError::Env { env: i, source })
        });
        out.into_iter().collect()
    }

    /// Steps every environment with its action (or autoresets it, see the type).
    ///
    /// # Errors
    /// A batch of the wrong length, a bad action, or an environment never reset (checked
    /// before anything is stepped).
    pub fn step(&mut self, actions: &[i64]) -> Result<Vec<VecItem>, VecError> {
        let n = self.len();
        if actions.len() != n {
            return Err(VecError::Length {
                what: "actions",
                expected: n,
                found: actions.len(),
            });
        }
        for (i, (env, &a)) in self.envs.iter().zip(actions).enumerate() {
            let r = if self.autoreset[i] {
                check_action(a, env.actions()).map(|_| ())
            } else {
                env.check_step(a).map(|_| ())
            };
            r.map_err(|source| VecError::Env { env: i, source })?;
        }
        let out = self.run(|i, env, auto| {
            let r = if *auto {
                env.reset_run().map(|(obs, info)| VecItem {
                    step: StepOut {
                        obs,
                        reward: 0.0,
                        terminated: false,
                        truncated: false,
                        duration: 0,
                        episode_cycles: 0,
                        decision_points: 0,
                        outcome: None,
                        summary: None,
                    },
                    reset: Some(info),
                })
            } else {
                env.step(actions[i])
                    .map(|step| VecItem { step, reset: None })
            };
            if let Ok(it) = &r {
                *auto = it.step.terminated || it.step.truncated;
            }
            r.map_err(|source| VecError::Env { env: i, source })
        });
        out.into_iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Vector trajectories equal single environments' with the same seeds, at 1 and 2
    /// threads, through autoresets.
    #[test]
    fn vector_equals_single_environments() {
        let cfg = DribbleConfig::default();
        let n = 4;
        let seeds: Vec<u64> = (0..n as u64).map(|i| 100 + i).collect();
        let actions = |t: usize, i: usize| ((t * 7 + i * 3) % 5) as i64;
        let mut singles: Vec<TaskEnv> = (0..n)
            .map(|_| TaskEnv::new(cfg.clone(), false).unwrap())
            .collect();
        let mut want = Vec::new();
        for (i, e) in singles.iter_mut().enumerate() {
            e.seed(seeds[i]);
            let (obs, _) = e.reset_run().unwrap();
            let mut traj = vec![obs];
            let mut done = false;
            for t in 0..60 {
                if done {
                    traj.push(e.reset_run().unwrap().0);
                    done = false;
                } else {
                    let s = e.step(actions(t, i)).unwrap();
                    done = s.terminated || s.truncated;
                    traj.push(s.obs);
                }
            }
            want.push(traj);
        }
        for threads in [1, 2] {
            let mut v = VecCore::new(&cfg, n, threads, false).unwrap();
            let first = v.reset(Some(&seeds), None, &[]).unwrap();
            for i in 0..n {
                assert_eq!(first[i].0, want[i][0]);
            }
            for t in 0..60 {
                let a: Vec<i64> = (0..n).map(|i| actions(t, i)).collect();
                let items = v.step(&a).unwrap();
                for i in 0..n {
                    assert_eq!(items[i].step.obs, want[i][t + 1], "env {i}, step {t}");
                }
            }
        }
    }

    #[test]
    fn bad_batches_are_refused_before_stepping() {
        let mut v = VecCore::new(&DribbleConfig::default(), 3, 1, false).unwrap();
        assert!(matches!(
            v.step(&[0, 0, 0]),
            Err(VecError::Env {
                env: 0,
                source: EnvError::NeedsReset
            })
        ));
        v.reset(Some(&[1, 2, 3]), None, &[]).unwrap();
        assert!(matches!(v.step(&[0, 0]), Err(VecError::Length { .. })));
        assert!(matches!(
            v.step(&[0, 9, 0]),
            Err(VecError::Env {
                env: 1,
                source: EnvError::BadAction {
                    action: 9,
                    count: 5
                }
            })
        ));
        let c = dribble_task::test_configs_v1();
        assert!(v
            .reset(None, Some(&[Some(0), None, Some(10_000)]), &c)
            .is_err());
        assert!(VecCore::new(&DribbleConfig::default(), 0, 1, false).is_err());
    }
}
