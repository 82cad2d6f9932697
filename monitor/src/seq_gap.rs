//! Counting lost samples from sequence numbers.

/// Tracks one stream's sequence numbers: gaps are lost samples; a new run id or a
/// jump backwards restarts the count (a restarted publisher).
#[derive(Clone, Debug, Default)]
pub struct SeqGap {
    run: u64,
    last: Option<u64>,
    pub received: u64,
    pub lost: u64,
}

impl SeqGap {
    /// Count one sample; returns how many were missing just before it (0: none).
    pub fn observe(&mut self, run: u64, seq: u64) -> u64 {
        self.received += 1;
        if run != self.run {
            self.run = run;
            self.last = Some(seq);
            return 0;
        }
        let missing = match self.last {
            Some(l) if seq > l => seq - l - 1,
            // A repeated seq (the plant re-sends while waiting) is not a loss.
            _ => 0,
        };
        self.lost += missing;
        self.last = Some(self.last.map_or(seq, |l| l.max(seq)));
        missing
    }

    /// True if `seq` of `run` would be a sample not seen before (not a repeat).
    pub fn is_new(&self, run: u64, seq: u64) -> bool {
        run != self.run || self.last.is_none_or(|l| seq > l)
    }

    /// The highest seq seen of the current run.
    pub fn last(&self) -> Option<u64> {
        self.last
    }

    pub fn run(&self) -> u64 {
        self.run
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_count_repeats_and_restarts_do_not() {
        let mut g = SeqGap::default();
        for s in [0, 1, 2, 2, 3, 7, 8] {
            g.observe(1, s);
        }
        assert_eq!(g.lost, 3); // 4, 5, 6
        g.observe(2, 0); // new run
        g.observe(2, 1);
        assert_eq!(g.lost, 3);
        assert_eq!(g.received, 9);
    }
}
