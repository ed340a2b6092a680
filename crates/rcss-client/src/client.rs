//! Blocking std UDP clients: [`PlayerClient`] (player port) and [`TrainerClient`] (coach
//! port).
//!
//! # Connection
//! A client sends its `init` to the server's well-known port and reads the answer: the
//! init reply, `server_param`, `player_param` and one `player_type` per type. The server
//! answers from a new port for this client; the socket is then *connected* to that port,
//! so every later command goes there and a vanished server shows up as
//! [`ClientError::ServerGone`] or [`ClientError::Timeout`], never as a hang (no answer to
//! the init at all: [`ClientError::NoServer`], naming the host, the port and the server
//! options to start rcssserver with). The `server_param` is checked against
//! [`Requirements`] (synch mode, coach, fullstate). The init reply gives the player's side
//! and uniform number, by which it finds itself in `fullstate` and `see_global`.
//!
//! # Leaving
//! Once the server accepted a client's init it keeps that client until the client leaves,
//! so every client leaves on every exit, error paths included: a connection that the
//! server accepted says its farewell when it is dropped, whatever dropped it (an error
//! after the init reply, such as a configuration check failing, a `?` further up, a
//! panic that unwinds).
//! A player leaves with `(bye)` ([`PlayerClient::bye`], or its drop). A trainer has no
//! `(bye)` in rcssserver 14 or 19 (it answers `(error unknown_command)`); the server drops
//! an offline coach only when a datagram to it fails, that is once the client's socket is
//! closed and the server wrote to it. So a trainer leaves with the `(done)` of its current
//! think phase (if in one), then `(eye on)` and `(look)`, both of which the server answers,
//! and closes its socket ([`TrainerClient::close`], or its drop): the answer, or at the
//! latest the next cycle's `see_global`, meets a closed port and the server disconnects
//! the trainer (`An offline coach disconnected`) within a cycle. The trainer also turns
//! its eye on as it connects ([`TrainerConfig::eye`]), so that even a program killed with
//! SIGKILL, which can send nothing, leaves a trainer that the server drops at its next
//! cycle; its players are dropped the same way (the server writes `sense_body` to them
//! every cycle). A [`ByeHandle`] says the same farewells from another thread.
//!
//! # Synch-mode cycle
//! [`PlayerClient::wait_think`] / [`TrainerClient::wait_think`] read everything up to the
//! next `(think)` and return it as one [`PlayerCycle`] / [`TrainerCycle`]. A `see` (or any
//! other message) that arrives after `(done)` is kept for the next cycle, never taken as
//! the end of one. Then the client sends its commands ([`PlayerClient::send`],
//! [`TrainerClient::command`], which waits for the trainer's `(ok …)`), and
//! [`PlayerClient::done`] / [`TrainerClient::done`]. Every wait is bounded by
//! [`Timeouts::reply`]; the default (3 s) is above the server's own step timeout (about
//! 1.25 s), so a slow peer never looks like a dead server.

use std::collections::VecDeque;
use std::io::ErrorKind;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, ToSocketAddrs, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::command::{PlayerCommand, PlayerInit, PlayerReconnect, TrainerCommand, TrainerInit};
use crate::error::{excerpt, ClientError, ParseError};
use crate::message::{
    parse, Fullstate, Hear, InitReply, OkReply, See, SeeGlobal, SenseBody, ServerMessage,
};
use crate::params::{check_server_mode, Requirements};
use crate::protocol::{ParamList, PlayMode, PlayerTypeParams, ServerErrorCode, Side};

/// Receive buffer size (the server's messages are at most 8192 bytes).
const RECV_BUFFER: usize = 16_384;
/// Datagrams from foreign addresses ignored in a row before giving up a wait.
const MAX_FOREIGN: usize = 1_000;

/// How long the clients wait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Timeouts {
    /// Longest wait for one expected message: an init answer, a trainer reply, the next
    /// `(think)`. Default 3 s (the server steps after ~1.25 s when a client misses a cycle).
    pub reply: Duration,
    /// How long [`PlayerClient::poll_think`] waits in the connection phase, where not every
    /// client is part of every cycle. Default 20 ms.
    pub poll: Duration,
}

impl Default for Timeouts {
    fn default() -> Self {
        Timeouts {
            reply: Duration::from_secs(3),
            poll: Duration::from_millis(20),
        }
    }
}

/// What the server sent in answer to an init: its parameters.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ServerInfo {
    /// `server_param`.
    pub server_param: ParamList,
    /// `player_param`.
    pub player_param: ParamList,
    /// Every `player_type`, by id order of arrival.
    pub player_types: Vec<PlayerTypeParams>,
}

impl ServerInfo {
    /// The player type with this id.
    #[must_use]
    pub fn player_type(&self, id: u32) -> Option<&PlayerTypeParams> {
        self.player_types.iter().find(|t| t.id == id)
    }
}

/// A datagram read: the parsed message (or its parse error) and where it came from.
type Received = (Result<ServerMessage, ClientError>, SocketAddr);

/// One UDP socket talking to one server port, with a queue of messages read early.
struct Connection {
    socket: UdpSocket,
    host: String,
    port: u16,
    server: SocketAddr,
    peer: Option<SocketAddr>,
    buf: Vec<u8>,
    timeouts: Timeouts,
    read_timeout: Option<Duration>,
    /// Set once the client left the game (its farewell was sent), shared with any
    /// [`ByeHandle`].
    left: Arc<AtomicBool>,
    /// The datagrams that make the server drop this client ([`PLAYER_FAREWELL`],
    /// [`TRAINER_FAREWELL`]).
    farewell: &'static [&'static str],
}

/// How a player leaves: `(bye)` (the server disables it at once).
const PLAYER_FAREWELL: &[&str] = &["(bye)"];

/// How a trainer leaves (it has no `(bye)`): two commands that the server answers, so that
/// the answer meets the closed socket and the server drops the trainer (see the module
/// documentation). `(eye on)` also makes the server write to it every cycle, in case the
/// answer to `(look)` arrived before the socket closed.
const TRAINER_FAREWELL: &[&str] = &["(eye on)", "(look)"];

fn io(context: &'static str) -> impl FnOnce(std::io::Error) -> ClientError {
    move |source| ClientError::Io { context, source }
}

/// A socket on an ephemeral port of `local` that is not `server`'s own address. When
/// nothing listens at `server` (a loopback port just freed), the kernel may hand that very
/// port to the new socket, which would then read its own `init` back as the server's
/// answer; such a socket is kept bound while another is taken, so the next one differs.
fn bind_apart_from(local: IpAddr, server: SocketAddr) -> Result<UdpSocket, ClientError> {
    apart_from(server, || UdpSocket::bind((local, 0)))
}

/// The first socket from `bind` whose address is not `server`; the others stay bound
/// until it is found.
fn apart_from(
    server: SocketAddr,
    mut bind: impl FnMut() -> std::io::Result<UdpSocket>,
) -> Result<UdpSocket, ClientError> {
    let mut held = Vec::new();
    loop {
        let socket = bind().map_err(io("bind"))?;
        if socket.local_addr().map_err(io("bind"))? != server {
            return Ok(socket);
        }
        // At most one port equals `server`, so this runs at most twice.
        held.push(socket);
    }
}

impl Connection {
    fn open(
        host: &str,
        port: u16,
        timeouts: Timeouts,
        farewell: &'static [&'static str],
    ) -> Result<Connection, ClientError> {
        let resolve = || ClientError::Resolve {
            host: host.chars().take(128).collect(),
            port,
        };
        let server = (host, port)
            .to_socket_addrs()
            .map_err(|_| resolve())?
            .next()
            .ok_or_else(resolve)?;
        let local: IpAddr = match server.ip() {
            IpAddr::V4(ip) if ip.is_loopback() => Ipv4Addr::LOCALHOST.into(),
            IpAddr::V4(_) => Ipv4Addr::UNSPECIFIED.into(),
            IpAddr::V6(ip) if ip.is_loopback() => Ipv6Addr::LOCALHOST.into(),
            IpAddr::V6(_) => Ipv6Addr::UNSPECIFIED.into(),
        };
        let socket = bind_apart_from(local, server)?;
        Ok(Connection {
            socket,
            host: host.chars().take(128).collect(),
            port,
            server,
            peer: None,
            buf: vec![0; RECV_BUFFER],
            timeouts,
            read_timeout: None,
            left: Arc::new(AtomicBool::new(false)),
            farewell,
        })
    }

    fn has_left(&self) -> bool {
        self.left.load(Ordering::SeqCst)
    }

    /// Leaves the game: `first` (a trainer's `(done)`, when it is in a think phase), then
    /// the farewell, as this client's last datagrams. Nothing if the server never accepted
    /// the client or it left already. Every datagram is tried; the first error is returned.
    fn leave(&mut self, first: Option<&str>) -> Result<(), ClientError> {
        if self.peer.is_none() || self.has_left() {
            return Ok(());
        }
        let mut result = Ok(());
        for text in first.into_iter().chain(self.farewell.iter().copied()) {
            let sent = self.send_text(text);
            if result.is_ok() {
                result = sent;
            }
        }
        self.left.store(true, Ordering::SeqCst);
        result
    }

    /// A second handle on the socket for a [`ByeHandle`].
    fn bye_entry(&self, first: Option<&'static str>) -> Result<ByeEntry, ClientError> {
        Ok(ByeEntry {
            socket: self.socket.try_clone().map_err(io("clone the socket"))?,
            connected: self.peer.is_some(),
            left: Arc::clone(&self.left),
            texts: first
                .into_iter()
                .chain(self.farewell.iter().copied())
                .collect(),
        })
    }

    fn send_text(&mut self, text: &str) -> Result<(), ClientError> {
        if self.has_left() {
            return Err(ClientError::Closed);
        }
        let mut bytes = Vec::with_capacity(text.len() + 1);
        bytes.extend_from_slice(text.as_bytes());
        bytes.push(0);
        let result = match self.peer {
            Some(_) => self.socket.send(&bytes),
            None => self.socket.send_to(&bytes, self.server),
        };
        match result {
            Ok(_) => Ok(()),
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => Err(ClientError::ServerGone {
                waiting_for: "sending a command",
            }),
            Err(e) => Err(ClientError::Io {
                context: "send",
                source: e,
            }),
        }
    }

    /// Connects the socket to the port the server answered from.
    fn adopt_peer(&mut self, from: SocketAddr) -> Result<(), ClientError> {
        if self.peer.is_none() {
            self.socket.connect(from).map_err(io("connect"))?;
            self.peer = Some(from);
        }
        Ok(())
    }

    /// One datagram, waiting until `deadline` at the latest. `Ok(None)` when the
    /// deadline passed.
    fn recv_until(
        &mut self,
        deadline: Instant,
        waiting_for: &'static str,
    ) -> Result<Option<Received>, ClientError> {
        let mut foreign = 0;
        loop {
            let now = Instant::now();
            let wait = deadline.saturating_duration_since(now);
            let nonblocking = wait < Duration::from_millis(1);
            if nonblocking {
                self.socket
                    .set_nonblocking(true)
                    .map_err(io("set_nonblocking"))?;
            } else if self.read_timeout != Some(wait) {
                self.socket
                    .set_read_timeout(Some(wait))
                    .map_err(io("set_read_timeout"))?;
                self.read_timeout = Some(wait);
            }
            let got = self.socket.recv_from(&mut self.buf);
            if nonblocking {
                self.socket
                    .set_nonblocking(false)
                    .map_err(io("set_nonblocking"))?;
            }
            match got {
                Ok((n, from)) => {
                    if self.peer.is_none() && from.ip() != self.server.ip() {
                        foreign += 1;
                        if foreign > MAX_FOREIGN {
                            return Ok(None);
                        }
                        continue;
                    }
                    let data = &self.buf[..n];
                    let msg = parse(data).map_err(|source| ClientError::Parse {
                        excerpt: excerpt(&String::from_utf8_lossy(data), 120),
                        source,
                    });
                    return Ok(Some((msg, from)));
                }
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    if nonblocking || Instant::now() >= deadline {
                        return Ok(None);
                    }
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => {
                    return Err(ClientError::ServerGone { waiting_for });
                }
                Err(e) => {
                    return Err(ClientError::Io {
                        context: "recv",
                        source: e,
                    })
                }
            }
        }
    }

    /// Sends an init text and reads the reply and the parameter messages. `on_accept` is
    /// sent as soon as the server accepted the init (a trainer's `(eye on)`); the handshake
    /// also waits for its `(ok …)`, wherever it comes among the parameters.
    fn handshake(
        &mut self,
        init_text: &str,
        requirements: &Requirements,
        role: &'static str,
        on_accept: Option<&str>,
    ) -> Result<(ServerMessage, ServerInfo), ClientError> {
        let after = self.timeouts.reply;
        let no_server = |c: &Connection| ClientError::NoServer {
            host: c.host.clone(),
            port: c.port,
            role,
            after,
        };
        match self.send_text(init_text) {
            Err(ClientError::ServerGone { .. }) => return Err(no_server(self)),
            other => other?,
        }
        let deadline = Instant::now() + self.timeouts.reply;
        let timeout = |waiting_for| ClientError::Timeout { waiting_for, after };
        // The init reply.
        let reply = match self.recv_until(deadline, "the init reply") {
            Ok(Some(r)) => r,
            Ok(None) | Err(ClientError::ServerGone { .. }) => return Err(no_server(self)),
            Err(e) => return Err(e),
        };
        let (msg, from) = reply;
        let reply = match msg? {
            ServerMessage::Error(code) => {
                return Err(ClientError::Refused {
                    command: excerpt(init_text, 120),
                    code,
                    attempts: 1,
                })
            }
            m @ (ServerMessage::Init(_) | ServerMessage::Reconnect { .. }) => {
                self.adopt_peer(from)?;
                if let Some(text) = on_accept {
                    self.send_text(text)?;
                }
                m
            }
            other => {
                return Err(ClientError::Unexpected {
                    waiting_for: "the init reply",
                    excerpt: other.kind().to_owned(),
                })
            }
        };
        // server_param, player_param, then `player_types` player_type messages.
        let mut info = ServerInfo::default();
        let mut expected_types: Option<usize> = None;
        let mut have_server = false;
        let mut awaiting_ok = on_accept.is_some();
        loop {
            if have_server
                && !awaiting_ok
                && expected_types.is_some_and(|n| info.player_types.len() >= n)
            {
                break;
            }
            let Some((msg, _)) = self.recv_until(deadline, "the server's parameters")? else {
                return Err(timeout("the server's parameters"));
            };
            match msg? {
                ServerMessage::ServerParam(p) => {
                    check_server_mode(&p, requirements)?;
                    info.server_param = p;
                    have_server = true;
                }
                ServerMessage::PlayerParam(p) => {
                    let n = p.number("player_types").unwrap_or(1.0);
                    expected_types = Some(if (0.0..=1000.0).contains(&n) {
                        n as usize
                    } else {
                        1
                    });
                    info.player_param = p;
                }
                ServerMessage::PlayerType(t) => info.player_types.push(t),
                ServerMessage::Ok(_) if awaiting_ok => awaiting_ok = false,
                ServerMessage::Error(code) if awaiting_ok => {
                    return Err(ClientError::Refused {
                        command: excerpt(on_accept.unwrap_or_default(), 120),
                        code,
                        attempts: 1,
                    })
                }
                other => {
                    return Err(ClientError::Unexpected {
                        waiting_for: "the server's parameters",
                        excerpt: other.kind().to_owned(),
                    })
                }
            }
        }
        Ok((reply, info))
    }
}

impl std::fmt::Debug for Connection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Connection")
            .field("local", &self.socket.local_addr().ok())
            .field("server", &self.server)
            .field("peer", &self.peer)
            .field("left", &self.has_left())
            .finish_non_exhaustive()
    }
}

impl Drop for Connection {
    /// The farewell of a client the server accepted and that did not leave yet, on every
    /// path that drops it (see the module documentation).
    fn drop(&mut self) {
        let _ = self.leave(None);
    }
}

/// Everything a player received in one cycle, up to and including its `(think)`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlayerCycle {
    /// The cycle: the time of the latest `fullstate` / `sense_body` received.
    pub time: u32,
    /// The latest `sense_body` (an extra one requested with `(sense_body)` may replace
    /// the cycle's regular one; both carry the same time).
    pub sense_body: Option<SenseBody>,
    /// The cycle's `fullstate` (with fullstate on).
    pub fullstate: Option<Fullstate>,
    /// `see` messages, including the late one of the previous cycle that arrives after
    /// `(done)`.
    pub see: Vec<See>,
    /// `hear` messages.
    pub hear: Vec<Hear>,
    /// `(error …)` replies to this player's commands of the previous think phase.
    pub errors: Vec<ServerErrorCode>,
    /// Any other message (warnings, a play-mode `reconnect`, …).
    pub other: Vec<ServerMessage>,
    /// Datagrams that did not parse: their first 120 characters and the error.
    pub unparsed: Vec<(String, ParseError)>,
}

impl PlayerCycle {
    /// The cycle's fullstate.
    ///
    /// # Errors
    /// [`ClientError::MissingState`] when none arrived (fullstate off for this side).
    pub fn require_fullstate(&self) -> Result<&Fullstate, ClientError> {
        self.fullstate.as_ref().ok_or(ClientError::MissingState {
            time: self.time,
            missing: "fullstate",
        })
    }
}

/// Everything the trainer received in one cycle, up to and including its `(think)`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrainerCycle {
    /// The cycle: the time of the latest `see_global`.
    pub time: u32,
    /// The cycle's `see_global` (eye on).
    pub see_global: Option<SeeGlobal>,
    /// `hear` messages (ear on).
    pub hear: Vec<Hear>,
    /// `(error …)` messages that answered no pending command.
    pub errors: Vec<ServerErrorCode>,
    /// Any other message (an `(ok …)` that answered no pending command, warnings).
    pub other: Vec<ServerMessage>,
    /// Datagrams that did not parse.
    pub unparsed: Vec<(String, ParseError)>,
}

impl TrainerCycle {
    /// The cycle's see_global.
    ///
    /// # Errors
    /// [`ClientError::MissingState`] when none arrived (eye off).
    pub fn require_see_global(&self) -> Result<&SeeGlobal, ClientError> {
        self.see_global.as_ref().ok_or(ClientError::MissingState {
            time: self.time,
            missing: "see_global",
        })
    }
}

/// Collects messages into cycles: a cycle is complete at its `(think)`.
#[derive(Debug, Default)]
struct Inbox<C> {
    partial: C,
    ready: VecDeque<C>,
    /// Distinct state-message times in `partial` (for the not-in-synch-mode check).
    state_times: Vec<u32>,
}

impl<C: Default> Inbox<C> {
    fn complete(&mut self) {
        let c = std::mem::take(&mut self.partial);
        self.ready.push_back(c);
        self.state_times.clear();
    }

    /// Records a state message's time; an error once three cycles passed without think.
    fn note_time(&mut self, t: u32) -> Result<(), ClientError> {
        if !self.state_times.contains(&t) {
            self.state_times.push(t);
        }
        if self.state_times.len() >= 3 {
            let first = self.state_times.iter().copied().min().unwrap_or(t);
            let last = self.state_times.iter().copied().max().unwrap_or(t);
            return Err(ClientError::NoThink { first, last });
        }
        Ok(())
    }
}

impl Inbox<PlayerCycle> {
    fn absorb(&mut self, msg: Result<ServerMessage, ClientError>) -> Result<(), ClientError> {
        let msg = match msg {
            Ok(m) => m,
            Err(ClientError::Parse { excerpt, source }) => {
                self.partial.unparsed.push((excerpt, source));
                return Ok(());
            }
            Err(e) => return Err(e),
        };
        let p = &mut self.partial;
        match msg {
            ServerMessage::Think => self.complete(),
            ServerMessage::SenseBody(sb) => {
                p.time = p.time.max(sb.time);
                let t = sb.time;
                p.sense_body = Some(*sb);
                self.note_time(t)?;
            }
            ServerMessage::Fullstate(fs) => {
                p.time = p.time.max(fs.time);
                let t = fs.time;
                p.fullstate = Some(*fs);
                self.note_time(t)?;
            }
            ServerMessage::See(s) => p.see.push(*s),
            ServerMessage::Hear(h) => p.hear.push(h),
            ServerMessage::Error(code) => p.errors.push(code),
            other => p.other.push(other),
        }
        Ok(())
    }
}

impl Inbox<TrainerCycle> {
    fn absorb(&mut self, msg: Result<ServerMessage, ClientError>) -> Result<(), ClientError> {
        let msg = match msg {
            Ok(m) => m,
            Err(ClientError::Parse { excerpt, source }) => {
                self.partial.unparsed.push((excerpt, source));
                return Ok(());
            }
            Err(e) => return Err(e),
        };
        let p = &mut self.partial;
        match msg {
            ServerMessage::Think => self.complete(),
            ServerMessage::SeeGlobal(sg) => {
                p.time = p.time.max(sg.time);
                let t = sg.time;
                p.see_global = Some(*sg);
                self.note_time(t)?;
            }
            ServerMessage::Hear(h) => p.hear.push(h),
            ServerMessage::Error(code) => p.errors.push(code),
            other => p.other.push(other),
        }
        Ok(())
    }
}

/// Where and how a player connects.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlayerConfig {
    /// Server host (`127.0.0.1`).
    pub host: String,
    /// The server's player port (default 6000).
    pub port: u16,
    /// Team name, protocol version, goalie.
    pub init: PlayerInit,
    /// Waits.
    pub timeouts: Timeouts,
    /// What the server's configuration must provide.
    pub requirements: Requirements,
}

impl PlayerConfig {
    /// A field player of `team` speaking protocol `version`, with default timeouts and
    /// requirements.
    #[must_use]
    pub fn new(host: &str, port: u16, team: &str, version: u32) -> PlayerConfig {
        PlayerConfig {
            host: host.to_owned(),
            port,
            init: PlayerInit {
                team: team.to_owned(),
                version,
                goalie: false,
            },
            timeouts: Timeouts::default(),
            requirements: Requirements::default(),
        }
    }
}

/// A connected player.
///
/// ```no_run
/// use rcss_client::{PlayerClient, PlayerCommand, PlayerConfig};
/// let mut p = PlayerClient::connect(&PlayerConfig::new("127.0.0.1", 6000, "L", 14))?;
/// loop {
///     let cycle = p.wait_think()?;                       // sense_body, fullstate, …, (think)
///     let me = cycle.require_fullstate()?.player(p.side(), p.unum()).cloned();
///     if let Some(me) = me {
///         p.send(&PlayerCommand::Turn { moment: -me.body_deg })?;
///     }
///     p.done()?;                                         // (done): the server may step
/// }
/// # Ok::<(), rcss_client::ClientError>(())
/// ```
///
/// Dropping a connected player sends its `(bye)` (unless [`PlayerClient::bye`] did): the
/// server disables it at once, so a later run on the same server never waits for it.
#[derive(Debug)]
pub struct PlayerClient {
    conn: Connection,
    team: String,
    side: Side,
    unum: u8,
    play_mode: PlayMode,
    info: ServerInfo,
    inbox: Inbox<PlayerCycle>,
}

impl PlayerClient {
    /// Sends `(init TEAM (version V))` and reads the reply and the parameters. The
    /// server's reply gives the side and the uniform number (a server that served earlier
    /// runs hands out the next free number: `(init l 3 play_on)`).
    ///
    /// # Errors
    /// [`ClientError::Refused`] when the server answers `(error …)`,
    /// [`ClientError::NoServer`] when it does not answer, [`ClientError::ServerMode`]
    /// when its `server_param` misses a [`Requirements`] item (the player then sends
    /// `(bye)`).
    pub fn connect(config: &PlayerConfig) -> Result<PlayerClient, ClientError> {
        let text = config.init.encode()?;
        PlayerClient::connect_with_text(config, &text)
    }

    /// Like [`PlayerClient::connect`] with `(reconnect TEAM UNUM)`.
    ///
    /// # Errors
    /// As [`PlayerClient::connect`].
    pub fn reconnect(
        config: &PlayerConfig,
        reconnect: &PlayerReconnect,
    ) -> Result<PlayerClient, ClientError> {
        let text = reconnect.encode()?;
        PlayerClient::connect_with_text(config, &text)
    }

    /// Connects with a verbatim init text (for tests of the server's refusals, and for
    /// init options this crate does not model). Of `config.init` only the team name is
    /// kept (for [`PlayerClient::team`]).
    ///
    /// # Errors
    /// As [`PlayerClient::connect`].
    pub fn connect_with_text(
        config: &PlayerConfig,
        init_text: &str,
    ) -> Result<PlayerClient, ClientError> {
        // An error below drops `conn`, which leaves if the server accepted the init.
        let mut conn =
            Connection::open(&config.host, config.port, config.timeouts, PLAYER_FAREWELL)?;
        let (reply, info) = conn.handshake(init_text, &config.requirements, "player", None)?;
        let (side, unum, play_mode) = match reply {
            ServerMessage::Init(InitReply::Player {
                side,
                unum,
                play_mode,
            }) => (side, unum, play_mode),
            ServerMessage::Reconnect { side, play_mode } => (side, 0, play_mode),
            other => {
                return Err(ClientError::Unexpected {
                    waiting_for: "a player init reply",
                    excerpt: other.kind().to_owned(),
                });
            }
        };
        Ok(PlayerClient {
            conn,
            team: config.init.team.clone(),
            side,
            unum,
            play_mode,
            info,
            inbox: Inbox::default(),
        })
    }

    /// The team name it connected with.
    #[must_use]
    pub fn team(&self) -> &str {
        &self.team
    }

    /// The side the server put this player on.
    #[must_use]
    pub fn side(&self) -> Side {
        self.side
    }

    /// The uniform number the server gave (0 after a reconnect, which does not print it).
    #[must_use]
    pub fn unum(&self) -> u8 {
        self.unum
    }

    /// The play mode of the init reply.
    #[must_use]
    pub fn initial_play_mode(&self) -> &PlayMode {
        &self.play_mode
    }

    /// The server's parameters as received at connection.
    #[must_use]
    pub fn server_info(&self) -> &ServerInfo {
        &self.info
    }

    /// The local address of this client's socket.
    ///
    /// # Errors
    /// An I/O error from the OS.
    pub fn local_addr(&self) -> Result<SocketAddr, ClientError> {
        self.conn.socket.local_addr().map_err(io("local_addr"))
    }

    /// Sends one command. The server never acknowledges player commands; a malformed one
    /// is answered by `(error …)`, which shows up in the next [`PlayerCycle::errors`].
    ///
    /// # Errors
    /// [`ClientError::Encode`] for bad arguments; socket errors.
    pub fn send(&mut self, command: &PlayerCommand) -> Result<(), ClientError> {
        let text = command.encode()?;
        self.conn.send_text(&text)
    }

    /// Sends a verbatim text (plus the NUL). For tests and commands this crate does not
    /// model.
    ///
    /// # Errors
    /// Socket errors.
    pub fn send_raw(&mut self, text: &str) -> Result<(), ClientError> {
        self.conn.send_text(text)
    }

    /// `(done)`: this player has sent its commands for the cycle.
    ///
    /// # Errors
    /// Socket errors.
    pub fn done(&mut self) -> Result<(), ClientError> {
        self.conn.send_text("(done)")
    }

    /// `(bye)`: leave the game (the server disables the player at once). Later calls do
    /// nothing, and every other send gives [`ClientError::Closed`].
    ///
    /// # Errors
    /// Socket errors.
    pub fn bye(&mut self) -> Result<(), ClientError> {
        self.conn.leave(None)
    }

    /// True once the player left ([`PlayerClient::bye`], a [`ByeHandle`]).
    #[must_use]
    pub fn has_left(&self) -> bool {
        self.conn.has_left()
    }

    /// A handle that sends this player's `(bye)` from any thread.
    ///
    /// # Errors
    /// The socket cannot be cloned.
    pub fn bye_handle(&self) -> Result<ByeHandle, ClientError> {
        Ok(ByeHandle::new(vec![self.conn.bye_entry(None)?]))
    }

    /// Reads up to the next `(think)` and returns the cycle's messages.
    ///
    /// # Errors
    /// [`ClientError::Timeout`] after [`Timeouts::reply`] without a `(think)`,
    /// [`ClientError::NoThink`] when three cycles arrive without one (not synch mode),
    /// [`ClientError::ServerGone`].
    pub fn wait_think(&mut self) -> Result<PlayerCycle, ClientError> {
        let wait = self.conn.timeouts.reply;
        match self.poll_think(wait)? {
            Some(c) => Ok(c),
            None => Err(ClientError::Timeout {
                waiting_for: "a player's (think)",
                after: wait,
            }),
        }
    }

    /// Like [`PlayerClient::wait_think`] but waits at most `wait` and returns `None`
    /// if no `(think)` came; messages read so far are kept for the next call.
    ///
    /// # Errors
    /// As [`PlayerClient::wait_think`], without the timeout.
    pub fn poll_think(&mut self, wait: Duration) -> Result<Option<PlayerCycle>, ClientError> {
        let deadline = Instant::now() + wait;
        loop {
            if let Some(c) = self.inbox.ready.pop_front() {
                return Ok(Some(c));
            }
            match self.conn.recv_until(deadline, "a player's (think)")? {
                Some((msg, _)) => self.inbox.absorb(msg)?,
                None => return Ok(None),
            }
        }
    }

    /// One raw message (not sorted into cycles), waiting at most `wait`. Cycles already
    /// complete stay queued for [`PlayerClient::wait_think`].
    ///
    /// # Errors
    /// Socket errors, [`ClientError::Parse`].
    pub fn recv_timeout(&mut self, wait: Duration) -> Result<Option<ServerMessage>, ClientError> {
        let deadline = Instant::now() + wait;
        match self.conn.recv_until(deadline, "a message")? {
            Some((msg, _)) => msg.map(Some),
            None => Ok(None),
        }
    }
}

/// Where and how the trainer connects.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrainerConfig {
    /// Server host.
    pub host: String,
    /// The server's trainer (coach) port (default 6001).
    pub port: u16,
    /// Protocol version.
    pub version: u32,
    /// Waits.
    pub timeouts: Timeouts,
    /// What the server's configuration must provide.
    pub requirements: Requirements,
    /// Send `(eye on)` as soon as the server accepts the init (default `true`): the server
    /// then writes to the trainer every cycle (`see_global`), so that a trainer whose
    /// program died without a word (SIGKILL) is dropped at the next cycle instead of
    /// holding the server's only offline-coach place until it restarts. Its `(ok eye on)`
    /// is skipped. With `false` the eye stays off until [`TrainerCommand::Eye`].
    pub eye: bool,
}

impl TrainerConfig {
    /// A trainer speaking protocol `version`, with default timeouts and requirements, its
    /// eye turned on at connection.
    #[must_use]
    pub fn new(host: &str, port: u16, version: u32) -> TrainerConfig {
        TrainerConfig {
            host: host.to_owned(),
            port,
            version,
            timeouts: Timeouts::default(),
            requirements: Requirements::default(),
            eye: true,
        }
    }
}

/// The connected trainer (offline coach).
///
/// ```no_run
/// use rcss_client::{TrainerClient, TrainerCommand, TrainerConfig};
/// let mut t = TrainerClient::connect(&TrainerConfig::new("127.0.0.1", 6001, 14))?;
/// t.command(&TrainerCommand::Eye(true))?;           // see_global + (think) every cycle
/// let cycle = t.wait_think()?;
/// println!("ball at {:?}", cycle.require_see_global()?.ball);
/// t.command(&TrainerCommand::Recover)?;             // answered by (ok recover)
/// t.done()?;
/// # Ok::<(), rcss_client::ClientError>(())
/// ```
///
/// rcssserver has no `(bye)` for a trainer (it answers `(error unknown_command)`): it
/// drops a trainer when a message to it fails, so a trainer leaves by closing its socket
/// after asking for an answer. [`TrainerClient::close`] (and dropping the client) sends
/// the `(done)` of the think phase it is in, so that the server steps at once, then
/// `(eye on)` and `(look)`, and closes the socket; the server finds it closed when it
/// answers (see the module documentation) and accepts a new trainer a moment later.
#[derive(Debug)]
pub struct TrainerClient {
    conn: Connection,
    info: ServerInfo,
    inbox: Inbox<TrainerCycle>,
    /// Inside a think phase: a `(think)` was returned and no `(done)` sent since.
    in_think: bool,
}

impl TrainerClient {
    /// Sends `(init (version V))` and reads the reply and the parameters.
    ///
    /// # Errors
    /// As [`PlayerClient::connect`].
    pub fn connect(config: &TrainerConfig) -> Result<TrainerClient, ClientError> {
        let text = TrainerInit {
            version: config.version,
        }
        .encode();
        TrainerClient::connect_with_text(config, &text)
    }

    /// Connects with a verbatim init text.
    ///
    /// # Errors
    /// As [`PlayerClient::connect`].
    pub fn connect_with_text(
        config: &TrainerConfig,
        init_text: &str,
    ) -> Result<TrainerClient, ClientError> {
        // An error below drops `conn`, which leaves if the server accepted the init.
        let mut conn =
            Connection::open(&config.host, config.port, config.timeouts, TRAINER_FAREWELL)?;
        let eye = config.eye.then_some("(eye on)");
        let (reply, info) =
            conn.handshake(init_text, &config.requirements, "trainer (coach)", eye)?;
        if reply != ServerMessage::Init(InitReply::Trainer) {
            return Err(ClientError::Unexpected {
                waiting_for: "(init ok)",
                excerpt: reply.kind().to_owned(),
            });
        }
        Ok(TrainerClient {
            conn,
            info,
            inbox: Inbox::default(),
            in_think: false,
        })
    }

    /// The server's parameters as received at connection.
    #[must_use]
    pub fn server_info(&self) -> &ServerInfo {
        &self.info
    }

    /// Sends a command and waits for its `(ok …)`. Other messages read meanwhile (a
    /// `see_global`, `(think)`, a `hear`) are kept for [`TrainerClient::wait_think`].
    /// For [`TrainerCommand::Done`] nothing is awaited and `OkReply::Other` is returned.
    ///
    /// # Errors
    /// [`ClientError::Refused`] with the server's code for `(error …)`;
    /// [`ClientError::Timeout`] without an answer.
    pub fn command(&mut self, command: &TrainerCommand) -> Result<OkReply, ClientError> {
        let text = command.encode()?;
        if !command.expects_reply() {
            self.conn.send_text(&text)?;
            return Ok(OkReply::Other {
                command: command.name().to_owned(),
                args: Vec::new(),
            });
        }
        self.command_raw(&text)
    }

    /// Sends a verbatim command text and waits for its `(ok …)` or `(error …)`.
    ///
    /// # Errors
    /// As [`TrainerClient::command`].
    pub fn command_raw(&mut self, text: &str) -> Result<OkReply, ClientError> {
        self.conn.send_text(text)?;
        let deadline = Instant::now() + self.conn.timeouts.reply;
        loop {
            let Some((msg, _)) = self.conn.recv_until(deadline, "a trainer reply")? else {
                return Err(ClientError::Timeout {
                    waiting_for: "a trainer reply",
                    after: self.conn.timeouts.reply,
                });
            };
            match msg {
                Ok(ServerMessage::Ok(ok)) => return Ok(*ok),
                Ok(ServerMessage::Error(code)) => {
                    return Err(ClientError::Refused {
                        command: excerpt(text, 120),
                        code,
                        attempts: 1,
                    })
                }
                other => self.inbox.absorb(other)?,
            }
        }
    }

    /// `(done)`: the trainer has sent its commands for the cycle.
    ///
    /// # Errors
    /// Socket errors.
    pub fn done(&mut self) -> Result<(), ClientError> {
        self.in_think = false;
        self.conn.send_text("(done)")
    }

    /// Leaves: the `(done)` of the current think phase (if it is in one), then the
    /// trainer's farewell (`(eye on)`, `(look)`; see [`TrainerClient`]), and no datagram
    /// afterwards (every later send gives [`ClientError::Closed`]). Later calls do nothing.
    ///
    /// # Errors
    /// Socket errors.
    pub fn close(&mut self) -> Result<(), ClientError> {
        let done = std::mem::take(&mut self.in_think).then_some("(done)");
        self.conn.leave(done)
    }

    /// True once the trainer left ([`TrainerClient::close`], a [`ByeHandle`]).
    #[must_use]
    pub fn has_left(&self) -> bool {
        self.conn.has_left()
    }

    /// A handle that makes this trainer leave from any thread (it sends `(done)`, then the
    /// farewell of [`TrainerClient::close`]).
    ///
    /// # Errors
    /// The socket cannot be cloned.
    pub fn bye_handle(&self) -> Result<ByeHandle, ClientError> {
        Ok(ByeHandle::new(vec![self.conn.bye_entry(Some("(done)"))?]))
    }

    /// Sends a verbatim text without waiting for a reply.
    ///
    /// # Errors
    /// Socket errors.
    pub fn send_raw(&mut self, text: &str) -> Result<(), ClientError> {
        self.conn.send_text(text)
    }

    /// Reads up to the next `(think)` (only sent while the eye is on).
    ///
    /// # Errors
    /// As [`PlayerClient::wait_think`].
    pub fn wait_think(&mut self) -> Result<TrainerCycle, ClientError> {
        let wait = self.conn.timeouts.reply;
        match self.poll_think(wait)? {
            Some(c) => Ok(c),
            None => Err(ClientError::Timeout {
                waiting_for: "the trainer's (think)",
                after: wait,
            }),
        }
    }

    /// Like [`TrainerClient::wait_think`] but waits at most `wait`.
    ///
    /// # Errors
    /// As [`PlayerClient::poll_think`].
    pub fn poll_think(&mut self, wait: Duration) -> Result<Option<TrainerCycle>, ClientError> {
        let deadline = Instant::now() + wait;
        loop {
            if let Some(c) = self.inbox.ready.pop_front() {
                self.in_think = true;
                return Ok(Some(c));
            }
            match self.conn.recv_until(deadline, "the trainer's (think)")? {
                Some((msg, _)) => self.inbox.absorb(msg)?,
                None => return Ok(None),
            }
        }
    }
}

impl Drop for TrainerClient {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// One client's socket as a [`ByeHandle`] holds it.
#[derive(Debug)]
struct ByeEntry {
    socket: UdpSocket,
    connected: bool,
    left: Arc<AtomicBool>,
    texts: Vec<&'static str>,
}

/// Makes clients leave the game from any thread, for example a Ctrl-C handler while the
/// main thread waits for a cycle: `(bye)` for each player, `(done)` and the farewell of
/// [`TrainerClient::close`] for a trainer (which has no `(bye)`). Cloned handles share the clients: each client
/// leaves once, whether through a handle, its own `bye` / `close`, or its drop. The
/// clients it left give [`ClientError::Closed`] afterwards.
///
/// ```no_run
/// use rcss_client::{Session, SessionConfig};
/// let session = Session::connect(&SessionConfig::new("127.0.0.1", 6000))?;
/// let bye = session.bye_handle()?;
/// std::thread::spawn(move || {
///     // … on a signal:
///     let _ = bye.bye();
/// });
/// # Ok::<(), rcss_client::ClientError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ByeHandle {
    entries: Vec<Arc<ByeEntry>>,
}

impl ByeHandle {
    fn new(entries: Vec<ByeEntry>) -> ByeHandle {
        ByeHandle {
            entries: entries.into_iter().map(Arc::new).collect(),
        }
    }

    /// One handle for the clients of several.
    #[must_use]
    pub fn join(handles: &[ByeHandle]) -> ByeHandle {
        ByeHandle {
            entries: handles.iter().flat_map(|h| h.entries.clone()).collect(),
        }
    }

    /// Sends each client's last datagram, unless it left already.
    ///
    /// # Errors
    /// The first socket error (the other clients are still tried).
    pub fn bye(&self) -> Result<(), ClientError> {
        let mut first = Ok(());
        for e in self.entries.iter() {
            if !e.connected || e.left.swap(true, Ordering::SeqCst) {
                continue;
            }
            for text in &e.texts {
                let mut bytes = text.as_bytes().to_vec();
                bytes.push(0);
                if let Err(source) = e.socket.send(&bytes) {
                    if first.is_ok() && source.kind() != ErrorKind::ConnectionRefused {
                        first = Err(ClientError::Io {
                            context: "send (bye)",
                            source,
                        });
                    }
                }
            }
        }
        first
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A socket that landed on the server's own address (the kernel reusing a port just
    /// freed, where nothing listens) is passed over and a second one is taken, while the
    /// first is still held, so it cannot be handed out again.
    #[test]
    fn a_socket_on_the_servers_own_address_is_passed_over() {
        let on_server = UdpSocket::bind("127.0.0.1:0").expect("bind");
        let server = on_server.local_addr().expect("addr");
        let mut first = Some(on_server);
        let mut calls = 0;
        let socket = apart_from(server, || {
            calls += 1;
            match first.take() {
                Some(s) => Ok(s),
                None => UdpSocket::bind("127.0.0.1:0"),
            }
        })
        .expect("a second socket");
        assert_eq!(calls, 2);
        assert_ne!(socket.local_addr().expect("addr"), server);
        // A socket elsewhere is taken at once.
        let mut calls = 0;
        apart_from(server, || {
            calls += 1;
            UdpSocket::bind("127.0.0.1:0")
        })
        .expect("a socket");
        assert_eq!(calls, 1);
    }
}
