//! C2 (`observation = "quantised"`) pinned bit for bit: the published C2 numbers rest on
//! these episodes, so the refactor of the quantiser onto `soccer_sim::vision` and the new
//! observation modes must leave them unchanged.

use dribble_task::{test_configs_v1, DribbleAction, DribbleConfig, DribbleEnv, ObservationMode};

/// FNV-1a over the bits of every observation, the outcome counts and the cycles of the
/// first 200 test configurations under two fixed policies and a cycling one.
fn fingerprint(config: &DribbleConfig) -> Vec<([u32; 7], u32, u64)> {
    let configs = test_configs_v1();
    let mut out = Vec::new();
    for policy in 0..3usize {
        let mut env = DribbleEnv::new(config.clone(), 0).unwrap();
        let mut counts = [0u32; 7];
        let mut cycles = 0u32;
        let mut hash = 0xcbf2_9ce4_8422_2325u64;
        let mut mix = |v: u64| {
            for b in v.to_le_bytes() {
                hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        };
        for cfg in &configs[..200] {
            let (obs, _) = env.reset_to(cfg);
            for x in obs.to_array() {
                mix(x.to_bits());
            }
            let mut k = 0usize;
            loop {
                let action = match policy {
                    0 => DribbleAction::HoldBall,
                    1 => DribbleAction::Dribble0Deg10m,
                    _ => DribbleAction::ALL[k % DribbleAction::COUNT],
                };
                k += 1;
                let s = env.step(action);
                for x in s.observation.to_array() {
                    mix(x.to_bits());
                }
                if s.terminated || s.truncated {
                    counts[s.info.outcome.unwrap().index()] += 1;
                    cycles += s.info.episode_cycles;
                    break;
                }
            }
        }
        out.push((counts, cycles, hash));
    }
    out
}

#[test]
fn c2_is_pinned_on_the_first_test_configurations() {
    // The file C2's published numbers were measured with, by its old key and value.
    let cfg: DribbleConfig =
        serde_json::from_str(r#"{"observation_noise": "ServerQuantisation"}"#).unwrap();
    assert_eq!(cfg.observation, ObservationMode::Quantised);
    assert_eq!(fingerprint(&cfg), PINNED_C2);
    // The new key says the same.
    let new: DribbleConfig = serde_json::from_str(r#"{"observation": "quantised"}"#).unwrap();
    assert_eq!(new, cfg);
}

/// Measured on the quantiser before it moved onto `soccer_sim::vision`.
const PINNED_C2: [([u32; 7], u32, u64); 3] = [
    ([2, 40, 135, 5, 7, 0, 11], 36176, 9121494519665617782),
    ([38, 156, 0, 0, 0, 6, 0], 2670, 14637987888583685931),
    ([6, 165, 11, 5, 3, 10, 0], 3826, 9913192465914821174),
];

/// The exact mode's fingerprint, measured before the observation modes were added: the
/// new code paths leave it alone too.
const PINNED_EXACT: [([u32; 7], u32, u64); 3] = [
    ([0, 4, 5, 0, 0, 0, 191], 115522, 7897458991405119658),
    ([38, 156, 0, 0, 0, 6, 0], 2658, 1684227898138238334),
    ([11, 163, 15, 2, 1, 8, 0], 3971, 6458731865407550903),
];

#[test]
fn exact_is_pinned_on_the_first_test_configurations() {
    assert_eq!(fingerprint(&DribbleConfig::default()), PINNED_EXACT);
}
