//! `CLOCK_MONOTONIC` time in nanoseconds, shared by all processes on one host
//! (docs/design.md §3: never the wall clock on the wire), and absolute-deadline sleeping.

/// Nanoseconds since an arbitrary boot-time origin, identical across processes.
#[inline]
pub fn now_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleep until the absolute monotonic time `t_ns` (no drift from relative sleeps).
/// Returns immediately if `t_ns` is in the past. Retries on EINTR.
pub fn sleep_until_ns(t_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (t_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (t_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: valid timespec pointer; a null remainder is allowed with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

/// What [`sleep_then_spin_until`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Woke {
    /// The wake time: the first clock read ≥ the deadline.
    pub at_ns: u64,
    /// How late the sleep itself woke (woke − asked), ns; `None` if it did not sleep
    /// (already within the margin). What a wake-up margin must cover.
    pub overshoot_ns: Option<u64>,
    /// How long it spun after the sleep (or without one) until the deadline, ns: the
    /// CPU the margin cost this time.
    pub spun_ns: u64,
}

/// Sleep until shortly before `t_ns` (by `margin_ns`), then spin until `t_ns`.
/// The sleep absorbs most of the wait cheaply; the spin removes the wake-up latency
/// of the scheduler from the deadline.
pub fn sleep_then_spin_until(t_ns: u64, margin_ns: u64) -> Woke {
    let mut overshoot_ns = None;
    let mut spin_from = now_ns();
    if t_ns > margin_ns {
        let coarse = t_ns - margin_ns;
        if spin_from < coarse {
            sleep_until_ns(coarse);
            spin_from = now_ns();
            overshoot_ns = Some(spin_from.saturating_sub(coarse));
        }
    }
    loop {
        let n = now_ns();
        if n >= t_ns {
            return Woke {
                at_ns: n,
                overshoot_ns,
                spun_ns: n.saturating_sub(spin_from),
            };
        }
        std::hint::spin_loop();
    }
}

/// Total steal time of all CPUs in nanoseconds from /proc/stat (the VM's hypervisor
/// took the vCPU away). `None` where /proc/stat is unreadable.
pub fn steal_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/stat").ok()?;
    let line = text.lines().find(|l| l.starts_with("cpu "))?;
    // cpu user nice system idle iowait irq softirq steal ...
    let steal_ticks: u64 = line.split_whitespace().nth(8)?.parse().ok()?;
    // SAFETY: sysconf is always safe to call.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    let hz = if hz > 0 { hz as u64 } else { 100 };
    Some(steal_ticks * 1_000_000_000 / hz)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_and_absolute_sleep_reaches_deadline() {
        let a = now_ns();
        let b = now_ns();
        assert!(b >= a);
        let target = now_ns() + 2_000_000;
        sleep_until_ns(target);
        assert!(
            now_ns() >= target,
            "absolute sleep woke before its deadline"
        );
        let target = now_ns() + 1_000_000;
        let w = sleep_then_spin_until(target, 200_000);
        assert!(w.at_ns >= target);
        assert!(
            w.overshoot_ns.is_some(),
            "1 ms ahead with a 0.2 ms margin: it slept"
        );
        // Inside the margin already: no sleep, so no overshoot to learn from.
        let target = now_ns() + 50_000;
        assert_eq!(sleep_then_spin_until(target, 200_000).overshoot_ns, None);
    }
}
