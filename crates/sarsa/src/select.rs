//! ε-greedy action selection with uniformly random tie-breaking.

use rand::Rng;

/// Picks an action from the action values `q`: with probability `epsilon` a uniformly random action
/// (which may be the greedy one), else a greedy one, ties broken uniformly at random.
///
/// Draws from `rng` in a fixed order, so equal generators give equal choices: one `f64` if
/// `epsilon > 0`, then one `u32` below the number of candidates when there is more than one
/// (`q.len()` for exploration, the number of tied maxima otherwise). No draw is made otherwise.
///
/// ```
/// use rand::SeedableRng;
/// let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
/// assert_eq!(sarsa::epsilon_greedy(&[0.0, 2.0, 1.0], 0.0, &mut rng), 1);
/// let tied = sarsa::epsilon_greedy(&[1.0, 0.0, 1.0], 0.0, &mut rng);
/// assert!(tied == 0 || tied == 2);
/// ```
///
/// # Panics
/// If `q` is empty or has more than `u32::MAX` entries. NaN values are never greedy (debug builds
/// assert that `q` is finite).
pub fn epsilon_greedy<R: Rng + ?Sized>(q: &[f64], epsilon: f64, rng: &mut R) -> usize {
    assert!(!q.is_empty(), "epsilon_greedy needs at least one action");
    let n = u32::try_from(q.len()).expect("more than u32::MAX actions");
    if epsilon > 0.0 && rng.random::<f64>() < epsilon {
        return if n == 1 {
            0
        } else {
            rng.random_range(0..n) as usize
        };
    }
    greedy(q, rng)
}

/// Picks a greedy action from `q`, ties broken uniformly at random (one `u32` draw if there is more
/// than one maximum, none otherwise).
///
/// # Panics
/// If `q` is empty.
pub fn greedy<R: Rng + ?Sized>(q: &[f64], rng: &mut R) -> usize {
    debug_assert!(
        q.iter().all(|v| v.is_finite()),
        "non-finite action value in {q:?}"
    );
    let mut best = q[0];
    let mut ties = 1u32;
    for &v in &q[1..] {
        if v > best {
            best = v;
            ties = 1;
        } else if v == best {
            ties += 1;
        }
    }
    if ties == 1 {
        return q.iter().position(|&v| v == best).unwrap_or(0);
    }
    let mut k = rng.random_range(0..ties);
    for (i, &v) in q.iter().enumerate() {
        if v == best {
            if k == 0 {
                return i;
            }
            k -= 1;
        }
    }
    unreachable!("the tie count matches the number of maxima")
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn unique_maximum_makes_no_draw() {
        let mut a = Pcg64Mcg::seed_from_u64(1);
        let b = a.clone();
        assert_eq!(greedy(&[0.0, -1.0, 3.0, 2.0], &mut a), 2);
        assert_eq!(a, b);
    }

    #[test]
    fn ties_are_uniform() {
        let mut rng = Pcg64Mcg::seed_from_u64(2);
        let mut counts = [0u32; 4];
        for _ in 0..40_000 {
            counts[greedy(&[1.0, 0.0, 1.0, 1.0], &mut rng)] += 1;
        }
        assert_eq!(counts[1], 0);
        for &c in &[counts[0], counts[2], counts[3]] {
            assert!((12_800..14_000).contains(&c), "{counts:?}");
        }
    }

    #[test]
    fn exploration_rate_is_epsilon() {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let q = [5.0, 0.0, 0.0, 0.0, 0.0];
        let off_greedy = (0..100_000)
            .filter(|_| epsilon_greedy(&q, 0.5, &mut rng) != 0)
            .count();
        // P(non-greedy) = 0.5 · 4/5 = 0.4.
        assert!((39_000..41_000).contains(&off_greedy), "{off_greedy}");
    }

    #[test]
    fn single_action() {
        let mut rng = Pcg64Mcg::seed_from_u64(4);
        for _ in 0..10 {
            assert_eq!(epsilon_greedy(&[0.0], 1.0, &mut rng), 0);
        }
    }
}
