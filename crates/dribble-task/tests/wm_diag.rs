use dribble_task::{test_configs_v1, DribbleAction, DribbleConfig, DribbleEnv, ObservationMode};
use soccer_sim::SoccerWorld;
#[test]
fn diag() {
    let cfg = DribbleConfig { observation: ObservationMode::ServerVision, ..Default::default() };
    let mut env = DribbleEnv::new(cfg, 0).unwrap();
    let mut stats = [[0.0f64; 4]; 2]; let mut maxs=[[0.0f64;4];2]; let mut n = 0.0;
    let mut lost=[0u32;2]; let mut settle=0;
    for c in &test_configs_v1()[..200] {
        env.reset_to(c);
        settle+=env.settle_cycles();
        loop {
            let s = env.step(DribbleAction::HoldBall);
            let w = env.world(); let ball = SoccerWorld::ball(w);
            let (d, a) = env.player_ids();
            for (k, (me, op)) in [(d, a), (a, d)].into_iter().enumerate() {
                let m = env.world_model(k == 0).unwrap();
                let p = SoccerWorld::player(w, me).unwrap(); let o = SoccerWorld::player(w, op).unwrap();
                let e = [(m.me().pos - p.pos).r(), (m.me().body_deg - p.body_deg + 540.0).rem_euclid(360.0) - 180.0, (m.ball().pos - ball.pos).r(), (m.opponent().pos - o.pos).r()];
                if m.ball().is_lost() { lost[k]+=1; if k==1 && n < 400.0 { if let Some(ss) = w.sensations(me) { for v in &ss.sees { println!("  see {} {:?}", v.time, v.objects.iter().filter(|o| !matches!(o.name, soccer_sim::vision::ObjectName::Landmark(_) | soccer_sim::vision::ObjectName::Line(_))).collect::<Vec<_>>()); } } println!("ep cycle {} lost, loc {:?} me {:?} true {:?} body {:.0}/{:.0} conf {:.2} last {:?} t {}", s.info.episode_cycles, m.me().localised, m.me().pos, p.pos, m.me().body_deg, p.body_deg, m.ball().confidence, m.ball().last_seen, m.time()); } }
                for i in 0..4 { stats[k][i] += e[i].abs(); maxs[k][i]=maxs[k][i].max(e[i].abs()); }
            }
            n += 1.0;
            if s.terminated || s.truncated { break; }
        }
    }
    for k in 0..2 { println!("agent {k}: mean |err| self {:.3} m, body {:.2} deg, ball {:.3} m, opp {:.3} m; max {:?}; lost {}", stats[k][0]/n, stats[k][1]/n, stats[k][2]/n, stats[k][3]/n, maxs[k], lost[k]); }
    println!("decision cycles {n}, settle {settle}");
}
