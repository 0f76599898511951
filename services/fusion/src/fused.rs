//! An engine output as the fused-state payload.

use shm_types::{
    sensor_status, FixedName, FusedState, STATUS_DIVERGED_RESET, STATUS_RESTARTED_AFTER_GAP,
};
use shmfusion_estimators::engine::{Output, Sensor, Status};

/// The payload's status bits of `status`.
pub fn status_bits(status: &Status) -> u32 {
    let mut bits = 0;
    if status.diverged_reset {
        bits |= STATUS_DIVERGED_RESET;
    }
    if status.restarted {
        bits |= STATUS_RESTARTED_AFTER_GAP;
    }
    for sensor in Sensor::ALL {
        let index = sensor;
        let flags = status.sensor(sensor);
        for (set, flag) in [
            (flags.used, sensor_status::USED),
            (flags.stale, sensor_status::STALE),
            (flags.rejected, sensor_status::REJECTED),
        ] {
            if set {
                bits |= sensor_status::bit(index, flag);
            }
        }
    }
    bits
}

/// The fused state of `output` from estimator `name`, its header's sample time `sample_ns`
/// (the output's tick time on the publisher's clock). States that are not estimated carry zeros
/// and a negative variance.
pub fn fused_state(name: &FixedName, output: &Output, sample_ns: u64) -> FusedState {
    let e = &output.estimate;
    let q = e.attitude;
    let mut state = FusedState {
        estimator: *name,
        tick: output.tick,
        status: status_bits(&output.status),
        attitude_wxyz: [q.w, q.i, q.j, q.k],
        roll_rad: e.euler.roll,
        pitch_rad: e.euler.pitch,
        yaw_rad: e.euler.yaw,
        angular_rate_rad_s: e.angular_rate.into(),
        acceleration_m_s2: e.acceleration.into(),
        velocity_m_s: e.velocity.unwrap_or_default().into(),
        position_m: e.position.unwrap_or_default().into(),
        covariance_diagonal: e.covariance_diagonal,
        ..Default::default()
    };
    state.header.sample_ns = sample_ns;
    state
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_types::SensorKind;
    use shmfusion_estimators::engine::SensorFlags;

    #[test]
    fn status_bits_follow_the_payload_layout() {
        let mut status = Status::default();
        status.sensors[Sensor::Imu.index()] = SensorFlags {
            used: true,
            ..Default::default()
        };
        status.sensors[Sensor::Gnss.index()] = SensorFlags {
            stale: true,
            rejected: true,
            ..Default::default()
        };
        status.diverged_reset = true;
        let bits = status_bits(&status);
        assert_eq!(
            bits,
            sensor_status::bit(SensorKind::Imu, sensor_status::USED)
                | sensor_status::bit(SensorKind::Gnss, sensor_status::STALE)
                | sensor_status::bit(SensorKind::Gnss, sensor_status::REJECTED)
                | STATUS_DIVERGED_RESET
        );
    }
}
