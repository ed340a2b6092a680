//! `LiveWorld`'s view of a cycle (`read_cycle`), built from the messages of the real
//! transcripts: two players of this program (`dribble_v14`), an external adversary seen
//! only through the trainer's `see_global` and the dribbler's `fullstate`
//! (`external_taker_v14`), the cycle after it was killed, and a dribbler that the server
//! numbered 2 after an earlier one left.

mod common;

use rcss_client::live::read_cycle;
use rcss_client::{
    parse_str, ClientError, Cycle, PlayerCycle, PlayerRef, ServerMessage, Side, TrainerCycle,
};

/// The trainer's see_global and the fullstate of `left` (and of `right`, if given) of
/// cycle `t`.
fn cycle_of(name: &str, t: u32, left: &str, right: Option<&str>) -> Cycle {
    let lines = common::load(name);
    let mut cycle = Cycle {
        time: t,
        left: PlayerCycle::default(),
        right: right.map(|_| PlayerCycle::default()),
        trainer: TrainerCycle::default(),
    };
    for l in lines.iter().filter(|l| !l.to_server && l.cycle == t) {
        let msg = parse_str(&l.msg).expect("server message parses");
        match msg {
            ServerMessage::SeeGlobal(sg) if l.client == "trainer" => {
                cycle.trainer.see_global = Some(*sg)
            }
            ServerMessage::Fullstate(fs) if l.client == left => cycle.left.fullstate = Some(*fs),
            ServerMessage::Fullstate(fs) if Some(l.client.as_str()) == right => {
                if let Some(r) = cycle.right.as_mut() {
                    r.fullstate = Some(*fs);
                }
            }
            _ => {}
        }
    }
    cycle
}

fn player(team: &str, unum: u8, side: Side, external: bool) -> PlayerRef {
    PlayerRef {
        team: team.into(),
        unum,
        side,
        external,
    }
}

#[test]
fn a_cycle_of_the_dribble_transcript_reads_into_the_world_view() {
    // A cycle in the middle of play: the trainer's see_global and both players' fullstate.
    let mut cycle = cycle_of("dribble_v14", 30, "l1", Some("r1"));
    let sg = cycle
        .trainer
        .see_global
        .clone()
        .expect("a see_global at cycle 30");
    let players = [
        player("L", 1, Side::Left, false),
        player("R", 1, Side::Right, false),
    ];
    let (ball, views) = read_cycle(&cycle, &players).expect("complete cycle");
    let b = sg.ball.unwrap();
    assert_eq!(
        (ball.pos.x, ball.pos.y, ball.vel.x, ball.vel.y),
        (b.pos.0, b.pos.1, b.vel.0, b.vel.1)
    );
    let fs = cycle.left.fullstate.clone().expect("fullstate");
    for (k, p) in players.iter().enumerate() {
        let g = sg.player(&p.team, 1).unwrap();
        assert_eq!((views[k].pos.x, views[k].pos.y), g.pos);
        // Body from fullstate (finer than see_global's integer degrees), same direction.
        let f = fs.player(p.side, 1).unwrap();
        assert_eq!(views[k].body_deg, f.body_deg);
        assert!((views[k].body_deg - g.body_deg).abs() <= 0.5 + 1e-9, "{k}");
        assert_eq!(
            (views[k].stamina, Some(views[k].capacity)),
            (f.stamina.stamina, f.stamina.capacity)
        );
    }
    // Without the dribbler's fullstate the right player's gives the same view; without any
    // (fullstate off on both sides) the bodies come from see_global (rounded degrees) and
    // each player's stamina from its own sense_body, recovery unknown (-1). (Whether a
    // fullstate must arrive is the session's check, by its requirements.)
    cycle.left.fullstate = None;
    if cycle.right.as_ref().is_some_and(|r| r.fullstate.is_some()) {
        let (_, again) = read_cycle(&cycle, &players).expect("the right player's fullstate");
        assert_eq!(again, views);
    }
    if let Some(r) = cycle.right.as_mut() {
        r.fullstate = None;
    }
    let (_, bare) = read_cycle(&cycle, &players).expect("see_global and sense_body");
    let own = [Some(&cycle.left), cycle.right.as_ref()];
    for (k, p) in players.iter().enumerate() {
        let g = sg.player(&p.team, 1).unwrap();
        assert_eq!((bare[k].pos.x, bare[k].pos.y), g.pos);
        assert_eq!(bare[k].body_deg, g.body_deg);
        assert_eq!(bare[k].recovery, -1.0);
        let sb = own[k].and_then(|c| c.sense_body.as_ref());
        assert_eq!(
            bare[k].stamina,
            sb.map_or(-1.0, |b| b.stamina.stamina),
            "{k}"
        );
    }
}

#[test]
fn an_external_adversary_is_read_from_see_global_and_the_dribblers_fullstate() {
    let players = [
        player("Dribbler", 1, Side::Left, false),
        player("Adversary", 1, Side::Right, true),
    ];
    // Cycle 14: keepaway's taker is running at the ball.
    let cycle = cycle_of("external_taker_v14", 14, "l1", None);
    let (_, views) = read_cycle(&cycle, &players).expect("both players listed");
    let sg = cycle.trainer.see_global.as_ref().expect("see_global");
    let fs = cycle.left.fullstate.as_ref().expect("fullstate");
    let g = sg.player("Adversary", 1).expect("in see_global");
    let f = fs
        .player(Side::Right, 1)
        .expect("(p r 1 0) in l1's fullstate");
    assert_eq!((views[1].pos.x, views[1].pos.y), g.pos);
    assert_eq!((views[1].vel.x, views[1].vel.y), g.vel);
    // Six digits from fullstate; see_global rounds the body to an integer.
    assert_eq!(views[1].body_deg, f.body_deg);
    assert_eq!(g.body_deg, g.body_deg.round());
    assert_eq!(
        (views[1].stamina, views[1].effort, views[1].recovery),
        (f.stamina.stamina, f.stamina.effort, f.stamina.recovery)
    );
    assert_eq!(Some(views[1].capacity), f.stamina.capacity);
    // Cycle 152: killed during 151, still listed (coasting); 153: gone.
    let c152 = cycle_of("external_taker_v14", 152, "l1", None);
    let (_, v) = read_cycle(&c152, &players).expect("still listed at 152");
    assert_eq!(v[1].stamina, 7935.0);
    let c153 = cycle_of("external_taker_v14", 153, "l1", None);
    match read_cycle(&c153, &players) {
        Err(ClientError::AdversaryLeft { time, team, unum }) => {
            assert_eq!((time, team.as_str(), unum), (153, "Adversary", 1));
        }
        other => panic!("{other:?}"),
    }
    let text = read_cycle(&c153, &players).unwrap_err().to_string();
    assert!(
        text.contains("Adversary 1") && text.contains("start it again"),
        "{text}"
    );
}

#[test]
fn a_renumbered_dribbler_is_found_by_its_own_number() {
    // After `(bye)` the server gave the next Dribbler number 2 (`(init l 2 play_on)`).
    let cycle = cycle_of("external_taker_v14", 162, "l1b", None);
    let two = player("Dribbler", 2, Side::Left, false);
    let fs = cycle.left.fullstate.as_ref().expect("l1b's fullstate");
    let me = fs.player(Side::Left, 2).expect("(p l 2 0)");
    assert_eq!(me.pos, (-6.0, -37.0));
    // Looking for number 1 (the first run's) must fail, naming the player.
    let one = player("Dribbler", 1, Side::Left, false);
    let e = read_cycle(&cycle, &[one.clone(), two.clone()]).unwrap_err();
    assert!(
        matches!(
            &e,
            ClientError::PlayerMissing {
                unum: 1,
                source: "see_global",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("Dribbler 1"), "{e}");
    // The same cycle seen through number 2 (used for both slots: the adversary is gone).
    let (_, views) = read_cycle(&cycle, &[two.clone(), two]).expect("number 2 is there");
    assert_eq!((views[0].pos.x, views[0].pos.y), (-6.0, -37.0));
    assert_eq!(views[0].stamina, 8000.0);
}
