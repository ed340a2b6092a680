//! Training and evaluation: the dribbling task driven by the Sarsa learner over the
//! paper's tile codings, with seeded streams, checkpoints and exact resumption.
//!
//! # Seeding
//! A run has one seed. Every episode `i` draws its start configuration from a placement
//! stream, its simulator noise from a noise stream and its exploration from an
//! exploration stream, each seeded from `(seed, stream, i)` by a fixed mixing function
//! ([`derive_seed`]). An episode therefore depends only on the run seed, its index and
//! the weights, never on how the run was split into processes or threads. Stamina carries
//! over between episodes and is restored before every `stamina_restore_period`-th episode
//! (5 by default); checkpoints are taken only at those restore points, so a resumed run
//! is bit-identical to one that was never interrupted.
//!
//! # Evaluation
//! Greedy (α = ε = 0) on a list of start configurations, in order, with the same stamina
//! schedule, each configuration's own noise seed and a tie-break stream seeded from it.

use dribble_task::features::{FeatureConfig, FeatureLayout, Features, Offsets};
use dribble_task::{
    DribbleAction, DribbleConfig, DribbleEnv, EpisodeSummary, Outcome, Placement, StartConfig,
};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use sarsa::{EpisodeEnd, SarsaAgent, SarsaConfig};
use serde::{Deserialize, Serialize};
use soccer_sim::{PlayerId, SoccerWorld, World};
use std::collections::BTreeMap;
use tilecoding::IndexTable;

/// The two tile-coding variants of the study.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
pub enum Variant {
    /// The 5-D CMAC: one joint group, 32 active tiles.
    #[serde(rename = "5d")]
    #[value(name = "5d")]
    D5,
    /// Stone's 1-D CMACs: one group per variable, 160 active tiles.
    #[serde(rename = "1d")]
    #[value(name = "1d")]
    D1,
}

impl Variant {
    /// `5d` or `1d`.
    pub fn code(self) -> &'static str {
        match self {
            Variant::D5 => "5d",
            Variant::D1 => "1d",
        }
    }
    /// A human label.
    pub fn label(self) -> &'static str {
        match self {
            Variant::D5 => "5-D CMAC",
            Variant::D1 => "1-D CMACs",
        }
    }
    fn layout(self) -> FeatureLayout {
        match self {
            Variant::D5 => FeatureLayout::Joint5D,
            Variant::D1 => FeatureLayout::OneD,
        }
    }
}

/// Tiling offsets (spec C21).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum OffsetsArg {
    /// `j/32` of a width in every dimension (the paper's wording).
    Uniform,
    /// The 1, 3, 5, 7 pattern of Sutton's tiles software.
    Odd,
}

/// Everything that defines a training run; also the schema of the TOML config file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// `5d` or `1d`.
    pub variant: Variant,
    /// Training episodes.
    pub episodes: u64,
    /// The run seed.
    pub seed: u64,
    /// Step size α (normalised by the number of active tiles).
    pub alpha: f64,
    /// Exploration ε.
    pub epsilon: f64,
    /// Discount γ (per cycle, SMDP γ^τ).
    pub gamma: f64,
    /// Replacing-trace decay λ (0 = one-step Sarsa, the study's).
    pub lambda: f64,
    /// Tiling offsets.
    pub offsets: OffsetsArg,
    /// Tilings per group.
    pub tilings: u32,
    /// Wrap the three angles with period 360° (spec C22; `false` = keepaway's unwrapped tiles).
    pub wrap_angles: bool,
    /// Checkpoint every this many episodes (rounded up to a multiple of the stamina
    /// restore period); 0 = only at the end.
    pub checkpoint_every: u64,
    /// The task (every C-table choice); defaults are the spec's.
    pub task: DribbleConfig,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            variant: Variant::D5,
            episodes: 50_000,
            seed: 1,
            alpha: 0.125,
            epsilon: 0.01,
            gamma: 1.0,
            lambda: 0.0,
            offsets: OffsetsArg::Uniform,
            tilings: 32,
            wrap_angles: true,
            checkpoint_every: 5_000,
            task: DribbleConfig::default(),
        }
    }
}

impl TrainConfig {
    /// Checks every value, naming the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        if self.episodes == 0 {
            return Err("episodes must be at least 1".into());
        }
        if i64::try_from(self.seed).is_err() {
            return Err(format!(
                "seed {} is above 2^63 - 1, the largest a TOML file holds",
                self.seed
            ));
        }
        self.sarsa_config().validate().map_err(|e| e.to_string())?;
        self.task.validate().map_err(|e| format!("task: {e}"))?;
        Features::new(&self.feature_config()).map_err(|e| format!("features: {e}"))?;
        Ok(())
    }

    /// The learner's configuration.
    pub fn sarsa_config(&self) -> SarsaConfig {
        SarsaConfig {
            alpha: self.alpha,
            epsilon: self.epsilon,
            gamma: self.gamma,
            lambda: self.lambda,
            ..SarsaConfig::new(DribbleAction::COUNT as u32)
        }
    }

    /// The tile coding.
    pub fn feature_config(&self) -> FeatureConfig {
        FeatureConfig {
            layout: self.variant.layout(),
            tilings: self.tilings,
            wrap_angles: self.wrap_angles,
            offsets: match self.offsets {
                OffsetsArg::Uniform => Offsets::Uniform,
                OffsetsArg::Odd => Offsets::OddIntegers,
            },
            ..FeatureConfig::default()
        }
    }

    /// The effective checkpoint period: a multiple of the stamina restore period.
    pub fn checkpoint_period(&self) -> u64 {
        let p = u64::from(self.task.stamina_restore_period.max(1));
        if self.checkpoint_every == 0 {
            0
        } else {
            self.checkpoint_every.div_ceil(p) * p
        }
    }
}

/// Streams of a run.
pub mod stream {
    /// Start placement.
    pub const PLACEMENT: u64 = 1;
    /// Simulator noise.
    pub const NOISE: u64 = 2;
    /// Exploration.
    pub const EXPLORE: u64 = 3;
    /// Greedy tie-breaks in evaluation.
    pub const TIE_BREAK: u64 = 4;
    /// Per-run seeds of `reproduce`.
    pub const RUN: u64 = 5;
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of stream `stream`, item `index` of a run with seed `seed`: splitmix64
/// applied three times, mixing in each word.
pub fn derive_seed(seed: u64, stream: u64, index: u64) -> u64 {
    splitmix64(splitmix64(splitmix64(seed) ^ stream) ^ index)
}

/// A learner with its tile coding: what a weights file holds.
#[derive(Debug, Clone)]
pub struct Model {
    /// The tile coding's configuration.
    pub feature_config: FeatureConfig,
    /// The task the model is trained on.
    pub task: DribbleConfig,
    features: Features,
    /// Tile keys → weight indices.
    pub table: IndexTable,
    /// The Sarsa learner (its weights are per tile, the five actions side by side).
    pub agent: SarsaAgent,
    active: Vec<u32>,
}

#[derive(Serialize, Deserialize)]
struct SavedModel {
    feature_config: FeatureConfig,
    /// The task the weights were trained on, as TOML (evaluations default to it).
    task_toml: String,
    table: IndexTable,
    agent: Vec<u8>,
}

impl Model {
    /// A fresh model (all weights 0).
    pub fn new(cfg: &TrainConfig) -> Result<Self, String> {
        let feature_config = cfg.feature_config();
        let features = Features::new(&feature_config).map_err(|e| e.to_string())?;
        let agent = SarsaAgent::new(cfg.sarsa_config()).map_err(|e| e.to_string())?;
        Ok(Model {
            active: vec![0; features.num_active()],
            feature_config,
            task: cfg.task.clone(),
            features,
            table: IndexTable::growable(),
            agent,
        })
    }

    fn encode(&mut self, obs: &dribble_task::Observation) -> Result<(), String> {
        self.features
            .encode(obs, &mut self.table, &mut self.active)
            .map_err(|e| format!("tile coding: {e}"))
    }

    /// Tiles in the table.
    pub fn tiles(&self) -> u32 {
        self.table.len()
    }

    fn to_saved(&self) -> SavedModel {
        SavedModel {
            feature_config: self.feature_config,
            task_toml: toml::to_string(&self.task).expect("task configurations serialise to TOML"),
            table: self.table.clone(),
            agent: self.agent.to_bytes(),
        }
    }

    fn from_saved(s: SavedModel) -> Result<Self, String> {
        let features = Features::new(&s.feature_config).map_err(|e| e.to_string())?;
        let agent = SarsaAgent::from_bytes(&s.agent).map_err(|e| format!("learner: {e}"))?;
        if agent.num_actions() != DribbleAction::COUNT {
            return Err(format!(
                "learner has {} actions, the task has 5",
                agent.num_actions()
            ));
        }
        let task: DribbleConfig =
            toml::from_str(&s.task_toml).map_err(|e| format!("bad task configuration: {e}"))?;
        task.validate()
            .map_err(|e| format!("bad task configuration: {e}"))?;
        Ok(Model {
            active: vec![0; features.num_active()],
            feature_config: s.feature_config,
            task,
            features,
            table: s.table,
            agent,
        })
    }

    /// Saves the model as a weights file (atomically).
    pub fn save(&self, path: &std::path::Path) -> Result<(), String> {
        crate::store::save(&crate::store::WEIGHTS_MAGIC, &self.to_saved(), path)
            .map_err(|e| e.to_string())
    }

    /// Loads a weights file.
    pub fn load(path: &std::path::Path) -> Result<Self, String> {
        let s: SavedModel =
            crate::store::load(&crate::store::WEIGHTS_MAGIC, path).map_err(|e| e.to_string())?;
        Self::from_saved(s).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// One row of the per-episode log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// Episode index, from 0.
    pub episode: u64,
    /// Outcome code.
    pub outcome: String,
    /// Cycles simulated.
    pub cycles: u32,
    /// Decision points.
    pub decisions: u32,
    /// How often each action was chosen (HoldBall, D(30,5), D(330,5), D(0,5), D(0,10)).
    pub hold: u32,
    /// Dribble(30, 5).
    pub d30_5: u32,
    /// Dribble(330, 5).
    pub d330_5: u32,
    /// Dribble(0, 5).
    pub d0_5: u32,
    /// Dribble(0, 10).
    pub d0_10: u32,
}

impl EpisodeRow {
    fn from_summary(s: &EpisodeSummary) -> Self {
        let a = s.action_counts;
        EpisodeRow {
            episode: s.episode,
            outcome: s.outcome.code().to_string(),
            cycles: s.cycles,
            decisions: s.decision_points,
            hold: a[0],
            d30_5: a[1],
            d330_5: a[2],
            d0_5: a[3],
            d0_10: a[4],
        }
    }
    /// True for a win.
    pub fn won(&self) -> bool {
        self.outcome == Outcome::Win.code()
    }
}

/// Runs one episode from `start` with the model (learning unless the agent is frozen), on
/// the embedded simulator or a live server.
pub fn run_episode<W: SoccerWorld>(
    env: &mut DribbleEnv<W>,
    model: &mut Model,
    start: &StartConfig,
    rng: &mut Pcg64Mcg,
) -> Result<EpisodeSummary, String> {
    let world_err = |e: soccer_sim::WorldError| format!("world: {e}");
    let (obs, _) = env.try_reset_to(start).map_err(world_err)?;
    model.encode(&obs)?;
    let mut a = model.agent.start_episode(&model.active, rng);
    loop {
        let action = DribbleAction::from_index(a).ok_or("learner chose an action outside 0..5")?;
        let st = env.try_step(action).map_err(world_err)?;
        if st.terminated {
            model
                .agent
                .end_episode(st.reward, st.duration_cycles, EpisodeEnd::Terminated, rng);
        } else if st.truncated {
            model.encode(&st.observation)?;
            model.agent.end_episode(
                st.reward,
                st.duration_cycles,
                EpisodeEnd::Truncated(&model.active),
                rng,
            );
        } else {
            model.encode(&st.observation)?;
            a = model
                .agent
                .step(st.reward, st.duration_cycles, &model.active, rng);
            continue;
        }
        return st
            .info
            .summary
            .ok_or_else(|| "the environment ended an episode without a summary".to_string());
    }
}

/// A training run in progress, on the embedded simulator (the default) or a live server.
pub struct Trainer<W = World<Pcg64Mcg>> {
    /// The configuration.
    pub config: TrainConfig,
    env: DribbleEnv<W>,
    placement: Placement,
    /// The learner and its tiles.
    pub model: Model,
    /// The next episode to run.
    pub next_episode: u64,
}

/// What a checkpoint holds.
#[derive(Serialize, Deserialize)]
struct Checkpoint {
    config_toml: String,
    next_episode: u64,
    model: SavedModel,
}

impl Trainer {
    /// A new run from episode 0 on the embedded simulator.
    pub fn new(config: TrainConfig) -> Result<Self, String> {
        config.validate()?;
        let env = DribbleEnv::new(config.task.clone(), config.seed).map_err(|e| e.to_string())?;
        Self::on(config, env)
    }

    /// Restores a run on the embedded simulator from a checkpoint file.
    pub fn resume(path: &std::path::Path) -> Result<Self, String> {
        let (config, next, model) = read_checkpoint(path)?;
        let mut t = Trainer::new(config)?;
        t.restore(next, model, path)?;
        Ok(t)
    }

    /// The training configuration stored in a checkpoint.
    pub fn checkpoint_config(path: &std::path::Path) -> Result<TrainConfig, String> {
        Ok(read_checkpoint(path)?.0)
    }
}

fn read_checkpoint(path: &std::path::Path) -> Result<(TrainConfig, u64, SavedModel), String> {
    let cp: Checkpoint =
        crate::store::load(&crate::store::CHECKPOINT_MAGIC, path).map_err(|e| e.to_string())?;
    let config: TrainConfig = toml::from_str(&cp.config_toml)
        .map_err(|e| format!("{}: bad configuration: {e}", path.display()))?;
    Ok((config, cp.next_episode, cp.model))
}

impl<W: SoccerWorld> Trainer<W> {
    /// A new run from episode 0 on any world whose dribbler is `PlayerId(0)` and whose
    /// adversary is `PlayerId(1)` (a live server: `rcss_client::LiveWorld`).
    pub fn with_world(config: TrainConfig, world: W) -> Result<Self, String> {
        config.validate()?;
        let env = DribbleEnv::with_world(
            config.task.clone(),
            world,
            PlayerId(0),
            PlayerId(1),
            config.seed,
        )
        .map_err(|e| e.to_string())?;
        Self::on(config, env)
    }

    /// Restores a run from a checkpoint onto any world.
    pub fn resume_with(path: &std::path::Path, world: W) -> Result<Self, String> {
        let (config, next, model) = read_checkpoint(path)?;
        let mut t = Trainer::with_world(config, world)?;
        t.restore(next, model, path)?;
        Ok(t)
    }

    fn restore(
        &mut self,
        next: u64,
        model: SavedModel,
        path: &std::path::Path,
    ) -> Result<(), String> {
        self.model = Model::from_saved(model).map_err(|e| format!("{}: {e}", path.display()))?;
        self.next_episode = next;
        let p = u64::from(self.config.task.stamina_restore_period.max(1));
        if !next.is_multiple_of(p) {
            return Err(format!(
                "{}: checkpoint is not at a stamina restore point",
                path.display()
            ));
        }
        Ok(())
    }

    fn on(config: TrainConfig, env: DribbleEnv<W>) -> Result<Self, String> {
        let placement = Placement {
            dribbler_jitter: config.task.dribbler_jitter,
            min_distance_m: config.task.adversary_min_distance_m,
            faces_ball: config.task.adversary_faces_ball,
        };
        Ok(Trainer {
            model: Model::new(&config)?,
            env,
            placement,
            config,
            next_episode: 0,
        })
    }

    /// The start configuration of training episode `i`.
    pub fn start_config(&self, i: u64) -> StartConfig {
        let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(self.config.seed, stream::PLACEMENT, i));
        let mut c = self
            .placement
            .draw(u32::try_from(i).unwrap_or(u32::MAX), &mut rng);
        c.noise_seed = derive_seed(self.config.seed, stream::NOISE, i);
        c
    }

    /// Runs the next episode.
    pub fn run_next(&mut self) -> Result<EpisodeRow, String> {
        let i = self.next_episode;
        let start = self.start_config(i);
        let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(self.config.seed, stream::EXPLORE, i));
        let s = run_episode(&mut self.env, &mut self.model, &start, &mut rng)?;
        self.next_episode += 1;
        let mut row = EpisodeRow::from_summary(&s);
        row.episode = i;
        Ok(row)
    }

    /// True when a checkpoint may be taken now (a stamina restore point).
    pub fn at_restore_point(&self) -> bool {
        let p = u64::from(self.config.task.stamina_restore_period.max(1));
        self.next_episode.is_multiple_of(p)
    }

    /// The checkpoint bytes of the current state (only at a restore point).
    pub fn checkpoint_bytes(&self) -> Result<Vec<u8>, String> {
        if !self.at_restore_point() {
            return Err("checkpoints are taken only at stamina restore points".into());
        }
        let cp = Checkpoint {
            config_toml: toml::to_string(&self.config).map_err(|e| e.to_string())?,
            next_episode: self.next_episode,
            model: self.model.to_saved(),
        };
        Ok(crate::store::to_bytes(&crate::store::CHECKPOINT_MAGIC, &cp))
    }
}

/// Results of a greedy evaluation.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    /// Episodes run.
    pub episodes: u64,
    /// Wins.
    pub wins: u64,
    /// Count per outcome code (every code present, 0 included).
    pub outcomes: BTreeMap<String, u64>,
    /// Mean cycles per episode.
    pub mean_cycles: f64,
}

impl EvalResult {
    /// Wins / episodes.
    pub fn win_rate(&self) -> f64 {
        if self.episodes == 0 {
            0.0
        } else {
            self.wins as f64 / self.episodes as f64
        }
    }

    fn add(&mut self, s: &EpisodeSummary) {
        self.episodes += 1;
        if s.outcome == Outcome::Win {
            self.wins += 1;
        }
        *self
            .outcomes
            .entry(s.outcome.code().to_string())
            .or_insert(0) += 1;
        self.mean_cycles += f64::from(s.cycles);
    }

    fn merge(mut self, o: EvalResult) -> EvalResult {
        self.episodes += o.episodes;
        self.wins += o.wins;
        for (k, v) in o.outcomes {
            *self.outcomes.entry(k).or_insert(0) += v;
        }
        self.mean_cycles += o.mean_cycles;
        self
    }
}

/// Greedy episodes of `configs` in order in one environment; `progress` after each.
fn evaluate_in<W: SoccerWorld>(
    env: &mut DribbleEnv<W>,
    model: &Model,
    configs: &[StartConfig],
    progress: &dyn Fn(u64),
) -> Result<EvalResult, String> {
    let mut m = model.clone();
    m.agent.set_frozen(true);
    let mut r = EvalResult::default();
    for c in configs {
        let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(c.noise_seed, stream::TIE_BREAK, 0));
        let s = run_episode(env, &mut m, c, &mut rng)?;
        r.add(&s);
        progress(1);
    }
    Ok(r)
}

impl EvalResult {
    /// Every outcome code present (0 included) and the cycle sum turned into a mean.
    fn finish(mut self) -> EvalResult {
        for o in Outcome::ALL {
            self.outcomes.entry(o.code().to_string()).or_insert(0);
        }
        if self.episodes > 0 {
            self.mean_cycles /= self.episodes as f64;
        }
        self
    }
}

/// Greedy evaluation of `model` on `configs` in order (spec §6.3). The work is split into
/// chunks that start at stamina restore points, so the result does not depend on the
/// number of threads of the current rayon pool. `progress` is called with the number of
/// episodes finished.
pub fn evaluate(
    model: &Model,
    task: &DribbleConfig,
    configs: &[StartConfig],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<EvalResult, String> {
    use rayon::prelude::*;
    let period = usize::from(u16::try_from(task.stamina_restore_period.max(1)).unwrap_or(u16::MAX));
    let chunk = period * (500 / period).max(1);
    let parts: Vec<Result<EvalResult, String>> = configs
        .par_chunks(chunk)
        .map(|part| {
            let mut env = DribbleEnv::new(task.clone(), 0).map_err(|e| e.to_string())?;
            evaluate_in(&mut env, model, part, progress)
        })
        .collect();
    let mut total = EvalResult::default();
    for p in parts {
        total = total.merge(p?);
    }
    Ok(total.finish())
}

/// Greedy evaluation in one world, episode after episode (for a live server, which runs
/// one episode at a time).
pub fn evaluate_on<W: SoccerWorld>(
    world: W,
    model: &Model,
    task: &DribbleConfig,
    configs: &[StartConfig],
    progress: &dyn Fn(u64),
) -> Result<EvalResult, String> {
    let mut env = DribbleEnv::with_world(task.clone(), world, PlayerId(0), PlayerId(1), 0)
        .map_err(|e| e.to_string())?;
    Ok(evaluate_in(&mut env, model, configs, progress)?.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(variant: Variant) -> TrainConfig {
        TrainConfig {
            variant,
            episodes: 20,
            seed: 9,
            ..TrainConfig::default()
        }
    }

    #[test]
    fn derive_seed_separates_streams_and_items() {
        let a = derive_seed(1, stream::NOISE, 0);
        assert_ne!(a, derive_seed(1, stream::NOISE, 1));
        assert_ne!(a, derive_seed(1, stream::EXPLORE, 0));
        assert_ne!(a, derive_seed(2, stream::NOISE, 0));
        assert_eq!(a, derive_seed(1, stream::NOISE, 0));
    }

    #[test]
    fn resumed_run_is_bit_identical() {
        for v in [Variant::D5, Variant::D1] {
            let cfg = small(v);
            let mut straight = Trainer::new(cfg.clone()).unwrap();
            let rows: Vec<EpisodeRow> = (0..20).map(|_| straight.run_next().unwrap()).collect();

            let mut first = Trainer::new(cfg.clone()).unwrap();
            for _ in 0..10 {
                first.run_next().unwrap();
            }
            let dir = tempfile::tempdir().unwrap();
            let cp = dir.path().join("checkpoint.bin");
            crate::store::write_atomic(&cp, &first.checkpoint_bytes().unwrap()).unwrap();
            // Episodes run after the checkpoint are lost with the "crash".
            first.run_next().unwrap();
            drop(first);
            let mut resumed = Trainer::resume(&cp).unwrap();
            let tail: Vec<EpisodeRow> = (0..10).map(|_| resumed.run_next().unwrap()).collect();
            assert_eq!(&rows[10..], &tail[..], "{v:?}");
            assert_eq!(
                straight.model.agent.weights(),
                resumed.model.agent.weights()
            );
        }
    }

    #[test]
    fn checkpoints_only_at_restore_points() {
        let mut t = Trainer::new(small(Variant::D5)).unwrap();
        t.run_next().unwrap();
        assert!(t.checkpoint_bytes().is_err());
        let c = TrainConfig {
            checkpoint_every: 7,
            ..small(Variant::D5)
        };
        assert_eq!(c.checkpoint_period(), 10);
    }

    #[test]
    fn evaluation_is_independent_of_threads_and_saved_weights_reload() {
        let mut t = Trainer::new(small(Variant::D5)).unwrap();
        for _ in 0..20 {
            t.run_next().unwrap();
        }
        let configs = dribble_task::generate_start_configs(3, 40, &Placement::default());
        let pool = |n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        };
        let task = &t.config.task;
        let a = pool(1)
            .install(|| evaluate(&t.model, task, &configs, &|_| {}))
            .unwrap();
        let b = pool(2)
            .install(|| evaluate(&t.model, task, &configs, &|_| {}))
            .unwrap();
        assert_eq!(a, b);
        assert_eq!(a.episodes, 40);
        assert_eq!(a.outcomes.values().sum::<u64>(), 40);
        let dir = tempfile::tempdir().unwrap();
        let w = dir.path().join("weights.bin");
        t.model.save(&w).unwrap();
        let back = Model::load(&w).unwrap();
        let c = evaluate(&back, task, &configs, &|_| {}).unwrap();
        assert_eq!(a, c);
        // One world, episode after episode (the live-server path), gives the same result.
        let mut w = World::new(task.effective_server(), Pcg64Mcg::seed_from_u64(0)).unwrap();
        w.add_player(
            soccer_sim::Side::Left,
            1,
            soccer_sim::Vec2::new(-8.0, 0.0),
            0.0,
        )
        .unwrap();
        w.add_player(
            soccer_sim::Side::Right,
            1,
            soccer_sim::Vec2::new(5.0, 5.0),
            180.0,
        )
        .unwrap();
        let d = evaluate_on(w, &t.model, task, &configs, &|_| {}).unwrap();
        assert_eq!(a, d);
    }

    #[test]
    fn config_toml_round_trips_and_rejects_unknown_keys() {
        let c = small(Variant::D1);
        let text = toml::to_string(&c).unwrap();
        let back: TrainConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, c);
        assert!(toml::from_str::<TrainConfig>("alpah = 0.1").is_err());
        let partial: TrainConfig = toml::from_str("variant = \"1d\"\nepisodes = 10").unwrap();
        assert_eq!(partial.variant, Variant::D1);
        assert_eq!(partial.alpha, 0.125);
        let bad = TrainConfig {
            alpha: -1.0,
            ..TrainConfig::default()
        };
        assert!(bad.validate().is_err());
    }
}
