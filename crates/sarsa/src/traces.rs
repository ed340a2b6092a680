//! A sparse set of replacing eligibility traces over weight slots, as in keepaway's
//! `LinearSarsaAgent` (a dense inverse index makes every operation O(1) per trace).

const NONE: u32 = u32::MAX;

/// Live traces: `slots[k]` has value `values[k]`; `pos[slot]` is `k`, or `NONE`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Traces {
    slots: Vec<usize>,
    values: Vec<f64>,
    pos: Vec<u32>,
}

impl Traces {
    pub(crate) fn clear(&mut self) {
        for &slot in &self.slots {
            self.pos[slot] = NONE;
        }
        self.slots.clear();
        self.values.clear();
    }

    pub(crate) fn len(&self) -> usize {
        self.slots.len()
    }

    /// The live traces as (weight slot, value) pairs, in a deterministic order.
    pub(crate) fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.slots.iter().copied().zip(self.values.iter().copied())
    }

    /// Multiplies every trace by `factor` and drops those below `cutoff`.
    pub(crate) fn decay(&mut self, factor: f64, cutoff: f64) {
        for v in &mut self.values {
            *v *= factor;
        }
        self.drop_below(cutoff);
    }

    /// Drops every trace whose magnitude is below `cutoff`; loops downwards so that
    /// swap-removal visits each once.
    pub(crate) fn drop_below(&mut self, cutoff: f64) {
        for k in (0..self.slots.len()).rev() {
            if self.values[k].abs() < cutoff {
                self.remove_at(k);
            }
        }
    }

    /// Removes the trace of `slot`, if any.
    pub(crate) fn remove(&mut self, slot: usize) {
        if let Some(&p) = self.pos.get(slot) {
            if p != NONE {
                self.remove_at(p as usize);
            }
        }
    }

    /// Sets the trace of `slot` to `value` (replacing). Returns `false`, doing nothing, if the slot
    /// has no trace yet and `capacity` traces are live: the caller must make room first.
    pub(crate) fn set(&mut self, slot: usize, value: f64, capacity: usize) -> bool {
        if slot >= self.pos.len() {
            self.pos.resize(slot + 1, NONE);
        }
        let p = self.pos[slot];
        if p != NONE {
            self.values[p as usize] = value;
            return true;
        }
        if self.slots.len() >= capacity {
            return false;
        }
        self.pos[slot] = u32::try_from(self.slots.len()).expect("more than u32::MAX traces");
        self.slots.push(slot);
        self.values.push(value);
        true
    }

    /// The trace of `slot` (0 when it has none).
    pub(crate) fn get(&self, slot: usize) -> f64 {
        match self.pos.get(slot) {
            Some(&p) if p != NONE => self.values[p as usize],
            _ => 0.0,
        }
    }

    /// Adds `value` to the trace of `slot` (accumulating; a slot without a trace starts at 0).
    /// Returns `false`, doing nothing, as [`set`](Self::set) does when there is no room.
    pub(crate) fn add(&mut self, slot: usize, value: f64, capacity: usize) -> bool {
        let current = self.get(slot);
        self.set(slot, current + value, capacity)
    }

    fn remove_at(&mut self, k: usize) {
        let slot = self.slots.swap_remove(k);
        self.values.swap_remove(k);
        self.pos[slot] = NONE;
        if let Some(&moved) = self.slots.get(k) {
            self.pos[moved] = k as u32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted(t: &Traces) -> Vec<(usize, f64)> {
        let mut v: Vec<_> = t.iter().collect();
        v.sort_by_key(|&(s, _)| s);
        v
    }

    #[test]
    fn set_replace_decay_remove() {
        let mut t = Traces::default();
        assert!(t.set(7, 1.0, 10));
        assert!(t.set(3, 1.0, 10));
        assert!(t.set(7, 1.0, 10));
        assert_eq!(t.len(), 2);
        t.decay(0.5, 0.01);
        assert!(t.set(9, 1.0, 10));
        assert_eq!(sorted(&t), vec![(3, 0.5), (7, 0.5), (9, 1.0)]);
        t.remove(3);
        t.remove(100);
        assert_eq!(sorted(&t), vec![(7, 0.5), (9, 1.0)]);
        t.decay(0.5, 0.3);
        assert_eq!(sorted(&t), vec![(9, 0.5)]);
        assert!(!t.set(1, 1.0, 1));
        t.clear();
        assert_eq!(t.len(), 0);
        assert!(t.set(9, 0.25, 1));
        assert_eq!(sorted(&t), vec![(9, 0.25)]);
    }

    #[test]
    fn add_accumulates_and_drop_uses_the_magnitude() {
        let mut t = Traces::default();
        assert!(t.add(4, 0.5, 2));
        assert!(t.add(4, 0.25, 2));
        assert!(t.add(2, -0.5, 2));
        assert!(!t.add(6, 1.0, 2));
        assert_eq!(t.get(4), 0.75);
        assert_eq!(t.get(6), 0.0);
        t.decay(0.5, 0.3);
        assert_eq!(sorted(&t), vec![(4, 0.375)]);
        assert!(t.add(2, -0.5, 2));
        t.drop_below(0.4);
        assert_eq!(sorted(&t), vec![(2, -0.5)]);
    }
}
