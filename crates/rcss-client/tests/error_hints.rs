//! Every failure a user meets names its cause and its fix: a table of the failure cases
//! (no server, coach mode off, synch mode off, fullstate off, a server that goes away or
//! hangs mid-run, a team whose uniform numbers are used up, a refused protocol version, a
//! trainer slot still taken, an external adversary that never comes), each run against
//! the fake rcssserver (`rcss_client::fake`) or a closed port. Each error's text must
//! name the server option or the action to take, carry a one-line `hint()`, and end with
//! it.

use std::net::UdpSocket;
use std::time::Duration;

use rcss_client::fake::{SimServer, SimServerConfig, StopMode};
use rcss_client::{
    Adversary, ClientError, LiveWorld, SessionConfig, Timeouts, TrainerClient, TrainerCommand,
    TrainerConfig,
};
use soccer_sim::{ServerParams, SoccerWorld};

fn timeouts() -> Timeouts {
    Timeouts {
        reply: Duration::from_millis(400),
        poll: Duration::from_millis(20),
    }
}

fn session(server: &SimServer) -> SessionConfig {
    SessionConfig {
        trainer_port: server.trainer_port,
        left_team: "Dribbler".into(),
        right_team: "Adversary".into(),
        timeouts: timeouts(),
        refused_retry: Duration::from_millis(300),
        ..SessionConfig::new("127.0.0.1", server.player_port)
    }
}

fn server_with(f: impl FnOnce(&mut SimServerConfig)) -> SimServer {
    let mut c = SimServerConfig::new(ServerParams::noiseless());
    f(&mut c);
    SimServer::start(c).expect("the fake server binds 127.0.0.1")
}

/// An error's text and hint.
type Described = (String, Option<String>);

fn described(e: &ClientError) -> Described {
    (e.to_string(), e.hint())
}

/// Connects with `cfg(server)` and, if that works, steps until an error: the typed error
/// (the world keeps it behind the `WorldError`, whose text must be the same).
fn run(server: &SimServer, cfg: impl FnOnce(&SimServer) -> SessionConfig) -> Described {
    let params = ServerParams::noiseless();
    let mut live = match LiveWorld::connect(&cfg(server), &params) {
        Err(e) => return described(&e),
        Ok(l) => l,
    };
    let world_error = (0..200)
        .find_map(|_| live.step().err())
        .expect("an error within 200 cycles");
    let e = live.last_error().expect("the typed error is kept");
    assert_eq!(world_error.to_string(), e.to_string());
    described(e)
}

/// The port of a socket that was just closed: nothing listens there.
fn closed_port() -> u16 {
    let s = UdpSocket::bind("127.0.0.1:0").expect("bind");
    s.local_addr().expect("addr").port()
}

struct Case {
    name: &'static str,
    error: Box<dyn FnOnce() -> Described>,
    /// Every one of these must be in the text.
    says: &'static [&'static str],
}

#[test]
fn every_failure_names_its_cause_and_its_fix() {
    let cases: Vec<Case> = vec![
        Case {
            name: "no server",
            error: Box::new(|| {
                let port = closed_port();
                let cfg = SessionConfig {
                    timeouts: timeouts(),
                    ..SessionConfig::new("127.0.0.1", port)
                };
                described(
                    &LiveWorld::connect(&cfg, &ServerParams::noiseless()).expect_err("no server"),
                )
            }),
            says: &[
                "no rcssserver answers at 127.0.0.1:",
                "start rcssserver with server::synch_mode=true server::coach=true",
                "server::fullstate_l=true server::fullstate_r=true",
            ],
        },
        Case {
            name: "coach mode off",
            error: Box::new(|| {
                let s = server_with(|c| c.coach_mode = false);
                run(&s, session)
            }),
            says: &[
                "connected_offline_coach_without_coach_mode",
                "start rcssserver with server::coach=true",
            ],
        },
        Case {
            name: "synch mode off",
            error: Box::new(|| {
                let s =
                    server_with(|c| c.param_overrides = vec![("synch_mode".into(), "0".into())]);
                run(&s, session)
            }),
            says: &[
                "synch_mode is off",
                "restart rcssserver with server::synch_mode=true",
            ],
        },
        Case {
            name: "fullstate off (left)",
            error: Box::new(|| {
                let s =
                    server_with(|c| c.param_overrides = vec![("fullstate_l".into(), "0".into())]);
                run(&s, session)
            }),
            says: &["fullstate_l is off", "server::fullstate_l=true"],
        },
        Case {
            name: "fullstate off (both)",
            error: Box::new(|| {
                let s = server_with(|c| {
                    c.param_overrides = vec![
                        ("fullstate_l".into(), "0".into()),
                        ("fullstate_r".into(), "0".into()),
                    ]
                });
                run(&s, session)
            }),
            says: &["restart rcssserver with server::fullstate_l=true server::fullstate_r=true"],
        },
        Case {
            name: "server gone mid-run",
            error: Box::new(|| {
                let s = server_with(|c| {
                    c.stop_at_cycle = Some(20);
                    c.stop_mode = StopMode::Exit;
                });
                run(&s, session)
            }),
            says: &["the server", "restart rcssserver"],
        },
        Case {
            name: "server hangs mid-run",
            error: Box::new(|| {
                let s = server_with(|c| {
                    c.stop_at_cycle = Some(20);
                    c.stop_mode = StopMode::Silent;
                });
                run(&s, session)
            }),
            says: &[
                "no answer from the server within",
                "rcssserver stopped or hangs",
            ],
        },
        Case {
            name: "stale players: the team used all its numbers",
            error: Box::new(|| {
                let s = server_with(|c| c.ghosts = vec![("Dribbler".into(), 11)]);
                run(&s, session)
            }),
            says: &[
                "no_more_team_or_player_or_goalie",
                "all 11 uniform numbers",
                "restart rcssserver",
            ],
        },
        Case {
            name: "refused init: protocol version",
            error: Box::new(|| {
                let s = server_with(|_| {});
                run(&s, |s| SessionConfig {
                    version: 13,
                    ..session(s)
                })
            }),
            says: &["illegal_client_version", "use protocol version 14"],
        },
        Case {
            name: "another trainer holds the server",
            error: Box::new(|| {
                let s = server_with(|_| {});
                let mut other =
                    TrainerClient::connect(&TrainerConfig::new("127.0.0.1", s.trainer_port, 14))
                        .expect("the other trainer");
                other.command(&TrainerCommand::Ear(true)).expect("ear");
                let e = run(&s, session);
                drop(other);
                e
            }),
            says: &[
                "times: already_have_offline_coach",
                "another trainer",
                "restart rcssserver",
            ],
        },
        Case {
            name: "external adversary never started",
            error: Box::new(|| {
                let s = server_with(|_| {});
                run(&s, |s| SessionConfig {
                    adversary: Adversary::External {
                        team: None,
                        wait: Duration::from_millis(300),
                    },
                    ..session(s)
                })
            }),
            says: &[
                "no external adversary (of a team other than `Dribbler`)",
                "start the adversary once the dribbler is connected",
                "keepaway_player -p",
            ],
        },
    ];
    let mut failed = Vec::new();
    for case in cases {
        let (text, hint) = (case.error)();
        eprintln!("{}: {text}", case.name);
        let ok = case.says.iter().all(|s| text.contains(s))
            && hint
                .as_ref()
                .is_some_and(|h| !h.is_empty() && text.ends_with(h.as_str()));
        if !ok {
            failed.push(format!("{}: {text} (hint {hint:?})", case.name));
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}
