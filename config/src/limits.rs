//! The ranges every number from outside (the configuration, a command line) must be in, so that
//! each period, duration and deadline computed from it fits its integer type: no rate whose
//! period overflows a nanosecond count or rounds to zero, no duration whose end overflows the
//! clock.
//!
//! | what | range |
//! |---|---|
//! | a rate (`rate_hz`, `fast_rate_hz`, `--rate`, ...) | [`MIN_RATE_HZ`] … [`MAX_RATE_HZ`] |
//! | a duration (`--duration`) | more than 0, at most [`MAX_DURATION_S`] |
//! | publishers a health monitor watches | at most [`MAX_PUBLISHERS`] |

/// Slowest rate: one sample in 1000 s (a period of 1e12 ns).
pub const MIN_RATE_HZ: f64 = 1e-3;

/// Fastest rate: 100 kHz (a period of 10 µs), beyond any sensor or loop of this pipeline.
pub const MAX_RATE_HZ: f64 = 1e5;

/// Longest duration: about 31.7 years. Its nanoseconds (1e18) added to any `CLOCK_MONOTONIC`
/// reading stay far below `u64::MAX` (1.8e19).
pub const MAX_DURATION_S: f64 = 1e9;

/// Publishers one health report can carry (`shm_types::MAX_HEALTH_ENTRIES`): a configuration
/// whose health monitor would watch more is refused, rather than have some silently unwatched.
pub const MAX_PUBLISHERS: usize = shm_types::MAX_HEALTH_ENTRIES;

/// Largest configuration or trajectory script read: real ones are a few kilobytes, and a path
/// to something endless (`/dev/zero`) must not fill the memory.
pub const MAX_FILE_BYTES: u64 = 4 * 1024 * 1024;

/// Reads the text file at `path`, refusing one larger than [`MAX_FILE_BYTES`] before it is in
/// memory.
pub(crate) fn read_text(path: &std::path::Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {MAX_FILE_BYTES} bytes"),
        ));
    }
    Ok(text)
}

/// `x` as a person would write it back: `1e300`, not 301 digits.
pub fn show(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// The error text of a rate out of range.
pub fn rate_rule() -> String {
    format!("rate must be a positive number of hertz, from {MIN_RATE_HZ} to {MAX_RATE_HZ}")
}

/// Whether `rate_hz` is in [`MIN_RATE_HZ`] … [`MAX_RATE_HZ`] (NaN is not).
pub fn is_rate(rate_hz: f64) -> bool {
    (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&rate_hz)
}

/// Whether `seconds` is a usable duration: finite, more than 0, at most [`MAX_DURATION_S`].
pub fn is_duration(seconds: f64) -> bool {
    seconds > 0.0 && seconds <= MAX_DURATION_S
}

/// The error text of a duration out of range.
pub fn duration_rule() -> String {
    format!("must be a number of seconds above 0 and at most {MAX_DURATION_S:e}")
}

/// A `--duration` argument (clap's `value_parser`): seconds in range.
pub fn duration_arg(text: &str) -> Result<f64, String> {
    let seconds: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number of seconds"))?;
    if !is_duration(seconds) {
        return Err(format!("{}: {}", show(seconds), duration_rule()));
    }
    Ok(seconds)
}

/// A rate argument (clap's `value_parser`): hertz in range.
pub fn rate_arg(text: &str) -> Result<f64, String> {
    let rate: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number of hertz"))?;
    if !is_rate(rate) {
        return Err(format!("{}: {}", show(rate), rate_rule()));
    }
    Ok(rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates() {
        for ok in [1e-3, 1.0, 200.0, 1e5] {
            assert!(is_rate(ok), "{ok}");
        }
        for bad in [
            1e-11,
            1e-300,
            1e300,
            0.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            1.0001e5,
        ] {
            assert!(!is_rate(bad), "{bad}");
        }
        // The extremes' periods fit a nanosecond count and do not round to zero.
        assert!((1e9 / MIN_RATE_HZ) < u64::MAX as f64 / 1e6);
        assert!((1e9 / MAX_RATE_HZ).round() >= 1.0);
    }

    #[test]
    fn durations() {
        assert_eq!(duration_arg("3"), Ok(3.0));
        assert_eq!(duration_arg("1e9"), Ok(1e9));
        for bad in ["1e300", "0", "-1", "nan", "inf", "x", ""] {
            assert!(duration_arg(bad).is_err(), "{bad}");
        }
        // The longest duration's end stays far inside the clock's range.
        assert!(MAX_DURATION_S * 1e9 * 10.0 < u64::MAX as f64);
        assert!(rate_arg("1e-300")
            .unwrap_err()
            .contains("from 0.001 to 100000"));
    }
}
