//! One small interface for a world that a task reads and commands: the embedded
//! simulator ([`World`]) or, through another crate, a live rcssserver.
//!
//! A task written against [`SoccerWorld`] runs unchanged on both. The interface is the
//! trainer's and the players' view of the server: read the state of this cycle, send at
//! most one main command per player, move the ball and players, restore stamina, then
//! end the cycle.

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::error::CommandError;
use crate::params::{PlayerType, ServerParams};
use crate::world::{Command, PlayerId, World};
use crate::Vec2;

/// A ball as seen at the start of a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BallView {
    /// Position, m.
    pub pos: Vec2,
    /// Velocity, m/cycle (decayed, as the server reports it).
    pub vel: Vec2,
}

/// A player as seen at the start of a cycle (or recorded at the end of one).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlayerView {
    /// Position, m.
    pub pos: Vec2,
    /// Velocity, m/cycle.
    pub vel: Vec2,
    /// Body direction, degrees in [−180, 180].
    pub body_deg: f64,
    /// Stamina.
    pub stamina: f64,
    /// Effort.
    pub effort: f64,
    /// Recovery.
    pub recovery: f64,
    /// Remaining stamina capacity.
    pub capacity: f64,
}

/// Why a world could not carry out an operation.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The command or trainer operation was refused (bad value, unknown player, …).
    #[error(transparent)]
    Command(#[from] CommandError),
    /// The world behind the interface failed (a live server gone, a timeout, …).
    #[error("{0}")]
    Backend(String),
}

/// The world a task reads and commands. Implemented by [`World`] (the embedded simulator);
/// a live-server client implements it too.
pub trait SoccerWorld {
    /// The physics parameters in force.
    fn params(&self) -> &ServerParams;
    /// The players' type.
    fn player_type(&self) -> &PlayerType;
    /// The ball now.
    fn ball(&self) -> BallView;
    /// A player now (`None` for an unknown id).
    fn player(&self, id: PlayerId) -> Option<PlayerView>;
    /// Sends a main command for this cycle.
    fn command(&mut self, id: PlayerId, command: Command) -> Result<(), WorldError>;
    /// Trainer: sets the ball's position and velocity.
    fn move_ball(&mut self, pos: Vec2, vel: Vec2) -> Result<(), WorldError>;
    /// Trainer: sets a player's position and, when given, body (degrees) and velocity.
    fn move_player(
        &mut self,
        id: PlayerId,
        pos: Vec2,
        body_deg: Option<f64>,
        vel: Option<Vec2>,
    ) -> Result<(), WorldError>;
    /// Trainer: restores every player's stamina, effort, recovery and capacity.
    fn recover(&mut self) -> Result<(), WorldError>;
    /// Starts the simulator noise from `seed` (a live server, whose noise cannot be
    /// seeded, ignores it).
    fn reseed_noise(&mut self, seed: u64);
    /// Ends the cycle: the world moves to the next one.
    fn step(&mut self) -> Result<(), WorldError>;
    /// True when this world takes commands for player `id` (the default). A live server
    /// whose right-side player is an external client (keepaway's taker, any agent started by
    /// the user) reports `false` for it: the task then reads that player's state but never
    /// commands it.
    fn commandable(&self, id: PlayerId) -> bool {
        self.player(id).is_some()
    }
    /// The distance within which a player can kick the ball, m.
    fn kickable_area(&self) -> f64 {
        self.player_type().kickable_area(self.params().ball_size)
    }
    /// True when the ball is within the player's kickable area.
    fn is_kickable(&self, id: PlayerId) -> bool {
        let k = self.kickable_area();
        self.player(id)
            .is_some_and(|p| (self.ball().pos - p.pos).r2() <= k * k)
    }
}

impl<R: Rng + SeedableRng> SoccerWorld for World<R> {
    fn params(&self) -> &ServerParams {
        World::params(self)
    }
    fn player_type(&self) -> &PlayerType {
        World::player_type(self)
    }
    fn ball(&self) -> BallView {
        let b = World::ball(self);
        BallView {
            pos: b.pos(),
            vel: b.vel(),
        }
    }
    fn player(&self, id: PlayerId) -> Option<PlayerView> {
        World::player(self, id).map(|p| PlayerView {
            pos: p.pos(),
            vel: p.vel(),
            body_deg: p.body_deg(),
            stamina: p.stamina(),
            effort: p.effort(),
            recovery: p.recovery(),
            capacity: p.capacity(),
        })
    }
    fn command(&mut self, id: PlayerId, command: Command) -> Result<(), WorldError> {
        Ok(World::command(self, id, command)?)
    }
    fn move_ball(&mut self, pos: Vec2, vel: Vec2) -> Result<(), WorldError> {
        Ok(World::move_ball(self, pos, vel)?)
    }
    fn move_player(
        &mut self,
        id: PlayerId,
        pos: Vec2,
        body_deg: Option<f64>,
        vel: Option<Vec2>,
    ) -> Result<(), WorldError> {
        Ok(World::move_player(self, id, pos, body_deg, vel)?)
    }
    fn recover(&mut self) -> Result<(), WorldError> {
        World::recover(self);
        Ok(())
    }
    fn reseed_noise(&mut self, seed: u64) {
        *self.rng_mut() = R::seed_from_u64(seed);
    }
    fn step(&mut self) -> Result<(), WorldError> {
        World::step(self);
        Ok(())
    }
    fn kickable_area(&self) -> f64 {
        World::kickable_area(self)
    }
    fn is_kickable(&self, id: PlayerId) -> bool {
        World::is_kickable(self, id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Side;
    use rand_pcg::Pcg64Mcg;

    /// A task written against the trait drives the embedded world like the direct API.
    fn kick_twice<W: SoccerWorld>(w: &mut W, id: PlayerId) -> Vec2 {
        w.move_ball(Vec2::new(0.5, 0.0), Vec2::ZERO).unwrap();
        for _ in 0..2 {
            if w.is_kickable(id) {
                w.command(
                    id,
                    Command::Kick {
                        power: 50.0,
                        dir: 0.0,
                    },
                )
                .unwrap();
            }
            w.step().unwrap();
        }
        w.ball().pos
    }

    #[test]
    fn the_trait_is_the_world() {
        let mut a = World::new(ServerParams::default(), Pcg64Mcg::seed_from_u64(1)).unwrap();
        let id = a.add_player(Side::Left, 1, Vec2::ZERO, 0.0).unwrap();
        let mut b = a.clone();
        let via_trait = kick_twice(&mut a, id);
        b.move_ball(Vec2::new(0.5, 0.0), Vec2::ZERO).unwrap();
        b.kick(id, 50.0, 0.0).unwrap();
        b.step();
        b.step();
        assert_eq!(via_trait, b.ball().pos());
        assert!(matches!(
            SoccerWorld::command(&mut a, PlayerId(5), Command::Turn { moment: 1.0 }),
            Err(WorldError::Command(CommandError::NoSuchPlayer(5)))
        ));
        assert!(a.commandable(id));
        assert!(!a.commandable(PlayerId(5)));
        a.reseed_noise(9);
        b.reseed_noise(9);
        SoccerWorld::step(&mut a).unwrap();
        SoccerWorld::step(&mut b).unwrap();
        assert_eq!(a.ball().pos(), b.ball().pos());
    }
}
