//! Every shmfusion channel as data, for the logger (MCAP) and the live view (Foxglove
//! WebSocket), which must show the same thing.
//!
//! Each published channel becomes its **record**: JSON with a JSON Schema named
//! `shmfusion.{Type}`, field names with units, enums by name, no padding, `null` (and a schema
//! that says so) for a number that is not one, absent fields for what an estimator does not
//! estimate, and both clocks in the header (monotonic as published, Unix for timelines). Beside
//! the records come Foxglove's **well-known messages** (the `foxglove` crate's types), which
//! Foxglove's panels understand without knowing shmfusion: per estimator a
//! `foxglove.FrameTransform` (`world` → `base_link_{estimator}`) and a `foxglove.PoseInFrame`,
//! the truth's transform, GNSS fixes as `foxglove.LocationFix` in degrees, and the processes'
//! log lines as `foxglove.Log`.

pub mod fused;
pub mod header;
pub mod health;
pub mod loss;
pub mod number;
pub mod schema;
pub mod sensors;
pub mod wellknown;

use std::collections::BTreeMap;

use foxglove::messages::{FrameTransform, LocationFix, Log, PoseInFrame};
use foxglove::{Encode, Schema};
use sensors::SensorRecord;
use serde::Serialize;
use shm_types::PublishedChannel;
use shm_types::{
    with_sensor_sample, with_sensor_type, AnySample, Channel, SensorKind, SensorSample,
};

pub use header::UnixClock;

/// The topic of the processes' log lines (`foxglove.Log`).
pub const LOG_TOPIC: &str = "/log";

/// The channel `shmfusion up` relays every process's log lines on.
pub fn log_channel() -> PublishedChannel {
    PublishedChannel {
        channel: Channel::Log,
        owner: "up".to_string(),
        process: "up".to_string(),
        rate_hz: 0.0,
        imported_from: None,
    }
}

/// One topic as the logger writes it and the live view advertises it.
#[derive(Debug, Clone)]
pub struct Output {
    pub topic: String,
    pub schema: Schema,
    /// `json` or `protobuf`.
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
}

fn well_known<T: Encode>(topic: String, metadata: &BTreeMap<String, String>) -> Output {
    Output {
        topic,
        schema: T::get_schema().expect("the foxglove crate's messages have schemas"),
        message_encoding: T::get_message_encoding(),
        metadata: metadata.clone(),
    }
}

fn record<T: schemars::JsonSchema>(topic: String, metadata: &BTreeMap<String, String>) -> Output {
    Output {
        topic,
        schema: schema::json_schema::<T>(),
        message_encoding: "json".to_string(),
        metadata: metadata.clone(),
    }
}

/// The topics of one published channel, in the order [`Encoder::encode`] numbers them: its
/// record first, then the well-known messages made from it.
pub fn outputs(published: &PublishedChannel) -> Vec<Output> {
    let topic = published.topic();
    let metadata = BTreeMap::from([
        ("owner".to_string(), published.owner.clone()),
        ("process".to_string(), published.process.clone()),
        ("nominal_rate_hz".to_string(), published.rate_hz.to_string()),
    ]);
    let m = &metadata;
    match published.channel {
        Channel::Fused => vec![
            record::<fused::FusedRecord>(topic.clone(), m),
            well_known::<FrameTransform>(format!("{topic}/transform"), m),
            well_known::<PoseInFrame>(format!("{topic}/pose"), m),
        ],
        Channel::Command => vec![record::<fused::CommandRecord>(topic, m)],
        Channel::Health => vec![record::<health::HealthRecord>(topic, m)],
        Channel::Truth => vec![
            record::<fused::TruthRecord>(topic.clone(), m),
            well_known::<FrameTransform>(format!("{topic}/transform"), m),
        ],
        Channel::Log => vec![well_known::<Log>(LOG_TOPIC.to_string(), m)],
        Channel::Sensor(kind) => {
            let record = with_sensor_type!(kind, T => record::<<T as SensorRecord>::Record>(topic.clone(), m));
            let mut outputs = vec![record];
            // A fix is also a point on a map.
            if kind == SensorKind::Gnss {
                outputs.push(well_known::<LocationFix>(format!("{topic}/fix"), m));
            }
            outputs
        }
    }
}

/// One encoded message of one output.
pub struct Message<'a> {
    /// Index into the channel's [`outputs`].
    pub output: usize,
    /// The sample time as Unix time, ns.
    pub log_time_unix_ns: u64,
    /// The publish time as Unix time, ns.
    pub publish_time_unix_ns: u64,
    pub data: &'a [u8],
}

/// Turns samples into the messages of their channel's outputs.
pub struct Encoder {
    clock: UnixClock,
    buffer: Vec<u8>,
}

impl Encoder {
    pub fn new(clock: UnixClock) -> Self {
        Self {
            clock,
            buffer: Vec::with_capacity(4096),
        }
    }

    pub fn clock(&self) -> &UnixClock {
        &self.clock
    }

    /// Hands every message made from `sample` to `f`. `wanted(output)` says which outputs
    /// anyone takes (the live view skips the encoding of what no client subscribed to).
    pub fn encode(
        &mut self,
        sample: &AnySample,
        wanted: &dyn Fn(usize) -> bool,
        f: &mut dyn FnMut(Message<'_>),
    ) {
        let header = sample.header();
        let log_time = self.clock.unix_ns(header.sample_ns);
        let publish_time = self.clock.unix_ns(header.publish_ns);
        let clock = self.clock;
        let buffer = &mut self.buffer;
        let mut emit = |output: usize, write: &mut dyn FnMut(&mut Vec<u8>) -> bool| {
            if !wanted(output) {
                return;
            }
            buffer.clear();
            if write(buffer) {
                f(Message {
                    output,
                    log_time_unix_ns: log_time,
                    publish_time_unix_ns: publish_time,
                    data: buffer,
                });
            }
        };
        fn json<T: Serialize>(value: T) -> impl FnMut(&mut Vec<u8>) -> bool {
            let mut value = Some(value);
            move |b| {
                value
                    .take()
                    .is_some_and(|v| serde_json::to_writer(&mut *b, &v).is_ok())
            }
        }
        fn proto<T: Encode>(value: Option<T>) -> impl FnMut(&mut Vec<u8>) -> bool {
            let mut value = value;
            move |b| value.take().is_some_and(|v| v.encode(b).is_ok())
        }
        match sample {
            AnySample::Sensor(sample) => {
                with_sensor_sample!(sample, s => emit(0, &mut json(s.record(&clock))));
                if let SensorSample::Gnss(s) = sample {
                    let frame = format!("gnss_{}", header.source_id);
                    emit(1, &mut proto(wellknown::location_fix(s, log_time, &frame)));
                }
            }
            AnySample::Fused(s) => {
                emit(0, &mut json(fused::FusedRecord::new(s, &clock)));
                emit(1, &mut proto(Some(wellknown::fused_transform(s, log_time))));
                emit(2, &mut proto(Some(wellknown::fused_pose(s, log_time))));
            }
            AnySample::Command(s) => emit(0, &mut json(fused::CommandRecord::new(s, &clock))),
            AnySample::Health(s) => emit(0, &mut json(health::HealthRecord::new(s, &clock))),
            AnySample::Truth(s) => {
                emit(0, &mut json(fused::TruthRecord::new(s, &clock)));
                emit(1, &mut proto(Some(wellknown::truth_transform(s, log_time))));
            }
            AnySample::Log(s) => emit(0, &mut proto(Some(wellknown::log(s, log_time)))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_channel_has_its_record_first_and_sensors_one_each() {
        for channel in Channel::ALL {
            let published = PublishedChannel {
                channel,
                owner: "p".into(),
                process: "p".into(),
                rate_hz: 1.0,
                imported_from: None,
            };
            let outputs = outputs(&published);
            assert!(!outputs.is_empty(), "{channel:?}");
            let Some(kind) = channel.sensor() else {
                continue;
            };
            // The MCAP reader finds a sensor's records by this name.
            let name = format!("shmfusion.{}", kind.payload_name());
            assert_eq!(outputs[0].schema.name, name);
            let extra = if kind == SensorKind::Gnss { 1 } else { 0 };
            assert_eq!(outputs.len(), 1 + extra, "{channel:?}");
            assert_eq!(outputs[0].message_encoding, "json");
            assert_eq!(outputs[0].topic, published.topic());
        }
    }
}
