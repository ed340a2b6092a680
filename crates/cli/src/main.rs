//! The `dribble` command-line program. Work in progress: see issue 6.

fn main() {
    eprintln!("dribble: not built yet (issue 6)");
    std::process::exit(2);
}
