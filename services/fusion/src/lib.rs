//! What the fusion daemon shares with offline replay (`shmfusion replay`): the estimator engine
//! built from a configuration, sensor payloads turned into engine samples, and engine outputs
//! turned into fused states. The daemon adds only the IPC and the clock around these.

pub mod fused;
pub mod samples;
pub mod setup;
