//! The fake server's thread: [`SimServer`], the handle that starts and stops it, and its
//! loop (read every socket, hand each datagram to the trainer's or a player's commands,
//! run the synch-mode cycle).
//!
//! The top of the fake server: it uses every other module of it but
//! [`external`](super::external), and none of them uses it.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use soccer_sim::vision::SeePhase;
use soccer_sim::World;

use super::config::{SimServerConfig, StopMode};
use super::render;
use super::report::{EndReason, SimReport};
use super::state::{Server, Source};

/// A running fake server: a thread that owns the two well-known sockets and one socket
/// per connected client. Dropping it stops the thread, as [`finish`](Self::finish) does.
#[derive(Debug)]
pub struct SimServer {
    /// The player port (send player inits here).
    pub player_port: u16,
    /// The trainer (coach) port.
    pub trainer_port: u16,
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<SimReport>>,
}

impl SimServer {
    /// Binds the two ports on 127.0.0.1 and starts the server thread.
    ///
    /// # Errors
    /// A port that cannot be bound (taken, or not allowed), or parameters the simulator
    /// refuses.
    pub fn start(config: SimServerConfig) -> std::io::Result<SimServer> {
        let bind = |port: u16| -> std::io::Result<UdpSocket> {
            let s = UdpSocket::bind(("127.0.0.1", port))?;
            s.set_nonblocking(true)?;
            Ok(s)
        };
        let player_wk = bind(config.player_port)?;
        let trainer_wk = bind(config.trainer_port)?;
        let player_port = player_wk.local_addr()?.port();
        let trainer_port = trainer_wk.local_addr()?.port();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let world = World::new(config.params.clone(), Pcg64Mcg::seed_from_u64(0))
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        let handle = std::thread::Builder::new()
            .name("sim-server".into())
            .spawn(move || {
                let s = Server::new(config, world, player_wk, trainer_wk, flag);
                s.run()
            })?;
        Ok(SimServer {
            player_port,
            trainer_port,
            stop,
            handle: Some(handle),
        })
    }

    /// True while the server thread runs (it ends on its own after its
    /// [`lifetime`](SimServerConfig::lifetime), its
    /// [`idle_limit`](SimServerConfig::idle_limit) or a [`StopMode::Exit`]).
    pub fn is_running(&self) -> bool {
        self.handle.as_ref().is_some_and(|h| !h.is_finished())
    }

    /// Stops the thread and returns its report.
    ///
    /// # Panics
    /// Only if the server thread panicked (a bug of the fake server): its panic goes on
    /// here.
    pub fn finish(mut self) -> SimReport {
        self.stop.store(true, Ordering::SeqCst);
        match self.handle.take().map(JoinHandle::join) {
            Some(Ok(report)) => report,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            None => SimReport::empty(),
        }
    }
}

impl Drop for SimServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

impl Server {
    /// The thread's loop, until it stops; what it saw.
    pub(super) fn run(mut self) -> SimReport {
        let start = Instant::now();
        let mut last_datagram = Instant::now();
        let mut buf = vec![0u8; 16_384];
        loop {
            if self.stop.load(Ordering::SeqCst) {
                // What the clients sent before the stop still counts: a datagram already in a
                // socket is read and applied, so the report sees every command sent before
                // `finish` was called.
                if let Err(end) = self.receive(&mut buf) {
                    return self.finish(end);
                }
                return self.finish(EndReason::Stopped);
            }
            if self.cfg.lifetime.is_some_and(|l| start.elapsed() > l) {
                return self.finish(EndReason::Lifetime);
            }
            if self
                .cfg
                .idle_limit
                .is_some_and(|l| last_datagram.elapsed() > l)
            {
                return self.finish(EndReason::Idle);
            }
            let mut progress = false;
            // 1. Start a cycle when someone takes part.
            let has_players = self.players.iter().any(|p| !p.gone);
            if !self.in_think && !self.silent && (self.eye || has_players) {
                if self.cfg.stop_at_cycle.is_some_and(|c| self.time >= c) {
                    if self.cfg.stop_mode == StopMode::Exit {
                        return self.finish(EndReason::Exited);
                    }
                    self.silent = true;
                } else {
                    self.send_cycle();
                    progress = true;
                }
            }
            // 2. Everything that arrived; a closed client port disconnects that client.
            match self.receive(&mut buf) {
                Ok(true) => {
                    progress = true;
                    last_datagram = Instant::now();
                }
                Ok(false) => {}
                Err(end) => return self.finish(end),
            }
            // 3. Step when every (done) is in, or after the step timeout.
            if self.in_think && !self.silent {
                let all = !self.trainer_awaiting && !self.players.iter().any(|p| p.awaiting);
                if all || self.think_since.elapsed() > self.cfg.step_timeout {
                    if !all {
                        self.report.stalls += 1;
                    }
                    self.step();
                    progress = true;
                }
            }
            if !progress {
                std::thread::sleep(Duration::from_micros(50));
            }
        }
    }

    /// Reads every datagram waiting on the server's sockets and handles it (nothing while
    /// silent); a closed client port disconnects that client. Whether anything arrived, or
    /// why the server must end.
    fn receive(&mut self, buf: &mut [u8]) -> Result<bool, EndReason> {
        let mut got: Vec<(Source, SocketAddr, String)> = Vec::new();
        let mut refused: Vec<Source> = Vec::new();
        {
            let mut sockets: Vec<(Source, &UdpSocket)> = vec![
                (Source::PlayerWk, &self.player_wk),
                (Source::TrainerWk, &self.trainer_wk),
            ];
            if let Some(t) = &self.trainer {
                sockets.push((Source::Trainer, &t.sock));
            }
            for (k, p) in self.players.iter().enumerate() {
                if let (Some(c), false) = (&p.conn, p.gone) {
                    sockets.push((Source::Player(k), &c.sock));
                }
            }
            for (src, sock) in sockets {
                for _ in 0..256 {
                    match sock.recv_from(buf) {
                        Ok((n, from)) => {
                            let text = String::from_utf8_lossy(&buf[..n]).into_owned();
                            got.push((src, from, text));
                        }
                        Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
                        Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {
                            refused.push(src);
                            break;
                        }
                        Err(_) => return Err(EndReason::SocketError),
                    }
                }
            }
        }
        for src in refused {
            self.disconnect(src);
        }
        let arrived = !got.is_empty();
        for (src, from, text) in got {
            if self.silent {
                continue;
            }
            match src {
                Source::PlayerWk => self.player_init(from, &text),
                Source::TrainerWk => self.trainer_init(from, &text),
                Source::Trainer => self.trainer_command(&text),
                Source::Player(k) => self.player_command(k, &text),
            }
        }
        Ok(arrived)
    }

    fn step(&mut self) {
        // The see messages due after every (done), before the step.
        for k in 0..self.players.len() {
            let sees = render::sees(
                &self.world,
                &mut self.players[k],
                &self.teams,
                self.time,
                SeePhase::AfterDone,
                &mut self.vision_rng,
            );
            for see in sees {
                self.send_to_player(k, &see);
            }
        }
        self.in_think = false;
        self.trainer_awaiting = false;
        for p in &mut self.players {
            p.awaiting = false;
        }
        if self.play_on {
            self.world.step();
            self.time += 1;
        }
    }

    /// The sensory burst of the current cycle, then `(think)`.
    fn send_cycle(&mut self) {
        // The real server shuffles its players each cycle; alternate the order here.
        let mut order: Vec<usize> = (0..self.players.len())
            .filter(|&k| !self.players[k].gone && self.players[k].conn.is_some())
            .collect();
        if self.time % 2 == 1 {
            order.reverse();
        }
        for &k in &order {
            let sb = render::sense_body(&self.world, self.time, &self.players[k]);
            self.send_to_player(k, &sb);
            if self.cfg.fullstate_on(self.players[k].side) {
                let fs = render::fullstate(
                    &self.world,
                    self.time,
                    self.mode_name(),
                    &self.players[k],
                    self.listed(),
                );
                self.send_to_player(k, &fs);
            }
            let sees = render::sees(
                &self.world,
                &mut self.players[k],
                &self.teams,
                self.time,
                SeePhase::BeforeThink,
                &mut self.vision_rng,
            );
            for see in sees {
                self.send_to_player(k, &see);
            }
        }
        if self.eye {
            let body = render::see_global_body(&self.world, self.listed());
            let sg = format!("(see_global {} {})", self.time, body);
            self.trainer_reply(&sg);
        }
        for k in 0..self.players.len() {
            if !self.players[k].gone && self.players[k].conn.is_some() {
                self.send_to_player(k, "(think)");
                self.players[k].awaiting = !self.players[k].gone;
            }
        }
        if self.eye {
            self.trainer_reply("(think)");
            self.trainer_awaiting = self.trainer.is_some();
        }
        self.in_think = true;
        self.think_since = Instant::now();
        self.report.cycles += 1;
    }
}

#[cfg(test)]
mod tests {
    use std::net::UdpSocket;
    use std::time::Duration;

    use soccer_sim::ServerParams;

    use super::*;

    /// Sends `text` from a new client socket to the player port; the first reply.
    fn init(port: u16, text: &str) -> String {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        sock.send_to(text.as_bytes(), ("127.0.0.1", port)).unwrap();
        let mut buf = [0u8; 8192];
        let (n, _) = sock.recv_from(&mut buf).unwrap();
        String::from_utf8_lossy(&buf[..n])
            .trim_end_matches('\0')
            .to_owned()
    }

    #[test]
    fn an_init_is_the_first_list_of_its_datagram_up_to_its_nul() {
        let server = SimServer::start(SimServerConfig::new(ServerParams::noiseless())).unwrap();
        let port = server.player_port;
        // The datagram ends at its NUL; its first list is the command.
        assert_eq!(
            init(port, "(init Dribbler (version 14))\0(bye)"),
            "(init l 1 before_kick_off)"
        );
        assert_eq!(
            init(port, " (init Adversary (version 14))(init Other)"),
            "(init r 1 before_kick_off)"
        );
        // A team name is a bare atom (the crate's encoder allows `[A-Za-z0-9_-]` only).
        assert_eq!(
            init(port, "(init \"Dribbler\" (version 14))\0"),
            "(error illegal_command_form)"
        );
        assert_eq!(
            init(port, "(init Dribbler\0 (version 14))"),
            "(error illegal_command_form)"
        );
        assert_eq!(
            init(port, "(init Dribbler (version 9))"),
            "(error no_more_player_or_goalie_or_illegal_client_version)"
        );
        assert_eq!(
            init(port, "(init Dribbler (version 14)"),
            "(error illegal_command_form)"
        );
        assert_eq!(init(port, "init Dribbler"), "(error illegal_command_form)");
        assert_eq!(init(port, "(dash 10)"), "(error unknown_command)");
        let report = server.finish();
        assert_eq!(report.numbers_of("Dribbler"), [1]);
        assert_eq!(report.numbers_of("Adversary"), [1]);
        assert_eq!(report.refused_inits.len(), 6, "{:?}", report.refused_inits);
    }
}
