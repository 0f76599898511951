//! The bridge as a process of the pipeline (`kind = "bridge"`), supervised by `shmfusion up`.
//! Prints its counts as one JSON line when it stops.

use std::process::ExitCode;

use shmfusion_bridge::{run, Bridge};
use shmfusion_config::Role;
use shmfusion_process::ProcessContext;

fn main() -> ExitCode {
    shmfusion_process::run("bridge", body)
}

fn body(context: ProcessContext) -> anyhow::Result<()> {
    let Role::Bridge(settings) = &context.process.role else {
        anyhow::bail!("process `{}` is not a bridge", context.name());
    };
    let counts = run(
        Bridge {
            bus: &context.bus,
            config: &context.config,
            settings,
            shutdown: context.shutdown.clone(),
            stop_at_ns: context.stop_at_ns,
        },
        || context.ready(),
    )?;
    println!("{counts}");
    Ok(())
}
