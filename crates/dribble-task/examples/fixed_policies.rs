//! Measures the fixed policies on the fixed test configurations: the
//! success rate of always-X for each of the five actions and of a uniformly random policy,
//! with the breakdown by outcome, the mean cycles per episode and episodes per second on
//! one core.
//!
//! ```text
//! cargo run --release -p dribble-task --example fixed_policies            # all 10,000
//! cargo run --release -p dribble-task --example fixed_policies -- 1000    # the first 1,000
//! cargo run --release -p dribble-task --example fixed_policies -- --c18    # keepaway hysteresis
//! cargo run --release -p dribble-task --example fixed_policies -- --c2     # quantised vision
//! cargo run --release -p dribble-task --example fixed_policies -- --c28-on # holder rule
//! cargo run --release -p dribble-task --example fixed_policies -- --observation server_vision
//! cargo run --release -p dribble-task --example fixed_policies -- \
//!     --observation server_vision --observers adversary
//! ```
//! The flags combine (`-- 2000 --c2 --c18`): `--c18` sets
//! `skills.intercept_choice = KeepawayHysteresis`, `--c2` sets `observation = quantised`,
//! `--observation MODE` sets `observation` (`exact`, `quantised`, `server_vision`),
//! `--observers WHO` sets `observers` (`both`, `dribbler`, `adversary`), `--c28-on` sets
//! `skills.holder_rule = true` (a stronger adversary than the study's); everything else is the default configuration. `--help`
//! prints this list.
//! The configurations run in file order in one environment per policy, so the stamina
//! schedule (restore before every 5th episode) applies as in the test protocol
//! (`../shared/spec/dribble-task.md` §6.3).
//! The random policy draws from a stream seeded by each configuration's noise seed.

use std::error::Error;
use std::time::Instant;

use dribble_task::{
    test_configs_v1, DribbleAction, DribbleConfig, DribbleEnv, InterceptChoice, ObservationMode,
    Observers, Outcome,
};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// XOR-ed into each configuration's noise seed for the random policy's stream.
const RANDOM_POLICY_STREAM: u64 = 0x0AC7_0000_0000_00A5;

fn main() -> Result<(), Box<dyn Error>> {
    let mut n = 10_000usize;
    let mut config = DribbleConfig::default();
    let mut args = std::env::args().skip(1);
    // A quoted word as a TOML / serde value: `server_vision` → ObservationMode::ServerVision.
    fn value<T: serde::de::DeserializeOwned>(flag: &str, v: Option<String>) -> Result<T, String> {
        let v = v.ok_or_else(|| format!("{flag} needs a value"))?;
        serde_json::from_str(&format!("{v:?}")).map_err(|e| format!("{flag} {v}: {e}"))
    }
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--help" | "-h" => {
                println!(
                    "fixed_policies [N] [--c18] [--c2] [--c28-on] \\\n    \
                     [--observation exact|quantised|server_vision] \\\n    \
                     [--observers both|dribbler|adversary]"
                );
                return Ok(());
            }
            "--c18" => config.skills.intercept_choice = InterceptChoice::KeepawayHysteresis,
            "--c2" => config.observation = ObservationMode::Quantised,
            "--c28-on" => config.skills.holder_rule = true,
            "--observation" => config.observation = value(&arg, args.next())?,
            "--observers" => config.observers = value::<Observers>(&arg, args.next())?,
            s => {
                n = s
                    .parse()
                    .map_err(|e| format!("{s}: {e} (a count or a flag; --help)"))?
            }
        }
    }
    let configs = test_configs_v1();
    let configs = &configs[..n.min(configs.len())];
    let mut policies: Vec<(String, Option<DribbleAction>)> = DribbleAction::ALL
        .iter()
        .map(|a| (format!("always {}", a.name()), Some(*a)))
        .collect();
    policies.push(("uniform random".to_string(), None));

    print!("| policy |");
    for o in Outcome::ALL {
        print!(" {} % |", o.code());
    }
    println!(" mean cycles | mean decisions | episodes/s |");
    print!("|---|");
    for _ in Outcome::ALL {
        print!("---|");
    }
    println!("---|---|---|");
    for (name, action) in policies {
        let mut env = DribbleEnv::new(config.clone(), 0)?;
        let mut counts = [0u32; 7];
        let mut cycles = 0u64;
        let mut decisions = 0u64;
        let t0 = Instant::now();
        for c in configs {
            let mut rng = Pcg64Mcg::seed_from_u64(c.noise_seed ^ RANDOM_POLICY_STREAM);
            env.reset_to(c);
            loop {
                let a = action.unwrap_or_else(|| {
                    DribbleAction::ALL[rng.random_range(0..DribbleAction::COUNT)]
                });
                let s = env.step(a);
                if s.terminated || s.truncated {
                    let sum = s.info.summary.ok_or("no summary at the end")?;
                    counts[sum.outcome.index()] += 1;
                    cycles += u64::from(sum.cycles);
                    decisions += u64::from(sum.decision_points);
                    break;
                }
            }
        }
        let secs = t0.elapsed().as_secs_f64();
        let total = configs.len() as f64;
        print!("| {name} |");
        for c in counts {
            print!(" {:.2} |", 100.0 * f64::from(c) / total);
        }
        println!(
            " {:.1} | {:.1} | {:.0} |",
            cycles as f64 / total,
            decisions as f64 / total,
            total / secs
        );
    }
    Ok(())
}
