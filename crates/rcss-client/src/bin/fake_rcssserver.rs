//! `fake_rcssserver`: the fake rcssserver of `rcss_client::fake` on given loopback ports,
//! to try the live path (`dribble --backend rcss`) without rcssserver; and, with
//! `external`, the fake external adversary client (against it or a real rcssserver).
//!
//! ```text
//! fake_rcssserver [--port 6000] [--coach-port PORT+1] [--noise on|off] [--list-ghosts]
//!                 [--step-timeout-ms 1250] [--quiet]
//! fake_rcssserver external [--host 127.0.0.1] [--port 6000] [--team Adversary]
//!                 [--policy chase|still]
//! ```
//!
//! Both run until they are stopped (Ctrl-C). The server prints a line per client that
//! connects or leaves and per refused init (unless `--quiet`).

use std::net::ToSocketAddrs;
use std::process::ExitCode;
use std::time::Duration;

use rcss_client::fake::{ExternalPlayer, ExternalPolicy, SimServer, SimServerConfig};
use soccer_sim::ServerParams;

const USAGE: &str = "usage:
  fake_rcssserver [--port 6000] [--coach-port PORT+1] [--noise on|off] [--list-ghosts]
                  [--step-timeout-ms 1250] [--quiet]
      a fake rcssserver 14.0.3 (synch mode, coach and fullstate on) backed by the embedded
      simulator, on 127.0.0.1; --noise off runs noiseless physics, --list-ghosts keeps the
      players that left listed in see_global and fullstate
  fake_rcssserver external [--host 127.0.0.1] [--port 6000] [--team Adversary]
                  [--policy chase|still]
      a scripted right-side client: start it once the dribbler is connected";

/// A bad command line: the message, shown above the usage.
struct Usage(String);

fn value<'a>(args: &mut impl Iterator<Item = &'a String>, flag: &str) -> Result<&'a str, Usage> {
    args.next()
        .map(String::as_str)
        .ok_or_else(|| Usage(format!("{flag} needs a value")))
}

fn number<T: std::str::FromStr>(text: &str, flag: &str) -> Result<T, Usage> {
    text.parse()
        .map_err(|_| Usage(format!("{flag} {text}: not a valid number")))
}

fn server(args: &[String]) -> Result<ExitCode, Usage> {
    let mut port: u16 = 6000;
    let mut coach_port: Option<u16> = None;
    let mut params = ServerParams::default();
    let mut config = SimServerConfig::new(ServerParams::default());
    config.log_events = true;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--port" => port = number(value(&mut it, a)?, a)?,
            "--coach-port" => coach_port = Some(number(value(&mut it, a)?, a)?),
            "--noise" => {
                params = match value(&mut it, a)? {
                    "on" => ServerParams::default(),
                    "off" => ServerParams::noiseless(),
                    other => return Err(Usage(format!("--noise {other}: give on or off"))),
                }
            }
            "--list-ghosts" => config.list_ghosts = true,
            "--step-timeout-ms" => {
                config.step_timeout = Duration::from_millis(number(value(&mut it, a)?, a)?);
            }
            "--quiet" => config.log_events = false,
            other => return Err(Usage(format!("unknown argument {other}"))),
        }
    }
    let Some(coach_port) = coach_port.or_else(|| port.checked_add(1)) else {
        return Err(Usage(format!("--port {port}: give --coach-port too")));
    };
    let noise = if params.player_rand > 0.0 {
        "noise on"
    } else {
        "noise off"
    };
    config.params = params;
    config.player_port = port;
    config.trainer_port = coach_port;
    config.lifetime = None;
    config.idle_limit = None;
    let server = match SimServer::start(config) {
        Ok(s) => s,
        Err(e) => {
            eprintln!(
                "fake_rcssserver: error: cannot listen on 127.0.0.1 ports {port} and {coach_port}: {e}"
            );
            return Ok(ExitCode::FAILURE);
        }
    };
    eprintln!(
        "fake_rcssserver: listening on 127.0.0.1: players on port {}, the trainer on port {} \
         (rcssserver 14.0.3 defaults, {noise}; synch mode, coach, fullstate on); Ctrl-C stops it",
        server.player_port, server.trainer_port
    );
    while server.is_running() {
        std::thread::sleep(Duration::from_millis(200));
    }
    let report = server.finish();
    eprintln!("fake_rcssserver: stopped ({:?})", report.end);
    Ok(ExitCode::FAILURE)
}

fn external(args: &[String]) -> Result<ExitCode, Usage> {
    let (mut host, mut port, mut team) = ("127.0.0.1", 6000u16, "Adversary");
    let mut policy = ExternalPolicy::Chase;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--host" => host = value(&mut it, a)?,
            "--port" => port = number(value(&mut it, a)?, a)?,
            "--team" => team = value(&mut it, a)?,
            "--policy" => {
                policy = match value(&mut it, a)? {
                    "chase" => ExternalPolicy::Chase,
                    "still" => ExternalPolicy::Still,
                    other => return Err(Usage(format!("--policy {other}: give chase or still"))),
                }
            }
            other => return Err(Usage(format!("unknown argument {other}"))),
        }
    }
    let Some(addr) = (host, port)
        .to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
    else {
        eprintln!("fake_rcssserver: error: cannot resolve the host {host}");
        return Ok(ExitCode::FAILURE);
    };
    let player = match ExternalPlayer::start_at(addr, team, policy) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("fake_rcssserver: error: cannot start the player: {e}");
            return Ok(ExitCode::FAILURE);
        }
    };
    eprintln!("fake_rcssserver: the external adversary (team {team}, {policy:?}) connects to {addr}; Ctrl-C stops it");
    while player.is_running() {
        std::thread::sleep(Duration::from_millis(200));
    }
    let r = player.kill();
    eprintln!(
        "fake_rcssserver: the external adversary stopped ({}): {} cycles, {} commands, number {}",
        r.end, r.cycles, r.commands, r.unum
    );
    Ok(if r.cycles > 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("-h" | "--help") => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Some("external") => external(&args[1..]),
        _ => server(&args),
    };
    match result {
        Ok(code) => code,
        Err(Usage(msg)) => {
            eprintln!("fake_rcssserver: {msg}\n{USAGE}");
            ExitCode::from(2)
        }
    }
}
