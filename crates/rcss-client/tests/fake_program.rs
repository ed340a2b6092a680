//! The `fake_rcssserver` program: the fake server on the ports it is given, serving one
//! run after another, its `external` mode as the external adversary of a run, its log
//! of clients, and its refusal of bad arguments.

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::Duration;

use rcss_client::{Adversary, LiveWorld, SessionConfig};
use soccer_sim::{ServerParams, SoccerWorld};

fn program() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fake_rcssserver"))
}

/// A port that was free a moment ago.
fn free_port() -> u16 {
    let s = UdpSocket::bind("127.0.0.1:0").expect("bind");
    s.local_addr().expect("addr").port()
}

#[test]
fn the_program_serves_runs_and_plays_the_external_adversary() {
    let (port, coach_port) = (free_port(), free_port());
    let mut server = program()
        .args(["--port", &port.to_string()])
        .args(["--coach-port", &coach_port.to_string()])
        .stderr(Stdio::piped())
        .spawn()
        .expect("fake_rcssserver starts");
    let mut log = BufReader::new(server.stderr.take().expect("piped stderr")).lines();
    let first = log.next().expect("a first line").expect("text");
    assert!(
        first.contains(&format!(
            "players on port {port}, the trainer on port {coach_port}"
        )) && first.contains("noise on"),
        "{first}"
    );
    let session = |adversary| SessionConfig {
        trainer_port: coach_port,
        left_team: "Dribbler".into(),
        right_team: "Adversary".into(),
        adversary,
        ..SessionConfig::new("127.0.0.1", port)
    };
    // Its physics are rcssserver 14.0.3's defaults, as the dribbling task's.
    let params = ServerParams::default();
    let mut live = LiveWorld::connect(&session(Adversary::Own), &params).expect("connects");
    assert!(live.differences().is_empty(), "{:?}", live.differences());
    for _ in 0..5 {
        live.step().expect("a step");
    }
    drop(live);
    // The next run, against the program's external adversary, started when told to.
    let mut external = None;
    let wait = Adversary::External {
        team: Some("Adversary".into()),
        wait: Duration::from_secs(10),
    };
    let mut live = LiveWorld::connect_with(&session(wait), &params, &mut |_| {
        external = Some(
            program()
                .args(["external", "--port", &port.to_string()])
                .stderr(Stdio::piped())
                .spawn()
                .expect("fake_rcssserver external starts"),
        );
    })
    .expect("connects with the external adversary");
    let mut external = external.expect("started from the wait callback");
    assert_eq!(live.dribbler().unum, 2);
    assert_eq!(live.adversary().to_string(), "Adversary 2 (external)");
    let t0 = live.time();
    for _ in 0..20 {
        live.step().expect("a step with the external adversary");
    }
    assert_eq!(live.time(), t0 + 20);
    drop(live);
    external.kill().expect("stop the external adversary");
    external.wait().expect("it ends");
    server.kill().expect("stop the server");
    server.wait().expect("it ends");
    let rest: Vec<String> = log.map_while(Result::ok).collect();
    let text = rest.join("\n");
    for event in [
        "a trainer connected",
        "player Dribbler 1 (l) connected",
        "player Adversary 1 (r) connected",
        "player Dribbler 1 left",
        "player Dribbler 2 (l) connected",
        "player Adversary 2 (r) connected",
    ] {
        assert!(text.contains(event), "no `{event}` in:\n{text}");
    }
}

#[test]
fn bad_arguments_are_refused_with_the_usage() {
    for args in [
        &["--port", "six"][..],
        &["--noise", "maybe"],
        &["--port"],
        &["--bogus"],
        &["external", "--policy", "dance"],
    ] {
        let o = program().args(args).output().expect("runs");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("usage:"), "{args:?}: {err}");
    }
    // A port that another program holds.
    let taken = UdpSocket::bind("127.0.0.1:0").expect("bind");
    let port = taken.local_addr().expect("addr").port();
    let o = program()
        .args(["--port", &port.to_string()])
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("error: cannot listen on 127.0.0.1"), "{err}");
    let help = program().arg("--help").output().expect("runs");
    assert!(help.status.success());
    assert!(String::from_utf8_lossy(&help.stdout).contains("fake_rcssserver external"));
}
