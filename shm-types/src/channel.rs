use iceoryx2::prelude::ZeroCopySend;

use crate::{
    AnySample, ControllerCommand, FusedState, Header, HealthReport, LogLine, SensorKind,
    TruthSample,
};

/// The version of every layout in this crate. Bump it (and the `vN` in every `type_name`) with
/// any change to any payload.
pub const LAYOUT_VERSION: u32 = 3;

/// The kinds of channel a shmfusion pipeline has; each is one payload type. A sensor's channel
/// is its kind's ([`SensorKind`], the registry's one list of sensors).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    Sensor(SensorKind),
    Fused,
    Command,
    Health,
    /// The simulated truth (only when the IMU is simulated).
    Truth,
    /// The processes' log lines, relayed by `shmfusion up`.
    Log,
}

/// The channels that are no sensor's, in [`Channel::ALL`] order after the sensors.
const OTHER_CHANNELS: [Channel; 5] = [
    Channel::Fused,
    Channel::Command,
    Channel::Health,
    Channel::Truth,
    Channel::Log,
];

impl Channel {
    /// The channel's segment in service names and log topics.
    pub const fn name(self) -> &'static str {
        match self {
            Channel::Sensor(kind) => kind.name(),
            Channel::Fused => "fused",
            Channel::Command => "command",
            Channel::Health => "health",
            Channel::Truth => "truth",
            Channel::Log => "log",
        }
    }

    /// The inverse of [`Channel::name`].
    pub fn from_name(name: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The sensor kind whose samples travel on this channel; `None` for the others.
    pub const fn sensor(self) -> Option<SensorKind> {
        match self {
            Channel::Sensor(kind) => Some(kind),
            _ => None,
        }
    }

    /// Every channel: the sensors' in status-bit order, then the others.
    pub const ALL: [Channel; SensorKind::COUNT + OTHER_CHANNELS.len()] = {
        let mut all = [Channel::Fused; SensorKind::COUNT + OTHER_CHANNELS.len()];
        let mut i = 0;
        while i < SensorKind::COUNT {
            all[i] = Channel::Sensor(SensorKind::ALL[i]);
            i += 1;
        }
        let mut j = 0;
        while j < OTHER_CHANNELS.len() {
            all[SensorKind::COUNT + j] = OTHER_CHANNELS[j];
            j += 1;
        }
        all
    };
}

/// The iceoryx2 service name of `channel` published by `process` under `prefix`:
/// `{prefix}/v{version}/{channel}/{process}`.
pub fn service_name(prefix: &str, version: u32, channel: Channel, process: &str) -> String {
    format!("{prefix}/v{version}/{}/{process}", channel.name())
}

/// One channel published by one process of a pipeline: what the logger records, the health
/// monitor watches, a bridge exports (the configuration lists them).
#[derive(Debug, Clone, PartialEq)]
pub struct PublishedChannel {
    pub channel: Channel,
    /// The owner segment of the service name: the publishing process, or for fused states the
    /// estimator (a fusion process publishes one fused-state service per estimator).
    pub owner: String,
    /// The publishing process (its iceoryx2 node name).
    pub process: String,
    /// Its nominal rate, Hz.
    pub rate_hz: f64,
    /// For a channel a bridge imports from another pipeline, that pipeline's prefix: its
    /// headers carry the other host's `CLOCK_MONOTONIC` times, so a reader judges its age by
    /// when the sample reached it, not by the header (README, "Two machines").
    pub imported_from: Option<String>,
}

impl PublishedChannel {
    /// The log topic and table label: `/{channel}/{owner}`.
    pub fn topic(&self) -> String {
        format!("/{}/{}", self.channel.name(), self.owner)
    }

    /// `{channel}/{owner}`: what bridge patterns and `shmfusion echo` name a channel by.
    pub fn path(&self) -> String {
        format!("{}/{}", self.channel.name(), self.owner)
    }
}

/// A payload that travels on one kind of channel.
pub trait Payload: ZeroCopySend + Copy + Default + core::fmt::Debug + 'static {
    const CHANNEL: Channel;
    /// The layout version the payload was built with; part of its service name.
    const LAYOUT: u32 = LAYOUT_VERSION;
    fn header(&self) -> &Header;
    fn header_mut(&mut self) -> &mut Header;
    /// A copy as a sample of any channel.
    fn into_any(self) -> AnySample;
}

// One payload per line: its channel and how it becomes an `AnySample`. The registry lists the
// sensors' with it; the other channels' are below (the large ones boxed in an `AnySample`).
macro_rules! payload {
    ($($ty:ty => $channel:expr, $any:expr);* $(;)?) => {
        $(impl Payload for $ty {
            const CHANNEL: Channel = $channel;
            fn header(&self) -> &Header {
                &self.header
            }
            fn header_mut(&mut self) -> &mut Header {
                &mut self.header
            }
            fn into_any(self) -> AnySample {
                ($any)(self)
            }
        })*
    };
}
pub(crate) use payload;

payload! {
    FusedState => Channel::Fused, AnySample::Fused;
    ControllerCommand => Channel::Command, AnySample::Command;
    HealthReport => Channel::Health, |p| AnySample::Health(Box::new(p));
    TruthSample => Channel::Truth, AnySample::Truth;
    LogLine => Channel::Log, |p| AnySample::Log(Box::new(p));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ClimateSample, GnssFix, ImuSample, MagSample, OdometrySample, RangeSample};

    fn type_name<T: ZeroCopySend>() -> &'static str {
        // SAFETY: type_name only returns the name given by the derive attribute.
        unsafe { <T as ZeroCopySend>::type_name() }
    }

    #[test]
    fn type_names_carry_the_layout_version() {
        let tag = format!("/v{LAYOUT_VERSION}/");
        for name in [
            type_name::<ImuSample>(),
            type_name::<MagSample>(),
            type_name::<ClimateSample>(),
            type_name::<RangeSample>(),
            type_name::<GnssFix>(),
            type_name::<OdometrySample>(),
            type_name::<FusedState>(),
            type_name::<ControllerCommand>(),
            type_name::<HealthReport>(),
            type_name::<TruthSample>(),
            type_name::<LogLine>(),
        ] {
            assert!(name.contains(&tag), "{name} lacks {tag}");
        }
    }

    #[test]
    fn every_sensor_kind_has_its_channel_and_name() {
        for kind in SensorKind::ALL {
            assert_eq!(kind.channel().sensor(), Some(kind));
            assert_eq!(kind.channel().name(), kind.name());
            assert_eq!(SensorKind::from_name(kind.name()), Some(kind));
            assert_eq!(SensorKind::ALL[kind.index()], kind);
        }
        assert_eq!(Channel::Fused.sensor(), None);
    }

    #[test]
    fn service_names_are_prefixed_and_versioned() {
        assert_eq!(
            service_name(
                "sf",
                LAYOUT_VERSION,
                Channel::Sensor(SensorKind::Imu),
                "imu0"
            ),
            "sf/v3/imu/imu0"
        );
    }

    #[test]
    fn layouts_have_no_hidden_padding() {
        use core::mem::size_of;
        // Sum of field sizes equals the struct size: every byte is a named field.
        assert_eq!(size_of::<Header>(), 8 * 3 + 4 + 4);
        assert_eq!(size_of::<ImuSample>(), size_of::<Header>() + 8 * 7);
        assert_eq!(size_of::<RangeSample>(), size_of::<Header>() + 8 * 4 + 8);
        assert_eq!(size_of::<GnssFix>(), size_of::<Header>() + 8 * 9 + 8);
        assert_eq!(size_of::<OdometrySample>(), size_of::<Header>() + 8 * 6);
        assert_eq!(size_of::<TruthSample>(), size_of::<Header>() + 8 * 22);
    }

    #[test]
    fn payloads_serialise_to_json_with_string_names() {
        let state = FusedState {
            estimator: crate::FixedName::new("complementary"),
            ..Default::default()
        };
        let json = serde_json::to_value(state).unwrap();
        assert_eq!(json["estimator"], "complementary");
        assert_eq!(json["header"]["seq"], 0);
    }
}
