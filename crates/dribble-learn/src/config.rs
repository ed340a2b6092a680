//! What defines a training run: [`TrainConfig`], also the schema of a run's `config.toml`.

use std::fmt;
use std::str::FromStr;

use dribble_task::features::{ExtraFeatures, FeatureConfig, FeatureLayout};
use dribble_task::DribbleConfig;
use sarsa::{Rule, SarsaConfig};
use serde::{Deserialize, Serialize};

use crate::coder::{CoderConfig, CoderKind};
use crate::error::ConfigError;
use crate::kanerva_coder::KanervaConfig;

/// The two tile-coding variants of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Variant {
    /// The 5-D CMAC: one joint group, 32 active tiles.
    #[serde(rename = "5d")]
    D5,
    /// Stone's 1-D CMACs: one group per variable, 160 active tiles.
    #[serde(rename = "1d")]
    D1,
}

impl Variant {
    /// Both variants, the 5-D CMAC first.
    pub const ALL: [Variant; 2] = [Variant::D5, Variant::D1];

    /// `5d` or `1d`.
    #[must_use]
    pub fn code(self) -> &'static str {
        match self {
            Variant::D5 => "5d",
            Variant::D1 => "1d",
        }
    }

    /// A human label: `5-D CMAC` or `1-D CMACs`.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Variant::D5 => "5-D CMAC",
            Variant::D1 => "1-D CMACs",
        }
    }

    /// A human label for the variant under a coder: [`label`](Self::label) for the tile
    /// coder, `5-D Kanerva` or `1-D Kanerva codings` for Kanerva coding.
    #[must_use]
    pub fn label_for(self, coder: CoderKind) -> &'static str {
        match (coder, self) {
            (CoderKind::Tiles, _) => self.label(),
            (CoderKind::Kanerva, Variant::D5) => "5-D Kanerva",
            (CoderKind::Kanerva, Variant::D1) => "1-D Kanerva codings",
        }
    }

    fn layout(self) -> FeatureLayout {
        match self {
            Variant::D5 => FeatureLayout::Joint5D,
            Variant::D1 => FeatureLayout::OneD,
        }
    }
}

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.code())
    }
}

impl FromStr for Variant {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        match s {
            "5d" => Ok(Variant::D5),
            "1d" => Ok(Variant::D1),
            _ => Err(ConfigError::UnknownValue {
                key: "variant",
                value: s.to_owned(),
                expected: "5d or 1d",
            }),
        }
    }
}

/// Tiling offsets across the dimensions of a group (spec C21).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Offsets {
    /// `j/32` of a width in every dimension (the paper's wording).
    #[default]
    Uniform,
    /// The 1, 3, 5, 7 pattern of Sutton's tiles software.
    Odd,
}

impl Offsets {
    /// `uniform` or `odd`.
    #[must_use]
    pub fn code(self) -> &'static str {
        match self {
            Offsets::Uniform => "uniform",
            Offsets::Odd => "odd",
        }
    }
}

impl FromStr for Offsets {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        match s {
            "uniform" => Ok(Offsets::Uniform),
            "odd" => Ok(Offsets::Odd),
            _ => Err(ConfigError::UnknownValue {
                key: "offsets",
                value: s.to_owned(),
                expected: "uniform or odd",
            }),
        }
    }
}

/// A linear decay of a learner setting over the first episodes of a run: from its
/// configured value at episode 0 to `to` at episode `over`, then `to`. In TOML:
/// `epsilon_decay = { to = 0.0, over = 40000 }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Decay {
    /// The final value.
    pub to: f64,
    /// Episodes over which the value moves from the start to `to` (at least 1).
    pub over: u64,
}

impl Decay {
    /// The value at episode `i` of a setting that starts at `from`.
    #[must_use]
    pub fn at(&self, from: f64, i: u64) -> f64 {
        if i >= self.over {
            self.to
        } else {
            from + (self.to - from) * (i as f64 / self.over as f64)
        }
    }
}

/// Intermediate rewards while training (the `[shaping]` table; default: none, the study's
/// learner). The test is always on the true outcome: shaping changes training only.
///
/// * Potential-based shaping in its SMDP form: a step of τ cycles from `s` to `s'` earns
///   `F = γ^τ Φ(s') − Φ(s)` on top of the task's reward, with `Φ = 0` at the end of an
///   episode, so that every start's shaping sums to `−Φ(s₀)` whatever the policy does (Ng,
///   Harada and Russell's policy invariance; a truncated episode ends on `γ^T Φ(s_T) − Φ(s₀)`
///   and its bootstrap carries on from `s_T`). The potential is a weighted sum of terms of
///   the observation, each in [−1, 1]:
///
///   `Φ(s) = offset + progress · (1 − d/L) + ball_adversary · min(b, L/2)/(L/2)
///   + adversary_behind · (−cos θ) + holding · min(h, 50)/50`
///
///   with `d` the dribbler's distance to the right line, `b` the ball–adversary distance,
///   `h` the cycles of consecutive HoldBall decisions before the decision point,
///   `L` the field's side and `θ` the global direction from the dribbler to the adversary
///   (0° = toward the right line; `−cos θ` is +1 with the adversary straight behind the
///   dribbler, −1 straight ahead of it). A potential-based shaping is the same as starting
///   the learner's values at Φ (Wiewiora 2003): a good Φ approximates the value
///   `2 · P(win | s) − 1` of the task's ±1 outcome.
/// * `per_metre`: a plain bonus of `per_metre` for every metre the dribbler gains toward the
///   right line in a step, kept at the end of the episode (not potential-based: a policy can
///   earn it without winning).
///
/// ```toml
/// [shaping]
/// offset = 0.0             # a constant potential (0 at the end: −offset on the last step)
/// progress = 0.5           # weight of the progress potential
/// ball_adversary = 0.2     # weight of the ball–adversary distance potential
/// adversary_behind = 0.5   # weight of −cos of the direction dribbler → adversary
/// holding = 0.0            # weight of the holds' streak (a stand-off)
/// per_metre = 0.0          # the plain bonus per metre gained
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Shaping {
    /// A constant potential (0 at the end of an episode). Default 0.
    pub offset: f64,
    /// Weight of the progress potential. Default 0.
    pub progress: f64,
    /// Weight of the ball–adversary distance potential. Default 0.
    pub ball_adversary: f64,
    /// Weight of the adversary-behind potential, `−cos` of the global direction from the
    /// dribbler to the adversary. Default 0.
    pub adversary_behind: f64,
    /// Weight of the holding potential, `min(h, 50)/50` with `h` the cycles of consecutive
    /// HoldBall decisions before the decision point (a stand-off). Default 0.
    pub holding: f64,
    /// The plain (non-potential) bonus per metre gained toward the right line. Default 0.
    pub per_metre: f64,
}

impl Shaping {
    /// True when nothing is shaped (the study's learner).
    #[must_use]
    pub fn is_none(&self) -> bool {
        *self == Shaping::default()
    }

    fn validate(&self) -> Result<(), ConfigError> {
        for (key, v) in [
            ("offset", self.offset),
            ("progress", self.progress),
            ("ball_adversary", self.ball_adversary),
            ("adversary_behind", self.adversary_behind),
            ("holding", self.holding),
            ("per_metre", self.per_metre),
        ] {
            if !(v.is_finite() && (-10.0..=10.0).contains(&v)) {
                return Err(ConfigError::Protocol(format!(
                    "[shaping] {key} = {v} must be finite and in [-10, 10]"
                )));
            }
        }
        Ok(())
    }
}

/// Everything that defines a training run; also the schema of the TOML configuration file
/// (every key optional, unknown keys refused).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// `5d` or `1d`.
    pub variant: Variant,
    /// Training episodes.
    pub episodes: u64,
    /// The run seed (at most 2^63 - 1, the largest a TOML integer holds).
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
    pub offsets: Offsets,
    /// Tilings per group.
    pub tilings: u32,
    /// Wrap the three angles with period 360° (spec C22; `false` = keepaway's unwrapped tiles).
    pub wrap_angles: bool,
    /// Checkpoint every this many episodes (rounded up to a multiple of the stamina
    /// restore period); 0 = only at the end.
    pub checkpoint_every: u64,
    /// A decay of ε over the first episodes (default: ε is constant, the study's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub epsilon_decay: Option<Decay>,
    /// A decay of α over the first episodes (default: α is constant, the study's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_decay: Option<Decay>,
    // Beyond the study. Every key is optional and its default is the study's; a
    // default is not written to a run's config.toml, so the study's files stay as they were.
    /// The learning rule: `sarsa` (default), `q_learning`, `expected_sarsa` or
    /// `true_online_sarsa` (Sarsa's target with dutch traces; see `sarsa::Rule`).
    #[serde(skip_serializing_if = "is_sarsa")]
    pub rule: Rule,
    /// Optimistic initialisation: the value Q(s, a) of a state–action no update has reached
    /// yet, spread over the active tiles (each new weight is `initial_q / active tiles`).
    /// Default 0 (the study's). Finite, in [-10, 10].
    #[serde(skip_serializing_if = "is_zero")]
    pub initial_q: f64,
    /// Tiles hashed into a UNH table of this many slots (Miller–Glanz hashing with full keys
    /// stored: a collision is probed past, never shared) instead of the dense table that
    /// grows with every new tile; the weights then take `slots × actions × 8` bytes at once.
    /// Default: the dense table. Between 1,024 and 4,194,304.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hash_slots: Option<u32>,
    /// Extras of the state tiled beyond the variant's layout (`[features]`, see
    /// `dribble_task::features::ExtraFeatures`). Default: none.
    #[serde(skip_serializing_if = "ExtraFeatures::is_empty")]
    pub features: ExtraFeatures,
    /// Tile width of the three angles, degrees (must divide 360). Default 20 (the study's).
    #[serde(skip_serializing_if = "is_20")]
    pub angle_width_deg: f64,
    /// Tile width of the ball–adversary distance, m. Default 3 (the study's).
    #[serde(skip_serializing_if = "is_3")]
    pub distance_width_m: f64,
    /// The approximator: `tiles` (the default, the study's CMACs: `variant`, `tilings`,
    /// `offsets`, `[features]`, the widths and `hash_slots` set them) or `kanerva` (Kanerva
    /// coding over the variant's groups of variables, `[kanerva]`).
    #[serde(skip_serializing_if = "is_tiles")]
    pub coder: CoderKind,
    /// Kanerva coding's settings (with `coder = "kanerva"`).
    #[serde(skip_serializing_if = "is_default_kanerva")]
    pub kanerva: KanervaConfig,
    /// Intermediate rewards while training (default: none).
    #[serde(skip_serializing_if = "Shaping::is_none")]
    pub shaping: Shaping,
    /// The task (every C-table choice); defaults are the spec's.
    pub task: DribbleConfig,
}

fn is_sarsa(r: &Rule) -> bool {
    *r == Rule::Sarsa
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn is_20(x: &f64) -> bool {
    *x == 20.0
}

fn is_3(x: &f64) -> bool {
    *x == 3.0
}

fn is_tiles(c: &CoderKind) -> bool {
    *c == CoderKind::Tiles
}

fn is_default_kanerva(k: &KanervaConfig) -> bool {
    *k == KanervaConfig::default()
}

/// Bounds of [`TrainConfig::hash_slots`].
pub const HASH_SLOTS: std::ops::RangeInclusive<u32> = 1024..=(1 << 22);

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
            offsets: Offsets::Uniform,
            tilings: 32,
            wrap_angles: true,
            checkpoint_every: 5_000,
            epsilon_decay: None,
            alpha_decay: None,
            rule: Rule::Sarsa,
            initial_q: 0.0,
            hash_slots: None,
            features: ExtraFeatures::default(),
            angle_width_deg: 20.0,
            distance_width_m: 3.0,
            coder: CoderKind::Tiles,
            kanerva: KanervaConfig::default(),
            shaping: Shaping::default(),
            task: DribbleConfig::default(),
        }
    }
}

impl TrainConfig {
    /// Reads a configuration from TOML text (every key optional).
    ///
    /// # Errors
    /// [`ConfigError::Toml`] for a syntax error, an unknown key or a value of the wrong type.
    pub fn from_toml(text: &str) -> Result<TrainConfig, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Toml(toml_error(text, &e)))
    }

    /// The configuration as TOML text (what a run's `config.toml` holds).
    #[must_use]
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a training configuration always serialises to TOML")
    }

    /// Checks every value, naming the first bad one.
    ///
    /// # Errors
    /// The first problem found.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.episodes == 0 {
            return Err(ConfigError::ZeroEpisodes);
        }
        if i64::try_from(self.seed).is_err() {
            return Err(ConfigError::SeedTooLarge(self.seed));
        }
        self.sarsa_config().validate()?;
        for (key, d) in [
            ("epsilon_decay", self.epsilon_decay),
            ("alpha_decay", self.alpha_decay),
        ] {
            if let Some(d) = d {
                if !(0.0..=1.0).contains(&d.to) || d.over == 0 {
                    return Err(ConfigError::Protocol(format!(
                        "{key}: `to` = {} must be in [0, 1] and `over` = {} at least 1",
                        d.to, d.over
                    )));
                }
            }
        }
        if !(self.initial_q.is_finite() && (-10.0..=10.0).contains(&self.initial_q)) {
            return Err(ConfigError::Protocol(format!(
                "initial_q = {} must be finite and in [-10, 10]",
                self.initial_q
            )));
        }
        if let Some(n) = self.hash_slots {
            if !HASH_SLOTS.contains(&n) {
                return Err(ConfigError::Protocol(format!(
                    "hash_slots = {n} must be in [{}, {}]",
                    HASH_SLOTS.start(),
                    HASH_SLOTS.end()
                )));
            }
        }
        self.task.validate()?;
        self.shaping.validate()?;
        let active = self.coder_config().max_active()?;
        match self.coder {
            CoderKind::Tiles => {
                if self.kanerva != KanervaConfig::default() {
                    return Err(ConfigError::Protocol(
                        "a [kanerva] table is given but coder = \"tiles\": set coder = \"kanerva\" \
                         to use it"
                            .into(),
                    ));
                }
            }
            CoderKind::Kanerva => {
                if self.hash_slots.is_some() {
                    return Err(ConfigError::Protocol(
                        "hash_slots is a tile table's setting; Kanerva coding has a fixed number \
                         of prototypes ([kanerva] prototypes)"
                            .into(),
                    ));
                }
            }
        }
        if let Some(n) = self.hash_slots {
            if (n as usize) < 4 * active {
                return Err(ConfigError::Protocol(format!(
                    "hash_slots = {n} is less than 4 × the {active} active tiles of a state"
                )));
            }
        }
        Ok(())
    }

    /// The learner's configuration.
    #[must_use]
    pub fn sarsa_config(&self) -> SarsaConfig {
        let base = SarsaConfig::new(self.task.actions.len() as u32);
        let active = self.coder_config().max_active().map_or(1, |n| n.max(1));
        SarsaConfig {
            alpha: self.alpha,
            epsilon: self.epsilon,
            gamma: self.gamma,
            lambda: self.lambda,
            rule: self.rule,
            initial_weight: if self.initial_q == 0.0 {
                0.0
            } else {
                self.initial_q / active as f64
            },
            max_features: match self.coder {
                CoderKind::Tiles => self
                    .hash_slots
                    .map_or(base.max_features, |n| n.max(base.max_features)),
                CoderKind::Kanerva => self.kanerva_config().total_prototypes().max(1),
            },
            ..base
        }
    }

    /// The approximator and its settings.
    #[must_use]
    pub fn coder_config(&self) -> CoderConfig {
        match self.coder {
            CoderKind::Tiles => CoderConfig::Tiles {
                features: self.feature_config(),
                hash_slots: self.hash_slots,
            },
            CoderKind::Kanerva => CoderConfig::Kanerva(self.kanerva_config()),
        }
    }

    /// Kanerva coding's settings with the variant's groups of variables and the field.
    fn kanerva_config(&self) -> KanervaConfig {
        KanervaConfig {
            groups: KanervaConfig::layout_groups(self.variant == Variant::D5, &self.features),
            field_side_m: self.task.field_side_m,
            ..self.kanerva.clone()
        }
    }

    /// The tile coding.
    #[must_use]
    pub fn feature_config(&self) -> FeatureConfig {
        FeatureConfig {
            layout: self.variant.layout(),
            tilings: self.tilings,
            wrap_angles: self.wrap_angles,
            offsets: match self.offsets {
                Offsets::Uniform => dribble_task::features::Offsets::Uniform,
                Offsets::Odd => dribble_task::features::Offsets::OddIntegers,
            },
            extras: self.features.clone(),
            angle_width_deg: self.angle_width_deg,
            // Field sizes: the distance tiles scale with the field (3 m on the study's).
            distance_width_m: self.distance_width_m * self.task.field_scale(),
        }
    }

    /// ε for training episode `i` (its decay applied).
    #[must_use]
    pub fn epsilon_at(&self, i: u64) -> f64 {
        self.epsilon_decay
            .map_or(self.epsilon, |d| d.at(self.epsilon, i))
    }

    /// α for training episode `i` (its decay applied).
    #[must_use]
    pub fn alpha_at(&self, i: u64) -> f64 {
        self.alpha_decay.map_or(self.alpha, |d| d.at(self.alpha, i))
    }

    /// The stamina restore period of the task (at least 1).
    #[must_use]
    pub fn restore_period(&self) -> u64 {
        u64::from(self.task.stamina_restore_period.max(1))
    }

    /// The effective checkpoint period: `checkpoint_every` rounded up to a multiple of the
    /// stamina restore period (0: only at the end).
    #[must_use]
    pub fn checkpoint_period(&self) -> u64 {
        let p = self.restore_period();
        if self.checkpoint_every == 0 {
            0
        } else {
            self.checkpoint_every.div_ceil(p) * p
        }
    }
}

/// A TOML error on one line: `line L, column C: message`.
#[must_use]
pub fn toml_error(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}: {message}")
        }
        None => message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_name_the_coder() {
        assert_eq!(Variant::D5.label_for(CoderKind::Tiles), "5-D CMAC");
        assert_eq!(Variant::D1.label_for(CoderKind::Tiles), "1-D CMACs");
        assert_eq!(Variant::D5.label_for(CoderKind::Kanerva), "5-D Kanerva");
        assert_eq!(
            Variant::D1.label_for(CoderKind::Kanerva),
            "1-D Kanerva codings"
        );
    }

    #[test]
    fn toml_round_trips_and_refuses_unknown_keys() {
        let c = TrainConfig {
            variant: Variant::D1,
            episodes: 20,
            seed: 9,
            ..TrainConfig::default()
        };
        assert_eq!(TrainConfig::from_toml(&c.to_toml()).unwrap(), c);
        let e = TrainConfig::from_toml("episodes = 3\nalpah = 0.1").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("line 2, column 1: unknown field `alpah`"),
            "{e}"
        );
        assert_eq!(e.to_string().lines().count(), 1);
        let partial = TrainConfig::from_toml("variant = \"1d\"\nepisodes = 10").unwrap();
        assert_eq!(partial.variant, Variant::D1);
        assert_eq!(partial.alpha, 0.125);
        assert!(TrainConfig::from_toml("[task]\nmax_cycles = \"x\"").is_err());
    }

    #[test]
    fn bad_values_are_named() {
        let bad = |c: TrainConfig| c.validate().unwrap_err().to_string();
        assert!(bad(TrainConfig {
            alpha: -1.0,
            ..TrainConfig::default()
        })
        .contains("alpha"));
        assert_eq!(
            bad(TrainConfig {
                episodes: 0,
                ..TrainConfig::default()
            }),
            "episodes must be at least 1"
        );
        assert!(bad(TrainConfig {
            seed: u64::MAX,
            ..TrainConfig::default()
        })
        .contains("2^63"));
        let mut t = TrainConfig::default();
        t.task.max_cycles = 0;
        assert!(bad(t).contains("max_cycles"));
        assert!(bad(TrainConfig {
            tilings: 0,
            ..TrainConfig::default()
        })
        .starts_with("features: "));
    }

    #[test]
    fn decays_are_linear_then_constant_and_optional_in_toml() {
        let c = TrainConfig::from_toml("epsilon = 0.2\nepsilon_decay = { to = 0.0, over = 100 }")
            .unwrap();
        assert_eq!(c.epsilon_at(0), 0.2);
        assert!((c.epsilon_at(50) - 0.1).abs() < 1e-15);
        assert_eq!(c.epsilon_at(100), 0.0);
        assert_eq!(c.epsilon_at(10_000), 0.0);
        assert_eq!(c.alpha_at(7), 0.125);
        let d = TrainConfig::default().to_toml();
        assert!(!d.contains("epsilon_decay") && !d.contains("alpha_decay"));
        assert!(c.to_toml().contains("epsilon_decay"));
        assert_eq!(TrainConfig::from_toml(&c.to_toml()).unwrap(), c);
        let bad = TrainConfig::from_toml("alpha_decay = { to = 2.0, over = 10 }").unwrap();
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("alpha_decay"));
        assert!(TrainConfig::from_toml("alpha_decay = { to = 0.1, ovr = 10 }").is_err());
    }

    #[test]
    fn options_beyond_the_study_are_checked_with_clear_errors() {
        let bad = |text: &str| {
            TrainConfig::from_toml(text)
                .and_then(|c| c.validate())
                .unwrap_err()
                .to_string()
        };
        let cases = [
            (
                "initial_q = 11.0",
                "initial_q = 11 must be finite and in [-10, 10]",
            ),
            (
                "hash_slots = 100",
                "hash_slots = 100 must be in [1024, 4194304]",
            ),
            (
                "hash_slots = 1024\ntilings = 64\nvariant = \"1d\"",
                "hash_slots = 1024 is less than 4 × the 320 active tiles of a state",
            ),
            (
                "[features]\njoint = [\"ang_dribbler\"]",
                "features: `joint` lists `ang_dribbler`, one of the study's five",
            ),
            (
                "[features]\njoint = [\"stamina\", \"stamina\"]",
                "features: `joint` lists `stamina` twice",
            ),
            (
                "[features]\ngroups = [[]]",
                "features: group 1 of `groups` is empty",
            ),
            (
                "[features]\ngroups = [[\"pos_y\", \"cycles\", \"pos_y\"]]",
                "features: group 1 of `groups` lists `pos_y` twice",
            ),
            (
                "[features]\nwidths = { stamina = 500.0 }",
                "features: `widths` sets `stamina`, which no group uses",
            ),
            (
                "[features]\njoint = [\"stamina\"]\nwidths = { stamina = -1.0 }",
                "features: `widths.stamina` = -1 must be positive and finite",
            ),
            (
                "[features]\ngroups = [[\"cycles\"]]\nwidths = { pos_y = 1.0 }",
                "features: `widths` sets `pos_y`, one of the study's five",
            ),
            ("angle_width_deg = 7.0", "does not divide 360"),
        ];
        for (text, want) in cases {
            let got = bad(text);
            assert!(got.contains(want), "{text}: {got}");
        }
        // Unknown names and keys are refused when read, naming them.
        for (text, want) in [
            ("rule = \"q\"", "unknown variant `q`"),
            ("[features]\njoint = [\"speed\"]", "unknown variant `speed`"),
            ("[features]\nlayout = 1", "unknown field `layout`"),
            ("[task]\nactions = \"all\"", "unknown variant `all`"),
        ] {
            let got = TrainConfig::from_toml(text).unwrap_err().to_string();
            assert!(got.contains(want), "{text}: {got}");
        }
    }

    #[test]
    fn the_learner_gets_the_rule_the_actions_and_the_initial_weight() {
        let c = TrainConfig::from_toml(
            "rule = \"q_learning\"\ninitial_q = 0.64\nhash_slots = 8388608\n[task]\nactions = \"wide\"",
        )
        .unwrap();
        let s = c.sarsa_config();
        assert_eq!(s.rule, Rule::QLearning);
        assert_eq!(s.num_actions, 9);
        assert_eq!(s.initial_weight, 0.64 / 32.0);
        assert_eq!(s.max_features, 8_388_608);
        assert!(c.validate().unwrap_err().to_string().contains("hash_slots"));
        let d = TrainConfig::default().sarsa_config();
        assert_eq!(
            (d.rule, d.initial_weight, d.num_actions),
            (Rule::Sarsa, 0.0, 5)
        );
        assert_eq!(d, SarsaConfig::new(5));
        let t = TrainConfig::from_toml("rule = \"true_online_sarsa\"\nlambda = 0.5").unwrap();
        assert_eq!(t.sarsa_config().rule, Rule::TrueOnlineSarsa);
        assert!(t.to_toml().contains("rule = \"true_online_sarsa\""));
        assert_eq!(TrainConfig::from_toml(&t.to_toml()).unwrap(), t);
    }

    #[test]
    fn checkpoint_period_is_a_multiple_of_the_restore_period() {
        let c = TrainConfig {
            checkpoint_every: 7,
            ..TrainConfig::default()
        };
        assert_eq!(c.checkpoint_period(), 10);
        assert_eq!(
            TrainConfig {
                checkpoint_every: 0,
                ..c
            }
            .checkpoint_period(),
            0
        );
    }

    #[test]
    fn names_parse() {
        assert_eq!("5d".parse::<Variant>().unwrap(), Variant::D5);
        assert_eq!("odd".parse::<Offsets>().unwrap(), Offsets::Odd);
        assert!("3d"
            .parse::<Variant>()
            .unwrap_err()
            .to_string()
            .contains("5d or 1d"));
        assert_eq!(Variant::D1.to_string(), "1d");
    }
}
