//! `shmfusion echo CHANNEL`: prints every sample of one channel, as `ros2 topic echo` does: a
//! YAML-like block per sample, or with `--json` the MCAP log's JSON, one line per sample.

use std::io::Write;
use std::process::ExitCode;

use crate::up::{exit_code, Failure};

use super::{reader_gone, ChannelArgs, Tap};

#[derive(Debug, clap::Args)]
pub struct EchoArgs {
    #[command(flatten)]
    pub channel: ChannelArgs,
    /// Stops after this many samples.
    #[arg(long)]
    pub count: Option<u64>,
    /// One JSON object per line (the payload as the MCAP log holds it).
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: EchoArgs) -> ExitCode {
    exit_code(echo(args))
}

fn echo(args: EchoArgs) -> Result<ExitCode, Failure> {
    if args.count == Some(0) {
        return Err(Failure::Usage(anyhow::anyhow!(
            "--count 0: must be at least 1"
        )));
    }
    let mut tap = Tap::open(&args.channel)?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut printed = 0u64;
    let mut failure = None;
    'outer: loop {
        let mut one = |json: &[u8]| -> std::io::Result<()> {
            if args.json {
                out.write_all(json)?;
                out.write_all(b"\n")
            } else {
                let value: serde_json::Value =
                    serde_json::from_slice(json).unwrap_or(serde_json::Value::Null);
                let mut text = String::new();
                yaml(&value, 0, &mut text);
                out.write_all(text.as_bytes())?;
                out.write_all(b"---\n")
            }
        };
        let mut result = Ok(());
        let drained = tap.subscriber.drain_json(&mut |_, json| {
            if result.is_ok() && args.count.is_none_or(|c| printed < c) {
                result = one(json);
                printed += 1;
            }
        });
        if let Err(e) = drained {
            failure = Some(Failure::Run(e.into()));
            break;
        }
        if let Err(e) = result.and_then(|_| out.flush()) {
            if !reader_gone(&e) {
                failure = Some(Failure::Run(anyhow::anyhow!("stdout: {e}")));
            }
            break 'outer;
        }
        if args.count.is_some_and(|c| printed >= c) || !tap.wait() {
            break;
        }
    }
    let _ = out.flush();
    drop(out);
    tap.close();
    match failure {
        Some(f) => Err(f),
        None => Ok(ExitCode::SUCCESS),
    }
}

/// Appends `value` as indented `key: value` lines; arrays of numbers stay on one line.
fn yaml(value: &serde_json::Value, indent: usize, out: &mut String) {
    use serde_json::Value;
    let Value::Object(map) = value else {
        out.push_str(&format!("{}{}\n", " ".repeat(indent), inline(value)));
        return;
    };
    for (key, v) in map {
        let pad = " ".repeat(indent);
        match v {
            Value::Object(_) => {
                out.push_str(&format!("{pad}{key}:\n"));
                yaml(v, indent + 2, out);
            }
            Value::Array(items) if items.iter().any(|i| i.is_object()) => {
                out.push_str(&format!("{pad}{key}:\n"));
                for item in items {
                    let mut block = String::new();
                    yaml(item, indent + 4, &mut block);
                    // The first line of each element carries the dash.
                    let block = block.replacen(&" ".repeat(indent + 4), &format!("{pad}  - "), 1);
                    out.push_str(&block);
                }
            }
            _ => out.push_str(&format!("{pad}{key}: {}\n", inline(v))),
        }
    }
}

fn inline(value: &serde_json::Value) -> String {
    match value {
        serde_json::Value::Null => "null".to_string(),
        serde_json::Value::Array(items) => {
            let items: Vec<String> = items.iter().map(inline).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_print_as_indented_blocks() {
        let value = serde_json::json!({
            "header": {"seq": 3, "sample_ns": 10},
            "roll_rad": 0.5,
            "attitude_wxyz": [1.0, 0.0, 0.0, 0.0],
            "entries": [{"name": "/imu/imu", "state": 1}],
        });
        let mut text = String::new();
        yaml(&value, 0, &mut text);
        assert!(
            text.contains("header:\n  seq: 3\n  sample_ns: 10\n"),
            "{text}"
        );
        assert!(
            text.contains("attitude_wxyz: [1.0, 0.0, 0.0, 0.0]\n"),
            "{text}"
        );
        assert!(
            text.contains("entries:\n  - name: \"/imu/imu\"\n    state: 1\n"),
            "{text}"
        );
    }
}
