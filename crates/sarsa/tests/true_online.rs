//! True online Sarsa(λ) against its forward view (proptest): after every episode, the agent's
//! weights are those of the online λ-return algorithm (Sutton & Barto 2018, §12.4) run on the same
//! trajectory, for random features, rewards, decision lengths τ, γ, λ and α; with λ = 0 it is
//! plain one-step Sarsa.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sarsa::{EpisodeEnd, Rule, SarsaAgent, SarsaConfig};

/// Feature indices are drawn from `0..FEATURES`; each state has `M` distinct ones, so that the
/// step of one weight, α / M, is the same at every decision (the equivalence needs a constant step).
const FEATURES: u32 = 10;
const M: usize = 3;
const ACTIONS: usize = 2;

/// One decision of a recorded episode: the state's features and the action the agent chose, then
/// the reward and the length τ of that decision.
struct Decision {
    features: Vec<u32>,
    action: usize,
    reward: f64,
    tau: u32,
}

fn state(env: &mut Pcg64Mcg) -> Vec<u32> {
    let mut f: Vec<u32> = Vec::new();
    while f.len() < M {
        let x = env.random_range(0..FEATURES);
        if !f.contains(&x) {
            f.push(x);
        }
    }
    f
}

/// Plays one episode of `len` decisions through the agent and records it; the last one ends
/// terminated or, when `truncate` is set, truncated in a state returned with the action the
/// agent drew there to bootstrap from (ε = 1: a uniform draw, replayed on a copy of `rng`).
fn play(
    agent: &mut SarsaAgent,
    env: &mut Pcg64Mcg,
    rng: &mut Pcg64Mcg,
    len: usize,
    truncate: bool,
) -> (Vec<Decision>, Option<(Vec<u32>, usize)>) {
    let mut out = Vec::new();
    let mut features = state(env);
    let mut action = agent.start_episode(&features, rng);
    for k in 0..len {
        let reward = env.random_range(-1.0..1.0);
        let tau = env.random_range(1..4);
        out.push(Decision {
            features: features.clone(),
            action,
            reward,
            tau,
        });
        if k + 1 < len {
            features = state(env);
            action = agent.step(reward, tau, &features, rng);
        }
    }
    let last = out.last().expect("an episode has a decision");
    if truncate {
        let s = state(env);
        let action = sarsa::epsilon_greedy(&[0.0; ACTIONS], 1.0, &mut rng.clone());
        agent.end_episode(last.reward, last.tau, EpisodeEnd::Truncated(&s), rng);
        (out, Some((s, action)))
    } else {
        agent.end_episode(last.reward, last.tau, EpisodeEnd::Terminated, rng);
        (out, None)
    }
}

fn q(w: &[f64], features: &[u32], action: usize) -> f64 {
    features
        .iter()
        .map(|&f| w[f as usize * ACTIONS + action])
        .sum()
}

/// The online λ-return algorithm on one recorded episode from weights `w0`: at every horizon
/// h = 1..=T it redoes the episode's updates from `w0` toward the truncated λ-returns G^λ_{t:h},
/// each bootstrap Q(s_k, a_k) taken with the diagonal weights w^{k-1}_{k-1} (the weights in force
/// when the decision at k was made). Returns w^T_T.
fn online_lambda_return(
    w0: &[f64],
    episode: &[Decision],
    truncated: Option<(&[u32], usize)>,
    alpha: f64,
    gamma: f64,
    lambda: f64,
) -> Vec<f64> {
    let t_end = episode.len();
    let step = alpha / M as f64;
    // diag[k] = w^k_k: diag[0] = w0.
    let mut diag = vec![w0.to_vec()];
    for h in 1..=t_end {
        // The value bootstrapped from at decision k (1 ≤ k ≤ h), with w^{k-1}_{k-1}; at k = T
        // it is 0 for a terminal state and the truncation state's value otherwise.
        let boot = |k: usize| -> f64 {
            if k < t_end {
                q(&diag[k - 1], &episode[k].features, episode[k].action)
            } else {
                truncated.map_or(0.0, |(s, a)| q(&diag[k - 1], s, a))
            }
        };
        let mut w = w0.to_vec();
        for t in 0..h {
            // G^λ_{t:h} by its recursion from the back: G^λ_{h:h} is the value at h (the
            // terminal 0 when h = T and the episode ended).
            let mut g = boot(h);
            for k in (t..h).rev() {
                let d = &episode[k];
                let discount = gamma.powi(d.tau as i32);
                g = if k + 1 == h {
                    d.reward + discount * boot(h)
                } else {
                    d.reward + discount * ((1.0 - lambda) * boot(k + 1) + lambda * g)
                };
            }
            let d = &episode[t];
            let error = g - q(&w, &d.features, d.action);
            for &f in &d.features {
                w[f as usize * ACTIONS + d.action] += step * error;
            }
        }
        diag.push(w);
    }
    diag.pop().expect("at least w0")
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Episode after episode, the agent's weights equal the forward view's.
    #[test]
    fn weights_equal_the_online_lambda_return_algorithm(
        seed in any::<u64>(),
        alpha in 0.05f64..=1.0,
        gamma in prop_oneof![Just(1.0), 0.5f64..1.0],
        lambda in prop_oneof![Just(0.0), 0.05f64..=1.0],
        lens in prop::collection::vec((1usize..7, any::<bool>()), 1..4),
    ) {
        let config = SarsaConfig {
            alpha,
            gamma,
            lambda,
            // ε = 1: the actions are the generator's, and no trace is cut.
            epsilon: 1.0,
            trace_cutoff: f64::MIN_POSITIVE,
            rule: Rule::TrueOnlineSarsa,
            ..SarsaConfig::new(ACTIONS as u32)
        };
        let mut agent = SarsaAgent::new(config).unwrap();
        let mut env = Pcg64Mcg::seed_from_u64(seed);
        let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0x5eed);
        // Every feature in the table from the start, so that both sides index the same weights.
        let all: Vec<u32> = (0..FEATURES).collect();
        agent.start_episode(&all, &mut rng);
        agent.end_episode(0.0, 1, EpisodeEnd::Terminated, &mut rng);
        let mut w = agent.weights().to_vec();
        for (len, truncate) in lens {
            let (episode, end) = play(&mut agent, &mut env, &mut rng, len, truncate);
            let truncated = end.as_ref().map(|(s, a)| (&s[..], *a));
            let expected = online_lambda_return(&w, &episode, truncated, alpha, gamma, lambda);
            for (k, (&x, &y)) in agent.weights().iter().zip(&expected).enumerate() {
                prop_assert!(close(x, y), "weight {k}: agent {x}, forward view {y}");
            }
            w = agent.weights().to_vec();
        }
    }
}
