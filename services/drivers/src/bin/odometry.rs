//! The odometry driver process: the wheel encoders of a differential-drive robot.
fn main() -> std::process::ExitCode {
    shmfusion_drivers::source::main(shmfusion_config::SensorKind::Odometry)
}
