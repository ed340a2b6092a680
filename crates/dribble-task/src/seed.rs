//! Per-episode random streams of a run.
//!
//! A run has one seed. Episode `i` of the run draws its start placement from stream
//! [`stream::PLACEMENT`] and its simulator noise from stream [`stream::NOISE`], each seeded
//! with [`derive_seed`]`(run_seed, stream, i)`; a learner adds streams of its own (its
//! exploration, say) with other stream numbers. An episode therefore depends only on the
//! run seed, its index and what the agents do, never on how a run was split into processes,
//! threads or resumed sessions. [`crate::DribbleEnv::episode_start`] and
//! [`crate::DribbleEnv::try_reset_episode`] use these streams.

/// Stream numbers used by the task. Learners should use numbers from 3 on.
pub mod stream {
    /// Start placement.
    pub const PLACEMENT: u64 = 1;
    /// Simulator noise.
    pub const NOISE: u64 = 2;
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of stream `stream`, item `index`, of a run with seed `seed`: splitmix64 applied
/// three times, mixing in each word. Its values fix every published number of the project:
/// they must never change.
///
/// ```
/// use dribble_task::seed::{derive_seed, stream};
/// assert_eq!(derive_seed(2011, stream::NOISE, 0), derive_seed(2011, stream::NOISE, 0));
/// assert_ne!(derive_seed(2011, stream::NOISE, 0), derive_seed(2011, stream::PLACEMENT, 0));
/// ```
#[must_use]
pub fn derive_seed(seed: u64, stream: u64, index: u64) -> u64 {
    splitmix64(splitmix64(splitmix64(seed) ^ stream) ^ index)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derive_seed_values_are_pinned() {
        // These values fix the start configurations, noise and exploration of every run.
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        let got: Vec<u64> = [
            (1, 1, 0),
            (1, 2, 0),
            (1, 3, 7),
            (2011, 5, 0),
            (u64::MAX, 4, u64::MAX),
        ]
        .iter()
        .map(|&(s, t, i)| derive_seed(s, t, i))
        .collect();
        assert_eq!(got, PINNED);
    }

    const PINNED: [u64; 5] = [
        0x5775_264A_9A7E_1B09,
        0xE68E_6FC0_1DF0_8360,
        0x7970_E130_D0C7_742F,
        0xB753_590A_0606_8DDB,
        0xCBAA_79E1_1F30_3FA4,
    ];

    #[test]
    fn streams_and_items_are_separate() {
        let a = derive_seed(1, stream::NOISE, 0);
        assert_ne!(a, derive_seed(1, stream::NOISE, 1));
        assert_ne!(a, derive_seed(1, stream::PLACEMENT, 0));
        assert_ne!(a, derive_seed(2, stream::NOISE, 0));
    }
}
