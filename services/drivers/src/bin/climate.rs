//! The climate driver process.
fn main() -> std::process::ExitCode {
    shmfusion_drivers::driver::main(shmfusion_config::SensorKind::Climate)
}
