//! Motion parameters by grouped averaging, dissertation §2.1 (digest motion-ultrasonic.md §1).
//!
//! m coordinate codes N_1…N_m, T apart (Δt = (m−1)·T), K metres per code. The codes are split
//! into 2, 3 or 4 equal consecutive groups with sums S_j, combined with binomial weights:
//!
//! * velocity (2.4): `V = 4K/(m·Δt)·(S₂ − S₁)`, m even;
//! * acceleration (2.5): `a = 27K/(m·Δt²)·(S₃ − 2S₂ + S₁)`, m a multiple of 3;
//! * jerk (2.6): `r = 256K/(m·Δt³)·(S₄ − 3S₃ + 3S₂ − S₁)`, m a multiple of 4.
//!
//! The printed prefactors take the group centres Δt/2, Δt/3, Δt/4 apart, but they are mT/2, mT/3,
//! mT/4 apart, so for exact polynomial motion the printed formulas overestimate by (m/(m−1))^p
//! (digest §1.8). [`Spacing::Exact`] uses the true spacing (Δt replaced by m·T) and is exact for
//! polynomials of degree ≤ p; [`Spacing::Printed`] reproduces the paper.

/// Which group spacing the prefactors assume.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Spacing {
    /// The formulas as printed: Δt = (m−1)·T.
    Printed,
    /// The true spacing of the group centres: m·T.
    #[default]
    Exact,
}

/// Why the codes cannot be grouped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GroupingError {
    #[error("{m} samples cannot be split into {groups} equal groups (m must be a positive multiple of {groups})")]
    NotDivisible { m: usize, groups: usize },
    #[error("a code, K or T is not finite, or T is not positive")]
    BadInput,
}

/// Velocity, acceleration and jerk from one window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    pub velocity: f64,
    pub acceleration: f64,
    pub jerk: f64,
}

/// Settings of a grouped estimate: K (m per code), T (s) and the spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupedSettings {
    pub metres_per_code: f64,
    pub period_s: f64,
    pub spacing: Spacing,
}

impl Default for GroupedSettings {
    fn default() -> Self {
        Self {
            metres_per_code: 1.0,
            period_s: 0.1,
            spacing: Spacing::Exact,
        }
    }
}

/// The binomial weights of the p-th difference: (1,−1), (1,−2,1), (1,−3,3,−1), oldest first with
/// alternating sign so that the newest group is positive.
fn weights(order: usize) -> &'static [f64] {
    match order {
        1 => &[-1.0, 1.0],
        2 => &[1.0, -2.0, 1.0],
        _ => &[-1.0, 3.0, -3.0, 1.0],
    }
}

/// The grouped estimate of the `order`-th derivative (1 velocity, 2 acceleration, 3 jerk) from
/// the codes, oldest first; order + 1 groups.
pub fn grouped_derivative(
    codes: &[f64],
    order: usize,
    settings: &GroupedSettings,
) -> Result<f64, GroupingError> {
    let groups = order + 1;
    let m = codes.len();
    if m == 0 || !m.is_multiple_of(groups) {
        return Err(GroupingError::NotDivisible { m, groups });
    }
    let (k, t) = (settings.metres_per_code, settings.period_s);
    if !(k.is_finite() && t.is_finite() && t > 0.0 && codes.iter().all(|c| c.is_finite())) {
        return Err(GroupingError::BadInput);
    }
    let size = m / groups;
    let combination: f64 = codes
        .chunks(size)
        .zip(weights(order))
        .map(|(group, w)| w * group.iter().sum::<f64>())
        .sum();
    let span = match settings.spacing {
        Spacing::Printed => (m as f64 - 1.0) * t,
        Spacing::Exact => m as f64 * t,
    };
    // 4, 27, 256 = groups^groups: (groups/m) turns sums into means, (span/groups)^order is
    // the centre spacing to the power of the order.
    let prefactor = (groups as f64).powi(groups as i32) / m as f64;
    Ok(prefactor * k * combination / span.powi(order as i32))
}

/// Velocity, acceleration and jerk from m codes (m a multiple of 12).
pub fn grouped_motion(codes: &[f64], settings: &GroupedSettings) -> Result<Motion, GroupingError> {
    Ok(Motion {
        velocity: grouped_derivative(codes, 1, settings)?,
        acceleration: grouped_derivative(codes, 2, settings)?,
        jerk: grouped_derivative(codes, 3, settings)?,
    })
}

/// The printed efficiency of the grouped velocity against the classical one (2.13): √(m/8).
pub fn velocity_efficiency(m: usize) -> f64 {
    (m as f64 / 8.0).sqrt()
}

/// (2.14): (m/54)·√(m/2). The digest (§1.8) finds the printed scaling overstated; this
/// reproduces the paper.
pub fn acceleration_efficiency(m: usize) -> f64 {
    let m = m as f64;
    m / 54.0 * (m / 2.0).sqrt()
}

/// (2.15): (m²/1152)·√(m/2), as printed.
pub fn jerk_efficiency(m: usize) -> f64 {
    let m = m as f64;
    m * m / 1152.0 * (m / 2.0).sqrt()
}

/// The smallest window that groups for every wanted derivative (orders 1–3) and gains over the
/// classical estimate (printed efficiency > 1) for each (L1871–1875).
pub fn smallest_effective_window(orders: &[usize]) -> Option<usize> {
    (1..=10_000).find(|&m| {
        orders.iter().all(|&order| {
            let efficiency = match order {
                1 => velocity_efficiency(m),
                2 => acceleration_efficiency(m),
                3 => jerk_efficiency(m),
                _ => return false,
            };
            m % (order + 1) == 0 && efficiency > 1.0 + 1e-12
        })
    })
}

/// Grouped estimates over a sliding window of the newest m codes.
#[derive(Debug, Clone)]
pub struct GroupedEstimator {
    settings: GroupedSettings,
    window: usize,
    codes: std::collections::VecDeque<f64>,
}

impl GroupedEstimator {
    /// A window of `window` codes; it must be a multiple of 12 to give all three derivatives.
    pub fn new(window: usize, settings: GroupedSettings) -> Result<Self, GroupingError> {
        if window == 0 || !window.is_multiple_of(12) {
            return Err(GroupingError::NotDivisible {
                m: window,
                groups: 12,
            });
        }
        Ok(Self {
            settings,
            window,
            codes: std::collections::VecDeque::with_capacity(window),
        })
    }

    /// Adds a code; once the window is full, returns the motion over it. A non-finite code is
    /// refused and the window kept.
    pub fn push(&mut self, code: f64) -> Result<Option<Motion>, GroupingError> {
        if !code.is_finite() {
            return Err(GroupingError::BadInput);
        }
        if self.codes.len() == self.window {
            self.codes.pop_front();
        }
        self.codes.push_back(code);
        if self.codes.len() < self.window {
            return Ok(None);
        }
        grouped_motion(self.codes.make_contiguous(), &self.settings).map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b}");
    }

    fn unit(spacing: Spacing) -> GroupedSettings {
        GroupedSettings {
            metres_per_code: 1.0,
            period_s: 1.0,
            spacing,
        }
    }

    fn powers(p: i32) -> Vec<f64> {
        (1..=12).map(|i| (i as f64).powi(p)).collect()
    }

    // Digest motion-ultrasonic.md §5, #1–#3: the printed efficiency ratios.
    #[test]
    fn v1_to_v3_efficiency_ratios() {
        close(velocity_efficiency(8), 1.0, 1e-12);
        close(velocity_efficiency(24), 1.73205, 1e-5);
        close(velocity_efficiency(72), 3.0, 1e-12);
        close(acceleration_efficiency(18), 1.0, 1e-12);
        close(acceleration_efficiency(24), 1.53960, 1e-5);
        close(acceleration_efficiency(72), 8.0, 1e-12);
        close(jerk_efficiency(18), 0.84375, 1e-5);
        close(jerk_efficiency(20), 1.09801, 1e-5);
        close(jerk_efficiency(24), 1.73205, 1e-5);
        close(jerk_efficiency(72), 27.0, 1e-12);
    }

    // #4: the smallest effective windows.
    #[test]
    fn v4_smallest_effective_windows() {
        assert_eq!(smallest_effective_window(&[1]), Some(10));
        assert_eq!(smallest_effective_window(&[2]), Some(21));
        assert_eq!(smallest_effective_window(&[3]), Some(20));
        assert_eq!(smallest_effective_window(&[1, 2]), Some(24));
        assert_eq!(smallest_effective_window(&[2, 3]), Some(24));
        assert_eq!(smallest_effective_window(&[1, 2, 3]), Some(24));
    }

    // #5–#7: m = 12, T = 1, K = 1, printed formulas.
    #[test]
    fn v5_to_v7_printed_formulas_on_polynomials() {
        let s = unit(Spacing::Printed);
        let linear = grouped_motion(&powers(1), &s).unwrap();
        close(linear.velocity, 12.0 / 11.0, 1e-12);
        close(linear.acceleration, 0.0, 1e-12);
        close(linear.jerk, 0.0, 1e-12);
        let square = grouped_motion(&powers(2), &s).unwrap();
        close(square.velocity, 14.181818, 1e-6);
        close(square.acceleration, 288.0 / 121.0, 1e-12);
        close(square.jerk, 0.0, 1e-12);
        close(
            grouped_derivative(&powers(3), 3, &s).unwrap(),
            7.789632,
            1e-6,
        );
    }

    // The exact-spacing variant is exact for polynomials of degree ≤ the order.
    #[test]
    fn exact_spacing_is_exact_for_polynomials() {
        let s = unit(Spacing::Exact);
        close(grouped_derivative(&powers(1), 1, &s).unwrap(), 1.0, 1e-12);
        close(grouped_derivative(&powers(2), 2, &s).unwrap(), 2.0, 1e-12);
        close(grouped_derivative(&powers(3), 3, &s).unwrap(), 6.0, 1e-12);
        // Velocity of i² at the window centre (6.5): 2·6.5 = 13.
        close(grouped_derivative(&powers(2), 1, &s).unwrap(), 13.0, 1e-12);
    }

    #[test]
    fn bad_windows_are_refused() {
        let s = unit(Spacing::Exact);
        assert_eq!(
            grouped_derivative(&[1.0; 7], 1, &s),
            Err(GroupingError::NotDivisible { m: 7, groups: 2 })
        );
        assert_eq!(
            grouped_derivative(&[1.0, f64::NAN], 1, &s),
            Err(GroupingError::BadInput)
        );
        assert!(GroupedEstimator::new(10, s).is_err());
    }

    #[test]
    fn sliding_estimator_follows_constant_acceleration() {
        let s = GroupedSettings {
            metres_per_code: 0.001,
            period_s: 0.1,
            spacing: Spacing::Exact,
        };
        let mut e = GroupedEstimator::new(24, s).unwrap();
        let mut last = None;
        for i in 0..60 {
            let t = i as f64 * 0.1;
            // x = 0.5·2·t² m, in mm codes.
            last = e.push(1000.0 * t * t).unwrap().or(last);
        }
        let motion = last.unwrap();
        close(motion.acceleration, 2.0, 1e-9);
        close(motion.jerk, 0.0, 1e-9);
        // Velocity at the window centre, t = (36 + 59)/2 · 0.1 = 4.75 s.
        close(motion.velocity, 2.0 * 4.75, 1e-9);
    }
}
