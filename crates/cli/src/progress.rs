//! Progress bars on stderr (hidden when stderr is not a terminal).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps named `what`.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} {msg} (ETA {eta})",
        )
        .expect("valid template"),
    );
    b.set_prefix(what.to_string());
    b
}

/// Runs `f` with protocol hooks that advance two bars, the training episodes (of
/// `train_episodes`) and the test episodes (of `test_episodes`), then clears the bars.
pub fn with_protocol_bars<T>(
    train_episodes: u64,
    test_episodes: u64,
    stop: &std::sync::atomic::AtomicBool,
    f: impl FnOnce(dribble_learn::protocol::Hooks<'_>) -> T,
) -> T {
    use std::sync::atomic::{AtomicU64, Ordering};
    let pb = bar(train_episodes, "train");
    let pe = bar(test_episodes, "test ");
    let done = AtomicU64::new(0);
    let tick = || {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        if n.is_multiple_of(256) || n == train_episodes {
            pb.set_position(n);
        }
    };
    let tested = |n| pe.inc(n);
    let out = f(dribble_learn::protocol::Hooks {
        train_episode: &tick,
        test_episodes: &tested,
        stop: Some(stop),
    });
    pb.finish_and_clear();
    pe.finish_and_clear();
    out
}
