//! [`LiveWorld`]: a live rcssserver behind `soccer_sim::SoccerWorld`, so that a task written
//! for the embedded simulator (the dribbling task's coach, skills and adversary) runs
//! unchanged against a real server.
//!
//! Two players (`PlayerId(0)` = the left player, `PlayerId(1)` = the right player) and a
//! trainer, in synch mode, with fullstate on both sides. Each [`SoccerWorld::step`] sends
//! `(done)` from all three clients and waits for the next cycle; the state of the cycle is
//! read from the trainer's `see_global` (positions and velocities to 6 significant digits)
//! and each player's own `fullstate` (body angle, stamina, effort, recovery, capacity).
//! Trainer operations are executed at once (each waits for its `(ok …)`) and the local view
//! is updated to the values they set, since the server shows their effect only in the next
//! cycle's messages. The server's noise cannot be seeded: `reseed_noise` does nothing.

use soccer_sim::{
    BallView, Command, PlayerId, PlayerType, PlayerView, ServerParams, Side, SoccerWorld, Vec2,
    WorldError,
};

use crate::command::{MoveTarget, PlayerCommand, TrainerCommand};
use crate::error::ClientError;
use crate::params::{compare_server_params, map_player_type, ParamDifference};
use crate::session::{Cycle, Session, SessionConfig};

/// A live server seen through [`SoccerWorld`].
#[derive(Debug)]
pub struct LiveWorld {
    session: Session,
    teams: [String; 2],
    params: ServerParams,
    player_type: PlayerType,
    differences: Vec<ParamDifference>,
    ball: BallView,
    players: [PlayerView; 2],
    time: u32,
}

fn backend(e: ClientError) -> WorldError {
    WorldError::Backend(e.to_string())
}

/// The ball and the two players of a cycle: positions and velocities from `see_global`,
/// angles and stamina from each player's own `fullstate`.
pub fn read_cycle(
    cycle: &Cycle,
    teams: &[String; 2],
) -> Result<(BallView, [PlayerView; 2]), ClientError> {
    let sg = cycle.trainer.require_see_global()?;
    let missing = |what: &'static str| ClientError::MissingState {
        time: cycle.time,
        missing: what,
    };
    let b = sg.ball.ok_or_else(|| missing("the ball in see_global"))?;
    let ball = BallView {
        pos: Vec2::new(b.pos.0, b.pos.1),
        vel: Vec2::new(b.vel.0, b.vel.1),
    };
    let mut players = [PlayerView {
        pos: Vec2::ZERO,
        vel: Vec2::ZERO,
        body_deg: 0.0,
        stamina: 0.0,
        effort: 0.0,
        recovery: 0.0,
        capacity: 0.0,
    }; 2];
    for (k, (pc, side)) in [(&cycle.left, Side::Left), (&cycle.right, Side::Right)]
        .into_iter()
        .enumerate()
    {
        let g = sg
            .player(&teams[k], 1)
            .ok_or_else(|| missing("a player in see_global"))?;
        let fs = pc.require_fullstate()?;
        let f = fs
            .player(side, 1)
            .ok_or_else(|| missing("the player in its fullstate"))?;
        players[k] = PlayerView {
            pos: Vec2::new(g.pos.0, g.pos.1),
            vel: Vec2::new(g.vel.0, g.vel.1),
            body_deg: f.body_deg,
            stamina: f.stamina.stamina,
            effort: f.stamina.effort,
            recovery: f.stamina.recovery,
            capacity: f.stamina.capacity.unwrap_or(-1.0),
        };
    }
    Ok((ball, players))
}

impl LiveWorld {
    /// Connects the trainer and both players (uniform number 1 of the two teams of
    /// `config`), checks that the server is in synch mode with the coach and fullstate on,
    /// compares its parameters with `expected`, kicks off (`play_on`) and reads the first
    /// cycle.
    ///
    /// # Errors
    /// Any [`ClientError`]: no server, a server not in synch mode or without fullstate,
    /// refused inits, timeouts.
    pub fn connect(
        config: &SessionConfig,
        expected: &ServerParams,
    ) -> Result<LiveWorld, ClientError> {
        let mut session = Session::connect(config)?;
        let info = session.trainer.server_info().clone();
        let report = compare_server_params(&info.server_param, expected)?;
        let player_info = session.left.server_info().clone();
        let player_type = match player_info.player_type(0) {
            Some(t) => map_player_type(t, &report.params)?.0,
            None => report.params.default_player_type(),
        };
        session.kick_off()?;
        let cycle = session.wait_cycle()?;
        let teams = [config.left_team.clone(), config.right_team.clone()];
        let (ball, players) = read_cycle(&cycle, &teams)?;
        Ok(LiveWorld {
            session,
            teams,
            params: report.params,
            player_type,
            differences: report.differences,
            ball,
            players,
            time: cycle.time,
        })
    }

    /// The server's parameters that differ from the expected ones (empty: the server runs
    /// the physics the task expects).
    #[must_use]
    pub fn differences(&self) -> &[ParamDifference] {
        &self.differences
    }

    /// The server's current cycle.
    #[must_use]
    pub fn time(&self) -> u32 {
        self.time
    }

    /// Leaves the game: `(bye)` from both players.
    ///
    /// # Errors
    /// A send failed.
    pub fn bye(mut self) -> Result<(), ClientError> {
        self.session.bye()
    }

    fn index(id: PlayerId) -> Result<usize, WorldError> {
        if id.0 < 2 {
            Ok(id.0)
        } else {
            Err(WorldError::Command(soccer_sim::CommandError::NoSuchPlayer(
                id.0,
            )))
        }
    }
}

impl SoccerWorld for LiveWorld {
    fn params(&self) -> &ServerParams {
        &self.params
    }
    fn player_type(&self) -> &PlayerType {
        &self.player_type
    }
    fn ball(&self) -> BallView {
        self.ball
    }
    fn player(&self, id: PlayerId) -> Option<PlayerView> {
        self.players.get(id.0).copied()
    }
    fn command(&mut self, id: PlayerId, command: Command) -> Result<(), WorldError> {
        let k = Self::index(id)?;
        let c = match command {
            Command::Dash { power, dir } => PlayerCommand::Dash {
                power,
                direction: Some(dir),
            },
            Command::Turn { moment } => PlayerCommand::Turn { moment },
            Command::Kick { power, dir } => PlayerCommand::Kick {
                power,
                direction: dir,
            },
        };
        let client = if k == 0 {
            &mut self.session.left
        } else {
            &mut self.session.right
        };
        client.send(&c).map_err(backend)
    }
    fn move_ball(&mut self, pos: Vec2, vel: Vec2) -> Result<(), WorldError> {
        self.session
            .trainer
            .command(&TrainerCommand::Move {
                target: MoveTarget::Ball,
                x: pos.x,
                y: pos.y,
                body_deg: Some(0.0),
                vel: Some((vel.x, vel.y)),
            })
            .map_err(backend)?;
        self.ball = BallView { pos, vel };
        Ok(())
    }
    fn move_player(
        &mut self,
        id: PlayerId,
        pos: Vec2,
        body_deg: Option<f64>,
        vel: Option<Vec2>,
    ) -> Result<(), WorldError> {
        let k = Self::index(id)?;
        // The server's form needs a body angle before a velocity.
        let body = match (body_deg, vel) {
            (None, Some(_)) => Some(self.players[k].body_deg),
            (b, _) => b,
        };
        self.session
            .trainer
            .command(&TrainerCommand::Move {
                target: MoveTarget::Player {
                    team: self.teams[k].clone(),
                    unum: 1,
                },
                x: pos.x,
                y: pos.y,
                body_deg: body,
                vel: vel.map(|v| (v.x, v.y)),
            })
            .map_err(backend)?;
        let p = &mut self.players[k];
        p.pos = pos;
        if let Some(b) = body {
            p.body_deg = b.clamp(-180.0, 180.0);
        }
        if let Some(v) = vel {
            p.vel = v;
        }
        Ok(())
    }
    fn recover(&mut self) -> Result<(), WorldError> {
        self.session
            .trainer
            .command(&TrainerCommand::Recover)
            .map_err(backend)?;
        for p in &mut self.players {
            p.stamina = self.params.stamina_max;
            p.effort = self.player_type.effort_max;
            p.recovery = self.params.recover_init;
            p.capacity = self.params.stamina_capacity;
        }
        Ok(())
    }
    fn reseed_noise(&mut self, _seed: u64) {}
    fn step(&mut self) -> Result<(), WorldError> {
        self.session.done().map_err(backend)?;
        let cycle = self.session.wait_cycle().map_err(backend)?;
        // A refused player command would otherwise pass silently: the server answers it
        // with an `(error …)` that arrives in the next cycle.
        for (name, pc) in [("left", &cycle.left), ("right", &cycle.right)] {
            if let Some(code) = pc.errors.first() {
                return Err(WorldError::Backend(format!(
                    "the server refused a command of the {name} player in cycle {}: {}",
                    cycle.time.saturating_sub(1),
                    code.as_str()
                )));
            }
        }
        let (ball, players) = read_cycle(&cycle, &self.teams).map_err(backend)?;
        self.ball = ball;
        self.players = players;
        self.time = cycle.time;
        Ok(())
    }
}
