//! The MCAP file being written.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression as McapCompression, WriteOptions, Writer};
use shm_types::AnySample;
use shm_types::PublishedChannel;
use shm_types::LAYOUT_VERSION;
use shmfusion_config::{Compression, LoggerSettings};
use shmfusion_process::ProcessContext;
use shmfusion_record::loss::LossRecord;
use shmfusion_record::{outputs, schema, Encoder, UnixClock};
use shmfusion_runtime::clock::monotonic_ns;

/// The topic of the logger's own account of what it lost.
pub const LOSS_TOPIC: &str = "/logger/loss";

/// `{log_dir}/{prefix}-{unix seconds}-{pid}.mcap`: unique per run without a calendar library.
pub fn default_path(log_dir: &Path, prefix: &str) -> PathBuf {
    let unix_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    log_dir.join(format!("{prefix}-{unix_s}-{}.mcap", std::process::id()))
}

/// What a reader needs to interpret the file, taken from the process before the writer thread
/// starts.
pub struct RunInfo {
    pub prefix: String,
    pub epoch_ns: u64,
    pub config_toml: String,
}

impl RunInfo {
    pub fn of(context: &ProcessContext) -> Self {
        Self {
            prefix: context.prefix.clone(),
            epoch_ns: context.epoch_ns,
            config_toml: context.config.to_toml(),
        }
    }
}

pub struct Recorder {
    path: PathBuf,
    writer: Writer<BufWriter<File>>,
    encoder: Encoder,
    /// MCAP channel ids of each published channel's outputs, in the same order.
    channel_ids: Vec<Vec<u16>>,
    topics: Vec<Vec<String>>,
    /// Whether each published channel is imported by a bridge from another host.
    imported: Vec<bool>,
    loss_channel: u16,
    loss_seq: u32,
    counts: BTreeMap<String, u64>,
}

impl Recorder {
    pub fn create(
        path: &Path,
        settings: &LoggerSettings,
        run: &RunInfo,
        channels: &[PublishedChannel],
        clock: UnixClock,
    ) -> anyhow::Result<Self> {
        let with_path = |what: &str, e: &dyn std::fmt::Display| {
            anyhow::anyhow!("{}: {what}: {e}", path.display())
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| with_path("cannot create the directory", &e))?;
        }
        let (file, path) = create_new(path)?;
        let path = path.as_path();
        let with_path = |what: &str, e: &dyn std::fmt::Display| {
            anyhow::anyhow!("{}: {what}: {e}", path.display())
        };
        let compression = match settings.compression {
            Compression::Zstd => Some(McapCompression::Zstd),
            Compression::Lz4 => Some(McapCompression::Lz4),
            Compression::None => None,
        };
        let mut writer = WriteOptions::new()
            .compression(compression)
            .chunk_size(Some(settings.chunk_size_bytes))
            .profile("")
            .library(format!("shmfusion {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| with_path("cannot start the MCAP file", &e))?;
        writer
            .write_metadata(&run_metadata(run, &clock))
            .map_err(|e| with_path("cannot write metadata", &e))?;
        let mut channel_ids = Vec::with_capacity(channels.len());
        let mut topics = Vec::with_capacity(channels.len());
        let add = |writer: &mut Writer<_>, output: &shmfusion_record::Output| {
            let schema = writer
                .add_schema(
                    &output.schema.name,
                    &output.schema.encoding,
                    &output.schema.data,
                )
                .map_err(|e| with_path("cannot add a schema", &e))?;
            writer
                .add_channel(
                    schema,
                    &output.topic,
                    &output.message_encoding,
                    &output.metadata,
                )
                .map_err(|e| with_path("cannot add a channel", &e))
        };
        for published in channels {
            let outs = outputs(published);
            let mut ids = Vec::with_capacity(outs.len());
            for output in &outs {
                ids.push(add(&mut writer, output)?);
            }
            channel_ids.push(ids);
            topics.push(outs.into_iter().map(|o| o.topic).collect());
        }
        let loss = shmfusion_record::Output {
            topic: LOSS_TOPIC.to_string(),
            schema: schema::json_schema::<LossRecord>(),
            message_encoding: "json".to_string(),
            metadata: BTreeMap::new(),
        };
        let loss_channel = add(&mut writer, &loss)?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            encoder: Encoder::new(clock),
            channel_ids,
            topics,
            imported: channels.iter().map(|c| c.imported_from.is_some()).collect(),
            loss_channel,
            loss_seq: 0,
            counts: BTreeMap::new(),
        })
    }

    /// Writes one sample of published channel `index`, drained at `drained_ns`: its record
    /// and its well-known messages. An imported channel's header times are another host's
    /// clock: its log and publish times are when it reached this logger, on this host's
    /// clock (the header in the message keeps the remote times).
    pub fn write(
        &mut self,
        index: usize,
        sample: &AnySample,
        drained_ns: u64,
    ) -> anyhow::Result<()> {
        let received = self.imported[index].then(|| self.encoder.clock().unix_ns(drained_ns));
        let ids = &self.channel_ids[index];
        let topics = &self.topics[index];
        // MCAP sequences are 32-bit; the header's 64-bit one wraps here.
        let sequence = sample.header().seq as u32;
        let writer = &mut self.writer;
        let counts = &mut self.counts;
        let mut failure = None;
        self.encoder.encode(sample, &|_| true, &mut |m| {
            if failure.is_some() {
                return;
            }
            let header = MessageHeader {
                channel_id: ids[m.output],
                sequence,
                log_time: received.unwrap_or(m.log_time_unix_ns),
                publish_time: received.unwrap_or(m.publish_time_unix_ns),
            };
            match writer.write_to_known_channel(&header, m.data) {
                Ok(()) => *counts.entry(topics[m.output].clone()).or_default() += 1,
                Err(e) => failure = Some(e),
            }
        });
        match failure {
            Some(e) => Err(self.write_error("cannot write a message", e)),
            None => Ok(()),
        }
    }

    /// Writes the logger's account of its losses.
    pub fn write_loss(&mut self, record: &LossRecord) -> anyhow::Result<()> {
        let data = serde_json::to_vec(record).expect("plain numbers and names");
        let header = MessageHeader {
            channel_id: self.loss_channel,
            sequence: self.loss_seq,
            log_time: record.time_unix_ns,
            publish_time: record.time_unix_ns,
        };
        self.loss_seq = self.loss_seq.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, &data)
            .map_err(|e| self.write_error("cannot write the loss record", e))?;
        *self.counts.entry(LOSS_TOPIC.to_string()).or_default() += 1;
        Ok(())
    }

    pub fn clock(&self) -> &UnixClock {
        self.encoder.clock()
    }

    /// Closes the open chunk and pushes it to the file.
    pub fn flush(&mut self) -> anyhow::Result<()> {
        self.writer
            .flush()
            .map_err(|e| self.write_error("cannot flush", e))
    }

    /// Writes the summary and closes the file; returns the message count per topic.
    pub fn finish(mut self) -> anyhow::Result<BTreeMap<String, u64>> {
        self.writer
            .finish()
            .map_err(|e| self.write_error("cannot finish", e))?;
        Ok(self.counts)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A write failure, said plainly when the disk (or the file size limit) is full.
    fn write_error(&self, what: &str, e: mcap::McapError) -> anyhow::Error {
        let (full, e) = match &e {
            mcap::McapError::Io(io) => (
                matches!(
                    io.raw_os_error(),
                    Some(libc::ENOSPC) | Some(libc::EFBIG) | Some(libc::EDQUOT)
                ),
                // The crate's own text does not say which error it was.
                format!("{e} ({io})"),
            ),
            _ => (false, e.to_string()),
        };
        if full {
            anyhow::anyhow!(
                "{}: {what}: {e}: the disk or the file size limit is full; the file is readable \
                 up to its last complete chunk (at most {} s before this), and recording stops",
                self.path.display(),
                crate::FLUSH_PERIOD_NS / 1_000_000_000
            )
        } else {
            anyhow::anyhow!("{}: {what}: {e}", self.path.display())
        }
    }
}

/// Creates `path`, never overwriting: a logger restarted after a crash finds its predecessor's
/// file there, and that file holds everything recorded before the crash. It then writes
/// `{stem}.{n}.mcap` beside it, with the first free `n`.
fn create_new(path: &Path) -> anyhow::Result<(File, PathBuf)> {
    let stem = path.with_extension("");
    let mut candidate = path.to_path_buf();
    for n in 1..1000 {
        match File::options()
            .write(true)
            .create_new(true)
            .open(&candidate)
        {
            Ok(file) => {
                if candidate != path {
                    tracing::warn!(
                        taken = %path.display(),
                        path = %candidate.display(),
                        "the log file exists (a previous run of this logger); writing a new one beside it"
                    );
                }
                return Ok((file, candidate));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                candidate = PathBuf::from(format!("{}.{n}.mcap", stem.display()));
            }
            Err(e) => anyhow::bail!("{}: cannot create: {e}", candidate.display()),
        }
    }
    anyhow::bail!(
        "{}: 1000 log files of this name exist already",
        path.display()
    )
}

/// The `shmfusion` metadata record: what a reader needs to interpret the file.
fn run_metadata(run: &RunInfo, clock: &UnixClock) -> Metadata {
    Metadata {
        name: "shmfusion".to_string(),
        metadata: BTreeMap::from([
            ("prefix".to_string(), run.prefix.clone()),
            ("layout_version".to_string(), LAYOUT_VERSION.to_string()),
            // The messages' log and publish times are Unix ns; the headers' times in the
            // messages are CLOCK_MONOTONIC, as published.
            ("clock".to_string(), "CLOCK_MONOTONIC".to_string()),
            ("log_time".to_string(), "Unix ns".to_string()),
            // Add to a header time to get Unix time (ns): how the log times were made.
            (
                "unix_minus_monotonic_ns".to_string(),
                clock.unix_minus_monotonic_ns.to_string(),
            ),
            ("motion_epoch_ns".to_string(), run.epoch_ns.to_string()),
            (
                "recording_started_ns".to_string(),
                monotonic_ns().to_string(),
            ),
            ("config".to_string(), run.config_toml.clone()),
        ]),
    }
}
