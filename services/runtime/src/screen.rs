//! Screening of received samples: what every reader refuses to believe.
//!
//! A sample is corrupt when it carries a NaN or an infinity, a value no sensor of its kind can
//! measure, a sample time from the future, a sample time older than the previous one of the same
//! publisher, or the same sequence number twice in a row. The health monitor counts corrupt
//! samples per publisher; the fusion daemon refuses them before any estimator sees them. Both use
//! this one module so that they agree on what "corrupt" means.

use std::collections::HashMap;

use nalgebra::Vector3;
use shm_types::{
    ClimateSample, ControllerCommand, CorruptCounts, FixKind, FusedState, GnssFix, Header,
    HealthReport, ImuSample, LogLevel, LogLine, MagSample, RangeSample, TruthSample,
    MAX_HEALTH_ENTRIES,
};
use shmfusion_estimators::plausibility::{within, ImuLimits, MAX_MAGNETIC_FIELD_UT};

/// A sample time this far ahead of the reader's clock is impossible (both use
/// `CLOCK_MONOTONIC`; the margin covers the moment between the reader's clock read and the
/// sample's arrival).
pub const MAX_FUTURE_NS: u64 = 10_000_000;

/// What is wrong with a corrupt sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    NonFinite,
    OutOfRange,
    TimeBackwards,
    DuplicateSeq,
}

/// Adds one `fault` to `counts`.
pub fn count(counts: &mut CorruptCounts, fault: Fault) {
    match fault {
        Fault::NonFinite => counts.non_finite += 1,
        Fault::OutOfRange => counts.out_of_range += 1,
        Fault::TimeBackwards => counts.time_backwards += 1,
        Fault::DuplicateSeq => counts.duplicate_seq += 1,
    }
}

/// The value checks of one payload type.
pub trait Plausible {
    /// `None` when every number is finite and within what the sensor can measure.
    fn value_fault(&self) -> Option<Fault>;
}

/// Non-finite wins over out of range: it is the more specific diagnosis.
fn judge<'a>(values: impl IntoIterator<Item = &'a f64>, in_range: bool) -> Option<Fault> {
    if values.into_iter().any(|v| !v.is_finite()) {
        Some(Fault::NonFinite)
    } else if !in_range {
        Some(Fault::OutOfRange)
    } else {
        None
    }
}

impl Plausible for ImuSample {
    fn value_fault(&self) -> Option<Fault> {
        // A NaN temperature is "not measured" (an IMU without a thermometer: x-io recordings,
        // device lines), an absent optional value, not a corrupt one; an infinite one is.
        let measured = !self.temperature_c.is_nan();
        let values = self
            .specific_force_m_s2
            .iter()
            .chain(&self.angular_rate_rad_s)
            .chain(measured.then_some(&self.temperature_c));
        let in_range = ImuLimits::default().accepts(
            &Vector3::from(self.specific_force_m_s2),
            &Vector3::from(self.angular_rate_rad_s),
        ) && (!measured || (-60.0..=150.0).contains(&self.temperature_c));
        judge(values, in_range)
    }
}

impl Plausible for MagSample {
    fn value_fault(&self) -> Option<Fault> {
        let in_range = within(&Vector3::from(self.field_ut), MAX_MAGNETIC_FIELD_UT);
        judge(&self.field_ut, in_range)
    }
}

impl Plausible for ClimateSample {
    fn value_fault(&self) -> Option<Fault> {
        // Air a robot drives in: Antarctic winter to desert sun, sea level to high mountains.
        let in_range = (-90.0..=90.0).contains(&self.temperature_c)
            && (30_000.0..=120_000.0).contains(&self.pressure_pa)
            && (0.0..=100.0).contains(&self.humidity_percent);
        judge(
            &[self.temperature_c, self.pressure_pa, self.humidity_percent],
            in_range,
        )
    }
}

impl Plausible for RangeSample {
    fn value_fault(&self) -> Option<Fault> {
        // The distance means nothing when the sample says it is invalid, so only then may it be
        // anything.
        let distance = if self.valid { self.distance_m } else { 0.0 };
        let values = [self.counter_period_s, self.speed_of_sound_m_s, distance];
        let in_range = self.counter_period_s > 0.0
            && (250.0..=450.0).contains(&self.speed_of_sound_m_s)
            && (!self.valid || (0.0..=100.0).contains(&self.distance_m));
        judge(&values, in_range)
    }
}

impl Plausible for GnssFix {
    fn value_fault(&self) -> Option<Fault> {
        let scalars = [
            self.latitude_rad,
            self.longitude_rad,
            self.height_m,
            self.horizontal_accuracy_m,
            self.vertical_accuracy_m,
            self.speed_accuracy_m_s,
        ];
        let values = scalars.iter().chain(&self.velocity_ned_m_s);
        let in_range = self.latitude_rad.abs() <= std::f64::consts::FRAC_PI_2
            && self.longitude_rad.abs() <= std::f64::consts::PI
            && (-1_000.0..=20_000.0).contains(&self.height_m)
            && self.horizontal_accuracy_m >= 0.0
            && self.vertical_accuracy_m >= 0.0
            && self.speed_accuracy_m_s >= 0.0
            && self.fix_kind <= FixKind::RtkFixed as u32;
        judge(values, in_range)
    }
}

/// A whole-body state: every number finite, the attitude a unit quaternion.
fn state_fault<'a>(
    attitude_wxyz: &'a [f64; 4],
    rest: impl IntoIterator<Item = &'a f64>,
) -> Option<Fault> {
    let norm = attitude_wxyz.iter().map(|q| q * q).sum::<f64>().sqrt();
    judge(attitude_wxyz.iter().chain(rest), (norm - 1.0).abs() < 1e-3)
}

impl Plausible for FusedState {
    fn value_fault(&self) -> Option<Fault> {
        let values = [&self.roll_rad, &self.pitch_rad, &self.yaw_rad]
            .into_iter()
            .chain(&self.angular_rate_rad_s)
            .chain(&self.acceleration_m_s2)
            .chain(&self.velocity_m_s)
            .chain(&self.position_m)
            .chain(&self.covariance_diagonal);
        state_fault(&self.attitude_wxyz, values)
    }
}

impl Plausible for TruthSample {
    fn value_fault(&self) -> Option<Fault> {
        let values = [&self.roll_rad, &self.pitch_rad, &self.yaw_rad]
            .into_iter()
            .chain(&self.angular_rate_rad_s)
            .chain(&self.specific_force_m_s2)
            .chain(&self.acceleration_m_s2)
            .chain(&self.velocity_m_s)
            .chain(&self.position_m);
        state_fault(&self.attitude_wxyz, values)
    }
}

impl Plausible for ControllerCommand {
    fn value_fault(&self) -> Option<Fault> {
        let values = self
            .body_rate_cmd_rad_s
            .iter()
            .chain([&self.forward_speed_cmd_m_s]);
        judge(values, true)
    }
}

impl Plausible for HealthReport {
    fn value_fault(&self) -> Option<Fault> {
        judge(&[], self.count as usize <= MAX_HEALTH_ENTRIES)
    }
}

impl Plausible for LogLine {
    fn value_fault(&self) -> Option<Fault> {
        judge(&[], LogLevel::from_code(self.level).is_some())
    }
}

/// The order of each publisher's samples on one channel (a channel may have several: a restarted
/// driver, a fault injector), by source id.
#[derive(Debug, Default, Clone)]
pub struct OrderCheck {
    last: HashMap<u32, (u64, u64)>,
    /// Times a source's sequence started over (a lower number than its last): the publisher
    /// was restarted.
    restarts: u64,
}

impl OrderCheck {
    /// Judges `header` against the previous sample of its source and remembers it when it is
    /// in order, so that one bad sample does not make the next good one look bad too. A
    /// sequence number lower than the last one is a restarted publisher, not a fault.
    pub fn check(&mut self, header: &Header) -> Option<Fault> {
        let fault = match self.last.get(&header.source_id) {
            Some(&(seq, _)) if header.seq == seq => Some(Fault::DuplicateSeq),
            Some(&(seq, _)) if header.seq < seq => {
                self.restarts += 1;
                None
            }
            Some(&(_, sample_ns)) if header.sample_ns < sample_ns => Some(Fault::TimeBackwards),
            _ => None,
        };
        if fault.is_none() {
            self.last
                .insert(header.source_id, (header.seq, header.sample_ns));
        }
        fault
    }
}

impl OrderCheck {
    /// How often a publisher's sequence started over so far.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }
}

/// The full screening of one sample received at `now_ns`: its values, its time, its order.
pub fn screen<T: Plausible + shm_types::Payload>(
    sample: &T,
    order: &mut OrderCheck,
    now_ns: u64,
) -> Option<Fault> {
    let header = sample.header();
    if header.sample_ns > now_ns.saturating_add(MAX_FUTURE_NS) {
        return Some(Fault::OutOfRange);
    }
    // The order is checked for every sample with a believable time, so that the next sample is
    // judged against the right predecessor even when this one's values are bad.
    let order_fault = order.check(header);
    sample.value_fault().or(order_fault)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_types::Payload;

    fn imu(seq: u64, sample_ns: u64) -> ImuSample {
        let mut s = ImuSample {
            specific_force_m_s2: [0.0, 0.0, 9.81],
            temperature_c: 25.0,
            ..Default::default()
        };
        s.header_mut().seq = seq;
        s.header_mut().sample_ns = sample_ns;
        s
    }

    #[test]
    fn a_temperature_not_measured_is_absent_not_corrupt() {
        // x-io recordings and device lines have no thermometer: NaN (issue 13, every IMU
        // sample of the x-io example was refused).
        let mut order = OrderCheck::default();
        let mut none = imu(0, 100);
        none.temperature_c = f64::NAN;
        assert_eq!(screen(&none, &mut order, 1_000_000_000), None);
        let mut hot = imu(1, 200);
        hot.temperature_c = f64::INFINITY;
        assert_eq!(hot.value_fault(), Some(Fault::NonFinite));
        hot.temperature_c = 500.0;
        assert_eq!(hot.value_fault(), Some(Fault::OutOfRange));
    }

    #[test]
    fn every_kind_of_corruption_is_named() {
        let mut order = OrderCheck::default();
        let now = 1_000_000_000;
        assert_eq!(screen(&imu(0, 100), &mut order, now), None);
        let mut nan = imu(1, 200);
        nan.angular_rate_rad_s[1] = f64::NAN;
        assert_eq!(screen(&nan, &mut order, now), Some(Fault::NonFinite));
        let mut inf = imu(2, 300);
        inf.specific_force_m_s2[0] = f64::INFINITY;
        assert_eq!(screen(&inf, &mut order, now), Some(Fault::NonFinite));
        let mut huge = imu(3, 400);
        huge.specific_force_m_s2[2] = 1e4;
        assert_eq!(screen(&huge, &mut order, now), Some(Fault::OutOfRange));
        assert_eq!(
            screen(&imu(4, 350), &mut order, now),
            Some(Fault::TimeBackwards)
        );
        assert_eq!(screen(&imu(5, 500), &mut order, now), None);
        assert_eq!(
            screen(&imu(5, 600), &mut order, now),
            Some(Fault::DuplicateSeq)
        );
        assert_eq!(
            screen(&imu(6, now + 2 * MAX_FUTURE_NS), &mut order, now),
            Some(Fault::OutOfRange)
        );
        // After the faults, a good sample is good again; a restart from 0 is not a fault.
        assert_eq!(screen(&imu(6, 700), &mut order, now), None);
        assert_eq!(screen(&imu(0, 800), &mut order, now), None);
        let mut counts = CorruptCounts::default();
        for f in [Fault::NonFinite, Fault::NonFinite, Fault::DuplicateSeq] {
            count(&mut counts, f);
        }
        assert_eq!(
            (counts.non_finite, counts.duplicate_seq, counts.total()),
            (2, 1, 3)
        );
    }

    #[test]
    fn samples_of_every_simulated_sensor_pass() {
        let fused = FusedState {
            attitude_wxyz: [1.0, 0.0, 0.0, 0.0],
            ..Default::default()
        };
        assert_eq!(fused.value_fault(), None);
        let climate = ClimateSample {
            temperature_c: 20.0,
            pressure_pa: 101_325.0,
            humidity_percent: 50.0,
            ..Default::default()
        };
        assert_eq!(climate.value_fault(), None);
        let broken = FusedState::default();
        assert_eq!(broken.value_fault(), Some(Fault::OutOfRange));
        let mag = MagSample {
            field_ut: [20.0, 0.0, -40.0],
            ..Default::default()
        };
        assert_eq!(mag.value_fault(), None);
    }
}
