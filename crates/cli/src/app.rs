//! The `dribble` commands: argument definitions (clap) and their implementations.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use dribble_task::{
    generate_start_configs, read_start_configs, test_configs_v1, Placement, StartConfig,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::learn::{EpisodeRow, EvalResult, Model, OffsetsArg, TrainConfig, Trainer, Variant};

/// Reinforcement learning for the soccer dribbling task (Carvalho & Oliveira, IEEE CIG
/// 2011) on an embedded simulator that matches rcssserver 14.0.3.
///
/// Quick start: `dribble reproduce` runs the study's whole protocol (both tile codings ×
/// 5 runs × 50,000 episodes, then the greedy test of every run on the 10,000 fixed test
/// configurations) and writes summary.json, REPORT.md and the plots under results/.
#[derive(Debug, Parser)]
#[command(name = "dribble", version, about, long_about)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Train one run; writes log.csv, weights.bin, checkpoint.bin and config.toml under --out.
    Train(TrainArgs),
    /// Greedy test of a weights file on the fixed test configurations (or another set).
    Eval(EvalArgs),
    /// The study's protocol: both variants × runs × episodes, in parallel, then the tests.
    Reproduce(ReproduceArgs),
    /// Render one test episode as an animated HTML page, a four-moment strip or a game log.
    Render(RenderArgs),
    /// Redraw learning curves from per-episode logs (log.csv files).
    Plot(PlotArgs),
}

/// Options shared by the commands that set the learner up.
#[derive(Debug, Args, Clone, Default)]
pub struct LearnerArgs {
    /// Tile coding: 5d (one joint CMAC, 32 tiles) or 1d (one CMAC per variable, 160 tiles) [default: 5d].
    #[arg(long)]
    pub variant: Option<Variant>,
    /// Step size α, normalised by the number of active tiles [default: 0.125].
    #[arg(long, allow_negative_numbers = true)]
    pub alpha: Option<f64>,
    /// Exploration ε [default: 0.01].
    #[arg(long, allow_negative_numbers = true)]
    pub epsilon: Option<f64>,
    /// Discount γ per cycle (SMDP γ^τ) [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub gamma: Option<f64>,
    /// Replacing-trace decay λ; 0 is one-step Sarsa, the study's [default: 0].
    #[arg(long, allow_negative_numbers = true)]
    pub lambda: Option<f64>,
    /// Tiling offsets: uniform (j/32 of a width in every dimension, the paper's) or odd (1, 3, 5, 7) [default: uniform].
    #[arg(long)]
    pub offsets: Option<OffsetsArg>,
}

/// Where episodes run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendKind {
    /// The embedded simulator (rcssserver 14.0.3 physics), thousands of episodes a second.
    Sim,
    /// A live rcssserver in synch mode with coach and fullstate on (see the README).
    Rcss,
}

/// Options that choose the world the episodes run in.
#[derive(Debug, Args, Clone)]
pub struct BackendArgs {
    /// sim: the embedded simulator; rcss: a live rcssserver (synch mode, coach on, fullstate on both sides).
    #[arg(long, value_enum, default_value = "sim")]
    pub backend: BackendKind,
    /// rcssserver host (with --backend rcss).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// rcssserver player port (with --backend rcss).
    #[arg(long, default_value_t = 6000)]
    pub port: u16,
    /// rcssserver trainer (coach) port [default: --port + 1].
    #[arg(long)]
    pub coach_port: Option<u16>,
}

impl BackendArgs {
    /// Connects to the live server: the trainer, then the dribbler (team `Dribbler`, left)
    /// and the adversary (team `Adversary`, right); reports every server parameter that
    /// differs from the task's.
    pub fn connect(&self, expected: &soccer_sim::ServerParams) -> Result<rcss_client::LiveWorld> {
        let mut cfg = rcss_client::SessionConfig::new(&self.host, self.port);
        if let Some(p) = self.coach_port {
            cfg.trainer_port = p;
        }
        cfg.left_team = "Dribbler".into();
        cfg.right_team = "Adversary".into();
        let w = rcss_client::LiveWorld::connect(&cfg, expected).with_context(|| {
            format!(
                "cannot run on the rcssserver at {}:{} (trainer port {})",
                self.host, self.port, cfg.trainer_port
            )
        })?;
        for d in w.differences() {
            eprintln!("dribble: warning: the server's parameters differ from the task's: {d}");
        }
        Ok(w)
    }
}

/// `dribble train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Output folder (created if missing).
    #[arg(long, default_value = "run")]
    pub out: PathBuf,
    /// A TOML file with any of the keys variant, episodes, seed, alpha, epsilon, gamma,
    /// lambda, offsets, tilings, wrap_angles, checkpoint_every and a `[task]` table (the task's C-table
    /// options); flags override it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Training episodes [default: 50000].
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Run seed [default: 1].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Checkpoint every N episodes (rounded up to a multiple of the stamina restore period, 5) [default: 5000].
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// Continue the run in --out from its checkpoint.bin; the result is bit-identical to an uninterrupted run.
    /// Only --episodes may be given with it (to extend the run).
    #[arg(long)]
    pub resume: bool,
    /// Overwrite an existing run in --out.
    #[arg(long)]
    pub force: bool,
    /// The world to train in.
    #[command(flatten)]
    pub backend: BackendArgs,
    /// Learner options.
    #[command(flatten)]
    pub learner: LearnerArgs,
}

/// Which start configurations to test on.
#[derive(Debug, Args, Clone)]
pub struct ConfigSet {
    /// Generate the configurations from this seed instead of using the fixed test set.
    #[arg(long)]
    pub config_seed: Option<u64>,
    /// How many configurations to generate with --config-seed [default: 10000].
    #[arg(long, requires = "config_seed")]
    pub configs: Option<usize>,
    /// Read the configurations from a CSV file (index,adv_x,adv_y,adv_body_deg,drib_x,drib_y,noise_seed).
    #[arg(long, conflicts_with = "config_seed")]
    pub configs_file: Option<PathBuf>,
}

impl ConfigSet {
    fn load(&self) -> Result<(Vec<StartConfig>, String)> {
        if let Some(f) = &self.configs_file {
            let file =
                std::fs::File::open(f).with_context(|| format!("cannot open {}", f.display()))?;
            let c =
                read_start_configs(file).map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
            if c.is_empty() {
                bail!("{}: no configurations", f.display());
            }
            return Ok((c, format!("file {}", f.display())));
        }
        if let Some(seed) = self.config_seed {
            let n = self.configs.unwrap_or(10_000);
            if n == 0 {
                bail!("--configs must be at least 1");
            }
            return Ok((
                generate_start_configs(seed, n, &Placement::default()),
                format!("{n} configurations from seed {seed}"),
            ));
        }
        Ok((
            test_configs_v1(),
            "the 10,000 fixed test configurations (v1)".into(),
        ))
    }
}

/// `dribble eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The weights file (weights.bin of a run).
    #[arg(long)]
    pub weights: PathBuf,
    /// Which configurations.
    #[command(flatten)]
    pub set: ConfigSet,
    /// Restore stamina before every test episode instead of every 5th (spec C11).
    #[arg(long)]
    pub restore_every_episode: bool,
    /// Print one JSON object on stdout: win_rate in [0, 1], episodes, wins, outcomes, mean_cycles.
    #[arg(long)]
    pub json: bool,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// The world to test in (a live server runs the episodes one after another).
    #[command(flatten)]
    pub backend: BackendArgs,
}

/// `dribble reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output folder.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Episodes per run (the study: 50000).
    #[arg(long, default_value_t = 50_000)]
    pub episodes: u64,
    /// Runs per variant (the study: 5).
    #[arg(long, default_value_t = 5)]
    pub runs: u32,
    /// Worker threads [default: all cores]; the results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Master seed; run r of both variants uses the seed derived from it and r.
    #[arg(long, default_value_t = 2011)]
    pub master_seed: u64,
    /// Variants to run.
    #[arg(long, value_delimiter = ',', default_value = "5d,1d")]
    pub variants: Vec<Variant>,
    /// A TOML file as for `train` (learner settings and `[task]` options) applied to every run.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Learner options.
    #[command(flatten)]
    pub learner: LearnerArgs,
}

/// Output format of `render`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RenderFormat {
    /// A self-contained HTML page that animates the episode.
    Html,
    /// A strip of four moments, as SVG and PNG.
    Strip,
    /// An rcssserver game log (ULG5) for rcssmonitor or soccerwindow2.
    Rcg,
}

/// `dribble render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The weights file; without it the dribbler acts as an untrained (all-zero) learner.
    #[arg(long)]
    pub weights: Option<PathBuf>,
    /// Index of the test configuration to play.
    #[arg(long, default_value_t = 0)]
    pub config_index: usize,
    /// Which configurations.
    #[command(flatten)]
    pub set: ConfigSet,
    /// Output format.
    #[arg(long, value_enum, default_value = "html")]
    pub format: RenderFormat,
    /// Output file (for strip: the stem; .svg and .png are written) [default: episode.html / episode / episode.rcg].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `dribble plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// log.csv files of the runs of one variant (or of a reproduce folder: see --from).
    #[arg(long, num_args = 1..)]
    pub logs: Vec<PathBuf>,
    /// A reproduce output folder: plot its runs per variant and both together.
    #[arg(long, conflicts_with = "logs")]
    pub from: Option<PathBuf>,
    /// Episodes per bin.
    #[arg(long, default_value_t = 500)]
    pub bin: usize,
    /// Output stem (.png and .svg are written).
    #[arg(long, default_value = "curves")]
    pub out: PathBuf,
    /// Plot title.
    #[arg(long, default_value = "win % per bin")]
    pub title: String,
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let n = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if n == 0 {
        bail!("--threads must be at least 1");
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .context("cannot start the worker threads")
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
pub(crate) fn bar(len: u64, what: &str) -> ProgressBar {
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} {msg} (ETA {eta})",
        )
        .expect("valid template"),
    );
    b.set_prefix(what.to_string());
    b
}

fn load_config_file(path: &Path) -> Result<TrainConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("{}: bad configuration", path.display()))
}

fn apply_learner(c: &mut TrainConfig, l: &LearnerArgs) {
    if let Some(v) = l.variant {
        c.variant = v;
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
        c.offsets = v;
    }
}

/// Writes per-episode rows as CSV (with a header).
pub fn write_log(path: &Path, rows: &[EpisodeRow]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().context("csv buffer")?;
    crate::store::write_atomic(path, &bytes)?;
    Ok(())
}

/// Reads a per-episode log.
pub fn read_log(path: &Path) -> Result<Vec<EpisodeRow>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut rows = Vec::new();
    for (i, row) in r.deserialize().enumerate() {
        let row: EpisodeRow =
            row.with_context(|| format!("{}: bad row {}", path.display(), i + 1))?;
        rows.push(row);
    }
    Ok(rows)
}

/// The first `episodes` rows of the run's `log.csv` in `dir` (the episodes a checkpoint
/// holds; rows written after it are dropped).
pub fn log_up_to(dir: &Path, episodes: u64) -> Result<Vec<EpisodeRow>> {
    let path = dir.join("log.csv");
    let mut rows = read_log(&path)?;
    if (rows.len() as u64) < episodes {
        bail!(
            "{}: has {} episodes, the checkpoint needs {}",
            path.display(),
            rows.len(),
            episodes
        );
    }
    rows.truncate(episodes as usize);
    Ok(rows)
}

/// Runs a trainer to `episodes`, checkpointing; returns all rows (the earlier ones from
/// `rows`). `tick` is called after each episode.
pub fn train_loop<W: soccer_sim::SoccerWorld>(
    t: &mut Trainer<W>,
    mut rows: Vec<EpisodeRow>,
    out: Option<&Path>,
    tick: &dyn Fn(&EpisodeRow),
) -> Result<Vec<EpisodeRow>> {
    let period = t.config.checkpoint_period();
    while t.next_episode < t.config.episodes {
        let row = t.run_next().map_err(anyhow::Error::msg)?;
        tick(&row);
        rows.push(row);
        if let Some(dir) = out {
            if period > 0
                && t.next_episode.is_multiple_of(period)
                && t.next_episode < t.config.episodes
            {
                write_log(&dir.join("log.csv"), &rows)?;
                let cp = t.checkpoint_bytes().map_err(anyhow::Error::msg)?;
                crate::store::write_atomic(&dir.join("checkpoint.bin"), &cp)?;
            }
        }
    }
    Ok(rows)
}

fn train(a: &TrainArgs) -> Result<()> {
    let out = &a.out;
    if a.resume {
        let l = &a.learner;
        if a.config.is_some()
            || a.seed.is_some()
            || a.checkpoint_every.is_some()
            || l.variant.is_some()
            || l.alpha.is_some()
            || l.epsilon.is_some()
            || l.gamma.is_some()
            || l.lambda.is_some()
            || l.offsets.is_some()
        {
            bail!("--resume continues with the checkpoint's configuration: only --episodes may be given with it");
        }
        let cp = out.join("checkpoint.bin");
        match a.backend.backend {
            BackendKind::Sim => {
                let t = Trainer::resume(&cp).map_err(anyhow::Error::msg)?;
                resume_and_run(a, t)
            }
            BackendKind::Rcss => {
                let task = Trainer::checkpoint_config(&cp)
                    .map_err(anyhow::Error::msg)?
                    .task;
                let world = a.backend.connect(&task.effective_server())?;
                let t = Trainer::resume_with(&cp, world).map_err(anyhow::Error::msg)?;
                resume_and_run(a, t)
            }
        }
    } else {
        let mut c = match &a.config {
            Some(p) => load_config_file(p)?,
            None => TrainConfig::default(),
        };
        apply_learner(&mut c, &a.learner);
        if let Some(v) = a.episodes {
            c.episodes = v;
        }
        if let Some(v) = a.seed {
            c.seed = v;
        }
        if let Some(v) = a.checkpoint_every {
            c.checkpoint_every = v;
        }
        c.validate()
            .map_err(|e| anyhow::anyhow!("bad configuration: {e}"))?;
        if out.join("log.csv").exists() && !a.force {
            bail!(
                "{} already holds a run: use --resume to continue it, --force to overwrite it, or another --out",
                out.display()
            );
        }
        let sim = match a.backend.backend {
            BackendKind::Sim => Some(Trainer::new(c.clone()).map_err(anyhow::Error::msg)?),
            BackendKind::Rcss => None,
        };
        std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
        crate::store::write_atomic(&out.join("config.toml"), toml::to_string(&c)?.as_bytes())?;
        match sim {
            Some(t) => run_training(out, t, Vec::new()),
            None => {
                let world = a.backend.connect(&c.task.effective_server())?;
                run_training(
                    out,
                    Trainer::with_world(c, world).map_err(anyhow::Error::msg)?,
                    Vec::new(),
                )
            }
        }
    }
}

fn resume_and_run<W: soccer_sim::SoccerWorld>(a: &TrainArgs, mut t: Trainer<W>) -> Result<()> {
    let out = &a.out;
    if let Some(e) = a.episodes {
        if e < t.next_episode {
            bail!(
                "--episodes {e} is less than the {} episodes already in the checkpoint",
                t.next_episode
            );
        }
        t.config.episodes = e;
    }
    let rows = log_up_to(out, t.next_episode)?;
    eprintln!(
        "resuming {} at episode {} of {}",
        out.display(),
        t.next_episode,
        t.config.episodes
    );
    run_training(out, t, rows)
}

fn run_training<W: soccer_sim::SoccerWorld>(
    out: &Path,
    mut trainer: Trainer<W>,
    rows: Vec<EpisodeRow>,
) -> Result<()> {
    let total = trainer.config.episodes;
    let resumed_from = trainer.next_episode;
    let pb = bar(total, &format!("train {}", trainer.config.variant.code()));
    pb.set_position(trainer.next_episode);
    let wins = std::cell::Cell::new(rows.iter().filter(|r| r.won()).count() as u64);
    let start = Instant::now();
    let rows = train_loop(&mut trainer, rows, Some(out), &|r| {
        if r.won() {
            wins.set(wins.get() + 1);
        }
        pb.inc(1);
        if r.episode % 100 == 0 {
            pb.set_message(format!(
                "win {:.1}%",
                100.0 * wins.get() as f64 / (r.episode + 1) as f64
            ));
        }
    })?;
    pb.finish_and_clear();
    write_log(&out.join("log.csv"), &rows)?;
    trainer
        .model
        .save(&out.join("weights.bin"))
        .map_err(anyhow::Error::msg)?;
    if trainer.at_restore_point() {
        let cp = trainer.checkpoint_bytes().map_err(anyhow::Error::msg)?;
        crate::store::write_atomic(&out.join("checkpoint.bin"), &cp)?;
    }
    let n = rows.len().max(1) as f64;
    let w = rows.iter().filter(|r| r.won()).count() as f64;
    let secs = start.elapsed().as_secs_f64();
    let this = rows.len() as u64 - resumed_from;
    println!(
        "{} episodes ({this} this session, {secs:.1} s, {:.0} episodes/s); training win rate {:.2}%; {} tiles; wrote {}",
        rows.len(),
        this as f64 / secs.max(1e-9),
        100.0 * w / n,
        trainer.model.tiles(),
        out.display()
    );
    Ok(())
}

fn eval(a: &EvalArgs) -> Result<()> {
    let model = Model::load(&a.weights).map_err(anyhow::Error::msg)?;
    let (configs, what) = a.set.load()?;
    let mut task = model.task.clone();
    if a.restore_every_episode {
        task.stamina_restore_period = 1;
    }
    let pb = bar(configs.len() as u64, "eval");
    let start = Instant::now();
    let r = match a.backend.backend {
        BackendKind::Sim => pool(a.threads)?
            .install(|| crate::learn::evaluate(&model, &task, &configs, &|n| pb.inc(n)))
            .map_err(anyhow::Error::msg)?,
        BackendKind::Rcss => {
            let world = a.backend.connect(&task.effective_server())?;
            crate::learn::evaluate_on(world, &model, &task, &configs, &|n| pb.inc(n))
                .map_err(anyhow::Error::msg)?
        }
    };
    pb.finish_and_clear();
    if a.json {
        let j = serde_json::json!({
            "win_rate": r.win_rate(),
            "episodes": r.episodes,
            "wins": r.wins,
            "outcomes": r.outcomes,
            "mean_cycles": r.mean_cycles,
        });
        println!("{j}");
    } else {
        println!(
            "{} on {what}: win rate {:.2}% ({} of {}), {:.1} s",
            a.weights.display(),
            100.0 * r.win_rate(),
            r.wins,
            r.episodes,
            start.elapsed().as_secs_f64()
        );
        print_outcomes(&r);
    }
    Ok(())
}

fn print_outcomes(r: &EvalResult) {
    for (k, v) in &r.outcomes {
        println!(
            "  {k:<15} {v:>6}  {:>6.2}%",
            100.0 * *v as f64 / r.episodes.max(1) as f64
        );
    }
    println!("  mean cycles per episode: {:.1}", r.mean_cycles);
}

fn render(a: &RenderArgs) -> Result<()> {
    let (configs, what) = a.set.load()?;
    if a.config_index >= configs.len() {
        bail!(
            "--config-index {} is out of range: {what} has {}",
            a.config_index,
            configs.len()
        );
    };
    let mut model = match &a.weights {
        Some(w) => Model::load(w).map_err(anyhow::Error::msg)?,
        None => Model::new(&TrainConfig::default()).map_err(anyhow::Error::msg)?,
    };
    model.agent.set_frozen(true);
    let mut task = model.task.clone();
    task.record = true;
    // The stamina schedule: the episode runs with the stamina it has at its place in the set.
    let mut env =
        dribble_task::DribbleEnv::new(task.clone(), 0).map_err(|e| anyhow::anyhow!("{e}"))?;
    let period = task.stamina_restore_period.max(1) as usize;
    let first = a.config_index - a.config_index % period;
    let mut summary = None;
    for c in &configs[first..=a.config_index] {
        let mut rng = rand::SeedableRng::seed_from_u64(crate::learn::derive_seed(
            c.noise_seed,
            crate::learn::stream::TIE_BREAK,
            0,
        ));
        summary = Some(
            crate::learn::run_episode(&mut env, &mut model, c, &mut rng)
                .map_err(anyhow::Error::msg)?,
        );
    }
    let summary = summary.expect("at least one episode");
    let record = env
        .take_record()
        .context("the environment kept no record")?;
    let title = format!(
        "test configuration {} ({}), {}: {}",
        a.config_index,
        what,
        a.weights
            .as_ref()
            .map_or("untrained learner".to_string(), |w| w.display().to_string()),
        summary.outcome.code()
    );
    let ep = crate::render::Episode {
        record: &record,
        outcome: Some(summary.outcome),
        title,
    };
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from(match a.format {
            RenderFormat::Html => "episode.html",
            RenderFormat::Strip => "episode",
            RenderFormat::Rcg => "episode.rcg",
        })
    });
    match a.format {
        RenderFormat::Html => {
            crate::store::write_atomic(&out, crate::render::html(&ep).as_bytes())?
        }
        RenderFormat::Strip => crate::render::strip(&ep, &out).map_err(anyhow::Error::msg)?,
        RenderFormat::Rcg => {
            let text =
                crate::render::rcg_log(&ep, &task.server, &task.server.default_player_type());
            crate::rcg::read(&text).context("internal error: the game log does not read back")?;
            crate::store::write_atomic(&out, text.as_bytes())?;
        }
    }
    println!(
        "{} cycles, outcome {}; wrote {}",
        summary.cycles,
        summary.outcome.code(),
        out.display()
    );
    Ok(())
}

fn plot(a: &PlotArgs) -> Result<()> {
    if a.bin == 0 {
        bail!("--bin must be at least 1");
    }
    if let Some(dir) = &a.from {
        return crate::reproduce::plots_from_folder(dir, a.bin);
    }
    if a.logs.is_empty() {
        bail!("give --logs FILE... or --from FOLDER");
    }
    let mut runs = Vec::new();
    for l in &a.logs {
        let rows = read_log(l)?;
        if rows.is_empty() {
            bail!("{}: no episodes", l.display());
        }
        let wins: Vec<bool> = rows.iter().map(EpisodeRow::won).collect();
        runs.push(crate::plot::bin_win_percent(&wins, a.bin));
    }
    let c = crate::plot::Curves {
        label: a.title.clone(),
        runs,
        bin: a.bin,
    };
    crate::plot::learning_curves(&a.out, &a.title, &[c]).map_err(anyhow::Error::msg)?;
    println!("wrote {0}.png and {0}.svg", a.out.display());
    Ok(())
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match &cli.command {
        Command::Train(a) => train(a),
        Command::Eval(a) => eval(a),
        Command::Reproduce(a) => {
            let mut base = match &a.config {
                Some(p) => load_config_file(p)?,
                None => TrainConfig::default(),
            };
            apply_learner(&mut base, &a.learner);
            crate::reproduce::reproduce(a, base, pool(a.threads)?)
        }
        Command::Render(a) => render(a),
        Command::Plot(a) => plot(a),
    }
}

/// Flushes stdout, ignoring a closed pipe.
pub fn flush() {
    let _ = std::io::stdout().flush();
}
