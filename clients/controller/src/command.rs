//! The control law of the stub: hold the body level and the heading at zero.

use shm_types::{ControllerCommand, FusedState};

/// Proportional gain from attitude error to commanded body rate, 1/s.
const ATTITUDE_GAIN: f64 = 2.0;
/// Forward speed commanded while the state is usable, m/s.
const CRUISE_SPEED_M_S: f64 = 0.5;

/// The command for `state` at `now_ns`; a missing, stale or non-finite state gives a stop.
pub fn compute(state: Option<&FusedState>, now_ns: u64, max_age_ns: u64) -> ControllerCommand {
    let mut cmd = ControllerCommand::default();
    let Some(state) = state else { return cmd };
    cmd.state_seq = state.header.seq;
    cmd.imu_sample_ns = state.imu_sample_ns;
    cmd.state_age_ns = now_ns.saturating_sub(state.header.sample_ns);
    let angles = [state.roll_rad, state.pitch_rad, state.yaw_rad];
    let usable = cmd.state_age_ns <= max_age_ns && angles.iter().all(|a| a.is_finite());
    if usable {
        cmd.state_valid = true;
        cmd.body_rate_cmd_rad_s = angles.map(|a| -ATTITUDE_GAIN * a);
        cmd.forward_speed_cmd_m_s = CRUISE_SPEED_M_S;
    }
    cmd
}

/// Running statistics of the state ages acted on.
#[derive(Debug, Default)]
pub struct AgeStats {
    pub count: u64,
    sum_ns: u128,
    pub max_ns: u64,
}

impl AgeStats {
    pub fn record(&mut self, age_ns: u64) {
        self.count += 1;
        self.sum_ns += age_ns as u128;
        self.max_ns = self.max_ns.max(age_ns);
    }

    pub fn mean_ns(&self) -> u64 {
        if self.count == 0 {
            0
        } else {
            (self.sum_ns / self.count as u128) as u64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acts_on_fresh_states_and_stops_on_stale_or_broken_ones() {
        assert!(!compute(None, 10, 5).state_valid);
        let mut state = FusedState::default();
        state.header.sample_ns = 100;
        state.header.seq = 7;
        state.roll_rad = 0.1;
        let cmd = compute(Some(&state), 103, 5);
        assert!(cmd.state_valid);
        assert_eq!((cmd.state_seq, cmd.state_age_ns), (7, 3));
        assert!((cmd.body_rate_cmd_rad_s[0] + 0.2).abs() < 1e-12);
        assert!(!compute(Some(&state), 106, 5).state_valid, "stale");
        state.pitch_rad = f64::NAN;
        let cmd = compute(Some(&state), 101, 5);
        assert!(!cmd.state_valid && cmd.forward_speed_cmd_m_s == 0.0);
    }

    #[test]
    fn age_statistics() {
        let mut s = AgeStats::default();
        assert_eq!(s.mean_ns(), 0);
        s.record(10);
        s.record(30);
        assert_eq!((s.count, s.mean_ns(), s.max_ns), (2, 20, 30));
    }
}
