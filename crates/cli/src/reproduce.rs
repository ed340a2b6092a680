//! `dribble reproduce`: the study's protocol (spec §6.2, §6.3) and its report.

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use crate::app::{log_up_to, read_log, train_loop, write_log, ReproduceArgs};
use crate::learn::{derive_seed, stream, EpisodeRow, EvalResult, TrainConfig, Trainer, Variant};
use crate::plot::{bin_win_percent, learning_curves, Curves};

/// Episodes per bin of the learning curves (the study's).
pub const BIN: usize = 500;

/// The study's figures (Carvalho & Oliveira 2011), percent.
pub struct Paper {
    /// Mean win % during training.
    pub train: &'static str,
    /// Win % at the end of training.
    pub end: &'static str,
    /// Greedy win % on the test configurations (the best run's weights).
    pub test: f64,
}

/// The study's numbers per variant.
pub fn paper(v: Variant) -> Paper {
    match v {
        Variant::D5 => Paper {
            train: "≈47",
            end: "≈53",
            test: 58.0,
        },
        Variant::D1 => Paper {
            train: "≈33",
            end: "<30",
            test: 37.0,
        },
    }
}

/// A trained run: variant, run index, its episodes and its model.
type Trained = (Variant, u32, Vec<EpisodeRow>, crate::learn::Model);

struct RunResult {
    variant: Variant,
    run: u32,
    dir: PathBuf,
    rows: Vec<EpisodeRow>,
    test: EvalResult,
}

/// One variant's entry of `summary.json` (fractions in [0, 1]).
#[derive(Debug, Serialize)]
pub struct VariantSummary {
    /// Mean over runs of the win rate over all training episodes.
    pub train_win_mean: f64,
    /// Mean over runs of the win rate of the last 500-episode bin.
    pub final_bin_win_mean: f64,
    /// Greedy test win rate of each run.
    pub test_win: Vec<f64>,
    /// Mean of `test_win`.
    pub test_win_mean: f64,
    /// Sample standard deviation of `test_win` (0 for one run).
    pub test_win_sd: f64,
    /// Weights files, relative to the output folder.
    pub weights: Vec<String>,
    /// Training win rate of each run.
    pub train_win: Vec<f64>,
    /// Index (from 0) of the run with the best training win rate.
    pub best_run: usize,
    /// That run's test win rate: the study's like-for-like figure.
    pub best_run_test_win: f64,
    /// Test outcomes summed over the runs.
    pub test_outcomes: BTreeMap<String, u64>,
    /// Mean cycles per test episode, over the runs.
    pub test_mean_cycles: f64,
    /// Tiles in each run's table at the end.
    pub tiles: Vec<u32>,
}

/// `summary.json`.
#[derive(Debug, Serialize)]
pub struct Summary {
    /// Per variant code.
    pub variants: BTreeMap<String, VariantSummary>,
    /// Episodes per run.
    pub episodes: u64,
    /// Runs per variant.
    pub runs: u32,
    /// Wall-clock seconds of the whole command.
    pub wall_seconds: f64,
    /// Runs taken over finished from an earlier invocation on the same folder (their
    /// training time is not in `wall_seconds`).
    pub reused_runs: u32,
    /// Worker threads.
    pub threads: usize,
    /// The master seed.
    pub master_seed: u64,
    /// The learner and task configuration shared by every run (seed and variant aside).
    pub config: TrainConfig,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

fn win_rate(rows: &[EpisodeRow]) -> f64 {
    if rows.is_empty() {
        0.0
    } else {
        rows.iter().filter(|r| r.won()).count() as f64 / rows.len() as f64
    }
}

fn run_dir(out: &Path, v: Variant, run: u32) -> PathBuf {
    out.join("runs")
        .join(v.code())
        .join(format!("run{}", run + 1))
}

/// Trains (or picks up) one run in its folder: a finished run with the same
/// configuration is reused, an interrupted one resumes from its checkpoint.
fn train_run(
    dir: &Path,
    cfg: &TrainConfig,
    tick: &(dyn Fn() + Sync),
    reused: &AtomicU64,
) -> Result<(Vec<EpisodeRow>, crate::learn::Model)> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let cfg_text = toml::to_string(cfg)?;
    let same_config = std::fs::read_to_string(dir.join("config.toml")).is_ok_and(|t| t == cfg_text);
    if same_config && dir.join("weights.bin").exists() {
        if let Ok(rows) = read_log(&dir.join("log.csv")) {
            if rows.len() as u64 == cfg.episodes {
                if let Ok(m) = crate::learn::Model::load(&dir.join("weights.bin")) {
                    reused.fetch_add(1, Ordering::Relaxed);
                    for _ in 0..rows.len() {
                        tick();
                    }
                    return Ok((rows, m));
                }
            }
        }
    }
    let (mut t, rows) = match (same_config, Trainer::resume(&dir.join("checkpoint.bin"))) {
        (true, Ok(t)) => match log_up_to(dir, t.next_episode) {
            Ok(rows) => (t, rows),
            // A log shorter than its checkpoint: start the run again.
            Err(_) => (
                Trainer::new(cfg.clone()).map_err(anyhow::Error::msg)?,
                Vec::new(),
            ),
        },
        _ => {
            crate::store::write_atomic(&dir.join("config.toml"), cfg_text.as_bytes())?;
            (
                Trainer::new(cfg.clone()).map_err(anyhow::Error::msg)?,
                Vec::new(),
            )
        }
    };
    for _ in 0..rows.len() {
        tick();
    }
    let rows = train_loop(&mut t, rows, Some(dir), &|_| tick())?;
    write_log(&dir.join("log.csv"), &rows)?;
    t.model
        .save(&dir.join("weights.bin"))
        .map_err(anyhow::Error::msg)?;
    Ok((rows, t.model))
}

/// Runs the protocol and writes everything under `a.out`.
pub fn reproduce(a: &ReproduceArgs, base: TrainConfig, pool: rayon::ThreadPool) -> Result<()> {
    let start = Instant::now();
    if a.episodes == 0 || a.runs == 0 {
        bail!("--episodes and --runs must be at least 1");
    }
    let mut variants = a.variants.clone();
    variants.sort();
    variants.dedup();
    if variants.is_empty() {
        bail!("--variants: give at least one of 5d, 1d");
    }
    let mut base = base;
    base.episodes = a.episodes;
    base.checkpoint_every = 10_000;
    base.validate()
        .map_err(|e| anyhow::anyhow!("bad configuration: {e}"))?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;

    let jobs: Vec<(Variant, u32, TrainConfig)> = variants
        .iter()
        .flat_map(|&v| {
            let base = &base;
            (0..a.runs).map(move |r| {
                let cfg = TrainConfig {
                    variant: v,
                    // 63 bits: a seed must fit a TOML integer.
                    seed: derive_seed(a.master_seed, stream::RUN, u64::from(r)) >> 1,
                    ..base.clone()
                };
                (v, r, cfg)
            })
        })
        .collect();
    let total = jobs.len() as u64 * a.episodes;
    let pb = crate::app::bar(total, "train");
    let done = AtomicU64::new(0);
    let reused = AtomicU64::new(0);
    let tick = || {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        if n.is_multiple_of(256) || n == total {
            pb.set_position(n);
        }
    };
    let trained: Vec<Result<Trained>> = pool.install(|| {
        jobs.par_iter()
            .map(|(v, r, cfg)| {
                let (rows, m) = train_run(&run_dir(&a.out, *v, *r), cfg, &tick, &reused)?;
                Ok((*v, *r, rows, m))
            })
            .collect()
    });
    pb.finish_and_clear();
    let trained: Vec<_> = trained.into_iter().collect::<Result<_>>()?;
    let train_secs = start.elapsed().as_secs_f64();

    let configs = dribble_task::test_configs_v1();
    let pe = crate::app::bar(configs.len() as u64 * trained.len() as u64, "test ");
    let tested: Vec<Result<RunResult>> = pool.install(|| {
        trained
            .into_par_iter()
            .map(|(v, r, rows, m)| {
                let test = crate::learn::evaluate(&m, &m.task, &configs, &|n| pe.inc(n)).map_err(anyhow::Error::msg)?;
                let dir = run_dir(&a.out, v, r);
                let j = serde_json::to_string_pretty(&serde_json::json!({
                    "win_rate": test.win_rate(), "episodes": test.episodes, "outcomes": test.outcomes,
                    "mean_cycles": test.mean_cycles, "tiles": m.tiles(),
                }))?;
                crate::store::write_atomic(&dir.join("test.json"), j.as_bytes())?;
                Ok(RunResult { variant: v, run: r, dir, rows, test })
            })
            .collect()
    });
    pe.finish_and_clear();
    let mut results: Vec<RunResult> = tested.into_iter().collect::<Result<_>>()?;
    results.sort_by_key(|r| (r.variant, r.run));

    let mut summary = Summary {
        variants: BTreeMap::new(),
        episodes: a.episodes,
        runs: a.runs,
        wall_seconds: 0.0,
        reused_runs: u32::try_from(reused.load(Ordering::Relaxed)).unwrap_or(u32::MAX),
        threads: pool.current_num_threads(),
        master_seed: a.master_seed,
        config: TrainConfig {
            seed: 0,
            ..base.clone()
        },
    };
    let mut curves = Vec::new();
    for &v in &variants {
        let rs: Vec<&RunResult> = results.iter().filter(|r| r.variant == v).collect();
        let train_win: Vec<f64> = rs.iter().map(|r| win_rate(&r.rows)).collect();
        let last_bin: Vec<f64> = rs
            .iter()
            .map(|r| win_rate(&r.rows[r.rows.len().saturating_sub(BIN)..]))
            .collect();
        let test_win: Vec<f64> = rs.iter().map(|r| r.test.win_rate()).collect();
        let best_run = train_win
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))
            .map_or(0, |(i, _)| i);
        let mut outcomes = BTreeMap::new();
        for r in &rs {
            for (k, n) in &r.test.outcomes {
                *outcomes.entry(k.clone()).or_insert(0) += n;
            }
        }
        let tiles: Vec<u32> = rs
            .iter()
            .map(|r| crate::learn::Model::load(&r.dir.join("weights.bin")).map_or(0, |m| m.tiles()))
            .collect();
        summary.variants.insert(
            v.code().to_string(),
            VariantSummary {
                train_win_mean: mean(&train_win),
                final_bin_win_mean: mean(&last_bin),
                test_win_mean: mean(&test_win),
                test_win_sd: sd(&test_win),
                best_run,
                best_run_test_win: test_win[best_run],
                test_win,
                weights: rs
                    .iter()
                    .map(|r| {
                        r.dir
                            .join("weights.bin")
                            .strip_prefix(&a.out)
                            .map_or_else(|_| r.dir.join("weights.bin"), Path::to_path_buf)
                            .display()
                            .to_string()
                    })
                    .collect(),
                train_win,
                test_outcomes: outcomes,
                test_mean_cycles: mean(&rs.iter().map(|r| r.test.mean_cycles).collect::<Vec<_>>()),
                tiles,
            },
        );
        let runs: Vec<Vec<f64>> = rs
            .iter()
            .map(|r| bin_win_percent(&r.rows.iter().map(EpisodeRow::won).collect::<Vec<_>>(), BIN))
            .collect();
        let c = Curves {
            label: v.label().to_string(),
            runs,
            bin: BIN,
        };
        learning_curves(
            &a.out.join(format!("curves_{}", v.code())),
            &format!("{}: win % per {BIN}-episode bin", v.label()),
            std::slice::from_ref(&c),
        )
        .map_err(anyhow::Error::msg)?;
        curves.push(c);
    }
    if curves.len() > 1 {
        learning_curves(
            &a.out.join("curves_both"),
            "5-D CMAC versus 1-D CMACs: win % per 500-episode bin",
            &curves,
        )
        .map_err(anyhow::Error::msg)?;
    }
    summary.wall_seconds = start.elapsed().as_secs_f64();
    crate::store::write_atomic(
        &a.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let report = report_md(&summary, &variants, train_secs);
    crate::store::write_atomic(&a.out.join("REPORT.md"), report.as_bytes())?;
    println!("{}", table(&summary, &variants));
    println!(
        "{} runs × {} episodes + tests in {:.1} s on {} threads; wrote {}/summary.json, REPORT.md and the plots",
        results.len(),
        a.episodes,
        summary.wall_seconds,
        summary.threads,
        a.out.display()
    );
    Ok(())
}

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

/// The results table beside the study's numbers (Markdown).
pub fn table(s: &Summary, variants: &[Variant]) -> String {
    let mut t = String::from(
        "| variant | training win % (mean of runs) | last 500-episode bin win % | test win %, best run (like-for-like) | test win %, mean ± sd of runs | study: training / end / test |\n|---|---|---|---|---|---|\n",
    );
    for &v in variants {
        let Some(x) = s.variants.get(v.code()) else {
            continue;
        };
        let p = paper(v);
        t.push_str(&format!(
            "| {} | {} | {} | {} (run {}) | {} ± {} | {} / {} / {} |\n",
            v.label(),
            pct(x.train_win_mean),
            pct(x.final_bin_win_mean),
            pct(x.best_run_test_win),
            x.best_run + 1,
            pct(x.test_win_mean),
            pct(x.test_win_sd),
            p.train,
            p.end,
            p.test
        ));
    }
    t
}

fn report_md(s: &Summary, variants: &[Variant], train_secs: f64) -> String {
    let mut r = String::new();
    r.push_str("# Reproduction of Carvalho & Oliveira (2011), the soccer dribbling task\n\n");
    r.push_str(&format!(
        "{} runs per variant × {} episodes (ε = {}, α = {}, γ = {}, λ = {}, {} offsets), master seed {}, then the greedy test of every run on the 10,000 fixed test configurations. Wall time {:.1} s ({:.1} s training) on {} threads.\n\n",
        s.runs, s.episodes, s.config.epsilon, s.config.alpha, s.config.gamma, s.config.lambda,
        match s.config.offsets { crate::learn::OffsetsArg::Uniform => "uniform", crate::learn::OffsetsArg::Odd => "odd-integer" },
        s.master_seed, s.wall_seconds, train_secs, s.threads
    ));
    r.push_str("## Results beside the study's\n\n");
    r.push_str(&table(s, variants));
    r.push_str("\nThe study tested only the weights of its best run (by training success); the like-for-like column is the test win rate of our run with the best mean training win rate.\n\n");
    r.push_str("## Per run\n\n| variant | run | training win % | test win % | tiles |\n|---|---|---|---|---|\n");
    for &v in variants {
        if let Some(x) = s.variants.get(v.code()) {
            for i in 0..x.test_win.len() {
                r.push_str(&format!(
                    "| {} | {} | {} | {} | {} |\n",
                    v.code(),
                    i + 1,
                    pct(x.train_win[i]),
                    pct(x.test_win[i]),
                    x.tiles.get(i).copied().unwrap_or(0)
                ));
            }
        }
    }
    r.push_str("\n## Test outcomes (all runs together)\n\n| variant | ");
    let codes: Vec<String> = dribble_task::Outcome::ALL
        .iter()
        .map(|o| o.code().to_string())
        .collect();
    r.push_str(&codes.join(" | "));
    r.push_str(" | mean cycles |\n|---|");
    r.push_str(&"---|".repeat(codes.len() + 1));
    r.push('\n');
    for &v in variants {
        if let Some(x) = s.variants.get(v.code()) {
            let n: u64 = x.test_outcomes.values().sum::<u64>().max(1);
            r.push_str(&format!("| {} |", v.code()));
            for c in &codes {
                let k = x.test_outcomes.get(c).copied().unwrap_or(0);
                r.push_str(&format!(" {:.1}% |", 100.0 * k as f64 / n as f64));
            }
            r.push_str(&format!(" {:.1} |\n", x.test_mean_cycles));
        }
    }
    r.push_str("\n## Learning curves\n\n");
    for &v in variants {
        r.push_str(&format!("![{}](curves_{}.png)\n\n", v.label(), v.code()));
    }
    if variants.len() > 1 {
        r.push_str("![both](curves_both.png)\n\n");
    }
    r.push_str(DIFFERENCES);
    r
}

/// What the report says about the gap to the study's numbers: the measurements of
/// `docs/differences.md` (each C-table alternative toggled against the default, full
/// protocol, master seed 2011), summarised.
const DIFFERENCES: &str = r#"## Where our numbers differ from the study's, and why

With the spec's defaults our numbers are 10–30 points above the study's and the gap between the
variants is smaller. Toggling every C-table alternative of the task against the default (the full
protocol for the influential ones; `docs/differences.md` in the repository has every row, its TOML
file under `docs/experiments/` and the command) shows one choice driving most of it:

| task choice | 5-D train / last bin / test % | 1-D train / last bin / test % | 5-D − 1-D test |
|---|---|---|---|
| default (C28 on: while the dribbler holds the ball, the adversary forecasts that the ball moves with the dribbler) | 68.7 / 72.0 / 76.8 | 62.9 / 64.0 / 70.5 | 6.3 |
| C28 off (keepaway's free-rolling forecast): `--config docs/experiments/c28_holder_off.toml`, i.e. `[task.skills] holder_rule = false` | 50.8 / 54.9 / 59.1 | 36.3 / 37.3 / 37.6 | 21.5 |
| C28 off and C2 (both agents see the server's quantised vision): `--config docs/experiments/c28off_c2.toml` | 50.6 / 56.8 / 59.6 | 40.1 / 42.0 / 46.0 | 13.6 |
| C2 alone: `--config docs/experiments/c2_quantised.toml` | 66.1 / 69.7 / 73.0 | 61.4 / 64.5 / 68.2 | 4.8 |
| the study | ≈47 / ≈53 / 58 | ≈33 / <30 / 37 | 21 |

(Every row: `dribble reproduce`, master seed 2011, the full protocol, mean test win % of the runs.)

* **C28 (the adversary's forecast of a held ball)** moves both variants onto the study's numbers and
  restores the gap between them: it costs the 1-D learner about twice as much as the 5-D one. With
  C28 off the adversary, forecasting a free-rolling ball, stalls against HoldBall, and the greedy
  policies then hold the ball most of the time: 9.7 % of 5-D and 21.7 % of 1-D test episodes reach
  the 600-cycle limit (10–25 % in the runs of `docs/differences.md`). So the default and C28 off
  bracket the study's adversary rather than reproduce it; the real server's asynchronous, delayed
  world model of the taker (which this switch only stands in for) cannot be tested on a synchronous
  simulator.
* **C2 with C28 off** is one such intermediate adversary: quantised vision ends the stall (0.2 % and
  0.3 % of test episodes time out), the 5-D CMAC lands on the study's 58 % and the 1-D CMACs stay
  13.6 points below it (the study: 21). C2 alone, with the holder rule, costs 2–4 points.
* **C27 (stamina regeneration off)** is a distant second (−8.0 / −5.2 test points); **C7** (4 cycles
  of possession) moves the numbers the wrong way (+4.1 / +2.9); C6, C10 and C21 change nothing
  measurable; the other alternatives are within the run-to-run noise (about ±3 points at 10,000
  episodes × 3 runs). These screening figures were measured in `docs/differences.md` before two
  changes of which random numbers the simulator's noise uses (same distribution); the rows of the
  table above were measured with this build.
"#;

/// `dribble plot --from DIR`: redraws the curves of a reproduce folder.
pub fn plots_from_folder(dir: &Path, bin: usize) -> Result<()> {
    let mut curves = Vec::new();
    for v in [Variant::D5, Variant::D1] {
        let vdir = dir.join("runs").join(v.code());
        if !vdir.is_dir() {
            continue;
        }
        let mut runs = Vec::new();
        let mut entries: Vec<PathBuf> = std::fs::read_dir(&vdir)
            .with_context(|| format!("cannot read {}", vdir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path().join("log.csv")))
            .filter(|p| p.exists())
            .collect();
        entries.sort();
        for l in entries {
            let rows = read_log(&l)?;
            runs.push(bin_win_percent(
                &rows.iter().map(EpisodeRow::won).collect::<Vec<_>>(),
                bin,
            ));
        }
        if !runs.is_empty() {
            let c = Curves {
                label: v.label().to_string(),
                runs,
                bin,
            };
            learning_curves(
                &dir.join(format!("curves_{}", v.code())),
                &format!("{}: win % per {bin}-episode bin", v.label()),
                std::slice::from_ref(&c),
            )
            .map_err(anyhow::Error::msg)?;
            curves.push(c);
        }
    }
    if curves.is_empty() {
        bail!(
            "{}: no runs/5d or runs/1d with log.csv files",
            dir.display()
        );
    }
    if curves.len() > 1 {
        learning_curves(
            &dir.join("curves_both"),
            "5-D CMAC versus 1-D CMACs",
            &curves,
        )
        .map_err(anyhow::Error::msg)?;
    }
    println!("wrote the curves under {}", dir.display());
    Ok(())
}
