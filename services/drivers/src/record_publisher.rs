//! One publisher for whatever sensor kind a driver process is, fed with [`Record`]s.
//!
//! Replay and serial sources produce `Record`s of several kinds (an x-io row is an IMU and a
//! magnetometer sample); each driver process publishes only its own kind and passes over the rest.

use shm_types::Payload;
use shm_types::{ClimateSample, GnssFix, ImuSample, MagSample, OdometrySample, RangeSample};
use shmfusion_config::SensorKind;
use shmfusion_formats::Record;
use shmfusion_runtime::{Bus, BusError, Publisher, Shutdown};

pub enum RecordPublisher {
    Imu(Publisher<ImuSample>),
    Magnetometer(Publisher<MagSample>),
    Climate(Publisher<ClimateSample>),
    Ultrasonic(Publisher<RangeSample>),
    Gnss(Publisher<GnssFix>),
    Odometry(Publisher<OdometrySample>),
}

impl RecordPublisher {
    /// The publisher of this process's own channel of `kind`; with `lossless`, on a service
    /// that keeps every sample (see [`Publisher::create_lossless`]).
    pub fn create(
        bus: &Bus,
        kind: SensorKind,
        lossless: Option<&Shutdown>,
    ) -> Result<Self, BusError> {
        fn make<T: Payload>(
            bus: &Bus,
            lossless: Option<&Shutdown>,
        ) -> Result<Publisher<T>, BusError> {
            match lossless {
                Some(shutdown) => Publisher::create_lossless(bus, shutdown.clone()),
                None => Publisher::create(bus),
            }
        }
        Ok(match kind {
            SensorKind::Imu => RecordPublisher::Imu(make(bus, lossless)?),
            SensorKind::Magnetometer => RecordPublisher::Magnetometer(make(bus, lossless)?),
            SensorKind::Climate => RecordPublisher::Climate(make(bus, lossless)?),
            SensorKind::Ultrasonic => RecordPublisher::Ultrasonic(make(bus, lossless)?),
            SensorKind::Gnss => RecordPublisher::Gnss(make(bus, lossless)?),
            SensorKind::Odometry => RecordPublisher::Odometry(make(bus, lossless)?),
        })
    }

    /// Whether `record` is of this publisher's kind.
    pub fn accepts(&self, record: &Record) -> bool {
        matches!(
            (self, record),
            (RecordPublisher::Imu(_), Record::Imu(_))
                | (RecordPublisher::Magnetometer(_), Record::Magnetometer(_))
                | (RecordPublisher::Climate(_), Record::Climate(_))
                | (RecordPublisher::Ultrasonic(_), Record::Ultrasonic(_))
                | (RecordPublisher::Gnss(_), Record::Gnss(_))
                | (RecordPublisher::Odometry(_), Record::Odometry(_))
        )
    }

    /// Publishes `record` as it is (its `sample_ns` must be set) if it is of this kind; returns
    /// whether it was.
    pub fn publish(&mut self, record: Record) -> Result<bool, BusError> {
        match (self, record) {
            (RecordPublisher::Imu(p), Record::Imu(s)) => {
                p.publish(s)?;
            }
            (RecordPublisher::Magnetometer(p), Record::Magnetometer(s)) => {
                p.publish(s)?;
            }
            (RecordPublisher::Climate(p), Record::Climate(s)) => {
                p.publish(s)?;
            }
            (RecordPublisher::Ultrasonic(p), Record::Ultrasonic(s)) => {
                p.publish(s)?;
            }
            (RecordPublisher::Gnss(p), Record::Gnss(s)) => {
                p.publish(s)?;
            }
            (RecordPublisher::Odometry(p), Record::Odometry(s)) => {
                p.publish(s)?;
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    pub fn service(&self) -> &str {
        match self {
            RecordPublisher::Imu(p) => p.service(),
            RecordPublisher::Magnetometer(p) => p.service(),
            RecordPublisher::Climate(p) => p.service(),
            RecordPublisher::Ultrasonic(p) => p.service(),
            RecordPublisher::Gnss(p) => p.service(),
            RecordPublisher::Odometry(p) => p.service(),
        }
    }

    pub fn subscribers(&self) -> usize {
        match self {
            RecordPublisher::Imu(p) => p.subscriber_count(),
            RecordPublisher::Magnetometer(p) => p.subscriber_count(),
            RecordPublisher::Climate(p) => p.subscriber_count(),
            RecordPublisher::Ultrasonic(p) => p.subscriber_count(),
            RecordPublisher::Gnss(p) => p.subscriber_count(),
            RecordPublisher::Odometry(p) => p.subscriber_count(),
        }
    }

    /// Samples published so far.
    pub fn published(&self) -> u64 {
        match self {
            RecordPublisher::Imu(p) => p.next_seq(),
            RecordPublisher::Magnetometer(p) => p.next_seq(),
            RecordPublisher::Climate(p) => p.next_seq(),
            RecordPublisher::Ultrasonic(p) => p.next_seq(),
            RecordPublisher::Gnss(p) => p.next_seq(),
            RecordPublisher::Odometry(p) => p.next_seq(),
        }
    }
}
