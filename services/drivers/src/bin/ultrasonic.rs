//! The ultrasonic driver process.
fn main() -> std::process::ExitCode {
    shmfusion_drivers::source::main(shmfusion_config::SensorKind::Ultrasonic)
}
