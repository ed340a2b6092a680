//! Server parameters (`server.conf`) with the rcssserver 14.0.3 defaults, and the
//! default player type built from them.
//!
//! Field names are the server's own parameter names, so a value printed by a server's
//! `(server_param …)` message or written in its `server.conf` maps onto the field of the
//! same name. Units: metres, cycles (100 ms), degrees for angle parameters, stamina units.

use serde::{Deserialize, Serialize};

use crate::error::ParamError;

/// The physics parameters of rcssserver (`src/serverparam.cpp`), 14.0.3 defaults.
///
/// Only parameters that act on the physics are modelled. Every field documents its unit
/// and its 14.0.3 default; `ServerParams::default()` is the 14.0.3 configuration.
/// Deserialising accepts any subset of fields (missing fields take the defaults).
///
/// ```
/// use soccer_sim::ServerParams;
/// let p = ServerParams::default();
/// assert_eq!(p.dash_angle_step, 45.0);
/// assert!((p.kickable_area() - 1.085).abs() < 1e-12);
/// let quiet = ServerParams::noiseless();
/// assert_eq!((quiet.ball_rand, quiet.player_rand, quiet.kick_rand), (0.0, 0.0, 0.0));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServerParams {
    /// Ball radius, m. Default 0.085.
    pub ball_size: f64,
    /// Ball velocity factor per cycle. Default 0.94.
    pub ball_decay: f64,
    /// Ball motion-noise factor (noise magnitude ≤ factor · speed). Default 0.05.
    pub ball_rand: f64,
    /// Ball speed cap, m/cycle (only applied in a step with an acceleration). Default 3.0.
    pub ball_speed_max: f64,
    /// Ball acceleration cap, m/cycle². Default 2.7.
    pub ball_accel_max: f64,
    /// Ball weight (wind only). Default 0.2.
    pub ball_weight: f64,
    /// Player radius of the default type, m. Default 0.3.
    pub player_size: f64,
    /// Player velocity factor per cycle (default type). Default 0.4.
    pub player_decay: f64,
    /// Player motion- and turn-noise factor. Default 0.1.
    pub player_rand: f64,
    /// Player weight (wind only). Default 60.
    pub player_weight: f64,
    /// Player speed cap of the default type, m/cycle. Default 1.05.
    pub player_speed_max: f64,
    /// Player acceleration cap, m/cycle². Default 1.0.
    pub player_accel_max: f64,
    /// Turn slow-down with speed (default type). Default 5.0.
    pub inertia_moment: f64,
    /// Dash power → acceleration (default type), m/cycle² per power unit. Default 0.006.
    pub dash_power_rate: f64,
    /// Kick power → acceleration (default type), m/cycle² per power unit. Default 0.027.
    pub kick_power_rate: f64,
    /// Kickable margin beyond the two radii, m (default type). Default 0.7.
    pub kickable_margin: f64,
    /// Kick-noise factor (the default type copies it). Default 0.1.
    pub kick_rand: f64,
    /// Kick power upper bound. Default 100.
    pub maxpower: f64,
    /// Kick power lower bound. Default −100.
    pub minpower: f64,
    /// Turn moment and kick direction upper bound, degrees. Default 180.
    pub maxmoment: f64,
    /// Turn moment and kick direction lower bound, degrees. Default −180.
    pub minmoment: f64,
    /// Neck angle upper bound relative to the body, degrees. Default 90.
    pub maxneckang: f64,
    /// Neck angle lower bound relative to the body, degrees. Default −90.
    pub minneckang: f64,
    /// `turn_neck` moment upper bound, degrees. Default 180.
    pub maxneckmoment: f64,
    /// `turn_neck` moment lower bound, degrees. Default −180.
    pub minneckmoment: f64,
    /// Dash power upper bound. Default 100.
    pub max_dash_power: f64,
    /// Dash power lower bound (negative = 14.0.3 back dashes). Default −100.
    pub min_dash_power: f64,
    /// Dash direction upper bound, degrees. Default 180.
    pub max_dash_angle: f64,
    /// Dash direction lower bound, degrees. Default −180.
    pub min_dash_angle: f64,
    /// Dash directions are rounded to multiples of this, degrees (0 = no rounding). Default 45.
    pub dash_angle_step: f64,
    /// Dash efficiency at ±90°. Default 0.4.
    pub side_dash_rate: f64,
    /// Dash efficiency at 180°. Default 0.6.
    pub back_dash_rate: f64,
    /// Stamina ceiling. Default 8000.
    pub stamina_max: f64,
    /// Stamina recovered per cycle at recovery 1 (default type). Default 45.
    pub stamina_inc_max: f64,
    /// A dash may overdraw stamina by this much (default type). Default 50.
    pub extra_stamina: f64,
    /// Total stamina that can still be recovered; negative = unlimited. Default 130600.
    pub stamina_capacity: f64,
    /// Initial recovery. Default 1.0.
    pub recover_init: f64,
    /// Recovery falls when stamina ≤ this fraction of `stamina_max`. Default 0.3.
    pub recover_dec_thr: f64,
    /// Recovery decrement per cycle. Default 0.002.
    pub recover_dec: f64,
    /// Recovery floor. Default 0.5.
    pub recover_min: f64,
    /// Initial effort (also the default type's `effort_max`). Default 1.0.
    pub effort_init: f64,
    /// Effort falls when stamina ≤ this fraction of `stamina_max`. Default 0.3.
    pub effort_dec_thr: f64,
    /// Effort decrement per cycle. Default 0.005.
    pub effort_dec: f64,
    /// Effort floor (the default type's `effort_min`). Default 0.6.
    pub effort_min: f64,
    /// Effort rises when stamina ≥ this fraction of `stamina_max`. Default 0.6.
    pub effort_inc_thr: f64,
    /// Effort increment per cycle. Default 0.01.
    pub effort_inc: f64,
    /// Wind force. Default 0.
    pub wind_force: f64,
    /// Wind direction, degrees. Default 0.
    pub wind_dir: f64,
    /// Wind randomness; below `EPS` the wind is exactly zero. Default 0.
    pub wind_rand: f64,
    /// Forces zero wind. Default false.
    pub wind_none: bool,
    /// Draws force, direction and randomness of the wind at start-up. Default false.
    pub wind_random: bool,
    /// Scales each team's actuator noise by `prand_factor_*` / `kick_rand_factor_*`. Default false.
    pub team_actuator_noise: bool,
    /// Motion-noise factor multiplier of the left team (with `team_actuator_noise`). Default 1.
    pub prand_factor_l: f64,
    /// Motion-noise factor multiplier of the right team (with `team_actuator_noise`). Default 1.
    pub prand_factor_r: f64,
    /// Kick-noise multiplier of the left team (with `team_actuator_noise`). Default 1.
    pub kick_rand_factor_l: f64,
    /// Kick-noise multiplier of the right team (with `team_actuator_noise`). Default 1.
    pub kick_rand_factor_r: f64,
    /// Speed/accel divisor for left players in the half y < 0. Default 1.
    pub slowness_on_top_for_left_team: f64,
    /// Speed/accel divisor for right players in the half y < 0. Default 1.
    pub slowness_on_top_for_right_team: f64,
}

impl Default for ServerParams {
    fn default() -> Self {
        ServerParams {
            ball_size: 0.085,
            ball_decay: 0.94,
            ball_rand: 0.05,
            ball_speed_max: 3.0,
            ball_accel_max: 2.7,
            ball_weight: 0.2,
            player_size: 0.3,
            player_decay: 0.4,
            player_rand: 0.1,
            player_weight: 60.0,
            player_speed_max: 1.05,
            player_accel_max: 1.0,
            inertia_moment: 5.0,
            dash_power_rate: 0.006,
            kick_power_rate: 0.027,
            kickable_margin: 0.7,
            kick_rand: 0.1,
            maxpower: 100.0,
            minpower: -100.0,
            maxmoment: 180.0,
            minmoment: -180.0,
            maxneckang: 90.0,
            minneckang: -90.0,
            maxneckmoment: 180.0,
            minneckmoment: -180.0,
            max_dash_power: 100.0,
            min_dash_power: -100.0,
            max_dash_angle: 180.0,
            min_dash_angle: -180.0,
            dash_angle_step: 45.0,
            side_dash_rate: 0.4,
            back_dash_rate: 0.6,
            stamina_max: 8000.0,
            stamina_inc_max: 45.0,
            extra_stamina: 50.0,
            stamina_capacity: 130600.0,
            recover_init: 1.0,
            recover_dec_thr: 0.3,
            recover_dec: 0.002,
            recover_min: 0.5,
            effort_init: 1.0,
            effort_dec_thr: 0.3,
            effort_dec: 0.005,
            effort_min: 0.6,
            effort_inc_thr: 0.6,
            effort_inc: 0.01,
            wind_force: 0.0,
            wind_dir: 0.0,
            wind_rand: 0.0,
            wind_none: false,
            wind_random: false,
            team_actuator_noise: false,
            prand_factor_l: 1.0,
            prand_factor_r: 1.0,
            kick_rand_factor_l: 1.0,
            kick_rand_factor_r: 1.0,
            slowness_on_top_for_left_team: 1.0,
            slowness_on_top_for_right_team: 1.0,
        }
    }
}

/// Which noises are on; a convenience over the three noise factors of [`ServerParams`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Noise {
    /// Ball motion noise (`ball_rand`).
    pub ball: bool,
    /// Player motion and turn noise (`player_rand`).
    pub player: bool,
    /// Kick noise (`kick_rand`).
    pub kick: bool,
}

impl Noise {
    /// All three noises on.
    pub const ON: Noise = Noise {
        ball: true,
        player: true,
        kick: true,
    };
    /// All three noises off.
    pub const OFF: Noise = Noise {
        ball: false,
        player: false,
        kick: false,
    };
}

impl ServerParams {
    /// The 14.0.3 defaults with the three noise factors set to 0 (the traces'
    /// noise-free set-up: `ball_rand=0 player_rand=0 kick_rand=0`).
    pub fn noiseless() -> Self {
        ServerParams::default().with_noise(Noise::OFF)
    }

    /// Switches each noise off (factor 0) or back to its 14.0.3 default.
    pub fn with_noise(mut self, noise: Noise) -> Self {
        let d = ServerParams::default();
        self.ball_rand = if noise.ball { d.ball_rand } else { 0.0 };
        self.player_rand = if noise.player { d.player_rand } else { 0.0 };
        self.kick_rand = if noise.kick { d.kick_rand } else { 0.0 };
        self
    }

    /// Kickable distance of the default type: `player_size + ball_size + kickable_margin`
    /// (1.085 m by default).
    pub fn kickable_area(&self) -> f64 {
        self.player_size + self.kickable_margin + self.ball_size
    }

    /// Checks that every value is finite and inside the range the physics needs
    /// (radii and caps positive, decays in [0, 1], bounds ordered, …).
    pub fn validate(&self) -> Result<(), ParamError> {
        let fields: [(&'static str, f64); 56] = [
            ("maxneckang", self.maxneckang),
            ("minneckang", self.minneckang),
            ("maxneckmoment", self.maxneckmoment),
            ("minneckmoment", self.minneckmoment),
            ("ball_size", self.ball_size),
            ("ball_decay", self.ball_decay),
            ("ball_rand", self.ball_rand),
            ("ball_speed_max", self.ball_speed_max),
            ("ball_accel_max", self.ball_accel_max),
            ("ball_weight", self.ball_weight),
            ("player_size", self.player_size),
            ("player_decay", self.player_decay),
            ("player_rand", self.player_rand),
            ("player_weight", self.player_weight),
            ("player_speed_max", self.player_speed_max),
            ("player_accel_max", self.player_accel_max),
            ("inertia_moment", self.inertia_moment),
            ("dash_power_rate", self.dash_power_rate),
            ("kick_power_rate", self.kick_power_rate),
            ("kickable_margin", self.kickable_margin),
            ("kick_rand", self.kick_rand),
            ("maxpower", self.maxpower),
            ("minpower", self.minpower),
            ("maxmoment", self.maxmoment),
            ("minmoment", self.minmoment),
            ("max_dash_power", self.max_dash_power),
            ("min_dash_power", self.min_dash_power),
            ("max_dash_angle", self.max_dash_angle),
            ("min_dash_angle", self.min_dash_angle),
            ("dash_angle_step", self.dash_angle_step),
            ("side_dash_rate", self.side_dash_rate),
            ("back_dash_rate", self.back_dash_rate),
            ("stamina_max", self.stamina_max),
            ("stamina_inc_max", self.stamina_inc_max),
            ("extra_stamina", self.extra_stamina),
            ("stamina_capacity", self.stamina_capacity),
            ("recover_init", self.recover_init),
            ("recover_dec_thr", self.recover_dec_thr),
            ("recover_dec", self.recover_dec),
            ("recover_min", self.recover_min),
            ("effort_init", self.effort_init),
            ("effort_dec_thr", self.effort_dec_thr),
            ("effort_dec", self.effort_dec),
            ("effort_min", self.effort_min),
            ("effort_inc_thr", self.effort_inc_thr),
            ("effort_inc", self.effort_inc),
            ("wind_force", self.wind_force),
            ("wind_dir", self.wind_dir),
            ("wind_rand", self.wind_rand),
            ("prand_factor_l", self.prand_factor_l),
            ("prand_factor_r", self.prand_factor_r),
            ("kick_rand_factor_l", self.kick_rand_factor_l),
            ("kick_rand_factor_r", self.kick_rand_factor_r),
            (
                "slowness_on_top_for_left_team",
                self.slowness_on_top_for_left_team,
            ),
            (
                "slowness_on_top_for_right_team",
                self.slowness_on_top_for_right_team,
            ),
            ("stamina_max", self.stamina_max),
        ];
        for (name, value) in fields {
            if !value.is_finite() {
                return Err(ParamError::NonFinite { name, value });
            }
        }
        let positive = [
            ("ball_size", self.ball_size),
            ("ball_speed_max", self.ball_speed_max),
            ("ball_accel_max", self.ball_accel_max),
            ("ball_weight", self.ball_weight),
            ("player_size", self.player_size),
            ("player_weight", self.player_weight),
            ("player_speed_max", self.player_speed_max),
            ("player_accel_max", self.player_accel_max),
            ("stamina_max", self.stamina_max),
            (
                "slowness_on_top_for_left_team",
                self.slowness_on_top_for_left_team,
            ),
            (
                "slowness_on_top_for_right_team",
                self.slowness_on_top_for_right_team,
            ),
        ];
        for (name, value) in positive {
            if value <= 0.0 {
                return Err(ParamError::OutOfRange {
                    name,
                    value,
                    expected: "> 0",
                });
            }
        }
        let non_negative = [
            ("ball_rand", self.ball_rand),
            ("player_rand", self.player_rand),
            ("kick_rand", self.kick_rand),
            ("inertia_moment", self.inertia_moment),
            ("dash_power_rate", self.dash_power_rate),
            ("kick_power_rate", self.kick_power_rate),
            ("kickable_margin", self.kickable_margin),
            ("dash_angle_step", self.dash_angle_step),
            ("stamina_inc_max", self.stamina_inc_max),
            ("extra_stamina", self.extra_stamina),
            ("wind_rand", self.wind_rand),
        ];
        for (name, value) in non_negative {
            if value < 0.0 {
                return Err(ParamError::OutOfRange {
                    name,
                    value,
                    expected: ">= 0",
                });
            }
        }
        for (name, value) in [
            ("ball_decay", self.ball_decay),
            ("player_decay", self.player_decay),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(ParamError::OutOfRange {
                    name,
                    value,
                    expected: "in [0, 1]",
                });
            }
        }
        for (lo_name, lo, hi_name, hi) in [
            ("minpower", self.minpower, "maxpower", self.maxpower),
            ("minmoment", self.minmoment, "maxmoment", self.maxmoment),
            ("minneckang", self.minneckang, "maxneckang", self.maxneckang),
            (
                "minneckmoment",
                self.minneckmoment,
                "maxneckmoment",
                self.maxneckmoment,
            ),
            (
                "min_dash_power",
                self.min_dash_power,
                "max_dash_power",
                self.max_dash_power,
            ),
            (
                "min_dash_angle",
                self.min_dash_angle,
                "max_dash_angle",
                self.max_dash_angle,
            ),
            (
                "effort_min",
                self.effort_min,
                "effort_init",
                self.effort_init,
            ),
        ] {
            if lo > hi {
                return Err(ParamError::Unordered {
                    lo: lo_name,
                    hi: hi_name,
                });
            }
        }
        if self.maxpower <= 0.0 {
            return Err(ParamError::OutOfRange {
                name: "maxpower",
                value: self.maxpower,
                expected: "> 0",
            });
        }
        Ok(())
    }

    /// The default player type (type id 0) built from these parameters
    /// (`HeteroPlayer::setDefault`).
    pub fn default_player_type(&self) -> PlayerType {
        PlayerType {
            id: 0,
            player_speed_max: self.player_speed_max,
            stamina_inc_max: self.stamina_inc_max,
            player_decay: self.player_decay,
            inertia_moment: self.inertia_moment,
            dash_power_rate: self.dash_power_rate,
            player_size: self.player_size,
            kickable_margin: self.kickable_margin,
            kick_rand: self.kick_rand,
            extra_stamina: self.extra_stamina,
            effort_max: self.effort_init,
            effort_min: self.effort_min,
            kick_power_rate: self.kick_power_rate,
        }
    }
}

/// A player type (`player_type` message; the default is type 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlayerType {
    /// Type id (0 = default).
    pub id: u32,
    /// Speed cap, m/cycle.
    pub player_speed_max: f64,
    /// Stamina recovered per cycle at recovery 1.
    pub stamina_inc_max: f64,
    /// Velocity factor per cycle.
    pub player_decay: f64,
    /// Turn slow-down with speed.
    pub inertia_moment: f64,
    /// Dash power → acceleration.
    pub dash_power_rate: f64,
    /// Radius, m.
    pub player_size: f64,
    /// Kickable margin, m.
    pub kickable_margin: f64,
    /// Kick-noise factor.
    pub kick_rand: f64,
    /// Allowed stamina overdraw of a dash.
    pub extra_stamina: f64,
    /// Effort ceiling.
    pub effort_max: f64,
    /// Effort floor.
    pub effort_min: f64,
    /// Kick power → acceleration.
    pub kick_power_rate: f64,
}

impl PlayerType {
    /// Kickable distance: `player_size + kickable_margin + ball_size`.
    pub fn kickable_area(&self, ball_size: f64) -> f64 {
        self.player_size + self.kickable_margin + ball_size
    }

    /// Checks that the physics can work with the type: every value finite, `player_decay`
    /// in \[0, 1), `effort_min` <= `effort_max` in (0, 1\], sizes, rates and the speed cap
    /// positive, `stamina_inc_max`, `extra_stamina` and `kick_rand` not negative.
    ///
    /// # Errors
    /// The first bad value.
    pub fn validate(&self) -> Result<(), ParamError> {
        let fields = [
            ("player_speed_max", self.player_speed_max),
            ("stamina_inc_max", self.stamina_inc_max),
            ("player_decay", self.player_decay),
            ("inertia_moment", self.inertia_moment),
            ("dash_power_rate", self.dash_power_rate),
            ("player_size", self.player_size),
            ("kickable_margin", self.kickable_margin),
            ("kick_rand", self.kick_rand),
            ("extra_stamina", self.extra_stamina),
            ("effort_max", self.effort_max),
            ("effort_min", self.effort_min),
            ("kick_power_rate", self.kick_power_rate),
        ];
        for (name, value) in fields {
            if !value.is_finite() {
                return Err(ParamError::NonFinite { name, value });
            }
        }
        let range = |name, value: f64, ok: bool, expected| {
            if ok {
                Ok(())
            } else {
                Err(ParamError::OutOfRange {
                    name,
                    value,
                    expected,
                })
            }
        };
        let d = self.player_decay;
        range("player_decay", d, (0.0..1.0).contains(&d), "in [0, 1)")?;
        for (name, v) in [
            ("player_speed_max", self.player_speed_max),
            ("dash_power_rate", self.dash_power_rate),
            ("player_size", self.player_size),
            ("kick_power_rate", self.kick_power_rate),
        ] {
            range(name, v, v > 0.0, "> 0")?;
        }
        for (name, v) in [
            ("stamina_inc_max", self.stamina_inc_max),
            ("inertia_moment", self.inertia_moment),
            ("kickable_margin", self.kickable_margin),
            ("kick_rand", self.kick_rand),
            ("extra_stamina", self.extra_stamina),
        ] {
            range(name, v, v >= 0.0, ">= 0")?;
        }
        let e = self.effort_max;
        range("effort_max", e, e > 0.0 && e <= 1.0, "in (0, 1]")?;
        if self.effort_min > self.effort_max || self.effort_min <= 0.0 {
            return Err(ParamError::Unordered {
                lo: "effort_min (> 0)",
                hi: "effort_max",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_partial_deserialise() {
        ServerParams::default().validate().unwrap();
        let p: ServerParams = serde_json::from_str(r#"{"stamina_capacity": 3000}"#).unwrap();
        assert_eq!(p.stamina_capacity, 3000.0);
        assert_eq!(p.ball_decay, 0.94);
        assert!(serde_json::from_str::<ServerParams>(r#"{"no_such": 1}"#).is_err());
    }

    #[test]
    fn validate_rejects_bad_values() {
        let p = ServerParams {
            ball_decay: 1.5,
            ..ServerParams::default()
        };
        assert!(matches!(
            p.validate(),
            Err(ParamError::OutOfRange {
                name: "ball_decay",
                ..
            })
        ));
        let p = ServerParams {
            kick_rand: f64::NAN,
            ..ServerParams::default()
        };
        assert!(matches!(
            p.validate(),
            Err(ParamError::NonFinite {
                name: "kick_rand",
                ..
            })
        ));
        let p = ServerParams {
            minpower: 200.0,
            ..ServerParams::default()
        };
        assert!(matches!(p.validate(), Err(ParamError::Unordered { .. })));
    }

    #[test]
    fn player_types_validate() {
        let d = ServerParams::default().default_player_type();
        d.validate().unwrap();
        for (change, name) in [
            (
                PlayerType {
                    player_decay: 1.0,
                    ..d.clone()
                },
                "player_decay",
            ),
            (
                PlayerType {
                    dash_power_rate: f64::NAN,
                    ..d.clone()
                },
                "dash_power_rate",
            ),
            (
                PlayerType {
                    effort_min: 0.9,
                    effort_max: 0.8,
                    ..d.clone()
                },
                "effort_min",
            ),
            (
                PlayerType {
                    player_speed_max: 0.0,
                    ..d.clone()
                },
                "player_speed_max",
            ),
        ] {
            let e = change.validate().unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
    }
}
