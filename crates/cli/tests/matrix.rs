//! `dribble matrix` end to end on a tiny protocol: the files, the table's shape, reuse,
//! shards and bad input.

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

fn fails(args: &[&str], needle: &str) {
    let o = dribble(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "dribble {args:?}:\n{err}");
    assert!(err.starts_with("dribble: error: "), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(
        err.contains(needle),
        "dribble {args:?}: expected {needle:?} in:\n{err}"
    );
}

const TINY: [&str; 10] = [
    "--episodes",
    "60",
    "--runs",
    "2",
    "--variants",
    "5d",
    "--config-seed",
    "4",
    "--configs",
    "40",
];

fn matrix(out: &Path, adversaries: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "matrix",
        "--out",
        out.to_str().unwrap(),
        "--adversaries",
        adversaries,
    ];
    args.extend(TINY);
    args.extend(extra);
    ok(&args)
}

#[test]
fn a_tiny_matrix_writes_its_table_reuses_its_runs_and_shards() {
    let dir = tempfile::tempdir().unwrap();
    let task = dir.path().join("long_hold.toml");
    std::fs::write(&task, "[task]\nadversary_hold_cycles = 4\n").unwrap();
    let adversaries = format!("study,faster,{}", task.display());
    let out = dir.path().join("m");
    let first = matrix(&out, &adversaries, &[]);
    assert!(
        first.contains("6 runs (0 reused) and 12 cross tests (0 reused)"),
        "{first}"
    );
    for f in [
        "matrix.md",
        "matrix.csv",
        "matrix.json",
        "matrix_5d.png",
        "matrix_5d.svg",
        "study/runs/5d/run2/vs/faster.json",
        "long_hold/runs/5d/run1/vs/study.json",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    assert!(
        !out.join("study/runs/5d/run1/vs/study.json").exists(),
        "the diagonal is test.json"
    );
    // The table: the command line, a header, a separator and one row per adversary.
    let md = std::fs::read_to_string(out.join("matrix.md")).unwrap();
    assert!(md.starts_with("`dribble matrix --out "), "{md}");
    let table: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
    assert_eq!(table.len(), 2 + 3, "{md}");
    assert_eq!(
        table[0],
        "| trained on | training win % | vs study | vs faster | vs long_hold | mean over adversaries |"
    );
    for (row, name) in table[2..].iter().zip(["study", "faster", "long_hold"]) {
        assert!(row.starts_with(&format!("| {name} | ")), "{row}");
        assert_eq!(row.matches(" ± ").count(), 3, "{row}");
        assert_eq!(
            row.matches("**").count(),
            2,
            "one bold diagonal cell: {row}"
        );
    }
    assert!(
        md.contains("* long_hold: `adversary_hold_cycles = 4`"),
        "{md}"
    );
    let csv = std::fs::read_to_string(out.join("matrix.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 9);
    // Run again: everything is reused and the results are the same.
    let again = matrix(&out, &adversaries, &["--threads", "1"]);
    assert!(
        again.contains("6 runs (6 reused) and 12 cross tests (12 reused)"),
        "{again}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("matrix.csv")).unwrap(),
        csv
    );
    // A lost cross test is the only one run again.
    std::fs::remove_file(out.join("faster/runs/5d/run1/vs/long_hold.json")).unwrap();
    let third = matrix(&out, &adversaries, &[]);
    assert!(third.contains("(11 reused)"), "{third}");
    assert_eq!(
        std::fs::read_to_string(out.join("matrix.csv")).unwrap(),
        csv
    );
    // Two shards in another folder, then the table: the same numbers.
    let sharded = dir.path().join("s");
    for k in ["0/2", "1/2"] {
        let s = matrix(&sharded, &adversaries, &["--shard", k]);
        assert!(s.contains("run the command without --shard"), "{s}");
    }
    assert!(!sharded.join("matrix.csv").exists());
    matrix(&sharded, &adversaries, &[]);
    assert_eq!(
        std::fs::read_to_string(sharded.join("matrix.csv")).unwrap(),
        csv
    );
}

#[test]
fn bad_matrices_give_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = out.to_str().unwrap();
    fails(
        &["matrix", "--out", o, "--adversaries", "study,slower"],
        "\"slower\": not a built-in one (study, holder, quantised, hysteresis, faster)",
    );
    fails(
        &["matrix", "--out", o, "--adversaries", "study,study"],
        "two adversaries are named \"study\"",
    );
    fails(
        &["matrix", "--out", o, "--list-jobs"],
        "--list-jobs is not available",
    );
    let small = dir.path().join("tiny_field.toml");
    std::fs::write(&small, "[task]\nfield_side_m = 6\n").unwrap();
    fails(
        &["matrix", "--out", o, "--config", small.to_str().unwrap()],
        "field_side_m",
    );
    assert!(!out.exists(), "nothing is written for a bad matrix");
    assert!(ok(&["--help"]).contains("matrix"));
    assert!(ok(&["matrix", "--help"]).contains("--adversaries"));
}
