//! Real-time knobs: CPU pinning, SCHED_FIFO, locked memory. Each is best effort:
//! where the OS refuses, the process says so in one line and carries on.

/// Pin the calling thread to CPU `cpu`.
pub fn pin_to_cpu(cpu: usize) -> Result<(), String> {
    // SAFETY: cpu_set_t is plain data; CPU_SET bounds are checked below.
    unsafe {
        let n = libc::sysconf(libc::_SC_NPROCESSORS_ONLN);
        if n > 0 && cpu >= n as usize {
            return Err(format!("--cpu {cpu}: this machine has CPUs 0..{}", n - 1));
        }
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(format!(
                "cannot pin to CPU {cpu}: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    Ok(())
}

/// Switch the calling thread to SCHED_FIFO at `prio` (1..=99).
pub fn set_fifo(prio: i32) -> Result<(), String> {
    if !(1..=99).contains(&prio) {
        return Err(format!("--fifo {prio}: priority must be 1..=99"));
    }
    let param = libc::sched_param {
        sched_priority: prio,
    };
    // SAFETY: valid sched_param pointer.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        return Err(format!(
            "SCHED_FIFO {prio} not permitted: {}",
            std::io::Error::last_os_error()
        ));
    }
    Ok(())
}

/// Set the niceness of the calling thread (Linux: `setpriority` on thread id 0 applies
/// to this thread only, and threads it starts inherit it). Observers — monitors, the
/// plant's monitor tap — use it to yield a contended CPU to the loop.
pub fn set_nice(nice: i32) -> Result<(), String> {
    // SAFETY: setpriority has no memory-safety preconditions.
    if unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, nice) } != 0 {
        return Err(format!(
            "cannot set niceness {nice}: {}",
            std::io::Error::last_os_error()
        ));
    }
    Ok(())
}

/// Lock current and future pages in RAM (no page faults in the loop).
pub fn lock_memory() -> Result<(), String> {
    // SAFETY: mlockall has no memory-safety preconditions.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(format!(
            "mlockall failed: {}",
            std::io::Error::last_os_error()
        ));
    }
    Ok(())
}

/// Make the calling thread's timed sleeps wake at their deadline, not up to the
/// default 50 µs of timer slack later (the kernel may batch a normal thread's timer
/// expiries within its slack; SCHED_FIFO threads have none). A paced loop's wake-up
/// margin would otherwise have to cover the slack too, as spin.
pub fn no_timer_slack() -> Result<(), String> {
    // SAFETY: PR_SET_TIMERSLACK takes an integer and touches no memory of ours.
    if unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) } != 0 {
        return Err(format!(
            "cannot set the timer slack: {}",
            std::io::Error::last_os_error()
        ));
    }
    Ok(())
}

/// Apply the requested knobs, printing a one-line warning for each that failed; and
/// always [`no_timer_slack`] (the loop roles call this on their loop thread).
pub fn apply(role: &str, cpu: Option<usize>, fifo: Option<i32>, mlock: bool) {
    if let Err(e) = no_timer_slack() {
        crate::say!("{role}: warning: {e}");
    }
    if let Some(c) = cpu {
        if let Err(e) = pin_to_cpu(c) {
            crate::say!("{role}: warning: {e}");
        }
    }
    if let Some(p) = fifo {
        if let Err(e) = set_fifo(p) {
            crate::say!("{role}: warning: {e}");
        }
    }
    if mlock {
        if let Err(e) = lock_memory() {
            crate::say!("{role}: warning: {e}");
        }
    }
}
