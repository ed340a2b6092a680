//! Criterion benchmarks of `kanerva`: each search method against the plain scan, and the coder against the
//! `cmac-tiles` tile coder on comparable inputs. Run with `cargo bench -p dribble-benches --bench kanerva`
//! (a filter such as `-- kanerva/5d` runs a part).
//!
//! Inputs: 5-D states as the study's (an integer in {-1, 0, 1} as a range, three angles in [0, 360) that wrap,
//! a distance in [0, 28.3]) and 12-D states (the same five plus seven ranges in [0, 1]); 10,000 seeded
//! uniform random states, cycled; prototypes uniform from a seeded generator. Benchmarks:
//! * `kanerva/<d>d_<n>/<activation>/<search>`: one `encode` per iteration, for `d` in {5, 12}, `n` prototypes in
//!   {500, 2000, 5000, 20000}, activation `k1` and `k10` (the nearest 1 or 10) or `r10` (an L∞ radius at which
//!   a state activates about 10 prototypes on average), search `plain`, `scan`, `window` or `tree` (with `+auto`
//!   on the one `Search::Auto` picks);
//! * `kanerva_vs_cmac/<d>d/*`: the tile coder's lookup of the same states (32 tilings jointly, and for 12-D
//!   also one group of 32 tilings per variable, the "1-D CMACs"), beside the Kanerva coder with 2,000 and 5,000
//!   prototypes, `k10` and `r10`, and `Search::Auto`.
//!
//! In each `kanerva/<d>d_<n>/<activation>` group the search `Search::Auto` picks is benchmarked as
//! `<search>+auto` (`tree+auto`, say), so criterion's own results record the pick for `scripts/kanerva_tables.py`
//! to mark.

// criterion_group! generates undocumented public functions.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use cmac_tiles::{IndexTable, Layout, TileCoder};
use criterion::{criterion_group, criterion_main, Criterion};
use kanerva::{Activation, Dimension, EncodeBuffer, KanervaCoder, Search};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

const STATES: usize = 10_000;
const TILINGS: u32 = 32;

#[inline(always)]
fn next(i: usize, n: usize) -> usize {
    if i + 1 == n {
        0
    } else {
        i + 1
    }
}

fn dims(d: usize) -> Vec<Dimension> {
    let mut v = vec![
        Dimension::range(-1.0, 1.0),
        Dimension::periodic(0.0, 360.0),
        Dimension::periodic(0.0, 360.0),
        Dimension::periodic(0.0, 360.0),
        Dimension::range(0.0, 28.3),
    ];
    v.extend((5..d).map(|_| Dimension::range(0.0, 1.0)));
    v
}

fn states(d: usize) -> Vec<Vec<f64>> {
    let mut rng = Pcg64::seed_from_u64(7);
    (0..STATES)
        .map(|_| {
            let mut s = vec![
                f64::from(rng.random_range(-1i32..=1)),
                rng.random_range(0.0..360.0),
                rng.random_range(0.0..360.0),
                rng.random_range(0.0..360.0),
                rng.random_range(0.0..28.3),
            ];
            s.extend((5..d).map(|_| rng.random_range(0.0..1.0)));
            s
        })
        .collect()
}

/// The L∞ radius at which a state activates about `target` of `n` uniform prototypes, measured on the states.
fn radius_for(d: usize, n: usize, target: f64, data: &[Vec<f64>]) -> f64 {
    let mut r = 0.5 * (target / n as f64).powf(1.0 / d as f64);
    for _ in 0..12 {
        let coder = KanervaCoder::builder(&dims(d), n, Activation::Radius { radius: r })
            .uniform(&mut Pcg64::seed_from_u64(11))
            .expect("coder");
        let mut buf = EncodeBuffer::new();
        let mean = data[..500]
            .iter()
            .map(|s| coder.encode(s, &mut buf).expect("encode").len() as f64)
            .sum::<f64>()
            / 500.0;
        r *= (target / mean).powf(1.0 / d as f64);
    }
    r
}

fn coder(d: usize, n: usize, activation: Activation, search: Search) -> KanervaCoder {
    let mut rng = Pcg64::seed_from_u64(11);
    KanervaCoder::builder(&dims(d), n, activation)
        .search(search)
        .uniform(&mut rng)
        .expect("coder")
}

fn searches(c: &mut Criterion) {
    for d in [5usize, 12] {
        let data = states(d);
        for n in [500usize, 2000, 5000, 20000] {
            let r = radius_for(d, n, 10.0, &data);
            for (name, activation) in [
                ("k1", Activation::Nearest { k: 1 }),
                ("k10", Activation::Nearest { k: 10 }),
                ("r10", Activation::Radius { radius: r }),
            ] {
                let pick = KanervaCoder::auto_search(d, n, activation);
                let mut g = c.benchmark_group(format!("kanerva/{d}d_{n}/{name}"));
                for search in [Search::Plain, Search::Scan, Search::Window, Search::Tree] {
                    let coder = coder(d, n, activation, search);
                    let mut buf = EncodeBuffer::new();
                    let mut i = 0;
                    let id = if search == pick {
                        format!("{}+auto", search.name())
                    } else {
                        search.name().to_owned()
                    };
                    g.bench_function(id, |b| {
                        b.iter(|| {
                            let s = &data[i];
                            i = next(i, STATES);
                            black_box(coder.encode(s, &mut buf).expect("encode").len())
                        })
                    });
                }
                g.finish();
            }
        }
    }
}

fn versus_cmac(c: &mut Criterion) {
    for d in [5usize, 12] {
        let data = states(d);
        let mut g = c.benchmark_group(format!("kanerva_vs_cmac/{d}d"));
        // The tile coder on the same states: widths as the tilecoding bench (the integer as a unit-width input,
        // 20° for angles, 3 m for the distance), 0.25 for the extra [0, 1] ranges.
        let mut widths = vec![1.0, 20.0, 20.0, 20.0, 3.0];
        widths.extend((5..d).map(|_| 0.25));
        let mut layouts = vec![("cmac_joint", Layout::Joint)];
        if d > 5 {
            layouts.push(("cmac_1d_set", Layout::PerVariable));
        }
        for (name, layout) in layouts {
            let coder = TileCoder::builder(&widths, TILINGS)
                .wrap(1, 18)
                .wrap(2, 18)
                .wrap(3, 18)
                .layout(layout)
                .build()
                .expect("tile coder");
            let mut table = IndexTable::growable();
            let mut active = vec![0u32; coder.num_active()];
            for s in &data {
                coder
                    .encode_into(s, &[], &mut table, &mut active)
                    .expect("encode");
            }
            let mut i = 0;
            g.bench_function(name, |b| {
                b.iter(|| {
                    let s = &data[i];
                    i = next(i, STATES);
                    coder
                        .encode_into(s, &[], &mut table, &mut active)
                        .expect("encode");
                    black_box(&active);
                })
            });
        }
        for n in [2000usize, 5000] {
            let r = radius_for(d, n, 10.0, &data);
            for (name, activation) in [
                ("k10", Activation::Nearest { k: 10 }),
                ("r10", Activation::Radius { radius: r }),
            ] {
                let coder = coder(d, n, activation, Search::Auto);
                let mut buf = EncodeBuffer::new();
                let mut i = 0;
                g.bench_function(format!("kanerva_{n}_{name}"), |b| {
                    b.iter(|| {
                        let s = &data[i];
                        i = next(i, STATES);
                        black_box(coder.encode(s, &mut buf).expect("encode").len())
                    })
                });
            }
        }
        g.finish();
    }
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(20)
        .nresamples(10_000)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1500))
}

criterion_group! {
    name = benches;
    config = config();
    targets = searches, versus_cmac
}
criterion_main!(benches);
