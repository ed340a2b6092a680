//! When a player gets its `see` messages in synchronous mode.
//!
//! The server's synchronous timer (`SyncTimer::run`) advances a virtual clock in 10 ms
//! ticks. Every `send_step / 4` (37.5 ms) it runs the visual sender of every player, which
//! adds one to the player's counter and sends a `see` when the counter reaches the
//! player's interval ([`ViewMode::interval`]: 2, 4, 8 for narrow, normal, wide, halved in
//! low quality), resetting it to 0. The step is at every `simulator_step` (100 ms), the
//! `(think)` at `synch_offset` (60 ms) into the cycle: a `see` due before it arrives
//! before the `(think)`, one due after it once every client has sent `(done)`, still
//! stamped with the same cycle. Over the timer's common period (300 ms = 3 cycles) the
//! visual ticks fall as (before think, after done) = (2, 1), (1, 1), (2, 1); after `(synch_see)` the player is instead served once per
//! cycle right after the step (at `synch_see_offset`), with intervals of 1, 2, 3 cycles.
//!
//! Which cycle of the period a cycle `t` is, and the counter's value, depend on when the
//! player connected and when its mode was set: both are the clock's state
//! ([`VisualClock::new`]). A `change_view` changes the interval at once and does not reset
//! the counter.
//!
//! ```
//! use soccer_sim::vision::{SeePhase, ViewMode, ViewQuality, ViewWidth, VisionParams, VisualClock};
//! let mut clock = VisualClock::new(&VisionParams::default(), 0, 0).unwrap();
//! let normal = ViewMode::default();
//! let mut pattern = String::new();
//! for t in 0..6 {
//!     for (phase, letter) in [(SeePhase::BeforeThink, 'P'), (SeePhase::AfterDone, 'A')] {
//!         for _ in 0..clock.run(t, phase, normal, false) {
//!             pattern.push(letter);
//!         }
//!     }
//!     pattern.push('|');
//! }
//! assert_eq!(pattern, "|P|A||P|A|"); // 2 sees every 3 cycles: one every 150 ms
//! ```

use serde::{Deserialize, Serialize};

use super::{ViewMode, VisionParams};
use crate::error::ParamError;

/// The visual ticks of one cycle of the timer's period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct CycleTicks {
    /// Ticks of the visual counter before the `(think)`.
    pub before_think: u8,
    /// Ticks after every client sent `(done)` (before the next step).
    pub after_done: u8,
    /// Ticks for players after `(synch_see)` before the `(think)`.
    pub synch_before_think: u8,
    /// Ticks for players after `(synch_see)` after the `(done)`.
    pub synch_after_done: u8,
}

/// The two moments of a cycle at which a `see` can arrive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SeePhase {
    /// Before the `(think)`: shows the state right after the step.
    BeforeThink,
    /// After the `(done)` of every client: shows the state after this cycle's trainer
    /// commands, with the view mode after this cycle's `change_view`.
    AfterDone,
}

/// A player's visual clock in synchronous mode (its counter and the position of its cycles
/// in the timer's period).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct VisualClock {
    schedule: Vec<CycleTicks>,
    phase: usize,
    count: u32,
}

/// The timer's grain, ms (`TIMEDELTA`).
const TIMEDELTA: u64 = 10;

impl VisualClock {
    /// A clock for which cycle 0 is cycle `phase` (taken modulo the period) of the timer's
    /// period, with the player's visual counter at `count`.
    pub fn new(params: &VisionParams, phase: usize, count: u32) -> Result<Self, ParamError> {
        params.validate()?;
        let schedule = schedule(params);
        Ok(VisualClock {
            phase: phase % schedule.len(),
            schedule,
            count,
        })
    }

    /// The ticks of each cycle of the timer's period.
    pub fn schedule(&self) -> &[CycleTicks] {
        &self.schedule
    }
    /// Cycles in the timer's period (3 by default).
    pub fn period(&self) -> usize {
        self.schedule.len()
    }
    /// Which cycle of the period cycle 0 is.
    pub fn phase(&self) -> usize {
        self.phase
    }
    /// The visual counter.
    pub fn count(&self) -> u32 {
        self.count
    }
    /// The ticks of cycle `time`.
    pub fn ticks(&self, time: u64) -> CycleTicks {
        let n = self.schedule.len() as u64;
        self.schedule[((time % n + self.phase as u64) % n) as usize]
    }

    /// Runs the visual ticks of cycle `time` in `phase` for a player in view mode `view`
    /// (with or without `synch_see`) and returns how many `see` messages it gets then.
    /// Call it once per phase per cycle, in order.
    pub fn run(&mut self, time: u64, phase: SeePhase, view: ViewMode, synch_see: bool) -> u32 {
        let t = self.ticks(time);
        let ticks = match (phase, synch_see) {
            (SeePhase::BeforeThink, false) => t.before_think,
            (SeePhase::AfterDone, false) => t.after_done,
            (SeePhase::BeforeThink, true) => t.synch_before_think,
            (SeePhase::AfterDone, true) => t.synch_after_done,
        };
        let interval = view.interval(synch_see);
        let mut sees = 0;
        for _ in 0..ticks {
            self.count += 1;
            if self.count >= interval {
                self.count = 0;
                sees += 1;
            }
        }
        sees
    }
}

/// The visual ticks of each cycle of the timer's period, by running the synchronous
/// timer's loop (`SyncTimer::run`) for three periods and reading the second, when every
/// counter is in its steady state.
fn schedule(p: &VisionParams) -> Vec<CycleTicks> {
    let lcm = p.timer_period();
    let sim = f64::from(p.simulator_step);
    let vis = f64::from(p.send_step) * 0.25;
    let q_simt = lcm / u64::from(p.simulator_step);
    let q_sent = lcm / u64::from(p.send_step) * 4;
    let (mut c_simt, mut c_sent, mut c_synch, mut c_synch_see) = (1u64, 1u64, 1u64, 1u64);
    let mut sent_synch_see = false;
    let mut lcmt = 0.0f64;
    let mut cycle: i64 = -1;
    let mut thought = false;
    let mut out = vec![CycleTicks::default(); q_simt as usize];
    let first = q_simt as i64;
    let mut tick = |cycle: i64, thought: bool, synch: bool| {
        if (first..2 * first).contains(&cycle) {
            let c = &mut out[(cycle - first) as usize];
            let slot = match (synch, thought) {
                (false, false) => &mut c.before_think,
                (false, true) => &mut c.after_done,
                (true, false) => &mut c.synch_before_think,
                (true, true) => &mut c.synch_after_done,
            };
            *slot = slot.saturating_add(1);
        }
    };
    for _ in 0..3 * lcm / TIMEDELTA {
        lcmt += TIMEDELTA as f64;
        if lcmt >= sim * c_simt as f64 {
            cycle += 1;
            thought = false;
            c_simt = if q_simt <= c_simt { 1 } else { c_simt + 1 };
            sent_synch_see = false;
        }
        if lcmt >= vis * c_sent as f64 {
            tick(cycle, thought, false);
            c_sent = (lcmt / vis).floor() as u64;
            c_sent = if q_sent <= c_sent { 1 } else { c_sent + 1 };
        }
        if !sent_synch_see && lcmt >= sim * (c_synch_see - 1) as f64 + f64::from(p.synch_see_offset)
        {
            tick(cycle, thought, true);
            c_synch_see += 1;
            sent_synch_see = true;
        }
        if lcmt >= sim * (c_synch - 1) as f64 + f64::from(p.synch_offset) {
            thought = true;
            c_synch += 1;
        }
        if lcmt >= lcm as f64 {
            lcmt = 0.0;
            c_synch = 1;
            c_synch_see = 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::{ViewQuality, ViewWidth};

    fn t(b: u8, a: u8) -> CycleTicks {
        CycleTicks {
            before_think: b,
            after_done: a,
            synch_before_think: 1,
            synch_after_done: 0,
        }
    }

    #[test]
    fn default_schedule_is_the_servers() {
        let c = VisualClock::new(&VisionParams::default(), 0, 0).unwrap();
        assert_eq!(c.schedule(), &[t(2, 1), t(1, 1), t(2, 1)]);
    }

    /// Sees per 3 cycles for each mode, from every phase and counter value.
    #[test]
    fn sees_per_three_cycles() {
        use ViewQuality::*;
        use ViewWidth::*;
        for (mode, per3, synch) in [
            (ViewMode::new(Narrow, High), 4, false),
            (ViewMode::new(Normal, High), 2, false),
            (ViewMode::new(Wide, High), 1, false),
            (ViewMode::new(Narrow, Low), 8, false),
            (ViewMode::new(Normal, Low), 4, false),
            (ViewMode::new(Wide, Low), 2, false),
            (ViewMode::new(Narrow, High), 3, true),
        ] {
            for phase in 0..3 {
                for count in 0..8 {
                    let mut c = VisualClock::new(&VisionParams::default(), phase, count).unwrap();
                    // Let the counter settle, then count over 3 × 8 cycles.
                    for t in 0..24 {
                        c.run(t, SeePhase::BeforeThink, mode, synch);
                        c.run(t, SeePhase::AfterDone, mode, synch);
                    }
                    let mut n = 0;
                    for t in 24..48 {
                        n += c.run(t, SeePhase::BeforeThink, mode, synch);
                        n += c.run(t, SeePhase::AfterDone, mode, synch);
                    }
                    assert_eq!(n, per3 * 8, "{mode:?} {synch} {phase} {count}");
                }
            }
        }
    }

    #[test]
    fn synch_see_sees_come_right_after_the_step() {
        let wide = ViewMode::new(ViewWidth::Wide, ViewQuality::High);
        let mut c = VisualClock::new(&VisionParams::default(), 1, 0).unwrap();
        let mut got = Vec::new();
        for t in 0..9 {
            got.push(c.run(t, SeePhase::BeforeThink, wide, true));
            assert_eq!(c.run(t, SeePhase::AfterDone, wide, true), 0);
        }
        assert_eq!(got, [0, 0, 1, 0, 0, 1, 0, 0, 1]);
    }
}
