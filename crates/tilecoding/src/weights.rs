//! [`ActionWeights`]: the weights of several actions stored side by side per tile.

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// Linear weights for `actions` actions over tile indices, the actions' weights of one tile next to each other
/// (tile `i`, action `a` at `i · actions + a`), so that the values of every action from the same active tiles
/// cost one pass over memory.
///
/// Indices at or beyond [`tiles`](Self::tiles), such as [`UNSEEN`](crate::UNSEEN), read as weight 0.
///
/// # Example
/// ```
/// use tilecoding::ActionWeights;
/// let mut w = ActionWeights::new(3)?;
/// w.add(&[0, 2], 1, 0.5);                  // action 1 of tiles 0 and 2 += 0.5 (grows to 3 tiles)
/// let mut q = [0.0; 3];
/// w.values(&[2, 7], &mut q);               // tile 7 is unknown: counts 0
/// assert_eq!(q, [0.0, 0.5, 0.0]);
/// # Ok::<(), tilecoding::ConfigError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionWeights {
    actions: u32,
    weights: Vec<f64>,
}

impl ActionWeights {
    /// No tiles yet, `actions` actions.
    ///
    /// # Errors
    /// [`ConfigError::ZeroSize`] if `actions` is 0.
    pub fn new(actions: u32) -> Result<Self, ConfigError> {
        Self::with_tiles(actions, 0)
    }

    /// `tiles` tiles of zero weights.
    ///
    /// # Errors
    /// [`ConfigError::ZeroSize`] if `actions` is 0.
    pub fn with_tiles(actions: u32, tiles: u32) -> Result<Self, ConfigError> {
        if actions == 0 {
            return Err(ConfigError::ZeroSize);
        }
        Ok(Self {
            actions,
            weights: vec![0.0; tiles as usize * actions as usize],
        })
    }

    /// Number of actions.
    #[must_use]
    pub fn actions(&self) -> usize {
        self.actions as usize
    }

    /// Number of tiles with stored weights.
    #[must_use]
    pub fn tiles(&self) -> usize {
        self.weights.len() / self.actions as usize
    }

    /// Extends with zero weights up to `tiles` tiles (never shrinks), e.g. to
    /// [`IndexTable::index_bound`](crate::IndexTable::index_bound).
    pub fn ensure_tiles(&mut self, tiles: u32) {
        let len = tiles as usize * self.actions as usize;
        if len > self.weights.len() {
            self.weights.resize(len, 0.0);
        }
    }

    /// The weights of tile `index`, one per action (`None` if unknown).
    #[must_use]
    pub fn tile(&self, index: u32) -> Option<&[f64]> {
        let a = self.actions as usize;
        self.weights
            .get(index as usize * a..(index as usize + 1) * a)
    }

    /// All weights, tile-major.
    #[must_use]
    pub fn as_slice(&self) -> &[f64] {
        &self.weights
    }

    /// Writes into `out` (one entry per action; extra entries are left alone) the sum over `active` of each
    /// action's weights.
    #[inline]
    pub fn values(&self, active: &[u32], out: &mut [f64]) {
        match self.actions {
            1 => self.values_n::<1>(active, out),
            2 => self.values_n::<2>(active, out),
            3 => self.values_n::<3>(active, out),
            4 => self.values_n::<4>(active, out),
            5 => self.values_n::<5>(active, out),
            6 => self.values_n::<6>(active, out),
            7 => self.values_n::<7>(active, out),
            8 => self.values_n::<8>(active, out),
            _ => {
                let a = self.actions as usize;
                let k = a.min(out.len());
                let out = &mut out[..k];
                out.iter_mut().for_each(|o| *o = 0.0);
                for &i in active {
                    if let Some(w) = self.weights.get(i as usize * a..(i as usize + 1) * a) {
                        out.iter_mut().zip(w).for_each(|(o, w)| *o += w);
                    }
                }
            }
        }
    }

    #[inline(always)]
    fn values_n<const A: usize>(&self, active: &[u32], out: &mut [f64]) {
        let mut acc = [0.0; A];
        for &i in active {
            let s = i as usize * A;
            if let Some(w) = self.weights.get(s..s + A) {
                for (acc, w) in acc.iter_mut().zip(w) {
                    *acc += w;
                }
            }
        }
        for (o, a) in out.iter_mut().zip(acc) {
            *o = a;
        }
    }

    /// The value of one action: the sum of its weights over `active`.
    ///
    /// # Panics
    /// If `action >= actions()`.
    #[must_use]
    pub fn value(&self, active: &[u32], action: usize) -> f64 {
        assert!(action < self.actions as usize, "action out of range");
        let a = self.actions as usize;
        active
            .iter()
            .filter_map(|&i| self.weights.get(i as usize * a + action))
            .sum()
    }

    /// Adds `delta` to `action`'s weight at every index of `active`, growing to cover the largest index
    /// ([`UNSEEN`](crate::UNSEEN) entries are skipped).
    ///
    /// # Panics
    /// If `action >= actions()`.
    pub fn add(&mut self, active: &[u32], action: usize, delta: f64) {
        assert!(action < self.actions as usize, "action out of range");
        let a = self.actions as usize;
        if let Some(&max) = active.iter().filter(|&&i| i != crate::UNSEEN).max() {
            self.ensure_tiles(max + 1);
        }
        for &i in active {
            if let Some(w) = self.weights.get_mut(i as usize * a + action) {
                *w += delta;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_and_generic_paths_agree() {
        for actions in [1, 5, 8, 11] {
            let mut w = ActionWeights::with_tiles(actions, 10).unwrap();
            for a in 0..actions as usize {
                w.add(&[3, 9], a, 1.0 + a as f64);
            }
            let mut q = vec![0.0; actions as usize];
            w.values(&[3, 9, 100, crate::UNSEEN], &mut q);
            for (a, &v) in q.iter().enumerate() {
                assert_eq!(v, w.value(&[3, 9], a));
                assert_eq!(v, 2.0 * (1.0 + a as f64));
            }
        }
        assert!(ActionWeights::new(0).is_err());
    }
}
