//! One Sarsa decision (ε-greedy selection over Q(s', ·) plus the update of the last (s, a)), with 32
//! and 160 active features and 5 actions, as the dribbling task's 5-D and 1-D feature layouts have:
//! one-step, with replacing traces and with true online Sarsa(λ)'s dutch traces.
//!
//! Run with `cargo bench -p dribble-benches --bench sarsa`.
// criterion_group! and criterion_main! generate undocumented functions.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sarsa::{Rule, SarsaAgent, SarsaConfig};

/// Features are drawn from this many indices (a 10 MB table at 5 actions), like hashed tiles.
const TABLE_FEATURES: u32 = 1 << 18;
/// Distinct states cycled through.
const STATES: usize = 1024;

fn states(active: usize, seed: u64) -> Vec<Vec<u32>> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..STATES)
        .map(|_| {
            (0..active)
                .map(|_| rng.random_range(0..TABLE_FEATURES))
                .collect()
        })
        .collect()
}

fn bench_config(c: &mut Criterion, group_name: &str, config: SarsaConfig) {
    let mut group = c.benchmark_group(group_name);
    group.throughput(Throughput::Elements(1));
    for active in [32usize, 160] {
        let feats = states(active, active as u64);
        let mut agent = SarsaAgent::new(config).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        agent.start_episode(&feats[0], &mut rng);
        // Warm up: allocate the table and give the weights non-zero values.
        for s in &feats {
            agent.step(-1.0, 1, s, &mut rng);
        }
        let mut i = 0;
        group.bench_with_input(BenchmarkId::from_parameter(active), &active, |b, _| {
            b.iter(|| {
                i = (i + 1) % STATES;
                black_box(agent.step(black_box(-1.0), 1, &feats[i], &mut rng))
            });
        });
    }
    group.finish();
}

fn step(c: &mut Criterion) {
    // keepaway's defaults: alpha = 0.125, epsilon = 0.01, gamma = 1, lambda = 0 (one-step Sarsa).
    bench_config(c, "sarsa/step", SarsaConfig::new(5));
    bench_config(
        c,
        "sarsa/step_lambda0.9",
        SarsaConfig {
            lambda: 0.9,
            ..SarsaConfig::new(5)
        },
    );
    bench_config(
        c,
        "sarsa/step_true_online0.9",
        SarsaConfig {
            lambda: 0.9,
            rule: Rule::TrueOnlineSarsa,
            ..SarsaConfig::new(5)
        },
    );
}

criterion_group!(benches, step);
criterion_main!(benches);
