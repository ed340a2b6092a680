//! Behaviour of the environment: the rules of spec §2–§3 seen through the public API.

use dribble_task::{
    config::TimeoutMode, test_configs_v1, DribbleAction, DribbleConfig, DribbleEnv, Outcome,
    StartConfig, Step,
};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use soccer_sim::Vec2;

const K: f64 = 1.085;

fn random_action(rng: &mut Pcg64Mcg) -> DribbleAction {
    DribbleAction::ALL[rng.random_range(0..DribbleAction::COUNT)]
}

/// Plays one episode; returns its steps.
fn play(env: &mut DribbleEnv, rng: &mut Pcg64Mcg) -> Vec<Step> {
    let mut steps = Vec::new();
    loop {
        let s = env.step(random_action(rng));
        let end = s.terminated || s.truncated;
        steps.push(s);
        if end {
            return steps;
        }
    }
}

fn far_start() -> StartConfig {
    StartConfig {
        index: 0,
        adv_x: 9.5,
        adv_y: 9.5,
        adv_body_deg: 90.0,
        drib_x: -8.0,
        drib_y: 0.0,
        noise_seed: 11,
    }
}

#[test]
fn equal_seeds_give_identical_step_sequences() {
    let run = |seed: u64| {
        let mut env = DribbleEnv::new(DribbleConfig::default(), seed).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let mut all = Vec::new();
        for _ in 0..30 {
            let (obs, info) = env.reset(None);
            all.push(format!("{obs:?} {info:?}"));
            for s in play(&mut env, &mut rng) {
                all.push(format!("{s:?}"));
            }
        }
        all
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
}

#[test]
fn reset_with_a_seed_restarts_the_run() {
    let mut env = DribbleEnv::new(DribbleConfig::default(), 1).unwrap();
    let first = env.reset(Some(42));
    let mut rng = Pcg64Mcg::seed_from_u64(0);
    play(&mut env, &mut rng);
    env.reset(None);
    let again = env.reset(Some(42));
    assert_eq!(first, again);
    assert_eq!(again.1.episode, 0);
    let mut other = DribbleEnv::new(DribbleConfig::default(), 99).unwrap();
    assert_eq!(other.reset(Some(42)), first);
}

#[test]
fn reset_to_a_test_configuration_is_reproducible() {
    let configs = test_configs_v1();
    let mut a = DribbleEnv::new(DribbleConfig::default(), 1).unwrap();
    let mut b = DribbleEnv::new(DribbleConfig::default(), 2).unwrap();
    for c in &configs[..20] {
        let (oa, _) = a.reset_to(c);
        let (ob, _) = b.reset_to(c);
        assert_eq!(oa, ob);
        let p = a.world().players()[a.player_ids().1 .0].pos();
        assert_eq!(p, Vec2::new(c.adv_x, c.adv_y));
        let (mut ra, mut rb) = (
            Pcg64Mcg::seed_from_u64(c.noise_seed),
            Pcg64Mcg::seed_from_u64(c.noise_seed),
        );
        assert_eq!(play(&mut a, &mut ra), play(&mut b, &mut rb));
    }
    assert!(a.reset_to_index(&configs, 10_000).is_none());
    assert!(a.reset_to_index(&configs, 9_999).is_some());
}

#[test]
fn stamina_is_restored_exactly_before_episodes_0_5_10() {
    // Without regeneration (C27) spent stamina only comes back at the restores.
    let cfg = DribbleConfig {
        stamina_regeneration: false,
        ..Default::default()
    };
    let mut env = DribbleEnv::new(cfg, 3).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    for i in 0..16u64 {
        env.reset(None);
        let steps = play(&mut env, &mut rng);
        let sum = steps.last().unwrap().info.summary.unwrap();
        assert_eq!(sum.episode, i);
        if i % 5 == 0 {
            assert_eq!(sum.dribbler_start_stamina, 8000.0, "episode {i}");
            assert_eq!(sum.adversary_start_stamina, 8000.0, "episode {i}");
        } else {
            assert!(
                sum.adversary_start_stamina < 8000.0,
                "episode {i} was restored"
            );
        }
    }
    // With the default regeneration, the restores still happen on schedule.
    let mut env = DribbleEnv::new(DribbleConfig::default(), 3).unwrap();
    let mut restored_early = 0;
    for i in 0..11u64 {
        env.reset(None);
        let s = play(&mut env, &mut rng)
            .pop()
            .unwrap()
            .info
            .summary
            .unwrap();
        if i % 5 == 0 {
            assert_eq!(s.adversary_start_stamina, 8000.0);
        } else if s.adversary_start_stamina < 8000.0 {
            restored_early += 1;
        }
    }
    assert!(
        restored_early > 0,
        "stamina must carry over between restores"
    );
    // Period 1 (C5 / C11 alternative): every episode starts fresh.
    let cfg = DribbleConfig {
        stamina_restore_period: 1,
        stamina_regeneration: false,
        ..Default::default()
    };
    let mut env = DribbleEnv::new(cfg, 3).unwrap();
    for _ in 0..4 {
        env.reset(None);
        let s = play(&mut env, &mut rng)
            .pop()
            .unwrap()
            .info
            .summary
            .unwrap();
        assert_eq!(s.adversary_start_stamina, 8000.0);
    }
}

#[test]
fn decisions_only_when_the_dribbler_has_the_ball_and_dribbles_release_then_regain() {
    let cfg = DribbleConfig {
        record: true,
        ..Default::default()
    };
    let mut env = DribbleEnv::new(cfg, 8).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(8);
    let mut dribbles_checked = 0;
    let mut holds_checked = 0;
    for _ in 0..60 {
        env.reset(None);
        let mut actions = Vec::new();
        let mut steps = Vec::new();
        loop {
            let a = random_action(&mut rng);
            let s = env.step(a);
            actions.push(a);
            steps.push(s);
            if s.terminated || s.truncated {
                break;
            }
        }
        let rec = env.record().unwrap();
        assert_eq!(
            rec.frames.len() as u32,
            steps.last().unwrap().info.episode_cycles
        );
        // The start-of-cycle state of frame i is the post-move state of frame i-1.
        let dist_before = |i: usize| {
            if i == 0 {
                (rec.start_ball - rec.start_dribbler.unwrap().pos).r()
            } else {
                (rec.frames[i - 1].ball_pos - rec.frames[i - 1].dribbler.pos).r()
            }
        };
        let decisions: Vec<usize> = (0..rec.frames.len())
            .filter(|&i| rec.frames[i].decision.is_some())
            .collect();
        assert_eq!(decisions.len(), steps.len());
        for &i in &decisions {
            assert!(
                dist_before(i) <= K,
                "decision without the ball at cycle {i}"
            );
        }
        // Each non-terminal step: HoldBall that kept the ball lasted one cycle; a Dribble
        // ended at a regain after a release, or at the 20-cycle cap.
        let mut start = 0usize;
        for (s, a) in steps.iter().zip(&actions) {
            let end = start + s.duration_cycles as usize;
            if !(s.terminated || s.truncated) {
                let lost = (start..end - 1).any(|i| dist_before(i + 1) > K);
                match a {
                    DribbleAction::HoldBall => {
                        assert!(s.duration_cycles == 1 || lost);
                        if dist_before(start + 1) <= K {
                            assert_eq!(s.duration_cycles, 1);
                        }
                        holds_checked += 1;
                    }
                    _ => {
                        assert!(lost || s.duration_cycles == 20, "dribble without release");
                        dribbles_checked += 1;
                    }
                }
                assert!(dist_before(end) <= K, "step ended without the ball");
            }
            start = end;
        }
    }
    assert!(dribbles_checked > 20 && holds_checked > 20);
}

#[test]
fn holdball_lasts_one_cycle_with_the_adversary_far_away() {
    let mut env = DribbleEnv::new(DribbleConfig::default(), 0).unwrap();
    env.reset_to(&far_start());
    for _ in 0..5 {
        let s = env.step(DribbleAction::HoldBall);
        assert_eq!(s.duration_cycles, 1);
        assert!(!s.terminated && !s.truncated);
        assert_eq!(s.reward, 0.0);
    }
}

#[test]
fn cycle_limit_in_both_modes() {
    for (mode, reward, terminated) in [
        (TimeoutMode::Loss, -1.0, true),
        (TimeoutMode::Truncate, 0.0, false),
    ] {
        let cfg = DribbleConfig {
            max_cycles: 4,
            timeout_mode: mode,
            ..Default::default()
        };
        let mut env = DribbleEnv::new(cfg, 0).unwrap();
        env.reset_to(&far_start());
        let mut last = None;
        for _ in 0..4 {
            let s = env.step(DribbleAction::HoldBall);
            last = Some(s);
            if s.terminated || s.truncated {
                break;
            }
        }
        let s = last.unwrap();
        assert_eq!(s.info.outcome, Some(Outcome::Timeout));
        assert_eq!(s.info.episode_cycles, 4);
        assert_eq!(s.reward, reward);
        assert_eq!(s.terminated, terminated);
        assert_eq!(s.truncated, !terminated);
    }
    assert_eq!(DribbleConfig::default().max_cycles, 600);
}

#[test]
fn every_episode_ends_with_a_valid_outcome_and_reward() {
    let mut env = DribbleEnv::new(DribbleConfig::default(), 21).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(21);
    for _ in 0..100 {
        env.reset(None);
        let steps = play(&mut env, &mut rng);
        for s in &steps[..steps.len() - 1] {
            assert_eq!(s.reward, 0.0);
            assert!(s.duration_cycles >= 1);
            assert!(s.observation.to_array().iter().all(|v| v.is_finite()));
        }
        let last = steps.last().unwrap();
        let o = last.info.outcome.unwrap();
        assert_eq!(last.reward, if o == Outcome::Win { 1.0 } else { -1.0 });
        let sum = last.info.summary.unwrap();
        assert_eq!(sum.decision_points as usize, steps.len());
        assert_eq!(sum.action_counts.iter().sum::<u32>() as usize, steps.len());
        let total: u32 = steps.iter().map(|s| s.duration_cycles).sum();
        assert_eq!(total, sum.cycles);
        assert!(sum.cycles <= 600);
    }
}

#[test]
#[should_panic(expected = "after the episode ended")]
fn step_after_the_end_panics() {
    let mut env = DribbleEnv::new(DribbleConfig::default(), 0).unwrap();
    env.reset(None);
    loop {
        let s = env.step(DribbleAction::Dribble0Deg10m);
        if s.terminated || s.truncated {
            break;
        }
    }
    env.step(DribbleAction::HoldBall);
}

#[test]
#[should_panic(expected = "before reset")]
fn step_before_reset_panics() {
    let mut env = DribbleEnv::new(DribbleConfig::default(), 0).unwrap();
    env.step(DribbleAction::HoldBall);
}

#[test]
fn bad_configuration_is_an_error_not_a_panic() {
    let cfg = DribbleConfig {
        max_cycles: 0,
        ..Default::default()
    };
    assert!(DribbleEnv::new(cfg, 0).is_err());
}

#[test]
fn action_indices_follow_the_spec() {
    for (i, a) in DribbleAction::ALL.iter().enumerate() {
        assert_eq!(a.index(), i);
        assert_eq!(DribbleAction::from_index(i), Some(*a));
    }
    assert_eq!(DribbleAction::from_index(5), None);
    assert_eq!(
        DribbleAction::Dribble30Deg5m.dribble_params(),
        Some((30.0, 5.0))
    );
    assert_eq!(
        DribbleAction::Dribble330Deg5m.dribble_params(),
        Some((330.0, 5.0))
    );
    assert_eq!(DribbleAction::HoldBall.dribble_params(), None);
}

#[test]
fn alternatives_run() {
    use dribble_task::config::*;
    let cfg = DribbleConfig {
        dribbler_jitter: true,
        adversary_faces_ball: true,
        adversary_min_distance_m: K + 0.01,
        command_order: CommandOrder::Random,
        dribble_end: DribbleEnd::AfterKick,
        angle_frame: AngleFrame::BodyRelative,
        hold_counter_reset: HoldCounterReset::WhenDribblerAloneHasBall,
        skills: SkillConfig {
            hold_turn_target: HoldTurnTarget::LineMiddle,
            hold_placed_test: HoldPlacedTest::ReferenceSpot,
            dribble_kick_dir: DribbleKickDir::Exact,
            preferred_heading: PreferredHeading::FaceBall,
            turn_form: TurnForm::Angle,
            move_turn_test: MoveTurnTest::Literal,
            holder_rule: false,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut env = DribbleEnv::new(cfg, 4).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(4);
    for _ in 0..30 {
        let (obs, _) = env.reset(None);
        let d = env.start_config().unwrap().dribbler();
        assert!((-9.0..=-7.0).contains(&d.x) && (-1.0..=1.0).contains(&d.y));
        assert!(obs.to_array().iter().all(|v| v.is_finite()));
        let last = play(&mut env, &mut rng).pop().unwrap();
        assert!(last.info.outcome.is_some());
    }
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(12))]

        /// Gymnasium's determinism checks: the same seed gives the same reset and the same
        /// step sequence under the same actions.
        #[test]
        fn same_seed_same_episodes(seed in any::<u64>(), policy_seed in any::<u64>()) {
            let run = || {
                let mut env = DribbleEnv::new(DribbleConfig::default(), seed).unwrap();
                let mut rng = Pcg64Mcg::seed_from_u64(policy_seed);
                let mut out = Vec::new();
                for _ in 0..3 {
                    let r = env.reset(None);
                    out.push(format!("{r:?}"));
                    out.extend(play(&mut env, &mut rng).iter().map(|s| format!("{s:?}")));
                }
                out
            };
            prop_assert_eq!(run(), run());
        }

        /// Every observation an agent sees is finite and in range, whatever the seed.
        #[test]
        fn observations_stay_in_range(seed in any::<u64>()) {
            let mut env = DribbleEnv::new(DribbleConfig::default(), seed).unwrap();
            let mut rng = Pcg64Mcg::seed_from_u64(seed);
            for _ in 0..3 {
                let (o, _) = env.reset(None);
                let mut obs = vec![o];
                obs.extend(play(&mut env, &mut rng).iter().map(|s| s.observation));
                for o in obs {
                    let a = o.to_array();
                    prop_assert!(a.iter().all(|v| v.is_finite()));
                    prop_assert!([-1.0, 0.0, 1.0].contains(&a[0]));
                    for v in &a[1..4] {
                        prop_assert!((0.0..360.0).contains(v));
                    }
                    prop_assert!(a[4] >= 0.0);
                }
            }
        }
    }
}

/// Pins the behaviour of the default task on the first 200 test configurations (a
/// value-stability check in the spirit of rand's: if a deliberate change to the skills or
/// the physics moves these numbers, update them and say so in the commit).
#[test]
fn pinned_outcomes_on_the_first_test_configurations() {
    let configs = test_configs_v1();
    let mut counts = Vec::new();
    for action in [DribbleAction::HoldBall, DribbleAction::Dribble0Deg10m] {
        let mut env = DribbleEnv::new(DribbleConfig::default(), 0).unwrap();
        let mut c = [0u32; 7];
        let mut cycles = 0u32;
        for cfg in &configs[..200] {
            env.reset_to(cfg);
            loop {
                let s = env.step(action);
                if s.terminated || s.truncated {
                    c[s.info.outcome.unwrap().index()] += 1;
                    cycles += s.info.episode_cycles;
                    break;
                }
            }
        }
        counts.push((c, cycles));
    }
    assert_eq!(counts, PINNED);
}

// Updated when soccer-sim began drawing the whole polar noise (length and direction) from
// one point of the unit disc (the same distribution, other random numbers).
const PINNED: [([u32; 7], u32); 2] = [
    ([0, 148, 43, 4, 4, 1, 0], 8267),
    ([39, 156, 0, 0, 0, 5, 0], 2641),
];
