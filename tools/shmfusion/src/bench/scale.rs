//! The scale series: N synthetic IMU-sized publishers (one process) against M readers (M
//! processes), on shmfusion's runtime, for N, M in 1, 4, 16.

use std::time::Duration;

use hdrhistogram::Histogram;
use shmfusion_runtime::bench::read_dir;

use super::figures::merged;
use super::{helpers, Env};

/// How long a cell may take to connect (the publisher waits as long for its readers).
const CONNECT_TIMEOUT: Duration = Duration::from_secs(90);

/// Publisher and subscriber counts of the series by default: every pairing of them is a cell.
pub const SIZES: [usize; 3] = [1, 4, 16];

/// The cells of `sizes`, in run order: (publishers, subscribers).
pub fn cells(sizes: &[usize]) -> Vec<(usize, usize)> {
    sizes
        .iter()
        .flat_map(|&p| sizes.iter().map(move |&s| (p, s)))
        .collect()
}

/// One cell's figures.
pub struct Cell {
    pub publishers: usize,
    pub subscribers: usize,
    pub rate_hz: f64,
    /// Every reader's hops, merged.
    pub hops: Histogram<u64>,
    pub gaps: u64,
    /// Samples published × readers: what should have been received.
    pub expected: u64,
    pub received: u64,
}

pub fn run_all(env: &Env, sizes: &[usize], secs: f64, rate_hz: f64) -> anyhow::Result<Vec<Cell>> {
    let mut cells = Vec::new();
    for (publishers, subscribers) in self::cells(sizes) {
        if env.shutdown.requested() {
            break;
        }
        env.progress.set_message(format!(
            "scale: {publishers} publishers × {subscribers} subscribers"
        ));
        cells.push(cell(env, publishers, subscribers, secs, rate_hz)?);
        env.progress.inc(1);
    }
    Ok(cells)
}

fn cell(
    env: &Env,
    publishers: usize,
    subscribers: usize,
    secs: f64,
    rate_hz: f64,
) -> anyhow::Result<Cell> {
    let phase = format!("scale-{publishers}x{subscribers}");
    let dir = env.phase_dir(&phase)?;
    let args = |role: &str, name: &str| {
        let mut a: Vec<String> = [
            "--role",
            role,
            "--prefix",
            &env.setup.prefix,
            "--name",
            name,
            "--publishers",
            &publishers.to_string(),
            "--subscribers",
            &subscribers.to_string(),
            "--rate",
            &rate_hz.to_string(),
            "--duration",
            &secs.to_string(),
            "--wait-mode",
            env.mode.name(),
            "--bench-out",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        a.push(dir.display().to_string());
        a
    };
    let program = "shmfusion-scale";
    // The publisher first: it creates the services, then waits for every reader to subscribe.
    let mut publisher = helpers::start(
        env,
        &format!("{phase}-pub"),
        program,
        args("publish", "scale-pub"),
    )?;
    let mut readers = Vec::new();
    let mut started = helpers::wait_ready(env, &mut publisher, CONNECT_TIMEOUT);
    for k in 0..subscribers {
        if started.is_err() {
            break;
        }
        let name = format!("scale-sub-{k}");
        match helpers::start(
            env,
            &format!("{phase}-{name}"),
            program,
            args("subscribe", &name),
        ) {
            Ok(child) => readers.push(child),
            Err(e) => started = Err(e),
        }
    }
    let published = match started {
        Ok(()) => helpers::wait_done(
            &mut publisher,
            CONNECT_TIMEOUT + Duration::from_secs_f64(secs + 10.0),
        ),
        Err(e) => {
            helpers::stop(std::slice::from_mut(&mut publisher));
            Err(e)
        }
    };
    // Let the readers take what is still queued for them; they drain once more on SIGTERM too.
    std::thread::sleep(Duration::from_millis(50));
    let readers_clean = helpers::stop(&mut readers);
    published?;
    if !readers_clean {
        anyhow::bail!("a scale reader failed; see {}", env.work_dir.display());
    }
    let recorded = read_dir(&dir)?;
    let publisher = recorded
        .get("scale-pub")
        .ok_or_else(|| anyhow::anyhow!("{}: the publisher wrote no figures", dir.display()))?;
    let published = publisher
        .values
        .get("published")
        .and_then(|v| v.as_u64())
        .unwrap_or(0);
    let reader_series: Vec<_> = recorded
        .values()
        .filter(|r| r.process.starts_with("scale-sub-"))
        .flat_map(|r| r.series.iter().filter(|s| s.name() == "hop"))
        .collect();
    let received = recorded
        .values()
        .filter_map(|r| r.values.get("received").and_then(|v| v.as_u64()))
        .sum();
    Ok(Cell {
        publishers,
        subscribers,
        rate_hz,
        hops: merged(reader_series.iter().map(|s| &s.histogram)),
        gaps: reader_series.iter().filter_map(|s| s.number("gaps")).sum(),
        expected: published * subscribers as u64,
        received,
    })
}
