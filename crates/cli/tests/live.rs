//! The `dribble` binary against a live server, offline: the fake rcssserver of
//! `rcss_client::fake` (the embedded simulator behind rcssserver 14.0.3's protocol),
//! started in this test process on free loopback ports, and its fake external adversary.
//!
//! * One long-lived server serves a `train` stopped by SIGINT, its `--resume`, and two
//!   `eval`s (uniform numbers 1 to 4, the players of earlier runs kept listed, `(bye)`);
//!   the live episodes agree with the embedded simulator's.
//! * `eval --adversary external` against a client started once the dribbler is connected.
//! * A table of failures: each exits with status 1 and one `dribble: error:` line that
//!   names the server option or the action to take.
#![cfg(unix)]

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rcss_client::fake::{
    ExternalPlayer, ExternalPolicy, ExternalReport, SimServer, SimServerConfig, StopMode,
};
use soccer_sim::ServerParams;

/// A task without noise: the fake server then runs the same deterministic physics as the
/// embedded simulator, so that their episodes can be compared.
const NOISELESS: &str = "[task.server]\nball_rand = 0.0\nplayer_rand = 0.0\nkick_rand = 0.0\n";

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 temporary path")
}

fn dribble(args: &[String]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dribble"));
    c.args(args);
    c
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|a| (*a).to_owned()).collect()
}

fn run(a: &[String]) -> Output {
    dribble(a).output().expect("the binary runs")
}

/// Runs `dribble a`, which must succeed; its stdout.
fn ok(a: &[String]) -> String {
    let o = run(a);
    assert!(
        o.status.success(),
        "dribble {a:?} failed ({:?}):\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn json(stdout: &str) -> serde_json::Value {
    serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("not JSON ({e}): {stdout}"))
}

/// A fake server running the noiseless task's physics, changed by `f`.
fn server(f: impl FnOnce(&mut SimServerConfig)) -> SimServer {
    let mut c = SimServerConfig::new(ServerParams::noiseless());
    f(&mut c);
    SimServer::start(c).expect("the fake server binds two loopback ports")
}

/// The flags that point `dribble` at `server`.
fn rcss(server: &SimServer) -> Vec<String> {
    rcss_ports(server.player_port, server.trainer_port)
}

fn rcss_ports(port: u16, coach_port: u16) -> Vec<String> {
    args(&[
        "--backend",
        "rcss",
        "--host",
        "127.0.0.1",
        "--port",
        &port.to_string(),
        "--coach-port",
        &coach_port.to_string(),
    ])
}

/// Weights of a short run on the embedded simulator, trained on the noiseless task.
fn weights(dir: &Path) -> String {
    let cfg = dir.join("noiseless.toml");
    std::fs::write(&cfg, NOISELESS).expect("write the task");
    let out = dir.join("weights-run");
    ok(&args(&[
        "train",
        "--out",
        s(&out),
        "--episodes",
        "30",
        "--seed",
        "2",
        "--config",
        s(&cfg),
    ]));
    s(&out.join("weights.bin")).to_owned()
}

/// `kill -INT pid`, as a user's Ctrl-C.
fn interrupt(child: &Child) {
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success(), "kill -INT {}", child.id());
}

/// Waits up to `limit` for `ready`, polling every 20 ms.
fn wait_for(limit: Duration, ready: impl Fn() -> bool) -> bool {
    let t = Instant::now();
    while t.elapsed() < limit {
        if ready() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    ready()
}

/// A `dribble` run that waits for an external adversary: its stderr is read line by line
/// and the fake external adversary (`policy`) is started at the line that tells the user
/// to start it; `during` then gets it, and keeps it running to the end of the run (returns
/// it) or stops it.
struct ExternalRun {
    output: Output,
    stderr: String,
    adversary: Option<ExternalReport>,
}

fn with_external(
    a: &[String],
    port: u16,
    policy: ExternalPolicy,
    during: impl FnOnce(ExternalPlayer) -> Option<ExternalPlayer>,
) -> ExternalRun {
    let mut child = dribble(a)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let stderr = child.stderr.take().expect("piped stderr");
    let (tx, rx) = mpsc::channel::<String>();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let mut lines = Vec::new();
    let mut adversary = None;
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(20) {
        match rx.recv_timeout(Duration::from_millis(50)) {
            Ok(line) => {
                let told = line.contains("start it now") && line.contains("keepaway_player");
                lines.push(line);
                if told {
                    let ext = ExternalPlayer::start(port, "Adversary", policy)
                        .expect("the external adversary starts");
                    adversary = during(ext);
                    break;
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    let output = child.wait_with_output().expect("the binary ends");
    reader.join().expect("the stderr reader ends");
    lines.extend(rx.try_iter());
    ExternalRun {
        output,
        stderr: lines.join("\n"),
        adversary: adversary.map(ExternalPlayer::finish),
    }
}

#[test]
fn one_server_serves_train_ctrl_c_resume_and_two_evals() {
    let t0 = Instant::now();
    let dir = tempfile::tempdir().expect("a temporary folder");
    let d = dir.path();
    let cfg = d.join("noiseless.toml");
    std::fs::write(&cfg, NOISELESS).expect("write the task");
    // The players that left stay listed in see_global and fullstate: the worst case of a
    // server that served earlier runs.
    let server = server(|c| {
        c.list_ghosts = true;
        c.lifetime = Some(Duration::from_secs(120));
        c.idle_limit = Some(Duration::from_secs(30));
    });
    let live = rcss(&server);
    let out = d.join("live");
    let train = |extra: &[&str]| -> Vec<String> {
        let mut a = args(&[
            "train",
            "--out",
            s(&out),
            "--seed",
            "4",
            "--checkpoint-every",
            "10",
            "--config",
            s(&cfg),
        ]);
        a.extend(live.iter().cloned());
        a.extend(args(extra));
        a
    };

    // 1. A long run, interrupted once its first checkpoint is written.
    let mut child = dribble(&train(&["--episodes", "100000"]))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let cp = out.join("checkpoint.bin");
    let written = wait_for(Duration::from_secs(30), || cp.exists());
    interrupt(&child);
    if !written {
        let _ = child.kill();
    }
    let o = child.wait_with_output().expect("the binary ends");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(written, "no checkpoint within 30 s:\n{stdout}\n{stderr}");
    assert_eq!(o.status.code(), Some(130), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("Resume with:")
            && stdout.contains("--resume --backend rcss --host 127.0.0.1 --port"),
        "{stdout}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    let log = std::fs::read_to_string(out.join("log.csv")).expect("log.csv");
    let done = log.lines().count() as u64 - 1;
    assert!(
        done >= 10 && done.is_multiple_of(5),
        "{done} episodes: not a stamina restore point after the first checkpoint"
    );

    // 2. The same command with --resume, to 40 more episodes, on the same server.
    let end = (done + 40).to_string();
    let resumed = ok(&train(&["--episodes", &end, "--resume"]));
    assert!(resumed.contains(&format!("{end} episodes")), "{resumed}");
    let log_live = std::fs::read_to_string(out.join("log.csv")).expect("log.csv");
    assert!(
        log_live.starts_with(&log),
        "the resumed log keeps the first part"
    );
    assert_eq!(log_live.lines().count() as u64, done + 41);

    // The same run on the embedded simulator, uninterrupted: the live episodes (through
    // the protocol's 6-digit numbers) agree with it row by row (outcome, cycles, decisions,
    // actions).
    let sim = d.join("sim");
    ok(&args(&[
        "train",
        "--out",
        s(&sim),
        "--seed",
        "4",
        "--checkpoint-every",
        "10",
        "--config",
        s(&cfg),
        "--episodes",
        &end,
    ]));
    let log_sim = std::fs::read_to_string(sim.join("log.csv")).expect("log.csv");
    let rows = done + 40;
    let same = log_live
        .lines()
        .zip(log_sim.lines())
        .skip(1)
        .filter(|(a, b)| a == b)
        .count() as u64;
    eprintln!("training: {same} of {rows} live episodes (interrupted at {done}, resumed) equal the embedded run's");
    assert!(same * 100 >= rows * 95, "{same} of {rows} rows agree");

    // 3. Two evaluations of the live weights, on the same server, and one on the embedded
    // simulator.
    let weights = s(&out.join("weights.bin")).to_owned();
    let eval = |backend: &[String]| -> serde_json::Value {
        let mut a = args(&[
            "eval",
            "--weights",
            &weights,
            "--config-seed",
            "7",
            "--configs",
            "200",
            "--json",
        ]);
        a.extend(backend.iter().cloned());
        json(&ok(&a))
    };
    let first = eval(&live);
    let second = eval(&live);
    let embedded = eval(&[]);
    for j in [&first, &second] {
        assert_eq!(j["complete"], true, "{j}");
        assert_eq!(j["episodes"], 200, "{j}");
        assert!(
            j["adversary"]
                .as_str()
                .is_some_and(|a| a.starts_with("Adversary ")),
            "{j}"
        );
    }
    // The noiseless fake server is deterministic: both live evaluations are the same.
    assert_eq!(first["outcomes"], second["outcomes"]);
    let count = |j: &serde_json::Value, k: &str| j["outcomes"][k].as_i64().unwrap_or(-1);
    let outcomes = embedded["outcomes"].as_object().expect("outcomes");
    let mut moved = 0;
    for k in outcomes.keys() {
        let (l, e) = (count(&first, k), count(&embedded, k));
        moved += (l - e).abs();
        assert!((l - e).abs() <= 2, "{k}: {l} live, {e} embedded");
    }
    let (lc, ec) = (
        first["mean_cycles"].as_f64().expect("mean_cycles"),
        embedded["mean_cycles"].as_f64().expect("mean_cycles"),
    );
    assert!(
        (lc - ec).abs() <= 0.01 * ec,
        "mean cycles {lc} live, {ec} embedded"
    );
    eprintln!(
        "eval on 200 configurations: live {} / embedded {} (outcome counts {moved} apart in all), mean cycles {lc} / {ec}",
        first["outcomes"], embedded["outcomes"]
    );

    // 4. One server for all four runs: each got the next uniform number (its players
    // found by it among the listed players of the earlier runs), left with (bye), and its
    // trainer made room for the next.
    let report = server.finish();
    assert_eq!(report.numbers_of("Dribbler"), [1, 2, 3, 4], "{report:?}");
    assert_eq!(report.numbers_of("Adversary"), [1, 2, 3, 4], "{report:?}");
    assert_eq!(report.trainers, 4, "{report:?}");
    assert_eq!(
        report.byes, 8,
        "each run's two players left with (bye): {report:?}"
    );
    assert!(report.protocol_errors.is_empty(), "{report:?}");
    eprintln!(
        "train, Ctrl-C, resume, eval, eval, one server: {:?}",
        t0.elapsed()
    );
}

#[test]
fn eval_against_an_external_adversary_started_by_the_user() {
    let t0 = Instant::now();
    let dir = tempfile::tempdir().expect("a temporary folder");
    let weights = weights(dir.path());
    let server = server(|_| {});
    let mut a = args(&[
        "eval",
        "--weights",
        &weights,
        "--config-seed",
        "3",
        "--configs",
        "20",
        "--json",
        "--adversary",
        "external",
        "--adversary-team",
        "Adversary",
        "--adversary-wait",
        "20",
    ]);
    a.extend(rcss(&server));
    let r = with_external(&a, server.player_port, ExternalPolicy::Chase, Some);
    let stdout = String::from_utf8_lossy(&r.output.stdout).into_owned();
    assert!(r.output.status.success(), "{stdout}\n{}", r.stderr);
    assert!(
        r.stderr
            .contains("dribble: the adversary is Adversary 1 (external)"),
        "{}",
        r.stderr
    );
    let j = json(&stdout);
    assert_eq!(j["adversary"], "Adversary 1 (external)", "{j}");
    assert_eq!(j["complete"], true, "{j}");
    assert_eq!(j["episodes"], 20, "{j}");
    let total: u64 = j["outcomes"]
        .as_object()
        .expect("outcomes")
        .values()
        .filter_map(serde_json::Value::as_u64)
        .sum();
    assert_eq!(total, 20, "{j}");
    let ext = r.adversary.expect("the external adversary ran");
    assert_eq!(ext.unum, 1);
    assert!(ext.commands > 0 && ext.kickable_cycles > 0, "{ext:?}");
    let report = server.finish();
    // The dribbler and the external player were the only players; every command the
    // server applied for the adversary is one the external client sent: `dribble` sent it
    // none.
    assert_eq!(report.numbers_of("Dribbler"), [1], "{report:?}");
    assert_eq!(report.numbers_of("Adversary"), [1], "{report:?}");
    assert_eq!(report.commands_of("Adversary"), Some(ext.commands));
    assert!(report.commands_of("Dribbler").is_some_and(|n| n > 0));
    assert!(report.protocol_errors.is_empty(), "{report:?}");
    eprintln!(
        "external adversary: {} outcomes {}, {:?}",
        j["win_rate"],
        j["outcomes"],
        t0.elapsed()
    );
}

/// The port of a socket that was just closed: nothing listens there.
fn closed_port() -> u16 {
    let s = UdpSocket::bind("127.0.0.1:0").expect("bind");
    s.local_addr().expect("addr").port()
}

/// How a case runs, given the weights file and a folder of its own: the output of
/// `dribble`, and its stderr.
type CaseRun = Box<dyn FnOnce(&str, &Path) -> (Output, String) + Send>;

/// `o` and its stderr as text.
fn with_stderr(o: Output) -> (Output, String) {
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    (o, e)
}

/// One failure of the table: how to run it, and what its error line must say.
struct Case {
    name: &'static str,
    run: CaseRun,
    says: &'static [&'static str],
    /// What stdout must hold (the partial result of an evaluation that failed half-way).
    prints: &'static str,
}

/// `dribble command --weights W` (eval, 50 configurations) or a long `train`, against
/// `server`, with `extra` flags.
fn against(
    command: &str,
    weights: &str,
    dir: &Path,
    ports: Vec<String>,
    extra: &[&str],
) -> Vec<String> {
    let mut a = match command {
        "eval" => args(&[
            "eval",
            "--weights",
            weights,
            "--config-seed",
            "5",
            "--configs",
            "50",
        ]),
        _ => args(&[
            "train",
            "--out",
            s(&dir.join("run")),
            "--episodes",
            "100000",
        ]),
    };
    a.extend(ports);
    a.extend(args(extra));
    a
}

/// A failing run against a fake server configured by `f`; the server is finished after.
fn case_with(
    command: &'static str,
    f: impl FnOnce(&mut SimServerConfig) + Send + 'static,
    extra: &'static [&'static str],
) -> CaseRun {
    Box::new(move |w: &str, dir: &Path| {
        // The default task's physics (noise on), so that the server's parameters are the
        // ones the task expects.
        let mut c = SimServerConfig::new(ServerParams::default());
        f(&mut c);
        let server = SimServer::start(c).expect("the fake server binds");
        let o = run(&against(command, w, dir, rcss(&server), extra));
        drop(server);
        with_stderr(o)
    })
}

#[test]
fn failures_exit_1_with_one_line_naming_the_option_or_the_action() {
    let t0 = Instant::now();
    let dir = tempfile::tempdir().expect("a temporary folder");
    let w = weights(dir.path());
    let cases: Vec<Case> = vec![
        Case {
            name: "no server at the port",
            run: Box::new(|w: &str, dir: &Path| {
                with_stderr(run(&against(
                    "eval",
                    w,
                    dir,
                    rcss_ports(closed_port(), closed_port()),
                    &[],
                )))
            }),
            says: &[
                "no rcssserver answers",
                "start rcssserver with server::synch_mode=true",
            ],
            prints: "",
        },
        Case {
            name: "coach mode off",
            run: case_with("eval", |c| c.coach_mode = false, &[]),
            says: &[
                "connected_offline_coach_without_coach_mode",
                "server::coach=true",
            ],
            prints: "",
        },
        Case {
            name: "synch mode off",
            run: case_with(
                "train",
                |c| c.param_overrides = vec![("synch_mode".into(), "0".into())],
                &[],
            ),
            says: &[
                "synch_mode is off",
                "restart rcssserver with server::synch_mode=true",
            ],
            prints: "",
        },
        Case {
            name: "fullstate off",
            run: case_with(
                "eval",
                |c| c.param_overrides = vec![("fullstate_r".into(), "0".into())],
                &[],
            ),
            says: &["fullstate_r is off", "server::fullstate_r=true"],
            prints: "",
        },
        Case {
            name: "server gone mid-run (eval)",
            run: case_with(
                "eval",
                |c| {
                    c.stop_at_cycle = Some(300);
                    c.stop_mode = StopMode::Exit;
                },
                &[],
            ),
            says: &["the evaluation stopped after", "restart rcssserver"],
            prints: "(PARTIAL: ",
        },
        Case {
            name: "server hangs mid-run (train)",
            run: case_with(
                "train",
                |c| {
                    c.stop_at_cycle = Some(300);
                    c.stop_mode = StopMode::Silent;
                },
                &[],
            ),
            says: &["no answer from the server", "restart rcssserver"],
            prints: "",
        },
        Case {
            name: "stale players: the team used its 11 numbers",
            run: case_with("eval", |c| c.ghosts = vec![("Dribbler".into(), 11)], &[]),
            says: &[
                "no_more_team_or_player_or_goalie",
                "11 uniform numbers",
                "restart rcssserver",
            ],
            prints: "",
        },
        Case {
            name: "refused init: two other teams hold the sides",
            run: case_with(
                "train",
                |c| c.ghosts = vec![("Red".into(), 1), ("Blue".into(), 1)],
                &[],
            ),
            says: &["no_more_team_or_player_or_goalie", "restart rcssserver"],
            prints: "",
        },
        Case {
            name: "another trainer holds the server",
            run: Box::new(|w: &str, dir: &Path| {
                let server = SimServer::start(SimServerConfig::new(ServerParams::default()))
                    .expect("the fake server binds");
                // Another program's trainer, connected and never leaving.
                let other = UdpSocket::bind("127.0.0.1:0").expect("bind");
                other
                    .send_to(b"(init (version 14))\0", ("127.0.0.1", server.trainer_port))
                    .expect("send");
                let mut buf = [0u8; 64];
                other
                    .set_read_timeout(Some(Duration::from_secs(2)))
                    .expect("timeout");
                let n = other.recv(&mut buf).expect("(init ok)");
                assert!(buf[..n].starts_with(b"(init ok)"));
                let o = run(&against("eval", w, dir, rcss(&server), &[]));
                drop(other);
                with_stderr(o)
            }),
            says: &[
                "already_have_offline_coach",
                "another trainer",
                "stop the other program",
            ],
            prints: "",
        },
        Case {
            name: "external adversary never started",
            run: case_with(
                "eval",
                |_| {},
                &["--adversary", "external", "--adversary-wait", "0.5"],
            ),
            says: &[
                "no external adversary",
                "start the adversary once the dribbler is connected",
                "keepaway_player",
            ],
            prints: "",
        },
        Case {
            name: "external adversary stopped mid-run",
            run: Box::new(|w: &str, dir: &Path| {
                let server = SimServer::start(SimServerConfig {
                    step_timeout: Duration::from_millis(300),
                    ..SimServerConfig::new(ServerParams::default())
                })
                .expect("the fake server binds");
                let a = against(
                    "eval",
                    w,
                    dir,
                    rcss(&server),
                    &["--adversary", "external", "--adversary-wait", "20"],
                );
                let r = with_external(&a, server.player_port, ExternalPolicy::Chase, |ext| {
                    std::thread::sleep(Duration::from_millis(300));
                    ext.kill();
                    None
                });
                (r.output, r.stderr)
            }),
            says: &["left the game", "start it again"],
            prints: "(PARTIAL: ",
        },
    ];
    /// A case's name, what its error and stdout must say, its output and stderr, and how
    /// long it took.
    type Ran = (
        &'static str,
        &'static [&'static str],
        &'static str,
        Output,
        String,
        Duration,
    );
    let results: Vec<Ran> = std::thread::scope(|scope| {
        let handles: Vec<_> = cases
            .into_iter()
            .enumerate()
            .map(|(k, c)| {
                let (w, d) = (w.as_str(), dir.path().join(format!("case{k}")));
                scope.spawn(move || {
                    std::fs::create_dir_all(&d).expect("case folder");
                    let t = Instant::now();
                    let Case {
                        name,
                        run,
                        says,
                        prints,
                    } = c;
                    let (o, e) = run(w, &d);
                    (name, says, prints, o, e, t.elapsed())
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a case thread"))
            .collect()
    });
    let mut wrong = Vec::new();
    for (name, says, prints, o, stderr, took) in &results {
        let errors: Vec<&str> = stderr
            .lines()
            .filter(|l| l.starts_with("dribble: error: "))
            .collect();
        let others: Vec<&str> = stderr
            .lines()
            .filter(|l| !l.is_empty() && !l.starts_with("dribble: "))
            .collect();
        let line = errors.first().copied().unwrap_or("");
        eprintln!("{name} ({took:.1?}): {line}");
        let mut why = Vec::new();
        if o.status.code() != Some(1) {
            why.push(format!("exit status {:?}", o.status.code()));
        }
        if errors.len() != 1 || stderr.trim_end().lines().last() != Some(line) {
            why.push("not one `dribble: error:` line at the end".to_owned());
        }
        if stderr.contains("panicked") || stderr.contains("backtrace") || !others.is_empty() {
            why.push(format!("other output: {others:?}"));
        }
        if !String::from_utf8_lossy(&o.stdout).contains(prints) {
            why.push(format!(
                "stdout does not show {prints:?}: {}",
                String::from_utf8_lossy(&o.stdout)
            ));
        }
        for needle in *says {
            if !line.contains(needle) {
                why.push(format!("does not say {needle:?}"));
            }
        }
        if !why.is_empty() {
            wrong.push(format!("{name}: {}\n{stderr}", why.join("; ")));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n\n"));
    eprintln!("{} failure cases in {:?}", results.len(), t0.elapsed());
}
