//! The few rules every process applies to the payloads, written once: when a publisher is
//! stale, when it floods, and what values are corrupt or implausible. The health monitor, the
//! fusion daemon and its engine, the controller and the readers all take them from here, so
//! they agree (they had drifted apart as copies: −90…90 °C against −60…85 °C).

/// A publisher silent for this many of its nominal periods is stale (the health monitor's
/// default; the fusion daemon, its engine and the controller use it as it is).
pub const STALE_AFTER_PERIODS: f64 = 3.0;

/// The shortest silence that counts as stale, ns: below it the scheduling jitter of a fast
/// publisher (a 200 Hz IMU's three periods are 15 ms) would make it flicker.
pub const MIN_STALE_NS: u64 = 50_000_000;

/// How long a publisher at `rate_hz` may stay silent before it is stale: `periods` nominal
/// periods, at least [`MIN_STALE_NS`].
pub fn stale_after_ns(rate_hz: f64, periods: f64) -> u64 {
    ((periods * 1e9 / rate_hz) as u64).max(MIN_STALE_NS)
}

/// [`stale_after_ns`] with [`STALE_AFTER_PERIODS`], in seconds (the engine's sample time).
pub fn stale_after_s(rate_hz: f64) -> f64 {
    stale_after_ns(rate_hz, STALE_AFTER_PERIODS) as f64 * 1e-9
}

/// The freshness of one publisher by the staleness rule, in sample time: stale when nothing
/// newer than its limit was accepted. Only a sample that is used makes it fresh (a stream of
/// corrupt samples is no more use than silence). The fusion daemon's inputs (wall-clock
/// arrival) and its engine (sample time, also in replay) keep one each.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Freshness {
    /// `None`: a publisher nobody expects, never stale.
    stale_after_ns: Option<u64>,
    newest_ns: Option<u64>,
    /// Whether the newest sample was refused or replaced.
    pub flagged: bool,
}

impl Freshness {
    /// A publisher at `rate_hz`, stale after [`STALE_AFTER_PERIODS`] (at least
    /// [`MIN_STALE_NS`]).
    pub fn new(rate_hz: f64) -> Self {
        Self::with_limit(Some(stale_after_ns(rate_hz, STALE_AFTER_PERIODS)))
    }

    /// A publisher stale after `stale_after_ns` of silence; `None` never is.
    pub fn with_limit(stale_after_ns: Option<u64>) -> Self {
        Freshness {
            stale_after_ns,
            ..Default::default()
        }
    }

    /// A sample of time `sample_ns` was used as it came.
    pub fn accepted(&mut self, sample_ns: u64) {
        self.newest_ns = Some(self.newest_ns.map_or(sample_ns, |t| t.max(sample_ns)));
        self.flagged = false;
    }

    /// A sample was used in place of a faulty one (a pre-filter's estimate): fresh, but
    /// flagged.
    pub fn replaced(&mut self, sample_ns: u64) {
        self.accepted(sample_ns);
        self.flagged = true;
    }

    /// A sample was refused.
    pub fn refused(&mut self) {
        self.flagged = true;
    }

    pub fn is_stale(&self, now_ns: u64) -> bool {
        match self.stale_after_ns {
            None => false,
            Some(limit) => self
                .newest_ns
                .is_none_or(|t| now_ns.saturating_sub(t) > limit),
        }
    }
}

/// A publisher faster than this multiple of its nominal rate is flooding: the health monitor
/// reports it, the fusion daemon's admission gate drops what is beyond it.
pub const FLOOD_FACTOR: f64 = 2.0;

/// A closed range of one quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub low: f64,
    pub high: f64,
}

impl Bounds {
    /// From −`limit` to `limit`.
    pub const fn symmetric(limit: f64) -> Self {
        Bounds {
            low: -limit,
            high: limit,
        }
    }

    /// Whether `x` is finite and inside.
    pub fn contains(&self, x: f64) -> bool {
        x.is_finite() && self.low <= x && x <= self.high
    }

    /// Whether every element is finite and inside.
    pub fn contains_all(&self, xs: &[f64]) -> bool {
        xs.iter().all(|x| self.contains(*x))
    }
}

/// The two severities of one quantity's limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// Outside: no sensor of its kind can have measured it, the sample is corrupt (the health
    /// monitor counts it, the daemon's admission refuses it).
    pub corrupt: Bounds,
    /// Outside: perhaps measured, but not by a working sensor on the robot and in the air the
    /// models are meant for; the engine rejects it before any estimator. Inside `corrupt`.
    pub plausible: Bounds,
}

impl Limit {
    const fn both(bounds: Bounds) -> Self {
        Limit {
            corrupt: bounds,
            plausible: bounds,
        }
    }
}

/// Standard gravity, m/s² (the unit of the accelerometers' ranges).
const G: f64 = 9.80665;

/// Specific force per axis, m/s²: the MPU-6050's widest range (±16 g) with 10 % margin.
pub const SPECIFIC_FORCE_M_S2: Limit = Limit::both(Bounds::symmetric(1.1 * 16.0 * G));
/// Angular rate per axis, rad/s: the MPU-6050's widest range (±2000 °/s) with 10 % margin.
pub const ANGULAR_RATE_RAD_S: Limit = Limit::both(Bounds::symmetric(
    1.1 * 2000.0 * core::f64::consts::PI / 180.0,
));
/// An IMU's die temperature, °C (a NaN means "not measured" and is no fault).
pub const DIE_TEMPERATURE_C: Limit = Limit::both(Bounds {
    low: -60.0,
    high: 150.0,
});
/// Magnetic field per axis, µT: Earth's field is 25–65 µT; ten times that is a fault.
pub const MAGNETIC_FIELD_UT: Limit = Limit::both(Bounds::symmetric(650.0));
/// Air temperature, °C: corrupt beyond the Earth's records with margin; implausible beyond
/// the range the speed-of-sound model is meant for.
pub const AIR_TEMPERATURE_C: Limit = Limit {
    corrupt: Bounds {
        low: -90.0,
        high: 90.0,
    },
    plausible: Bounds {
        low: -60.0,
        high: 85.0,
    },
};
/// Air pressure, Pa: from the Dead Sea to a high plateau, with margin.
pub const AIR_PRESSURE_PA: Limit = Limit::both(Bounds {
    low: 30_000.0,
    high: 120_000.0,
});
/// Relative humidity, %.
pub const HUMIDITY_PERCENT: Limit = Limit::both(Bounds {
    low: 0.0,
    high: 100.0,
});
/// The speed of sound a ranger converts with, m/s (−90…90 °C air is 260–410 m/s).
pub const SPEED_OF_SOUND_M_S: Limit = Limit::both(Bounds {
    low: 250.0,
    high: 450.0,
});
/// An ultrasonic range, m: corrupt beyond any ultrasonic ranger; implausible beyond the
/// longest range one measures in air.
pub const RANGE_M: Limit = Limit {
    corrupt: Bounds {
        low: 0.0,
        high: 100.0,
    },
    plausible: Bounds {
        low: 0.0,
        high: 20.0,
    },
};
/// A GNSS fix's ellipsoidal height, m: corrupt beyond an aircraft's; implausible for a ground
/// robot beyond the highest roads.
pub const GNSS_HEIGHT_M: Limit = Limit {
    corrupt: Bounds {
        low: -1_000.0,
        high: 20_000.0,
    },
    plausible: Bounds {
        low: -1_000.0,
        high: 10_000.0,
    },
};
/// A GNSS velocity per axis, m/s: corrupt beyond the receivers' export limit (1000 knots);
/// implausible for a ground robot beyond 100 m/s.
pub const GNSS_VELOCITY_M_S: Limit = Limit {
    corrupt: Bounds::symmetric(515.0),
    plausible: Bounds::symmetric(100.0),
};
/// A wheel's rim speed (and the body's forward speed), m/s: corrupt beyond what a wheel
/// encoder reports of any vehicle; implausible for a ground robot beyond 20 m/s.
pub const WHEEL_SPEED_M_S: Limit = Limit {
    corrupt: Bounds::symmetric(100.0),
    plausible: Bounds::symmetric(20.0),
};
/// The yaw rate from the wheels, rad/s: as the gyro's range.
pub const ODOMETRY_YAW_RATE_RAD_S: Limit = ANGULAR_RATE_RAD_S;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stale_after_three_periods_at_least_fifty_milliseconds() {
        assert_eq!(stale_after_ns(200.0, STALE_AFTER_PERIODS), MIN_STALE_NS);
        assert_eq!(stale_after_ns(5.0, STALE_AFTER_PERIODS), 600_000_000);
        assert!((stale_after_s(5.0) - 0.6).abs() < 1e-12);
    }

    #[test]
    fn only_used_samples_keep_a_publisher_fresh() {
        let mut f = Freshness::new(200.0);
        assert!(f.is_stale(0), "never heard from");
        f.accepted(1_000_000_000);
        assert!(!f.is_stale(1_000_000_000 + MIN_STALE_NS));
        f.refused();
        assert!(f.flagged);
        assert!(
            f.is_stale(1_000_000_001 + MIN_STALE_NS),
            "refusals do not refresh"
        );
        f.replaced(2_000_000_000);
        assert!(f.flagged && !f.is_stale(2_000_000_000));
        f.accepted(1_500_000_000);
        assert!(
            !f.flagged && !f.is_stale(2_000_000_000),
            "an older sample moves nothing back"
        );
        assert!(
            !Freshness::default().is_stale(u64::MAX),
            "not expected, never stale"
        );
    }

    #[test]
    fn plausible_ranges_lie_inside_the_corrupt_ones() {
        for limit in [
            SPECIFIC_FORCE_M_S2,
            ANGULAR_RATE_RAD_S,
            DIE_TEMPERATURE_C,
            MAGNETIC_FIELD_UT,
            AIR_TEMPERATURE_C,
            AIR_PRESSURE_PA,
            HUMIDITY_PERCENT,
            SPEED_OF_SOUND_M_S,
            RANGE_M,
            GNSS_HEIGHT_M,
            GNSS_VELOCITY_M_S,
            WHEEL_SPEED_M_S,
            ODOMETRY_YAW_RATE_RAD_S,
        ] {
            assert!(limit.corrupt.low <= limit.plausible.low, "{limit:?}");
            assert!(limit.plausible.high <= limit.corrupt.high, "{limit:?}");
            assert!(limit.plausible.low < limit.plausible.high, "{limit:?}");
        }
        assert!(!AIR_TEMPERATURE_C.plausible.contains(f64::NAN));
        assert!(AIR_TEMPERATURE_C.corrupt.contains(88.0));
        assert!(!AIR_TEMPERATURE_C.plausible.contains(88.0));
    }
}
