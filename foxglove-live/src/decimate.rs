//! Per-channel decimation: at most one message per period of the message's own clock.

/// Passes a message when at least `period_ns` passed since the last one it passed (on
/// the clock the caller stamps messages with). Period 0 passes everything.
#[derive(Clone, Copy, Debug)]
pub struct Decimator {
    period_ns: u64,
    last: Option<u64>,
}

impl Decimator {
    pub fn new(period_ns: u64) -> Decimator {
        Decimator {
            period_ns,
            last: None,
        }
    }

    /// One period of a rate in Hz (0 or less: no decimation).
    pub fn at_hz(hz: f64) -> Decimator {
        let period = if hz > 0.0 { (1e9 / hz) as u64 } else { 0 };
        Decimator::new(period)
    }

    /// Whether a message stamped `t_ns` goes out; if so, the next one waits a period.
    /// A clock that went back (a new plant run) starts over.
    pub fn due(&mut self, t_ns: u64) -> bool {
        let pass = match self.last {
            None => true,
            Some(last) => t_ns < last || t_ns - last >= self.period_ns,
        };
        if pass {
            self.last = Some(t_ns);
        }
        pass
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_1khz_stream_leaves_at_50_hz_and_period_zero_passes_all() {
        let mut d = Decimator::at_hz(50.0);
        let passed: Vec<u64> = (0..1000u64)
            .map(|k| k * 1_000_000)
            .filter(|&t| d.due(t))
            .collect();
        assert_eq!(passed.len(), 50);
        assert!(passed.windows(2).all(|w| w[1] - w[0] == 20_000_000));
        let mut all = Decimator::new(0);
        assert_eq!((0..10).filter(|&t| all.due(t)).count(), 10);
    }

    #[test]
    fn a_clock_that_goes_back_starts_over() {
        let mut d = Decimator::new(100);
        assert!(d.due(1000));
        assert!(!d.due(1050));
        assert!(d.due(10));
        assert!(!d.due(60));
    }
}
