//! A process built against a different payload layout (v999), for the layout-refusal test: it
//! tries to publish or subscribe to the IMU channel of a pipeline and must be refused.
//!
//! `shmfusion-test-layout-v999 PREFIX publish|subscribe OWNER [SECONDS]`

use std::process::ExitCode;

use iceoryx2::prelude::ZeroCopySend;
use shm_types::{AnySample, Channel, Header, ImuSample, Payload, SensorKind};
use shmfusion_runtime::bus::{Bus, BusError};
use shmfusion_runtime::{Publisher, Subscriber};

/// The IMU payload as a future build might lay it out.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("shmfusion/v999/ImuSample")]
struct ImuSampleV999 {
    header: Header,
    sample: ImuSample,
    extra: [f64; 4],
}

impl Payload for ImuSampleV999 {
    const CHANNEL: Channel = Channel::Sensor(SensorKind::Imu);
    const LAYOUT: u32 = 999;
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    /// As the IMU sample it carries (this build's readers see that much of it).
    fn into_any(self) -> AnySample {
        self.sample.into_any()
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let [_, prefix, role, owner, rest @ ..] = args.as_slice() else {
        eprintln!("usage: shmfusion-test-layout-v999 PREFIX publish|subscribe OWNER [SECONDS]");
        return ExitCode::from(2);
    };
    let hold_s: f64 = rest.first().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    // Holds the port (and so the service) open so that a correct-layout process can be tested
    // against it.
    // SIGTERM ends the hold early, and the process still leaves cleanly.
    let shutdown = match shmfusion_runtime::Shutdown::install() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let until = std::time::Instant::now() + std::time::Duration::from_secs_f64(hold_s);
    let hold = || {
        while !shutdown.requested() && std::time::Instant::now() < until {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    };
    let result = Bus::open(prefix, "layout-v999").and_then(|bus| {
        match role.as_str() {
            "publish" => Publisher::<ImuSampleV999>::create_for(&bus, owner).map(|_port| hold()),
            _ => Subscriber::<ImuSampleV999>::create(&bus, owner).map(|_port| hold()),
        }?;
        bus.close();
        Ok(())
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e @ BusError::LayoutMismatch { .. }) => {
            eprintln!("refused: {e}");
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
