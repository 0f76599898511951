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
//!
//! No length in the file is trusted:
//! * the file is fed to the streaming reader [`READ_PIECE`] bytes at a time, so a record that
//!   claims more bytes than the file has ends the reading at the file's end, with an error,
//!   instead of allocating what it claims, and no record may be longer than the file;
//! * chunks are decompressed here, not by the streaming reader (whose decompression loop spins
//!   forever on a chunk whose sizes disagree): the output grows with what the compressed data
//!   really holds, up to the chunk's stated size and at most [`MAX_CHUNK_BYTES`], and every
//!   record inside must fit in what is left of the chunk;
//! * the records this reader needs (schema, channel, message, chunk) are parsed here with every
//!   inner length checked against the record: `mcap::parse_record` reserves what a string's
//!   length claims (up to 4 GiB) before reading it. The others are skipped unparsed.
//!
//! Sample times go through [`crate::time_step`] per channel and publisher.

use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use mcap::records::op;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde_json::Value;
use shm_types::{
    ClimateSample, GnssFix, Header, ImuSample, MagSample, OdometrySample, RangeSample, SensorKind,
};

use crate::error::{FormatError, LineError, Position, Problem};
use crate::record::SensorSample;
use crate::time_step::{Step, TimeSteps};

/// Bytes handed to the MCAP reader at once, whatever it asks for.
pub const READ_PIECE: usize = 64 * 1024;

/// Largest decompressed chunk: the logger's chunks are `chunk_size_bytes` (256 KiB by default;
/// the configuration allows at most this).
pub const MAX_CHUNK_BYTES: u64 = 64 * 1024 * 1024;

/// An MCAP record's opcode and length.
const OPCODE_LEN_SIZE: usize = 1 + 8;

/// The sensor whose records a schema holds: `shmfusion.{payload type name}`, as the logger
/// names them.
fn schema_kind(name: &str) -> Option<SensorKind> {
    let payload = name.strip_prefix("shmfusion.")?;
    SensorKind::ALL
        .into_iter()
        .find(|kind| kind.payload_name() == payload)
}

/// A problem with the file, and whether reading can go on after it.
struct Problematic {
    error: FormatError,
    fatal: bool,
}

/// What the records read so far declared, and the samples' time check.
struct Declared {
    path: PathBuf,
    schemas: HashMap<u16, Option<SensorKind>>,
    channels: HashMap<u16, (String, Option<SensorKind>)>,
    messages: u64,
    steps: TimeSteps,
}

impl Declared {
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

    fn fatal(&self, message: impl Into<String>) -> Problematic {
        Problematic {
            error: self.error(message),
            fatal: true,
        }
    }

    /// One record (not a chunk): the sensor sample it is, if it is one.
    fn handle(&mut self, opcode: u8, data: &[u8]) -> Result<Option<SensorSample>, Problematic> {
        match opcode {
            op::SCHEMA => {
                let (id, name) =
                    schema(data).map_err(|e| self.fatal(format!("bad schema record: {e}")))?;
                self.schemas.insert(id, schema_kind(name));
            }
            op::CHANNEL => {
                let (id, schema_id, topic) =
                    channel(data).map_err(|e| self.fatal(format!("bad channel record: {e}")))?;
                let schema = self.schemas.get(&schema_id).copied().flatten();
                self.channels.insert(id, (topic.to_string(), schema));
            }
            op::MESSAGE => {
                self.messages += 1;
                let mut r = Fields::new(data);
                let channel_id = r
                    .u16()
                    .map_err(|e| self.fatal(format!("bad message record: {e}")))?;
                // sequence (u32), log_time and publish_time (u64), then the payload.
                let payload = r
                    .skip(4 + 8 + 8)
                    .map(|()| r.rest())
                    .map_err(|e| self.fatal(format!("bad message record: {e}")))?;
                let Some((topic, schema)) = self.channels.get(&channel_id) else {
                    return Err(self.fatal(format!(
                        "message on channel {channel_id} that the file never declared"
                    )));
                };
                let Some(schema) = *schema else {
                    return Ok(None);
                };
                let at = |e: LineError, fatal: bool| {
                    let mut error =
                        FormatError::at(&self.path, Position::Message(self.messages), e);
                    error.message = format!("{} (topic {topic})", error.message);
                    Problematic { error, fatal }
                };
                let record = decode(schema, payload).map_err(|e| at(e, false))?;
                return match self.steps.check(&record) {
                    Step::Accept => Ok(Some(record)),
                    Step::Refuse(e) => Err(at(e, false)),
                    Step::Stop(e) => Err(at(e, true)),
                };
            }
            // Indexes, statistics, metadata, attachments: nothing a sample needs.
            _ => {}
        }
        Ok(None)
    }
}

/// Reads the fields of one record, every length checked against what the record holds (the
/// `mcap` crate's record parser reserves whatever a string's length field claims, up to 4 GiB,
/// before it reads: it is not used on untrusted records).
struct Fields<'a> {
    data: &'a [u8],
}

impl<'a> Fields<'a> {
    fn new(data: &'a [u8]) -> Self {
        Fields { data }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if n > self.data.len() {
            return Err(format!(
                "a field of {n} bytes where {} are left",
                self.data.len()
            ));
        }
        let (head, rest) = self.data.split_at(n);
        self.data = rest;
        Ok(head)
    }

    fn skip(&mut self, n: usize) -> Result<(), String> {
        self.take(n).map(|_| ())
    }

    fn u16(&mut self) -> Result<u16, String> {
        Ok(u16::from_le_bytes(
            self.take(2)?.try_into().expect("2 bytes"),
        ))
    }

    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }

    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }

    /// A length-prefixed (u32) UTF-8 string.
    fn string(&mut self) -> Result<&'a str, String> {
        let len = self.u32()? as usize;
        std::str::from_utf8(self.take(len)?).map_err(|_| "a string that is not UTF-8".to_string())
    }

    fn rest(&mut self) -> &'a [u8] {
        std::mem::take(&mut self.data)
    }
}

/// A schema record's id and name.
fn schema(data: &[u8]) -> Result<(u16, &str), String> {
    let mut r = Fields::new(data);
    Ok((r.u16()?, r.string()?))
}

/// A channel record's id, schema id and topic.
fn channel(data: &[u8]) -> Result<(u16, u16, &str), String> {
    let mut r = Fields::new(data);
    Ok((r.u16()?, r.u16()?, r.string()?))
}

/// A chunk record's header, and its records' bytes as stored.
struct ChunkHeader<'a> {
    uncompressed_size: u64,
    compression: &'a str,
    compressed: &'a [u8],
}

fn chunk_header(data: &[u8]) -> Result<ChunkHeader<'_>, String> {
    let mut r = Fields::new(data);
    // message start and end time
    r.skip(16)?;
    let uncompressed_size = r.u64()?;
    let _crc = r.u32()?;
    let compression = r.string()?;
    let compressed_size = r.u64()?;
    let rest = r.rest();
    let compressed = usize::try_from(compressed_size)
        .ok()
        .and_then(|n| rest.get(..n))
        .ok_or_else(|| {
            format!(
                "a chunk claims {compressed_size} compressed bytes, it has {}",
                rest.len()
            )
        })?;
    Ok(ChunkHeader {
        uncompressed_size,
        compression,
        compressed,
    })
}

/// The records of the chunk being read, decompressed.
#[derive(Default)]
struct Chunk {
    data: Vec<u8>,
    at: usize,
}

impl Chunk {
    /// The next record's opcode and bytes; `Err` when the rest of the chunk is not a record.
    fn next(&mut self) -> Option<Result<(u8, &[u8]), String>> {
        let rest = &self.data[self.at..];
        let (&opcode, tail) = rest.split_first()?;
        let Some(len) = tail.get(..8) else {
            self.at = self.data.len();
            return Some(Err("a chunk ends inside a record's header".into()));
        };
        let len = u64::from_le_bytes(len.try_into().expect("8 bytes"));
        let available = (rest.len() - OPCODE_LEN_SIZE) as u64;
        if len > available {
            self.at = self.data.len();
            return Some(Err(format!(
                "a record in a chunk claims {len} bytes, the chunk has {available} left"
            )));
        }
        let start = self.at + OPCODE_LEN_SIZE;
        self.at = start + len as usize;
        Some(Ok((opcode, &self.data[start..self.at])))
    }
}

/// The chunk's records, decompressed: at most its stated size and [`MAX_CHUNK_BYTES`], and
/// exactly its stated size.
fn decompress(header: &ChunkHeader<'_>) -> Result<Vec<u8>, String> {
    let size = header.uncompressed_size;
    if size > MAX_CHUNK_BYTES {
        return Err(format!(
            "a chunk of {size} bytes uncompressed (at most {MAX_CHUNK_BYTES})"
        ));
    }
    let compressed = header.compressed;
    // Grows with the output, never to the stated size up front.
    let mut out = Vec::with_capacity((size as usize).min(READ_PIECE));
    let read = match header.compression {
        "" => compressed.take(size).read_to_end(&mut out),
        "zstd" => zstd::stream::read::Decoder::with_buffer(compressed)
            .and_then(|d| d.take(size).read_to_end(&mut out)),
        "lz4" => lz4::Decoder::new(compressed).and_then(|d| d.take(size).read_to_end(&mut out)),
        other => {
            return Err(format!(
                "unsupported chunk compression {}",
                crate::error::quote(other, 16)
            ))
        }
    };
    read.map_err(|e| format!("a chunk does not decompress: {e}"))?;
    if out.len() as u64 != size {
        return Err(format!(
            "a chunk decompresses to {} bytes, its header says {size}",
            out.len()
        ));
    }
    Ok(out)
}

/// The sensor samples of an MCAP log, in file order.
pub struct McapLog {
    file: File,
    reader: LinearReader,
    declared: Declared,
    chunk: Chunk,
    done: bool,
}

impl McapLog {
    pub fn open(path: &Path) -> Result<Self, FormatError> {
        let file =
            File::open(path).map_err(|e| FormatError::file(path, format!("cannot open: {e}")))?;
        let bytes = file
            .metadata()
            .map_err(|e| FormatError::file(path, format!("cannot open: {e}")))?
            .len();
        // No record (a chunk included) is longer than the file it is in.
        let limit = usize::try_from(bytes).unwrap_or(usize::MAX);
        let options = LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_record_length_limit(limit);
        Ok(McapLog {
            file,
            reader: LinearReader::new_with_options(options),
            declared: Declared {
                path: path.to_path_buf(),
                schemas: HashMap::new(),
                channels: HashMap::new(),
                messages: 0,
                steps: TimeSteps::default(),
            },
            chunk: Chunk::default(),
            done: false,
        })
    }

    /// The next sensor sample, `Ok(None)` at the end.
    fn step(&mut self) -> Result<Option<SensorSample>, Problematic> {
        loop {
            // The current chunk's records first.
            while let Some(next) = self.chunk.next() {
                let (opcode, data) = next.map_err(|e| self.declared.fatal(e))?;
                if let Some(sample) = self.declared.handle(opcode, data)? {
                    return Ok(Some(sample));
                }
            }
            let event = match self.reader.next_event() {
                None => return Ok(None),
                Some(Err(e)) => {
                    return Err(self
                        .declared
                        .fatal(format!("not a readable MCAP file: {e}")))
                }
                Some(Ok(event)) => event,
            };
            let (opcode, data) = match event {
                LinearReadEvent::ReadRequest(need) => {
                    match self.file.read(self.reader.insert(need.min(READ_PIECE))) {
                        Ok(n) => self.reader.notify_read(n),
                        // Nothing was read; 0 would tell the reader the file ended.
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                        Err(e) => return Err(self.declared.fatal(format!("read error: {e}"))),
                    }
                    continue;
                }
                LinearReadEvent::Record { opcode, data } => (opcode, data),
            };
            if opcode == op::CHUNK {
                let records = chunk_header(data).and_then(|header| decompress(&header));
                self.chunk = Chunk {
                    data: records.map_err(|e| self.declared.fatal(format!("bad chunk: {e}")))?,
                    at: 0,
                };
                continue;
            }
            if let Some(sample) = self.declared.handle(opcode, data)? {
                return Ok(Some(sample));
            }
        }
    }
}

impl Iterator for McapLog {
    type Item = Result<SensorSample, FormatError>;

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
            // A broken file cannot be resynchronised: report once, then stop. A bad message or
            // a refused sample time leaves the records in step: reading goes on.
            Err(Problematic { error, fatal }) => {
                self.done = fatal;
                Some(Err(error))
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

    fn signed(&self, name: &str) -> Result<i64, LineError> {
        let (value, path) = self.get(name)?;
        value
            .as_i64()
            .ok_or_else(|| LineError::field(path, format!("expected an integer, found {value}")))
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

fn decode(kind: SensorKind, data: &[u8]) -> Result<SensorSample, LineError> {
    let value: Value = serde_json::from_slice(data)
        .map_err(|e| LineError::line(Problem::Format, format!("not JSON: {e}")))?;
    let o = Object {
        value: &value,
        path: String::new(),
    };
    let header = o.header()?;
    Ok(match kind {
        SensorKind::Imu => SensorSample::Imu(ImuSample {
            header,
            specific_force_m_s2: o.floats3("specific_force_m_s2")?,
            angular_rate_rad_s: o.floats3("angular_rate_rad_s")?,
            temperature_c: o.float("temperature_c")?,
        }),
        SensorKind::Magnetometer => SensorSample::Magnetometer(MagSample {
            header,
            field_ut: o.floats3("field_ut")?,
        }),
        SensorKind::Climate => SensorSample::Climate(ClimateSample {
            header,
            temperature_c: o.float("temperature_c")?,
            pressure_pa: o.float("pressure_pa")?,
            humidity_percent: o.float("humidity_percent")?,
        }),
        SensorKind::Ultrasonic => SensorSample::Ultrasonic(RangeSample {
            header,
            echo_count: o.unsigned("echo_count")?,
            counter_period_s: o.float("counter_period_s")?,
            speed_of_sound_m_s: o.float("speed_of_sound_m_s")?,
            distance_m: o.float("distance_m")?,
            valid: o.bool("valid")?,
            reserved: [0; 7],
        }),
        SensorKind::Gnss => SensorSample::Gnss(GnssFix {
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
        SensorKind::Odometry => SensorSample::Odometry(OdometrySample {
            header,
            left_ticks: o.signed("left_ticks")?,
            right_ticks: o.signed("right_ticks")?,
            left_speed_m_s: o.float("left_speed_m_s")?,
            right_speed_m_s: o.float("right_speed_m_s")?,
            forward_speed_m_s: o.float("forward_speed_m_s")?,
            yaw_rate_rad_s: o.float("yaw_rate_rad_s")?,
        }),
    })
}
