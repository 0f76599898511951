//! shmfusion's own MCAP logs, read back into the payloads that were logged.
//!
//! The logger writes each payload as JSON with a JSON Schema named `shmfusion.{Type}`; this reader
//! turns every message of a sensor channel back into that payload, field for field, headers
//! included (`seq`, `sample_ns`, `publish_ns`, `source_id`). Floats are read with
//! `serde_json`'s `float_roundtrip`, so every finite value comes back bit for bit. JSON has no
//! NaN or infinity: the logger writes them as `null`, and `null` reads back as NaN. Messages of
//! other channels (fused states, commands, health) are skipped: they are not sensor samples.
//!
//! The file is read in order with MCAP's streaming reader, so memory stays at one chunk
//! whatever the length of the log. Messages come in file order, which is the logger's drain
//! order, not strictly time order across channels: see [`crate::TimeOrdered`].

use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use mcap::records::Record as McapRecord;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};
use serde_json::Value;
use shm_types::{ClimateSample, GnssFix, Header, ImuSample, MagSample, RangeSample};

use crate::error::{FormatError, LineError, Position, Problem};
use crate::record::Record;

/// The payloads this reader decodes, by schema name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SensorSchema {
    Imu,
    Magnetometer,
    Climate,
    Ultrasonic,
    Gnss,
}

impl SensorSchema {
    fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "shmfusion.ImuSample" => SensorSchema::Imu,
            "shmfusion.MagSample" => SensorSchema::Magnetometer,
            "shmfusion.ClimateSample" => SensorSchema::Climate,
            "shmfusion.RangeSample" => SensorSchema::Ultrasonic,
            "shmfusion.GnssFix" => SensorSchema::Gnss,
            _ => return None,
        })
    }
}

/// The sensor samples of an MCAP log, in file order.
pub struct McapLog {
    path: PathBuf,
    file: File,
    reader: LinearReader,
    schemas: HashMap<u16, Option<SensorSchema>>,
    channels: HashMap<u16, (String, Option<SensorSchema>)>,
    messages: u64,
    done: bool,
}

impl McapLog {
    pub fn open(path: &Path) -> Result<Self, FormatError> {
        let file =
            File::open(path).map_err(|e| FormatError::file(path, format!("cannot open: {e}")))?;
        Ok(McapLog {
            path: path.to_path_buf(),
            file,
            reader: LinearReader::new(),
            schemas: HashMap::new(),
            channels: HashMap::new(),
            messages: 0,
            done: false,
        })
    }

    fn error(&self, message: impl Into<String>) -> FormatError {
        let position = match self.messages {
            0 => Position::File,
            n => Position::Message(n),
        };
        FormatError::at(
            &self.path,
            position,
            LineError::line(Problem::Format, message),
        )
    }

    /// The next sensor sample, `Ok(None)` at the end.
    fn step(&mut self) -> Result<Option<Record>, FormatError> {
        loop {
            let event = match self.reader.next_event() {
                None => return Ok(None),
                Some(Err(e)) => return Err(self.error(format!("not a readable MCAP file: {e}"))),
                Some(Ok(event)) => event,
            };
            let (opcode, data) = match event {
                LinearReadEvent::ReadRequest(need) => {
                    let read = self.file.read(self.reader.insert(need));
                    match read {
                        Ok(n) => self.reader.notify_read(n),
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {
                            self.reader.notify_read(0)
                        }
                        Err(e) => return Err(self.error(format!("read error: {e}"))),
                    }
                    continue;
                }
                LinearReadEvent::Record { opcode, data } => (opcode, data),
            };
            let record = match mcap::parse_record(opcode, data) {
                Ok(record) => record,
                Err(e) => return Err(self.error(format!("bad record: {e}"))),
            };
            match record {
                McapRecord::Schema { header, .. } => {
                    self.schemas
                        .insert(header.id, SensorSchema::from_name(&header.name));
                }
                McapRecord::Channel(channel) => {
                    let schema = self.schemas.get(&channel.schema_id).copied().flatten();
                    self.channels.insert(channel.id, (channel.topic, schema));
                }
                McapRecord::Message { header, data } => {
                    self.messages += 1;
                    let Some((topic, schema)) = self.channels.get(&header.channel_id) else {
                        return Err(self.error(format!(
                            "message on channel {} that the file never declared",
                            header.channel_id
                        )));
                    };
                    let Some(schema) = *schema else { continue };
                    let topic = topic.clone();
                    let data = data.into_owned();
                    return decode(schema, &data).map(Some).map_err(|e| {
                        let mut e =
                            FormatError::at(&self.path, Position::Message(self.messages), e);
                        e.message = format!("{} (topic {topic})", e.message);
                        e
                    });
                }
                _ => {}
            }
        }
    }
}

impl Iterator for McapLog {
    type Item = Result<Record, FormatError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.step() {
            Ok(Some(record)) => Some(Ok(record)),
            Ok(None) => {
                self.done = true;
                None
            }
            Err(e) => {
                // A broken file cannot be resynchronised: report once, then stop.
                self.done = true;
                Some(Err(e))
            }
        }
    }
}

/// One message's JSON object, read field by field so that an error names the field.
struct Object<'a> {
    value: &'a Value,
    path: String,
}

impl<'a> Object<'a> {
    fn get(&self, name: &str) -> Result<(&'a Value, String), LineError> {
        let path = if self.path.is_empty() {
            name.to_string()
        } else {
            format!("{}.{name}", self.path)
        };
        match self.value.get(name) {
            Some(value) => Ok((value, path)),
            None => Err(LineError::field(path, "missing")),
        }
    }

    fn object(&self, name: &str) -> Result<Object<'a>, LineError> {
        let (value, path) = self.get(name)?;
        Ok(Object { value, path })
    }

    fn float(&self, name: &str) -> Result<f64, LineError> {
        let (value, path) = self.get(name)?;
        float(value, &path)
    }

    fn floats3(&self, name: &str) -> Result<[f64; 3], LineError> {
        let (value, path) = self.get(name)?;
        match value.as_array().map(Vec::as_slice) {
            Some([x, y, z]) => Ok([
                float(x, &format!("{path}[0]"))?,
                float(y, &format!("{path}[1]"))?,
                float(z, &format!("{path}[2]"))?,
            ]),
            _ => Err(LineError::field(path, "expected an array of 3 numbers")),
        }
    }

    fn unsigned(&self, name: &str) -> Result<u64, LineError> {
        let (value, path) = self.get(name)?;
        value.as_u64().ok_or_else(|| {
            LineError::field(path, format!("expected an unsigned integer, found {value}"))
        })
    }

    fn u32(&self, name: &str) -> Result<u32, LineError> {
        let x = self.unsigned(name)?;
        u32::try_from(x).map_err(|_| {
            LineError::field(
                self.get(name).map(|p| p.1).unwrap_or_default(),
                "out of range",
            )
        })
    }

    fn bool(&self, name: &str) -> Result<bool, LineError> {
        let (value, path) = self.get(name)?;
        value
            .as_bool()
            .ok_or_else(|| LineError::field(path, format!("expected true or false, found {value}")))
    }

    fn header(&self) -> Result<Header, LineError> {
        let h = self.object("header")?;
        Ok(Header {
            seq: h.unsigned("seq")?,
            sample_ns: h.unsigned("sample_ns")?,
            publish_ns: h.unsigned("publish_ns")?,
            source_id: h.u32("source_id")?,
            // Padding: logs before layout v3's readable records wrote it, newer ones do not.
            reserved: 0,
        })
    }
}

/// A JSON number, or `null` for the NaN the logger could not write.
fn float(value: &Value, path: &str) -> Result<f64, LineError> {
    match value {
        Value::Null => Ok(f64::NAN),
        _ => value
            .as_f64()
            .ok_or_else(|| LineError::field(path, format!("expected a number, found {value}"))),
    }
}

fn decode(schema: SensorSchema, data: &[u8]) -> Result<Record, LineError> {
    let value: Value = serde_json::from_slice(data)
        .map_err(|e| LineError::line(Problem::Format, format!("not JSON: {e}")))?;
    let o = Object {
        value: &value,
        path: String::new(),
    };
    let header = o.header()?;
    Ok(match schema {
        SensorSchema::Imu => Record::Imu(ImuSample {
            header,
            specific_force_m_s2: o.floats3("specific_force_m_s2")?,
            angular_rate_rad_s: o.floats3("angular_rate_rad_s")?,
            temperature_c: o.float("temperature_c")?,
        }),
        SensorSchema::Magnetometer => Record::Magnetometer(MagSample {
            header,
            field_ut: o.floats3("field_ut")?,
        }),
        SensorSchema::Climate => Record::Climate(ClimateSample {
            header,
            temperature_c: o.float("temperature_c")?,
            pressure_pa: o.float("pressure_pa")?,
            humidity_percent: o.float("humidity_percent")?,
        }),
        SensorSchema::Ultrasonic => Record::Ultrasonic(RangeSample {
            header,
            echo_count: o.unsigned("echo_count")?,
            counter_period_s: o.float("counter_period_s")?,
            speed_of_sound_m_s: o.float("speed_of_sound_m_s")?,
            distance_m: o.float("distance_m")?,
            valid: o.bool("valid")?,
            reserved: [0; 7],
        }),
        SensorSchema::Gnss => Record::Gnss(GnssFix {
            header,
            latitude_rad: o.float("latitude_rad")?,
            longitude_rad: o.float("longitude_rad")?,
            height_m: o.float("height_m")?,
            velocity_ned_m_s: o.floats3("velocity_ned_m_s")?,
            horizontal_accuracy_m: o.float("horizontal_accuracy_m")?,
            vertical_accuracy_m: o.float("vertical_accuracy_m")?,
            speed_accuracy_m_s: o.float("speed_accuracy_m_s")?,
            // The number beside the name; older logs have the number as `fix_kind`.
            fix_kind: match o.value.get("fix_kind_code") {
                Some(_) => o.u32("fix_kind_code")?,
                None => o.u32("fix_kind")?,
            },
            satellites: o.u32("satellites")?,
        }),
    })
}
