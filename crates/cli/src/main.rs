//! The `dribble` command-line program: see `dribble --help`.

use clap::Parser;

fn main() {
    let cli = dribble_cli::app::Cli::parse();
    let result = dribble_cli::app::run(cli);
    dribble_cli::app::flush();
    if let Err(e) = result {
        eprintln!("dribble: error: {e:#}");
        std::process::exit(1);
    }
}
