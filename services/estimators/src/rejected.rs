//! Why an estimator refused an input. Every filter checks its input before it touches its state,
//! so a refused input leaves the filter exactly as it was.

/// An input a filter refused; the filter's state is unchanged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejected {
    #[error("{what} is not finite")]
    NotFinite { what: &'static str },
    #[error("{what} = {value} is outside the plausible range (limit {limit})")]
    OutOfRange {
        what: &'static str,
        value: f64,
        limit: f64,
    },
    #[error("time step {dt_s} s is not in (0, {max_s}] s")]
    BadStep { dt_s: f64, max_s: f64 },
    #[error("{what}: innovation {nis:.1} (normalised, squared) exceeds the gate {gate:.1}")]
    Innovation {
        what: &'static str,
        nis: f64,
        gate: f64,
    },
    #[error("{what}: the innovation covariance is not positive definite")]
    SingularInnovation { what: &'static str },
    #[error("{what} is not physically possible")]
    Implausible { what: &'static str },
    #[error("no echo: the counter ran to its end ({count} periods)")]
    NoEcho { count: u64 },
}

/// `Ok` when every value is finite, else [`Rejected::NotFinite`] naming `what`.
pub fn finite<'a>(
    what: &'static str,
    values: impl IntoIterator<Item = &'a f64>,
) -> Result<(), Rejected> {
    if values.into_iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Rejected::NotFinite { what })
    }
}

/// `Ok` when every value is finite and at most `limit` in magnitude.
pub fn bounded<'a>(
    what: &'static str,
    values: impl IntoIterator<Item = &'a f64>,
    limit: f64,
) -> Result<(), Rejected> {
    for &value in values {
        if !value.is_finite() {
            return Err(Rejected::NotFinite { what });
        }
        if value.abs() > limit {
            return Err(Rejected::OutOfRange { what, value, limit });
        }
    }
    Ok(())
}

/// `Ok` when `dt_s` is a usable step: finite, positive and at most `max_s`.
pub fn step(dt_s: f64, max_s: f64) -> Result<(), Rejected> {
    if dt_s.is_finite() && dt_s > 0.0 && dt_s <= max_s {
        Ok(())
    } else {
        Err(Rejected::BadStep { dt_s, max_s })
    }
}

/// [`step`] for a filter that integrates over its steps: a gap (a finite step longer than
/// `max_s`) also calls `reset`, because the state no longer follows the body and must start
/// again from the next sample.
pub fn step_or_reset(dt_s: f64, max_s: f64, reset: impl FnOnce()) -> Result<(), Rejected> {
    let checked = step(dt_s, max_s);
    if checked.is_err() && dt_s.is_finite() && dt_s > max_s {
        reset();
    }
    checked
}
