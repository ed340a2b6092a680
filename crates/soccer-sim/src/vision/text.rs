//! The protocol-14 text of `see` and `sense_body`, printed exactly as the server prints
//! it, and parsed back into the same types.
//!
//! Numbers follow C++ stream defaults ([`fmt_g`]: 6 significant digits, trailing zeros
//! dropped, exponent form outside [1e−4, 1e6), `-0` for a negative zero); directions,
//! body and head are integers.
//!
//! ```
//! use soccer_sim::vision::{See, TeamNames};
//! let names = TeamNames::new("L", "R");
//! let text = "(see 12 ((f c) 20.7 -44 0 0) ((b) 10 -30 -0 0.1) ((p \"R\" 1) 20.1 -44 0 0 150 150 k) ((p) 61.5 3) ((l b) 58 -30))";
//! let see = See::parse(text, &names).unwrap();
//! assert_eq!(see.time, 12);
//! assert_eq!(see.objects.len(), 5);
//! assert_eq!(see.to_text(&names), text);
//! ```

use std::fmt::Write as _;
use thiserror::Error;

use super::body::{Collision, SenseBody};
use super::landmarks::{LandmarkId, LineId};
use super::see::{Change, Facing, ObjectName, PlayerAction, PlayerName, See, SeenObject};
use super::{ViewMode, ViewQuality, ViewWidth};
use crate::world::{CommandCounts, Side};

/// `x` as C++'s `operator<<(double)` prints it by default (`%g` with 6 significant
/// digits): trailing zeros dropped, exponent form below 1e−4 and from 1e6 on, `-0` for a
/// negative zero.
///
/// ```
/// use soccer_sim::vision::fmt_g;
/// assert_eq!(fmt_g(20.700000000000003), "20.7");
/// assert_eq!(fmt_g(-0.0), "-0");
/// assert_eq!(fmt_g(130600.0), "130600");
/// assert_eq!(fmt_g(1234567.0), "1.23457e+06");
/// assert_eq!(fmt_g(8.86945e-05), "8.86945e-05");
/// ```
pub fn fmt_g(x: f64) -> String {
    let mut s = String::new();
    write_g(&mut s, x);
    s
}

fn write_g(out: &mut String, x: f64) {
    if x.is_nan() {
        out.push_str("nan");
        return;
    }
    if x.is_infinite() {
        out.push_str(if x > 0.0 { "inf" } else { "-inf" });
        return;
    }
    if x == 0.0 {
        out.push_str(if x.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    let sci = format!("{x:.5e}");
    let (mant, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if !(-4..6).contains(&exp) {
        out.push_str(strip_zeros(mant));
        let _ = write!(out, "e{}{:02}", if exp < 0 { '-' } else { '+' }, exp.abs());
    } else {
        let decimals = usize::try_from(5 - exp).unwrap_or(0);
        out.push_str(strip_zeros(&format!("{x:.decimals$}")));
    }
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// The team names printed in `see` messages (`(p "NAME" 3)`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TeamNames {
    /// The left team's name.
    pub left: String,
    /// The right team's name.
    pub right: String,
}

impl TeamNames {
    /// Names for the left and right team.
    pub fn new(left: impl Into<String>, right: impl Into<String>) -> Self {
        TeamNames {
            left: left.into(),
            right: right.into(),
        }
    }
    /// The name of a side.
    pub fn name(&self, side: Side) -> &str {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }
    /// The side of a name (the left one if both teams have the same name).
    pub fn side_of(&self, name: &str) -> Option<Side> {
        if name == self.left {
            Some(Side::Left)
        } else if name == self.right {
            Some(Side::Right)
        } else {
            None
        }
    }
}

/// Why a message could not be read.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum TextError {
    /// Unbalanced brackets, an unterminated quote or trailing text.
    #[error("malformed s-expression: {0}")]
    Syntax(String),
    /// Another message than the one expected.
    #[error("not a `{0}` message")]
    WrongMessage(&'static str),
    /// A part that does not fit the protocol.
    #[error("{0}")]
    Malformed(String),
    /// A player of a team with neither of the known names.
    #[error("unknown team name {0:?}")]
    UnknownTeam(String),
}

fn malformed(msg: impl Into<String>) -> TextError {
    TextError::Malformed(msg.into())
}

// ------------------------------------------------------------------ rendering

impl ObjectName {
    /// The bracketed name as printed: `(f c)`, `(b)`, `(p "R" 1)`, `(l t)`, `(F)`, …
    pub fn to_text(&self, names: &TeamNames) -> String {
        match self {
            ObjectName::Landmark(id) => format!("({})", id.landmark().name),
            ObjectName::Ball => "(b)".into(),
            ObjectName::Player(PlayerName { team, unum, goalie }) => match (team, unum) {
                (Some(t), Some(n)) => {
                    let g = if *goalie { " goalie" } else { "" };
                    format!("(p \"{}\" {n}{g})", names.name(*t))
                }
                (Some(t), None) => format!("(p \"{}\")", names.name(*t)),
                (None, _) => "(p)".into(),
            },
            ObjectName::Line(l) => format!("({})", l.name()),
            ObjectName::CloseFlag => "(F)".into(),
            ObjectName::CloseGoal => "(G)".into(),
            ObjectName::CloseBall => "(B)".into(),
            ObjectName::ClosePlayer => "(P)".into(),
        }
    }
}

impl SeenObject {
    /// The entry as printed: `(NAME [DIST] DIR [DISTCHG DIRCHG [BODY HEAD]] [POINT] [t|k])`.
    pub fn to_text(&self, names: &TeamNames) -> String {
        let mut s = String::with_capacity(32);
        self.write(&mut s, names);
        s
    }

    fn write(&self, s: &mut String, names: &TeamNames) {
        s.push('(');
        s.push_str(&self.name.to_text(names));
        if let Some(d) = self.dist {
            s.push(' ');
            write_g(s, d);
        }
        let _ = write!(s, " {}", self.dir);
        if let Some(c) = self.change {
            s.push(' ');
            write_g(s, c.dist);
            s.push(' ');
            write_g(s, c.dir);
            if let Some(f) = self.facing {
                let _ = write!(s, " {} {}", f.body, f.head);
            }
        }
        if let Some(p) = self.point_dir {
            let _ = write!(s, " {p}");
        }
        match self.action {
            Some(PlayerAction::Tackle) => s.push_str(" t"),
            Some(PlayerAction::Kick) => s.push_str(" k"),
            None => {}
        }
        s.push(')');
    }
}

impl See {
    /// The message as the server prints it: `(see T OBJ OBJ …)`.
    pub fn to_text(&self, names: &TeamNames) -> String {
        let mut s = String::with_capacity(24 * self.objects.len() + 16);
        let _ = write!(s, "(see {}", self.time);
        for o in &self.objects {
            s.push(' ');
            o.write(&mut s, names);
        }
        s.push(')');
        s
    }

    /// Reads a protocol-14 `see` message (short names, as the server sends them to a
    /// version ≥ 7 client). Team names are mapped to sides with `names`.
    pub fn parse(text: &str, names: &TeamNames) -> Result<See, TextError> {
        let sx = Sx::parse(text)?;
        let items = sx.list().ok_or(TextError::WrongMessage("see"))?;
        if items.first().and_then(Sx::atom) != Some("see") {
            return Err(TextError::WrongMessage("see"));
        }
        let time = items
            .get(1)
            .and_then(Sx::atom)
            .and_then(|t| t.parse::<u64>().ok())
            .ok_or_else(|| malformed("see: missing or bad time"))?;
        let objects = items[2..]
            .iter()
            .map(|o| parse_object(o, names))
            .collect::<Result<_, _>>()?;
        Ok(See { time, objects })
    }
}

fn parse_object(sx: &Sx<'_>, names: &TeamNames) -> Result<SeenObject, TextError> {
    let items = sx
        .list()
        .ok_or_else(|| malformed("see: an object is not a list"))?;
    let (name_sx, rest) = items
        .split_first()
        .ok_or_else(|| malformed("see: empty object"))?;
    let name = parse_name(name_sx, names)?;
    let mut atoms: Vec<&str> = rest
        .iter()
        .map(|a| {
            a.atom()
                .ok_or_else(|| malformed("see: nested list in an object"))
        })
        .collect::<Result<_, _>>()?;
    let action = match atoms.last() {
        Some(&"k") => Some(PlayerAction::Kick),
        Some(&"t") => Some(PlayerAction::Tackle),
        _ => None,
    };
    if action.is_some() {
        atoms.pop();
    }
    let f = |i: usize| -> Result<f64, TextError> {
        atoms[i]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| malformed(format!("see: `{}` is not a number", atoms[i])))
    };
    let n = |i: usize| -> Result<i32, TextError> {
        atoms[i]
            .parse::<i32>()
            .map_err(|_| malformed(format!("see: `{}` is not an integer", atoms[i])))
    };
    let player = matches!(name, ObjectName::Player(_));
    let mut o = SeenObject {
        name,
        dist: None,
        dir: 0,
        change: None,
        facing: None,
        point_dir: None,
        action,
    };
    match (atoms.len(), player) {
        (1, _) => o.dir = n(0)?,
        (2, _) => {
            o.dist = Some(f(0)?);
            o.dir = n(1)?;
        }
        (3, true) => {
            o.dist = Some(f(0)?);
            o.dir = n(1)?;
            o.point_dir = Some(n(2)?);
        }
        (4, false) => {
            o.dist = Some(f(0)?);
            o.dir = n(1)?;
            o.change = Some(Change {
                dist: f(2)?,
                dir: f(3)?,
            });
        }
        (6 | 7, true) => {
            o.dist = Some(f(0)?);
            o.dir = n(1)?;
            o.change = Some(Change {
                dist: f(2)?,
                dir: f(3)?,
            });
            o.facing = Some(Facing {
                body: n(4)?,
                head: n(5)?,
            });
            if atoms.len() == 7 {
                o.point_dir = Some(n(6)?);
            }
        }
        (k, _) => {
            return Err(malformed(format!(
                "see: {} with {k} numbers",
                name.to_text(names)
            )))
        }
    }
    if action.is_some() && !player {
        return Err(malformed("see: a kick/tackle mark on a non-player"));
    }
    Ok(o)
}

fn parse_name(sx: &Sx<'_>, names: &TeamNames) -> Result<ObjectName, TextError> {
    let items = sx
        .list()
        .ok_or_else(|| malformed("see: an object name is not a list"))?;
    let words: Vec<&str> = items
        .iter()
        .map(|a| a.atom().ok_or_else(|| malformed("see: nested object name")))
        .collect::<Result<_, _>>()?;
    let joined = words.join(" ");
    Ok(match words.as_slice() {
        ["b"] => ObjectName::Ball,
        ["F"] => ObjectName::CloseFlag,
        ["G"] => ObjectName::CloseGoal,
        ["B"] => ObjectName::CloseBall,
        ["P"] => ObjectName::ClosePlayer,
        ["p", rest @ ..] => {
            let team = match rest.first() {
                None => None,
                Some(t) => {
                    let t = t
                        .strip_prefix('"')
                        .and_then(|t| t.strip_suffix('"'))
                        .ok_or_else(|| malformed(format!("see: team name {t} not quoted")))?;
                    Some(
                        names
                            .side_of(t)
                            .ok_or_else(|| TextError::UnknownTeam(t.to_string()))?,
                    )
                }
            };
            let unum = match rest.get(1) {
                None => None,
                Some(u) => Some(
                    u.parse::<u8>()
                        .ok()
                        .filter(|u| (1..=11).contains(u))
                        .ok_or_else(|| malformed(format!("see: bad uniform number {u}")))?,
                ),
            };
            let goalie = match rest.get(2) {
                None => false,
                Some(&"goalie") => true,
                Some(w) => return Err(malformed(format!("see: `{w}` after a player number"))),
            };
            if rest.len() > 3 {
                return Err(malformed(format!("see: bad player name ({joined})")));
            }
            ObjectName::Player(PlayerName { team, unum, goalie })
        }
        ["l", _] => ObjectName::Line(
            LineId::from_name(&joined)
                .ok_or_else(|| malformed(format!("see: unknown line ({joined})")))?,
        ),
        _ => ObjectName::Landmark(
            LandmarkId::from_name(&joined)
                .ok_or_else(|| malformed(format!("see: unknown object ({joined})")))?,
        ),
    })
}

impl SenseBody {
    /// The message as the server prints it to a protocol-14 player. The arm, focus, tackle
    /// and foul parts, which this simulator does not model, are printed in their idle form.
    pub fn to_text(&self) -> String {
        let mut s = String::with_capacity(400);
        let c = &self.counts;
        let _ = write!(
            s,
            "(sense_body {} (view_mode {} {}) (stamina ",
            self.time,
            self.view.quality.name(),
            self.view.width.name()
        );
        write_g(&mut s, self.stamina);
        s.push(' ');
        write_g(&mut s, self.effort);
        s.push(' ');
        write_g(&mut s, self.capacity);
        s.push_str(") (speed ");
        write_g(&mut s, self.speed);
        let _ = write!(
            s,
            " {}) (head_angle {}) (kick {}) (dash {}) (turn {}) (say {}) (turn_neck {}) \
             (catch {}) (move {}) (change_view {}) (arm (movable 0) (expires 0) \
             (target 0 0) (count 0)) (focus (target none) (count 0)) (tackle (expires 0) \
             (count 0)) (collision",
            self.speed_dir,
            self.head_angle,
            c.kick,
            c.dash,
            c.turn,
            c.say,
            c.turn_neck,
            c.catch,
            c.r#move,
            c.change_view
        );
        let k = &self.collision;
        if !(k.ball || k.player || k.post) {
            s.push_str(" none");
        }
        for (on, what) in [
            (k.ball, " (ball)"),
            (k.player, " (player)"),
            (k.post, " (post)"),
        ] {
            if on {
                s.push_str(what);
            }
        }
        s.push_str(") (foul  (charged 0) (card none)))");
        s
    }

    /// Reads a protocol-14 `sense_body` (the parts [`SenseBody`] holds; arm, focus, tackle
    /// and foul are skipped).
    pub fn parse(text: &str) -> Result<SenseBody, TextError> {
        let sx = Sx::parse(text)?;
        let items = sx.list().ok_or(TextError::WrongMessage("sense_body"))?;
        if items.first().and_then(Sx::atom) != Some("sense_body") {
            return Err(TextError::WrongMessage("sense_body"));
        }
        let time = items
            .get(1)
            .and_then(Sx::atom)
            .and_then(|t| t.parse::<u64>().ok())
            .ok_or_else(|| malformed("sense_body: missing or bad time"))?;
        let mut b = SenseBody {
            time,
            view: ViewMode::default(),
            stamina: 0.0,
            effort: 0.0,
            capacity: 0.0,
            speed: 0.0,
            speed_dir: 0,
            head_angle: 0,
            counts: CommandCounts::default(),
            collision: Collision::default(),
        };
        let mut seen = 0u32;
        for item in &items[2..] {
            let Some(parts) = item.list() else {
                return Err(malformed("sense_body: a part is not a list"));
            };
            let Some(key) = parts.first().and_then(Sx::atom) else {
                return Err(malformed("sense_body: a part without a name"));
            };
            let atom = |i: usize| {
                parts
                    .get(i)
                    .and_then(Sx::atom)
                    .ok_or_else(|| malformed(format!("sense_body: ({key} …) too short")))
            };
            let num = |i: usize| -> Result<f64, TextError> {
                let a = atom(i)?;
                a.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| malformed(format!("sense_body: `{a}` is not a number")))
            };
            let int = |i: usize| -> Result<i64, TextError> {
                let a = atom(i)?;
                a.parse::<i64>()
                    .map_err(|_| malformed(format!("sense_body: `{a}` is not an integer")))
            };
            let count = |i: usize| -> Result<u32, TextError> {
                u32::try_from(int(i)?).map_err(|_| malformed("sense_body: negative count"))
            };
            let deg = |i: usize| -> Result<i32, TextError> {
                i32::try_from(int(i)?).map_err(|_| malformed("sense_body: angle out of range"))
            };
            match key {
                "view_mode" => {
                    let q = ViewQuality::from_name(atom(1)?)
                        .ok_or_else(|| malformed("sense_body: bad view quality"))?;
                    let w = ViewWidth::from_name(atom(2)?)
                        .ok_or_else(|| malformed("sense_body: bad view width"))?;
                    b.view = ViewMode::new(w, q);
                    seen |= 1;
                }
                "stamina" => {
                    b.stamina = num(1)?;
                    b.effort = num(2)?;
                    b.capacity = num(3)?;
                    seen |= 2;
                }
                "speed" => {
                    b.speed = num(1)?;
                    b.speed_dir = deg(2)?;
                    seen |= 4;
                }
                "head_angle" => {
                    b.head_angle = deg(1)?;
                    seen |= 8;
                }
                "kick" => b.counts.kick = count(1)?,
                "dash" => b.counts.dash = count(1)?,
                "turn" => b.counts.turn = count(1)?,
                "say" => b.counts.say = count(1)?,
                "turn_neck" => b.counts.turn_neck = count(1)?,
                "catch" => b.counts.catch = count(1)?,
                "move" => b.counts.r#move = count(1)?,
                "change_view" => b.counts.change_view = count(1)?,
                "collision" => {
                    for p in &parts[1..] {
                        match (
                            p.atom(),
                            p.list().and_then(|l| l.first()).and_then(Sx::atom),
                        ) {
                            (Some("none"), _) => {}
                            (_, Some("ball")) => b.collision.ball = true,
                            (_, Some("player")) => b.collision.player = true,
                            (_, Some("post")) => b.collision.post = true,
                            _ => return Err(malformed("sense_body: bad collision")),
                        }
                    }
                }
                _ => {}
            }
        }
        if seen != 15 {
            return Err(malformed(
                "sense_body: view_mode, stamina, speed or head_angle missing",
            ));
        }
        Ok(b)
    }
}

// ------------------------------------------------------------------ s-expressions

/// A parsed s-expression: an atom (a quoted string keeps its quotes) or a list.
#[derive(Debug, Clone, PartialEq)]
enum Sx<'a> {
    Atom(&'a str),
    List(Vec<Sx<'a>>),
}

impl<'a> Sx<'a> {
    fn atom(&self) -> Option<&'a str> {
        match self {
            Sx::Atom(a) => Some(a),
            Sx::List(_) => None,
        }
    }

    fn list(&self) -> Option<&[Sx<'a>]> {
        match self {
            Sx::List(l) => Some(l),
            Sx::Atom(_) => None,
        }
    }

    /// One s-expression, with nothing but white space (or the NUL the server appends)
    /// after it.
    fn parse(text: &'a str) -> Result<Sx<'a>, TextError> {
        let b = text.as_bytes();
        let mut i = 0;
        let sx = Self::parse_at(text, &mut i, 0)?;
        while i < b.len() && (b[i].is_ascii_whitespace() || b[i] == 0) {
            i += 1;
        }
        if i != b.len() {
            return Err(TextError::Syntax("text after the message".into()));
        }
        Ok(sx)
    }

    fn parse_at(text: &'a str, i: &mut usize, depth: usize) -> Result<Sx<'a>, TextError> {
        const MAX_DEPTH: usize = 16;
        let b = text.as_bytes();
        while *i < b.len() && b[*i].is_ascii_whitespace() {
            *i += 1;
        }
        match b.get(*i) {
            None => Err(TextError::Syntax("unexpected end".into())),
            Some(b')') => Err(TextError::Syntax("unexpected `)`".into())),
            Some(b'(') => {
                if depth >= MAX_DEPTH {
                    return Err(TextError::Syntax("nested too deep".into()));
                }
                *i += 1;
                let mut items = Vec::new();
                loop {
                    while *i < b.len() && b[*i].is_ascii_whitespace() {
                        *i += 1;
                    }
                    match b.get(*i) {
                        None => return Err(TextError::Syntax("missing `)`".into())),
                        Some(b')') => {
                            *i += 1;
                            return Ok(Sx::List(items));
                        }
                        _ => items.push(Self::parse_at(text, i, depth + 1)?),
                    }
                }
            }
            Some(b'"') => {
                let start = *i;
                *i += 1;
                while *i < b.len() && b[*i] != b'"' {
                    *i += 1;
                }
                if *i >= b.len() {
                    return Err(TextError::Syntax("unterminated quote".into()));
                }
                *i += 1;
                Ok(Sx::Atom(&text[start..*i]))
            }
            Some(_) => {
                let start = *i;
                while *i < b.len()
                    && !b[*i].is_ascii_whitespace()
                    && !matches!(b[*i], b'(' | b')' | b'"' | 0)
                {
                    *i += 1;
                }
                Ok(Sx::Atom(&text[start..*i]))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmt_g_matches_printf() {
        for (x, s) in [
            (0.0, "0"),
            (-0.0, "-0"),
            (1.0, "1"),
            (-44.0, "-44"),
            (0.1, "0.1"),
            (20.700000000000003, "20.7"),
            (2.43376123, "2.43376"),
            (99999.95, "99999.9"),
            (999999.5, "1e+06"),
            (123456.4, "123456"),
            (0.0001, "0.0001"),
            (0.00009999, "9.999e-05"),
            (-0.27, "-0.27"),
            (1e-300, "1e-300"),
        ] {
            assert_eq!(fmt_g(x), s, "{x:e}");
        }
    }

    #[test]
    fn see_round_trips_and_rejects_bad_text() {
        let names = TeamNames::new("L", "R");
        for text in [
            "(see 0)",
            "(see 3 ((F) 0 -180) ((G) 2.1 40) ((B) 1 -170) ((P) 2.5 100) ((l l) 52.5 90))",
            "(see 44 ((f c) -44) ((b) 15) ((p \"R\" 1) 40) ((p \"L\") -3) ((p) 1) ((l r) 7))",
            "(see 9 ((p \"L\" 2 goalie) 5 1 0.1 -0.4 -30 20 45 t) ((p \"R\") 30 10 k))",
        ] {
            let see = See::parse(text, &names).unwrap();
            assert_eq!(see.to_text(&names), text);
        }
        for bad in [
            "",
            "(see",
            "(see x)",
            "(sense_body 1)",
            "(see 1 ((f q) 1 2))",
            "(see 1 ((b) 1 2 3))",
            "(see 1 ((p \"X\" 1) 1 2))",
            "(see 1 ((p \"R\" 12) 1 2))",
            "(see 1 ((f c) 1 2 k))",
            "(see 1 ((b) 1 nan)) ",
            "(see 1) x",
        ] {
            assert!(See::parse(bad, &names).is_err(), "{bad:?}");
        }
        assert_eq!(
            See::parse("(see 1 ((p \"X\" 1) 1 2))", &names),
            Err(TextError::UnknownTeam("X".into()))
        );
    }

    #[test]
    fn sense_body_round_trips() {
        let text = "(sense_body 2 (view_mode high normal) (stamina 8000 1 130600) (speed 0 -29) \
                    (head_angle 0) (kick 0) (dash 0) (turn 0) (say 0) (turn_neck 0) (catch 0) \
                    (move 0) (change_view 0) (arm (movable 0) (expires 0) (target 0 0) (count 0)) \
                    (focus (target none) (count 0)) (tackle (expires 0) (count 0)) \
                    (collision none) (foul  (charged 0) (card none)))";
        let b = SenseBody::parse(text).unwrap();
        assert_eq!((b.time, b.speed_dir, b.stamina), (2, -29, 8000.0));
        assert_eq!(b.to_text(), text);
        let mut c = b.clone();
        c.collision.ball = true;
        c.collision.player = true;
        let t = c.to_text();
        assert!(t.contains("(collision (ball) (player))"));
        assert_eq!(SenseBody::parse(&t).unwrap(), c);
        assert!(SenseBody::parse("(sense_body 1 (speed 0 0))").is_err());
        assert!(SenseBody::parse("(see 1)").is_err());
    }
}
