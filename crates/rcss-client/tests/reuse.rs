//! One server, many runs, offline: the fake rcssserver (`rcss_client::fake`) hands out
//! each uniform number once, keeps the players that left listed in `see_global` and
//! `fullstate` (the worst case of a reused server), and holds a trainer until a message
//! to it fails, as rcssserver 14 does. Each run finds its players by the numbers of its
//! own init replies, leaves with `(bye)` (by `close()`, by drop, or from a `ByeHandle`),
//! and the next run's trainer is accepted, after a retried `already_have_offline_coach`
//! when it comes too soon.

#[path = "common/task.rs"]
mod task;

use std::time::{Duration, Instant};

use dribble_task::{generate_start_configs, DribbleAction, DribbleEnv, Placement};
use rcss_client::fake::{SimServer, SimServerConfig};
use rcss_client::{
    ClientError, LiveWorld, ServerErrorCode, SessionConfig, Timeouts, TrainerClient,
    TrainerCommand, TrainerConfig,
};
use soccer_sim::{PlayerId, ServerParams, SoccerWorld, Vec2};
use task::{dribble_config, placement};

fn start(config: SimServerConfig) -> SimServer {
    SimServer::start(config).expect("the fake server binds 127.0.0.1")
}

fn session(server: &SimServer) -> SessionConfig {
    SessionConfig {
        trainer_port: server.trainer_port,
        left_team: "Dribbler".into(),
        right_team: "Adversary".into(),
        ..SessionConfig::new("127.0.0.1", server.player_port)
    }
}

/// Two episodes of Dribble(0,10) on `live`, then the environment (and the world) is
/// dropped, after leaving through a `ByeHandle` if `handle`.
fn two_episodes(live: LiveWorld, seed: u64, handle: bool) {
    let config = dribble_config(false);
    let placement = placement(&config);
    let mut env = DribbleEnv::with_world(config, live, PlayerId(0), PlayerId(1), 0).expect("env");
    for s in &generate_start_configs(seed, 2, &placement) {
        env.try_reset_to(s).expect("reset");
        let a = env.world().player(PlayerId(1)).expect("adversary");
        assert_eq!(a.pos, Vec2::new(s.adv_x, s.adv_y));
        loop {
            let step = env
                .try_step(DribbleAction::Dribble0Deg10m)
                .expect("a live step");
            if step.terminated || step.truncated {
                break;
            }
        }
    }
    if handle {
        // As a signal handler would: from another thread, while the world is still owned.
        let bye = env.world().bye_handle().expect("handle");
        std::thread::spawn(move || bye.bye())
            .join()
            .expect("thread")
            .expect("bye");
        let e = env
            .try_reset_to(&generate_start_configs(seed, 1, &Placement::default())[0])
            .expect_err("the clients left");
        assert!(e.to_string().contains("has left the server"), "{e}");
    }
}

/// A few cycles through the trait, then `close()`; every later operation is refused.
fn a_few_cycles_then_close(mut live: LiveWorld) {
    for _ in 0..5 {
        live.step().expect("a cycle");
    }
    live.close().expect("close");
    live.close().expect("a second close does nothing");
    let e = live.step().expect_err("closed");
    assert!(
        matches!(live.last_error(), Some(ClientError::Closed)),
        "{e}"
    );
}

#[test]
fn ten_runs_on_one_server_then_a_clear_refusal() {
    let params = ServerParams::noiseless();
    let server = start(SimServerConfig {
        list_ghosts: true,
        ..SimServerConfig::new(params.clone())
    });
    let cfg = session(&server);
    let t = Instant::now();
    for run in 1..=11u8 {
        let live =
            LiveWorld::connect(&cfg, &params).unwrap_or_else(|e| panic!("run {run} connects: {e}"));
        // The server numbers each team's players 1, 2, 3, … and lists the earlier ones.
        assert_eq!(live.dribbler().unum, run, "run {run}");
        assert_eq!(live.adversary().unum, run, "run {run}");
        // Each player is read as itself, not as a player of an earlier run standing
        // off the pitch.
        let d = live.player(PlayerId(0)).expect("dribbler");
        assert_eq!(d.pos, Vec2::new(-3.0 * f64::from(run), -37.0), "run {run}");
        // Leave in every way a program ends: close(), a ByeHandle (a signal handler),
        // or just the drop at the end of scope (normal end or an early `?`).
        match run % 3 {
            0 => a_few_cycles_then_close(live),
            1 => two_episodes(live, u64::from(run), true),
            _ => two_episodes(live, u64::from(run), false),
        }
    }
    eprintln!("11 runs on one server in {:?}", t.elapsed());
    // The twelfth: every number of team Dribbler is used.
    let err = LiveWorld::connect(&cfg, &params).expect_err("team Dribbler is full");
    let text = err.to_string();
    assert!(
        matches!(
            &err,
            ClientError::Refused {
                code: ServerErrorCode::NoMoreTeamOrPlayerOrGoalie,
                ..
            }
        ),
        "{text}"
    );
    assert!(
        text.contains("all 11 uniform numbers") && text.contains("restart rcssserver"),
        "{text}"
    );
    let report = server.finish();
    // A trainer that leaves answers its last think phase and closes its socket; if the
    // server opens the next think phase before the socket is closed (always after a
    // ByeHandle, whose program goes on for a moment), nobody answers it and the server
    // waits its step timeout once before it drops that trainer. The next run's init is
    // retried meanwhile.
    eprintln!(
        "{} step timeouts, {} refused inits",
        report.stalls,
        report.refused_inits.len()
    );
    assert_eq!(report.trainers, 12, "{:?}", report.refused_inits);
    // Any refusal was a trainer that came before the server had dropped the last one
    // (retried), or the last player init.
    for r in &report.refused_inits {
        assert!(
            r.contains("already_have_offline_coach") || r.contains("(init Dribbler"),
            "{r}"
        );
    }
    assert!(
        report.protocol_errors.is_empty(),
        "{:?}",
        report.protocol_errors
    );
}

#[test]
fn a_server_that_hands_out_number_3_and_lists_the_earlier_players() {
    let params = ServerParams::noiseless();
    let server = start(SimServerConfig {
        ghosts: vec![("Dribbler".into(), 2), ("Adversary".into(), 2)],
        list_ghosts: true,
        ..SimServerConfig::new(params.clone())
    });
    let live = LiveWorld::connect(&session(&server), &params).expect("connects");
    assert_eq!((live.dribbler().unum, live.adversary().unum), (3, 3));
    assert_eq!(
        live.player(PlayerId(0)).expect("dribbler").pos,
        Vec2::new(-9.0, -37.0)
    );
    assert_eq!(
        live.player(PlayerId(1)).expect("adversary").pos,
        Vec2::new(9.0, -37.0)
    );
    two_episodes(live, 3, false);
    let report = server.finish();
    assert!(
        report.protocol_errors.is_empty(),
        "{:?}",
        report.protocol_errors
    );
}

/// A trainer of another program: connected, eye on, answering every cycle until it is
/// dropped (its socket closes, as when that program ends).
fn hold_the_trainer_slot(server: &SimServer, hold: Duration) -> std::thread::JoinHandle<()> {
    let mut t = TrainerClient::connect(&TrainerConfig::new("127.0.0.1", server.trainer_port, 14))
        .expect("the first trainer connects");
    t.command(&TrainerCommand::Eye(true)).expect("eye on");
    std::thread::spawn(move || {
        let end = Instant::now() + hold;
        while Instant::now() < end {
            if t.wait_think().is_err() || t.done().is_err() {
                break;
            }
        }
    })
}

#[test]
fn a_trainer_slot_still_taken_is_retried_then_named() {
    let params = ServerParams::noiseless();
    // Taken for 300 ms, then released: the retries get in.
    let server = start(SimServerConfig::new(params.clone()));
    let holder = hold_the_trainer_slot(&server, Duration::from_millis(300));
    let t = Instant::now();
    let live = LiveWorld::connect(&session(&server), &params).expect("connects after retries");
    assert!(
        t.elapsed() >= Duration::from_millis(250),
        "{:?}",
        t.elapsed()
    );
    holder.join().expect("holder");
    drop(live);
    let report = server.finish();
    assert!(
        report
            .refused_inits
            .iter()
            .any(|r| r.contains("already_have_offline_coach")),
        "{:?}",
        report.refused_inits
    );
    // Taken for longer than the retries last: the refusal is named, with its fix.
    let server = start(SimServerConfig::new(params.clone()));
    let holder = hold_the_trainer_slot(&server, Duration::from_secs(3));
    let cfg = SessionConfig {
        refused_retry: Duration::from_millis(600),
        timeouts: Timeouts::default(),
        ..session(&server)
    };
    let t = Instant::now();
    let err = LiveWorld::connect(&cfg, &params).expect_err("still taken");
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    match &err {
        ClientError::Refused {
            code: ServerErrorCode::AlreadyHaveOfflineCoach,
            attempts,
            ..
        } => assert!(*attempts >= 3, "{attempts}"),
        other => panic!("{other}"),
    }
    let text = err.to_string();
    assert!(
        text.contains("times: already_have_offline_coach") && text.contains("another trainer"),
        "{text}"
    );
    holder.join().expect("holder");
}
