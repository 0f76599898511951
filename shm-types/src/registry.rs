//! The registry of sensor kinds: each kind's name, channel and payload type, and one sample of
//! any kind. Every layer that does the same with every kind (open a subscriber, publish a
//! record, convert a sample) goes through the dispatch macros here, so a new kind is added in
//! this file and in the files that give it its own meaning (its payload, checks, model, record),
//! and the compiler names every list that still lacks it: each list below is an exhaustive match.

use serde::{Deserialize, Serialize};

use crate::channel::payload;
use crate::{
    Channel, ClimateSample, ControllerCommand, FusedState, GnssFix, Header, HealthReport,
    ImuSample, LogLine, MagSample, OdometrySample, Payload, RangeSample, TruthSample,
};

/// The sensor kinds: the one list every layer uses (configuration `kind`, channel, engine
/// sample, record, simulator, driver, fusion input, log topic), under these names. The
/// discriminant is the kind's position in the fused state's status bits
/// (see [`crate::sensor_status`]); append new kinds at the end.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorKind {
    Imu = 0,
    Magnetometer = 1,
    Climate = 2,
    Ultrasonic = 3,
    Gnss = 4,
    /// Wheel encoders of a differential-drive robot (dissertation §1.2.3).
    Odometry = 5,
}

impl SensorKind {
    /// Every kind, in status-bit order (the order the default configuration lists them).
    pub const ALL: [SensorKind; 6] = [
        SensorKind::Imu,
        SensorKind::Magnetometer,
        SensorKind::Climate,
        SensorKind::Ultrasonic,
        SensorKind::Gnss,
        SensorKind::Odometry,
    ];

    /// How many kinds there are: the length of every per-kind table.
    pub const COUNT: usize = Self::ALL.len();

    /// Its position in per-kind tables and status bits.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Its name: the configuration's `kind`, the channel's segment in service names, the log
    /// topic, the driver binary.
    pub const fn name(self) -> &'static str {
        match self {
            SensorKind::Imu => "imu",
            SensorKind::Magnetometer => "magnetometer",
            SensorKind::Climate => "climate",
            SensorKind::Ultrasonic => "ultrasonic",
            SensorKind::Gnss => "gnss",
            SensorKind::Odometry => "odometry",
        }
    }

    /// The inverse of [`SensorKind::name`].
    pub fn from_name(name: &str) -> Option<SensorKind> {
        Self::ALL.into_iter().find(|kind| kind.name() == name)
    }

    /// The channel its samples travel on.
    pub const fn channel(self) -> crate::Channel {
        crate::Channel::Sensor(self)
    }
}

/// A sensor's payload: its kind and its place in [`SensorSample`].
pub trait SensorPayload: Payload {
    const KIND: SensorKind;
    /// The payload type's name (`ImuSample`): the last part of its iceoryx2 type name, and
    /// its record's schema name after `shmfusion.`.
    const NAME: &'static str;
    fn into_sample(self) -> SensorSample;
    /// The payload, when `sample` is of this kind.
    fn from_sample(sample: &SensorSample) -> Option<&Self>;
}

/// One sample of any sensor kind: what a file reader yields, what the simulator measures, what
/// a driver publishes. Its header's `sample_ns` is the sample time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensorSample {
    Imu(ImuSample),
    Magnetometer(MagSample),
    Climate(ClimateSample),
    Ultrasonic(RangeSample),
    Gnss(GnssFix),
    Odometry(OdometrySample),
}

// Each sensor payload's line: its kind, and its channel as a payload.
macro_rules! sensor_payloads {
    ($($ty:ident => $kind:ident),* $(,)?) => {
        payload! {
            $($ty => Channel::Sensor(SensorKind::$kind), |p: $ty| AnySample::Sensor(p.into_sample()));*
        }

        $(impl SensorPayload for $ty {
            const KIND: SensorKind = SensorKind::$kind;
            const NAME: &'static str = stringify!($ty);
            fn into_sample(self) -> SensorSample {
                SensorSample::$kind(self)
            }
            fn from_sample(sample: &SensorSample) -> Option<&Self> {
                match sample {
                    SensorSample::$kind(s) => Some(s),
                    _ => None,
                }
            }
        })*
    };
}

sensor_payloads! {
    ImuSample => Imu,
    MagSample => Magnetometer,
    ClimateSample => Climate,
    RangeSample => Ultrasonic,
    GnssFix => Gnss,
    OdometrySample => Odometry,
}

/// Evaluates `$body` with `$T` the payload type of the [`SensorKind`] `$kind`:
/// `with_sensor_type!(kind, T => Input::<T>::open(bus))`. `$body` is compiled once per kind,
/// so it may call generic code bounded by whatever traits every payload implements.
#[macro_export]
macro_rules! with_sensor_type {
    ($kind:expr, $T:ident => $body:expr) => {
        match $kind {
            $crate::SensorKind::Imu => {
                type $T = $crate::ImuSample;
                $body
            }
            $crate::SensorKind::Magnetometer => {
                type $T = $crate::MagSample;
                $body
            }
            $crate::SensorKind::Climate => {
                type $T = $crate::ClimateSample;
                $body
            }
            $crate::SensorKind::Ultrasonic => {
                type $T = $crate::RangeSample;
                $body
            }
            $crate::SensorKind::Gnss => {
                type $T = $crate::GnssFix;
                $body
            }
            $crate::SensorKind::Odometry => {
                type $T = $crate::OdometrySample;
                $body
            }
        }
    };
}

/// Evaluates `$body` with `$s` bound to the payload inside the [`SensorSample`] `$sample` (by
/// value, reference or mutable reference, as `$sample` is): `with_sensor_sample!(&r, s =>
/// s.header())`. `$body` is compiled once per kind.
#[macro_export]
macro_rules! with_sensor_sample {
    ($sample:expr, $s:ident => $body:expr) => {
        match $sample {
            $crate::SensorSample::Imu($s) => $body,
            $crate::SensorSample::Magnetometer($s) => $body,
            $crate::SensorSample::Climate($s) => $body,
            $crate::SensorSample::Ultrasonic($s) => $body,
            $crate::SensorSample::Gnss($s) => $body,
            $crate::SensorSample::Odometry($s) => $body,
        }
    };
}

/// Evaluates `$body` with `$T` the payload type of the [`Channel`] `$channel` (every channel,
/// sensors and the others): `with_channel_type!(channel, T => typed::<T>(bus))`.
#[macro_export]
macro_rules! with_channel_type {
    ($channel:expr, $T:ident => $body:expr) => {
        match $channel {
            $crate::Channel::Sensor(kind) => $crate::with_sensor_type!(kind, $T => $body),
            $crate::Channel::Fused => {
                type $T = $crate::FusedState;
                $body
            }
            $crate::Channel::Command => {
                type $T = $crate::ControllerCommand;
                $body
            }
            $crate::Channel::Health => {
                type $T = $crate::HealthReport;
                $body
            }
            $crate::Channel::Truth => {
                type $T = $crate::TruthSample;
                $body
            }
            $crate::Channel::Log => {
                type $T = $crate::LogLine;
                $body
            }
        }
    };
}

impl SensorKind {
    /// The name of its payload type ([`SensorPayload::NAME`]).
    pub fn payload_name(self) -> &'static str {
        with_sensor_type!(self, T => T::NAME)
    }
}

impl SensorSample {
    pub fn kind(&self) -> SensorKind {
        with_sensor_sample!(self, s => kind_of(s))
    }

    pub fn header(&self) -> &Header {
        with_sensor_sample!(self, s => s.header())
    }

    pub fn header_mut(&mut self) -> &mut Header {
        with_sensor_sample!(self, s => s.header_mut())
    }

    /// The sample time, ns.
    pub fn sample_ns(&self) -> u64 {
        self.header().sample_ns
    }

    /// The channel this sample is published on.
    pub fn channel(&self) -> Channel {
        self.kind().channel()
    }
}

/// A copy of one sample of any channel (payloads are plain data: copying one out of shared
/// memory lets another thread take it), for the readers that treat every channel alike (the
/// logger, the live view). The two large payloads are boxed, so that a queue of samples costs
/// what its samples do, not what the largest payload would.
#[derive(Debug, Clone, PartialEq)]
pub enum AnySample {
    Sensor(SensorSample),
    Fused(FusedState),
    Command(ControllerCommand),
    Health(Box<HealthReport>),
    Truth(TruthSample),
    Log(Box<LogLine>),
}

impl AnySample {
    pub fn header(&self) -> &Header {
        match self {
            AnySample::Sensor(s) => s.header(),
            AnySample::Fused(s) => s.header(),
            AnySample::Command(s) => s.header(),
            AnySample::Health(s) => s.header(),
            AnySample::Truth(s) => s.header(),
            AnySample::Log(s) => s.header(),
        }
    }
}

fn kind_of<T: SensorPayload>(_: &T) -> SensorKind {
    T::KIND
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<T: SensorPayload + PartialEq>(kind: SensorKind) {
        let mut payload = T::default();
        payload.header_mut().sample_ns = 7;
        let sample = payload.into_sample();
        assert_eq!(sample.kind(), kind);
        assert_eq!(T::KIND, kind);
        assert_eq!(T::CHANNEL, kind.channel());
        assert_eq!(sample.channel(), kind.channel());
        assert_eq!(sample.sample_ns(), 7);
        assert_eq!(T::from_sample(&sample), Some(&payload));
        assert_eq!(payload.into_any(), AnySample::Sensor(sample));
        // SAFETY: type_name only returns the name given by the derive attribute.
        let type_name = unsafe { <T as iceoryx2::prelude::ZeroCopySend>::type_name() };
        assert!(type_name.ends_with(&format!("/{}", T::NAME)), "{type_name}");
        assert_eq!(kind.payload_name(), T::NAME);
    }

    #[test]
    fn every_kind_names_its_payload_and_channel() {
        for kind in SensorKind::ALL {
            with_sensor_type!(kind, T => round_trip::<T>(kind));
            assert_eq!(
                with_channel_type!(kind.channel(), T => T::CHANNEL),
                kind.channel()
            );
        }
        for channel in Channel::ALL {
            assert_eq!(with_channel_type!(channel, T => T::CHANNEL), channel);
        }
    }

    #[test]
    fn a_sample_of_one_kind_is_no_other() {
        let sample = GnssFix::default().into_sample();
        assert!(ImuSample::from_sample(&sample).is_none());
        assert!(GnssFix::from_sample(&sample).is_some());
    }
}
