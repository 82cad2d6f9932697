//! CPU cost of a role: its process's user + system time (all threads, from
//! `getrusage(RUSAGE_SELF)`) per second of wall time, as a percent of one core.
//! Read twice per run (start and end), never in the loop.

use crate::clock::now_ns;

/// User + system CPU time of this process so far, ns.
pub fn process_cpu_ns() -> u64 {
    // SAFETY: an all-zero rusage is a valid value; getrusage only writes into it.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: valid pointer to a writable rusage; RUSAGE_SELF always exists.
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) } != 0 {
        return 0;
    }
    let tv = |t: libc::timeval| t.tv_sec as u64 * 1_000_000_000 + t.tv_usec as u64 * 1_000;
    tv(ru.ru_utime) + tv(ru.ru_stime)
}

/// CPU time of the calling thread so far, ns (`CLOCK_THREAD_CPUTIME_ID`: a system
/// call, so for the end of a run, not for the loop).
pub fn thread_cpu_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid, writable timespec; the thread CPU clock always exists on Linux.
    if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } != 0 {
        return 0;
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// CPU and wall time at a start point.
#[derive(Clone, Copy, Debug)]
pub struct CpuMeter {
    cpu0: u64,
    wall0: u64,
}

impl CpuMeter {
    pub fn start() -> CpuMeter {
        CpuMeter {
            cpu0: process_cpu_ns(),
            wall0: now_ns(),
        }
    }

    /// When the meter started (monotonic ns).
    pub fn wall0(&self) -> u64 {
        self.wall0
    }

    /// CPU time since the start per wall second, % of one core (0 if no time passed).
    pub fn pct(&self) -> f64 {
        pct_of(
            process_cpu_ns().saturating_sub(self.cpu0),
            now_ns().saturating_sub(self.wall0),
        )
    }
}

/// `cpu_ns` over `wall_ns` as a percent of one core.
pub fn pct_of(cpu_ns: u64, wall_ns: u64) -> f64 {
    if wall_ns == 0 {
        return 0.0;
    }
    100.0 * cpu_ns as f64 / wall_ns as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pct_arithmetic() {
        assert_eq!(pct_of(0, 0), 0.0);
        assert_eq!(pct_of(250, 1000), 25.0);
        assert_eq!(pct_of(2000, 1000), 200.0);
    }

    #[test]
    fn busy_work_shows_up_and_sleep_does_not() {
        let m = CpuMeter::start();
        let t = now_ns();
        let mut x = 0u64;
        while now_ns() - t < 30_000_000 {
            x = x.wrapping_add(std::hint::black_box(1));
        }
        std::hint::black_box(x);
        let busy = m.pct();
        assert!(busy > 20.0, "30 ms of spinning read as {busy} % of a core");
        let m = CpuMeter::start();
        std::thread::sleep(std::time::Duration::from_millis(50));
        let idle = m.pct();
        assert!(
            idle < busy,
            "sleeping ({idle} %) cost more than spinning ({busy} %)"
        );
    }
}
