//! `CLOCK_MONOTONIC` in nanoseconds: the one time base of every header.
//!
//! `std::time::Instant` uses the same clock on Linux but hides its value, and headers must carry
//! the raw nanoseconds so that other processes can compare them; hence the direct calls.

/// Nanoseconds of `CLOCK_MONOTONIC`.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_MONOTONIC always exists on
    // Linux, so the call cannot fail.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until `CLOCK_MONOTONIC` reaches `deadline_ns` (an absolute time, so sleeping never adds
/// drift). Returns early, with `false`, when a signal interrupts the sleep.
pub fn sleep_until_ns(deadline_ns: u64) -> bool {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: plain syscall with a valid timespec; the remainder pointer may be null with
    // TIMER_ABSTIME.
    let rc = unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            core::ptr::null_mut(),
        )
    };
    rc == 0
}

/// Asks the kernel to wake this process's timed sleeps on time: by default Linux may defer a
/// timer by up to 50 µs (the "timer slack") to batch wake-ups, which shows up directly as tick
/// jitter in a fixed-rate loop (it was half of the fusion daemon's jitter budget). One
/// nanosecond is the smallest slack a normal task can have; it costs no extra wake-ups, since
/// each deadline is one wake-up either way. Every process sets it at start-up
/// (`shmfusion_process::run`), before it starts any thread.
pub fn use_fine_timer_slack() {
    // SAFETY: PR_SET_TIMERSLACK takes a plain integer and affects only the calling thread (and
    // the threads it creates afterwards).
    let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) };
    if rc != 0 {
        tracing::debug!(
            "cannot set the timer slack: {}",
            std::io::Error::last_os_error()
        );
    }
}

/// Seconds as a float between two monotonic times; for people and for estimators' dt.
pub fn seconds_between(earlier_ns: u64, later_ns: u64) -> f64 {
    (later_ns as i128 - earlier_ns as i128) as f64 * 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_time_advances_and_sleep_reaches_its_deadline() {
        let start = monotonic_ns();
        let deadline = start + 2_000_000;
        while !sleep_until_ns(deadline) {}
        assert!(monotonic_ns() >= deadline);
        assert!((seconds_between(start, deadline) - 0.002).abs() < 1e-12);
        assert!(seconds_between(deadline, start) < 0.0);
    }
}
