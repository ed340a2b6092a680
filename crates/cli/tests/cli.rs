//! The `dribble` binary end to end: help, errors, train/resume, eval, render, reproduce.

use std::path::Path;
use std::process::{Command, Output};

fn dribble(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dribble"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn ok(args: &[&str]) -> String {
    let o = dribble(args);
    assert!(
        o.status.success(),
        "dribble {args:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A failing command: non-zero exit, a one-line `dribble: error:` message (or clap's
/// usage error), never a panic.
fn fails(args: &[&str], needle: &str) {
    let o = dribble(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "dribble {args:?} should fail");
    assert!(
        !err.contains("panicked"),
        "dribble {args:?} panicked:\n{err}"
    );
    assert!(
        err.to_lowercase().contains(&needle.to_lowercase()),
        "dribble {args:?}: expected {needle:?} in:\n{err}"
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn help_answers_for_every_command() {
    let top = ok(&["--help"]);
    for c in ["train", "eval", "reproduce", "render", "plot"] {
        assert!(top.contains(c), "{c} missing from --help");
        let h = ok(&[c, "--help"]);
        assert!(h.contains("Usage"), "{c} --help");
    }
    assert!(ok(&["train", "--help"]).contains("--resume"));
    assert!(ok(&["eval", "--help"]).contains("--config-seed"));
    assert!(ok(&["reproduce", "--help"]).contains("--master-seed"));
}

#[test]
fn bad_input_gives_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fails(&["train", "--no-such-flag"], "unexpected argument");
    fails(&["train", "--variant", "3d"], "invalid value");
    fails(&["train", "--episodes", "ten"], "invalid value");
    fails(
        &[
            "train",
            "--out",
            s(&d.join("a")),
            "--alpha",
            "-1",
            "--episodes",
            "5",
        ],
        "alpha",
    );
    fails(
        &["train", "--out", s(&d.join("a")), "--episodes", "0"],
        "episodes",
    );
    fails(
        &["train", "--out", s(&d.join("a")), "--resume"],
        "checkpoint.bin",
    );
    let cfg = d.join("bad.toml");
    std::fs::write(&cfg, "alpah = 0.1\n").unwrap();
    fails(
        &["train", "--out", s(&d.join("b")), "--config", s(&cfg)],
        "unknown field",
    );
    std::fs::write(&cfg, "[task]\nmax_cycles = 0\n").unwrap();
    fails(
        &["train", "--out", s(&d.join("b")), "--config", s(&cfg)],
        "max_cycles",
    );
    fails(
        &["train", "--config", s(&d.join("missing.toml"))],
        "cannot read",
    );
    fails(
        &["eval", "--weights", s(&d.join("missing.bin"))],
        "cannot read",
    );
    let junk = d.join("junk.bin");
    std::fs::write(&junk, b"not a weights file").unwrap();
    fails(&["eval", "--weights", s(&junk)], "not a weights file");

    ok(&["train", "--out", s(&d.join("w")), "--episodes", "10"]);
    let w = d.join("w/weights.bin");
    let good = std::fs::read(&w).unwrap();
    let mut flipped = good.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x10;
    let bad = d.join("flipped.bin");
    std::fs::write(&bad, &flipped).unwrap();
    fails(&["eval", "--weights", s(&bad)], "corrupt");
    std::fs::write(&bad, &good[..good.len() - 7]).unwrap();
    fails(&["eval", "--weights", s(&bad)], "truncated");
    fails(
        &[
            "eval",
            "--weights",
            s(&w),
            "--config-seed",
            "1",
            "--configs",
            "0",
        ],
        "at least 1",
    );
    fails(
        &["render", "--weights", s(&w), "--config-index", "10000"],
        "out of range",
    );
    // A run is never silently overwritten.
    fails(
        &["train", "--out", s(&d.join("w")), "--episodes", "10"],
        "--resume",
    );
}

#[test]
fn resumed_training_matches_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    ok(&[
        "train",
        "--out",
        s(&a),
        "--episodes",
        "40",
        "--seed",
        "5",
        "--variant",
        "1d",
    ]);
    ok(&[
        "train",
        "--out",
        s(&b),
        "--episodes",
        "15",
        "--seed",
        "5",
        "--variant",
        "1d",
    ]);
    ok(&["train", "--out", s(&b), "--resume", "--episodes", "40"]);
    let la = std::fs::read_to_string(a.join("log.csv")).unwrap();
    let lb = std::fs::read_to_string(b.join("log.csv")).unwrap();
    assert_eq!(la.lines().count(), 41);
    assert_eq!(la, lb);
    assert_eq!(
        std::fs::read(a.join("weights.bin")).unwrap(),
        std::fs::read(b.join("weights.bin")).unwrap()
    );
    fails(
        &["train", "--out", s(&b), "--resume", "--alpha", "0.2"],
        "only --episodes",
    );
}

#[test]
fn eval_json_and_renders() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["train", "--out", s(&d.join("r")), "--episodes", "30"]);
    let w = d.join("r/weights.bin");
    let out = ok(&[
        "eval",
        "--weights",
        s(&w),
        "--config-seed",
        "4",
        "--configs",
        "60",
        "--json",
    ]);
    let j: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    let rate = j["win_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&rate));
    let total: u64 = j["outcomes"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(total, 60);
    assert_eq!(j["episodes"], 60);
    // The same evaluation with one thread gives the same numbers.
    let one = ok(&[
        "eval",
        "--weights",
        s(&w),
        "--config-seed",
        "4",
        "--configs",
        "60",
        "--json",
        "--threads",
        "1",
    ]);
    assert_eq!(out, one);

    let html = d.join("e.html");
    ok(&[
        "render",
        "--weights",
        s(&w),
        "--config-index",
        "2",
        "--out",
        s(&html),
    ]);
    let text = std::fs::read_to_string(&html).unwrap();
    assert!(
        text.contains("<canvas") && text.contains("const F = [") && !text.contains("src=\"http")
    );
    ok(&[
        "render",
        "--weights",
        s(&w),
        "--config-index",
        "2",
        "--format",
        "strip",
        "--out",
        s(&d.join("strip")),
    ]);
    assert!(std::fs::read(d.join("strip.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    assert!(std::fs::read_to_string(d.join("strip.svg"))
        .unwrap()
        .contains("<svg"));
    let rcg = d.join("e.rcg");
    ok(&[
        "render",
        "--weights",
        s(&w),
        "--config-index",
        "2",
        "--format",
        "rcg",
        "--out",
        s(&rcg),
    ]);
    let log =
        dribble_cli::rcg::read(&std::fs::read_to_string(&rcg).unwrap()).expect("strict reader");
    assert!(log.shows.len() >= 2);
    assert_eq!(log.shows[0].players.len(), 22);
}

#[test]
fn reproduce_writes_the_summary_and_is_thread_independent() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    ok(&[
        "reproduce",
        "--out",
        s(&a),
        "--episodes",
        "25",
        "--runs",
        "2",
        "--threads",
        "2",
    ]);
    ok(&[
        "reproduce",
        "--out",
        s(&b),
        "--episodes",
        "25",
        "--runs",
        "2",
        "--threads",
        "1",
    ]);
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p.join("summary.json")).unwrap()).unwrap()
    };
    let (ja, jb) = (read(&a), read(&b));
    for v in ["5d", "1d"] {
        let x = &ja["variants"][v];
        for k in [
            "train_win_mean",
            "final_bin_win_mean",
            "test_win_mean",
            "test_win_sd",
        ] {
            let f = x[k].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&f), "{v} {k} = {f}");
        }
        assert_eq!(x["test_win"].as_array().unwrap().len(), 2);
        assert_eq!(x["weights"].as_array().unwrap().len(), 2);
        for w in x["weights"].as_array().unwrap() {
            assert!(a.join(w.as_str().unwrap()).exists());
        }
        assert_eq!(
            x["test_win"], jb["variants"][v]["test_win"],
            "{v}: thread count changed the result"
        );
        assert_eq!(x["train_win"], jb["variants"][v]["train_win"]);
    }
    assert_eq!(ja["episodes"], 25);
    assert_eq!(ja["runs"], 2);
    assert_eq!(ja["threads"], 2);
    for f in [
        "REPORT.md",
        "curves_5d.png",
        "curves_5d.svg",
        "curves_1d.png",
        "curves_both.svg",
    ] {
        assert!(a.join(f).exists(), "{f}");
    }
    let report = std::fs::read_to_string(a.join("REPORT.md")).unwrap();
    assert!(
        report.contains("58") && report.contains("37"),
        "the study's numbers are beside ours"
    );
    // A second invocation reuses the finished runs.
    ok(&[
        "reproduce",
        "--out",
        s(&a),
        "--episodes",
        "25",
        "--runs",
        "2",
    ]);
    assert_eq!(
        read(&a)["variants"]["5d"]["test_win"],
        ja["variants"]["5d"]["test_win"]
    );
}
