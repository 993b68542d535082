//! When to sample: one clock per channel group, and the time step that lands exactly on the
//! next sample time so every sample is taken at its nominal time, not the step after it.

use crate::case::Output;

/// One channel's sampling clock: sample k is due at k / rate.
#[derive(Debug, Clone, Copy)]
pub(super) struct Clock {
    pub(super) rate: f64,
    next: u64,
}

impl Clock {
    fn new(rate: f64) -> Self {
        Self { rate, next: 0 }
    }

    /// Time of the next sample; never, for a rate of 0.
    fn due_time(&self) -> f64 {
        if self.rate > 0.0 {
            self.next as f64 / self.rate
        } else {
            f64::INFINITY
        }
    }

    /// Whether a sample is due at `t` (a hair early still counts: `t` landed on it).
    pub(super) fn due(&self, t: f64) -> bool {
        t >= self.due_time() - 1e-12
    }

    /// Index of the next sample (what a checkpoint keeps of the clock).
    pub(super) fn next_index(&self) -> u64 {
        self.next
    }

    /// The clock of a checkpoint: the next sample it takes is sample `next`.
    pub(super) fn set_next_index(&mut self, next: u64) {
        self.next = next;
    }

    /// Mark every sample due at `t` as taken.
    pub(super) fn tick(&mut self, t: f64) {
        while self.due(t) {
            self.next += 1;
        }
    }
}

/// The clocks of the four sampled groups, at the rates of the case's `output`.
pub(super) struct Clocks {
    pub(super) gauges: Clock,
    pub(super) surface: Clock,
    /// `/energy`, `/flap` and `/solver`.
    pub(super) energy: Clock,
    pub(super) snapshot: Clock,
    /// `/checkpoint`, every `output.checkpoint_interval` from the first interval on (rate 0:
    /// none). Steps do not land on it: a checkpoint is taken at the end of the first step at or
    /// past its time, so asking for checkpoints changes no other channel.
    pub(super) checkpoint: Clock,
}

impl Clocks {
    pub(super) fn new(o: &Output) -> Self {
        Clocks {
            gauges: Clock::new(o.gauge_rate),
            surface: Clock::new(o.surface_rate),
            energy: Clock::new(o.energy_rate),
            snapshot: Clock::new(o.snapshot_rate),
            checkpoint: Clock {
                rate: o.checkpoint_interval.map_or(0.0, |dt| 1.0 / dt),
                next: 1,
            },
        }
    }

    /// The earliest time any clock is due.
    pub(super) fn next_time(&self) -> f64 {
        [self.gauges, self.surface, self.energy, self.snapshot]
            .iter()
            .map(Clock::due_time)
            .fold(f64::INFINITY, f64::min)
    }
}

/// The next step from `t` towards `target` (the next sample time or the end), given the
/// stable step `dt`: `(dt, landing)`. A step that would reach the target (to within 1e-9 of
/// it) is shortened to end exactly on it (`landing`: the caller then sets the time to the
/// target, free of rounding); one that would leave less than a step before it is halved, so
/// the last step before a sample is never a sliver.
pub(super) fn step_towards(t: f64, target: f64, dt: f64) -> (f64, bool) {
    if t + dt >= target - 1e-9 * dt {
        (target - t, true)
    } else if t + 2.0 * dt > target {
        (0.5 * (target - t), false)
    } else {
        (dt, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clock_is_due_at_multiples_of_its_period_and_ticks_past_them() {
        let mut c = Clock::new(10.0);
        assert!(c.due(0.0));
        c.tick(0.0);
        assert!(!c.due(0.05));
        assert!(c.due(0.1 - 1e-13), "a time that landed on 0.1 counts");
        // A long step past several sample times skips them all.
        c.tick(0.35);
        assert_eq!(c.due_time(), 0.4);
        assert_eq!(Clock::new(0.0).due_time(), f64::INFINITY);
    }

    #[test]
    fn steps_land_on_the_target_and_never_leave_a_sliver() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-15;
        // Far from the target: the stable step.
        assert_eq!(step_towards(0.0, 1.0, 0.3), (0.3, false));
        // Two steps would overshoot, one would not reach: half the distance left.
        let (dt, landing) = step_towards(0.6, 1.0, 0.3);
        assert!(!landing && close(dt, 0.2), "{dt}");
        // One step reaches it (or falls short by rounding only): land exactly on it.
        for t in [0.8, 0.7] {
            let (dt, landing) = step_towards(t, 1.0, 0.3);
            assert!(landing && dt == 1.0 - t, "{t}: {dt}");
        }
    }
}
