//! The task's configuration: every choice of the spec's C-table (section 8) with its
//! default, and the alternatives that were cheap to offer.

use serde::{Deserialize, Serialize};
use soccer_sim::{ParamError, ServerParams};
use thiserror::Error;

/// How the cycle limit ends an episode (C10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum TimeoutMode {
    /// Terminal, reward -1, outcome [`crate::Outcome::Timeout`] (default).
    #[default]
    Loss,
    /// Truncation: reward 0, `truncated = true`, the learner bootstraps.
    Truncate,
}

/// The possession test "has the ball" used by the coach (C6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum PossessionTest {
    /// Centre distance `<= K` (default).
    #[default]
    AtMostK,
    /// Centre distance `< K`.
    StrictlyBelowK,
}

/// When the adversary's hold counter goes back to 0 (C7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum HoldCounterReset {
    /// In every cycle in which the adversary does not have the ball (default).
    #[default]
    WhenAdversaryLacksBall,
    /// Keepaway style: only in cycles in which the dribbler alone has the ball.
    WhenDribblerAloneHasBall,
}

/// What "over the line" means for the left, top and bottom lines (C8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum OutTest {
    /// The ball centre is beyond the line (default).
    #[default]
    Centre,
    /// The whole ball is beyond the line (centre beyond by `ball_size`).
    WholeBall,
}

/// Who wins the right-line race when both players reach the ball in the same cycle (C9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum RaceTie {
    /// The adversary (default).
    #[default]
    Adversary,
    /// The dribbler.
    Dribbler,
}

/// When a Dribble macro-action hands control back (C13).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum DribbleEnd {
    /// At the first regain after a release (or the cap) (default).
    #[default]
    RegainAfterRelease,
    /// As soon as the kick ahead has been made (next cycle with the ball is a decision;
    /// without the ball the dribbler intercepts until it has it).
    AfterKick,
}

/// HoldBall's turn target (C14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum HoldTurnTarget {
    /// The attacked goal, (52.5, 0) for the dribbler, (-52.5, 0) for the adversary (default).
    #[default]
    AttackedGoal,
    /// The middle of the right line (10, 0) (for the adversary: of the left line).
    LineMiddle,
}

/// HoldBall's "ball already placed" test (C15).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum HoldPlacedTest {
    /// The ball is within 0.3 m of the kick target (default).
    #[default]
    KickTarget,
    /// The reference code's literal test: within 0.3 m of the spot 0.7 m away at angle
    /// `phi` taken as a global angle.
    ReferenceSpot,
}

/// Dribble's kick direction once the body is within 20 deg of the wanted angle (C16).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum DribbleKickDir {
    /// The current body direction (default).
    #[default]
    Body,
    /// Exactly the macro-action's angle.
    Exact,
}

/// The preferred heading `h` of the intercept skill (C17).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum PreferredHeading {
    /// 0 deg for the dribbler, 180 deg for the adversary (default).
    #[default]
    Fixed,
    /// Both players face the ball.
    FaceBall,
}

/// How a skill turns "to an angle" (C26).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum TurnForm {
    /// UvA form: aim at the point 1 m away in that direction, measured from the coasting
    /// position (default).
    #[default]
    Point,
    /// Pure angle form.
    Angle,
}

/// The move-to-point controller's turn test (C24).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum MoveTurnTest {
    /// Turn only if the heading error also exceeds 7 deg (default).
    #[default]
    WithAngle,
    /// The reference's literal behaviour: the two distance tests alone.
    Literal,
}

/// The order of the two players' commands within a cycle (C25).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum CommandOrder {
    /// The dribbler's first, then the adversary's (default).
    #[default]
    DribblerFirst,
    /// A random order drawn from the simulator-noise stream each cycle.
    Random,
}

/// Which angles the observation's features 2 and 3 measure (C20).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum AngleFrame {
    /// Global directions (default).
    #[default]
    Global,
    /// Directions relative to the dribbler's body.
    BodyRelative,
}

/// How the iterative interception scheme chooses among the reachable cycles (C18, spec §4.2
/// step 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum InterceptChoice {
    /// The first reachable cycle; the loop stops there (default).
    #[default]
    FirstReachable,
    /// Keepaway's hysteresis (UvA Trilearn's `WorldModel::predictCommandToInterceptBall`):
    /// the loop runs on to `i_first + 20`, tracks a "safer" chain of reachable cycles and
    /// keeps the previous cycle's interception point unless that chain ends more than 2
    /// cycles after it. Each player remembers its last interception point; the memory
    /// is forgotten when the player has not intercepted for more than 2 cycles and at
    /// every episode start. See the crate README (C18) for the exact rule.
    KeepawayHysteresis,
}

/// What the two agents observe (C2, spec §1.3 step 1, and the server's partial
/// observability of issue 17). Read from the key `observation` (`"exact"`, `"quantised"`,
/// `"server_vision"`); the older key `observation_noise` with the values `"Exact"` and
/// `"ServerQuantisation"` still loads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ObservationMode {
    /// The exact full state, the paper's set-up (default).
    #[default]
    #[serde(alias = "Exact")]
    Exact,
    /// C2: rcssserver 14's player-vision quantisation with full 360° vision every cycle,
    /// deterministic (no random draws): each agent sees the ball and the other player at a
    /// quantised distance (`quantize(exp(quantize(ln(d + 1e-10), q)), 0.1)`, `q` =
    /// [`DribbleConfig::vision_quantize_step`]) and an integer direction relative to its
    /// face, their velocities through the server's quantised `dist_chg` / `dir_chg`, the
    /// other player's body as an integer degree relative to its face, and its own velocity
    /// as `sense_body` reports it (speed to 0.01, direction truncated to a degree); its own
    /// position, body angle and effort stay exact. The dribbler's state features and both
    /// players' skills use these observations, and a player uses its with-the-ball skill
    /// (HoldBall, Dribble) only while it *sees* the ball within K (else it intercepts);
    /// the coach, the decision points and the macro-action bookkeeping use the true
    /// state. See [`crate::vision`].
    #[serde(alias = "ServerQuantisation")]
    Quantised,
    /// The server's senses with fullstate off: each observing agent gets the `see` and
    /// `sense_body` messages rcssserver 14.0.3 would send it (see timing by view mode,
    /// the 90° view cone and the 3 m close range, the quantisation, the random dropping of
    /// far fields from a vision stream seeded by the episode's noise seed), and acts on a
    /// world model built from them ([`crate::worldmodel`]): its own position and face from
    /// the flags and lines, the others predicted with the physics while unseen, with a
    /// confidence that decays, and a neck that turns toward what it has lost. The coach,
    /// the decision points and the macro-action bookkeeping use the true state. On the
    /// embedded simulator and on a live server with fullstate off (the world's
    /// [`soccer_sim::SoccerWorld::sensations`]).
    ServerVision,
}

/// Which agents observe through [`DribbleConfig::observation`] when it is not exact; the
/// others see the exact state. Splits the effect of partial observability between the
/// adversary's perception and the dribbler's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Observers {
    /// Both agents (default).
    #[default]
    Both,
    /// The dribbler only; the adversary sees the exact state.
    Dribbler,
    /// The adversary only; the dribbler sees the exact state.
    Adversary,
}

impl Observers {
    /// Whether the dribbler (`true`) or the adversary (`false`) is one of them.
    #[must_use]
    pub fn includes(self, dribbler: bool) -> bool {
        match self {
            Observers::Both => true,
            Observers::Dribbler => dribbler,
            Observers::Adversary => !dribbler,
        }
    }
}

/// Options of the two players' skills (spec §3, §4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SkillConfig {
    /// C14. Default: the attacked goal.
    pub hold_turn_target: HoldTurnTarget,
    /// C15. Default: the kick target.
    pub hold_placed_test: HoldPlacedTest,
    /// C16. Default: the body direction.
    pub dribble_kick_dir: DribbleKickDir,
    /// C17. Default: fixed headings 0 / 180 deg.
    pub preferred_heading: PreferredHeading,
    /// C26. Default: the UvA point form.
    pub turn_form: TurnForm,
    /// C24. Default: with the 7 deg test.
    pub move_turn_test: MoveTurnTest,
    /// C28, the holder rule. Off (the default, the study's adversary: keepaway's taker):
    /// the adversary's interception forecast is a free-rolling ball, whoever holds it, so a
    /// holding dribbler stalls it (it stands and turns about 3 m away). On: while the
    /// dribbler has the ball, the forecast uses the dribbler's velocity, so a held ball goes
    /// where its holder goes: a stronger adversary against holding, not the study's.
    pub holder_rule: bool,
    /// Largest interception cycle tried by the iterative scheme (§4.2; keepaway's 40).
    pub intercept_max_cycles: u32,
    /// C18: which reachable cycle the interception scheme aims at. Default: the first.
    pub intercept_choice: InterceptChoice,
}

impl Default for SkillConfig {
    fn default() -> Self {
        SkillConfig {
            hold_turn_target: HoldTurnTarget::default(),
            hold_placed_test: HoldPlacedTest::default(),
            dribble_kick_dir: DribbleKickDir::default(),
            preferred_heading: PreferredHeading::default(),
            turn_form: TurnForm::default(),
            move_turn_test: MoveTurnTest::default(),
            holder_rule: false,
            intercept_max_cycles: 40,
            intercept_choice: InterceptChoice::FirstReachable,
        }
    }
}

/// Configuration of a [`crate::DribbleEnv`]. `Default` is the spec's marked choice for every
/// row of its C-table. Unknown keys are refused when it is read (serde).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DribbleConfig {
    /// Simulator parameters. Default: rcssserver 14.0.3 defaults with noise on.
    pub server: ServerParams,
    /// Cycle limit per episode (spec §2.3, condition 4). Default 600 (one simulated minute).
    pub max_cycles: u32,
    /// C10: what the cycle limit does. Default: a loss.
    pub timeout_mode: TimeoutMode,
    /// C5 / C11: both players are restored before every episode whose index (from 0, per
    /// run) is a multiple of this. Default 5; 1 restores before every episode.
    pub stamina_restore_period: u32,
    /// C27: the server's per-cycle stamina regeneration. Default on; off sets
    /// `stamina_inc_max` to 0 so stamina only comes back at the coach's restores.
    pub stamina_regeneration: bool,
    /// C3 alternative: draw the dribbler in x in [-9, -7], y in [-1, 1]. Default off.
    pub dribbler_jitter: bool,
    /// C4: the adversary's minimum start distance from the ball and the dribbler, m.
    /// Default 3.0; the literal alternative is `K + epsilon`.
    pub adversary_min_distance_m: f64,
    /// C4 alternative: the adversary starts facing the ball (default: a uniform angle).
    pub adversary_faces_ball: bool,
    /// C6. Default: `<= K`.
    pub possession_test: PossessionTest,
    /// Cycles of adversary possession that end the episode (spec: 2; keepaway uses 4).
    pub adversary_hold_cycles: u32,
    /// C7. Default: reset whenever the adversary lacks the ball.
    pub hold_counter_reset: HoldCounterReset,
    /// C8. Default: the ball centre.
    pub out_test: OutTest,
    /// C9. Default: the adversary wins ties.
    pub race_tie: RaceTie,
    /// C13. Default: regain after release.
    pub dribble_end: DribbleEnd,
    /// C13 safety cap: kickable cycles a Dribble may run without releasing the ball.
    /// Default 20.
    pub dribble_cap_cycles: u32,
    /// C25. Default: dribbler first.
    pub command_order: CommandOrder,
    /// C20. Default: global directions.
    pub angle_frame: AngleFrame,
    /// C2 and the server's vision: what the agents observe. Default: the exact state.
    /// Key `observation`; the older key `observation_noise` is read too.
    #[serde(alias = "observation_noise")]
    pub observation: ObservationMode,
    /// Which agents observe that way (the others see the exact state). Default: both.
    pub observers: Observers,
    /// The server's `quantize_step` for moving objects used by
    /// [`ObservationMode::Quantised`] (rcssserver default 0.1; its landmark step
    /// `quantize_step_l` is 0.01). Must be finite and in (0, 1]; ignored otherwise
    /// ([`ObservationMode::ServerVision`] runs the server's default vision parameters,
    /// `soccer_sim::vision::VisionParams::default()`, as a live server does).
    pub vision_quantize_step: f64,
    /// Skill options.
    pub skills: SkillConfig,
    /// Keep a per-cycle record of every episode (for rendering). Default off.
    pub record: bool,
    // Beyond the study (issue 16).
    /// The dribbler's macro-actions. Default: the study's five.
    #[serde(skip_serializing_if = "is_study_set")]
    pub actions: crate::action::ActionSet,
}

fn is_study_set(a: &crate::action::ActionSet) -> bool {
    *a == crate::action::ActionSet::Study
}

impl Default for DribbleConfig {
    fn default() -> Self {
        DribbleConfig {
            server: ServerParams::default(),
            max_cycles: 600,
            timeout_mode: TimeoutMode::Loss,
            stamina_restore_period: 5,
            stamina_regeneration: true,
            dribbler_jitter: false,
            adversary_min_distance_m: 3.0,
            adversary_faces_ball: false,
            possession_test: PossessionTest::AtMostK,
            adversary_hold_cycles: 2,
            hold_counter_reset: HoldCounterReset::WhenAdversaryLacksBall,
            out_test: OutTest::Centre,
            race_tie: RaceTie::Adversary,
            dribble_end: DribbleEnd::RegainAfterRelease,
            dribble_cap_cycles: 20,
            command_order: CommandOrder::DribblerFirst,
            angle_frame: AngleFrame::Global,
            observation: ObservationMode::Exact,
            observers: Observers::Both,
            vision_quantize_step: crate::vision::default_quantize_step(),
            skills: SkillConfig::default(),
            record: false,
            actions: crate::action::ActionSet::Study,
        }
    }
}

/// Why a [`DribbleConfig`] was refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The simulator refused the server parameters.
    #[error("server parameters: {0}")]
    Server(#[from] ParamError),
    /// A count that must be at least 1 was 0.
    #[error("`{name}` must be at least 1 (got 0)")]
    Zero {
        /// Field name.
        name: &'static str,
    },
    /// The adversary's minimum start distance is not finite, negative, or too large to
    /// place the adversary on the field.
    #[error("`adversary_min_distance_m` = {0} must be finite and in [0, 8]")]
    MinDistance(f64),
    /// [`ObservationMode::ServerVision`] on a world that gives the players no senses.
    #[error("observation = \"server_vision\" needs the players' senses: {0}")]
    NoSenses(String),
    /// The vision quantisation step is not finite or outside (0, 1].
    #[error("`vision_quantize_step` = {0} must be finite and in (0, 1]")]
    QuantizeStep(f64),
}

impl DribbleConfig {
    /// Checks the configuration (the server parameters included).
    ///
    /// # Errors
    /// The first problem found, as a [`ConfigError`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.server.validate()?;
        for (name, v) in [
            ("max_cycles", self.max_cycles),
            ("stamina_restore_period", self.stamina_restore_period),
            ("adversary_hold_cycles", self.adversary_hold_cycles),
            ("dribble_cap_cycles", self.dribble_cap_cycles),
            (
                "skills.intercept_max_cycles",
                self.skills.intercept_max_cycles,
            ),
        ] {
            if v == 0 {
                return Err(ConfigError::Zero { name });
            }
        }
        let d = self.adversary_min_distance_m;
        if !d.is_finite() || !(0.0..=8.0).contains(&d) {
            return Err(ConfigError::MinDistance(d));
        }
        let q = self.vision_quantize_step;
        if !q.is_finite() || q <= 0.0 || q > 1.0 {
            return Err(ConfigError::QuantizeStep(q));
        }
        Ok(())
    }

    /// How the coach draws start positions (C3, C4).
    #[must_use]
    pub fn placement(&self) -> crate::start::Placement {
        crate::start::Placement {
            dribbler_jitter: self.dribbler_jitter,
            min_distance_m: self.adversary_min_distance_m,
            faces_ball: self.adversary_faces_ball,
        }
    }

    /// The server parameters the world is built with (C27 applied).
    #[must_use]
    pub fn effective_server(&self) -> ServerParams {
        let mut sp = self.server.clone();
        if !self.stamina_regeneration {
            sp.stamina_inc_max = 0.0;
        }
        sp
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_validates_and_bad_values_are_refused() {
        assert!(DribbleConfig::default().validate().is_ok());
        let cases: Vec<(DribbleConfig, ConfigError)> = vec![
            (
                DribbleConfig {
                    max_cycles: 0,
                    ..Default::default()
                },
                ConfigError::Zero { name: "max_cycles" },
            ),
            (
                DribbleConfig {
                    stamina_restore_period: 0,
                    ..Default::default()
                },
                ConfigError::Zero {
                    name: "stamina_restore_period",
                },
            ),
            (
                DribbleConfig {
                    adversary_min_distance_m: f64::NAN,
                    ..Default::default()
                },
                ConfigError::MinDistance(f64::NAN),
            ),
            (
                DribbleConfig {
                    vision_quantize_step: 0.0,
                    ..Default::default()
                },
                ConfigError::QuantizeStep(0.0),
            ),
            (
                DribbleConfig {
                    vision_quantize_step: f64::INFINITY,
                    ..Default::default()
                },
                ConfigError::QuantizeStep(f64::INFINITY),
            ),
        ];
        for (cfg, want) in cases {
            let got = cfg.validate().unwrap_err();
            // NaN != NaN: compare the messages.
            assert_eq!(got.to_string(), want.to_string());
        }
        let mut bad = DribbleConfig::default();
        bad.server.ball_decay = 2.0;
        assert!(matches!(bad.validate(), Err(ConfigError::Server(_))));
    }

    #[test]
    fn config_round_trips_through_json() {
        let cfg = DribbleConfig {
            timeout_mode: TimeoutMode::Truncate,
            ..Default::default()
        };
        let s = serde_json::to_string(&cfg).unwrap();
        let back: DribbleConfig = serde_json::from_str(&s).unwrap();
        assert_eq!(back, cfg);
        let partial: DribbleConfig = serde_json::from_str(r#"{"max_cycles": 100}"#).unwrap();
        assert_eq!(partial.max_cycles, 100);
        assert_eq!(partial.stamina_restore_period, 5);
    }

    #[test]
    fn c2_and_c18_default_off_and_parse_from_partial_configs() {
        let d = DribbleConfig::default();
        assert_eq!(d.observation, ObservationMode::Exact);
        assert_eq!(d.vision_quantize_step, 0.1);
        assert_eq!(d.skills.intercept_choice, InterceptChoice::FirstReachable);
        // Configurations written before the options existed still load, with the defaults.
        let old: DribbleConfig =
            serde_json::from_str(r#"{"skills": {"holder_rule": false}}"#).unwrap();
        assert_eq!(old.skills.intercept_choice, InterceptChoice::FirstReachable);
        assert_eq!(old.observation, ObservationMode::Exact);
        let on: DribbleConfig = serde_json::from_str(
            r#"{"observation_noise": "ServerQuantisation", "vision_quantize_step": 0.01,
                "skills": {"intercept_choice": "KeepawayHysteresis"}}"#,
        )
        .unwrap();
        assert_eq!(on.observation, ObservationMode::Quantised);
        assert_eq!(on.vision_quantize_step, 0.01);
        assert_eq!(
            on.skills.intercept_choice,
            InterceptChoice::KeepawayHysteresis
        );
        assert!(on.validate().is_ok());
        // Unknown variants are refused.
        assert!(serde_json::from_str::<DribbleConfig>(
            r#"{"skills": {"intercept_choice": "Hysteresis"}}"#
        )
        .is_err());
        assert!(
            serde_json::from_str::<DribbleConfig>(r#"{"observation_noise": "Noisy"}"#).is_err()
        );
        // Unknown keys too, at every level, naming the key.
        for bad in [r#"{"max_cycle": 5}"#, r#"{"skills": {"holder": true}}"#] {
            let e = serde_json::from_str::<DribbleConfig>(bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains("unknown field"), "{e}");
        }
    }
}
