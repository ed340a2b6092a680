//! What defines a training run: [`TrainConfig`], also the schema of a run's `config.toml`.

use std::fmt;
use std::str::FromStr;

use dribble_task::features::{FeatureConfig, FeatureLayout, Features};
use dribble_task::{DribbleAction, DribbleConfig};
use sarsa::SarsaConfig;
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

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
            offsets: Offsets::Uniform,
            tilings: 32,
            wrap_angles: true,
            checkpoint_every: 5_000,
            epsilon_decay: None,
            alpha_decay: None,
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
        self.task.validate()?;
        Features::new(&self.feature_config())?;
        Ok(())
    }

    /// The learner's configuration.
    #[must_use]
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
            // Field sizes: the distance tiles scale with the field (3 m on the study's).
            distance_width_m: FeatureConfig::default().distance_width_m * self.task.field_scale(),
            ..FeatureConfig::default()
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
