//! The live path with fullstate off, offline: the dribbling task with
//! `observation = "server_vision"` through `LiveWorld` on the fake rcssserver (which then
//! sends `see` and `sense_body` built with `soccer_sim::vision`, and no `fullstate`),
//! compared with the same task on the embedded simulator.

#[path = "common/task.rs"]
mod task;

use dribble_task::{
    generate_start_configs, DribbleAction, DribbleEnv, ObservationMode, Outcome, StartConfig,
};
use rcss_client::fake::{SimServer, SimServerConfig};
use rcss_client::{LiveWorld, Requirements, SessionConfig};
use soccer_sim::{PlayerId, SoccerWorld, WorldError};
use task::{dribble_config, placement};

/// Episodes run on each path.
const EPISODES: usize = 200;

fn episode<W: SoccerWorld>(
    env: &mut DribbleEnv<W>,
    start: &StartConfig,
) -> Result<(Outcome, u32), WorldError> {
    env.try_reset_to(start)?;
    for k in 0..10_000usize {
        let step = env.try_step(DribbleAction::ALL[(k + 3) % DribbleAction::COUNT])?;
        if step.terminated || step.truncated {
            let s = step.info.summary.expect("a summary at the end");
            return Ok((s.outcome, s.cycles));
        }
    }
    Err(WorldError::Backend("the episode did not end".into()))
}

#[test]
fn server_vision_episodes_on_the_live_path_with_fullstate_off_match_the_embedded_ones() {
    let mut config = dribble_config(false);
    config.observation = ObservationMode::ServerVision;
    let sp = config.effective_server();
    let server = SimServer::start(SimServerConfig {
        param_overrides: vec![
            ("fullstate_l".into(), "0".into()),
            ("fullstate_r".into(), "0".into()),
        ],
        ..SimServerConfig::new(sp.clone())
    })
    .expect("the fake server binds 127.0.0.1");
    let session = SessionConfig {
        trainer_port: server.trainer_port,
        requirements: Requirements {
            fullstate_l: false,
            fullstate_r: false,
            ..Requirements::default()
        },
        ..SessionConfig::new("127.0.0.1", server.player_port)
    };
    let live = LiveWorld::connect(&session, &sp).expect("connect with fullstate off");
    let mut live_env =
        DribbleEnv::with_world(config.clone(), live, PlayerId(0), PlayerId(1), 0).expect("env");
    let mut sim_env = DribbleEnv::new(config.clone(), 0).expect("env");
    let starts = generate_start_configs(20_110_831, EPISODES, &placement(&config));
    let (mut same, mut live_wins, mut sim_wins) = (0usize, 0usize, 0usize);
    let mut live_sees = 0usize;
    // The yardstick: the embedded simulator against itself with other vision draws (the
    // physics is noiseless, so another noise seed changes the see timing and drops only).
    let mut sim_again = DribbleEnv::new(config.clone(), 0).expect("env");
    let mut same_embedded = 0usize;
    for s in &starts {
        let a = episode(&mut live_env, s).expect("the live episode runs to its end");
        let b = episode(&mut sim_env, s).expect("the embedded episode runs");
        let reseeded = StartConfig {
            noise_seed: s.noise_seed ^ 0xA5A5,
            ..*s
        };
        let c = episode(&mut sim_again, &reseeded).expect("the embedded episode runs");
        same_embedded += usize::from(b.0 == c.0);
        same += usize::from(a.0 == b.0);
        live_wins += usize::from(a.0 == Outcome::Win);
        sim_wins += usize::from(b.0 == Outcome::Win);
        // The live world models read parsed see messages, and were localised by them.
        for dribbler in [true, false] {
            let m = live_env.world_model(dribbler).expect("both agents sense");
            assert!(m.has_seen(), "start {}", s.index);
        }
        live_sees += live_env
            .world()
            .sensations(PlayerId(0))
            .map_or(0, |x| x.sees.len());
    }
    eprintln!(
        "server_vision, fullstate off: {same}/{EPISODES} episodes end with the same outcome on \
         the live path and the embedded simulator ({same_embedded}/{EPISODES} between two \
         embedded runs with other vision draws); wins {live_wins} live, {sim_wins} embedded"
    );
    assert!(
        live_sees > 0,
        "the dribbler's sensations carry see messages"
    );
    // The two paths see through independent vision streams and visual clocks (the fake
    // server's run on from its start, the embedded ones restart from each start's noise
    // seed), so their episodes part where a see comes a cycle earlier or later, or a far
    // field is dropped in one and not the other: agreement in distribution, not episode
    // for episode: the live path must agree with the embedded one about as well as the
    // embedded one agrees with itself under other draws, and win as often.
    assert!(
        same + EPISODES / 10 >= same_embedded,
        "{same} vs {same_embedded} of {EPISODES}"
    );
    assert!(
        live_wins.abs_diff(sim_wins) * 100 <= EPISODES * 5,
        "wins {live_wins} live, {sim_wins} embedded"
    );
    let report = server.finish();
    drop(live_env);
    report.assert_clean();
}
