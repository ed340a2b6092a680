//! The fake external adversary: [`ExternalPlayer`], a client of its own that plays the
//! right-side player (see the [module documentation](super)).

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::message::{parse, Fullstate, InitReply, ServerMessage};
use crate::protocol::Side;

/// How it plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExternalPolicy {
    /// `(turn 0)` every cycle: it stays exactly where the trainer puts it.
    Still,
    /// Runs at the ball (turn toward it when more than 10 degrees off, else dash 100) and
    /// stands on it once it is kickable (`(turn 0)`).
    Chase,
}

/// What it did.
#[derive(Debug, Clone, Default)]
pub struct ExternalReport {
    /// Its side and number, from its init reply.
    pub side: Option<Side>,
    /// Its uniform number.
    pub unum: u8,
    /// Cycles it answered.
    pub cycles: u32,
    /// Main commands it sent in play_on.
    pub commands: u32,
    /// Cycles in which its fullstate had the ball within its kickable distance.
    pub kickable_cycles: u32,
    /// Why it stopped.
    pub end: String,
}

/// A running fake external adversary: a thread with its own UDP socket.
///
/// Dropping it stops it like [`kill`](Self::kill) (no `(bye)`).
#[derive(Debug)]
pub struct ExternalPlayer {
    stop: Arc<AtomicBool>,
    bye: Arc<AtomicBool>,
    handle: Option<JoinHandle<ExternalReport>>,
}

fn norm180(a: f64) -> f64 {
    let a = (a + 180.0).rem_euclid(360.0) - 180.0;
    if a == -180.0 {
        180.0
    } else {
        a
    }
}

fn decide(
    policy: ExternalPolicy,
    fs: &Fullstate,
    side: Side,
    unum: u8,
    report: &mut ExternalReport,
) -> String {
    let Some(me) = fs.player(side, unum) else {
        return "(turn 0)".into();
    };
    let (dx, dy) = (fs.ball.pos.0 - me.pos.0, fs.ball.pos.1 - me.pos.1);
    // The default player type's kickable distance (1.085 m): rcssserver 14's type 0.
    let kickable = dx.hypot(dy) <= soccer_sim::ServerParams::default().kickable_area();
    report.kickable_cycles += u32::from(kickable);
    match policy {
        ExternalPolicy::Still => "(turn 0)".into(),
        ExternalPolicy::Chase if kickable => "(turn 0)".into(),
        ExternalPolicy::Chase => {
            let a = norm180(dy.atan2(dx).to_degrees() - me.body_deg);
            if a.abs() > 10.0 {
                format!("(turn {a:.4})")
            } else {
                "(dash 100)".into()
            }
        }
    }
}

fn send(sock: &UdpSocket, text: &str) -> bool {
    sock.send(format!("{text}\0").as_bytes()).is_ok()
}

fn run(
    server: SocketAddr,
    team: String,
    policy: ExternalPolicy,
    stop: &AtomicBool,
    bye: &AtomicBool,
) -> ExternalReport {
    let mut report = ExternalReport::default();
    let local: SocketAddr = match (server.ip().is_loopback(), server.is_ipv4()) {
        (true, true) => ([127, 0, 0, 1], 0).into(),
        (true, false) => (std::net::Ipv6Addr::LOCALHOST, 0).into(),
        (false, true) => (std::net::Ipv4Addr::UNSPECIFIED, 0).into(),
        (false, false) => (std::net::Ipv6Addr::UNSPECIFIED, 0).into(),
    };
    let Ok(sock) = UdpSocket::bind(local) else {
        report.end = "cannot bind".into();
        return report;
    };
    let _ = sock.set_read_timeout(Some(Duration::from_millis(20)));
    let _ = sock.send_to(format!("(init {team} (version 14))\0").as_bytes(), server);
    let mut buf = vec![0u8; 16_384];
    // The init reply comes from the server's port for this client.
    let deadline = Instant::now() + Duration::from_secs(3);
    loop {
        if Instant::now() > deadline {
            report.end = "no init reply".into();
            return report;
        }
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
            continue;
        };
        match parse(&buf[..n]) {
            Ok(ServerMessage::Init(InitReply::Player { side, unum, .. })) => {
                report.side = Some(side);
                report.unum = unum;
                if sock.connect(from).is_err() {
                    report.end = "cannot connect".into();
                    return report;
                }
                break;
            }
            Ok(ServerMessage::Error(code)) => {
                report.end = format!("refused: {code}");
                return report;
            }
            _ => {}
        }
    }
    let side = report.side.unwrap_or(Side::Right);
    let mut latest: Option<Fullstate> = None;
    let mut quiet_since = Instant::now();
    loop {
        if stop.load(Ordering::SeqCst) {
            if bye.load(Ordering::SeqCst) {
                send(&sock, "(bye)");
                report.end = "bye".into();
            } else {
                report.end = "killed".into();
            }
            return report;
        }
        let n = match sock.recv(&mut buf) {
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {
                report.end = "server gone".into();
                return report;
            }
            Err(_) => {
                if quiet_since.elapsed() > Duration::from_secs(10) {
                    report.end = "server silent".into();
                    return report;
                }
                continue;
            }
        };
        quiet_since = Instant::now();
        match parse(&buf[..n]) {
            Ok(ServerMessage::Fullstate(fs)) => latest = Some(*fs),
            Ok(ServerMessage::Think) => {
                report.cycles += 1;
                if let Some(fs) = latest.as_ref().filter(|fs| fs.play_mode.is_play_on()) {
                    let cmd = decide(policy, fs, side, report.unum, &mut report);
                    send(&sock, &cmd);
                    report.commands += 1;
                }
                send(&sock, "(done)");
            }
            _ => {}
        }
    }
}

impl ExternalPlayer {
    /// Starts a player that sends `(init TEAM (version 14))` to the player port `port`
    /// of 127.0.0.1 and plays (see [`start_at`](Self::start_at)).
    ///
    /// # Errors
    /// The thread cannot be started.
    pub fn start(port: u16, team: &str, policy: ExternalPolicy) -> std::io::Result<ExternalPlayer> {
        ExternalPlayer::start_at(([127, 0, 0, 1], port).into(), team, policy)
    }

    /// Starts a player that sends `(init TEAM (version 14))` to the player port at
    /// `server` (a fake server or a real rcssserver), then talks to the port the server
    /// answers from, and plays `policy` from its own `fullstate`, sending `(done)` after
    /// each `(think)`. Its [`ExternalReport::end`] says why it stopped (no init reply
    /// within 3 s, refused, the server gone or silent for 10 s, `(bye)`, killed).
    ///
    /// # Errors
    /// The thread cannot be started.
    pub fn start_at(
        server: SocketAddr,
        team: &str,
        policy: ExternalPolicy,
    ) -> std::io::Result<ExternalPlayer> {
        let stop = Arc::new(AtomicBool::new(false));
        let bye = Arc::new(AtomicBool::new(false));
        let (s, b, team) = (Arc::clone(&stop), Arc::clone(&bye), team.to_owned());
        let handle = std::thread::Builder::new()
            .name("external-adversary".into())
            .spawn(move || run(server, team, policy, &s, &b))?;
        Ok(ExternalPlayer {
            stop,
            bye,
            handle: Some(handle),
        })
    }

    /// True while it plays (it stops on its own when refused or when the server is gone).
    pub fn is_running(&self) -> bool {
        self.handle.as_ref().is_some_and(|h| !h.is_finished())
    }

    fn end(mut self, bye: bool) -> ExternalReport {
        self.bye.store(bye, Ordering::SeqCst);
        self.stop.store(true, Ordering::SeqCst);
        match self.handle.take().map(JoinHandle::join) {
            Some(Ok(report)) => report,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            None => ExternalReport::default(),
        }
    }

    /// Leaves with `(bye)` and returns what it did.
    ///
    /// # Panics
    /// Only if its thread panicked (a bug of the fake player): its panic goes on here.
    pub fn finish(self) -> ExternalReport {
        self.end(true)
    }

    /// Stops without a word, as a killed process: its socket just closes.
    ///
    /// # Panics
    /// As [`finish`](Self::finish).
    pub fn kill(self) -> ExternalReport {
        self.end(false)
    }
}

impl Drop for ExternalPlayer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
