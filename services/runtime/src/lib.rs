//! The transport every shmfusion process is built on: the iceoryx2 bus with its layout checks,
//! publishers that stamp headers, subscribers that count sequence gaps, the WaitSet inbox, a
//! `CLOCK_MONOTONIC` clock, absolute-deadline schedules, clean shutdown on SIGINT/SIGTERM and the
//! screening of received samples. It knows payloads and the bus, not the configuration: process
//! start-up (command line, configuration, readiness) is `shmfusion-process`.

pub mod any_publisher;
pub mod any_subscriber;
pub mod bench;
pub mod bus;
pub mod clock;
pub mod deadline_timer;
pub mod inbox;
pub mod phase_lock;
pub mod publisher;
pub mod schedule;
pub mod screen;
pub mod shutdown;
pub mod stale;
pub mod subscriber;
pub mod wait_mode;
pub mod wire;

pub use bus::{Bus, BusError};
pub use inbox::{Inbox, WaitParts};
pub use publisher::Publisher;
pub use schedule::Schedule;
pub use shutdown::Shutdown;
pub use subscriber::Subscriber;
pub use wait_mode::WaitMode;
