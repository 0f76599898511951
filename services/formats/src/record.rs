//! What a reader yields: one sensor sample, with its time in its header.

use shm_types::{
    Channel, ClimateSample, GnssFix, Header, ImuSample, MagSample, OdometrySample, Payload,
    RangeSample,
};

/// One sensor sample out of a file, in SI units and the body frame (FLU).
///
/// `header().sample_ns` is the sample time. For the text formats it is the file's own time
/// (x-io seconds, the device's counter), converted to nanoseconds and not moved; for MCAP logs
/// it is the logged header, untouched, and so are `seq`, `publish_ns` and `source_id`. A
/// consumer that replays in real time takes differences of sample times, never their origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Record {
    Imu(ImuSample),
    Magnetometer(MagSample),
    Climate(ClimateSample),
    Ultrasonic(RangeSample),
    Gnss(GnssFix),
    Odometry(OdometrySample),
}

impl Record {
    pub fn header(&self) -> &Header {
        match self {
            Record::Imu(s) => s.header(),
            Record::Magnetometer(s) => s.header(),
            Record::Climate(s) => s.header(),
            Record::Ultrasonic(s) => s.header(),
            Record::Gnss(s) => s.header(),
            Record::Odometry(s) => s.header(),
        }
    }

    pub fn header_mut(&mut self) -> &mut Header {
        match self {
            Record::Imu(s) => s.header_mut(),
            Record::Magnetometer(s) => s.header_mut(),
            Record::Climate(s) => s.header_mut(),
            Record::Ultrasonic(s) => s.header_mut(),
            Record::Gnss(s) => s.header_mut(),
            Record::Odometry(s) => s.header_mut(),
        }
    }

    /// The sample time, ns.
    pub fn sample_ns(&self) -> u64 {
        self.header().sample_ns
    }

    /// The channel this sample is published on.
    pub fn channel(&self) -> Channel {
        match self {
            Record::Imu(_) => Channel::Imu,
            Record::Magnetometer(_) => Channel::Magnetometer,
            Record::Climate(_) => Channel::Climate,
            Record::Ultrasonic(_) => Channel::Ultrasonic,
            Record::Gnss(_) => Channel::Gnss,
            Record::Odometry(_) => Channel::Odometry,
        }
    }
}

/// A header carrying only a sample time, for the readers that make new samples.
pub(crate) fn header_at(sample_ns: u64) -> Header {
    Header {
        sample_ns,
        ..Header::default()
    }
}

/// Seconds (as read from a file) to nanoseconds; `None` for negative, non-finite or too large
/// values, which no sample time can be.
pub(crate) fn seconds_to_ns(seconds: f64) -> Option<u64> {
    let ns = (seconds * 1e9).round();
    (seconds.is_finite() && ns >= 0.0 && ns < u64::MAX as f64).then_some(ns as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_convert_and_reject_impossible_times() {
        assert_eq!(seconds_to_ns(0.010078907), Some(10_078_907));
        assert_eq!(seconds_to_ns(-1e-3), None);
        assert_eq!(seconds_to_ns(f64::NAN), None);
        assert_eq!(seconds_to_ns(1e30), None);
    }

    #[test]
    fn records_know_their_channel_and_time() {
        let mut r = Record::Gnss(GnssFix::default());
        r.header_mut().sample_ns = 5;
        assert_eq!(r.sample_ns(), 5);
        assert_eq!(r.channel(), Channel::Gnss);
    }
}
