//! The clients against a fake server that replays the five transcripts of the real
//! rcssserver 14.0.3 over loopback UDP (127.0.0.1 only). The fake server sends each
//! recorded server datagram once the client datagrams that caused it have arrived
//! (replies: the same client's earlier commands; `hear`: every earlier command; cycle
//! messages: every earlier `(done)`), checks every client datagram against the
//! transcript (kind and order; exact text except the numbers of turn / dash / kick), and
//! stops by itself. Every wait is bounded.

mod common;

use std::time::Duration;

use common::{index, load, FakeServer, Line, Options};
use rcss_client::live::read_cycle;
use rcss_client::message::{Fullstate, HearSender, ServerErrorCode};
use rcss_client::{
    Adversary, ClientError, Cycle, MoveTarget, OkReply, PlayMode, PlayerClient, PlayerCommand,
    PlayerConfig, PlayerCycle, PlayerRef, Session, SessionConfig, Side, Timeouts, TrainerCommand,
};

fn timeouts() -> Timeouts {
    Timeouts {
        reply: Duration::from_secs(2),
        poll: Duration::from_millis(20),
    }
}

fn config(server: &FakeServer, version: u32) -> SessionConfig {
    SessionConfig {
        trainer_port: server.trainer_port,
        version,
        timeouts: timeouts(),
        ..SessionConfig::new("127.0.0.1", server.player_port)
    }
}

/// The right player's messages of a session that connected it.
fn right(c: &Cycle) -> &PlayerCycle {
    c.right.as_ref().expect("this program's right player")
}

/// The right player of a session that connected it.
fn right_client(s: &mut Session) -> &mut PlayerClient {
    s.right.as_mut().expect("this program's right player")
}

fn last_cycle(lines: &[Line]) -> u32 {
    lines.iter().map(|l| l.cycle).max().unwrap_or(0)
}

/// Every message of the cycle parsed, no `(error …)`.
fn assert_parsed(c: &Cycle) {
    let clients = [("l1", Some(&c.left)), ("r1", c.right.as_ref())];
    for (who, pc) in clients.into_iter().filter_map(|(w, p)| Some((w, p?))) {
        assert!(
            pc.unparsed.is_empty() && pc.errors.is_empty(),
            "cycle {}: {who} could not parse {:?} / errors {:?}",
            c.time,
            pc.unparsed,
            pc.errors
        );
    }
    assert!(
        c.trainer.unparsed.is_empty() && c.trainer.errors.is_empty(),
        "cycle {}: trainer {:?} {:?}",
        c.time,
        c.trainer.unparsed,
        c.trainer.errors
    );
}

fn connect_replay(name: &str, version: u32) {
    let lines = load(name);
    let last = last_cycle(&lines);
    let server = FakeServer::start(lines, Options::default());
    let mut cfg = config(&server, version);
    cfg.ear = true;
    cfg.warmup_cycles = 3; // the recorder ran three full time-0 cycles before play_on
    let mut s = Session::connect(&cfg).expect("connect");
    assert_eq!(s.left.side().letter(), 'l');
    assert_eq!(right_client(&mut s).side().letter(), 'r');
    assert_eq!(s.trainer.server_info().player_types.len(), 18);
    s.kick_off().expect("kick off");
    for t in 1..=last {
        let c = s.wait_cycle().expect("cycle");
        assert_eq!(c.time, t);
        assert_parsed(&c);
        let fs = c.left.fullstate.as_ref().expect("fullstate");
        assert!(fs.play_mode.is_play_on());
        assert_eq!(fs.players.len(), 2);
        assert_eq!(
            c.trainer
                .see_global
                .as_ref()
                .expect("see_global")
                .players
                .len(),
            2
        );
        if t < last {
            s.done().expect("done");
        }
    }
    server.finish().assert_clean(name);
}

#[test]
fn connect_v14() {
    connect_replay("connect_v14", 14);
}

#[test]
fn connect_v9() {
    connect_replay("connect_v9", 9);
}

fn player_command(text: &str) -> PlayerCommand {
    let t = text.trim_start_matches('(').trim_end_matches(')');
    let parts: Vec<&str> = t.split_whitespace().collect();
    let num = |i: usize| parts[i].parse::<f64>().expect("number");
    match parts[0] {
        "turn" => PlayerCommand::Turn { moment: num(1) },
        "dash" => PlayerCommand::Dash {
            power: num(1),
            direction: None,
        },
        "kick" => PlayerCommand::Kick {
            power: num(1),
            direction: num(2),
        },
        other => panic!("unexpected recorded command {other}"),
    }
}

fn trainer_command(text: &str) -> TrainerCommand {
    if text == "(recover)" {
        return TrainerCommand::Recover;
    }
    let (target, rest) = if let Some(rest) = text.strip_prefix("(move (ball) ") {
        (MoveTarget::Ball, rest)
    } else {
        let rest = text.strip_prefix("(move (player ").expect("a move");
        let (who, rest) = rest.split_once(") ").expect("player");
        let (team, unum) = who.split_once(' ').expect("team unum");
        (
            MoveTarget::Player {
                team: team.into(),
                unum: unum.parse().expect("unum"),
            },
            rest,
        )
    };
    let v: Vec<f64> = rest
        .trim_end_matches(')')
        .split_whitespace()
        .map(|x| x.parse().expect("number"))
        .collect();
    TrainerCommand::Move {
        target,
        x: v[0],
        y: v[1],
        body_deg: Some(v[2]),
        vel: Some((v[3], v[4])),
    }
}

fn norm180(mut a: f64) -> f64 {
    a = (a + 180.0).rem_euclid(360.0) - 180.0;
    if a == -180.0 {
        180.0
    } else {
        a
    }
}

const KICKABLE: f64 = 1.085;

/// The recorder's coach (README "The scripted dribbling loop"): an episode ends at cycle
/// 1, when the adversary was within reach of the ball for two cycles, when the ball left
/// [-10, 10]², or after `cut` cycles; the next episode's recorded trainer commands are
/// then sent (each acknowledged) and the think phase ends with `(done)`.
struct RecorderCoach {
    name: &'static str,
    episodes: Vec<serde_json::Value>,
    cut: u32,
    episode: usize,
    start: u32,
    close: u32,
    resets: Vec<u32>,
}

impl RecorderCoach {
    fn new(name: &'static str, cut: u32) -> RecorderCoach {
        let episodes = index()[name]["episodes"]
            .as_array()
            .expect("episodes")
            .clone();
        RecorderCoach {
            name,
            episodes,
            cut,
            episode: 0,
            start: 0,
            close: 0,
            resets: Vec::new(),
        }
    }

    /// True when cycle `t` ended an episode (the reset is sent, and `(done)`).
    fn judge(&mut self, s: &mut Session, t: u32, ball: (f64, f64), adv: (f64, f64)) -> bool {
        self.close = if (ball.0 - adv.0).hypot(ball.1 - adv.1) <= KICKABLE {
            self.close + 1
        } else {
            0
        };
        let end = t == 1
            || self.close >= 2
            || ball.0.abs() > 10.0
            || ball.1.abs() > 10.0
            || t - self.start >= self.cut;
        if !end {
            return false;
        }
        self.resets.push(t);
        let commands = self.episodes[self.episode]["trainer"]
            .as_array()
            .expect("commands");
        for text in commands {
            let cmd = trainer_command(text.as_str().expect("text"));
            let ok = s.trainer.command(&cmd).expect("trainer reply");
            assert!(matches!(ok, OkReply::Move | OkReply::Recover), "{ok:?}");
        }
        self.episode += 1;
        self.start = t;
        self.close = 0;
        s.done().expect("done");
        true
    }

    /// The episode ends it saw are the recorder's (`index.json`).
    fn assert_recorded(&self) {
        let recorded: Vec<u32> = self
            .episodes
            .iter()
            .map(|e| e["reset_cycle"].as_u64().expect("cycle") as u32)
            .collect();
        assert_eq!(self.resets, recorded, "{}: episode ends", self.name);
    }
}

/// The recorder's dribbler (README "The scripted dribbling loop"), from its fullstate:
/// `(kick 40 D)` toward +x when the ball is within reach, else a turn toward the ball if
/// it is more than 12 degrees off, else `(dash 80)`.
fn dribbler_command(fs: &Fullstate, unum: u8) -> PlayerCommand {
    let me = fs
        .player(Side::Left, unum)
        .expect("the dribbler in its fullstate");
    let (dx, dy) = (fs.ball.pos.0 - me.pos.0, fs.ball.pos.1 - me.pos.1);
    if dx.hypot(dy) <= KICKABLE {
        return PlayerCommand::Kick {
            power: 40.0,
            direction: norm180(-me.body_deg),
        };
    }
    let a = norm180(dy.atan2(dx).to_degrees() - me.body_deg);
    if a.abs() > 12.0 {
        PlayerCommand::Turn { moment: a }
    } else {
        PlayerCommand::Dash {
            power: 80.0,
            direction: None,
        }
    }
}

/// The recorder's dribbling loop (README "The scripted dribbling loop"), computed from
/// the parsed messages: the coach ends episodes from `see_global`, the dribbler acts on
/// its `fullstate`, the adversary kicks when its `fullstate` says the ball is kickable.
/// Only two things come from the recording: the adversary's start positions (random in
/// the recorder) and its turn-or-dash choice when not kickable (its intercept forecast is
/// not specified in enough detail to recompute).
fn dribble_replay(name: &'static str, version: u32) {
    let lines = load(name);
    let last = last_cycle(&lines);
    let mut coach = RecorderCoach::new(name, 45);
    let adversary: std::collections::HashMap<u32, String> = lines
        .iter()
        .filter(|l| {
            l.client == "r1" && l.to_server && matches!(common::head(&l.msg), "turn" | "dash")
        })
        .map(|l| (l.cycle, l.msg.clone()))
        .collect();
    let server = FakeServer::start(lines, Options::default());
    let mut s = Session::connect(&config(&server, version)).expect("connect");
    s.kick_off().expect("kick off");
    for t in 1..=last {
        let c = s.wait_cycle().expect("cycle");
        assert_eq!(c.time, t);
        assert_parsed(&c);
        if t == last {
            break;
        }
        // Coach: episode end from the trainer's exact view.
        let sg = c.trainer.see_global.as_ref().expect("see_global");
        let ball = sg.ball.expect("ball").pos;
        let adv = sg.player("R", 1).expect("adversary").pos;
        if coach.judge(&mut s, t, ball, adv) {
            continue;
        }
        // Dribbler.
        let fs = c.left.fullstate.as_ref().expect("fullstate");
        s.left.send(&dribbler_command(fs, 1)).expect("send");
        // Adversary.
        let fs = right(&c).fullstate.as_ref().expect("fullstate");
        let me = fs.player(Side::Right, 1).expect("r1");
        let (dx, dy) = (fs.ball.pos.0 - me.pos.0, fs.ball.pos.1 - me.pos.1);
        let cmd = if dx.hypot(dy) <= KICKABLE {
            PlayerCommand::Kick {
                power: 60.0,
                direction: norm180(180.0 - me.body_deg),
            }
        } else {
            player_command(
                adversary
                    .get(&t)
                    .unwrap_or_else(|| panic!("cycle {t}: no recorded adversary move")),
            )
        };
        right_client(&mut s).send(&cmd).expect("send");
        s.done().expect("done");
    }
    coach.assert_recorded();
    server.finish().assert_clean(name);
}

#[test]
fn dribble_v14() {
    dribble_replay("dribble_v14", 14);
}

#[test]
fn dribble_v9() {
    dribble_replay("dribble_v9", 9);
}

fn refused(r: Result<OkReply, ClientError>) -> ServerErrorCode {
    match r {
        Err(ClientError::Refused { code, .. }) => code,
        other => panic!("expected a refusal, got {other:?}"),
    }
}

/// Every case of the table in the README, in order, with the client's handling checked.
#[test]
fn errors_v14() {
    let lines = load("errors_v14");
    let server = FakeServer::start(lines, Options::default());
    let cfg = config(&server, 14);
    let pcfg = PlayerConfig {
        timeouts: timeouts(),
        ..PlayerConfig::new("127.0.0.1", server.player_port, "L", 14)
    };
    // Three failed inits: typed refusals, and the client is not connected.
    let fail = |text: &str| match PlayerClient::connect_with_text(&pcfg, text) {
        Err(ClientError::Refused { code, .. }) => code,
        other => panic!("{text}: expected a refusal, got {other:?}"),
    };
    assert_eq!(fail("(init)"), ServerErrorCode::UnknownCommand);
    let v99 = PlayerConfig {
        init: rcss_client::PlayerInit {
            version: 99,
            ..pcfg.init.clone()
        },
        ..pcfg.clone()
    };
    match PlayerClient::connect(&v99) {
        Err(ClientError::Refused { code, .. }) => {
            assert_eq!(
                code,
                ServerErrorCode::NoMorePlayerOrGoalieOrIllegalClientVersion
            )
        }
        other => panic!("version 99: {other:?}"),
    }
    assert_eq!(
        fail("(init L (version abc))"),
        ServerErrorCode::IllegalCommandForm
    );
    // Then a correct connection.
    let mut s = Session::connect(&cfg).expect("connect");
    s.kick_off().expect("kick off");
    let mut prev: Option<Cycle> = None;
    for t in 1..=29u32 {
        let c = s.wait_cycle().expect("cycle");
        assert_eq!(c.time, t);
        for u in [&c.left.unparsed, &right(&c).unparsed, &c.trainer.unparsed] {
            assert!(u.is_empty(), "cycle {t}: {u:?}");
        }
        // Effects of the previous cycle's case.
        let l_errors = &c.left.errors;
        match t {
            3..=8 => assert_eq!(
                l_errors,
                &[ServerErrorCode::IllegalCommandForm],
                "cycle {t}"
            ),
            _ => assert!(l_errors.is_empty(), "cycle {t}: {l_errors:?}"),
        }
        let lb = c.left.sense_body.as_ref().expect("sense_body");
        let pb = prev.as_ref().and_then(|p| p.left.sense_body.clone());
        match t {
            9 => assert_eq!(
                lb.counters.dash,
                pb.expect("prev").counters.dash + 1,
                "two dashes count once"
            ),
            10 => {
                let pb = pb.expect("prev");
                assert_eq!(
                    (lb.counters.turn, lb.counters.dash),
                    (pb.counters.turn + 1, pb.counters.dash)
                );
            }
            11 => {
                let r1 = right(&c)
                    .fullstate
                    .as_ref()
                    .expect("fs")
                    .player(Side::Right, 1)
                    .expect("r1")
                    .clone();
                assert!(r1.flags.kicked, "k flag after a kick out of reach");
            }
            14 => assert_eq!(lb.head_angle_deg, 90.0, "turn_neck clamped"),
            15 => {
                assert!(c
                    .left
                    .hear
                    .iter()
                    .any(|h| h.sender == HearSender::Own && h.message == "hello"));
                assert!(right(&c).hear.iter().any(|h| matches!(
                    h.sender,
                    HearSender::Direction {
                        teammate: Some(false),
                        ..
                    }
                )));
                assert!(c.trainer.hear.iter().any(
                    |h| matches!(&h.sender, HearSender::Player { team, unum: 1 } if team == "L")
                ));
            }
            28 => {
                assert!(c
                    .left
                    .hear
                    .iter()
                    .any(|h| h.sender == HearSender::Coach && h.message == "hello players"));
                assert!(c
                    .trainer
                    .hear
                    .iter()
                    .any(|h| h.sender == HearSender::Referee && h.message == "hello players"));
            }
            _ => {}
        }
        let left_done = true;
        let mut right_done = true;
        match t {
            1 => {
                assert_eq!(
                    s.trainer.command(&TrainerCommand::Ear(true)).expect("ear"),
                    OkReply::Ear(true)
                );
                for text in [
                    "(move (player L 1) -8 0 0 0 0)",
                    "(move (ball) -7.5 0 0 0 0)",
                    "(move (player R 1) 5 5 180 0 0)",
                ] {
                    assert_eq!(
                        s.trainer.command(&trainer_command(text)).expect("move"),
                        OkReply::Move
                    );
                }
            }
            2 => s.left.send_raw("(dash abc)").expect("send"),
            3 => s.left.send_raw("(kick 100)").expect("send"),
            4 => s.left.send_raw("(turn)").expect("send"),
            5 => s.left.send_raw("(fly 10)").expect("send"),
            6 => s.left.send_raw("hello").expect("send"),
            7 => s.left.send_raw("(dash 50").expect("send"),
            8 => {
                let dash = PlayerCommand::Dash {
                    power: 50.0,
                    direction: None,
                };
                s.left.send(&dash).expect("send");
                s.left.send(&dash).expect("send");
            }
            9 => s.left.send_raw("(turn 10)(dash 30)").expect("send"),
            10 => right_client(&mut s)
                .send(&PlayerCommand::Kick {
                    power: 100.0,
                    direction: 0.0,
                })
                .expect("send"),
            11 => s
                .left
                .send(&PlayerCommand::Dash {
                    power: 500.0,
                    direction: None,
                })
                .expect("send"),
            12 => s
                .left
                .send(&PlayerCommand::Move { x: -10.0, y: 0.0 })
                .expect("send"),
            13 => s
                .left
                .send(&PlayerCommand::TurnNeck { angle: 200.0 })
                .expect("send"),
            14 => s
                .left
                .send(&PlayerCommand::Say("hello".into()))
                .expect("send"),
            15 => s.left.send(&PlayerCommand::SenseBody).expect("send"),
            16 => s
                .left
                .send(&PlayerCommand::Catch { direction: 0.0 })
                .expect("send"),
            17 => s.left.done().expect("first done"),
            18 => right_done = false, // the server steps anyway after its step timeout
            19 => assert_eq!(
                refused(s.trainer.command_raw("(fly 10)")),
                ServerErrorCode::UnknownCommand
            ),
            20 => assert_eq!(
                refused(s.trainer.command_raw("(move (ball))")),
                ServerErrorCode::IllegalObjectForm
            ),
            21 => {
                let ghost = TrainerCommand::Move {
                    target: MoveTarget::Player {
                        team: "L".into(),
                        unum: 5,
                    },
                    x: 0.0,
                    y: 0.0,
                    body_deg: None,
                    vel: None,
                };
                assert_eq!(s.trainer.command(&ghost).expect("ok move"), OkReply::Move);
            }
            22 => {
                let bad = TrainerCommand::ChangeMode(PlayMode("no_such_mode".into()));
                assert_eq!(
                    refused(s.trainer.command(&bad)),
                    ServerErrorCode::IllegalMode
                );
            }
            23 => match s.trainer.command(&TrainerCommand::Look).expect("look") {
                OkReply::Look(sg) => {
                    assert_eq!(sg.time, 23);
                    assert_eq!(sg.players.len(), 2);
                    assert_eq!(sg.ball, c.trainer.see_global.as_ref().expect("sg").ball);
                }
                other => panic!("{other:?}"),
            },
            24 => assert_eq!(
                s.trainer
                    .command(&TrainerCommand::CheckBall)
                    .expect("check_ball"),
                OkReply::CheckBall {
                    time: 24,
                    position: "in_field".into()
                }
            ),
            25 => assert_eq!(
                s.trainer
                    .command(&TrainerCommand::TeamNames)
                    .expect("team_names"),
                OkReply::TeamNames {
                    left: Some("L".into()),
                    right: Some("R".into())
                }
            ),
            26 => assert_eq!(
                refused(s.trainer.command_raw("(say \"hello players\")")),
                ServerErrorCode::IllegalCommandForm
            ),
            27 => assert_eq!(
                s.trainer
                    .command(&TrainerCommand::Say("hello players".into()))
                    .expect("say"),
                OkReply::Say
            ),
            28 => assert_eq!(
                s.trainer
                    .command(&TrainerCommand::Recover)
                    .expect("recover"),
                OkReply::Recover
            ),
            _ => {}
        }
        if t == 29 {
            s.bye().expect("bye");
            s.trainer.done().expect("done");
            break;
        }
        s.trainer.done().expect("done");
        if left_done {
            s.left.done().expect("done");
        }
        if right_done {
            right_client(&mut s).done().expect("done");
        }
        prev = Some(c);
    }
    // After (bye) the trainer's cycles go on without the players.
    let c = s.trainer.wait_think().expect("trainer cycle 30");
    assert_eq!(c.time, 30);
    assert!(c.see_global.expect("sg").players.is_empty());
    let report = server.finish();
    assert_eq!(
        report.stalls, 1,
        "one missed (done), one server step timeout"
    );
    report.assert_clean("errors_v14");
}

/// The fake server is a real check: a client that kicks off too early (no warm-up
/// cycles, unlike the connect recordings) is reported, and the replay still stops by
/// itself at its deadline.
#[test]
fn fake_server_reports_wrong_commands() {
    let server = FakeServer::start(
        load("connect_v14"),
        Options {
            deadline: Duration::from_millis(1500),
            ..Options::default()
        },
    );
    let mut cfg = config(&server, 14);
    cfg.ear = true;
    cfg.timeouts.reply = Duration::from_millis(500);
    if let Ok(mut s) = Session::connect(&cfg) {
        let _ = s.kick_off();
    }
    let report = server.finish();
    assert!(
        report
            .mismatches
            .iter()
            .any(|m| m.contains("expected `(done)`, got `(change_mode play_on)`")),
        "{report:#?}"
    );
    assert!(!report.unfinished.is_empty());
}

/// `external_taker_v14`: this program's trainer and dribbler (team `Dribbler`) with an
/// external right-side player (keepaway's taker, team `Adversary`) that is seen only
/// through the trainer's `see_global` and the dribbler's `fullstate`. The session waits
/// for it through time-0 rounds in which `see_global` lists the dribbler alone (it
/// appears in the fourth after it was started), confirms its team with `(team_names)`,
/// and never sends it anything. The recorder's loop runs on it: the coach's episode ends
/// are recomputed from the world view that `read_cycle` builds (the adversary from
/// `see_global`, its stamina from the dribbler's fullstate), the dribbler acts on its
/// fullstate. The taker is killed during cycle 151: listed at 152, gone at 153, which
/// `read_cycle` reports as `AdversaryLeft`. At 161 the dribbler says `(bye)` and a new
/// one connects: the server numbers it 2 (`(init l 2 play_on)`) and it is found by that
/// number.
#[test]
fn external_taker_v14() {
    let name = "external_taker_v14";
    let lines = load(name);
    let mut coach = RecorderCoach::new(name, 25);
    let server = FakeServer::start(lines, Options::default());
    let cfg = SessionConfig {
        left_team: "Dribbler".into(),
        adversary: Adversary::External {
            team: Some("Adversary".into()),
            wait: Duration::from_secs(10),
        },
        ..config(&server, 14)
    };
    let mut waits = 0;
    let mut s = Session::connect_with(&cfg, &mut |w| {
        waits += 1;
        assert_eq!((w.dribbler.team.as_str(), w.dribbler.unum), ("Dribbler", 1));
    })
    .expect("connects and sees the external player appear");
    assert_eq!(waits, 1);
    assert!(s.right.is_none(), "this program connects no right player");
    let adversary = PlayerRef {
        team: "Adversary".into(),
        unum: 1,
        side: Side::Right,
        external: true,
    };
    assert_eq!(s.right_player(), &adversary);
    let players = s.players().clone();
    s.kick_off().expect("kick off");
    let mut adversary_stamina = Vec::new();
    for t in 1..=161u32 {
        let c = s.wait_cycle().expect("cycle");
        assert_eq!(c.time, t);
        assert!(c.right.is_none());
        assert_parsed(&c);
        let view = read_cycle(&c, &players);
        match (&view, t) {
            (Ok(_), ..=152) => {}
            (Err(ClientError::AdversaryLeft { time, team, unum }), 153..) => {
                assert_eq!((*time, team.as_str(), *unum), (t, "Adversary", 1));
            }
            (other, _) => panic!("cycle {t}: {other:?}"),
        }
        if t == 161 {
            break;
        }
        let fs = c.left.fullstate.as_ref().expect("fullstate");
        if t <= 151 {
            // Coach: episode end from the world view.
            let (ball, views) = view.expect("both players listed");
            adversary_stamina.push(views[1].stamina);
            let (b, a) = (ball.pos, views[1].pos);
            if coach.judge(&mut s, t, (b.x, b.y), (a.x, a.y)) {
                continue;
            }
        }
        s.left.send(&dribbler_command(fs, 1)).expect("send");
        s.done().expect("done");
    }
    coach.assert_recorded();
    // The taker's stamina comes from the dribbler's fullstate: it ran, and (recover)
    // restored it.
    assert!(adversary_stamina.iter().any(|&x| x < 8000.0));
    assert!(adversary_stamina.iter().all(|&x| x > 0.0 && x <= 8000.0));
    // Cycle 161: the dribbler leaves, a new one joins and is numbered 2.
    s.left.bye().expect("bye");
    assert!(s.left.has_left());
    let mut again = PlayerClient::connect(&PlayerConfig {
        timeouts: timeouts(),
        ..PlayerConfig::new("127.0.0.1", server.player_port, "Dribbler", 14)
    })
    .expect("a second init");
    assert_eq!(
        (
            again.side(),
            again.unum(),
            again.initial_play_mode().as_str()
        ),
        (Side::Left, 2, "play_on")
    );
    s.trainer.done().expect("done");
    for t in 162..=164u32 {
        let lc = again.wait_think().expect("l1b cycle");
        let tc = s.trainer.wait_think().expect("trainer cycle");
        assert_eq!((lc.time, tc.time), (t, t));
        let sg = tc.require_see_global().expect("see_global");
        let listed: Vec<(&str, u8)> = sg
            .players
            .iter()
            .map(|p| (p.team.as_str(), p.unum))
            .collect();
        assert_eq!(listed, [("Dribbler", 2)], "cycle {t}");
        let me = lc
            .require_fullstate()
            .expect("fullstate")
            .player(Side::Left, again.unum())
            .expect("found by its own number");
        assert_eq!(me.pos, (-6.0, -37.0));
        if t < 164 {
            s.trainer.done().expect("done");
            again.done().expect("done");
        }
    }
    again.bye().expect("bye");
    s.trainer.done().expect("done");
    let last = s.trainer.wait_think().expect("cycle 165");
    assert_eq!(last.time, 165);
    assert!(last.see_global.expect("see_global").players.is_empty());
    server.finish().assert_clean(name);
}
