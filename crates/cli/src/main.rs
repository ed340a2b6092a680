//! The `dribble` command-line program. Work in progress: see issue 6.

fn main() {
    eprintln!("dribble: not built yet (issue 6); run `cargo run --release -p soccer-sim --example kick_and_roll`");
    std::process::exit(2);
}
