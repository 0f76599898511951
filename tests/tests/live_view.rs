//! The live view serves the running pipeline over the Foxglove WebSocket protocol: a client that
//! knows nothing of shmfusion (Python's `websockets`, `tests/scripts/foxglove_client.py`) sees
//! every channel advertised with its schema, subscribes, and receives messages that validate
//! against those schemas: records, transforms, GNSS fixes in degrees, log lines, health.

use std::process::Command;

use shmfusion_tests::running::Pipeline;

/// A port nothing listens on now (the kernel's pick, released at once).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[test]
fn a_websocket_client_sees_the_live_pipeline() {
    if !["websockets", "jsonschema", "google.protobuf"]
        .iter()
        .all(|m| shmfusion_tests::python::has_module(m))
    {
        return;
    }
    let port = free_port();
    let address = format!("127.0.0.1:{port}");
    let pipeline = Pipeline::start_with("live", None, &["--foxglove", &address]);
    let topics = [
        "/imu/imu",
        "/fused/lns/transform",
        "/fused/complementary/pose",
        "/gnss/gnss/fix",
        "/health/health",
        "/log",
    ];
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/foxglove_client.py");
    let client = Command::new("python3")
        .arg(script)
        .arg(port.to_string())
        .arg("6")
        .args(topics)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("python3");
    // Something to log while the client listens: a sensor that falls silent and comes back.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    pipeline.chaos(&["stall", "climate", "--duration", "0.5"]);
    let out = client.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "client failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seen: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    pipeline.finish(std::time::Duration::ZERO);

    assert_eq!(seen["subprotocol"], "foxglove.sdk.v1");
    assert!(seen["server"].as_str().unwrap().starts_with("shmfusion"));
    assert_eq!(seen["errors"], serde_json::json!([]), "{seen}");
    let advertised = &seen["advertised"];
    // Every record and well-known topic of the default pipeline: 14 channels, 12 well-known
    // topics (a fix, five transforms and poses, the truth's transform) and the log.
    assert_eq!(
        advertised.as_object().unwrap().len(),
        14 + 12 + 1,
        "{advertised}"
    );
    assert_eq!(advertised["/imu/imu"]["schema"], "shmfusion.ImuSample");
    assert_eq!(advertised["/imu/imu"]["encoding"], "json");
    assert_eq!(
        advertised["/fused/lns/transform"]["schema"],
        "foxglove.FrameTransform"
    );
    assert_eq!(
        advertised["/fused/complementary/pose"]["schema"],
        "foxglove.PoseInFrame"
    );
    assert_eq!(
        advertised["/gnss/gnss/fix"]["schema"],
        "foxglove.LocationFix"
    );
    assert_eq!(advertised["/log"]["schema"], "foxglove.Log");
    for topic in topics {
        let r = &seen["received"][topic];
        assert!(
            r["count"].as_u64().unwrap() > 0,
            "nothing on {topic}: {seen}"
        );
        assert_eq!(r["invalid"], 0, "{topic}");
    }
    let received = &seen["received"];
    let transform = &received["/fused/lns/transform"]["first"];
    assert_eq!(transform["parentFrameId"], "world");
    assert_eq!(transform["childFrameId"], "base_link_lns");
    let latitude = received["/gnss/gnss/fix"]["first"]["latitude"]
        .as_f64()
        .unwrap();
    assert!(
        (1.0..90.0).contains(&latitude),
        "latitude {latitude}° is not in degrees"
    );
    let imu = &received["/imu/imu"]["first"];
    assert!(
        imu["specific_force_m_s2"][2].as_f64().unwrap() > 5.0,
        "{imu}"
    );
    assert!(imu.get("reserved").is_none() && imu["header"].get("reserved").is_none());
    assert!(received["/log"]["first"]["name"].is_string());
    let entries = received["/health/health"]["first"]["entries"]
        .as_array()
        .unwrap();
    // Every publisher but the monitor itself (sensors, the truth, estimators, the controller).
    let config = shmfusion_config::Config::load(None).unwrap();
    let watched = shmfusion_config::channels::published_channels(&config)
        .into_iter()
        .filter(|c| c.process != "health")
        .count();
    assert_eq!(entries.len(), watched);
    assert!(entries.iter().all(|e| e["state"].is_string()));
}
