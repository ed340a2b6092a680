//! Properties of the learning rule (proptest): α = 0 leaves the weights unchanged, the terminal
//! target is the reward, truncation bootstraps, equal seeds give equal actions, and one update moves
//! Q(s, a) toward its target by the fraction α when the active features are distinct.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sarsa::{EpisodeEnd, Rule, SarsaAgent, SarsaConfig};

/// Feature indices are drawn from `0..FEATURES`.
const FEATURES: u32 = 48;

/// Runs `episodes` random episodes (features, rewards, durations and endings from `seed`) and returns
/// every action the agent chose.
fn train(agent: &mut SarsaAgent, seed: u64, episodes: usize) -> Vec<usize> {
    let mut env = Pcg64Mcg::seed_from_u64(seed);
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0x5eed);
    let feats = |env: &mut Pcg64Mcg| -> Vec<u32> {
        let m = env.random_range(1..8);
        (0..m).map(|_| env.random_range(0..FEATURES)).collect()
    };
    let mut actions = Vec::new();
    for _ in 0..episodes {
        let s = feats(&mut env);
        actions.push(agent.start_episode(&s, &mut rng));
        for _ in 0..env.random_range(0..8) {
            let s = feats(&mut env);
            let r = env.random_range(-3.0..3.0);
            actions.push(agent.step(r, env.random_range(1..5), &s, &mut rng));
        }
        let r = env.random_range(-3.0..3.0);
        if env.random_bool(0.5) {
            agent.end_episode(r, 1, EpisodeEnd::Terminated, &mut rng);
        } else {
            let s = feats(&mut env);
            agent.end_episode(r, 1, EpisodeEnd::Truncated(&s), &mut rng);
        }
    }
    actions
}

/// A trained agent with non-trivial weights.
fn trained(config: SarsaConfig, seed: u64) -> SarsaAgent {
    let mut agent = SarsaAgent::new(config).unwrap();
    train(&mut agent, seed, 60);
    agent
}

fn config_strategy() -> impl Strategy<Value = SarsaConfig> {
    (
        1u32..6,
        0.01f64..=1.0,
        0.0f64..=0.3,
        0.0f64..=1.0,
        prop_oneof![Just(0.0), 0.3f64..=1.0],
    )
        .prop_map(|(actions, alpha, epsilon, gamma, lambda)| SarsaConfig {
            alpha,
            epsilon,
            gamma,
            lambda,
            ..SarsaConfig::new(actions)
        })
}

/// Two disjoint sets of distinct features, `s` and `s2`.
fn two_states() -> impl Strategy<Value = (Vec<u32>, Vec<u32>)> {
    prop::collection::btree_set(0..FEATURES, 2..16).prop_flat_map(|set| {
        let all: Vec<u32> = set.into_iter().collect();
        (1..all.len()).prop_map(move |k| (all[..k].to_vec(), all[k..].to_vec()))
    })
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn alpha_zero_leaves_weights_unchanged(config in config_strategy(), seed in any::<u64>()) {
        let mut agent = trained(config, seed);
        let before = agent.weights().to_vec();
        agent.set_alpha(0.0).unwrap();
        train(&mut agent, seed.wrapping_add(1), 30);
        // The table may have grown, with zeros; the old weights are bit for bit the same.
        let after = agent.weights();
        prop_assert_eq!(&after[..before.len()], &before[..]);
        prop_assert!(after[before.len()..].iter().all(|&w| w == 0.0));
    }

    #[test]
    fn frozen_leaves_weights_unchanged(config in config_strategy(), seed in any::<u64>()) {
        let mut agent = trained(config, seed);
        let before = agent.weights().to_vec();
        agent.set_frozen(true);
        train(&mut agent, seed.wrapping_add(1), 30);
        prop_assert_eq!(agent.weights(), &before[..]);
    }

    #[test]
    fn terminal_target_is_the_reward(
        config in config_strategy(),
        seed in any::<u64>(),
        (s, _) in two_states(),
        reward in -10.0f64..10.0,
        tau in 1u32..20,
    ) {
        let mut agent = trained(SarsaConfig { alpha: 1.0, ..config }, seed);
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let a = agent.start_episode(&s, &mut rng);
        agent.end_episode(reward, tau, EpisodeEnd::Terminated, &mut rng);
        // α = 1 and distinct features: Q(s, a) is now the target, whatever γ, τ and the old weights.
        let q = agent.q_values(&s)[a];
        prop_assert!(close(q, reward), "Q = {q}, reward = {reward}");
    }

    #[test]
    fn truncation_bootstraps(
        config in config_strategy(),
        seed in any::<u64>(),
        (s, s_t) in two_states(),
        reward in -10.0f64..10.0,
        tau in 1u32..20,
    ) {
        // ε = 0: a_T is greedy, so Q(s_T, a_T) is the maximum whichever tie wins.
        let config = SarsaConfig { alpha: 1.0, epsilon: 0.0, ..config };
        let mut agent = trained(config, seed);
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let a = agent.start_episode(&s, &mut rng);
        let best = agent.q_values(&s_t).into_iter().fold(f64::NEG_INFINITY, f64::max);
        agent.end_episode(reward, tau, EpisodeEnd::Truncated(&s_t), &mut rng);
        let target = reward + config.gamma.powi(tau as i32) * best;
        let q = agent.q_values(&s)[a];
        prop_assert!(close(q, target), "Q = {q}, target = {target}");
    }

    #[test]
    fn one_update_removes_fraction_alpha_of_the_error(
        config in config_strategy(),
        seed in any::<u64>(),
        (s, s2) in two_states(),
        reward in -10.0f64..10.0,
        tau in 1u32..20,
    ) {
        let mut agent = trained(config, seed);
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let a = agent.start_episode(&s, &mut rng);
        let q_before = agent.q_values(&s)[a];
        let q_next = agent.q_values(&s2);
        let a2 = agent.step(reward, tau, &s2, &mut rng);
        let target = reward + config.gamma.powi(tau as i32) * q_next[a2];
        let q_after = agent.q_values(&s)[a];
        let expected = q_before + config.alpha * (target - q_before);
        prop_assert!(close(q_after, expected), "Q = {q_after}, expected {expected}");
    }

    #[test]
    fn equal_seeds_give_equal_actions(config in config_strategy(), seed in any::<u64>()) {
        let mut a = SarsaAgent::new(config).unwrap();
        let mut b = SarsaAgent::new(config).unwrap();
        prop_assert_eq!(train(&mut a, seed, 40), train(&mut b, seed, 40));
        prop_assert_eq!(a.weights(), b.weights());
    }

    #[test]
    fn save_load_continues_identically(config in config_strategy(), seed in any::<u64>()) {
        let mut a = trained(config, seed);
        let mut b = SarsaAgent::from_bytes(&a.to_bytes()).unwrap();
        prop_assert_eq!(a.weights(), b.weights());
        prop_assert_eq!(train(&mut a, seed ^ 1, 20), train(&mut b, seed ^ 1, 20));
        prop_assert_eq!(a.weights(), b.weights());
    }
}

proptest! {
    /// From the same weights, sample and generator, every rule picks the same next action, and
    /// the Q-learning target is at least Sarsa's and expected Sarsa's (so its update of Q(s, a) is
    /// too); expected Sarsa's lies between the smallest and largest Q(s', ·).
    #[test]
    fn q_learning_target_dominates_and_expected_sarsa_is_bracketed(
        config in config_strategy(), seed in any::<u64>(),
        s in prop::collection::vec(0..FEATURES, 1..6),
        s2 in prop::collection::vec(0..FEATURES, 1..6),
        reward in -3.0f64..3.0, tau in 1u32..5,
    ) {
        // One-step learning, so that the update of (s, a) is the whole change.
        let config = SarsaConfig { lambda: 0.0, ..config };
        let base = trained(config, seed);
        let mut s = s;
        s.sort_unstable();
        s.dedup();
        let mut out = Vec::new();
        for rule in [Rule::Sarsa, Rule::QLearning, Rule::ExpectedSarsa] {
            let mut agent = SarsaAgent::from_saved(base.to_saved()).unwrap();
            agent.set_rule(rule);
            let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 7);
            let a = agent.start_episode(&s, &mut rng);
            let before = agent.q_values(&s)[a];
            let next = agent.q_values(&s2);
            let a2 = agent.step(reward, tau, &s2, &mut rng);
            let after = agent.q_values(&s)[a];
            out.push((a, a2, before, after, next));
        }
        let (a, a2, before, _, next) = out[0].clone();
        for o in &out[1..] {
            prop_assert_eq!((o.0, o.1), (a, a2));
            prop_assert_eq!(o.2, before);
        }
        let (sarsa, q, expected) = (out[0].3, out[1].3, out[2].3);
        prop_assert!(q >= sarsa - 1e-12 && q >= expected - 1e-12, "{q} {sarsa} {expected}");
        let lo = next.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = next.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let v = Rule::ExpectedSarsa.target_value(&next, a2, config.epsilon);
        prop_assert!(lo - 1e-12 <= v && v <= hi + 1e-12);
        prop_assert_eq!(Rule::QLearning.target_value(&next, a2, config.epsilon), hi);
        prop_assert_eq!(Rule::Sarsa.target_value(&next, a2, config.epsilon), next[a2]);
    }

    /// An initial weight `w` gives every unseen state-action Q = m · w, in learning and in a
    /// read-only lookup; seen weights start there and move as with 0.
    #[test]
    fn initial_weight_is_the_value_of_unseen_features(
        w in -1.0f64..1.0, s in prop::collection::vec(0..FEATURES, 1..6), seed in any::<u64>(),
    ) {
        let mut s = s;
        s.sort_unstable();
        s.dedup();
        let m = s.len() as f64;
        let config = SarsaConfig { initial_weight: w, alpha: 0.5, epsilon: 0.0, ..SarsaConfig::new(2) };
        let mut agent = SarsaAgent::new(config).unwrap();
        for q in agent.q_values(&s) {
            prop_assert!((q - m * w).abs() < 1e-12);
        }
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let a = agent.start_episode(&s, &mut rng);
        agent.end_episode(1.0, 1, EpisodeEnd::Terminated, &mut rng);
        let q = agent.q_values(&s);
        prop_assert!((q[a] - (m * w + 0.5 * (1.0 - m * w))).abs() < 1e-9);
        prop_assert!((q[1 - a] - m * w).abs() < 1e-12);
        agent.set_frozen(true);
        let unseen: Vec<u32> = s.iter().map(|f| f + 1000).collect();
        for q in agent.q_values(&unseen) {
            prop_assert!((q - m * w).abs() < 1e-12);
        }
    }
}

/// Value stability: pins the actions and the saved bytes of a fixed run, so that a change to the
/// selection order, the arithmetic or the file format shows up here (log it as value-breaking).
#[test]
fn fixed_seed_run_is_pinned() {
    let config = SarsaConfig {
        lambda: 0.7,
        gamma: 0.95,
        epsilon: 0.1,
        ..SarsaConfig::new(3)
    };
    let mut agent = SarsaAgent::new(config).unwrap();
    let actions = train(&mut agent, 2024, 50);
    let bytes = agent.to_bytes();
    let digest = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    let weights = agent
        .weights()
        .iter()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, w| {
            (h ^ w.to_bits()).wrapping_mul(0x0000_0100_0000_01b3)
        });
    let head: Vec<usize> = actions.iter().copied().take(24).collect();
    // Format version 2 (the configuration carries `rule` and `initial_weight`, 9 bytes more
    // than version 1); the actions and the weights are those of version 1.
    assert_eq!(
        (head, actions.len(), bytes.len(), digest, weights),
        (
            vec![0, 0, 1, 1, 1, 0, 1, 1, 1, 1, 0, 0, 0, 2, 1, 0, 1, 1, 1, 1, 0, 0, 2, 2],
            202,
            1250,
            14_434_028_894_182_065_430,
            12_423_566_807_992_213_360
        ),
        "update these pins only for a deliberate, logged change"
    );
}
