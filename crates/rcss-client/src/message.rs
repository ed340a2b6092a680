//! Typed server messages and their parser.
//!
//! [`parse`] turns one datagram (with or without its trailing NUL) into a
//! [`ServerMessage`], or a [`ParseError`]; it never panics, whatever the bytes. Protocol
//! versions 9 and 14 are both read: the fields that only version 14 prints (stamina
//! capacity, collisions, fouls, the `k` flag, …) are `Option`s or empty lists.
//!
//! Units and frame are the server's, unchanged: metres and metres per cycle, cycles,
//! degrees; +x toward the right goal, +y toward the bottom touch line, directions measured
//! from +x toward +y. In `fullstate` and `see_global` both sides read global coordinates,
//! so nothing is mirrored for the right side.
//!
//! ```
//! use rcss_client::message::{parse, ServerMessage};
//! let msg = parse(b"(fullstate 14 (pmode play_on) (vmode high normal) (count 1 5 6 0 0 0 0 0) \
//!     (arm (movable 0) (expires 0) (target 0 0) (count 0)) (score 0 0) \
//!     ((b) -0.35662 0.0255327 -0.998682 -0.0490205) \
//!     ((p l 1 0) 0.268681 -0.113889 0.316107 0.00663636 0 0 (stamina 7615 1 1 130105)) \
//!     ((p r 1 0) 1.02533 -0.0217103 -0.0307856 -0.0178362 -164.79 0 (stamina 7950 1 1 130150) k))\0")?;
//! let ServerMessage::Fullstate(fs) = msg else { panic!("not a fullstate") };
//! assert_eq!(fs.time, 14);
//! assert_eq!(fs.ball.pos, (-0.35662, 0.0255327));
//! let r1 = fs.player('r', 1).unwrap();
//! assert_eq!(r1.body_deg, -164.79);
//! assert!(r1.flags.kicked);
//! assert_eq!(r1.stamina.capacity, Some(130150.0));
//! # Ok::<(), rcss_client::ParseError>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::error::ParseError;
use crate::params::{ParamList, ParamValue};
use crate::sexp::{parse_one, Sexp};

/// Longest datagram accepted (the server's own buffer is 8192 bytes).
pub const MAX_MESSAGE_LEN: usize = 65_536;

/// A side of the field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Side {
    /// `l`: plays toward +x.
    Left,
    /// `r`: plays toward -x.
    Right,
}

impl Side {
    /// The server's letter: `'l'` or `'r'`.
    #[must_use]
    pub fn letter(self) -> char {
        match self {
            Side::Left => 'l',
            Side::Right => 'r',
        }
    }

    fn from_text(s: &str) -> Option<Side> {
        match s {
            "l" => Some(Side::Left),
            "r" => Some(Side::Right),
            _ => None,
        }
    }
}

/// A play mode as the server names it (`before_kick_off`, `play_on`, `kick_off_l`, …).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct PlayMode(pub String);

impl PlayMode {
    /// `play_on`.
    #[must_use]
    pub fn play_on() -> PlayMode {
        PlayMode("play_on".to_owned())
    }

    /// The mode's name.
    #[must_use]
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// True for `play_on`.
    #[must_use]
    pub fn is_play_on(&self) -> bool {
        self.0 == "play_on"
    }
}

/// The server's answer to an `init`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum InitReply {
    /// `(init SIDE UNUM PLAYMODE)`: a player was accepted.
    Player {
        /// The side the player was put on.
        side: Side,
        /// Its uniform number.
        unum: u8,
        /// The current play mode.
        play_mode: PlayMode,
    },
    /// `(init ok)`: the trainer was accepted.
    Trainer,
}

/// An error code of `(error CODE)`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[non_exhaustive]
pub enum ServerErrorCode {
    /// `unknown_command`.
    UnknownCommand,
    /// `illegal_command_form`.
    IllegalCommandForm,
    /// `illegal_object_form`.
    IllegalObjectForm,
    /// `illegal_mode`.
    IllegalMode,
    /// `no_more_player_or_goalie_or_illegal_client_version`.
    NoMorePlayerOrGoalieOrIllegalClientVersion,
    /// `no_more_team_or_player_or_goalie`.
    NoMoreTeamOrPlayerOrGoalie,
    /// `reconnect`: a reconnect that the server could not match to a player.
    Reconnect,
    /// Any other code, as printed.
    Other(String),
}

impl ServerErrorCode {
    fn from_text(s: &str) -> ServerErrorCode {
        match s {
            "unknown_command" => ServerErrorCode::UnknownCommand,
            "illegal_command_form" => ServerErrorCode::IllegalCommandForm,
            "illegal_object_form" => ServerErrorCode::IllegalObjectForm,
            "illegal_mode" => ServerErrorCode::IllegalMode,
            "no_more_player_or_goalie_or_illegal_client_version" => {
                ServerErrorCode::NoMorePlayerOrGoalieOrIllegalClientVersion
            }
            "no_more_team_or_player_or_goalie" => ServerErrorCode::NoMoreTeamOrPlayerOrGoalie,
            "reconnect" => ServerErrorCode::Reconnect,
            other => ServerErrorCode::Other(other.to_owned()),
        }
    }

    /// The code as the server prints it.
    #[must_use]
    pub fn as_str(&self) -> &str {
        match self {
            ServerErrorCode::UnknownCommand => "unknown_command",
            ServerErrorCode::IllegalCommandForm => "illegal_command_form",
            ServerErrorCode::IllegalObjectForm => "illegal_object_form",
            ServerErrorCode::IllegalMode => "illegal_mode",
            ServerErrorCode::NoMorePlayerOrGoalieOrIllegalClientVersion => {
                "no_more_player_or_goalie_or_illegal_client_version"
            }
            ServerErrorCode::NoMoreTeamOrPlayerOrGoalie => "no_more_team_or_player_or_goalie",
            ServerErrorCode::Reconnect => "reconnect",
            ServerErrorCode::Other(s) => s,
        }
    }
}

impl std::fmt::Display for ServerErrorCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// `(player_type (id N) (name value) …)`: one heterogeneous player type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlayerTypeParams {
    /// Type id (0 = the default type).
    pub id: u32,
    /// The other fields, in the server's order (14 in version 14, 11 in version 9).
    pub params: ParamList,
}

/// The pointing arm (`(arm (movable N) (expires N) (target DIST DIR) (count N))`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Arm {
    /// Cycles until the arm can move again.
    pub movable: u32,
    /// Cycles until the pointing expires.
    pub expires: u32,
    /// Distance (m) and direction (degrees) of the pointed target.
    pub target: (f64, f64),
    /// Point-to commands executed.
    pub count: u32,
}

/// `(stamina S E [C])` of `sense_body`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BodyStamina {
    /// Stamina.
    pub stamina: f64,
    /// Effort.
    pub effort: f64,
    /// Stamina capacity (version 14 only).
    pub capacity: Option<f64>,
}

/// The command counters of `sense_body` (commands that took effect, cumulative).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Counters {
    /// Kicks.
    pub kick: u32,
    /// Dashes.
    pub dash: u32,
    /// Turns.
    pub turn: u32,
    /// Says.
    pub say: u32,
    /// Neck turns.
    pub turn_neck: u32,
    /// Catches.
    pub catch: u32,
    /// Moves.
    pub r#move: u32,
    /// View changes.
    pub change_view: u32,
}

/// `(sense_body T …)`: the player's own body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SenseBody {
    /// Cycle.
    pub time: u32,
    /// View quality and width (`high`, `normal`).
    pub view_mode: (String, String),
    /// Stamina, effort and (v14) capacity.
    pub stamina: BodyStamina,
    /// Speed, m per cycle, rounded to 0.01 by the server.
    pub speed: f64,
    /// Direction of the velocity relative to the head, degrees, truncated toward zero.
    pub speed_dir_deg: f64,
    /// Neck angle relative to the body, degrees (integer).
    pub head_angle_deg: f64,
    /// Command counters.
    pub counters: Counters,
    /// The pointing arm, when printed.
    pub arm: Option<Arm>,
    /// Collisions in the step to this cycle (`ball`, `player`, `post`; empty for `none`
    /// and in version 9).
    pub collisions: Vec<String>,
    /// Foul state `(charged N)` (version 14).
    pub foul_charged: Option<u32>,
    /// Card (`none`, `yellow`, `red`; version 14).
    pub card: Option<String>,
}

/// A ball state in the global frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BallState {
    /// Position (m).
    pub pos: (f64, f64),
    /// Velocity (m per cycle).
    pub vel: (f64, f64),
}

/// Stamina of a player in `fullstate`: `(stamina S E R [C])`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stamina {
    /// Stamina.
    pub stamina: f64,
    /// Effort.
    pub effort: f64,
    /// Recovery.
    pub recovery: f64,
    /// Stamina capacity (version 14 only).
    pub capacity: Option<f64>,
}

/// Flags after a player in `fullstate` or `see_global` (version 14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct PlayerFlags {
    /// `k`: the player sent a kick in the previous cycle (even one that did nothing).
    pub kicked: bool,
    /// `t`: tackling.
    pub tackling: bool,
    /// `f`: fouled.
    pub fouled: bool,
    /// `y`: yellow card.
    pub yellow_card: bool,
    /// `r`: red card.
    pub red_card: bool,
}

impl PlayerFlags {
    fn set(&mut self, flag: &str) -> bool {
        match flag {
            "k" => self.kicked = true,
            "t" => self.tackling = true,
            "f" => self.fouled = true,
            "y" => self.yellow_card = true,
            "r" => self.red_card = true,
            _ => return false,
        }
        true
    }
}

/// One player of a `fullstate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FullPlayer {
    /// Side.
    pub side: Side,
    /// Uniform number.
    pub unum: u8,
    /// Goalie (`g` before the type).
    pub goalie: bool,
    /// Heterogeneous type id.
    pub type_id: u32,
    /// Position (m).
    pub pos: (f64, f64),
    /// Velocity (m per cycle).
    pub vel: (f64, f64),
    /// Global body direction, degrees.
    pub body_deg: f64,
    /// Neck angle relative to the body, degrees.
    pub neck_deg: f64,
    /// Pointing distance and direction, while the player points.
    pub point: Option<(f64, f64)>,
    /// Stamina, effort, recovery, capacity.
    pub stamina: Stamina,
    /// Flags (version 14).
    pub flags: PlayerFlags,
}

/// `(fullstate T …)`: the exact world state sent to a player with fullstate on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fullstate {
    /// Cycle.
    pub time: u32,
    /// Play mode.
    pub play_mode: PlayMode,
    /// View quality and width.
    pub view_mode: (String, String),
    /// The receiver's counters `(count K D T C M TN CV S)`: kick, dash, turn, catch, move,
    /// turn_neck, change_view, say.
    pub count: [u32; 8],
    /// The receiver's arm.
    pub arm: Option<Arm>,
    /// Goals, the receiver's own team first.
    pub score: (u32, u32),
    /// The ball.
    pub ball: BallState,
    /// Every player on the field, in the server's order.
    pub players: Vec<FullPlayer>,
}

impl Fullstate {
    /// The player of `side` (`'l'` or `'r'`) with this uniform number.
    #[must_use]
    pub fn player(&self, side: char, unum: u8) -> Option<&FullPlayer> {
        self.players
            .iter()
            .find(|p| p.side.letter() == side && p.unum == unum)
    }
}

/// One player of a `see_global` (names are team names, not sides).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GlobalPlayer {
    /// Team name.
    pub team: String,
    /// Uniform number.
    pub unum: u8,
    /// Goalie.
    pub goalie: bool,
    /// Position (m).
    pub pos: (f64, f64),
    /// Velocity (m per cycle).
    pub vel: (f64, f64),
    /// Global body direction, degrees (rounded to an integer by the server).
    pub body_deg: f64,
    /// Neck angle relative to the body, degrees (rounded).
    pub neck_deg: f64,
    /// Pointing direction, while the player points.
    pub point_dir_deg: Option<f64>,
    /// Flags (version 14).
    pub flags: PlayerFlags,
}

/// `(see_global T …)` (and the content of `(ok look T …)`): the trainer's exact view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeeGlobal {
    /// Cycle.
    pub time: u32,
    /// Goals `((g r) 52.5 0)`: side and position.
    pub goals: Vec<(Side, (f64, f64))>,
    /// The ball, if listed.
    pub ball: Option<BallState>,
    /// Players on the field.
    pub players: Vec<GlobalPlayer>,
}

impl SeeGlobal {
    /// The player of team `team` with this uniform number.
    #[must_use]
    pub fn player(&self, team: &str, unum: u8) -> Option<&GlobalPlayer> {
        self.players
            .iter()
            .find(|p| p.team == team && p.unum == unum)
    }
}

/// One object of a player's `see`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeenObject {
    /// The object's name tokens: `["f", "r", "t"]`, `["p", "R", "1"]`, `["b"]`.
    pub name: Vec<String>,
    /// Its numbers (distance, direction, and more when close).
    pub values: Vec<f64>,
    /// Trailing flags (`k`, `t`, …).
    pub flags: Vec<String>,
}

/// `(see T …)`: normal, noisy relative vision. Not needed when fullstate is on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct See {
    /// Cycle.
    pub time: u32,
    /// Objects seen.
    pub objects: Vec<SeenObject>,
}

/// Who said what a `hear` carries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum HearSender {
    /// The referee (play modes, and a trainer's own say).
    Referee,
    /// The receiver itself.
    Own,
    /// The trainer (`coach` on the player side).
    Coach,
    /// An online coach (`online_coach_left`, `online_coach_right`).
    OnlineCoach(Side),
    /// Another player heard from direction `dir_deg`; `opp` / `our` and a uniform number
    /// when the server prints them.
    Direction {
        /// Direction of the speaker relative to the head, degrees.
        dir_deg: f64,
        /// `Some(true)` for `our`, `Some(false)` for `opp`.
        teammate: Option<bool>,
        /// Uniform number of a teammate.
        unum: Option<u8>,
    },
    /// A player as a trainer hears it: `(p "TEAM" UNUM)`.
    Player {
        /// Team name.
        team: String,
        /// Uniform number.
        unum: u8,
    },
}

/// `(hear T SENDER MESSAGE)` (player side) or `(hear referee T MESSAGE)` /
/// `(hear T (p "L" 1) MESSAGE)` (trainer side).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hear {
    /// Cycle.
    pub time: u32,
    /// Who spoke.
    pub sender: HearSender,
    /// What was said, without quotes (a play mode for the referee).
    pub message: String,
}

/// `(ok …)`: a trainer command was executed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum OkReply {
    /// `(ok eye on|off)`.
    Eye(bool),
    /// `(ok ear on|off)`.
    Ear(bool),
    /// `(ok change_mode)`.
    ChangeMode,
    /// `(ok move)`.
    Move,
    /// `(ok recover)`.
    Recover,
    /// `(ok say)`.
    Say,
    /// `(ok look T …)`: a see_global on request.
    Look(SeeGlobal),
    /// `(ok check_ball T POSITION)` (`in_field`, `goal_l`, `goal_r`, `out_of_field`).
    CheckBall {
        /// Cycle.
        time: u32,
        /// Where the ball is.
        position: String,
    },
    /// `(ok team_names (team l NAME) (team r NAME))`.
    TeamNames {
        /// Left team's name, if a left team exists.
        left: Option<String>,
        /// Right team's name.
        right: Option<String>,
    },
    /// Another `(ok COMMAND ARGS…)`: the command and its arguments' texts.
    Other {
        /// The command name.
        command: String,
        /// Its atoms and strings (lists are left out).
        args: Vec<String>,
    },
}

impl OkReply {
    /// The trainer command this reply acknowledges (`move`, `look`, `eye`, …).
    #[must_use]
    pub fn command(&self) -> &str {
        match self {
            OkReply::Eye(_) => "eye",
            OkReply::Ear(_) => "ear",
            OkReply::ChangeMode => "change_mode",
            OkReply::Move => "move",
            OkReply::Recover => "recover",
            OkReply::Say => "say",
            OkReply::Look(_) => "look",
            OkReply::CheckBall { .. } => "check_ball",
            OkReply::TeamNames { .. } => "team_names",
            OkReply::Other { command, .. } => command,
        }
    }
}

/// Every message the server sends to a player or a trainer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum ServerMessage {
    /// `(init …)`.
    Init(InitReply),
    /// `(reconnect SIDE PLAYMODE)`: a player reconnect was accepted.
    Reconnect {
        /// Side.
        side: Side,
        /// Current play mode.
        play_mode: PlayMode,
    },
    /// `(server_param …)`.
    ServerParam(ParamList),
    /// `(player_param …)`.
    PlayerParam(ParamList),
    /// `(player_type …)`.
    PlayerType(PlayerTypeParams),
    /// `(sense_body …)`.
    SenseBody(Box<SenseBody>),
    /// `(fullstate …)`.
    Fullstate(Box<Fullstate>),
    /// `(see_global …)`.
    SeeGlobal(Box<SeeGlobal>),
    /// `(see …)`.
    See(Box<See>),
    /// `(think)`: the server waits for this client's commands and `(done)`.
    Think,
    /// `(hear …)`.
    Hear(Hear),
    /// `(ok …)`.
    Ok(Box<OkReply>),
    /// `(error CODE)`.
    Error(ServerErrorCode),
    /// `(warning TEXT…)`: the texts joined by spaces.
    Warning(String),
}

impl ServerMessage {
    /// The message kind, as its head atom (`"fullstate"`, `"think"`, …).
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            ServerMessage::Init(_) => "init",
            ServerMessage::Reconnect { .. } => "reconnect",
            ServerMessage::ServerParam(_) => "server_param",
            ServerMessage::PlayerParam(_) => "player_param",
            ServerMessage::PlayerType(_) => "player_type",
            ServerMessage::SenseBody(_) => "sense_body",
            ServerMessage::Fullstate(_) => "fullstate",
            ServerMessage::SeeGlobal(_) => "see_global",
            ServerMessage::See(_) => "see",
            ServerMessage::Think => "think",
            ServerMessage::Hear(_) => "hear",
            ServerMessage::Ok(_) => "ok",
            ServerMessage::Error(_) => "error",
            ServerMessage::Warning(_) => "warning",
        }
    }

    /// The cycle stamped on the message, for the kinds that carry one.
    #[must_use]
    pub fn time(&self) -> Option<u32> {
        match self {
            ServerMessage::SenseBody(m) => Some(m.time),
            ServerMessage::Fullstate(m) => Some(m.time),
            ServerMessage::SeeGlobal(m) => Some(m.time),
            ServerMessage::See(m) => Some(m.time),
            ServerMessage::Hear(m) => Some(m.time),
            ServerMessage::Ok(ok) => match ok.as_ref() {
                OkReply::Look(m) => Some(m.time),
                OkReply::CheckBall { time, .. } => Some(*time),
                _ => None,
            },
            _ => None,
        }
    }
}

/// Parses one datagram. Trailing NULs and white space (the server ends every datagram
/// with a NUL, two replies also with a newline) are ignored.
///
/// # Errors
/// A [`ParseError`] for anything that is not a well-formed server message of a known
/// kind. Never panics.
pub fn parse(datagram: &[u8]) -> Result<ServerMessage, ParseError> {
    if datagram.len() > MAX_MESSAGE_LEN {
        return Err(ParseError::TooLong {
            len: datagram.len(),
            max: MAX_MESSAGE_LEN,
        });
    }
    let end = datagram
        .iter()
        .rposition(|&b| b != 0 && !b.is_ascii_whitespace())
        .map_or(0, |i| i + 1);
    let text = std::str::from_utf8(&datagram[..end]).map_err(|e| ParseError::InvalidUtf8 {
        offset: e.valid_up_to(),
    })?;
    parse_str(text)
}

/// Parses one message from text (see [`parse`]).
///
/// # Errors
/// As [`parse`].
pub fn parse_str(text: &str) -> Result<ServerMessage, ParseError> {
    let text = text.trim_end_matches(|c: char| c == '\0' || c.is_ascii_whitespace());
    let sexp = parse_one(text)?;
    let items = sexp.list().unwrap_or_default();
    let Some(head) = items.first().and_then(Sexp::atom) else {
        return Err(ParseError::UnknownKind {
            kind: String::new(),
        });
    };
    let args = &items[1..];
    match head {
        "init" => parse_init(args),
        "reconnect" => parse_reconnect(args),
        "server_param" => Ok(ServerMessage::ServerParam(parse_params(
            "server_param",
            args,
        )?)),
        "player_param" => Ok(ServerMessage::PlayerParam(parse_params(
            "player_param",
            args,
        )?)),
        "player_type" => parse_player_type(args),
        "sense_body" => Ok(ServerMessage::SenseBody(Box::new(parse_sense_body(args)?))),
        "fullstate" => Ok(ServerMessage::Fullstate(Box::new(parse_fullstate(args)?))),
        "see_global" => Ok(ServerMessage::SeeGlobal(Box::new(parse_see_global(
            "see_global",
            args,
        )?))),
        "see" => Ok(ServerMessage::See(Box::new(parse_see(args)?))),
        "think" => {
            if args.is_empty() {
                Ok(ServerMessage::Think)
            } else {
                Err(malformed("think", "arguments after think"))
            }
        }
        "hear" => Ok(ServerMessage::Hear(parse_hear(args)?)),
        "ok" => Ok(ServerMessage::Ok(Box::new(parse_ok(args)?))),
        "error" => match args {
            [code] if code.atom().is_some() => Ok(ServerMessage::Error(
                ServerErrorCode::from_text(code.atom().unwrap_or_default()),
            )),
            _ => Err(malformed("error", "expected one error code")),
        },
        "warning" => Ok(ServerMessage::Warning(join_texts(args))),
        other => Err(ParseError::UnknownKind {
            kind: other.chars().take(64).collect(),
        }),
    }
}

fn malformed(kind: &'static str, reason: impl Into<String>) -> ParseError {
    ParseError::Malformed {
        kind,
        reason: reason.into(),
    }
}

fn join_texts(args: &[Sexp<'_>]) -> String {
    args.iter()
        .filter_map(Sexp::text)
        .collect::<Vec<_>>()
        .join(" ")
}

/// A finite number from an atom.
fn num(kind: &'static str, what: &str, s: Option<&Sexp<'_>>) -> Result<f64, ParseError> {
    let Some(text) = s.and_then(Sexp::atom) else {
        return Err(malformed(kind, format!("missing number for {what}")));
    };
    parse_f64(text)
        .ok_or_else(|| malformed(kind, format!("{what}: `{}` is not a number", clip(text))))
}

fn clip(s: &str) -> String {
    s.chars().take(32).collect()
}

/// A finite f64 in the server's `%g` style (`-0`, `8.86945e-05`). Rejects `inf`, `nan`.
pub(crate) fn parse_f64(text: &str) -> Option<f64> {
    let first = text.as_bytes().first()?;
    if !(first.is_ascii_digit() || matches!(first, b'-' | b'+' | b'.')) {
        return None;
    }
    text.parse::<f64>().ok().filter(|v| v.is_finite())
}

fn uint(kind: &'static str, what: &str, s: Option<&Sexp<'_>>) -> Result<u32, ParseError> {
    let Some(text) = s.and_then(Sexp::atom) else {
        return Err(malformed(kind, format!("missing integer for {what}")));
    };
    text.parse::<u32>().map_err(|_| {
        malformed(
            kind,
            format!("{what}: `{}` is not a cycle or count", clip(text)),
        )
    })
}

fn unum(kind: &'static str, s: Option<&Sexp<'_>>) -> Result<u8, ParseError> {
    let n = uint(kind, "uniform number", s)?;
    u8::try_from(n).map_err(|_| malformed(kind, format!("uniform number {n} out of range")))
}

fn side(kind: &'static str, s: Option<&Sexp<'_>>) -> Result<Side, ParseError> {
    s.and_then(Sexp::atom)
        .and_then(Side::from_text)
        .ok_or_else(|| malformed(kind, "expected side `l` or `r`"))
}

fn parse_init(args: &[Sexp<'_>]) -> Result<ServerMessage, ParseError> {
    match args {
        [ok] if ok.atom() == Some("ok") => Ok(ServerMessage::Init(InitReply::Trainer)),
        [s, u, mode] => Ok(ServerMessage::Init(InitReply::Player {
            side: side("init", Some(s))?,
            unum: unum("init", Some(u))?,
            play_mode: PlayMode(
                mode.atom()
                    .ok_or_else(|| malformed("init", "play mode is not an atom"))?
                    .to_owned(),
            ),
        })),
        _ => Err(malformed("init", "expected `ok` or SIDE UNUM PLAYMODE")),
    }
}

fn parse_reconnect(args: &[Sexp<'_>]) -> Result<ServerMessage, ParseError> {
    match args {
        [s, mode] => Ok(ServerMessage::Reconnect {
            side: side("reconnect", Some(s))?,
            play_mode: PlayMode(
                mode.atom()
                    .ok_or_else(|| malformed("reconnect", "play mode is not an atom"))?
                    .to_owned(),
            ),
        }),
        _ => Err(malformed("reconnect", "expected SIDE PLAYMODE")),
    }
}

fn parse_params(kind: &'static str, args: &[Sexp<'_>]) -> Result<ParamList, ParseError> {
    let mut out = Vec::with_capacity(args.len());
    for item in args {
        let Some([name, value]) = item.list() else {
            return Err(malformed(kind, "expected (NAME VALUE) pairs"));
        };
        let Some(name) = name.atom() else {
            return Err(malformed(kind, "parameter name is not an atom"));
        };
        let value = match value {
            Sexp::Atom(a) => match parse_f64(a) {
                Some(v) => ParamValue::Number(v),
                None => ParamValue::Text((*a).to_owned()),
            },
            Sexp::Str(s) => ParamValue::Text((*s).to_owned()),
            Sexp::List(_) => {
                return Err(malformed(
                    kind,
                    format!("`{}` has a list value", clip(name)),
                ))
            }
        };
        out.push((name.to_owned(), value));
    }
    Ok(ParamList::new(out))
}

fn parse_player_type(args: &[Sexp<'_>]) -> Result<ServerMessage, ParseError> {
    let Some((first, rest)) = args.split_first() else {
        return Err(malformed("player_type", "empty"));
    };
    let id = match first.list() {
        Some([name, value]) if name.atom() == Some("id") => uint("player_type", "id", Some(value))?,
        _ => return Err(malformed("player_type", "expected (id N) first")),
    };
    Ok(ServerMessage::PlayerType(PlayerTypeParams {
        id,
        params: parse_params("player_type", rest)?,
    }))
}

/// The sub-list of `items` whose head is `name`, without its head.
fn field<'s, 'a>(items: &'s [Sexp<'a>], name: &str) -> Option<&'s [Sexp<'a>]> {
    items.iter().find_map(|s| match s.list() {
        Some([h, rest @ ..]) if h.atom() == Some(name) => Some(rest),
        _ => None,
    })
}

fn pair_of_atoms(
    kind: &'static str,
    what: &str,
    v: Option<&[Sexp<'_>]>,
) -> Result<(String, String), ParseError> {
    match v {
        Some([a, b]) => match (a.atom(), b.atom()) {
            (Some(a), Some(b)) => Ok((a.to_owned(), b.to_owned())),
            _ => Err(malformed(kind, format!("{what}: expected two atoms"))),
        },
        _ => Err(malformed(kind, format!("missing or malformed ({what} …)"))),
    }
}

fn parse_arm(kind: &'static str, v: &[Sexp<'_>]) -> Result<Arm, ParseError> {
    let get = |name: &str| field(v, name);
    let target = get("target").ok_or_else(|| malformed(kind, "arm without target"))?;
    Ok(Arm {
        movable: uint(kind, "arm movable", get("movable").and_then(<[_]>::first))?,
        expires: uint(kind, "arm expires", get("expires").and_then(<[_]>::first))?,
        target: (
            num(kind, "arm target", target.first())?,
            num(kind, "arm target", target.get(1))?,
        ),
        count: uint(kind, "arm count", get("count").and_then(<[_]>::first))?,
    })
}

fn parse_sense_body(args: &[Sexp<'_>]) -> Result<SenseBody, ParseError> {
    const K: &str = "sense_body";
    let time = uint(K, "time", args.first())?;
    let items = &args[1..];
    let one = |name: &'static str| -> Result<u32, ParseError> {
        uint(K, name, field(items, name).and_then(<[_]>::first))
    };
    let stamina = field(items, "stamina").ok_or_else(|| malformed(K, "missing (stamina …)"))?;
    let speed = field(items, "speed").ok_or_else(|| malformed(K, "missing (speed …)"))?;
    let head = field(items, "head_angle").ok_or_else(|| malformed(K, "missing (head_angle …)"))?;
    let collisions = match field(items, "collision") {
        None => Vec::new(),
        Some(v) => v
            .iter()
            .filter_map(|c| match c {
                Sexp::Atom("none") => None,
                Sexp::Atom(a) => Some((*a).to_owned()),
                Sexp::List(l) => l.first().and_then(Sexp::text).map(str::to_owned),
                Sexp::Str(s) => Some((*s).to_owned()),
            })
            .collect(),
    };
    let (foul_charged, card) = match field(items, "foul") {
        None => (None, None),
        Some(f) => (
            Some(uint(
                K,
                "foul charged",
                field(f, "charged").and_then(<[_]>::first),
            )?),
            field(f, "card")
                .and_then(<[_]>::first)
                .and_then(Sexp::atom)
                .map(str::to_owned),
        ),
    };
    Ok(SenseBody {
        time,
        view_mode: pair_of_atoms(K, "view_mode", field(items, "view_mode"))?,
        stamina: BodyStamina {
            stamina: num(K, "stamina", stamina.first())?,
            effort: num(K, "effort", stamina.get(1))?,
            capacity: stamina
                .get(2)
                .map(|c| num(K, "capacity", Some(c)))
                .transpose()?,
        },
        speed: num(K, "speed", speed.first())?,
        speed_dir_deg: num(K, "speed direction", speed.get(1))?,
        head_angle_deg: num(K, "head_angle", head.first())?,
        counters: Counters {
            kick: one("kick")?,
            dash: one("dash")?,
            turn: one("turn")?,
            say: one("say")?,
            turn_neck: one("turn_neck")?,
            catch: one("catch")?,
            r#move: one("move")?,
            change_view: one("change_view")?,
        },
        arm: field(items, "arm").map(|a| parse_arm(K, a)).transpose()?,
        collisions,
        foul_charged,
        card,
    })
}

/// `((b) X Y VX VY)` → ball state.
fn parse_ball(kind: &'static str, values: &[Sexp<'_>]) -> Result<BallState, ParseError> {
    if values.len() != 4 {
        return Err(malformed(kind, "ball needs X Y VX VY"));
    }
    Ok(BallState {
        pos: (
            num(kind, "ball x", values.first())?,
            num(kind, "ball y", values.get(1))?,
        ),
        vel: (
            num(kind, "ball vx", values.get(2))?,
            num(kind, "ball vy", values.get(3))?,
        ),
    })
}

fn parse_fullstate(args: &[Sexp<'_>]) -> Result<Fullstate, ParseError> {
    const K: &str = "fullstate";
    let time = uint(K, "time", args.first())?;
    let items = &args[1..];
    let pmode = field(items, "pmode")
        .and_then(<[_]>::first)
        .and_then(Sexp::atom)
        .ok_or_else(|| malformed(K, "missing (pmode …)"))?;
    let count_items = field(items, "count").ok_or_else(|| malformed(K, "missing (count …)"))?;
    if count_items.len() != 8 {
        return Err(malformed(K, "count needs 8 counters"));
    }
    let mut count = [0u32; 8];
    for (slot, c) in count.iter_mut().zip(count_items) {
        *slot = uint(K, "count", Some(c))?;
    }
    let score = field(items, "score").ok_or_else(|| malformed(K, "missing (score …)"))?;
    let mut ball = None;
    let mut players = Vec::new();
    for item in items {
        let Some([name, values @ ..]) = item.list() else {
            continue;
        };
        let Some(name) = name.list() else {
            continue;
        };
        match name.first().and_then(Sexp::atom) {
            Some("b") => ball = Some(parse_ball(K, values)?),
            Some("p") => players.push(parse_full_player(name, values)?),
            _ => return Err(malformed(K, "unknown object")),
        }
    }
    Ok(Fullstate {
        time,
        play_mode: PlayMode(pmode.to_owned()),
        view_mode: pair_of_atoms(K, "vmode", field(items, "vmode"))?,
        count,
        arm: field(items, "arm").map(|a| parse_arm(K, a)).transpose()?,
        score: (
            uint(K, "score", score.first())?,
            uint(K, "score", score.get(1))?,
        ),
        ball: ball.ok_or_else(|| malformed(K, "no ball"))?,
        players,
    })
}

fn parse_full_player(name: &[Sexp<'_>], values: &[Sexp<'_>]) -> Result<FullPlayer, ParseError> {
    const K: &str = "fullstate";
    // (p SIDE UNUM [g] TYPE)
    let side = side(K, name.get(1))?;
    let unum = unum(K, name.get(2))?;
    let (goalie, type_at) = match name.get(3).and_then(Sexp::atom) {
        Some("g") => (true, 4),
        _ => (false, 3),
    };
    let type_id = uint(K, "player type", name.get(type_at))?;
    if name.len() != type_at + 1 {
        return Err(malformed(K, "player name too long"));
    }
    let mut numbers = Vec::with_capacity(8);
    let mut stamina = None;
    let mut flags = PlayerFlags::default();
    for v in values {
        match v {
            Sexp::Atom(a) if stamina.is_none() => {
                numbers.push(num(K, "player value", Some(&Sexp::Atom(a)))?)
            }
            Sexp::List(l) if l.first().and_then(Sexp::atom) == Some("stamina") => {
                let s = &l[1..];
                if !(3..=4).contains(&s.len()) {
                    return Err(malformed(K, "stamina needs S E R [C]"));
                }
                stamina = Some(Stamina {
                    stamina: num(K, "stamina", s.first())?,
                    effort: num(K, "effort", s.get(1))?,
                    recovery: num(K, "recovery", s.get(2))?,
                    capacity: s.get(3).map(|c| num(K, "capacity", Some(c))).transpose()?,
                });
            }
            Sexp::Atom(a) => {
                if !flags.set(a) {
                    return Err(malformed(K, format!("unknown player flag `{}`", clip(a))));
                }
            }
            _ => return Err(malformed(K, "unexpected item in a player")),
        }
    }
    let point = match numbers.len() {
        6 => None,
        8 => Some((numbers[6], numbers[7])),
        _ => {
            return Err(malformed(
                K,
                "player needs X Y VX VY BODY NECK [PDIST PDIR]",
            ))
        }
    };
    Ok(FullPlayer {
        side,
        unum,
        goalie,
        type_id,
        pos: (numbers[0], numbers[1]),
        vel: (numbers[2], numbers[3]),
        body_deg: numbers[4],
        neck_deg: numbers[5],
        point,
        stamina: stamina.ok_or_else(|| malformed(K, "player without stamina"))?,
        flags,
    })
}

fn parse_see_global(kind: &'static str, args: &[Sexp<'_>]) -> Result<SeeGlobal, ParseError> {
    let time = uint(kind, "time", args.first())?;
    let mut out = SeeGlobal {
        time,
        goals: Vec::new(),
        ball: None,
        players: Vec::new(),
    };
    for item in &args[1..] {
        let Some([name, values @ ..]) = item.list() else {
            return Err(malformed(kind, "expected ((NAME) VALUES…) objects"));
        };
        let Some(name) = name.list() else {
            return Err(malformed(kind, "object name is not a list"));
        };
        match name.first().and_then(Sexp::atom) {
            Some("g") => {
                let s = side(kind, name.get(1))?;
                if values.len() != 2 {
                    return Err(malformed(kind, "goal needs X Y"));
                }
                out.goals.push((
                    s,
                    (
                        num(kind, "goal x", values.first())?,
                        num(kind, "goal y", values.get(1))?,
                    ),
                ));
            }
            Some("b") => out.ball = Some(parse_ball(kind, values)?),
            Some("p") => {
                let team = name
                    .get(1)
                    .and_then(Sexp::text)
                    .ok_or_else(|| malformed(kind, "player without team name"))?;
                let unum = unum(kind, name.get(2))?;
                let goalie = match name.get(3) {
                    None => false,
                    Some(g) if g.atom() == Some("goalie") && name.len() == 4 => true,
                    Some(_) => return Err(malformed(kind, "unexpected player name item")),
                };
                let mut numbers = Vec::with_capacity(7);
                let mut flags = PlayerFlags::default();
                for v in values {
                    let Some(a) = v.atom() else {
                        return Err(malformed(kind, "unexpected list in a player"));
                    };
                    match parse_f64(a) {
                        Some(x) if flags == PlayerFlags::default() => numbers.push(x),
                        _ => {
                            if !flags.set(a) {
                                return Err(malformed(
                                    kind,
                                    format!("unknown player flag `{}`", clip(a)),
                                ));
                            }
                        }
                    }
                }
                if !(6..=7).contains(&numbers.len()) {
                    return Err(malformed(
                        kind,
                        "player needs X Y VX VY BODY NECK [POINTDIR]",
                    ));
                }
                out.players.push(GlobalPlayer {
                    team: team.to_owned(),
                    unum,
                    goalie,
                    pos: (numbers[0], numbers[1]),
                    vel: (numbers[2], numbers[3]),
                    body_deg: numbers[4],
                    neck_deg: numbers[5],
                    point_dir_deg: numbers.get(6).copied(),
                    flags,
                });
            }
            _ => return Err(malformed(kind, "unknown object")),
        }
    }
    Ok(out)
}

fn parse_see(args: &[Sexp<'_>]) -> Result<See, ParseError> {
    const K: &str = "see";
    let time = uint(K, "time", args.first())?;
    let mut objects = Vec::with_capacity(args.len().saturating_sub(1));
    for item in &args[1..] {
        let Some([name, rest @ ..]) = item.list() else {
            return Err(malformed(K, "expected ((NAME) VALUES…) objects"));
        };
        let Some(name) = name.list() else {
            return Err(malformed(K, "object name is not a list"));
        };
        let name = name
            .iter()
            .map(|n| n.text().map(str::to_owned))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| malformed(K, "nested list in an object name"))?;
        let mut values = Vec::new();
        let mut flags = Vec::new();
        for v in rest {
            let Some(a) = v.atom() else {
                return Err(malformed(K, "unexpected list in an object"));
            };
            match parse_f64(a) {
                Some(x) if flags.is_empty() => values.push(x),
                _ => flags.push(a.to_owned()),
            }
        }
        objects.push(SeenObject {
            name,
            values,
            flags,
        });
    }
    Ok(See { time, objects })
}

fn parse_hear(args: &[Sexp<'_>]) -> Result<Hear, ParseError> {
    const K: &str = "hear";
    let message = |rest: &[Sexp<'_>]| -> Result<String, ParseError> {
        if rest.is_empty() || rest.iter().any(|r| r.text().is_none()) {
            return Err(malformed(K, "missing or malformed message"));
        }
        Ok(join_texts(rest))
    };
    match args {
        // Trainer side: (hear referee T MESSAGE).
        [Sexp::Atom("referee"), t, rest @ ..]
            if t.atom().is_some_and(|a| a.parse::<u32>().is_ok()) =>
        {
            Ok(Hear {
                time: uint(K, "time", Some(t))?,
                sender: HearSender::Referee,
                message: message(rest)?,
            })
        }
        [t, sender, rest @ ..] => {
            let time = uint(K, "time", Some(t))?;
            let (sender, rest) = match sender {
                Sexp::Atom("referee") => (HearSender::Referee, rest),
                Sexp::Atom("self") => (HearSender::Own, rest),
                Sexp::Atom("coach") => (HearSender::Coach, rest),
                Sexp::Atom("online_coach_left") => (HearSender::OnlineCoach(Side::Left), rest),
                Sexp::Atom("online_coach_right") => (HearSender::OnlineCoach(Side::Right), rest),
                Sexp::List(p) => match p.as_slice() {
                    [Sexp::Atom("p"), team, u] => (
                        HearSender::Player {
                            team: team
                                .text()
                                .ok_or_else(|| malformed(K, "player sender without team"))?
                                .to_owned(),
                            unum: unum(K, Some(u))?,
                        },
                        rest,
                    ),
                    _ => return Err(malformed(K, "unknown sender")),
                },
                Sexp::Atom(a) => {
                    let dir_deg = parse_f64(a).ok_or_else(|| malformed(K, "unknown sender"))?;
                    match rest {
                        [Sexp::Atom("our"), u, more @ ..]
                            if u.atom().is_some_and(|x| x.parse::<u8>().is_ok())
                                && !more.is_empty() =>
                        {
                            (
                                HearSender::Direction {
                                    dir_deg,
                                    teammate: Some(true),
                                    unum: Some(unum(K, Some(u))?),
                                },
                                more,
                            )
                        }
                        [Sexp::Atom("our"), more @ ..] => (
                            HearSender::Direction {
                                dir_deg,
                                teammate: Some(true),
                                unum: None,
                            },
                            more,
                        ),
                        [Sexp::Atom("opp"), more @ ..] => (
                            HearSender::Direction {
                                dir_deg,
                                teammate: Some(false),
                                unum: None,
                            },
                            more,
                        ),
                        more => (
                            HearSender::Direction {
                                dir_deg,
                                teammate: None,
                                unum: None,
                            },
                            more,
                        ),
                    }
                }
                Sexp::Str(_) => return Err(malformed(K, "unknown sender")),
            };
            Ok(Hear {
                time,
                sender,
                message: message(rest)?,
            })
        }
        _ => Err(malformed(K, "expected TIME SENDER MESSAGE")),
    }
}

fn on_off(kind: &'static str, v: Option<&Sexp<'_>>) -> Result<bool, ParseError> {
    match v.and_then(Sexp::atom) {
        Some("on") => Ok(true),
        Some("off") => Ok(false),
        _ => Err(malformed(kind, "expected on or off")),
    }
}

fn parse_ok(args: &[Sexp<'_>]) -> Result<OkReply, ParseError> {
    const K: &str = "ok";
    let Some((cmd, rest)) = args.split_first() else {
        return Err(malformed(K, "empty ok"));
    };
    let Some(cmd) = cmd.atom() else {
        return Err(malformed(K, "command is not an atom"));
    };
    Ok(match (cmd, rest) {
        ("eye", [v]) => OkReply::Eye(on_off(K, Some(v))?),
        ("ear", [v]) => OkReply::Ear(on_off(K, Some(v))?),
        ("change_mode", []) => OkReply::ChangeMode,
        ("move", []) => OkReply::Move,
        ("recover", []) => OkReply::Recover,
        ("say", []) => OkReply::Say,
        ("look", _) => OkReply::Look(parse_see_global("ok look", rest)?),
        ("check_ball", [t, pos]) => OkReply::CheckBall {
            time: uint(K, "check_ball time", Some(t))?,
            position: pos
                .atom()
                .ok_or_else(|| malformed(K, "check_ball position"))?
                .to_owned(),
        },
        ("team_names", teams) => {
            let (mut left, mut right) = (None, None);
            for t in teams {
                match t.list() {
                    Some([h, s, name]) if h.atom() == Some("team") => {
                        let n = name
                            .text()
                            .ok_or_else(|| malformed(K, "team name"))?
                            .to_owned();
                        match side(K, Some(s))? {
                            Side::Left => left = Some(n),
                            Side::Right => right = Some(n),
                        }
                    }
                    _ => return Err(malformed(K, "expected (team SIDE NAME)")),
                }
            }
            OkReply::TeamNames { left, right }
        }
        (other, rest) => OkReply::Other {
            command: other.to_owned(),
            args: rest
                .iter()
                .filter_map(Sexp::text)
                .map(str::to_owned)
                .collect(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(s: &str) -> ServerMessage {
        parse(s.as_bytes()).unwrap_or_else(|e| panic!("{s}: {e}"))
    }

    #[test]
    fn small_messages() {
        assert_eq!(ok("(think)\0"), ServerMessage::Think);
        assert_eq!(ok("(init ok)"), ServerMessage::Init(InitReply::Trainer));
        assert_eq!(
            ok("(init r 1 before_kick_off)"),
            ServerMessage::Init(InitReply::Player {
                side: Side::Right,
                unum: 1,
                play_mode: PlayMode("before_kick_off".into())
            })
        );
        assert_eq!(
            ok("(ok recover)\n\0"),
            ServerMessage::Ok(Box::new(OkReply::Recover))
        );
        assert_eq!(
            ok("(ok eye on)"),
            ServerMessage::Ok(Box::new(OkReply::Eye(true)))
        );
        assert_eq!(
            ok("(ok team_names (team l L) (team r R))\n"),
            ServerMessage::Ok(Box::new(OkReply::TeamNames {
                left: Some("L".into()),
                right: Some("R".into())
            }))
        );
        assert_eq!(
            ok("(error no_more_player_or_goalie_or_illegal_client_version)"),
            ServerMessage::Error(ServerErrorCode::NoMorePlayerOrGoalieOrIllegalClientVersion)
        );
        assert_eq!(
            ok("(warning no_such_thing)"),
            ServerMessage::Warning("no_such_thing".into())
        );
        assert_eq!(
            ok("(reconnect l play_on)"),
            ServerMessage::Reconnect {
                side: Side::Left,
                play_mode: PlayMode::play_on()
            }
        );
    }

    #[test]
    fn hear_variants() {
        let table: &[(&str, u32, HearSender, &str)] = &[
            (
                "(hear 0 referee play_on)",
                0,
                HearSender::Referee,
                "play_on",
            ),
            (
                "(hear referee 0 play_on)",
                0,
                HearSender::Referee,
                "play_on",
            ),
            ("(hear 15 self \"hello\")", 15, HearSender::Own, "hello"),
            (
                "(hear 28 coach \"hello players\")",
                28,
                HearSender::Coach,
                "hello players",
            ),
            (
                "(hear 15 -120 opp \"hello\")",
                15,
                HearSender::Direction {
                    dir_deg: -120.0,
                    teammate: Some(false),
                    unum: None,
                },
                "hello",
            ),
            (
                "(hear 15 30 our 7 \"hi\")",
                15,
                HearSender::Direction {
                    dir_deg: 30.0,
                    teammate: Some(true),
                    unum: Some(7),
                },
                "hi",
            ),
            (
                "(hear 14 (p \"L\" 1) \"hello\")",
                14,
                HearSender::Player {
                    team: "L".into(),
                    unum: 1,
                },
                "hello",
            ),
        ];
        for (text, time, sender, message) in table {
            let ServerMessage::Hear(h) = ok(text) else {
                panic!("{text}")
            };
            assert_eq!(
                (h.time, &h.sender, h.message.as_str()),
                (*time, sender, *message),
                "{text}"
            );
        }
    }

    #[test]
    fn numbers_in_server_style() {
        for (t, v) in [
            ("-0", -0.0),
            ("8.86945e-05", 8.86945e-05),
            ("130600", 130600.0),
            ("-52.5", -52.5),
        ] {
            assert_eq!(parse_f64(t), Some(v));
        }
        for t in ["inf", "nan", "-inf", "1e999", "abc", "", "infinity"] {
            assert_eq!(parse_f64(t), None, "{t}");
        }
    }

    #[test]
    fn malformed_is_an_error() {
        for s in [
            "(fullstate x)",
            "(sense_body 1)",
            "(init l)",
            "(think 3)",
            "(error)",
            "(see_global 3 ((p \"L\" 1) 1 2))",
            "(player_type (idx 0))",
            "(server_param (a (b)))",
            "(hear 1)",
            "(ok)",
            "(fly 1)",
            "()",
            "((a))",
        ] {
            assert!(parse(s.as_bytes()).is_err(), "{s}");
        }
        assert_eq!(
            parse(&[0xff, b'(']).unwrap_err(),
            ParseError::InvalidUtf8 { offset: 0 }
        );
        assert!(
            matches!(parse(b"(fly 1)"), Err(ParseError::UnknownKind { kind }) if kind == "fly")
        );
    }
}
