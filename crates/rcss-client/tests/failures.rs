//! Clear errors, never a hang: no server, a server that goes away, a server not in synch
//! mode or without fullstate, and a server that sends cycles without `(think)`. Each case
//! is a tiny scripted server on 127.0.0.1 that stops by itself.

use std::net::UdpSocket;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rcss_client::{
    ClientError, ModeProblem, PlayerClient, PlayerConfig, Requirements, Side, Timeouts,
};

const PARAMS_OK: &str =
    "(server_param (synch_mode 1)(coach 1)(fullstate_l 1)(fullstate_r 1)(ball_decay 0.94))";
const PLAYER_PARAM: &str = "(player_param (player_types 1))";
const TYPE0: &str = "(player_type (id 0)(player_speed_max 1.05))";

fn config(port: u16) -> PlayerConfig {
    PlayerConfig {
        timeouts: Timeouts {
            reply: Duration::from_millis(300),
            poll: Duration::from_millis(10),
        },
        ..PlayerConfig::new("127.0.0.1", port, "L", 14)
    }
}

/// Waits for an init on a well-known port, answers `script` from a fresh port, then
/// collects what the client sends for `linger` and returns it.
fn scripted(script: Vec<String>, linger: Duration) -> (u16, JoinHandle<Vec<String>>) {
    let wk = UdpSocket::bind("127.0.0.1:0").expect("bind");
    let port = wk.local_addr().expect("addr").port();
    let handle = std::thread::spawn(move || {
        wk.set_read_timeout(Some(Duration::from_secs(2)))
            .expect("timeout");
        let mut buf = [0u8; 4096];
        let Ok((_, client)) = wk.recv_from(&mut buf) else {
            return Vec::new();
        };
        let reply = UdpSocket::bind("127.0.0.1:0").expect("bind");
        for m in &script {
            reply
                .send_to(format!("{m}\0").as_bytes(), client)
                .expect("send");
        }
        reply
            .set_read_timeout(Some(Duration::from_millis(20)))
            .expect("timeout");
        let end = Instant::now() + linger;
        let mut got = Vec::new();
        while Instant::now() < end {
            if let Ok((n, _)) = reply.recv_from(&mut buf) {
                got.push(
                    String::from_utf8_lossy(&buf[..n])
                        .trim_end_matches('\0')
                        .to_owned(),
                );
            }
        }
        got
    });
    (port, handle)
}

fn init_script(server_param: &str) -> Vec<String> {
    vec![
        "(init l 1 before_kick_off)".into(),
        server_param.into(),
        PLAYER_PARAM.into(),
        TYPE0.into(),
    ]
}

#[test]
fn no_server_is_a_timeout() {
    let port = {
        let s = UdpSocket::bind("127.0.0.1:0").expect("bind");
        s.local_addr().expect("addr").port()
    }; // closed again
    let t0 = Instant::now();
    let err = PlayerClient::connect(&config(port)).expect_err("no server");
    assert!(err.is_server_gone(), "{err}");
    assert!(t0.elapsed() < Duration::from_secs(2));
}

#[test]
fn server_that_goes_away() {
    let (port, server) = scripted(init_script(PARAMS_OK), Duration::from_millis(50));
    let mut p = PlayerClient::connect(&config(port)).expect("connect");
    assert_eq!(p.server_info().player_types.len(), 1);
    server.join().expect("server");
    // The reply port is closed now: a command draws ICMP port-unreachable, which the
    // connected socket reports on the next read; otherwise the read times out.
    let _ = p.done();
    let t0 = Instant::now();
    let err = p.wait_think().expect_err("server gone");
    assert!(err.is_server_gone(), "{err}");
    assert!(t0.elapsed() < Duration::from_secs(2));
}

#[test]
fn not_synch_mode_nor_fullstate() {
    let params = "(server_param (synch_mode 0)(coach 1)(fullstate_l 1)(fullstate_r 0))";
    let (port, server) = scripted(init_script(params), Duration::from_millis(200));
    match PlayerClient::connect(&config(port)) {
        Err(ClientError::ServerMode(e)) => {
            assert_eq!(
                e.problems,
                vec![
                    ModeProblem::NotSynchMode,
                    ModeProblem::FullstateOff { side: Side::Right }
                ]
            );
            assert!(e.to_string().contains("server::synch_mode=true"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // The refused player leaves the server instead of blocking its synch cycles.
    assert_eq!(server.join().expect("server"), ["(bye)"]);
}

#[test]
fn cycles_without_think_are_detected() {
    let mut script = init_script("(server_param (synch_mode 0))");
    for t in 1..=3 {
        script.push(format!(
            "(sense_body {t} (view_mode high normal) (stamina 8000 1 130600) (speed 0 0) (head_angle 0) \
             (kick 0) (dash 0) (turn 0) (say 0) (turn_neck 0) (catch 0) (move 0) (change_view 0))"
        ));
    }
    let (port, server) = scripted(script, Duration::from_millis(50));
    let cfg = PlayerConfig {
        requirements: Requirements::NONE,
        ..config(port)
    };
    let mut p = PlayerClient::connect(&cfg).expect("connect without requirements");
    match p.wait_think() {
        Err(ClientError::NoThink { first: 1, last: 3 }) => {}
        other => panic!("{other:?}"),
    }
    server.join().expect("server");
}

#[test]
fn refused_and_unexpected_inits() {
    let (port, server) = scripted(
        vec!["(error no_more_team_or_player_or_goalie)".into()],
        Duration::from_millis(20),
    );
    assert!(matches!(
        PlayerClient::connect(&config(port)),
        Err(ClientError::Refused { .. })
    ));
    server.join().expect("server");
    let (port, server) = scripted(vec!["(think)".into()], Duration::from_millis(20));
    assert!(matches!(
        PlayerClient::connect(&config(port)),
        Err(ClientError::Unexpected { .. })
    ));
    server.join().expect("server");
}
