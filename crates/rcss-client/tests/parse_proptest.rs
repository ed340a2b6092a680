//! The parser is total: arbitrary bytes give a message or a typed error, never a panic.

mod common;

use proptest::prelude::*;
use rcss_client::{parse, ParseError};

fn check(bytes: &[u8]) {
    match parse(bytes) {
        Ok(msg) => {
            let _ = msg.kind();
        }
        Err(e) => {
            // Every error has a message (Display never panics either).
            assert!(!e.to_string().is_empty());
            let _: &ParseError = &e;
        }
    }
}

/// One message of every kind from the transcripts, as mutation seeds (read once).
fn samples() -> &'static [Vec<u8>] {
    static SAMPLES: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
    SAMPLES.get_or_init(|| {
        let mut seen = std::collections::BTreeMap::new();
        for name in common::TRANSCRIPTS {
            for l in common::load(name).into_iter().filter(|l| !l.to_server) {
                seen.entry(common::head(&l.msg).to_owned())
                    .or_insert(l.msg.into_bytes());
            }
        }
        seen.into_values().collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        check(&bytes);
    }

    #[test]
    fn protocol_alphabet(text in "[()a-z_0-9 .\"e+-]{0,300}") {
        check(text.as_bytes());
    }

    #[test]
    fn deep_nesting(depth in 0usize..200, tail in "[a-z0-9 ]{0,20}") {
        let text = "(".repeat(depth) + &tail + &")".repeat(depth);
        check(text.as_bytes());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    /// Real messages cut short, with a byte replaced, or with a byte inserted.
    #[test]
    fn mutated_real_messages(pick in any::<prop::sample::Index>(), at in any::<prop::sample::Index>(), byte in any::<u8>(), how in 0u8..3) {
        let all = samples();
        let mut m = all[pick.index(all.len())].clone();
        let i = at.index(m.len());
        match how {
            0 => m.truncate(i),
            1 => m[i] = byte,
            _ => m.insert(i, byte),
        }
        check(&m);
    }
}
