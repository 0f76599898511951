//! What makes a binary a shmfusion process: the shared command line, logging, the configuration
//! and the process's own entry in it, the bus opened under its name, readiness reported to
//! `shmfusion up`, and exit codes. Above the transport (`shmfusion-runtime`, which knows
//! payloads and the bus, not the configuration) and the configuration (`shmfusion-config`).

pub mod context;
pub mod readiness;

pub use context::{run, ProcessArgs, ProcessContext, EXIT_CONFIG, EXIT_LAYOUT};
