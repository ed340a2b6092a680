//! The world: ball, players, commands, the simulation step and the trainer's operations.

use rand::Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::hint::select_unpredictable;

use crate::error::{CommandError, ParamError};
use crate::geom::{clip, deg_to_rad, max, min, normalize_angle, rad_to_deg, Vec2, EPS};
use crate::params::{PlayerType, ServerParams};
use crate::vision::{ViewMode, ViewQuality, ViewWidth};

/// Pitch length, m (a constant of the server, not a parameter).
pub const PITCH_LENGTH: f64 = 105.0;
/// Pitch width, m.
pub const PITCH_WIDTH: f64 = 68.0;
/// Goal width, m.
pub const GOAL_WIDTH: f64 = 14.02;
/// Goal-post radius, m (`ServerParam::goalPostRadius`).
pub const GOAL_POST_RADIUS: f64 = 0.06;
/// Wind weight constant (`WIND_WEIGHT`).
pub const WIND_WEIGHT: f64 = 10000.0;
/// Velocity factor applied once to every object that collided in a step
/// (`MPObject::updateCollisionVel`).
pub const COLLISION_VELOCITY_FACTOR: f64 = -0.1;
/// Largest number of players per side.
pub const MAX_PLAYERS_PER_SIDE: u8 = 11;

/// [`Player`] collision bit: with the ball.
const TOUCH_BALL: u8 = 1;
/// [`Player`] collision bit: with another player.
const TOUCH_PLAYER: u8 = 2;

/// `drand(a, b)` of `src/random.h`: a uniform draw in [a, b), or the midpoint **without
/// drawing** when `b − a < 1e−10`.
#[inline]
fn drand<R: Rng + ?Sized>(rng: &mut R, a: f64, b: f64) -> f64 {
    if b - a < EPS {
        (a + b) * 0.5
    } else {
        a + (b - a) * rng.random::<f64>()
    }
}

/// `polar(U(0, max), U(−π, π))`, the shape of every motion and kick noise. A zero maximum
/// gives the zero vector without drawing (the server would draw an angle and multiply it
/// by 0; the result is the same vector).
///
/// Drawn from one uniform point `p` of the unit disc (see [`disc_point`]) as `max·|p|·p`:
/// the direction of `p` is uniform, and `|p|²` is uniform on [0, 1] and independent of it,
/// so the length `max·|p|²` is `U(0, max)`. The same distribution as the server's pair of
/// draws, from one 64-bit draw (mostly), one square root and no `sin`/`cos`.
#[inline]
fn polar_noise<R: Rng + ?Sized>(rng: &mut R, max: f64) -> Vec2 {
    if max == 0.0 {
        return Vec2::ZERO;
    }
    if max < EPS {
        return tiny_noise(rng, max);
    }
    let (p, s) = disc_point(rng);
    p * (max * s.sqrt())
}

/// [`polar_noise`] with `max = k·|v|` given as `k` and `|v|²`, with one square root in all.
#[inline]
fn speed_noise<R: Rng + ?Sized>(rng: &mut R, k: f64, v2: f64) -> Vec2 {
    let max2 = k * k * v2;
    if max2 == 0.0 {
        return Vec2::ZERO;
    }
    let (p, s) = disc_point(rng);
    if max2 < EPS * EPS {
        // A slowing object spends many cycles here (a rolling ball needs ~300 cycles to
        // fall below it and thousands more before |v|² underflows), so this is not cold.
        return p * (0.5 * k * (v2 / max(s, f64::MIN_POSITIVE)).sqrt());
    }
    p * (k * (v2 * s).sqrt())
}

/// The noise for `0 < max < EPS`: the server's `drand(0, max)` returns the midpoint
/// `max / 2` without drawing, and only the direction is random.
fn tiny_noise<R: Rng + ?Sized>(rng: &mut R, limit: f64) -> Vec2 {
    let (p, s) = disc_point(rng);
    p * (0.5 * limit / max(s, f64::MIN_POSITIVE).sqrt())
}

/// A uniform point `p` of the closed unit disc and `|p|²`: a point of the square
/// [−1, 1)² from one 64-bit draw (two 32-bit coordinates), kept when it falls inside the
/// disc (π/4 of the time).
#[inline]
fn disc_point<R: Rng + ?Sized>(rng: &mut R) -> (Vec2, f64) {
    const SCALE: f64 = 2.0 / 4_294_967_296.0; // 2 / 2^32
    loop {
        let bits = rng.next_u64();
        let x = (bits >> 32) as f64 * SCALE - 1.0;
        let y = (bits & 0xFFFF_FFFF) as f64 * SCALE - 1.0;
        let s = x * x + y * y;
        if s <= 1.0 {
            return (Vec2::new(x, y), s);
        }
    }
}

/// `rint` (round half to even) for the default rounding mode, without a libm call: for
/// |x| < 2⁵², adding and removing 2⁵² leaves exactly the nearest integer, ties to even.
#[inline]
fn round_half_even(x: f64) -> f64 {
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    let a = x.abs();
    if a < TWO_52 {
        ((a + TWO_52) - TWO_52).copysign(x)
    } else {
        x
    }
}

/// A team side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Side {
    /// The left team (`l`).
    Left,
    /// The right team (`r`).
    Right,
}

impl Side {
    /// The server's side letter, `l` or `r`.
    pub fn letter(self) -> char {
        match self {
            Side::Left => 'l',
            Side::Right => 'r',
        }
    }
}

/// A player's handle in a [`World`]: the order in which players were added, from 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct PlayerId(pub usize);

/// A main command (at most one per player per cycle).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Command {
    /// `(dash power dir)`: power in [−100, 100], direction in degrees relative to the body.
    Dash {
        /// Power.
        power: f64,
        /// Direction, degrees relative to the body.
        dir: f64,
    },
    /// `(turn moment)`: moment in degrees.
    Turn {
        /// Moment, degrees.
        moment: f64,
    },
    /// `(kick power dir)`: power in [−100, 100], direction in degrees relative to the body.
    Kick {
        /// Power.
        power: f64,
        /// Direction, degrees relative to the body.
        dir: f64,
    },
}

/// The ball.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ball {
    pos: Vec2,
    vel: Vec2,
    accel: Vec2,
    collided: bool,
}

impl Ball {
    /// Position, m.
    pub fn pos(&self) -> Vec2 {
        self.pos
    }
    /// Velocity, m/cycle: already decayed, i.e. what the next step adds to the position
    /// before any new acceleration (the value the server reports).
    pub fn vel(&self) -> Vec2 {
        self.vel
    }
    /// Acceleration accumulated this cycle by kicks (consumed by the next step).
    pub fn pending_accel(&self) -> Vec2 {
        self.accel
    }
    /// True when the ball collided with a player in the last step.
    pub fn collided(&self) -> bool {
        self.collided
    }
}

/// A player of the default type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Player {
    side: Side,
    unum: u8,
    pos: Vec2,
    vel: Vec2,
    accel: Vec2,
    body: f64,
    body_next: f64,
    neck: f64,
    neck_next: f64,
    neck_done: bool,
    stamina: f64,
    effort: f64,
    recovery: f64,
    capacity: f64,
    command_done: bool,
    last_command: Option<CommandKind>,
    collided_ball: bool,
    collided_player: bool,
    /// View width and quality (`change_view`), used only by the visual sensor.
    #[serde(default)]
    view: ViewMode,
    /// True after `(synch_see)`.
    #[serde(default)]
    synch_see: bool,
    /// Commands executed so far, as `sense_body` counts them.
    #[serde(default)]
    counts: CommandCounts,
    /// The cycle of the last kick command (successful or not).
    #[serde(default)]
    last_kick: Option<u64>,
    /// Collisions (`TOUCH_*` bits) of cycle `touch_cycle`: its trainer moves and the step
    /// that ends it. Written only when a collision happens.
    #[serde(default)]
    touch: u8,
    /// The world time of the collisions in `touch`.
    #[serde(default)]
    touch_cycle: u64,
    #[serde(skip)]
    coll_sum: Vec2,
    #[serde(skip)]
    coll_count: u32,
}

/// How many commands of each kind a player has executed, as the server counts them for
/// `sense_body` (`Player::kickCount` … `changeViewCount`). `say`, `catch` and `move` are
/// not commands of this simulator and stay 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct CommandCounts {
    /// Kicks that reached the ball (a kick out of reach is not counted).
    pub kick: u32,
    /// Dashes.
    pub dash: u32,
    /// Turns.
    pub turn: u32,
    /// Messages said (always 0 here).
    pub say: u32,
    /// Accepted `turn_neck` commands.
    pub turn_neck: u32,
    /// Catches (always 0 here).
    pub catch: u32,
    /// Player moves (always 0 here).
    pub r#move: u32,
    /// Accepted `change_view` commands.
    pub change_view: u32,
}

/// Which main command a player executed in a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CommandKind {
    /// A dash.
    Dash,
    /// A turn.
    Turn,
    /// A kick (successful or not).
    Kick,
}

impl Player {
    /// Team side.
    pub fn side(&self) -> Side {
        self.side
    }
    /// Uniform number, 1…11.
    pub fn unum(&self) -> u8 {
        self.unum
    }
    /// Position, m.
    pub fn pos(&self) -> Vec2 {
        self.pos
    }
    /// Velocity, m/cycle (already decayed, as the server reports it).
    pub fn vel(&self) -> Vec2 {
        self.vel
    }
    /// Acceleration accumulated this cycle by a dash.
    pub fn pending_accel(&self) -> Vec2 {
        self.accel
    }
    /// Committed body direction, radians in [−π, π].
    pub fn body(&self) -> f64 {
        self.body
    }
    /// Committed body direction, degrees in [−180, 180].
    pub fn body_deg(&self) -> f64 {
        rad_to_deg(self.body)
    }
    /// Committed neck angle relative to the body, radians.
    pub fn neck(&self) -> f64 {
        self.neck
    }
    /// Committed neck angle relative to the body, degrees.
    pub fn neck_deg(&self) -> f64 {
        rad_to_deg(self.neck)
    }
    /// Stamina.
    pub fn stamina(&self) -> f64 {
        self.stamina
    }
    /// Effort (dash efficiency factor).
    pub fn effort(&self) -> f64 {
        self.effort
    }
    /// Recovery (stamina recovery factor).
    pub fn recovery(&self) -> f64 {
        self.recovery
    }
    /// Remaining stamina capacity.
    pub fn capacity(&self) -> f64 {
        self.capacity
    }
    /// True when the player already executed a main command this cycle.
    pub fn acted(&self) -> bool {
        self.command_done
    }
    /// The main command executed in the previous cycle (the server's `k` flag of
    /// `see_global` is `Some(Kick)` here).
    pub fn last_command(&self) -> Option<CommandKind> {
        self.last_command
    }
    /// True when the player collided with the ball in the last step or trainer move.
    pub fn collided_with_ball(&self) -> bool {
        self.collided_ball
    }
    /// True when the player collided with another player in the last step or trainer move.
    pub fn collided_with_player(&self) -> bool {
        self.collided_player
    }
    /// View width and quality (`change_view`; normal, high at the start).
    pub fn view(&self) -> ViewMode {
        self.view
    }
    /// True after `(synch_see)`: one `see` per cycle at most, cones of 60°/120°/180°.
    pub fn synch_see(&self) -> bool {
        self.synch_see
    }
    /// Commands executed so far (the counts of `sense_body`).
    pub fn counts(&self) -> CommandCounts {
        self.counts
    }
    /// The cycle (world time) of the last kick command, successful or not.
    pub fn last_kick(&self) -> Option<u64> {
        self.last_kick
    }
    /// The collisions the server reports in the `sense_body` of cycle `now`, (with the
    /// ball, with a player): those of the previous cycle's trainer moves and of the step
    /// that ended it (the server sets its flags at every collision and clears them when it
    /// sends `sense_body`).
    pub fn sensed_collisions(&self, now: u64) -> (bool, bool) {
        if self.touch_cycle.wrapping_add(1) != now {
            return (false, false);
        }
        (self.touch & TOUCH_BALL != 0, self.touch & TOUCH_PLAYER != 0)
    }
}

impl Player {
    /// Records a collision of cycle `time` for `sense_body`.
    #[inline]
    fn touched(&mut self, bit: u8, time: u64) {
        if self.touch_cycle != time {
            self.touch_cycle = time;
            self.touch = 0;
        }
        self.touch |= bit;
    }
}

/// A player's observable state, for [`World::set_player_state`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlayerState {
    /// Position, m.
    pub pos: Vec2,
    /// Velocity, m/cycle (decayed, as reported).
    pub vel: Vec2,
    /// Body direction, degrees.
    pub body_deg: f64,
    /// Stamina.
    pub stamina: f64,
    /// Effort.
    pub effort: f64,
    /// Recovery.
    pub recovery: f64,
    /// Stamina capacity.
    pub capacity: f64,
}

#[derive(Debug, Clone, Copy)]
struct Wind {
    vector: Vec2,
    rand: f64,
}

/// Per-object movement constants of `MPObject::_inc`, with the squares and bounds the
/// step compares against worked out once (the parameters never change in a world).
#[derive(Debug, Clone, Copy)]
struct Motion {
    size: f64,
    decay: f64,
    randp: f64,
    weight: f64,
    max_speed: f64,
    max_accel: f64,
    max_speed2: f64,
    max_accel2: f64,
    /// |x| below which a step cannot come near a goal post (see [`goal_posts`]).
    post_band: f64,
}

impl Motion {
    fn new(size: f64, decay: f64, randp: f64, weight: f64, max_speed: f64, max_accel: f64) -> Self {
        Motion {
            size,
            decay,
            randp,
            weight,
            max_speed,
            max_accel,
            max_speed2: max_speed * max_speed,
            max_accel2: max_accel * max_accel,
            // The margin covers rounding.
            post_band: PITCH_LENGTH * 0.5 - GOAL_POST_RADIUS - (GOAL_POST_RADIUS + size) - 1e-6,
        }
    }
}

/// Constants of a world's step, derived once from its parameters.
#[derive(Debug, Clone, Copy)]
struct StepConstants {
    ball: Motion,
    /// Players' motion by `[side][on the top half]` (the top half may be slower).
    players: [[Motion; 2]; 2],
    /// `slowness_on_top_for_{left,right}_team` by side: on the top half (y < 0) a player's
    /// dash power is divided by it and its caps multiplied by it.
    top_slowness: [f64; 2],
    /// `recover_dec_thr`, `effort_dec_thr`, `effort_inc_thr` times `stamina_max`.
    recover_dec_stamina: f64,
    effort_dec_stamina: f64,
    effort_inc_stamina: f64,
}

impl StepConstants {
    /// `pts`: the player type of each side.
    fn new(sp: &ServerParams, pts: [&PlayerType; 2]) -> Self {
        let ball = Motion::new(
            sp.ball_size,
            sp.ball_decay,
            sp.ball_rand,
            sp.ball_weight,
            sp.ball_speed_max,
            sp.ball_accel_max,
        );
        let top_slowness = [
            sp.slowness_on_top_for_left_team,
            sp.slowness_on_top_for_right_team,
        ];
        let player = |side: Side, top: bool| {
            let pt = pts[side as usize];
            let slowness = if top {
                top_slowness[side as usize]
            } else {
                1.0
            };
            Motion::new(
                pt.player_size,
                pt.player_decay,
                player_randp(sp, side),
                sp.player_weight,
                pt.player_speed_max * slowness,
                sp.player_accel_max * slowness,
            )
        };
        StepConstants {
            ball,
            players: [
                [player(Side::Left, false), player(Side::Left, true)],
                [player(Side::Right, false), player(Side::Right, true)],
            ],
            top_slowness,
            recover_dec_stamina: sp.recover_dec_thr * sp.stamina_max,
            effort_dec_stamina: sp.effort_dec_thr * sp.stamina_max,
            effort_inc_stamina: sp.effort_inc_thr * sp.stamina_max,
        }
    }
}

/// The simulated world: one ball and up to 11 players a side, moving by the physics of
/// rcssserver 14.0.3 in `play_on` with the referees off (the trainer alone controls the
/// game, as in the server's coach mode).
///
/// All randomness (motion, kick and turn noise, collision tie-breaks) comes from the
/// generator `R` the caller gives; with the same parameters, generator state and
/// commands, two worlds evolve bit for bit identically.
#[derive(Debug, Clone)]
pub struct World<R> {
    params: ServerParams,
    /// The player type of each team, by [`Side`] (both the default type 0 unless
    /// [`World::set_team_player_type`] changed one).
    ptypes: [PlayerType; 2],
    kickable_area: f64,
    consts: StepConstants,
    ball: Ball,
    players: Vec<Player>,
    /// Player indices in the server's collision order: left 1…11, then right 1…11.
    order: Vec<usize>,
    wind: Wind,
    time: u64,
    rng: R,
    /// The server's senses of the players that have them on (fullstate off), for
    /// [`SoccerWorld::sensations`](crate::SoccerWorld::sensations); `None` until one does.
    senses: Option<Box<crate::backend::Senses<R>>>,
}

impl<R: Rng> World<R> {
    /// A world at time 0 with the ball at rest at the centre and no players.
    ///
    /// Fails if the parameters do not validate ([`ServerParams::validate`]). With
    /// `wind_random`, the wind is drawn here from `rng`, as the server does at start-up.
    pub fn new(params: ServerParams, mut rng: R) -> Result<Self, ParamError> {
        params.validate()?;
        let ptype = params.default_player_type();
        let wind = if params.wind_none {
            Wind {
                vector: Vec2::ZERO,
                rand: 0.0,
            }
        } else if params.wind_random {
            let force = drand(&mut rng, 0.0, 100.0);
            let dir = drand(&mut rng, -PI, PI);
            Wind {
                vector: Vec2::polar(force, dir),
                rand: drand(&mut rng, 0.0, 0.5),
            }
        } else {
            Wind {
                vector: Vec2::polar(params.wind_force, deg_to_rad(params.wind_dir)),
                rand: params.wind_rand,
            }
        };
        Ok(World {
            kickable_area: ptype.kickable_area(params.ball_size),
            consts: StepConstants::new(&params, [&ptype, &ptype]),
            ptypes: [ptype.clone(), ptype],
            params,
            ball: Ball {
                pos: Vec2::ZERO,
                vel: Vec2::ZERO,
                accel: Vec2::ZERO,
                collided: false,
            },
            players: Vec::new(),
            order: Vec::new(),
            wind,
            time: 0,
            rng,
            senses: None,
        })
    }

    /// Adds a player at rest with full stamina (stamina_max, effort_max, recover_init,
    /// stamina_capacity). `body_deg` is clipped to [−180, 180]. No collision check.
    pub fn add_player(
        &mut self,
        side: Side,
        unum: u8,
        pos: Vec2,
        body_deg: f64,
    ) -> Result<PlayerId, CommandError> {
        if !(1..=MAX_PLAYERS_PER_SIDE).contains(&unum) {
            return Err(CommandError::BadUniformNumber(unum));
        }
        if self
            .players
            .iter()
            .any(|p| p.side == side && p.unum == unum)
        {
            return Err(CommandError::DuplicatePlayer {
                side: side.letter(),
                unum,
            });
        }
        check_finite(
            "add_player",
            &[("x", pos.x), ("y", pos.y), ("body", body_deg)],
        )?;
        let body = deg_to_rad(clip(-180.0, body_deg, 180.0));
        let p = &self.params;
        self.players.push(Player {
            side,
            unum,
            pos,
            vel: Vec2::ZERO,
            accel: Vec2::ZERO,
            body,
            body_next: body,
            neck: 0.0,
            neck_next: 0.0,
            neck_done: false,
            stamina: p.stamina_max,
            effort: self.ptypes[side as usize].effort_max,
            recovery: p.recover_init,
            capacity: p.stamina_capacity,
            command_done: false,
            last_command: None,
            collided_ball: false,
            collided_player: false,
            view: ViewMode::default(),
            synch_see: false,
            counts: CommandCounts::default(),
            last_kick: None,
            touch: 0,
            touch_cycle: u64::MAX,
            coll_sum: Vec2::ZERO,
            coll_count: 0,
        });
        let id = self.players.len() - 1;
        self.order.push(id);
        let players = &self.players;
        self.order
            .sort_by_key(|&i| (players[i].side, players[i].unum));
        Ok(PlayerId(id))
    }

    /// The parameters in force.
    pub fn params(&self) -> &ServerParams {
        &self.params
    }
    /// The default player type (type 0), the left team's and, unless
    /// [`set_team_player_type`](Self::set_team_player_type) changed it, the right team's.
    pub fn player_type(&self) -> &PlayerType {
        &self.ptypes[Side::Left as usize]
    }

    /// The player type of the players of `side`.
    pub fn team_player_type(&self, side: Side) -> &PlayerType {
        &self.ptypes[side as usize]
    }

    /// Gives every player of `side`, present and future, the type `pt` (a heterogeneous
    /// player type, as the server's `change_player_type`, but one type per team); the
    /// players of that side get `pt.effort_max` as their effort at once. With the default
    /// type (`params().default_player_type()`) nothing changes.
    ///
    /// # Errors
    /// A value that is not finite or out of range, or a `player_size` or `kickable_margin`
    /// other than the default type's: this simulator keeps one collision size and one
    /// kickable area for every player.
    pub fn set_team_player_type(&mut self, side: Side, pt: PlayerType) -> Result<(), ParamError> {
        pt.validate()?;
        let d = self.params.default_player_type();
        for (name, v, want) in [
            ("player_size", pt.player_size, d.player_size),
            ("kickable_margin", pt.kickable_margin, d.kickable_margin),
        ] {
            if v != want {
                return Err(ParamError::OutOfRange {
                    name,
                    value: v,
                    expected: "the default type's (one size and one kickable area for all players)",
                });
            }
        }
        for p in self.players.iter_mut().filter(|p| p.side == side) {
            p.effort = pt.effort_max;
        }
        self.ptypes[side as usize] = pt;
        self.consts = StepConstants::new(&self.params, [&self.ptypes[0], &self.ptypes[1]]);
        Ok(())
    }
    /// Kickable distance between ball and player centres, m.
    pub fn kickable_area(&self) -> f64 {
        self.kickable_area
    }
    /// The ball.
    pub fn ball(&self) -> &Ball {
        &self.ball
    }
    /// All players, in the order they were added (index = [`PlayerId`]).
    pub fn players(&self) -> &[Player] {
        &self.players
    }
    /// One player.
    pub fn player(&self, id: PlayerId) -> Option<&Player> {
        self.players.get(id.0)
    }
    /// Simulation cycles run so far.
    pub fn time(&self) -> u64 {
        self.time
    }
    /// The random generator (to inspect or reseed it).
    pub fn rng_mut(&mut self) -> &mut R {
        &mut self.rng
    }
    /// The senses' state (see [`crate::backend`]).
    pub(crate) fn senses_slot(&mut self) -> &mut Option<Box<crate::backend::Senses<R>>> {
        &mut self.senses
    }
    /// The senses' state, read-only.
    pub(crate) fn senses(&self) -> Option<&crate::backend::Senses<R>> {
        self.senses.as_deref()
    }
    /// True when the ball is within the kickable area of the player.
    pub fn is_kickable(&self, id: PlayerId) -> bool {
        self.players.get(id.0).is_some_and(|p| {
            (self.ball.pos - p.pos).r2() <= self.kickable_area * self.kickable_area
        })
    }

    fn player_for_command(
        &mut self,
        id: PlayerId,
        command: &'static str,
        args: &[(&'static str, f64)],
    ) -> Result<(), CommandError> {
        check_finite(command, args)?;
        let p = self
            .players
            .get_mut(id.0)
            .ok_or(CommandError::NoSuchPlayer(id.0))?;
        if p.command_done {
            return Err(CommandError::AlreadyActed(id.0));
        }
        p.command_done = true;
        Ok(())
    }

    /// Executes a main command now (on the state of this cycle), as the server does
    /// when the command arrives. See [`World::dash`], [`World::turn`], [`World::kick`].
    pub fn command(&mut self, id: PlayerId, command: Command) -> Result<(), CommandError> {
        match command {
            Command::Dash { power, dir } => self.dash(id, power, dir),
            Command::Turn { moment } => self.turn(id, moment),
            Command::Kick { power, dir } => self.kick(id, power, dir).map(|_| ()),
        }
    }

    /// `(dash power dir)` (14.0.3 `Player::dash`).
    ///
    /// Power is clipped to [`min_dash_power`, `max_dash_power`] = [−100, 100] and the
    /// direction (degrees, relative to the body) to [−180, 180], then rounded (half to even)
    /// to a multiple of `dash_angle_step` (45°). A negative power dashes backwards at the
    /// efficiency of the given direction and costs twice its magnitude in stamina; the power
    /// delivered shrinks when stamina + `extra_stamina` cannot pay. The efficiency is 1 at
    /// 0°, `side_dash_rate` at ±90° and `back_dash_rate` at 180°, linear in between. The
    /// acceleration is `effort · power · rate · dash_power_rate` and acts in the next step.
    pub fn dash(&mut self, id: PlayerId, power: f64, dir: f64) -> Result<(), CommandError> {
        self.player_for_command(id, "dash", &[("power", power), ("dir", dir)])?;
        let sp = &self.params;
        let p = &mut self.players[id.0];
        let pt = &self.ptypes[p.side as usize];
        p.last_command = Some(CommandKind::Dash);
        p.counts.dash = p.counts.dash.wrapping_add(1);
        let mut power = clip(sp.min_dash_power, power, sp.max_dash_power);
        let mut dir = clip(sp.min_dash_angle, dir, sp.max_dash_angle);
        if sp.dash_angle_step >= EPS {
            dir = sp.dash_angle_step * round_half_even(dir / sp.dash_angle_step);
        }
        // Whether a dash goes backwards and how far off the body it points are as good as
        // random between commands, so the choices below are selects, not branches; the
        // values are the server's (scaling by 2 or ½ is exact).
        let back = power < 0.0;
        let mut need = power * select_unpredictable(back, -2.0, 1.0);
        need = min(need, p.stamina + pt.extra_stamina);
        p.stamina = max(p.stamina - need, 0.0);
        power = need * select_unpredictable(back, -0.5, 1.0);
        let side = sp.side_dash_rate;
        let back_r = sp.back_dash_rate;
        let off = dir.abs();
        let rate = select_unpredictable(
            off <= 90.0,
            side + (1.0 - side) * (1.0 - off / 90.0),
            back_r - (back_r - side) * (1.0 - (off - 90.0) / 90.0),
        );
        let rate = clip(0.0, rate, 1.0);
        let mut mag = (p.effort * power * rate * pt.dash_power_rate).abs();
        if p.pos.y < 0.0 {
            let slowness = self.consts.top_slowness[p.side as usize];
            // Dividing by the default 1 changes nothing: skip it (a well-predicted test).
            if slowness != 1.0 {
                mag /= slowness;
            }
        }
        let dir_a = dir + select_unpredictable(back, 180.0, 0.0);
        // The body direction of a dash is usually that of the last one.
        p.accel += Vec2::polar_memo(mag, normalize_angle(p.body + deg_to_rad(dir_a)));
        Ok(())
    }

    /// `(turn moment)` (`Player::turn`).
    ///
    /// The moment (degrees) is clipped to [`minmoment`, `maxmoment`] = [−180, 180]; the new
    /// body direction, committed in the next step, is
    /// `body + (1 + U(−player_rand, player_rand)) · moment / (1 + inertia_moment · |v|)`.
    /// Turning never rotates the velocity.
    pub fn turn(&mut self, id: PlayerId, moment: f64) -> Result<(), CommandError> {
        self.player_for_command(id, "turn", &[("moment", moment)])?;
        let sp = &self.params;
        let moment = deg_to_rad(clip(sp.minmoment, moment, sp.maxmoment));
        // A player's motion-noise factor, which is also its turn-noise factor.
        let randp = self.consts.players[self.players[id.0].side as usize][0].randp;
        let noise = 1.0 + drand(&mut self.rng, -randp, randp);
        let p = &mut self.players[id.0];
        p.last_command = Some(CommandKind::Turn);
        p.counts.turn = p.counts.turn.wrapping_add(1);
        p.body_next = normalize_angle(
            p.body
                + noise * moment / (1.0 + self.ptypes[p.side as usize].inertia_moment * p.vel.r()),
        );
        Ok(())
    }

    /// `(turn_neck moment)` (`Player::turn_neck`): the neck angle relative to the body
    /// becomes `clip(minneckang, neck + clip(minneckmoment, moment, maxneckmoment),
    /// maxneckang)` (±90° of the body; moment ±180°), committed in the next step. No noise.
    /// It has its own once-per-cycle flag, independent of the main command.
    pub fn turn_neck(&mut self, id: PlayerId, moment: f64) -> Result<(), CommandError> {
        check_finite("turn_neck", &[("moment", moment)])?;
        let sp = &self.params;
        let p = self
            .players
            .get_mut(id.0)
            .ok_or(CommandError::NoSuchPlayer(id.0))?;
        if p.neck_done {
            return Err(CommandError::AlreadyActed(id.0));
        }
        p.neck_done = true;
        p.counts.turn_neck = p.counts.turn_neck.wrapping_add(1);
        let m = deg_to_rad(clip(sp.minneckmoment, moment, sp.maxneckmoment));
        p.neck_next = clip(
            deg_to_rad(sp.minneckang),
            p.neck + m,
            deg_to_rad(sp.maxneckang),
        );
        Ok(())
    }

    /// `(change_view width quality)` (`Player::change_view`), applied at once: a `see`
    /// still sent in this cycle already uses the new cone and interval (see
    /// [`crate::vision`]). No once-per-cycle limit. Returns `Ok(false)` when the server
    /// ignores the command: low quality after [`World::synch_see`].
    pub fn change_view(
        &mut self,
        id: PlayerId,
        width: ViewWidth,
        quality: ViewQuality,
    ) -> Result<bool, CommandError> {
        let p = self
            .players
            .get_mut(id.0)
            .ok_or(CommandError::NoSuchPlayer(id.0))?;
        if p.synch_see && quality == ViewQuality::Low {
            return Ok(false);
        }
        p.view = ViewMode { width, quality };
        p.counts.change_view = p.counts.change_view.wrapping_add(1);
        Ok(true)
    }

    /// `(synch_see)` (`Player::synch_see`): from now on the player gets at most one `see`
    /// per cycle, right after the step, every 1, 2 or 3 cycles for a narrow, normal or wide
    /// view, with cones of 60°, 120° and 180° by default
    /// ([`ViewMode::visible_angle`](crate::vision::ViewMode::visible_angle)); the quality
    /// becomes high, the width stays.
    pub fn synch_see(&mut self, id: PlayerId) -> Result<(), CommandError> {
        let p = self
            .players
            .get_mut(id.0)
            .ok_or(CommandError::NoSuchPlayer(id.0))?;
        p.synch_see = true;
        p.view.quality = ViewQuality::High;
        Ok(())
    }

    /// Sets a player's committed neck angle (degrees relative to the body, clipped to
    /// [`minneckang`, `maxneckang`]) with no command: for mirroring a state observed
    /// elsewhere, like [`World::set_player_state`]. Not a server operation.
    pub fn set_neck(&mut self, id: PlayerId, neck_deg: f64) -> Result<(), CommandError> {
        check_finite("set_neck", &[("neck", neck_deg)])?;
        let sp = &self.params;
        let p = self
            .players
            .get_mut(id.0)
            .ok_or(CommandError::NoSuchPlayer(id.0))?;
        p.neck = deg_to_rad(clip(sp.minneckang, neck_deg, sp.maxneckang));
        p.neck_next = p.neck;
        Ok(())
    }

    /// Sets the cycle counter (the time stamp of `see` and `sense_body`), for mirroring a
    /// server whose clock is elsewhere. Not a server operation; the physics never reads it.
    pub fn set_time(&mut self, time: u64) {
        self.time = time;
    }

    /// `(kick power dir)` (`Player::kick`). Returns whether the ball was kickable.
    ///
    /// Power is clipped to [`minpower`, `maxpower`] = [−100, 100] and the direction
    /// (degrees, relative to the body) to [`minmoment`, `maxmoment`]. A ball farther than
    /// the kickable area (1.085 m between centres) is not touched, but the kick still
    /// counts as the cycle's command. The effective power loses up to 25 % for a ball
    /// behind the body and up to 25 % for a ball at the edge of the kickable area; kick
    /// noise grows with the power, the ball's offset and its speed. The acceleration is
    /// added to the ball's and capped in the next step.
    pub fn kick(&mut self, id: PlayerId, power: f64, dir: f64) -> Result<bool, CommandError> {
        self.player_for_command(id, "kick", &[("power", power), ("dir", dir)])?;
        let sp = &self.params;
        let p = &mut self.players[id.0];
        let pt = &self.ptypes[p.side as usize];
        p.last_command = Some(CommandKind::Kick);
        p.last_kick = Some(self.time);
        let power = clip(sp.minpower, power, sp.maxpower);
        let dir = deg_to_rad(clip(sp.minmoment, dir, sp.maxmoment));
        let rel = self.ball.pos - p.pos;
        if rel.r2() > self.kickable_area * self.kickable_area {
            return Ok(false);
        }
        p.counts.kick = p.counts.kick.wrapping_add(1);
        // The kicker's skills have just asked for the same direction.
        let dir_diff = normalize_angle(rel.th_memo() - p.body).abs();
        let dist_ball = rel.r() - pt.player_size - sp.ball_size;
        let eff = power
            * pt.kick_power_rate
            * (1.0 - 0.25 * dir_diff / PI - 0.25 * dist_ball / pt.kickable_margin);
        let mut accel = Vec2::polar(eff, dir + p.body);
        let pos_rate = 0.5 + 0.25 * (dir_diff / PI + dist_ball / pt.kickable_margin);
        let speed_rate = 0.5 + 0.5 * (self.ball.vel.r() / (sp.ball_speed_max * sp.ball_decay));
        let kick_rand = pt.kick_rand
            * if sp.team_actuator_noise {
                match p.side {
                    Side::Left => sp.kick_rand_factor_l,
                    Side::Right => sp.kick_rand_factor_r,
                }
            } else {
                1.0
            };
        let max_rand = kick_rand * (power / sp.maxpower) * (pos_rate + speed_rate);
        accel += polar_noise(&mut self.rng, max_rand);
        self.ball.accel += accel;
        Ok(true)
    }

    /// Trainer `(move (ball) x y 0 vx vy)` (values beyond ±[`MAX_TRAINER_VALUE`] are
    /// refused): sets the ball's position and velocity and clears
    /// its pending acceleration (a kick already executed this cycle is lost). No collision
    /// check, as in the server.
    pub fn move_ball(&mut self, pos: Vec2, vel: Vec2) -> Result<(), CommandError> {
        check_trainer(
            "move_ball",
            &[("x", pos.x), ("y", pos.y), ("vx", vel.x), ("vy", vel.y)],
        )?;
        self.ball.pos = pos;
        self.ball.vel = vel;
        self.ball.accel = Vec2::ZERO;
        Ok(())
    }

    /// Trainer `(move (player T N) x y [body [vx vy]])`: sets the position and, when given,
    /// the body direction (degrees, clipped to [−180, 180]; both committed and pending) and
    /// the velocity. The pending acceleration is kept. Then the collision resolver runs at
    /// once, so a player moved onto the ball or another player is separated immediately
    /// (and the velocities of all that collided are multiplied by −0.1).
    pub fn move_player(
        &mut self,
        id: PlayerId,
        pos: Vec2,
        body_deg: Option<f64>,
        vel: Option<Vec2>,
    ) -> Result<(), CommandError> {
        let mut args = vec![("x", pos.x), ("y", pos.y)];
        if let Some(b) = body_deg {
            args.push(("body", b));
        }
        if let Some(v) = vel {
            args.push(("vx", v.x));
            args.push(("vy", v.y));
        }
        check_trainer("move_player", &args)?;
        let p = self
            .players
            .get_mut(id.0)
            .ok_or(CommandError::NoSuchPlayer(id.0))?;
        p.pos = pos;
        if let Some(b) = body_deg {
            p.body = deg_to_rad(clip(-180.0, b, 180.0));
            p.body_next = p.body;
        }
        if let Some(v) = vel {
            p.vel = v;
        }
        self.resolve_collisions();
        Ok(())
    }

    /// Sets a player's whole state at once, with no collision check: for mirroring a
    /// state observed elsewhere (a recording, a live server). Not a server operation. The
    /// body is given in degrees and clipped to [−180, 180]; the pending acceleration is
    /// cleared.
    pub fn set_player_state(&mut self, id: PlayerId, s: &PlayerState) -> Result<(), CommandError> {
        check_trainer(
            "set_player_state",
            &[
                ("x", s.pos.x),
                ("y", s.pos.y),
                ("vx", s.vel.x),
                ("vy", s.vel.y),
                ("body", s.body_deg),
                ("stamina", s.stamina),
                ("effort", s.effort),
                ("recovery", s.recovery),
                ("capacity", s.capacity),
            ],
        )?;
        let p = self
            .players
            .get_mut(id.0)
            .ok_or(CommandError::NoSuchPlayer(id.0))?;
        p.pos = s.pos;
        p.vel = s.vel;
        p.accel = Vec2::ZERO;
        p.body = deg_to_rad(clip(-180.0, s.body_deg, 180.0));
        p.body_next = p.body;
        p.stamina = s.stamina;
        p.effort = s.effort;
        p.recovery = s.recovery;
        p.capacity = s.capacity;
        Ok(())
    }

    /// Trainer `(recover)`: every player gets stamina_max, recovery 1 (`recover_init`),
    /// effort_max and the full stamina capacity, immediately.
    pub fn recover(&mut self) {
        for p in &mut self.players {
            p.stamina = self.params.stamina_max;
            p.recovery = self.params.recover_init;
            p.effort = self.ptypes[p.side as usize].effort_max;
            p.capacity = self.params.stamina_capacity;
        }
    }

    /// Runs one simulation step (cycle t → t+1) in `play_on` (`Stadium::step`): clear the
    /// command flags, move the ball and then each player (`MPObject::_inc`: acceleration
    /// cap, speed cap, body commit, motion noise, wind, goal posts, position, decay),
    /// resolve collisions, update every player's stamina.
    ///
    /// The server shuffles the moving objects before moving them; each move reads only its
    /// own object, so the order changes nothing but which random number goes where, and
    /// this simulator moves them in a fixed order.
    pub fn step(&mut self) {
        self.ball.collided = false;

        let consts = &self.consts;
        let ball = &mut self.ball;
        inc(
            &mut ball.pos,
            &mut ball.vel,
            &mut ball.accel,
            &consts.ball,
            &self.wind,
            &mut self.rng,
        );
        for p in &mut self.players {
            let motion = &consts.players[p.side as usize][usize::from(p.pos.y < 0.0)];
            // `Player::resetCommandFlags` (reads nothing the moves change, so it can share
            // this loop).
            if !p.command_done {
                p.last_command = None;
            }
            p.command_done = false;
            p.neck_done = false;
            p.collided_ball = false;
            p.collided_player = false;
            // `Player::updateAngle`, inside `_inc` after the caps; it reads nothing the
            // caps change, so committing first is the same.
            p.body = p.body_next;
            p.neck = p.neck_next;
            inc(
                &mut p.pos,
                &mut p.vel,
                &mut p.accel,
                motion,
                &self.wind,
                &mut self.rng,
            );
        }
        self.resolve_collisions();
        for p in &mut self.players {
            update_stamina(p, &self.params, &self.ptypes[p.side as usize], &self.consts);
        }
        self.time += 1;
    }

    /// `Stadium::collisions` for `play_on`: up to 10 passes; in each, every overlapping
    /// ball–player pair (players in the order left 1…11, right 1…11) and then every
    /// overlapping player pair proposes positions for both objects, and each object moves
    /// to the mean of its proposals. Afterwards every object that collided has its velocity
    /// multiplied by −0.1 once.
    #[inline]
    fn resolve_collisions(&mut self) {
        if self.any_overlap() {
            self.separate();
        }
    }

    /// [`World::resolve_collisions`] once some pair overlaps.
    #[inline(never)]
    fn separate(&mut self) {
        let time = self.time;
        let ball_r = self.params.ball_size;
        let player_r = self.ptypes[0].player_size;
        let mut ball_collided = false;
        let mut any_player_collided = false;
        for _pass in 0..10 {
            let mut ball_sum = Vec2::ZERO;
            let mut ball_count = 0u32;
            let mut found = false;
            for &i in &self.order {
                let p = &mut self.players[i];
                if overlap(self.ball.pos, p.pos, ball_r + player_r) {
                    let (pb, pp) =
                        collision_pos(self.ball.pos, p.pos, ball_r, player_r, &mut self.rng);
                    ball_sum += pb;
                    ball_count += 1;
                    p.coll_sum += pp;
                    p.coll_count += 1;
                    p.collided_ball = true;
                    p.touched(TOUCH_BALL, time);
                    found = true;
                }
            }
            for a in 0..self.order.len() {
                for b in (a + 1)..self.order.len() {
                    let (ia, ib) = (self.order[a], self.order[b]);
                    let (pa, pb) = (self.players[ia].pos, self.players[ib].pos);
                    if overlap(pa, pb, player_r + player_r) {
                        let (na, nb) = collision_pos(pa, pb, player_r, player_r, &mut self.rng);
                        for (i, np) in [(ia, na), (ib, nb)] {
                            let p = &mut self.players[i];
                            p.coll_sum += np;
                            p.coll_count += 1;
                            p.collided_player = true;
                            p.touched(TOUCH_PLAYER, time);
                        }
                        found = true;
                    }
                }
            }
            if !found {
                break;
            }
            if ball_count > 0 {
                self.ball.pos = ball_sum / f64::from(ball_count);
                ball_collided = true;
            }
            for p in &mut self.players {
                if p.coll_count > 0 {
                    p.pos = p.coll_sum / f64::from(p.coll_count);
                    any_player_collided = true;
                }
                p.coll_sum = Vec2::ZERO;
                p.coll_count = 0;
            }
        }
        if ball_collided {
            self.ball.vel *= COLLISION_VELOCITY_FACTOR;
            self.ball.collided = true;
        }
        if any_player_collided {
            for p in &mut self.players {
                if p.collided_ball || p.collided_player {
                    p.vel *= COLLISION_VELOCITY_FACTOR;
                }
            }
        }
    }
}

/// Largest magnitude accepted for a position or velocity set by the trainer (m, m/cycle):
/// far beyond any pitch, small enough that squares stay finite.
pub const MAX_TRAINER_VALUE: f64 = 1.0e6;

impl<R: Rng> World<R> {
    /// True when some ball–player or player–player pair overlaps (the resolver's first
    /// test, without its bookkeeping).
    #[inline]
    fn any_overlap(&self) -> bool {
        let player_size = self.ptypes[0].player_size;
        let ball_reach = self.params.ball_size + player_size;
        let player_reach = player_size + player_size;
        let ps = &self.players;
        for (i, a) in ps.iter().enumerate() {
            if overlap(self.ball.pos, a.pos, ball_reach) {
                return true;
            }
            if ps[i + 1..]
                .iter()
                .any(|b| overlap(a.pos, b.pos, player_reach))
            {
                return true;
            }
        }
        false
    }
}

fn check_finite(command: &'static str, args: &[(&'static str, f64)]) -> Result<(), CommandError> {
    for &(argument, value) in args {
        if !value.is_finite() {
            return Err(CommandError::NonFinite {
                command,
                argument,
                value,
            });
        }
    }
    Ok(())
}

fn check_trainer(command: &'static str, args: &[(&'static str, f64)]) -> Result<(), CommandError> {
    check_finite(command, args)?;
    for &(argument, value) in args {
        if value.abs() > MAX_TRAINER_VALUE && argument != "body" {
            return Err(CommandError::TooLarge {
                command,
                argument,
                value,
                limit: MAX_TRAINER_VALUE,
            });
        }
    }
    Ok(())
}

/// `|a − b| < reach`, the server's overlap test, with a cheap rejection of far pairs first.
#[inline]
fn overlap(a: Vec2, b: Vec2, reach: f64) -> bool {
    let d = a - b;
    if d.x.abs() >= reach || d.y.abs() >= reach {
        return false;
    }
    d.r() < reach
}

fn player_randp(sp: &ServerParams, side: Side) -> f64 {
    if sp.team_actuator_noise {
        sp.player_rand
            * match side {
                Side::Left => sp.prand_factor_l,
                Side::Right => sp.prand_factor_r,
            }
    } else {
        sp.player_rand
    }
}

/// `Stadium::calcCollisionPos`: both objects end symmetrically about their midpoint, just
/// over `ra + rb` apart, on the line through their centres (a random line if they
/// coincide).
fn collision_pos<R: Rng + ?Sized>(
    pa: Vec2,
    pb: Vec2,
    ra: f64,
    rb: f64,
    rng: &mut R,
) -> (Vec2, Vec2) {
    let m = (pa + pb) / 2.0;
    let mut ea = pa - m;
    let mut eb = pb - m;
    let len = (ra + rb) / 2.0 + EPS;
    if ea.r() < EPS && eb.r() < EPS {
        let a = drand(rng, -PI, PI);
        ea = Vec2::polar(len, a);
        eb = -ea;
    } else {
        ea = ea.with_length(len);
        eb = eb.with_length(len);
    }
    let min2 = (ra + rb) * (ra + rb);
    let mut tries = 0;
    while ((m + ea) - (m + eb)).r2() < min2 && tries < 10 {
        ea *= 1.0001;
        eb *= 1.0001;
        tries += 1;
    }
    (m + ea, m + eb)
}

/// `MPObject::_inc` for one object (the body commit of players is done by the caller).
#[inline(always)]
fn inc<R: Rng + ?Sized>(
    pos: &mut Vec2,
    vel: &mut Vec2,
    accel: &mut Vec2,
    m: &Motion,
    wind: &Wind,
    rng: &mut R,
) {
    // The server caps and adds only a non-zero acceleration. Adding a zero one changes
    // nothing (at most the sign of a zero component), so only the speed cap, which must
    // not clip a speed that earlier noise pushed over the cap, depends on the test; written
    // this way, the unpredictable "did this player dash?" costs no branch.
    let accelerated = !accel.is_zero();
    // `|a| > max` tested on squares: the two tests can only disagree within an ulp of the
    // cap, where the scale factor is 1 to within an ulp as well.
    let a2 = accel.r2();
    if a2 > m.max_accel2 {
        *accel *= m.max_accel / a2.sqrt();
    }
    *vel += *accel;
    let mut s2 = vel.r2();
    if accelerated && s2 > m.max_speed2 {
        *vel *= m.max_speed / s2.sqrt();
        s2 = vel.r2();
    }
    if m.randp > 0.0 {
        *vel += speed_noise(rng, m.randp, s2);
    }
    if wind.rand >= EPS {
        let speed = vel.r();
        let w = m.weight * WIND_WEIGHT;
        let wx = speed * (wind.vector.x + drand(rng, -wind.rand, wind.rand)) / w;
        let wy = speed * (wind.vector.y + drand(rng, -wind.rand, wind.rand)) / w;
        *vel += Vec2::new(wx, wy);
    }
    let new_pos = goal_posts(pos, vel, m, rng);
    *pos = new_pos;
    *vel *= m.decay;
    *accel = Vec2::ZERO;
}

/// A post as a circle grown by the object's radius (`nearestPost`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Circle {
    c: Vec2,
    r: f64,
}

fn nearest_post(pos: Vec2, size: f64) -> Circle {
    let x = PITCH_LENGTH * 0.5 - GOAL_POST_RADIUS;
    let y = GOAL_WIDTH * 0.5 + GOAL_POST_RADIUS;
    let c = Vec2::new(
        if pos.x > 0.0 { x } else { -x },
        if pos.y > 0.0 { y } else { -y },
    );
    Circle {
        c,
        r: GOAL_POST_RADIUS + size,
    }
}

/// Goal-post handling of `MPObject::_inc`: pushes an object out of a post it overlaps
/// (reflecting the velocity component towards the post), then cuts a path that would cross
/// a post at the contact point and reflects the rest elastically. Returns the new position
/// (before decay); `vel` gets the new direction. Far from the goals this is `pos + vel`.
#[inline(always)]
fn goal_posts<R: Rng + ?Sized>(pos: &mut Vec2, vel: &mut Vec2, m: &Motion, rng: &mut R) -> Vec2 {
    // Fast path: a step that stays clear of the posts' x band cannot touch a post (every
    // test of the slow path needs a point within the grown post circle).
    let end = *pos + *vel;
    if pos.x.abs() < m.post_band && end.x.abs() < m.post_band {
        return end;
    }
    goal_posts_near(pos, vel, m.size, rng)
}

/// The goal-post handling of a step that comes near a post's x band.
#[cold]
#[inline(never)]
fn goal_posts_near<R: Rng + ?Sized>(
    pos: &mut Vec2,
    vel: &mut Vec2,
    size: f64,
    rng: &mut R,
) -> Vec2 {
    // Bounded loops: the server's are unbounded, but each pass moves the object out.
    const MAX_PASSES: usize = 32;
    let mut post = nearest_post(*pos, size);
    let mut passes = 0;
    while (*pos - post.c).r() < post.r && passes < MAX_PASSES {
        passes += 1;
        let mut diff = *pos - post.c;
        if diff.is_zero() {
            diff = Vec2::polar(post.r, drand(rng, -PI, PI));
        } else {
            diff = diff.with_length(post.r);
        }
        *pos = post.c + diff;
        let mut grow = 0;
        while (*pos - post.c).r() < post.r && grow < MAX_PASSES {
            diff = diff.with_length(diff.r() * 1.01);
            *pos = post.c + diff;
            grow += 1;
        }
        if !vel.is_zero() {
            let to_centre = (post.c - *pos).th();
            let mut v = vel.rotated(-to_centre);
            v.x = -v.x;
            *vel = v.rotated(to_centre);
        }
        post = nearest_post(*pos, size);
    }

    let mut new_pos = *pos + *vel;
    let mut second_post = nearest_post(new_pos, size);
    passes = 0;
    while *pos != new_pos && passes < MAX_PASSES {
        let hit = match intersect(*pos, new_pos, post) {
            Some(p) => Some((p, post)),
            None if post != second_post => {
                intersect(*pos, new_pos, second_post).map(|p| (p, second_post))
            }
            None => None,
        };
        let Some((inter, circle)) = hit else { break };
        passes += 1;
        *pos = inter;
        let to_centre = (circle.c - *pos).th();
        let mut rem = (new_pos - *pos).rotated(-to_centre);
        rem.x = -rem.x;
        let rem = rem.rotated(to_centre);
        new_pos = *pos + rem;
        post = nearest_post(*pos, size);
        second_post = nearest_post(new_pos, size);
        *vel = Vec2::polar(vel.r(), rem.th());
    }
    new_pos
}

/// Is `p` inside the axis-aligned box spanned by `begin` and `end` (`PVector::between`)?
fn between(p: Vec2, begin: Vec2, end: Vec2) -> bool {
    let (begin, end) = if begin.x > end.x {
        (end, begin)
    } else {
        (begin, end)
    };
    if begin.x <= p.x && p.x <= end.x {
        if begin.y < end.y {
            begin.y <= p.y && p.y <= end.y
        } else {
            begin.y >= p.y && p.y >= end.y
        }
    } else {
        false
    }
}

/// First intersection of the segment `begin → end` with a circle, if the segment enters
/// it (the anonymous `intersect` of `src/object.cpp`).
fn intersect(begin: Vec2, end: Vec2, circle: Circle) -> Option<Vec2> {
    if begin == end {
        return None;
    }
    if (begin - end).r() < (begin - circle.c).r() - circle.r {
        return None; // cannot reach the circle
    }
    let b = begin - circle.c;
    let e = end - circle.c;
    let dx = e.x - b.x;
    let dy = e.y - b.y;
    let dr = (dx * dx + dy * dy).sqrt();
    let d = b.x * e.y - e.x * b.y;
    let disc = circle.r * circle.r * dr * dr - d * d;
    if disc <= 0.0 {
        return None; // misses or touches
    }
    let sq = disc.sqrt();
    let dr2 = dr * dr;
    let x1 = (d * dy + dx * sq) / dr2;
    let x2 = (d * dy - dx * sq) / dr2;
    let y1 = (-d * dx + dy.abs() * sq) / dr2;
    let y2 = (-d * dx - dy.abs() * sq) / dr2;
    let (first, second) = if dy < 0.0 {
        (Vec2::new(x2, y1), Vec2::new(x1, y2))
    } else {
        (Vec2::new(x1, y1), Vec2::new(x2, y2))
    };
    let first_in = between(first, b, e);
    let second_in = between(second, b, e);
    let (inter, other) = match (first_in, second_in) {
        (false, false) => return None,
        (false, true) => (second, first),
        (true, false) => (first, second),
        (true, true) => {
            if (b - first).r() < (b - second).r() {
                (first, second)
            } else {
                (second, first)
            }
        }
    };
    if inter == b && !between(other, b, e) {
        return None; // tangent and moving away
    }
    Some(inter + circle.c)
}

/// `Player::updateStamina` (recovery, effort, stamina, capacity), once per step.
#[inline]
fn update_stamina(p: &mut Player, sp: &ServerParams, pt: &PlayerType, c: &StepConstants) {
    let s = p.stamina;
    if s <= c.recover_dec_stamina {
        if p.recovery > sp.recover_min {
            p.recovery -= sp.recover_dec;
        }
        if p.recovery < sp.recover_min {
            p.recovery = sp.recover_min;
        }
    }
    if s <= c.effort_dec_stamina {
        if p.effort > pt.effort_min {
            p.effort -= sp.effort_dec;
        }
        if p.effort < pt.effort_min {
            p.effort = pt.effort_min;
        }
    }
    if s >= c.effort_inc_stamina && p.effort < pt.effort_max {
        p.effort = min(p.effort + sp.effort_inc, pt.effort_max);
    }
    let mut inc = min(p.recovery * pt.stamina_inc_max, sp.stamina_max - s);
    if sp.stamina_capacity >= 0.0 {
        inc = min(inc, p.capacity);
    }
    p.stamina = min(s + inc, sp.stamina_max);
    if sp.stamina_capacity >= 0.0 {
        p.capacity = max(p.capacity - inc, 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    fn quiet() -> World<Pcg64Mcg> {
        World::new(ServerParams::noiseless(), Pcg64Mcg::seed_from_u64(1)).unwrap()
    }

    #[test]
    fn bad_command_values_are_rejected_and_leave_state_alone() {
        let mut w = quiet();
        let id = w
            .add_player(Side::Left, 1, Vec2::new(0.0, 0.0), 0.0)
            .unwrap();
        let before = w.player(id).unwrap().clone();
        for r in [
            w.dash(id, f64::NAN, 0.0),
            w.dash(id, 100.0, f64::INFINITY),
            w.turn(id, f64::NEG_INFINITY),
            w.kick(id, f64::NAN, 0.0).map(|_| ()),
            w.move_ball(Vec2::new(f64::NAN, 0.0), Vec2::ZERO),
            w.move_player(id, Vec2::new(0.0, 1.0), Some(f64::NAN), None),
        ] {
            assert!(matches!(r, Err(CommandError::NonFinite { .. })), "{r:?}");
        }
        assert_eq!(w.player(id).unwrap(), &before);
        assert!(
            !w.player(id).unwrap().acted(),
            "a refused command is not the cycle's command"
        );
        assert_eq!(
            w.dash(PlayerId(9), 1.0, 0.0),
            Err(CommandError::NoSuchPlayer(9))
        );
        assert!(matches!(
            w.add_player(Side::Left, 1, Vec2::ZERO, 0.0),
            Err(CommandError::DuplicatePlayer { .. })
        ));
        assert_eq!(
            w.add_player(Side::Right, 12, Vec2::ZERO, 0.0),
            Err(CommandError::BadUniformNumber(12))
        );
    }

    #[test]
    fn a_team_player_type_moves_that_team_only() {
        let mut w = quiet();
        let l = w
            .add_player(Side::Left, 1, Vec2::new(0.0, 5.0), 0.0)
            .unwrap();
        let r = w
            .add_player(Side::Right, 1, Vec2::new(0.0, 10.0), 0.0)
            .unwrap();
        let d = w.params().default_player_type();
        let fast = PlayerType {
            player_speed_max: 1.2,
            dash_power_rate: 0.0072,
            effort_max: 0.9,
            ..d.clone()
        };
        w.set_team_player_type(Side::Right, fast.clone()).unwrap();
        assert_eq!(w.team_player_type(Side::Left), &d);
        assert_eq!(w.team_player_type(Side::Right), &fast);
        assert_eq!(w.player(r).unwrap().effort(), 0.9);
        for _ in 0..30 {
            w.dash(l, 100.0, 0.0).unwrap();
            w.dash(r, 100.0, 0.0).unwrap();
            w.step();
        }
        // Steady state: effort * 100 * dash_power_rate / (1 - decay) before the decay.
        let (vl, vr) = (w.player(l).unwrap().vel().x, w.player(r).unwrap().vel().x);
        assert!((vl - 0.4 * 0.6 / 0.6).abs() < 1e-6, "{vl}");
        assert!((vr - 0.4 * 0.9 * 0.72 / 0.6).abs() < 1e-6, "{vr}");
        w.recover();
        assert_eq!(w.player(l).unwrap().effort(), 1.0);
        assert_eq!(w.player(r).unwrap().effort(), 0.9);
        for bad in [
            PlayerType {
                player_size: 0.4,
                ..d.clone()
            },
            PlayerType {
                kickable_margin: 0.8,
                ..d.clone()
            },
            PlayerType {
                player_decay: f64::NAN,
                ..d.clone()
            },
        ] {
            assert!(w.set_team_player_type(Side::Left, bad).is_err());
        }
        assert_eq!(
            w.team_player_type(Side::Left),
            &d,
            "a refused type changes nothing"
        );
    }

    #[test]
    fn one_main_command_per_cycle() {
        let mut w = quiet();
        let id = w.add_player(Side::Left, 1, Vec2::ZERO, 0.0).unwrap();
        w.dash(id, 100.0, 0.0).unwrap();
        assert_eq!(w.turn(id, 90.0), Err(CommandError::AlreadyActed(0)));
        w.step();
        assert_eq!(
            w.player(id).unwrap().last_command(),
            Some(CommandKind::Dash)
        );
        assert!(
            (w.player(id).unwrap().body()).abs() < 1e-12,
            "the ignored turn did nothing"
        );
        w.turn(id, 90.0).unwrap();
        w.step();
        assert_eq!(
            w.player(id).unwrap().last_command(),
            Some(CommandKind::Turn)
        );
        w.step();
        assert_eq!(w.player(id).unwrap().last_command(), None);
    }

    /// (power, dir) → (expected acceleration along x, along y, stamina after the dash).
    #[test]
    fn dash_clamps_rounds_and_rates_like_the_server() {
        let cases: &[(f64, f64, f64, f64, f64)] = &[
            (100.0, 0.0, 0.6, 0.0, 7900.0),
            (150.0, 0.0, 0.6, 0.0, 7900.0),     // power clipped to 100
            (-100.0, 0.0, -0.6, 0.0, 7800.0),   // back dash, full rate, double cost
            (100.0, 180.0, -0.36, 0.0, 7900.0), // back_dash_rate 0.6
            (100.0, 90.0, 0.0, 0.24, 7900.0),   // side_dash_rate 0.4
            (100.0, 20.0, 0.6, 0.0, 7900.0),    // rounded to 0
            (100.0, 22.5, 0.6, 0.0, 7900.0),    // 0.5 rounds to even: 0
            (100.0, 67.5, 0.0, 0.24, 7900.0),   // 1.5 rounds to even: 90
            (100.0, 400.0, -0.36, 0.0, 7900.0), // clipped to 180
        ];
        for &(power, dir, ax, ay, stamina) in cases {
            let mut w = quiet();
            let id = w
                .add_player(Side::Left, 1, Vec2::new(0.0, 5.0), 0.0)
                .unwrap();
            w.dash(id, power, dir).unwrap();
            let p = w.player(id).unwrap();
            let a = p.pending_accel();
            assert!(
                (a.x - ax).abs() < 1e-9 && (a.y - ay).abs() < 1e-9,
                "{power} {dir}: {a:?}"
            );
            assert!(
                (p.stamina() - stamina).abs() < 1e-9,
                "{power} {dir}: {}",
                p.stamina()
            );
        }
    }

    #[test]
    fn dash_overdraw_delivers_only_what_stamina_allows() {
        let mut w = quiet();
        let id = w
            .add_player(Side::Left, 1, Vec2::new(0.0, 5.0), 0.0)
            .unwrap();
        let s = PlayerState {
            pos: Vec2::new(0.0, 5.0),
            vel: Vec2::ZERO,
            body_deg: 0.0,
            stamina: 10.0,
            effort: 1.0,
            recovery: 1.0,
            capacity: 1000.0,
        };
        w.set_player_state(id, &s).unwrap();
        w.dash(id, 100.0, 0.0).unwrap();
        let p = w.player(id).unwrap();
        assert_eq!(p.stamina(), 0.0);
        assert!((p.pending_accel().x - 60.0 * 0.006).abs() < 1e-12); // 10 + 50 extra
        w.step();
        assert!((w.player(id).unwrap().stamina() - 45.0 * 0.998).abs() < 1e-9);
    }

    #[test]
    fn turn_slows_with_speed_and_is_clipped() {
        for (speed, moment, expected) in [
            (0.0, 90.0, 90.0),
            (0.0, 300.0, 180.0),
            (0.24, 180.0, 81.818_181_818),
            (0.4, 180.0, 60.0),
            (1.0, 180.0, 30.0),
        ] {
            let mut w = quiet();
            let id = w
                .add_player(Side::Left, 1, Vec2::new(0.0, 5.0), 0.0)
                .unwrap();
            w.move_player(id, Vec2::new(0.0, 5.0), None, Some(Vec2::new(speed, 0.0)))
                .unwrap();
            w.turn(id, moment).unwrap();
            w.step();
            let p = w.player(id).unwrap();
            assert!(
                (p.body_deg() - expected).abs() < 1e-6,
                "{speed} {moment}: {}",
                p.body_deg()
            );
            assert!(
                p.vel().y.abs() < 1e-15,
                "turning never rotates the velocity"
            );
        }
    }

    #[test]
    fn turn_neck_is_clipped_committed_next_step_and_independent() {
        let mut w = quiet();
        let id = w
            .add_player(Side::Left, 1, Vec2::new(0.0, 5.0), 0.0)
            .unwrap();
        w.turn(id, 30.0).unwrap();
        w.turn_neck(id, 200.0).unwrap(); // moment clipped to 180, angle to 90
        assert_eq!(w.turn_neck(id, 10.0), Err(CommandError::AlreadyActed(0)));
        assert_eq!(
            w.player(id).unwrap().neck(),
            0.0,
            "committed only by the step"
        );
        w.step();
        let p = w.player(id).unwrap();
        assert!((p.neck_deg() - 90.0).abs() < 1e-9);
        assert!((p.body_deg() - 30.0).abs() < 1e-9);
        w.turn_neck(id, -120.0).unwrap();
        w.step();
        assert!((w.player(id).unwrap().neck_deg() + 30.0).abs() < 1e-9);
    }

    #[test]
    fn kick_out_of_reach_has_no_effect_but_counts() {
        let mut w = quiet();
        let id = w
            .add_player(Side::Left, 1, Vec2::new(-10.0, 0.0), 0.0)
            .unwrap();
        w.move_ball(Vec2::new(-10.0 + 1.09, 0.0), Vec2::ZERO)
            .unwrap();
        assert_eq!(w.kick(id, 100.0, 0.0), Ok(false));
        assert!(w.player(id).unwrap().acted());
        w.step();
        assert_eq!(w.ball().pos(), Vec2::new(-10.0 + 1.09, 0.0));
    }

    #[test]
    fn ball_speed_cap_only_with_acceleration() {
        let mut w = quiet();
        let id = w
            .add_player(Side::Left, 1, Vec2::new(0.0, 10.0), 0.0)
            .unwrap();
        w.move_ball(Vec2::new(0.0, 0.0), Vec2::new(3.5, 0.0))
            .unwrap();
        w.step();
        assert!((w.ball().pos().x - 3.5).abs() < 1e-12, "no kick: no cap");
        // A tiny kick makes the cap bind: |v + a| <= 3.0.
        w.move_ball(Vec2::new(0.5, 10.0), Vec2::new(3.5, 0.0))
            .unwrap();
        w.kick(id, 1.0, 0.0).unwrap();
        w.step();
        assert!(
            (w.ball().pos().x - 3.5).abs() < 1e-12,
            "capped at 3.0: {:?}",
            w.ball().pos()
        );
        assert!((w.ball().vel().x - 3.0 * 0.94).abs() < 1e-12);
    }

    #[test]
    fn moving_a_player_onto_the_ball_separates_them_at_once() {
        let mut w = quiet();
        let id = w
            .add_player(Side::Left, 1, Vec2::new(-20.0, 0.0), 0.0)
            .unwrap();
        w.move_ball(Vec2::new(0.0, 0.0), Vec2::ZERO).unwrap();
        w.move_player(id, Vec2::new(0.1, 0.0), None, Some(Vec2::new(0.5, 0.0)))
            .unwrap();
        let d = w.ball().pos().distance(w.player(id).unwrap().pos());
        assert!(d >= 0.385, "separated: {d}");
        assert!(
            (w.player(id).unwrap().vel().x + 0.05).abs() < 1e-12,
            "velocity x -0.1"
        );
        assert!(w.player(id).unwrap().collided_with_ball());
    }

    #[test]
    fn coincident_players_separate_in_some_direction() {
        let mut w = quiet();
        let a = w
            .add_player(Side::Left, 1, Vec2::new(5.0, 5.0), 0.0)
            .unwrap();
        let b = w
            .add_player(Side::Right, 1, Vec2::new(-5.0, 5.0), 0.0)
            .unwrap();
        w.move_player(b, Vec2::new(5.0, 5.0), None, None).unwrap();
        let d = w
            .player(a)
            .unwrap()
            .pos()
            .distance(w.player(b).unwrap().pos());
        assert!(d >= 0.6, "{d}");
    }

    #[test]
    fn ball_bounces_off_a_goal_post() {
        let mut w = quiet();
        // Rolling straight at the post centre (52.44, 7.07) from the left.
        w.move_ball(Vec2::new(51.0, 7.07), Vec2::new(2.0, 0.0))
            .unwrap();
        w.step();
        let b = w.ball();
        assert!(
            b.pos().x < 52.44 - 0.06 - 0.085 + 1e-9,
            "stopped at the post: {:?}",
            b.pos()
        );
        assert!(b.vel().x < 0.0, "reflected: {:?}", b.vel());
        assert!((b.vel().r() - 2.0 * 0.94).abs() < 1e-9, "elastic");
    }

    #[test]
    fn stamina_capacity_limits_recovery() {
        let params = ServerParams {
            stamina_capacity: 100.0,
            ..ServerParams::noiseless()
        };
        let mut w = World::new(params, Pcg64Mcg::seed_from_u64(3)).unwrap();
        let id = w
            .add_player(Side::Left, 1, Vec2::new(0.0, 5.0), 0.0)
            .unwrap();
        for _ in 0..5 {
            w.dash(id, 100.0, 0.0).unwrap();
            w.step();
        }
        let p = w.player(id).unwrap();
        // 5 dashes cost 500; 45 recovered per cycle until the 100 of capacity ran out.
        assert!(
            (p.stamina() - (8000.0 - 500.0 + 100.0)).abs() < 1e-9,
            "{}",
            p.stamina()
        );
        assert_eq!(p.capacity(), 0.0);
        w.recover();
        assert_eq!(w.player(id).unwrap().capacity(), 100.0);
        assert_eq!(w.player(id).unwrap().stamina(), 8000.0);
    }

    #[test]
    fn noise_moves_a_rolling_ball_and_only_then() {
        let mut w = World::new(ServerParams::default(), Pcg64Mcg::seed_from_u64(5)).unwrap();
        w.move_ball(Vec2::new(0.0, 0.0), Vec2::ZERO).unwrap();
        w.step();
        assert_eq!(w.ball().pos(), Vec2::ZERO, "a still ball gets no noise");
        w.move_ball(Vec2::new(0.0, 0.0), Vec2::new(2.0, 0.0))
            .unwrap();
        w.step();
        let p = w.ball().pos();
        assert!(p != Vec2::new(2.0, 0.0));
        assert!(p.distance(Vec2::new(2.0, 0.0)) <= 0.05 * 2.0 + 1e-12);
    }

    #[test]
    fn round_half_even_is_rint() {
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        let ties = [
            -4.5, -3.5, -2.5, -1.5, -0.5, 0.5, 1.5, 2.5, 3.5, 4.5, 4.0, -4.0,
        ];
        let specials = [
            0.0,
            -0.0,
            0.49999999999999994,
            -0.49999999999999994,
            1e300,
            -1e300,
        ];
        let random = (0..10_000).map(|_| rng.random_range(-1e6..1e6));
        for x in ties.into_iter().chain(specials).chain(random) {
            let (got, want) = (round_half_even(x), x.round_ties_even());
            assert_eq!(got.to_bits(), want.to_bits(), "{x}");
        }
    }

    #[test]
    fn noise_has_uniform_length_and_direction() {
        // polar(U(0, max), U(−π, π)): the length is uniform on [0, max] and the direction
        // uniform; checked on the moments of 40,000 draws (standard errors ≈ 0.0015–0.004).
        let mut rng = Pcg64Mcg::seed_from_u64(9);
        let n = 40_000;
        let (mut len, mut len2, mut c, mut s, mut c2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let v = if i % 2 == 0 {
                polar_noise(&mut rng, 2.0)
            } else {
                speed_noise(&mut rng, 0.5, 16.0) // max = 0.5 · 4
            };
            let (r, a) = (v.r() / 2.0, v.th());
            assert!(r <= 1.0 + 1e-12);
            len += r;
            len2 += r * r;
            c += a.cos();
            s += a.sin();
            c2 += (2.0 * a).cos();
        }
        let n = f64::from(n);
        assert!((len / n - 0.5).abs() < 0.01, "mean length {}", len / n);
        assert!(
            (len2 / n - 1.0 / 3.0).abs() < 0.01,
            "mean square {}",
            len2 / n
        );
        for m in [c / n, s / n, c2 / n] {
            assert!(m.abs() < 0.02, "direction moment {m}");
        }
        // Below EPS the server's drand returns the midpoint: the length is exactly max / 2.
        let tiny = polar_noise(&mut rng, 1e-11);
        assert!((tiny.r() - 0.5e-11).abs() < 1e-24);
        assert_eq!(speed_noise(&mut rng, 0.1, 0.0), Vec2::ZERO);
    }
}
