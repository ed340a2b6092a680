//! The crate alone: a five-cell corridor walk with one-hot features and no tile coding.
//!
//! Two actions, left and right; every step costs 1 and reaching the right end ends the episode.
//! The agent learns to walk right; the greedy run then takes the four steps of the shortest path.
//! The weights are saved and loaded back, and the loaded agent acts the same.
//!
//! Run with `cargo run --release -p sarsa --example corridor`.
use std::error::Error;

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use sarsa::{EpisodeEnd, SarsaAgent, SarsaConfig};

const CELLS: u32 = 5;
const LEFT: usize = 0;

/// Runs one episode from cell 0 and returns its length, or `None` if it hit `limit` steps.
fn episode(agent: &mut SarsaAgent, rng: &mut Pcg64Mcg, limit: u32) -> Option<u32> {
    let mut cell = 0;
    let mut action = agent.start_episode(&[cell], rng);
    for steps in 1..=limit {
        cell = if action == LEFT {
            cell.saturating_sub(1)
        } else {
            cell + 1
        };
        if cell == CELLS - 1 {
            agent.end_episode(-1.0, 1, EpisodeEnd::Terminated, rng);
            return Some(steps);
        }
        if steps == limit {
            agent.end_episode(-1.0, 1, EpisodeEnd::Truncated(&[cell]), rng);
            return None;
        }
        action = agent.step(-1.0, 1, &[cell], rng);
    }
    None
}

fn main() -> Result<(), Box<dyn Error>> {
    let config = SarsaConfig {
        alpha: 0.5,
        epsilon: 0.1,
        ..SarsaConfig::new(2)
    };
    let mut agent = SarsaAgent::new(config)?;
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    for n in 1..=50 {
        let steps = episode(&mut agent, &mut rng, 100);
        if n % 10 == 0 {
            println!("episode {n:2}: {steps:?} steps");
        }
    }
    for cell in 0..CELLS - 1 {
        let q = agent.q_values(&[cell]);
        println!(
            "cell {cell}: Q(left) = {:6.3}, Q(right) = {:6.3}",
            q[0], q[1]
        );
    }

    let dir = std::env::temp_dir().join(format!("sarsa-corridor-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("corridor.sarsa");
    agent.save(&path)?;
    let mut loaded = SarsaAgent::load(&path)?;
    std::fs::remove_dir_all(&dir)?;

    agent.set_frozen(true);
    loaded.set_frozen(true);
    let greedy = episode(&mut agent, &mut Pcg64Mcg::seed_from_u64(2), 100);
    let reloaded = episode(&mut loaded, &mut Pcg64Mcg::seed_from_u64(2), 100);
    println!("greedy episode: {greedy:?} steps; after save and load: {reloaded:?} steps");
    assert_eq!(greedy, Some(CELLS - 1));
    assert_eq!(reloaded, greedy);
    Ok(())
}
