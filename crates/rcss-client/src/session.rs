//! [`Session`]: two players and a trainer driven in lock step through synch-mode cycles.
//!
//! # Driving a cycle
//! ```no_run
//! use rcss_client::{PlayerCommand, Session, SessionConfig, TrainerCommand};
//! let mut s = Session::connect(&SessionConfig::new("127.0.0.1", 6000))?; // time-0 think phase
//! s.kick_off()?;                                  // (change_mode play_on), (done) ×3
//! for _ in 0..100 {
//!     let cycle = s.wait_cycle()?;                // left, right, trainer: … (think)
//!     let _ball = cycle.trainer.require_see_global()?.ball;
//!     // trainer commands first: each waits for its (ok …)
//!     s.trainer.command(&TrainerCommand::Recover)?;
//!     // then at most one main command per player (never acknowledged)
//!     s.left.send(&PlayerCommand::Dash { power: 80.0, direction: None })?;
//!     s.right.send(&PlayerCommand::Turn { moment: 30.0 })?;
//!     s.done()?;                                  // (done) ×3: the server steps to t+1
//! }
//! # Ok::<(), rcss_client::ClientError>(())
//! ```
//!
//! The order across the three sockets is the server's: in each cycle it sends
//! `sense_body` + `fullstate` to each player, then `see_global` to the trainer, then
//! `(think)` to the left player, the right player and the trainer. The sockets buffer
//! independently, so reading left, right, trainer in turn is safe; a `see` that arrives
//! after `(done)` lands in the next cycle's [`crate::PlayerCycle::see`]. The server steps
//! only when all three sent `(done)` (or after its ~1.25 s step timeout), so a command
//! sent after `done` counts for the next cycle.

use serde::{Deserialize, Serialize};

use crate::client::{
    PlayerClient, PlayerConfig, PlayerCycle, Timeouts, TrainerClient, TrainerConfig, TrainerCycle,
};
use crate::command::{PlayerInit, TrainerCommand};
use crate::error::ClientError;
use crate::params::Requirements;
use crate::protocol::PlayMode;

/// Most time-0 cycles [`Session::connect`] serves before giving up.
pub const MAX_CONNECT_CYCLES: u32 = 1_000;

/// How a [`Session`] connects.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SessionConfig {
    /// Server host.
    pub host: String,
    /// Player port (the trainer uses `trainer_port`).
    pub player_port: u16,
    /// Trainer (coach) port, usually `player_port + 1`.
    pub trainer_port: u16,
    /// Protocol version of all three clients (9 and 14 tested).
    pub version: u32,
    /// Team name of the left player (the first to connect).
    pub left_team: String,
    /// Team name of the right player.
    pub right_team: String,
    /// Turn the trainer's ear on (to receive `hear`).
    pub ear: bool,
    /// Complete time-0 cycles with all three clients to run before [`Session::connect`]
    /// returns (0: return in the first one).
    pub warmup_cycles: u32,
    /// Waits of every client.
    pub timeouts: Timeouts,
    /// What the server's configuration must provide.
    pub requirements: Requirements,
}

impl SessionConfig {
    /// Protocol 14, teams `L` and `R`, trainer on `player_port + 1`, ear off, no warm-up,
    /// default timeouts and requirements.
    #[must_use]
    pub fn new(host: &str, player_port: u16) -> SessionConfig {
        SessionConfig {
            host: host.to_owned(),
            player_port,
            trainer_port: player_port.wrapping_add(1),
            version: 14,
            left_team: "L".to_owned(),
            right_team: "R".to_owned(),
            ear: false,
            warmup_cycles: 0,
            timeouts: Timeouts::default(),
            requirements: Requirements::default(),
        }
    }

    fn player(&self, team: &str) -> PlayerConfig {
        PlayerConfig {
            host: self.host.clone(),
            port: self.player_port,
            init: PlayerInit {
                team: team.to_owned(),
                version: self.version,
                goalie: false,
            },
            timeouts: self.timeouts,
            requirements: self.requirements,
        }
    }
}

/// One synch-mode cycle as the three clients saw it.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    /// The cycle (equal for the three clients).
    pub time: u32,
    /// The left player's messages.
    pub left: PlayerCycle,
    /// The right player's messages.
    pub right: PlayerCycle,
    /// The trainer's messages.
    pub trainer: TrainerCycle,
}

/// Two players and a trainer of one server.
#[derive(Debug)]
pub struct Session {
    /// The trainer (eye on).
    pub trainer: TrainerClient,
    /// The first player to connect (normally side `l`).
    pub left: PlayerClient,
    /// The second player (normally side `r`).
    pub right: PlayerClient,
}

impl Session {
    /// Connects the trainer (`init`, `(eye on)`, optionally `(ear on)`), then the left
    /// and the right player, then answers the time-0 cycles with `(done)` until
    /// `warmup_cycles + 1` cycles included all three clients. It returns inside the think
    /// phase of that last cycle: call [`Session::kick_off`] (or send trainer commands and
    /// [`Session::done`]).
    ///
    /// At time 0 not every client takes part in every cycle (a player joins in the middle),
    /// so this phase reads the trainer's `(think)` and then polls each player for
    /// [`Timeouts::poll`]: the server sends the players' `(think)` before the trainer's.
    ///
    /// # Errors
    /// Any client error; [`ClientError::ServerMode`] for a server without synch mode,
    /// coach mode or fullstate; [`ClientError::Timeout`] for a server that is not there.
    pub fn connect(config: &SessionConfig) -> Result<Session, ClientError> {
        let mut trainer = TrainerClient::connect(&TrainerConfig {
            host: config.host.clone(),
            port: config.trainer_port,
            version: config.version,
            timeouts: config.timeouts,
            requirements: config.requirements,
        })?;
        trainer.command(&TrainerCommand::Eye(true))?;
        if config.ear {
            trainer.command(&TrainerCommand::Ear(true))?;
        }
        let left = PlayerClient::connect(&config.player(&config.left_team))?;
        let right = PlayerClient::connect(&config.player(&config.right_team))?;
        let mut session = Session {
            trainer,
            left,
            right,
        };
        let mut full = 0;
        for _ in 0..MAX_CONNECT_CYCLES {
            session.trainer.wait_think()?;
            let poll = config.timeouts.poll;
            let l = session.left.poll_think(poll)?;
            let r = session.right.poll_think(poll)?;
            if l.is_some() && r.is_some() {
                if full >= config.warmup_cycles {
                    return Ok(session);
                }
                full += 1;
            }
            session.trainer.done()?;
            if l.is_some() {
                session.left.done()?;
            }
            if r.is_some() {
                session.right.done()?;
            }
        }
        Err(ClientError::Timeout {
            waiting_for: "a time-0 cycle with all three clients",
            after: config.timeouts.reply,
        })
    }

    /// In the current think phase: `(change_mode play_on)` (waits for its `ok`), then
    /// [`Session::done`]. The next cycle is cycle 1.
    ///
    /// # Errors
    /// Any client error, [`ClientError::Refused`] if the server refuses the mode.
    pub fn kick_off(&mut self) -> Result<(), ClientError> {
        self.trainer
            .command(&TrainerCommand::ChangeMode(PlayMode::play_on()))?;
        self.done()
    }

    /// Reads the next cycle from the three clients (left, right, trainer) up to their
    /// `(think)`, and checks that all three are at the same time and carry their exact
    /// state (`fullstate` for the players, `see_global` for the trainer).
    ///
    /// # Errors
    /// Any client error; [`ClientError::OutOfStep`] if the times differ;
    /// [`ClientError::MissingState`] without fullstate or see_global.
    pub fn wait_cycle(&mut self) -> Result<Cycle, ClientError> {
        let left = self.left.wait_think()?;
        let right = self.right.wait_think()?;
        let trainer = self.trainer.wait_think()?;
        if left.time != right.time || left.time != trainer.time {
            return Err(ClientError::OutOfStep {
                left: left.time,
                right: right.time,
                trainer: trainer.time,
            });
        }
        left.require_fullstate()?;
        right.require_fullstate()?;
        trainer.require_see_global()?;
        Ok(Cycle {
            time: trainer.time,
            left,
            right,
            trainer,
        })
    }

    /// `(done)` from the trainer, the left and the right player: the server steps.
    ///
    /// # Errors
    /// Socket errors.
    pub fn done(&mut self) -> Result<(), ClientError> {
        self.trainer.done()?;
        self.left.done()?;
        self.right.done()
    }

    /// `(bye)` from both players. The trainer stays connected (its eye stays on).
    ///
    /// # Errors
    /// Socket errors.
    pub fn bye(&mut self) -> Result<(), ClientError> {
        self.left.bye()?;
        self.right.bye()
    }
}
