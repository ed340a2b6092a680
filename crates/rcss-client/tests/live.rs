//! `LiveWorld`'s view of a cycle, built from the messages of a real transcript.

mod common;

use rcss_client::live::read_cycle;
use rcss_client::{parse_str, Cycle, PlayerCycle, ServerMessage, TrainerCycle};

#[test]
fn a_cycle_of_the_dribble_transcript_reads_into_the_world_view() {
    let lines = common::load("dribble_v14");
    // A cycle in the middle of play: the trainer's see_global and both players' fullstate.
    let t = 30;
    let mut cycle = Cycle {
        time: t,
        left: PlayerCycle::default(),
        right: PlayerCycle::default(),
        trainer: TrainerCycle::default(),
    };
    for l in lines.iter().filter(|l| !l.to_server && l.cycle == t) {
        match (
            l.client.as_str(),
            parse_str(&l.msg).expect("server message parses"),
        ) {
            ("trainer", ServerMessage::SeeGlobal(sg)) => cycle.trainer.see_global = Some(*sg),
            ("l1", ServerMessage::Fullstate(fs)) => cycle.left.fullstate = Some(*fs),
            ("r1", ServerMessage::Fullstate(fs)) => cycle.right.fullstate = Some(*fs),
            _ => {}
        }
    }
    let sg = cycle
        .trainer
        .see_global
        .clone()
        .expect("a see_global at cycle 30");
    let teams = ["L".to_string(), "R".to_string()];
    let (ball, players) = read_cycle(&cycle, &teams).expect("complete cycle");
    let b = sg.ball.unwrap();
    assert_eq!(
        (ball.pos.x, ball.pos.y, ball.vel.x, ball.vel.y),
        (b.pos.0, b.pos.1, b.vel.0, b.vel.1)
    );
    for (k, team) in teams.iter().enumerate() {
        let g = sg.player(team, 1).unwrap();
        assert_eq!((players[k].pos.x, players[k].pos.y), g.pos);
        // Body from fullstate (finer than see_global's integer degrees), same direction.
        assert!(
            (players[k].body_deg - g.body_deg).abs() <= 0.5 + 1e-9,
            "{k}"
        );
        assert!(players[k].stamina > 0.0 && players[k].stamina <= 8000.0);
        assert!(players[k].capacity >= 0.0);
    }
    // A cycle without fullstate is an error, not garbage.
    cycle.right.fullstate = None;
    assert!(read_cycle(&cycle, &teams).is_err());
}
