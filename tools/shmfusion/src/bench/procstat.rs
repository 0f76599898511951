//! CPU time and peak memory of a running process, from `/proc/{pid}/stat` and `/proc/{pid}/status`.
//! Read by hand: the fields are two numbers each, and the crates that parse all of `/proc` bring
//! far more than that.

use std::time::Instant;

/// CPU ticks (user + system) the process has used, or `None` when it is gone.
pub fn cpu_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // "pid (comm) state ppid ...": comm may hold spaces, so fields count from the last ')'.
    let (_, tail) = stat.rsplit_once(')')?;
    let mut fields = tail.split_whitespace();
    // After ')': state(0) ppid pgrp session tty_nr tpgid flags minflt cminflt majflt cmajflt
    // utime(11) stime(12).
    let utime: u64 = fields.nth(11)?.parse().ok()?;
    let stime: u64 = fields.next()?.parse().ok()?;
    Some(utime + stime)
}

/// The process's peak resident set size (VmHWM), KiB.
pub fn max_rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

fn ticks_per_second() -> f64 {
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    if hz > 0 {
        hz as f64
    } else {
        100.0
    }
}

/// CPU use of one process over a window, sampled by pid while it runs.
#[derive(Debug, Clone)]
pub struct Usage {
    pub name: String,
    pub pid: u32,
    first: Option<(u64, Instant)>,
    last: Option<(u64, Instant)>,
    pub max_rss_kib: Option<u64>,
}

impl Usage {
    pub fn new(name: &str, pid: u32) -> Self {
        let mut usage = Self {
            name: name.to_string(),
            pid,
            first: None,
            last: None,
            max_rss_kib: None,
        };
        usage.sample();
        usage
    }

    /// Takes a reading; the first one opens the window, every later one extends it.
    pub fn sample(&mut self) {
        if let Some(ticks) = cpu_ticks(self.pid) {
            let reading = (ticks, Instant::now());
            self.first.get_or_insert(reading);
            self.last = Some(reading);
        }
        if let Some(rss) = max_rss_kib(self.pid) {
            self.max_rss_kib = Some(self.max_rss_kib.map_or(rss, |m| m.max(rss)));
        }
    }

    /// Percent of one core used over the window (100 = one core busy all the time).
    pub fn cpu_percent(&self) -> Option<f64> {
        let ((t0, at0), (t1, at1)) = (self.first?, self.last?);
        let wall = at1.duration_since(at0).as_secs_f64();
        (wall > 0.0).then(|| (t1 - t0) as f64 / ticks_per_second() / wall * 100.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_process_has_cpu_time_and_memory() {
        let pid = std::process::id();
        assert!(cpu_ticks(pid).is_some());
        assert!(max_rss_kib(pid).is_some_and(|kib| kib > 0));
        let mut usage = Usage::new("me", pid);
        let start = Instant::now();
        while start.elapsed().as_millis() < 300 {
            std::hint::black_box(0u64.wrapping_add(1));
        }
        usage.sample();
        // Busy for 300 ms: well above zero, and no more than this process's threads can use.
        let cpu = usage.cpu_percent().unwrap();
        assert!(cpu > 10.0 && cpu < 250.0, "{cpu}");
        assert!(cpu_ticks(u32::MAX).is_none());
    }
}
