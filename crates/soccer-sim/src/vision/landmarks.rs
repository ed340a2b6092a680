//! The landmarks of the standard pitch as the server lays them out (its default landmark
//! file, `LandmarkReader::loadDefaults`): 53 flags and 2 goals in the order in which a
//! `see` lists them, and the 4 lines.
//!
//! Positions are in the global frame of the left side (+x towards the right goal, +y
//! towards the bottom touch line, so `(f l b)` is (−52.5, 34)). The goal-post flags are at
//! y = ±7.01 (half of the 14.02 m goal width), the penalty-area flags at x = ±36,
//! y = 0, ±20.16, the outer flags 5 m beyond the lines (x = ±57.5 or y = ±39).
//!
//! ```
//! use soccer_sim::vision::{LandmarkId, LandmarkKind, LANDMARKS};
//! assert_eq!(LANDMARKS.len(), 55);
//! let id = LandmarkId::from_name("f p l t").unwrap();
//! assert_eq!((id.landmark().pos.x, id.landmark().pos.y), (-36.0, -20.16));
//! assert_eq!(LandmarkId::from_name("g r").unwrap().landmark().kind, LandmarkKind::Goal);
//! ```

use serde::{Deserialize, Serialize};

use crate::geom::Vec2;
use crate::world::{PITCH_LENGTH, PITCH_WIDTH};

/// A flag or a goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum LandmarkKind {
    /// A flag `(f …)`; seen close outside the cone as `(F)`.
    Flag,
    /// A goal `(g l)` / `(g r)` (the centre of the goal line); seen close as `(G)`.
    Goal,
}

/// A landmark: its name in the protocol (without the brackets, e.g. `f p l t`), its kind
/// and its position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmark {
    /// The short name inside the brackets: `f c`, `g r`, `f t l 10`, …
    pub name: &'static str,
    /// Flag or goal.
    pub kind: LandmarkKind,
    /// Position, m (global frame of the left side).
    pub pos: Vec2,
}

const fn lm(name: &'static str, kind: LandmarkKind, x: f64, y: f64) -> Landmark {
    Landmark {
        name,
        kind,
        pos: Vec2::new(x, y),
    }
}

/// Every flag and goal in the server's order (the order of a `see` message).
pub const LANDMARKS: [Landmark; 55] = [
    lm("f c", LandmarkKind::Flag, 0.0, 0.0),
    lm("f c t", LandmarkKind::Flag, 0.0, -34.0),
    lm("f c b", LandmarkKind::Flag, 0.0, 34.0),
    lm("f r t", LandmarkKind::Flag, 52.5, -34.0),
    lm("f r b", LandmarkKind::Flag, 52.5, 34.0),
    lm("f l t", LandmarkKind::Flag, -52.5, -34.0),
    lm("f l b", LandmarkKind::Flag, -52.5, 34.0),
    lm("f g r b", LandmarkKind::Flag, 52.5, 7.01),
    lm("g r", LandmarkKind::Goal, 52.5, 0.0),
    lm("f g r t", LandmarkKind::Flag, 52.5, -7.01),
    lm("f g l b", LandmarkKind::Flag, -52.5, 7.01),
    lm("g l", LandmarkKind::Goal, -52.5, 0.0),
    lm("f g l t", LandmarkKind::Flag, -52.5, -7.01),
    lm("f p r b", LandmarkKind::Flag, 36.0, 20.16),
    lm("f p r c", LandmarkKind::Flag, 36.0, 0.0),
    lm("f p r t", LandmarkKind::Flag, 36.0, -20.16),
    lm("f p l b", LandmarkKind::Flag, -36.0, 20.16),
    lm("f p l c", LandmarkKind::Flag, -36.0, 0.0),
    lm("f p l t", LandmarkKind::Flag, -36.0, -20.16),
    lm("f t 0", LandmarkKind::Flag, 0.0, -39.0),
    lm("f t r 10", LandmarkKind::Flag, 10.0, -39.0),
    lm("f t r 20", LandmarkKind::Flag, 20.0, -39.0),
    lm("f t r 30", LandmarkKind::Flag, 30.0, -39.0),
    lm("f t r 40", LandmarkKind::Flag, 40.0, -39.0),
    lm("f t r 50", LandmarkKind::Flag, 50.0, -39.0),
    lm("f t l 10", LandmarkKind::Flag, -10.0, -39.0),
    lm("f t l 20", LandmarkKind::Flag, -20.0, -39.0),
    lm("f t l 30", LandmarkKind::Flag, -30.0, -39.0),
    lm("f t l 40", LandmarkKind::Flag, -40.0, -39.0),
    lm("f t l 50", LandmarkKind::Flag, -50.0, -39.0),
    lm("f b 0", LandmarkKind::Flag, 0.0, 39.0),
    lm("f b r 10", LandmarkKind::Flag, 10.0, 39.0),
    lm("f b r 20", LandmarkKind::Flag, 20.0, 39.0),
    lm("f b r 30", LandmarkKind::Flag, 30.0, 39.0),
    lm("f b r 40", LandmarkKind::Flag, 40.0, 39.0),
    lm("f b r 50", LandmarkKind::Flag, 50.0, 39.0),
    lm("f b l 10", LandmarkKind::Flag, -10.0, 39.0),
    lm("f b l 20", LandmarkKind::Flag, -20.0, 39.0),
    lm("f b l 30", LandmarkKind::Flag, -30.0, 39.0),
    lm("f b l 40", LandmarkKind::Flag, -40.0, 39.0),
    lm("f b l 50", LandmarkKind::Flag, -50.0, 39.0),
    lm("f r 0", LandmarkKind::Flag, 57.5, 0.0),
    lm("f r t 10", LandmarkKind::Flag, 57.5, -10.0),
    lm("f r t 20", LandmarkKind::Flag, 57.5, -20.0),
    lm("f r t 30", LandmarkKind::Flag, 57.5, -30.0),
    lm("f r b 10", LandmarkKind::Flag, 57.5, 10.0),
    lm("f r b 20", LandmarkKind::Flag, 57.5, 20.0),
    lm("f r b 30", LandmarkKind::Flag, 57.5, 30.0),
    lm("f l 0", LandmarkKind::Flag, -57.5, 0.0),
    lm("f l t 10", LandmarkKind::Flag, -57.5, -10.0),
    lm("f l t 20", LandmarkKind::Flag, -57.5, -20.0),
    lm("f l t 30", LandmarkKind::Flag, -57.5, -30.0),
    lm("f l b 10", LandmarkKind::Flag, -57.5, 10.0),
    lm("f l b 20", LandmarkKind::Flag, -57.5, 20.0),
    lm("f l b 30", LandmarkKind::Flag, -57.5, 30.0),
];

/// A landmark by its index in [`LANDMARKS`] (always a valid index).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub struct LandmarkId(u8);

impl TryFrom<u8> for LandmarkId {
    type Error = String;
    fn try_from(i: u8) -> Result<Self, String> {
        LandmarkId::new(usize::from(i))
            .ok_or_else(|| format!("landmark index {i} is not below {}", LANDMARKS.len()))
    }
}

impl From<LandmarkId> for u8 {
    fn from(id: LandmarkId) -> u8 {
        id.0
    }
}

impl LandmarkId {
    /// The landmark with this index in [`LANDMARKS`], if there is one.
    pub fn new(index: usize) -> Option<Self> {
        (index < LANDMARKS.len()).then_some(LandmarkId(index as u8))
    }
    /// The index in [`LANDMARKS`].
    pub fn index(self) -> usize {
        usize::from(self.0)
    }
    /// The landmark.
    pub fn landmark(self) -> &'static Landmark {
        &LANDMARKS[self.index()]
    }
    /// The landmark with this short name (`f c`, `g l`, `f t r 20`, …).
    pub fn from_name(name: &str) -> Option<Self> {
        LANDMARKS
            .iter()
            .position(|l| l.name == name)
            .and_then(LandmarkId::new)
    }
    /// Every landmark id in the server's order.
    pub fn all() -> impl Iterator<Item = LandmarkId> {
        (0..LANDMARKS.len()).filter_map(LandmarkId::new)
    }
}

/// A line of the pitch, in the order the server tests them (left, right, top, bottom).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum LineId {
    /// The left goal line `(l l)`, x = −52.5.
    Left,
    /// The right goal line `(l r)`, x = 52.5.
    Right,
    /// The top touch line `(l t)`, y = −34.
    Top,
    /// The bottom touch line `(l b)`, y = 34.
    Bottom,
}

impl LineId {
    /// The four lines in the server's order.
    pub const ALL: [LineId; 4] = [LineId::Left, LineId::Right, LineId::Top, LineId::Bottom];

    /// The short name inside the brackets: `l l`, `l r`, `l t`, `l b`.
    pub fn name(self) -> &'static str {
        match self {
            LineId::Left => "l l",
            LineId::Right => "l r",
            LineId::Top => "l t",
            LineId::Bottom => "l b",
        }
    }
    /// The line with this short name.
    pub fn from_name(name: &str) -> Option<Self> {
        LineId::ALL.into_iter().find(|l| l.name() == name)
    }
    /// The coordinate of the line: x for the goal lines, y for the touch lines.
    pub fn offset(self) -> f64 {
        match self {
            LineId::Left => -PITCH_LENGTH * 0.5,
            LineId::Right => PITCH_LENGTH * 0.5,
            LineId::Top => -PITCH_WIDTH * 0.5,
            LineId::Bottom => PITCH_WIDTH * 0.5,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_round_trip() {
        for id in LandmarkId::all() {
            assert_eq!(LandmarkId::from_name(id.landmark().name), Some(id));
            let goal = id.landmark().name.starts_with("g ");
            assert_eq!(goal, id.landmark().kind == LandmarkKind::Goal);
        }
        assert_eq!(LandmarkId::from_name("f x"), None);
        assert_eq!(LandmarkId::new(55), None);
        assert_eq!(LandmarkId::new(54).map(LandmarkId::index), Some(54));
        assert!(serde_json::from_str::<LandmarkId>("55").is_err());
        let id: LandmarkId = serde_json::from_str("3").unwrap();
        assert_eq!(id.landmark().name, "f r t");
        for l in LineId::ALL {
            assert_eq!(LineId::from_name(l.name()), Some(l));
        }
    }

    #[test]
    fn flags_lie_on_the_pitch_or_five_metres_out() {
        for l in &LANDMARKS {
            let (x, y) = (l.pos.x.abs(), l.pos.y.abs());
            assert!(x <= 57.5 && y <= 39.0, "{}", l.name);
            assert!(
                x == 57.5 || y == 39.0 || x <= 52.5 && y <= 34.0,
                "{}",
                l.name
            );
        }
    }
}
