//! Commands to the server: typed values and their text encoding.
//!
//! [`PlayerCommand`] and [`TrainerCommand`] cover what the dribbling task needs (dash,
//! turn, kick, move, recover, change_mode, eye, ear, done, bye) plus a few commands the
//! transcripts exercise. [`PlayerInit`], [`PlayerReconnect`] and [`TrainerInit`] are the
//! connection commands. `encode` checks every argument (finite numbers, printable
//! names) and returns the text without the trailing NUL, which the client adds.
//!
//! Numbers are written with Rust's shortest round-trip formatting, never in exponent
//! form. Angles are degrees in the server's frame (from +x toward +y), positions metres
//! in global coordinates for both sides: a trainer's `move` is not mirrored for the right
//! team, and neither is a player's `move`.
//!
//! ```
//! use rcss_client::command::{MoveTarget, PlayerCommand, TrainerCommand};
//! assert_eq!(PlayerCommand::Kick { power: 40.0, direction: -15.2 }.encode()?, "(kick 40 -15.2)");
//! assert_eq!(PlayerCommand::Dash { power: 80.0, direction: None }.encode()?, "(dash 80)");
//! let reset = TrainerCommand::Move {
//!     target: MoveTarget::Player { team: "R".into(), unum: 1 },
//!     x: 3.44, y: 4.04, body_deg: Some(76.5), vel: Some((0.0, 0.0)),
//! };
//! assert_eq!(reset.encode()?, "(move (player R 1) 3.44 4.04 76.5 0 0)");
//! assert!(PlayerCommand::Turn { moment: f64::NAN }.encode().is_err());
//! # Ok::<(), rcss_client::EncodeError>(())
//! ```

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::error::EncodeError;
use crate::protocol::PlayMode;

/// Longest text accepted for a name or a say message.
pub const MAX_TEXT_LEN: usize = 128;

/// A command of a connected player.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum PlayerCommand {
    /// `(dash POWER [DIR])`; the server clamps the power to its dash power range and
    /// rounds the direction to `dash_angle_step`.
    Dash {
        /// Power.
        power: f64,
        /// Direction relative to the body, degrees (omitted: straight ahead).
        direction: Option<f64>,
    },
    /// `(turn MOMENT)`, degrees, clamped by the server to ±180.
    Turn {
        /// Moment.
        moment: f64,
    },
    /// `(kick POWER DIR)`, direction relative to the body, degrees.
    Kick {
        /// Power.
        power: f64,
        /// Direction.
        direction: f64,
    },
    /// `(move X Y)`: only before kick-off or after a goal; ignored during play_on.
    Move {
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
    },
    /// `(turn_neck ANGLE)`, degrees relative to the current neck angle.
    TurnNeck {
        /// Angle.
        angle: f64,
    },
    /// `(catch DIR)`: goalies only; a field player's catch does nothing.
    Catch {
        /// Direction relative to the body, degrees.
        direction: f64,
    },
    /// `(say MESSAGE)`.
    Say(String),
    /// `(sense_body)`: an extra `sense_body` at once.
    SenseBody,
    /// `(done)`: end of this player's think phase in synch mode.
    Done,
    /// `(bye)`: leave the game.
    Bye,
}

/// What a trainer's `move` moves.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum MoveTarget {
    /// `(ball)`.
    Ball,
    /// `(player TEAM UNUM)`, by team name.
    Player {
        /// Team name.
        team: String,
        /// Uniform number.
        unum: u8,
    },
}

/// A command of the trainer (offline coach).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum TrainerCommand {
    /// `(move OBJECT X Y [BODY [VX VY]])` in global coordinates. The ball takes no body
    /// direction: for the ball, `body_deg` is written as `0` when `vel` is given.
    Move {
        /// What to move.
        target: MoveTarget,
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
        /// Global body direction, degrees.
        body_deg: Option<f64>,
        /// Velocity, m per cycle (written only with a direction).
        vel: Option<(f64, f64)>,
    },
    /// `(recover)`: stamina, effort, recovery and capacity of every player back to full.
    Recover,
    /// `(change_mode MODE)`.
    ChangeMode(PlayMode),
    /// `(eye on|off)`: `see_global` and `(think)` every cycle while on.
    Eye(bool),
    /// `(ear on|off)`: hear what the players and referee say.
    Ear(bool),
    /// `(look)`: a `see_global` now, as `(ok look …)`.
    Look,
    /// `(check_ball)`.
    CheckBall,
    /// `(team_names)`.
    TeamNames,
    /// `(say MESSAGE)` (no quotes: the trainer's say refuses them).
    Say(String),
    /// `(done)`: end of the trainer's think phase in synch mode.
    Done,
}

/// A player's `(init TEAM (version V) [(goalie)])`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlayerInit {
    /// Team name (letters, digits, `_`, `-`).
    pub team: String,
    /// Protocol version (9 and 14 are tested).
    pub version: u32,
    /// Connect as goalie.
    pub goalie: bool,
}

/// A player's `(reconnect TEAM UNUM)`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlayerReconnect {
    /// Team name.
    pub team: String,
    /// Uniform number.
    pub unum: u8,
}

/// The trainer's `(init (version V))`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrainerInit {
    /// Protocol version.
    pub version: u32,
}

fn number(
    out: &mut String,
    command: &'static str,
    argument: &'static str,
    v: f64,
) -> Result<(), EncodeError> {
    if !v.is_finite() {
        return Err(EncodeError::NonFinite {
            command,
            argument,
            value: v,
        });
    }
    // Shortest round-trip text; Rust never writes an exponent for f64 Display. -0 → 0.
    let v = if v == 0.0 { 0.0 } else { v };
    let _ = write!(out, " {v}");
    Ok(())
}

fn invalid(command: &'static str, text: &str, reason: &'static str) -> EncodeError {
    EncodeError::InvalidText {
        command,
        text: text.chars().take(64).collect(),
        reason,
    }
}

/// A team name or play mode: 1..=MAX_TEXT_LEN of `[A-Za-z0-9_-]`.
fn name(command: &'static str, text: &str) -> Result<(), EncodeError> {
    if text.is_empty() || text.len() > MAX_TEXT_LEN {
        return Err(invalid(command, text, "empty or too long"));
    }
    if !text
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
    {
        return Err(invalid(
            command,
            text,
            "only letters, digits, `_` and `-` are allowed",
        ));
    }
    Ok(())
}

/// A say message: printable ASCII without parentheses or quotes.
fn say_text(command: &'static str, text: &str) -> Result<(), EncodeError> {
    if text.trim().is_empty() || text.len() > MAX_TEXT_LEN {
        return Err(invalid(command, text, "empty or too long"));
    }
    if !text
        .bytes()
        .all(|b| (b' '..=b'~').contains(&b) && !matches!(b, b'(' | b')' | b'"'))
    {
        return Err(invalid(
            command,
            text,
            "only printable ASCII without ( ) \" is allowed",
        ));
    }
    Ok(())
}

impl PlayerCommand {
    /// The command's name (`dash`, `kick`, …).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            PlayerCommand::Dash { .. } => "dash",
            PlayerCommand::Turn { .. } => "turn",
            PlayerCommand::Kick { .. } => "kick",
            PlayerCommand::Move { .. } => "move",
            PlayerCommand::TurnNeck { .. } => "turn_neck",
            PlayerCommand::Catch { .. } => "catch",
            PlayerCommand::Say(_) => "say",
            PlayerCommand::SenseBody => "sense_body",
            PlayerCommand::Done => "done",
            PlayerCommand::Bye => "bye",
        }
    }

    /// The command's text, without the trailing NUL.
    ///
    /// # Errors
    /// [`EncodeError`] for a non-finite number or a say text the server cannot read.
    pub fn encode(&self) -> Result<String, EncodeError> {
        let cmd = self.name();
        let mut out = format!("({cmd}");
        match self {
            PlayerCommand::Dash { power, direction } => {
                number(&mut out, cmd, "power", *power)?;
                if let Some(d) = direction {
                    number(&mut out, cmd, "direction", *d)?;
                }
            }
            PlayerCommand::Turn { moment } => number(&mut out, cmd, "moment", *moment)?,
            PlayerCommand::Kick { power, direction } => {
                number(&mut out, cmd, "power", *power)?;
                number(&mut out, cmd, "direction", *direction)?;
            }
            PlayerCommand::Move { x, y } => {
                number(&mut out, cmd, "x", *x)?;
                number(&mut out, cmd, "y", *y)?;
            }
            PlayerCommand::TurnNeck { angle } => number(&mut out, cmd, "angle", *angle)?,
            PlayerCommand::Catch { direction } => number(&mut out, cmd, "direction", *direction)?,
            PlayerCommand::Say(text) => {
                say_text(cmd, text)?;
                out.push(' ');
                out.push_str(text);
            }
            PlayerCommand::SenseBody | PlayerCommand::Done | PlayerCommand::Bye => {}
        }
        out.push(')');
        Ok(out)
    }
}

impl TrainerCommand {
    /// The command's name.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            TrainerCommand::Move { .. } => "move",
            TrainerCommand::Recover => "recover",
            TrainerCommand::ChangeMode(_) => "change_mode",
            TrainerCommand::Eye(_) => "eye",
            TrainerCommand::Ear(_) => "ear",
            TrainerCommand::Look => "look",
            TrainerCommand::CheckBall => "check_ball",
            TrainerCommand::TeamNames => "team_names",
            TrainerCommand::Say(_) => "say",
            TrainerCommand::Done => "done",
        }
    }

    /// True for the commands the server answers with `(ok …)` or `(error …)`: all but
    /// `done`.
    #[must_use]
    pub fn expects_reply(&self) -> bool {
        !matches!(self, TrainerCommand::Done)
    }

    /// The command's text, without the trailing NUL.
    ///
    /// # Errors
    /// [`EncodeError`] for a non-finite number or an unreadable name or text.
    pub fn encode(&self) -> Result<String, EncodeError> {
        let cmd = self.name();
        let mut out = format!("({cmd}");
        match self {
            TrainerCommand::Move {
                target,
                x,
                y,
                body_deg,
                vel,
            } => {
                match target {
                    MoveTarget::Ball => out.push_str(" (ball)"),
                    MoveTarget::Player { team, unum } => {
                        name(cmd, team)?;
                        let _ = write!(out, " (player {team} {unum})");
                    }
                }
                number(&mut out, cmd, "x", *x)?;
                number(&mut out, cmd, "y", *y)?;
                match (body_deg, vel) {
                    (None, None) => {}
                    (Some(b), None) => number(&mut out, cmd, "body", *b)?,
                    (b, Some((vx, vy))) => {
                        number(&mut out, cmd, "body", b.unwrap_or(0.0))?;
                        number(&mut out, cmd, "vx", *vx)?;
                        number(&mut out, cmd, "vy", *vy)?;
                    }
                }
            }
            TrainerCommand::ChangeMode(mode) => {
                name(cmd, mode.as_str())?;
                out.push(' ');
                out.push_str(mode.as_str());
            }
            TrainerCommand::Eye(on) | TrainerCommand::Ear(on) => {
                out.push_str(if *on { " on" } else { " off" });
            }
            TrainerCommand::Say(text) => {
                say_text(cmd, text)?;
                out.push(' ');
                out.push_str(text);
            }
            TrainerCommand::Recover
            | TrainerCommand::Look
            | TrainerCommand::CheckBall
            | TrainerCommand::TeamNames
            | TrainerCommand::Done => {}
        }
        out.push(')');
        Ok(out)
    }
}

impl PlayerInit {
    /// `(init TEAM (version V))`, or with ` (goalie)`.
    ///
    /// # Errors
    /// [`EncodeError::InvalidText`] for a team name the server cannot read.
    pub fn encode(&self) -> Result<String, EncodeError> {
        name("init", &self.team)?;
        let goalie = if self.goalie { " (goalie)" } else { "" };
        Ok(format!(
            "(init {} (version {}){goalie})",
            self.team, self.version
        ))
    }
}

impl PlayerReconnect {
    /// `(reconnect TEAM UNUM)`.
    ///
    /// # Errors
    /// [`EncodeError::InvalidText`] for a team name the server cannot read.
    pub fn encode(&self) -> Result<String, EncodeError> {
        name("reconnect", &self.team)?;
        Ok(format!("(reconnect {} {})", self.team, self.unum))
    }
}

impl TrainerInit {
    /// `(init (version V))`.
    #[must_use]
    pub fn encode(&self) -> String {
        format!("(init (version {}))", self.version)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encodings_match_the_transcripts() {
        let p = |c: PlayerCommand| c.encode().unwrap();
        let t = |c: TrainerCommand| c.encode().unwrap();
        assert_eq!(p(PlayerCommand::Turn { moment: 123.8 }), "(turn 123.8)");
        assert_eq!(p(PlayerCommand::Turn { moment: -179.0 }), "(turn -179)");
        assert_eq!(
            p(PlayerCommand::Kick {
                power: 40.0,
                direction: -0.0
            }),
            "(kick 40 0)"
        );
        assert_eq!(
            p(PlayerCommand::Dash {
                power: 100.0,
                direction: Some(-45.0)
            }),
            "(dash 100 -45)"
        );
        assert_eq!(p(PlayerCommand::Move { x: -10.0, y: 0.0 }), "(move -10 0)");
        assert_eq!(
            p(PlayerCommand::TurnNeck { angle: 200.0 }),
            "(turn_neck 200)"
        );
        assert_eq!(p(PlayerCommand::Say("hello".into())), "(say hello)");
        assert_eq!(p(PlayerCommand::SenseBody), "(sense_body)");
        assert_eq!(p(PlayerCommand::Catch { direction: 0.0 }), "(catch 0)");
        assert_eq!(p(PlayerCommand::Done), "(done)");
        assert_eq!(p(PlayerCommand::Bye), "(bye)");
        assert_eq!(
            p(PlayerCommand::Dash {
                power: 1e-7,
                direction: None
            }),
            "(dash 0.0000001)"
        );
        let ball = TrainerCommand::Move {
            target: MoveTarget::Ball,
            x: -7.5,
            y: 0.0,
            body_deg: None,
            vel: Some((0.0, 0.0)),
        };
        assert_eq!(t(ball), "(move (ball) -7.5 0 0 0 0)");
        let bare = TrainerCommand::Move {
            target: MoveTarget::Player {
                team: "L".into(),
                unum: 5,
            },
            x: 0.0,
            y: 0.0,
            body_deg: None,
            vel: None,
        };
        assert_eq!(t(bare), "(move (player L 5) 0 0)");
        assert_eq!(t(TrainerCommand::Recover), "(recover)");
        assert_eq!(
            t(TrainerCommand::ChangeMode(PlayMode::play_on())),
            "(change_mode play_on)"
        );
        assert_eq!(t(TrainerCommand::Eye(true)), "(eye on)");
        assert_eq!(t(TrainerCommand::Ear(false)), "(ear off)");
        assert_eq!(
            t(TrainerCommand::Say("hello players".into())),
            "(say hello players)"
        );
        assert_eq!(t(TrainerCommand::Look), "(look)");
        assert_eq!(t(TrainerCommand::Done), "(done)");
        let init = PlayerInit {
            team: "L".into(),
            version: 14,
            goalie: false,
        };
        assert_eq!(init.encode().unwrap(), "(init L (version 14))");
        let goalie = PlayerInit {
            goalie: true,
            ..init
        };
        assert_eq!(goalie.encode().unwrap(), "(init L (version 14) (goalie))");
        assert_eq!(TrainerInit { version: 9 }.encode(), "(init (version 9))");
        let re = PlayerReconnect {
            team: "R".into(),
            unum: 1,
        };
        assert_eq!(re.encode().unwrap(), "(reconnect R 1)");
    }

    #[test]
    fn bad_arguments_are_refused() {
        assert!(matches!(
            PlayerCommand::Dash {
                power: f64::INFINITY,
                direction: None
            }
            .encode(),
            Err(EncodeError::NonFinite {
                command: "dash",
                argument: "power",
                ..
            })
        ));
        assert!(PlayerCommand::Say("a(b".into()).encode().is_err());
        assert!(PlayerCommand::Say(String::new()).encode().is_err());
        assert!(TrainerCommand::Say("\"hello players\"".into())
            .encode()
            .is_err());
        assert!(TrainerCommand::ChangeMode(PlayMode("play on".into()))
            .encode()
            .is_err());
        assert!(PlayerInit {
            team: "a b".into(),
            version: 14,
            goalie: false
        }
        .encode()
        .is_err());
        assert!(PlayerInit {
            team: String::new(),
            version: 14,
            goalie: false
        }
        .encode()
        .is_err());
    }
}
