//! The MCAP logger's settings.

use serde::Serialize;

/// MCAP chunk size when the logger's `chunk_size_bytes` is absent.
pub const DEFAULT_CHUNK_SIZE_BYTES: u64 = 262_144;

/// Smallest accepted MCAP chunk: below this the per-chunk overhead dominates the data.
pub const MIN_CHUNK_SIZE_BYTES: u64 = 1024;

/// Settings of the MCAP logger.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggerSettings {
    pub compression: Compression,
    /// MCAP chunk size, bytes; at least [`MIN_CHUNK_SIZE_BYTES`].
    pub chunk_size_bytes: u64,
}

impl Default for LoggerSettings {
    fn default() -> Self {
        LoggerSettings {
            compression: Compression::Zstd,
            chunk_size_bytes: DEFAULT_CHUNK_SIZE_BYTES,
        }
    }
}

/// MCAP chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    Zstd,
    Lz4,
    None,
}

impl Compression {
    /// The `compression` value in the file.
    pub fn name(&self) -> &'static str {
        match self {
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
            Compression::None => "none",
        }
    }

    /// Every compression, for error messages that list the accepted values.
    pub fn all() -> [Compression; 3] {
        [Compression::Zstd, Compression::Lz4, Compression::None]
    }

    /// The inverse of [`Compression::name`].
    pub fn from_name(name: &str) -> Option<Compression> {
        Compression::all().into_iter().find(|c| c.name() == name)
    }
}
