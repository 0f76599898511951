//! The MCAP file being written.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression as McapCompression, WriteOptions, Writer};
use shm_types::LAYOUT_VERSION;
use shmfusion_config::{Compression, LoggerSettings};
use shmfusion_runtime::any_subscriber::AnySubscriber;
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::ProcessContext;

/// `{log_dir}/{prefix}-{unix seconds}-{pid}.mcap`: unique per run without a calendar library.
pub fn default_path(log_dir: &Path, prefix: &str) -> PathBuf {
    let unix_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    log_dir.join(format!("{prefix}-{unix_s}-{}.mcap", std::process::id()))
}

pub struct Recorder {
    path: PathBuf,
    writer: Writer<BufWriter<File>>,
    /// MCAP channel id of each subscriber, in the same order.
    channel_ids: Vec<u16>,
    counts: BTreeMap<String, u64>,
}

impl Recorder {
    pub fn create(
        path: &Path,
        settings: &LoggerSettings,
        context: &ProcessContext,
        subscribers: &[Box<dyn AnySubscriber>],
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
            .write_metadata(&run_metadata(context))
            .map_err(|e| with_path("cannot write metadata", &e))?;
        let mut channel_ids = Vec::with_capacity(subscribers.len());
        for s in subscribers {
            let schema = writer
                .add_schema(s.schema_name(), "jsonschema", s.json_schema().as_bytes())
                .map_err(|e| with_path("cannot add a schema", &e))?;
            let published = s.published();
            let metadata = BTreeMap::from([
                ("owner".to_string(), published.owner.clone()),
                ("process".to_string(), published.process.clone()),
                ("nominal_rate_hz".to_string(), published.rate_hz.to_string()),
            ]);
            let id = writer
                .add_channel(schema, &published.topic(), "json", &metadata)
                .map_err(|e| with_path("cannot add a channel", &e))?;
            channel_ids.push(id);
        }
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            channel_ids,
            counts: BTreeMap::new(),
        })
    }

    /// Writes every queued sample of every subscriber.
    pub fn take(&mut self, subscribers: &[Box<dyn AnySubscriber>]) -> anyhow::Result<()> {
        for (s, &channel_id) in subscribers.iter().zip(&self.channel_ids) {
            let mut failure = None;
            let writer = &mut self.writer;
            // An imported channel's header times are another host's clock: its log time is
            // when it reached this logger, on this host's clock; the header (and the publish
            // time) keep the remote times.
            let imported = s.published().imported_from.is_some();
            let written = s.drain_json(&mut |header, json| {
                let message = MessageHeader {
                    channel_id,
                    // MCAP sequences are 32-bit; the header's 64-bit one wraps here.
                    sequence: header.seq as u32,
                    log_time: if imported {
                        shmfusion_runtime::clock::monotonic_ns()
                    } else {
                        header.sample_ns
                    },
                    publish_time: header.publish_ns,
                };
                if failure.is_none() {
                    if let Err(e) = writer.write_to_known_channel(&message, json) {
                        failure = Some(e);
                    }
                }
            })?;
            if let Some(e) = failure {
                return Err(self.write_error("cannot write a message", e));
            }
            *self.counts.entry(s.published().topic()).or_default() += written as u64;
        }
        Ok(())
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
fn run_metadata(context: &ProcessContext) -> Metadata {
    let unix_ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    let monotonic = monotonic_ns();
    Metadata {
        name: "shmfusion".to_string(),
        metadata: BTreeMap::from([
            ("prefix".to_string(), context.prefix.clone()),
            ("layout_version".to_string(), LAYOUT_VERSION.to_string()),
            ("clock".to_string(), "CLOCK_MONOTONIC".to_string()),
            // Add to a log time to get Unix time (ns).
            (
                "unix_minus_monotonic_ns".to_string(),
                (unix_ns as i128 - monotonic as i128).to_string(),
            ),
            ("motion_epoch_ns".to_string(), context.epoch_ns.to_string()),
            ("config".to_string(), context.config.to_toml()),
        ]),
    }
}
