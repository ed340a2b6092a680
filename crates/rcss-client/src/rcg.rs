//! The rcssserver game log, text format version 5 (`ULG5`): a strict reader and a writer.
//!
//! The layout follows logs written by rcssserver 14.0.3 (`server::game_log_version=5`):
//! the header line `ULG5`, then one s-expression a line: `(server_param …)`,
//! `(player_param …)`, `(player_type …)` lines, and per cycle `(playmode T mode)` when the
//! mode changes, `(team T left right score_l score_r)` and
//! `(show T ((b) x y vx vy) ((l 1) type state x y vx vy body neck (v h 90)
//! (s stamina effort recovery capacity) (c 11 counts)) …)` with all 22 player slots, plus
//! `(msg T board "text")` lines. Monitors and log players (rcssmonitor, soccerwindow2) replay
//! it. Numbers are printed as C++ streams print them (6 significant digits, `%g`), after the
//! server's quantisation (positions and velocities to 1e−4, angles to 1e−3 degrees).

use std::collections::BTreeMap;
use std::fmt::Write as _;

/// A parse error with its line number (1-based).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("game log line {line}: {message}")]
pub struct RcgError {
    /// Line number, 1-based.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

use soccer_sim::vision::fmt_g;

use crate::sexp::{parse_one, Sexp};

/// The ball in a `show`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShowBall {
    /// x, y, vx, vy.
    pub state: [f64; 4],
}

/// One player slot in a `show`.
#[derive(Debug, Clone, PartialEq)]
pub struct ShowPlayer {
    /// `l` or `r`.
    pub side: char,
    /// Uniform number 1…11.
    pub unum: u8,
    /// Player type id.
    pub player_type: u32,
    /// State flags (hex in the log: 0x1 = enabled, 0x2 = kicked, …).
    pub state: u32,
    /// x, y, vx, vy.
    pub kinematics: [f64; 4],
    /// Body angle, degrees.
    pub body: f64,
    /// Neck angle relative to the body, degrees.
    pub neck: f64,
    /// View quality (`h` or `l`) and width, degrees.
    pub view: (char, f64),
    /// Stamina, effort, recovery, capacity.
    pub stamina: [f64; 4],
    /// Command counts: kick dash turn catch move turn_neck change_view say tackle pointto
    /// attentionto.
    pub counts: [u64; 11],
}

/// One `show` line.
#[derive(Debug, Clone, PartialEq)]
pub struct Show {
    /// Cycle.
    pub time: u64,
    /// Ball.
    pub ball: ShowBall,
    /// The 22 player slots, left 1…11 then right 1…11.
    pub players: Vec<ShowPlayer>,
}

/// A whole game log.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GameLog {
    /// `server_param` name → value text.
    pub server_params: BTreeMap<String, String>,
    /// `player_param` name → value text.
    pub player_params: BTreeMap<String, String>,
    /// One map per `player_type` line.
    pub player_types: Vec<BTreeMap<String, String>>,
    /// `(playmode T mode)` lines.
    pub playmodes: Vec<(u64, String)>,
    /// `(team T left right score_l score_r)` lines: time, names.
    pub teams: Vec<(u64, String, String)>,
    /// Every `show`, in order.
    pub shows: Vec<Show>,
    /// `(msg T board "text")` lines.
    pub msgs: Vec<(u64, String)>,
}

fn err(line: usize, message: impl Into<String>) -> RcgError {
    RcgError {
        line,
        message: message.into(),
    }
}

fn param_map(items: &[Sexp<'_>], line: usize) -> Result<BTreeMap<String, String>, RcgError> {
    let mut m = BTreeMap::new();
    for it in items {
        let l = it
            .list()
            .filter(|l| l.len() == 2)
            .ok_or_else(|| err(line, "a parameter must be (name value)"))?;
        let (Some(k), Some(v)) = (l[0].atom(), l[1].text()) else {
            return Err(err(line, "a parameter must be (name value)"));
        };
        if m.insert(k.to_string(), v.to_string()).is_some() {
            return Err(err(line, format!("parameter {k} given twice")));
        }
    }
    Ok(m)
}

fn atom<'a>(e: &Sexp<'a>, line: usize, what: &str) -> Result<&'a str, RcgError> {
    e.text()
        .ok_or_else(|| err(line, format!("{what}: expected a value, found a list")))
}

fn number(e: &Sexp<'_>, line: usize, what: &str) -> Result<f64, RcgError> {
    let a = atom(e, line, what)?;
    let v: f64 = a
        .parse()
        .map_err(|_| err(line, format!("{what}: not a number: {a:?}")))?;
    if !v.is_finite() {
        return Err(err(line, format!("{what}: not finite: {a:?}")));
    }
    Ok(v)
}

fn integer(e: &Sexp<'_>, line: usize, what: &str) -> Result<u64, RcgError> {
    let a = atom(e, line, what)?;
    a.parse()
        .map_err(|_| err(line, format!("{what}: not a non-negative integer: {a:?}")))
}

fn tagged<'a, 's>(
    e: &'a Sexp<'s>,
    tag: &str,
    len: usize,
    line: usize,
) -> Result<&'a [Sexp<'s>], RcgError> {
    let l = e
        .list()
        .ok_or_else(|| err(line, format!("expected ({tag} …)")))?;
    if l.first().and_then(Sexp::atom) != Some(tag) || l.len() != len {
        return Err(err(
            line,
            format!("expected ({tag} …) with {} values", len - 1),
        ));
    }
    Ok(&l[1..])
}

fn parse_player(e: &Sexp<'_>, line: usize) -> Result<ShowPlayer, RcgError> {
    let l = e
        .list()
        .ok_or_else(|| err(line, "a player must be a list"))?;
    if l.len() != 12 {
        return Err(err(
            line,
            format!("a player has 12 parts ((side unum) type state x y vx vy body neck (v …) (s …) (c …)), found {}", l.len()),
        ));
    }
    let id = l[0]
        .list()
        .filter(|x| x.len() == 2)
        .ok_or_else(|| err(line, "player id must be (side unum)"))?;
    let side = match atom(&id[0], line, "side")? {
        "l" => 'l',
        "r" => 'r',
        s => return Err(err(line, format!("side must be l or r, found {s:?}"))),
    };
    let unum = integer(&id[1], line, "unum")?;
    if !(1..=11).contains(&unum) {
        return Err(err(line, format!("uniform number {unum} outside 1..=11")));
    }
    let player_type = integer(&l[1], line, "type")? as u32;
    let st = atom(&l[2], line, "state")?;
    let state = match st.strip_prefix("0x") {
        Some(h) => u32::from_str_radix(h, 16),
        None => st.parse(),
    }
    .map_err(|_| err(line, format!("state: not a hex flag word: {st:?}")))?;
    let mut kin = [0.0; 4];
    for (i, k) in kin.iter_mut().enumerate() {
        *k = number(&l[3 + i], line, "player x/y/vx/vy")?;
    }
    let body = number(&l[7], line, "body")?;
    let neck = number(&l[8], line, "neck")?;
    let v = tagged(&l[9], "v", 3, line)?;
    let q = match atom(&v[0], line, "view quality")? {
        "h" => 'h',
        "l" => 'l',
        s => {
            return Err(err(
                line,
                format!("view quality must be h or l, found {s:?}"),
            ))
        }
    };
    let width = number(&v[1], line, "view width")?;
    let s = tagged(&l[10], "s", 5, line)?;
    let mut stamina = [0.0; 4];
    for (i, x) in stamina.iter_mut().enumerate() {
        *x = number(&s[i], line, "stamina values")?;
    }
    let c = tagged(&l[11], "c", 12, line)?;
    let mut counts = [0u64; 11];
    for (i, x) in counts.iter_mut().enumerate() {
        *x = integer(&c[i], line, "counts")?;
    }
    Ok(ShowPlayer {
        side,
        unum: unum as u8,
        player_type,
        state,
        kinematics: kin,
        body,
        neck,
        view: (q, width),
        stamina,
        counts,
    })
}

fn parse_show(items: &[Sexp<'_>], line: usize) -> Result<Show, RcgError> {
    if items.len() != 24 {
        return Err(err(
            line,
            format!(
                "a show has the time, the ball and 22 players; found {} parts",
                items.len()
            ),
        ));
    }
    let time = integer(&items[0], line, "time")?;
    let b = items[1]
        .list()
        .filter(|b| b.len() == 5)
        .ok_or_else(|| err(line, "the ball must be ((b) x y vx vy)"))?;
    if b[0] != Sexp::List(vec![Sexp::Atom("b")]) {
        return Err(err(line, "the ball must start with (b)"));
    }
    let mut ball = [0.0; 4];
    for (i, x) in ball.iter_mut().enumerate() {
        *x = number(&b[1 + i], line, "ball")?;
    }
    let mut players = Vec::with_capacity(22);
    for (k, e) in items[2..].iter().enumerate() {
        let p = parse_player(e, line)?;
        let (side, unum) = if k < 11 { ('l', k + 1) } else { ('r', k - 10) };
        if p.side != side || usize::from(p.unum) != unum {
            return Err(err(
                line,
                format!(
                    "player slot {} must be ({side} {unum}), found ({} {})",
                    k + 1,
                    p.side,
                    p.unum
                ),
            ));
        }
        players.push(p);
    }
    Ok(Show {
        time,
        ball: ShowBall { state: ball },
        players,
    })
}

/// Reads a ULG5 game log strictly: every line must be one of the known records with
/// exactly the expected shape; show times never decrease.
pub fn read(text: &str) -> Result<GameLog, RcgError> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, "ULG5")) => {}
        Some((_, other)) => {
            return Err(err(
                1,
                format!("expected the header ULG5, found {:?}", truncate(other)),
            ))
        }
        None => return Err(err(1, "empty file")),
    }
    let mut log = GameLog::default();
    for (i, raw) in lines {
        let line = i + 1;
        if raw.trim().is_empty() {
            continue;
        }
        let e = parse_one(raw).map_err(|m| err(line, m.to_string()))?;
        let l = e
            .list()
            .filter(|l| !l.is_empty())
            .ok_or_else(|| err(line, "expected a (record …)"))?;
        let tag = atom(&l[0], line, "record name")?;
        match tag {
            "server_param" => log.server_params = param_map(&l[1..], line)?,
            "player_param" => log.player_params = param_map(&l[1..], line)?,
            "player_type" => log.player_types.push(param_map(&l[1..], line)?),
            "playmode" => {
                if l.len() != 3 {
                    return Err(err(line, "expected (playmode T mode)"));
                }
                log.playmodes.push((
                    integer(&l[1], line, "time")?,
                    atom(&l[2], line, "mode")?.to_string(),
                ));
            }
            "team" => {
                if l.len() != 6 {
                    return Err(err(line, "expected (team T left right score_l score_r)"));
                }
                integer(&l[4], line, "score")?;
                integer(&l[5], line, "score")?;
                log.teams.push((
                    integer(&l[1], line, "time")?,
                    atom(&l[2], line, "team name")?.to_string(),
                    atom(&l[3], line, "team name")?.to_string(),
                ));
            }
            "show" => {
                let s = parse_show(&l[1..], line)?;
                if log.shows.last().is_some_and(|p| p.time > s.time) {
                    return Err(err(line, "show times must not decrease"));
                }
                log.shows.push(s);
            }
            "msg" => {
                if l.len() != 4 {
                    return Err(err(line, "expected (msg T board \"text\")"));
                }
                log.msgs.push((
                    integer(&l[1], line, "time")?,
                    atom(&l[3], line, "text")?.to_string(),
                ));
            }
            other => return Err(err(line, format!("unknown record ({other} …)"))),
        }
    }
    if log.server_params.is_empty() {
        return Err(err(1, "no server_param line"));
    }
    if log.shows.is_empty() {
        return Err(err(1, "no show line"));
    }
    Ok(log)
}

fn truncate(s: &str) -> String {
    s.chars().take(40).collect()
}

/// One player's state for [`Writer::show`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerFrame {
    /// `l` or `r`.
    pub side: char,
    /// Uniform number 1…11.
    pub unum: u8,
    /// x, y (m), vx, vy (m/cycle).
    pub kinematics: [f64; 4],
    /// Body angle, degrees.
    pub body: f64,
    /// Stamina, effort, recovery, capacity.
    pub stamina: [f64; 4],
    /// Kick, dash and turn counts so far.
    pub kick_dash_turn: [u64; 3],
    /// True when the player kicked in this cycle (state flag 0x2).
    pub kicked: bool,
}

/// Writes a ULG5 game log line by line.
#[derive(Debug, Default)]
pub struct Writer {
    out: String,
    last_mode: Option<String>,
}

impl Writer {
    /// Starts a log: the header, `server_param` (the given name/value pairs),
    /// `player_param` and one `player_type` line.
    pub fn new(
        server_params: &[(String, String)],
        player_params: &[(String, String)],
        player_type: &[(String, String)],
    ) -> Self {
        let mut out = String::from("ULG5\n");
        for (tag, pairs) in [
            ("server_param", server_params),
            ("player_param", player_params),
            ("player_type", player_type),
        ] {
            out.push('(');
            out.push_str(tag);
            out.push(' ');
            for (k, v) in pairs {
                if v.is_empty() || v.contains(|c: char| c.is_whitespace() || "()\"".contains(c)) {
                    let _ = write!(out, "({k} \"{}\")", v.replace('"', "'"));
                } else {
                    let _ = write!(out, "({k} {v})");
                }
            }
            out.push_str(")\n");
        }
        Writer {
            out,
            last_mode: None,
        }
    }

    /// Writes one cycle: the play mode when it changed, the team line and the show with
    /// all 22 slots; players not given are written disabled and parked off the pitch
    /// action, as the server writes unconnected slots.
    pub fn show(
        &mut self,
        time: u64,
        mode: &str,
        teams: (&str, &str),
        ball: [f64; 4],
        players: &[PlayerFrame],
    ) {
        if self.last_mode.as_deref() != Some(mode) {
            let _ = writeln!(self.out, "(playmode {time} {mode})");
            self.last_mode = Some(mode.to_string());
        }
        let _ = writeln!(self.out, "(team {time} {} {} 0 0)", teams.0, teams.1);
        let q4 = |v: f64| fmt_g(soccer_sim::vision::quantize(v, 1e-4));
        let _ = write!(
            self.out,
            "(show {time} ((b) {} {} {} {})",
            q4(ball[0]),
            q4(ball[1]),
            q4(ball[2]),
            q4(ball[3])
        );
        for side in ['l', 'r'] {
            for unum in 1..=11u8 {
                let sign = if side == 'l' { -1.0 } else { 1.0 };
                match players.iter().find(|p| p.side == side && p.unum == unum) {
                    Some(p) => {
                        let k = p.kinematics;
                        let state = 0x1 | if p.kicked { 0x2 } else { 0 };
                        let _ = write!(
                            self.out,
                            " (({side} {unum}) 0 0x{state:x} {} {} {} {} {} 0 (v h 90) (s {} {} {} {}) (c {} {} {} 0 0 0 0 0 0 0 0))",
                            q4(k[0]),
                            q4(k[1]),
                            q4(k[2]),
                            q4(k[3]),
                            fmt_g(soccer_sim::vision::quantize(p.body, 1e-3)),
                            fmt_g(p.stamina[0]),
                            fmt_g(p.stamina[1]),
                            fmt_g(p.stamina[2]),
                            fmt_g(p.stamina[3]),
                            p.kick_dash_turn[0],
                            p.kick_dash_turn[1],
                            p.kick_dash_turn[2],
                        );
                    }
                    None => {
                        let _ = write!(
                            self.out,
                            " (({side} {unum}) 0 0 {} -37 0 0 0 0 (v h 90) (s 8000 1 1 130600) (c 0 0 0 0 0 0 0 0 0 0 0))",
                            fmt_g(sign * 3.0 * f64::from(unum))
                        );
                    }
                }
            }
        }
        self.out.push_str(")\n");
    }

    /// Adds a `(msg T 1 "text")` line (quotes in the text become apostrophes).
    pub fn msg(&mut self, time: u64, text: &str) {
        let _ = writeln!(self.out, "(msg {time} 1 \"{}\")", text.replace('"', "'"));
    }

    /// The log text.
    pub fn finish(self) -> String {
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deep_nesting_and_garbage_are_errors_not_panics() {
        let deep = format!(
            "ULG5\n(server_param (a 1))\n{}{}\n",
            "(".repeat(100_000),
            ")".repeat(100_000)
        );
        assert!(read(&deep).is_err());
        assert!(read("ULG5\n(server_param (a 1))\n(show 1 ((b) 0 0 0 0)\n").is_err());
        assert!(read("ULG5\n(server_param (a 1)) trailing\n").is_err());
    }

    #[test]
    fn reader_rejects_bad_logs_with_a_line_number() {
        assert_eq!(read("").unwrap_err().line, 1);
        assert!(read("ULG4\n").is_err());
        let e = read("ULG5\n(server_param (a 1))\n(show 1 ((b) 0 0 0))\n").unwrap_err();
        assert_eq!(e.line, 3);
        let e = read("ULG5\n(server_param (a 1))\n(bogus 1)\n").unwrap_err();
        assert!(e.message.contains("unknown record"));
    }

    #[test]
    fn written_log_reads_back() {
        let mut w = Writer::new(
            &[("ball_decay".into(), "0.94".into())],
            &[],
            &[("id".into(), "0".into())],
        );
        let p = PlayerFrame {
            side: 'l',
            unum: 1,
            kinematics: [-3.123456, 2.0, 0.1, 0.0],
            body: 45.00049,
            stamina: [7955.0, 1.0, 1.0, 130555.0],
            kick_dash_turn: [0, 1, 0],
            kicked: true,
        };
        w.show(
            1,
            "play_on",
            ("L", "R"),
            [0.0, 0.0, 1.0, 0.0],
            std::slice::from_ref(&p),
        );
        w.show(2, "play_on", ("L", "R"), [1.0, 0.0, 0.94, 0.0], &[p]);
        w.msg(2, "episode \"1\" win");
        let log = read(&w.finish()).unwrap();
        assert_eq!(log.shows.len(), 2);
        assert_eq!(log.playmodes.len(), 1);
        let l1 = &log.shows[0].players[0];
        assert_eq!(l1.kinematics[0], -3.1235);
        assert_eq!(l1.body, 45.0);
        assert_eq!(l1.state, 0x3);
        assert_eq!(log.shows[0].players[11].state, 0);
    }
}
