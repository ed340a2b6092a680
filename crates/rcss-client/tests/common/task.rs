//! The dribbling task's settings shared by the live-path tests.
#![allow(dead_code)]

use dribble_task::{DribbleConfig, Placement};
use soccer_sim::ServerParams;

/// The task without noise (the fake server then runs deterministic physics), recording
/// each episode's frames if `record`.
pub fn dribble_config(record: bool) -> DribbleConfig {
    DribbleConfig {
        server: ServerParams::noiseless(),
        record,
        ..DribbleConfig::default()
    }
}

/// The start placement of `config`.
pub fn placement(config: &DribbleConfig) -> Placement {
    config.placement()
}
