//! The soccer dribbling task of Carvalho and Oliveira (CIG 2011) on `soccer-sim`: one
//! dribbler with the ball against one adversary with a fixed policy on a 20 m x 20 m
//! training field (the study's; [`DribbleConfig::field_side_m`] sets another side), behind
//! a Gymnasium-style environment.
//!
//! * [`DribbleEnv`]: the coach (placement, stamina schedule, end conditions), the
//!   dribbler's macro-actions ([`DribbleAction`]: HoldBall and four Dribbles built from the
//!   UvA Trilearn skills) and the adversary (HoldBall with the ball, otherwise the
//!   iterative interception scheme). `reset` / `reset_to` / `step` follow Gymnasium.
//! * [`Observation`]: the five state variables; [`features`] turns them into active tiles
//!   for the paper's two CMAC layouts.
//! * [`StartConfig`]: start configurations; [`test_configs_v1`] is the committed set of
//!   10,000 fixed test configurations, [`generate_start_configs`] makes others.
//! * [`DribbleConfig`]: every choice of the spec's C-table, defaults as marked there;
//!   among the alternatives, keepaway's interception hysteresis ([`InterceptChoice`], C18)
//!   and what the agents observe ([`ObservationMode`]): the exact state, the server's vision
//!   quantisation (C2, see [`vision`]), or the server's senses with fullstate off and a
//!   world model built from them ([`worldmodel`]).
//!
//! Frame: metres, cycles of 100 ms, +x toward the right line (the one to cross), +y
//! toward the bottom line, angles from +x toward +y (clockwise on screen) in degrees.
//!
//! # Example
//! ```
//! use dribble_task::{DribbleAction, DribbleConfig, DribbleEnv};
//!
//! let mut env = DribbleEnv::new(DribbleConfig::default(), 7)?;
//! let (obs, _info) = env.reset(Some(7));
//! assert_eq!(obs.to_array().len(), 5);
//! loop {
//!     let step = env.step(DribbleAction::Dribble0Deg10m);
//!     assert!(step.duration_cycles >= 1);
//!     if step.terminated || step.truncated {
//!         let outcome = step.info.outcome.unwrap();
//!         assert!(step.reward == 1.0 || step.reward == -1.0, "{outcome}");
//!         break;
//!     }
//!     assert_eq!(step.reward, 0.0);
//! }
//! # Ok::<(), dribble_task::ConfigError>(())
//! ```

pub mod action;
pub mod coach;
pub mod config;
pub mod env;
pub mod features;
pub mod observation;
pub mod physics;
pub mod record;
pub mod seed;
mod skills;
pub mod start;
pub mod vision;
pub mod worldmodel;

pub use action::{ActionSet, DribbleAction};
pub use coach::{Outcome, Referee};
pub use config::{
    ConfigError, DribbleConfig, InterceptChoice, ObservationMode, Observers, PlayerTypeConfig,
    SkillConfig, TimeoutMode,
};
pub use env::{DribbleEnv, EpisodeSummary, Step, StepInfo};
pub use observation::{Extras, Observation, StateVar};
pub use record::{EpisodeRecord, Frame};
pub use skills::speed_for_distance;
pub use start::{
    generate_start_configs, read_start_configs, test_configs_v1, write_start_configs, Placement,
    StartConfig, StartError, TEST_CONFIGS_V1_SEED,
};
pub use worldmodel::WorldModel;
