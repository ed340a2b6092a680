//! A run folder: `config.toml`, `log.csv`, `weights.bin`, `checkpoint.bin` and, once tested,
//! `test.json`; and [`RunDir::train`], which trains a run in its folder with periodic
//! checkpoints.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};
use soccer_sim::SoccerWorld;

use crate::config::TrainConfig;
use crate::error::LearnError;
use crate::eval::EvalResult;
use crate::model::Policy;
use crate::train::{Checkpoint, EpisodeRow, Trainer};

/// A row of the study's five actions: the columns a log has when no episode used a sixth
/// action (the `extra` columns then read back as 0).
#[derive(Serialize)]
struct StudyRow<'a> {
    episode: u64,
    outcome: &'a str,
    cycles: u32,
    decisions: u32,
    hold: u32,
    d30_5: u32,
    d330_5: u32,
    d0_5: u32,
    d0_10: u32,
}

/// Writes per-episode rows as CSV (with a header), atomically. The columns of the
/// actions beyond the study's five (`extra1` to `extra4`) are written only when some row
/// used one, so that a log of the study's action set keeps the study's columns.
///
/// # Errors
/// The file cannot be written.
pub fn write_log(path: &Path, rows: &[EpisodeRow]) -> Result<(), LearnError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let extras = rows
        .iter()
        .any(|r| r.extra1 + r.extra2 + r.extra3 + r.extra4 > 0);
    for r in rows {
        if extras {
            w.serialize(r)
        } else {
            w.serialize(StudyRow {
                episode: r.episode,
                outcome: &r.outcome,
                cycles: r.cycles,
                decisions: r.decisions,
                hold: r.hold,
                d30_5: r.d30_5,
                d330_5: r.d330_5,
                d0_5: r.d0_5,
                d0_10: r.d0_10,
            })
        }
        .map_err(|e| LearnError::text("cannot write", path, e))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| LearnError::text("cannot write", path, e))?;
    Ok(checked_file::write_atomic(path, &bytes)?)
}

/// Reads a per-episode log.
///
/// # Errors
/// The file cannot be read, or a row is bad (named by its number).
pub fn read_log(path: &Path) -> Result<Vec<EpisodeRow>, LearnError> {
    let mut r =
        csv::Reader::from_path(path).map_err(|e| LearnError::text("cannot read", path, e))?;
    let mut rows = Vec::new();
    for (i, row) in r.deserialize().enumerate() {
        let row: EpisodeRow = row.map_err(|e| {
            LearnError::text("cannot read", path, format!("bad row {}: {e}", i + 1))
        })?;
        rows.push(row);
    }
    Ok(rows)
}

/// A test result as a run folder keeps it (`test.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TestRecord {
    /// Wins / episodes.
    pub win_rate: f64,
    /// Share of episodes that reached the cycle limit.
    pub timeout_rate: f64,
    /// Which configurations (the description of the set).
    pub configs: String,
    /// The FNV-1a 64 checksum of the `weights.bin` bytes tested, so that a re-run reuses the
    /// result only for the same weights.
    pub weights_fnv1a: u64,
    /// Tiles in the table.
    pub tiles: u32,
    /// The result.
    #[serde(flatten)]
    pub result: EvalResult,
}

/// How a call of [`RunDir::train`] ended.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainReport {
    /// Every row of the run so far (earlier sessions' included).
    pub rows: Vec<EpisodeRow>,
    /// True when the stop flag ended the session early (at a restore point, with a
    /// checkpoint written); false when the run reached its length.
    pub stopped: bool,
}

/// A run's folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    dir: PathBuf,
}

impl RunDir {
    /// The run folder at `dir` (nothing is created yet).
    #[must_use]
    pub fn new(dir: impl Into<PathBuf>) -> RunDir {
        RunDir { dir: dir.into() }
    }

    /// The folder.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// `config.toml`.
    #[must_use]
    pub fn config_path(&self) -> PathBuf {
        self.dir.join("config.toml")
    }

    /// `log.csv`.
    #[must_use]
    pub fn log_path(&self) -> PathBuf {
        self.dir.join("log.csv")
    }

    /// `weights.bin`.
    #[must_use]
    pub fn weights_path(&self) -> PathBuf {
        self.dir.join("weights.bin")
    }

    /// `checkpoint.bin`.
    #[must_use]
    pub fn checkpoint_path(&self) -> PathBuf {
        self.dir.join("checkpoint.bin")
    }

    /// `test.json`.
    #[must_use]
    pub fn test_path(&self) -> PathBuf {
        self.dir.join("test.json")
    }

    /// True when the folder holds (part of) a run.
    #[must_use]
    pub fn holds_run(&self) -> bool {
        self.log_path().exists() || self.checkpoint_path().exists()
    }

    /// Creates the folder.
    ///
    /// # Errors
    /// It cannot be created.
    pub fn create(&self) -> Result<(), LearnError> {
        std::fs::create_dir_all(&self.dir)
            .map_err(|e| LearnError::text("cannot create", &self.dir, e))
    }

    /// Writes `config.toml`.
    ///
    /// # Errors
    /// It cannot be written.
    pub fn write_config(&self, config: &TrainConfig) -> Result<(), LearnError> {
        Ok(checked_file::write_atomic(
            &self.config_path(),
            config.to_toml().as_bytes(),
        )?)
    }

    /// True when `config.toml` holds exactly `config`.
    #[must_use]
    pub fn has_config(&self, config: &TrainConfig) -> bool {
        std::fs::read_to_string(self.config_path()).is_ok_and(|t| t == config.to_toml())
    }

    /// Writes `log.csv`.
    ///
    /// # Errors
    /// It cannot be written.
    pub fn write_log(&self, rows: &[EpisodeRow]) -> Result<(), LearnError> {
        write_log(&self.log_path(), rows)
    }

    /// Reads `log.csv`.
    ///
    /// # Errors
    /// It cannot be read or a row is bad.
    pub fn read_log(&self) -> Result<Vec<EpisodeRow>, LearnError> {
        read_log(&self.log_path())
    }

    /// The first `episodes` rows of `log.csv` (the episodes a checkpoint holds; rows
    /// written after it are dropped).
    ///
    /// # Errors
    /// The log cannot be read or is shorter.
    pub fn log_up_to(&self, episodes: u64) -> Result<Vec<EpisodeRow>, LearnError> {
        let mut rows = self.read_log()?;
        if (rows.len() as u64) < episodes {
            return Err(LearnError::content(
                &self.log_path(),
                format!(
                    "has {} episodes, the checkpoint needs {episodes}",
                    rows.len()
                ),
            ));
        }
        rows.truncate(episodes as usize);
        Ok(rows)
    }

    /// Reads `checkpoint.bin`.
    ///
    /// # Errors
    /// As [`Checkpoint::load`].
    pub fn load_checkpoint(&self) -> Result<Checkpoint, LearnError> {
        Checkpoint::load(&self.checkpoint_path())
    }

    /// Reads `weights.bin`.
    ///
    /// # Errors
    /// As [`Policy::load`].
    pub fn load_policy(&self) -> Result<Policy, LearnError> {
        Policy::load(&self.weights_path())
    }

    /// Writes `test.json` for the current `weights.bin`.
    ///
    /// # Errors
    /// The weights cannot be read or the file written.
    pub fn write_test(
        &self,
        result: &EvalResult,
        configs: &str,
        tiles: u32,
    ) -> Result<(), LearnError> {
        let rec = TestRecord {
            win_rate: result.win_rate(),
            timeout_rate: result.timeout_rate(),
            configs: configs.to_string(),
            weights_fnv1a: self.weights_checksum()?,
            tiles,
            result: result.clone(),
        };
        let text = serde_json::to_string_pretty(&rec).expect("a test record serialises");
        Ok(checked_file::write_atomic(
            &self.test_path(),
            text.as_bytes(),
        )?)
    }

    /// The `test.json` result, if it exists, is readable and belongs to the current
    /// `weights.bin` and to the set `configs`.
    #[must_use]
    pub fn read_test(&self, configs: &str) -> Option<TestRecord> {
        let text = std::fs::read_to_string(self.test_path()).ok()?;
        let rec: TestRecord = serde_json::from_str(&text).ok()?;
        (rec.configs == configs
            && rec.result.complete
            && self.weights_checksum().ok() == Some(rec.weights_fnv1a))
        .then_some(rec)
    }

    pub(crate) fn weights_checksum(&self) -> Result<u64, LearnError> {
        let p = self.weights_path();
        let bytes = std::fs::read(&p).map_err(|e| LearnError::text("cannot read", &p, e))?;
        Ok(checked_file::fnv1a64(&bytes))
    }

    /// Trains `trainer` to the end of its run, starting from the `rows` its checkpoint
    /// holds: `log.csv` and `checkpoint.bin` every `checkpoint_period()` episodes, and at the
    /// end `log.csv`, `weights.bin` and a final checkpoint. `on_episode` is called after each
    /// episode. When `stop` becomes true, the session goes on to the next stamina restore
    /// point (at most `restore period - 1` more episodes), writes the log and a checkpoint
    /// there, and returns with `stopped = true`.
    ///
    /// # Errors
    /// An episode failed (the folder then holds the last checkpoint), or a file could not be
    /// written.
    pub fn train<W: SoccerWorld>(
        &self,
        trainer: &mut Trainer<W>,
        mut rows: Vec<EpisodeRow>,
        on_episode: &mut dyn FnMut(&EpisodeRow),
        stop: Option<&AtomicBool>,
    ) -> Result<TrainReport, LearnError> {
        let period = trainer.config().checkpoint_period();
        let episodes = trainer.config().episodes;
        while !trainer.is_finished() {
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) && trainer.at_restore_point() {
                self.write_log(&rows)?;
                trainer.checkpoint()?.save(&self.checkpoint_path())?;
                return Ok(TrainReport {
                    rows,
                    stopped: true,
                });
            }
            let row = trainer.run_episode()?;
            on_episode(&row);
            rows.push(row);
            let n = trainer.next_episode();
            if period > 0 && n.is_multiple_of(period) && n < episodes {
                self.write_log(&rows)?;
                trainer.checkpoint()?.save(&self.checkpoint_path())?;
            }
        }
        self.write_log(&rows)?;
        trainer.policy().save(&self.weights_path())?;
        if trainer.at_restore_point() {
            trainer.checkpoint()?.save(&self.checkpoint_path())?;
        }
        Ok(TrainReport {
            rows,
            stopped: false,
        })
    }
}
