//! What the commands share: configuration files, flags onto configurations, the thread
//! pool, the configuration set, the live-server connection and the stop flag.

use anyhow::{bail, Context, Result};
use dribble_learn::{ConfigSet, TrainConfig};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::cli::{AdversaryKind, BackendArgs, ConfigSetArgs, LearnerArgs};

/// Reads a training configuration file (TOML, every key optional).
pub fn load_config_file(path: &Path) -> Result<TrainConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    TrainConfig::from_toml(&text).with_context(|| format!("{}: bad configuration", path.display()))
}

/// Reads a task file: a `[task]` table as in a training configuration, or the task's keys
/// at the top level.
pub fn load_task_file(path: &Path) -> Result<dribble_task::DribbleConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let bad = |e: toml::de::Error| {
        anyhow::anyhow!(
            "{}: {}",
            path.display(),
            dribble_learn::toml_error(&text, &e)
        )
    };
    let value: toml::Table = toml::from_str(&text).map_err(bad)?;
    let task = if value.contains_key("task") {
        TrainConfig::from_toml(&text)
            .with_context(|| format!("{}: bad configuration", path.display()))?
            .task
    } else {
        toml::from_str(&text).map_err(bad)?
    };
    task.validate()
        .with_context(|| format!("{}: bad task", path.display()))?;
    Ok(task)
}

/// The learner flags that were given, as (flag, value) pairs, applied to `c`.
pub fn apply_learner(c: &mut TrainConfig, l: &LearnerArgs) {
    if let Some(v) = l.variant {
        c.variant = v.into();
    }
    if let Some(v) = l.alpha {
        c.alpha = v;
    }
    if let Some(v) = l.epsilon {
        c.epsilon = v;
    }
    if let Some(v) = l.gamma {
        c.gamma = v;
    }
    if let Some(v) = l.lambda {
        c.lambda = v;
    }
    if let Some(v) = l.offsets {
        c.offsets = v.into();
    }
}

/// A rayon pool of `threads` (default: all cores).
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let n = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if n == 0 {
        bail!("--threads must be at least 1");
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .context("cannot start the worker threads")
}

/// The configuration set the flags name (default: the fixed test set). Generated sets use
/// `placement` (the task's).
pub fn config_set(a: &ConfigSetArgs, placement: dribble_task::Placement) -> Result<ConfigSet> {
    if let Some(f) = &a.configs_file {
        return Ok(ConfigSet::from_csv(f)?);
    }
    if let Some(seed) = a.config_seed {
        let count = a.configs.unwrap_or(10_000);
        if count == 0 {
            bail!("--configs must be at least 1");
        }
        return Ok(ConfigSet::Generated {
            seed,
            count,
            placement,
        });
    }
    Ok(ConfigSet::TestV1)
}

/// Connects to the live server: the trainer, then the dribbler (team `Dribbler`, left)
/// and the adversary (team `Adversary`, right, or an external client); reports every
/// server parameter that differs from the task's.
pub fn connect(
    b: &BackendArgs,
    expected: &soccer_sim::ServerParams,
) -> Result<rcss_client::LiveWorld> {
    let mut cfg = rcss_client::SessionConfig::new(&b.host, b.port);
    if let Some(p) = b.coach_port {
        cfg.trainer_port = p;
    }
    cfg.left_team = "Dribbler".into();
    cfg.right_team = "Adversary".into();
    if b.adversary == AdversaryKind::External {
        bail!("--adversary external is not available in this build");
    }
    let w = rcss_client::LiveWorld::connect(&cfg, expected).with_context(|| {
        format!(
            "cannot run on the rcssserver at {}:{} (trainer port {})",
            b.host, b.port, cfg.trainer_port
        )
    })?;
    for d in w.differences() {
        eprintln!("dribble: warning: the server's parameters differ from the task's: {d}");
    }
    Ok(w)
}

/// The flag that Ctrl-C (SIGINT) and SIGTERM set: commands stop at their next safe point.
/// A second signal exits at once with status 130.
#[derive(Debug, Clone)]
pub struct Stop(Arc<AtomicBool>);

impl Stop {
    /// Installs the handler (once per process; later calls return an unset flag that the
    /// first handler does not know, which only tests do).
    pub fn install() -> Stop {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        let _ = ctrlc::set_handler(move || {
            if f.swap(true, Ordering::SeqCst) {
                eprintln!(
                    "\ndribble: stopped at once (second interrupt); the last checkpoint is kept"
                );
                std::process::exit(crate::EXIT_INTERRUPTED);
            }
            eprintln!(
                "\ndribble: interrupted: finishing up to the next safe point (Ctrl-C again to quit at once)"
            );
        });
        Stop(flag)
    }

    /// True once a signal arrived.
    pub fn requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// The flag itself.
    pub fn flag(&self) -> &AtomicBool {
        &self.0
    }

    /// A shared handle of the flag.
    pub fn shared(&self) -> Arc<AtomicBool> {
        self.0.clone()
    }
}
