//! The commands, one module each.

mod eval;
mod matrix;
pub mod plot;
mod render;
mod reproduce;
mod train;

use anyhow::Result;

use crate::cli::{Cli, Command};
use crate::setup::Stop;
use crate::Finish;

/// Runs a parsed command line; `stop` is set by Ctrl-C.
pub fn run(cli: &Cli, stop: &Stop) -> Result<Finish> {
    match &cli.command {
        Command::Train(a) => train::run(a, stop),
        Command::Eval(a) => eval::run(a, stop),
        Command::Reproduce(a) => reproduce::reproduce(a, stop),
        Command::Sweep(a) => reproduce::sweep(a, stop),
        Command::Matrix(a) => matrix::run(a, stop),
        Command::Render(a) => render::run(a),
        Command::Plot(a) => plot::run(a),
    }
}
