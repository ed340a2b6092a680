//! Mountain Car (Sutton & Barto §10.1; Gymnasium `MountainCar-v0`) solved by this crate's Sarsa over
//! the `cmac-tiles` crate's tiles.
//!
//! Classic dynamics and start distribution (position uniform in [-0.6, -0.4], velocity 0), reward -1
//! per step. Each seed trains at most `--episodes` episodes (default 2,000; a training episode is cut
//! at 10,000 steps), then the frozen agent runs 100 greedy episodes with Gymnasium's 200-step limit.
//! Prints per-seed results and ends with `median_greedy_return: <value>`, the median over seeds of
//! each seed's mean greedy return (Gymnasium calls the task solved at -110).
//!
//! Run with `cargo run --release -p sarsa --example mountain_car -- --seeds 10`.
//! Options: `--seeds N` (default 10), `--episodes N` (default 2000), `--tilings N` (default 16),
//! `--alpha A` (default 0.5), `--lambda L` (default 0: one-step Sarsa), `--true-online` (true online
//! Sarsa(λ), dutch traces, instead of replacing traces), `--svg PATH` (write the learning
//! curve, steps per episode averaged over seeds on a log scale, as Sutton & Barto's Fig. 10.2),
//! `--csv PATH` (the same curve as numbers).
use std::error::Error;
use std::fmt::Write as _;

use cmac_tiles::{Displacement, IndexTable, TileCoder};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sarsa::{EpisodeEnd, Rule, SarsaAgent, SarsaConfig};

// ---- The environment: Gymnasium's MountainCar-v0 --------------------------------------------------

const MIN_POSITION: f64 = -1.2;
const MAX_POSITION: f64 = 0.6;
const MAX_SPEED: f64 = 0.07;
const GOAL_POSITION: f64 = 0.5;
const FORCE: f64 = 0.001;
const GRAVITY: f64 = 0.0025;

/// Position and velocity.
#[derive(Clone, Copy, Debug)]
struct Car {
    position: f64,
    velocity: f64,
}

impl Car {
    /// Gymnasium's reset: position uniform in [-0.6, -0.4), velocity 0.
    fn reset(rng: &mut impl Rng) -> Self {
        Self {
            position: rng.random_range(-0.6..-0.4),
            velocity: 0.0,
        }
    }

    /// One step with action 0 (push left), 1 (none) or 2 (push right); returns `terminated`.
    fn step(&mut self, action: usize) -> bool {
        self.velocity += (action as f64 - 1.0) * FORCE + (3.0 * self.position).cos() * (-GRAVITY);
        self.velocity = self.velocity.clamp(-MAX_SPEED, MAX_SPEED);
        self.position += self.velocity;
        self.position = self.position.clamp(MIN_POSITION, MAX_POSITION);
        if self.position == MIN_POSITION && self.velocity < 0.0 {
            self.velocity = 0.0;
        }
        self.position >= GOAL_POSITION && self.velocity >= 0.0
    }
}

// ---- Features: the tilecoding crate ------------------------------------------------------------

/// Tiles per dimension across the state rectangle, per tiling (Sutton & Barto: 8 × 8).
const TILES_PER_DIM: f64 = 8.0;

/// (position, velocity) → active tile indices, through `tilings` tilings of 8 × 8 tiles with
/// Sutton & Barto's odd-integer displacements (1, 3), in a growable exact index table.
struct Features {
    coder: TileCoder,
    table: IndexTable,
    active: Vec<u32>,
}

impl Features {
    fn new(tilings: u32) -> Result<Self, Box<dyn Error>> {
        let widths = [
            (MAX_POSITION - MIN_POSITION) / TILES_PER_DIM,
            2.0 * MAX_SPEED / TILES_PER_DIM,
        ];
        let coder = TileCoder::builder(&widths, tilings)
            .displacement(Displacement::OddIntegers)
            .build()?;
        let active = vec![0; coder.num_active()];
        Ok(Self {
            coder,
            table: IndexTable::growable(),
            active,
        })
    }

    /// The active tiles of `car`; inputs are measured from the rectangle's corner, so that tiling 0's
    /// grid starts there.
    fn encode(&mut self, car: &Car) -> &[u32] {
        let input = [car.position - MIN_POSITION, car.velocity + MAX_SPEED];
        self.coder
            .encode_into(&input, &[], &mut self.table, &mut self.active)
            .expect("the car's state is finite and a growable table has room");
        &self.active
    }
}

// ---- Training and evaluation ----------------------------------------------------------------------

const STREAM_ENV: u64 = 0x454e_5600;
const STREAM_EXPLORE: u64 = 0x4558_504c;
const STREAM_EVAL: u64 = 0x4556_414c;
const TRAIN_STEP_LIMIT: u32 = 10_000;
const GREEDY_EPISODES: usize = 100;
const GREEDY_STEP_LIMIT: u32 = 200;

/// Runs one episode; returns its number of steps (`limit` if truncated).
fn run_episode(
    agent: &mut SarsaAgent,
    features: &mut Features,
    env_rng: &mut Pcg64Mcg,
    rng: &mut Pcg64Mcg,
    limit: u32,
) -> u32 {
    let mut car = Car::reset(env_rng);
    let mut action = agent.start_episode(features.encode(&car), rng);
    let mut steps = 0;
    loop {
        let terminated = car.step(action);
        steps += 1;
        if terminated {
            agent.end_episode(-1.0, 1, EpisodeEnd::Terminated, rng);
            return steps;
        }
        if steps == limit {
            agent.end_episode(-1.0, 1, EpisodeEnd::Truncated(features.encode(&car)), rng);
            return steps;
        }
        action = agent.step(-1.0, 1, features.encode(&car), rng);
    }
}

struct SeedResult {
    seed: u64,
    steps: Vec<u32>,
    greedy_returns: Vec<f64>,
    features: usize,
}

fn mean(xs: impl IntoIterator<Item = f64>) -> f64 {
    let (sum, n) = xs
        .into_iter()
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    sum / n as f64
}

fn run_seed(seed: u64, args: &Args) -> Result<SeedResult, Box<dyn Error>> {
    // As Sutton & Barto's Fig. 10.2: alpha = 0.5 (their 0.5 / tilings per tiling), epsilon = 0 (the
    // zero initial weights are optimistic), gamma = 1, one-step Sarsa unless --lambda is given.
    let config = SarsaConfig {
        alpha: args.alpha,
        epsilon: 0.0,
        lambda: args.lambda,
        rule: if args.true_online {
            Rule::TrueOnlineSarsa
        } else {
            Rule::Sarsa
        },
        ..SarsaConfig::new(3)
    };
    let mut agent = SarsaAgent::new(config)?;
    let mut features = Features::new(args.tilings)?;
    let mut env_rng = Pcg64Mcg::seed_from_u64(seed ^ STREAM_ENV);
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ STREAM_EXPLORE);
    let steps: Vec<u32> = (0..args.episodes)
        .map(|_| {
            run_episode(
                &mut agent,
                &mut features,
                &mut env_rng,
                &mut rng,
                TRAIN_STEP_LIMIT,
            )
        })
        .collect();

    agent.set_frozen(true);
    let mut eval_rng = Pcg64Mcg::seed_from_u64(seed ^ STREAM_EVAL);
    let greedy_returns = (0..GREEDY_EPISODES)
        .map(|_| {
            -f64::from(run_episode(
                &mut agent,
                &mut features,
                &mut eval_rng,
                &mut rng,
                GREEDY_STEP_LIMIT,
            ))
        })
        .collect();
    Ok(SeedResult {
        seed,
        steps,
        greedy_returns,
        features: agent.num_features(),
    })
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n % 2 == 1 {
        xs[n / 2]
    } else {
        (xs[n / 2 - 1] + xs[n / 2]) / 2.0
    }
}

// ---- The learning curve as SVG --------------------------------------------------------------------

/// A log-scale line plot of `curve` (steps per episode) with its 20-episode moving average, written
/// by hand.
fn learning_curve_svg(curve: &[f64], title: &str) -> String {
    const SMOOTH: usize = 20;
    let (w, h) = (760.0, 440.0);
    let (left, right, top, bottom) = (70.0, 20.0, 40.0, 75.0);
    let (pw, ph) = (w - left - right, h - top - bottom);
    let lo = curve.iter().copied().fold(f64::INFINITY, f64::min).max(1.0) * 0.9;
    let hi = curve.iter().copied().fold(1.0, f64::max) * 1.1;
    let (y_lo, y_hi) = (lo.log10(), hi.log10().max(lo.log10() + 0.1));
    let n = curve.len().max(2);
    let x_of = |i: f64| left + pw * i / (n - 1) as f64;
    let y_of = |v: f64| top + ph * (1.0 - (v.log10() - y_lo) / (y_hi - y_lo));
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="13">{title}</text>"#,
        w / 2.0
    );
    // Horizontal grid at 1, 2 and 5 times the powers of ten inside the range.
    let mut decade = 10f64.powi(lo.log10().floor() as i32);
    while decade < hi {
        for tick in [decade, 2.0 * decade, 5.0 * decade] {
            if tick >= lo && tick <= hi {
                let y = y_of(tick);
                let _ = writeln!(
                    s,
                    r##"<line x1="{left}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{tick}</text>"##,
                    left + pw,
                    left - 6.0,
                    y + 4.0
                );
            }
        }
        decade *= 10.0;
    }
    let step = if n > 1000 { 250 } else { 50 };
    for e in (0..=n).step_by(step) {
        let x = x_of(e.min(n - 1) as f64);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{top}" x2="{x:.1}" y2="{}" stroke="#eee"/><text x="{x:.1}" y="{}" text-anchor="middle">{e}</text>"##,
            top + ph,
            top + ph + 16.0
        );
    }
    let _ = writeln!(
        s,
        r##"<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="#333"/>"##
    );
    let polyline = |s: &mut String, values: &mut dyn Iterator<Item = (usize, f64)>, style: &str| {
        let mut points = String::new();
        for (i, v) in values {
            let _ = write!(points, "{:.1},{:.1} ", x_of(i as f64), y_of(v));
        }
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" {style}/>"#,
            points.trim_end()
        );
    };
    polyline(
        &mut s,
        &mut curve.iter().copied().enumerate(),
        r##"stroke="#9ecae1" stroke-width="1""##,
    );
    polyline(
        &mut s,
        &mut (0..curve.len()).map(|i| {
            let from = i.saturating_sub(SMOOTH - 1);
            (i, mean(curve[from..=i].iter().copied()))
        }),
        r##"stroke="#08519c" stroke-width="1.6""##,
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">episode</text>"#,
        left + pw / 2.0,
        top + ph + 34.0
    );
    let _ = writeln!(
        s,
        r##"<text x="{left}" y="{}"><tspan fill="#6baed6">light: mean over seeds of each episode</tspan>; <tspan fill="#08519c">dark: its {SMOOTH}-episode trailing average</tspan></text>"##,
        h - 12.0
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate(18 {}) rotate(-90)" text-anchor="middle">steps per episode (log scale)</text>"#,
        top + ph / 2.0
    );
    s.push_str("</svg>\n");
    s
}

// ---- Command line ---------------------------------------------------------------------------------

struct Args {
    seeds: u64,
    tilings: u32,
    alpha: f64,
    lambda: f64,
    true_online: bool,
    episodes: usize,
    svg: Option<String>,
    csv: Option<String>,
}

fn parse_args() -> Result<Args, Box<dyn Error>> {
    let mut args = Args {
        seeds: 10,
        tilings: 16,
        alpha: 0.5,
        lambda: 0.0,
        true_online: false,
        episodes: 2000,
        svg: None,
        csv: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--seeds" => args.seeds = value()?.parse()?,
            "--episodes" => args.episodes = value()?.parse()?,
            "--tilings" => args.tilings = value()?.parse()?,
            "--alpha" => args.alpha = value()?.parse()?,
            "--lambda" => args.lambda = value()?.parse()?,
            "--true-online" => args.true_online = true,
            "--svg" => args.svg = Some(value()?),
            "--csv" => args.csv = Some(value()?),
            other => return Err(format!("unknown option {other}").into()),
        }
    }
    if args.seeds == 0 || args.episodes == 0 || args.episodes > 2000 {
        return Err("--seeds must be at least 1 and --episodes in 1..=2000".into());
    }
    Ok(args)
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = parse_args()?;
    println!(
        "mountain car: {} tilings of 8 x 8, alpha {}, lambda {} ({} traces); {} seeds, {} training episodes each, then {GREEDY_EPISODES} greedy episodes (limit {GREEDY_STEP_LIMIT} steps)",
        args.tilings, args.alpha, args.lambda,
        if args.true_online { "true online" } else { "replacing" },
        args.seeds, args.episodes
    );
    let mut results = Vec::new();
    for seed in 0..args.seeds {
        let r = run_seed(seed, &args)?;
        let last100 = mean(r.steps.iter().rev().take(100).map(|&s| f64::from(s)));
        let greedy = mean(r.greedy_returns.iter().copied());
        let worst = r
            .greedy_returns
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        println!(
            "seed {:2}: first episode {:5} steps, last 100 training episodes {last100:7.1} steps, {} features; greedy return mean {greedy:7.2}, worst {worst:5}",
            r.seed, r.steps[0], r.features
        );
        results.push(r);
    }
    let curve: Vec<f64> = (0..args.episodes)
        .map(|e| mean(results.iter().map(|r| f64::from(r.steps[e]))))
        .collect();
    for e in [0, 1, 9, 49, 99, 199, 499, 999, 1999] {
        if let Some(v) = curve.get(e) {
            println!("mean steps in episode {:4}: {v:8.1}", e + 1);
        }
    }
    // Sutton & Barto's measure of learning speed (Figs. 12.10, 12.11).
    let early = curve.len().min(50);
    println!(
        "mean steps over the first {early} episodes: {:.1}",
        mean(curve[..early].iter().copied())
    );
    if let Some(path) = &args.svg {
        let sarsa = if args.lambda == 0.0 {
            "one-step Sarsa".to_string()
        } else if args.true_online {
            format!("true online Sarsa(lambda = {})", args.lambda)
        } else {
            format!("Sarsa(lambda = {})", args.lambda)
        };
        let title = format!(
            "Mountain Car, {sarsa}, alpha = {}, {} tilings of 8 x 8: steps per episode, mean of {} seeds",
            args.alpha,
            args.tilings,
            results.len()
        );
        std::fs::write(path, learning_curve_svg(&curve, &title))?;
        println!("learning curve written to {path}");
    }
    if let Some(path) = &args.csv {
        let mut csv = String::from("episode,mean_steps\n");
        for (e, v) in curve.iter().enumerate() {
            let _ = writeln!(csv, "{},{v}", e + 1);
        }
        std::fs::write(path, csv)?;
    }
    let per_seed = results
        .iter()
        .map(|r| mean(r.greedy_returns.iter().copied()))
        .collect();
    println!("median_greedy_return: {}", median(per_seed));
    Ok(())
}
