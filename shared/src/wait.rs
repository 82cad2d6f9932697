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

/// Overshoots per recompute of the [`WakeMargin`].
pub const MARGIN_WINDOW: usize = 256;
/// The order statistic the margin covers: the `MARGIN_RANK`-th largest overshoot of
/// the window (2nd of 256: ≈ p99.5), so the wake-up p99 is on time while the worst
/// sleep of a window may still come late. (The 3rd, ≈ p99, left the p99 itself at the
/// edge: a quick bench under load gave a median wake ratio of 0.17.)
pub const MARGIN_RANK: usize = 2;
/// Never a margin below this: the spin must at least cover reading the clock and the
/// overshoot's own jitter on a quiet machine.
pub const MARGIN_MIN_NS: u64 = 5_000;
/// Added to the covered overshoot (plus 1/8 of it): headroom for a window that
/// happened to be quieter than the next.
pub const MARGIN_SLACK_NS: u64 = 2_000;

/// A paced loop's wake-up margin: it sleeps (`clock_nanosleep`, absolute) until
/// `margin` before its tick, then spins to the tick. Too small a margin and the sleep's
/// overshoot makes the tick late (what plain `clock_nanosleep` suffers); too large and
/// the spin burns the core. This machine's overshoot (woke − asked) varies with its
/// load (≈ 20–60 µs quiet, hundreds of µs in a VM whose vCPU the host descheduled), so
/// the margin is measured, not fixed.
///
/// **Rule.** Keep the last [`MARGIN_WINDOW`] overshoots; after every window the margin
/// becomes `clamp(o + o/8 + MARGIN_SLACK_NS, MARGIN_MIN_NS, cap)` with `o` the
/// [`MARGIN_RANK`]-th largest overshoot of the window. Until the first window is full
/// the margin is the cap (the safe side). An overshoot beyond the current margin (a
/// late tick) raises the margin at once to cover it (capped), so a machine that became
/// loaded is followed within one tick; the recompute lowers it again when the window
/// shows that was a one-off.
///
/// **Budgeted rule** ([`WakeMargin::budgeted`], the hybrid wait's): the same window,
/// but the margin is the largest one whose *expected spin* over the window,
/// `(1/N) Σ max(0, m − oᵢ)`, stays within a CPU budget per wake-up (and never above
/// what the rule above would pick): on a machine whose overshoot tail is long, the
/// margin covers the overshoots it can afford and the rest come late. It starts at
/// the budget (a spin of at most the budget per wake-up) and is not raised by a late
/// wake-up: raising it at once would spend the budget of a whole window on one outlier.
#[derive(Clone, Debug)]
pub struct WakeMargin {
    cap_ns: u64,
    /// Expected spin per wake-up the margin may cost, ns (`None`: cover the tail).
    budget_ns: Option<u64>,
    window: [u64; MARGIN_WINDOW],
    n: usize,
    margin_ns: u64,
}

impl WakeMargin {
    /// A margin that starts at (and never exceeds) `cap_ns`.
    pub fn new(cap_ns: u64) -> WakeMargin {
        WakeMargin {
            cap_ns,
            budget_ns: None,
            window: [0; MARGIN_WINDOW],
            n: 0,
            margin_ns: cap_ns,
        }
    }

    /// A margin whose expected spin per wake-up stays within `budget_ns` (never above
    /// `cap_ns`); it starts at the budget.
    pub fn budgeted(cap_ns: u64, budget_ns: u64) -> WakeMargin {
        WakeMargin {
            budget_ns: Some(budget_ns),
            margin_ns: budget_ns.min(cap_ns),
            ..WakeMargin::new(cap_ns)
        }
    }

    /// The CPU budget per wake-up, ns, if this margin has one.
    pub fn budget_ns(&self) -> Option<u64> {
        self.budget_ns
    }

    /// How long before the tick to stop sleeping, ns.
    #[inline]
    pub fn margin_ns(&self) -> u64 {
        self.margin_ns
    }

    /// The cap.
    pub fn cap_ns(&self) -> u64 {
        self.cap_ns
    }

    /// Record one sleep's overshoot (woke − asked, ns).
    #[inline]
    pub fn observe(&mut self, overshoot_ns: u64) {
        self.window[self.n] = overshoot_ns;
        self.n += 1;
        if overshoot_ns > self.margin_ns && self.budget_ns.is_none() {
            self.margin_ns = Self::cover(overshoot_ns).min(self.cap_ns);
        }
        if self.n == MARGIN_WINDOW {
            self.n = 0;
            let mut w = self.window;
            w.sort_unstable();
            let tail = Self::cover(w[MARGIN_WINDOW - MARGIN_RANK]).max(MARGIN_MIN_NS);
            self.margin_ns = match self.budget_ns {
                None => tail,
                Some(b) => tail.min(affordable_margin(&w, b)).max(MARGIN_MIN_NS.min(b)),
            }
            .min(self.cap_ns);
        }
    }

    fn cover(o: u64) -> u64 {
        o.saturating_add(o / 8).saturating_add(MARGIN_SLACK_NS)
    }
}

/// The largest margin `m` whose mean spin over the `sorted` (ascending) overshoots,
/// `S(m) = (1/N) Σ max(0, m − oᵢ)`, is at most `budget_ns`. `S` is continuous,
/// increasing and linear between two overshoots: with the `k` smallest below `m`,
/// `S(m) = (k·m − Σ_{i<k} oᵢ) / N`, so `S(m) = budget` at `m = (N·budget + Σ_{i<k} oᵢ) / k`;
/// the answer is the first `k` whose solution lies at or below the `k+1`-th overshoot.
/// A zero budget is a zero margin.
pub fn affordable_margin(sorted: &[u64], budget_ns: u64) -> u64 {
    let n = sorted.len() as u64;
    if n == 0 || budget_ns == 0 {
        // A zero budget means never spin, even where no overshoot was smaller.
        return budget_ns;
    }
    let total = n.saturating_mul(budget_ns);
    let mut below = 0u64;
    for (k, &o) in sorted.iter().enumerate() {
        below = below.saturating_add(o);
        let m = total.saturating_add(below) / (k as u64 + 1);
        match sorted.get(k + 1) {
            Some(&next) if m > next => continue,
            _ => return m,
        }
    }
    unreachable!("the last overshoot always returns")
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

    fn overshoots(m: &mut WakeMargin, v: u64, n: usize) {
        for _ in 0..n {
            m.observe(v);
        }
    }

    #[test]
    fn margin_starts_at_the_cap_and_settles_on_the_covered_overshoot() {
        let mut m = WakeMargin::new(500_000);
        assert_eq!(m.margin_ns(), 500_000);
        overshoots(&mut m, 40_000, MARGIN_WINDOW - 1);
        assert_eq!(
            m.margin_ns(),
            500_000,
            "no recompute before the window is full"
        );
        m.observe(40_000);
        assert_eq!(m.margin_ns(), 40_000 + 5_000 + MARGIN_SLACK_NS);
        assert_eq!(m.cap_ns(), 500_000);
    }

    #[test]
    fn margin_covers_all_but_the_worst_of_the_window() {
        let mut m = WakeMargin::new(1_000_000);
        // One rare outlier per window is left to come late; a second is covered.
        overshoots(&mut m, 30_000, MARGIN_WINDOW - 1);
        overshoots(&mut m, 400_000, 1);
        assert_eq!(m.margin_ns(), 30_000 + 3_750 + MARGIN_SLACK_NS);
        overshoots(&mut m, 30_000, MARGIN_WINDOW - 2);
        overshoots(&mut m, 400_000, 2);
        assert_eq!(m.margin_ns(), 400_000 + 50_000 + MARGIN_SLACK_NS);
    }

    #[test]
    fn a_late_tick_raises_the_margin_at_once_and_the_window_lowers_it() {
        let mut m = WakeMargin::new(300_000);
        overshoots(&mut m, 20_000, MARGIN_WINDOW);
        let quiet = m.margin_ns();
        assert_eq!(quiet, 20_000 + 2_500 + MARGIN_SLACK_NS);
        m.observe(100_000); // beyond the margin: the tick came late
        assert_eq!(m.margin_ns(), 100_000 + 12_500 + MARGIN_SLACK_NS);
        overshoots(&mut m, 20_000, MARGIN_WINDOW - 1);
        assert_eq!(m.margin_ns(), quiet, "a one-off: back to the quiet margin");
        m.observe(1_000_000); // beyond even the cap
        assert_eq!(m.margin_ns(), 300_000);
    }

    #[test]
    fn margin_floor_and_a_cap_below_it() {
        let mut m = WakeMargin::new(200_000);
        overshoots(&mut m, 100, MARGIN_WINDOW);
        assert_eq!(m.margin_ns(), MARGIN_MIN_NS);
        // A cap below the floor wins (`--spin-margin-us 0`: never spin before a tick).
        let mut z = WakeMargin::new(0);
        overshoots(&mut z, 50_000, MARGIN_WINDOW);
        assert_eq!(z.margin_ns(), 0);
    }

    #[test]
    fn affordable_margin_spends_exactly_the_budget() {
        // Spin of a margin over a set of overshoots, the quantity being budgeted.
        let spin = |o: &[u64], m: u64| {
            o.iter().map(|&x| m.saturating_sub(x)).sum::<u64>() / o.len() as u64
        };
        // All equal: every wake-up spins m − o, so m = o + budget.
        assert_eq!(affordable_margin(&[40_000; 8], 10_000), 50_000);
        // Half at 20 µs, half at 300 µs: covering the slow half would cost ≥ 140 µs a
        // wake-up; a 10 µs budget covers the fast half by 20 µs (spin ½·20 = 10).
        let o = [20_000, 20_000, 300_000, 300_000];
        let m = affordable_margin(&o, 10_000);
        assert_eq!(m, 40_000);
        assert_eq!(spin(&o, m), 10_000);
        // A budget big enough to reach past the slow ones: (4·200 + 640) / 4 = 360 µs.
        assert_eq!(affordable_margin(&o, 200_000), 360_000);
        assert_eq!(spin(&o, 360_000), 200_000);
        // A tiny budget spins only below the smallest overshoot; none, never.
        assert_eq!(affordable_margin(&o, 1), 20_002);
        assert_eq!(affordable_margin(&o, 0), 0);
        assert_eq!(affordable_margin(&[], 7), 7);
    }

    #[test]
    fn budgeted_margin_starts_at_the_budget_and_trades_the_tail_for_cpu() {
        let mut m = WakeMargin::budgeted(500_000, 30_000);
        assert_eq!(m.margin_ns(), 30_000);
        assert_eq!(m.budget_ns(), Some(30_000));
        // 90 % of sleeps overshoot by 40 µs, 10 % by 400 µs: the tail rule would spin
        // ≈ 400 µs a tick; the budget covers the 40 µs ones by 33 µs (0.9·33.3 = 30).
        overshoots(&mut m, 40_000, MARGIN_WINDOW - 26);
        m.observe(450_000); // a late wake-up does not raise a budgeted margin
        assert_eq!(m.margin_ns(), 30_000);
        overshoots(&mut m, 400_000, 25);
        let got = m.margin_ns();
        let mut w = [40_000u64; MARGIN_WINDOW];
        w[MARGIN_WINDOW - 26..].fill(400_000);
        w[MARGIN_WINDOW - 1] = 450_000;
        assert_eq!(got, affordable_margin(&w, 30_000));
        assert!((73_000..74_000).contains(&got), "{got}");
        // The unbudgeted rule on the same window covers the tail.
        let mut t = WakeMargin::new(500_000);
        for &o in &w {
            t.observe(o);
        }
        assert_eq!(t.margin_ns(), 400_000 + 50_000 + MARGIN_SLACK_NS);
    }

    #[test]
    fn budgeted_margin_never_exceeds_the_tail_rule_or_the_cap() {
        // A quiet machine: the tail rule's margin is cheaper than the budget allows.
        let mut m = WakeMargin::budgeted(500_000, 200_000);
        overshoots(&mut m, 10_000, MARGIN_WINDOW);
        assert_eq!(m.margin_ns(), 10_000 + 1_250 + MARGIN_SLACK_NS);
        let mut c = WakeMargin::budgeted(50_000, 200_000);
        assert_eq!(c.margin_ns(), 50_000, "starts at min(budget, cap)");
        overshoots(&mut c, 100_000, MARGIN_WINDOW);
        assert_eq!(c.margin_ns(), 50_000);
        let mut z = WakeMargin::budgeted(500_000, 0);
        overshoots(&mut z, 50_000, MARGIN_WINDOW);
        assert_eq!(z.margin_ns(), 0, "a zero budget never spins");
    }
}
