//! The `dribble` command-line program: see `dribble --help`.

use clap::Parser;
use std::io::Write;

fn main() {
    let cli = dribble_cli::cli::Cli::parse();
    let stop = dribble_cli::setup::Stop::install();
    let result = dribble_cli::commands::run(&cli, &stop);
    let _ = std::io::stdout().flush();
    match result {
        Ok(dribble_cli::Finish::Done) => {}
        Ok(dribble_cli::Finish::Interrupted) => std::process::exit(dribble_cli::EXIT_INTERRUPTED),
        Err(e) => {
            eprintln!("dribble: error: {e:#}");
            std::process::exit(1);
        }
    }
}
