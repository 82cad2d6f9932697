//! The hybrid wait's rule: how long to spin before blocking, learned from what the
//! waits took. Pure (no clock, no system call, no allocation): the loops feed it the
//! durations they measured and ask it for the next budget.
//!
//! **Rule.** Keep the last [`WINDOW`] observed waits (publish → answer seen, or, for a
//! paced controller, due time → state seen, or sleep overshoot). After every
//! [`WINDOW`] observations the budget becomes
//! `clamp(K × p90(window), MIN_BUDGET_NS, max)`, with `K = 2`: a peer that answers
//! within the spin is caught at spin latency; a peer slower than `max` costs at most
//! `max` of spinning per cycle before the side blocks on the event. Until the first
//! window is full the budget is `max`. A blocked wait's observation includes the
//! wake-up, so a fast peer that was missed pushes the budget up again: the rule
//! recovers on its own.

/// Observations per recompute.
pub const WINDOW: usize = 32;
/// Never spin less than this (µs-scale answers would otherwise always block).
pub const MIN_BUDGET_NS: u64 = 2_000;
/// The multiplier on the recent p90.
pub const K: u64 = 2;

/// Adaptive spin budget (see the module docs for the rule).
#[derive(Clone, Debug)]
pub struct SpinBudget {
    max_ns: u64,
    window: [u64; WINDOW],
    n: usize,
    budget_ns: u64,
}

impl SpinBudget {
    /// A budget that starts at (and never exceeds) `max_ns`.
    pub fn new(max_ns: u64) -> SpinBudget {
        SpinBudget {
            max_ns,
            window: [0; WINDOW],
            n: 0,
            budget_ns: max_ns,
        }
    }

    /// How long to spin before blocking, ns.
    #[inline]
    pub fn budget_ns(&self) -> u64 {
        self.budget_ns
    }

    /// The cap.
    pub fn max_ns(&self) -> u64 {
        self.max_ns
    }

    /// Record one wait; every [`WINDOW`] records, recompute the budget.
    #[inline]
    pub fn observe(&mut self, waited_ns: u64) {
        self.window[self.n] = waited_ns;
        self.n += 1;
        if self.n == WINDOW {
            self.n = 0;
            self.recompute();
        }
    }

    fn recompute(&mut self) {
        let mut w = self.window;
        w.sort_unstable();
        let p90 = w[(WINDOW * 9).div_ceil(10) - 1];
        self.budget_ns = p90
            .saturating_mul(K)
            .min(self.max_ns)
            .max(MIN_BUDGET_NS.min(self.max_ns));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feed(b: &mut SpinBudget, v: u64, n: usize) {
        for _ in 0..n {
            b.observe(v);
        }
    }

    #[test]
    fn starts_at_max_and_shrinks_to_k_times_p90() {
        let mut b = SpinBudget::new(50_000);
        assert_eq!(b.budget_ns(), 50_000);
        feed(&mut b, 3_000, WINDOW - 1);
        assert_eq!(
            b.budget_ns(),
            50_000,
            "no recompute before the window is full"
        );
        b.observe(3_000);
        assert_eq!(b.budget_ns(), 6_000);
    }

    #[test]
    fn p90_ignores_the_slowest_tenth() {
        let mut b = SpinBudget::new(100_000);
        // 29 fast, 3 slow (> 10 %? 3/32 = 9.4 %): p90 is still a fast one.
        feed(&mut b, 4_000, WINDOW - 3);
        feed(&mut b, 90_000, 3);
        assert_eq!(b.budget_ns(), 8_000);
        // 4 slow of 32 (12.5 %): p90 is a slow one, capped at max.
        feed(&mut b, 4_000, WINDOW - 4);
        feed(&mut b, 90_000, 4);
        assert_eq!(b.budget_ns(), 100_000);
    }

    #[test]
    fn capped_at_max_and_floored_at_min() {
        let mut b = SpinBudget::new(20_000);
        feed(&mut b, 1_000_000, WINDOW);
        assert_eq!(b.budget_ns(), 20_000);
        feed(&mut b, 10, WINDOW);
        assert_eq!(b.budget_ns(), MIN_BUDGET_NS);
        // A cap below the floor wins: never spin longer than asked.
        let mut z = SpinBudget::new(0);
        feed(&mut z, 10, WINDOW);
        assert_eq!(z.budget_ns(), 0);
    }

    #[test]
    fn recovers_after_slow_waits() {
        let mut b = SpinBudget::new(50_000);
        feed(&mut b, 45_000, WINDOW);
        assert_eq!(b.budget_ns(), 50_000);
        feed(&mut b, 2_500, WINDOW);
        assert_eq!(b.budget_ns(), 5_000);
        assert_eq!(b.max_ns(), 50_000);
    }
}
