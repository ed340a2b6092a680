//! Reads a few server messages as the real rcssserver 14.0.3 prints them, maps its
//! `server_param` onto soccer-sim's parameters, and encodes the replies a dribbler would
//! send. No server needed:
//!
//!     cargo run -p rcss-client --example parse_and_encode
//!
//! With a live server (synch mode, coach, fullstate on), `--live HOST PORT` runs ten
//! cycles of a Session: two players that stand still and a trainer that watches.

use std::error::Error;

use rcss_client::message::ServerMessage;
use rcss_client::{compare_server_params, parse, PlayerCommand, Session, SessionConfig, Side};
use soccer_sim::ServerParams;

fn offline() -> Result<(), Box<dyn Error>> {
    let server_param = b"(server_param (ball_decay 0.94)(ball_rand 0.05)(synch_mode 1)(coach 1)\
        (fullstate_l 1)(fullstate_r 1)(wind_none 1))\0";
    let ServerMessage::ServerParam(list) = parse(server_param)? else {
        return Err("not a server_param".into());
    };
    let report = compare_server_params(&list, &ServerParams::default())?;
    println!(
        "server_param: {} values, {} not printed",
        list.len(),
        report.missing.len()
    );
    for d in &report.differences {
        println!("  differs from the 14.0.3 defaults: {d}");
    }

    let fullstate = b"(fullstate 3 (pmode play_on) (vmode high normal) (count 1 0 0 0 0 0 0 0) \
        (arm (movable 0) (expires 0) (target 0 0) (count 0)) (score 0 0) \
        ((b) -6.48786 -0.0102286 0.951408 -0.00961485) \
        ((p l 1 0) -8 0 0 0 0 0 (stamina 8000 1 1 130600) k) \
        ((p r 1 0) 3.44 4.04 0 0 -151.493 0 (stamina 8000 1 1 130600)))\0";
    let ServerMessage::Fullstate(fs) = parse(fullstate)? else {
        return Err("not a fullstate".into());
    };
    let me = fs.player(Side::Left, 1).ok_or("no l1")?;
    let (dx, dy) = (fs.ball.pos.0 - me.pos.0, fs.ball.pos.1 - me.pos.1);
    println!(
        "cycle {}: ball {:.2} m away at {:.1} degrees",
        fs.time,
        dx.hypot(dy),
        dy.atan2(dx).to_degrees()
    );
    let cmd = if dx.hypot(dy) <= 1.085 {
        PlayerCommand::Kick {
            power: 40.0,
            direction: -me.body_deg,
        }
    } else {
        PlayerCommand::Dash {
            power: 80.0,
            direction: None,
        }
    };
    println!("reply: {}", cmd.encode()?);

    match parse(b"(dash 50") {
        Ok(m) => println!("parsed {m:?}"),
        Err(e) => println!("a broken datagram gives a typed error: {e}"),
    }
    Ok(())
}

fn live(host: &str, port: u16) -> Result<(), Box<dyn Error>> {
    let mut s = Session::connect(&SessionConfig::new(host, port))?;
    // A server that served earlier runs numbers the players 2, 3, …
    println!("connected: {} and {}", s.left_player(), s.right_player());
    s.kick_off()?;
    for _ in 0..10 {
        let c = s.wait_cycle()?;
        println!(
            "cycle {}: ball {:?}",
            c.time,
            c.trainer.require_see_global()?.ball
        );
        s.done()?;
    }
    s.close()?; // (bye) for both players, the trainer's last (done)
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.as_slice() {
        [flag, host, port] if flag == "--live" => match port.parse() {
            Ok(port) => live(host, port),
            Err(e) => Err(format!("bad port `{port}`: {e}").into()),
        },
        _ => offline(),
    };
    if let Err(e) = result {
        // A ClientError's text names the cause and the fix.
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
