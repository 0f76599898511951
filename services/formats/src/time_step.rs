//! Sample times out of a file are not trusted: one corrupted time (a row stamped 1e5 s in a
//! 135 s recording) must not make a consumer that ticks through sample time (the replay's
//! engine, a replay driver sleeping until each sample is due) run or wait through the jump.
//!
//! Every reader passes its records through one [`TimeSteps`]: consecutive samples of one
//! stream (a channel of one publisher) may be at most [`MAX_TIME_STEP_NS`] apart, forwards or
//! backwards. A record beyond that is refused with an error naming its line and skipped, and
//! the stream goes on from the sample before it, so a single bad stamp costs one record. When
//! the next record of the stream is beyond the limit too, the jump is in the recording itself
//! (a gap, a clock reset): reading stops there with an error, never loops over the gap.

use std::collections::HashMap;

use shm_types::Channel;

use crate::error::{LineError, Problem};
use crate::record::SensorSample;

/// Longest step between consecutive samples of one stream: a minute. The slowest stream of a
/// recording (a GNSS receiver at 1 Hz, a logged climate sensor at 10 Hz) is far inside it, and
/// no consumer can usefully bridge a longer silence anyway.
pub const MAX_TIME_STEP_NS: u64 = 60_000_000_000;

/// What [`TimeSteps::check`] decided.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Step {
    Accept,
    /// Skip this record; reading goes on.
    Refuse(LineError),
    /// Skip this record and stop reading: the recording jumps.
    Stop(LineError),
}

#[derive(Debug, Clone, Copy)]
struct Stream {
    last_ns: u64,
    /// The previous record of the stream was refused.
    refused: bool,
}

/// The last accepted sample time of every stream.
#[derive(Debug, Default)]
pub(crate) struct TimeSteps {
    streams: HashMap<(Channel, u32), Stream>,
}

fn seconds(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

impl TimeSteps {
    pub fn check(&mut self, record: &SensorSample) -> Step {
        let t = record.sample_ns();
        let key = (record.channel(), record.header().source_id);
        let Some(stream) = self.streams.get_mut(&key) else {
            self.streams.insert(
                key,
                Stream {
                    last_ns: t,
                    refused: false,
                },
            );
            return Step::Accept;
        };
        if t.abs_diff(stream.last_ns) <= MAX_TIME_STEP_NS {
            *stream = Stream {
                last_ns: t,
                refused: false,
            };
            return Step::Accept;
        }
        let direction = if t > stream.last_ns {
            "after"
        } else {
            "before"
        };
        let message = format!(
            "{} sample time {:.6} s is {:.3} s {direction} the previous one ({:.6} s); at most {} s \
             between consecutive samples",
            record.channel().name(),
            seconds(t),
            seconds(t.abs_diff(stream.last_ns)),
            seconds(stream.last_ns),
            MAX_TIME_STEP_NS / 1_000_000_000,
        );
        if stream.refused {
            Step::Stop(LineError::line(
                Problem::Value,
                format!(
                    "{message}, and the sample before this one jumped as well: the recording \
                     has a gap or its clock jumps here, so reading stops (split the file there)"
                ),
            ))
        } else {
            stream.refused = true;
            Step::Refuse(LineError::line(
                Problem::Value,
                format!("{message}: skipped"),
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_types::{ImuSample, MagSample};

    fn imu(t_s: f64) -> SensorSample {
        let mut s = ImuSample::default();
        s.header.sample_ns = (t_s * 1e9) as u64;
        SensorSample::Imu(s)
    }

    #[test]
    fn one_bad_stamp_is_skipped_and_the_stream_goes_on() {
        let mut steps = TimeSteps::default();
        assert_eq!(steps.check(&imu(1.0)), Step::Accept);
        assert_eq!(steps.check(&imu(1.01)), Step::Accept);
        let Step::Refuse(e) = steps.check(&imu(1e5)) else {
            panic!()
        };
        assert!(e.message.contains("99998.990 s after"), "{e}");
        assert_eq!(steps.check(&imu(1.02)), Step::Accept);
        // Backwards too.
        assert!(matches!(steps.check(&imu(0.0 + 1e-3)), Step::Accept));
        assert!(matches!(steps.check(&imu(100.0)), Step::Refuse(_)));
    }

    #[test]
    fn a_gap_in_the_recording_stops_the_reading() {
        let mut steps = TimeSteps::default();
        steps.check(&imu(1.0));
        assert!(matches!(steps.check(&imu(8e6)), Step::Refuse(_)));
        let Step::Stop(e) = steps.check(&imu(8e6 + 0.01)) else {
            panic!()
        };
        assert!(e.message.contains("reading stops"), "{e}");
    }

    #[test]
    fn streams_are_apart() {
        let mut steps = TimeSteps::default();
        steps.check(&imu(1.0));
        let mut mag = MagSample::default();
        mag.header.sample_ns = 500_000_000_000;
        assert_eq!(steps.check(&SensorSample::Magnetometer(mag)), Step::Accept);
        assert_eq!(steps.check(&imu(2.0)), Step::Accept);
    }
}
