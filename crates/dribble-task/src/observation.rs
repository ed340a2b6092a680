//! The five state variables of spec §5.1.

use serde::{Deserialize, Serialize};
use soccer_sim::Vec2;

use crate::config::AngleFrame;
use crate::physics::{deg_0_360, dir_deg};

/// What the dribbler's learner sees at a decision point (spec §5.1), computed from the
/// exact start-of-cycle state (by default), from the dribbler's quantised view of it with
/// [`crate::config::ObservationMode::Quantised`] (C2: its own position and body exact, the
/// ball and the adversary as its vision sees them), or from its world model with
/// [`crate::config::ObservationMode::ServerVision`].
///
/// | index | field | unit | range |
/// |---|---|---|---|
/// | 0 | `pos_y`: +1 if the dribbler is within 1 m of the top line (y < -9), -1 within 1 m of the bottom line (y > 9), else 0 | - | {-1, 0, 1} |
/// | 1 | `ang_dribbler`: global body angle | deg | [0, 360) |
/// | 2 | `ang_dribbler_adversary`: direction dribbler → adversary | deg | [0, 360) |
/// | 3 | `ang_ball_adversary`: direction ball → adversary | deg | [0, 360) |
/// | 4 | `dist_ball_adversary`: distance ball – adversary | m | [0, ~28.3] on the field |
///
/// Angles are measured from +x toward +y (clockwise on screen), 0 = toward the middle of
/// the right line. With [`AngleFrame::BodyRelative`] (C20), indices 2 and 3 are relative to
/// the dribbler's body instead. A distance below 1e-9 gives direction 0; the values are
/// always finite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Near-line indicator, -1, 0 or +1.
    pub pos_y: i8,
    /// Dribbler body angle, degrees in [0, 360).
    pub ang_dribbler: f64,
    /// Direction from the dribbler to the adversary, degrees in [0, 360).
    pub ang_dribbler_adversary: f64,
    /// Direction from the ball to the adversary, degrees in [0, 360).
    pub ang_ball_adversary: f64,
    /// Distance from the ball to the adversary, m.
    pub dist_ball_adversary: f64,
}

/// `pos_y` of a dribbler at height `y` on a field of half side `half_side` (m): +1 within
/// 1 m of the top line (`y < -(half_side - 1)`), -1 within 1 m of the bottom line, else 0.
/// The band keeps its 1 m width on every field; on the study's (`half_side` 10) it is
/// `|y| > 9`.
#[must_use]
pub fn near_line(y: f64, half_side: f64) -> i8 {
    let inner = half_side - 1.0;
    if y < -inner {
        1
    } else if y > inner {
        -1
    } else {
        0
    }
}

impl Observation {
    /// Number of state variables.
    pub const LEN: usize = 5;

    /// The variables from raw positions (dribbler `p`, body `body_deg`, ball `b`,
    /// adversary `o`), `pos_y` for the study's 20 m field (an environment on another
    /// field sets it with [`near_line`] and its own half side).
    #[must_use]
    pub fn from_state(p: Vec2, body_deg: f64, b: Vec2, o: Vec2, frame: AngleFrame) -> Self {
        let pos_y = near_line(p.y, crate::coach::FIELD_HALF_SIDE_M);
        let rel = match frame {
            AngleFrame::Global => 0.0,
            AngleFrame::BodyRelative => body_deg,
        };
        Observation {
            pos_y,
            ang_dribbler: deg_0_360(body_deg),
            ang_dribbler_adversary: deg_0_360(dir_deg(o - p) - rel),
            ang_ball_adversary: deg_0_360(dir_deg(o - b) - rel),
            dist_ball_adversary: (o - b).r(),
        }
    }

    /// The five values in index order (spec §5.5), `pos_y` as -1.0 / 0.0 / 1.0.
    #[must_use]
    pub fn to_array(&self) -> [f64; 5] {
        [
            f64::from(self.pos_y),
            self.ang_dribbler,
            self.ang_dribbler_adversary,
            self.ang_ball_adversary,
            self.dist_ball_adversary,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn pos_y_sign_follows_the_paper() {
        let b = Vec2::new(0.0, 0.0);
        let o = Vec2::new(5.0, 0.0);
        for (y, want) in [(-9.5, 1), (-9.0, 0), (0.0, 0), (9.0, 0), (9.01, -1)] {
            let obs = Observation::from_state(Vec2::new(0.0, y), 0.0, b, o, AngleFrame::Global);
            assert_eq!(obs.pos_y, want, "y = {y}");
        }
    }

    #[test]
    fn angles_in_the_server_frame() {
        // Adversary straight below the dribbler (+y): 90 deg; body -30 deg: 330.
        let obs = Observation::from_state(
            Vec2::new(0.0, 0.0),
            -30.0,
            Vec2::new(0.5, 0.0),
            Vec2::new(0.0, 4.0),
            AngleFrame::Global,
        );
        assert!((obs.ang_dribbler - 330.0).abs() < 1e-9);
        assert!((obs.ang_dribbler_adversary - 90.0).abs() < 1e-9);
        let a = obs.to_array();
        assert_eq!(a[0], 0.0);
        assert!((a[4] - (0.25f64 + 16.0).sqrt()).abs() < 1e-12);
        let rel = Observation::from_state(
            Vec2::new(0.0, 0.0),
            -30.0,
            Vec2::new(0.5, 0.0),
            Vec2::new(0.0, 4.0),
            AngleFrame::BodyRelative,
        );
        assert!((rel.ang_dribbler_adversary - 120.0).abs() < 1e-9);
    }

    proptest! {
        #[test]
        fn values_are_finite_and_in_range(
            px in -12.0..12.0f64, py in -12.0..12.0f64, body in -180.0..=180.0f64,
            bx in -12.0..12.0f64, by in -12.0..12.0f64,
            ox in -12.0..12.0f64, oy in -12.0..12.0f64, same in any::<bool>(),
        ) {
            let p = Vec2::new(px, py);
            let o = if same { p } else { Vec2::new(ox, oy) };
            let obs = Observation::from_state(p, body, Vec2::new(bx, by), o, AngleFrame::Global);
            for (i, v) in obs.to_array().iter().enumerate() {
                prop_assert!(v.is_finite());
                if (1..=3).contains(&i) {
                    prop_assert!((0.0..360.0).contains(v), "index {} = {}", i, v);
                }
            }
            prop_assert!(obs.dist_ball_adversary >= 0.0);
        }
    }
}
