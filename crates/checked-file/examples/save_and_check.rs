//! Saves a small value in a checked file, reads it back, then shows what a damaged copy
//! gives: `cargo run -p checked-file --example save_and_check`.

use checked_file::Format;
use serde::{Deserialize, Serialize};

#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct Scores {
    run: String,
    wins: Vec<u32>,
}

const SCORES: Format = Format::new(*b"\x89SCORE\r\n", 1, "scores file");

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::temp_dir().join(format!("checked-file-example-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("scores.bin");
    let scores = Scores {
        run: "5d/run1".into(),
        wins: vec![288, 301, 297],
    };
    SCORES.save(&scores, &path)?;
    let back: Scores = SCORES.load(&path)?;
    assert_eq!(back, scores);
    println!(
        "saved and read back {} bytes: {back:?}",
        std::fs::metadata(&path)?.len()
    );

    let mut bytes = std::fs::read(&path)?;
    let last = bytes.len() - 1;
    bytes[last] ^= 0x10;
    std::fs::write(&path, &bytes)?;
    match SCORES.load::<Scores>(&path) {
        Ok(_) => println!("unexpected: the damaged file was accepted"),
        Err(e) => println!("a damaged copy is refused: {e}"),
    }
    bytes.truncate(20);
    std::fs::write(&path, &bytes)?;
    if let Err(e) = SCORES.load::<Scores>(&path) {
        println!("a truncated copy is refused: {e}");
    }
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
