//! Library part of the `dribble` command: the pieces the binary assembles, public so that
//! they can be tested and reused (game-log export, plots, reports).

pub mod app;
pub mod learn;
pub mod plot;
pub mod rcg;
pub mod render;
pub mod reproduce;
pub mod store;
