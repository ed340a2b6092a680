//! The dribbler's macro-actions (spec §3, C12).

use serde::{Deserialize, Serialize};

/// The dribbler's five macro-actions, in the spec's index order (C12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum DribbleAction {
    /// 0: keep the ball close, away from the adversary (one cycle).
    HoldBall,
    /// 1: Dribble(30, 5): toward +30 deg (the bottom line), kicking 5 m ahead.
    Dribble30Deg5m,
    /// 2: Dribble(330, 5): toward -30 deg (the top line), 5 m.
    Dribble330Deg5m,
    /// 3: Dribble(0, 5): straight toward the right line, 5 m.
    Dribble0Deg5m,
    /// 4: Dribble(0, 10): straight toward the right line, 10 m.
    Dribble0Deg10m,
}

impl DribbleAction {
    /// Number of actions.
    pub const COUNT: usize = 5;
    /// All actions in index order.
    pub const ALL: [DribbleAction; 5] = [
        DribbleAction::HoldBall,
        DribbleAction::Dribble30Deg5m,
        DribbleAction::Dribble330Deg5m,
        DribbleAction::Dribble0Deg5m,
        DribbleAction::Dribble0Deg10m,
    ];

    /// The action's index (0 to 4).
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }

    /// The action with this index, if any.
    #[must_use]
    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    /// For a Dribble, its direction in the paper's [0, 360) degrees and its kick distance
    /// in metres; `None` for HoldBall.
    #[must_use]
    pub fn dribble_params(self) -> Option<(f64, f64)> {
        match self {
            DribbleAction::HoldBall => None,
            DribbleAction::Dribble30Deg5m => Some((30.0, 5.0)),
            DribbleAction::Dribble330Deg5m => Some((330.0, 5.0)),
            DribbleAction::Dribble0Deg5m => Some((0.0, 5.0)),
            DribbleAction::Dribble0Deg10m => Some((0.0, 10.0)),
        }
    }

    /// Short name as the paper writes it (`HoldBall`, `Dribble(30,5)`, …).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            DribbleAction::HoldBall => "HoldBall",
            DribbleAction::Dribble30Deg5m => "Dribble(30,5)",
            DribbleAction::Dribble330Deg5m => "Dribble(330,5)",
            DribbleAction::Dribble0Deg5m => "Dribble(0,5)",
            DribbleAction::Dribble0Deg10m => "Dribble(0,10)",
        }
    }
}
