//! The report: JSON (the shape, plus targets and context), a table for people, and the
//! series of the CDF plot.

use std::fmt::Write;

use hdrhistogram::Histogram;
use serde_json::{json, Map, Value};
use shmfusion_config::channels::published_channels;
use shmfusion_config::{Role, Trigger};
use shmfusion_runtime::bench::RecordedSeries;
use shmfusion_runtime::WaitMode;

use super::baseline::Baseline;
use super::figures::{cdf, human_ns, merged, ratio, Quantiles};
use super::pipeline_phase::PipelineRun;
use super::scale::Cell;
use super::{BenchArgs, Env};

/// Targets (issues 6 and 11), in nanoseconds or plain numbers.
const EVENT_P50_RATIO: f64 = 1.5;
const EVENT_P99_RATIO: f64 = 2.5;
const SPIN_P50_RATIO: f64 = 2.0;
const SAMPLE_TO_ESTIMATE_P50_NS: u64 = 500_000;
const SAMPLE_TO_COMMAND_P50_RATIO: f64 = 6.0;
const SAMPLE_TO_COMMAND_P99_NS: u64 = 1_000_000;
/// The sample-to-command targets are set for a 1 kHz path (the IMU, the loop and the
/// controller's estimator at 1 kHz, `--imu-fusion-rate 1000`); slower, each hop's reader sleeps
/// longer between samples and the figure is shown, not judged.
const SAMPLE_TO_COMMAND_TARGET_RATE_HZ: f64 = 1000.0;
const PIPELINE_CPU_PERCENT: f64 = 25.0;

pub struct Report<'a> {
    pub env: &'a Env,
    pub args: &'a BenchArgs,
    pub baseline_before: &'a Baseline,
    pub baseline_after: &'a Baseline,
    pub pipeline: &'a PipelineRun,
    pub scale: &'a [Cell],
    pub bridge: Option<&'a super::bridge_hop::BridgeHop>,
}

/// One hop of the pipeline, with what the report says about it.
struct Hop<'a> {
    series: &'a RecordedSeries,
    /// Whether the reader is woken by the sample (false: it reads on its own schedule, as the
    /// logger and the health monitor do, so the hop includes up to one of its periods of
    /// waiting).
    woken: bool,
    rate_hz: Option<f64>,
}

impl Hop<'_> {
    /// Whether the hop is compared with the raw baseline: a woken hop of a channel at least
    /// as fast as the baseline's pings. A reader that sleeps longer between samples (a 5 Hz
    /// GNSS) wakes from deeper idle, colder, so the baseline at the IMU's rate is no measure
    /// for it; its ratio is shown, not judged.
    fn judged(&self, baseline_rate_hz: f64) -> bool {
        self.woken && self.rate_hz.is_some_and(|r| r >= baseline_rate_hz * 0.999)
    }
}

impl<'a> Report<'a> {
    fn raw(&self, mode: WaitMode) -> Histogram<u64> {
        merged([self.baseline_before.of(mode), self.baseline_after.of(mode)])
    }

    fn hops(&self) -> Vec<Hop<'a>> {
        let config = &self.env.setup.config;
        let channels = published_channels(config);
        let mut hops = Vec::new();
        for recorded in self.pipeline.recorded.values() {
            for series in recorded.series.iter().filter(|s| s.name() == "hop") {
                let to = series.label("to").unwrap_or("");
                let from = series.label("from").unwrap_or("");
                let woken = config.process(to).is_some_and(|p| match &p.role {
                    Role::Controller(c) => c.trigger == Trigger::State,
                    Role::Logger(_) | Role::Health(_) | Role::Foxglove(_) => false,
                    _ => true,
                });
                let channel = series.label("channel");
                let rate_hz = channels
                    .iter()
                    .find(|c| c.owner == from && Some(c.channel.name()) == channel)
                    .map(|c| c.rate_hz);
                hops.push(Hop {
                    series,
                    woken,
                    rate_hz,
                });
            }
        }
        hops.sort_by_key(|h| (h.series.label("from"), h.series.label("to")));
        hops
    }

    /// The series `name` of the first process of `role`'s kind.
    fn series_of(&self, is_role: impl Fn(&Role) -> bool, name: &str) -> Option<&'a RecordedSeries> {
        let config = &self.env.setup.config;
        let process = config.processes.iter().find(|p| is_role(&p.role))?;
        self.pipeline
            .recorded
            .get(&process.name)?
            .series
            .iter()
            .find(|s| s.name() == name)
    }

    fn fusion_value(&self, key: &str) -> Option<&'a Value> {
        let config = &self.env.setup.config;
        let process = config
            .processes
            .iter()
            .find(|p| matches!(p.role, Role::Fusion(_)))?;
        self.pipeline.recorded.get(&process.name)?.values.get(key)
    }

    fn quantiles(series: Option<&RecordedSeries>) -> Quantiles {
        match series {
            Some(s) => Quantiles::of(&s.histogram),
            None => Quantiles::of(&shmfusion_runtime::bench::histogram()),
        }
    }

    /// How many results an age series (`AgeSeries`) left out: those made after its source's
    /// last sample, while the pipeline stopped.
    fn after_last_sample(series: Option<&RecordedSeries>) -> u64 {
        series
            .and_then(|s| s.number("after_last_sample"))
            .unwrap_or(0)
    }

    /// An age series' figures, with what it left out.
    fn age_json(series: Option<&RecordedSeries>) -> Value {
        let mut figures = Self::quantiles(series).json();
        if let Value::Object(m) = &mut figures {
            m.insert(
                "after_last_sample".into(),
                Self::after_last_sample(series).into(),
            );
        }
        figures
    }

    fn pipeline_cpu_percent(&self) -> f64 {
        self.pipeline
            .usage
            .iter()
            .filter_map(|u| u.cpu_percent())
            .sum()
    }

    /// Every target that applies to this run's mode: name, target, measured, met.
    pub fn targets(&self) -> Vec<(String, String, String, bool)> {
        let mode = self.env.mode;
        let raw = Quantiles::of(&self.raw(mode));
        let judged: Vec<Quantiles> = self
            .hops()
            .iter()
            .filter(|h| h.judged(self.env.imu_rate_hz))
            .map(|h| Quantiles::of(&h.series.histogram))
            .collect();
        let worst_p50 = judged.iter().map(|q| q.p50).max().unwrap_or(0);
        let worst_p99 = judged.iter().map(|q| q.p99).max().unwrap_or(0);
        let mut t = Vec::new();
        let x = |v: Option<f64>| v.map_or("n/a".to_string(), |r| format!("{r:.2}×"));
        let p50_ratio = ratio(worst_p50, raw.p50);
        match mode {
            WaitMode::Event => {
                t.push((
                    "worst woken hop p50 / raw event p50".into(),
                    format!("≤ {EVENT_P50_RATIO}×"),
                    x(p50_ratio),
                    p50_ratio.is_some_and(|r| r <= EVENT_P50_RATIO),
                ));
                let p99_ratio = ratio(worst_p99, raw.p99);
                t.push((
                    "worst woken hop p99 / raw event p99".into(),
                    format!("≤ {EVENT_P99_RATIO}×"),
                    x(p99_ratio),
                    p99_ratio.is_some_and(|r| r <= EVENT_P99_RATIO),
                ));
                let cpu = self.pipeline_cpu_percent();
                t.push((
                    "pipeline CPU (sum of processes)".into(),
                    format!("≤ {PIPELINE_CPU_PERCENT} % of one core"),
                    format!("{cpu:.1} %"),
                    cpu <= PIPELINE_CPU_PERCENT,
                ));
            }
            WaitMode::Spin => {
                t.push((
                    "worst woken hop p50 / raw spin p50".into(),
                    format!("≤ {SPIN_P50_RATIO}×"),
                    x(p50_ratio),
                    p50_ratio.is_some_and(|r| r <= SPIN_P50_RATIO),
                ));
            }
        }
        let period = self
            .fusion_value("period_ns")
            .and_then(Value::as_u64)
            .unwrap_or(0);
        let age =
            Self::quantiles(self.series_of(|r| matches!(r, Role::Fusion(_)), "sample_to_estimate"));
        t.push((
            "sample-to-estimate p50".into(),
            format!("≤ {}", human_ns(SAMPLE_TO_ESTIMATE_P50_NS)),
            human_ns(age.p50),
            age.count > 0 && age.p50 <= SAMPLE_TO_ESTIMATE_P50_NS,
        ));
        t.push((
            "sample-to-estimate p99".into(),
            format!("≤ one loop period = {}", human_ns(period)),
            human_ns(age.p99),
            age.count > 0 && age.p99 <= period,
        ));
        let command = Self::quantiles(
            self.series_of(|r| matches!(r, Role::Controller(_)), "sample_to_command"),
        );
        let command_ratio = ratio(command.p50, raw.p50);
        let judge_command = self.env.imu_rate_hz >= SAMPLE_TO_COMMAND_TARGET_RATE_HZ;
        if judge_command {
            t.push((
                "sample-to-command p50 / raw p50".into(),
                format!("≤ {SAMPLE_TO_COMMAND_P50_RATIO}×"),
                x(command_ratio),
                command.count > 0
                    && command_ratio.is_some_and(|r| r <= SAMPLE_TO_COMMAND_P50_RATIO),
            ));
            t.push((
                "sample-to-command p99".into(),
                format!("≤ {}", human_ns(SAMPLE_TO_COMMAND_P99_NS)),
                human_ns(command.p99),
                command.count > 0 && command.p99 <= SAMPLE_TO_COMMAND_P99_NS,
            ));
        }
        let gaps: u64 = self
            .hops()
            .iter()
            .filter_map(|h| h.series.number("gaps"))
            .sum();
        t.push((
            "pipeline sequence gaps".into(),
            "0".into(),
            gaps.to_string(),
            gaps == 0,
        ));
        if let Some(c) = self
            .scale
            .iter()
            .find(|c| c.publishers == 16 && c.subscribers == 16)
        {
            t.push((
                "scale 16 × 16 gaps".into(),
                "0".into(),
                c.gaps.to_string(),
                c.gaps == 0,
            ));
        }
        t
    }

    /// Whether every target was met.
    pub fn all_met(&self) -> bool {
        self.targets().iter().all(|(_, _, _, met)| *met)
    }

    pub fn json(&self) -> Value {
        let mode = self.env.mode;
        let raw = |m: WaitMode| {
            let mut v = Quantiles::of(&self.raw(m)).json();
            v["before"] = Quantiles::of(self.baseline_before.of(m)).json();
            v["after"] = Quantiles::of(self.baseline_after.of(m)).json();
            v
        };
        let raw_now = Quantiles::of(&self.raw(mode));
        let hops: Vec<Value> = self
            .hops()
            .iter()
            .map(|h| {
                let q = Quantiles::of(&h.series.histogram);
                let mut m: Map<String, Value> = Map::new();
                m.insert("from".into(), h.series.label("from").into());
                m.insert("to".into(), h.series.label("to").into());
                m.insert("channel".into(), h.series.label("channel").into());
                m.insert("mode".into(), mode.name().into());
                m.extend(q.json_ns());
                m.insert("gaps".into(), h.series.number("gaps").unwrap_or(0).into());
                m.insert("rate_hz".into(), h.rate_hz.into());
                m.insert(
                    "reader".into(),
                    if h.woken { "woken" } else { "own schedule" }.into(),
                );
                m.insert("judged".into(), h.judged(self.env.imu_rate_hz).into());
                m.insert("p50_ratio_to_raw".into(), ratio(q.p50, raw_now.p50).into());
                m.insert("p99_ratio_to_raw".into(), ratio(q.p99, raw_now.p99).into());
                Value::Object(m)
            })
            .collect();
        let fusion =
            |name| Self::quantiles(self.series_of(|r| matches!(r, Role::Fusion(_)), name)).json();
        let processes: Vec<Value> = self
            .pipeline
            .usage
            .iter()
            .map(|u| {
                json!({
                    "name": u.name,
                    "pid": u.pid,
                    "cpu_percent": u.cpu_percent().map(|c| (c * 10.0).round() / 10.0),
                    "max_rss_kib": u.max_rss_kib,
                })
            })
            .collect();
        let scale: Vec<Value> = self
            .scale
            .iter()
            .map(|c| {
                let mut m: Map<String, Value> = Map::new();
                m.insert("publishers".into(), c.publishers.into());
                m.insert("subscribers".into(), c.subscribers.into());
                m.insert("mode".into(), mode.name().into());
                m.insert("rate_hz".into(), c.rate_hz.into());
                m.extend(Quantiles::of(&c.hops).json_ns());
                m.insert("expected".into(), c.expected.into());
                m.insert("received".into(), c.received.into());
                m.insert("gaps".into(), c.gaps.into());
                m.insert(
                    "p50_ratio_to_raw".into(),
                    ratio(Quantiles::of(&c.hops).p50, raw_now.p50).into(),
                );
                Value::Object(m)
            })
            .collect();
        let targets: Vec<Value> = self
            .targets()
            .into_iter()
            .map(|(name, target, measured, met)| {
                json!({"name": name, "target": target, "measured": measured, "met": met})
            })
            .collect();
        json!({
            "machine": machine(),
            "run": {
                "mode": mode.name(),
                "realtime": self.env.realtime,
                "duration_s": self.args.duration,
                "baseline_secs": self.args.baseline_secs,
                "scale_secs": self.args.scale_secs,
                "imu_rate_hz": self.env.imu_rate_hz,
                "config": self.env.setup.config.origin,
                "prefix": self.env.setup.prefix,
                "mcap": self.pipeline.mcap_path,
                "all_processes_clean": self.pipeline.all_clean,
            },
            "baseline": {
                "event_hop_ns": raw(WaitMode::Event),
                "spin_hop_ns": raw(WaitMode::Spin),
                "lost_pings": self.baseline_before.lost + self.baseline_after.lost,
            },
            "hops": hops,
            "sample_to_estimate_ns": Self::age_json(
                self.series_of(|r| matches!(r, Role::Fusion(_)), "sample_to_estimate")
            ),
            "tick_jitter_ns": fusion("tick_jitter"),
            "tick_to_state_ns": fusion("tick_to_state"),
            "tick_drift": self.fusion_value("tick_drift").cloned().unwrap_or(Value::Null),
            "ticks": {
                "expected": self.fusion_value("ticks_expected").cloned().unwrap_or(Value::Null),
                "run": self.fusion_value("ticks_run").cloned().unwrap_or(Value::Null),
                "skipped": self.fusion_value("ticks_skipped").cloned().unwrap_or(Value::Null),
                "period_ns": self.fusion_value("period_ns").cloned().unwrap_or(Value::Null),
            },
            "state_age_ns": Self::quantiles(
                self.series_of(|r| matches!(r, Role::Controller(_)), "state_age")
            ).json(),
            "sample_to_command_ns": Self::age_json(
                self.series_of(|r| matches!(r, Role::Controller(_)), "sample_to_command")
            ),
            "all_targets_met": self.all_met(),
            "processes": processes,
            "pipeline_cpu_percent": (self.pipeline_cpu_percent() * 10.0).round() / 10.0,
            "scale": scale,
            "bridge": self.bridge.map(|b| {
                let mut m = Quantiles::of(&b.hops).json_ns();
                m.insert("rate_hz".into(), b.rate_hz.into());
                m.insert("encoding".into(), b.encoding.into());
                m.insert("lost".into(), b.lost.into());
                m.insert("published".into(), b.published.into());
                m.insert("received".into(), b.received.into());
                m.insert("export".into(), b.export_counts.clone());
                m.insert("import".into(), b.import_counts.clone());
                Value::Object(m)
            }),
            "targets": targets,
        })
    }

    pub fn table(&self) -> String {
        let mode = self.env.mode;
        let mut out = String::new();
        let row = |q: &Quantiles| {
            format!(
                "{:>10} {:>10} {:>10} {:>10} {:>8}",
                human_ns(q.p50),
                human_ns(q.p99),
                human_ns(q.p999),
                human_ns(q.max),
                q.count
            )
        };
        let head = format!(
            "{:>10} {:>10} {:>10} {:>10} {:>8}",
            "p50", "p99", "p99.9", "max", "count"
        );
        let _ = writeln!(
            out,
            "shmfusion bench, {mode} mode{}, {} s pipeline run\n",
            if self.env.realtime {
                ", latency path SCHED_FIFO (--realtime)"
            } else {
                ""
            },
            self.args.duration
        );
        let _ = writeln!(out, "{:<34} {head}", "raw iceoryx2 one-way hop");
        for m in [WaitMode::Event, WaitMode::Spin] {
            for (when, h) in [
                ("before", self.baseline_before.of(m)),
                ("after", self.baseline_after.of(m)),
            ] {
                let _ = writeln!(
                    out,
                    "  {:<32} {}",
                    format!("{m}, {when}"),
                    row(&Quantiles::of(h))
                );
            }
        }
        let raw = Quantiles::of(&self.raw(mode));
        let _ = writeln!(
            out,
            "\n{:<34} {head}  {:>6} {:>6} {:>5}",
            "hop (publish → receive)", "×p50", "×p99", "gaps"
        );
        let hops = self.hops();
        fn ends<'h>(h: &'h Hop) -> (Option<&'h str>, Option<&'h str>) {
            (h.series.label("from"), h.series.label("to"))
        }
        for h in &hops {
            let q = Quantiles::of(&h.series.histogram);
            // A process publishing two channels to the same reader (the simulated IMU's samples
            // and truth) gets its channel named, so the two rows can be told apart.
            let from = match h.series.label("channel") {
                Some(channel) if hops.iter().filter(|o| ends(o) == ends(h)).count() > 1 => {
                    format!("{}/{channel}", h.series.label("from").unwrap_or("?"))
                }
                _ => h.series.label("from").unwrap_or("?").to_string(),
            };
            let name = format!(
                "{from} → {}{}",
                h.series.label("to").unwrap_or("?"),
                if !h.woken {
                    " (polls)"
                } else if !h.judged(self.env.imu_rate_hz) {
                    " (slow)"
                } else {
                    ""
                }
            );
            let x = |r: Option<f64>| r.map_or("-".to_string(), |r| format!("{r:.2}"));
            let _ = writeln!(
                out,
                "  {name:<32} {}  {:>6} {:>6} {:>5}",
                row(&q),
                x(ratio(q.p50, raw.p50)),
                x(ratio(q.p99, raw.p99)),
                h.series.number("gaps").unwrap_or(0)
            );
        }
        let _ = writeln!(out, "\n{:<34} {head}", "fusion loop");
        let fusion = |name| Self::quantiles(self.series_of(|r| matches!(r, Role::Fusion(_)), name));
        let _ = writeln!(
            out,
            "  {:<32} {}",
            "tick jitter (start − deadline)",
            row(&fusion("tick_jitter"))
        );
        let _ = writeln!(
            out,
            "  {:<32} {}",
            "tick start → its first state",
            row(&fusion("tick_to_state"))
        );
        let _ = writeln!(
            out,
            "  {:<32} {}",
            "sample-to-estimate age",
            row(&fusion("sample_to_estimate"))
        );
        let controller =
            |name| Self::quantiles(self.series_of(|r| matches!(r, Role::Controller(_)), name));
        let _ = writeln!(
            out,
            "  {:<32} {}",
            "controller state age",
            row(&controller("state_age"))
        );
        let _ = writeln!(
            out,
            "  {:<32} {}",
            "sample-to-command (IMU → cmd)",
            row(&controller("sample_to_command"))
        );
        let states_after = Self::after_last_sample(
            self.series_of(|r| matches!(r, Role::Fusion(_)), "sample_to_estimate"),
        );
        let commands_after = Self::after_last_sample(
            self.series_of(|r| matches!(r, Role::Controller(_)), "sample_to_command"),
        );
        if states_after + commands_after > 0 {
            let _ = writeln!(
                out,
                "  not in the ages: {states_after} states and {commands_after} commands made after the IMU's last sample (the pipeline stopping)"
            );
        }
        let v = |k| {
            self.fusion_value(k)
                .map_or("?".to_string(), |v| v.to_string())
        };
        let _ = writeln!(
            out,
            "  ticks: {} run of {} expected, {} skipped; drift {}",
            v("ticks_run"),
            v("ticks_expected"),
            v("ticks_skipped"),
            v("tick_drift")
        );
        let _ = writeln!(
            out,
            "\n{:<34} {:>8} {:>12}",
            "process", "CPU %", "max RSS KiB"
        );
        for u in &self.pipeline.usage {
            let cpu = u.cpu_percent().map_or("-".into(), |c| format!("{c:.1}"));
            let rss = u.max_rss_kib.map_or("-".into(), |r| r.to_string());
            let _ = writeln!(out, "  {:<32} {cpu:>8} {rss:>12}", u.name);
        }
        let _ = writeln!(
            out,
            "  {:<32} {:>8.1}",
            "total",
            self.pipeline_cpu_percent()
        );
        let _ = writeln!(
            out,
            "\n{:<34} {head}  {:>6} {:>5} {:>14}",
            "scale (publishers × subscribers)", "×p50", "gaps", "received"
        );
        for c in self.scale {
            let q = Quantiles::of(&c.hops);
            let _ = writeln!(
                out,
                "  {:<32} {}  {:>6} {:>5} {:>14}",
                format!("{} × {} at {} Hz", c.publishers, c.subscribers, c.rate_hz),
                row(&q),
                ratio(q.p50, raw.p50).map_or("-".into(), |r| format!("{r:.2}")),
                c.gaps,
                format!("{}/{}", c.received, c.expected)
            );
        }
        if let Some(b) = self.bridge {
            let q = Quantiles::of(&b.hops);
            let _ = writeln!(
                out,
                "\n{:<34} {head}  {:>6} {:>5} {:>14}",
                "bridge hop", "×p50", "lost", "received"
            );
            let _ = writeln!(
                out,
                "  {:<32} {}  {:>6} {:>5} {:>14}",
                format!("raw iceoryx2 ({})", self.args.mode.name()),
                row(&raw),
                "1.00",
                "-",
                "-"
            );
            let _ = writeln!(
                out,
                "  {:<32} {}  {:>6} {:>5} {:>14}",
                format!("export→Zenoh→import {} Hz", b.rate_hz),
                row(&q),
                ratio(q.p50, raw.p50).map_or("-".into(), |r| format!("{r:.2}")),
                b.lost,
                format!("{}/{}", b.received, b.published)
            );
        }
        let _ = writeln!(
            out,
            "\n(polls): the reader drains on its own schedule (logger, health), so the hop \
             includes its waiting; (slow): a channel slower than the raw baseline's {} Hz, whose \
             reader wakes from a longer sleep: shown, not held to the targets.",
            self.env.imu_rate_hz
        );
        let _ = writeln!(out, "\ntargets");
        for (name, target, measured, met) in self.targets() {
            let _ = writeln!(
                out,
                "  {:<4} {name:<40} {measured:>12}   target {target}",
                if met { "ok" } else { "MISS" }
            );
        }
        out
    }

    /// The curves of the CDF plot: the raw baseline of each mode, then every hop.
    pub fn cdf_series(&self) -> Vec<(String, Vec<(u64, f64)>)> {
        let mut curves = vec![
            (
                "raw iceoryx2, event".to_string(),
                cdf(&self.raw(WaitMode::Event)),
            ),
            (
                "raw iceoryx2, spin".to_string(),
                cdf(&self.raw(WaitMode::Spin)),
            ),
        ];
        for h in self.hops() {
            curves.push((
                format!(
                    "{} → {}",
                    h.series.label("from").unwrap_or("?"),
                    h.series.label("to").unwrap_or("?")
                ),
                cdf(&h.series.histogram),
            ));
        }
        if let Some(s) = self.series_of(|r| matches!(r, Role::Fusion(_)), "sample_to_estimate") {
            curves.push(("sample-to-estimate age".to_string(), cdf(&s.histogram)));
        }
        curves
    }
}

/// What the figures were measured on.
fn machine() -> Value {
    let read = |p: &str| {
        std::fs::read_to_string(p)
            .ok()
            .map(|s| s.trim().to_string())
    };
    let cpu_model = read("/proc/cpuinfo").and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_string())
    });
    json!({
        "hostname": read("/proc/sys/kernel/hostname"),
        "kernel": read("/proc/sys/kernel/osrelease"),
        "cpu_model": cpu_model,
        "cpus": std::thread::available_parallelism().map(|n| n.get()).ok(),
        "load_average": read("/proc/loadavg"),
    })
}
