//! `shmfusion bench --bridge`: the hop through the network bridge, export → Zenoh over loopback
//! TCP → import, beside the raw iceoryx2 hop.
//!
//! One synthetic IMU-sized channel (`shmfusion-scale`, at the IMU's rate) in pipeline A, a
//! bridge exporting it, a bridge in pipeline B importing it (B listens, A connects, on a free
//! loopback port), and a reader in B. The reader's hop is its receive time minus the header's
//! publish time, which the import keeps: the whole way from A's publisher to B's reader, on one
//! host's clock. Lost samples are the reader's sequence gaps once the flow started (samples
//! published before the two bridges had found each other are counted apart, as not received).

use std::path::Path;
use std::time::Duration;

use hdrhistogram::Histogram;
use shmfusion_runtime::bench::read_dir;

use super::figures::merged;
use super::{helpers, Env};

/// What the phase measured.
pub struct BridgeHop {
    pub rate_hz: f64,
    pub encoding: &'static str,
    pub hops: Histogram<u64>,
    /// Sequence gaps at the reader after its first sample.
    pub lost: u64,
    pub published: u64,
    pub received: u64,
    /// The two bridges' counts (drops, refusals), as they printed them.
    pub export_counts: serde_json::Value,
    pub import_counts: serde_json::Value,
}

/// A prefix of at most 32 characters: `base` cut to leave room for `tail`.
fn prefix(base: &str, tail: &str) -> String {
    let keep = 32usize.saturating_sub(tail.len()).min(base.len());
    format!("{}{tail}", &base[..keep])
}

pub fn run(env: &Env, secs: f64) -> anyhow::Result<BridgeHop> {
    env.progress
        .set_message("bridge hop: export → Zenoh (loopback TCP) → import");
    let dir = env.phase_dir("bridge")?;
    let rate = env.imu_rate_hz;
    let (a, b) = (
        prefix(&env.setup.prefix, "-bxa"),
        prefix(&env.setup.prefix, "-bxb"),
    );
    // The channel as a configuration names it, so the bridges' patterns can be checked.
    let source = dir.join("source.toml");
    std::fs::write(
        &source,
        format!(
            "prefix = \"a\"\nlog_dir = \".\"\n[[process]]\nname = \"scale-0\"\nkind = \"imu\"\n\
             rate_hz = {rate}\nsource = \"sim\"\n"
        ),
    )?;
    let sink = dir.join("sink.toml");
    std::fs::write(
        &sink,
        "prefix = \"b\"\nlog_dir = \".\"\n[[process]]\nname = \"logger\"\nkind = \"logger\"\n",
    )?;
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let strings = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let scale = |role: &str, prefix: &str, name: &str| {
        strings(&[
            "--role",
            role,
            "--prefix",
            prefix,
            "--name",
            name,
            "--publishers",
            "1",
            "--subscribers",
            "1",
            "--rate",
            &rate.to_string(),
            "--duration",
            &secs.to_string(),
            "--wait-mode",
            env.mode.name(),
            "--bench-out",
            &dir.display().to_string(),
        ])
    };
    let path = |p: &Path| p.display().to_string();
    let mut publisher = helpers::start(
        env,
        "bridge-pub",
        "shmfusion-scale",
        scale("publish", &a, "scale-pub"),
    )?;
    helpers::wait_ready(env, &mut publisher, Duration::from_secs(60))?;
    let import = helpers::start(
        env,
        "bridge-import",
        "shmfusion",
        strings(&[
            "bridge",
            "--prefix",
            &b,
            "--name",
            "import",
            "--config",
            &path(&sink),
            "--remote-config",
            &path(&source),
            "--listen",
            &endpoint,
            "--import",
            &format!("{a}/imu/scale-0"),
        ]),
    )?;
    let mut bridges = vec![import];
    let mut reader = vec![helpers::start(
        env,
        "bridge-sub",
        "shmfusion-scale",
        scale("subscribe", &b, "scale-sub-0"),
    )?];
    // Both up before the exporter subscribes, which starts the publisher.
    std::thread::sleep(Duration::from_millis(1500));
    bridges.push(helpers::start(
        env,
        "bridge-export",
        "shmfusion",
        strings(&[
            "bridge",
            "--prefix",
            &a,
            "--name",
            "export",
            "--config",
            &path(&source),
            "--connect",
            &endpoint,
            "--export",
            "imu/scale-0",
        ]),
    )?);
    let published = helpers::wait_done(&mut publisher, Duration::from_secs_f64(secs + 70.0));
    std::thread::sleep(Duration::from_millis(300));
    // The reader first, so that it has drained everything the import delivered.
    let reader_clean = helpers::stop(&mut reader);
    let bridges_clean = helpers::stop(&mut bridges);
    published?;
    if !(reader_clean && bridges_clean) {
        anyhow::bail!(
            "a bridge-hop process failed; see {}",
            env.work_dir.display()
        );
    }
    let recorded = read_dir(&dir)?;
    let value = |process: &str, key: &str| {
        recorded
            .get(process)
            .and_then(|r| r.values.get(key))
            .and_then(|v| v.as_u64())
            .unwrap_or(0)
    };
    let series: Vec<_> = recorded
        .values()
        .filter(|r| r.process == "scale-sub-0")
        .flat_map(|r| r.series.iter().filter(|s| s.name() == "hop"))
        .collect();
    let counts = |name: &str| -> serde_json::Value {
        std::fs::read_to_string(env.work_dir.join(format!("{name}.out")))
            .ok()
            .and_then(|t| t.lines().rev().find_map(|l| serde_json::from_str(l).ok()))
            .unwrap_or(serde_json::Value::Null)
    };
    env.progress.inc(1);
    Ok(BridgeHop {
        rate_hz: rate,
        encoding: "bincode",
        hops: merged(series.iter().map(|s| &s.histogram)),
        lost: series.iter().filter_map(|s| s.number("gaps")).sum(),
        published: value("scale-pub", "published"),
        received: value("scale-sub-0", "received"),
        export_counts: counts("bridge-export"),
        import_counts: counts("bridge-import"),
    })
}
