//! `shmfusion hz CHANNEL`: the rate of one channel, as `ros2 topic hz` shows it, once a second.
//! Intervals are taken between the samples' publish times (the publisher's own clock, also for
//! an imported channel), so the figures do not depend on when this reader drained its queue.

use std::collections::VecDeque;
use std::process::ExitCode;

use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::screen::OrderCheck;

use crate::up::{exit_code, Failure};

use super::{ChannelArgs, Tap};

#[derive(Debug, clap::Args)]
pub struct HzArgs {
    #[command(flatten)]
    pub channel: ChannelArgs,
    /// Number of most recent intervals the figures are computed over.
    #[arg(long, default_value_t = 10_000)]
    pub window: usize,
    /// One JSON object per report line.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: HzArgs) -> ExitCode {
    exit_code(hz(args))
}

/// Rate figures over a window of intervals.
#[derive(Debug, Default)]
pub struct Window {
    intervals_ns: VecDeque<u64>,
    last_publish_ns: Option<u64>,
    capacity: usize,
}

/// One report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Figures {
    pub rate_hz: f64,
    pub min_s: f64,
    pub max_s: f64,
    pub std_dev_s: f64,
    pub window: usize,
}

impl Window {
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity,
            ..Default::default()
        }
    }

    /// Adds a sample published at `publish_ns`.
    pub fn saw(&mut self, publish_ns: u64) {
        if let Some(last) = self.last_publish_ns {
            if publish_ns > last {
                if self.intervals_ns.len() == self.capacity {
                    self.intervals_ns.pop_front();
                }
                self.intervals_ns.push_back(publish_ns - last);
            }
        }
        self.last_publish_ns = Some(publish_ns);
    }

    /// The figures, once there is an interval.
    pub fn figures(&self) -> Option<Figures> {
        let n = self.intervals_ns.len();
        if n == 0 {
            return None;
        }
        let s: Vec<f64> = self.intervals_ns.iter().map(|&i| i as f64 * 1e-9).collect();
        let mean = s.iter().sum::<f64>() / n as f64;
        let var = s.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        Some(Figures {
            rate_hz: 1.0 / mean,
            min_s: s.iter().copied().fold(f64::INFINITY, f64::min),
            max_s: s.iter().copied().fold(0.0, f64::max),
            std_dev_s: var.sqrt(),
            window: n,
        })
    }
}

fn hz(args: HzArgs) -> Result<ExitCode, Failure> {
    if args.window < 1 {
        return Err(Failure::Usage(anyhow::anyhow!(
            "--window 0: must be at least 1"
        )));
    }
    let mut tap = Tap::open(&args.channel)?;
    let mut window = Window::new(args.window);
    let mut order = OrderCheck::default();
    let mut next_report = monotonic_ns() + 1_000_000_000;
    let mut result = Ok(ExitCode::SUCCESS);
    loop {
        if let Err(e) = tap
            .subscriber
            .drain_screened(&mut order, &mut |header, _| window.saw(header.publish_ns))
        {
            result = Err(Failure::Run(e.into()));
            break;
        }
        let now = monotonic_ns();
        if now >= next_report {
            next_report += 1_000_000_000;
            let gaps = tap.subscriber.gaps();
            let line = match window.figures() {
                Some(f) if args.json => {
                    let mut v = serde_json::to_value(&f).unwrap_or_default();
                    v["gaps"] = gaps.into();
                    v.to_string()
                }
                Some(f) => format!(
                    "average rate: {:.3} Hz  min: {:.3} ms  max: {:.3} ms  std dev: {:.3} ms  window: {}  gaps: {gaps}",
                    f.rate_hz,
                    f.min_s * 1e3,
                    f.max_s * 1e3,
                    f.std_dev_s * 1e3,
                    f.window
                ),
                None if args.json => serde_json::json!({ "rate_hz": null, "window": 0 }).to_string(),
                None => "no new messages".to_string(),
            };
            if !print_line(&line) {
                break;
            }
        }
        if !tap.wait() {
            break;
        }
    }
    tap.close();
    result
}

/// Prints `line`; false when stdout is gone.
fn print_line(line: &str) -> bool {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{line}").and_then(|_| out.flush()).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_comes_from_publish_intervals() {
        let mut w = Window::new(3);
        assert!(w.figures().is_none());
        for t in [0u64, 10, 20, 30, 45] {
            w.saw(t * 1_000_000);
        }
        let f = w.figures().unwrap();
        // The last three intervals: 10, 10, 15 ms.
        assert_eq!(f.window, 3);
        assert!((f.rate_hz - 1.0 / 0.011_666_666).abs() < 1e-3, "{f:?}");
        assert!((f.min_s - 0.010).abs() < 1e-12 && (f.max_s - 0.015).abs() < 1e-12);
    }
}
