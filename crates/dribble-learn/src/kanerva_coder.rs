//! Kanerva coding of the task's state ([`KanervaFeatures`]): the `kanerva` crate's coder
//! over the variables of the run's layout, behind [`FeatureCoder`].
//!
//! The layout is the tile coder's: with the 5-D variant one coder over the study's five
//! variables and the extras of `[features] joint`; with the 1-D variant one coder per
//! variable (Stone's layout, prototype for prototype); every group of `[features] groups`
//! adds a coder of its own. Each coder has the same number of prototypes, so the memory is
//! fixed in advance whatever the number of variables; their features are numbered one
//! coder after the other. Each variable is scaled to the unit interval over a range
//! ([`default_range`], or `[kanerva] ranges`), the angles wrapping every 360°.

use std::collections::BTreeMap;

use dribble_task::features::ExtraFeatures;
use dribble_task::{Observation, StateVar};
use kanerva::{
    Activation, AdaptConfig, Dimension, EncodeBuffer, KanervaCoder, Norm, ReleaseConfig, Search,
};
use rand::RngCore;
use serde::{Deserialize, Serialize};

use crate::coder::{CoderReader, FeatureCoder, SavedCoder, SavedCoderRef};
use crate::error::{ConfigError, LearnError};

/// Settings of Kanerva coding (the `[kanerva]` table, with `coder = "kanerva"`). In TOML:
///
/// ```toml
/// coder = "kanerva"
/// [kanerva]
/// prototypes = 4000      # per coder (one per group of variables)
/// nearest = 12           # the k nearest prototypes are active; or `radius = 0.1`; or both
/// norm = "l2"            # the distance: "linf" (the default), "l1" or "l2"
/// adapt_every = 5000     # move rarely visited prototypes every 5,000 episodes (0: never)
/// ranges = { dist_ball_adversary = [0.0, 20.0] }
/// ```
///
/// With `place = 0.02` the prototypes start unplaced and a training state with no prototype
/// within 0.02 takes a free one (allocation on demand); adaptation then frees the rarely
/// visited prototypes for placement to put back where states are poorly covered.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KanervaConfig {
    /// Prototypes of each coder. Default 2,000.
    pub prototypes: u32,
    /// The distance between a state and a prototype, in which `nearest`, `radius` and
    /// `place` are measured: `"linf"` (the largest per-variable distance, the default),
    /// `"l1"` (their sum) or `"l2"` (Euclidean); each variable in unit-interval units.
    #[serde(skip_serializing_if = "is_linf")]
    pub norm: Norm,
    /// The `k` nearest prototypes are active (with `radius`, the `k` nearest within it).
    /// Default 10 (unless `radius` is given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nearest: Option<u32>,
    /// Every prototype within this distance (in `norm`, unit-interval units) is active (with
    /// `nearest`, at most the `k` nearest of them), the nearest one when none is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Placement on demand: the prototypes start unplaced, and a training state with no
    /// prototype within this distance (in `norm`, unit-interval units) takes the lowest free one.
    /// Default: none (the prototypes are placed uniformly at random at the start).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub place: Option<f64>,
    /// Move rarely visited prototypes every this many training episodes (adaptive Kanerva
    /// coding; their weights start again). Default 0: the prototypes stay where they were
    /// placed.
    pub adapt_every: u64,
    /// The most prototypes of a coder that move (or, with `place`, are freed) at one
    /// adaptation, a fraction. Default 0.1.
    pub adapt_fraction: f64,
    /// A prototype active at most this many times since the last adaptation may move (or be
    /// freed). Default 0.
    pub adapt_rare: u64,
    /// The range of a variable (its unit interval's ends, in the variable's units); the
    /// others keep [`default_range`]. Angles always wrap every 360°.
    pub ranges: BTreeMap<StateVar, [f64; 2]>,
    /// The variables of each coder, set by the run's layout (not a key of `[kanerva]`).
    #[serde(skip)]
    pub groups: Vec<Vec<StateVar>>,
    /// The field's side, m (the default ranges follow it); set by the run.
    #[serde(skip)]
    pub field_side_m: f64,
}

impl Default for KanervaConfig {
    fn default() -> Self {
        KanervaConfig {
            prototypes: 2_000,
            norm: Norm::LInf,
            nearest: None,
            radius: None,
            place: None,
            adapt_every: 0,
            adapt_fraction: 0.1,
            adapt_rare: 0,
            ranges: BTreeMap::new(),
            groups: Vec::new(),
            field_side_m: 20.0,
        }
    }
}

fn is_linf(n: &Norm) -> bool {
    *n == Norm::LInf
}

/// The default `k` of [`KanervaConfig::nearest`].
pub const DEFAULT_NEAREST: u32 = 10;

/// True for the angles, which wrap every 360°.
fn is_angle(v: StateVar) -> bool {
    matches!(
        v,
        StateVar::AngDribbler
            | StateVar::AngDribblerAdversary
            | StateVar::AngBallAdversary
            | StateVar::AdvFacing
            | StateVar::BallAngle
    )
}

/// The default range of a (non-angle) variable on a field of side `side` m: where almost
/// all of its values fall during the task.
#[must_use]
pub fn default_range(v: StateVar, side: f64) -> [f64; 2] {
    match v {
        StateVar::PosY => [-1.0, 1.0],
        StateVar::DistBallAdversary => [0.0, side],
        StateVar::RightLine => [0.0, side],
        StateVar::DribblerY => [-side / 2.0, side / 2.0],
        StateVar::BallVelX | StateVar::BallVelY => [-1.5, 1.5],
        StateVar::BallSpeed => [0.0, 2.0],
        StateVar::AdvVelX | StateVar::AdvVelY => [-1.0, 1.0],
        StateVar::AdvSpeed => [0.0, 1.0],
        StateVar::BallDist => [0.0, 2.0],
        StateVar::Stamina => [0.0, 8_000.0],
        StateVar::SinceAdvance => [0.0, 200.0],
        StateVar::HoldStreak => [0.0, 100.0],
        StateVar::Cycles => [0.0, 600.0],
        // The angles wrap instead.
        _ => [0.0, 360.0],
    }
}

impl KanervaConfig {
    /// The groups of variables of a layout: the 5-D variant's one group (the study's five
    /// and the joint extras) or the 1-D variant's one per variable, then the added groups.
    #[must_use]
    pub fn layout_groups(joint: bool, extras: &ExtraFeatures) -> Vec<Vec<StateVar>> {
        let mut vars: Vec<StateVar> = StateVar::STUDY.to_vec();
        vars.extend(extras.joint.iter().copied());
        let mut groups = if joint {
            vec![vars]
        } else {
            vars.into_iter().map(|v| vec![v]).collect()
        };
        groups.extend(extras.groups.iter().cloned());
        groups
    }

    fn activation(&self) -> Result<Activation, ConfigError> {
        Ok(match (self.nearest, self.radius) {
            (Some(k), Some(radius)) => Activation::NearestWithin { k, radius },
            (None, Some(radius)) => Activation::Radius { radius },
            (k, None) => Activation::Nearest {
                k: k.unwrap_or(DEFAULT_NEAREST),
            },
        })
    }

    fn dimensions(&self, group: &[StateVar]) -> Result<Vec<Dimension>, ConfigError> {
        group
            .iter()
            .map(|&v| {
                if is_angle(v) {
                    if self.ranges.contains_key(&v) {
                        return Err(ConfigError::Protocol(format!(
                            "[kanerva] ranges: `{}` is an angle, which wraps every 360°",
                            v.name()
                        )));
                    }
                    return Ok(Dimension::periodic(0.0, 360.0));
                }
                let [lo, hi] = self
                    .ranges
                    .get(&v)
                    .copied()
                    .unwrap_or_else(|| default_range(v, self.field_side_m));
                if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                    return Err(ConfigError::Protocol(format!(
                        "[kanerva] ranges: `{}` = [{lo}, {hi}] must be two finite numbers, the \
                         first below the second",
                        v.name()
                    )));
                }
                Ok(Dimension::range(lo, hi))
            })
            .collect()
    }

    /// Checks the settings (without placing prototypes).
    ///
    /// # Errors
    /// The first problem, naming its key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.groups.is_empty() {
            return Err(ConfigError::Protocol(
                "[kanerva]: no variables to code".into(),
            ));
        }
        self.activation()?;
        if let Some(k) = self.nearest {
            if k == 0 || k > self.prototypes {
                return Err(ConfigError::Protocol(format!(
                    "[kanerva] nearest = {k} must be between 1 and prototypes = {}",
                    self.prototypes
                )));
            }
        }
        for (key, value) in [("radius", self.radius), ("place", self.place)] {
            if let Some(r) = value {
                if !(r.is_finite() && r > 0.0 && r <= 1.0) {
                    return Err(ConfigError::Protocol(format!(
                        "[kanerva] {key} = {r} must be positive and at most 1"
                    )));
                }
            }
        }
        let total = u64::from(self.prototypes) * self.groups.len() as u64;
        if self.prototypes == 0 || total > 1 << 22 {
            return Err(ConfigError::Protocol(format!(
                "[kanerva] prototypes = {} must be at least 1 and at most {} over the {} coders",
                self.prototypes,
                (1u64 << 22) / self.groups.len() as u64,
                self.groups.len()
            )));
        }
        if !(self.adapt_fraction.is_finite() && (0.0..=1.0).contains(&self.adapt_fraction)) {
            return Err(ConfigError::Protocol(format!(
                "[kanerva] adapt_fraction = {} must be in [0, 1]",
                self.adapt_fraction
            )));
        }
        for g in &self.groups {
            self.dimensions(g)?;
        }
        Ok(())
    }

    /// The most features active in one state: `k` per coder (with `radius`, every
    /// prototype of every coder).
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn max_active(&self) -> Result<usize, ConfigError> {
        self.validate()?;
        Ok(match self.activation()? {
            Activation::Nearest { k } | Activation::NearestWithin { k, .. } => {
                k as usize * self.groups.len()
            }
            Activation::Radius { .. } => self.total_prototypes() as usize,
        })
    }

    /// The prototypes of all coders.
    #[must_use]
    pub fn total_prototypes(&self) -> u32 {
        self.prototypes * self.groups.len() as u32
    }
}

/// What a weights file holds of a [`KanervaFeatures`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SavedKanerva {
    config: KanervaConfigSaved,
    coders: Vec<KanervaCoder>,
}

/// The settings a saved coder needs again (the skipped fields of [`KanervaConfig`] too).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct KanervaConfigSaved {
    groups: Vec<Vec<StateVar>>,
    place: Option<f64>,
    adapt_every: u64,
    adapt_fraction: f64,
    adapt_rare: u64,
}

/// Kanerva coding of the task's state: one `kanerva::KanervaCoder` per group of variables.
#[derive(Debug, Clone)]
pub struct KanervaFeatures {
    saved: SavedKanerva,
    /// Where each coder's features start.
    offsets: Vec<u32>,
    reads_extras: bool,
    max_active: usize,
    buf: EncodeBuffer,
    state: Vec<f64>,
}

/// The value of `v` in `obs` (an extra the observation lacks is NaN, which the coder
/// refuses).
fn value(obs: &Observation, v: StateVar) -> f64 {
    match v {
        StateVar::PosY => f64::from(obs.pos_y),
        StateVar::AngDribbler => obs.ang_dribbler,
        StateVar::AngDribblerAdversary => obs.ang_dribbler_adversary,
        StateVar::AngBallAdversary => obs.ang_ball_adversary,
        StateVar::DistBallAdversary => obs.dist_ball_adversary,
        extra => obs.extras.as_ref().map_or(f64::NAN, |e| e.get(extra)),
    }
}

impl KanervaFeatures {
    /// The coders of `config`, their prototypes placed uniformly at random from `rng`.
    ///
    /// # Errors
    /// Settings the coder refuses.
    pub fn new(config: &KanervaConfig, rng: &mut dyn RngCore) -> Result<Self, ConfigError> {
        config.validate()?;
        let activation = config.activation()?;
        let mut coders = Vec::with_capacity(config.groups.len());
        for g in &config.groups {
            let dims = config.dimensions(g)?;
            let builder = KanervaCoder::builder(&dims, config.prototypes as usize, activation)
                .norm(config.norm);
            let coder = if config.place.is_some() {
                // Prototypes placed at training states follow the states' distribution, which the k-d tree
                // adapts to and the crate's `Search::Auto` rule (measured on uniform prototypes) does not
                // assume: on a 12-D set-up (kanerva_wide.toml with `place = 0.08`, about 4,900 placed) the
                // tree trained 16 % faster than the window `Auto` picks (docs/kanerva.md, training speed).
                // The answers are the same either way.
                builder.search(Search::Tree).unplaced()
            } else {
                builder.uniform(rng)
            }
            .map_err(|e| ConfigError::Protocol(format!("[kanerva]: {e}")))?;
            coders.push(coder);
        }
        let saved = SavedKanerva {
            config: KanervaConfigSaved {
                groups: config.groups.clone(),
                place: config.place,
                adapt_every: config.adapt_every,
                adapt_fraction: config.adapt_fraction,
                adapt_rare: config.adapt_rare,
            },
            coders,
        };
        KanervaFeatures::from_saved(saved).map_err(ConfigError::Protocol)
    }

    /// The coder of a weights file, checked.
    ///
    /// # Errors
    /// Groups and coders that do not fit each other.
    pub fn from_saved(saved: SavedKanerva) -> Result<Self, String> {
        let groups = &saved.config.groups;
        if let Some(r) = saved.config.place {
            if !(r.is_finite() && r > 0.0 && r <= 1.0) {
                return Err(format!("a placement distance of {r}"));
            }
        }
        if !(saved.config.adapt_fraction.is_finite()
            && (0.0..=1.0).contains(&saved.config.adapt_fraction))
        {
            return Err(format!(
                "an adaptation fraction of {}",
                saved.config.adapt_fraction
            ));
        }
        if groups.is_empty() || groups.len() != saved.coders.len() {
            return Err(format!(
                "{} groups of variables for {} Kanerva coders",
                groups.len(),
                saved.coders.len()
            ));
        }
        let mut offsets = Vec::with_capacity(groups.len());
        let mut next: u64 = 0;
        let mut max_active = 0;
        for (g, c) in groups.iter().zip(&saved.coders) {
            if g.len() != c.dimensions().len() {
                return Err(format!(
                    "a Kanerva coder of {} dimensions for {} variables",
                    c.dimensions().len(),
                    g.len()
                ));
            }
            offsets.push(u32::try_from(next).map_err(|_| "too many prototypes".to_owned())?);
            next += c.num_prototypes() as u64;
            max_active += match c.activation() {
                Activation::Nearest { k } | Activation::NearestWithin { k, .. } => k as usize,
                Activation::Radius { .. } => c.num_prototypes(),
            };
        }
        u32::try_from(next).map_err(|_| "too many prototypes".to_owned())?;
        let reads_extras = groups.iter().flatten().any(|v| v.is_extra());
        let width = groups.iter().map(Vec::len).max().unwrap_or(0);
        Ok(KanervaFeatures {
            saved,
            offsets,
            reads_extras,
            max_active,
            buf: EncodeBuffer::new(),
            state: Vec::with_capacity(width),
        })
    }

    /// One coder's state vector of `obs` into `state`.
    fn fill(state: &mut Vec<f64>, group: &[StateVar], obs: &Observation) {
        state.clear();
        state.extend(group.iter().map(|&v| value(obs, v)));
    }

    fn encode_with(
        &self,
        obs: &Observation,
        out: &mut Vec<u32>,
        buf: &mut EncodeBuffer,
        state: &mut Vec<f64>,
    ) -> Result<(), LearnError> {
        out.clear();
        for ((g, c), &off) in self
            .saved
            .config
            .groups
            .iter()
            .zip(&self.saved.coders)
            .zip(&self.offsets)
        {
            KanervaFeatures::fill(state, g, obs);
            let active = c.encode(state, buf).map_err(|e| kanerva_error(&e, g))?;
            out.extend(active.iter().map(|&i| off + i));
        }
        Ok(())
    }
}

fn kanerva_error(e: &kanerva::KanervaError, group: &[StateVar]) -> LearnError {
    if let kanerva::KanervaError::NonFinite { index } = e {
        if let Some(v) = group.get(*index) {
            if v.is_extra() {
                return LearnError::NoExtras;
            }
            return LearnError::Coder(format!("`{}` is not finite", v.name()));
        }
    }
    LearnError::Coder(e.to_string())
}

impl FeatureCoder for KanervaFeatures {
    fn clone_box(&self) -> Box<dyn FeatureCoder> {
        Box::new(self.clone())
    }

    fn max_active(&self) -> usize {
        self.max_active
    }

    fn feature_bound(&self) -> u32 {
        self.saved
            .coders
            .iter()
            .map(|c| c.num_prototypes() as u32)
            .sum()
    }

    fn features_used(&self) -> u32 {
        self.saved
            .coders
            .iter()
            .map(|c| c.num_placed() as u32)
            .sum()
    }

    fn reads_extras(&self) -> bool {
        self.reads_extras
    }

    fn encode(&mut self, obs: &Observation, out: &mut Vec<u32>) -> Result<(), LearnError> {
        let adaptive = self.saved.config.adapt_every > 0;
        let place = self.saved.config.place;
        let mut buf = std::mem::take(&mut self.buf);
        let mut state = std::mem::take(&mut self.state);
        let r = if adaptive || place.is_some() {
            out.clear();
            let mut r = Ok(());
            for ((g, c), &off) in self
                .saved
                .config
                .groups
                .iter()
                .zip(&mut self.saved.coders)
                .zip(&self.offsets)
            {
                KanervaFeatures::fill(&mut state, g, obs);
                let active = match place {
                    Some(r) => c.visit_placing(&state, &mut buf, r),
                    None => c.visit(&state, &mut buf),
                };
                match active {
                    Ok(active) => out.extend(active.iter().map(|&i| off + i)),
                    Err(e) => {
                        r = Err(kanerva_error(&e, g));
                        break;
                    }
                }
            }
            r
        } else {
            self.encode_with(obs, out, &mut buf, &mut state)
        };
        self.buf = buf;
        self.state = state;
        r
    }

    fn lookup(&self, obs: &Observation, out: &mut Vec<u32>) -> Result<(), LearnError> {
        let mut buf = EncodeBuffer::new();
        let mut state = Vec::new();
        self.encode_with(obs, out, &mut buf, &mut state)
    }

    fn reader(&self) -> Box<dyn CoderReader + '_> {
        Box::new(KanervaReader {
            coder: self,
            buf: EncodeBuffer::new(),
            state: Vec::new(),
        })
    }

    fn adaptive(&self) -> bool {
        self.saved.config.adapt_every > 0
    }

    fn end_episode(&mut self, episode: u64, rng: &mut dyn RngCore) -> Result<Vec<u32>, LearnError> {
        let every = self.saved.config.adapt_every;
        if every == 0 || !(episode + 1).is_multiple_of(every) {
            return Ok(Vec::new());
        }
        let config = AdaptConfig {
            max_fraction: self.saved.config.adapt_fraction,
            rare_visits: self.saved.config.adapt_rare,
            ..AdaptConfig::default()
        };
        let release = ReleaseConfig {
            max_fraction: self.saved.config.adapt_fraction,
            rare_visits: self.saved.config.adapt_rare,
        };
        let mut moved = Vec::new();
        for (c, &off) in self.saved.coders.iter_mut().zip(&self.offsets) {
            let report = if self.saved.config.place.is_some() {
                c.release(&release)
            } else {
                c.adapt(&config, rng)
            }
            .map_err(|e| LearnError::Coder(e.to_string()))?;
            moved.extend(report.moved.iter().map(|&i| off + i));
        }
        Ok(moved)
    }

    fn saved(&self) -> SavedCoderRef<'_> {
        SavedCoder::Kanerva(&self.saved)
    }
}

struct KanervaReader<'a> {
    coder: &'a KanervaFeatures,
    buf: EncodeBuffer,
    state: Vec<f64>,
}

impl CoderReader for KanervaReader<'_> {
    fn lookup(&mut self, obs: &Observation, out: &mut Vec<u32>) -> Result<(), LearnError> {
        self.coder
            .encode_with(obs, out, &mut self.buf, &mut self.state)
    }
}

#[cfg(test)]
mod tests {
    use crate::{CoderKind, Policy, TrainConfig, Trainer};

    fn placing_config() -> TrainConfig {
        TrainConfig {
            episodes: 40,
            coder: CoderKind::Kanerva,
            kanerva: super::KanervaConfig {
                prototypes: 500,
                nearest: Some(8),
                radius: Some(0.1),
                place: Some(0.05),
                adapt_every: 20,
                adapt_fraction: 0.2,
                adapt_rare: 1,
                ..Default::default()
            },
            ..TrainConfig::default()
        }
    }

    /// Placement on demand with the k nearest within a radius: prototypes appear as states come,
    /// never beyond the memory given; the run is deterministic and saves and loads.
    #[test]
    fn placement_on_demand_trains_within_its_memory_saves_and_repeats() {
        let mut t = Trainer::new(placing_config()).unwrap();
        assert_eq!(t.tiles(), 0, "nothing placed before training");
        for r in t.episodes() {
            r.unwrap();
        }
        let placed = t.tiles();
        assert!(placed > 0 && placed <= 500, "{placed} placed");
        let policy = t.policy();
        assert_eq!(policy.active_tiles(), 8);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("weights.bin");
        policy.save(&p).unwrap();
        let back = Policy::load(&p).unwrap();
        let p2 = dir.path().join("again.bin");
        back.save(&p2).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), std::fs::read(&p2).unwrap());
        assert_eq!(back.tiles(), placed);
        let mut again = Trainer::new(placing_config()).unwrap();
        for r in again.episodes() {
            r.unwrap();
        }
        assert_eq!(again.weights(), t.weights());
        assert_eq!(again.tiles(), placed);
    }

    /// `norm` reaches the coders: the same run under L2 places and activates other prototypes
    /// than under L∞ (the default, which a config file need not name and a saved one does not
    /// write), and a norm the adapter does not know is an error that lists the ones it knows.
    #[test]
    fn the_norm_key_chooses_the_coders_distance() {
        let parse = |extra: &str| {
            TrainConfig::from_toml(&format!(
                "coder = \"kanerva\"\nepisodes = 40\n[kanerva]\nprototypes = 500\nnearest = 8\nplace = 0.05\n{extra}"
            ))
        };
        let linf = parse("").unwrap();
        assert_eq!(linf.kanerva.norm, kanerva::Norm::LInf);
        assert_eq!(parse("norm = \"linf\"\n").unwrap(), linf);
        assert!(!linf.to_toml().contains("norm"));
        let l2 = parse("norm = \"l2\"\n").unwrap();
        assert_eq!(l2.kanerva.norm, kanerva::Norm::L2);
        assert!(l2.to_toml().contains("norm = \"l2\""));
        let run = |cfg: TrainConfig| {
            let mut t = Trainer::new(cfg).unwrap();
            for r in t.episodes() {
                r.unwrap();
            }
            (t.tiles(), t.weights().to_vec())
        };
        let (a, b) = (run(linf), run(l2));
        // A point's L2 distance is at least its L∞ one, so L2 leaves more states uncovered.
        assert!(b.0 > a.0, "placed: L∞ {} L2 {}", a.0, b.0);
        assert_ne!(a.1, b.1);
        let e = parse("norm = \"cosine\"\n").unwrap_err().to_string();
        assert!(
            e.contains("`cosine`, expected one of `linf`, `l1`, `l2`"),
            "{e}"
        );
    }

    #[test]
    fn bad_placement_and_radius_settings_are_errors_naming_their_key() {
        for (text, key) in [
            ("place = 0.0", "place"),
            ("place = 1.5", "place"),
            ("radius = -0.1", "radius"),
            ("nearest = 0\nradius = 0.1", "nearest"),
        ] {
            let toml = format!("coder = \"kanerva\"\n[kanerva]\nprototypes = 100\n{text}\n");
            let e = TrainConfig::from_toml(&toml)
                .and_then(|c| c.validate().map(|()| c))
                .unwrap_err()
                .to_string();
            assert!(e.contains(key), "{text}: {e}");
        }
    }
}
