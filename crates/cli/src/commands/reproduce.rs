//! `dribble reproduce`: the study's protocol, its `summary.json`, `REPORT.md` and plots.

use anyhow::{Context, Result};
use dribble_learn::protocol::{self, Hooks};
use dribble_learn::{JobStatus, Protocol, TrainConfig};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use crate::cli::ReproduceArgs;
use crate::setup::{apply_learner, config_set, load_config_file, pool, Stop};
use crate::Finish;

/// The protocol the flags describe.
pub fn protocol(a: &ReproduceArgs) -> Result<Protocol> {
    let mut base = match &a.config {
        Some(p) => load_config_file(p)?,
        None => TrainConfig::default(),
    };
    apply_learner(&mut base, &a.learner);
    let test_set = config_set(&a.set, base.task.placement())?;
    let p = Protocol {
        base,
        episodes: a.episodes,
        runs: a.runs,
        master_seed: a.master_seed,
        variants: a.variants.iter().map(|&v| v.into()).collect(),
        test_set,
        ..Protocol::default()
    };
    p.validate().map_err(dribble_learn::LearnError::from)?;
    Ok(p)
}

/// Runs `dribble reproduce`.
pub fn run(a: &ReproduceArgs, stop: &Stop) -> Result<Finish> {
    let start = Instant::now();
    let p = protocol(a)?;
    let pool = pool(a.threads)?;
    let jobs = p.jobs();
    let total = jobs.len() as u64 * p.episodes;
    let pb = crate::progress::bar(total, "train");
    let pe = crate::progress::bar(jobs.len() as u64 * p.test_set.len() as u64, "test ");
    pe.finish_and_clear();
    let done = AtomicU64::new(0);
    let tick = || {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        if n.is_multiple_of(256) || n == total {
            pb.set_position(n);
        }
    };
    let tested = |n| pe.inc(n);
    let hooks = Hooks {
        train_episode: &tick,
        test_episodes: &tested,
        stop: Some(stop.flag()),
    };
    let status = pool.install(|| protocol::run_jobs(&a.out, &p, &jobs, hooks));
    pb.finish_and_clear();
    let status = status?;
    let train_secs = start.elapsed().as_secs_f64();
    if status.contains(&JobStatus::Stopped) {
        println!(
            "stopped: every unfinished run has a checkpoint in {}; run the same command again to continue",
            a.out.display()
        );
        return Ok(Finish::Interrupted);
    }
    let mut summary = protocol::collect(&a.out, &p)?;
    summary.reused_runs = status.iter().filter(|s| **s == JobStatus::Reused).count() as u32;
    summary.threads = pool.current_num_threads();
    crate::commands::plot::protocol_curves(&a.out, &p)?;
    summary.wall_seconds = start.elapsed().as_secs_f64();
    let json = serde_json::to_string_pretty(&summary).context("summary.json")?;
    checked_file::write_atomic(&a.out.join("summary.json"), json.as_bytes())?;
    let report = crate::report::report_md(&summary, train_secs);
    checked_file::write_atomic(&a.out.join("REPORT.md"), report.as_bytes())?;
    println!("{}", crate::report::table(&summary));
    println!(
        "{} runs × {} episodes + tests in {:.1} s on {} threads; wrote {}/summary.json, REPORT.md and the plots",
        jobs.len(),
        p.episodes,
        summary.wall_seconds,
        summary.threads,
        a.out.display()
    );
    Ok(Finish::Done)
}
