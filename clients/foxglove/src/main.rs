//! The live view: serves every channel of the pipeline over the Foxglove WebSocket protocol
//! (the `foxglove` crate's server), so that Foxglove connected to `ws://ADDR` shows the running
//! pipeline: the same records and well-known messages the logger writes (`shmfusion-record`),
//! live. It drains shared memory on its own schedule like the logger, and encodes a message only
//! when some client has subscribed to its topic: with nobody watching it costs a drain.

use std::net::SocketAddr;
use std::process::ExitCode;
use std::sync::Arc;

use foxglove::{PartialMetadata, RawChannel};
use shmfusion_config::channels::published_channels;
use shmfusion_config::Role;
use shmfusion_process::context::StartError;
use shmfusion_process::ProcessContext;
use shmfusion_record::{outputs, Encoder, UnixClock};
use shmfusion_runtime::any_subscriber::{self, AnySubscriber};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::schedule::Due;
use shmfusion_runtime::Schedule;

/// How often the queues are drained and sent: 50 Hz, smoother than a screen needs and cheap.
const DRAIN_PERIOD_NS: u64 = 20_000_000;

fn main() -> ExitCode {
    shmfusion_process::run("foxglove", run)
}

fn run(context: ProcessContext) -> anyhow::Result<()> {
    let Role::Foxglove(settings) = &context.process.role else {
        anyhow::bail!("process `{}` is not a live view", context.name());
    };
    let address: SocketAddr = context.listen.unwrap_or(settings.address);
    let mut channels = published_channels(&context.config);
    channels.push(shmfusion_record::log_channel());
    let subscribers = channels
        .iter()
        .map(|c| any_subscriber::subscribe(&context.bus, c))
        .collect::<Result<Vec<Box<dyn AnySubscriber>>, _>>()?;

    let foxglove = foxglove::Context::new();
    let mut topics = Vec::with_capacity(channels.len());
    for published in &channels {
        let mut raw = Vec::new();
        for output in outputs(published) {
            let channel = foxglove
                .channel_builder(output.topic.clone())
                .message_encoding(output.message_encoding)
                .schema(output.schema)
                .metadata(output.metadata)
                .build_raw()
                .map_err(|e| anyhow::anyhow!("{}: cannot make the channel: {e}", output.topic))?;
            raw.push(channel);
        }
        topics.push(raw);
    }
    let server = foxglove
        .websocket_server()
        .name(format!("shmfusion {}", context.prefix))
        .bind(address.ip().to_string(), address.port())
        .start_blocking()
        .map_err(|e| {
            StartError::Usage(format!(
                "live view: cannot listen on {address}: {e} (another pipeline's live view? \
                 `shmfusion up --foxglove ADDR` picks another address, `--foxglove off` none)"
            ))
        })?;
    let listening = SocketAddr::new(address.ip(), server.port());
    tracing::info!(
        address = %format!("ws://{listening}"),
        channels = topics.iter().map(Vec::len).sum::<usize>(),
        "live view: open this in Foxglove"
    );
    // For whoever started it with port 0 (the tests): the port it got.
    println!(
        "{}",
        serde_json::json!({ "listening": listening.to_string() })
    );

    let mut encoder = Encoder::new(UnixClock::now());
    let mut schedule = Schedule::new(monotonic_ns(), 1e9 / DRAIN_PERIOD_NS as f64);
    context.ready();
    while !context.should_stop() {
        if let Due::Wait { deadline_ns } = schedule.due(monotonic_ns()) {
            context.sleep_until(deadline_ns);
            continue;
        }
        for (s, raw) in subscribers.iter().zip(&topics) {
            send(s.as_ref(), raw, &mut encoder)?;
        }
    }
    server.stop().wait_blocking();
    Ok(())
}

/// Drains one subscriber and sends what a client is subscribed to.
fn send(
    subscriber: &dyn AnySubscriber,
    raw: &[Arc<RawChannel>],
    encoder: &mut Encoder,
) -> anyhow::Result<()> {
    let watched = |output: usize| raw[output].has_sinks();
    if !(0..raw.len()).any(watched) {
        // Nobody looks: the queue is emptied all the same, so that a client who connects
        // sees the present, not a backlog.
        subscriber.drain_samples(&mut |_| {})?;
        return Ok(());
    }
    subscriber.drain_samples(&mut |sample| {
        encoder.encode(&sample, &watched, &mut |m| {
            raw[m.output].log_with_meta(m.data, PartialMetadata::with_log_time(m.log_time_unix_ns))
        })
    })?;
    Ok(())
}
