//! The pieces every shmfusion process is built from: the iceoryx2 bus with its layout checks,
//! publishers that stamp headers, subscribers that count sequence gaps, a `CLOCK_MONOTONIC` clock,
//! absolute-deadline schedules, clean shutdown on SIGINT/SIGTERM, and process start-up.
//! Processes stay thin: they call [`process::run`] and write only their own loop.

pub mod any_publisher;
pub mod any_subscriber;
pub mod bench;
pub mod bus;
pub mod clock;
pub mod deadline_timer;
pub mod inbox;
pub mod phase_lock;
pub mod process;
pub mod publisher;
pub mod readiness;
pub mod schedule;
pub mod screen;
pub mod shutdown;
pub mod subscriber;
pub mod topology;
pub mod wait_mode;
pub mod wire;

pub use bus::{Bus, BusError};
pub use inbox::{Inbox, WaitParts};
pub use process::{run, ProcessContext};
pub use publisher::Publisher;
pub use schedule::Schedule;
pub use shutdown::Shutdown;
pub use subscriber::Subscriber;
pub use wait_mode::WaitMode;
