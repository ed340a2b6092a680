//! Writes a set of start configurations as CSV (spec §2.5).
//!
//! With no arguments this regenerates the committed test set
//! `data/test_configs_v1.csv` (seed `TEST_CONFIGS_V1_SEED`, 10,000 rows) on stdout:
//!
//! ```text
//! cargo run -p dribble-task --example gen_test_configs > crates/dribble-task/data/test_configs_v1.csv
//! cargo run -p dribble-task --example gen_test_configs -- 12345 2000 > my_set.csv
//! ```
//! Arguments: `[seed] [count]`.

use std::error::Error;

use dribble_task::{generate_start_configs, write_start_configs, Placement, TEST_CONFIGS_V1_SEED};

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seed = match args.first() {
        Some(s) => s.parse()?,
        None => TEST_CONFIGS_V1_SEED,
    };
    let n = match args.get(1) {
        Some(s) => s.parse()?,
        None => 10_000,
    };
    let configs = generate_start_configs(seed, n, &Placement::default());
    write_start_configs(std::io::stdout().lock(), &configs)?;
    Ok(())
}
