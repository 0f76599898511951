//! Which source a driver process runs (`sim`, `replay`, `serial`, `i2c`), as its configuration
//! says; each source then feeds the publish loop ([`crate::publish_loop`]) or, for recordings and
//! serial lines that carry several kinds, its own [`crate::sensor_publisher::SensorPublisher`].

use shm_types::{SensorPayload, TruthSample};
use shmfusion_process::ProcessContext;
use shmfusion_runtime::Publisher;

use crate::publish_loop::run;
use crate::sim::{truth_sample, SimSource};

/// The `main` of the driver binary for `kind`: runs the configured source of that sensor.
pub fn main(kind: shmfusion_config::SensorKind) -> std::process::ExitCode {
    use shmfusion_config::{DeviceSource, Role};

    shmfusion_process::run(kind.name(), move |context| {
        let Role::Sensor(settings) = &context.process.role else {
            anyhow::bail!("process `{}` is not a sensor", context.name());
        };
        let settings = settings.clone();
        match settings.device.clone() {
            None => run_sim(context, kind, settings),
            Some(DeviceSource::Replay(replay)) => crate::replay::run(context, kind, &replay),
            Some(DeviceSource::Serial(serial)) => {
                crate::serial::run(context, kind, &serial, settings.wheels)
            }
            Some(DeviceSource::I2c(i2c)) => crate::i2c::run(context, &i2c),
        }
    })
}

/// A simulated sensor; a simulated IMU also publishes the truth at each of its samples.
fn run_sim(
    context: ProcessContext,
    kind: shmfusion_config::SensorKind,
    settings: shmfusion_config::SensorSettings,
) -> anyhow::Result<()> {
    use shmfusion_config::{sensor_channel, SensorKind};

    // The configuration pairs presets with their kinds; this guards hand-built settings, so
    // that every sample below is of the driver's payload type.
    let preset = settings.sim.preset;
    if preset.channel() != sensor_channel(kind) {
        anyhow::bail!(
            "preset `{}` simulates {}, not {}",
            preset.name(),
            preset.channel().name(),
            kind.name()
        );
    }
    let source = SimSource::new(
        context.name(),
        &settings.sim,
        settings.sim_device(),
        settings.rate_hz,
        context.epoch_ns,
    );
    let truth = if kind == SensorKind::Imu {
        let truth = Publisher::<TruthSample>::create(&context.bus)?;
        tracing::info!(service = truth.service(), "publishing the simulated truth");
        Some(truth)
    } else {
        None
    };
    shm_types::with_sensor_type!(kind, T => run_source::<T>(context, source, truth))
}

/// Publishes the simulated samples of payload `T`, and the truth at each when `truth` is given.
fn run_source<T: SensorPayload>(
    context: ProcessContext,
    mut source: SimSource,
    mut truth: Option<Publisher<TruthSample>>,
) -> anyhow::Result<()> {
    run(context, move |t| {
        let (measurement, at) = source.acquire(t);
        if let Some(publisher) = truth.as_mut() {
            // A bus that fails here fails the sample's own publish next, which ends the driver.
            if let Err(e) = publisher.publish(truth_sample(&at, t)) {
                tracing::error!("cannot publish the truth: {e}");
            }
        }
        *T::from_sample(&measurement).expect("the preset's channel was checked")
    })
}
