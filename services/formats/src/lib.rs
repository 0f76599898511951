//! Readers that turn recorded sensor files and device lines into shmfusion payloads, in SI units
//! and the body frame (FLU), with their sample times. Pure: files in, payloads out, no IPC.
//!
//! ```no_run
//! use shmfusion_formats::{open, Format, SensorSample};
//! for item in open("sensor_data.csv".as_ref(), &Format::Xio)? {
//!     match item {
//!         Ok(SensorSample::Imu(imu)) => println!("{} {:?}", imu.header.sample_ns, imu.angular_rate_rad_s),
//!         Ok(_) => {}
//!         Err(e) => eprintln!("{e}"), // one bad line; reading goes on
//!     }
//! }
//! # Ok::<(), shmfusion_formats::FormatError>(())
//! ```
//!
//! | format | module | records |
//! |---|---|---|
//! | x-io CSV (deg/s, g, µT) | [`xio`] | an IMU and a magnetometer sample per row |
//! | the dissertation's device line | [`device`] | an IMU and a magnetometer sample per line |
//! | NMEA 0183 GGA/RMC/VTG | [`nmea`] | a GNSS fix per epoch |
//! | shmfusion's MCAP logs | [`mcap_log`] | every logged sensor sample, headers and all |
//!
//! Every reader streams (memory is bounded by one line or one MCAP record, whatever lengths
//! the file claims). A bad line is one `Err` naming file, line and field, and reading goes on;
//! a broken MCAP file ends after its `Err`, and so does a text file that is not of its format
//! (a wrong header, or no sample in its first lines). Sample times are checked too: a step of
//! more than [`MAX_TIME_STEP_NS`] between consecutive samples of one stream is refused (see
//! [`time_step`]). [`sniff`] tells the format from a file's content. Text files come in time order; wrap an MCAP log in [`TimeOrdered`] (or use
//! [`open_time_ordered`]) for one time-ordered stream across channels.

pub mod device;
pub mod error;
pub mod lines;
pub mod mcap_log;
pub mod nmea;
pub mod odometry;
pub mod ordered;
pub mod record;
pub mod sniff;
pub mod text_file;
pub mod time_step;
pub mod xio;

mod fields;

use std::path::Path;

pub use device::DeviceScale;
pub use error::{FormatError, LineError, Position, Problem};
pub use nmea::NmeaSettings;
pub use odometry::Wheels;
pub use ordered::{TimeOrdered, DEFAULT_HORIZON_NS};
pub use record::SensorSample;
pub use sniff::{sniff, Content};
pub use time_step::MAX_TIME_STEP_NS;

/// A file format with the settings it needs.
#[derive(Debug, Clone, PartialEq)]
pub enum Format {
    /// x-io Technologies' sensor CSV.
    Xio,
    /// The dissertation's device line, with the scale factors of its raw codes.
    Device(DeviceScale),
    /// NMEA 0183 sentences.
    Nmea(NmeaSettings),
    /// shmfusion's MCAP log.
    Mcap,
}

/// The records of a file, one `Result` per record or bad line.
pub type Records = Box<dyn Iterator<Item = Result<SensorSample, FormatError>> + Send>;

/// Opens `path` as `format`. Fails only when the file cannot be opened; everything else is an
/// `Err` item of the iteration.
pub fn open(path: &Path, format: &Format) -> Result<Records, FormatError> {
    use text_file::TextFile;
    Ok(match format {
        Format::Xio => Box::new(TextFile::open(path, xio::XioFormat::default())?),
        Format::Device(scale) => Box::new(TextFile::open(
            path,
            device::DeviceFormat { scale: *scale },
        )?),
        Format::Nmea(settings) => Box::new(TextFile::open(path, nmea::NmeaFormat::new(*settings))?),
        Format::Mcap => Box::new(mcap_log::McapLog::open(path)?),
    })
}

/// [`open`], with the records put into time order (see [`TimeOrdered`]).
pub fn open_time_ordered(
    path: &Path,
    format: &Format,
) -> Result<TimeOrdered<Records>, FormatError> {
    Ok(TimeOrdered::new(open(path, format)?, DEFAULT_HORIZON_NS))
}
