//! Another Unix user's attempt on a running pipeline, for the security test: it tries to open
//! the pipeline's shared-memory files directly, to join its bus, to read IMU samples and to
//! publish one. Prints one JSON line saying what worked.
//!
//! `shmfusion-test-intruder PREFIX VICTIM_UID VICTIM_IOX_ROOT [FILE...]`: the victim's domain
//! is named by its prefix, its user and the directory of its iceoryx2 files.

use std::time::{Duration, Instant};

use shm_types::ImuSample;
use shmfusion_runtime::bus::iceoryx_config_of;
use shmfusion_runtime::{Bus, Publisher, Subscriber};

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(prefix), Some(uid), Some(root)) = (
        args.next(),
        args.next().and_then(|u| u.parse::<u32>().ok()),
        args.next(),
    ) else {
        eprintln!("usage: shmfusion-test-intruder PREFIX VICTIM_UID VICTIM_IOX_ROOT [FILE...]");
        std::process::exit(2);
    };
    let config = match iceoryx_config_of(&prefix, uid, std::path::Path::new(&root)) {
        Ok(config) => config,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let files: Vec<String> = args.collect();
    let opened: Vec<&String> = files
        .iter()
        .filter(|f| {
            std::fs::OpenOptions::new().read(true).open(f).is_ok()
                || std::fs::OpenOptions::new().write(true).open(f).is_ok()
        })
        .collect();
    let mut report = serde_json::json!({
        "uid": unsafe { libc::getuid() },
        "files_tried": files.len(),
        "files_opened": opened,
        "node": null, "subscribe": null, "received": 0, "publish": null,
    });
    match Bus::open_in(config, &prefix, "intruder") {
        Err(e) => report["node"] = e.to_string().into(),
        Ok(bus) => {
            report["node"] = "ok".into();
            match Subscriber::<ImuSample>::create(&bus, "imu") {
                Err(e) => report["subscribe"] = e.to_string().into(),
                Ok(subscriber) => {
                    report["subscribe"] = "ok".into();
                    let until = Instant::now() + Duration::from_millis(300);
                    let mut received = 0;
                    while Instant::now() < until {
                        received += subscriber.drain(|_| {}).unwrap_or(0);
                        std::thread::sleep(Duration::from_millis(10));
                    }
                    report["received"] = received.into();
                }
            }
            report["publish"] = match Publisher::<ImuSample>::create_for(&bus, "imu") {
                Err(e) => e.to_string().into(),
                Ok(mut publisher) => match publisher.publish(ImuSample::default()) {
                    Ok(_) => "ok".into(),
                    Err(e) => e.to_string().into(),
                },
            };
            bus.close();
        }
    }
    println!("{report}");
}
