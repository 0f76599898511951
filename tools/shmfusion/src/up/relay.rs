//! What `up` does with its children's output: every child logs JSON lines (with source file and
//! line) into a pipe; a thread per child reads them, prints them through the [`Console`]
//! prefixed with the child's name (human or JSON, as `up` itself logs), and forwards each as a
//! [`LogLine`] to the log bus: one iceoryx2 publisher (`{prefix}/v3/log/up`, on a node named
//! `up`) that the logger records as `foxglove.Log` and the live view shows. `up`'s own events
//! go the same way ([`OwnEvents`]). The health monitor's table arrives on its stdout and goes to
//! the console's table.

use std::io::{BufRead, BufReader, Read};
use std::sync::OnceLock;
use std::thread::JoinHandle;

use crossbeam_channel::{Receiver, Sender, TrySendError};
use serde_json::Value;
use shm_types::{LogLevel, LogLine};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::{Bus, Publisher};

use super::console::Console;
use super::stderr_tail::{keep_line, StderrTail};

/// Log lines waiting for the log bus; beyond this they are dropped (the console has them).
const QUEUE_LINES: usize = 4096;

/// Where a child's output goes.
#[derive(Clone, Debug)]
pub struct Relay {
    console: Console,
    lines: Option<Sender<LogLine>>,
    json: bool,
}

impl Relay {
    pub fn new(console: Console, lines: Option<Sender<LogLine>>) -> Self {
        Self {
            console,
            lines,
            json: shmfusion_process::context::json_logs(),
        }
    }

    /// Relays `stderr` of child `name` (JSON log lines) until it closes, keeping the newest
    /// in `tail` (in their human form).
    pub fn stderr(&self, name: &str, stderr: impl Read + Send + 'static, tail: StderrTail) {
        let relay = self.clone();
        let name = name.to_string();
        let _ = std::thread::Builder::new()
            .name(format!("relay-{name}"))
            .spawn(move || {
                for line in BufReader::new(stderr).lines() {
                    let Ok(line) = line else { break };
                    keep_line(&tail, relay.child_line(&name, &line));
                }
            });
    }

    /// Relays the health monitor's `stdout`: tables, each ended by an empty line.
    pub fn tables(&self, stdout: impl Read + Send + 'static) {
        let console = self.console.clone();
        let _ = std::thread::Builder::new()
            .name("relay-table".to_string())
            .spawn(move || {
                let mut table = Vec::new();
                for line in BufReader::new(stdout).lines() {
                    let Ok(line) = line else { break };
                    if line.is_empty() {
                        console.table(std::mem::take(&mut table));
                    } else {
                        table.push(line);
                    }
                }
            });
    }

    /// Prints and forwards one line of child `name`; returns it in its human form.
    fn child_line(&self, name: &str, line: &str) -> String {
        let parsed = serde_json::from_str::<JsonLine>(line)
            .ok()
            .map(Event::from_json);
        let event = parsed.unwrap_or_else(|| Event {
            // Not a log line: a panic message, or a library printing on its own.
            level: LogLevel::Warn,
            message: line.to_string(),
            fields: Vec::new(),
            file: String::new(),
            line: 0,
            time: None,
        });
        let text = if self.json {
            let mut value = serde_json::from_str::<Value>(line)
                .ok()
                .filter(Value::is_object)
                .unwrap_or_else(
                    || serde_json::json!({ "level": "WARN", "fields": { "message": line } }),
                );
            value["process"] = Value::from(name);
            format!("{value}\n")
        } else {
            event.human(Some(name), self.console.colour())
        };
        self.console.print(&text);
        self.forward(event.log_line(name));
        event.human(None, false).trim_end().to_string()
    }

    fn forward(&self, line: LogLine) {
        if let Some(lines) = &self.lines {
            if let Err(TrySendError::Disconnected(_)) = lines.try_send(line) {
                // The log bus is gone (up is stopping): the console has the line.
            }
        }
    }
}

/// One log event, from a child's JSON line or from `up` itself.
struct Event {
    level: LogLevel,
    message: String,
    fields: Vec<(String, String)>,
    file: String,
    line: u32,
    /// `HH:MM:SS.mmm` of the event's own timestamp.
    time: Option<String>,
}

/// A tracing JSON line: `{"timestamp", "level", "fields": {"message", …}, "filename",
/// "line_number"}`.
#[derive(serde::Deserialize)]
struct JsonLine {
    timestamp: Option<String>,
    level: Option<String>,
    #[serde(default)]
    fields: OrderedFields,
    filename: Option<String>,
    line_number: Option<u64>,
}

/// An event's fields in the order it logged them (a JSON map would sort them).
#[derive(Default)]
struct OrderedFields(Vec<(String, Value)>);

impl<'de> serde::Deserialize<'de> for OrderedFields {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = OrderedFields;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object of fields")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<OrderedFields, A::Error> {
                let mut fields = Vec::new();
                while let Some(entry) = map.next_entry::<String, Value>()? {
                    fields.push(entry);
                }
                Ok(OrderedFields(fields))
            }
        }
        d.deserialize_map(Visitor)
    }
}

impl Event {
    fn from_json(v: JsonLine) -> Self {
        let level = match v.level.as_deref().unwrap_or("") {
            "TRACE" => LogLevel::Trace,
            "DEBUG" => LogLevel::Debug,
            "WARN" => LogLevel::Warn,
            "ERROR" => LogLevel::Error,
            _ => LogLevel::Info,
        };
        let mut message = String::new();
        let mut fields = Vec::new();
        for (key, value) in v.fields.0 {
            let text = match value {
                Value::String(s) => s,
                other => other.to_string(),
            };
            if key == "message" {
                message = text;
            } else {
                fields.push((key, text));
            }
        }
        // "2026-04-20T10:00:00.123456Z" → "10:00:00.123".
        let time = v
            .timestamp
            .as_deref()
            .and_then(|t| t.split_once('T'))
            .map(|(_, t)| t.chars().take(12).collect());
        Self {
            level,
            message,
            fields,
            file: v.filename.unwrap_or_default(),
            line: v.line_number.unwrap_or(0) as u32,
            time,
        }
    }

    /// The message with its fields, `message key=value …`.
    fn text(&self) -> String {
        let mut text = self.message.clone();
        for (key, value) in &self.fields {
            if !text.is_empty() {
                text.push(' ');
            }
            text.push_str(&format!("{key}={value}"));
        }
        text
    }

    /// `[imu] 10:00:00.123  INFO message key=value`, coloured on a terminal (no `[name]`
    /// without a name).
    fn human(&self, name: Option<&str>, colour: bool) -> String {
        let level = format!("{:>5}", self.level.name());
        let (level, name) = if colour {
            let code = match self.level {
                LogLevel::Error => "31",
                LogLevel::Warn => "33",
                LogLevel::Info => "32",
                _ => "34",
            };
            (
                format!("\x1b[{code}m{level}\x1b[0m"),
                name.map(|n| format!("\x1b[1m[{n}]\x1b[0m ")),
            )
        } else {
            (level, name.map(|n| format!("[{n}] ")))
        };
        let name = name.unwrap_or_default();
        match &self.time {
            Some(time) => format!("{name}{time} {level} {}\n", self.text()),
            None => format!("{name}{level} {}\n", self.text()),
        }
    }

    fn log_line(&self, process: &str) -> LogLine {
        let mut line =
            LogLine::new(process, self.level, &self.text()).with_location(&self.file, self.line);
        line.header.sample_ns = monotonic_ns();
        line
    }
}

/// The sender `up`'s own events go to while a log bus runs.
static OWN_EVENTS: OnceLock<Sender<LogLine>> = OnceLock::new();
/// The name this process's own lines are prefixed with (`up`; none for other subcommands).
static OWN_NAME: OnceLock<&'static str> = OnceLock::new();

/// Prefixes this process's own lines with `[name]`, as its children's are.
pub fn name_own_lines(name: &'static str) {
    let _ = OWN_NAME.set(name);
}

/// A tracing layer for the `shmfusion` command's own events: prints them in the children's
/// form (`print`, the human format) and forwards them to the log bus while one runs.
pub struct OwnEvents {
    pub print: bool,
}

impl<S: tracing::Subscriber> tracing_subscriber::Layer<S> for OwnEvents {
    fn on_event(&self, event: &tracing::Event<'_>, _: tracing_subscriber::layer::Context<'_, S>) {
        let sender = OWN_EVENTS.get();
        if sender.is_none() && !self.print {
            return;
        }
        let mut fields = Fields::default();
        event.record(&mut fields);
        let meta = event.metadata();
        let level = match *meta.level() {
            tracing::Level::TRACE => LogLevel::Trace,
            tracing::Level::DEBUG => LogLevel::Debug,
            tracing::Level::INFO => LogLevel::Info,
            tracing::Level::WARN => LogLevel::Warn,
            tracing::Level::ERROR => LogLevel::Error,
        };
        let e = Event {
            level,
            message: fields.message,
            fields: fields.others,
            file: meta.file().unwrap_or("").to_string(),
            line: meta.line().unwrap_or(0),
            time: Some(utc_time_of_day()),
        };
        let console = super::console::global();
        if self.print {
            console.print(&e.human(OWN_NAME.get().copied(), console.colour()));
        }
        if let Some(sender) = sender {
            let _ = sender.try_send(e.log_line(OWN_NAME.get().copied().unwrap_or("up")));
        }
    }
}

#[derive(Default)]
struct Fields {
    message: String,
    others: Vec<(String, String)>,
}

impl tracing::field::Visit for Fields {
    fn record_str(&mut self, field: &tracing::field::Field, value: &str) {
        if field.name() == "message" {
            self.message = value.to_string();
        } else {
            self.others
                .push((field.name().to_string(), value.to_string()));
        }
    }
    fn record_debug(&mut self, field: &tracing::field::Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            self.message = format!("{value:?}");
        } else {
            self.others
                .push((field.name().to_string(), format!("{value:?}")));
        }
    }
}

/// The log bus: a thread with `up`'s own iceoryx2 node that publishes the relayed lines.
pub struct LogBus {
    sender: Option<Sender<LogLine>>,
    thread: Option<JoinHandle<()>>,
}

impl LogBus {
    /// Joins pipeline `prefix` as node `up` and publishes every line sent to it.
    pub fn start(prefix: &str) -> anyhow::Result<Self> {
        let (sender, lines) = crossbeam_channel::bounded::<LogLine>(QUEUE_LINES);
        let (opened, result) = crossbeam_channel::bounded(1);
        let prefix = prefix.to_string();
        let thread = std::thread::Builder::new()
            .name("log-bus".to_string())
            .spawn(move || publish(&prefix, lines, opened))?;
        result
            .recv()
            .map_err(|_| anyhow::anyhow!("the log bus thread ended at its start"))??;
        let _ = OWN_EVENTS.set(sender.clone());
        Ok(Self {
            sender: Some(sender),
            thread: Some(thread),
        })
    }

    pub fn sender(&self) -> Option<Sender<LogLine>> {
        self.sender.clone()
    }

    /// Publishes what is queued, leaves the bus and waits for the thread ([`Drop`]).
    pub fn stop(self) {}
}

fn publish(prefix: &str, lines: Receiver<LogLine>, opened: Sender<anyhow::Result<()>>) {
    let bus = match Bus::open(prefix, "up") {
        Ok(bus) => bus,
        Err(e) => {
            let _ = opened.send(Err(e.into()));
            return;
        }
    };
    let mut publisher = match Publisher::<LogLine>::create(&bus) {
        Ok(p) => p,
        Err(e) => {
            let _ = opened.send(Err(e.into()));
            return;
        }
    };
    let _ = opened.send(Ok(()));
    // Ends when every sender is gone: the relays' (their children have exited) and up's own,
    // which is never dropped, so up stops by timeout once its own handle let go.
    loop {
        match lines.recv_timeout(std::time::Duration::from_millis(100)) {
            Ok(line) => {
                let _ = publisher.publish(line);
            }
            Err(crossbeam_channel::RecvTimeoutError::Timeout) => {
                if STOPPING.load(std::sync::atomic::Ordering::Relaxed) {
                    while let Ok(line) = lines.try_recv() {
                        let _ = publisher.publish(line);
                    }
                    break;
                }
            }
            Err(crossbeam_channel::RecvTimeoutError::Disconnected) => break,
        }
    }
    drop(publisher);
    bus.close();
}

/// Set when `up` stops: its own events' sender lives in a static and never hangs up.
static STOPPING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

impl Drop for LogBus {
    fn drop(&mut self) {
        STOPPING.store(true, std::sync::atomic::Ordering::Relaxed);
        self.sender = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// `HH:MM:SS.mmm` of the current UTC time, as the children's JSON lines stamp theirs.
fn utc_time_of_day() -> String {
    let ms = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis())
        % 86_400_000;
    format!(
        "{:02}:{:02}:{:02}.{:03}",
        ms / 3_600_000,
        ms / 60_000 % 60,
        ms / 1000 % 60,
        ms % 1000
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_child_json_line_reads_as_prefixed_text_and_a_log_line() {
        let v: JsonLine = serde_json::from_str(
            r#"{"timestamp":"2026-04-20T10:00:00.123456Z","level":"WARN","fields":{"message":"health changed","from":"OK","age":"12 ms"},"filename":"clients/health/src/monitor.rs","line_number":160}"#,
        )
        .unwrap();
        let e = Event::from_json(v);
        assert_eq!(
            e.human(Some("health"), false),
            "[health] 10:00:00.123  WARN health changed from=OK age=12 ms\n"
        );
        let line = e.log_line("health");
        assert_eq!(line.process.as_str(), "health");
        assert_eq!(line.message(), "health changed from=OK age=12 ms");
        assert_eq!(
            (line.file(), line.line),
            ("clients/health/src/monitor.rs", 160)
        );
        assert_eq!(LogLevel::from_code(line.level), Some(LogLevel::Warn));
    }
}
