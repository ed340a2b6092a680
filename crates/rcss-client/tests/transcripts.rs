//! Every server datagram of the five transcripts parses (no sockets), with checks of
//! what the parser returns, and the parameter mapping on the real `server_param`s.

mod common;

use common::{head, load, TRANSCRIPTS};
use rcss_client::message::{parse, ServerMessage};
use rcss_client::params::{
    check_server_mode, compare_server_params, map_player_type, player_type_differences,
    Requirements,
};
use soccer_sim::{ServerParams, Side};

#[test]
fn every_server_message_parses() {
    let mut total = 0;
    for name in TRANSCRIPTS {
        for l in load(name).iter().filter(|l| !l.to_server) {
            let mut bytes = l.msg.clone().into_bytes();
            bytes.push(0); // as on the wire
            let msg =
                parse(&bytes).unwrap_or_else(|e| panic!("{name} seq {}: {e}\n{}", l.seq, l.msg));
            assert_eq!(msg.kind(), head(&l.msg), "{name} seq {}", l.seq);
            if let Some(t) = msg.time() {
                assert_eq!(t, l.cycle, "{name} seq {}: time stamp", l.seq);
            }
            match &msg {
                ServerMessage::Fullstate(fs) => {
                    assert!(!fs.players.is_empty());
                    let v14 = name.ends_with("v14");
                    for p in &fs.players {
                        assert_eq!(p.stamina.capacity.is_some(), v14, "{name} seq {}", l.seq);
                    }
                }
                ServerMessage::SenseBody(sb) => {
                    assert_eq!(sb.stamina.capacity.is_some(), name.ends_with("v14"));
                }
                ServerMessage::See(see) => assert!(!see.objects.is_empty()),
                _ => {}
            }
            total += 1;
        }
    }
    // index.json → from_server_nul_terminators: 2,708 server datagrams in the first five,
    // 1,229 in external_taker_v14.
    assert_eq!(total, 164 + 1522 + 386 + 164 + 472 + 1229);
}

/// fullstate (l1, r1, l1b) and see_global (trainer) of the same cycle carry the same exact
/// ball and player positions: a cross-check of three parsers on real data, including the
/// external player of `external_taker_v14` (team `Adversary`, side `r`).
#[test]
fn fullstate_and_see_global_agree() {
    for name in ["dribble_v14", "dribble_v9", "external_taker_v14"] {
        let lines = load(name);
        let mut compared = 0;
        let mut last_fs = std::collections::HashMap::new();
        for l in lines.iter().filter(|l| !l.to_server) {
            match parse(l.msg.as_bytes()).expect("parses") {
                ServerMessage::Fullstate(fs) => {
                    last_fs.insert((l.client.clone(), fs.time), fs);
                }
                ServerMessage::SeeGlobal(sg) => {
                    for client in ["l1", "r1", "l1b"] {
                        let Some(fs) = last_fs.get(&(client.to_owned(), sg.time)) else {
                            continue;
                        };
                        assert_eq!(Some(fs.ball), sg.ball, "{name} cycle {}", sg.time);
                        for p in &sg.players {
                            let side = if p.team == "L" || p.team == "Dribbler" {
                                Side::Left
                            } else {
                                Side::Right
                            };
                            let f = fs.player(side, p.unum).expect("same players");
                            assert_eq!((f.pos, f.vel), (p.pos, p.vel));
                            // see_global rounds the angles to integers.
                            let d = (f.body_deg - p.body_deg + 540.0).rem_euclid(360.0) - 180.0;
                            assert!(
                                d.abs() <= 0.5 + 1e-9,
                                "{name} body {} vs {}",
                                f.body_deg,
                                p.body_deg
                            );
                            assert_eq!(f.flags.kicked, p.flags.kicked);
                        }
                        compared += 1;
                    }
                }
                _ => {}
            }
        }
        assert!(compared > 50, "{name}: {compared}");
    }
}

fn server_param(name: &str) -> rcss_client::ParamList {
    load(name)
        .iter()
        .find_map(|l| match parse(l.msg.as_bytes()) {
            Ok(ServerMessage::ServerParam(p)) => Some(p),
            _ => None,
        })
        .expect("a server_param")
}

#[test]
fn server_params_map_onto_soccer_sim() {
    let v14 = server_param("connect_v14");
    assert_eq!(v14.len(), 187);
    check_server_mode(&v14, &Requirements::default()).expect("synch, coach, fullstate");
    let r = compare_server_params(&v14, &ServerParams::default()).expect("maps");
    assert!(r.missing.is_empty(), "{:?}", r.missing);
    // The recordings ran with wind_none=true; everything else is the 14.0.3 default.
    let names: Vec<_> = r.differences.iter().map(|d| d.name).collect();
    assert_eq!(names, ["wind_none"]);
    let quiet = compare_server_params(&v14, &ServerParams::noiseless()).expect("maps");
    let names: Vec<_> = quiet.differences.iter().map(|d| d.name).collect();
    assert_eq!(
        names,
        ["ball_rand", "player_rand", "kick_rand", "wind_none"]
    );

    let v9 = server_param("connect_v9");
    assert_eq!(v9.len(), 167);
    let r9 = compare_server_params(&v9, &ServerParams::default()).expect("maps");
    let mut missing = r9.missing.clone();
    missing.sort_unstable();
    assert_eq!(
        missing,
        [
            "back_dash_rate",
            "dash_angle_step",
            "extra_stamina",
            "max_dash_angle",
            "max_dash_power",
            "min_dash_angle",
            "min_dash_power",
            "side_dash_rate",
            "stamina_capacity"
        ]
    );
    assert_eq!(
        r9.params, r.params,
        "missing v9 values come from the expected set"
    );
}

#[test]
fn player_types_map_onto_soccer_sim() {
    for name in ["connect_v14", "connect_v9"] {
        let types: Vec<_> = load(name)
            .iter()
            .filter(|l| l.client == "trainer")
            .filter_map(|l| match parse(l.msg.as_bytes()) {
                Ok(ServerMessage::PlayerType(t)) => Some(t),
                _ => None,
            })
            .collect();
        assert_eq!(types.len(), 18);
        let server = ServerParams::default();
        let (t0, missing) = map_player_type(&types[0], &server).expect("maps");
        assert!(player_type_differences(&server.default_player_type(), &t0).is_empty());
        assert_eq!(missing.is_empty(), name.ends_with("v14"), "{missing:?}");
        let (t1, _) = map_player_type(&types[1], &server).expect("maps");
        assert_eq!(t1.id, 1);
        assert!(
            !player_type_differences(&t0, &t1).is_empty(),
            "type 1 is heterogeneous"
        );
    }
}

/// The mapping covers every field of soccer-sim's ServerParams (guards against a field
/// added there and silently never filled from the server).
#[test]
fn mapping_covers_every_server_params_field() {
    let v = serde_json::to_value(ServerParams::default()).expect("serialises");
    let mut fields: Vec<&str> = v
        .as_object()
        .expect("a struct")
        .keys()
        .map(String::as_str)
        .collect();
    let mut mapped = rcss_client::params::SERVER_PARAM_NAMES.to_vec();
    fields.sort_unstable();
    mapped.sort_unstable();
    assert_eq!(fields, mapped);
}
